//! What a plan answers, line or sequence, as the API writes it: its waypoints, its figures of
//! merit, each segment of a sequence, and the whole answers' shapes (for the OpenAPI document:
//! they are written out a waypoint at a time by [`super::answer`]).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::dto::{ConfigurationDto, pairs};
use super::error::Problem;
use super::pose::{QuaternionDto, vec3};
use super::schemas::{
    accelerations_schema, jerks_schema, joints_schema, max_accelerations_schema, travel_schema,
    velocities_schema,
};
use crate::kinematics::IntervalSet;
use crate::planning::{SegmentKind, SegmentSummary, Summary, Waypoint};

/// A pose in a plan: position and quaternion.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct PlanPose {
    /// [x, y, z] (m).
    pub position: [f64; 3],
    /// Orientation (w >= 0).
    pub quaternion: QuaternionDto,
}

/// One waypoint.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct WaypointDto {
    /// 0-based index.
    pub index: usize,
    /// Time from the start (s).
    pub t: f64,
    /// Path parameter in [0, 1].
    pub s: f64,
    /// The planned TCP pose in the world.
    pub pose: PlanPose,
    /// The arm angle (rad).
    pub arm_angle: f64,
    /// q1..q7 (rad).
    #[schema(schema_with = joints_schema)]
    pub joints: [f64; 7],
    /// The elbow point in the world (m).
    pub elbow: [f64; 3],
    /// dq/dt (rad/s): exact derivatives of the joint path under the time law (0 at both ends
    /// for `trapezoidal` and `quintic`).
    #[schema(schema_with = velocities_schema)]
    pub velocities: [f64; 7],
    /// d2q/dt2 (rad/s^2). Under `linear` the ends' values are those just after the start and
    /// just before the stop (its velocity steps are not in them).
    #[schema(schema_with = accelerations_schema)]
    pub accelerations: [f64; 7],
    /// The feasible arm angles here (with `include: ["feasible_intervals"]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasible_intervals: Option<Vec<[f64; 2]>>,
}

/// Figures of merit of a plan.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SummaryDto {
    /// Length of the position path (m).
    pub path_length: f64,
    /// Orientation change (rad).
    pub rotation_angle: f64,
    /// Largest |fk(joints) - planned position| (m).
    pub max_position_error: f64,
    /// Largest angle between fk(joints) and the planned orientation (rad).
    pub max_orientation_error: f64,
    /// Largest joint step between waypoints (rad).
    pub max_joint_step: f64,
    /// Largest arm-angle step between waypoints (rad).
    pub max_arm_angle_step: f64,
    /// Smallest distance of any joint to its nearer limit (rad).
    pub min_limit_margin: f64,
    /// Smallest singularity measure min(|sin q2|, |sin q4|, |sin q6|) along the plan: 0 at a
    /// shoulder, elbow (stretched arm) or wrist singularity.
    pub min_singularity_measure: f64,
    /// Largest |dq/dt| per joint over the waypoints (rad/s).
    #[schema(schema_with = velocities_schema)]
    pub max_joint_velocity: [f64; 7],
    /// Largest |d2q/dt2| per joint over the waypoints (rad/s^2); null for `linear`.
    #[schema(schema_with = max_accelerations_schema)]
    pub max_joint_acceleration: Option<[f64; 7]>,
    /// Each joint's travel along the plan: the sum of |q(k+1) - q(k)| over the waypoints (rad).
    /// A line whose joints travel several times the distance between its ends says why in a
    /// warning.
    #[schema(schema_with = travel_schema)]
    pub joint_travel: [f64; 7],
}

/// A plan.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PlanResponse {
    /// The robot's joint names, in the order of every joint vector.
    pub joint_names: [String; 7],
    /// The one configuration of the whole path.
    pub configuration: ConfigurationDto,
    /// Duration (s).
    pub duration: f64,
    /// What was changed (a projected rotation, a stretched duration).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
    // Written out as they are built: see `super::answer`.
    /// The waypoints.
    pub waypoints: Vec<WaypointDto>,
    /// Figures of merit.
    pub summary: SummaryDto,
    /// How far along the line (s) the plan goes: 1.0 for a whole plan, the last waypoint's s
    /// for a partial one (`allow_partial`).
    pub fraction: f64,
    /// Why a partial plan stops short: the problem the whole line fails with (its `code`,
    /// `waypoint`, `s`, joints and configuration). Absent for a whole plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Problem>,
}

impl WaypointDto {
    /// Waypoint `w` with its band if asked for.
    pub fn new(w: &Waypoint, band: Option<&IntervalSet>) -> Self {
        let out = super::pose::PoseOut::from(&w.pose);
        WaypointDto {
            index: w.index,
            t: w.t,
            s: w.s,
            pose: PlanPose {
                position: out.position,
                quaternion: out.quaternion,
            },
            arm_angle: w.arm_angle,
            joints: w.joints,
            elbow: vec3(&w.elbow),
            velocities: w.velocities,
            accelerations: w.accelerations,
            feasible_intervals: band.map(pairs),
        }
    }
}

impl From<&Summary> for SummaryDto {
    fn from(s: &Summary) -> Self {
        SummaryDto {
            path_length: s.path_length,
            rotation_angle: s.rotation_angle,
            max_position_error: s.max_position_error,
            max_orientation_error: s.max_orientation_error,
            max_joint_step: s.max_joint_step,
            max_arm_angle_step: s.max_arm_angle_step,
            min_limit_margin: s.min_limit_margin,
            min_singularity_measure: s.min_singularity_measure,
            max_joint_velocity: s.max_joint_velocity,
            max_joint_acceleration: s.max_joint_acceleration,
            joint_travel: s.joint_travel,
        }
    }
}

/// Figures of merit of a sequence: the line endpoint's, and the jerk under a jerk limit.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SequenceSummaryDto {
    /// The line endpoint's figures of merit.
    #[serde(flatten)]
    pub summary: SummaryDto,
    /// Under `limits.joint_jerk` only: the largest |change of acceleration| between two
    /// waypoints over `sample_time`, per joint (rad/s^3), within the limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = jerks_schema)]
    pub max_joint_jerk: Option<[f64; 7]>,
}

/// One waypoint of a sequence: a line waypoint and its segment.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SequenceWaypointDto {
    /// The waypoint (`s`: the segment's own path parameter; a PTP's is its normalised time).
    #[serde(flatten)]
    pub waypoint: WaypointDto,
    /// The index of the segment it belongs to (the stop between two belongs to the first).
    pub segment: usize,
}

/// PTP, LIN or CIRC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKindDto {
    /// Joint space.
    Ptp,
    /// A straight line.
    Lin,
    /// A circular arc.
    Circ,
}

/// One segment of a planned sequence.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct SegmentSummaryDto {
    /// PTP, LIN or CIRC.
    #[serde(rename = "type")]
    pub kind: SegmentKindDto,
    /// When it starts (s).
    pub start_time: f64,
    /// When it ends (s): it stops at its goal there, or its blend joins the next segment.
    pub end_time: f64,
    /// Its configuration (a PTP's at its goal).
    pub configuration: ConfigurationDto,
    /// Its first waypoint's index (the last segment's last).
    pub first_waypoint: usize,
    /// Its last waypoint's index.
    pub last_waypoint: usize,
    /// Its time-optimal duration (s), before it is rounded up to whole samples (and, for a
    /// LIN, stretched if a sample would exceed a limit); blended segments share their run's
    /// optimum in proportion to their sampled durations. Under `joint_jerk`, a LIN's is its
    /// smoothed timing's; under TCP limits, a PTP's is its slowed-down move's.
    pub optimal_duration: f64,
    /// The radius (m) of the blend it ends with, or null if it stops at its goal at rest. The
    /// blend's waypoints belong to this segment.
    #[schema(value_type = Option<f64>)]
    pub blend: Option<f64>,
    /// When the blend it ends with starts (s): its first waypoint inside the blend sphere, or
    /// null without a blend.
    pub blend_start_time: Option<f64>,
}

/// A planned sequence.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct SequenceResponse {
    /// The robot's joint names, in the order of every joint vector.
    pub joint_names: [String; 7],
    /// The configuration at the end.
    pub configuration: ConfigurationDto,
    /// Duration (s).
    pub duration: f64,
    /// What the input conversion changed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
    /// The waypoints, every `sample_time`.
    pub waypoints: Vec<SequenceWaypointDto>,
    /// Figures of merit over all waypoints (`path_length` and `rotation_angle` along them).
    pub summary: SequenceSummaryDto,
    /// Each segment planned (a partial plan's up to the one it stops in).
    pub segments: Vec<SegmentSummaryDto>,
    /// How far the plan goes: 1.0 for the whole sequence; for a partial one (`allow_partial`)
    /// (i + f) / n: i of the n segments planned whole, and f of the path parameter of the one
    /// it stops in (0 after a PTP whose goal is out of reach; a blended run's s is by arc
    /// length, its blends included). The failure's `waypoint` and `s` are those of the line
    /// planner's grid along the failing run, not of `waypoints`.
    pub fraction: f64,
    /// Why a partial plan stops short: the problem the whole sequence fails with, with its
    /// `segment`. Absent for a whole plan.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Problem>,
}

impl From<&SegmentSummary> for SegmentSummaryDto {
    fn from(s: &SegmentSummary) -> Self {
        SegmentSummaryDto {
            kind: match s.kind {
                SegmentKind::Ptp => SegmentKindDto::Ptp,
                SegmentKind::Lin => SegmentKindDto::Lin,
                SegmentKind::Circ => SegmentKindDto::Circ,
            },
            start_time: s.start_time,
            end_time: s.end_time,
            configuration: s.configuration.into(),
            first_waypoint: s.first_waypoint,
            last_waypoint: s.last_waypoint,
            optimal_duration: s.optimal_duration,
            blend: s.blend.map(|b| b.radius),
            blend_start_time: s.blend.map(|b| b.start_time),
        }
    }
}

/// The shape of a plan's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanFormat {
    /// The plan with poses, arm angles, elbows and the summary (default).
    #[default]
    Plan,
    /// ROS 2 `trajectory_msgs/msg/JointTrajectory` as JSON: joint names and points with
    /// positions, velocities, accelerations and `time_from_start`.
    JointTrajectory,
}

/// One waypoint as a plan's JSON writes it: a sequence's names its segment.
#[derive(Debug, Clone, Serialize)]
pub struct WaypointJson {
    /// The waypoint.
    #[serde(flatten)]
    pub waypoint: WaypointDto,
    /// A sequence's: the index of the segment it belongs to.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segment: Option<usize>,
}

/// Any plan's JSON answer, a line's ([`PlanResponse`]) or a sequence's ([`SequenceResponse`]):
/// their members in their order, a sequence's `segments` only in a sequence's.
#[derive(Debug, Clone, Serialize)]
pub struct PlanJson {
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// The configuration (a sequence's at its end).
    pub configuration: ConfigurationDto,
    /// Duration (s).
    pub duration: f64,
    /// What was changed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
    /// The waypoints (written out one at a time: empty here).
    pub waypoints: Vec<WaypointJson>,
    /// Figures of merit.
    pub summary: SequenceSummaryDto,
    /// A sequence's segments.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segments: Option<Vec<SegmentSummaryDto>>,
    /// How far the plan goes.
    pub fraction: f64,
    /// Why a partial plan stops short.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<Problem>,
}
