//! Motion sequences: PTP (joint-space), LIN (straight-line) and CIRC (circular arc) segments
//! one after the other, sampled every `sample_time`. A run of LIN and CIRC segments joined by
//! blend radii is one [`Curve`] (blended inside the spheres about its corners), planned once
//! by the line planner (one configuration, its arm-angle continuity rules through the blends)
//! and timed once, time-optimally along it, by [`topp`]: it does not stop at a blend. A PTP is
//! a synchronised [`JointMove`]. A segment without a blend radius, or followed by a PTP, or
//! the last, stops at its goal.
//!
//! Planning runs in two phases: [`time_sequence`] plans each segment's path on a grid and
//! times it; [`lazy_sequence`] lays the timed paths out on their samples, which a
//! [`LazySequence`] builds as they are asked for (an answer is written out, or streamed, as
//! it is built, never held whole), or [`sample_sequence`] builds them all.

mod goals;
mod grid;
mod lazy;
mod sampling;
mod timing;
mod types;

use std::sync::atomic::AtomicBool;

use crate::kinematics::Robot;
pub use lazy::{LazySequence, lazy_sequence, sample_sequence};
pub use timing::{TimedSequence, time_sequence};
pub use types::{
    DEFAULT_SAMPLE_TIME, MAX_SAMPLE_TIME, MAX_SEGMENTS, MIN_SAMPLE_TIME, Segment, SegmentKind,
    SegmentSummary, SequenceError, SequencePlan, SequenceRequest, SequenceWaypoint, Target,
    TriedGoal,
};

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
///     stop_margin: Default::default(),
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
    Ok(lazy_sequence(robot, time_sequence(robot, req, cancel)?, cancel)?.into_plan())
}
