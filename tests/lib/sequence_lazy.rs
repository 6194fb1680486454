//! A sequence built as it is asked for ([`swivel::planning::LazySequence`], library): its
//! samples streamed in order with what is sent given back are those of the whole plan, its
//! times are theirs, and its figures of merit, folded as the samples are built, are those the
//! samples themselves give.

use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ElbowConstraints, Pose, Robot, SrsRobot, rotation_angle};
use swivel::planning::{
    ArmAngleStrategy, RateLimits, Segment, SequencePlan, SequenceRequest, Target, lazy_sequence,
    time_sequence,
};

/// A LIN blended into a LIN, a PTP, a LIN that does not move and a LIN back, jerk-limited,
/// every 2 ms.
fn request() -> SequenceRequest {
    let at = |x: f64, y: f64, z: f64| Pose::new(Matrix3::identity(), Vector3::new(x, y, z));
    SequenceRequest {
        start: Target::Pose(at(0.2, -0.6, 0.3)),
        segments: vec![
            Segment::Lin {
                goal: Target::Pose(at(-0.2, -0.6, 0.3)),
                blend_radius: Some(0.05),
            },
            Segment::Lin {
                goal: Target::Pose(at(-0.2, -0.4, 0.3)),
                blend_radius: None,
            },
            Segment::Ptp {
                goal: Target::Pose(at(0.1, -0.5, 0.4)),
                configuration: None,
            },
            Segment::Lin {
                goal: Target::Pose(at(0.1, -0.5, 0.4)),
                blend_radius: None,
            },
            Segment::Lin {
                goal: Target::Pose(at(0.2, -0.6, 0.3)),
                blend_radius: None,
            },
        ],
        limits: RateLimits {
            velocity: [1.0; 7],
            acceleration: [2.0; 7],
        },
        jerk: Some([20.0; 7]),
        cartesian: Default::default(),
        sample_time: 0.002,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: Default::default(),
    }
}

fn whole(robot: &Robot) -> SequencePlan {
    let cancel = AtomicBool::new(false);
    let timed = time_sequence(robot, &request(), &cancel).unwrap();
    lazy_sequence(robot, timed, &cancel).unwrap().into_plan()
}

#[test]
fn a_streamed_sequence_is_the_whole_plan_and_gives_its_paths_back() {
    let robot = Robot::from(SrsRobot::LWA);
    let cancel = AtomicBool::new(false);
    let plan = whole(&robot);
    let timed = time_sequence(&robot, &request(), &cancel).unwrap();
    let mut lazy = lazy_sequence(&robot, timed, &cancel).unwrap();
    assert_eq!(lazy.len(), plan.waypoints.len());
    assert!(lazy.len() > 1000, "{} samples", lazy.len());
    assert_eq!(lazy.head().duration, plan.duration);
    assert_eq!(lazy.head().segments, plan.segments);
    let held = lazy.held_waypoints();
    // Three paths: the blended run, the still LIN's has none, the last LIN.
    assert!(held > 0);
    // Sent a chunk at a time, what is sent given back before the next chunk is built.
    for from in (0..lazy.len()).step_by(500) {
        lazy.release_before(from);
        for k in from..(from + 500).min(lazy.len()) {
            let t = lazy.t(k);
            let w = lazy.waypoint(k);
            assert_eq!(w, plan.waypoints[k], "sample {k}");
            assert_eq!(t, w.waypoint.t, "sample {k}'s time");
        }
    }
    assert!(lazy.held_waypoints() < held);
    lazy.release_before(lazy.len());
    assert_eq!(lazy.held_waypoints(), 0);
    let (summary, jerk) = lazy.summary();
    assert_eq!(summary, plan.summary);
    assert_eq!(jerk, plan.max_joint_jerk);
}

#[test]
fn a_sequences_summary_asked_first_is_the_one_its_samples_give() {
    let robot = Robot::from(SrsRobot::LWA);
    let cancel = AtomicBool::new(false);
    let plan = whole(&robot);
    let timed = time_sequence(&robot, &request(), &cancel).unwrap();
    let mut lazy = lazy_sequence(&robot, timed, &cancel).unwrap();
    // Asked before any sample is built, the summary builds them.
    let (summary, jerk) = lazy.summary();
    assert_eq!(summary, plan.summary);
    assert_eq!(jerk, plan.max_joint_jerk);
    // The figures again, from the samples alone.
    let w: Vec<_> = plan.waypoints.iter().map(|w| &w.waypoint).collect();
    let mut length = 0.0;
    let mut rotation = 0.0;
    let mut travel = [0.0f64; 7];
    let mut jerks = [0.0f64; 7];
    for pair in w.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        length += (b.pose.position - a.pose.position).norm();
        rotation += rotation_angle(&(a.pose.rotation.transpose() * b.pose.rotation));
        for j in 0..7 {
            travel[j] += (b.joints[j] - a.joints[j]).abs();
            jerks[j] = jerks[j].max((b.accelerations[j] - a.accelerations[j]).abs() / 0.002);
        }
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
    assert!(close(summary.path_length, length), "{summary:?}");
    assert!(close(summary.rotation_angle, rotation), "{summary:?}");
    let speeds: [f64; 7] =
        std::array::from_fn(|j| w.iter().map(|w| w.velocities[j].abs()).fold(0.0, f64::max));
    let accelerations: [f64; 7] = std::array::from_fn(|j| {
        w.iter()
            .map(|w| w.accelerations[j].abs())
            .fold(0.0, f64::max)
    });
    let margin = w
        .iter()
        .map(|w| robot.limits().min_margin(&w.joints))
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    for j in 0..7 {
        assert!(close(summary.joint_travel[j], travel[j]), "joint {j}");
        assert_eq!(summary.max_joint_velocity[j], speeds[j], "joint {j}");
        assert_eq!(
            summary.max_joint_acceleration.unwrap()[j],
            accelerations[j],
            "joint {j}"
        );
        assert!(close(jerk.unwrap()[j], jerks[j]), "joint {j}");
        // Within the limits it was planned under.
        assert!(speeds[j] <= 1.0 + 1e-9 && jerks[j] <= 20.0 * (1.0 + 1e-9));
    }
    assert!(close(summary.min_limit_margin, margin));
    // The samples lie on the planned path: the TCP within the planner's tolerance.
    assert!(summary.max_position_error < 1e-6, "{summary:?}");
}
