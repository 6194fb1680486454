//! The memory budget against the real server: a plan reserves its bytes before it is built,
//! waits for room within the queue bound or is refused with 503 (422 `too_large` when it could
//! never fit), holds only its waypoints while it streams, and gives everything back when it is delivered. The budget is held from the test
//! itself (through the server's own state) so that every case is decided by the budget, never by
//! how fast this machine plans.

use std::time::Duration;

use serde_json::{Value, json};
use swivel::api::budget::{line_plan_bytes, streamed_bytes};
use swivel::api::state::SESSION_BYTES;
use swivel::api::{AppState, Settings};

use crate::common;
use common::{connect, metric, next, post, send, start_server_with, x_line};

const MIB: usize = 1 << 20;

/// A server with a `budget`-byte memory budget and room for one waiting request.
async fn server(budget: usize) -> (String, AppState) {
    let state = AppState::new(Settings {
        memory_budget: budget,
        blocking_queue: 1,
        ..Settings::with_blocking_limit(2)
    });
    (start_server_with(state.clone()).await, state)
}

#[tokio::test]
async fn a_plan_larger_than_the_whole_budget_is_a_permanent_422_too_large() {
    let (base, _) = server(16 * MIB).await;
    let client = reqwest::Client::new();
    // The same answer every time, and none says to retry.
    for _ in 0..2 {
        let r = client
            .post(format!("{base}/v1/trajectories/line"))
            .json(&x_line(100_000))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422);
        assert!(r.headers().get("retry-after").is_none());
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["type"], "urn:swivel:problem:too-large");
        assert_eq!(p["code"], "too_large");
        assert_eq!(p["bound"], "memory_budget");
        assert_eq!(p["limit"], (16 * MIB) as f64);
        assert_eq!(p["needed"], line_plan_bytes(100_000, false) as f64);
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.contains("memory budget of 16.0 MiB"), "{detail}");
    }
    // A sequence whose grids can never fit is refused the same way (its samples hold nothing:
    // they are built as they are written out).
    let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let at = |x: f64| json!({"position": [x, -0.6, 0.3], "rotation": i});
    let there_and_back: Vec<Value> = (0..64)
        .map(|k| json!({"type": "lin", "goal": at(if k % 2 == 0 { -0.2 } else { 0.2 })}))
        .collect();
    let sequence = json!({"start": at(0.2), "segments": there_and_back,
        "limits": {"joint_velocity": ([0.2; 7]), "joint_acceleration": ([0.5; 7])}});
    let (status, p) = post(&base, "/v1/trajectories/sequence", &sequence).await;
    assert_eq!((status, &p["code"]), (422, &json!("too_large")), "{p}");
    // A plan that fits is answered in full, and gives its bytes back.
    let (status, plan) = post(&base, "/v1/trajectories/line", &x_line(2000)).await;
    assert_eq!(status, 200);
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 2000);
    assert_eq!(
        metric(&base, "swivel_memory_budget_bytes_in_use").await,
        0.0
    );
}

#[tokio::test]
async fn a_plan_that_does_not_fit_waits_for_room_and_the_queue_is_bounded() {
    let n = 4000;
    let budget = line_plan_bytes(n, false) + 4 * MIB;
    let (base, state) = server(budget).await;
    // Hold all but 4 MiB of the budget, as other plans would.
    let held = state.reserve(line_plan_bytes(n, false)).await.unwrap();
    assert_eq!(
        metric(&base, "swivel_memory_budget_bytes_in_use").await,
        held.bytes() as f64
    );
    let waiting = tokio::spawn({
        let base = base.clone();
        async move { post(&base, "/v1/trajectories/line", &x_line(n)).await }
    });
    // It does not start while the budget is held (it would be answered in milliseconds).
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(!waiting.is_finished(), "planned past the budget");
    // One waits; the next is refused at once, with the numbers.
    let (status, p) = post(&base, "/v1/trajectories/line", &x_line(n)).await;
    assert_eq!(status, 503, "{p}");
    let detail = p["detail"].as_str().unwrap();
    assert!(detail.contains("requests are waiting for room"), "{detail}");
    // Room made: the waiting plan is answered in full.
    drop(held);
    let (status, plan) = waiting.await.unwrap();
    assert_eq!(status, 200);
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), n);
    assert_eq!(state.memory_in_use(), 0);
}

#[tokio::test]
async fn a_stream_holds_what_it_has_not_sent_and_gives_the_rest_back() {
    let n = 20_000;
    let (base, state) = server(line_plan_bytes(n, false) + MIB).await;
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "a", "request": x_line(n)}),
    )
    .await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    // Built: it holds at most what streaming needs (less by what it has already sent), less
    // than what building took.
    // The session holds its own share while it is open.
    let streaming = state.memory_in_use() - SESSION_BYTES;
    assert!(
        streaming >= streamed_bytes(0, 0)
            && streaming <= streamed_bytes(n, 0)
            && streaming < line_plan_bytes(n, false),
        "{streaming}"
    );
    let mut count = 0;
    loop {
        let m = next(&mut ws).await;
        if m["type"] == "done" {
            break;
        }
        count += 1;
        // Halfway, what has been read has been sent, and what is sent is given back (in
        // chunks of 1024 waypoints).
        if count == n / 2 {
            let halfway = state.memory_in_use() - SESSION_BYTES;
            assert!(
                halfway <= streamed_bytes(n - count + 1024, 0),
                "{halfway} bytes held halfway, {streaming} at the start"
            );
        }
    }
    assert_eq!(count, n);
    // The answer is gone once it has been delivered.
    let mut left = state.memory_in_use();
    for _ in 0..100 {
        if left == SESSION_BYTES {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
        left = state.memory_in_use();
    }
    assert_eq!(left, SESSION_BYTES);
    // A stream plan larger than the budget is an error message with the 422 too_large problem,
    // and the socket stays open.
    send(
        &mut ws,
        json!({"type": "plan", "id": "b", "request": x_line(100_000)}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(e["type"], "error", "{e}");
    assert_eq!(e["id"], "b");
    assert_eq!(e["problem"]["status"], 422);
    assert_eq!(e["problem"]["code"], "too_large");
    send(
        &mut ws,
        json!({"type": "plan", "id": "c", "request": x_line(10)}),
    )
    .await;
    assert_eq!(next(&mut ws).await["type"], "started");
}
