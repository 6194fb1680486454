//! The sequence endpoint under seeded random and hostile requests against a real server: every
//! answer is a plan within its limits at every waypoint or a 422 problem (never a 500), and a
//! plan reserves its memory of the budget (503 when its samples alone exceed it).

use crate::common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use swivel::api::{AppState, Settings};

use common::{lwa_sequence::HOME, numbers, post, start_server, start_server_with};

const SAMPLE_TIMES: [f64; 3] = [0.004, 0.01, 0.002];

/// A random goal: a pose in a box around the arm (often out of reach or of the band), or
/// joints (sometimes outside the limits).
fn goal(rng: &mut ChaCha8Rng) -> Value {
    if rng.random_bool(0.3) {
        let q: Vec<f64> = (0..7).map(|_| rng.random_range(-2.5..2.5)).collect();
        json!({"joints": q})
    } else {
        let p = [
            rng.random_range(-0.7..0.7),
            rng.random_range(-0.7..0.7),
            rng.random_range(0.0..1.0),
        ];
        json!({"position": p, "quaternion": {"w": 0, "x": 0, "y": 1, "z": 0}})
    }
}

#[tokio::test]
async fn random_sequences_are_plans_within_their_limits_or_located_problems() {
    let base = start_server().await;
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (mut planned, mut refused) = (0, 0);
    for case in 0..40 {
        let segments: Vec<Value> = (0..rng.random_range(1..4))
            .map(|_| {
                let kind = if rng.random_bool(0.5) { "ptp" } else { "lin" };
                json!({"type": kind, "goal": goal(&mut rng)})
            })
            .collect();
        let velocity: Vec<f64> = (0..7).map(|_| rng.random_range(0.2..3.0)).collect();
        let acceleration: Vec<f64> = (0..7).map(|_| rng.random_range(0.5..10.0)).collect();
        let body = json!({
            "start": {"joints": HOME},
            "segments": segments,
            "limits": {"joint_velocity": velocity, "joint_acceleration": acceleration},
            "sample_time": SAMPLE_TIMES[case % 3],
        });
        let (status, answer) = post(&base, "/v1/trajectories/sequence", &body).await;
        match status {
            200 => {
                planned += 1;
                for w in answer["waypoints"].as_array().unwrap() {
                    let (v, a) = (numbers(&w["velocities"]), numbers(&w["accelerations"]));
                    for j in 0..7 {
                        assert!(v[j].abs() <= velocity[j] * (1.0 + 1e-12), "{case}: {body}");
                        assert!(
                            a[j].abs() <= acceleration[j] * (1.0 + 1e-12),
                            "{case}: {body}"
                        );
                    }
                }
            }
            422 => {
                refused += 1;
                let located =
                    answer["segment"].is_u64() || answer["errors"][0]["pointer"].is_string();
                assert!(located, "{case}: {answer}");
            }
            other => panic!("{case}: {other} {answer} for {body}"),
        }
    }
    // Both kinds of answer happen: the cases are not all trivial.
    assert!(
        planned >= 5 && refused >= 5,
        "{planned} planned, {refused} refused"
    );
}

#[tokio::test]
async fn hostile_numbers_are_refused_not_crashed_on() {
    let base = start_server().await;
    let lin = json!({"type": "lin", "goal": {"joints": [0.35, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]}});
    let limits = |v: f64, a: f64| json!({"joint_velocity": [v, v, v, v, v, v, v], "joint_acceleration": [a, a, a, a, a, a, a]});
    for (limits, sample_time) in [
        (limits(1e-6, 1e-6), json!(0.004)),
        (limits(1e6, 1e6), json!(0.0001)),
        (limits(1e300, 1.0), json!(0.004)),
        (limits(1.0, 1.0), json!(1e300)),
        (limits(1.0, 1.0), json!(-1.0)),
    ] {
        let body = json!({
            "start": {"joints": HOME},
            "segments": [lin, {"type": "ptp", "goal": {"joints": HOME}}],
            "limits": limits,
            "sample_time": sample_time,
        });
        let (status, answer) = post(&base, "/v1/trajectories/sequence", &body).await;
        assert!(
            status == 200 || status == 422,
            "{status} {answer} for {body}"
        );
    }
    // Unknown members and segment types are refused by name.
    let body = json!({"start": {"joints": HOME}, "segments": [{"type": "circ", "goal": {"joints": HOME}}]});
    let (status, _) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert!(status == 400 || status == 422);
}

#[tokio::test]
async fn a_sequence_is_answered_within_a_budget_its_samples_would_exceed_but_not_its_paths() {
    let state = AppState::new(Settings {
        memory_budget: 16 << 20,
        blocking_queue: 1,
        ..Settings::with_blocking_limit(2)
    });
    let base = start_server_with(state.clone()).await;
    // A slow PTP: about 8 s at 0.1 ms, 81 251 samples (160 MiB at the 2 KiB a waypoint a plan
    // built whole is budgeted): its samples are built as they are written out, never held
    // together, so it is answered whole, and gives its bytes back once delivered.
    let body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": {"joints": [1.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]}}],
        "limits": {"joint_velocity": [0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125],
                   "joint_acceleration": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]},
        "sample_time": 0.0001,
    });
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200);
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 81_251);
    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    assert_eq!(state.memory_in_use(), 0);
    // Sixty-four LINs' grids (105 waypoints' worth each, 2 KiB a waypoint, and 601 for the
    // plan of one) do not fit: the 422 `too_large`.
    let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let at = |x: f64| json!({"position": [x, -0.6, 0.3], "rotation": i});
    let there_and_back: Vec<Value> = (0..64)
        .map(|k| json!({"type": "lin", "goal": at(if k % 2 == 0 { -0.2 } else { 0.2 })}))
        .collect();
    let body = json!({"start": at(0.2), "segments": there_and_back,
        "limits": {"joint_velocity": ([0.2; 7]), "joint_acceleration": ([0.5; 7])}});
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["type"], "urn:swivel:problem:too-large");
}
