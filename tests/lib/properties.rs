//! Seeded property tests of the kinematics: inverse of forward, forward of inverse, and the
//! feasible sets against dense sampling.

use std::f64::consts::PI;

use crate::common;
use crate::ik_seeded::{rotation, searched};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

use common::{agrees_with_sampling, within};
use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, Joints, Pose, Robot, SrsRobot, arm_angle,
    feasible_intervals_all, feasible_set, feasible_sets_all, flange_pose, joint_distance, residual,
    wrap_angle,
};

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5_717E1),
        failure_persistence: None,
        ..Config::default()
    }
}

fn joints_within(limits: JointLimits) -> impl Strategy<Value = Joints> {
    let ranges: Vec<_> = (0..7).map(|j| limits.lower[j]..=limits.upper[j]).collect();
    ranges.prop_map(|v| std::array::from_fn(|j| v[j]))
}

/// Poses of random joint vectors (always reachable) and poses drawn in a box around the arm.
fn pose() -> impl Strategy<Value = Pose> {
    prop_oneof![
        joints_within(JointLimits::TABLE_5_1).prop_map(|q| flange_pose(&SrsRobot::LWA, &q)),
        (rotation(), -0.8..0.8f64, -0.8..0.8f64, -0.5..1.1f64)
            .prop_map(|(r, x, y, z)| Pose::new(r, Vector3::new(x, y, z))),
    ]
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn ik_inverts_fk(q in joints_within(JointLimits::TABLE_5_1)) {
        let robot = SrsRobot::LWA;
        prop_assume!(q[3].sin().abs() > 1e-6);
        let pose = flange_pose(&robot, &q);
        let psi = arm_angle(&robot, &q).expect("bent arm has an arm angle");
        let ik = ArmAngleIk::new(&robot, &pose).expect("a pose of the arm is reachable");
        let back = ik.solve(psi, Configuration::of(&q));
        for j in 0..7 {
            prop_assert!(wrap_angle(back[j] - q[j]).abs() < 1e-9, "joint {}: {} vs {}", j + 1, back[j], q[j]);
        }
    }

    #[test]
    fn all_eight_solutions_reach_the_pose(pose in pose(), psi in -PI..PI) {
        let robot = SrsRobot::LWA;
        if let Ok(ik) = ArmAngleIk::new(&robot, &pose) {
            for (i, q) in ik.solve_all(psi).iter().enumerate() {
                let (dp, dr) = residual(&robot, &pose, q);
                prop_assert!(dp < 1e-10 && dr < 1e-10, "config {}: residual {dp:e} m, {dr:e} rad", Configuration::ALL[i]);
                prop_assert_eq!(Configuration::of(q), Configuration::ALL[i]);
            }
        }
    }
}

proptest! {
    #![proptest_config(config(40))]

    #[test]
    fn feasible_sets_agree_with_dense_sampling(pose in pose(), strict in any::<bool>()) {
        let robot = SrsRobot::LWA;
        let limits = if strict { JointLimits::TABLE_5_2 } else { JointLimits::TABLE_5_1 };
        if let Ok(ik) = ArmAngleIk::new(&robot, &pose) {
            for c in Configuration::ALL {
                let set = feasible_set(&ik, &limits, c);
                agrees_with_sampling(&ik, &limits, c, &set.intervals).map_err(TestCaseError::fail)?;
                for jf in &set.joints {
                    prop_assert!(jf.min.value <= jf.max.value);
                }
            }
        }
    }

    #[test]
    fn every_arm_angle_inside_an_interval_is_within_limits(pose in pose(), t in 0.0..1.0f64) {
        let robot = SrsRobot::LWA;
        let limits = JointLimits::TABLE_5_1;
        if let Ok(ik) = ArmAngleIk::new(&robot, &pose) {
            for c in Configuration::ALL {
                for &(lo, hi) in feasible_set(&ik, &limits, c).intervals.intervals() {
                    for k in 1..=50 {
                        let psi = lo + (hi - lo) * ((k as f64 - 1.0 + t) / 50.0);
                        let q = ik.solve(psi, c);
                        prop_assert!(within(&limits, &q), "{c} psi {psi} in [{lo}, {hi}]: {q:?}");
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(config(40))]

    /// The sets of all 8 built at once (each joint's roots shared by the configurations that
    /// share its form) against dense sampling, and each joint's extremes against its samples.
    #[test]
    fn shared_feasible_sets_agree_with_dense_sampling(pose in pose(), strict in any::<bool>()) {
        let limits = if strict { JointLimits::TABLE_5_2 } else { JointLimits::TABLE_5_1 };
        let robot = SrsRobot::new(*SrsRobot::LWA.links(), limits).unwrap();
        if let Ok(ik) = ArmAngleIk::new(&robot, &pose) {
            let intervals = feasible_intervals_all(&ik, &limits);
            let sets = feasible_sets_all(&ik, &limits);
            for (i, c) in Configuration::ALL.into_iter().enumerate() {
                agrees_with_sampling(&ik, &limits, c, &intervals[i]).map_err(TestCaseError::fail)?;
                prop_assert_eq!(&sets[i].intervals, &intervals[i]);
                prop_assert_eq!(sets[i].configuration, c);
                for k in 0..=2000 {
                    let psi = -PI + 2.0 * PI * k as f64 / 2000.0;
                    let q = ik.solve(psi, c);
                    for (j, jf) in sets[i].joints.iter().enumerate() {
                        prop_assert!(
                            q[j] >= jf.min.value - 1e-9 && q[j] <= jf.max.value + 1e-9,
                            "{} joint {} at {}: {} outside [{}, {}]", c, j + 1, psi, q[j], jf.min.value, jf.max.value
                        );
                    }
                }
            }
        }
    }

    /// The seeded IK in every configuration against a dense search: answered exactly where the
    /// search finds a within-limits solution, within the limits, at the pose, and no farther
    /// from the seed than the search's best (to the contract's 1e-6 rad).
    #[test]
    fn seeded_ik_matches_a_dense_search(
        pose in pose(),
        seed in joints_within(JointLimits::TABLE_5_1),
        near in any::<bool>(),
        jitter in proptest::array::uniform7(-0.3..0.3f64),
    ) {
        let robot = Robot::from(SrsRobot::LWA);
        let Ok(ik) = robot.ik(&pose) else { return Ok(()); };
        // Unrelated seeds, and seeds near one of the pose's own solutions.
        let seed: Joints = if near {
            let q = ik.solve(seed[0], Configuration::ALL[(seed[6].abs() * 10.0) as usize % 8]);
            std::array::from_fn(|j| q[j] + jitter[j])
        } else {
            seed
        };
        let out = robot.nearest(&ik, &seed, &Configuration::ALL);
        prop_assert!(out.windows(2).all(|w| w[0].distance <= w[1].distance), "not nearest first");
        for c in Configuration::ALL {
            let ours: Vec<_> = out.iter().filter(|n| n.configuration == c).collect();
            prop_assert!(ours.len() <= 1, "{} answered twice", c);
            match (searched(&robot, &ik, &pose, &seed, c), ours.first()) {
                (None, None) => {}
                (None, Some(n)) => {
                    // Feasible only on a sliver the samples missed: it must still be within.
                    prop_assert!(robot.limits().violations(&n.joints).is_empty());
                }
                (Some(d), None) => prop_assert!(false, "{} unanswered, the search found {}", c, d),
                (Some(d), Some(n)) => {
                    prop_assert!(n.distance <= d + 1e-6, "{}: {} but the search found {}", c, n.distance, d);
                    prop_assert!(robot.limits().violations(&n.joints).is_empty(), "{} outside the limits", c);
                    prop_assert_eq!(n.joints, robot.solve(&ik, n.arm_angle, c));
                    prop_assert_eq!(n.distance, joint_distance(&n.joints, &seed));
                    let (dp, dr) = robot.residual(&pose, &n.joints);
                    prop_assert!(dp < 1e-7 && dr < 1e-7, "{}: residual {} {}", c, dp, dr);
                }
            }
        }
    }
}
