//! The OpenAPI document's examples: one request body per JSON operation, each one the server
//! answers 200 (`tests/http/openapi_examples.rs` posts them all), and the answers of a line and a
//! sequence (real answers, rounded to 6 digits, of the request examples with 3 waypoints and
//! a 0.5 s sample time).

use std::f64::consts::PI;

use serde_json::{Value, json};

/// The README's pose (5.2): the flange at (-0.003, 0.3, 0.5), not rotated.
fn pose() -> Value {
    json!({"position": [-0.003, 0.3, 0.5], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]})
}

/// The iiwa14's home: A2 30 deg, A4 -60 deg, A6 45 deg.
fn iiwa_home() -> Value {
    json!([0.0, PI / 6.0, 0.0, -PI / 3.0, 0.0, PI / 4.0, 0.0])
}

/// A TCP pose pointing down (a half turn about y) at `position`.
fn down(position: [f64; 3]) -> Value {
    json!({"position": position, "quaternion": {"w": 0, "x": 0, "y": 1, "z": 0}})
}

/// `POST /v1/fk`.
pub fn fk() -> Value {
    json!({"joints": [0.3, 0.5, 0.0, 1.2, 0.0, 0.8, 0.0]})
}

/// `POST /v1/fk/batch`.
pub fn fk_batch() -> Value {
    json!({"items": [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.3, 0.5, 0.0, 1.2, 0.0, 0.8, 0.0]],
           "robot": {"model": "iiwa14"}})
}

/// `POST /v1/ik`: the solutions nearest the robot's current joints.
pub fn ik() -> Value {
    json!({"pose": pose(), "seed": [1.58, 0.16, 0.0, 2.1, 3.1, 2.26, 1.56]})
}

/// `POST /v1/ik/batch`.
pub fn ik_batch() -> Value {
    json!({"items": [{"pose": pose(), "arm_angle": 0.5}, {"pose": pose(), "arm_angle": -0.5}]})
}

/// `POST /v1/arm-angle/feasible`.
pub fn feasible() -> Value {
    json!({"pose": pose(), "robot": {"model": "lwa-strict"}})
}

/// `POST /v1/arm-angle/profile`: every 5 degrees of psi.
pub fn profile() -> Value {
    json!({"pose": pose(), "samples": 73})
}

/// `POST /v1/workspace`.
pub fn workspace() -> Value {
    json!({"samples": 10000, "seed": 1, "return_points": 10})
}

/// `POST /v1/trajectories/line`: from the iiwa14's home joints to a pose, tool down.
pub fn line() -> Value {
    json!({"robot": {"model": "iiwa14"}, "start": {"joints": iiwa_home()},
           "goal": down([0.5, 0.0, 0.4]), "waypoints": 100})
}

/// `POST /v1/trajectories/sequence`: the iiwa14 pick and place.
pub fn sequence() -> Value {
    let (above_pick, pick) = ([0.55, 0.2, 0.35], [0.55, 0.2, 0.2]);
    let (above_place, place) = ([0.45, -0.35, 0.4], [0.45, -0.35, 0.25]);
    json!({
        "robot": {"model": "iiwa14"},
        "start": {"joints": iiwa_home()},
        "segments": [
            {"type": "ptp", "goal": down(above_pick)},
            {"type": "lin", "goal": down(pick)},
            {"type": "lin", "goal": down(above_pick), "blend_radius": 0.05},
            {"type": "circ", "goal": down(above_place), "interim": [0.55, -0.1, 0.45], "blend_radius": 0.05},
            {"type": "lin", "goal": down(place)},
        ],
        "limits": {"joint_acceleration": [3, 3, 3, 3, 3, 3, 3]}
    })
}

/// An answer of `POST /v1/trajectories/line` (the line example with 3 waypoints).
pub fn line_answer() -> Value {
    serde_json::from_str(include_str!("examples/line_answer.json")).expect("the example is JSON")
}

/// An answer of `POST /v1/trajectories/sequence` (a PTP and a LIN at a 0.5 s sample time).
pub fn sequence_answer() -> Value {
    serde_json::from_str(include_str!("examples/sequence_answer.json"))
        .expect("the example is JSON")
}
