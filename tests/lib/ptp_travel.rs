//! A PTP to a pose goes to the goal joints of the smallest real travel from where it starts:
//! each joint moves along the real line between its two values (none passes +-pi), so a joint
//! from -2.449 to 2.21 travels 4.66 rad, not the 1.62 rad of a wrap-around distance. Checked
//! against a dense search over arm angles and configurations that measures the real travel
//! and checks each candidate by forward kinematics.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{Configuration, Joints, Pose, Robot, SrsRobot};
use swivel::planning::{RateLimits, Segment, SequenceRequest, StopMargin, Target, plan_sequence};

/// Evenly spaced arm angles of the dense search, per configuration.
const DENSE: usize = 20_000;
/// Samples within one dense step either side of the search's best.
const FINE: usize = 2_000;
/// The seeded search's exactness (rad).
const EXACT: f64 = 1e-6;
/// Largest position (m) and rotation (rad) residual of a candidate, by forward kinematics.
const RESIDUAL: f64 = 1e-9;

/// The user's start on the LWA.
const START: Joints = [-1.564, 0.18, -0.776, -1.965, 0.75, -2.449, -2.744];
/// The user's limits: 1.5 rad/s and 3 rad/s^2 on every joint.
const VELOCITY: f64 = 1.5;
const ACCELERATION: f64 = 3.0;

/// The README's pose P (thesis section 5.2).
fn pose_p() -> Pose {
    Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5))
}

/// The largest real joint travel, written here apart from the library's.
fn travel(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The smallest real travel from `from` over the solutions at `pose` that are `margin` inside
/// every joint limit and at the pose by forward kinematics, with its configuration.
fn searched(robot: &Robot, pose: &Pose, from: &Joints, margin: f64) -> (f64, Configuration) {
    let ik = robot.ik(pose).expect("P is reachable");
    let l = robot.limits();
    let at = |psi: f64, c: Configuration| {
        let q = robot.solve(&ik, psi, c);
        let inside = (0..7).all(|j| q[j] >= l.lower[j] + margin && q[j] <= l.upper[j] - margin);
        let (dp, dr) = robot.residual(pose, &q);
        (inside && dp < RESIDUAL && dr < RESIDUAL).then(|| travel(&q, from))
    };
    let step = 2.0 * PI / DENSE as f64;
    let mut best = (f64::INFINITY, Configuration::ALL[0]);
    for c in Configuration::ALL {
        let Some((psi, d)) = (0..DENSE)
            .map(|i| -PI + step * i as f64)
            .filter_map(|psi| at(psi, c).map(|d| (psi, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            continue;
        };
        let d = (0..=FINE)
            .filter_map(|i| at(psi - step + 2.0 * step * i as f64 / FINE as f64, c))
            .fold(d, f64::min);
        if d < best.0 {
            best = (d, c);
        }
    }
    best
}

/// The rest-to-rest time of a joint travelling `d` under `VELOCITY` and `ACCELERATION`:
/// a trapezoid, or a triangle when it never reaches the speed limit.
fn rest_to_rest(d: f64) -> f64 {
    if d >= VELOCITY * VELOCITY / ACCELERATION {
        d / VELOCITY + VELOCITY / ACCELERATION
    } else {
        2.0 * (d / ACCELERATION).sqrt()
    }
}

#[test]
fn a_ptp_to_a_pose_takes_the_goal_of_the_smallest_real_travel() {
    let robot = Robot::from(SrsRobot::LWA);
    let req = SequenceRequest::new(
        Target::Joints(START),
        vec![Segment::Ptp {
            goal: Target::Pose(pose_p()),
            configuration: None,
        }],
        RateLimits {
            velocity: [VELOCITY; 7],
            acceleration: [ACCELERATION; 7],
        },
    );
    let margin = StopMargin::default().joints;
    let (best, best_c) = searched(&robot, &pose_p(), &START, margin);
    let plan = plan_sequence(&robot, &req, &AtomicBool::new(false))
        .unwrap_or_else(|e| panic!("refused: {e}"));
    let goal = plan.waypoints.last().expect("samples").waypoint.joints;
    let (dp, dr) = robot.residual(&pose_p(), &goal);
    assert!(
        dp < RESIDUAL && dr < RESIDUAL,
        "goal off P: {dp} m, {dr} rad"
    );
    let d = travel(&goal, &START);
    assert!(
        d <= best + EXACT,
        "the PTP travels {d} rad in {}, the search found {best} rad in {best_c}",
        plan.configuration
    );
    // The wrap-around choice of old (--+, joint 6 from -2.449 to 2.21) is far longer.
    assert!(best < 2.0, "the search's best is {best} rad");
    assert_eq!(plan.configuration, best_c);
    // Synchronised joints take the time of the farthest one.
    let t = rest_to_rest(d);
    assert!(
        (plan.duration - t).abs() <= 2.0 * req.sample_time,
        "{} s for a largest travel of {d} rad ({t} s)",
        plan.duration
    );
}
