//! A slow WebSocket reader against the real server, alone in its test binary so that the
//! process's memory is this test's to measure.

use std::time::Duration;

use serde_json::json;

mod common;
use common::{connect, next, send, start_server, x_line};

fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse::<u64>().ok())
        .unwrap_or(0)
        * 4096
}

#[tokio::test]
async fn a_slow_reader_gets_everything_and_memory_stays_bounded() {
    const N: usize = 50_000;
    let base = start_server().await;
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "long", "request": x_line(N)}),
    )
    .await;
    // Once `started` arrives the plan is in memory; from then on, while this client does not
    // read, the server may only fill the socket's buffers (kernel memory), not queue messages.
    let started = next(&mut ws).await;
    assert_eq!(started["waypoints"], N);
    let before = rss_bytes();
    tokio::time::sleep(Duration::from_secs(2)).await;
    let during = rss_bytes();
    // 50k waypoint messages are about 25 MB of JSON; a queue of them would show.
    let grew = during.saturating_sub(before);
    assert!(
        grew < 8 << 20,
        "the process grew by {grew} bytes while the client did not read"
    );
    let mut count = 0;
    loop {
        let m = next(&mut ws).await;
        if m["type"] == "done" {
            break;
        }
        assert_eq!(m["index"], count);
        count += 1;
        if count % 5000 == 0 {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    assert_eq!(count, N);
}
