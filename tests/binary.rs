//! The `swivel` binary as an operator runs it: flags and environment, JSON logs with request
//! ids, and SIGTERM ending in a clean exit.

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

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

#[test]
fn json_logs_carry_request_ids_and_sigterm_exits_0() {
    let mut child = Command::new(SWIVEL)
        .args(["serve", "--addr", "127.0.0.1:0"])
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
    let addr = base.trim_start_matches("http://").to_string();
    // A plain HTTP/1.1 request over std, so this test needs no runtime.
    let mut tcp = std::net::TcpStream::connect(&addr).unwrap();
    use std::io::Write;
    write!(
        tcp,
        "GET /healthz HTTP/1.1\r\nHost: {addr}\r\nx-request-id: trace-me-42\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut answer = String::new();
    tcp.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let deadline = Instant::now() + Duration::from_secs(20);
    let exit = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "no exit after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(exit.success(), "{exit:?}");
    let mut logs = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut logs)
        .unwrap();
    let lines: Vec<Value> = logs
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l["span"]["request_id"] == "trace-me-42" && l["fields"]["status"] == 200),
        "no response line with the request id:\n{logs}"
    );
    assert!(
        lines.iter().any(|l| l["fields"]["message"]
            .as_str()
            .unwrap_or("")
            .contains("shutting down")),
        "{logs}"
    );
}
