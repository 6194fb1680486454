//! The jerk and TCP limits of `POST /v1/trajectories/sequence` against a real server: under
//! `joint_jerk` every waypoint keeps the joints' velocity, acceleration and jerk limits (the
//! returned rates, and central differences of the joints up to the third), a PTP takes the
//! optimum of a bang-bang jerk simulation, and under `cartesian_velocity` and
//! `cartesian_acceleration` the TCP (by differences of the returned poses) keeps them and a
//! line takes length / speed plus its ramps. The limits are checked with pointers.

use crate::common;

use common::{
    lwa_sequence::{ACCELERATION, HOME, VELOCITY},
    numbers, post, start_server,
};
use serde_json::{Value, json};

const JERK: [f64; 7] = [15.0, 15.0, 20.0, 25.0, 30.0, 40.0, 40.0];
const DT: f64 = 0.004;

/// The TCP position and quaternion of `q` for the default robot (lwa), from the server's FK.
async fn tcp(base: &str, q: &[f64; 7]) -> (Vec<f64>, Value) {
    let (status, fk) = post(base, "/v1/fk", &json!({ "joints": q })).await;
    assert_eq!(status, 200, "{fk}");
    (
        numbers(&fk["pose"]["position"]),
        fk["pose"]["quaternion"].clone(),
    )
}

fn pose(p: &[f64], q: &Value, dx: f64, dy: f64, dz: f64) -> Value {
    json!({"position": [p[0] + dx, p[1] + dy, p[2] + dz], "quaternion": q})
}

/// Down, up, across (PTP), down, up.
async fn pick_and_place(base: &str, limits: Value) -> Value {
    let (p, q) = tcp(base, &HOME).await;
    json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, -0.1)},
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, 0.0)},
            {"type": "ptp", "goal": pose(&p, &q, -0.25, 0.1, 0.0)},
            {"type": "lin", "goal": pose(&p, &q, -0.25, 0.1, -0.1)},
            {"type": "lin", "goal": pose(&p, &q, -0.25, 0.1, 0.0)},
        ],
        "limits": limits,
        "sample_time": DT,
    })
}

async fn plan(base: &str, body: &Value) -> Value {
    let (status, plan) = post(base, "/v1/trajectories/sequence", body).await;
    assert_eq!(status, 200, "{plan}");
    plan
}

fn joints(plan: &Value) -> Vec<Vec<f64>> {
    plan["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| numbers(&w["joints"]))
        .collect()
}

/// The largest ratio, over waypoints and joints, of |third central difference of the joints|
/// (at the middle of four waypoints) to the jerk limit, the sequence held at rest at its ends.
fn third_difference_excess(q: &[Vec<f64>], dt: f64) -> f64 {
    let at = |k: isize| &q[k.clamp(0, q.len() as isize - 1) as usize];
    let mut worst: f64 = 0.0;
    for k in -2..q.len() as isize + 1 {
        let (a, b, c, d) = (at(k - 1), at(k), at(k + 1), at(k + 2));
        for j in 0..7 {
            let jerk = (d[j] - 3.0 * c[j] + 3.0 * b[j] - a[j]) / (dt * dt * dt);
            worst = worst.max(jerk.abs() / JERK[j]);
        }
    }
    worst
}

#[tokio::test]
async fn a_jerk_limited_pick_and_place_keeps_every_limit_at_every_waypoint() {
    let base = start_server().await;
    let limits =
        json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": JERK});
    let plan = plan(&base, &pick_and_place(&base, limits).await).await;
    let w = plan["waypoints"].as_array().unwrap();
    let q = joints(&plan);
    let mut jerk_seen: f64 = 0.0;
    for k in 0..w.len() {
        let (v, a) = (
            numbers(&w[k]["velocities"]),
            numbers(&w[k]["accelerations"]),
        );
        for j in 0..7 {
            assert!(v[j].abs() <= VELOCITY[j] * (1.0 + 1e-12), "{k} {j}");
            assert!(a[j].abs() <= ACCELERATION[j] * (1.0 + 1e-12), "{k} {j}");
        }
        if k > 0 {
            let before = numbers(&w[k - 1]["accelerations"]);
            for j in 0..7 {
                let jerk = (a[j] - before[j]).abs() / DT;
                assert!(jerk <= JERK[j] * (1.0 + 1e-9), "{k} {j}: {jerk}");
                jerk_seen = jerk_seen.max(jerk / JERK[j]);
            }
        }
        if k > 0 && k + 1 < w.len() {
            for j in 0..7 {
                let cv = (q[k + 1][j] - q[k - 1][j]) / (2.0 * DT);
                let ca = (q[k + 1][j] - 2.0 * q[k][j] + q[k - 1][j]) / (DT * DT);
                assert!(cv.abs() <= VELOCITY[j] * (1.0 + 1e-6), "{k} {j}: {cv}");
                assert!(ca.abs() <= ACCELERATION[j] * (1.0 + 1e-3), "{k} {j}: {ca}");
            }
        }
    }
    // Every segment starts and ends at rest with no acceleration: no jerk step between them.
    for s in plan["segments"].as_array().unwrap() {
        for end in ["first_waypoint", "last_waypoint"] {
            let k = s[end].as_u64().unwrap() as usize;
            assert_eq!(numbers(&w[k]["velocities"]), vec![0.0; 7], "{s}");
            let a = numbers(&w[k]["accelerations"]);
            assert!(a.iter().all(|x| x.abs() < 1e-9), "{s}: {a:?}");
        }
    }
    let third = third_difference_excess(&q, DT);
    assert!(third <= 1.0 + 1e-3, "{third}");
    // The jerk limit binds: somewhere a joint's jerk is close to it.
    assert!(jerk_seen > 0.8, "{jerk_seen}");
    let reported = numbers(&plan["summary"]["max_joint_jerk"]);
    for j in 0..7 {
        assert!(
            reported[j] <= JERK[j] * (1.0 + 1e-9),
            "{j}: {}",
            reported[j]
        );
    }
    let most = (0..7).map(|j| reported[j] / JERK[j]).fold(0.0, f64::max);
    assert!((most - jerk_seen).abs() < 1e-9, "{most} {jerk_seen}");

    // Slower than without the jerk limit, which has no max_joint_jerk in its summary.
    let limits = json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION});
    let free = self::plan(&base, &pick_and_place(&base, limits).await).await;
    assert!(free["summary"].get("max_joint_jerk").is_none());
    assert!(
        plan["duration"].as_f64().unwrap() > free["duration"].as_f64().unwrap(),
        "{} against {}",
        plan["duration"],
        free["duration"]
    );
}

#[tokio::test]
async fn jerk_limited_segments_are_continuous_doubling_the_sampling_halves_their_steps() {
    let base = start_server().await;
    let limits =
        json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": JERK});
    let mut body = pick_and_place(&base, limits).await;
    let step = |q: &[Vec<f64>]| {
        q.windows(2)
            .flat_map(|w| (0..7).map(move |j| (w[1][j] - w[0][j]).abs()))
            .fold(0.0, f64::max)
    };
    let coarse = step(&joints(&plan(&base, &body).await));
    body["sample_time"] = json!(DT / 2.0);
    let fine_plan = plan(&base, &body).await;
    let fine = step(&joints(&fine_plan));
    assert!(fine < 0.6 * coarse, "{fine} against {coarse}");
    assert!(third_difference_excess(&joints(&fine_plan), DT / 2.0) <= 1.0 + 1e-3);
}

/// The fastest rest-to-rest time of a scalar over `distance` under `v`, `a`, `j`, simulated:
/// the accelerating half bang-bang in jerk (full jerk up, hold at `a` if reached, full jerk
/// down just early enough to level off at the peak), integrated in steps of `dt`, its peak
/// the highest (at most `v`) that covers at most half the distance (by bisection); braking
/// mirrors it and a cruise at the peak covers the rest.
fn simulated_double_s(distance: f64, v: f64, a: f64, j: f64, dt: f64) -> f64 {
    let half = |peak: f64| {
        let (mut x, mut speed, mut acc, mut t) = (0.0, 0.0, 0.0, 0.0);
        loop {
            let jerk = if speed + acc * acc / (2.0 * j) >= peak {
                -j
            } else if acc >= a {
                0.0
            } else {
                j
            };
            let next = (acc + jerk * dt).min(a);
            if jerk < 0.0 && next <= 0.0 {
                return (x, t);
            }
            x += speed * dt + 0.5 * acc * dt * dt;
            speed += 0.5 * (acc + next) * dt;
            acc = next;
            t += dt;
        }
    };
    let (mut lo, mut hi) = (0.0, v);
    if 2.0 * half(v).0 <= distance {
        lo = v;
    } else {
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if 2.0 * half(mid).0 <= distance {
                lo = mid
            } else {
                hi = mid
            }
        }
    }
    let (x, t) = half(lo);
    2.0 * t + (distance - 2.0 * x) / lo
}

#[tokio::test]
async fn a_jerk_limited_ptp_takes_the_simulated_optimum_of_its_straight_line() {
    let base = start_server().await;
    let goal = [1.1, 0.5, 0.4, 0.6, -0.3, 1.3, 0.9];
    let body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": {"joints": goal}}],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": JERK},
    });
    let plan = plan(&base, &body).await;
    // The straight line's own limits per unit of its parameter: the tightest joint's.
    let per = |rates: &[f64; 7]| {
        (0..7)
            .map(|j| rates[j] / (goal[j] - HOME[j]).abs())
            .fold(f64::INFINITY, f64::min)
    };
    let want = simulated_double_s(1.0, per(&VELOCITY), per(&ACCELERATION), per(&JERK), 1e-5);
    let optimal = plan["segments"][0]["optimal_duration"].as_f64().unwrap();
    assert!(
        (optimal - want).abs() < 1e-3 * want,
        "{optimal} against {want}"
    );
    let duration = plan["duration"].as_f64().unwrap();
    assert!(duration >= optimal && duration < optimal + 0.004 + 1e-9);
    // All joints start and stop together, on the straight line (each at the same fraction).
    let q = joints(&plan);
    let n = q.len();
    for j in 0..7 {
        assert!((q[1][j] - HOME[j]).abs() > 0.0 && (q[n - 2][j] - goal[j]).abs() > 0.0);
        assert_eq!(q[n - 1][j], goal[j]);
    }
    for row in &q {
        let f = (row[0] - HOME[0]) / (goal[0] - HOME[0]);
        for j in 1..7 {
            let g = (row[j] - HOME[j]) / (goal[j] - HOME[j]);
            assert!((f - g).abs() < 1e-12, "{f} {g}");
        }
    }
    assert!(third_difference_excess(&q, DT) <= 1.0 + 1e-9);
}

/// The TCP positions of the waypoints.
fn positions(plan: &Value) -> Vec<Vec<f64>> {
    plan["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| numbers(&w["pose"]["position"]))
        .collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The largest TCP speed and acceleration by central differences of the waypoints' positions.
fn tcp_rates(p: &[Vec<f64>], dt: f64) -> (f64, f64) {
    let (mut speed, mut acceleration): (f64, f64) = (0.0, 0.0);
    for k in 1..p.len() - 1 {
        let v: Vec<f64> = (0..3)
            .map(|i| (p[k + 1][i] - p[k - 1][i]) / (2.0 * dt))
            .collect();
        let a: Vec<f64> = (0..3)
            .map(|i| (p[k + 1][i] - 2.0 * p[k][i] + p[k - 1][i]) / (dt * dt))
            .collect();
        speed = speed.max(norm(&v));
        acceleration = acceleration.max(norm(&a));
    }
    (speed, acceleration)
}

#[tokio::test]
async fn a_line_under_tcp_limits_takes_length_over_speed_and_its_ramps() {
    let base = start_server().await;
    let (p, q) = tcp(&base, &HOME).await;
    let (length, v, a) = (0.06f64.sqrt(), 0.1, 0.4);
    let body = json!({
        "start": {"joints": HOME},
        "segments": [{"type": "lin", "goal": pose(&p, &q, -0.2, 0.1, -0.1)}],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION,
                   "cartesian_velocity": v, "cartesian_acceleration": a},
    });
    let plan = plan(&base, &body).await;
    // A trapezoid in the TCP's speed: ramps of v / a each, a cruise over the rest.
    let want = length / v + v / a;
    let optimal = plan["segments"][0]["optimal_duration"].as_f64().unwrap();
    assert!(
        optimal >= want * (1.0 - 1e-9) && optimal < want * 1.001,
        "{optimal} against {want}"
    );
    let positions = positions(&plan);
    let (speed, acceleration) = tcp_rates(&positions, DT);
    assert!(speed <= v * (1.0 + 1e-6), "{speed}");
    assert!(acceleration <= a * (1.0 + 1e-3), "{acceleration}");
    // The limits bind: the TCP cruises at the speed limit.
    assert!(speed > 0.999 * v, "{speed}");
    let end = &positions[positions.len() - 1];
    assert!((norm(&[end[0] - p[0], end[1] - p[1], end[2] - p[2]]) - length).abs() < 1e-9);

    // Only the speed limit: faster, within it.
    let mut body = body;
    body["limits"]["cartesian_acceleration"] = Value::Null;
    let faster = self::plan(&base, &body).await;
    assert!(faster["duration"].as_f64().unwrap() < plan["duration"].as_f64().unwrap());
    assert!(faster["duration"].as_f64().unwrap() >= length / v);
    let (speed, _) = tcp_rates(&self::positions(&faster), DT);
    assert!(speed <= v * (1.0 + 1e-6) && speed > 0.999 * v, "{speed}");
}

#[tokio::test]
async fn a_jerk_limited_line_keeps_the_tcp_limits_too() {
    let base = start_server().await;
    let (p, q) = tcp(&base, &HOME).await;
    let (v, a) = (0.2, 0.5);
    let body = json!({
        "start": {"joints": HOME},
        "segments": [
            {"type": "lin", "goal": pose(&p, &q, -0.2, 0.1, -0.1)},
            {"type": "lin", "goal": pose(&p, &q, 0.0, 0.0, 0.0)},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION,
                   "joint_jerk": JERK, "cartesian_velocity": v, "cartesian_acceleration": a},
    });
    let plan = plan(&base, &body).await;
    let (speed, acceleration) = tcp_rates(&positions(&plan), DT);
    assert!(speed <= v * (1.0 + 1e-6), "{speed}");
    assert!(acceleration <= a * (1.0 + 1e-3), "{acceleration}");
    assert!(third_difference_excess(&joints(&plan), DT) <= 1.0 + 1e-3);
    // Never faster than the TCP's trapezoid on both lines, nor than the same lines without
    // the jerk limit.
    let length = 0.06f64.sqrt();
    let trapezoid = 2.0 * (length / v + v / a);
    let duration = plan["duration"].as_f64().unwrap();
    let mut body = body;
    body["limits"]["joint_jerk"] = Value::Null;
    let free = self::plan(&base, &body).await["duration"].as_f64().unwrap();
    assert!(
        duration > free && free >= trapezoid,
        "{duration}, {free} without the jerk limit, against {trapezoid}"
    );
}

#[tokio::test]
async fn a_ptp_under_tcp_limits_is_slowed_down_until_its_tcp_keeps_them() {
    let base = start_server().await;
    let goal = [1.1, 0.5, 0.4, 0.6, -0.3, 1.3, 0.9];
    let (v, a) = (0.15, 0.6);
    let body = |limits: Value| {
        json!({
            "start": {"joints": HOME},
            "segments": [{"type": "ptp", "goal": {"joints": goal}}],
            "limits": limits,
        })
    };
    for jerk in [Value::Null, json!(JERK)] {
        let free = plan(
            &base,
            &body(json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": jerk})),
        )
        .await;
        let (fast, _) = tcp_rates(&positions(&free), DT);
        assert!(fast > 2.0 * v, "{fast}: the limit binds");
        let limited = plan(
            &base,
            &body(json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": jerk,
                         "cartesian_velocity": v, "cartesian_acceleration": a})),
        )
        .await;
        let (speed, acceleration) = tcp_rates(&positions(&limited), DT);
        assert!(speed <= v && speed > 0.95 * v, "{speed}");
        assert!(acceleration <= a, "{acceleration}");
        assert_eq!(joints(&limited).last().unwrap().to_vec(), goal.to_vec());
    }
}

#[tokio::test]
async fn the_limits_are_checked_with_pointers() {
    let base = start_server().await;
    let pointer = |p: &Value| p["errors"][0]["pointer"].as_str().unwrap_or("").to_string();
    let good = json!({"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION, "joint_jerk": JERK,
                      "cartesian_velocity": 0.5, "cartesian_acceleration": 2.0});
    for (member, value, at) in [
        (
            "joint_jerk",
            json!([15.0, 15.0, 20.0, -1.0, 30.0, 40.0, 40.0]),
            "/limits/joint_jerk/3",
        ),
        (
            "joint_jerk",
            json!([0.0, 15.0, 20.0, 1.0, 30.0, 40.0, 40.0]),
            "/limits/joint_jerk/0",
        ),
        (
            "cartesian_velocity",
            json!(0.0),
            "/limits/cartesian_velocity",
        ),
        (
            "cartesian_acceleration",
            json!(1e7),
            "/limits/cartesian_acceleration",
        ),
    ] {
        let mut limits = good.clone();
        limits[member] = value;
        let body = pick_and_place(&base, limits).await;
        let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
        assert_eq!(status, 422, "{problem}");
        assert_eq!(pointer(&problem), at, "{problem}");
        let detail = problem["errors"][0]["message"].as_str().unwrap_or("");
        assert!(detail.contains("got"), "{problem}");
    }
    // A jerk limit of the wrong size is refused where it is.
    let mut limits = good.clone();
    limits["joint_jerk"] = json!([1.0, 2.0]);
    let (status, problem) = post(
        &base,
        "/v1/trajectories/sequence",
        &pick_and_place(&base, limits).await,
    )
    .await;
    assert!(status == 400 || status == 422, "{status} {problem}");
    // The good ones plan.
    plan(&base, &pick_and_place(&base, good).await).await;
}
