//! Helpers shared by the integration tests: an independent dense-sampling check of feasible
//! sets, and a real server on 127.0.0.1:0.
#![allow(dead_code)]

use std::f64::consts::PI;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

use swivel::kinematics::{ArmAngleIk, Configuration, IntervalSet, JointLimits, Joints};

/// Two flange poses of the arm with the thesis' table 5.2 limits (`lwa-strict`) between which
/// the straight line's feasible band closes at joint 6, at s = 0.8299: the start and the goal
/// (both with the start's orientation is how the tests use them).
pub fn closing_band_poses() -> (swivel::kinematics::Pose, swivel::kinematics::Pose) {
    let robot = swivel::kinematics::SrsRobot::LWA_TABLE_5_2;
    let at = |q: [f64; 7]| swivel::kinematics::flange_pose(&robot, &q);
    (
        at([
            -0.417020, 1.714615, 0.543458, 1.441777, -1.636670, 1.053881, 1.458462,
        ]),
        at([
            -1.131204, -1.674130, 0.921203, 1.275042, -0.647645, 0.911852, -0.107320,
        ]),
    )
}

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
    start_server_with(swivel::api::AppState::new(
        swivel::api::Settings::with_blocking_limit(2),
    ))
    .await
}

/// POST `body` as JSON to `path` of the server at `base`: the status and the JSON answer.
pub async fn post(base: &str, path: &str, body: &Value) -> (u16, Value) {
    let r = reqwest::Client::new()
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap())
}

/// The value of an unlabelled series in the exposition.
pub async fn metric(base: &str, name: &str) -> f64 {
    let text = reqwest::get(format!("{base}/metrics"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(name)?.strip_prefix(' ')?.parse().ok())
        .unwrap_or_else(|| panic!("no {name} in\n{text}"))
}

/// Start the real server with this state.
pub async fn start_server_with(state: swivel::api::AppState) -> String {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind 127.0.0.1:0");
    let addr = listener.local_addr().expect("local address");
    tokio::spawn(swivel::api::serve(listener, state, std::future::pending()));
    format!("http://{addr}")
}

/// Independent check of a `band_closed` report: on a dense (s, psi) grid, flood-fill every
/// configuration's feasible cells (joints within limits, no joint jumping by more than pi
/// between neighbours) from s = 0, and return whether none reaches s + 1e-5.
pub fn no_band_crosses(
    robot: &swivel::kinematics::SrsRobot,
    req: &swivel::planning::LineRequest,
    s: f64,
) -> bool {
    const PSI: usize = 2000;
    let end = (s + 1e-5).min(1.0);
    let rows = ((end / 1e-3).ceil() as usize).max(1);
    let path = swivel::planning::LinePath::new(req.start, req.goal);
    let limits = robot.limits();
    let row = |s: f64| -> Option<Vec<[Joints; 8]>> {
        let ik = ArmAngleIk::new(robot, &path.pose(s)).ok()?;
        Some(
            (0..PSI)
                .map(|i| ik.solve_all(-PI + 2.0 * PI * (i as f64 + 0.5) / PSI as f64))
                .collect(),
        )
    };
    let joined = |a: &Joints, b: &Joints| (0..7).all(|j| (a[j] - b[j]).abs() <= PI);
    for cfg in 0..8 {
        let Some(first) = row(0.0) else { return true };
        let mut reach: Vec<bool> = first.iter().map(|q| within(limits, &q[cfg])).collect();
        let mut previous = first;
        for r in 1..=rows {
            let s_r = (r as f64 * end / rows as f64).min(end);
            let Some(here) = row(s_r) else { break };
            let ok: Vec<bool> = here.iter().map(|q| within(limits, &q[cfg])).collect();
            let mut next = vec![false; PSI];
            for i in 0..PSI {
                if ok[i]
                    && [PSI - 1, 0, 1].iter().any(|&d| {
                        let k = (i + d) % PSI;
                        reach[k] && joined(&previous[k][cfg], &here[i][cfg])
                    })
                {
                    next[i] = true;
                }
            }
            // Spread along the row through joined feasible neighbours, both ways round.
            for _ in 0..2 {
                for i in 0..2 * PSI {
                    let (a, b) = (i % PSI, (i + 1) % PSI);
                    if next[a] && ok[b] && !next[b] && joined(&here[a][cfg], &here[b][cfg]) {
                        next[b] = true;
                    }
                    let (a, b) = ((2 * PSI - i) % PSI, (2 * PSI - i - 1) % PSI);
                    if next[a] && ok[b] && !next[b] && joined(&here[a][cfg], &here[b][cfg]) {
                        next[b] = true;
                    }
                }
            }
            reach = next;
            previous = here;
            if !reach.iter().any(|&b| b) {
                break;
            }
        }
        if reach.iter().any(|&b| b) {
            return false;
        }
    }
    true
}

// The trajectory stream, from a real client.

/// A WebSocket client connection.
pub type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The identity rotation.
pub const I: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The thesis' X line (section 5.5) as a request body.
pub fn x_line(waypoints: usize) -> Value {
    json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": I},
           "goal": {"position": [-0.2, -0.6, 0.3], "rotation": I},
           "waypoints": waypoints})
}

/// Open the trajectory stream of the server at `base`.
pub async fn connect(base: &str) -> Socket {
    let url = format!(
        "{}/v1/trajectories/stream",
        base.replace("http://", "ws://")
    );
    tokio_tungstenite::connect_async(url)
        .await
        .expect("the WebSocket opens")
        .0
}

/// Send a JSON text message.
pub async fn send(ws: &mut Socket, v: Value) {
    ws.send(Message::Text(v.to_string().into())).await.unwrap();
}

/// The next JSON text message (pings are answered by the client library).
pub async fn next(ws: &mut Socket) -> Value {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .expect("a message within 20 s")
            .expect("the socket is open")
            .expect("a frame");
        if let Message::Text(t) = msg {
            return serde_json::from_str(&t).unwrap();
        }
    }
}

/// Every sample of a sequence within `limits`: the returned velocities and accelerations (to
/// 1e-12 relative), the central differences of the joints over `dt` (to 1e-6: the limits hold
/// between samples to the timing's resolution), and the returned velocities the derivative of
/// the joints (O(dt^2) off).
pub fn assert_sequence_within_limits(
    plan: &swivel::planning::SequencePlan,
    limits: &swivel::planning::RateLimits,
    dt: f64,
) {
    let w = &plan.waypoints;
    for (k, sw) in w.iter().enumerate() {
        let p = &sw.waypoint;
        for j in 0..7 {
            assert!(
                p.velocities[j].abs() <= limits.velocity[j] * (1.0 + 1e-12),
                "sample {k} joint {j}: velocity {}",
                p.velocities[j]
            );
            assert!(
                p.accelerations[j].abs() <= limits.acceleration[j] * (1.0 + 1e-12),
                "sample {k} joint {j}: acceleration {}",
                p.accelerations[j]
            );
        }
    }
    for k in 1..w.len() - 1 {
        let (a, b, c) = (
            &w[k - 1].waypoint.joints,
            &w[k].waypoint.joints,
            &w[k + 1].waypoint.joints,
        );
        for j in 0..7 {
            let v = (c[j] - a[j]) / (2.0 * dt);
            let acc = (c[j] - 2.0 * b[j] + a[j]) / (dt * dt);
            assert!(
                v.abs() <= limits.velocity[j] * (1.0 + 1e-6),
                "sample {k} joint {j}: central velocity {v}"
            );
            assert!(
                acc.abs() <= limits.acceleration[j] * (1.0 + 1e-6),
                "sample {k} joint {j}: central acceleration {acc}"
            );
            assert!(
                (v - w[k].waypoint.velocities[j]).abs() < 0.02,
                "sample {k} joint {j}: {v} against {}",
                w[k].waypoint.velocities[j]
            );
        }
    }
}

/// A small seeded generator (SplitMix64): the same random cases on every machine, with no
/// dependency on a crate's stream staying the same across versions.
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The numbers of a JSON array.
pub fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The LWA sequences the REST and stream tests plan: their start, joint limits and poses.
pub mod lwa_sequence {
    use serde_json::{Value, json};

    /// Where they start.
    pub const HOME: [f64; 7] = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];
    /// Their joint velocity limits (rad/s).
    pub const VELOCITY: [f64; 7] = [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1];
    /// Their joint acceleration limits (rad/s^2).
    pub const ACCELERATION: [f64; 7] = [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0];

    /// The TCP at (x, y, z), its z axis down and its x axis along -x.
    pub fn down(x: f64, y: f64, z: f64) -> Value {
        json!({"position": [x, y, z], "rotation": [[-1, 0, 0], [0, 1, 0], [0, 0, -1]]})
    }

    /// The README's example: PTP above the pick, LIN down, LIN up blended into a CIRC over to
    /// above the place, blended into the LIN down.
    pub fn pick_and_place() -> Value {
        json!({
            "start": {"joints": HOME},
            "segments": [
                {"type": "ptp", "goal": down(0.5, 0.1, 0.4)},
                {"type": "lin", "goal": down(0.5, 0.1, 0.3)},
                {"type": "lin", "goal": down(0.5, 0.1, 0.4), "blend_radius": 0.05},
                {"type": "circ", "goal": down(0.3, -0.4, 0.4), "interim": [0.4, -0.15, 0.48], "blend_radius": 0.05},
                {"type": "lin", "goal": down(0.3, -0.4, 0.3)},
            ],
            "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
        })
    }
}
