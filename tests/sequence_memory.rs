//! A sequence of about 100 000 samples against the real server, alone in its test binary so
//! that the process's peak memory is this plan's to measure: a sequence's samples are built as
//! they are written out, over REST (JSON and CSV) and the stream, and never held together.

use serde_json::{Value, json};

mod common;
use common::{I, connect, next, send, start_server};

/// The peak resident memory a plan may add to the idle process.
const LIMIT: u64 = 40 << 20;

/// A line of `/proc/self/status` in bytes (its figures are kB).
fn status_bytes(key: &str) -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| {
            l.strip_prefix(key)?
                .trim()
                .strip_suffix("kB")?
                .trim()
                .parse()
                .ok()
        })
        .map(|kb: u64| kb * 1024)
        .unwrap_or_else(|| panic!("no {key} in /proc/self/status"))
}

/// The X line there and back as two LINs at `speed` (m/s) of the TCP, sampled every 1 ms.
fn slow_sequence(speed: f64) -> Value {
    let at = |x: f64| json!({"position": [x, -0.6, 0.3], "rotation": I});
    json!({"start": at(0.2),
           "segments": [{"type": "lin", "goal": at(-0.2)}, {"type": "lin", "goal": at(0.2)}],
           "limits": {"joint_velocity": ([1.0; 7]), "joint_acceleration": ([2.0; 7]),
                      "cartesian_velocity": speed},
           "sample_time": 0.001})
}

/// How many times `needle` occurs in a body read chunk by chunk (never held whole), and its
/// last byte.
#[derive(Default)]
struct Count {
    found: usize,
    carry: Vec<u8>,
    last: u8,
}

impl Count {
    fn take(&mut self, chunk: &[u8], needle: &[u8]) {
        let mut window = std::mem::take(&mut self.carry);
        window.extend_from_slice(chunk);
        self.found += window
            .windows(needle.len())
            .filter(|w| *w == needle)
            .count();
        // A needle split between two chunks is counted in the next window, and never twice:
        // what is carried is shorter than it.
        let keep = window.len().min(needle.len() - 1);
        self.carry = window[window.len() - keep..].to_vec();
        self.last = *chunk.last().unwrap_or(&self.last);
    }
}

/// POST the sequence with `accept`: how many times `needle` occurs in the answer, and its last
/// byte.
async fn rest(base: &str, body: &Value, accept: &str, needle: &[u8]) -> (usize, u8) {
    let mut r = reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/sequence"))
        .header("accept", accept)
        .json(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let mut count = Count::default();
    while let Some(chunk) = r.chunk().await.unwrap() {
        count.take(&chunk, needle);
    }
    (count.found, count.last)
}

/// Stream the sequence: the `started` message's waypoint count, the waypoint messages
/// received, and the `done` message.
async fn stream(base: &str, body: &Value) -> (usize, usize, Value) {
    let mut ws = connect(base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "m", "endpoint": "sequence", "request": body}),
    )
    .await;
    let started = next(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    let mut received = 0;
    loop {
        let m = next(&mut ws).await;
        match m["type"].as_str() {
            Some("waypoint") => received += 1,
            Some("done") => {
                return (started["waypoints"].as_u64().unwrap() as usize, received, m);
            }
            other => panic!("unexpected {other:?}: {m}"),
        }
    }
}

/// The peak resident memory above the idle process while `plan` runs, and what it gives.
async fn peak_above_idle<T>(plan: impl std::future::Future<Output = T>) -> (u64, T) {
    let idle = status_bytes("VmRSS:");
    // Reset the peak (VmHWM) to what is resident now.
    std::fs::write("/proc/self/clear_refs", "5").expect("the kernel resets the peak RSS");
    assert!(status_bytes("VmHWM:") <= idle + (1 << 20));
    let out = plan.await;
    (status_bytes("VmHWM:").saturating_sub(idle), out)
}

#[tokio::test]
async fn a_100000_sample_sequence_peaks_under_40_mb_above_idle_over_rest_and_the_stream() {
    let base = start_server().await;
    // Warm: the runtime's threads, the allocator's arenas, the router, the socket.
    let warm = slow_sequence(0.2);
    rest(&base, &warm, "application/json", b"\"segment\":").await;
    rest(&base, &warm, "text/csv", b"\n").await;
    stream(&base, &warm).await;

    let body = slow_sequence(0.0085);
    let (above_json, (samples, last)) =
        peak_above_idle(rest(&base, &body, "application/json", b"\"segment\":")).await;
    // One `segment` member a waypoint, none elsewhere (the segments' summaries are typed), and
    // the answer closed.
    assert!(
        (90_000..=100_000).contains(&samples),
        "{samples} samples: the test wants about 100 000"
    );
    assert_eq!(last, b'}');
    let (above_csv, (lines, last)) = peak_above_idle(rest(&base, &body, "text/csv", b"\n")).await;
    // The header and one line a sample.
    assert_eq!((lines, last), (samples + 1, b'\n'));
    let (above_stream, (announced, received, done)) = peak_above_idle(stream(&base, &body)).await;
    assert_eq!((announced, received), (samples, samples));
    assert_eq!(done["segments"].as_array().map(Vec::len), Some(2), "{done}");
    for (what, above) in [
        ("JSON", above_json),
        ("CSV", above_csv),
        ("the stream", above_stream),
    ] {
        eprintln!("{what}: {:.1} MB above idle", above as f64 / 1e6);
        assert!(
            above <= LIMIT,
            "{what}: the sequence peaked {} MB above the idle process",
            above >> 20
        );
    }
}
