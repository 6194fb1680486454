//! The server's life around requests: request ids, panics, and graceful shutdown with a request
//! and a WebSocket in flight.

use std::time::Duration;

use axum::routing::get;
use futures_util::StreamExt;
use swivel::api::{AppState, Settings, layered, routes};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

mod common;
use common::start_server;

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
        AppState::new(Settings::with_blocking_limit(2)),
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
