//! Straight-line Cartesian plans for SRS arms (the thesis' section 5.5): one configuration for
//! the whole path, an arm angle inside the feasible band at every waypoint, joints that never
//! jump, and a time law that slows down to respect joint speed limits. Uses
//! [`crate::kinematics`]; no web.
//!
//! - `limits`: the limits a plan keeps, a request's held to its robot's own ([`Limits`]).
//! - `trajectory`: what every plan shares: [`Waypoint`], [`Summary`], a joint path along
//!   waypoints, the singularity measure.
//! - `request`: what a plan is asked for ([`LineRequest`], strategies, policies) and its checks.
//! - `path`: the TCP's path: the line (linear position, slerp orientation) or a curve.
//! - `curve`: arcs and chains of lines and arcs joined by blends, by arc length.
//! - `time_law`: s(t), and how a line is timed ([`LineTiming`]).
//! - `sample`: the path sampled (the waypoints' solvers kept for short plans, made again for
//!   long ones), and the arm-plane transport that joins samples across the arm angle's own
//!   singularity.
//! - `band`: the planner's guarded limits, what is admissible (limits and elbow constraints, the
//!   one test every strategy asks), arcs of the band, and where a band closes.
//! - `search`: the continuous strategy's grid search over all 8 configurations.
//! - `strategies`: continuous, fraction, max-margin and fixed arm angles.
//! - `continuity`: the one check every plan passes: no joint jumps.
//! - `escape`: given joints by a shoulder or wrist singularity, tracked out of it by the seeded
//!   IK before the continuous strategy plans the rest.
//! - `ends`: whether a motion's start and goal are feasible (`start_infeasible`,
//!   `goal_infeasible`).
//! - `explain`: why no plan exists.
//! - `plan`: the plan's types (a [`LazyPlan`] builds its waypoints when asked for), its timing
//!   and figures of merit.
//! - `optimal`: a time-optimal line, planned and timed as a sequence of one LIN.
//! - `line`: the planner, on the DH model and the flange.
//! - `planner`: [`plan_robot`], the entry: a line on the line planner or a time-optimal one.
//! - `robot`: plans for a [`crate::kinematics::Robot`]: its TCP line in the world, its joints.
//! - `ptp`: synchronised point-to-point joint moves (trapezoids, or the jerk-limited double S).
//! - `sequence`: PTP and LIN segments in a row, timed time-optimally, sampled.
//! - `topp`: time-optimal timing of a joint path under velocity and acceleration limits (and
//!   the TCP's), and the jerk-limited timing.
//! - `smooth`: the smoothing of a time-optimal timing under jerk limits (a moving average).
//! - `error`: [`PlanError`].

mod band;
mod continuity;
mod curve;
mod ends;
mod error;
mod escape;
mod explain;
mod joint_path;
mod limits;
mod line;
mod optimal;
mod path;
mod plan;
mod planner;
mod ptp;
mod rates;
mod request;
mod robot;
mod sample;
mod search;
mod sequence;
mod smooth;
mod spline;
mod stop_margin;
mod strategies;
mod time_law;
mod topp;
mod trajectory;

pub use continuity::JUMP_TOLERANCE;
pub use curve::{ArcThrough, BlendSpan, CIRCLE_TOLERANCE, Curve, CurveError, Leg, Shape};
pub use error::{Infeasible, PlanError};
pub use limits::{
    CartesianLimits, Limits, LimitsRequest, MAX_RATE, MIN_RATE, RateLimits, Requested, Resolved,
    RobotRates,
};
pub use path::LinePath;
pub use plan::{LazyPlan, Plan, SEED_BYTES};
pub use planner::{plan_line, plan_robot, plan_robot_lazy};
pub use ptp::{JointMove, JointState};
pub use request::{
    ArmAngleStrategy, DurationPolicy, LineRequest, MAX_DURATION, MAX_WAYPOINTS, MIN_DURATION,
};
pub use sample::KEEP_SOLVERS;
pub use sequence::{
    DEFAULT_SAMPLE_TIME, LazySequence, MAX_SAMPLE_TIME, MAX_SEGMENTS, MIN_SAMPLE_TIME, Segment,
    SegmentKind, SegmentSummary, SequenceError, SequencePlan, SequenceRequest, SequenceWaypoint,
    Target, TimedSequence, TriedGoal, lazy_sequence, plan_sequence, sample_sequence, time_sequence,
};
pub use smooth::{smooth, topp_jerk_limited};
pub use stop_margin::{MAX_STOP_MARGIN_CONSTRAINTS, MAX_STOP_MARGIN_JOINTS, StopMargin};
pub use time_law::{LineTiming, TimeLaw};
pub use topp::{PathPoint, PathState, TcpPath, TcpRates, Timing, topp, topp_limited};
pub use trajectory::{Summary, Waypoint};
