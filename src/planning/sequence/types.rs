//! What a sequence is asked for and what it answers: targets, segments, the request and its
//! checks, the errors, the samples and the plan.

use std::sync::atomic::{AtomicBool, Ordering};

use thiserror::Error;

use super::super::curve::{ArcThrough, CurveError};
use super::super::error::{Infeasible, PlanError};
use super::super::limits::LimitsRequest;
use super::super::limits::{CartesianLimits, RateLimits};
use super::super::request::{ArmAngleStrategy, MAX_WAYPOINTS};
pub use super::super::stop_margin::StopMargin;
use super::super::trajectory::{Summary, Waypoint};
use crate::kinematics::{Configuration, ElbowConstraints, Joints, Pose, Readable};

/// Points of a LIN segment's joint grid (and of a CIRC's, or a blended run's, which has the
/// junctions of its blends besides), where the line planner's joint path is taken; it is timed
/// on a grid TIMING_SPLIT times as fine. The continuous strategy's arm angle is a quintic smoothing
/// spline, so the joint path's derivatives vary on the scale of the path, not of its knots: at
/// 101 points the grid's interpolation of d2q/ds2 is within 0.05 % of the line planner's own
/// on the thesis' X line (0.03 % at 601), and the samples' poses of the blended pick and place
/// within 1e-8 m of its lines and circle (`tests/lib/sequence_blend.rs`). A
/// partial path's reached part is planned again on as many points, closing in on where it
/// stops (`grid::reached_part`).
pub(super) const GRID: usize = 101;

/// Grid points a path that fails is planned again on, to place its failure (or a partial
/// plan's reach) to a 600th of its s; GRID's points are among them.
pub(super) const LOCATE: usize = 601;

/// How many intervals of a path's timing grid each interval of its joint grid is split into
/// (GRID's 101 points timed on 601): a timing holds the limits at the ends of its intervals,
/// which costs time the longer they are, and the joints' interpolation is as good between
/// their points as at them.
pub(super) const TIMING_SPLIT: usize = 6;

/// How many line waypoints' worth of memory a timed path on a joint grid of `points` holds:
/// its joint grid (22 numbers a point against a waypoint's 40, counted as a whole one), and its
/// timing and TCP rates on the grid TIMING_SPLIT times as fine (4 numbers a point each,
/// counted as a thirty-second of a waypoint each).
pub(super) const fn grid_waypoints(points: usize) -> usize {
    points + 2 * ((points - 1) * TIMING_SPLIT + 1).div_ceil(32)
}

/// Shortest sample time accepted (s): 0.1 ms, beyond any controller's cycle.
pub const MIN_SAMPLE_TIME: f64 = 1e-4;
/// Longest sample time accepted (s).
pub const MAX_SAMPLE_TIME: f64 = 1.0;
/// The default sample time (s): 250 Hz.
pub const DEFAULT_SAMPLE_TIME: f64 = 0.004;
/// Most segments of one sequence.
pub const MAX_SEGMENTS: usize = 100;

/// Relative slack added to a LIN segment's stretch when its samples exceed a limit, for each
/// stretch in turn: stretched, the samples fall at other s, where the limits hold to the grid's
/// resolution (see GRID) but not to the sample's own excess; a stretch by that excess plus a
/// slack keeps the next samples within them. The first slack is small, so that a plan whose
/// samples exceed a limit by a hair is not slowed down by more than a hair.
pub(super) const STRETCH_SLACKS: [f64; 4] = [1e-4, 1e-3, 5e-3, 2e-2];

/// How many times a LIN segment's samples are taken (stretched after the first) before it
/// gives up: once more than there are slacks.
pub(super) const STRETCHES: usize = STRETCH_SLACKS.len() + 1;

/// A segment's goal, or the sequence's start: a TCP pose in the world or the robot's joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A TCP pose in the world.
    Pose(Pose),
    /// The robot's joints (rad).
    Joints(Joints),
}

/// One segment of a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// A synchronised joint move to the goal: for a pose, the within-limits IK solution
    /// nearest the segment's start (in `configuration` if given).
    Ptp {
        /// Where it goes.
        goal: Target,
        /// The configuration of the goal's joints, if required.
        configuration: Option<Configuration>,
    },
    /// A straight TCP line to the goal in the start's configuration.
    Lin {
        /// Where it goes.
        goal: Target,
        /// The radius of the blend into the next segment (m), if that is a LIN or a CIRC: the
        /// TCP leaves this line where it enters the sphere of this radius about the goal.
        blend_radius: Option<f64>,
    },
    /// A circular arc of the TCP to the goal, orientation slerped over it, in the start's
    /// configuration.
    Circ {
        /// Where it goes.
        goal: Pose,
        /// Its interim point or its center (the shorter arc).
        through: ArcThrough,
        /// The radius of the blend into the next segment (m), as a LIN's.
        blend_radius: Option<f64>,
    },
}

impl Segment {
    /// Its blend radius, if it has one.
    pub(super) fn blend_radius(&self) -> Option<f64> {
        match *self {
            Segment::Ptp { .. } => None,
            Segment::Lin { blend_radius, .. } | Segment::Circ { blend_radius, .. } => blend_radius,
        }
    }

    /// Whether the TCP follows a Cartesian path on it (LIN or CIRC).
    pub(super) fn is_cartesian(&self) -> bool {
        !matches!(self, Segment::Ptp { .. })
    }
}

/// What kind a segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// Joint space.
    Ptp,
    /// A straight line.
    Lin,
    /// A circular arc.
    Circ,
}

/// The blend a segment ends with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blend {
    /// Its radius (m).
    pub radius: f64,
    /// When the TCP leaves the segment's own path into the blend (s): the first sample inside
    /// the sphere. It joins the next segment at the segment's end time.
    pub start_time: f64,
}

/// A sequence planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceRequest {
    /// Where it starts.
    pub start: Target,
    /// The segments, in order.
    pub segments: Vec<Segment>,
    /// The joint velocity and acceleration limits.
    pub limits: RateLimits,
    /// The joints' jerk limits (rad/s^3), if any: PTP segments then move on the jerk-limited
    /// double S, LIN segments on a smoothed timing.
    pub jerk: Option<Joints>,
    /// The TCP's speed and acceleration limits: LIN segments are timed under them, PTP
    /// segments slowed down until they keep them.
    pub cartesian: CartesianLimits,
    /// Time between samples (s).
    pub sample_time: f64,
    /// Constraints on the elbow and the links (world frame), kept on every LIN segment as the
    /// line planner keeps them.
    pub elbow_constraints: ElbowConstraints,
    /// How the arm angle is chosen where the sequence is free to choose it: the joints of a
    /// start pose and of a PTP's goal pose. A LIN starts where the robot is and its arm angle
    /// continues from there (the line planner's continuous strategy), whatever this says.
    /// `Continuous` (default): a PTP's goal nearest its start, a start pose's joints those of
    /// largest margin (at `start` if given); `MaxMargin`, `Fixed` and `Fraction`: at the arm
    /// angle they name in the feasible set of the configuration (a PTP goal's: the one
    /// required, else that of the solution nearest its start).
    pub arm_angle: ArmAngleStrategy,
    /// Whether a sequence that fails part way is planned as far as it goes (see
    /// [`SequencePlan::fraction`]) instead of failing.
    pub allow_partial: bool,
    /// How far a PTP's goal keeps off the joint limits and the constraints' surfaces.
    pub stop_margin: StopMargin,
}

/// Why a sequence cannot be planned.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// The request itself is invalid.
    #[error("{what}: {detail}")]
    Invalid {
        /// Which member, as a path in the request (`segments/2/goal/joints`).
        what: String,
        /// Why.
        detail: String,
    },
    /// A CIRC's circle is not defined, or blends overlap or do not fit their segments; the
    /// error's leg is the segment's index.
    #[error("segment {segment}: {0}", segment = .0.leg())]
    Curve(CurveError),
    /// A segment's line cannot be planned: the line planner's problem, located on it.
    #[error("segment {segment}: {error}")]
    Segment {
        /// The segment's index.
        segment: usize,
        /// The problem.
        error: PlanError,
    },
    /// No joints within the limits put the TCP at a PTP's goal pose (or the start's).
    #[error("segment {segment}: no joints within the limits reach the goal pose: {reason}")]
    GoalUnreachable {
        /// The segment's index.
        segment: usize,
        /// Why.
        reason: String,
    },
    /// A PTP's joint-space path comes within a region of the elbow constraints.
    #[error(
        "segment {segment}: the PTP's joint-space path meets elbow constraint {constraint} at t = {} s (clearance {} m): plan it as LIN segments, or via a PTP goal clear of it",
        Readable(*.t),
        Readable(*.clearance)
    )]
    PtpBlocked {
        /// The segment's index.
        segment: usize,
        /// When, from the segment's start (s).
        t: f64,
        /// The constraint's index.
        constraint: usize,
        /// Its clearance there (m; negative inside it).
        clearance: f64,
        /// The robot's joints there.
        joints: Joints,
    },
    /// A PTP to a pose that names no configuration, after which no goal it tried lets the
    /// Cartesian segments up to the next PTP plan (or whose path from each goal is blocked):
    /// the nearest goal's failure, and how the goal in each configuration fails.
    #[error("{nearest}; the PTP's goals tried: {}", tried_list(.tried))]
    NoGoalGoesOn {
        /// The nearest goal's failure: what the error is (its code is this one's).
        nearest: Box<SequenceError>,
        /// Each configuration tried, nearest first, and the segment that closes from there.
        tried: Vec<TriedGoal>,
    },
    /// More samples than a plan holds.
    #[error(
        "the sequence takes {duration:.3} s: {samples} samples at this sample time, more than {MAX_WAYPOINTS}"
    )]
    TooManySamples {
        /// Its duration (s).
        duration: f64,
        /// Its samples.
        samples: usize,
    },
    /// The caller cancelled the work.
    #[error("planning was cancelled")]
    Cancelled,
}

/// A PTP goal's configuration that the planner tried, and what closes the way from there: the
/// segment that fails and why (the PTP's own for a goal it cannot reach or a path it blocks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriedGoal {
    /// The goal's configuration.
    pub configuration: Configuration,
    /// The segment that fails from there.
    pub segment: usize,
    /// Its failure's code.
    pub code: &'static str,
}

/// The tried goals in words: `+-+ at segment 2 (band_closed), ...`.
fn tried_list(tried: &[TriedGoal]) -> String {
    tried
        .iter()
        .map(|t| format!("{} at segment {} ({})", t.configuration, t.segment, t.code))
        .collect::<Vec<_>>()
        .join(", ")
}

impl SequenceError {
    /// The failure itself: for [`SequenceError::NoGoalGoesOn`] its nearest goal's, else this.
    pub fn cause(&self) -> &SequenceError {
        match self {
            SequenceError::NoGoalGoesOn { nearest, .. } => nearest.cause(),
            other => other,
        }
    }

    /// The segment it happens in, where it has one.
    pub(super) fn segment(&self) -> Option<usize> {
        match self {
            SequenceError::Curve(e) => Some(e.leg()),
            SequenceError::Segment { segment, .. }
            | SequenceError::GoalUnreachable { segment, .. }
            | SequenceError::PtpBlocked { segment, .. } => Some(*segment),
            SequenceError::NoGoalGoesOn { nearest, .. } => nearest.segment(),
            _ => None,
        }
    }

    /// Whether a partial plan (`allow_partial`) stops before the segment that fails with this:
    /// a failure to plan it, not a request that is invalid (joints given outside the limits or
    /// inside a constraint among them), too long or cancelled.
    pub(super) fn stops_a_partial_plan(&self) -> bool {
        match self {
            SequenceError::NoGoalGoesOn { nearest, .. } => nearest.stops_a_partial_plan(),
            SequenceError::GoalUnreachable { .. } | SequenceError::PtpBlocked { .. } => true,
            SequenceError::Segment { error, .. } => !matches!(
                error,
                PlanError::Invalid { .. }
                    | PlanError::StartInfeasible(_)
                    | PlanError::GoalInfeasible(_)
            ),
            _ => false,
        }
    }

    /// The machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            SequenceError::Invalid { .. } => "invalid",
            SequenceError::Curve(error) => error.code(),
            SequenceError::Segment { error, .. } => error.code(),
            SequenceError::GoalUnreachable { .. } => "goal_unreachable",
            SequenceError::PtpBlocked { .. } => "ptp_blocked",
            SequenceError::NoGoalGoesOn { nearest, .. } => nearest.code(),
            SequenceError::TooManySamples { .. } => "too_many_samples",
            SequenceError::Cancelled => "cancelled",
        }
    }
}

/// One sample of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceWaypoint {
    /// The index of the segment it belongs to (a stop between two belongs to the first; a
    /// blend belongs to the segment that ends with it).
    pub segment: usize,
    /// The sample: `index` in the whole sequence, `t` from its start, `s` the segment's own
    /// path parameter (for a PTP its normalised time; for blended segments the parameter of
    /// their whole run, by arc length).
    pub waypoint: Waypoint,
}

/// What one segment of a plan is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentSummary {
    /// PTP, LIN or CIRC.
    pub kind: SegmentKind,
    /// When it starts (s).
    pub start_time: f64,
    /// When it ends (s): it stops there, or its blend joins the next segment there.
    pub end_time: f64,
    /// Its configuration: a LIN's or CIRC's one, a PTP's at its goal.
    pub configuration: Configuration,
    /// Its first sample's index (the last segment's last).
    pub first_waypoint: usize,
    /// Its last sample's index.
    pub last_waypoint: usize,
    /// Its time-optimal duration before it was rounded up to whole samples (s); for blended
    /// segments their run's optimum shared out in proportion to their sampled durations.
    pub optimal_duration: f64,
    /// The blend it ends with, or None if it stops at its goal.
    pub blend: Option<Blend>,
}

/// A planned sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequencePlan {
    /// Its duration (s).
    pub duration: f64,
    /// The samples, every `sample_time`.
    pub waypoints: Vec<SequenceWaypoint>,
    /// Each segment.
    pub segments: Vec<SegmentSummary>,
    /// Figures of merit over all samples (path length and rotation along them).
    pub summary: Summary,
    /// Its configuration at the end.
    pub configuration: Configuration,
    /// Under a jerk limit, the largest |change of acceleration| between two waypoints over
    /// the sample time, per joint (rad/s^3): the mean jerk over that sample, at most the
    /// largest jerk.
    pub max_joint_jerk: Option<Joints>,
    /// How far the plan goes: 1 for the whole sequence; for a partial one (with
    /// [`SequenceRequest::allow_partial`]) (i + f) / n, i segments of n planned whole and f of
    /// the path parameter of the segment the plan stops in, at rest (0 after a PTP, which
    /// plans whole or not at all; a blended run's s is by arc length, blends included).
    pub fraction: f64,
    /// Why a partial plan stops short: the problem the whole sequence fails with.
    pub failure: Option<SequenceError>,
    /// What the request asks for that the plan does not do (a blend radius with no LIN or
    /// CIRC after it).
    pub warnings: Vec<String>,
}

/// Whole samples of `dt` that `duration` takes (rounded up: a segment ends on a sample, and is
/// never shorter than its optimum, whose limits it would then exceed).
pub(super) fn steps(duration: f64, dt: f64) -> usize {
    (duration / dt).ceil() as usize
}

pub(super) fn check(cancel: &AtomicBool) -> Result<(), SequenceError> {
    if cancel.load(Ordering::Relaxed) {
        Err(SequenceError::Cancelled)
    } else {
        Ok(())
    }
}

impl SequenceRequest {
    /// A request from `start` through `segments` under `limits`, with the defaults: no jerk or
    /// TCP limit, samples every DEFAULT_SAMPLE_TIME, no constraint, the continuous strategy,
    /// whole plans only, the default stop margin.
    pub fn new(start: Target, segments: Vec<Segment>, limits: RateLimits) -> Self {
        SequenceRequest {
            start,
            segments,
            limits,
            jerk: None,
            cartesian: CartesianLimits::default(),
            sample_time: DEFAULT_SAMPLE_TIME,
            elbow_constraints: ElbowConstraints::none(),
            arm_angle: ArmAngleStrategy::default(),
            allow_partial: false,
            stop_margin: StopMargin::default(),
        }
    }

    /// How many line waypoints' worth of memory [`time_sequence`] holds at most (a caller's
    /// bound for the first phase): one path's grid plan at a time (on LOCATE points where it
    /// fails), and every path's timing (4
    /// numbers a grid point, counted as a thirty-second of a waypoint) and joint grid (22
    /// numbers a point against a waypoint's 40, counted as a whole one). A blended run of LIN
    /// and CIRC segments has one grid, so counting each of its segments is a bound.
    pub fn grid_waypoints(&self) -> usize {
        let paths = self.segments.iter().filter(|s| s.is_cartesian()).count();
        // A run's grid has its junctions too: two a blend, fewer than the GRID its segments
        // after the first add.
        LOCATE + paths * grid_waypoints(GRID)
    }

    /// What the request asks for that a plan of it does not do: a blend radius on a segment
    /// with no LIN or CIRC after it (the last, or one before a PTP) is ignored, the segment
    /// stops at its goal. Each names the member, as a path in the request.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, s) in self.segments.iter().enumerate() {
            let why = match self.segments.get(i + 1) {
                None => "it is the last segment",
                Some(Segment::Ptp { .. }) => "a PTP follows",
                Some(_) => continue,
            };
            if let Some(r) = s.blend_radius() {
                out.push(format!(
                    "/segments/{i}/blend_radius: {} m ignored, {why}: the segment stops at its goal",
                    Readable(r)
                ));
            }
        }
        out
    }

    /// Check what the planner needs; the error names the member.
    pub fn validate(&self) -> Result<(), SequenceError> {
        let invalid = |what: &str, detail: String| {
            Err(SequenceError::Invalid {
                what: what.into(),
                detail,
            })
        };
        if let Err((what, detail)) = self.stop_margin.check() {
            return invalid(what, detail);
        }
        let ptp = self
            .segments
            .iter()
            .position(|s| matches!(s, Segment::Ptp { .. }));
        let arm_angle = self
            .elbow_constraints
            .items()
            .iter()
            .position(|c| !c.is_region());
        if let (Some(i), Some(k)) = (ptp, arm_angle) {
            return invalid(
                &format!("elbow_constraints/{k}"),
                format!(
                    "an arm-angle constraint is kept on LIN and CIRC segments only: segment {i} is a PTP, whose joint-space path has no arm angle to keep in a range near the shoulder singularity (use spheres and half-spaces, or LIN segments)"
                ),
            );
        }
        if !(MIN_SAMPLE_TIME..=MAX_SAMPLE_TIME).contains(&self.sample_time) {
            return invalid(
                "sample_time",
                format!(
                    "must be within [{MIN_SAMPLE_TIME}, {MAX_SAMPLE_TIME}] s, got {:?}",
                    self.sample_time
                ),
            );
        }
        if !(1..=MAX_SEGMENTS).contains(&self.segments.len()) {
            return invalid(
                "segments",
                format!(
                    "must hold 1 to {MAX_SEGMENTS} segments, got {}",
                    self.segments.len()
                ),
            );
        }
        if let Some((what, detail)) = self.arm_angle.out_of_range() {
            return invalid(what, detail);
        }
        for (i, segment) in self.segments.iter().enumerate() {
            if let Some(r) = segment.blend_radius() {
                if !(r.is_finite() && r > 0.0) {
                    return invalid(
                        &format!("segments/{i}/blend_radius"),
                        format!("must be a positive length (m), got {r:?}"),
                    );
                }
            }
        }
        // The limits' own check, the one every plan request passes.
        LimitsRequest {
            joint_velocity: Some(self.limits.velocity),
            joint_acceleration: Some(self.limits.acceleration),
            joint_jerk: self.jerk,
            cartesian: self.cartesian,
            velocity_scaling: None,
            acceleration_scaling: None,
        }
        .validate()
        .map_err(|e| match e {
            PlanError::Invalid { what, detail } => SequenceError::Invalid { what, detail },
            other => SequenceError::Segment {
                segment: 0,
                error: other,
            },
        })?;
        Ok(())
    }
}

/// A segment's line planner failure, located on the segment.
pub(super) fn located(segment: usize, error: PlanError) -> SequenceError {
    match error {
        PlanError::Cancelled => SequenceError::Cancelled,
        // The line planner's end members (`goal/joints`) are not the sequence's: a segment's
        // given joints are checked, and named, before it is planned.
        PlanError::StartInfeasible(why) if why.member.as_deref() == Some("start/joints") => {
            SequenceError::Segment {
                segment,
                error: PlanError::StartInfeasible(Infeasible {
                    member: None,
                    ..why
                }),
            }
        }
        PlanError::GoalInfeasible(why) if why.member.as_deref() == Some("goal/joints") => {
            SequenceError::Segment {
                segment,
                error: PlanError::GoalInfeasible(Infeasible {
                    member: None,
                    ..why
                }),
            }
        }
        error => SequenceError::Segment { segment, error },
    }
}
