//! The `swivel` binary as an operator runs it: flags and environment, compact JSON logs with
//! request ids, and SIGTERM draining (`/readyz` 503) with a WebSocket plan in flight before a
//! clean exit.

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;

const SWIVEL: &str = env!("CARGO_BIN_EXE_swivel");

#[test]
fn help_documents_every_setting_with_its_variable() {
    let out = Command::new(SWIVEL)
        .args(["serve", "--help"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    for (flag, var) in [
        ("--addr", "SWIVEL_ADDR"),
        ("--request-timeout", "SWIVEL_REQUEST_TIMEOUT"),
        ("--header-timeout", "SWIVEL_HEADER_TIMEOUT"),
        ("--concurrency-limit", "SWIVEL_CONCURRENCY_LIMIT"),
        ("--blocking-limit", "SWIVEL_BLOCKING_LIMIT"),
        ("--blocking-queue", "SWIVEL_BLOCKING_QUEUE"),
        ("--shutdown-grace", "SWIVEL_SHUTDOWN_GRACE"),
        ("--drain", "SWIVEL_DRAIN"),
        ("--write-timeout", "SWIVEL_WRITE_TIMEOUT"),
        ("--max-sessions", "SWIVEL_MAX_SESSIONS"),
        ("--log-format", "SWIVEL_LOG_FORMAT"),
        ("--allowed-origins", "SWIVEL_ALLOWED_ORIGINS"),
    ] {
        assert!(help.contains(flag), "{flag} missing:\n{help}");
        assert!(
            help.contains(&format!("env: {var}")),
            "{var} missing:\n{help}"
        );
    }
}

#[test]
fn a_bad_setting_is_refused_before_serving() {
    let out = Command::new(SWIVEL)
        .args(["serve", "--addr", "127.0.0.1:0"])
        .env("SWIVEL_REQUEST_TIMEOUT", "-3")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--request-timeout") && err.contains("-3"),
        "{err}"
    );
}

/// The binary serving on a free port with `args` and JSON logs at `RUST_LOG=info`: the child
/// and its base URL.
fn spawn(args: &[&str]) -> (std::process::Child, String) {
    let mut child = Command::new(SWIVEL)
        .args(["serve", "--addr", "127.0.0.1:0"])
        .args(args)
        .env("SWIVEL_LOG_FORMAT", "json")
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("{line:?}"))
        .to_string();
    (child, base)
}

/// A plain HTTP/1.1 GET over std: the status line and the rest.
fn get(base: &str, path: &str, headers: &str) -> String {
    use std::io::Write;
    let addr = base.trim_start_matches("http://");
    let mut tcp = std::net::TcpStream::connect(addr).unwrap();
    write!(
        tcp,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\n{headers}Connection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = String::new();
    tcp.read_to_string(&mut answer).unwrap();
    answer
}

/// SIGTERM, then the exit status (within 60 s) and every log line, parsed.
fn terminate(mut child: std::process::Child) -> (std::process::ExitStatus, Vec<Value>, String) {
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    wait_and_read(child.id(), &mut child)
}

fn wait_and_read(
    pid: u32,
    child: &mut std::process::Child,
) -> (std::process::ExitStatus, Vec<Value>, String) {
    let deadline = Instant::now() + Duration::from_secs(60);
    let exit = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "{pid}: no exit after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut logs = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut logs)
        .unwrap();
    let lines = logs
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    (exit, lines, logs)
}

#[test]
fn json_logs_are_one_compact_line_per_request_and_sigterm_exits_0() {
    let (child, base) = spawn(&["--drain", "0", "--max-sessions", "1"]);
    let answer = get(&base, "/v1/robots", "x-request-id: trace-me-42\r\n");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    for probe in ["/healthz", "/readyz", "/metrics"] {
        assert!(get(&base, probe, "").starts_with("HTTP/1.1 200"), "{probe}");
    }
    // One session is the limit: a second is shed with 503 (a raw upgrade request).
    let upgrade = "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";
    let addr = base.trim_start_matches("http://").to_string();
    let mut first = std::net::TcpStream::connect(&addr).unwrap();
    {
        use std::io::Write;
        write!(
            first,
            "GET /v1/trajectories/stream HTTP/1.1\r\nHost: {addr}\r\n{upgrade}\r\n"
        )
        .unwrap();
        let mut head = [0u8; 12];
        first.read_exact(&mut head).unwrap();
        assert_eq!(&head, b"HTTP/1.1 101");
    }
    let shed = get(&base, "/v1/trajectories/stream", upgrade);
    assert!(shed.starts_with("HTTP/1.1 503"), "{shed}");
    drop(first);
    let (exit, lines, logs) = terminate(child);
    assert!(exit.success(), "{exit:?}");
    let requests: Vec<&Value> = lines.iter().filter(|l| l.get("method").is_some()).collect();
    // The request line: flat, with its id and a latency in (fractional) milliseconds, and no
    // span repeated on it.
    let robots = requests
        .iter()
        .find(|l| l["request_id"] == "trace-me-42")
        .unwrap_or_else(|| panic!("no line with the request id:\n{logs}"));
    assert_eq!(
        (&robots["status"], &robots["level"]),
        (&json!(200), &json!("INFO"))
    );
    assert!(robots["latency_ms"].is_f64(), "{robots}");
    assert!(
        robots.get("span").is_none() && robots.get("spans").is_none(),
        "{robots}"
    );
    // Probes and scrapes are below INFO.
    assert!(
        !requests.iter().any(|l| ["/healthz", "/readyz", "/metrics"]
            .contains(&l["uri"].as_str().unwrap_or(""))),
        "{logs}"
    );
    // The shed upgrade: one WARN line, naming its problem type; nothing is an ERROR.
    let warned: Vec<&&Value> = requests.iter().filter(|l| l["status"] == 503).collect();
    assert_eq!(warned.len(), 1, "{logs}");
    assert_eq!(warned[0]["level"], "WARN");
    assert_eq!(warned[0]["problem"], "urn:swivel:problem:overloaded");
    assert!(!lines.iter().any(|l| l["level"] == "ERROR"), "{logs}");
    assert!(
        lines.iter().any(|l| l["message"]
            .as_str()
            .unwrap_or("")
            .contains("stopped accepting")),
        "{logs}"
    );
}

#[tokio::test]
async fn sigterm_drains_then_lets_the_streamed_plan_end_with_done_then_1001() {
    let (child, base) = spawn(&["--drain", "0.5", "--shutdown-grace", "30"]);
    let url = format!(
        "{}/v1/trajectories/stream",
        base.replace("http://", "ws://")
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(url).await.unwrap();
    // A 3 s realtime line: it starts before SIGTERM and ends long after the drain.
    let request = json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
        "goal": {"position": [-0.2, -0.6, 0.3], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
        "waypoints": 30, "duration": 3.0});
    ws.send(Message::Text(
        json!({"type": "plan", "id": "a", "request": request, "pace": "realtime"})
            .to_string()
            .into(),
    ))
    .await
    .unwrap();
    let started = ws.next().await.unwrap().unwrap();
    assert!(
        started.to_text().unwrap().contains("\"started\""),
        "{started}"
    );
    let pid = child.id();
    let kill = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    // Not ready from SIGTERM on, while still serving.
    let deadline = Instant::now() + Duration::from_secs(10);
    let ready_base = base.clone();
    let draining = tokio::task::spawn_blocking(move || {
        loop {
            let answer = get(&ready_base, "/readyz", "");
            if answer.starts_with("HTTP/1.1 503") {
                return answer;
            }
            assert!(Instant::now() < deadline, "still ready: {answer}");
            std::thread::sleep(Duration::from_millis(10));
        }
    })
    .await
    .unwrap();
    assert!(draining.contains("draining"), "{draining}");
    let (mut waypoints, mut done) = (0, false);
    let code = loop {
        match tokio::time::timeout(Duration::from_secs(30), ws.next())
            .await
            .expect("the server acts")
        {
            Some(Ok(Message::Text(t))) => {
                let m: Value = serde_json::from_str(&t).unwrap();
                match m["type"].as_str() {
                    Some("waypoint") => waypoints += 1,
                    Some("done") => done = true,
                    other => panic!("unexpected {other:?}: {m}"),
                }
            }
            Some(Ok(Message::Close(frame))) => break frame.map(|f| f.code),
            Some(Ok(_)) => {}
            other => panic!("expected a close frame, got {other:?}"),
        }
    };
    assert!(
        done && waypoints == 30,
        "{waypoints} waypoints, done: {done}"
    );
    assert_eq!(code, Some(CloseCode::Away));
    let mut child = child;
    let (exit, lines, logs) = tokio::task::spawn_blocking(move || wait_and_read(pid, &mut child))
        .await
        .unwrap();
    assert!(exit.success(), "{exit:?}");
    assert!(
        lines
            .iter()
            .any(|l| l["message"] == "closing a WebSocket" && l["code"] == 1001),
        "{logs}"
    );
}

#[test]
fn with_a_metrics_address_metrics_and_probes_are_served_there_and_not_on_the_public_port() {
    let mut child = Command::new(SWIVEL)
        .args(["serve", "--addr", "127.0.0.1:0", "--drain", "0"])
        .env("SWIVEL_METRICS_ADDR", "127.0.0.1:0")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut address = |prefix: &str| {
        let mut line = String::new();
        stdout.read_line(&mut line).unwrap();
        line.trim()
            .strip_prefix(prefix)
            .unwrap_or_else(|| panic!("{line:?}"))
            .to_string()
    };
    let public = address("listening on ");
    let metrics = address("metrics on ");
    assert!(get(&public, "/metrics", "").starts_with("HTTP/1.1 404"));
    assert!(get(&public, "/v1/robots", "").starts_with("HTTP/1.1 200"));
    let scrape = get(&metrics, "/metrics", "");
    assert!(scrape.starts_with("HTTP/1.1 200"), "{scrape}");
    assert!(
        scrape.contains("swivel_http_requests_total{route=\"/v1/robots\""),
        "{scrape}"
    );
    for probe in ["/healthz", "/readyz"] {
        assert!(
            get(&metrics, probe, "").starts_with("HTTP/1.1 200"),
            "{probe}"
        );
    }
    assert!(get(&metrics, "/v1/robots", "").starts_with("HTTP/1.1 404"));
    let (exit, _, _) = {
        let status = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(s) = child.try_wait().unwrap() {
                break (s, (), ());
            }
            assert!(Instant::now() < deadline, "no exit after SIGTERM");
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    assert!(exit.success(), "{exit:?}");
}
