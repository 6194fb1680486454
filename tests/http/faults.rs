//! The server under faults, on a real socket: oversized bodies, requests past the timeout,
//! overload, half-sent headers, clients that leave mid-request, foreign WebSocket origins,
//! and the metrics that report them.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use axum::extract::State;
use axum::routing::get;
use serde_json::{Value, json};
use swivel::api::{AppState, Settings, layered, routes};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::common;
use common::{metric, start_server_with};

/// A route whose blocking job runs until it is cancelled (at most 20 s): it stands for any
/// CPU-heavy request, without depending on how fast this machine samples.
async fn spin(State(state): State<AppState>) -> Result<&'static str, swivel::api::ApiError> {
    state
        .blocking(|cancel| {
            let start = Instant::now();
            while !cancel.load(Ordering::Relaxed) && start.elapsed() < Duration::from_secs(20) {
                std::thread::sleep(Duration::from_millis(1));
            }
        })
        .await?;
    Ok("finished")
}

/// Serve the real middleware and routes plus `/spin` with these settings.
async fn start_spinning(settings: Settings) -> String {
    let state = AppState::new(settings);
    let app = layered(routes().route("/spin", get(spin)), state.clone());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(swivel::api::serve_router(
        listener,
        state,
        app,
        std::future::pending(),
    ));
    format!("http://{addr}")
}

/// Poll `name` until it equals `want`, for up to `within`.
async fn metric_becomes(base: &str, name: &str, want: f64, within: Duration) -> bool {
    let deadline = Instant::now() + within;
    loop {
        if metric(base, name).await == want {
            return true;
        }
        if Instant::now() > deadline {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

async fn assert_problem(r: reqwest::Response, status: u16) -> Value {
    assert_eq!(r.status(), status);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["status"], status);
    body
}

#[tokio::test]
async fn bodies_over_4_mib_are_413_with_or_without_a_length() {
    let base = start_server_with(AppState::new(Settings::with_blocking_limit(1))).await;
    let big = vec![b' '; 4 * 1024 * 1024 + 1];
    let client = reqwest::Client::new();
    let r = client
        .post(format!("{base}/v1/fk"))
        .header("content-type", "application/json")
        .body(big.clone())
        .send()
        .await
        .unwrap();
    let p = assert_problem(r, 413).await;
    assert_eq!(p["type"], "urn:swivel:problem:payload-too-large");
    // Chunked: no Content-Length, so only reading the body finds out.
    let addr = base.trim_start_matches("http://").to_string();
    let tcp = TcpStream::connect(&addr).await.unwrap();
    let (mut rx, mut tx) = tcp.into_split();
    let writer = tokio::spawn(async move {
        let head = format!(
            "POST /v1/fk HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
             Transfer-Encoding: chunked\r\n\r\n"
        );
        tx.write_all(head.as_bytes()).await?;
        for chunk in big.chunks(64 * 1024) {
            tx.write_all(format!("{:x}\r\n", chunk.len()).as_bytes())
                .await?;
            tx.write_all(chunk).await?;
            tx.write_all(b"\r\n").await?;
        }
        tx.write_all(b"0\r\n\r\n").await
    });
    let mut answer = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(10), rx.read_to_end(&mut answer)).await;
    let answer = String::from_utf8_lossy(&answer);
    assert!(answer.starts_with("HTTP/1.1 413"), "{answer}");
    assert!(
        answer
            .to_ascii_lowercase()
            .contains("content-type: application/problem+json"),
        "{answer}"
    );
    assert!(
        answer.contains("urn:swivel:problem:payload-too-large"),
        "{answer}"
    );
    // The server may stop reading once it has answered; the writer's error is no concern.
    let _ = writer.await;
    // Just under the limit is parsed (and is not JSON).
    let r = client
        .post(format!("{base}/v1/fk"))
        .body(vec![b' '; 4 * 1024 * 1024 - 1])
        .send()
        .await
        .unwrap();
    assert_problem(r, 400).await;
}

#[tokio::test]
async fn a_request_past_the_timeout_is_503_and_its_work_stops() {
    let base = start_spinning(Settings {
        request_timeout: Duration::from_millis(300),
        ..Settings::default()
    })
    .await;
    let start = Instant::now();
    let r = reqwest::get(format!("{base}/spin")).await.unwrap();
    let took = start.elapsed();
    let p = assert_problem(r, 503).await;
    assert_eq!(p["type"], "urn:swivel:problem:timeout");
    assert!(took < Duration::from_secs(5), "answered after {took:?}");
    assert!(
        metric_becomes(
            &base,
            "swivel_blocking_jobs_running",
            0.0,
            Duration::from_secs(5)
        )
        .await,
        "the job stops"
    );
    assert_eq!(
        metric(&base, "swivel_blocking_jobs_cancelled_total").await,
        1.0
    );
    assert_eq!(
        metric(&base, "swivel_http_requests_timed_out_total").await,
        1.0
    );
}

#[tokio::test]
async fn a_client_that_leaves_mid_request_stops_its_work() {
    let base = start_spinning(Settings::default()).await;
    let addr = base.trim_start_matches("http://").to_string();
    let mut tcp = TcpStream::connect(&addr).await.unwrap();
    tcp.write_all(format!("GET /spin HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes())
        .await
        .unwrap();
    assert!(
        metric_becomes(
            &base,
            "swivel_blocking_jobs_running",
            1.0,
            Duration::from_secs(5)
        )
        .await,
        "the job starts"
    );
    drop(tcp);
    assert!(
        metric_becomes(
            &base,
            "swivel_blocking_jobs_running",
            0.0,
            Duration::from_secs(5)
        )
        .await,
        "the job stops when its client has gone (it would spin 20 s)"
    );
    assert_eq!(
        metric(&base, "swivel_blocking_jobs_cancelled_total").await,
        1.0
    );
}

#[tokio::test]
async fn overload_is_shed_with_503_and_retry_after_and_the_server_recovers() {
    let base = start_server_with(AppState::new(Settings {
        concurrency_limit: 2,
        blocking_limit: 1,
        blocking_queue: 1,
        ..Settings::default()
    }))
    .await;
    let client = reqwest::Client::new();
    let body = json!({"samples": 1_000_000, "return_points": 0});
    let requests = (0..12).map(|_| {
        let client = client.clone();
        let url = format!("{base}/v1/workspace");
        let body = body.clone();
        tokio::spawn(async move { client.post(url).json(&body).send().await })
    });
    let responses = tokio::time::timeout(
        Duration::from_secs(60),
        futures_util::future::join_all(requests),
    )
    .await
    .expect("no request hangs");
    let mut ok = 0;
    let mut shed = 0;
    for r in responses {
        let r = r.unwrap().unwrap();
        match r.status().as_u16() {
            200 => ok += 1,
            503 => {
                assert_eq!(r.headers()["retry-after"], "1");
                let p = assert_problem(r, 503).await;
                assert_eq!(p["type"], "urn:swivel:problem:overloaded");
                shed += 1;
            }
            s => panic!("unexpected status {s}: {}", r.text().await.unwrap()),
        }
    }
    assert!(ok >= 1 && shed >= 1, "{ok} answered, {shed} shed");
    // Each refusal counted once, under the bound that refused it.
    let text = reqwest::get(format!("{base}/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let counted: f64 = ["concurrency", "blocking_queue"]
        .iter()
        .filter_map(|reason| {
            let series = format!("swivel_http_requests_shed_total{{reason=\"{reason}\"}} ");
            text.lines()
                .find_map(|l| l.strip_prefix(&series)?.parse::<f64>().ok())
        })
        .sum();
    assert_eq!(counted, shed as f64, "{text}");
    // Recovered: the same request is answered once the load is gone.
    let r = client
        .post(format!("{base}/v1/workspace"))
        .json(&json!({"samples": 1000, "return_points": 0}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}

#[tokio::test]
async fn a_half_sent_header_is_dropped_after_the_header_timeout() {
    let base = start_server_with(AppState::new(Settings {
        header_timeout: Duration::from_millis(500),
        ..Settings::default()
    }))
    .await;
    let addr = base.trim_start_matches("http://");
    let mut tcp = TcpStream::connect(addr).await.unwrap();
    tcp.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
        .await
        .unwrap();
    let start = Instant::now();
    let mut buf = Vec::new();
    let read = tokio::time::timeout(Duration::from_secs(10), tcp.read_to_end(&mut buf))
        .await
        .expect("the server closes the connection");
    // Closed (EOF or reset), having answered nothing but perhaps a 408.
    let text = String::from_utf8_lossy(&buf);
    assert!(
        read.is_err() || buf.is_empty() || text.starts_with("HTTP/1.1 408"),
        "{text}"
    );
    let took = start.elapsed();
    assert!(
        took >= Duration::from_millis(400) && took < Duration::from_secs(5),
        "{took:?}"
    );
    // A whole request is still answered.
    assert_eq!(
        reqwest::get(format!("{base}/healthz"))
            .await
            .unwrap()
            .status(),
        200
    );
}

#[tokio::test]
async fn websockets_from_foreign_origins_are_403_before_the_upgrade() {
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let base = start_server_with(AppState::new(Settings {
        allowed_origins: vec!["https://dash.example".into()],
        ..Settings::default()
    }))
    .await;
    let url = format!("{}/v1/trajectories/stream", base.replace("http", "ws"));
    let own = base.clone();
    for (origin, allowed) in [
        (None, true),
        (Some(own.as_str()), true),
        (Some("https://dash.example"), true),
        (Some("https://evil.example"), false),
    ] {
        let mut req = url.as_str().into_client_request().unwrap();
        if let Some(o) = origin {
            req.headers_mut().insert("origin", o.parse().unwrap());
        }
        match tokio_tungstenite::connect_async(req).await {
            Ok(_) => assert!(allowed, "{origin:?} was let in"),
            Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
                assert!(!allowed, "{origin:?} was refused");
                assert_eq!(r.status(), 403);
                let body = String::from_utf8(r.body().clone().unwrap_or_default()).unwrap();
                assert!(body.contains("allowed-origins"), "{body}");
            }
            Err(e) => panic!("{origin:?}: {e}"),
        }
    }
}

#[tokio::test]
async fn websocket_sessions_beyond_the_limit_are_503_and_the_slot_comes_back() {
    let base = start_server_with(AppState::new(Settings {
        max_sessions: 1,
        ..Settings::default()
    }))
    .await;
    let url = format!("{}/v1/trajectories/stream", base.replace("http", "ws"));
    let (first, _) = tokio_tungstenite::connect_async(url.as_str())
        .await
        .unwrap();
    match tokio_tungstenite::connect_async(url.as_str()).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => {
            assert_eq!(r.status(), 503);
            assert_eq!(r.headers()["retry-after"], "1");
        }
        other => panic!("a second session was not refused: {other:?}"),
    }
    drop(first);
    // The server notices the closed socket and frees the slot.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match tokio_tungstenite::connect_async(url.as_str()).await {
            Ok(_) => break,
            Err(_) if Instant::now() < deadline => {
                tokio::time::sleep(Duration::from_millis(50)).await
            }
            Err(e) => panic!("the slot did not come back: {e}"),
        }
    }
    assert_eq!(metric(&base, "swivel_websocket_sessions_total").await, 2.0);
}

#[tokio::test]
async fn metrics_count_requests_by_route_and_status() {
    let base = start_server_with(AppState::new(Settings::with_blocking_limit(1))).await;
    let client = reqwest::Client::new();
    for _ in 0..3 {
        client
            .post(format!("{base}/v1/fk"))
            .json(&json!({"joints": [0, 0.5, 0, 1, 0, 0.5, 0]}))
            .send()
            .await
            .unwrap();
    }
    client
        .post(format!("{base}/v1/fk"))
        .body("{")
        .send()
        .await
        .unwrap();
    client
        .get(format!("{base}/no/such/9"))
        .send()
        .await
        .unwrap();
    // Prometheus text 0.0.4 unless OpenMetrics is asked for.
    let r = client
        .get(format!("{base}/metrics"))
        .header("accept", "application/openmetrics-text; version=1.0.0")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("application/openmetrics-text")
    );
    assert!(r.text().await.unwrap().ends_with("# EOF\n"));
    let r = client
        .get(format!("{base}/metrics"))
        .header("accept", "text/plain")
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers()["content-type"],
        "text/plain; version=0.0.4; charset=utf-8"
    );
    let text = r.text().await.unwrap();
    let count = |labels: &str| {
        text.lines()
            .find_map(|l| {
                l.strip_prefix(&format!("swivel_http_requests_total{{{labels}}} "))?
                    .parse::<f64>()
                    .ok()
            })
            .unwrap_or(0.0)
    };
    assert_eq!(
        count(r#"route="/v1/fk",method="POST",status="200""#),
        3.0,
        "{text}"
    );
    assert_eq!(
        count(r#"route="/v1/fk",method="POST",status="400""#),
        1.0,
        "{text}"
    );
    // Unmatched paths share one series, so a scanner cannot blow up the series count.
    assert_eq!(
        count(r#"route="unmatched",method="GET",status="404""#),
        1.0,
        "{text}"
    );
    assert!(
        text.contains("swivel_http_request_duration_seconds_bucket{"),
        "{text}"
    );
    assert!(text.contains("swivel_websocket_sessions_open 0"), "{text}");
    assert!(!text.contains("# EOF"));
}
