//! Partial plans (`allow_partial`), against the real server: a line that fails part of the way
//! is planned as far as it goes, on the whole line's own waypoints, stopping at rest; the
//! answer says how far (`fraction`) and why (`failure`, the problem the whole line gets).

use serde_json::{Value, json};
use swivel::kinematics::{SrsRobot, flange_pose, forward};

use crate::common;
use common::{I, connect, next, post, send, start_server, within};

fn seven(v: &Value) -> [f64; 7] {
    let a = v.as_array().expect("seven numbers");
    assert_eq!(a.len(), 7);
    std::array::from_fn(|j| a[j].as_f64().unwrap())
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number: {v}"))
}

/// The quintic time law, written out here: s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5.
fn quintic(tau: f64) -> f64 {
    tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
}

/// A line of the flange (no rotation) from `a` to `b`.
fn line(a: [f64; 3], b: [f64; 3], waypoints: usize) -> Value {
    json!({"start": {"position": a, "rotation": I}, "goal": {"position": b, "rotation": I},
           "waypoints": waypoints, "time_scaling": "quintic", "duration": 2.0})
}

/// A line that leaves the LWA's reach (0.651 m from the shoulder) a little past half way.
fn out_of_reach(waypoints: usize) -> Value {
    line([0.2, -0.3, 0.3], [0.2, -0.9, 0.3], waypoints)
}

/// A line between two poses of the arm with the thesis' table 5.2 limits (`lwa-strict`) whose
/// band closes at joint 6 past half way.
fn closing_band(waypoints: usize) -> Value {
    let (a, b) = common::closing_band_poses();
    let rotation: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| a.rotation[(i, j)]).collect())
        .collect();
    let p = |v: nalgebra::Vector3<f64>| json!([v.x, v.y, v.z]);
    json!({"start": {"position": p(a.position), "rotation": rotation},
           "goal": {"position": p(b.position), "rotation": rotation},
           "robot": {"model": "lwa-strict"}, "waypoints": waypoints, "duration": 2.0})
}

async fn partial(base: &str, body: &Value) -> (Value, Value) {
    let (status, problem) = post(base, "/v1/trajectories/line", body).await;
    assert_eq!(status, 422, "the whole line fails: {problem}");
    let mut asked = body.clone();
    asked["allow_partial"] = json!(true);
    let (status, plan) = post(base, "/v1/trajectories/line", &asked).await;
    assert_eq!(status, 200, "{plan}");
    (problem, plan)
}

#[tokio::test]
async fn a_partial_plan_is_the_whole_lines_start_up_to_its_failure() {
    let base = start_server().await;
    let n = 41;
    let body = out_of_reach(n);
    let (problem, plan) = partial(&base, &body).await;
    assert_eq!(problem["code"], "out_of_reach");
    // The failure is the 422 the whole line gets, member for member.
    assert_eq!(plan["failure"], problem);
    let failed = problem["waypoint"].as_u64().unwrap() as usize;
    assert!(failed > 2 && failed < n - 1, "{problem}");
    // The waypoints are the whole line's up to the one before the failure: the same indices,
    // the same s (the time law at evenly spaced times of the whole line), the same poses.
    // (Up to the waypoint before it, or a little before where the stretched arm's last
    // waypoints move faster than they resolve.)
    let w = plan["waypoints"].as_array().unwrap();
    assert!(
        w.len() <= failed && w.len() + 3 > failed,
        "{} of {failed}",
        w.len()
    );
    let fraction = f(&plan["fraction"]);
    assert!((fraction - quintic((w.len() - 1) as f64 / (n - 1) as f64)).abs() < 1e-15);
    assert!(fraction < f(&problem["s"]));
    let (a, b) = (
        body["start"]["position"].clone(),
        body["goal"]["position"].clone(),
    );
    for (k, wk) in w.iter().enumerate() {
        assert_eq!(wk["index"], json!(k));
        let s = f(&wk["s"]);
        assert!(
            (s - quintic(k as f64 / (n - 1) as f64)).abs() < 1e-15,
            "{k}: {s}"
        );
        let q = seven(&wk["joints"]);
        let fk = flange_pose(&SrsRobot::LWA, &q);
        for i in 0..3 {
            let on_line = f(&a[i]) + s * (f(&b[i]) - f(&a[i]));
            assert!((f(&wk["pose"]["position"][i]) - on_line).abs() < 1e-12);
            assert!(
                (fk.position[i] - on_line).abs() < 1e-9,
                "{k}: fk off the line"
            );
        }
        assert!(within(SrsRobot::LWA.limits(), &q), "{k}: {q:?}");
    }
    // It stops there at rest, in the time the whole plan would take to get there.
    let duration = f(&plan["duration"]);
    assert!(
        (quintic(duration / 2.0) - fraction).abs() < 1e-12,
        "{duration}"
    );
    assert_eq!(f(&w[w.len() - 1]["t"]), duration);
    for end in [&w[0], &w[w.len() - 1]] {
        for member in ["velocities", "accelerations"] {
            assert!(seven(&end[member]).iter().all(|x| x.abs() < 1e-9), "{end}");
        }
    }
    let warnings = plan["warnings"].to_string();
    assert!(warnings.contains("partial plan"), "{warnings}");
}

#[tokio::test]
async fn a_partial_plans_velocities_are_its_joints_derivatives() {
    // Its waypoints are unevenly spaced in its own time (they are the whole line's): the
    // three-point derivative for uneven steps, second order, agrees with the velocities. (A
    // fixed arm angle: joints that are smooth in s, with no knots.)
    let base = start_server().await;
    let mut body = line([0.2, -0.6, 0.3], [-0.4, -0.3, 0.3], 801);
    body["arm_angle"] = json!({"strategy": "fixed", "value": 2.5});
    let (_, plan) = partial(&base, &body).await;
    let w = plan["waypoints"].as_array().unwrap();
    let (mut error, mut fastest) = (0.0f64, 0.0f64);
    for k in 1..w.len() - 1 {
        let (h1, h2) = (
            f(&w[k]["t"]) - f(&w[k - 1]["t"]),
            f(&w[k + 1]["t"]) - f(&w[k]["t"]),
        );
        let (q0, q, q1) = (
            seven(&w[k - 1]["joints"]),
            seven(&w[k]["joints"]),
            seven(&w[k + 1]["joints"]),
        );
        let v = seven(&w[k]["velocities"]);
        for j in 0..7 {
            let dq = -h2 / (h1 * (h1 + h2)) * q0[j]
                + (h2 - h1) / (h1 * h2) * q[j]
                + h1 / (h2 * (h1 + h2)) * q1[j];
            error = error.max((dq - v[j]).abs());
            fastest = fastest.max(v[j].abs());
        }
    }
    assert!(fastest > 0.1, "{fastest}");
    assert!(error < 0.01 * fastest, "{error} of {fastest}");
}

#[tokio::test]
async fn a_fixed_arm_angle_goes_as_far_as_its_limits_let_it() {
    // The fixed strategy's joints at every waypoint are the ones at that arm angle: the
    // partial plan's are exactly those, up to where a joint leaves its limits.
    let base = start_server().await;
    let mut body = line([0.2, -0.6, 0.3], [-0.4, -0.3, 0.3], 41);
    body["arm_angle"] = json!({"strategy": "fixed", "value": 2.5});
    let (problem, plan) = partial(&base, &body).await;
    assert_eq!(problem["code"], "fixed_arm_angle_infeasible");
    assert_eq!(plan["failure"]["code"], "fixed_arm_angle_infeasible");
    assert_eq!(plan["configuration"], problem["configuration"]);
    let w = plan["waypoints"].as_array().unwrap();
    assert_eq!(w.len() as u64, problem["waypoint"].as_u64().unwrap());
    let configuration = &problem["configuration"];
    for wk in w {
        let q = seven(&wk["joints"]);
        let fk = forward(&SrsRobot::LWA, &q).unwrap();
        let psi = fk.arm_angle.expect("an arm plane");
        assert!((psi - 2.5).abs() < 1e-9, "{psi}");
        assert_eq!(
            fk.configuration.shoulder.value() as i64,
            configuration["shoulder"]
        );
        assert_eq!(
            fk.configuration.elbow.value() as i64,
            configuration["elbow"]
        );
        assert_eq!(
            fk.configuration.wrist.value() as i64,
            configuration["wrist"]
        );
    }
}

#[tokio::test]
async fn a_closing_band_stops_the_plan_in_the_configuration_that_got_farthest() {
    let base = start_server().await;
    let robot = SrsRobot::LWA_TABLE_5_2;
    let body = closing_band(100);
    let (problem, plan) = partial(&base, &body).await;
    assert_eq!(problem["code"], "band_closed");
    assert_eq!(plan["failure"]["blocking_joints"], json!([6]));
    assert_eq!(plan["configuration"], problem["configuration"]);
    assert!(f(&plan["fraction"]) < f(&problem["s"]));
    for wk in plan["waypoints"].as_array().unwrap() {
        assert!(within(robot.limits(), &seven(&wk["joints"])), "{wk}");
    }
}

#[tokio::test]
async fn a_whole_plan_is_the_same_with_or_without_allow_partial() {
    let base = start_server().await;
    let body = line([0.2, -0.6, 0.3], [-0.2, -0.6, 0.3], 60);
    let (_, whole) = post(&base, "/v1/trajectories/line", &body).await;
    let mut asked = body.clone();
    asked["allow_partial"] = json!(true);
    let (status, plan) = post(&base, "/v1/trajectories/line", &asked).await;
    assert_eq!(status, 200);
    assert_eq!(plan, whole);
    assert_eq!(plan["fraction"], json!(1.0));
    assert!(plan.get("failure").is_none());
}

#[tokio::test]
async fn nothing_to_execute_is_still_the_422() {
    // Out of reach at the second waypoint: no stretch of the line to plan.
    let base = start_server().await;
    let mut body = line([0.2, -0.6, 0.3], [0.2, -30.0, 0.3], 11);
    body["allow_partial"] = json!(true);
    let (status, problem) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "out_of_reach");
    assert_eq!(problem["waypoint"], 1);
}

/// A header value's %XX escapes read back into UTF-8.
fn percent_decoded(value: &str) -> String {
    let bytes = value.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            out.push(u8::from_str_radix(&value[k + 1..k + 3], 16).unwrap());
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    String::from_utf8(out).unwrap()
}

#[tokio::test]
async fn csv_and_joint_trajectory_say_how_far_and_what_they_warn_of_in_headers() {
    let base = start_server().await;
    let mut body = out_of_reach(41);
    body["allow_partial"] = json!(true);
    let (_, plan) = post(&base, "/v1/trajectories/line", &body).await;
    let client = reqwest::Client::new();
    for (accept, format) in [
        ("text/csv", "plan"),
        ("application/json", "joint_trajectory"),
    ] {
        body["format"] = json!(format);
        let r = client
            .post(format!("{base}/v1/trajectories/line"))
            .header("accept", accept)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        let header = |name: &str| r.headers()[name].to_str().unwrap().to_string();
        assert_eq!(
            header("swivel-fraction").parse::<f64>().unwrap(),
            f(&plan["fraction"])
        );
        assert_eq!(header("swivel-failure"), "out_of_reach");
        // The plan's warnings, one header each, as the JSON plan has them.
        let warnings: Vec<String> = r
            .headers()
            .get_all("swivel-warning")
            .iter()
            .map(|v| percent_decoded(v.to_str().unwrap()))
            .collect();
        let want: Vec<String> = plan["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .collect();
        assert!(!want.is_empty());
        assert_eq!(warnings, want);
        let text = r.text().await.unwrap();
        let rows = match format {
            "plan" => text.lines().count() - 1,
            _ => serde_json::from_str::<Value>(&text).unwrap()["points"]
                .as_array()
                .unwrap()
                .len(),
        };
        assert_eq!(rows, plan["waypoints"].as_array().unwrap().len());
    }
}

#[tokio::test]
async fn the_stream_streams_a_partial_plan_and_says_so() {
    let base = start_server().await;
    let mut body = out_of_reach(41);
    body["allow_partial"] = json!(true);
    let (_, rest) = post(&base, "/v1/trajectories/line", &body).await;
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "p", "request": body, "pace": "immediate"}),
    )
    .await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    assert_eq!(started["fraction"], rest["fraction"]);
    assert_eq!(started["failure"], rest["failure"]);
    let n = started["waypoints"].as_u64().unwrap() as usize;
    assert_eq!(n, rest["waypoints"].as_array().unwrap().len());
    for k in 0..n {
        let w = next(&mut ws).await;
        assert_eq!(w["type"], "waypoint");
        assert_eq!(w["joints"], rest["waypoints"][k]["joints"]);
    }
    let done = next(&mut ws).await;
    assert_eq!(done["type"], "done", "{done}");
    assert_eq!(done["fraction"], rest["fraction"]);
    assert_eq!(done["failure"]["code"], "out_of_reach");
}

#[tokio::test]
async fn an_obstacle_that_closes_the_band_stops_the_plan_clear_of_it() {
    // A ball around the elbow circle of the X line's goal, 3 cm wider than it: the band closes
    // where the elbow can no longer keep out; the partial plan goes as far as it can, clear of
    // the ball at every waypoint.
    let base = start_server().await;
    let robot = swivel::kinematics::Robot::from(SrsRobot::LWA);
    let goal = swivel::kinematics::Pose::new(
        nalgebra::Matrix3::identity(),
        nalgebra::Vector3::new(-0.2, -0.6, 0.3),
    );
    let ik = robot.ik(&goal).unwrap();
    let points: Vec<nalgebra::Vector3<f64>> = (0..360)
        .map(|k| {
            let psi = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / 360.0;
            robot.elbow(&ik, psi)
        })
        .collect();
    let centre = points.iter().sum::<nalgebra::Vector3<f64>>() / 360.0;
    let radius = points
        .iter()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max)
        + 0.03;
    let mut body = line([0.2, -0.6, 0.3], [-0.2, -0.6, 0.3], 100);
    body["elbow_constraints"] = json!([
        {"type": "sphere", "center": [centre.x, centre.y, centre.z], "radius": radius}]);
    let (problem, plan) = partial(&base, &body).await;
    assert_eq!(problem["code"], "band_closed");
    assert_eq!(plan["failure"]["blocking_constraints"], json!([0]));
    assert!(f(&plan["fraction"]) < f(&problem["s"]));
    for w in plan["waypoints"].as_array().unwrap() {
        let elbow = forward(&SrsRobot::LWA, &seven(&w["joints"]))
            .unwrap()
            .points
            .elbow;
        assert!((elbow - centre).norm() >= radius - 1e-9, "{w}");
    }
}
