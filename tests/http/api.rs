//! The HTTP API against the real server on 127.0.0.1:0: every endpoint and every error class.

use std::f64::consts::PI;

use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};

use crate::common;
use common::{post, start_server};

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn pose_5_2() -> Value {
    json!({"position": [-0.003, 0.3, 0.5], "rotation": IDENTITY})
}

async fn post_raw(base: &str, path: &str, body: &str) -> (u16, String, Value) {
    let r = reqwest::Client::new()
        .post(format!("{base}{path}"))
        .header("content-type", "application/json")
        .body(body.to_string())
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let ct = r.headers()["content-type"].to_str().unwrap().to_string();
    (status, ct, r.json().await.unwrap())
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn joints(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

#[tokio::test]
async fn healthz_and_robots() {
    let base = start_server().await;
    let h: Value = reqwest::get(format!("{base}/healthz"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(h["status"], "ok");
    assert_eq!(h["version"], env!("CARGO_PKG_VERSION"));
    let list: Value = reqwest::get(format!("{base}/v1/robots"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let names: Vec<&str> = list["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["lwa", "lwa-strict", "iiwa7", "iiwa14"]);
    let lwa: Value = reqwest::get(format!("{base}/v1/robots/lwa"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(f(&lwa["link_lengths"]["elbow_wrist"]), 0.323);
    assert!((f(&lwa["joint_limits"]["upper"][1]) - 123f64.to_radians()).abs() < 1e-15);
    let missing = reqwest::get(format!("{base}/v1/robots/ur5")).await.unwrap();
    assert_eq!(missing.status(), 404);
    assert_eq!(
        missing.headers()["content-type"],
        "application/problem+json"
    );
}

#[tokio::test]
async fn fk_reports_pose_points_jacobian_and_arm_angle() {
    let base = start_server().await;
    let q = [
        1.5807959934815619,
        0.15768367366814737,
        0.0,
        2.106043446547256,
        PI,
        2.263727120215404,
        1.5607966601082315,
    ];
    let (s, fk) = post(&base, "/v1/fk", &json!({"joints": q})).await;
    assert_eq!(s, 200, "{fk}");
    let p = joints(&fk["pose"]["position"]);
    for (a, b) in p.iter().zip([-0.003, 0.3, 0.5]) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!(f(&fk["arm_angle"]).abs() < 1e-12);
    assert_eq!(
        fk["configuration"],
        json!({"shoulder": 1, "elbow": 1, "wrist": 1})
    );
    assert_eq!(fk["within_limits"], true);
    assert_eq!(fk["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(fk["jacobian"][0].as_array().unwrap().len(), 7);
    assert!(f(&fk["manipulability"]) > 0.0);
    assert!((f(&fk["pose"]["quaternion"]["w"]) - 1.0).abs() < 1e-12);
    assert_eq!(joints(&fk["points"]["shoulder"]), [0.0, 0.0, 0.3]);

    let (s, straight) = post(&base, "/v1/fk", &json!({"joints": [0, 0, 0, 0, 0, 0, 0]})).await;
    assert_eq!(s, 200);
    assert_eq!(straight["arm_angle"], Value::Null);
    assert_eq!(straight["singularity"]["elbow"]["singular"], true);

    let (_, out) = post(&base, "/v1/fk", &json!({"joints": [0, 3.0, 0, 0, 0, 0, 0]})).await;
    assert_eq!(out["within_limits"], false);
    assert_eq!(out["limit_violations"][0]["joint"], 2);
}

#[tokio::test]
async fn fk_batch_and_its_item_pointer() {
    let base = start_server().await;
    let (s, b) = post(
        &base,
        "/v1/fk/batch",
        &json!({"items": [[0, 0, 0, 1, 0, 0, 0], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]]}),
    )
    .await;
    assert_eq!(s, 200);
    assert_eq!(b["results"].as_array().unwrap().len(), 2);
    let (s, e) = post(
        &base,
        "/v1/fk/batch",
        &json!({"items": [[0, 0, 0, 1, 0, 0, 0], [0, 0, 0]]}),
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/items/1");
    // Too many joints is as much a shape error as too few, not a syntax error.
    let (s, e) = post(
        &base,
        "/v1/fk/batch",
        &json!({"items": [[0, 0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0, 0]]}),
    )
    .await;
    assert_eq!(s, 422, "{e}");
    assert_eq!(e["errors"][0]["pointer"], "/items/1");
    assert!(
        e["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("invalid length 8")
    );
    let many = vec![[0.0; 7]; 10_001];
    let (s, e) = post(&base, "/v1/fk/batch", &json!({"items": many})).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/items");
}

#[tokio::test]
async fn ik_at_an_arm_angle_gives_all_eight_configurations() {
    let base = start_server().await;
    let (s, ik) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_5_2(), "arm_angle": 0.0}),
    )
    .await;
    assert_eq!(s, 200, "{ik}");
    let sols = ik["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 8);
    let order = [
        [1, 1, 1],
        [1, 1, -1],
        [1, -1, 1],
        [1, -1, -1],
        [-1, 1, 1],
        [-1, 1, -1],
        [-1, -1, 1],
        [-1, -1, -1],
    ];
    for (sol, o) in sols.iter().zip(order) {
        assert_eq!(
            sol["configuration"],
            json!({"shoulder": o[0], "elbow": o[1], "wrist": o[2]})
        );
        assert!(f(&sol["residual"]["position"]) < 1e-12);
        assert!(f(&sol["residual"]["orientation"]) < 1e-12);
    }
    // The thesis' numbers (section 5.3).
    let q = joints(&sols[0]["joints"]);
    let expected = [90.5729, 9.0346, 0.0, 120.6674, 180.0, 129.7020, 89.4271];
    for (a, e) in q.iter().zip(expected) {
        let d = (a.to_degrees() - e).rem_euclid(360.0);
        assert!(d.min(360.0 - d) < 1e-4, "{} vs {e}", a.to_degrees());
    }
}

#[tokio::test]
async fn ik_without_arm_angle_uses_each_best_arm_angle() {
    let base = start_server().await;
    let (s, ik) = post(&base, "/v1/ik", &json!({"pose": pose_5_2()})).await;
    assert_eq!(s, 200);
    let sols = ik["solutions"].as_array().unwrap();
    assert!(!sols.is_empty());
    for sol in sols {
        assert_eq!(sol["within_limits"], true);
    }
    let (_, feas) = post(
        &base,
        "/v1/arm-angle/feasible",
        &json!({"pose": pose_5_2(), "configuration": {"shoulder": 1, "elbow": 1, "wrist": 1}}),
    )
    .await;
    assert!(
        (f(&sols[0]["arm_angle"]) - f(&feas["configurations"][0]["best_arm_angle"])).abs() < 1e-12
    );
}

#[tokio::test]
async fn ik_reasons_for_no_solution() {
    let base = start_server().await;
    let far = json!({"position": [0.9, 0.0, 0.3], "rotation": IDENTITY});
    let (s, r) = post(&base, "/v1/ik", &json!({"pose": far})).await;
    assert_eq!(s, 200);
    assert_eq!(r["solutions"], json!([]));
    assert_eq!(r["reason"]["code"], "out_of_reach");
    assert!(r["reason"]["detail"].as_str().unwrap().contains("0.651"));
    let folded = json!({"position": [0.1, 0.0, 0.3824], "rotation": IDENTITY});
    let (_, r) = post(&base, "/v1/ik", &json!({"pose": folded})).await;
    assert_eq!(r["reason"]["code"], "elbow_limit");
    let strict = json!({"pose": pose_5_2(), "configuration": {"shoulder": 1, "elbow": 1, "wrist": -1}, "robot": {"model": "lwa-strict"}});
    let (_, r) = post(&base, "/v1/ik", &strict).await;
    assert_eq!(r["reason"]["code"], "joint_limits");
}

#[tokio::test]
async fn ik_accepts_quaternions_and_matrices_and_projects_rotations() {
    let base = start_server().await;
    let quat =
        json!({"position": [-0.003, 0.3, 0.5], "quaternion": {"w": 1, "x": 0, "y": 0, "z": 0}});
    let matrix =
        json!({"matrix": [[1, 0, 0, -0.003], [0, 1, 0, 0.3], [0, 0, 1, 0.5], [0, 0, 0, 1]]});
    let (_, a) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_5_2(), "arm_angle": 0.5}),
    )
    .await;
    for p in [quat, matrix] {
        let (s, b) = post(&base, "/v1/ik", &json!({"pose": p, "arm_angle": 0.5})).await;
        assert_eq!(s, 200, "{b}");
        assert_eq!(a["solutions"], b["solutions"]);
    }
    let printed_y_line = json!({"position": [-0.4, -0.2, 0.5], "rotation": [[1, 0, -0.0052], [0, 1, 0], [0.0052, 0, 1]]});
    let (s, r) = post(&base, "/v1/ik", &json!({"pose": printed_y_line})).await;
    assert_eq!(s, 200);
    assert!(r["warnings"][0].as_str().unwrap().contains("projected"));
    let printed_z_line = json!({"position": [0.5, 0.1, 0.5], "rotation": [[1, 0, -0.0052], [0, -1, 0], [0.0052, 0, -1]]});
    let (s, e) = post(&base, "/v1/ik", &json!({"pose": printed_z_line})).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/pose/rotation");
    let bad_quat = json!({"position": [0, 0, 0.5], "quaternion": {"w": 2, "x": 0, "y": 0, "z": 0}});
    let (s, e) = post(&base, "/v1/ik", &json!({"pose": bad_quat})).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/pose/quaternion");
    let (s, e) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_5_2(), "arm_angle": 4.0}),
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/arm_angle");
    let (s, e) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_5_2(), "configuration": {"shoulder": 2, "elbow": 1, "wrist": 1}}),
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/configuration/shoulder");
    let (s, e) = post(&base, "/v1/ik", &json!({"pose": {"position": [0, 0, 0.5]}})).await;
    assert_eq!(s, 422, "{e}");
}

#[tokio::test]
async fn ik_batch() {
    let base = start_server().await;
    let items = json!([{"pose": pose_5_2(), "arm_angle": 0.0, "configuration": {"shoulder": 1, "elbow": 1, "wrist": 1}},
                       {"pose": {"position": [2, 0, 0], "rotation": IDENTITY}}]);
    let (s, b) = post(&base, "/v1/ik/batch", &json!({"items": items})).await;
    assert_eq!(s, 200);
    assert_eq!(b["results"][0]["solutions"].as_array().unwrap().len(), 1);
    assert_eq!(b["results"][1]["reason"]["code"], "out_of_reach");
    let bad = json!([{"pose": pose_5_2()}, {"pose": {"position": [0, 0, 1], "rotation": [[2, 0, 0], [0, 1, 0], [0, 0, 1]]}}]);
    let (s, e) = post(&base, "/v1/ik/batch", &json!({"items": bad})).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/items/1/pose/rotation");
}

#[tokio::test]
async fn feasible_sets_and_per_joint_analysis() {
    let base = start_server().await;
    let (s, r) = post(
        &base,
        "/v1/arm-angle/feasible",
        &json!({"pose": pose_5_2()}),
    )
    .await;
    assert_eq!(s, 200);
    assert!((f(&r["elbow_joint"]) - 120.6674f64.to_radians()).abs() < 1e-5);
    let configs = r["configurations"].as_array().unwrap();
    assert_eq!(configs.len(), 8);
    for c in configs {
        let iv: Vec<Vec<f64>> = c["intervals"]
            .as_array()
            .unwrap()
            .iter()
            .map(joints)
            .collect();
        for w in iv.windows(2) {
            assert!(w[0][1] < w[1][0]);
        }
        for i in &iv {
            assert!(i[0] >= -PI && i[1] <= PI && i[0] <= i[1]);
        }
        let joints_info = c["joints"].as_array().unwrap();
        assert_eq!(joints_info.len(), 7);
        assert_eq!(joints_info[1]["kind"], "cos");
        assert_eq!(joints_info[3]["kind"], "constant");
        assert_eq!(joints_info[6]["kind"], "tan");
    }
    let far = json!({"position": [0.9, 0.0, 0.3], "rotation": IDENTITY});
    let (_, r) = post(&base, "/v1/arm-angle/feasible", &json!({"pose": far})).await;
    assert_eq!(r["reason"]["code"], "out_of_reach");
    assert_eq!(r["elbow_joint"], Value::Null);
}

#[tokio::test]
async fn self_motion_profile() {
    let base = start_server().await;
    let (s, r) = post(
        &base,
        "/v1/arm-angle/profile",
        &json!({"pose": pose_5_2(), "samples": 5, "from": -2.0 * PI, "to": 2.0 * PI}),
    )
    .await;
    assert_eq!(s, 200, "{r}");
    assert_eq!(r["arm_angles"].as_array().unwrap().len(), 5);
    assert_eq!(r["joints"].as_array().unwrap().len(), 5);
    assert_eq!(r["elbow_positions"].as_array().unwrap().len(), 5);
    // psi = -2 pi, 0, 2 pi are the same arm (section 5.3).
    assert_eq!(joints(&r["joints"][0]).len(), 7);
    for k in 0..7 {
        let (a, b) = (f(&r["joints"][0][k]), f(&r["joints"][2][k]));
        let d = (a - b).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) < 1e-9);
    }
    let (s, _) = post(
        &base,
        "/v1/arm-angle/profile",
        &json!({"pose": pose_5_2(), "samples": 1}),
    )
    .await;
    assert_eq!(s, 422);
    let (s, e) = post(
        &base,
        "/v1/arm-angle/profile",
        &json!({"pose": pose_5_2(), "from": 1.0, "to": 0.5}),
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/to");
    let (_, r) = post(&base, "/v1/arm-angle/profile", &json!({"pose": pose_5_2()})).await;
    assert_eq!(r["arm_angles"].as_array().unwrap().len(), 361);
}

#[tokio::test]
async fn workspace_is_seeded() {
    let base = start_server().await;
    let body = json!({"samples": 5000, "seed": 42, "return_points": 10});
    let (s, a) = post(&base, "/v1/workspace", &body).await;
    assert_eq!(s, 200);
    let (_, b) = post(&base, "/v1/workspace", &body).await;
    assert_eq!(a, b);
    assert_eq!(a["points"].as_array().unwrap().len(), 10);
    assert!(f(&a["max_reach"]) <= 0.7334 + 1e-12);
    let (s, e) = post(&base, "/v1/workspace", &json!({"samples": 0})).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/samples");
    let (s, _) = post(&base, "/v1/workspace", &json!({"return_points": 50_001})).await;
    assert_eq!(s, 422);
}

#[tokio::test]
async fn robot_overrides_are_validated() {
    let base = start_server().await;
    let body =
        json!({"joints": [0, 0, 0, 1, 0, 0, 0], "robot": {"link_lengths": {"elbow_wrist": -1}}});
    let (s, e) = post(&base, "/v1/fk", &body).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/robot/link_lengths/elbow_wrist");
    let body = json!({"joints": [0, 0, 0, 1, 0, 0, 0], "robot": {"model": "nope"}});
    let (s, e) = post(&base, "/v1/fk", &body).await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/robot/model");
    let limits = json!({"lower": [0, 0, 0, 0, 0, 0, 0], "upper": [1, 1, 1, -1, 1, 1, 1]});
    let (s, e) = post(
        &base,
        "/v1/fk",
        &json!({"joints": [0, 0, 0, 1, 0, 0, 0], "robot": {"joint_limits": limits}}),
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(e["errors"][0]["pointer"], "/robot/joint_limits/upper/3");
    // Speed limits are checked by one rule wherever a robot appears, used or not: the same
    // answer from FK (which does not use them), a batch, and a plan (which does).
    let fast = json!({"joint_acceleration_limits": [1, 1, 1, 1, 1, 1, 1000000.0000000001]});
    let mut answers = Vec::new();
    for (path, body) in [
        (
            "/v1/fk",
            json!({"joints": [0, 0, 0, 1, 0, 0, 0], "robot": fast}),
        ),
        (
            "/v1/fk/batch",
            json!({"items": [[0, 0, 0, 1, 0, 0, 0]], "robot": fast}),
        ),
        (
            "/v1/trajectories/line",
            json!({"start": pose_5_2(), "goal": pose_5_2(), "robot": fast}),
        ),
    ] {
        let (s, e) = post(&base, path, &body).await;
        answers.push((s, e["errors"][0].clone()));
    }
    assert_eq!(answers[0].0, 422);
    assert_eq!(
        answers[0].1["pointer"],
        "/robot/joint_acceleration_limits/6"
    );
    assert!(answers.iter().all(|a| *a == answers[0]), "{answers:?}");
    let body =
        json!({"joints": [0, 0, 0, 1, 0, 0, 0], "robot": {"link_lengths": {"elbow_wrist": 0.4}}});
    let (s, r) = post(&base, "/v1/fk", &body).await;
    assert_eq!(s, 200);
    assert!(
        (f(&r["pose"]["position"][2]) - (0.3 + 0.328 + (0.4 + 0.0824) * 1f64.cos())).abs() < 1e-12
    );
}

#[tokio::test]
async fn error_classes_are_problem_json() {
    let base = start_server().await;
    let (s, ct, p) = post_raw(&base, "/v1/fk", "{\"joints\": [0, 0").await;
    assert_eq!((s, ct.as_str()), (400, "application/problem+json"));
    assert_eq!(p["status"], 400);
    assert!(
        p["type"].as_str().is_some()
            && p["title"].as_str().is_some()
            && p["detail"].as_str().is_some()
    );
    let (s, _, _) = post_raw(&base, "/v1/fk", "{\"joints\": [1e999, 0, 0, 0, 0, 0, 0]}").await;
    assert_eq!(s, 400);
    let (s, _, p) = post_raw(
        &base,
        "/v1/fk",
        "{\"joints\": [0, 0, 0, 0, 0, 0, 0], \"extra\": 1}",
    )
    .await;
    assert_eq!(s, 422);
    assert_eq!(p["errors"][0]["pointer"], "/extra");
    let (s, _, p) = post_raw(&base, "/v1/fk", "{\"joints\": [0, 0, 0, 0, 0, 0]}").await;
    assert_eq!(s, 422);
    assert_eq!(p["errors"][0]["pointer"], "/joints");
    let (s, _, _) = post_raw(&base, "/v1/fk", "[]").await;
    assert_eq!(s, 422);
    // A top-level array is not an FK request, even one that lists the members in order.
    let (s, _, p) = post_raw(&base, "/v1/fk", "[[0, 0, 0, 0, 0, 0, 0], null]").await;
    assert_eq!(s, 422);
    assert_eq!(p["errors"][0]["pointer"], "");
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("JSON object"),
        "{p}"
    );
    // A homogeneous matrix's last row must be 0 0 0 1.
    let m =
        json!({"pose": {"matrix": [[1,0,0,0.3],[0,1,0,0],[0,0,1,0.5],[0,0,0,2]]}, "arm_angle": 0});
    let (s, _) = post(&base, "/v1/ik", &m).await;
    assert_eq!(s, 422);

    let r = reqwest::get(format!("{base}/v1/nothing")).await.unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let r = reqwest::get(format!("{base}/v1/fk")).await.unwrap();
    assert_eq!(r.status(), 405);
    assert_eq!(r.headers()["content-type"], "application/problem+json");

    // Over 4 MiB, announced by Content-Length.
    let big = format!(
        "{{\"items\": [{}]}}",
        vec!["[0,0,0,0,0,0,0]"; 300_000].join(",")
    );
    assert!(big.len() > 4 * 1024 * 1024);
    let (s, ct, _) = post_raw(&base, "/v1/fk/batch", &big).await;
    assert_eq!((s, ct.as_str()), (413, "application/problem+json"));
    // Over 4 MiB, chunked, so only counting the bytes can catch it.
    let addr = base.trim_start_matches("http://");
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let head = format!(
        "POST /v1/fk/batch HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
    );
    stream.write_all(head.as_bytes()).await.unwrap();
    let chunk = vec![b' '; 64 * 1024];
    for _ in 0..70 {
        let frame = [format!("{:x}\r\n", chunk.len()).as_bytes(), &chunk, b"\r\n"].concat();
        if stream.write_all(&frame).await.is_err() {
            break;
        }
    }
    let _ = stream.write_all(b"0\r\n\r\n").await;
    let mut response = Vec::new();
    let _ = stream.read_to_end(&mut response).await;
    let text = String::from_utf8_lossy(&response);
    assert!(
        text.starts_with("HTTP/1.1 413"),
        "{}",
        &text[..text.len().min(200)]
    );
    assert!(text.contains("application/problem+json"));
}

#[tokio::test]
async fn openapi_document_is_served_and_committed() {
    let base = start_server().await;
    let served = reqwest::get(format!("{base}/openapi.json"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .expect("openapi/openapi.json is committed");
    assert!(
        served == committed,
        "openapi/openapi.json is stale: regenerate it with `cargo run --release -- openapi > openapi/openapi.json`"
    );
    let doc: Value = serde_json::from_str(&served).unwrap();
    for path in [
        "/healthz",
        "/v1/robots",
        "/v1/robots/{name}",
        "/v1/fk",
        "/v1/fk/batch",
        "/v1/ik",
        "/v1/ik/batch",
        "/v1/arm-angle/feasible",
        "/v1/arm-angle/profile",
        "/v1/workspace",
        "/openapi.json",
        "/v1/trajectories/line",
        "/v1/trajectories/stream",
    ] {
        assert!(
            doc["paths"][path].is_object(),
            "{path} missing from the document"
        );
    }
    assert_eq!(
        doc["components"]["schemas"]["FkRequest"]["properties"]["joints"]["minItems"],
        7
    );
}

fn line_body(start: [f64; 3], goal: [f64; 3], rotation: Value) -> Value {
    json!({"start": {"position": start, "rotation": rotation}, "goal": {"position": goal, "rotation": rotation}})
}

#[tokio::test]
async fn trajectories_plan_the_thesis_lines() {
    let base = start_server().await;
    let printed_y = json!([[1, 0, -0.0052], [0, 1, 0], [0.0052, 0, 1]]);
    let mut body = line_body([-0.4, -0.2, 0.5], [-0.4, 0.2, 0.5], printed_y);
    body["include"] = json!(["feasible_intervals"]);
    body["arm_angle"] = json!({"strategy": "fraction", "fraction": 0.6666666666666666});
    let (s, plan) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200, "{plan}");
    assert!(
        plan["warnings"][0]
            .as_str()
            .unwrap()
            .starts_with("start: rotation projected")
    );
    let wps = plan["waypoints"].as_array().unwrap();
    assert_eq!(wps.len(), 100);
    assert_eq!(wps[0]["t"], 0.0);
    assert_eq!(wps[99]["t"], plan["duration"]);
    assert_eq!(wps[99]["s"], 1.0);
    for w in wps {
        let psi = f(&w["arm_angle"]);
        let inside = w["feasible_intervals"]
            .as_array()
            .unwrap()
            .iter()
            .any(|i| f(&i[0]) <= psi && psi <= f(&i[1]));
        assert!(inside, "waypoint {} outside its band", w["index"]);
        assert_eq!(w["joints"].as_array().unwrap().len(), 7);
    }
    assert!(f(&plan["summary"]["max_position_error"]) < 1e-9);
    assert!(f(&plan["summary"]["max_orientation_error"]) < 1e-9);
    assert_eq!(
        plan["summary"]["max_joint_velocity"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
}

#[tokio::test]
async fn trajectory_failures_are_located_problems() {
    let base = start_server().await;
    // Speed limits with the strict policy.
    let mut body = line_body([0.2, -0.6, 0.3], [-0.2, -0.6, 0.3], json!(IDENTITY));
    body["duration"] = json!(0.05);
    body["duration_policy"] = json!("strict");
    body["robot"] = json!({"joint_velocity_limits": [1, 1, 1, 1, 1, 1, 1]});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422);
    assert_eq!(p["code"], "too_fast");
    let minimum = f(&p["minimum_duration"]);
    body["duration_policy"] = json!("stretch");
    let (s, plan) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 200);
    assert!((f(&plan["duration"]) - minimum).abs() < 1e-12);
    assert!(plan["warnings"][0].as_str().unwrap().contains("stretched"));
    // The band closes (table 5.2 limits between two poses of the arm).
    let (a, b) = common::closing_band_poses();
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| a.rotation[(i, j)]).collect())
        .collect();
    let mut body = line_body(
        [a.position.x, a.position.y, a.position.z],
        [b.position.x, b.position.y, b.position.z],
        json!(rot),
    );
    body["robot"] = json!({"model": "lwa-strict"});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422, "{p}");
    assert_eq!(p["code"], "band_closed");
    assert_eq!(p["blocking_joints"], json!([6]));
    assert!(f(&p["s"]) > 0.5 && p["waypoint"].as_u64().is_some());
    // A fixed arm angle that leaves the limits names the joints the same way (one name, one
    // meaning: `joints` is only for joints that would jump), with where and in which
    // configuration.
    body["arm_angle"] = json!({"strategy": "fixed", "value": 3.0});
    body["configuration"] = json!({"shoulder": 1, "elbow": 1, "wrist": 1});
    let (s, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422, "{p}");
    assert_eq!(p["code"], "fixed_arm_angle_infeasible", "{p}");
    assert_eq!(p["type"], "urn:swivel:problem:fixed-arm-angle-infeasible");
    let blocking = p["blocking_joints"].as_array().expect("blocking_joints");
    assert!(!blocking.is_empty(), "{p}");
    assert!(p.get("joints").is_none(), "{p}");
    assert_eq!(
        p["configuration"],
        json!({"shoulder": 1, "elbow": 1, "wrist": 1})
    );
    // Messages in the client's terms: a count's range as numbers, not a Rust type; a huge
    // number as the client wrote it.
    let mut body = line_body([0.2, -0.6, 0.3], [-0.2, -0.6, 0.3], json!(IDENTITY));
    body["waypoints"] = json!(-3);
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    let message = e["errors"][0]["message"].as_str().unwrap().to_string();
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/waypoints"))
    );
    assert!(
        !message.contains("usize") && message.contains("integer from 0"),
        "{message}"
    );
    body["waypoints"] = json!(1e300);
    let (_, e) = post(&base, "/v1/trajectories/line", &body).await;
    let message = e["errors"][0]["message"].as_str().unwrap().to_string();
    assert!(
        message.contains("1e300") && message.len() < 200,
        "{message}"
    );
    body["waypoints"] = json!(10);
    body["duration"] = json!(1e300);
    let (_, e) = post(&base, "/v1/trajectories/line", &body).await;
    let message = e["errors"][0]["message"].as_str().unwrap().to_string();
    assert!(
        message.contains("got 1e300") && message.len() < 200,
        "{message}"
    );
    // Invalid requests point at the member.
    let mut body = line_body([0.2, -0.6, 0.3], [-0.2, -0.6, 0.3], json!(IDENTITY));
    body["waypoints"] = json!(1);
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/waypoints"))
    );
    body["waypoints"] = json!(10);
    body["arm_angle"] = json!({"strategy": "fixed"});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/arm_angle/value"))
    );
    body["arm_angle"] = json!({"strategy": "fraction", "fraction": 1.5});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/arm_angle/fraction"))
    );
    body["arm_angle"] = json!({"strategy": "sideways"});
    let (s, _) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(s, 422);
    body["arm_angle"] = json!({"strategy": "continuous"});
    body["robot"] = json!({"joint_velocity_limits": [1, 1, 1, 0, 1, 1, 1]});
    let (s, e) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(
        (s, e["errors"][0]["pointer"].as_str()),
        (422, Some("/robot/joint_velocity_limits/3"))
    );
}
