//! `POST /v1/trajectories/line`: a straight-line plan inside the feasible arm-angle band. The
//! request types here are shared with the WebSocket stream.

use std::sync::atomic::{AtomicBool, Ordering};

use axum::Router;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::answer::{Answer, Planned};
use super::budget;
use super::constraints::{ElbowConstraintDto, to_constraints};
use super::dto::ConfigurationDto;
use super::error::{ApiError, ApiJson, Problem};
use super::limits::{LimitsDto, StopMarginDto, resolve};
use super::plan_dto::{PlanFormat, PlanResponse};
use super::pose::{PoseIn, QuaternionDto};
use super::robot::RobotDto;
use super::schemas::joints_schema;
use super::{formats, negotiation};
use crate::kinematics::{CheckedPose, Robot};
use crate::planning::{
    ArmAngleStrategy, DurationPolicy, LineRequest, LineTiming, PlanError, TimeLaw, plan_robot_lazy,
};

/// s(t): `trapezoidal` (default; cruise at 1.5 times the average speed), `quintic` or `linear`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TimeScaling {
    /// Constant-acceleration blends of a third of the duration each.
    Trapezoidal,
    /// 10 tau^3 - 15 tau^4 + 6 tau^5.
    Quintic,
    /// s = t / duration.
    Linear,
    /// The fastest timing along the path under `limits` (joints' velocity, acceleration and
    /// jerk, the TCP's): the line planned and timed as a sequence of one LIN, its waypoints
    /// evenly spaced in time over that duration (`duration` and `duration_policy` do not
    /// apply).
    TimeOptimal,
}

/// What to do when joint speed limits need more time: `stretch` (default) or `strict`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DurationPolicyDto {
    /// Lengthen the duration, with a warning.
    Stretch,
    /// Refuse with `too_fast` and `minimum_duration`.
    Strict,
}

/// How the arm angle is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StrategyName {
    /// Smooth, away from the limits (default); `value` fixes the start.
    Continuous,
    /// psi = lo + fraction (hi - lo) of the band interval followed.
    Fraction,
    /// The arm angle of largest margin at each waypoint.
    MaxMargin,
    /// A constant arm angle `value`.
    Fixed,
}

/// The arm-angle strategy and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmAngleDto {
    /// The strategy.
    pub strategy: StrategyName,
    /// For `fraction`: f in [0, 1] (default 1/3).
    #[schema(minimum = 0.0, maximum = 1.0)]
    pub fraction: Option<f64>,
    /// For `fixed` (required) and `continuous` (the start): an arm angle in [-pi, pi].
    #[schema(schema_with = super::schemas::arm_angle_schema)]
    pub value: Option<f64>,
}

/// What else each waypoint carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Include {
    /// The feasible arm-angle intervals of the plan's configuration at the waypoint.
    FeasibleIntervals,
}

/// A line's start or goal: the TCP's pose in the world (in any of the pose forms), or the robot's joints
/// `{"joints": [7]}` (rad).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LineEndDto {
    /// TCP position [x, y, z] (m).
    pub position: Option<[f64; 3]>,
    /// Rotation matrix, row-major.
    pub rotation: Option<[[f64; 3]; 3]>,
    /// Orientation as a unit quaternion.
    pub quaternion: Option<QuaternionDto>,
    /// Homogeneous transform, row-major.
    pub matrix: Option<[[f64; 4]; 4]>,
    /// The robot's joints q1..q7 (rad), instead of a pose.
    pub joints: Option<[f64; 7]>,
}

impl utoipa::PartialSchema for LineEndDto {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder};
        let joints = ObjectBuilder::new()
            .property("joints", joints_schema())
            .required("joints")
            .additional_properties(Some(
                utoipa::openapi::schema::AdditionalProperties::FreeForm(false),
            ))
            .description(Some("The robot's joints (rad): the plan starts (or ends) exactly there, in their configuration and at their arm angle."));
        OneOfBuilder::new()
            .item(utoipa::openapi::Ref::from_schema_name("PoseIn"))
            .item(joints)
            .description(Some("The TCP's pose in the world, or the robot's joints."))
            .into()
    }
}

impl ToSchema for LineEndDto {
    fn schemas(
        schemas: &mut Vec<(
            String,
            utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>,
        )>,
    ) {
        schemas.push(("PoseIn".into(), <PoseIn as utoipa::PartialSchema>::schema()));
        <PoseIn as ToSchema>::schemas(schemas);
    }
}

/// A line's end as the planner takes it.
pub(crate) enum LineEnd {
    Pose(CheckedPose),
    Joints([f64; 7]),
}

impl LineEndDto {
    /// The pose or the joints it gives; errors point at `at`.
    pub(crate) fn resolve(&self, at: &str) -> Result<LineEnd, ApiError> {
        let pose = PoseIn {
            position: self.position,
            rotation: self.rotation,
            quaternion: self.quaternion,
            matrix: self.matrix,
        };
        match self.joints {
            Some(q) => {
                if pose != PoseIn::default() {
                    return Err(ApiError::invalid(
                        at,
                        "give `joints` or a pose (`position` with `rotation` or `quaternion`, or `matrix`), not both",
                    ));
                }
                Ok(LineEnd::Joints(q))
            }
            None => Ok(LineEnd::Pose(pose.to_pose(at)?)),
        }
    }
}

/// A straight-line planning request.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LineRequestDto {
    /// The start: the TCP's pose in the world, or the robot's joints.
    pub start: LineEndDto,
    /// The goal: the TCP's pose in the world, or the robot's joints.
    pub goal: LineEndDto,
    /// Number of waypoints, 2..100000 (default 100).
    #[schema(minimum = 2, maximum = 100000)]
    #[serde(default, deserialize_with = "super::integers::optional")]
    pub waypoints: Option<usize>,
    /// The time law (default trapezoidal).
    pub time_scaling: Option<TimeScaling>,
    /// Duration in seconds, within [0.001, 1000000]. Default: the shortest that respects the
    /// robot's joint speed limits, or 1 s without limits.
    #[schema(minimum = 0.001, maximum = 1000000.0)]
    pub duration: Option<f64>,
    /// `stretch` (default) or `strict`.
    pub duration_policy: Option<DurationPolicyDto>,
    /// The one configuration of the path (default: the best).
    pub configuration: Option<ConfigurationDto>,
    /// The arm-angle strategy (default continuous).
    pub arm_angle: Option<ArmAngleDto>,
    /// The robot (default lwa); its `joint_velocity_limits`, `joint_acceleration_limits` and
    /// `joint_jerk_limits` (or its model's) are the ceilings of `limits` and their defaults.
    pub robot: Option<RobotDto>,
    /// The joints' and the TCP's limits, as on the sequence endpoint: held to the robot's own.
    /// The thesis' time laws (`trapezoidal`, `quintic`, `linear`) keep the joints' velocity and
    /// acceleration limits by stretching the duration; the jerk and TCP limits are kept by
    /// `time_optimal` only.
    pub limits: Option<LimitsDto>,
    /// Extra per-waypoint members.
    pub include: Option<Vec<Include>>,
    /// `plan` (default) or `joint_trajectory` (REST only; `Accept: text/csv` answers CSV).
    pub format: Option<PlanFormat>,
    /// When the line fails part of the way, answer the plan as far as it goes (200, with
    /// `fraction` < 1 and `failure`: the problem the whole line fails with) instead of the 422.
    /// The partial plan ends at the waypoint before the failure and stops there (at rest,
    /// except under `linear`), in the configuration that got farthest. Default false.
    pub allow_partial: Option<bool>,
    /// At most 64 constraints on the elbow and the links (world frame): every waypoint
    /// satisfies them, and every strategy keeps to the band they leave.
    #[schema(max_items = 64)]
    pub elbow_constraints: Option<Vec<ElbowConstraintDto>>,
    /// How far the ends whose arm angle the planner chooses (the goal, and the start when it
    /// is a pose) keep off their boundaries where their poses allow, under the continuous
    /// strategy: `joints` (rad, default 0.017453, 1 deg) from every joint limit, `constraints`
    /// (m, default 0.01) from every elbow constraint's surface, its clearance included. Where
    /// no arm angle of the end's pose keeps it and plans on, the end is where the plan puts it,
    /// with a warning.
    pub stop_margin: Option<StopMarginDto>,
}

/// A validated request: the robot, the planner's request, what the answer includes, and the
/// warnings of its input.
pub struct Prepared {
    /// The robot.
    pub robot: Robot,
    /// The planner's request.
    pub request: LineRequest,
    /// Whether each waypoint carries the band the strategy followed (a format flag of the
    /// answer, not the planner's business).
    pub include_bands: bool,
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// What the input conversion changed.
    pub warnings: Vec<String>,
}

impl LineRequestDto {
    /// Validate and convert; errors point into the request (below `at`).
    pub fn prepare(&self, at: &str) -> Result<Prepared, ApiError> {
        let robot = match &self.robot {
            None => Robot::from(crate::kinematics::SrsRobot::LWA),
            Some(r) => r.to_robot(&format!("{at}/robot"))?,
        };
        let start = self.start.resolve(&format!("{at}/start"))?;
        let goal = self.goal.resolve(&format!("{at}/goal"))?;
        let mut warnings = Vec::new();
        let mut pose = |end: &LineEnd, what: &str| match end {
            LineEnd::Pose(p) => {
                warnings.extend(p.warning.as_ref().map(|w| format!("{what}: {w}")));
                p.pose
            }
            LineEnd::Joints(q) => robot.tcp_pose(q),
        };
        let (start_pose, goal_pose) = (pose(&start, "start"), pose(&goal, "goal"));
        let waypoints = self.waypoints.unwrap_or(100);
        let strategy = match self.arm_angle {
            None => ArmAngleStrategy::Continuous { start: None },
            Some(a) => strategy(&a, &format!("{at}/arm_angle"))?,
        };
        let mut request = LineRequest::new(start_pose, goal_pose);
        // The poses are already the joints' (the TCP's, in the world).
        if let LineEnd::Joints(q) = start {
            request.start_joints = Some(q);
        }
        if let LineEnd::Joints(q) = goal {
            request.goal_joints = Some(q);
        }
        request.waypoints = waypoints;
        let scaling = self.time_scaling.unwrap_or(TimeScaling::Trapezoidal);
        let resolved = resolve(&self.limits, &self.robot, at)?;
        warnings.extend(resolved.warnings.iter().cloned());
        request.timing = match scaling {
            TimeScaling::Trapezoidal => LineTiming::Law(TimeLaw::Trapezoidal),
            TimeScaling::Quintic => LineTiming::Law(TimeLaw::Quintic),
            TimeScaling::Linear => LineTiming::Law(TimeLaw::Linear),
            TimeScaling::TimeOptimal => LineTiming::TimeOptimal,
        };
        request.limits = resolved
            .for_line(request.timing)
            .map_err(|e| ApiError::from(e).under(at))?;
        warnings.extend(resolved.jerk_not_kept(request.timing));
        request.duration = self.duration;
        request.duration_policy = match self.duration_policy.unwrap_or(DurationPolicyDto::Stretch) {
            DurationPolicyDto::Stretch => DurationPolicy::Stretch,
            DurationPolicyDto::Strict => DurationPolicy::Strict,
        };
        request.configuration = self
            .configuration
            .map(|c| c.to_configuration(&format!("{at}/configuration")))
            .transpose()?;
        request.strategy = strategy;
        request.allow_partial = self.allow_partial.unwrap_or(false);
        request.stop_margin = self.stop_margin.unwrap_or_default().to_margin();
        request.elbow_constraints =
            to_constraints(&self.elbow_constraints, &format!("{at}/elbow_constraints"))?;
        let include_bands = self
            .include
            .as_ref()
            .is_some_and(|v| v.contains(&Include::FeasibleIntervals));
        // The planner's own checks, once, here: a plan never starts on a request it refuses.
        request
            .validate()
            .map_err(|e| ApiError::from(e).under(at))?;
        Ok(Prepared {
            robot,
            request,
            include_bands,
            joint_names: RobotDto::joint_names(&self.robot),
            warnings,
        })
    }
}

pub(super) fn strategy(a: &ArmAngleDto, at: &str) -> Result<ArmAngleStrategy, ApiError> {
    let value = a.value;
    let no = |field: &str, what: &str| {
        ApiError::invalid(format!("{at}/{field}"), format!("does not apply to {what}"))
    };
    match a.strategy {
        StrategyName::Continuous => {
            if a.fraction.is_some() {
                return Err(no("fraction", "strategy continuous"));
            }
            Ok(ArmAngleStrategy::Continuous { start: value })
        }
        StrategyName::Fraction => {
            if value.is_some() {
                return Err(no("value", "strategy fraction"));
            }
            Ok(ArmAngleStrategy::Fraction(a.fraction.unwrap_or(1.0 / 3.0)))
        }
        StrategyName::MaxMargin => {
            if value.is_some() || a.fraction.is_some() {
                return Err(no(
                    if value.is_some() { "value" } else { "fraction" },
                    "strategy max_margin",
                ));
            }
            Ok(ArmAngleStrategy::MaxMargin)
        }
        StrategyName::Fixed => {
            if a.fraction.is_some() {
                return Err(no("fraction", "strategy fixed"));
            }
            let v = value.ok_or_else(|| {
                ApiError::invalid(format!("{at}/value"), "strategy fixed needs a value")
            })?;
            Ok(ArmAngleStrategy::Fixed(v))
        }
    }
}

/// Waypoints between two looks at the cancel flag while the bands are computed.
const CANCEL_EVERY: usize = 256;

/// Plan, and compute the bands if asked for; `cancel` stops either early.
pub fn plan(prepared: Prepared, cancel: &AtomicBool) -> Result<Answer, PlanError> {
    let Prepared {
        robot,
        request,
        include_bands,
        joint_names,
        warnings,
    } = prepared;
    let plan = plan_robot_lazy(&robot, &request, cancel)?;
    let bands = if include_bands {
        let mut bands = Vec::with_capacity(plan.len());
        for (k, w) in plan.waypoints().enumerate() {
            if k % CANCEL_EVERY == 0 && cancel.load(Ordering::Relaxed) {
                return Err(PlanError::Cancelled);
            }
            bands.push(plan.head().band_at(&robot, &w));
        }
        Some(bands)
    } else {
        None
    };
    Ok(Answer::new(
        Planned::Line { plan, bands },
        joint_names,
        warnings,
    ))
}

/// [`plan`] on the blocking pool, cancelled if the caller's future is dropped, with the bytes
/// it will hold reserved of the memory budget first (the answer holds them until it is
/// dropped).
pub async fn plan_blocking(state: &AppState, prepared: Prepared) -> Result<Answer, ApiError> {
    let reservation = state
        .reserve(budget::line_plan_bytes(
            prepared.request.waypoints,
            prepared.include_bands,
        ))
        .await?;
    let mut answer = state
        .blocking(move |cancel| plan(prepared, cancel))
        .await??;
    answer.reservation = Some(reservation);
    Ok(answer)
}

/// Plan a straight line from `start` to `goal`.
#[utoipa::path(post, path = "/v1/trajectories/line", tag = "trajectories", request_body(content = LineRequestDto, example = super::examples::line),
    responses(
        (status = 200, description = "The plan: one configuration, every waypoint within limits, joints that never jump; with `format: joint_trajectory` a ROS 2 JointTrajectory; with `Accept: text/csv` one CSV line per waypoint (header `t,s,q1..q7,dq1..dq7,ddq1..ddq7,x,y,z,qw,qx,qy,qz,psi`). The CSV and JointTrajectory answers, which have no member for them, carry the plan's warnings as `Swivel-Warning` headers, one each (percent-encoded outside printable ASCII; the first 8, then one saying how many more), and its `fraction` (and `failure`'s code) as `Swivel-Fraction` (`Swivel-Failure`)", content(
            (LineAnswer = "application/json", example = super::examples::line_answer),
            (String = "text/csv"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or no plan: `code` (out_of_reach, elbow_limit, band_closed, discontinuous, fixed_arm_angle_infeasible, too_fast) with `waypoint`, `s`, `blocking_joints` and `blocking_constraints` (band_closed, fixed_arm_angle_infeasible: the joints whose limits, and the indices of the elbow constraints that, stop it) or `joints` (discontinuous: the joints that would jump), `configuration`, `minimum_duration`", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn line(
    State(state): State<AppState>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<LineRequestDto>,
) -> Result<Response, ApiError> {
    let shape = negotiation::plan_shape(&headers, req.format.unwrap_or_default())?;
    let frame = formats::frame_id(&req.robot);
    let prepared = req.prepare("")?;
    let answer = plan_blocking(&state, prepared).await?;
    Ok(formats::respond(answer, shape, frame))
}

// The schema of what `formats::respond` writes.
/// The answer's JSON shapes: a plan, or a JointTrajectory.
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
pub enum LineAnswer {
    /// `format: plan` (default).
    Plan(Box<PlanResponse>),
    /// `format: joint_trajectory`.
    JointTrajectory(formats::JointTrajectory),
}

/// The trajectory routes (the REST one; the stream is in `stream`).
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/trajectories/line", post(line))
}
