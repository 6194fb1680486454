//! Stops keep off the boundaries on a real robot (issue 23 point 3): the issue's iiwa14 pick
//! and place with an elbow constraint plans, the elbow on the right side of the constraint at
//! every sample and at least `stop_margin` off it where the second PTP stops, judged from the
//! answer's own elbow points (not the planner's sets).

use serde_json::{Value, json};

use crate::common::{post, start_server};

fn down(x: f64, y: f64, z: f64) -> Value {
    json!({"position": [x, y, z], "rotation": [[1, 0, 0], [0, -1, 0], [0, 0, -1]]})
}

/// PTP above (0.55, 0.2, 0.2), LIN down 0.15 m, LIN up, PTP above (0.45, -0.35, 0.25), LIN
/// down, tool down, from [0, 30, 0, -60, 0, 45, 0] deg, 3 rad/s^2, with `constraints`.
fn pick_and_place(constraints: Value) -> Value {
    json!({
        "robot": {"model": "iiwa14"},
        "start": {"joints": [0.0, 30f64.to_radians(), 0.0, -60f64.to_radians(), 0.0, 45f64.to_radians(), 0.0]},
        "segments": [
            {"type": "ptp", "goal": down(0.55, 0.2, 0.2)},
            {"type": "lin", "goal": down(0.55, 0.2, 0.05)},
            {"type": "lin", "goal": down(0.55, 0.2, 0.2)},
            {"type": "ptp", "goal": down(0.45, -0.35, 0.25)},
            {"type": "lin", "goal": down(0.45, -0.35, 0.10)},
        ],
        "limits": {"joint_acceleration": [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0]},
        "sample_time": 0.004,
        "elbow_constraints": constraints,
    })
}

fn elbows(plan: &Value) -> Vec<(u64, [f64; 3])> {
    plan["waypoints"]
        .as_array()
        .expect("waypoints")
        .iter()
        .map(|w| {
            let e = &w["elbow"];
            (
                w["segment"].as_u64().expect("a segment"),
                [0, 1, 2].map(|i| e[i].as_f64().expect("a coordinate")),
            )
        })
        .collect()
}

#[tokio::test]
async fn the_issues_constrained_pick_and_places_plan_off_their_constraints() {
    let base = start_server().await;
    // The elbow kept at y >= -0.05 (the issue's PTP used to stop 6e-17 m beyond it).
    let (status, plan) = post(
        &base,
        "/v1/trajectories/sequence",
        &pick_and_place(json!([{"type": "half_space", "normal": [0, 1, 0], "offset": -0.05}])),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    let all = elbows(&plan);
    let lowest = all.iter().map(|(_, e)| e[1]).fold(f64::INFINITY, f64::min);
    assert!(lowest >= -0.05, "the elbow reaches y = {lowest}");
    // Where the second PTP stops: at least the default 1 cm off the plane.
    let stop = all
        .iter()
        .rev()
        .find(|(s, _)| *s == 3)
        .expect("segment 3")
        .1;
    assert!(
        stop[1] >= -0.05 + 0.01 - 1e-9,
        "the PTP stops at y = {}",
        stop[1]
    );

    // A 6 cm ball on the elbow and both links, 2 cm clearance (the issue's first PTP was
    // ptp_blocked at a clearance of -4e-9 m): the elbow stays outside at every sample.
    let (status, plan) = post(
        &base,
        "/v1/trajectories/sequence",
        &pick_and_place(json!([{
            "type": "sphere", "center": [0.30, 0.11, 0.60], "radius": 0.06,
            "applies_to": ["elbow", "upper_arm", "forearm"], "clearance": 0.02
        }])),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    let nearest = elbows(&plan)
        .iter()
        .map(|(_, e)| {
            ((e[0] - 0.30).powi(2) + (e[1] - 0.11).powi(2) + (e[2] - 0.60).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest >= 0.08,
        "the elbow comes within {nearest} m of the centre"
    );
}
