//! The seeded IK (`Robot::nearest`, all 8 configurations) against an independent dense search
//! over arm angles and configurations, where it is hardest: seeds whose q2, q4 or q6 is at or
//! next to 0 (the shoulder, elbow and wrist singularities), poses whose wrist point is over the
//! base axis (the shoulder singular at every arm angle), and seeds at the joint limits and at
//! the wrap of +-pi, on the LWA, its strict limits and the iiwa14 (reversed A4); and a joint
//! whose limits reach past +-pi, which is reported in (-pi, pi] and measured there.
//!
//! The distance is the real joint travel: a joint moves through the angles between its two
//! values and none passes +-pi, so a difference is never wrapped.

use std::f64::consts::PI;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, Joints, LinkLengths, Pose, Robot, SrsRobot, model,
};

/// Evenly spaced arm angles of the dense search, per configuration.
const DENSE: usize = 20_000;
/// Samples within one dense step either side of the search's best (a resolution of ~1.6e-7 rad
/// of arm angle).
const FINE: usize = 4_000;
/// The contract's exactness of the distance (rad).
const EXACT: f64 = 1e-6;
/// Largest position (m) and rotation (rad) residual of a solution, checked by forward
/// kinematics: at q2 or q6 = 0 acos of a cosine near 1 keeps half the digits (~1e-9).
const RESIDUAL: f64 = 1e-7;

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x005E_ED1C),
        failure_persistence: None,
        ..Config::default()
    }
}

/// The largest real joint travel |a_j - b_j|, written here apart from the library's.
fn distance(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A within-limits solution of `c` at `psi`, checked by forward kinematics.
fn solution(
    robot: &Robot,
    ik: &ArmAngleIk,
    pose: &Pose,
    psi: f64,
    c: Configuration,
) -> Option<Joints> {
    let q = robot.solve(ik, psi, c);
    let (dp, dr) = robot.residual(pose, &q);
    (robot.limits().violations(&q).is_empty() && dp < RESIDUAL && dr < RESIDUAL).then_some(q)
}

/// The smallest distance to `seed` over the dense search's within-limits solutions of `c`;
/// `None` when no sample is one (the independent truth for the seeded IK, here and in
/// `properties`).
pub(crate) fn searched(
    robot: &Robot,
    ik: &ArmAngleIk,
    pose: &Pose,
    seed: &Joints,
    c: Configuration,
) -> Option<f64> {
    let step = 2.0 * PI / DENSE as f64;
    let at = |psi: f64| solution(robot, ik, pose, psi, c).map(|q| distance(&q, seed));
    let (psi, d) = (0..DENSE)
        .filter_map(|i| {
            let psi = -PI + step * i as f64;
            at(psi).map(|d| (psi, d))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    Some(
        (0..=FINE)
            .filter_map(|i| at(psi - step + 2.0 * step * i as f64 / FINE as f64))
            .fold(d, f64::min),
    )
}

/// The answer against the search, configuration by configuration and over all of them: every
/// configuration the search finds a solution in is answered (once), by a within-limits
/// solution at the pose whose distance is the one reported and no more than the search's best
/// (to EXACT); the first answer is the nearest of all.
fn check(robot: &Robot, pose: &Pose, seed: &Joints) -> Result<(), TestCaseError> {
    // Every pose here is reachable by construction.
    let ik = robot
        .ik(pose)
        .map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
    let out = robot.nearest(&ik, seed, &Configuration::ALL);
    prop_assert!(
        out.windows(2).all(|w| w[0].distance <= w[1].distance),
        "not nearest first"
    );
    let mut overall = f64::INFINITY;
    for c in Configuration::ALL {
        let ours: Vec<_> = out.iter().filter(|n| n.configuration == c).collect();
        prop_assert!(ours.len() <= 1, "{} answered twice", c);
        let dense = searched(robot, &ik, pose, seed, c);
        if let Some(n) = ours.first() {
            prop_assert!(
                solution(robot, &ik, pose, n.arm_angle, c) == Some(n.joints),
                "{}: the answer at {} is not the within-limits solution there: {:?}",
                c,
                n.arm_angle,
                n.joints
            );
            prop_assert!(
                (n.distance - distance(&n.joints, seed)).abs() < 1e-12,
                "{}: reported {} for joints {} away",
                c,
                n.distance,
                distance(&n.joints, seed)
            );
        }
        match (dense, ours.first()) {
            // Feasible only on a sliver the samples missed: the checks above hold.
            (None, _) => {}
            (Some(d), None) => prop_assert!(false, "{} unanswered, the search found {}", c, d),
            (Some(d), Some(n)) => {
                prop_assert!(
                    n.distance <= d + EXACT,
                    "{}: {} but the search found {}",
                    c,
                    n.distance,
                    d
                );
                overall = overall.min(d);
            }
        }
    }
    if overall.is_finite() {
        prop_assert!(
            out[0].distance <= overall + EXACT,
            "first {} but the search found {}",
            out[0].distance,
            overall
        );
    }
    Ok(())
}

fn robot(name: &str) -> Robot {
    model(name).expect("a built-in model").robot()
}

/// Rotations from random quaternions (the degenerate ones left out).
pub(crate) fn rotation() -> impl Strategy<Value = nalgebra::Matrix3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("non-degenerate quaternion", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| {
            *UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
                .to_rotation_matrix()
                .matrix()
        })
}

/// Joints within `robot`'s limits from 7 fractions of each range.
fn within(robot: &Robot, t: &[f64; 7]) -> Joints {
    let l = robot.limits();
    std::array::from_fn(|j| l.lower[j] + t[j] * (l.upper[j] - l.lower[j]))
}

const ROBOTS: [&str; 3] = ["lwa", "lwa-strict", "iiwa14"];

proptest! {
    #![proptest_config(config(48))]

    /// Seeds whose shoulder, elbow or wrist joint is at or next to 0, at poses of random joints
    /// and at poses where that joint is itself next to 0.
    #[test]
    fn seeds_near_singularities(
        which in 0..3usize,
        tiny in prop::sample::select(vec![0.0, 1e-12, -1e-9, 1e-5, -1e-3, 2e-2]),
        same_pose in any::<bool>(),
        r in 0..3usize,
        q in proptest::array::uniform7(0.0..1.0f64),
        s in proptest::array::uniform7(0.0..1.0f64),
    ) {
        let robot = robot(ROBOTS[r]);
        let joint = [1, 3, 5][which];
        let mut seed = within(&robot, &s);
        seed[joint] = tiny;
        let mut at = within(&robot, &q);
        if same_pose {
            at[joint] = -tiny;
        }
        check(&robot, &robot.tcp_pose(&at), &seed)?;
    }

    /// Poses whose wrist point is on the base axis, where the shoulder is singular at every
    /// arm angle and q1 follows the solver's convention.
    #[test]
    fn wrist_over_the_base_axis(
        rotation in rotation(),
        reach in 0.05..0.95f64,
        below in any::<bool>(),
        r in 0..3usize,
        s in proptest::array::uniform7(0.0..1.0f64),
        small in any::<bool>(),
    ) {
        let robot = robot(ROBOTS[r]);
        let l = *robot.links();
        // The wrist point W on the z axis, above or below the shoulder within the arm's reach,
        // the flange wrist_tool further along the tool axis.
        let (short, long) = (
            (l.shoulder_elbow - l.elbow_wrist).abs(),
            l.shoulder_elbow + l.elbow_wrist,
        );
        let height = (short + reach * (long - short)) * if below { -1.0 } else { 1.0 };
        let wrist = Vector3::new(0.0, 0.0, l.base_shoulder + height);
        let pose = Pose::new(rotation, wrist + rotation * Vector3::new(0.0, 0.0, l.wrist_tool));
        let mut seed = within(&robot, &s);
        if small {
            seed[1] = 1e-9;
        }
        check(&robot, &pose, &seed)?;
    }

    /// Seeds with joints at their lower or upper limits, at +-pi, or random, at poses of random
    /// joints and at the seed's own pose where it is within the limits.
    #[test]
    fn seeds_at_the_limits_and_the_wrap(
        kinds in proptest::array::uniform7(0..4u8),
        r in 0..3usize,
        q in proptest::array::uniform7(0.0..1.0f64),
        s in proptest::array::uniform7(0.0..1.0f64),
    ) {
        let robot = robot(ROBOTS[r]);
        let l = *robot.limits();
        let random = within(&robot, &s);
        let seed: Joints = std::array::from_fn(|j| match kinds[j] {
            0 => l.lower[j],
            1 => l.upper[j],
            2 => if s[j] < 0.5 { PI } else { -PI + 1e-12 },
            _ => random[j],
        });
        check(&robot, &robot.tcp_pose(&within(&robot, &q)), &seed)?;
        if robot.limits().violations(&seed).is_empty() {
            check(&robot, &robot.tcp_pose(&seed), &seed)?;
        }
    }
}

/// A joint whose limits reach past +-pi (here every joint's, [-2 pi, 2 pi], as a URDF may
/// give) is reported in (-pi, pi] like every joint, and its travel is the one to the value
/// reported: a lift q + 2 pi within the limits, even one at the seed itself, is not taken.
#[test]
fn joints_with_limits_past_pi_are_reported_in_minus_pi_pi_and_measured_there() {
    let wide = JointLimits {
        lower: [-2.0 * PI; 7],
        upper: [2.0 * PI; 7],
    };
    let robot = Robot::from(SrsRobot::new(LinkLengths::LWA, wide).expect("valid limits"));
    let q: Joints = [0.4, 0.9, -0.3, 1.2, 0.5, 0.8, -2.9];
    let pose = robot.tcp_pose(&q);
    // The seed is the pose's own joints with joint 7 lifted by 2 pi: the same pose, 0 away
    // around the circle, 2 pi away on the real line.
    let mut seed = q;
    seed[6] += 2.0 * PI;
    check(&robot, &pose, &seed).unwrap();
    let ik = robot.ik(&pose).unwrap();
    let out = robot.nearest(&ik, &seed, &Configuration::ALL);
    assert_eq!(out.len(), 8, "every configuration is within such limits");
    for n in &out {
        assert!(
            n.joints.iter().all(|v| *v > -PI && *v <= PI),
            "{}: {:?} outside (-pi, pi]",
            n.configuration,
            n.joints
        );
        assert_eq!(n.distance, distance(&n.joints, &seed));
    }
    // Joint 7 is reported within (-pi, pi], at least 2 pi - pi = pi below the seed's 3.38.
    assert!(
        out[0].distance >= seed[6] - PI,
        "{} from the lifted seed",
        out[0].distance
    );
    // Seeded at the reported joints, the pose's own solution comes back.
    let own = robot.nearest(&ik, &q, &Configuration::ALL);
    assert!(own[0].distance < 1e-9, "{}", own[0].distance);
}

/// A joint that wraps from pi to -pi exactly at a feasible interval's end (q3 is pi at the
/// arm angle pi in half the configurations, and an interval that wraps through +-pi starts at
/// -pi) bounds the piece next to that end by its value on its own side, not by the one across
/// the jump: on this LWA case (found against a dense search of 200 000 arm angles) the nearest
/// solution of (-, -, +) lies on such a piece, with q1 and q3 the farthest joints, and was
/// answered 4.8e-3 rad too far.
#[test]
fn a_joint_wrapping_at_an_interval_end_bounds_the_piece_from_its_own_side() {
    let robot = Robot::from(SrsRobot::LWA);
    let q: Joints = [
        1.9378085625466737,
        -1.485184583697952,
        1.1542987305449373,
        -0.7954336116716059,
        -3.0734795018806143,
        -2.424144318940776,
        1.41521935619674,
    ];
    let seed: Joints = [
        -2.0361287350810358,
        0.0,
        1.9387158008979926,
        2.132862502569402,
        1.3416993006873925,
        -2.8169006373818344,
        -2.9287105538460825,
    ];
    check(&robot, &robot.tcp_pose(&q), &seed).unwrap();
}
