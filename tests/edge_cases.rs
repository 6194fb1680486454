//! Named edge cases of inverse kinematics and the feasible set, each checked against forward
//! kinematics and dense sampling.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, Vector3};
use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, LinkLengths, NoSolution, Pose, Sign, SrsRobot,
    arm_angle, feasible_set, flange_pose, no_solution_reason, residual,
};

mod common;
use common::agrees_with_sampling;

fn check_all(robot: &SrsRobot, pose: &Pose) {
    let ik = ArmAngleIk::new(robot, pose).expect("reachable");
    for psi in [-PI, -2.0, -0.5, 0.0, 1.0, 2.5, PI] {
        for q in ik.solve_all(psi) {
            let (dp, dr) = residual(robot, pose, &q);
            assert!(dp < 1e-10 && dr < 1e-10, "psi {psi}: {dp:e} {dr:e}");
        }
    }
    for c in Configuration::ALL {
        let set = feasible_set(&ik, robot.limits(), c);
        agrees_with_sampling(&ik, robot.limits(), c, &set.intervals).unwrap();
    }
}

#[test]
fn wrist_on_the_base_axis_is_the_shoulder_singularity() {
    let robot = SrsRobot::LWA;
    // Tool pointing straight down, so the wrist is exactly above the flange.
    let down = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3).into_inner()
        * Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    let pose = Pose::new(down, Vector3::new(0.0, 0.0, 0.3 + 0.45 - 0.0824));
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    assert_eq!(ik.reference().wrist.xy().norm(), 0.0);
    check_all(&robot, &pose);
    // On the axis q1 follows the arm angle one for one (section 4.5.1).
    let c = Configuration::PPP;
    let d = ik.solve(0.7, c)[0] - ik.solve(0.2, c)[0];
    assert!(
        (swivel::kinematics::wrap_angle(d).abs() - 0.5).abs() < 1e-9,
        "{d}"
    );
}

#[test]
fn stretched_arm_at_the_reach_boundary() {
    let robot = SrsRobot::LWA;
    let q = [0.4, 0.9, -0.3, 0.0, 0.6, 1.0, -0.2];
    let pose = flange_pose(&robot, &q);
    assert_eq!(arm_angle(&robot, &q), None);
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    assert!(
        ik.reference().elbow_angle.abs() < 1e-7,
        "{}",
        ik.reference().elbow_angle
    );
    check_all(&robot, &pose);
    // Every arm angle puts the elbow at the same point on the shoulder-wrist line.
    assert!((ik.elbow(0.0) - ik.elbow(2.0)).norm() < 1e-7);
}

#[test]
fn wrist_exactly_at_the_outer_and_inner_reach() {
    let robot = SrsRobot::LWA;
    let up = Matrix3::identity();
    let outer = Pose::new(
        up,
        Vector3::new(0.651 / 2f64.sqrt(), 0.651 / 2f64.sqrt(), 0.3 + 0.0824),
    );
    check_all(&robot, &outer);
    let inner = Pose::new(up, Vector3::new(0.0, 0.005, 0.3 + 0.0824));
    let ik = ArmAngleIk::new(&robot, &inner).unwrap();
    assert!((ik.reference().elbow_angle - PI).abs() < 1e-6);
    // Folded beyond joint 4's limits: no feasible arm angle, and the reason says so.
    for c in Configuration::ALL {
        assert!(feasible_set(&ik, robot.limits(), c).intervals.is_empty());
    }
    assert!(matches!(
        no_solution_reason(&ik, robot.limits(), &Configuration::ALL),
        NoSolution::ElbowLimit { .. }
    ));
    // A hair beyond either is out of reach.
    let beyond = Pose::new(up, Vector3::new(0.0, 0.651 + 1e-9, 0.3 + 0.0824));
    assert!(ArmAngleIk::new(&robot, &beyond).is_err());
    let inside = Pose::new(up, Vector3::new(0.0, 0.005 - 1e-9, 0.3 + 0.0824));
    assert!(ArmAngleIk::new(&robot, &inside).is_err());
}

#[test]
fn joint_limits_of_exactly_pi() {
    let limits = JointLimits {
        lower: [-PI; 7],
        upper: [PI; 7],
    };
    let robot = SrsRobot::new(LinkLengths::LWA, limits).unwrap();
    let pose = flange_pose(&robot, &[0.3, 1.0, -2.0, 1.5, 2.8, -0.4, 3.0]);
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    for c in Configuration::ALL {
        assert!(
            feasible_set(&ik, robot.limits(), c).intervals.is_full(),
            "{c}"
        );
    }
    // One-sided: q1 in [-1, pi] and q5 in [-pi, 0.5]; the atan2 wrap at pi becomes a boundary.
    let mut limits = limits;
    limits.lower[0] = -1.0;
    limits.upper[4] = 0.5;
    let robot = SrsRobot::new(LinkLengths::LWA, limits).unwrap();
    check_all(&robot, &pose);
}

#[test]
fn joint_pinned_by_narrow_limits() {
    let mut limits = JointLimits::TABLE_5_1;
    limits.lower[2] = 0.2;
    limits.upper[2] = 0.2 + 1e-4;
    limits.lower[6] = -0.3;
    limits.upper[6] = 0.3;
    let robot = SrsRobot::new(LinkLengths::LWA, limits).unwrap();
    let pose = flange_pose(&robot, &[0.5, 0.8, 0.20005, 1.2, -0.7, 0.9, 0.1]);
    check_all(&robot, &pose);
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    let set = feasible_set(&ik, robot.limits(), Configuration::PPP);
    assert!(!set.intervals.is_empty());
    assert!(set.intervals.measure() < 1e-2, "{:?}", set.intervals);
}

#[test]
fn configuration_with_an_empty_set() {
    // Table 5.2 puts q6 in [50, 100] deg: no wrist-negative configuration is ever feasible.
    let robot = SrsRobot::LWA_TABLE_5_2;
    let pose = flange_pose(&robot, &[0.1, 0.7, 0.2, 1.4, 0.3, 1.2, 0.4]);
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    for c in Configuration::ALL {
        let set = feasible_set(&ik, robot.limits(), c);
        if c.wrist == Sign::Negative {
            assert!(set.intervals.is_empty(), "{c}");
            let j6 = &set.joints[5];
            assert!(j6.intervals.is_empty());
        }
    }
    let negative: Vec<Configuration> = Configuration::ALL
        .into_iter()
        .filter(|c| c.wrist == Sign::Negative)
        .collect();
    assert_eq!(
        no_solution_reason(&ik, robot.limits(), &negative),
        NoSolution::JointLimits
    );
    assert!(
        !feasible_set(&ik, robot.limits(), Configuration::PPP)
            .intervals
            .is_empty()
    );
}

#[test]
fn feasible_set_wraps_through_pi() {
    // At pose (5.2) q2 is smallest (9.03 deg) at psi = 0: with joint 2 limited to [0.2, 2.5]
    // rad the set is the arc around +-pi, which comes out as two pieces.
    let mut limits = JointLimits::TABLE_5_1;
    limits.lower[1] = 0.2;
    limits.upper[1] = 2.5;
    let robot = SrsRobot::new(LinkLengths::LWA, limits).unwrap();
    let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    let set = feasible_set(&ik, robot.limits(), Configuration::PPP);
    let v = set.intervals.intervals();
    assert!(v.len() >= 2, "{v:?}");
    assert_eq!(v[0].0, -PI);
    assert_eq!(v[v.len() - 1].1, PI);
    agrees_with_sampling(&ik, robot.limits(), Configuration::PPP, &set.intervals).unwrap();
    let arcs = set.intervals.arcs();
    assert!(arcs.iter().any(|&(lo, hi)| lo < PI && hi > PI));
}
