//! Stops keep off the boundaries (issue 23 point 3): the goal of a line, whose arm angle the
//! planner chooses, keeps `stop_margin` from every joint limit wherever an arm angle of the
//! goal's pose does, judged against a dense sweep of the goal's arm angles (not the planner's
//! own sets); where it cannot, the plan says so in a warning.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use swivel::kinematics::{ArmAngleIk, JointLimits, Joints, SrsRobot, flange_pose, model};
use swivel::planning::{LineRequest, PlanError, StopMargin, TimeLaw, plan_line};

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
            req.time_law = TimeLaw::Quintic;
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
