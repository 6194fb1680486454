//! A PTP arrives where what follows can go on (issue 23 point 2): a PTP to a pose that names no
//! configuration chooses the goal's configuration so that the Cartesian run after it plans.

use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{Configuration, ElbowConstraints, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArcThrough, ArmAngleStrategy, RateLimits, Segment, SequenceError, SequenceRequest, Target,
    plan_sequence,
};

fn down(x: f64, y: f64, z: f64) -> Pose {
    Pose::new(
        Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        Vector3::new(x, y, z),
    )
}

/// The sequence on the LWA from [0, 0.4, 0, 1.6, 0, 1.1, 0], tool down: PTP to
/// (0.45, -0.25, 0.35), LIN down 0.2 m, LIN up blended 0.05 m into a CIRC through
/// (0.55, 0, 0.45) to (0.45, 0.25, 0.35) blended into a LIN down; the PTP's configuration
/// `configuration` (None: the planner's choice).
fn request(configuration: Option<Configuration>) -> SequenceRequest {
    let seg = |goal: Pose, blend: Option<f64>| Segment::Lin {
        goal: Target::Pose(goal),
        blend_radius: blend,
    };
    SequenceRequest {
        start: Target::Joints([0.0, 0.4, 0.0, 1.6, 0.0, 1.1, 0.0]),
        segments: vec![
            Segment::Ptp {
                goal: Target::Pose(down(0.45, -0.25, 0.35)),
                configuration,
            },
            seg(down(0.45, -0.25, 0.15), None),
            seg(down(0.45, -0.25, 0.35), Some(0.05)),
            Segment::Circ {
                goal: down(0.45, 0.25, 0.35),
                through: ArcThrough::Interim(Vector3::new(0.55, 0.0, 0.45)),
                blend_radius: Some(0.05),
            },
            seg(down(0.45, 0.25, 0.15), None),
        ],
        limits: RateLimits {
            velocity: [1.0; 7],
            acceleration: [2.0; 7],
        },
        jerk: None,
        cartesian: Default::default(),
        sample_time: 0.004,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: Default::default(),
    }
}

#[test]
fn a_ptp_arrives_in_a_configuration_the_run_after_it_plans_in() {
    let robot = Robot::from(SrsRobot::LWA);
    let cancel = AtomicBool::new(false);
    // Some configuration of the PTP's goal cannot go on: the run after it is refused there
    // (the issue's +++, the nearest to the start), so the choice matters.
    let refused: Vec<Configuration> = Configuration::ALL
        .into_iter()
        .filter(|&c| {
            matches!(
                plan_sequence(&robot, &request(Some(c)), &cancel),
                Err(SequenceError::Segment { .. })
            )
        })
        .collect();
    assert!(!refused.is_empty(), "every configuration goes on");
    let plan =
        plan_sequence(&robot, &request(None), &cancel).unwrap_or_else(|e| panic!("refused: {e}"));
    let chosen = plan.waypoints[plan
        .waypoints
        .iter()
        .position(|w| w.segment == 1)
        .expect("the LIN after the PTP")]
    .waypoint
    .joints;
    let chosen = Configuration::of(&chosen);
    assert!(
        !refused.contains(&chosen),
        "the PTP arrives in {chosen}, where the run after it is refused"
    );
    // And the PTP arrives exactly where the run starts, at rest: the plan is whole.
    assert_eq!(plan.fraction, 1.0);
    assert_eq!(plan.segments.len(), 5);
}
