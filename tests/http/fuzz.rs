//! Fuzzing with proptest: arbitrary JSON and hostile floats (zeros, subnormals, f64::MAX,
//! huge and tiny magnitudes, and `f64::ANY` where the type allows NaN and infinities) into
//! the request parsing of every POST endpoint and into the kinematics entry points. No input
//! may panic, answer outside 200/400/413/422, or put a NaN or infinity in a response (serde
//! writes those as `null`, so a `null` where the schema has none is one).

use std::f64::consts::PI;
use std::sync::LazyLock;

use axum::body::Body;
use axum::http::Request;
use proptest::prelude::*;
use serde_json::{Value, json};
use swivel::api::{AppState, Settings, app};
use swivel::kinematics::{
    ArmAngleIk, Configuration, Pose, SrsRobot, feasible_set, forward, residual,
};
use tower::ServiceExt;

static RUNTIME: LazyLock<tokio::runtime::Runtime> = LazyLock::new(|| {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a runtime")
});

/// One application for every case: a router is cheap to clone, not to build.
static APP: LazyLock<axum::Router> =
    LazyLock::new(|| app(AppState::new(Settings::with_blocking_limit(2))));

/// Members whose schema allows `null` in a 200 answer (from `openapi/openapi.json`).
const NULLABLE: [&str; 7] = [
    "best_arm_angle",
    "best_margin",
    "arm_angle",
    "elbow_joint",
    "reason",
    "warnings",
    "feasible_intervals",
];

fn nulls(v: &Value, key: &str, out: &mut Vec<String>) {
    match v {
        Value::Null if !NULLABLE.contains(&key) => out.push(key.to_string()),
        Value::Array(items) => items.iter().for_each(|i| nulls(i, key, out)),
        Value::Object(m) => m.iter().for_each(|(k, v)| nulls(v, k, out)),
        _ => {}
    }
}

/// POST `body` in process; the status and the parsed answer, after the checks every answer
/// must pass.
fn post(path: &str, body: Vec<u8>) -> Result<(u16, Value), TestCaseError> {
    let (status, content_type, bytes) = RUNTIME.block_on(async {
        let response = APP
            .clone()
            .oneshot(
                Request::post(path)
                    .header("content-type", "application/json")
                    .body(Body::from(body))
                    .expect("a request"),
            )
            .await
            .expect("infallible");
        let status = response.status().as_u16();
        let content_type = response
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap_or("").to_string())
            .unwrap_or_default();
        let bytes = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .expect("a body");
        (status, content_type, bytes)
    });
    prop_assert!(
        [200, 400, 413, 422].contains(&status),
        "{path}: status {status}: {}",
        String::from_utf8_lossy(&bytes)
    );
    let value: Value = serde_json::from_slice(&bytes)
        .map_err(|e| TestCaseError::fail(format!("{path}: answer is not JSON ({e})")))?;
    if status == 200 {
        prop_assert_eq!(content_type.as_str(), "application/json");
        let mut found = Vec::new();
        nulls(&value, "", &mut found);
        prop_assert!(
            found.is_empty(),
            "{path}: null (NaN or infinity?) at {found:?}: {value}"
        );
    } else {
        prop_assert_eq!(content_type.as_str(), "application/problem+json");
        prop_assert_eq!(value["status"].as_u64(), Some(u64::from(status)));
        prop_assert!(value["detail"].is_string());
    }
    Ok((status, value))
}

fn post_json(path: &str, body: &Value) -> Result<(u16, Value), TestCaseError> {
    post(path, serde_json::to_vec(body).expect("serialisable"))
}

/// Every POST operation of the committed OpenAPI document, so a new endpoint is fuzzed too.
static POSTS: LazyLock<Vec<String>> = LazyLock::new(|| {
    let doc: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .expect("openapi/openapi.json"),
    )
    .expect("the document is JSON");
    let posts: Vec<String> = doc["paths"]
        .as_object()
        .expect("paths")
        .iter()
        .filter(|(_, ops)| ops.get("post").is_some())
        .map(|(path, _)| path.clone())
        .collect();
    assert!(posts.len() >= 8, "POST operations: {posts:?}");
    posts
});

/// Floats a careless parser or formula trips on, and any finite float (JSON has no others).
fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![
            0.0,
            -0.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e300,
            -1e300,
            1e-300,
            PI,
            -PI,
            2.0 * PI,
            1.0 + f64::EPSILON,
            1e6,
        ]),
        -4.0..4.0f64,
        any::<f64>().prop_filter("JSON numbers are finite", |x| x.is_finite()),
    ]
}

/// Any JSON document, numbers hostile.
fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        hostile().prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        any::<u64>().prop_map(|x| json!(x)),
        "[a-z_/]{0,12}".prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 48, 8, |inner| {
        let key = prop::sample::select(vec![
            "joints",
            "pose",
            "position",
            "rotation",
            "quaternion",
            "matrix",
            "robot",
            "items",
            "samples",
            "seed",
            "start",
            "goal",
            "waypoints",
            "duration",
            "arm_angle",
            "w",
            "x",
            "y",
            "z",
            "model",
            "link_lengths",
            "strategy",
            "from",
            "to",
            "configuration",
        ])
        .prop_map(str::to_string);
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::btree_map(key, inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// A pose the server should take (unit quaternion, modest position) or one it should refuse.
fn pose() -> impl Strategy<Value = Value> {
    let unit = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_filter_map(
        "non-zero",
        |(w, x, y, z)| {
            let n = (w * w + x * x + y * y + z * z).sqrt();
            (n > 1e-3).then(|| json!({"w": w / n, "x": x / n, "y": y / n, "z": z / n}))
        },
    );
    let wild = (hostile(), hostile(), hostile(), hostile())
        .prop_map(|(w, x, y, z)| json!({"w": w, "x": x, "y": y, "z": z}));
    // Mostly in front of the shoulder (z = 0.31 m), where many orientations are reachable.
    let position = prop_oneof![
        4 => (0.15..0.45f64, -0.3..0.3f64, 0.1..0.6f64).prop_map(|(x, y, z)| json!([x, y, z])),
        1 => prop::array::uniform3(hostile()).prop_map(|p| json!(p)),
    ];
    (position, prop_oneof![3 => unit, 1 => wild])
        .prop_map(|(position, quaternion)| json!({"position": position, "quaternion": quaternion}))
}

/// A robot member with hostile parts.
fn robot() -> impl Strategy<Value = Value> {
    prop_oneof![
        3 => Just(Value::Null),
        1 => hostile().prop_map(|d| json!({"link_lengths": {"shoulder_elbow": d}})),
        1 => prop::array::uniform7(hostile()).prop_map(|v| json!({"joint_velocity_limits": v})),
        1 => (hostile(), hostile())
            .prop_map(|(a, b)| json!({"joint_limits": {"lower": vec![a; 7], "upper": vec![b; 7]}})),
    ]
}

/// The generators are not all refused: a good share of the structured requests reach the
/// maths and are answered 200 (else the properties above would hold vacuously).
#[test]
fn structured_requests_reach_the_maths() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let mut answered = std::collections::BTreeMap::<&str, (u32, u32)>::new();
    for _ in 0..60 {
        let start = pose().new_tree(&mut runner).unwrap().current();
        let goal = pose().new_tree(&mut runner).unwrap().current();
        let q = prop::array::uniform7(hostile())
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let robot = robot().new_tree(&mut runner).unwrap().current();
        for (path, body) in [
            ("/v1/fk", json!({"joints": q})),
            ("/v1/ik", json!({"pose": start, "robot": robot})),
            ("/v1/arm-angle/feasible", json!({"pose": start})),
            (
                "/v1/trajectories/line",
                json!({"start": start, "goal": goal, "waypoints": 8}),
            ),
            ("/v1/workspace", json!({"samples": 50, "robot": robot})),
        ] {
            let (status, _) = post_json(path, &body).unwrap();
            let e = answered.entry(path).or_default();
            e.1 += 1;
            if status == 200 {
                e.0 += 1;
            }
        }
    }
    for (path, (ok, all)) in answered {
        assert!(ok * 10 >= all, "{path}: only {ok} of {all} answered 200");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn any_json_to_any_endpoint(body in any_json(), which in 0..POSTS.len()) {
        post_json(&POSTS[which], &body)?;
    }

    #[test]
    fn any_bytes_to_any_endpoint(body in prop::collection::vec(any::<u8>(), 0..256), which in 0..POSTS.len()) {
        post(&POSTS[which], body)?;
    }

    #[test]
    fn hostile_joints_and_robots_to_fk(q in prop::array::uniform7(hostile()), robot in robot()) {
        post_json("/v1/fk", &json!({"joints": q, "robot": robot}))?;
        post_json("/v1/fk/batch", &json!({"items": [q, q], "robot": robot}))?;
    }

    #[test]
    fn hostile_poses_to_ik_and_the_arm_angle(pose in pose(), psi in hostile(), robot in robot()) {
        post_json("/v1/ik", &json!({"pose": pose, "arm_angle": psi, "robot": robot}))?;
        post_json("/v1/ik", &json!({"pose": pose}))?;
        post_json(
            "/v1/ik/batch",
            &json!({"items": [{"pose": pose, "arm_angle": psi}, {"pose": pose}], "robot": robot}),
        )?;
        post_json("/v1/arm-angle/feasible", &json!({"pose": pose, "robot": robot}))?;
        post_json(
            "/v1/arm-angle/profile",
            &json!({"pose": pose, "samples": 16, "from": psi.clamp(-12.0, 0.0), "to": 1.0}),
        )?;
    }

    #[test]
    fn hostile_lines(start in pose(), goal in pose(), waypoints in 2usize..24, duration in hostile(), robot in robot()) {
        post_json(
            "/v1/trajectories/line",
            &json!({"start": start, "goal": goal, "waypoints": waypoints, "robot": robot}),
        )?;
        post_json(
            "/v1/trajectories/line",
            &json!({"start": start, "goal": goal, "waypoints": waypoints, "duration": duration}),
        )?;
    }

    #[test]
    fn hostile_workspaces(samples in 0usize..400, seed in prop_oneof![0u64..1 << 53, any::<u64>()], robot in robot()) {
        post_json("/v1/workspace", &json!({"samples": samples, "seed": seed, "robot": robot}))?;
    }

    #[test]
    fn forward_takes_any_float(q in prop::array::uniform7(any::<f64>())) {
        match forward(&SrsRobot::LWA, &q) {
            Ok(f) => {
                prop_assert!(q.iter().all(|x| x.is_finite()));
                prop_assert!(f.pose.position.iter().all(|x| x.is_finite()));
                prop_assert!(f.pose.rotation.iter().all(|x| x.is_finite()));
                prop_assert!(f.manipulability.is_finite());
            }
            Err(_) => prop_assert!(q.iter().any(|x| !x.is_finite())),
        }
    }

    #[test]
    fn poses_take_any_float(p in prop::array::uniform3(any::<f64>()), q in prop::array::uniform4(any::<f64>()), psi in any::<f64>()) {
        let Ok(checked) = Pose::from_quaternion(p, q) else { return Ok(()) };
        let pose = checked.pose;
        prop_assert!(pose.position.iter().chain(pose.rotation.iter()).all(|x| x.is_finite()));
        // Whatever the pose, inverse kinematics answers or says it is out of reach.
        if let Ok(ik) = ArmAngleIk::new(&SrsRobot::LWA, &pose) {
            for c in Configuration::ALL {
                let set = feasible_set(&ik, SrsRobot::LWA.limits(), c);
                for &(lo, hi) in set.intervals.intervals() {
                    prop_assert!(lo.is_finite() && hi.is_finite() && lo <= hi);
                }
            }
            if psi.is_finite() {
                for q in ik.solve_all(psi) {
                    prop_assert!(q.iter().all(|x| x.is_finite()), "{q:?}");
                    let (dp, _) = residual(&SrsRobot::LWA, &pose, &q);
                    prop_assert!(dp < 1e-9 * (1.0 + pose.position.norm()), "residual {dp}");
                }
            }
        }
    }
}
