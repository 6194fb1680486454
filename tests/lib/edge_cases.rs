//! Named edge cases of inverse kinematics and the feasible set, each checked against forward
//! kinematics and dense sampling.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, Vector3};
use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, LinkLengths, NoSolution, Pose, Sign, SrsRobot,
    arm_angle, best_arm_angle, feasible_set, flange_pose, no_solution_reason, residual,
};

use crate::common;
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
    assert_eq!(ik.wrist().xy().norm(), 0.0);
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
    assert!(ik.elbow_angle().abs() < 1e-7, "{}", ik.elbow_angle());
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
    assert!((ik.elbow_angle() - PI).abs() < 1e-6);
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
    assert!(arcs.iter().any(|a| a.lo < PI && a.hi > PI));
}

/// The feasible set, `best_arm_angle` and the solver agree at one pose: every psi inside a
/// returned interval gives joints within the limits, every psi outside does not (dense
/// sampling away from the ends), and the best arm angle's joints are within them.
fn feasible_set_and_solver_agree(name: &str, robot: &SrsRobot, pose: &Pose) {
    let ik = ArmAngleIk::new(robot, pose).expect("reachable");
    let limits = robot.limits();
    for c in Configuration::ALL {
        let set = feasible_set(&ik, limits, c);
        agrees_with_sampling(&ik, limits, c, &set.intervals)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        if let Some((psi, margin)) = best_arm_angle(&ik, c, limits, &set.intervals) {
            let q = ik.solve(psi, c);
            assert!(
                (0..7).all(|j| limits.contains(j, q[j])),
                "{name} {c}: best arm angle {psi} gives {q:?} outside the limits"
            );
            assert!((limits.min_margin(&q) - margin).abs() < 1e-9, "{name} {c}");
        }
        for psi in [-PI, -1.0, 0.0, 1.0, PI] {
            let q = ik.solve(psi, c);
            assert!(
                q.iter().all(|x| *x > -PI && *x <= PI),
                "{name} {c} psi {psi}: {q:?}"
            );
            let within = (0..7).all(|j| limits.contains(j, q[j]));
            let near_edge = set
                .intervals
                .intervals()
                .iter()
                .any(|&(lo, hi)| (psi - lo).abs() < 1e-9 || (psi - hi).abs() < 1e-9);
            if !near_edge {
                assert_eq!(
                    within,
                    set.intervals.contains(psi),
                    "{name} {c} psi {psi}: {q:?}"
                );
            }
        }
    }
}

#[test]
fn stretched_folded_and_over_the_shoulder_poses_agree_with_the_solver() {
    let robot = SrsRobot::LWA;
    // Fully stretched along x with the tool along the arm: the wrist is singular at every psi.
    let along = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    let stretched = Pose::new(along, Vector3::new(0.7334, 0.0, 0.3));
    feasible_set_and_solver_agree("stretched", &robot, &stretched);
    // Stretched straight up over the base: the shoulder is singular at every psi too.
    let up = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.3 + 0.7334));
    feasible_set_and_solver_agree("stretched up", &robot, &up);
    // Folded as far as joint 4 allows (|q4| = 125 deg).
    let folded = flange_pose(
        &robot,
        &[0.3, 0.8, -0.4, 125f64.to_radians(), 0.5, 1.1, 0.2],
    );
    feasible_set_and_solver_agree("folded", &robot, &folded);
    // The wrist point on the base axis, and 1 mm off it.
    for off in [0.0, 1e-3] {
        let over = Pose::new(Matrix3::identity(), Vector3::new(off, 0.0, 0.8824));
        feasible_set_and_solver_agree("over the shoulder", &robot, &over);
    }
    // The README's pose P.
    let p = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
    feasible_set_and_solver_agree("pose P", &robot, &p);
}

#[test]
fn the_stretched_arm_feasible_set_matches_ik() {
    // The pose: +++ at psi = 1.0 and +-- at its best psi must say the same in both.
    let robot = SrsRobot::LWA;
    let along = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    let pose = Pose::new(along, Vector3::new(0.7334, 0.0, 0.3));
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    let limits = robot.limits();
    let within = |q: &[f64; 7]| (0..7).all(|j| limits.contains(j, q[j]));
    let ppp = feasible_set(&ik, limits, Configuration::PPP);
    assert_eq!(
        ppp.intervals.contains(1.0),
        within(&ik.solve(1.0, Configuration::PPP))
    );
    let pmm = Configuration::new(Sign::Positive, Sign::Negative, Sign::Negative);
    let set = feasible_set(&ik, limits, pmm);
    if let Some((psi, _)) = best_arm_angle(&ik, pmm, limits, &set.intervals) {
        assert!(within(&ik.solve(psi, pmm)), "best {psi}");
    }
}

#[test]
fn best_arm_angle_ties_are_broken_by_the_joints_that_depend_on_psi() {
    // README pose P, +++: q4 (which no psi changes) caps the margin, so every psi ties on it;
    // the best arm angle is the one that keeps the psi-dependent joints farthest from theirs.
    let robot = SrsRobot::LWA;
    let limits = robot.limits();
    let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    let c = Configuration::PPP;
    let set = feasible_set(&ik, limits, c);
    let (best, margin) = best_arm_angle(&ik, c, limits, &set.intervals).unwrap();
    let dependent = |psi: f64| {
        let q = ik.solve(psi, c);
        (0..7)
            .filter(|&j| j != 3)
            .map(|j| limits.margin(j, q[j]))
            .fold(f64::INFINITY, f64::min)
    };
    let q4_margin = limits.margin(3, ik.solve(0.0, c)[3]);
    assert!((margin - q4_margin.min(dependent(best))).abs() < 1e-9);
    for i in 0..=3600 {
        let psi = -PI + 2.0 * PI * i as f64 / 3600.0;
        if set.intervals.contains(psi) {
            assert!(
                dependent(psi) <= dependent(best) + 1e-7,
                "psi {psi} beats {best}"
            );
        }
    }
    assert!(dependent(best) > 0.9, "{}", dependent(best));
}

#[test]
fn joints_come_out_in_the_half_open_interval() {
    // README pose P at psi 0 in +--: q5 is pi, not -pi.
    let robot = SrsRobot::LWA;
    let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
    let ik = ArmAngleIk::new(&robot, &pose).unwrap();
    for psi in [0.0, -PI, PI, 1e-17, -1e-17] {
        for q in ik.solve_all(psi) {
            assert!(q.iter().all(|x| *x > -PI && *x <= PI), "psi {psi}: {q:?}");
        }
    }
}
