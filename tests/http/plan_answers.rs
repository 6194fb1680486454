//! Plans answer byte for byte what the planner answered before its waypoints were built as they
//! are sent: the bodies of `tests/data/plan_answers.json`'s requests (every strategy, bands,
//! partial plans, elbow constraints, a robot with a tool and a base, the JointTrajectory and
//! CSV formats, 3 to 100 000 waypoints), recorded with the build before that change, are
//! compared by their length and FNV-1a hash. Re-recorded when one set of limits came: the
//! plans without an acceleration limit gained its warning, the iiwa7's plan is held to its
//! new limits between waypoints (1.678217 s to 1.678238 s) and the JointTrajectory gained its
//! `header` and the summary its `joint_travel`, every other byte as before (compared member for member against the build
//! before). Re-recorded when the continuity check came to judge at its own resolution: the
//! partial plan at 100 waypoints goes one waypoint further toward the stretched arm (to
//! s = 0.522727, waypoint 51, where the old check took the fast but continuous elbow there for
//! a jump and backed off to waypoint 50); every other answer as before. Re-recorded when the
//! continuous strategy's arm plane became a smoothing spline (issue 24 point 4), member for
//! member against the build before: the fraction, max-margin and fixed answers byte for byte
//! as before; the continuous ones' joints within 2e-5 rad (the X lines, the constrained line,
//! the iiwa7's), 2.4e-3 rad (the line from joints) and 4.2e-2 rad (the partial plan at 5000
//! waypoints, which reaches as far: its fraction is unchanged), their accelerations free of
//! the old spikes at the knots (the line to a pose from joints: 9316 rad/s^2 at most before,
//! 249 now), the iiwa7's duration 1.678238 s now 1.678104 s, every other member (status,
//! configuration, fraction, warnings, waypoint count) as before.

use serde_json::Value;

use crate::common;
use common::start_server;

/// FNV-1a, 64 bits: the hash the recorded answers carry.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The status, length and hash of the answer to `case`'s request, read as it arrives.
async fn answer(base: &str, case: &Value) -> (u16, usize, String) {
    let accept = if case["accept_csv"] == true {
        "text/csv"
    } else {
        "application/json"
    };
    let mut r = reqwest::Client::new()
        .post(format!("{base}/v1/trajectories/line"))
        .header("accept", accept)
        .json(&case["request"])
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let (mut hash, mut length) = (Fnv::new(), 0);
    while let Some(chunk) = r.chunk().await.unwrap() {
        hash.write(&chunk);
        length += chunk.len();
    }
    (status, length, format!("{:016x}", hash.0))
}

#[test]
fn fnv_is_the_published_function() {
    // The FNV-1a 64 test vectors of its authors.
    for (input, expected) in [
        ("", 0xcbf2_9ce4_8422_2325_u64),
        ("a", 0xaf63_dc4c_8601_ec8c),
        ("foobar", 0x8594_4171_f739_67e8),
    ] {
        let mut h = Fnv::new();
        h.write(input.as_bytes());
        assert_eq!(h.0, expected, "{input:?}");
    }
}

#[tokio::test]
async fn answers_are_byte_identical_to_the_recorded_ones() {
    let cases: Vec<Value> = serde_json::from_str(include_str!("../data/plan_answers.json"))
        .expect("the recorded cases");
    assert!(cases.len() >= 10);
    let base = start_server().await;
    let mut wrong = Vec::new();
    for case in &cases {
        let (status, length, hash) = answer(&base, case).await;
        let expected = (
            case["status"].as_u64().unwrap() as u16,
            case["bytes"].as_u64().unwrap() as usize,
            case["fnv1a64"].as_str().unwrap().to_string(),
        );
        if (status, length, hash.clone()) != expected {
            wrong.push(format!(
                "{}: got ({status}, {length} bytes, {hash}), recorded {expected:?}",
                case["name"]
            ));
        }
    }
    assert!(wrong.is_empty(), "answers changed:\n{}", wrong.join("\n"));
}
