//! The server's life around requests: request ids, panics, and the drain and graceful shutdown
//! with requests and WebSocket plans in flight.

use std::time::Duration;

use axum::routing::get;
use futures_util::StreamExt;
use serde_json::{Value, json};
use swivel::api::{AppState, Settings, layered, routes};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

use crate::common;
use common::{Socket, connect, next, send, start_server, x_line};

#[tokio::test]
async fn every_response_has_a_request_id_and_echoes_the_clients() {
    let base = start_server().await;
    let r = reqwest::get(format!("{base}/healthz")).await.unwrap();
    let id = r.headers()["x-request-id"].to_str().unwrap().to_string();
    assert_eq!(id.len(), 36, "a UUID: {id}");
    let r = reqwest::Client::new()
        .get(format!("{base}/nowhere"))
        .header("x-request-id", "abc-123")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.headers()["x-request-id"], "abc-123");
}

async fn boom() -> &'static str {
    panic!("secret internal detail")
}

#[tokio::test]
async fn a_panic_is_a_500_problem_without_its_text() {
    let app = layered(
        routes().route("/boom", get(boom)),
        AppState::new(Settings::with_blocking_limit(1)),
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await });
    let r = reqwest::get(format!("http://{addr}/boom")).await.unwrap();
    assert_eq!(r.status(), 500);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let body = r.text().await.unwrap();
    assert!(!body.contains("secret"), "{body}");
    // The server goes on.
    assert_eq!(
        reqwest::get(format!("http://{addr}/healthz"))
            .await
            .unwrap()
            .status(),
        200
    );
}

#[tokio::test]
async fn shutdown_finishes_requests_and_closes_websockets_with_1001() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(swivel::api::serve(
        listener,
        AppState::new(Settings {
            drain: Duration::from_millis(200),
            ..Settings::with_blocking_limit(2)
        }),
        async {
            let _ = stopped.await;
        },
    ));
    let (mut ws, _) =
        tokio_tungstenite::connect_async(format!("ws://{addr}/v1/trajectories/stream"))
            .await
            .unwrap();
    // A request that takes a while, in flight when shutdown begins.
    let slow = tokio::spawn(
        reqwest::Client::new()
            .post(format!("http://{addr}/v1/workspace"))
            .json(&serde_json::json!({"samples": 1_000_000, "return_points": 0}))
            .send(),
    );
    tokio::time::sleep(Duration::from_millis(100)).await;
    stop.send(()).unwrap();
    let frame = loop {
        match tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("the server acts")
        {
            Some(Ok(Message::Close(f))) => break f,
            Some(Ok(_)) => continue,
            other => panic!("expected a close frame, got {other:?}"),
        }
    };
    assert_eq!(frame.expect("a code").code, CloseCode::Away);
    let response = slow
        .await
        .unwrap()
        .expect("the request in flight is answered");
    assert_eq!(response.status(), 200);
    drop(ws);
    tokio::time::timeout(Duration::from_secs(10), server)
        .await
        .expect("the server stops")
        .unwrap()
        .unwrap();
    assert!(
        reqwest::get(format!("http://{addr}/healthz"))
            .await
            .is_err(),
        "no longer accepting"
    );
}

/// A server on 127.0.0.1:0 with `drain` and `grace`, and the sender that begins its shutdown.
async fn stoppable(
    drain: Duration,
    grace: Duration,
) -> (
    String,
    tokio::sync::oneshot::Sender<()>,
    tokio::task::JoinHandle<std::io::Result<()>>,
) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let state = AppState::new(Settings {
        drain,
        shutdown_grace: grace,
        ..Settings::with_blocking_limit(2)
    });
    let server = tokio::spawn(swivel::api::serve(listener, state, async {
        let _ = stopped.await;
    }));
    (base, stop, server)
}

/// The rest of a socket's messages up to its close: the JSON ones' types, and the close code.
async fn until_close(ws: &mut Socket) -> (Vec<Value>, Option<CloseCode>) {
    let mut messages = Vec::new();
    loop {
        match tokio::time::timeout(Duration::from_secs(30), ws.next())
            .await
            .expect("the server acts within 30 s")
        {
            Some(Ok(Message::Text(t))) => messages.push(serde_json::from_str(&t).unwrap()),
            Some(Ok(Message::Close(frame))) => return (messages, frame.map(|f| f.code)),
            Some(Ok(_)) => {}
            other => panic!("expected a close frame, got {other:?}"),
        }
    }
}

/// A realtime line of `duration` seconds: its waypoints go out at their times.
fn realtime(id: &str, duration: f64) -> Value {
    let mut request = x_line(50);
    request["duration"] = json!(duration);
    json!({"type": "plan", "id": id, "request": request, "pace": "realtime"})
}

#[tokio::test]
async fn a_drain_says_not_ready_and_serves_on_then_a_started_plan_ends_with_done_then_1001() {
    // The drain ends long before the plan does, which ends long before the grace.
    let (base, stop, server) = stoppable(Duration::from_millis(500), Duration::from_secs(30)).await;
    let ready = reqwest::get(format!("{base}/readyz")).await.unwrap();
    assert_eq!(ready.status(), 200);
    assert_eq!(ready.json::<Value>().await.unwrap()["status"], "ready");
    let mut ws = connect(&base).await;
    // A 4 s plan started before the shutdown, and one queued behind it.
    send(&mut ws, realtime("a", 4.0)).await;
    send(&mut ws, realtime("b", 0.5)).await;
    assert_eq!(next(&mut ws).await["type"], "started");
    stop.send(()).unwrap();
    // Draining: not ready, still alive, still serving on new connections.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    let draining = loop {
        let r = reqwest::get(format!("{base}/readyz")).await.unwrap();
        if r.status() == 503 {
            break r.json::<Value>().await.unwrap();
        }
        assert!(tokio::time::Instant::now() < deadline, "still ready");
        tokio::time::sleep(Duration::from_millis(10)).await;
    };
    assert_eq!(draining["status"], "draining");
    let health = reqwest::get(format!("{base}/healthz")).await.unwrap();
    assert_eq!(health.status(), 200);
    let (messages, code) = until_close(&mut ws).await;
    let kinds: Vec<(&str, &str)> = messages
        .iter()
        .filter(|m| m["type"] != "waypoint")
        .map(|m| (m["type"].as_str().unwrap(), m["id"].as_str().unwrap()))
        .collect();
    // b had not started: refused, so that its client plans it elsewhere; a ran to its end.
    assert_eq!(kinds, [("error", "b"), ("done", "a")], "{messages:?}");
    let refused = &messages[messages.iter().position(|m| m["id"] == "b").unwrap()];
    assert_eq!(
        refused["problem"]["type"],
        "urn:swivel:problem:shutting-down"
    );
    assert_eq!(
        messages.iter().filter(|m| m["type"] == "waypoint").count(),
        50
    );
    assert_eq!(code, Some(CloseCode::Away));
    tokio::time::timeout(Duration::from_secs(30), server)
        .await
        .expect("the server stops")
        .unwrap()
        .unwrap();
}

#[tokio::test]
async fn a_plan_still_streaming_at_the_end_of_the_grace_gets_an_error_then_1001() {
    let (base, stop, server) =
        stoppable(Duration::from_millis(100), Duration::from_millis(500)).await;
    let mut ws = connect(&base).await;
    send(&mut ws, realtime("long", 600.0)).await;
    assert_eq!(next(&mut ws).await["type"], "started");
    stop.send(()).unwrap();
    let (messages, code) = until_close(&mut ws).await;
    let last = messages.last().expect("an error before the close");
    assert_eq!(
        (&last["type"], &last["id"]),
        (&json!("error"), &json!("long"))
    );
    assert_eq!(last["problem"]["status"], 503);
    let detail = last["problem"]["detail"].as_str().unwrap();
    assert!(detail.contains("of its 50 waypoints were sent"), "{detail}");
    assert_eq!(code, Some(CloseCode::Away));
    tokio::time::timeout(Duration::from_secs(30), server)
        .await
        .expect("the server stops")
        .unwrap()
        .unwrap();
}
