//! A partial LIN (`allow_partial`, a line that leaves the arm's reach part way) is timed on a
//! grid as fine as a whole one's, finest where it stops: its samples stay on the line up to
//! there, next to the stretched arm where the joint path turns fastest, and keep every limit.

use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use swivel::kinematics::{Pose, Robot, SrsRobot};
use swivel::planning::{RateLimits, Segment, SequencePlan, SequenceRequest, Target, plan_sequence};

use crate::common;
use common::lwa_sequence::{ACCELERATION, HOME, VELOCITY};

const LIMITS: RateLimits = RateLimits {
    velocity: VELOCITY,
    acceleration: ACCELERATION,
};

const DT: f64 = 0.004;

/// From HOME: a LIN down 0.12 m, then one 2 m along `direction` (a unit vector), which
/// leaves the LWA's reach part way.
fn out_of_reach(direction: Vector3<f64>) -> SequenceRequest {
    let home = Robot::from(SrsRobot::LWA).tcp_pose(&HOME);
    let at = |offset: Vector3<f64>| {
        Target::Pose(Pose::new(
            home.rotation,
            home.position + Vector3::new(0.0, 0.0, -0.12) + offset,
        ))
    };
    let mut req = SequenceRequest::new(
        Target::Joints(HOME),
        vec![
            Segment::Lin {
                goal: at(Vector3::zeros()),
                blend_radius: None,
            },
            Segment::Lin {
                goal: at(2.0 * direction),
                blend_radius: None,
            },
        ],
        LIMITS,
    );
    req.allow_partial = true;
    req.sample_time = DT;
    req
}

/// The largest distance (m) of the second LIN's samples from its line (through `from` along
/// `direction`), and how far along it they go (m).
fn off_the_line(plan: &SequencePlan, from: Vector3<f64>, direction: Vector3<f64>) -> (f64, f64) {
    let (mut off, mut farthest) = (0.0f64, 0.0f64);
    for sw in plan.waypoints.iter().filter(|w| w.segment == 1) {
        let d = sw.waypoint.pose.position - from;
        let along = d.dot(&direction);
        off = off.max((d - direction * along).norm());
        farthest = farthest.max(along);
    }
    (off, farthest)
}

#[test]
fn a_partial_lins_samples_stay_on_its_line_up_to_the_stretched_arm() {
    let robot = Robot::from(SrsRobot::LWA);
    let from = robot.tcp_pose(&HOME).position + Vector3::new(0.0, 0.0, -0.12);
    // Along -y the arm stretches at about a quarter of the line. Timed on the whole line's grid
    // up to there (147 of its 601 points) its samples were up to 8.5e-5 m off the line (the
    // summary's position error 1.0e-4 m; along x 2.2e-5 m, along x + y 1.7e-4 m).
    for direction in [
        -Vector3::y(),
        Vector3::x(),
        Vector3::new(1.0, 1.0, 0.0).normalize(),
    ] {
        let plan =
            plan_sequence(&robot, &out_of_reach(direction), &AtomicBool::new(false)).unwrap();
        assert!(plan.failure.is_some(), "{direction:?}");
        // One segment of two whole, and a part of the second.
        let along = 2.0 * plan.fraction - 1.0;
        assert!(along > 0.02 && along < 0.5, "{direction:?}: {along}");
        let (off, farthest) = off_the_line(&plan, from, direction);
        assert!(
            off < 1e-6 && plan.summary.max_position_error < 1e-6,
            "{direction:?}: off the line by {off:e}, {:?}",
            plan.summary
        );
        // It goes as far as it reaches, and stops there at rest within every limit.
        assert!((farthest - 2.0 * along).abs() < 1e-6, "{farthest} {along}");
        common::assert_sequence_within_limits(&plan, &LIMITS, DT);
        let last = &plan.waypoints[plan.waypoints.len() - 1].waypoint;
        assert!(last.velocities.iter().all(|v| v.abs() < 1e-9), "{last:?}");
    }
}
