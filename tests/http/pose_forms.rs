//! Poses as answers give them (issue 25 points 4 and 5): an FK answer's pose, with both
//! `rotation` and `quaternion`, is a valid goal as it is; the two must agree to 1e-9; and the
//! JointTrajectory answer carries a ROS header naming the poses' frame.

use crate::common;

use serde_json::{Value, json};

const Q: [f64; 7] = [0.3, 0.5, -0.2, 1.2, 0.4, 0.8, 0.1];

async fn fk_pose(base: &str, robot: &Value) -> Value {
    let (status, fk) = common::post(base, "/v1/fk", &json!({"joints": Q, "robot": robot})).await;
    assert_eq!(status, 200, "{fk}");
    fk["pose"].clone()
}

#[tokio::test]
async fn an_fk_pose_is_an_ik_and_line_goal_as_it_is() {
    let base = common::start_server().await;
    let pose = fk_pose(&base, &json!({"model": "lwa"})).await;
    assert!(pose.get("rotation").is_some() && pose.get("quaternion").is_some());
    let (status, ik) = common::post(&base, "/v1/ik", &json!({"pose": pose, "seed": Q})).await;
    assert_eq!(status, 200, "{ik}");
    let first: Vec<f64> = serde_json::from_value(ik["solutions"][0]["joints"].clone()).unwrap();
    for (a, b) in first.iter().zip(Q) {
        assert!((a - b).abs() < 1e-9, "{first:?}");
    }
    assert!(ik.get("warnings").is_none(), "{ik}");
    let start = json!({"joints": [0.3, 0.6, -0.2, 1.1, 0.4, 0.9, 0.1]});
    let (status, plan) = common::post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": start, "goal": pose, "waypoints": 10}),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
}

#[tokio::test]
async fn rotation_and_quaternion_must_agree_to_1e_9() {
    let base = common::start_server().await;
    let pose = fk_pose(&base, &json!({"model": "lwa"})).await;
    let turned = |angle: f64| {
        // The quaternion turned by `angle` about its own x axis (first order): its matrix moves
        // by about `angle` from the rotation's.
        let mut p = pose.clone();
        let q = &pose["quaternion"];
        let (w, x) = (q["w"].as_f64().unwrap(), q["x"].as_f64().unwrap());
        let (c, s) = ((angle / 2.0).cos(), (angle / 2.0).sin());
        let (y, z) = (q["y"].as_f64().unwrap(), q["z"].as_f64().unwrap());
        // q * (c, s, 0, 0)
        p["quaternion"] =
            json!({"w": w * c - x * s, "x": w * s + x * c, "y": y * c + z * s, "z": z * c - y * s});
        p
    };
    for (angle, agrees) in [(1e-12, true), (2e-10, true), (1e-7, false), (0.5, false)] {
        let (status, answer) = common::post(
            &base,
            "/v1/ik",
            &json!({"pose": turned(angle), "arm_angle": 0.0}),
        )
        .await;
        if agrees {
            assert_eq!(status, 200, "{angle}: {answer}");
        } else {
            assert_eq!(status, 422, "{angle}: {answer}");
            assert_eq!(
                answer["errors"][0]["pointer"], "/pose/quaternion",
                "{answer}"
            );
            assert!(
                answer["detail"].as_str().unwrap().contains("disagree"),
                "{answer}"
            );
        }
    }
}

#[tokio::test]
async fn a_bad_rotation_beside_a_quaternion_points_at_the_rotation() {
    let base = common::start_server().await;
    let mut pose = fk_pose(&base, &json!({"model": "lwa"})).await;
    pose["rotation"][0][0] = json!(5.0);
    let (status, answer) =
        common::post(&base, "/v1/ik", &json!({"pose": pose, "arm_angle": 0.0})).await;
    assert_eq!(status, 422, "{answer}");
    assert!(
        answer["errors"][0]["pointer"]
            .as_str()
            .unwrap()
            .starts_with("/pose/rotation"),
        "{answer}"
    );
}

/// The JointTrajectory answers of a line and a sequence on `robot`.
async fn trajectories(base: &str, robot: &Value) -> [Value; 2] {
    let goal = fk_pose(base, robot).await;
    let start = json!({"joints": [0.3, 0.6, -0.2, 1.1, 0.4, 0.9, 0.1]});
    let (s1, line) = common::post(
        base,
        "/v1/trajectories/line",
        &json!({"start": start, "goal": goal, "robot": robot, "waypoints": 5, "format": "joint_trajectory"}),
    )
    .await;
    let (s2, sequence) = common::post(
        base,
        "/v1/trajectories/sequence",
        &json!({"start": start, "robot": robot, "segments": [{"type": "lin", "goal": goal}],
                "limits": {"joint_velocity": [1, 1, 1, 1, 1, 1, 1], "joint_acceleration": [3, 3, 3, 3, 3, 3, 3]},
                "format": "joint_trajectory"}),
    )
    .await;
    assert_eq!((s1, s2), (200, 200), "{line} {sequence}");
    [line, sequence]
}

#[tokio::test]
async fn joint_trajectories_carry_a_header_in_the_poses_frame() {
    let base = common::start_server().await;
    let plain = json!({"model": "lwa"});
    let mounted = json!({"model": "lwa", "base": {"position": [1.0, 0.0, 0.5], "quaternion": {"w": 1, "x": 0, "y": 0, "z": 0}}});
    for (robot, frame) in [(plain, "base"), (mounted, "world")] {
        for answer in trajectories(&base, &robot).await {
            assert_eq!(
                answer["header"],
                json!({"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame}),
                "{robot}"
            );
            assert!(answer["points"].as_array().unwrap().len() >= 2);
            let keys: Vec<&String> = answer.as_object().unwrap().keys().collect();
            assert_eq!(keys.len(), 3, "header, joint_names, points: {keys:?}");
        }
    }
}
