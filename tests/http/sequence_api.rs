//! `POST /v1/trajectories/sequence` against a real server: a pick-and-place sequence within
//! its limits at every waypoint (returned and by central differences), waypoints naming their
//! segment, the segments' summary, failures located on their segment, and the request's
//! checks pointing into it.

use crate::common;

use common::{
    lwa_sequence::{ACCELERATION, HOME, VELOCITY},
    numbers, post, start_server,
};
use serde_json::{Value, json};

/// The TCP position of HOME for the default robot (lwa), from the server's own FK.
async fn home_pose(base: &str) -> (Vec<f64>, Value) {
    let (status, fk) = post(base, "/v1/fk", &json!({"joints": HOME})).await;
    assert_eq!(status, 200, "{fk}");
    let position: Vec<f64> = fk["pose"]["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    (position, fk["pose"]["quaternion"].clone())
}

fn pose(p: &[f64], q: &Value, dx: f64, dy: f64, dz: f64) -> Value {
    json!({"position": [p[0] + dx, p[1] + dy, p[2] + dz], "quaternion": q})
}

async fn pick_and_place(base: &str) -> Value {
    let (p, q) = home_pose(base).await;
    json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.1)},
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, 0.0)},
            {"type": "ptp", "goal": pose(&p, &q, -0.25, 0.1, 0.0)},
            {"type": "lin", "goal": pose(&p, &q, -0.25, 0.1, -0.1)},
            {"type": "lin", "goal": pose(&p, &q, -0.25, 0.1, 0.0)},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    })
}

#[tokio::test]
async fn pick_and_place_stays_within_its_limits_at_every_waypoint() {
    let base = start_server().await;
    let body = pick_and_place(&base).await;
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{plan}");
    let w = plan["waypoints"].as_array().unwrap();
    let dt = 0.004;
    assert_eq!(numbers(&w[0]["joints"]), HOME.to_vec());
    assert_eq!(plan["joint_names"][0], "joint_1");
    let joints: Vec<Vec<f64>> = w.iter().map(|x| numbers(&x["joints"])).collect();
    for (k, x) in w.iter().enumerate() {
        assert_eq!(x["index"], k);
        assert!((x["t"].as_f64().unwrap() - k as f64 * dt).abs() < 1e-9);
        let (v, a) = (numbers(&x["velocities"]), numbers(&x["accelerations"]));
        for j in 0..7 {
            assert!(v[j].abs() <= VELOCITY[j] * (1.0 + 1e-12), "{k} {j}");
            assert!(a[j].abs() <= ACCELERATION[j] * (1.0 + 1e-12), "{k} {j}");
        }
        if k > 0 && k + 1 < w.len() {
            for j in 0..7 {
                let cv = (joints[k + 1][j] - joints[k - 1][j]) / (2.0 * dt);
                let ca = (joints[k + 1][j] - 2.0 * joints[k][j] + joints[k - 1][j]) / (dt * dt);
                assert!(cv.abs() <= VELOCITY[j] * (1.0 + 1e-6), "{k} {j}: {cv}");
                assert!(ca.abs() <= ACCELERATION[j] * (1.0 + 1e-6), "{k} {j}: {ca}");
            }
        }
    }
    // Segments in order, each waypoint naming its own; every segment stops at its end.
    let segments = plan["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 5);
    let kinds: Vec<&str> = segments
        .iter()
        .map(|s| s["type"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["lin", "lin", "ptp", "lin", "lin"]);
    for (i, s) in segments.iter().enumerate() {
        let last = s["last_waypoint"].as_u64().unwrap() as usize;
        assert_eq!(w[last]["segment"], i);
        assert_eq!(numbers(&w[last]["velocities"]), vec![0.0; 7]);
        assert_eq!(w[last]["t"], s["end_time"]);
        assert!(s["blend"].is_null());
        assert!(s["end_time"].as_f64().unwrap() > s["start_time"].as_f64().unwrap());
        if i > 0 {
            assert_eq!(s["start_time"], segments[i - 1]["end_time"]);
        }
    }
    assert_eq!(plan["duration"], w[w.len() - 1]["t"]);
    let max_v = numbers(&plan["summary"]["max_joint_velocity"]);
    // Time-optimal: some joint runs at its limit somewhere.
    assert!(
        (0..7).any(|j| max_v[j] > 0.95 * VELOCITY[j])
            || (0..7)
                .any(|j| numbers(&plan["summary"]["max_joint_acceleration"])[j]
                    > 0.95 * ACCELERATION[j])
    );
}

#[tokio::test]
async fn failures_carry_their_segment() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    let mut body = pick_and_place(&base).await;
    body["segments"][3]["goal"] = pose(&p, &q, 2.0, 0.0, 0.0);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "out_of_reach");
    assert_eq!(problem["segment"], 3);
    assert!(problem["waypoint"].is_u64());

    let mut body = pick_and_place(&base).await;
    body["segments"][2]["goal"] = pose(&p, &q, 0.0, 0.0, 2.0);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "goal_unreachable");
    assert_eq!(problem["segment"], 2);

    // A LIN keeps its configuration.
    let mut body = pick_and_place(&base).await;
    body["segments"][1]["goal"] = json!({"joints": [0.5, -0.7, 0.3, 1.1, -0.2, 0.8, 0.0]});
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "configuration_mismatch");
    assert_eq!(problem["segment"], 1);
}

#[tokio::test]
async fn the_request_is_checked_with_pointers() {
    let base = start_server().await;
    let pointer = |p: &Value| p["errors"][0]["pointer"].as_str().unwrap_or("").to_string();
    let mut body = pick_and_place(&base).await;
    body["sample_time"] = json!(0.0);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/sample_time", "{problem}");

    let mut body = pick_and_place(&base).await;
    body["limits"] = json!({"joint_velocity": VELOCITY});
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/limits/joint_acceleration", "{problem}");

    let mut body = pick_and_place(&base).await;
    body["limits"]["joint_acceleration"][3] = json!(-1.0);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(
        pointer(&problem),
        "/limits/joint_acceleration/3",
        "{problem}"
    );

    let mut body = pick_and_place(&base).await;
    body["segments"][2]["goal"] = json!({"joints": [0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.0]});
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/segments/2/goal/joints", "{problem}");

    let mut body = pick_and_place(&base).await;
    body["segments"] = json!([]);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/segments", "{problem}");
}

#[tokio::test]
async fn joint_trajectory_format_carries_the_same_waypoints() {
    let base = start_server().await;
    let body = pick_and_place(&base).await;
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{plan}");
    let mut ros = body.clone();
    ros["format"] = json!("joint_trajectory");
    let (status, trajectory) = post(&base, "/v1/trajectories/sequence", &ros).await;
    assert_eq!(status, 200, "{trajectory}");
    assert!(trajectory.get("waypoints").is_none());
    assert_eq!(trajectory["joint_names"], plan["joint_names"]);
    let (points, waypoints) = (
        trajectory["points"].as_array().unwrap(),
        plan["waypoints"].as_array().unwrap(),
    );
    assert_eq!(points.len(), waypoints.len());
    for (p, w) in points.iter().zip(waypoints) {
        assert_eq!(p["positions"], w["joints"]);
        assert_eq!(p["velocities"], w["velocities"]);
        let t = p["time_from_start"]["sec"].as_f64().unwrap()
            + p["time_from_start"]["nanosec"].as_f64().unwrap() * 1e-9;
        assert!((t - w["t"].as_f64().unwrap()).abs() < 1e-9);
        assert!(p["time_from_start"]["nanosec"].as_u64().unwrap() < 1_000_000_000);
    }
}

#[tokio::test]
async fn lin_and_ptp_segments_keep_the_elbow_constraints() {
    // The X line there and back, its elbow kept out of a ball that the unconstrained line's
    // elbow passes through (the line endpoint's README example, elbow only).
    let base = start_server().await;
    let identity = json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    let at = |x: f64| json!({"position": [x, -0.6, 0.3], "rotation": identity});
    let centre = [0.0, -0.32, 0.38];
    let ball = json!([{"type": "sphere", "center": centre, "radius": 0.06}]);
    let mut body = json!({
        "start": at(0.2),
        "segments": [{"type": "lin", "goal": at(-0.2)}, {"type": "lin", "goal": at(0.2)}],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    });
    let distance = |w: &Value| {
        let e = numbers(&w["elbow"]);
        (0..3)
            .map(|i| (e[i] - centre[i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (status, free) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{free}");
    let closest = |plan: &Value| {
        plan["waypoints"]
            .as_array()
            .unwrap()
            .iter()
            .map(distance)
            .fold(f64::INFINITY, f64::min)
    };
    assert!(closest(&free) < 0.06, "the free sequence passes the ball");
    body["elbow_constraints"] = ball.clone();
    let (status, kept) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{kept}");
    assert!(closest(&kept) >= 0.06 - 1e-9, "{}", closest(&kept));
    // A PTP back keeps them too: its goal within them, its path checked all along.
    body["segments"][1] = json!({"type": "ptp", "goal": at(0.2)});
    let (status, back) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{back}");
    assert!(closest(&back) >= 0.06 - 1e-9, "{}", closest(&back));
    // An arm-angle range has no meaning along a joint-space path near the shoulder
    // singularity: refused with a PTP, pointing at it.
    body["elbow_constraints"] = json!([{"type": "arm_angle", "min": -1.0, "max": 1.0}]);
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/elbow_constraints/0");
    body["segments"][1] = json!({"type": "lin", "goal": at(0.2)});
    body["elbow_constraints"] = json!([{"type": "sphere", "center": centre, "radius": -1}]);
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/elbow_constraints/0/radius");
}

/// A PTP whose joint-space path goes through a ball about its own elbow's path: `ptp_blocked`,
/// located on the segment no later than the unconstrained plan's first waypoint inside the
/// ball (the check is certified between the instants it looks at, not sampled); with
/// `allow_partial`, the plan up to the segment before it.
#[tokio::test]
async fn a_ptp_through_an_elbow_constraint_is_blocked_where_it_meets_it() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    let goal = [-1.0, 0.6, 0.4, 1.4, 0.2, 0.7, 0.0];
    let mut body = json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.05)},
            {"type": "ptp", "goal": {"joints": goal}},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    });
    let (status, free) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{free}");
    let segment = &free["segments"][1];
    let (first, last) = (
        segment["first_waypoint"].as_u64().unwrap() as usize,
        segment["last_waypoint"].as_u64().unwrap() as usize,
    );
    let waypoints = free["waypoints"].as_array().unwrap();
    let centre = numbers(&waypoints[(first + last) / 2]["elbow"]);
    let radius = 0.05;
    let inside = |w: &Value| {
        let e = numbers(&w["elbow"]);
        (0..3)
            .map(|i| (e[i] - centre[i]).powi(2))
            .sum::<f64>()
            .sqrt()
            < radius
    };
    let entering = waypoints[first..=last]
        .iter()
        .find(|w| inside(w))
        .expect("the free PTP's elbow passes through the ball");
    let entering_t = entering["t"].as_f64().unwrap() - segment["start_time"].as_f64().unwrap();
    body["elbow_constraints"] = json!([{"type": "sphere", "center": centre, "radius": radius}]);
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["code"], "ptp_blocked");
    assert_eq!(e["segment"], 1);
    assert_eq!(e["constraint"], 0);
    let t = e["t"].as_f64().unwrap();
    assert!(t > 0.0 && t <= entering_t, "{t} against {entering_t}");
    assert!(e["clearance"].as_f64().unwrap() < 1e-5);
    assert_eq!(numbers(&e["joints"]).len(), 7);
    body["allow_partial"] = json!(true);
    let (status, partial) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{partial}");
    assert_eq!(partial["fraction"], 0.5);
    assert_eq!(partial["failure"], e);
    assert_eq!(partial["segments"].as_array().unwrap().len(), 1);
}

/// A PTP to a pose whose nearest solution puts the elbow in a ball goes to the nearest one
/// that keeps it out: the same TCP pose, the elbow outside the ball at every waypoint.
#[tokio::test]
async fn a_ptp_goal_pose_is_the_nearest_solution_within_the_elbow_constraints() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    let mut body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": pose(&p, &q, -0.25, 0.1, 0.0)}],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    });
    let (status, free) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{free}");
    let free_last = free["waypoints"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let centre = numbers(&free_last["elbow"]);
    let radius = 0.05;
    body["elbow_constraints"] = json!([{"type": "sphere", "center": centre, "radius": radius}]);
    let (status, kept) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{kept}");
    let waypoints = kept["waypoints"].as_array().unwrap();
    for w in waypoints {
        let e = numbers(&w["elbow"]);
        let d = (0..3)
            .map(|i| (e[i] - centre[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d >= radius - 1e-9, "{d}");
    }
    let last = waypoints.last().unwrap();
    let (a, b) = (
        numbers(&last["pose"]["position"]),
        numbers(&free_last["pose"]["position"]),
    );
    assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-9), "{a:?} {b:?}");
    assert_ne!(last["arm_angle"], free_last["arm_angle"]);
}

/// A LIN refuses to start at the +-180 deg wrap: the pointer names where its start joints
/// came from (the sequence's start, or the goal before it), not a member that does not exist.
#[tokio::test]
async fn a_lins_start_at_the_wrap_points_where_its_joints_came_from() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    let mut wrapped = HOME;
    wrapped[0] = std::f64::consts::PI;
    let lin = json!({"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.05)});
    let limits = json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION});
    let body = json!({"start": {"joints": wrapped}, "segments": [lin], "limits": limits});
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/start/joints");
    let body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": {"joints": wrapped}}, lin],
        "limits": limits,
    });
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/segments/0/goal/joints");
}

/// A CIRC's interim point and center are points like any other: within 1e6 m, pointed at.
#[tokio::test]
async fn a_circs_points_are_bounded_like_positions() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    for (member, point) in [("interim", [1e308, 0.0, 0.0]), ("center", [0.0, -2e6, 0.0])] {
        let body = json!({
            "start": {"joints": HOME},
            "segments": [{"type": "circ", "goal": pose(&p, &q, 0.1, 0.0, 0.0), member: point}],
            "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
            "allow_partial": true,
        });
        let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
        assert_eq!(status, 422, "{e}");
        let k = if member == "interim" { 0 } else { 1 };
        assert_eq!(
            e["errors"][0]["pointer"],
            format!("/segments/0/{member}/{k}")
        );
    }
}

/// Start joints whose elbow is inside a constraint: the start is infeasible, and the problem
/// names the constraint and how deep the elbow is in it (at the sphere's center: its radius).
#[tokio::test]
async fn start_joints_inside_a_constraint_name_their_arm_angle() {
    let base = start_server().await;
    let (status, fk) = post(&base, "/v1/fk", &json!({"joints": HOME})).await;
    assert_eq!(status, 200, "{fk}");
    let (p, q) = home_pose(&base).await;
    let body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.05)}],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
        "elbow_constraints": [{"type": "sphere", "center": fk["points"]["elbow"], "radius": 0.05}],
    });
    let (status, e) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["code"], "start_infeasible", "{e}");
    assert_eq!(e["blocking_constraints"], json!([0]));
    let detail = e["detail"].as_str().unwrap();
    assert!(detail.contains("0.05 m inside"), "{detail}");
}

/// A blend radius with no LIN or CIRC after it is ignored, and the answer says so.
#[tokio::test]
async fn a_blend_radius_without_a_segment_to_blend_into_is_a_warning() {
    let base = start_server().await;
    let (p, q) = home_pose(&base).await;
    let body = json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.1), "blend_radius": 0.02},
            {"type": "ptp", "goal": {"joints": HOME}},
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.1), "blend_radius": 0.02},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    });
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{plan}");
    let warnings: Vec<&str> = plan["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].starts_with("/segments/0/blend_radius: 0.02 m ignored, a PTP follows"));
    assert!(warnings[1].starts_with("/segments/2/blend_radius: 0.02 m ignored, it is the last"));
    for s in plan["segments"].as_array().unwrap() {
        assert!(s["blend"].is_null());
    }
}
