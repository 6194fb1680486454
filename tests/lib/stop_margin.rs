//! Stops keep off the boundaries (issue 23 point 3): the goal of a line, whose arm angle the
//! planner chooses, keeps `stop_margin` from every joint limit wherever an arm angle of the
//! goal's pose does, judged against a dense sweep of the goal's arm angles (not the planner's
//! own sets); where it cannot, the plan says so in a warning. So does a sequence's PTP goal
//! (the A6 example on the iiwa14).

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, Joints, Robot, SrsRobot, flange_pose, model,
};
use swivel::planning::{
    LineRequest, LineTiming, PlanError, RateLimits, Segment, SequencePlan, SequenceRequest,
    StopMargin, Target, TimeLaw, plan_line, plan_sequence,
};

use crate::common::SplitMix as Rng;

/// How far `q` is inside `limits` (rad): its nearest joint's distance.
fn margin(limits: &JointLimits, q: &Joints) -> f64 {
    (0..7)
        .map(|j| (q[j] - limits.lower[j]).min(limits.upper[j] - q[j]))
        .fold(f64::INFINITY, f64::min)
}

fn iiwa14() -> SrsRobot {
    *model("iiwa14").expect("the iiwa14 model").robot().model()
}

/// 40 short random lines on the iiwa14 and the LWA with a stop margin of 35 deg (more than the
/// continuous search's own wish, 0.5 rad, so only the stop margin puts the goal there): every
/// plan's goal keeps it where some arm angle of the goal (in the plan's configuration, swept
/// every 0.25 deg) keeps it with 1 deg to spare, or warns; 9 in 10 keep it.
#[test]
fn a_lines_goal_keeps_the_stop_margin_where_its_pose_allows() {
    let wanted = 35f64.to_radians();
    let cancel = AtomicBool::new(false);
    let (mut kept, mut warned, mut judged) = (0, 0, 0);
    for (robot, seed) in [(iiwa14(), 0x23_3001u64), (SrsRobot::LWA, 0x23_3002)] {
        let limits = *robot.limits();
        let mut rng = Rng(seed);
        for n in 0..20 {
            let mut a = [0.0; 7];
            let mut b = [0.0; 7];
            for j in 0..7 {
                let (lo, hi) = (limits.lower[j].max(-PI), limits.upper[j].min(PI));
                a[j] = rng.uniform(lo + 0.4, hi - 0.4);
                b[j] = (a[j] + rng.uniform(-0.3, 0.3)).clamp(lo, hi);
            }
            let goal = flange_pose(&robot, &b);
            let mut req = LineRequest::new(flange_pose(&robot, &a), goal);
            req.timing = LineTiming::Law(TimeLaw::Quintic);
            req.stop_margin = StopMargin {
                joints: wanted,
                constraints: 0.01,
            };
            let plan = match plan_line(&robot, &req, &cancel) {
                Ok(plan) => plan,
                Err(PlanError::Cancelled) => unreachable!(),
                Err(_) => continue,
            };
            let ik = ArmAngleIk::new(&robot, &goal).expect("the goal is reachable");
            let best = (0..1440)
                .map(|i| ik.solve(-PI + i as f64 * PI / 720.0, plan.configuration))
                .map(|q| margin(&limits, &q))
                .fold(f64::NEG_INFINITY, f64::max);
            let end = plan.waypoints[plan.waypoints.len() - 1].joints;
            let has = margin(&limits, &end);
            let warning = plan.warnings.iter().any(|w| w.contains("stop_margin"));
            if best >= wanted + 1f64.to_radians() {
                judged += 1;
                if has >= wanted - 1e-9 {
                    kept += 1;
                } else {
                    assert!(
                        warning,
                        "line {n} {a:?} -> {b:?}: the goal keeps {:.3} deg, an arm angle there keeps {:.3} deg, and no warning: {:?}",
                        has.to_degrees(),
                        best.to_degrees(),
                        plan.warnings
                    );
                    warned += 1;
                }
            } else if has < wanted - 1e-9 {
                assert!(
                    warning,
                    "line {n}: the goal keeps {:.3} deg of the {:.3} asked, without a warning",
                    has.to_degrees(),
                    wanted.to_degrees()
                );
            }
        }
    }
    eprintln!("{judged} goals could keep the margin: {kept} kept it, {warned} warned");
    assert!(judged >= 10, "only {judged} goals could keep the margin");
    assert!(
        kept * 10 >= judged * 9,
        "{kept} of {judged} goals kept the margin their pose allows ({warned} warned)"
    );
}

/// An iiwa14 sequence of one PTP from `start` to `goal` (velocity 1 rad/s, acceleration
/// 2 rad/s^2) keeping `margin`.
fn ptp_to(robot: &Robot, start: Joints, goal: Target, margin: StopMargin) -> SequencePlan {
    let req = SequenceRequest {
        sample_time: 0.01,
        stop_margin: margin,
        ..SequenceRequest::new(
            Target::Joints(start),
            vec![Segment::Ptp {
                goal,
                configuration: None,
            }],
            RateLimits {
                velocity: [1.0; 7],
                acceleration: [2.0; 7],
            },
        )
    };
    plan_sequence(robot, &req, &AtomicBool::new(false)).unwrap_or_else(|e| panic!("{e}"))
}

/// The A6 example (issue 23 point 3): an iiwa14 PTP to a pose whose nearest goal within
/// the limits has A6 on its -120 deg limit (the pose's nearest solution has A6 at -125 deg, so
/// the nearest within the limits is where the feasible arc ends). With no stop margin the goal
/// is on the limit; with the default (1 deg) it keeps 1 deg from every limit, as some arm angle
/// of the pose does (a sweep every 0.25 deg, in every configuration). Joints given on the
/// limit are kept as given (the caller's), with a warning.
#[test]
fn a_ptp_goal_with_a6_on_its_limit_keeps_the_stop_margin() {
    let robot = model("iiwa14").expect("the iiwa14 model").robot();
    let limits = *robot.limits();
    let beyond = [0.3, 0.7, -0.2, -1.3, 0.4, -125f64.to_radians(), 0.5];
    let mut start = beyond;
    start[5] = -115f64.to_radians();
    let goal = robot.tcp_pose(&beyond);
    let end = |plan: &SequencePlan| plan.waypoints[plan.waypoints.len() - 1].waypoint.joints;

    let bare = ptp_to(
        &robot,
        start,
        Target::Pose(goal),
        StopMargin {
            joints: 0.0,
            constraints: 0.0,
        },
    );
    let on = end(&bare);
    assert!(
        (on[5] - limits.lower[5]).abs() < 1e-9,
        "without a margin A6 stops at {} deg",
        on[5].to_degrees()
    );

    let ik = robot.ik(&goal).expect("the goal is reachable");
    let best = Configuration::ALL
        .into_iter()
        .flat_map(|c| (0..1440).map(move |i| (c, -PI + i as f64 * PI / 720.0)))
        .map(|(c, psi)| margin(&limits, &robot.solve(&ik, psi, c)))
        .fold(f64::NEG_INFINITY, f64::max);
    let wanted = StopMargin::default();
    assert!(
        best >= wanted.joints + 0.5f64.to_radians(),
        "no arm angle of the goal keeps the margin: {} deg at best",
        best.to_degrees()
    );
    let kept = ptp_to(&robot, start, Target::Pose(goal), wanted);
    let q = end(&kept);
    assert!(
        margin(&limits, &q) >= wanted.joints - 1e-9,
        "the goal keeps {} deg from its nearest limit (A6 at {} deg): {:?}",
        margin(&limits, &q).to_degrees(),
        q[5].to_degrees(),
        kept.warnings
    );
    let (dp, dr) = robot.tcp_pose(&q).distance(&goal);
    assert!(
        dp < 1e-9 && dr < 1e-9,
        "the goal is off its pose by {dp} m, {dr} rad"
    );
    assert!(kept.warnings.is_empty(), "{:?}", kept.warnings);

    let given = ptp_to(&robot, start, Target::Joints(on), wanted);
    assert_eq!(end(&given), on, "given joints are kept as given");
    assert!(
        given
            .warnings
            .iter()
            .any(|w| w.contains("stop_margin not kept") && w.contains("joint 6")),
        "{:?}",
        given.warnings
    );
}
