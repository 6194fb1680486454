//! A sequence's arm-angle strategy, where the sequence is free to choose the arm angle (a
//! start pose, a PTP's goal pose), against a dense search over the arm angle of the same
//! configuration: `fixed` lands on its arm angle, `max_margin` on a margin no dense sample
//! beats, `fraction` on its fraction of the lowest feasible interval; an arm angle outside the
//! feasible set is refused on its segment; and over HTTP the member's checks point into it.

use crate::common;

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use common::{post, start_server};
use nalgebra::Vector3;
use serde_json::json;
use swivel::kinematics::{Configuration, ElbowConstraints, Joints, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArmAngleStrategy, RateLimits, Segment, SequenceError, SequencePlan, SequenceRequest,
    StopMargin, Target, plan_sequence,
};

const LIMITS: RateLimits = RateLimits {
    velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
    acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
};

const HOME: Joints = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];

/// Arm angles of the dense search over [-pi, pi).
const DENSE: usize = 20_000;

/// The LWA with the stricter limits of table 5.2: arm angles outside them at ordinary poses.
fn robot() -> Robot {
    Robot::from(SrsRobot::LWA_TABLE_5_2)
}

/// The PTP's goal: HOME's TCP moved across.
fn goal_pose() -> Pose {
    let pose = robot().tcp_pose(&HOME);
    Pose::new(
        pose.rotation,
        pose.position + Vector3::new(-0.2, 0.15, 0.05),
    )
}

fn ptp_to(goal: Pose, strategy: ArmAngleStrategy) -> SequenceRequest {
    SequenceRequest {
        start: Target::Joints(HOME),
        segments: vec![Segment::Ptp {
            goal: Target::Pose(goal),
            configuration: None,
        }],
        limits: LIMITS,
        sample_time: 0.004,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: strategy,
        allow_partial: false,
        stop_margin: StopMargin::default(),
        jerk: None,
        cartesian: Default::default(),
    }
}

fn plan(req: &SequenceRequest) -> Result<SequencePlan, SequenceError> {
    plan_sequence(&robot(), req, &AtomicBool::new(false))
}

fn psi_at(k: usize) -> f64 {
    -PI + 2.0 * PI * k as f64 / DENSE as f64
}

/// The dense search: per sample of the arm angle, whether the joints of `c` there are within
/// the limits, and their margin.
fn dense(pose: &Pose, c: Configuration) -> Vec<(f64, Option<f64>)> {
    let robot = robot();
    let ik = robot.ik(pose).expect("the goal is in reach");
    (0..DENSE)
        .map(|k| {
            let psi = psi_at(k);
            let q = robot.solve(&ik, psi, c);
            let inside = robot.limits().violations(&q).is_empty();
            (psi, inside.then(|| robot.limits().min_margin(&q)))
        })
        .collect()
}

/// The configuration of the default (continuous) strategy's goal: the solution nearest HOME.
fn nearest_configuration(goal: &Pose) -> Configuration {
    let p = plan(&ptp_to(*goal, ArmAngleStrategy::default())).unwrap();
    p.configuration
}

fn end(p: &SequencePlan) -> (f64, Joints) {
    let w = &p.waypoints.last().unwrap().waypoint;
    (w.arm_angle, w.joints)
}

fn assert_at_pose(q: &Joints, pose: &Pose) {
    let (dp, dr) = robot().residual(pose, q);
    assert!(dp < 1e-9 && dr < 1e-9, "off the goal by {dp} m, {dr} rad");
}

#[test]
fn a_fixed_arm_angle_is_where_the_ptp_lands() {
    let goal = goal_pose();
    let c = nearest_configuration(&goal);
    // The middle of the widest run of within-limits samples: an arm angle well inside the set.
    let samples = dense(&goal, c);
    let (mut best, mut run) = ((0, 0), 0);
    for (k, (_, m)) in samples.iter().enumerate() {
        run = if m.is_some() { run + 1 } else { 0 };
        if run > best.1 {
            best = (k + 1 - run, run);
        }
    }
    assert!(best.1 > 100, "the goal has a feasible arc");
    let psi = samples[best.0 + best.1 / 2].0;
    let p = plan(&ptp_to(goal, ArmAngleStrategy::Fixed(psi))).unwrap();
    let (arm_angle, q) = end(&p);
    assert_at_pose(&q, &goal);
    assert!((arm_angle - psi).abs() < 1e-9, "{arm_angle} for {psi}");
    assert_eq!(p.configuration, c);
}

#[test]
fn max_margin_lands_on_a_margin_no_dense_sample_beats() {
    let goal = goal_pose();
    let c = nearest_configuration(&goal);
    let densest = dense(&goal, c)
        .iter()
        .filter_map(|(_, m)| *m)
        .fold(f64::NEG_INFINITY, f64::max);
    let p = plan(&ptp_to(goal, ArmAngleStrategy::MaxMargin)).unwrap();
    let (_, q) = end(&p);
    assert_at_pose(&q, &goal);
    let margin = robot().limits().min_margin(&q);
    assert!(
        margin >= densest - 1e-9,
        "margin {margin}, a dense sample has {densest}"
    );
    // And the default strategy (nearest the start) is not that: the test tells them apart.
    let (_, nearest) = end(&plan(&ptp_to(goal, ArmAngleStrategy::default())).unwrap());
    assert!(robot().limits().min_margin(&nearest) < margin - 1e-3);
}

#[test]
fn fraction_lands_on_its_fraction_of_the_lowest_feasible_interval() {
    let goal = goal_pose();
    let c = nearest_configuration(&goal);
    let samples = dense(&goal, c);
    // The lowest interval: the first run of within-limits samples (one that wraps through
    // -pi starts at its far end, past pi).
    let inside: Vec<bool> = samples.iter().map(|(_, m)| m.is_some()).collect();
    assert!(inside.iter().any(|&i| i) && !inside.iter().all(|&i| i));
    let first = (0..DENSE)
        .find(|&k| inside[k] && !inside[(k + DENSE - 1) % DENSE])
        .unwrap();
    let mut last = first;
    while inside[(last + 1) % DENSE] {
        last += 1;
    }
    let (lo, hi) = (psi_at(first), psi_at(last));
    let f = 0.25;
    let want = lo + f * (hi - lo);
    let p = plan(&ptp_to(goal, ArmAngleStrategy::Fraction(f))).unwrap();
    let (arm_angle, q) = end(&p);
    assert_at_pose(&q, &goal);
    let step = 2.0 * PI / DENSE as f64;
    assert!(
        (arm_angle - want).abs() < 2.0 * step,
        "{arm_angle}, the dense search says {want} (of [{lo}, {hi}])"
    );
}

#[test]
fn a_start_pose_starts_at_the_strategys_arm_angle_and_the_lin_continues_from_it() {
    let start = robot().tcp_pose(&HOME);
    let below = Pose::new(start.rotation, start.position - Vector3::new(0.0, 0.0, 0.1));
    let psi = 1.0;
    let req = SequenceRequest {
        start: Target::Pose(start),
        segments: vec![Segment::Lin {
            goal: Target::Pose(below),
            blend_radius: None,
        }],
        ..ptp_to(start, ArmAngleStrategy::Fixed(psi))
    };
    let p = plan(&req).unwrap();
    let first = &p.waypoints[0].waypoint;
    assert!((first.arm_angle - psi).abs() < 1e-9, "{}", first.arm_angle);
    assert_at_pose(&first.joints, &start);
    assert_at_pose(&end(&p).1, &below);
}

#[test]
fn an_arm_angle_outside_the_feasible_set_is_refused_on_its_segment() {
    let goal = goal_pose();
    let c = nearest_configuration(&goal);
    let outside = dense(&goal, c)
        .iter()
        .find(|(_, m)| m.is_none())
        .map(|(psi, _)| *psi)
        .expect("the goal's feasible set is not the whole circle");
    let mut req = ptp_to(goal, ArmAngleStrategy::Fixed(outside));
    req.segments.insert(
        0,
        Segment::Ptp {
            goal: Target::Joints(HOME),
            configuration: None,
        },
    );
    match plan(&req) {
        Err(SequenceError::GoalUnreachable { segment, reason }) => {
            assert_eq!(segment, 1);
            assert!(reason.contains("outside"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[tokio::test]
async fn the_arm_angle_member_is_checked_with_pointers() {
    let base = start_server().await;
    let body = |arm_angle: serde_json::Value| {
        json!({
            "start": {"joints": HOME},
            "segments": [{"type": "ptp", "goal": {"joints": [0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]}}],
            "limits": {"joint_velocity": LIMITS.velocity, "joint_acceleration": LIMITS.acceleration},
            "arm_angle": arm_angle,
        })
    };
    let pointer =
        |p: &serde_json::Value| p["errors"][0]["pointer"].as_str().unwrap_or("").to_string();
    for (arm_angle, at) in [
        (json!({"strategy": "fixed"}), "/arm_angle/value"),
        (
            json!({"strategy": "fixed", "value": 4.0}),
            "/arm_angle/value",
        ),
        (
            json!({"strategy": "fraction", "fraction": 1.5}),
            "/arm_angle/fraction",
        ),
        (
            json!({"strategy": "max_margin", "value": 0.1}),
            "/arm_angle/value",
        ),
    ] {
        let (status, problem) =
            post(&base, "/v1/trajectories/sequence", &body(arm_angle.clone())).await;
        assert_eq!(status, 422, "{arm_angle}: {problem}");
        assert_eq!(pointer(&problem), at, "{arm_angle}: {problem}");
    }
    let (status, plan) = post(
        &base,
        "/v1/trajectories/sequence",
        &body(json!({"strategy": "max_margin"})),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
}
