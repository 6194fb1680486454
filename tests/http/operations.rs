//! The server as production meets it, on real sockets: REST clients that stop reading, WebSocket
//! readers that are slow or steady, the sessions' share of the memory budget, and `/metrics` in
//! both formats with every family's type named as its samples are.

use std::collections::BTreeMap;
use std::time::Duration;

use futures_util::StreamExt;
use serde_json::json;
use swivel::api::state::SESSION_BYTES;
use swivel::api::stream::StreamSettings;
use swivel::api::{AppState, Settings};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

use crate::common;
use common::{connect, next, send, start_server_with, x_line};

/// The exposition as Prometheus text.
async fn exposition(base: &str) -> String {
    reqwest::get(format!("{base}/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap()
}

/// The value of the series `series` (name and labels, as written), 0 if absent.
async fn series(base: &str, series: &str) -> f64 {
    exposition(base)
        .await
        .lines()
        .find_map(|l| l.strip_prefix(series)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or(0.0)
}

/// Poll `series` until it is `want`, for up to 60 s (a bound, not a timing: it is met as soon
/// as the server acts).
async fn series_becomes(base: &str, name: &str, want: f64) {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
    loop {
        let now = series(base, name).await;
        if now == want {
            return;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "{name} is {now}, not {want}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn clients_that_stop_reading_are_aborted_and_give_their_budget_back() {
    let state = AppState::new(Settings {
        write_timeout: Duration::from_secs(1),
        ..Settings::with_blocking_limit(2)
    });
    let base = start_server_with(state.clone()).await;
    let addr = base.trim_start_matches("http://").to_string();
    // 30 000 waypoints are about 14 MB of JSON: more than the loopback's socket buffers hold,
    // so the answers cannot be written whole to clients that never read.
    let body = x_line(30_000).to_string();
    let mut stalled = Vec::new();
    for _ in 0..3 {
        let mut tcp = TcpStream::connect(&addr).await.unwrap();
        tcp.write_all(
            format!(
                "POST /v1/trajectories/line HTTP/1.1\r\nHost: {addr}\r\ncontent-type: application/json\r\ncontent-length: {}\r\n\r\n{body}",
                body.len()
            )
            .as_bytes(),
        )
        .await
        .unwrap();
        stalled.push(tcp);
    }
    let aborted = r#"swivel_http_requests_total{route="/v1/trajectories/line",method="POST",status="aborted"}"#;
    series_becomes(&base, aborted, 3.0).await;
    // Counted as aborted, not as 200; their budget is back while their sockets are still open.
    let ok =
        r#"swivel_http_requests_total{route="/v1/trajectories/line",method="POST",status="200"}"#;
    assert_eq!(series(&base, ok).await, 0.0);
    assert_eq!(state.memory_in_use(), 0);
    // Each was cut: reading now ends before the whole answer.
    for mut tcp in stalled {
        let mut got = Vec::new();
        tokio::time::timeout(Duration::from_secs(30), tcp.read_to_end(&mut got))
            .await
            .expect("the server closed it")
            .ok();
        let text = String::from_utf8_lossy(&got);
        assert!(
            text.starts_with("HTTP/1.1 200"),
            "{}",
            &text[..text.len().min(200)]
        );
        // A chunked answer ends with its empty last chunk.
        assert!(!text.ends_with("0\r\n\r\n"), "the answer was written whole");
    }
    // A client that reads gets the same plan whole, and it is counted with its status, its
    // latency to the last byte.
    let r = reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/line"))
        .body(body)
        .header("content-type", "application/json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let plan: serde_json::Value = r.json().await.unwrap();
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 30_000);
    series_becomes(&base, ok, 1.0).await;
    let latency_count = r#"swivel_http_request_duration_seconds_count{route="/v1/trajectories/line",method="POST",status="200"}"#;
    assert_eq!(series(&base, latency_count).await, 1.0);
}

/// A server whose WebSocket send timeout is `send_timeout`.
async fn stream_server(send_timeout: Duration) -> (String, AppState) {
    let state = AppState::new(Settings {
        stream: StreamSettings {
            ping_interval: Duration::from_secs(5),
            idle_timeout: Duration::from_secs(60),
            send_timeout,
        },
        ..Settings::with_blocking_limit(2)
    });
    (start_server_with(state.clone()).await, state)
}

#[tokio::test]
async fn a_reader_that_stops_is_closed_with_1008_and_a_reason() {
    let (base, _) = stream_server(Duration::from_secs(2)).await;
    let mut ws = connect(&base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "a", "request": x_line(100_000)}),
    )
    .await;
    // Not reading: the socket's buffers fill, and the server gives the client up.
    let slow = r#"swivel_websocket_closed_by_server_total{reason="slow_reader"}"#;
    series_becomes(&base, slow, 1.0).await;
    // What was buffered, then the close frame that says why.
    let frame = tokio::time::timeout(Duration::from_secs(30), async {
        while let Some(m) = ws.next().await {
            match m {
                Ok(Message::Close(frame)) => return frame,
                Ok(_) => {}
                Err(e) => panic!("no close frame: {e}"),
            }
        }
        panic!("no close frame")
    })
    .await
    .expect("a close frame");
    let frame = frame.expect("a code and a reason");
    assert_eq!(frame.code, CloseCode::Policy);
    assert!(frame.reason.contains("slow reader"), "{}", frame.reason);
}

#[tokio::test]
async fn a_reader_that_keeps_a_steady_pace_is_never_cut() {
    // 200 messages a second, about 100 KB/s: far above 16 KiB a second.
    let (base, _) = stream_server(Duration::from_secs(1)).await;
    let mut ws = connect(&base).await;
    let n = 1200;
    send(
        &mut ws,
        json!({"type": "plan", "id": "a", "request": x_line(n)}),
    )
    .await;
    assert_eq!(next(&mut ws).await["type"], "started");
    let mut tick = tokio::time::interval(Duration::from_millis(5));
    for k in 0..n {
        tick.tick().await;
        assert_eq!(next(&mut ws).await["index"], k);
    }
    assert_eq!(next(&mut ws).await["type"], "done");
    let slow = r#"swivel_websocket_closed_by_server_total{reason="slow_reader"}"#;
    assert_eq!(series(&base, slow).await, 0.0);
}

#[tokio::test]
async fn each_open_session_holds_its_share_of_the_budget() {
    let state = AppState::new(Settings {
        memory_budget: 1 << 20,
        ..Settings::with_blocking_limit(2)
    });
    let base = start_server_with(state.clone()).await;
    let mut open = Vec::new();
    for k in 1..=(1 << 20) / SESSION_BYTES {
        open.push(connect(&base).await);
        assert_eq!(state.memory_in_use(), k * SESSION_BYTES);
    }
    // The budget is full: the next session is refused before the upgrade, for memory.
    let url = format!(
        "{}/v1/trajectories/stream",
        base.replace("http://", "ws://")
    );
    let refused = tokio_tungstenite::connect_async(url).await.unwrap_err();
    assert!(refused.to_string().contains("503"), "{refused}");
    assert_eq!(
        series(&base, r#"swivel_http_requests_shed_total{reason="memory"}"#).await,
        1.0
    );
    drop(open);
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    while state.memory_in_use() > 0 {
        assert!(
            tokio::time::Instant::now() < deadline,
            "the sessions' share came back"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Every sample's family, by the text format's rules: a `# TYPE` line names the family, and a
/// sample belongs to it if its name is the family's, or for a histogram the family's with
/// `_bucket`, `_sum` or `_count`. Returns the types by family, or the first sample without one.
fn families(text: &str) -> Result<BTreeMap<String, String>, String> {
    let mut types = BTreeMap::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# TYPE ") {
            let (name, kind) = rest.split_once(' ').ok_or(line)?;
            types.insert(name.to_string(), kind.to_string());
        } else if !line.starts_with('#') && !line.is_empty() {
            let name = line.split(['{', ' ']).next().unwrap();
            let family = [
                name,
                name.trim_end_matches("_bucket"),
                name.trim_end_matches("_sum"),
                name.trim_end_matches("_count"),
            ]
            .into_iter()
            .find(|f| types.contains_key(*f))
            .ok_or_else(|| format!("sample {name} has no # TYPE line of its own"))?;
            let kind = &types[family];
            if family != name && kind != "histogram" {
                return Err(format!("{name} is in {family}, a {kind}"));
            }
        }
    }
    Ok(types)
}

#[tokio::test]
async fn metrics_are_typed_as_prometheus_text_names_them() {
    let (base, _) = stream_server(Duration::from_secs(10)).await;
    reqwest::get(format!("{base}/healthz")).await.unwrap();
    let text = exposition(&base).await;
    let types = families(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    for (family, kind) in [
        ("swivel_http_requests_total", "counter"),
        ("swivel_http_requests_shed_total", "counter"),
        ("swivel_http_request_duration_seconds", "histogram"),
        ("swivel_blocking_queue_depth", "gauge"),
        ("swivel_build_info", "gauge"),
        ("process_cpu_seconds_total", "counter"),
        ("process_resident_memory_bytes", "gauge"),
        ("process_open_fds", "gauge"),
        ("process_start_time_seconds", "gauge"),
    ] {
        assert_eq!(
            types.get(family).map(String::as_str),
            Some(kind),
            "{family}\n{text}"
        );
    }
    assert!(text.contains(&format!(
        "swivel_build_info{{version=\"{}\"}} 1",
        env!("CARGO_PKG_VERSION")
    )));
}
