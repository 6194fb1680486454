//! Real robots against independent truth: the built-in iiwa models against the forward
//! kinematics of their URDF chains (a chain of transforms evaluated here from the fixtures'
//! origins and axes, not the DH code), inverse kinematics mapped back through those chains,
//! the LWA unchanged, and tool and base frames over HTTP (FK(IK) and straight TCP lines).

use crate::common;

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use swivel::kinematics::{
    Configuration, JointMap, Joints, Pose, Robot, SrsRobot, flange_pose, model,
};
use swivel::planning::{LineRequest, plan_robot};

/// A URDF's serial chain from its root to `tip`, evaluated as the product of each joint's
/// origin (xyz, then rpy as Rz(yaw) Ry(pitch) Rx(roll)) and its rotation about its axis.
pub struct UrdfChain {
    /// (origin, axis; `None` for a fixed joint), root first.
    steps: Vec<(Pose, Option<Vector3<f64>>)>,
}

impl UrdfChain {
    /// The chain of the fixture `file` (in tests/data) to `tip`.
    pub fn load(file: &str, tip: &str) -> Self {
        let text = std::fs::read_to_string(format!("tests/data/{file}")).unwrap();
        let robot = urdf_rs::read_from_string(&text).unwrap();
        let mut steps = Vec::new();
        let mut link = tip.to_string();
        while let Some(j) = robot.joints.iter().find(|j| j.child.link == link) {
            let [x, y, z] = *j.origin.xyz;
            let [roll, pitch, yaw] = *j.origin.rpy;
            let origin = Pose::new(
                Rotation3::from_euler_angles(roll, pitch, yaw).into_inner(),
                Vector3::new(x, y, z),
            );
            let axis = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    let [a, b, c] = *j.axis.xyz;
                    Some(Vector3::new(a, b, c))
                }
                ref other => panic!("fixture joint type {other:?}"),
            };
            steps.push((origin, axis));
            link = j.parent.link.clone();
        }
        steps.reverse();
        UrdfChain { steps }
    }

    /// The tip's pose in the root frame at joint angles `q` (one per moving joint).
    pub fn fk(&self, q: &[f64]) -> Pose {
        let mut rotation = Matrix3::identity();
        let mut position = Vector3::zeros();
        let mut k = 0;
        for (origin, axis) in &self.steps {
            position += rotation * origin.position;
            rotation *= origin.rotation;
            if let Some(a) = axis {
                rotation *= Rotation3::from_axis_angle(&Unit::new_normalize(*a), q[k]).into_inner();
                k += 1;
            }
        }
        assert_eq!(k, q.len(), "one angle per moving joint");
        Pose::new(rotation, position)
    }
}

fn random_joints(rng: &mut ChaCha8Rng, robot: &Robot) -> Joints {
    let l = robot.limits();
    std::array::from_fn(|j| rng.random_range(l.lower[j]..l.upper[j]))
}

fn pose_error(a: &Pose, b: &Pose) -> f64 {
    let (dp, dr) = a.distance(b);
    dp.max(dr)
}

#[test]
fn iiwa_models_equal_their_urdf_chains_at_200_random_joint_vectors() {
    for (name, file) in [("iiwa7", "iiwa7.urdf"), ("iiwa14", "iiwa14.urdf")] {
        let robot = model(name).unwrap().robot();
        let chain = UrdfChain::load(file, "link_ee");
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..200 {
            let q = random_joints(&mut rng, &robot);
            let e = pose_error(&robot.tcp_pose(&q), &chain.fk(&q));
            assert!(e < 1e-12, "{name} at {q:?}: {e:e}");
        }
    }
}

#[test]
fn the_iiwa_joint_4_is_reversed_against_the_dh_model() {
    // Without the reversal, a bent A4 would put the elbow on the wrong side.
    let robot = model("iiwa7").unwrap().robot();
    let chain = UrdfChain::load("iiwa7.urdf", "link_ee");
    let q = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let dh_as_is = flange_pose(robot.model(), &q);
    assert!(pose_error(&dh_as_is, &chain.fk(&q)) > 0.1);
    assert!(pose_error(&robot.tcp_pose(&q), &chain.fk(&q)) < 1e-12);
}

#[test]
fn iiwa_ik_at_random_poses_maps_back_through_the_urdf_chain() {
    for (name, file) in [("iiwa7", "iiwa7.urdf"), ("iiwa14", "iiwa14.urdf")] {
        let robot = model(name).unwrap().robot();
        let chain = UrdfChain::load(file, "link_ee");
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..50 {
            let pose = chain.fk(&random_joints(&mut rng, &robot));
            let ik = robot.ik(&pose).unwrap();
            let psi = rng.random_range(-PI..PI);
            for c in Configuration::ALL {
                let q = robot.solve(&ik, psi, c);
                let e = pose_error(&chain.fk(&q), &pose);
                assert!(e < 1e-10, "{name} {c} psi {psi}: {e:e}");
                assert_eq!(robot.forward(&q).unwrap().configuration, c);
            }
        }
    }
}

#[test]
fn the_lwa_is_unchanged() {
    let lwa = model("lwa").unwrap().robot();
    assert_eq!(lwa.model(), &SrsRobot::LWA);
    assert_eq!(lwa.joint_map(), &JointMap::IDENTITY);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..100 {
        let q = random_joints(&mut rng, &lwa);
        assert_eq!(lwa.tcp_pose(&q), flange_pose(&SrsRobot::LWA, &q));
        let fk = lwa.forward(&q).unwrap();
        let dh = swivel::kinematics::forward(&SrsRobot::LWA, &q).unwrap();
        assert_eq!(fk.pose, dh.pose);
        assert_eq!(fk.jacobian, dh.jacobian);
        let ik = lwa.ik(&fk.pose).unwrap();
        for c in Configuration::ALL {
            let dh_ik = swivel::kinematics::ArmAngleIk::new(&SrsRobot::LWA, &dh.pose).unwrap();
            assert_eq!(lwa.solve(&ik, 0.4, c), dh_ik.solve(0.4, c));
        }
    }
}

fn gripper() -> Pose {
    Pose::new(
        Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner(),
        Vector3::new(0.01, -0.02, 0.15),
    )
}

fn table() -> Pose {
    Pose::new(
        Rotation3::from_euler_angles(0.0, PI / 2.0, 0.4).into_inner(),
        Vector3::new(1.0, -0.5, 0.8),
    )
}

fn iiwa_with(tool: Pose, base: Pose) -> Robot {
    let m = model("iiwa7").unwrap();
    let joints = JointMap {
        directions: m.directions,
        offsets: [0.0; 7],
    };
    Robot::new(m.links, m.limits, joints, tool, base).unwrap()
}

/// Distance of `p` from the line through `a` and `b`.
fn off_line(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let u = (b - a).normalize();
    let d = p - a;
    (d - u * d.dot(&u)).norm()
}

#[test]
fn a_tool_offset_plans_a_straight_tcp_line_and_a_curved_flange_path() {
    let robot = iiwa_with(gripper(), table());
    let chain = UrdfChain::load("iiwa7_gripper.urdf", "link_ee");
    let start = robot.tcp_pose(&[0.3, 0.6, 0.1, -1.2, 0.2, 0.9, 0.0]);
    let turn = Rotation3::from_euler_angles(0.5, 0.0, 0.0).into_inner();
    let goal = Pose::new(
        start.rotation * turn,
        start.position + robot.base().rotation * Vector3::new(-0.1, 0.15, 0.05),
    );
    let plan = plan_robot(
        &robot,
        &LineRequest::new(start, goal),
        &AtomicBool::new(false),
    )
    .unwrap();
    let mut flange_off_line: f64 = 0.0;
    let flange = |q: &Joints| {
        robot
            .base()
            .compose(&flange_pose(robot.model(), &robot.to_model_joints(q)))
    };
    let (fa, fb) = (
        flange(&plan.waypoints[0].joints),
        flange(&plan.waypoints[99].joints),
    );
    for w in &plan.waypoints {
        // The URDF chain with the gripper's tip, in the base frame, is the TCP.
        let tcp = robot.base().compose(&chain.fk(&w.joints));
        assert!(pose_error(&tcp, &w.pose) < 1e-9, "{}", w.index);
        assert!(off_line(&tcp.position, &start.position, &goal.position) < 1e-9);
        flange_off_line = flange_off_line.max(off_line(
            &flange(&w.joints).position,
            &fa.position,
            &fb.position,
        ));
    }
    assert!(flange_off_line > 1e-3, "{flange_off_line}");
}

fn http() -> reqwest::Client {
    reqwest::Client::new()
}

async fn post(base: &str, path: &str, body: &Value) -> (u16, Value) {
    let r = http()
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

fn pose_of(v: &Value) -> Pose {
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    let r: Vec<Vec<f64>> = serde_json::from_value(v["rotation"].clone()).unwrap();
    Pose::new(
        Matrix3::from_fn(|i, j| r[i][j]),
        Vector3::new(p[0], p[1], p[2]),
    )
}

fn gripper_robot_json() -> Value {
    json!({
        "model": "iiwa7",
        "tool": {"position": [0.01, -0.02, 0.15], "rotation": rows(&gripper().rotation)},
        "base": {"position": [1.0, -0.5, 0.8], "rotation": rows(&table().rotation)},
    })
}

fn rows(m: &Matrix3<f64>) -> Value {
    json!(
        (0..3)
            .map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    )
}

#[tokio::test]
async fn fk_of_ik_is_the_pose_with_tool_and_base_over_http() {
    let base = common::start_server().await;
    let robot = gripper_robot_json();
    let q = [0.3, 0.6, 0.1, -1.2, 0.2, 0.9, 0.0];
    let (status, fk) = post(&base, "/v1/fk", &json!({"joints": q, "robot": robot})).await;
    assert_eq!(status, 200, "{fk}");
    let pose = pose_of(&fk["pose"]);
    let truth = iiwa_with(gripper(), table());
    assert!(pose_error(&pose, &truth.tcp_pose(&q)) < 1e-12);
    // The elbow is in the world: the same as the base applied to the model's.
    let elbow: Vec<f64> = serde_json::from_value(fk["points"]["elbow"].clone()).unwrap();
    assert!((elbow[2] - truth.forward(&q).unwrap().points.elbow.z).abs() < 1e-12);
    assert!(fk["configuration"]["elbow"] == json!(-1));
    let (status, ik) = post(
        &base,
        "/v1/ik",
        &json!({
            "pose": {"position": fk["pose"]["position"], "rotation": fk["pose"]["rotation"]},
            "robot": robot,
            "arm_angle": 0.3,
        }),
    )
    .await;
    assert_eq!(status, 200, "{ik}");
    let solutions = ik["solutions"].as_array().unwrap();
    assert_eq!(solutions.len(), 8);
    for s in solutions {
        let qs: Joints = serde_json::from_value(s["joints"].clone()).unwrap();
        let (_, back) = post(&base, "/v1/fk", &json!({"joints": qs, "robot": robot})).await;
        assert!(pose_error(&pose_of(&back["pose"]), &pose) < 1e-10);
        assert_eq!(back["configuration"], s["configuration"]);
        assert!(s["residual"]["position"].as_f64().unwrap() < 1e-12);
    }
}

#[tokio::test]
async fn the_iiwa_models_are_listed_with_their_speeds_and_plans_keep_to_them() {
    let base = common::start_server().await;
    let list: Value = http()
        .get(format!("{base}/v1/robots/iiwa14"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["joint_names"][3], "A4");
    assert_eq!(
        list["joint_directions"],
        json!([1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
    );
    assert!((list["link_lengths"]["shoulder_elbow"].as_f64().unwrap() - 0.42).abs() < 1e-15);
    let speeds: Joints = serde_json::from_value(list["joint_velocity_limits"].clone()).unwrap();
    assert!((speeds[3] - 75f64.to_radians()).abs() < 1e-15);
    let i = [[1, 0, 0], [0, -1, 0], [0, 0, -1]];
    let (status, plan) = post(
        &base,
        "/v1/trajectories/line",
        &json!({
            "start": {"position": [0.5, -0.4, 0.3], "rotation": i},
            "goal": {"position": [0.5, 0.4, 0.3], "rotation": i},
            "duration": 0.1,
            "robot": {"model": "iiwa14"},
        }),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    assert!(plan["warnings"][0].as_str().unwrap().contains("stretched"));
    let max: Joints =
        serde_json::from_value(plan["summary"]["max_joint_velocity"].clone()).unwrap();
    for j in 0..7 {
        assert!(
            max[j] <= speeds[j] * (1.0 + 1e-9),
            "joint {}: {} > {}",
            j + 1,
            max[j],
            speeds[j]
        );
    }
    assert!(plan["duration"].as_f64().unwrap() > 0.1);
}

#[tokio::test]
async fn bad_directions_offsets_names_and_inexact_frames_are_refused_with_pointers() {
    let base = common::start_server().await;
    let q = [0.0; 7];
    for (robot, pointer) in [
        (
            json!({"joint_directions": [1, 1, 1, 0, 1, 1, 1]}),
            "/robot/joint_directions/3",
        ),
        (
            json!({"joint_offsets": [0, 4, 0, 0, 0, 0, 0]}),
            "/robot/joint_offsets/1",
        ),
        (
            json!({"joint_offsets": [0, 1, 0, 0, 0, 0, 0]}),
            "/robot/joint_offsets/1",
        ),
        (
            json!({"tool": {"position": [0, 0, 0.1], "rotation": [[1, 0, 0], [0, 1, 1e-6], [0, 0, 1]]}}),
            "/robot/tool",
        ),
        (
            json!({"joint_names": ["a1", "a2", "a3", "a4", "a5", "a2", "a7"]}),
            "/robot/joint_names/5",
        ),
    ] {
        let (status, p) = post(&base, "/v1/fk", &json!({"joints": q, "robot": robot})).await;
        assert_eq!(status, 422, "{robot}: {p}");
        assert_eq!(p["errors"][0]["pointer"], pointer, "{p}");
    }
}

async fn import(base: &str, file: &str, query: &str) -> (u16, Value) {
    let text = std::fs::read_to_string(format!("tests/data/{file}")).unwrap();
    let r = http()
        .post(format!("{base}/v1/robots/urdf{query}"))
        .header("content-type", "application/xml")
        .body(text)
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

/// The imported description's FK (over HTTP) against the URDF chain's at random joints.
async fn assert_fk_matches(base: &str, robot: &Value, chain: &UrdfChain, seed: u64) {
    let limits: Vec<Vec<f64>> = vec![
        serde_json::from_value(robot["joint_limits"]["lower"].clone()).unwrap(),
        serde_json::from_value(robot["joint_limits"]["upper"].clone()).unwrap(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let items: Vec<Joints> = (0..200)
        .map(|_| std::array::from_fn(|j| rng.random_range(limits[0][j]..limits[1][j])))
        .collect();
    let (status, fk) = post(
        base,
        "/v1/fk/batch",
        &json!({"items": items, "robot": robot}),
    )
    .await;
    assert_eq!(status, 200, "{fk}");
    for (q, r) in items.iter().zip(fk["results"].as_array().unwrap()) {
        let e = pose_error(&pose_of(&r["pose"]), &chain.fk(q));
        assert!(e < 1e-12, "{q:?}: {e:e}");
    }
}

#[tokio::test]
async fn importing_the_iiwa_urdfs_gives_descriptions_whose_fk_is_the_urdfs() {
    let base = common::start_server().await;
    for (name, file) in [("iiwa7", "iiwa7.urdf"), ("iiwa14", "iiwa14.urdf")] {
        let (status, robot) = import(&base, file, "").await;
        assert_eq!(status, 200, "{robot}");
        let m = model(name).unwrap();
        assert_eq!(
            robot["joint_directions"],
            json!(m.directions.map(|d| d.value()))
        );
        assert_eq!(
            robot["joint_offsets"],
            json!([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        );
        assert_eq!(robot["joint_names"], json!(m.joint_names));
        assert!(
            robot["tool"].is_null() && robot["base"].is_null(),
            "{robot}"
        );
        let l = &robot["link_lengths"];
        for (key, value) in [
            ("base_shoulder", m.links.base_shoulder),
            ("shoulder_elbow", m.links.shoulder_elbow),
            ("elbow_wrist", m.links.elbow_wrist),
            ("wrist_tool", m.links.wrist_tool),
        ] {
            assert!(
                (l[key].as_f64().unwrap() - value).abs() < 1e-12,
                "{name} {key}"
            );
        }
        let speeds: Joints =
            serde_json::from_value(robot["joint_velocity_limits"].clone()).unwrap();
        for (got, want) in speeds.iter().zip(m.velocity_limits.unwrap()) {
            assert!((got - want).abs() < 1e-12, "{name}: {got} {want}");
        }
        assert_fk_matches(&base, &robot, &UrdfChain::load(file, "link_ee"), 5).await;
    }
}

#[tokio::test]
async fn an_imported_gripper_becomes_the_tool_and_another_tip_shortens_the_flange() {
    let base = common::start_server().await;
    let (status, robot) = import(&base, "iiwa7_gripper.urdf", "").await;
    assert_eq!(status, 200, "{robot}");
    assert!(!robot["tool"].is_null(), "{robot}");
    // The tip's distance from the wrist along axis 7 is the flange's; the rest is the tool.
    assert!((robot["link_lengths"]["wrist_tool"].as_f64().unwrap() - 0.276).abs() < 1e-12);
    let tool: Vec<f64> = serde_json::from_value(robot["tool"]["position"].clone()).unwrap();
    for (k, v) in [0.01, -0.02, 0.0].iter().enumerate() {
        assert!((tool[k] - v).abs() < 1e-12, "{tool:?}");
    }
    assert_fk_matches(
        &base,
        &robot,
        &UrdfChain::load("iiwa7_gripper.urdf", "link_ee"),
        6,
    )
    .await;
    let (status, robot) = import(&base, "iiwa7.urdf", "?tip=link_7").await;
    assert_eq!(status, 200, "{robot}");
    assert!((robot["link_lengths"]["wrist_tool"].as_f64().unwrap() - 0.091).abs() < 1e-12);
    assert_fk_matches(&base, &robot, &UrdfChain::load("iiwa7.urdf", "link_7"), 8).await;
    let (status, p) = import(&base, "iiwa7.urdf", "?tip=gripper").await;
    assert_eq!(
        (status, p["errors"][0]["pointer"].clone()),
        (422, json!("/tip")),
        "{p}"
    );
}

#[tokio::test]
async fn a_chain_that_is_not_srs_and_a_broken_document_get_their_errors() {
    let base = common::start_server().await;
    let (status, p) = import(&base, "kinova_gen3_like.urdf", "").await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["code"], "not_srs");
    assert_eq!(p["joint"], "joint_3");
    assert_eq!(p["misses"], "shoulder");
    assert!(
        (p["offset"].as_f64().unwrap() - 0.0118).abs() < 1e-12,
        "{p}"
    );
    assert!(p["detail"].as_str().unwrap().contains("joint_3"));
    for broken in [
        "<robot name=\"x\"><link name=\"a\"></robot>",
        "not xml at all",
        "",
    ] {
        let r = http()
            .post(format!("{base}/v1/robots/urdf"))
            .header("content-type", "text/xml")
            .body(broken)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 400, "{broken}");
        assert_eq!(r.headers()["content-type"], "application/problem+json");
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["type"], "urn:swivel:problem:malformed-document");
    }
}

#[tokio::test]
async fn an_import_whose_zero_is_bent_gets_an_offset_and_keeps_the_urdfs_joints() {
    let base = common::start_server().await;
    let (status, robot) = import(&base, "bent_arm.urdf", "").await;
    assert_eq!(status, 200, "{robot}");
    let offsets: Joints = serde_json::from_value(robot["joint_offsets"].clone()).unwrap();
    assert!((offsets[3] - PI / 2.0).abs() < 1e-12, "{offsets:?}");
    assert_eq!(robot["joint_directions"][3], json!(-1.0));
    let chain = UrdfChain::load("bent_arm.urdf", "tcp");
    assert_fk_matches(&base, &robot, &chain, 9).await;
    // IK answers in the URDF's joints: the chain maps them back to the pose, within limits.
    let q0 = [0.2, 0.4, -0.3, 0.6, 0.5, -0.7, 0.1];
    let pose = chain.fk(&q0);
    let request = json!({
        "pose": {"position": [pose.position.x, pose.position.y, pose.position.z],
                 "rotation": rows(&pose.rotation)},
        "robot": robot,
    });
    let (status, ik) = post(&base, "/v1/ik", &request).await;
    assert_eq!(status, 200, "{ik}");
    let solutions = ik["solutions"].as_array().unwrap();
    assert!(!solutions.is_empty(), "{ik}");
    for s in solutions {
        let q: Joints = serde_json::from_value(s["joints"].clone()).unwrap();
        assert!(pose_error(&chain.fk(&q), &pose) < 1e-10);
        assert!(q[3].abs() <= 80f64.to_radians() + 1e-12, "{q:?}");
        assert_eq!(s["within_limits"], json!(true));
    }
}

#[tokio::test]
async fn a_ros_style_iiwa_urdf_on_a_wall_imports_as_the_iiwa7_with_its_mount_as_base() {
    let base = common::start_server().await;
    let (status, robot) = import(&base, "iiwa7_wall.urdf", "").await;
    assert_eq!(status, 200, "{robot}");
    let m = model("iiwa7").unwrap();
    assert_eq!(
        robot["joint_directions"],
        json!(m.directions.map(|d| d.value()))
    );
    let offsets: Joints = serde_json::from_value(robot["joint_offsets"].clone()).unwrap();
    assert!(offsets.iter().all(|o| o.abs() < 1e-12), "{offsets:?}");
    for (key, value) in [
        ("base_shoulder", m.links.base_shoulder),
        ("shoulder_elbow", m.links.shoulder_elbow),
        ("elbow_wrist", m.links.elbow_wrist),
        ("wrist_tool", m.links.wrist_tool),
    ] {
        assert!(
            (robot["link_lengths"][key].as_f64().unwrap() - value).abs() < 1e-12,
            "{key}"
        );
    }
    let mount: Vec<f64> = serde_json::from_value(robot["base"]["position"].clone()).unwrap();
    for (k, v) in [0.0, 0.05, 1.0].iter().enumerate() {
        assert!((mount[k] - v).abs() < 1e-12, "{mount:?}");
    }
    assert_fk_matches(
        &base,
        &robot,
        &UrdfChain::load("iiwa7_wall.urdf", "link_ee"),
        10,
    )
    .await;
}

#[tokio::test]
async fn the_imported_wall_iiwa_plans_from_its_home_pose() {
    // [0, 30, 0, 60, 0, 45, 0] deg puts the wrist point exactly over the base axis (the arm
    // angle's own singularity); the import's joint offsets of 1e-16 then decide on which side
    // the reference lies, and the start's arm angle once came out pi away from the one the
    // planner solves in ("the solver does not give these joints back, off by 1.255 rad").
    let base = common::start_server().await;
    let (_, robot) = import(&base, "iiwa7_wall.urdf", "").await;
    let home: Joints = [0.0, 30.0, 0.0, 60.0, 0.0, 45.0, 0.0].map(|d: f64| d.to_radians());
    let (_, fk) = common::post(&base, "/v1/fk", &json!({"joints": home, "robot": robot})).await;
    let p = &fk["pose"]["position"];
    let goal = json!({"position": [p[0], p[1].as_f64().unwrap() + 0.1, p[2]],
                      "rotation": fk["pose"]["rotation"]});
    let mut away = home;
    away[1] += 0.2;
    for goal in [goal, json!({"joints": away})] {
        let body = json!({"start": {"joints": home}, "goal": goal, "robot": robot});
        let (status, plan) = common::post(&base, "/v1/trajectories/line", &body).await;
        assert_eq!(status, 200, "{plan}");
        assert_eq!(plan["waypoints"][0]["joints"], json!(home));
        assert!(
            plan["summary"]["max_joint_step"].as_f64().unwrap() < 0.02,
            "{plan}"
        );
    }
}

/// Numbers a careless importer trips on, written as a URDF would carry them.
fn hostile_number() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    prop_oneof![
        Just("0".to_string()),
        Just("-0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("5e-324".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("3.14159265358979".to_string()),
        Just("6.5".to_string()),
        Just("abc".to_string()),
        (-10.0..10.0f64).prop_map(|v| format!("{v:?}")),
    ]
}

/// A URDF's numbers replaced by hostile ones: the import never fails with a 5xx, answers 400
/// or 422 with a problem, or a description whose every number is finite and which FK takes.
#[test]
fn hostile_numbers_in_a_urdf_never_break_the_import() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let base = runtime.block_on(common::start_server());
    let text = std::fs::read_to_string("tests/data/iiwa7.urdf").unwrap();
    let mut runner = TestRunner::new(Config {
        cases: 96,
        ..Config::default()
    });
    let strategy = (
        hostile_number(),
        0..8usize,
        prop_oneof![Just("0.19"), Just("1"), Just("2.0943951023931953")],
    );
    runner
        .run(&strategy, |(number, nth, target)| {
            // The nth place the target number is written (counting round).
            let places: Vec<usize> = text.match_indices(target).map(|(i, _)| i).collect();
            let at = places[nth % places.len()];
            let document = format!("{}{number}{}", &text[..at], &text[at + target.len()..]);
            let (status, answer) = runtime.block_on(async {
                let r = http()
                    .post(format!("{base}/v1/robots/urdf"))
                    .header("content-type", "application/xml")
                    .body(document)
                    .send()
                    .await
                    .unwrap();
                (r.status().as_u16(), r.json::<Value>().await.unwrap())
            });
            prop_assert!(
                [200, 400, 422].contains(&status),
                "{number} for {target}: {status} {answer}"
            );
            if status == 200 {
                // serde writes a NaN or an infinity as null: every number must be there.
                let l = &answer["link_lengths"];
                for key in [
                    "base_shoulder",
                    "shoulder_elbow",
                    "elbow_wrist",
                    "wrist_tool",
                ] {
                    prop_assert!(l[key].as_f64().is_some_and(f64::is_finite), "{answer}");
                }
                for side in ["lower", "upper"] {
                    let v = answer["joint_limits"][side].as_array().unwrap();
                    prop_assert!(v.iter().all(|x| x.as_f64().is_some()), "{answer}");
                }
                let (status, fk) = runtime.block_on(post(
                    &base,
                    "/v1/fk",
                    &json!({"joints": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7], "robot": answer}),
                ));
                prop_assert!([200, 422].contains(&status), "{answer}: {status} {fk}");
            } else {
                prop_assert!(answer["detail"].is_string());
            }
            Ok(())
        })
        .unwrap();
}
