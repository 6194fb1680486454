//! WebSocket load for `bench/load.sh`: `sessions` clients plan a line over
//! `/v1/trajectories/stream` again and again for `seconds`, while `slow` clients ask for a
//! long plan and never read. Prints plans, waypoints per second, plan latency percentiles,
//! errors, and whether the server closed every slow reader (it must, after its send timeout).
//!
//! `cargo run --release --example ws_load -- ws://127.0.0.1:8080 8 20 2 [waypoints]`

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

fn plan(id: &str, waypoints: usize) -> Message {
    let rotation = json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    Message::Text(
        json!({"type": "plan", "id": id, "request": {
            "start": {"position": [0.2, -0.6, 0.3], "rotation": rotation},
            "goal": {"position": [-0.2, -0.6, 0.3], "rotation": rotation},
            "waypoints": waypoints}})
        .to_string()
        .into(),
    )
}

#[derive(Default)]
struct Tally {
    latencies: Vec<Duration>,
    waypoints: u64,
    errors: u64,
}

async fn client(url: String, until: Instant, waypoints: usize) -> Tally {
    let mut tally = Tally::default();
    let Ok((mut ws, _)) =
        tokio_tungstenite::connect_async(format!("{url}/v1/trajectories/stream")).await
    else {
        tally.errors += 1;
        return tally;
    };
    let mut n = 0;
    while Instant::now() < until {
        n += 1;
        let start = Instant::now();
        if ws.send(plan(&n.to_string(), waypoints)).await.is_err() {
            tally.errors += 1;
            return tally;
        }
        loop {
            match ws.next().await {
                Some(Ok(Message::Text(t))) => {
                    let v: Value = serde_json::from_str(&t).unwrap_or(Value::Null);
                    match v["type"].as_str() {
                        Some("waypoint") => tally.waypoints += 1,
                        Some("done") => {
                            tally.latencies.push(start.elapsed());
                            break;
                        }
                        Some("started") => {}
                        _ => {
                            tally.errors += 1;
                            break;
                        }
                    }
                }
                Some(Ok(_)) => {}
                _ => {
                    tally.errors += 1;
                    return tally;
                }
            }
        }
    }
    let _ = ws.close(None).await;
    tally
}

/// Ask for a long plan and read nothing until `wake` (later than the server's send timeout
/// after the kernel buffers fill); then read. True if the server had cut the connection: the
/// stream ends before the plan's `done`. A server that waited for the reader would send the
/// rest and `done` once reading resumes.
async fn slow_reader(url: String, wake: Instant) -> bool {
    let Ok((ws, _)) =
        tokio_tungstenite::connect_async(format!("{url}/v1/trajectories/stream")).await
    else {
        return false;
    };
    let (mut tx, mut rx) = ws.split();
    if tx.send(plan("slow", 100_000)).await.is_err() {
        return false;
    }
    tokio::time::sleep_until(wake.into()).await;
    let cut = tokio::time::timeout(Duration::from_secs(60), async {
        while let Some(m) = rx.next().await {
            match m {
                Ok(Message::Text(t)) if t.contains("\"type\":\"done\"") => return false,
                Ok(_) => {}
                Err(_) => return true,
            }
        }
        true
    })
    .await;
    cut.unwrap_or(false)
}

fn percentile(sorted: &[Duration], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[i].as_secs_f64() * 1e3
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let url = args.get(1).cloned().unwrap_or("ws://127.0.0.1:8080".into());
    let sessions: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    let seconds: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(20);
    let slow: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(2);
    let waypoints: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let start = Instant::now();
    let until = start + Duration::from_secs(seconds);
    // The server's send timeout is 10 s; planning 100000 waypoints takes about a second.
    let wake = start + Duration::from_secs(seconds.max(20));
    let slow_tasks: Vec<_> = (0..slow)
        .map(|_| tokio::spawn(slow_reader(url.clone(), wake)))
        .collect();
    let tasks: Vec<_> = (0..sessions)
        .map(|_| tokio::spawn(client(url.clone(), until, waypoints)))
        .collect();
    let mut all = Tally::default();
    for t in tasks {
        let t = t.await.expect("client task");
        all.latencies.extend(t.latencies);
        all.waypoints += t.waypoints;
        all.errors += t.errors;
    }
    let elapsed = start.elapsed().as_secs_f64();
    let mut closed = 0;
    for t in slow_tasks {
        closed += usize::from(t.await.expect("slow task"));
    }
    all.latencies.sort();
    println!(
        "websocket: {sessions} sessions x {waypoints} waypoints for {seconds} s, {slow} slow readers"
    );
    println!(
        "  plans {}  waypoints/s {:.0}  plan latency ms p50 {:.2} p99 {:.2} p99.9 {:.2}  errors {}  slow readers closed by the server {closed}/{slow}",
        all.latencies.len(),
        all.waypoints as f64 / elapsed,
        percentile(&all.latencies, 50.0),
        percentile(&all.latencies, 99.0),
        percentile(&all.latencies, 99.9),
        all.errors,
    );
    if all.errors > 0 || closed < slow {
        std::process::exit(1);
    }
}
