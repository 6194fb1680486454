//! Partial sequences (`allow_partial`): a sequence that fails part way is planned as far as it
//! goes. The segments before the failing one are those of the sequence cut there, sample for
//! sample; a failing LIN runs up to where the arm still reaches (checked against the inverse
//! kinematics, not the planner), stops there at rest within every limit; the fraction counts
//! segments; the failure is the error of the whole sequence; what has nothing before it to
//! plan, and an invalid request, stay errors.

use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use swivel::kinematics::{ElbowConstraints, Joints, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArmAngleStrategy, PlanError, RateLimits, Segment, SequenceError, SequencePlan, SequenceRequest,
    StopMargin, Target, plan_sequence,
};

const LIMITS: RateLimits = RateLimits {
    velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
    acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
};

const HOME: Joints = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
const DT: f64 = 0.004;

fn robot() -> Robot {
    Robot::from(SrsRobot::LWA)
}

fn moved(pose: &Pose, dx: f64, dy: f64, dz: f64) -> Pose {
    Pose::new(pose.rotation, pose.position + Vector3::new(dx, dy, dz))
}

fn lin(goal: Pose, blend_radius: Option<f64>) -> Segment {
    Segment::Lin {
        goal: Target::Pose(goal),
        blend_radius,
    }
}

/// From HOME: down 0.12 m, then 2 m along x (out of reach part way), then a PTP home.
fn out_of_reach(allow_partial: bool) -> SequenceRequest {
    let pick = robot().tcp_pose(&HOME);
    SequenceRequest {
        start: Target::Joints(HOME),
        segments: vec![
            lin(moved(&pick, 0.0, 0.0, -0.12), None),
            lin(moved(&pick, 2.0, 0.0, -0.12), None),
            Segment::Ptp {
                goal: Target::Joints(HOME),
                configuration: None,
            },
        ],
        limits: LIMITS,
        jerk: None,
        cartesian: Default::default(),
        sample_time: DT,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial,
        stop_margin: StopMargin::default(),
    }
}

fn plan(req: &SequenceRequest) -> Result<SequencePlan, SequenceError> {
    plan_sequence(&robot(), req, &AtomicBool::new(false))
}

/// Every sample within the limits (its velocities and accelerations, and the joints' central
/// differences), evenly spaced, and the plan's last sample at rest.
fn assert_within_limits_and_stopped(plan: &SequencePlan) {
    common::assert_sequence_within_limits(plan, &LIMITS, DT);
    let w = &plan.waypoints;
    let last = &w[w.len() - 1].waypoint;
    assert!(last.velocities.iter().all(|v| v.abs() < 1e-9), "{last:?}");
    for pair in w.windows(2) {
        assert!((pair[1].waypoint.t - pair[0].waypoint.t - DT).abs() < 1e-9);
    }
}

#[test]
fn a_lin_out_of_reach_is_planned_as_far_as_the_arm_reaches() {
    let whole = plan(&out_of_reach(false)).unwrap_err();
    assert!(
        matches!(
            whole,
            SequenceError::Segment {
                segment: 1,
                error: PlanError::OutOfReach { .. }
            }
        ),
        "{whole:?}"
    );
    let partial = plan(&out_of_reach(true)).unwrap();
    assert_eq!(partial.failure.as_ref(), Some(&whole));
    assert_within_limits_and_stopped(&partial);
    // One segment of three whole, and part of the second: the LIN's s reached.
    let along = partial.fraction * 3.0 - 1.0;
    assert!(along > 0.05 && along < 0.95, "{}", partial.fraction);
    assert_eq!(partial.segments.len(), 2);
    assert!(partial.segments[1].blend.is_none());
    let last = &partial.waypoints[partial.waypoints.len() - 1];
    assert_eq!(last.segment, 1);
    assert!(
        (last.waypoint.s - along).abs() < 1e-12,
        "{}",
        last.waypoint.s
    );

    // The first segment is the sequence cut before the failing one, sample for sample.
    let mut first = out_of_reach(false);
    first.segments.truncate(1);
    let first = plan(&first).unwrap();
    assert_eq!(first.fraction, 1.0);
    assert!(first.failure.is_none());
    let n = first.waypoints.len();
    assert_eq!(partial.waypoints[..n], first.waypoints[..]);
    assert_eq!(partial.segments[0], first.segments[0]);

    // The LIN's samples are on its line, and it stops where the arm still reaches: the inverse
    // kinematics reach the last pose, and not the pose where the whole line fails, a grid step
    // of the sequence's timing farther (or a little more where the line planner backs off to
    // steer into the end): within 1 cm of the 2 m line.
    let robot = robot();
    let line_start = moved(&robot.tcp_pose(&HOME), 0.0, 0.0, -0.12).position;
    let direction = Vector3::new(1.0, 0.0, 0.0);
    for sw in &partial.waypoints[n - 1..] {
        let off = sw.waypoint.pose.position - line_start;
        // Within 5 um: the samples are the grid's joint path interpolated between its points,
        // whose error grows where the arm nears its stretch at the end (1.3 um there since the
        // line planner plans on into the fast but continuous elbow, where it used to back off).
        let from_line = (off - direction * off.dot(&direction)).norm();
        assert!(
            from_line < 5e-6,
            "off the line by {from_line:e} at s = {}",
            sw.waypoint.s
        );
    }
    let at = |s: f64| {
        Pose::new(
            last.waypoint.pose.rotation,
            line_start + direction * 2.0 * s,
        )
    };
    assert!((last.waypoint.pose.position - at(along).position).norm() < 1e-6);
    assert!(robot.ik(&at(along)).is_ok());
    let SequenceError::Segment { error, .. } = &whole else {
        unreachable!("matched above")
    };
    let failed_at = error.location_s().unwrap();
    assert!(
        failed_at > along && failed_at - along <= 5e-3,
        "{failed_at} {along}"
    );
    assert!(robot.ik(&at(failed_at)).is_err());
}

#[test]
fn a_ptp_out_of_reach_stops_the_plan_after_the_segment_before() {
    let pick = robot().tcp_pose(&HOME);
    let mut req = out_of_reach(true);
    req.segments = vec![
        lin(moved(&pick, 0.0, 0.0, -0.12), None),
        lin(pick, None),
        Segment::Ptp {
            goal: Target::Pose(moved(&pick, 0.0, 0.0, 2.0)),
            configuration: None,
        },
        lin(moved(&pick, 0.0, 0.1, 0.0), None),
    ];
    let partial = plan(&req).unwrap();
    assert_eq!(partial.fraction, 0.5);
    assert!(
        matches!(
            partial.failure,
            Some(SequenceError::GoalUnreachable { segment: 2, .. })
        ),
        "{:?}",
        partial.failure
    );
    let mut cut = req.clone();
    cut.segments.truncate(2);
    let cut = plan(&cut).unwrap();
    assert_eq!(partial.waypoints, cut.waypoints);
    assert_eq!(partial.segments, cut.segments);
    assert_within_limits_and_stopped(&partial);
}

#[test]
fn a_blended_run_failing_in_its_second_leg_stops_in_it() {
    let pick = robot().tcp_pose(&HOME);
    let mut req = out_of_reach(true);
    req.segments = vec![
        lin(moved(&pick, 0.0, 0.0, -0.12), Some(0.03)),
        lin(moved(&pick, 2.0, 0.0, -0.12), None),
    ];
    let partial = plan(&req).unwrap();
    req.allow_partial = false;
    let whole = plan(&req).unwrap_err();
    assert_eq!(partial.failure.as_ref(), Some(&whole));
    assert!(
        matches!(whole, SequenceError::Segment { segment: 1, .. }),
        "{whole:?}"
    );
    assert!(partial.fraction > 0.5 && partial.fraction < 1.0);
    assert_eq!(partial.segments.len(), 2);
    assert!(
        partial.segments[0].blend.is_some(),
        "it blends into the LIN"
    );
    assert!(partial.segments[1].blend.is_none());
    // It does not stop in the blend: the speed along the path stays up through it.
    let blend = partial.segments[0].blend.unwrap();
    let at_blend = partial
        .waypoints
        .iter()
        .find(|w| w.waypoint.t >= blend.start_time)
        .unwrap();
    assert!(at_blend.waypoint.velocities.iter().any(|v| v.abs() > 0.05));
    assert_within_limits_and_stopped(&partial);
}

#[test]
fn what_has_nothing_before_it_and_invalid_requests_stay_errors() {
    let pick = robot().tcp_pose(&HOME);
    let mut req = out_of_reach(true);
    req.segments[0] = Segment::Ptp {
        goal: Target::Pose(moved(&pick, 0.0, 0.0, 2.0)),
        configuration: None,
    };
    assert!(matches!(
        plan(&req),
        Err(SequenceError::GoalUnreachable { segment: 0, .. })
    ));
    let mut req = out_of_reach(true);
    req.segments[2] = Segment::Ptp {
        goal: Target::Joints([0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.0]),
        configuration: None,
    };
    req.segments[1] = lin(moved(&pick, 0.0, 0.1, -0.12), None);
    assert!(matches!(
        plan(&req),
        Err(SequenceError::Segment { segment: 2, error: PlanError::GoalInfeasible(ref why) })
            if why.member.as_deref() == Some("segments/2/goal/joints")
    ));
    // A whole plan under allow_partial is the plan without it.
    let mut whole = out_of_reach(true);
    whole.segments[1] = lin(moved(&pick, 0.1, 0.0, -0.12), None);
    let with = plan(&whole).unwrap();
    whole.allow_partial = false;
    assert_eq!(with, plan(&whole).unwrap());
    assert_eq!(with.fraction, 1.0);
}

use crate::common;

/// Over HTTP: the 422 without `allow_partial`; with it a 200 whose `failure` is that problem,
/// `fraction` and a warning; CSV with the fraction and failure in headers; a whole plan has
/// `fraction` 1 and no `failure`.
#[tokio::test]
async fn over_http_a_partial_sequence_answers_its_fraction_and_failure() {
    use serde_json::json;
    let base = common::start_server().await;
    let (status, fk) = common::post(&base, "/v1/fk", &json!({"joints": HOME})).await;
    assert_eq!(status, 200, "{fk}");
    let p = &fk["pose"]["position"];
    let q = &fk["pose"]["quaternion"];
    let at = |dx: f64, dz: f64| json!({"position": [p[0].as_f64().unwrap() + dx, p[1], p[2].as_f64().unwrap() + dz], "quaternion": q});
    let mut body = json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": at(0.0, -0.12)},
            {"type": "lin", "goal": at(2.0, -0.12)},
        ],
        "limits": {"joint_velocity": LIMITS.velocity, "joint_acceleration": LIMITS.acceleration},
    });
    let url = "/v1/trajectories/sequence";
    let (status, problem) = common::post(&base, url, &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "out_of_reach");
    assert_eq!(problem["segment"], 1);
    body["allow_partial"] = json!(true);
    let (status, plan) = common::post(&base, url, &body).await;
    assert_eq!(status, 200, "{plan}");
    assert_eq!(plan["failure"], problem);
    let fraction = plan["fraction"].as_f64().unwrap();
    assert!(fraction > 0.5 && fraction < 1.0, "{fraction}");
    let waypoints = plan["waypoints"].as_array().unwrap();
    let last = &waypoints[waypoints.len() - 1];
    assert_eq!(last["segment"], 1);
    assert!((last["s"].as_f64().unwrap() - (2.0 * fraction - 1.0)).abs() < 1e-12);
    assert_eq!(plan["segments"].as_array().unwrap().len(), 2);
    let warned = plan["warnings"].as_array().unwrap();
    assert!(
        warned
            .iter()
            .any(|w| w.as_str().unwrap().starts_with("partial plan: segment 1")),
        "{warned:?}"
    );

    let csv = reqwest::Client::new()
        .post(format!("{base}{url}"))
        .header("accept", "text/csv")
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status(), 200);
    let header = |name: &str| csv.headers()[name].to_str().unwrap().to_owned();
    assert_eq!(header("swivel-fraction").parse::<f64>().unwrap(), fraction);
    assert_eq!(header("swivel-failure"), "out_of_reach");
    let text = csv.text().await.unwrap();
    assert_eq!(text.lines().count(), waypoints.len() + 1);

    body["segments"][1]["goal"] = at(0.1, -0.12);
    let (status, whole) = common::post(&base, url, &body).await;
    assert_eq!(status, 200, "{whole}");
    assert_eq!(whole["fraction"], 1.0);
    assert!(whole.get("failure").is_none());
}

/// A run that leaves the reach inside its blend stops there: the segment it stops in keeps
/// its blend in the summary (started before the stop), and its last samples are off its line,
/// on the blend.
#[test]
fn a_run_leaving_the_reach_inside_its_blend_stops_in_the_blend() {
    let pick = robot().tcp_pose(&HOME);
    let corner = moved(&pick, 0.1, 0.0, -0.12);
    let mut req = out_of_reach(true);
    req.segments = vec![
        lin(moved(&pick, 0.0, 0.0, -0.12), None),
        lin(corner, Some(0.04)),
        lin(moved(&corner, 2.0, 0.3, 0.0), None),
    ];
    let partial = plan(&req).unwrap();
    assert!(
        matches!(partial.failure, Some(SequenceError::Segment { .. })),
        "{:?}",
        partial.failure
    );
    assert_within_limits_and_stopped(&partial);
    let last = &partial.waypoints[partial.waypoints.len() - 1];
    let summary = &partial.segments[partial.segments.len() - 1];
    assert_eq!(summary.last_waypoint, partial.waypoints.len() - 1);
    // Off the first line (x from the pick down): it stops on the blend, past the corner's x
    // less the radius.
    let off = last.waypoint.pose.position - moved(&pick, 0.0, 0.0, -0.12).position;
    assert_eq!(last.segment, 1, "it stops in the corner's segment");
    let blend = summary
        .blend
        .expect("it stops in the blend: the blend is kept");
    assert!(blend.start_time <= last.waypoint.t);
    assert!(off.x > 0.1 - 0.04 && off.y.abs() > 1e-6, "{off:?}");
    assert!(partial.fraction > 1.0 / 3.0 && partial.fraction < 2.0 / 3.0);
}
