//! A PTP that chooses its goal says how each goal it tried fails (issue 23 point 2): on
//! `POST /v1/trajectories/sequence`, when the Cartesian segments after a PTP that names no
//! configuration plan from none of its goals, the answer is the nearest goal's refusal with
//! `tried`, one entry a configuration, each the segment and code that the sequence answers when
//! the PTP names that configuration itself.

use std::collections::HashSet;

use serde_json::{Value, json};

use crate::common::{post, start_server};

const VELOCITY: [f64; 7] = [1.0; 7];
const ACCELERATION: [f64; 7] = [2.0; 7];

fn down(x: f64, y: f64, z: f64) -> Value {
    json!({"position": [x, y, z], "rotation": [[1, 0, 0], [0, -1, 0], [0, 0, -1]]})
}

/// The LWA sequence from [0, 0.4, 0, 1.6, 0, 1.1, 0] (PTP above a pick point, LIN
/// down, LIN up blended into a CIRC blended into a LIN), its last LIN taken out of reach; the
/// PTP's configuration `configuration` if given.
fn sequence(configuration: Option<&Value>) -> Value {
    let mut ptp = json!({"type": "ptp", "goal": down(0.45, -0.25, 0.35)});
    if let Some(c) = configuration {
        ptp["configuration"] = c.clone();
    }
    json!({
        "start": {"joints": [0.0, 0.4, 0.0, 1.6, 0.0, 1.1, 0.0]},
        "segments": [
            ptp,
            {"type": "lin", "goal": down(0.45, -0.25, 0.15)},
            {"type": "lin", "goal": down(0.45, -0.25, 0.35), "blend_radius": 0.05},
            {"type": "circ", "goal": down(0.45, 0.25, 0.35), "interim": [0.55, 0.0, 0.45], "blend_radius": 0.05},
            {"type": "lin", "goal": down(1.4, 0.25, 0.35)},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    })
}

#[tokio::test]
async fn a_ptp_that_chooses_its_goal_says_how_each_goal_it_tried_fails() {
    let base = start_server().await;
    let (status, answer) = post(&base, "/v1/trajectories/sequence", &sequence(None)).await;
    assert_eq!(status, 422, "{answer}");
    let tried = answer["tried"].as_array().expect("tried");
    // Every configuration, once.
    let configurations: HashSet<String> = tried
        .iter()
        .map(|t| t["configuration"].to_string())
        .collect();
    assert_eq!(configurations.len(), 8, "{tried:?}");
    assert_eq!(tried.len(), 8, "{tried:?}");
    // The nearest goal's failure is the answer's.
    assert_eq!(tried[0]["code"], answer["code"], "{answer}");
    assert_eq!(tried[0]["segment"], answer["segment"], "{answer}");
    let detail = answer["detail"].as_str().expect("detail");
    assert!(detail.contains("the PTP's goals tried: "), "{detail}");
    // Each entry is what the sequence answers when the PTP names that configuration.
    for t in tried {
        let (status, named) = post(
            &base,
            "/v1/trajectories/sequence",
            &sequence(Some(&t["configuration"])),
        )
        .await;
        assert_eq!(status, 422, "{t}: {named}");
        assert_eq!(named["code"], t["code"], "{t}: {named}");
        assert_eq!(named["segment"], t["segment"], "{t}: {named}");
        assert!(named.get("tried").is_none(), "{named}");
    }
}
