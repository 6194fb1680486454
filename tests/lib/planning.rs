//! The planner on the thesis' three lines (section 5.5), its time laws and speed limits, and
//! seeded random lines checked against an independent dense search.

use std::sync::atomic::AtomicBool;

use swivel::kinematics::{Configuration, JointLimits, Pose, Robot, SrsRobot, flange_pose};
use swivel::planning::{
    ArmAngleStrategy, DurationPolicy, Limits, LineRequest, LineTiming, Plan, PlanError, TimeLaw,
    plan_line,
};

use crate::common;

fn pose(rows: [[f64; 3]; 3], p: [f64; 3]) -> Pose {
    Pose::from_rotation_matrix(p, rows)
        .expect("a rotation to 1e-3")
        .pose
}

/// The thesis' lines along X, Y and Z (the Z line with R13 = +0.0052, see docs/conventions.md).
fn thesis_lines() -> Vec<(&'static str, Pose, Pose)> {
    let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let y = [[1.0, 0.0, -0.0052], [0.0, 1.0, 0.0], [0.0052, 0.0, 1.0]];
    let z = [[1.0, 0.0, 0.0052], [0.0, -1.0, 0.0], [0.0052, 0.0, -1.0]];
    vec![
        ("x", pose(i, [0.2, -0.6, 0.3]), pose(i, [-0.2, -0.6, 0.3])),
        ("y", pose(y, [-0.4, -0.2, 0.5]), pose(y, [-0.4, 0.2, 0.5])),
        ("z", pose(z, [0.5, 0.1, 0.5]), pose(z, [0.5, 0.1, 0.0])),
    ]
}

fn plan(req: &LineRequest) -> Result<Plan, PlanError> {
    plan_line(&SrsRobot::LWA, req, &AtomicBool::new(false))
}

fn check_guarantees(name: &str, plan: &Plan, start: &Pose, goal: &Pose) {
    let robot = SrsRobot::LWA;
    let limits = robot.limits();
    let s = &plan.summary;
    assert!(
        s.max_position_error < 1e-9 && s.max_orientation_error < 1e-9,
        "{name}: {s:?}"
    );
    let wp = &plan.waypoints;
    assert_eq!(wp[0].pose, *start);
    assert_eq!(wp[wp.len() - 1].pose, *goal);
    for w in wp {
        for j in 0..7 {
            assert!(
                limits.contains(j, w.joints[j]),
                "{name}: waypoint {} joint {}",
                w.index,
                j + 1
            );
        }
        assert_eq!(
            Configuration::of(&w.joints),
            plan.configuration,
            "{name}: one configuration"
        );
        // On the line: the position is the linear interpolation at s.
        let p = flange_pose(&robot, &w.joints).position;
        let on_line = start.position + (goal.position - start.position) * w.s;
        assert!(
            (p - on_line).norm() < 1e-9,
            "{name}: waypoint {} off the line",
            w.index
        );
    }
    for pair in wp.windows(2) {
        for j in 0..7 {
            assert!(
                (pair[1].joints[j] - pair[0].joints[j]).abs() < std::f64::consts::PI,
                "{name}: joint {} wraps",
                j + 1
            );
        }
    }
    assert!(s.min_limit_margin >= 0.0);
}

#[test]
fn thesis_lines_with_every_strategy() {
    for (name, start, goal) in thesis_lines() {
        let strategies = [
            ArmAngleStrategy::Continuous { start: None },
            ArmAngleStrategy::Fraction(1.0 / 3.0),
            ArmAngleStrategy::Fraction(2.0 / 3.0),
            ArmAngleStrategy::MaxMargin,
        ];
        for strategy in strategies {
            let mut req = LineRequest::new(start, goal);
            req.strategy = strategy;
            // On the Z line the thesis' fractions follow the band arc through +-180 deg, which
            // splits at s = 0.478 (see thesis_figures_5_7_to_5_14): refused, where.
            if name == "z" && matches!(strategy, ArmAngleStrategy::Fraction(_)) {
                match plan(&req) {
                    Err(PlanError::Discontinuous { s, .. }) => assert!((s - 0.478).abs() < 0.01),
                    Ok(plan) => check_guarantees(name, &plan, &start, &goal),
                    Err(e) => panic!("{name} {strategy:?}: {e}"),
                }
                continue;
            }
            let plan = plan(&req).unwrap_or_else(|e| panic!("{name} {strategy:?}: {e}"));
            check_guarantees(name, &plan, &start, &goal);
            if let ArmAngleStrategy::Continuous { .. } = strategy {
                assert!(
                    plan.summary.max_joint_step < 0.05,
                    "{name}: step {}",
                    plan.summary.max_joint_step
                );
            }
        }
    }
}

#[test]
fn requested_configuration_is_kept_and_intervals_are_included() {
    let (_, start, goal) = thesis_lines().remove(0);
    let mut req = LineRequest::new(start, goal);
    let c = Configuration::ALL[3];
    req.configuration = Some(c);
    let plan = plan(&req).unwrap();
    assert_eq!(plan.configuration, c);
    for w in &plan.waypoints {
        let set = &plan.band_at(&Robot::from(SrsRobot::LWA), w);
        assert!(
            set.contains(w.arm_angle),
            "waypoint {}: {} not in {:?}",
            w.index,
            w.arm_angle,
            set
        );
    }
}

#[test]
fn continuous_start_value_is_honoured() {
    let (_, start, goal) = thesis_lines().remove(0);
    let mut req = LineRequest::new(start, goal);
    req.configuration = Some(Configuration::ALL[1]);
    let free = plan(&req).unwrap();
    let v = free.waypoints[0].arm_angle + 0.2;
    req.strategy = ArmAngleStrategy::Continuous { start: Some(v) };
    let fixed_start = plan(&req).unwrap();
    assert_eq!(fixed_start.waypoints[0].arm_angle, v);
    assert!(fixed_start.summary.max_joint_step < 0.05);
}

#[test]
fn time_laws_shape_the_waypoints() {
    let (_, start, goal) = thesis_lines().remove(0);
    for (law, mid) in [
        (TimeLaw::Linear, 0.5),
        (TimeLaw::Quintic, 0.5),
        (TimeLaw::Trapezoidal, 0.5),
    ] {
        let mut req = LineRequest::new(start, goal);
        req.timing = LineTiming::Law(law);
        req.waypoints = 101;
        req.duration = Some(2.0);
        let p = plan(&req).unwrap();
        assert_eq!(p.duration, 2.0);
        assert_eq!(p.waypoints[100].t, 2.0);
        assert!((p.waypoints[50].t - 1.0).abs() < 1e-12);
        assert!((p.waypoints[50].s - mid).abs() < 1e-12);
        // Near the start the linear law moves fastest, the quintic slowest.
        let s1 = p.waypoints[10].s;
        match law {
            TimeLaw::Linear => assert!((s1 - 0.1).abs() < 1e-12),
            TimeLaw::Trapezoidal => assert!((s1 - 0.5 * 4.5 * 0.01).abs() < 1e-12),
            TimeLaw::Quintic => assert!((s1 - (10e-3 - 15e-4 + 6e-5)).abs() < 1e-12),
        }
    }
}

#[test]
fn speed_limits_stretch_or_refuse() {
    let (_, start, goal) = thesis_lines().remove(0);
    let mut req = LineRequest::new(start, goal);
    req.duration = Some(0.1);
    req.limits = Limits {
        velocity: Some([0.5; 7]),
        acceleration: Some([2.0; 7]),
        ..Limits::default()
    };
    let stretched = plan(&req).unwrap();
    assert!(stretched.duration > 0.1);
    assert!(stretched.warnings[0].contains("stretched"));
    let accelerations = stretched.summary.max_joint_acceleration.unwrap();
    for (v, a) in stretched
        .summary
        .max_joint_velocity
        .iter()
        .zip(accelerations)
    {
        assert!(*v <= 0.5 * (1.0 + 1e-9) && a <= 2.0 * (1.0 + 1e-9));
    }
    // It is the smallest such duration: one limit is met with equality, at a waypoint or
    // between two (a chord, or a second difference of three evenly spaced waypoints).
    let w = &stretched.waypoints;
    let dt = w[1].t - w[0].t;
    let between = (1..w.len() - 1).any(|k| {
        (0..7).any(|j| {
            let chord = (w[k + 1].joints[j] - w[k].joints[j]).abs() / dt;
            let second =
                (w[k + 1].joints[j] - 2.0 * w[k].joints[j] + w[k - 1].joints[j]).abs() / (dt * dt);
            (chord / 0.5 - 1.0).abs() < 1e-6 || (second / 2.0 - 1.0).abs() < 1e-6
        })
    });
    let tight = (0..7).any(|j| {
        (stretched.summary.max_joint_velocity[j] / 0.5 - 1.0).abs() < 1e-6
            || (accelerations[j] / 2.0 - 1.0).abs() < 1e-6
    });
    assert!(tight || between);
    req.duration_policy = DurationPolicy::Strict;
    match plan(&req) {
        Err(PlanError::TooFast {
            minimum_duration,
            requested,
        }) => {
            assert_eq!(requested, 0.1);
            assert!((minimum_duration - stretched.duration).abs() < 1e-12);
        }
        other => panic!("expected too_fast, got {other:?}"),
    }
    // Without a duration, the minimum is used; without limits either, 1 s.
    req.duration = None;
    assert!((plan(&req).unwrap().duration - stretched.duration).abs() < 1e-12);
    req.limits = Limits::default();
    assert_eq!(plan(&req).unwrap().duration, 1.0);
}

#[test]
fn failures_say_where() {
    let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    // Out of reach at the far end.
    let req = LineRequest::new(pose(i, [0.2, -0.6, 0.3]), pose(i, [0.2, -1.2, 0.3]));
    match plan(&req) {
        Err(PlanError::OutOfReach { waypoint, s, .. }) => {
            assert!(waypoint > 0 && waypoint < 100);
            let p = swivel::planning::LinePath::new(req.start, req.goal).pose(s);
            assert!(swivel::kinematics::ArmAngleIk::new(&SrsRobot::LWA, &p).is_err());
        }
        other => panic!("{:?}", other.map(|p| p.summary)),
    }
    // A fixed arm angle that cannot hold: one at which no configuration is within limits at
    // the start.
    let strict = SrsRobot::LWA_TABLE_5_2;
    let mut req = LineRequest::new(pose(i, [0.2, -0.6, 0.3]), pose(i, [-0.2, -0.6, 0.3]));
    let ik = swivel::kinematics::ArmAngleIk::new(&strict, &req.start).unwrap();
    let limits = *strict.limits();
    let bad = (0..720)
        .map(|k| -3.1 + k as f64 * 6.2 / 720.0)
        .find(|&psi| {
            ik.solve_all(psi)
                .iter()
                .all(|q| !(0..7).all(|j| limits.contains(j, q[j])))
        })
        .expect("some arm angle is infeasible in every configuration");
    req.strategy = ArmAngleStrategy::Fixed(bad);
    match plan_line(&strict, &req, &AtomicBool::new(false)) {
        Err(PlanError::FixedArmAngleInfeasible {
            waypoint,
            joints,
            arm_angle,
            ..
        }) => {
            assert_eq!(waypoint, 0);
            assert_eq!(arm_angle, bad);
            assert!(!joints.is_empty());
        }
        other => panic!("{:?}", other.map(|p| p.summary)),
    }
    // Too close to the shoulder: the elbow would have to fold past 125 deg.
    let req = LineRequest::new(pose(i, [0.45, 0.0, 0.3824]), pose(i, [0.05, 0.0, 0.3824]));
    match plan(&req) {
        Err(PlanError::ElbowLimit {
            waypoint,
            elbow_angle,
            upper,
            ..
        }) => {
            assert!(waypoint > 0);
            assert!(elbow_angle > upper);
        }
        other => panic!("{:?}", other.map(|p| p.summary)),
    }
}

#[test]
fn a_closing_band_is_located() {
    // Table 5.2 (q6 in [50, 100] deg): between these two poses every configuration's band ends.
    let robot = SrsRobot::LWA_TABLE_5_2;
    let a = flange_pose(
        &robot,
        &[
            -0.417020, 1.714615, 0.543458, 1.441777, -1.636670, 1.053881, 1.458462,
        ],
    );
    let mut b = flange_pose(
        &robot,
        &[
            -1.131204, -1.674130, 0.921203, 1.275042, -0.647645, 0.911852, -0.107320,
        ],
    );
    b.rotation = a.rotation;
    let req = LineRequest::new(a, b);
    match plan_line(&robot, &req, &AtomicBool::new(false)) {
        Err(PlanError::BandClosed {
            s,
            joints: blocking_joints,
            waypoint,
            ..
        }) => {
            assert!(s > 0.5 && s < 1.0, "{s}");
            assert_eq!(blocking_joints, vec![6]);
            assert!(TimeLaw::Trapezoidal.s(waypoint as f64 / 99.0) >= s - 1e-9);
            assert!(waypoint == 0 || TimeLaw::Trapezoidal.s((waypoint - 1) as f64 / 99.0) < s);
            assert!(
                common::no_band_crosses(&robot, &req, s),
                "a configuration crosses s = {s}"
            );
        }
        other => panic!("{:?}", other.map(|p| p.summary)),
    }
}

#[test]
fn cancellation_stops_the_work() {
    let (_, start, goal) = thesis_lines().remove(0);
    let req = LineRequest::new(start, goal);
    assert_eq!(
        plan_line(&SrsRobot::LWA, &req, &AtomicBool::new(true)),
        Err(PlanError::Cancelled)
    );
}

mod random_lines {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};
    use swivel::kinematics::{ArmAngleIk, J4, Joints};

    fn joints(limits: JointLimits) -> impl Strategy<Value = Joints> {
        let ranges: Vec<_> = (0..7).map(|j| limits.lower[j]..=limits.upper[j]).collect();
        ranges.prop_map(|v| std::array::from_fn(|j| v[j]))
    }

    proptest! {
        #![proptest_config(Config { cases: 24, rng_seed: RngSeed::Fixed(0x11E5), failure_persistence: None, ..Config::default() })]

        #[test]
        fn random_lines_plan_or_say_where_they_fail(
            qa in joints(JointLimits::TABLE_5_1),
            qb in joints(JointLimits::TABLE_5_1),
            strict in any::<bool>(),
        ) {
            let robot = if strict { SrsRobot::LWA_TABLE_5_2 } else { SrsRobot::LWA };
            let (a, b) = (flange_pose(&robot, &qa), flange_pose(&robot, &qb));
            let req = LineRequest::new(a, b);
            let path = swivel::planning::LinePath::new(a, b);
            match plan_line(&robot, &req, &AtomicBool::new(false)) {
                Ok(plan) => {
                    let s = &plan.summary;
                    prop_assert!(s.max_position_error < 1e-9 && s.max_orientation_error < 1e-9);
                    for w in &plan.waypoints {
                        prop_assert!((0..7).all(|j| robot.limits().contains(j, w.joints[j])));
                        prop_assert_eq!(Configuration::of(&w.joints), plan.configuration);
                    }
                    for p in plan.waypoints.windows(2) {
                        prop_assert!((0..7).all(|j| (p[1].joints[j] - p[0].joints[j]).abs() < std::f64::consts::PI));
                    }
                }
                Err(PlanError::OutOfReach { waypoint, s, .. }) => {
                    prop_assert!(ArmAngleIk::new(&robot, &path.pose(s)).is_err());
                    let s_before = TimeLaw::Trapezoidal.s((waypoint.max(1) - 1) as f64 / 99.0);
                    prop_assert!(waypoint == 0 || ArmAngleIk::new(&robot, &path.pose(s_before)).is_ok());
                }
                Err(PlanError::ElbowLimit { s, .. }) => {
                    let q4 = ArmAngleIk::new(&robot, &path.pose(s)).unwrap().elbow_angle();
                    prop_assert!(!robot.limits().contains(J4, q4) && !robot.limits().contains(J4, -q4));
                }
                Err(PlanError::BandClosed { s, .. }) => {
                    prop_assert!(common::no_band_crosses(&robot, &req, s), "a configuration crosses s = {}", s);
                }
                // Drawn within table 5.1's limits, a start can break table 5.2's: no arm angle
                // of its pose, densely sampled, is within them in any configuration.
                Err(PlanError::StartInfeasible(why)) => {
                    let ik = ArmAngleIk::new(&robot, &a).unwrap();
                    let none = Configuration::ALL.iter().all(|&c| {
                        (0..=20_000).all(|i| {
                            let psi = -std::f64::consts::PI + std::f64::consts::TAU * i as f64 / 20_000.0;
                            !common::within(robot.limits(), &ik.solve(psi, c))
                        })
                    });
                    prop_assert!(none, "{}", why);
                    prop_assert!(!why.joints.is_empty());
                }
                // Seeded poses can sit exactly on a shoulder or wrist singularity (q2 = 0 or
                // q6 = 0 at the pose's own arm angle), where the solver's convention for the
                // free joint differs from the path's limit: a real jump of the joint vector.
                Err(PlanError::Discontinuous { s, joints, .. }) => {
                    prop_assert!((0.0..=1.0).contains(&s));
                    prop_assert!(!joints.is_empty());
                }
                Err(e) => prop_assert!(false, "unexpected failure {}", e),
            }
        }
    }
}

fn degrees(plan: &Plan, j: usize) -> Vec<f64> {
    plan.waypoints
        .iter()
        .map(|w| w.joints[j].to_degrees())
        .collect()
}

/// The thesis' eqs. (5.4) and (5.5) in its configuration (+, +, +) under table 5.1, as its
/// section 5.5 describes figures 5-7 to 5-14.
fn thesis_fraction(line: usize, f: f64) -> Result<Plan, PlanError> {
    let (_, start, goal) = thesis_lines().remove(line);
    let mut req = LineRequest::new(start, goal);
    req.strategy = ArmAngleStrategy::Fraction(f);
    req.configuration = Some(Configuration::PPP);
    plan(&req)
}

/// Every waypoint's arm angle is psi_L + f (psi_U - psi_L) of the reported interval holding it
/// (the arc through +-pi where the set wraps), and the reported intervals are those of the
/// joint limits alone.
fn assert_fraction_of_reported_intervals(plan: &Plan, f: f64) {
    use swivel::kinematics::{ArmAngleIk, feasible_intervals, wrap_to_circle};
    let robot = SrsRobot::LWA;
    for w in &plan.waypoints {
        let set = &plan.band_at(&Robot::from(robot), w);
        let ik = ArmAngleIk::new(&robot, &w.pose).unwrap();
        assert_eq!(
            *set,
            feasible_intervals(&ik, robot.limits(), plan.configuration)
        );
        let arc = set
            .arcs()
            .into_iter()
            .find(|a| {
                let lifted = a.lo + (w.arm_angle - a.lo).rem_euclid(2.0 * std::f64::consts::PI);
                lifted <= a.hi
            })
            .expect("the arm angle is in the band");
        let (lo, hi) = (arc.lo, arc.hi);
        let expected = wrap_to_circle(lo + f * (hi - lo));
        assert!(
            wrap_to_circle(w.arm_angle - expected).abs() < 1e-9,
            "waypoint {}: {} is not {f} of [{lo}, {hi}]",
            w.index,
            w.arm_angle
        );
    }
}

#[test]
fn thesis_figures_5_7_to_5_14() {
    let range = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    // Figures 5-7 and 5-8: the X line, every arm angle feasible, so psi = -60 and 60 deg.
    for (f, psi) in [(1.0 / 3.0, -60.0), (2.0 / 3.0, 60.0)] {
        let plan = thesis_fraction(0, f).unwrap();
        let (_, start, goal) = thesis_lines().remove(0);
        check_guarantees("x", &plan, &start, &goal);
        assert_fraction_of_reported_intervals(&plan, f);
        for w in &plan.waypoints {
            assert!(
                (w.arm_angle.to_degrees() - psi).abs() < 1e-9,
                "{}",
                w.arm_angle
            );
        }
    }
    // Figures 5-10 and 5-11: the Y line. q1 from about -100 to -160 deg (f = 1/3) and from 160
    // to 100 deg (f = 2/3); q3 near -80 and 80 deg; q5 between -120 and -140 deg, and between
    // 140 and 120 deg; q2 and q4 the same in both.
    let third = thesis_fraction(1, 1.0 / 3.0).unwrap();
    let two_thirds = thesis_fraction(1, 2.0 / 3.0).unwrap();
    let (_, start, goal) = thesis_lines().remove(1);
    for (plan, f) in [(&third, 1.0 / 3.0), (&two_thirds, 2.0 / 3.0)] {
        check_guarantees("y", plan, &start, &goal);
        assert_fraction_of_reported_intervals(plan, f);
    }
    let q1 = degrees(&third, 0);
    assert!(
        (q1[0] + 100.0).abs() < 10.0 && (q1[q1.len() - 1] + 160.0).abs() < 10.0,
        "{q1:?}"
    );
    let q1 = degrees(&two_thirds, 0);
    assert!(
        (q1[0] - 160.0).abs() < 10.0 && (q1[q1.len() - 1] - 100.0).abs() < 10.0,
        "{q1:?}"
    );
    let (lo, hi) = range(&degrees(&third, 2));
    assert!(lo > -85.0 && hi < -75.0, "q3 {lo}..{hi}");
    let (lo, hi) = range(&degrees(&two_thirds, 2));
    assert!(lo > 75.0 && hi < 85.0, "q3 {lo}..{hi}");
    let (lo, hi) = range(&degrees(&third, 4));
    assert!(lo > -142.0 && hi < -118.0, "q5 {lo}..{hi}");
    let (lo, hi) = range(&degrees(&two_thirds, 4));
    assert!(lo > 118.0 && hi < 142.0, "q5 {lo}..{hi}");
    for j in [1, 3] {
        let (a, b) = (degrees(&third, j), degrees(&two_thirds, j));
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6),
            "q{}",
            j + 1
        );
    }
    // Figure 5-13: the Z line at psi = psi_U takes q3 to its 180 deg stop. Going on would take
    // it through the stop, so the plan is refused where, and says which joints would jump.
    // Figure 5-14 (f = 1/3) follows the same band, the arc through +-180 deg, which splits where
    // its part beyond 180 deg comes loose (s = 0.478): the thesis' arm angle leaps there.
    for f in [1.0, 1.0 / 3.0] {
        match thesis_fraction(2, f) {
            Err(PlanError::Discontinuous {
                s,
                joints,
                configuration,
                ..
            }) => {
                assert_eq!(configuration, Configuration::PPP);
                assert!((s - 0.478).abs() < 0.01, "f {f}: s {s}");
                assert!(joints.contains(&3), "f {f}: {joints:?}");
            }
            other => panic!("f {f}: {:?}", other.map(|p| p.summary)),
        }
    }
}

#[test]
fn a_line_to_where_it_starts_stays_still() {
    // From joints, to joints, or both: nothing moves (the arm angle's grid used to put the
    // knots between the ends half a degree off, and the joints wandered by up to 15 mrad).
    let robot = SrsRobot::LWA;
    for q in [
        [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1],
        [0.0, 0.5, 0.0, 1.0, 0.0, 0.7, 0.0],
    ] {
        let pose = flange_pose(&robot, &q);
        for (from, to) in [(true, true), (true, false), (false, true)] {
            let mut req = LineRequest::new(pose, pose);
            if from {
                req = req.from_start_joints(&robot, q);
            }
            if to {
                req = req.to_goal_joints(&robot, q);
            }
            let plan = plan_line(&robot, &req, &AtomicBool::new(false)).unwrap();
            for w in &plan.waypoints {
                let off = (0..7)
                    .map(|j| (w.joints[j] - q[j]).abs())
                    .fold(0.0, f64::max);
                assert!(off < 1e-12, "{from} {to}: {:?}", w.joints);
                let rates = w.velocities.iter().chain(&w.accelerations);
                assert!(
                    rates.clone().all(|r| r.abs() < 1e-6),
                    "{from} {to}: {:?} at {}",
                    rates.collect::<Vec<_>>(),
                    w.t
                );
            }
        }
    }
}
