//! Plans a controller can execute, against the real server: per-waypoint velocities and
//! accelerations that are the joint path's derivatives (checked against finite differences of
//! the joints themselves, independent of the number of waypoints, at rest at the ends), and an
//! honest `linear` time law.

use serde_json::{Value, json};

use crate::common;
use common::{I, post, start_server};

fn seven(v: &Value) -> [f64; 7] {
    let a = v.as_array().expect("seven numbers");
    assert_eq!(a.len(), 7);
    std::array::from_fn(|j| a[j].as_f64().unwrap())
}

/// The thesis' X line, the line over the base (the wrist through the base z axis) and a
/// diagonal one with a turn of the hand.
fn lines() -> Vec<(&'static str, Value)> {
    let turned = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    vec![
        (
            "x",
            json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": I},
                   "goal": {"position": [-0.2, -0.6, 0.3], "rotation": I}}),
        ),
        (
            "over the base",
            json!({"start": {"position": [-0.1, 0, 0.8824], "rotation": I},
                   "goal": {"position": [0.1, 0, 0.8824], "rotation": I}}),
        ),
        (
            "diagonal",
            json!({"start": {"position": [0.3, 0.3, 0.4], "rotation": I},
                   "goal": {"position": [0.1, 0.5, 0.6], "rotation": turned}}),
        ),
    ]
}

async fn plan(base: &str, line: &Value, waypoints: usize, law: &str) -> Value {
    let mut body = line.clone();
    body["waypoints"] = json!(waypoints);
    body["duration"] = json!(2.0);
    body["time_scaling"] = json!(law);
    let (s, p) = post(base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    p
}

/// The largest difference between the reported velocities (accelerations) and the central
/// differences of the joints over t, at the interior waypoints, skipping those within `skip`
/// of a time where the time law's acceleration steps.
fn central_difference_errors(plan: &Value, steps: &[f64], skip: f64) -> (f64, f64, f64, f64) {
    let w = plan["waypoints"].as_array().unwrap();
    let (mut dv, mut da, mut vmax, mut amax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..w.len() - 1 {
        let t = w[k]["t"].as_f64().unwrap();
        let duration = plan["duration"].as_f64().unwrap();
        if steps.iter().any(|&x| (t / duration - x).abs() < skip) {
            continue;
        }
        let (t0, t2) = (
            w[k - 1]["t"].as_f64().unwrap(),
            w[k + 1]["t"].as_f64().unwrap(),
        );
        let dt = 0.5 * (t2 - t0);
        let (q0, q1, q2) = (
            seven(&w[k - 1]["joints"]),
            seven(&w[k]["joints"]),
            seven(&w[k + 1]["joints"]),
        );
        let (v, a) = (seven(&w[k]["velocities"]), seven(&w[k]["accelerations"]));
        for j in 0..7 {
            dv = dv.max(((q2[j] - q0[j]) / (2.0 * dt) - v[j]).abs());
            da = da.max(((q2[j] - 2.0 * q1[j] + q0[j]) / (dt * dt) - a[j]).abs());
            vmax = vmax.max(v[j].abs());
            amax = amax.max(a[j].abs());
        }
    }
    (dv, da, vmax, amax)
}

#[tokio::test]
async fn velocities_and_accelerations_are_the_joint_paths_derivatives() {
    let base = start_server().await;
    for (name, line) in lines() {
        for (law, steps) in [
            ("quintic", vec![]),
            ("trapezoidal", vec![1.0 / 3.0, 2.0 / 3.0]),
        ] {
            let mut errors = Vec::new();
            let mut finest = Value::Null;
            for n in [1001, 2001, 4001] {
                finest = plan(&base, &line, n, law).await;
                errors.push(central_difference_errors(&finest, &steps, 0.01));
            }
            let (_, _, vmax, amax) = errors[0];
            assert!(vmax > 0.1 && amax > 0.1, "{name} {law}: the arm moves");
            for pair in errors.windows(2) {
                let ((dv1, da1, ..), (dv2, da2, ..)) = (pair[0], pair[1]);
                // Central differences of the joints agree with the velocities to O(dt^2): a
                // quarter as large when dt halves (or at rounding's floor).
                assert!(dv2 < 0.35 * dv1 + 1e-9, "{name} {law}: {dv1} -> {dv2}");
                // The accelerations are those of a twice-differentiable path whose third
                // derivative steps at the spline's knots: second differences straddling a knot
                // converge to them as O(dt) there (O(dt^2) elsewhere), so the error at least
                // nearly halves.
                assert!(da2 < 0.65 * da1 + 1e-6, "{name} {law}: {da1} -> {da2}");
            }
            let (dv, da, ..) = errors[2];
            assert!(
                dv < 1e-4 * vmax && da < 3e-2 * amax,
                "{name} {law}: {dv} {da}"
            );
            let fine = finest;
            // The summary's maxima are these rates' maxima.
            let max_v = seven(&fine["summary"]["max_joint_velocity"]);
            let w = fine["waypoints"].as_array().unwrap();
            for (j, max) in max_v.iter().enumerate() {
                let most = w
                    .iter()
                    .map(|p| seven(&p["velocities"])[j].abs())
                    .fold(0.0, f64::max);
                assert_eq!(*max, most, "{name} {law} joint {}", j + 1);
            }
        }
    }
}

#[tokio::test]
async fn derivatives_do_not_depend_on_the_number_of_waypoints() {
    let base = start_server().await;
    for (name, line) in lines() {
        let a = plan(&base, &line, 101, "trapezoidal").await;
        let b = plan(&base, &line, 201, "trapezoidal").await;
        let (wa, wb) = (
            a["waypoints"].as_array().unwrap(),
            b["waypoints"].as_array().unwrap(),
        );
        for k in 0..wa.len() {
            let (p, q) = (&wa[k], &wb[2 * k]);
            assert_eq!(p["t"], q["t"]);
            for member in ["joints", "velocities", "accelerations"] {
                let (x, y) = (seven(&p[member]), seven(&q[member]));
                for j in 0..7 {
                    assert!(
                        (x[j] - y[j]).abs() < 1e-6 * (1.0 + x[j].abs()),
                        "{name}: waypoint {k} {member}[{j}] {} vs {}",
                        x[j],
                        y[j]
                    );
                }
            }
        }
    }
}

#[tokio::test]
async fn plans_start_and_stop_at_rest() {
    let base = start_server().await;
    for (name, line) in lines() {
        for law in ["trapezoidal", "quintic"] {
            let p = plan(&base, &line, 50, law).await;
            let w = p["waypoints"].as_array().unwrap();
            for end in [&w[0], &w[w.len() - 1]] {
                assert_eq!(seven(&end["velocities"]), [0.0; 7], "{name} {law}");
            }
            assert!(p["summary"]["max_joint_acceleration"].is_array());
        }
    }
}

#[tokio::test]
async fn the_linear_time_law_is_honest_about_its_velocity_steps() {
    let base = start_server().await;
    let (_, line) = lines().remove(0);
    let mut body = line.clone();
    body["time_scaling"] = json!("linear");
    body["robot"] = json!({"joint_acceleration_limits": [1, 1, 1, 1, 1, 1, 1]});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/time_scaling");
    body["robot"] = json!({"joint_velocity_limits": [1, 1, 1, 1, 1, 1, 1]});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    assert!(p["summary"]["max_joint_acceleration"].is_null(), "{p}");
    let warned = p["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("velocity step"));
    assert!(warned, "{}", p["warnings"]);
    // It moves from the first waypoint on, at the speed the limits allow.
    let w = p["waypoints"].as_array().unwrap();
    let v0 = seven(&w[0]["velocities"]);
    assert!(v0.iter().any(|v| v.abs() > 0.1), "{v0:?}");
    assert!(v0.iter().all(|v| v.abs() <= 1.0 + 1e-9), "{v0:?}");
}

#[tokio::test]
async fn joint_trajectory_is_the_ros_message_of_the_same_plan() {
    let base = start_server().await;
    let (_, line) = lines().remove(1);
    let mut body = line.clone();
    body["waypoints"] = json!(40);
    body["duration"] = json!(1.7);
    let (_, plan) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        plan["joint_names"],
        json!([
            "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_7"
        ])
    );
    body["format"] = json!("joint_trajectory");
    let (s, jt) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{jt}");
    let keys: Vec<&String> = jt.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["header", "joint_names", "points"], "no pose members");
    assert_eq!(
        jt["header"],
        json!({"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base"})
    );
    assert_eq!(jt["joint_names"], plan["joint_names"]);
    let (points, waypoints) = (
        jt["points"].as_array().unwrap(),
        plan["waypoints"].as_array().unwrap(),
    );
    assert_eq!(points.len(), 40);
    for (p, w) in points.iter().zip(waypoints) {
        assert_eq!(p["positions"], w["joints"]);
        assert_eq!(p["velocities"], w["velocities"]);
        assert_eq!(p["accelerations"], w["accelerations"]);
        let (sec, nanosec) = (
            p["time_from_start"]["sec"].as_i64().unwrap(),
            p["time_from_start"]["nanosec"].as_u64().unwrap(),
        );
        assert!(nanosec < 1_000_000_000);
        let t = w["t"].as_f64().unwrap();
        assert!((sec as f64 + nanosec as f64 * 1e-9 - t).abs() <= 0.5e-9 + 1e-15);
    }
    let last = &points[39]["time_from_start"];
    assert_eq!(
        (last["sec"].as_i64(), last["nanosec"].as_u64()),
        (Some(1), Some(700_000_000))
    );
}

#[tokio::test]
async fn csv_reads_back_to_the_numbers_of_the_json() {
    let base = start_server().await;
    let (_, line) = lines().remove(2);
    let mut body = line.clone();
    body["waypoints"] = json!(25);
    let (_, plan) = post(&base, "/v1/trajectories/line", &body).await;
    let client = reqwest::Client::new();
    let r = client
        .post(format!("{base}/v1/trajectories/line"))
        .header("accept", "text/csv")
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let text = r.text().await.unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut expected = vec!["t".to_string(), "s".to_string()];
    for prefix in ["q", "dq", "ddq"] {
        expected.extend((1..=7).map(|j| format!("{prefix}{j}")));
    }
    expected.extend(["x", "y", "z", "qw", "qx", "qy", "qz", "psi"].map(String::from));
    assert_eq!(header, expected);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let waypoints = plan["waypoints"].as_array().unwrap();
    assert_eq!(rows.len(), waypoints.len());
    for (row, w) in rows.iter().zip(waypoints) {
        let q = &w["pose"]["quaternion"];
        let mut json_row = vec![w["t"].as_f64().unwrap(), w["s"].as_f64().unwrap()];
        for member in ["joints", "velocities", "accelerations"] {
            json_row.extend(seven(&w[member]));
        }
        let p = &w["pose"]["position"];
        json_row.extend((0..3).map(|i| p[i].as_f64().unwrap()));
        json_row.extend(["w", "x", "y", "z"].map(|c| q[c].as_f64().unwrap()));
        json_row.push(w["arm_angle"].as_f64().unwrap());
        assert_eq!(*row, json_row, "exactly the same numbers");
    }
    // A failure is still a problem document, whatever the Accept header.
    let mut bad = body.clone();
    bad["waypoints"] = json!(1);
    let r = client
        .post(format!("{base}/v1/trajectories/line"))
        .header("accept", "text/csv")
        .json(&bad)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
}

const START: [f64; 7] = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
const GOAL: [f64; 7] = [0.6, 0.9, -0.1, 1.0, 0.2, 1.1, 0.3];

#[tokio::test]
async fn a_plan_starts_and_ends_at_the_given_joints() {
    let base = start_server().await;
    let (_, fk) = post(&base, "/v1/fk", &json!({"joints": START})).await;
    let body = json!({"start": {"joints": START}, "goal": {"joints": GOAL}, "waypoints": 60});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    let w = p["waypoints"].as_array().unwrap();
    assert_eq!(seven(&w[0]["joints"]), START);
    assert_eq!(seven(&w[59]["joints"]), GOAL);
    assert_eq!(p["configuration"], fk["configuration"]);
    assert!(
        (w[0]["arm_angle"].as_f64().unwrap() - fk["arm_angle"].as_f64().unwrap()).abs() < 1e-12
    );
    // The second waypoint continues from there: a small step, not a jump to another arm angle.
    assert!(
        p["summary"]["max_joint_step"].as_f64().unwrap() < 0.05,
        "{}",
        p["summary"]
    );
    // With a pose for the goal, the start joints alone are kept.
    let goal_pose = post(&base, "/v1/fk", &json!({"joints": GOAL})).await.1["pose"].clone();
    let body = json!({"start": {"joints": START},
                      "goal": {"position": goal_pose["position"], "rotation": goal_pose["rotation"]}});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    assert_eq!(seven(&p["waypoints"][0]["joints"]), START);
}

#[tokio::test]
async fn given_joints_are_checked_and_keep_one_configuration() {
    let base = start_server().await;
    // The goal in another configuration (the same pose with the wrist flipped: q5 - pi, -q6,
    // q7 - pi).
    let mut flipped = GOAL;
    flipped[4] -= std::f64::consts::PI;
    flipped[5] = -flipped[5];
    flipped[6] -= std::f64::consts::PI;
    let body = json!({"start": {"joints": START}, "goal": {"joints": flipped}});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["code"], "configuration_mismatch");
    assert_eq!(
        e["start_joints"],
        json!({"shoulder": 1, "elbow": 1, "wrist": 1})
    );
    assert_eq!(
        e["goal_joints"],
        json!({"shoulder": 1, "elbow": 1, "wrist": -1})
    );
    // Outside the limits: the joints are named.
    let mut bent = START;
    bent[3] = 3.0;
    let (s, e) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": bent}, "goal": {"joints": GOAL}}),
    )
    .await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/start/joints");
    assert!(
        e["errors"][0]["message"].as_str().unwrap().contains("q4"),
        "{e}"
    );
    // A joint exactly at the +-180 deg wrap (q1's limits are +-pi on the LWA) is named, with
    // what to do, rather than a band that closes at the start; just inside it plans.
    let mut at_wrap = START;
    at_wrap[0] = std::f64::consts::PI;
    let (s, e) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": at_wrap}, "goal": {"joints": GOAL}}),
    )
    .await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/start/joints");
    let message = e["errors"][0]["message"].as_str().unwrap();
    assert!(message.contains("q1") && message.contains("wrap"), "{e}");
    // (Within a degree of the stop the start's arm angle is on a sliver of the band, narrower
    // than the search's cells: the exact fallback steers from there to the goal's.)
    at_wrap[0] = std::f64::consts::PI - 1e-3;
    let mut goal = at_wrap;
    goal[0] = 3.1;
    let (s, plan) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": at_wrap}, "goal": {"joints": goal}}),
    )
    .await;
    assert_eq!(s, 200, "{plan}");
    assert_eq!(plan["waypoints"][0]["joints"][0], json!(at_wrap[0]));
    // Joints and a pose at once are refused.
    let (s, e) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": START, "position": [0.1, 0.2, 0.3]}, "goal": {"joints": GOAL}}),
    )
    .await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/start"))
    );
    // Only the continuous strategy plans on from given joints.
    let body = json!({"start": {"joints": START}, "goal": {"joints": GOAL},
                      "arm_angle": {"strategy": "fraction", "fraction": 0.5}});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/arm_angle/strategy");
}

#[tokio::test]
async fn speed_limits_hold_however_few_the_waypoints() {
    // With 2 waypoints both are at rest: the fastest instant lies between them, and the
    // stretched duration must still respect it (and hardly differ from a fine plan's).
    let base = start_server().await;
    let (_, line) = lines().remove(0);
    let mut durations = Vec::new();
    for n in [2, 3, 201] {
        let mut body = line.clone();
        body["waypoints"] = json!(n);
        let (velocity, acceleration) = ([0.2; 7], [0.5; 7]);
        body["robot"] = json!({"joint_velocity_limits": velocity,
                               "joint_acceleration_limits": acceleration});
        let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
        assert_eq!(s, 200, "{p}");
        let v = seven(&p["summary"]["max_joint_velocity"]);
        assert!(
            v.iter().any(|x| *x > 0.1),
            "{n}: the summary sees the motion: {v:?}"
        );
        assert!(v.iter().all(|x| *x <= 0.2 * (1.0 + 1e-9)), "{n}: {v:?}");
        durations.push(p["duration"].as_f64().unwrap());
    }
    for d in &durations[..2] {
        assert!((d / durations[2] - 1.0).abs() < 0.01, "{durations:?}");
    }
}

#[tokio::test]
async fn a_stretched_arm_is_a_start_like_any_other() {
    // q4 = 0: the elbow names no arm plane, the joint-4 axis does; the plan starts at the
    // joints exactly and moves off continuously.
    let base = start_server().await;
    let stretched = [0.4, 0.9, -0.3, 0.0, 0.6, 1.0, -0.2];
    let body = json!({"start": {"joints": stretched}, "goal": {"joints": GOAL}, "waypoints": 50});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    assert_eq!(seven(&p["waypoints"][0]["joints"]), stretched);
    assert!(
        p["summary"]["max_joint_step"].as_f64().unwrap() < 0.05,
        "{}",
        p["summary"]
    );
    // The start's arm angle comes from the joints: a value besides them is refused.
    let body = json!({"start": {"joints": START}, "goal": {"joints": GOAL},
                      "arm_angle": {"strategy": "continuous", "value": 0.5}});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/arm_angle/value")),
        "{e}"
    );
}

#[tokio::test]
async fn an_iiwa_plans_from_its_own_joints_with_its_own_rates_and_names() {
    // The iiwa's joint 4 turns the other way round from the DH model's: its velocities and
    // accelerations must be the derivatives of its own joints, not the model's.
    let base = start_server().await;
    let start = [0.3, 0.6, -0.2, -1.2, 0.4, 0.9, 0.1];
    let (s, fk) = post(
        &base,
        "/v1/fk",
        &json!({"joints": start, "robot": {"model": "iiwa7"}}),
    )
    .await;
    assert_eq!(s, 200, "{fk}");
    let mut goal = fk["pose"].clone();
    goal["position"][2] = json!(goal["position"][2].as_f64().unwrap() - 0.1);
    let body = json!({"robot": {"model": "iiwa7"}, "start": {"joints": start},
                      "goal": {"position": goal["position"], "rotation": goal["rotation"]},
                      "waypoints": 2001, "duration": 2.0, "time_scaling": "quintic"});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{p}");
    assert_eq!(seven(&p["waypoints"][0]["joints"]), start);
    assert_eq!(
        p["joint_names"],
        json!(["A1", "A2", "A3", "A4", "A5", "A6", "A7"])
    );
    let (dv, _, vmax, _) = central_difference_errors(&p, &[], 0.01);
    assert!(vmax > 0.01 && dv < 1e-3 * vmax, "{dv} of {vmax}");
}

#[tokio::test]
async fn ik_nearest_a_seed_is_the_nearest_of_a_dense_search() {
    use swivel::kinematics::{Configuration, Robot, SrsRobot, joint_distance};
    let base = start_server().await;
    let robot = Robot::from(SrsRobot::LWA);
    // Poses of known joints; seeds near them and far from them, at the limits (123 deg is
    // q2's upper limit, -125 deg q4's lower, 170 deg q7's upper) and at +-pi, and poses beside
    // a singular shoulder (q2 ~ 0) and wrist (q6 ~ 0).
    let pi = std::f64::consts::PI;
    let cases = [
        (
            [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1],
            [0.35, 0.7, -0.1, 1.1, 0.5, 0.8, 0.2],
        ),
        ([-1.0, 0.5, 0.7, 1.6, -0.3, 1.2, 2.0], [0.0; 7]),
        (
            [2.0, -0.9, 1.1, -1.0, 2.5, -0.6, -2.5],
            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        ),
        (
            [0.7, 1e-4, -1.3, 0.9, 0.2, 1.1, -0.4],
            [
                pi,
                2.1467549799530254,
                -pi,
                -2.181661564992912,
                pi,
                0.0,
                -pi,
            ],
        ),
        (
            [-2.2, -0.6, 0.4, -1.7, 1.9, 1e-5, 2.8],
            [-2.0, -0.5, 0.5, -1.6, 1.5, 0.3, 2.9670597283903604],
        ),
    ];
    for (q, seed) in cases {
        let pose = robot.tcp_pose(&q);
        let rot: Vec<Vec<f64>> = (0..3)
            .map(|i| (0..3).map(|j| pose.rotation[(i, j)]).collect())
            .collect();
        let p = json!({"position": [pose.position.x, pose.position.y, pose.position.z], "rotation": rot});
        let (s, r) = post(&base, "/v1/ik", &json!({"pose": p, "seed": seed})).await;
        assert_eq!(s, 200, "{r}");
        let solutions = r["solutions"].as_array().unwrap();
        let distances: Vec<f64> = solutions
            .iter()
            .map(|x| x["distance"].as_f64().unwrap())
            .collect();
        assert!(
            distances.windows(2).all(|w| w[0] <= w[1]),
            "nearest first: {distances:?}"
        );
        // An independent dense search over each configuration's within-limits arm angles: every
        // configuration it finds within the limits is answered, no farther than its best.
        let ik = robot.ik(&pose).unwrap();
        let answered: Vec<&Value> = solutions.iter().map(|x| &x["configuration"]).collect();
        for c in Configuration::ALL {
            let name = json!({"shoulder": c.shoulder.value() as i64, "elbow": c.elbow.value() as i64, "wrist": c.wrist.value() as i64});
            let feasible = (0..20_000).any(|i| {
                let psi = -pi + 2.0 * pi * i as f64 / 20_000.0;
                robot
                    .limits()
                    .violations(&robot.solve(&ik, psi, c))
                    .is_empty()
            });
            assert_eq!(answered.contains(&&name), feasible, "{c} answered?");
        }
        for sol in solutions {
            let c = Configuration::ALL
                .into_iter()
                .find(|c| {
                    json!({"shoulder": c.shoulder.value() as i64, "elbow": c.elbow.value() as i64, "wrist": c.wrist.value() as i64})
                        == sol["configuration"]
                })
                .unwrap();
            let mut dense = f64::INFINITY;
            for i in 0..20_000 {
                let psi = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * i as f64 / 20_000.0;
                let qs = robot.solve(&ik, psi, c);
                if robot.limits().violations(&qs).is_empty() {
                    dense = dense.min(joint_distance(&qs, &seed));
                }
            }
            let d = sol["distance"].as_f64().unwrap();
            assert!(d <= dense + 1e-6, "{c}: {d} vs dense {dense}");
            assert!(sol["within_limits"].as_bool().unwrap());
            assert!((joint_distance(&seven(&sol["joints"]), &seed) - d).abs() < 1e-12);
        }
    }
    // The seed's own pose gives the seed back.
    let q = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
    let pose = robot.tcp_pose(&q);
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| pose.rotation[(i, j)]).collect())
        .collect();
    let p =
        json!({"position": [pose.position.x, pose.position.y, pose.position.z], "rotation": rot});
    let (_, r) = post(&base, "/v1/ik", &json!({"pose": p, "seed": q})).await;
    let first = &r["solutions"][0];
    assert!(first["distance"].as_f64().unwrap() < 1e-9, "{first}");
    assert!(joint_distance(&seven(&first["joints"]), &q) < 1e-9);
    // A seed with an arm angle is refused.
    let (s, e) = post(
        &base,
        "/v1/ik",
        &json!({"pose": p, "seed": q, "arm_angle": 0.1}),
    )
    .await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/seed"))
    );
    // A seed past 2 pi is no robot's joints (degrees, most likely): refused at the joint, on
    // its own and in a batch; 2 pi itself is a seed.
    let degrees = q.map(f64::to_degrees);
    let (s, e) = post(&base, "/v1/ik", &json!({"pose": p, "seed": degrees})).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/seed/0")),
        "{e}"
    );
    assert!(e["detail"].as_str().unwrap().contains("radians"), "{e}");
    let (s, e) = post(
        &base,
        "/v1/ik/batch",
        &json!({"items": [{"pose": p, "seed": q}, {"pose": p, "seed": [0.3, 0.8, -0.2, 1.2, 1e300, 0.9, 0.1]}]}),
    )
    .await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/items/1/seed/4")),
        "{e}"
    );
    let edge = [
        std::f64::consts::TAU,
        0.8,
        -0.2,
        1.2,
        0.4,
        0.9,
        -std::f64::consts::TAU,
    ];
    let (s, r) = post(&base, "/v1/ik", &json!({"pose": p, "seed": edge})).await;
    assert_eq!(s, 200, "{r}");
}
