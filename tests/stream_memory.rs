//! A slow WebSocket reader against the real server, alone in its test binary so that the
//! process's memory is this test's to measure.

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

mod common;
use common::start_server;

type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

const I: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn x_line(waypoints: usize) -> Value {
    json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": I},
           "goal": {"position": [-0.2, -0.6, 0.3], "rotation": I},
           "waypoints": waypoints})
}

async fn connect(base: &str) -> Socket {
    let url = format!(
        "{}/v1/trajectories/stream",
        base.replace("http://", "ws://")
    );
    tokio_tungstenite::connect_async(url)
        .await
        .expect("the WebSocket opens")
        .0
}

async fn send(ws: &mut Socket, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

async fn next(ws: &mut Socket) -> Value {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .expect("a message within 20 s")
            .expect("the socket is open")
            .expect("a frame");
        if let Message::Text(t) = msg {
            return serde_json::from_str(&t).unwrap();
        }
    }
}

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
