//! Motion sequences: PTP (joint-space), LIN (straight-line) and CIRC (circular arc) segments
//! one after the other, sampled every `sample_time`. A run of LIN and CIRC segments joined by
//! blend radii is one [`Curve`] (blended inside the spheres about its corners), planned once
//! by the line planner (one configuration, its arm-angle continuity rules through the blends)
//! and timed once, time-optimally along it, by [`topp`]: it does not stop at a blend. A PTP is
//! a synchronised [`JointMove`]. A segment without a blend radius, or followed by a PTP, or
//! the last, stops at its goal.
//!
//! Planning runs in two phases, so that a caller can bound the memory of the second by the
//! sample count the first finds: [`time_sequence`] plans each segment's path on a grid and
//! times it; [`sample_sequence`] samples the timed paths.

use std::f64::consts::TAU;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use thiserror::Error;

use super::curve::{ArcThrough, Curve, CurveError, Leg, Shape};
use super::error::PlanError;
use super::joint_path::first_block;
use super::limits::LimitsRequest;
use super::plan::{LazyPlan, Plan};
use super::ptp::JointMove;
use super::request::{ArmAngleStrategy, LineRequest, MAX_WAYPOINTS};
use super::robot::plan_in_robot;
use super::time_law::TimeLaw;
use super::topp::{
    CartesianLimits, PathPoint, RateLimits, TcpPath, TcpRates, Timing, topp_jerk_limited,
    topp_limited,
};
use super::trajectory::{Summary, Waypoint, singularity_measure};
use crate::kinematics::{
    Configuration, ElbowConstraints, JointLimits, Joints, LIMIT_TOLERANCE, NoSolution, Pose, Robot,
    arm_plane_angle, rotation_angle, wrap_to_circle,
};

/// Grid points of a LIN segment's timing. The continuous strategy's arm angle is a spline
/// through its 49 knots whose second derivative swings with the knots' spacing (1/48 of the
/// line), and d2q/ds2 with it; 12 grid points a swing keep the samples between grid points
/// within the limits to a few 1e-3 (the samples' stretch takes up the rest: STRETCH_SLACKS),
/// where 101 points, half a swing apart, missed its peaks by 30 %. Over the sequence tests the
/// samples' first excess was at most 0.8 % (90th percentile 0.4 %) with 601 points, 0.7 %
/// (0.05 %) with 1001 at 1.7 times the cost.
const GRID: usize = 601;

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
const STRETCH_SLACKS: [f64; 4] = [1e-4, 1e-3, 5e-3, 2e-2];

/// How many times a LIN segment's samples are taken (stretched after the first) before it
/// gives up: once more than there are slacks.
const STRETCHES: usize = STRETCH_SLACKS.len() + 1;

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
    fn blend_radius(&self) -> Option<f64> {
        match *self {
            Segment::Ptp { .. } => None,
            Segment::Lin { blend_radius, .. } | Segment::Circ { blend_radius, .. } => blend_radius,
        }
    }

    /// Whether the TCP follows a Cartesian path on it (LIN or CIRC).
    fn is_cartesian(&self) -> bool {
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
        "segment {segment}: the PTP's joint-space path meets elbow constraint {constraint} at t = {t:.6} s (clearance {clearance:.6} m): plan it as LIN segments, or via a PTP goal clear of it"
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
    /// Whether a partial plan (`allow_partial`) stops before the segment that fails with this:
    /// a failure to plan it, not a request that is invalid, too long or cancelled.
    fn stops_a_partial_plan(&self) -> bool {
        match self {
            SequenceError::GoalUnreachable { .. } | SequenceError::PtpBlocked { .. } => true,
            SequenceError::Segment { error, .. } => !matches!(error, PlanError::Invalid { .. }),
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
}

/// A segment planned and timed, not yet sampled.
#[derive(Debug, Clone)]
enum Timed {
    /// A joint move: a PTP, or a LIN that does not move (it stays where it is).
    Ptp {
        motion: Box<JointMove>,
        configuration: Configuration,
        kind: SegmentKind,
    },
    /// A LIN, a CIRC, or a blended run of them.
    Path(Box<TimedPath>),
}

/// A LIN's (or CIRC's, or blended run's) path planned on a grid and timed.
#[derive(Debug, Clone)]
struct TimedPath {
    /// Its line request (from the segment's start joints): the TCP path, which the samples'
    /// poses are measured against.
    request: LineRequest,
    /// The planned joint path on the timing's grid, interpolated at the samples' s.
    path: JointGrid,
    timing: Timing,
    /// The TCP's rates on the timing's grid, under the TCP's limits (else empty).
    tcp: Vec<TcpRates>,
    configuration: Configuration,
    /// The segments the path runs through: one, or a run joined by blends (for a partial
    /// path, those it reaches).
    legs: Vec<LegSpan>,
    /// The s it ends at: 1, or less for a partial path.
    reach: f64,
}

/// A joint path on a grid of s: the joints, dq/ds and d2q/ds2 at each point (the line
/// planner's plan under the linear law over 1 s), interpolated between them by the quintic
/// Hermite polynomial that matches all three at both ends of each interval: C2 in s, and off
/// the joint path by at most h^6 max|q^(6)| / 46080 (6! 4^3; h = 1/600: far below 1e-9 rad).
#[derive(Debug, Clone)]
struct JointGrid {
    rates: Vec<PathPoint>,
    joints: Vec<Joints>,
}

/// A joint path's value and its first two derivatives in s at one s.
struct JointPoint {
    joints: Joints,
    first: Joints,
    second: Joints,
}

impl JointGrid {
    fn new(plan: &Plan) -> Self {
        JointGrid {
            rates: grid(plan),
            joints: plan.waypoints.iter().map(|w| w.joints).collect(),
        }
    }

    /// The path at s (clamped to the grid; its points exactly there).
    fn at(&self, s: f64) -> JointPoint {
        let n = self.rates.len();
        let i = self.rates.partition_point(|p| p.s <= s).clamp(1, n - 1) - 1;
        let (a, b) = (&self.rates[i], &self.rates[i + 1]);
        let h = b.s - a.s;
        let t = ((s - a.s) / h).clamp(0.0, 1.0);
        let (q0, q1) = (&self.joints[i], &self.joints[i + 1]);
        let mut out = JointPoint {
            joints: [0.0; 7],
            first: [0.0; 7],
            second: [0.0; 7],
        };
        for j in 0..7 {
            let (v0, v1) = (h * a.first[j], h * b.first[j]);
            let (a0, a1) = (h * h * a.second[j], h * h * b.second[j]);
            let d = q1[j] - q0[j];
            let c = [
                q0[j],
                v0,
                0.5 * a0,
                10.0 * d - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                -15.0 * d + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                6.0 * d - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
            ];
            out.joints[j] = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
            out.first[j] = (c[1]
                + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5]))))
                / h;
            out.second[j] =
                (2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]))) / (h * h);
        }
        if t == 0.0 {
            out.joints = *q0;
        } else if t == 1.0 {
            out.joints = *q1;
        }
        out
    }
}

/// One segment of a timed path: its index, kind, where it ends in the path's s, and the blend
/// it ends with (its radius, and where it starts in s).
#[derive(Debug, Clone, Copy)]
struct LegSpan {
    segment: usize,
    kind: SegmentKind,
    end: f64,
    blend: Option<(f64, f64)>,
}

impl Timed {
    fn optimal_duration(&self) -> f64 {
        match self {
            Timed::Ptp { motion, .. } => motion.duration(),
            Timed::Path(p) => p.timing.duration(),
        }
    }
}

/// A sequence whose segments are planned and timed: [`sample_sequence`] samples it.
#[derive(Debug, Clone)]
pub struct TimedSequence {
    segments: Vec<Timed>,
    /// How far it goes, and why it stops short ([`SequencePlan::fraction`] and `failure`).
    fraction: f64,
    failure: Option<SequenceError>,
    limits: RateLimits,
    jerk: Option<Joints>,
    cartesian: CartesianLimits,
    sample_time: f64,
    /// The number of samples after the first of a sequence of one path sampled evenly over
    /// its duration (a time-optimal line's waypoints), instead of every `sample_time`.
    steps: Option<usize>,
}

impl TimedSequence {
    /// This sequence of one LIN (or CIRC, or blended run) sampled at `waypoints` (at least 2)
    /// evenly spaced times over its duration, rather than every `sample_time`.
    pub(crate) fn evenly(self, waypoints: usize) -> Self {
        TimedSequence {
            steps: Some(waypoints.max(2) - 1),
            ..self
        }
    }

    /// Its time-optimal duration (s): the sum of its segments' optima.
    pub(crate) fn optimal_duration(&self) -> f64 {
        self.segments.iter().map(Timed::optimal_duration).sum()
    }

    /// How many line waypoints' worth of memory it holds: every path's joint grid and timing,
    /// counted as in [`SequenceRequest::grid_waypoints`]; [`sample_sequence`] holds it besides
    /// its samples.
    pub fn held_waypoints(&self) -> usize {
        let paths = self
            .segments
            .iter()
            .filter(|s| matches!(s, Timed::Path(_)))
            .count();
        paths * (GRID + GRID.div_ceil(32))
    }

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
    /// bound for the first phase): one path's grid plan at a time, and every path's timing (4
    /// numbers a grid point, counted as a thirty-second of a waypoint) and joint grid (22
    /// numbers a point against a waypoint's 40, counted as a whole one). A blended run of LIN
    /// and CIRC segments has one grid, so counting each of its segments is a bound.
    pub fn grid_waypoints(&self) -> usize {
        let paths = self.segments.iter().filter(|s| s.is_cartesian()).count();
        GRID + paths * (GRID + GRID.div_ceil(32))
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

/// A PTP goal's joints: given, or for a pose the within-limits IK solution nearest `from`
/// (in `configuration` if given), at the arm angle `strategy` chooses in that configuration.
fn ptp_goal(
    robot: &Robot,
    segment: usize,
    goal: &Target,
    configuration: Option<Configuration>,
    from: &Joints,
    req: &SequenceRequest,
) -> Result<Joints, SequenceError> {
    let strategy = req.arm_angle;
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
            let unreachable = |reason: String| SequenceError::GoalUnreachable { segment, reason };
            let ik = robot
                .ik(pose)
                .map_err(|e| unreachable(reason(&NoSolution::OutOfReach(e))))?;
            // The goal keeps the elbow constraints (those in the robot's base frame, where
            // its inverse kinematics are).
            let constraints = robot.constraints_in_base(&req.elbow_constraints);
            let allowed = constraints.at(&ik);
            let nearest = robot.nearest_within(&ik, from, &configs, allowed.intervals());
            let Some(n) = nearest.first() else {
                let why = if constraints.is_empty() {
                    reason(&robot.no_solution_reason(&ik, &configs))
                } else {
                    reason(&robot.no_solution_reason_within(&ik, &configs, &allowed))
                };
                return Err(unreachable(why));
            };
            if let ArmAngleStrategy::Continuous { .. } = strategy {
                return Ok(n.joints);
            }
            let q = chosen(robot, &ik, n.configuration, strategy).map_err(unreachable)?;
            let psi = robot.arm_state(&q).arm_angle;
            if let Some(psi) = psi.filter(|psi| !allowed.intervals().contains(*psi)) {
                return Err(unreachable(format!(
                    "the arm angle {psi} rad the strategy names is outside the elbow constraints' set {:?}",
                    allowed.intervals().intervals()
                )));
            }
            Ok(q)
        }
    }
}

/// The joints at the arm angle `strategy` names in configuration `c`'s feasible set at the
/// pose of `ik`: the largest margin's for `MaxMargin` (and `Continuous`), `psi` for
/// `Fixed(psi)`, lo + f (hi - lo) of the lowest feasible arc for `Fraction(f)` (the thesis'
/// eq. 5.4, as the line planner starts it). Why not, in words, if that arm angle is not
/// feasible.
fn chosen(
    robot: &Robot,
    ik: &crate::kinematics::ArmAngleIk,
    c: Configuration,
    strategy: ArmAngleStrategy,
) -> Result<Joints, String> {
    let set = robot.feasible_set(ik, c);
    let psi = match strategy {
        ArmAngleStrategy::Fixed(psi) | ArmAngleStrategy::Continuous { start: Some(psi) } => {
            if !set.intervals.contains(psi) {
                return Err(format!(
                    "the arm angle {psi} rad is outside configuration {c}'s feasible set {:?}",
                    set.intervals.intervals()
                ));
            }
            psi
        }
        ArmAngleStrategy::Fraction(f) => {
            let lowest = set
                .intervals
                .arcs()
                .into_iter()
                .min_by(|a, b| a.lo.total_cmp(&b.lo))
                .ok_or_else(|| reason(&robot.no_solution_reason(ik, &[c])))?;
            wrap_to_circle(lowest.at(f))
        }
        ArmAngleStrategy::MaxMargin | ArmAngleStrategy::Continuous { start: None } => {
            return robot
                .best_solution(ik, &set)
                .map(|(_, _, q)| q)
                .ok_or_else(|| reason(&robot.no_solution_reason(ik, &[c])));
        }
    };
    Ok(robot.solve(ik, psi, c))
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

/// The TCP pose of a target.
fn pose_of(robot: &Robot, target: &Target) -> Pose {
    match target {
        Target::Pose(p) => *p,
        Target::Joints(q) => robot.tcp_pose(q),
    }
}

/// The line request of a LIN segment (or a run of LIN and CIRC segments along `curve`) from
/// `from` (the robot's joints, or a pose for a sequence that starts at one) to `goal`, on the
/// timing's grid.
fn line_request(
    robot: &Robot,
    from: Target,
    goal: &Target,
    curve: Option<Curve>,
    constraints: &ElbowConstraints,
) -> LineRequest {
    let mut req = LineRequest::new(pose_of(robot, &from), pose_of(robot, goal));
    if let Target::Joints(q) = from {
        req.start_joints = Some(q);
    }
    if let Target::Joints(q) = goal {
        req.goal_joints = Some(*q);
    }
    req.curve = curve.map(Arc::new);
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

/// The last segment of the run of LIN and CIRC segments from `first`: a segment with a blend
/// radius runs on into the next if that is a LIN or a CIRC.
fn run_end(segments: &[Segment], first: usize) -> usize {
    let mut last = first;
    while last + 1 < segments.len()
        && segments[last].blend_radius().is_some()
        && segments[last + 1].is_cartesian()
    {
        last += 1;
    }
    last
}

/// The run of segments `first..=last` (LIN and CIRC) from `from` as one curve, and its legs;
/// None for a lone LIN, which is the line planner's straight line.
fn run_curve(
    robot: &Robot,
    from: &Target,
    segments: &[Segment],
    first: usize,
    last: usize,
) -> Result<(Option<Curve>, Vec<LegSpan>), SequenceError> {
    let legs: Vec<Leg> = (first..=last)
        .map(|i| {
            let blend_radius = segments[i].blend_radius().filter(|_| i < last);
            match segments[i] {
                Segment::Circ { goal, through, .. } => Leg {
                    goal,
                    shape: Shape::Arc(through),
                    blend_radius,
                },
                Segment::Lin { goal, .. } => Leg {
                    goal: pose_of(robot, &goal),
                    shape: Shape::Line,
                    blend_radius,
                },
                Segment::Ptp { .. } => unreachable!("a run holds LIN and CIRC segments only"),
            }
        })
        .collect();
    let kind = |i: usize| match segments[i] {
        Segment::Circ { .. } => SegmentKind::Circ,
        _ => SegmentKind::Lin,
    };
    if first == last && kind(first) == SegmentKind::Lin {
        let leg = LegSpan {
            segment: first,
            kind: SegmentKind::Lin,
            end: 1.0,
            blend: None,
        };
        return Ok((None, vec![leg]));
    }
    let curve = Curve::chain(pose_of(robot, from), &legs)
        .map_err(|e| SequenceError::Curve(e.offset(first)))?;
    let spans = (first..=last)
        .map(|i| LegSpan {
            segment: i,
            kind: kind(i),
            end: curve.leg_ends()[i - first],
            blend: curve.blends().get(i - first).map(|b| (b.radius, b.start)),
        })
        .collect();
    Ok((Some(curve), spans))
}

/// Step (in s) of the central differences of the TCP path in [`tcp_rates`]: the path is
/// analytic in s, so the differences' truncation (~h^2 |p'''|) and rounding (~1e-16 / h^2 of
/// the position's scale) are both ~1e-8 of the rates.
const TCP_STEP: f64 = 1e-4;

/// The TCP's rates on a path's grid: |dp/ds| and |d2p/ds2| of the TCP path itself (the line,
/// arc or blended curve the request's `path()` follows), by central differences of it (at the
/// ends, at TCP_STEP inside them).
fn tcp_rates(request: &LineRequest, grid: &[PathPoint]) -> Vec<TcpRates> {
    let path = request.path();
    let h = TCP_STEP;
    grid.iter()
        .map(|g| {
            let s = g.s.clamp(h, 1.0 - h);
            let (before, here, after) = (
                path.tcp(s - h).position,
                path.tcp(s).position,
                path.tcp(s + h).position,
            );
            TcpRates {
                s: g.s,
                first: ((after - before) / (2.0 * h)).norm(),
                second: ((after - 2.0 * here + before) / (h * h)).norm(),
            }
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
    match req.start {
        Target::Joints(q) => within_limits(robot, &q, "start/joints".into())?,
        // The line planner chooses a first LIN's start itself only for this strategy; every
        // other starts from the strategy's joints, as a first PTP does.
        Target::Pose(_) if req.arm_angle == ArmAngleStrategy::Continuous { start: None } => {}
        Target::Pose(p) => at = Target::Joints(start_joints(robot, &p, req.arm_angle)?),
    }
    let n = req.segments.len();
    let mut segments = Vec::with_capacity(n);
    let (mut fraction, mut failure) = (1.0, None);
    let mut i = 0;
    while i < n {
        check(cancel)?;
        let step = match req.segments[i] {
            Segment::Ptp {
                goal,
                configuration,
            } => time_ptp(robot, req, i, &at, &goal, configuration, cancel),
            Segment::Lin { .. } | Segment::Circ { .. } => time_run(robot, req, i, at, cancel),
        };
        match step {
            Ok(step) => {
                segments.push(step.timed);
                if let Some((reached, why)) = step.stop {
                    (fraction, failure) = (reached, Some(why));
                    break;
                }
                at = Target::Joints(step.end);
                i = step.last + 1;
            }
            // What is planned up to segment i stops at rest at its end: the plan goes there.
            Err(e) if req.allow_partial && i > 0 && e.stops_a_partial_plan() => {
                (fraction, failure) = (i as f64 / n as f64, Some(e));
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let timed = TimedSequence {
        segments,
        fraction,
        failure,
        limits: req.limits,
        jerk: req.jerk,
        cartesian: req.cartesian,
        sample_time: req.sample_time,
        steps: None,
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

/// A segment, or a run of them, timed: where it ends, its last segment, and for a partial plan
/// (with `allow_partial`) the plan's fraction and failure: the sequence stops there.
struct Step {
    timed: Timed,
    end: Joints,
    last: usize,
    stop: Option<(f64, SequenceError)>,
}

/// Time PTP segment `i` of `req` from `at` to `goal`.
fn time_ptp(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: &Target,
    goal: &Target,
    configuration: Option<Configuration>,
    cancel: &AtomicBool,
) -> Result<Step, SequenceError> {
    let from = match *at {
        Target::Joints(q) => q,
        Target::Pose(p) => start_joints(robot, &p, req.arm_angle)?,
    };
    let goal = ptp_goal(robot, i, goal, configuration, &from, req)?;
    let goal = nearest_turn(robot.limits(), &from, &goal);
    let motion = match &req.jerk {
        Some(jerk) => JointMove::fastest_jerk_limited(from, goal, &req.limits, jerk),
        None => JointMove::fastest(from, goal, &req.limits),
    };
    let motion = motion.within_tcp_limits(|q| robot.tcp_pose(q).position, &req.cartesian);
    let constraints = &req.elbow_constraints;
    if let Some(b) = first_block(robot, constraints, &motion, &req.limits.velocity, cancel) {
        return Err(SequenceError::PtpBlocked {
            segment: i,
            t: b.t,
            constraint: b.constraint,
            clearance: b.clearance,
            joints: b.joints,
        });
    }
    check(cancel)?;
    Ok(Step {
        timed: Timed::Ptp {
            motion: Box::new(motion),
            configuration: configuration_of(robot, &goal),
            kind: SegmentKind::Ptp,
        },
        end: goal,
        last: i,
        stop: None,
    })
}

/// Distance (m, and rad) below which a LIN's goal pose is where the robot's TCP is.
const SAME_POSE: f64 = 1e-9;

/// The joints `at`, if `segment` is a LIN whose goal is where they are: the same joints, or
/// their TCP pose to SAME_POSE.
fn still(robot: &Robot, at: &Target, segment: &Segment) -> Option<Joints> {
    let (Target::Joints(q), Segment::Lin { goal, .. }) = (at, segment) else {
        return None;
    };
    let here = match goal {
        Target::Joints(g) => g == q,
        Target::Pose(p) => {
            let (dp, dr) = robot.tcp_pose(q).distance(p);
            dp < SAME_POSE && dr < SAME_POSE
        }
    };
    here.then_some(*q)
}

/// Plan and time the run of LIN and CIRC segments of `req` from segment `i`, starting at `at`:
/// under `allow_partial`, as far as the line planner gets along it.
fn time_run(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: Target,
    cancel: &AtomicBool,
) -> Result<Step, SequenceError> {
    let last = run_end(&req.segments, i);
    if let Some(q) = still(robot, &at, &req.segments[i]).filter(|_| last == i) {
        // A lone LIN to where the robot is: it stays there, as a PTP to its joints would
        // (the line planner would be free to swing the elbow about a TCP that stays still).
        return Ok(Step {
            timed: Timed::Ptp {
                motion: Box::new(JointMove::fastest(q, q, &req.limits)),
                configuration: configuration_of(robot, &q),
                kind: SegmentKind::Lin,
            },
            end: q,
            last: i,
            stop: None,
        });
    }
    let (curve, mut legs) = run_curve(robot, &at, &req.segments, i, last)?;
    let goal = match req.segments[last] {
        Segment::Lin { goal, .. } => goal,
        Segment::Circ { goal, .. } => Target::Pose(goal),
        Segment::Ptp { .. } => unreachable!("a run ends with a LIN or a CIRC"),
    };
    let mut request = line_request(robot, at, &goal, curve, &req.elbow_constraints);
    request.allow_partial = req.allow_partial;
    let plan = plan_in_robot(robot, &request, cancel)
        .map(LazyPlan::into_plan)
        .map_err(|e| located_on(&legs, e))?;
    let reach = plan.fraction;
    let stop = plan.failure.clone().map(|why| {
        let why = located_on(&legs, why);
        // The plan stops at rest in the leg it reaches (inside its blend, if it gets that far:
        // the blend stays in its summary), and the legs after it are not reached.
        let reached = leg_index(&legs, reach);
        legs.truncate(reached + 1);
        let leg_start = reached.checked_sub(1).map_or(0.0, |k| legs[k].end);
        let leg = &mut legs[reached];
        if leg.blend.is_some_and(|(_, start)| reach <= start) {
            leg.blend = None;
        }
        let along = ((reach - leg_start) / (leg.end - leg_start)).clamp(0.0, 1.0);
        (
            (leg.segment as f64 + along) / req.segments.len() as f64,
            why,
        )
    });
    // The grid is the line planner's (strictly increasing s): TOPP refuses only a path that a
    // joint's limits hold still, said of the segment.
    let path = JointGrid::new(&plan);
    // The TCP's rates are only needed under its limits.
    let tcp = if req.cartesian.any() {
        tcp_rates(&request, &path.rates)
    } else {
        Vec::new()
    };
    let tcp_path = TcpPath {
        limits: req.cartesian,
        rates: &tcp,
    };
    let tcp_path = req.cartesian.any().then_some(&tcp_path);
    let timing = match &req.jerk {
        Some(jerk) => topp_jerk_limited(&path.rates, &req.limits, jerk, tcp_path),
        None => topp_limited(&path.rates, &req.limits, tcp_path),
    }
    .map_err(|e| match e {
        PlanError::Invalid { detail, .. } => SequenceError::Invalid {
            what: format!("segments/{i}"),
            detail,
        },
        e => located_on(&legs, e),
    })?;
    let end = plan.waypoints[plan.waypoints.len() - 1].joints;
    let timed = Timed::Path(Box::new(TimedPath {
        request,
        path,
        timing,
        tcp,
        configuration: plan.configuration,
        legs,
        reach,
    }));
    Ok(Step {
        timed,
        end,
        last,
        stop,
    })
}

/// The segment of `legs` (a timed path's) at its s: the first that ends at or after it.
fn leg_at(legs: &[LegSpan], s: f64) -> usize {
    legs[leg_index(legs, s)].segment
}

/// The index in `legs` of the leg at s: the first that ends at or after it (else the last).
fn leg_index(legs: &[LegSpan], s: f64) -> usize {
    legs.iter()
        .position(|l| s <= l.end)
        .unwrap_or(legs.len() - 1)
}

/// A path's line planner failure, located on the segment where it happens (its first if the
/// failure has no place on the path).
fn located_on(legs: &[LegSpan], error: PlanError) -> SequenceError {
    let segment = error
        .location_s()
        .map_or(legs[0].segment, |s| leg_at(legs, s));
    located(segment, error)
}

/// A segment's line planner failure, located on the segment.
fn located(segment: usize, error: PlanError) -> SequenceError {
    match error {
        PlanError::Cancelled => SequenceError::Cancelled,
        error => SequenceError::Segment { segment, error },
    }
}

/// The joints a sequence that starts at a pose starts from, where the line planner does not
/// choose them: in the configuration whose joints at the strategy's arm angle have the largest
/// limit margin (for `Continuous` without a start and `MaxMargin`: the largest margin of all).
fn start_joints(
    robot: &Robot,
    pose: &Pose,
    strategy: ArmAngleStrategy,
) -> Result<Joints, SequenceError> {
    let unreachable = |reason: String| SequenceError::Invalid {
        what: "start".into(),
        detail: format!("no joints within the limits reach the start pose: {reason}"),
    };
    let ik = robot
        .ik(pose)
        .map_err(|e| unreachable(reason(&NoSolution::OutOfReach(e))))?;
    let mut why = None;
    let limits = robot.limits();
    Configuration::ALL
        .iter()
        .filter_map(|&c| match chosen(robot, &ik, c, strategy) {
            Ok(q) => Some(q),
            Err(e) => {
                why.get_or_insert(e);
                None
            }
        })
        .max_by(|a, b| limits.min_margin(a).total_cmp(&limits.min_margin(b)))
        .ok_or_else(|| {
            unreachable(match strategy {
                ArmAngleStrategy::Fixed(_) | ArmAngleStrategy::Continuous { start: Some(_) } => {
                    format!(
                        "no configuration's feasible set holds the arm angle ({})",
                        why.unwrap_or_default()
                    )
                }
                _ => reason(&robot.no_solution_reason(&ik, &Configuration::ALL)),
            })
        })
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
    let fk = robot.arm_state(q);
    Waypoint {
        index: 0,
        t,
        s,
        pose: fk.pose,
        // A stretched arm's elbow names no plane; its joint-4 axis does.
        arm_angle: fk
            .arm_angle
            .or_else(|| arm_plane_angle(robot.model(), &robot.to_model_joints(q)))
            .unwrap_or(0.0),
        joints: *q,
        elbow: fk.points.elbow,
        velocities,
        accelerations,
    }
}

/// The limits a path's samples are checked against.
struct SampleLimits<'a> {
    rates: &'a RateLimits,
    jerk: Option<&'a Joints>,
    cartesian: &'a CartesianLimits,
    /// The TCP's rates on the path's grid.
    tcp: &'a [TcpRates],
}

/// A LIN's (or a blended run's) samples: its grid's joint path at the timing's s every `dt`,
/// over whole samples (or, with `fixed`, at that many steps over its duration), stretched
/// until no sample exceeds a limit (a jerk limit by the change of the samples' accelerations
/// over `dt`, the TCP's by its rates) and no chord between two samples exceeds a joint's
/// speed limit (what a controller interpolating the samples runs at).
fn path_samples(
    robot: &Robot,
    timed: &TimedPath,
    limits: &SampleLimits,
    dt: f64,
    fixed: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Samples, SequenceError> {
    let TimedPath {
        request,
        path,
        timing,
        legs,
        ..
    } = timed;
    let segment = legs[0].segment;
    let optimal = timing.duration();
    let tcp_path = request.path();
    let mut stretch = 1.0;
    let mut last_excess = 1.0;
    for attempt in 0..STRETCHES {
        check(cancel)?;
        let (steps, dt) = match fixed {
            Some(n) => (n, optimal * stretch / n as f64),
            None => (steps(optimal * stretch, dt).max(1), dt),
        };
        let duration = steps as f64 * dt;
        // Time t of the stretched segment is time t / scale of the optimal timing.
        let scale = duration / optimal;
        let mut excess: f64 = 0.0;
        let (mut position_error, mut orientation_error): (f64, f64) = (0.0, 0.0);
        let mut waypoints: Vec<Waypoint> = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let t = if k == steps { duration } else { k as f64 * dt };
            let state = timing.at(if k == steps { optimal } else { t / scale });
            let s = match k {
                0 => 0.0,
                _ if k == steps => timed.reach,
                _ => state.s,
            };
            if k > 0 && s <= waypoints[k - 1].s {
                return Err(SequenceError::Invalid {
                    what: "sample_time".into(),
                    detail: format!(
                        "segment {segment} is too short to sample at {dt} s apart in strictly increasing path parameters"
                    ),
                });
            }
            let state = super::topp::PathState {
                s,
                speed: state.speed / scale,
                acceleration: state.acceleration / (scale * scale),
                jerk: state.jerk / (scale * scale * scale),
            };
            let here = path.at(s);
            let (velocities, accelerations) = state.joint_rates(&here.first, &here.second);
            excess = excess.max(limits.rates.excess(&velocities, &accelerations));
            if limits.cartesian.any() {
                let tcp = TcpRates::at(limits.tcp, state.s);
                excess = excess.max(limits.cartesian.excess(&tcp, &state));
            }
            if let Some(before) = waypoints.last() {
                excess = excess.max(limits.rates.chord_excess(&before.joints, &here.joints, dt));
            }
            let w = joint_waypoint(robot, &here.joints, velocities, accelerations, t, s);
            let (dp, dr) = w.pose.distance(&tcp_path.tcp(s));
            position_error = position_error.max(dp);
            orientation_error = orientation_error.max(dr);
            waypoints.push(w);
        }
        if let Some(jerk) = limits.jerk {
            excess = excess.max(jerk_excess(&waypoints, jerk, dt));
        }
        if excess <= 1.0 {
            return Ok(Samples {
                waypoints,
                max_position_error: position_error,
                max_orientation_error: orientation_error,
            });
        }
        last_excess = excess;
        let Some(slack) = STRETCH_SLACKS.get(attempt) else {
            break;
        };
        stretch = scale * excess * (1.0 + slack);
    }
    Err(SequenceError::Invalid {
        what: format!("segments/{segment}"),
        detail: format!(
            "the line's samples exceed a joint, jerk or TCP limit (by {:.4} %) after {} stretches: its joint path turns faster than its {GRID} grid points resolve",
            100.0 * (last_excess - 1.0),
            STRETCH_SLACKS.len()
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
    for segment in &timed.segments {
        check(cancel)?;
        let samples = match segment {
            Timed::Ptp { motion, .. } => {
                let steps = steps(motion.duration(), dt);
                ptp_samples(robot, motion, steps, dt)
            }
            Timed::Path(p) => {
                if p.timing.duration() == 0.0 {
                    // A line that does not move: its one sample.
                    let q = p.path.joints[0];
                    Samples {
                        waypoints: vec![joint_waypoint(
                            robot, &q, [0.0; 7], [0.0; 7], 0.0, p.reach,
                        )],
                        max_position_error: 0.0,
                        max_orientation_error: 0.0,
                    }
                } else {
                    let limits = SampleLimits {
                        rates: &timed.limits,
                        jerk: timed.jerk.as_ref(),
                        cartesian: &timed.cartesian,
                        tcp: &p.tcp,
                    };
                    path_samples(robot, p, &limits, dt, timed.steps, cancel)?
                }
            }
        };
        position_error = position_error.max(samples.max_position_error);
        orientation_error = orientation_error.max(samples.max_orientation_error);
        let last = samples.waypoints.len() - 1;
        let end_time = start_time + samples.waypoints[last].t;
        let (legs, configuration) = match segment {
            Timed::Ptp {
                configuration,
                kind,
                ..
            } => (
                vec![LegSpan {
                    segment: segments.len(),
                    kind: *kind,
                    end: 1.0,
                    blend: None,
                }],
                *configuration,
            ),
            Timed::Path(p) => (p.legs.clone(), p.configuration),
        };
        // A segment's first sample is the last one's last: it is already there.
        let skip = usize::from(!waypoints.is_empty());
        let sampled = samples.waypoints[last].t;
        let optimal = segment.optimal_duration();
        let mut first_waypoint = waypoints.len().saturating_sub(skip);
        let mut leg_start = start_time;
        let mut blend_start: Option<f64> = None;
        let mut legs = legs.iter().peekable();
        let mut close = |leg: &LegSpan,
                         waypoints: &[SequenceWaypoint],
                         blend_start: Option<f64>| {
            let last_waypoint = waypoints.len() - 1;
            let end = waypoints[last_waypoint].waypoint.t;
            segments.push(SegmentSummary {
                kind: leg.kind,
                start_time: leg_start,
                end_time: end,
                configuration,
                first_waypoint,
                last_waypoint,
                // A run's optimum shared out in proportion to its segments' sampled times.
                optimal_duration: if sampled > 0.0 && (leg.end < 1.0 || leg_start > start_time) {
                    optimal * (end - leg_start) / sampled
                } else {
                    optimal
                },
                blend: leg.blend.map(|(radius, _)| Blend {
                    radius,
                    start_time: blend_start.unwrap_or(end),
                }),
            });
            first_waypoint = last_waypoint;
            leg_start = end;
        };
        for (k, w) in samples.waypoints.into_iter().enumerate() {
            let mut leg = *legs.peek().expect("a path has a leg");
            // A PTP's s is its normalised time, and a lone segment has nothing to split.
            while legs.len() > 1 && w.s > leg.end {
                close(leg, &waypoints, blend_start.take());
                legs.next();
                leg = *legs.peek().expect("a leg before the last");
            }
            if let Some((_, from)) = leg.blend {
                if blend_start.is_none() && w.s >= from {
                    blend_start = Some(start_time + w.t);
                }
            }
            if k >= skip {
                let index = waypoints.len();
                waypoints.push(SequenceWaypoint {
                    segment: leg.segment,
                    waypoint: Waypoint {
                        index,
                        t: start_time + w.t,
                        ..w
                    },
                });
            }
        }
        for leg in legs {
            close(leg, &waypoints, blend_start.take());
        }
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
        fraction: timed.fraction,
        failure: timed.failure.clone(),
    })
}

/// Plan `req` for `robot`: both phases at once.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use swivel::kinematics::{Robot, SrsRobot};
/// use swivel::planning::{
///     ArmAngleStrategy, RateLimits, Segment, SequenceRequest, Target, plan_sequence,
/// };
/// let robot = Robot::from(SrsRobot::LWA);
/// let start = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
/// let mut above = robot.tcp_pose(&start);
/// above.position.z += 0.1;
/// let req = SequenceRequest {
///     start: Target::Joints(start),
///     segments: vec![
///         Segment::Lin { goal: Target::Pose(above), blend_radius: None },
///         Segment::Ptp { goal: Target::Joints(start), configuration: None },
///     ],
///     limits: RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] },
///     jerk: None,
///     cartesian: Default::default(),
///     sample_time: 0.004,
///     elbow_constraints: swivel::kinematics::ElbowConstraints::none(),
///     arm_angle: ArmAngleStrategy::default(),
///     allow_partial: false,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// q_j(s) = sin(3 s + j) and its derivatives, on `n` grid points.
    fn sine_grid(n: usize) -> JointGrid {
        let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        JointGrid {
            rates: s
                .iter()
                .map(|&s| PathPoint {
                    s,
                    first: std::array::from_fn(|j| 3.0 * (3.0 * s + j as f64).cos()),
                    second: std::array::from_fn(|j| -9.0 * (3.0 * s + j as f64).sin()),
                })
                .collect(),
            joints: s
                .iter()
                .map(|&s| std::array::from_fn(|j| (3.0 * s + j as f64).sin()))
                .collect(),
        }
    }

    #[test]
    fn the_joint_grid_interpolates_its_path_to_sixth_order() {
        // Between grid points h = 0.1 apart the quintic Hermite is off by at most
        // h^6 max|q^(6)| / 46080 (1.6e-8 here), its derivatives by about one and two orders of
        // h less; ten times finer, the value's error falls by about 1e6 (not a step's 1e1).
        let error = |n: usize| {
            let grid = sine_grid(n);
            let mut worst = [0.0f64; 3];
            for k in 0..=997 {
                let s = k as f64 / 997.0;
                let p = grid.at(s);
                for j in 0..7 {
                    let x = 3.0 * s + j as f64;
                    worst[0] = worst[0].max((p.joints[j] - x.sin()).abs());
                    worst[1] = worst[1].max((p.first[j] - 3.0 * x.cos()).abs());
                    worst[2] = worst[2].max((p.second[j] + 9.0 * x.sin()).abs());
                }
            }
            worst
        };
        let (coarse, fine) = (error(11), error(101));
        assert!(
            coarse[0] < 2e-8 && coarse[1] < 1e-6 && coarse[2] < 1e-4,
            "{coarse:?}"
        );
        assert!(fine[0] < coarse[0] * 1e-4, "{fine:?} against {coarse:?}");
        // The grid's own joints exactly at its points.
        let grid = sine_grid(11);
        for (point, q) in grid.rates.iter().zip(&grid.joints) {
            assert_eq!(grid.at(point.s).joints, *q);
        }
    }
}
