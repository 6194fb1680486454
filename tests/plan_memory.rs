//! A 100 000-waypoint line against the real server, alone in its test binary so that the
//! process's peak memory is this plan's to measure: the planner keeps solvers only while it
//! uses them and the answer is written out as its waypoints are built.

use serde_json::Value;

mod common;
use common::{start_server, x_line};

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

/// Plan `waypoints` on the X line; the answer's length in bytes and whether it ends as a
/// JSON object does (read chunk by chunk, never held).
async fn plan(base: &str, waypoints: usize) -> (usize, u8) {
    let mut r = reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/line"))
        .json(&x_line(waypoints))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let (mut length, mut last) = (0, 0);
    while let Some(chunk) = r.chunk().await.unwrap() {
        length += chunk.len();
        last = *chunk.last().unwrap_or(&last);
    }
    (length, last)
}

#[tokio::test]
async fn a_100000_waypoint_line_peaks_under_40_mb_above_idle() {
    const LIMIT: u64 = 40 << 20;
    let base = start_server().await;
    // Warm: the runtime's threads, the allocator's arenas, the router.
    plan(&base, 2000).await;
    let idle = status_bytes("VmRSS:");
    // Reset the peak (VmHWM) to what is resident now.
    std::fs::write("/proc/self/clear_refs", "5").expect("the kernel resets the peak RSS");
    assert!(status_bytes("VmHWM:") <= idle + (1 << 20));
    let (length, last) = plan(&base, 100_000).await;
    let peak = status_bytes("VmHWM:");
    // The answer is whole: as long as recorded before the change, and closed.
    let cases: Vec<Value> =
        serde_json::from_str(include_str!("data/plan_answers.json")).expect("the recorded cases");
    let recorded = cases
        .iter()
        .find(|c| c["name"] == "x_line_100000")
        .expect("the 100000-waypoint case");
    assert_eq!(length as u64, recorded["bytes"].as_u64().unwrap());
    assert_eq!(last, b'}');
    let above = peak.saturating_sub(idle);
    eprintln!(
        "idle {:.1} MB, peak {:.1} MB: {:.1} MB above idle",
        idle as f64 / 1e6,
        peak as f64 / 1e6,
        above as f64 / 1e6
    );
    assert!(
        above <= LIMIT,
        "the plan peaked {} MB above the idle process ({} MB idle, {} MB peak)",
        above >> 20,
        idle >> 20,
        peak >> 20
    );
}
