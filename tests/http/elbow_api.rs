//! `elbow_constraints` over HTTP and the stream: the feasible and profile endpoints, IK, the
//! line planner, and the pointers of bad input; every answer checked with forward kinematics.

use std::f64::consts::PI;

use nalgebra::Vector3;
use serde_json::{Value, json};
use swivel::kinematics::{Configuration, Joints, Robot, Sign, SrsRobot};

use crate::common;
use common::{I, connect, next, post, send, start_server, x_line};

fn lwa() -> Robot {
    Robot::from(SrsRobot::LWA)
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn joints(v: &Value) -> Joints {
    std::array::from_fn(|j| v[j].as_f64().unwrap())
}

fn configuration(v: &Value) -> Configuration {
    let sign = |k: &str| {
        if v[k].as_i64().unwrap() > 0 {
            Sign::Positive
        } else {
            Sign::Negative
        }
    };
    Configuration::new(sign("shoulder"), sign("elbow"), sign("wrist"))
}

/// The elbow z >= `table` and, for the whole arm, 3 cm clear of a ball of 6 cm at `centre`.
fn table_and_ball(centre: Vector3<f64>, table: f64) -> Value {
    json!([
        {"type": "half_space", "normal": [0.0, 0.0, 1.0], "offset": table},
        {"type": "sphere", "center": [centre.x, centre.y, centre.z], "radius": 0.06,
         "applies_to": ["elbow", "upper_arm", "forearm"], "clearance": 0.03},
    ])
}

/// The smallest clearance of the two constraints of [`table_and_ball`] at the joints `q`, from
/// forward kinematics.
fn clearance(q: &Joints, centre: &Vector3<f64>, table: f64) -> f64 {
    let p = lwa().forward(q).unwrap().points;
    let segment = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let v = b - a;
        let t = ((centre - a).dot(&v) / v.dot(&v)).clamp(0.0, 1.0);
        (centre - (a + v * t)).norm()
    };
    let ball = segment(&p.shoulder, &p.elbow).min(segment(&p.elbow, &p.wrist)) - 0.09;
    (p.elbow.z - table).min(ball)
}

/// The table's top at Q0's pose.
const TABLE: f64 = 0.35;

const Q0: Joints = [0.3, 0.9, 0.2, 1.4, -0.3, 0.8, 0.1];

fn pose_of(q: &Joints) -> Value {
    let pose = lwa().tcp_pose(q);
    let r = pose.rotation;
    json!({"position": [pose.position.x, pose.position.y, pose.position.z],
           "rotation": [[r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                        [r[(2, 0)], r[(2, 1)], r[(2, 2)]]]})
}

/// A ball on the elbow circle of `Q0`'s pose, where its elbow is at psi = 1.
fn ball_for_q0() -> Vector3<f64> {
    let robot = lwa();
    let ik = robot.ik(&robot.tcp_pose(&Q0)).unwrap();
    robot.elbow(&ik, 1.0)
}

#[tokio::test]
async fn feasible_intervals_and_their_causes_agree_with_forward_kinematics() {
    let base = start_server().await;
    let centre = ball_for_q0();
    let (status, r) = post(
        &base,
        "/v1/arm-angle/feasible",
        &json!({"pose": pose_of(&Q0), "elbow_constraints": table_and_ball(centre, TABLE)}),
    )
    .await;
    assert_eq!(status, 200, "{r}");
    let robot = lwa();
    let ik = robot.ik(&robot.tcp_pose(&Q0)).unwrap();
    let mut constraint_causes = 0;
    for c in r["configurations"].as_array().unwrap() {
        let cfg = configuration(&c["configuration"]);
        let intervals: Vec<(f64, f64)> = c["intervals"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| (i[0].as_f64().unwrap(), i[1].as_f64().unwrap()))
            .collect();
        assert_eq!(c["constraints"].as_array().unwrap().len(), 2);
        let inside = |psi: f64| intervals.iter().any(|&(lo, hi)| psi >= lo && psi <= hi);
        let near = |psi: f64| {
            intervals
                .iter()
                .any(|&(lo, hi)| (psi - lo).abs() < 1e-7 || (psi - hi).abs() < 1e-7)
        };
        for k in 0..=4000 {
            let psi = -PI + 2.0 * PI * k as f64 / 4000.0;
            if near(psi) {
                continue;
            }
            let q = robot.solve(&ik, psi, cfg);
            let clear = clearance(&q, &centre, TABLE);
            let ok = robot.limits().violations(&q).is_empty() && clear >= 0.0;
            assert_eq!(ok, inside(psi), "{cfg} psi {psi}: clearance {clear}");
            if inside(psi) {
                assert!(clear >= -1e-9);
            }
        }
        for removed in c["removed"].as_array().unwrap() {
            let causes = removed["causes"].as_array().unwrap();
            assert!(!causes.is_empty());
            constraint_causes += causes
                .iter()
                .filter(|x| x.get("constraint").is_some())
                .count();
        }
        if let Some(best) = c["best_arm_angle"].as_f64() {
            assert!(inside(best));
            let q = robot.solve(&ik, best, cfg);
            let reported = c["best_clearance"].as_f64().unwrap();
            assert!((reported - clearance(&q, &centre, TABLE)).abs() < 1e-9);
        }
    }
    assert!(constraint_causes > 0);
}

#[tokio::test]
async fn profile_marks_where_the_constraints_hold() {
    let base = start_server().await;
    let centre = ball_for_q0();
    let (status, r) = post(
        &base,
        "/v1/arm-angle/profile",
        &json!({"pose": pose_of(&Q0), "samples": 721,
                "elbow_constraints": table_and_ball(centre, TABLE)}),
    )
    .await;
    assert_eq!(status, 200, "{r}");
    let marks = r["within_constraints"].as_array().unwrap();
    let mut cut = 0;
    for (k, q) in r["joints"].as_array().unwrap().iter().enumerate() {
        let c = clearance(&joints(q), &centre, TABLE);
        if c.abs() > 1e-9 {
            assert_eq!(marks[k].as_bool().unwrap(), c >= 0.0, "sample {k}");
        }
        cut += usize::from(c < 0.0);
    }
    assert!(cut > 0);
}

#[tokio::test]
async fn ik_returns_only_solutions_that_satisfy_the_constraints() {
    let base = start_server().await;
    let centre = ball_for_q0();
    let constraints = table_and_ball(centre, TABLE);
    for body in [
        json!({"pose": pose_of(&Q0), "elbow_constraints": constraints}),
        json!({"pose": pose_of(&Q0), "elbow_constraints": constraints,
               "seed": [1.0, 0.9, 0.2, 1.4, -0.3, 0.8, 0.1]}),
    ] {
        let (status, r) = post(&base, "/v1/ik", &body).await;
        assert_eq!(status, 200, "{r}");
        let solutions = r["solutions"].as_array().unwrap();
        assert!(!solutions.is_empty());
        for s in solutions {
            let q = joints(&s["joints"]);
            assert!(clearance(&q, &centre, TABLE) >= -1e-9, "{s}");
            assert_eq!(s["within_limits"], true);
        }
    }
    let (status, e) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_of(&Q0), "elbow_constraints": constraints, "arm_angle": 0.5}),
    )
    .await;
    assert_eq!(status, 422);
    assert_eq!(e["errors"][0]["pointer"], "/elbow_constraints");
    // A ball around the whole elbow circle: no solution, and the reason says why.
    let (_, r) = post(
        &base,
        "/v1/ik",
        &json!({"pose": pose_of(&Q0), "elbow_constraints": [
            {"type": "sphere", "center": [centre.x, centre.y, centre.z], "radius": 2.0}]}),
    )
    .await;
    assert_eq!(r["solutions"].as_array().unwrap().len(), 0);
    assert_eq!(r["reason"]["code"], "elbow_constraints");
}

#[tokio::test]
async fn bad_constraints_are_422_with_the_pointer() {
    let base = start_server().await;
    let pose = pose_of(&Q0);
    let cases = [
        (
            json!([{"type": "half_space", "normal": [0.0, 0.0, 0.0], "offset": 0.1}]),
            "/elbow_constraints/0/normal",
        ),
        (
            json!([{"type": "arm_angle", "min": 0.0, "max": 1.0},
                   {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": -0.1}]),
            "/elbow_constraints/1/radius",
        ),
        (
            json!([{"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 0.1, "clearance": -1.0}]),
            "/elbow_constraints/0/clearance",
        ),
        (
            json!([{"type": "arm_angle", "min": -4.0, "max": 1.0}]),
            "/elbow_constraints/0/min",
        ),
        (
            json!([{"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 0.1, "applies_to": []}]),
            "/elbow_constraints/0/applies_to",
        ),
        (
            Value::Array(vec![
                json!({"type": "arm_angle", "min": 0.0, "max": 1.0});
                65
            ]),
            "/elbow_constraints",
        ),
    ];
    for (constraints, pointer) in cases {
        for (path, body) in [
            (
                "/v1/arm-angle/feasible",
                json!({"pose": pose, "elbow_constraints": constraints}),
            ),
            (
                "/v1/ik",
                json!({"pose": pose, "elbow_constraints": constraints}),
            ),
            ("/v1/trajectories/line", {
                let mut l = x_line(10);
                l["elbow_constraints"] = constraints.clone();
                l
            }),
        ] {
            let (status, e) = post(&base, path, &body).await;
            assert_eq!(status, 422, "{path} {e}");
            assert_eq!(e["errors"][0]["pointer"], pointer, "{path} {e}");
        }
    }
    // A number JSON cannot hold as f64 is malformed JSON (400), as everywhere.
    let r = reqwest::Client::new()
        .post(format!("{base}/v1/ik"))
        .header("content-type", "application/json")
        .body(format!(
            r#"{{"pose": {pose}, "elbow_constraints": [{{"type": "sphere", "center": [1e999, 0, 0], "radius": 0.1}}]}}"#
        ))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 400);
}

#[tokio::test]
async fn a_line_past_an_obstacle_keeps_clear_over_rest_and_the_stream() {
    let base = start_server().await;
    let (_, free) = post(&base, "/v1/trajectories/line", &x_line(100)).await;
    let middle = v3(&free["waypoints"][50]["elbow"]);
    let centre = middle;
    let mut line = x_line(100);
    line["elbow_constraints"] = table_and_ball(centre, 0.1);
    let free_worst = free["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| clearance(&joints(&w["joints"]), &centre, 0.1))
        .fold(f64::INFINITY, f64::min);
    assert!(free_worst < -0.05);
    let (status, planned) = post(&base, "/v1/trajectories/line", &line).await;
    assert_eq!(status, 200, "{planned}");
    for w in planned["waypoints"].as_array().unwrap() {
        let c = clearance(&joints(&w["joints"]), &centre, 0.1);
        assert!(c >= -1e-9, "waypoint {}: {c}", w["index"]);
    }
    let mut ws = connect(&base).await;
    send(&mut ws, json!({"type": "plan", "id": "c", "request": line})).await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    for k in 0..100 {
        let mut w = next(&mut ws).await;
        let o = w.as_object_mut().unwrap();
        o.remove("type");
        o.remove("id");
        assert_eq!(w, planned["waypoints"][k]);
    }
    // The stream points into its request.
    let mut bad = x_line(10);
    bad["elbow_constraints"] =
        json!([{"type": "half_space", "normal": [0.0, 0.0, 0.0], "offset": 0.0}]);
    send(
        &mut ws,
        json!({"type": "plan", "id": "bad", "request": bad}),
    )
    .await;
    let mut e = next(&mut ws).await;
    while e["type"] != "error" {
        e = next(&mut ws).await;
    }
    assert_eq!(
        e["problem"]["errors"][0]["pointer"],
        "/request/elbow_constraints/0/normal"
    );
}

#[tokio::test]
async fn a_band_a_sphere_closes_is_band_closed_with_the_constraint() {
    let base = start_server().await;
    // A ball around the X line's goal elbow circle, 3 cm wider than it.
    let robot = lwa();
    let goal = swivel::kinematics::Pose::new(
        nalgebra::Matrix3::from_fn(|i, j| I[i][j]),
        Vector3::new(-0.2, -0.6, 0.3),
    );
    let ik = robot.ik(&goal).unwrap();
    let points: Vec<Vector3<f64>> = (0..360)
        .map(|k| robot.elbow(&ik, -PI + 2.0 * PI * k as f64 / 360.0))
        .collect();
    let centre = points.iter().sum::<Vector3<f64>>() / 360.0;
    let radius = points
        .iter()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max)
        + 0.03;
    let mut line = x_line(100);
    line["elbow_constraints"] = json!([
        {"type": "half_space", "normal": [0.0, 0.0, 1.0], "offset": -5.0},
        {"type": "sphere", "center": [centre.x, centre.y, centre.z], "radius": radius},
    ]);
    let (status, e) = post(&base, "/v1/trajectories/line", &line).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["code"], "band_closed", "{e}");
    assert_eq!(e["blocking_constraints"], json!([1]), "{e}");
    let s = e["s"].as_f64().unwrap();
    assert!(s > 0.0 && s < 1.0, "{e}");
}

#[tokio::test]
async fn the_readme_example_keeps_the_elbow_above_the_table_and_away_from_the_sphere() {
    let base = start_server().await;
    let mut line = x_line(100);
    line["elbow_constraints"] = json!([
        {"type": "half_space", "normal": [0, 0, 1], "offset": 0.1},
        {"type": "sphere", "center": [0.0, -0.32, 0.38], "radius": 0.06,
         "applies_to": ["elbow", "upper_arm", "forearm"], "clearance": 0.02}]);
    let centre = Vector3::new(0.0, -0.32, 0.38);
    let (_, free) = post(&base, "/v1/trajectories/line", &x_line(100)).await;
    let worst = |plan: &Value| {
        plan["waypoints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| {
                let q = joints(&w["joints"]);
                let p = lwa().forward(&q).unwrap().points;
                let segment = |a: &Vector3<f64>, b: &Vector3<f64>| {
                    let v = b - a;
                    let t = ((centre - a).dot(&v) / v.dot(&v)).clamp(0.0, 1.0);
                    (centre - (a + v * t)).norm()
                };
                let ball = segment(&p.shoulder, &p.elbow).min(segment(&p.elbow, &p.wrist)) - 0.08;
                (p.elbow.z - 0.1).min(ball)
            })
            .fold(f64::INFINITY, f64::min)
    };
    assert!(
        worst(&free) < 0.0,
        "the unconstrained plan passes the sphere"
    );
    let (status, planned) = post(&base, "/v1/trajectories/line", &line).await;
    assert_eq!(status, 200, "{planned}");
    assert!(worst(&planned) >= -1e-9);
}
