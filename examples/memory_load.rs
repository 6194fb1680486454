//! Memory under load for `bench/memory_load.sh`: `sessions` WebSocket clients each ask for a
//! `waypoints`-waypoint plan at immediate pace and read it slowly (a pause every 1000 messages),
//! while `rest` clients ask for the same plan over REST at once; meanwhile `/healthz` is polled
//! and the server's resident memory (`/proc/<pid>/status`) sampled every 20 ms. Prints the peak
//! resident memory, how every request ended (whole, 503, or anything else: a lost or truncated
//! answer) and whether `/healthz` ever failed.
//!
//! `cargo run --release --example memory_load -- http://127.0.0.1:8080 <server pid> 32 16 100000`

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

fn line(waypoints: usize) -> Value {
    let rotation = json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": rotation},
           "goal": {"position": [-0.2, -0.6, 0.3], "rotation": rotation},
           "waypoints": waypoints})
}

/// How one request ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Whole,
    Refused,
    Other,
}

async fn streamed(base: String, waypoints: usize) -> Outcome {
    let url = format!(
        "{}/v1/trajectories/stream",
        base.replace("http://", "ws://")
    );
    let Ok((mut ws, _)) = tokio_tungstenite::connect_async(url).await else {
        return Outcome::Other;
    };
    let plan = json!({"type": "plan", "id": "m", "request": line(waypoints)});
    if ws
        .send(Message::Text(plan.to_string().into()))
        .await
        .is_err()
    {
        return Outcome::Other;
    }
    let mut count = 0usize;
    while let Some(Ok(m)) = ws.next().await {
        let Message::Text(t) = m else { continue };
        if t.contains("\"type\":\"waypoint\"") {
            count += 1;
            if count % 1000 == 0 {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            continue;
        }
        let v: Value = serde_json::from_str(&t).unwrap_or(Value::Null);
        match v["type"].as_str() {
            Some("started") => {}
            Some("done") if count == waypoints => return Outcome::Whole,
            Some("error") if v["problem"]["status"] == 503 => return Outcome::Refused,
            _ => return Outcome::Other,
        }
    }
    Outcome::Other
}

async fn rest(client: reqwest::Client, base: String, waypoints: usize) -> Outcome {
    let Ok(r) = client
        .post(format!("{base}/v1/trajectories/line"))
        .json(&line(waypoints))
        .send()
        .await
    else {
        return Outcome::Other;
    };
    match r.status().as_u16() {
        503 => Outcome::Refused,
        // Parsed off the runtime: 16 answers of 73 MB parsed on it would stall this process's
        // own /healthz poller for seconds, which would count as the server's failures.
        200 => match r.bytes().await {
            Ok(body) => {
                let parsed = tokio::task::spawn_blocking(move || {
                    serde_json::from_slice::<Value>(&body)
                        .is_ok_and(|v| v["waypoints"].as_array().map(Vec::len) == Some(waypoints))
                })
                .await;
                if parsed.unwrap_or(false) {
                    Outcome::Whole
                } else {
                    Outcome::Other
                }
            }
            Err(_) => Outcome::Other,
        },
        _ => Outcome::Other,
    }
}

fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn tally(name: &str, outcomes: &[Outcome]) {
    let count = |o| outcomes.iter().filter(|&&x| x == o).count();
    println!(
        "{name}: {} whole, {} refused with 503, {} other",
        count(Outcome::Whole),
        count(Outcome::Refused),
        count(Outcome::Other)
    );
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let base = args
        .get(1)
        .cloned()
        .unwrap_or("http://127.0.0.1:8080".into());
    let pid: u32 = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .expect("the server's pid");
    let sessions: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(32);
    let rests: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(16);
    let waypoints: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let idle_sessions: usize = args.get(6).and_then(|s| s.parse().ok()).unwrap_or(0);
    if idle_sessions > 0 {
        // Idle sessions first, measured alone: each holds its socket's buffers and state.
        let before = rss_kib(pid);
        let url = format!(
            "{}/v1/trajectories/stream",
            base.replace("http://", "ws://")
        );
        let mut open = Vec::with_capacity(idle_sessions);
        for _ in 0..idle_sessions {
            match tokio_tungstenite::connect_async(url.as_str()).await {
                Ok((ws, _)) => open.push(ws),
                Err(e) => {
                    println!("idle session {} refused: {e}", open.len());
                    break;
                }
            }
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
        let with = rss_kib(pid);
        println!(
            "{} idle WebSocket sessions: resident {:.1} MB, {:.1} MB above the {:.1} MB before ({:.1} KB a session)",
            open.len(),
            with as f64 / 1024.0,
            with.saturating_sub(before) as f64 / 1024.0,
            before as f64 / 1024.0,
            with.saturating_sub(before) as f64 / open.len().max(1) as f64
        );
        drop(open);
        // The load's sessions would be refused at --max-sessions while these are still open.
        let client = reqwest::Client::new();
        loop {
            let text = match client.get(format!("{base}/metrics")).send().await {
                Ok(r) => r.text().await.unwrap_or_default(),
                Err(_) => String::new(),
            };
            if text
                .lines()
                .any(|l| l == "swivel_websocket_sessions_open 0")
            {
                break;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    let done = Arc::new(AtomicBool::new(false));
    let peak = Arc::new(AtomicU64::new(0));
    let health_failures = Arc::new(AtomicU64::new(0));
    let idle = rss_kib(pid);
    let sampler = tokio::spawn({
        let (done, peak) = (done.clone(), peak.clone());
        async move {
            while !done.load(Ordering::Relaxed) {
                peak.fetch_max(rss_kib(pid), Ordering::Relaxed);
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
    });
    let health = tokio::spawn({
        let (done, failures, base) = (done.clone(), health_failures.clone(), base.clone());
        async move {
            let client = reqwest::Client::new();
            while !done.load(Ordering::Relaxed) {
                let ok = tokio::time::timeout(
                    Duration::from_secs(2),
                    client.get(format!("{base}/healthz")).send(),
                )
                .await
                .is_ok_and(|r| r.is_ok_and(|r| r.status() == 200));
                if !ok {
                    failures.fetch_add(1, Ordering::Relaxed);
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
    });
    let start = Instant::now();
    let ws: Vec<_> = (0..sessions)
        .map(|_| tokio::spawn(streamed(base.clone(), waypoints)))
        .collect();
    let client = reqwest::Client::new();
    let http: Vec<_> = (0..rests)
        .map(|_| tokio::spawn(rest(client.clone(), base.clone(), waypoints)))
        .collect();
    let mut ws_out = Vec::new();
    for t in ws {
        ws_out.push(t.await.unwrap_or(Outcome::Other));
    }
    let mut rest_out = Vec::new();
    for t in http {
        rest_out.push(t.await.unwrap_or(Outcome::Other));
    }
    done.store(true, Ordering::Relaxed);
    let _ = (sampler.await, health.await);
    let ended = Instant::now();
    println!(
        "{sessions} WebSocket + {rests} REST plans of {waypoints} waypoints in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    tally("websocket", &ws_out);
    tally("rest", &rest_out);
    println!(
        "resident memory: idle {:.0} MB, peak {:.0} MB",
        idle as f64 / 1024.0,
        peak.load(Ordering::Relaxed) as f64 / 1024.0
    );
    println!(
        "/healthz failures: {}",
        health_failures.load(Ordering::Relaxed)
    );
    // After the load: does the resident memory come back down?
    for after in [5, 10, 20, 30] {
        tokio::time::sleep_until((ended + Duration::from_secs(after)).into()).await;
        println!(
            "{after} s after the load: resident {:.0} MB ({:+.0} MB from idle)",
            rss_kib(pid) as f64 / 1024.0,
            (rss_kib(pid) as f64 - idle as f64) / 1024.0
        );
    }
}
