//! `POST /v1/trajectories/sequence`: PTP, LIN and CIRC segments in a row, LIN and CIRC joined
//! by blends where asked, time-optimal under joint velocity and acceleration limits, sampled
//! every `sample_time`. The plan has the line endpoint's shape, each waypoint naming its
//! segment, and a summary per segment.

use axum::Router;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use serde_json::json;
use utoipa::ToSchema;

use super::AppState;
use super::answer::{Answer, Planned};
use super::budget;
use super::constraints::{ElbowConstraintDto, to_constraints};
use super::dto::ConfigurationDto;
use super::error::{ApiError, ApiJson, Problem};
use super::formats::{self, JointTrajectory};
use super::limits::{LimitsDto, StopMarginDto, resolve};
use super::negotiation;
use super::plan_dto::{PlanFormat, SequenceResponse};
use super::pose::{MAX_COORDINATE, PoseIn, far};
use super::robot::RobotDto;
use super::schemas::numbers_schema;
use super::trajectories::{ArmAngleDto, LineEnd, LineEndDto, strategy};
use crate::kinematics::{Robot, SrsRobot};
use crate::planning::{
    ArcThrough, DEFAULT_SAMPLE_TIME, PlanError, Segment, SequenceError, SequenceRequest, Target,
    lazy_sequence, time_sequence,
};

/// One segment of a sequence, by its `type`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentDto {
    /// A joint-space move to the goal, every joint starting and stopping together in the
    /// slowest joint's minimum time. A goal pose goes to the within-limits IK solution nearest
    /// the segment's start (in `configuration` if given): a configuration change happens here.
    Ptp {
        /// The TCP pose in the world, or the robot's joints.
        goal: LineEndDto,
        /// The configuration of the goal's joints, if required.
        configuration: Option<ConfigurationDto>,
    },
    /// A straight TCP line to the goal in the configuration it starts in, with the line
    /// endpoint's arm-angle continuity (strategy continuous), timed time-optimally along it.
    Lin {
        /// The TCP pose in the world, or the robot's joints (same configuration).
        goal: LineEndDto,
        /// The radius (m) of the blend into the next segment, if that is a LIN or a CIRC: the
        /// TCP leaves this line where it enters the sphere of this radius about the goal and
        /// joins the next segment where that leaves it, without stopping (at most half of
        /// either segment, and not overlapping the previous blend's sphere: `blend_overlap`).
        /// Ignored before a PTP and on the last segment, which stop at their goals. 0 (the Pilz
        /// planner's way to say it), like no radius, stops at the goal.
        #[schema(minimum = 0.0)]
        blend_radius: Option<f64>,
    },
    /// A circular arc of the TCP to the goal, through `interim` (the circle through the start,
    /// the interim and the goal) or about `center` (the shorter arc; the center equidistant from
    /// the start and goal to 1e-6 m), orientation slerped over it, in the configuration it
    /// starts in (`circle_undefined` if the interim is on the line through the start and goal,
    /// or the center is not one).
    Circ {
        /// The TCP pose in the world.
        goal: PoseIn,
        /// A point on the arc between the start and the goal [x, y, z] (m, world; each within
        /// +-1e6).
        #[schema(schema_with = interim_schema)]
        interim: Option<[f64; 3]>,
        /// The circle's center [x, y, z] (m, world; each within +-1e6).
        #[schema(schema_with = center_schema)]
        center: Option<[f64; 3]>,
        /// The radius (m) of the blend into the next segment, as a LIN's (0: none).
        #[schema(minimum = 0.0)]
        blend_radius: Option<f64>,
    },
}

/// A segment's blend radius as the planner takes it: 0, as the Pilz planner says "stop", is
/// none.
fn blend(radius: Option<f64>) -> Option<f64> {
    radius.filter(|&r| r != 0.0)
}

/// A CIRC's interim point: [x, y, z], each coordinate within +-MAX_COORDINATE.
fn interim_schema() -> utoipa::openapi::Array {
    numbers_schema(
        3,
        MAX_COORDINATE,
        "A point on the arc between the start and the goal [x, y, z] (m, world).",
    )
}

/// A CIRC's center: [x, y, z], each coordinate within +-MAX_COORDINATE.
fn center_schema() -> utoipa::openapi::Array {
    numbers_schema(
        3,
        MAX_COORDINATE,
        "The circle's center [x, y, z] (m, world).",
    )
}

/// A sequence planning request.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SequenceRequestDto {
    /// The robot (default lwa).
    pub robot: Option<RobotDto>,
    /// Where it starts: the TCP's pose in the world, or the robot's joints (the first
    /// waypoint's joints are then these exactly).
    pub start: LineEndDto,
    /// The segments, 1 to 100, each from where the last one ended (or blended).
    #[schema(min_items = 1, max_items = 100)]
    pub segments: Vec<SegmentDto>,
    /// Joint velocity, acceleration and jerk limits, TCP speed and acceleration limits.
    pub limits: Option<LimitsDto>,
    /// Time between waypoints (s), within [0.0001, 1] (default 0.004).
    #[schema(minimum = 0.0001, maximum = 1.0)]
    pub sample_time: Option<f64>,
    /// `plan` (default) or `joint_trajectory`: ROS 2 `trajectory_msgs/msg/JointTrajectory` as
    /// JSON (joint names, and per waypoint positions, velocities, accelerations and
    /// `time_from_start`).
    pub format: Option<PlanFormat>,
    /// At most 64 constraints on the elbow and the links (world frame), as on the line
    /// endpoint: every LIN and CIRC segment keeps them, and every PTP: its goal pose goes to
    /// the nearest solution within them, and its whole joint-space path is checked against the
    /// spheres and half-spaces (certified between the instants checked, by the points' speed
    /// bound; `ptp_blocked` with `segment`, `t`, `constraint`, `clearance` and `joints` where
    /// it meets one). Arm-angle constraints with a PTP are refused (422 at
    /// `/elbow_constraints/k`).
    #[schema(max_items = 64)]
    pub elbow_constraints: Option<Vec<ElbowConstraintDto>>,
    /// How the arm angle is chosen where the sequence is free to choose it: the joints of a
    /// start pose and of each PTP's goal pose. Every LIN starts where the robot is and its arm
    /// angle continues from there, whatever the strategy. `continuous` (default): a PTP goes
    /// to the goal's solution nearest its start, a start pose to the joints of largest limit
    /// margin (at arm angle `value` if given); `max_margin`: the arm angle of largest margin,
    /// `fixed`: arm angle `value`, `fraction`: lo + fraction (hi - lo) of the lowest feasible
    /// interval, each in the configuration required, else that of the solution nearest the
    /// PTP's start (for the start pose: the configuration of largest margin there).
    pub arm_angle: Option<ArmAngleDto>,
    /// When a segment fails (a LIN's or CIRC's line planner problem, a PTP's goal pose out of
    /// reach), answer the plan as far as it goes (200, with `fraction` < 1 and `failure`: the
    /// problem the whole sequence fails with) instead of the 422: the segments before it,
    /// and of a failing LIN or CIRC (or blended run) its path up to the line planner's last
    /// good waypoint, stopping there at rest. A failure with nothing before it to plan stays
    /// the 422, as do invalid requests (`circle_undefined`, `blend_overlap`, ...). Default
    /// false.
    pub allow_partial: Option<bool>,
    /// How far the stops keep off their boundaries where their poses allow: a PTP's goal, and
    /// the end of each run of LIN and CIRC segments (the arm angle the planner chooses there).
    /// `joints` (rad, default 0.017453, 1 deg) from every joint limit, `constraints` (m,
    /// default 0.01) from every elbow constraint's surface, its clearance included. Where no
    /// joints of a PTP goal's pose keep it, the goal keeps half of it, a quarter, ... (the
    /// nearest within the limits below 1e-6), with a warning; joints given for a PTP's goal are
    /// kept as given, with a warning if they are nearer a limit.
    pub stop_margin: Option<StopMarginDto>,
}

/// A validated sequence request.
pub struct PreparedSequence {
    /// The robot.
    pub robot: Robot,
    /// The planner's request.
    pub request: SequenceRequest,
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// What the input conversion changed.
    pub warnings: Vec<String>,
}

impl SequenceRequestDto {
    /// Validate and convert; errors point into the request.
    pub fn prepare(&self) -> Result<PreparedSequence, ApiError> {
        let robot = match &self.robot {
            None => Robot::from(SrsRobot::LWA),
            Some(r) => r.to_robot("/robot")?,
        };
        let resolved = resolve(&self.limits, &self.robot, "")?;
        let limits = resolved.limits;
        let rates = limits.rates().map_err(ApiError::from)?;
        let mut warnings = resolved.warnings;
        let mut target = |end: &LineEndDto, at: &str| -> Result<Target, ApiError> {
            Ok(match end.resolve(at)? {
                LineEnd::Pose(p) => {
                    warnings.extend(p.warning.as_ref().map(|w| format!("{at}: {w}")));
                    Target::Pose(p.pose)
                }
                LineEnd::Joints(q) => Target::Joints(q),
            })
        };
        let start = target(&self.start, "/start")?;
        let mut segments = Vec::with_capacity(self.segments.len());
        let mut circ_warnings = Vec::new();
        for (i, s) in self.segments.iter().enumerate() {
            let at = format!("/segments/{i}");
            segments.push(match s {
                SegmentDto::Ptp {
                    goal,
                    configuration,
                } => Segment::Ptp {
                    goal: target(goal, &format!("{at}/goal"))?,
                    configuration: configuration
                        .map(|c| c.to_configuration(&format!("{at}/configuration")))
                        .transpose()?,
                },
                SegmentDto::Lin { goal, blend_radius } => Segment::Lin {
                    goal: target(goal, &format!("{at}/goal"))?,
                    blend_radius: blend(*blend_radius),
                },
                SegmentDto::Circ {
                    goal,
                    interim,
                    center,
                    blend_radius,
                } => {
                    let pose = goal.to_pose(&format!("{at}/goal"))?;
                    circ_warnings.extend(pose.warning.as_ref().map(|w| format!("{at}/goal: {w}")));
                    let point = |p: &[f64; 3], member: &str| match far(*p, &|k| {
                        format!("{at}/{member}/{k}")
                    }) {
                        Some(e) => Err(e),
                        None => Ok(nalgebra::Vector3::from(*p)),
                    };
                    let through = match (interim, center) {
                        (Some(p), None) => ArcThrough::Interim(point(p, "interim")?),
                        (None, Some(c)) => ArcThrough::Center(point(c, "center")?),
                        _ => {
                            return Err(ApiError::invalid(
                                format!("{at}/interim"),
                                "a CIRC needs one of `interim` (a point on the arc) and `center`, not both nor neither",
                            ));
                        }
                    };
                    Segment::Circ {
                        goal: pose.pose,
                        through,
                        blend_radius: blend(*blend_radius),
                    }
                }
            });
        }
        warnings.extend(circ_warnings);
        let elbow_constraints = to_constraints(&self.elbow_constraints, "/elbow_constraints")?;
        let request = SequenceRequest {
            start,
            segments,
            limits: rates,
            jerk: limits.jerk,
            cartesian: limits.cartesian,
            sample_time: self.sample_time.unwrap_or(DEFAULT_SAMPLE_TIME),
            elbow_constraints,
            arm_angle: self
                .arm_angle
                .as_ref()
                .map(|a| strategy(a, "/arm_angle"))
                .transpose()?
                .unwrap_or_default(),
            allow_partial: self.allow_partial.unwrap_or(false),
            stop_margin: self.stop_margin.unwrap_or_default().to_margin(),
        };
        request.validate()?;
        Ok(PreparedSequence {
            robot,
            request,
            joint_names: RobotDto::joint_names(&self.robot),
            warnings,
        })
    }
}

impl From<SequenceError> for ApiError {
    fn from(e: SequenceError) -> Self {
        let located = |code: &'static str, title: &'static str, segment: usize, detail: String| {
            let mut extensions = serde_json::Map::new();
            extensions.insert("segment".into(), json!(segment));
            ApiError::Unprocessable {
                code,
                title,
                detail,
                extensions,
            }
        };
        match e {
            SequenceError::Curve(error) => {
                let segment = error.leg();
                let mut extensions = serde_json::Map::new();
                extensions.insert("segment".into(), json!(segment));
                let pointer = format!("/segments/{segment}/{}", error.member());
                let detail = format!("segment {segment}: {error}");
                // Located like a 422 `invalid`: the member's pointer, in `errors` too.
                extensions.insert("pointer".into(), json!(pointer));
                extensions.insert(
                    "errors".into(),
                    json!([{"pointer": pointer, "message": error.to_string()}]),
                );
                match error.code() {
                    "circle_undefined" => ApiError::Unprocessable {
                        code: "circle_undefined",
                        title: "The CIRC's circle is not defined",
                        detail,
                        extensions,
                    },
                    "blend_overlap" => ApiError::Unprocessable {
                        code: "blend_overlap",
                        title: "Blends overlap or do not fit their segments",
                        detail,
                        extensions,
                    },
                    _ => {
                        ApiError::invalid(format!("/segments/{segment}/{}", error.member()), detail)
                    }
                }
            }
            SequenceError::Invalid { what, detail } => {
                ApiError::invalid(format!("/{what}"), detail)
            }
            SequenceError::Segment {
                segment,
                error: PlanError::Invalid { what, detail },
            } => {
                // A segment's start is where the one before it ended: the sequence's start, or
                // the goal before it.
                let pointer = match what.strip_prefix("start/") {
                    Some(rest) if segment == 0 => format!("/start/{rest}"),
                    Some(rest) => format!("/segments/{}/goal/{rest}", segment - 1),
                    None => format!("/segments/{segment}/{what}"),
                };
                ApiError::invalid(pointer, detail)
            }
            SequenceError::Segment { segment, error } => {
                let detail = format!("segment {segment}: {error}");
                match ApiError::from(error) {
                    ApiError::Unprocessable {
                        code,
                        title,
                        mut extensions,
                        ..
                    } => {
                        extensions.insert("segment".into(), json!(segment));
                        ApiError::Unprocessable {
                            code,
                            title,
                            detail,
                            extensions,
                        }
                    }
                    other => other,
                }
            }
            SequenceError::GoalUnreachable { segment, .. } => located(
                "goal_unreachable",
                "No joints within the limits reach the goal",
                segment,
                e.to_string(),
            ),
            SequenceError::PtpBlocked {
                segment,
                t,
                constraint,
                clearance,
                joints,
            } => {
                let mut error = located(
                    "ptp_blocked",
                    "A PTP's path meets an elbow constraint",
                    segment,
                    e.to_string(),
                );
                if let ApiError::Unprocessable { extensions, .. } = &mut error {
                    extensions.insert("t".into(), json!(t));
                    extensions.insert("constraint".into(), json!(constraint));
                    extensions.insert("clearance".into(), json!(clearance));
                    extensions.insert("joints".into(), json!(joints));
                }
                error
            }
            SequenceError::NoGoalGoesOn {
                ref nearest,
                ref tried,
            } => {
                // The nearest goal's refusal, with how the goal in each configuration fails.
                let tried: Vec<_> = tried
                    .iter()
                    .map(|t| {
                        json!({
                            "configuration": ConfigurationDto::from(t.configuration),
                            "segment": t.segment,
                            "code": t.code,
                        })
                    })
                    .collect();
                match ApiError::from(nearest.as_ref().clone()) {
                    ApiError::Unprocessable {
                        code,
                        title,
                        mut extensions,
                        ..
                    } => {
                        extensions.insert("tried".into(), json!(tried));
                        ApiError::Unprocessable {
                            code,
                            title,
                            detail: e.to_string(),
                            extensions,
                        }
                    }
                    other => other,
                }
            }
            SequenceError::TooManySamples { duration, samples } => {
                let mut extensions = serde_json::Map::new();
                extensions.insert("duration".into(), json!(duration));
                extensions.insert("samples".into(), json!(samples));
                ApiError::Unprocessable {
                    code: "too_many_samples",
                    title: "Too many samples",
                    detail: e.to_string(),
                    extensions,
                }
            }
            SequenceError::Cancelled => ApiError::Internal("planning cancelled".into()),
        }
    }
}

/// The answer's JSON shapes: a plan, or a JointTrajectory.
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
pub enum SequenceAnswer {
    /// `format: plan` (default).
    Plan(Box<SequenceResponse>),
    /// `format: joint_trajectory`.
    JointTrajectory(JointTrajectory),
}

/// Plan a sequence on the blocking pool in its two phases, each with the memory it holds
/// reserved of the budget first: the segments' grids, then (once the timing says how many)
/// the samples, held until the answer is written out.
pub async fn plan_blocking(
    state: &AppState,
    prepared: PreparedSequence,
) -> Result<Answer, ApiError> {
    let PreparedSequence {
        robot,
        request,
        joint_names,
        warnings,
    } = prepared;
    let grids = state
        .reserve(budget::plan_bytes(request.grid_waypoints()))
        .await?;
    let timed = state
        .blocking(move |cancel| time_sequence(&robot, &request, cancel))
        .await??;
    drop(grids);
    // The timed paths' joint grids are held while their samples are built and written out;
    // the samples themselves are never held together.
    let held = state
        .reserve(budget::sequence_streamed_bytes(timed.held_waypoints()))
        .await?;
    let plan = state
        .blocking(move |cancel| lazy_sequence(&robot, timed, cancel))
        .await??;
    let mut answer = Answer::new(Planned::Sequence(plan), joint_names, warnings);
    answer.reservation = Some(held);
    Ok(answer)
}

/// Plan a sequence of PTP, LIN and CIRC segments, LIN and CIRC blended where asked.
#[utoipa::path(post, path = "/v1/trajectories/sequence", tag = "trajectories", request_body(content = SequenceRequestDto, example = super::examples::sequence),
    responses(
        (status = 200, description = "The plan: waypoints every `sample_time` with their `segment`, every joint velocity and acceleration within the limits at every waypoint, each segment stopping at its goal or blending into the next; `segments` says when each starts and ends and the blend it ends with. With `allow_partial`, a sequence that fails part way: the plan as far as it goes, stopping at rest, with `fraction` < 1 and `failure`. Every answer has the header `Swivel-Fraction` (the fraction), and a partial one `Swivel-Failure` (the failure's code); a CSV or JointTrajectory answer, which has no member for them, has one `Swivel-Warning` header per warning (percent-encoded outside printable ASCII; the first 8, then one saying how many more). With `format: joint_trajectory` a ROS 2 JointTrajectory. With `Accept: text/csv` (preferred over JSON) CSV: the header `t,s,q1,...,q7,dq1,...,dq7,ddq1,...,ddq7,x,y,z,qw,qx,qy,qz,psi,segment` and a line per waypoint, shortest round-trip decimals", content(
            (SequenceAnswer = "application/json", example = super::examples::sequence_answer),
            (String = "text/csv"),
        )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request (a pointer into it), or no plan (with `allow_partial`, only when nothing before the failure can be planned): the line endpoint's located problems of a LIN (out_of_reach, elbow_limit, band_closed, discontinuous, configuration_mismatch, ...) with `segment`, `goal_unreachable` (a PTP's goal pose has no joints within the limits and the elbow constraints) with `segment`, `ptp_blocked` (a PTP's joint-space path meets an elbow constraint) with `segment`, `t`, `constraint`, `clearance`, `joints`, `circle_undefined` and `blend_overlap` with `segment` and `pointer`, `too_many_samples`", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn sequence(
    State(state): State<AppState>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SequenceRequestDto>,
) -> Result<Response, ApiError> {
    let shape = negotiation::plan_shape(&headers, req.format.unwrap_or_default())?;
    let prepared = req.prepare()?;
    let answer = plan_blocking(&state, prepared).await?;
    let frame = formats::frame_id(&req.robot);
    Ok(formats::respond(answer, shape, frame))
}

/// The sequence route.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/trajectories/sequence", post(sequence))
}
