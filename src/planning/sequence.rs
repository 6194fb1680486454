//! Motion sequences: PTP (joint-space) and LIN (straight-line) segments one after the other,
//! each from where the last one stopped, sampled every `sample_time`. A LIN is the line
//! planner's joint path (its configuration and arm-angle continuity rules) timed
//! time-optimally along it by [`topp`]; a PTP is a synchronised [`JointMove`]. Every segment
//! stops at its goal.
//!
//! Planning runs in two phases, so that a caller can bound the memory of the second by the
//! sample count the first finds: [`time_sequence`] plans each segment's path on a grid and
//! times it; [`sample_sequence`] samples the timed paths.

use std::f64::consts::TAU;
use std::sync::atomic::{AtomicBool, Ordering};

use thiserror::Error;

use super::error::PlanError;
use super::plan::{Plan, Summary, Waypoint};
use super::ptp::JointMove;
use super::request::{LineRequest, MAX_WAYPOINTS};
use super::robot::plan_robot;
use super::search::singularity_measure;
use super::time_law::TimeLaw;
use super::topp::{
    CartesianLimits, PathPoint, PathState, RateLimits, TcpPath, TcpRates, Timing,
    topp_jerk_limited, topp_limited,
};
use crate::kinematics::{
    Configuration, ElbowConstraints, JointLimits, Joints, LIMIT_TOLERANCE, NoSolution, Pose, Robot,
    arm_plane_angle, rotation_angle, wrap_to_circle,
};

/// Grid points of a LIN segment's timing. The continuous strategy's arm angle is a spline
/// through its 49 knots whose second derivative swings with the knots' spacing (1/48 of the
/// line), and d2q/ds2 with it; 20 grid points a swing keep the limits between grid points to
/// a few 1e-3 (101 points, half a swing apart, missed its peaks by 30 %).
const GRID: usize = 1001;

/// Shortest sample time accepted (s): 0.1 ms, beyond any controller's cycle.
pub const MIN_SAMPLE_TIME: f64 = 1e-4;
/// Longest sample time accepted (s).
pub const MAX_SAMPLE_TIME: f64 = 1.0;
/// The default sample time (s): 250 Hz.
pub const DEFAULT_SAMPLE_TIME: f64 = 0.004;
/// Most segments of one sequence.
pub const MAX_SEGMENTS: usize = 100;

/// Relative slack added to a LIN segment's stretch when its samples exceed a limit: stretched,
/// the samples fall at other s, where the limits hold to the grid's few 1e-3 (see GRID); a
/// stretch by the samples' own excess plus this keeps the next samples within them.
const STRETCH_SLACK: f64 = 5e-3;

/// How many times a LIN segment's samples are taken (stretched after the first) before it
/// gives up: one stretch by the excess and the slack is enough.
const STRETCHES: usize = 3;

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
    },
}

/// What kind a segment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentKind {
    /// Joint space.
    Ptp,
    /// A straight line.
    Lin,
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

impl SequenceError {
    /// The machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            SequenceError::Invalid { .. } => "invalid",
            SequenceError::Segment { error, .. } => error.code(),
            SequenceError::GoalUnreachable { .. } => "goal_unreachable",
            SequenceError::TooManySamples { .. } => "too_many_samples",
            SequenceError::Cancelled => "cancelled",
        }
    }
}

/// One sample of a sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceWaypoint {
    /// The index of the segment it belongs to (a stop between two belongs to the first).
    pub segment: usize,
    /// The sample: `index` in the whole sequence, `t` from its start, `s` the segment's own
    /// path parameter (for a PTP its normalised time).
    pub waypoint: Waypoint,
}

/// What one segment of a plan is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentSummary {
    /// PTP or LIN.
    pub kind: SegmentKind,
    /// When it starts (s).
    pub start_time: f64,
    /// When it ends (s): it stops there.
    pub end_time: f64,
    /// Its configuration: a LIN's one, a PTP's at its goal.
    pub configuration: Configuration,
    /// Its first sample's index (the last segment's stop).
    pub first_waypoint: usize,
    /// Its last sample's index.
    pub last_waypoint: usize,
    /// Its time-optimal duration before it was rounded up to whole samples (s).
    pub optimal_duration: f64,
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
}

/// A segment planned and timed, not yet sampled.
#[derive(Debug, Clone)]
enum Timed {
    Ptp {
        motion: Box<JointMove>,
        configuration: Configuration,
    },
    Lin {
        /// The line's request from the segment's start joints (sampled again at the
        /// timing's s).
        request: Box<LineRequest>,
        timing: Timing,
        /// The TCP's rates on the timing's grid.
        tcp: Vec<TcpRates>,
        configuration: Configuration,
    },
}

impl Timed {
    fn optimal_duration(&self) -> f64 {
        match self {
            Timed::Ptp { motion, .. } => motion.duration(),
            Timed::Lin { timing, .. } => timing.duration(),
        }
    }
}

/// A sequence whose segments are planned and timed: [`sample_sequence`] samples it.
#[derive(Debug, Clone)]
pub struct TimedSequence {
    segments: Vec<Timed>,
    limits: RateLimits,
    jerk: Option<Joints>,
    cartesian: CartesianLimits,
    sample_time: f64,
}

impl TimedSequence {
    /// How many samples it will have (LIN segments may stretch by a hair more, see
    /// [`sample_sequence`]).
    pub fn samples(&self) -> usize {
        1 + self
            .segments
            .iter()
            .map(|s| steps(s.optimal_duration(), self.sample_time))
            .sum::<usize>()
    }
}

/// Whole samples of `dt` that `duration` takes (rounded up: a segment ends on a sample, and is
/// never shorter than its optimum, whose limits it would then exceed).
fn steps(duration: f64, dt: f64) -> usize {
    (duration / dt).ceil() as usize
}

fn check(cancel: &AtomicBool) -> Result<(), SequenceError> {
    if cancel.load(Ordering::Relaxed) {
        Err(SequenceError::Cancelled)
    } else {
        Ok(())
    }
}

impl SequenceRequest {
    /// How many line waypoints' worth of memory [`time_sequence`] holds at most (a caller's
    /// bound for the first phase): one LIN's grid plan at a time, and every LIN's timing (4
    /// numbers a grid point, counted as a thirty-second of a waypoint).
    pub fn grid_waypoints(&self) -> usize {
        let lins = self
            .segments
            .iter()
            .filter(|s| matches!(s, Segment::Lin { .. }))
            .count();
        GRID + lins * GRID.div_ceil(32)
    }

    /// Check what the planner needs; the error names the member.
    pub fn validate(&self) -> Result<(), SequenceError> {
        let invalid = |what: &str, detail: String| {
            Err(SequenceError::Invalid {
                what: what.into(),
                detail,
            })
        };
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
        for (what, limits) in [
            ("limits/joint_velocity", self.limits.velocity),
            ("limits/joint_acceleration", self.limits.acceleration),
        ]
        .into_iter()
        .chain(self.jerk.map(|j| ("limits/joint_jerk", j)))
        {
            if let Some(j) = limits
                .iter()
                .position(|v| !(super::MIN_RATE..=super::MAX_RATE).contains(v))
            {
                return invalid(
                    &format!("{what}/{j}"),
                    format!(
                        "must be within [{:e}, {:e}], got {:?}",
                        super::MIN_RATE,
                        super::MAX_RATE,
                        limits[j]
                    ),
                );
            }
        }
        for (what, limit) in [
            ("limits/cartesian_velocity", self.cartesian.velocity),
            ("limits/cartesian_acceleration", self.cartesian.acceleration),
        ] {
            if let Some(v) = limit.filter(|v| !(super::MIN_RATE..=super::MAX_RATE).contains(v)) {
                return invalid(
                    what,
                    format!(
                        "must be within [{:e}, {:e}], got {v:?}",
                        super::MIN_RATE,
                        super::MAX_RATE,
                    ),
                );
            }
        }
        Ok(())
    }
}

/// Joints `q` given for `what`, checked against the robot's limits.
fn within_limits(robot: &Robot, q: &Joints, what: String) -> Result<(), SequenceError> {
    let outside = robot.limits().violations(q);
    if outside.is_empty() {
        Ok(())
    } else {
        Err(SequenceError::Invalid {
            what,
            detail: super::line::outside_limits(&outside),
        })
    }
}

/// Each joint of `goal` turned by whole turns to the value nearest `from` within `limits`:
/// the same pose, and the shortest way there that the limits allow (a joint with more than a
/// turn of range would otherwise go the long way round). A straight move between two
/// within-limits values stays within box limits.
fn nearest_turn(limits: &JointLimits, from: &Joints, goal: &Joints) -> Joints {
    std::array::from_fn(|j| {
        (-2..=2)
            .map(|k| goal[j] + f64::from(k) * TAU)
            .filter(|&v| limits.contains(j, v))
            .min_by(|a, b| (a - from[j]).abs().total_cmp(&(b - from[j]).abs()))
            .unwrap_or(goal[j])
    })
}

/// The robot's configuration at its joints `q`.
fn configuration_of(robot: &Robot, q: &Joints) -> Configuration {
    robot.configuration(Configuration::of(&robot.to_model_joints(q)))
}

/// A PTP goal's joints: given, or the within-limits IK solution of the pose nearest `from`.
fn ptp_goal(
    robot: &Robot,
    segment: usize,
    goal: &Target,
    configuration: Option<Configuration>,
    from: &Joints,
) -> Result<Joints, SequenceError> {
    let configs: Vec<Configuration> = match configuration {
        Some(c) => vec![c],
        None => Configuration::ALL.to_vec(),
    };
    match goal {
        Target::Joints(q) => {
            within_limits(robot, q, format!("segments/{segment}/goal/joints"))?;
            let c = configuration_of(robot, q);
            if configuration.is_some_and(|want| want != c) {
                return Err(SequenceError::Invalid {
                    what: format!("segments/{segment}/configuration"),
                    detail: format!("the goal joints are in configuration {c}"),
                });
            }
            Ok(*q)
        }
        Target::Pose(pose) => {
            let ik = robot.ik(pose).map_err(|e| SequenceError::GoalUnreachable {
                segment,
                reason: reason(&NoSolution::OutOfReach(e)),
            })?;
            let nearest = robot.nearest(&ik, from, &configs);
            match nearest.first() {
                Some(n) => Ok(n.joints),
                None => Err(SequenceError::GoalUnreachable {
                    segment,
                    reason: reason(&robot.no_solution_reason(&ik, &configs)),
                }),
            }
        }
    }
}

/// Why a pose has no joints, in words with the numbers.
fn reason(why: &NoSolution) -> String {
    match why {
        NoSolution::OutOfReach(o) => format!(
            "the wrist point is {:.6} m from the shoulder, the arm reaches {:.6} to {:.6} m",
            o.distance, o.inner, o.outer
        ),
        NoSolution::ElbowLimit {
            elbow_angle,
            lower,
            upper,
        } => format!(
            "it needs |q4| = {elbow_angle:.6} rad, outside joint 4's limits [{lower:.6}, {upper:.6}]"
        ),
        NoSolution::JointLimits => "no arm angle keeps every joint within its limits".to_string(),
        NoSolution::Constraints => {
            "no arm angle within the joint limits keeps the elbow constraints".to_string()
        }
    }
}

/// The line request of a LIN segment from `from` (the robot's joints, or None for a sequence
/// that starts at a pose) to `goal`, on the timing's grid.
fn line_request(
    robot: &Robot,
    from: Target,
    goal: &Target,
    constraints: &ElbowConstraints,
) -> LineRequest {
    let pose = |t: &Target| match t {
        Target::Pose(p) => *p,
        Target::Joints(q) => robot.tcp_pose(q),
    };
    let mut req = LineRequest::new(pose(&from), pose(goal));
    if let Target::Joints(q) = from {
        req.start_joints = Some(q);
    }
    if let Target::Joints(q) = goal {
        req.goal_joints = Some(*q);
    }
    // Under the linear law over 1 s, the waypoints' velocities and accelerations are the
    // joint path's dq/ds and d2q/ds2 themselves.
    req.time_law = TimeLaw::Linear;
    req.duration = Some(1.0);
    req.waypoints = GRID;
    req.elbow_constraints = constraints.clone();
    req
}

/// The path's rates on its waypoints (a plan under the linear law over 1 s).
fn grid(plan: &Plan) -> Vec<PathPoint> {
    plan.waypoints
        .iter()
        .map(|w| PathPoint {
            s: w.s,
            first: w.velocities,
            second: w.accelerations,
        })
        .collect()
}

/// The TCP's rates on a LIN's grid: its position is linear in the line's s (the grid's, see
/// [`super::LinePath`]), so |dp/ds| is the line's length and d2p/ds2 is 0.
fn tcp_rates(request: &LineRequest, grid: &[PathPoint]) -> Vec<TcpRates> {
    let length = (request.goal.position - request.start.position).norm();
    grid.iter()
        .map(|p| TcpRates {
            s: p.s,
            first: length,
            second: 0.0,
        })
        .collect()
}

/// Plan each segment of `req` on a grid and time it (the first phase).
pub fn time_sequence(
    robot: &Robot,
    req: &SequenceRequest,
    cancel: &AtomicBool,
) -> Result<TimedSequence, SequenceError> {
    req.validate()?;
    let mut at = req.start;
    if let Target::Joints(q) = &req.start {
        within_limits(robot, q, "start/joints".into())?;
    }
    let mut segments = Vec::with_capacity(req.segments.len());
    for (i, segment) in req.segments.iter().enumerate() {
        check(cancel)?;
        let (timed, end) = match *segment {
            Segment::Ptp {
                goal,
                configuration,
            } => {
                let from = match at {
                    Target::Joints(q) => q,
                    Target::Pose(p) => start_joints(robot, &p)?,
                };
                let goal = ptp_goal(robot, i, &goal, configuration, &from)?;
                let goal = nearest_turn(robot.limits(), &from, &goal);
                let motion = match &req.jerk {
                    Some(jerk) => JointMove::fastest_jerk_limited(from, goal, &req.limits, jerk),
                    None => JointMove::fastest(from, goal, &req.limits),
                };
                let motion =
                    motion.within_tcp_limits(|q| robot.tcp_pose(q).position, &req.cartesian);
                let timed = Timed::Ptp {
                    motion: Box::new(motion),
                    configuration: configuration_of(robot, &goal),
                };
                (timed, goal)
            }
            Segment::Lin { goal } => {
                let request = line_request(robot, at, &goal, &req.elbow_constraints);
                let plan = plan_robot(robot, &request, cancel).map_err(|e| located(i, e))?;
                // The grid is the line planner's (strictly increasing s): TOPP refuses only a
                // path that a joint's limits hold still, said of the segment.
                let grid = grid(&plan);
                let tcp = tcp_rates(&request, &grid);
                let path = TcpPath {
                    limits: req.cartesian,
                    rates: &tcp,
                };
                let path = req.cartesian.any().then_some(&path);
                let timing = match &req.jerk {
                    Some(jerk) => topp_jerk_limited(&grid, &req.limits, jerk, path),
                    None => topp_limited(&grid, &req.limits, path),
                }
                .map_err(|e| match e {
                    PlanError::Invalid { detail, .. } => SequenceError::Invalid {
                        what: format!("segments/{i}"),
                        detail,
                    },
                    e => located(i, e),
                })?;
                let end = plan.waypoints[plan.waypoints.len() - 1].joints;
                let mut request = request;
                // The second pass starts from the first's joints (a sequence that starts at a
                // pose takes the line planner's choice there).
                request.start_joints = Some(plan.waypoints[0].joints);
                let timed = Timed::Lin {
                    request: Box::new(request),
                    timing,
                    tcp,
                    configuration: plan.configuration,
                };
                (timed, end)
            }
        };
        segments.push(timed);
        at = Target::Joints(end);
    }
    let timed = TimedSequence {
        segments,
        limits: req.limits,
        jerk: req.jerk,
        cartesian: req.cartesian,
        sample_time: req.sample_time,
    };
    let samples = timed.samples();
    if samples > MAX_WAYPOINTS {
        return Err(SequenceError::TooManySamples {
            duration: (samples - 1) as f64 * req.sample_time,
            samples,
        });
    }
    Ok(timed)
}

/// A segment's line planner failure, located on the segment.
fn located(segment: usize, error: PlanError) -> SequenceError {
    match error {
        PlanError::Cancelled => SequenceError::Cancelled,
        error => SequenceError::Segment { segment, error },
    }
}

/// The joints a sequence that starts at a pose and moves in joint space starts from: those of
/// largest limit margin over every configuration.
fn start_joints(robot: &Robot, pose: &Pose) -> Result<Joints, SequenceError> {
    let unreachable = |reason: String| SequenceError::Invalid {
        what: "start".into(),
        detail: format!("no joints within the limits reach the start pose: {reason}"),
    };
    let ik = robot
        .ik(pose)
        .map_err(|e| unreachable(reason(&NoSolution::OutOfReach(e))))?;
    Configuration::ALL
        .iter()
        .filter_map(|&c| robot.best_solution(&ik, &robot.feasible_set(&ik, c)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(_, _, q)| q)
        .ok_or_else(|| unreachable(reason(&robot.no_solution_reason(&ik, &Configuration::ALL))))
}

/// One segment's samples after the first (at `dt`, `2 dt`, ..., its end).
struct Samples {
    waypoints: Vec<Waypoint>,
    max_position_error: f64,
    max_orientation_error: f64,
}

/// A PTP's samples over `steps` samples of `dt`: the move stretched to end on a sample.
fn ptp_samples(robot: &Robot, motion: &JointMove, steps: usize, dt: f64) -> Samples {
    let duration = steps as f64 * dt;
    let motion = motion.stretched(duration);
    let waypoints = (0..=steps)
        .map(|k| {
            let t = if k == steps { duration } else { k as f64 * dt };
            let state = motion.at(t);
            joint_waypoint(
                robot,
                &state.joints,
                state.velocities,
                state.accelerations,
                t,
                if steps == 0 { 1.0 } else { t / duration },
            )
        })
        .collect();
    Samples {
        waypoints,
        max_position_error: 0.0,
        max_orientation_error: 0.0,
    }
}

/// A waypoint at the robot's joints `q`: its TCP pose, arm angle and elbow from them.
fn joint_waypoint(
    robot: &Robot,
    q: &Joints,
    velocities: Joints,
    accelerations: Joints,
    t: f64,
    s: f64,
) -> Waypoint {
    let model = robot.to_model_joints(q);
    let fk = robot.forward(q).expect("planned joints are finite");
    Waypoint {
        index: 0,
        t,
        s,
        pose: fk.pose,
        // A stretched arm's elbow names no plane; its joint-4 axis does.
        arm_angle: fk
            .arm_angle
            .or_else(|| arm_plane_angle(robot.model(), &model))
            .unwrap_or(0.0),
        joints: *q,
        elbow: fk.points.elbow,
        velocities,
        accelerations,
    }
}

/// The limits a LIN's samples are checked against.
struct SampleLimits<'a> {
    rates: &'a RateLimits,
    jerk: Option<&'a Joints>,
    cartesian: &'a CartesianLimits,
    /// The TCP's rates on the line's grid.
    tcp: &'a [TcpRates],
}

/// A LIN's samples: the line planned again at the timing's s every `dt`, over `steps`
/// samples, stretched until no sample exceeds a limit (a jerk limit by the change of the
/// samples' accelerations over `dt`, the TCP's by its rates).
fn lin_samples(
    robot: &Robot,
    request: &LineRequest,
    timing: &Timing,
    limits: &SampleLimits,
    dt: f64,
    segment: usize,
    cancel: &AtomicBool,
) -> Result<Samples, SequenceError> {
    let optimal = timing.duration();
    let mut stretch = 1.0;
    for _ in 0..STRETCHES {
        let steps = steps(optimal * stretch, dt).max(1);
        let duration = steps as f64 * dt;
        // Time t of the stretched segment is time t / scale of the optimal timing.
        let scale = duration / optimal;
        let states: Vec<_> = (0..=steps)
            .map(|k| {
                timing.at(if k == steps {
                    optimal
                } else {
                    k as f64 * dt / scale
                })
            })
            .collect();
        let mut ss: Vec<f64> = states.iter().map(|p| p.s).collect();
        ss[0] = 0.0;
        ss[steps] = 1.0;
        if ss.windows(2).any(|w| w[1] <= w[0]) {
            return Err(SequenceError::Invalid {
                what: "sample_time".into(),
                detail: format!(
                    "segment {segment} is too short to sample at {dt} s apart in strictly increasing path parameters"
                ),
            });
        }
        let plan = plan_robot(robot, &request.clone().at_path_parameters(ss), cancel)
            .map_err(|e| located(segment, e))?;
        let mut excess: f64 = 0.0;
        let waypoints: Vec<Waypoint> = plan
            .waypoints
            .iter()
            .zip(&states)
            .enumerate()
            .map(|(k, (w, state))| {
                let state = PathState {
                    s: state.s,
                    speed: state.speed / scale,
                    acceleration: state.acceleration / (scale * scale),
                    jerk: state.jerk / (scale * scale * scale),
                };
                let (velocities, accelerations) =
                    state.joint_rates(&w.velocities, &w.accelerations);
                excess = excess.max(limits.rates.excess(&velocities, &accelerations));
                if limits.cartesian.any() {
                    let tcp = TcpRates::at(limits.tcp, state.s);
                    excess = excess.max(limits.cartesian.excess(&tcp, &state));
                }
                Waypoint {
                    t: if k == steps { duration } else { k as f64 * dt },
                    velocities,
                    accelerations,
                    ..w.clone()
                }
            })
            .collect();
        if let Some(jerk) = limits.jerk {
            excess = excess.max(jerk_excess(&waypoints, jerk, dt));
        }
        if excess <= 1.0 {
            return Ok(Samples {
                waypoints,
                max_position_error: plan.summary.max_position_error,
                max_orientation_error: plan.summary.max_orientation_error,
            });
        }
        check(cancel)?;
        stretch = scale * excess * (1.0 + STRETCH_SLACK);
    }
    Err(SequenceError::Invalid {
        what: format!("segments/{segment}"),
        detail: format!(
            "the line's samples exceed the joint limits after {STRETCHES} stretches: its joint path turns faster than its {GRID} grid points resolve"
        ),
    })
}

/// The largest |change of acceleration| over `dt` between consecutive `waypoints`, per joint.
fn max_jerks<'a>(waypoints: impl Iterator<Item = &'a Waypoint>, dt: f64) -> Joints {
    let mut most = [0.0f64; 7];
    let mut before: Option<&Waypoint> = None;
    for w in waypoints {
        if let Some(b) = before {
            for (j, m) in most.iter_mut().enumerate() {
                *m = m.max((w.accelerations[j] - b.accelerations[j]).abs() / dt);
            }
        }
        before = Some(w);
    }
    most
}

/// The cube root of the largest ratio of a joint's jerk between `waypoints` (the change of
/// acceleration over `dt`) to its limit: time stretched by it brings the jerks within.
fn jerk_excess(waypoints: &[Waypoint], jerk: &Joints, dt: f64) -> f64 {
    let most = max_jerks(waypoints.iter(), dt);
    (0..7)
        .map(|j| (most[j] / jerk[j]).cbrt())
        .fold(0.0, f64::max)
}

/// Sample a timed sequence every `sample_time` (the second phase): each segment's duration
/// rounded up to whole samples, a LIN's stretched further if a sample would exceed a limit.
pub fn sample_sequence(
    robot: &Robot,
    timed: &TimedSequence,
    cancel: &AtomicBool,
) -> Result<SequencePlan, SequenceError> {
    let dt = timed.sample_time;
    let mut waypoints: Vec<SequenceWaypoint> = Vec::with_capacity(timed.samples() + 16);
    let mut segments = Vec::with_capacity(timed.segments.len());
    let (mut position_error, mut orientation_error): (f64, f64) = (0.0, 0.0);
    let mut start_time = 0.0;
    let mut previous_end: Option<Joints> = None;
    for (i, segment) in timed.segments.iter().enumerate() {
        check(cancel)?;
        let samples = match segment {
            Timed::Ptp { motion, .. } => {
                let steps = steps(motion.duration(), dt);
                ptp_samples(robot, motion, steps, dt)
            }
            Timed::Lin {
                request,
                timing,
                tcp,
                ..
            } => {
                let mut request = LineRequest::clone(request);
                if let Some(q) = previous_end {
                    request.start_joints = Some(q);
                }
                if timing.duration() == 0.0 {
                    // A line that does not move: its one sample.
                    let q = request
                        .start_joints
                        .expect("time_sequence gives every LIN its start joints");
                    Samples {
                        waypoints: vec![joint_waypoint(robot, &q, [0.0; 7], [0.0; 7], 0.0, 1.0)],
                        max_position_error: 0.0,
                        max_orientation_error: 0.0,
                    }
                } else {
                    let limits = SampleLimits {
                        rates: &timed.limits,
                        jerk: timed.jerk.as_ref(),
                        cartesian: &timed.cartesian,
                        tcp,
                    };
                    lin_samples(robot, &request, timing, &limits, dt, i, cancel)?
                }
            }
        };
        position_error = position_error.max(samples.max_position_error);
        orientation_error = orientation_error.max(samples.max_orientation_error);
        let last = samples.waypoints.len() - 1;
        let end_time = start_time + samples.waypoints[last].t;
        previous_end = Some(samples.waypoints[last].joints);
        // A segment's first sample is the last one's stop: it is already there.
        let skip = usize::from(!waypoints.is_empty());
        let first_waypoint = waypoints.len().saturating_sub(skip);
        for w in samples.waypoints.into_iter().skip(skip) {
            let index = waypoints.len();
            waypoints.push(SequenceWaypoint {
                segment: i,
                waypoint: Waypoint {
                    index,
                    t: start_time + w.t,
                    ..w
                },
            });
        }
        let (kind, configuration) = match segment {
            Timed::Ptp { configuration, .. } => (SegmentKind::Ptp, *configuration),
            Timed::Lin { configuration, .. } => (SegmentKind::Lin, *configuration),
        };
        segments.push(SegmentSummary {
            kind,
            start_time,
            end_time,
            configuration,
            first_waypoint,
            last_waypoint: waypoints.len() - 1,
            optimal_duration: segment.optimal_duration(),
        });
        start_time = end_time;
    }
    let summary = summary(robot, &waypoints, position_error, orientation_error);
    let configuration = segments[segments.len() - 1].configuration;
    let max_joint_jerk = timed
        .jerk
        .map(|_| max_jerks(waypoints.iter().map(|w| &w.waypoint), dt));
    Ok(SequencePlan {
        duration: start_time,
        waypoints,
        segments,
        summary,
        configuration,
        max_joint_jerk,
    })
}

/// Plan `req` for `robot`: both phases at once.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use swivel::kinematics::{Robot, SrsRobot};
/// use swivel::planning::{RateLimits, Segment, SequenceRequest, Target, plan_sequence};
/// let robot = Robot::from(SrsRobot::LWA);
/// let start = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
/// let mut above = robot.tcp_pose(&start);
/// above.position.z += 0.1;
/// let req = SequenceRequest {
///     start: Target::Joints(start),
///     segments: vec![
///         Segment::Lin { goal: Target::Pose(above) },
///         Segment::Ptp { goal: Target::Joints(start), configuration: None },
///     ],
///     limits: RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] },
///     jerk: None,
///     cartesian: Default::default(),
///     sample_time: 0.004,
///     elbow_constraints: swivel::kinematics::ElbowConstraints::none(),
/// };
/// let plan = plan_sequence(&robot, &req, &AtomicBool::new(false)).unwrap();
/// assert_eq!(plan.waypoints[0].waypoint.joints, start);
/// assert_eq!(plan.waypoints.last().unwrap().waypoint.joints, start);
/// assert_eq!(plan.segments.len(), 2);
/// ```
pub fn plan_sequence(
    robot: &Robot,
    req: &SequenceRequest,
    cancel: &AtomicBool,
) -> Result<SequencePlan, SequenceError> {
    sample_sequence(robot, &time_sequence(robot, req, cancel)?, cancel)
}

/// The figures of merit over the samples.
fn summary(
    robot: &Robot,
    waypoints: &[SequenceWaypoint],
    max_position_error: f64,
    max_orientation_error: f64,
) -> Summary {
    let limits = robot.limits();
    let mut out = Summary {
        path_length: 0.0,
        rotation_angle: 0.0,
        max_position_error,
        max_orientation_error,
        max_joint_step: 0.0,
        max_arm_angle_step: 0.0,
        min_limit_margin: f64::INFINITY,
        min_singularity_measure: f64::INFINITY,
        max_joint_velocity: [0.0; 7],
        max_joint_acceleration: Some([0.0; 7]),
    };
    let mut max_acceleration = [0.0f64; 7];
    for (k, sw) in waypoints.iter().enumerate() {
        let w = &sw.waypoint;
        let q = &w.joints;
        if k > 0 {
            let before = &waypoints[k - 1].waypoint;
            out.path_length += (w.pose.position - before.pose.position).norm();
            out.rotation_angle +=
                rotation_angle(&(before.pose.rotation.transpose() * w.pose.rotation));
            for (a, b) in q.iter().zip(&before.joints) {
                out.max_joint_step = out.max_joint_step.max((a - b).abs());
            }
            out.max_arm_angle_step = out
                .max_arm_angle_step
                .max(wrap_to_circle(w.arm_angle - before.arm_angle).abs());
        }
        out.min_limit_margin = out.min_limit_margin.min(limits.min_margin(q));
        let model = robot.to_model_joints(q);
        out.min_singularity_measure = out
            .min_singularity_measure
            .min(singularity_measure(&model).min(model[3].sin().abs()));
        for (j, most) in max_acceleration.iter_mut().enumerate() {
            out.max_joint_velocity[j] = out.max_joint_velocity[j].max(w.velocities[j].abs());
            *most = most.max(w.accelerations[j].abs());
        }
    }
    out.max_joint_acceleration = Some(max_acceleration);
    // A joint at its limit to rounding is within it.
    if out.min_limit_margin > -LIMIT_TOLERANCE {
        out.min_limit_margin = out.min_limit_margin.max(0.0);
    }
    out
}
