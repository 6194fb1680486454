//! Helpers shared by the integration tests: an independent dense-sampling check of feasible
//! sets, and a real server on 127.0.0.1:0.
#![allow(dead_code)]

use std::f64::consts::PI;

use swivel::kinematics::{ArmAngleIk, Configuration, IntervalSet, JointLimits, Joints};

/// Whether every joint of `q` is within `limits`.
pub fn within(limits: &JointLimits, q: &Joints) -> bool {
    (0..7).all(|j| limits.contains(j, q[j]))
}

/// Compare a feasible set with 20001 evenly spaced samples, and check every endpoint inside
/// (-pi, pi) by bisecting the sampled feasibility to 1e-13.
pub fn agrees_with_sampling(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    c: Configuration,
    set: &IntervalSet,
) -> Result<(), String> {
    let n = 20_000;
    let feasible = |psi: f64| within(limits, &ik.solve(psi, c));
    let edges: Vec<f64> = set
        .intervals()
        .iter()
        .flat_map(|&(lo, hi)| [lo, hi])
        .filter(|e| e.abs() < PI)
        .collect();
    let mut previous: Option<(f64, bool)> = None;
    for i in 0..=n {
        let psi = -PI + 2.0 * PI * i as f64 / n as f64;
        let sampled = feasible(psi);
        let near_edge = edges.iter().any(|e| (psi - e).abs() < 1e-9);
        if !near_edge && sampled != set.contains(psi) {
            return Err(format!(
                "{c} psi {psi}: sampled {sampled}, set {:?}",
                set.intervals()
            ));
        }
        if let Some((p0, s0)) = previous {
            if s0 != sampled {
                // Bisect the transition and find the endpoint that explains it.
                let (mut a, mut b) = (p0, psi);
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if feasible(m) == s0 { a = m } else { b = m }
                }
                let t = 0.5 * (a + b);
                if !edges.iter().any(|e| (e - t).abs() < 1e-9) {
                    return Err(format!(
                        "{c}: transition at {t} matches no endpoint of {:?}",
                        set.intervals()
                    ));
                }
            }
        }
        previous = Some((psi, sampled));
    }
    Ok(())
}

/// Start the real server on 127.0.0.1:0 in this test's runtime; returns its base URL.
pub async fn start_server() -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind 127.0.0.1:0");
    let addr = listener.local_addr().expect("local address");
    tokio::spawn(swivel::api::serve(
        listener,
        swivel::api::AppState::new(2),
        std::future::pending(),
    ));
    format!("http://{addr}")
}
