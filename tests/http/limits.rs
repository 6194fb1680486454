//! One set of limits for every plan, against a real server: lines and sequences on the LWA (with
//! limits given) and the iiwa14 (its own by default) keep the joints' velocity and acceleration
//! limits at the waypoints and between them (the chords |q[k+1] - q[k]| / dt, and the second
//! differences), a request above the robot's own limits is held to them with a warning, a plan
//! that no acceleration limit bounds says so, and a time-optimal line is the one-LIN sequence;
//! a line's joint travel is reported and a long way round said, and a PTP's goal keeps its
//! stop margin from the joint limits and the elbow constraints.
//! Random lines and sequences come from a fixed seed, so every machine plans the same cases.

use crate::common;

use common::{numbers, post, start_server};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The robot's own velocity and acceleration limits, from `GET /v1/robots/{name}`.
async fn own_limits(base: &str, name: &str) -> (Vec<f64>, Vec<f64>) {
    let robot: Value = reqwest::get(format!("{base}/v1/robots/{name}"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    (
        numbers(&robot["joint_velocity_limits"]),
        numbers(&robot["joint_acceleration_limits"]),
    )
}

/// Every waypoint of `plan` within `v` and `a`: the reported rates (to 1e-9 relative), every
/// chord between neighbours (to 1e-9 relative) and every second difference of evenly spaced
/// waypoints (within 5 %: the O(dt) of a C2 path). Returns the largest ratio to its limit of
/// any velocity, acceleration, chord or second difference: how tightly the limits bound it.
fn assert_within(plan: &Value, v: &[f64], a: &[f64], what: &str) -> f64 {
    let w = plan["waypoints"].as_array().unwrap();
    let joints: Vec<Vec<f64>> = w.iter().map(|p| numbers(&p["joints"])).collect();
    let t: Vec<f64> = w.iter().map(|p| p["t"].as_f64().unwrap()).collect();
    let mut most: f64 = 0.0;
    for (k, p) in w.iter().enumerate() {
        let (dq, ddq) = (numbers(&p["velocities"]), numbers(&p["accelerations"]));
        for j in 0..7 {
            most = most.max(dq[j].abs() / v[j]).max(ddq[j].abs() / a[j]);
            assert!(
                dq[j].abs() <= v[j] * (1.0 + 1e-9),
                "{what}: waypoint {k} joint {j} velocity {} over {}",
                dq[j],
                v[j]
            );
            assert!(
                ddq[j].abs() <= a[j] * (1.0 + 1e-9),
                "{what}: waypoint {k} joint {j} acceleration {} over {}",
                ddq[j],
                a[j]
            );
        }
    }
    for k in 1..w.len() {
        let dt = t[k] - t[k - 1];
        assert!(dt > 0.0, "{what}: times increase at {k}");
        for j in 0..7 {
            let chord = (joints[k][j] - joints[k - 1][j]).abs() / dt / v[j];
            most = most.max(chord);
            assert!(
                chord <= 1.0 + 1e-9,
                "{what}: chord {k} of joint {j} at {chord} of the limit"
            );
        }
    }
    for k in 1..w.len() - 1 {
        let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
        if (h0 - h1).abs() > 1e-9 * h0 {
            continue;
        }
        for j in 0..7 {
            let second = (joints[k + 1][j] - 2.0 * joints[k][j] + joints[k - 1][j]) / (h0 * h1);
            most = most.max(second.abs() / a[j]);
            assert!(
                second.abs() <= a[j] * 1.05,
                "{what}: second difference at {k} of joint {j}: {second} against {}",
                a[j]
            );
        }
    }
    most
}

/// Random joints well inside the iiwa's limits (and the LWA's), away from the singularities.
fn random_joints(rng: &mut ChaCha8Rng) -> [f64; 7] {
    let ranges = [150.0, 100.0, 150.0, 100.0, 150.0, 100.0, 150.0];
    let mut q: [f64; 7] = std::array::from_fn(|j| rng.random_range(-ranges[j]..ranges[j]) * DEG);
    for j in [1, 3, 5] {
        if q[j].abs() < 15.0 * DEG {
            q[j] = 15.0 * DEG * q[j].signum();
        }
    }
    q
}

/// The TCP pose of `q` on `robot` from the server's FK, moved by `d` (m).
async fn moved(base: &str, robot: &str, q: &[f64; 7], d: [f64; 3]) -> Value {
    let (status, fk) = post(
        base,
        "/v1/fk",
        &json!({"joints": q, "robot": {"model": robot}}),
    )
    .await;
    assert_eq!(status, 200, "{fk}");
    let p = numbers(&fk["pose"]["position"]);
    json!({"position": [p[0] + d[0], p[1] + d[1], p[2] + d[2]], "rotation": fk["pose"]["rotation"]})
}

#[tokio::test]
async fn random_lines_keep_their_limits_between_waypoints() {
    let base = start_server().await;
    let (v14, a14) = own_limits(&base, "iiwa14").await;
    let lwa_v = [1.0, 1.0, 1.2, 1.5, 2.0, 2.5, 2.5];
    let lwa_a = [2.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0];
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let (mut planned, mut tight) = (0, 0);
    for case in 0..24 {
        let robot = if case % 2 == 0 { "iiwa14" } else { "lwa" };
        let q = random_joints(&mut rng);
        let d = [
            rng.random_range(-0.15..0.15),
            rng.random_range(-0.15..0.15),
            rng.random_range(-0.15..0.15),
        ];
        let waypoints = [2, 3, 7, 50, 200][case % 5];
        let law = ["trapezoidal", "quintic", "time_optimal"][case % 3];
        let goal = moved(&base, robot, &q, d).await;
        let mut body = json!({"start": {"joints": q}, "goal": goal, "robot": {"model": robot},
                              "waypoints": waypoints, "time_scaling": law});
        let (v, a) = if robot == "lwa" {
            body["limits"] = json!({"joint_velocity": lwa_v, "joint_acceleration": lwa_a});
            (lwa_v.to_vec(), lwa_a.to_vec())
        } else {
            (v14.clone(), a14.clone())
        };
        let (status, plan) = post(&base, "/v1/trajectories/line", &body).await;
        if status != 200 {
            // A refusal must be located (out of reach, a band that closes): never a limit.
            assert_eq!(status, 422, "{plan}");
            assert_ne!(plan["code"], "too_fast", "{plan}");
            continue;
        }
        planned += 1;
        let what = format!("case {case} ({robot}, {law}, {waypoints} waypoints)");
        // With fewer than 65 waypoints the planner also checks 65 instants between them, where
        // a limit may bind.
        if assert_within(&plan, &v, &a, &what) > 0.999 || waypoints < 65 {
            tight += 1;
        }
        assert_eq!(
            plan["waypoints"].as_array().unwrap().len(),
            waypoints,
            "{what}"
        );
    }
    assert!(planned >= 12, "only {planned} of 24 lines planned");
    // The limits are what bounds these plans: each runs at one of them somewhere.
    assert_eq!(tight, planned, "{tight} of {planned} reach a limit");
}

/// A pick and place on the iiwa14 from `home` with the robot's own limits (and `limits`).
fn pick_and_place(home: &[f64; 7], above: &Value, limits: Value) -> Value {
    let p = numbers(&above["position"]);
    let r = above["rotation"].clone();
    let at = |dx: f64, dy: f64, dz: f64| json!({"position": [p[0] + dx, p[1] + dy, p[2] + dz], "rotation": r});
    json!({
        "robot": {"model": "iiwa14"},
        "start": {"joints": home},
        "segments": [
            {"type": "lin", "goal": at(0.0, 0.0, -0.1)},
            {"type": "lin", "goal": at(0.0, 0.0, 0.0), "blend_radius": 0.02},
            {"type": "lin", "goal": at(0.0, -0.15, 0.0)},
            {"type": "ptp", "goal": at(-0.1, 0.1, 0.05)},
            {"type": "lin", "goal": at(-0.1, 0.1, -0.05)},
        ],
        "limits": limits,
        "sample_time": 0.004,
    })
}

#[tokio::test]
async fn random_sequences_keep_the_robots_own_limits() {
    let base = start_server().await;
    let (v, a) = own_limits(&base, "iiwa14").await;
    let mut rng = ChaCha8Rng::seed_from_u64(2222);
    let mut planned = 0;
    for case in 0..16 {
        let mut home = random_joints(&mut rng);
        // A bent elbow, so that the moves stay in reach.
        home[3] = home[3].signum() * home[3].abs().clamp(50.0 * DEG, 100.0 * DEG);
        let above = moved(&base, "iiwa14", &home, [0.0; 3]).await;
        // Half the cases ask for more than the robot allows: they are held to it.
        let limits = if case % 2 == 0 {
            json!({})
        } else {
            json!({"joint_velocity": ([1.6; 7]), "joint_acceleration": ([20.0; 7])})
        };
        let (status, plan) = post(
            &base,
            "/v1/trajectories/sequence",
            &pick_and_place(&home, &above, limits),
        )
        .await;
        if status != 200 {
            assert_eq!(status, 422, "{plan}");
            continue;
        }
        planned += 1;
        assert_within(&plan, &v, &a, &format!("sequence {case}"));
        let warnings = plan["warnings"].to_string();
        if case % 2 == 1 {
            assert!(
                warnings.contains("limit") && warnings.contains("joint 4"),
                "{warnings}"
            );
        }
    }
    assert!(planned >= 5, "only {planned} of 16 sequences planned");
}

#[tokio::test]
async fn a_line_above_the_robots_limits_is_held_to_them_with_a_warning() {
    let base = start_server().await;
    let (v, a) = own_limits(&base, "iiwa14").await;
    let home = [0.0, 20.0 * DEG, 0.0, -100.0 * DEG, 0.0, 60.0 * DEG, 0.0];
    let goal = moved(&base, "iiwa14", &home, [0.0, -0.3, 0.0]).await;
    let body = |limits: Value| {
        json!({"start": {"joints": home}, "goal": goal, "robot": {"model": "iiwa14"},
               "waypoints": 200, "limits": limits})
    };
    let (status, asked) = post(
        &base,
        "/v1/trajectories/line",
        &body(json!({"joint_velocity": ([3.0; 7]), "joint_acceleration": ([30.0; 7])})),
    )
    .await;
    assert_eq!(status, 200, "{asked}");
    assert_within(&asked, &v, &a, "held");
    let warnings = asked["warnings"].to_string();
    assert!(warnings.contains("limit"), "{warnings}");
    for j in 1..=7 {
        assert!(warnings.contains(&format!("joint {j}")), "{warnings}");
    }
    // Held to the robot's, it is the plan with the robot's own.
    let (status, own) = post(&base, "/v1/trajectories/line", &body(json!({}))).await;
    assert_eq!(status, 200, "{own}");
    assert_eq!(asked["duration"], own["duration"]);
    assert_eq!(asked["waypoints"], own["waypoints"]);
    assert!(own["warnings"].is_null(), "{}", own["warnings"]);
    // Scaled to a half, every joint keeps half its limits, and the plan takes longer.
    let (status, half) = post(
        &base,
        "/v1/trajectories/line",
        &body(json!({"velocity_scaling": 0.5, "acceleration_scaling": 0.5})),
    )
    .await;
    assert_eq!(status, 200, "{half}");
    let v2: Vec<f64> = v.iter().map(|x| x * 0.5).collect();
    let a2: Vec<f64> = a.iter().map(|x| x * 0.5).collect();
    assert!(assert_within(&half, &v2, &a2, "scaled") > 0.999);
    assert!(half["duration"].as_f64() > own["duration"].as_f64());
}

#[tokio::test]
async fn a_plan_no_acceleration_limit_bounds_says_so() {
    let base = start_server().await;
    let (status, plan) = post(&base, "/v1/trajectories/line", &common::x_line(50)).await;
    assert_eq!(status, 200, "{plan}");
    let warnings = plan["warnings"].to_string();
    assert!(warnings.contains("accel"), "{warnings}");
    // The iiwa14's own acceleration limits bound its plans: no such warning.
    let home = [0.0, 30.0 * DEG, 0.0, -60.0 * DEG, 0.0, 45.0 * DEG, 0.0];
    let goal = [0.3, 0.6, 0.0, -1.0, 0.0, 0.8, 0.2];
    let (status, plan) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": home}, "goal": {"joints": goal}, "robot": {"model": "iiwa14"}, "waypoints": 2}),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    assert!(plan["warnings"].is_null(), "{}", plan["warnings"]);
    let (v, a) = own_limits(&base, "iiwa14").await;
    assert_within(&plan, &v, &a, "two waypoints");
    let most = numbers(&plan["summary"]["max_joint_acceleration"]);
    assert!(most.iter().zip(&a).all(|(m, l)| m <= &(l * (1.0 + 1e-9))));
}

#[tokio::test]
async fn the_robots_carry_their_own_limits() {
    let base = start_server().await;
    for name in ["iiwa7", "iiwa14"] {
        let robot: Value = reqwest::get(format!("{base}/v1/robots/{name}"))
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(
            numbers(&robot["joint_acceleration_limits"]).len(),
            7,
            "{robot}"
        );
        assert!(robot["joint_jerk_limits"].is_null(), "{robot}");
    }
    let urdf = include_str!("../data/iiwa7.urdf");
    let r = reqwest::Client::new()
        .post(format!("{base}/v1/robots/urdf"))
        .header("content-type", "application/xml")
        .body(urdf)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let robot: Value = r.json().await.unwrap();
    assert!(robot["joint_acceleration_limits"].is_null(), "{robot}");
    assert!(robot["joint_jerk_limits"].is_null(), "{robot}");
}

#[tokio::test]
async fn jerk_and_tcp_limits_on_a_thesis_time_law_are_refused_at_their_member() {
    let base = start_server().await;
    for (limits, pointer) in [
        (json!({"joint_jerk": ([50.0; 7])}), "/limits/joint_jerk"),
        (
            json!({"cartesian_velocity": 0.1}),
            "/limits/cartesian_velocity",
        ),
        (json!({"velocity_scaling": 0.5}), "/limits/velocity_scaling"),
        (
            json!({"acceleration_scaling": 1.5}),
            "/limits/acceleration_scaling",
        ),
        (
            json!({"joint_velocity": [1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0]}),
            "/limits/joint_velocity/3",
        ),
    ] {
        let mut body = common::x_line(20);
        body["limits"] = limits;
        let (status, problem) = post(&base, "/v1/trajectories/line", &body).await;
        assert_eq!(status, 422, "{problem}");
        assert_eq!(problem["errors"][0]["pointer"], pointer, "{problem}");
    }
}

#[tokio::test]
async fn a_time_optimal_line_is_the_one_lin_sequence() {
    let base = start_server().await;
    let home = [0.0, 20.0 * DEG, 0.0, -100.0 * DEG, 0.0, 60.0 * DEG, 0.0];
    for (robot, d) in [("iiwa14", [0.0, -0.3, 0.0]), ("iiwa7", [0.1, 0.1, -0.15])] {
        let goal = moved(&base, robot, &home, d).await;
        let limits = json!({"velocity_scaling": 0.8});
        let (status, line) = post(
            &base,
            "/v1/trajectories/line",
            &json!({"start": {"joints": home}, "goal": goal, "robot": {"model": robot},
                    "waypoints": 301, "time_scaling": "time_optimal", "limits": limits}),
        )
        .await;
        assert_eq!(status, 200, "{line}");
        let dt = 0.001;
        let (status, seq) = post(
            &base,
            "/v1/trajectories/sequence",
            &json!({"start": {"joints": home}, "segments": [{"type": "lin", "goal": goal}],
                    "robot": {"model": robot}, "limits": limits, "sample_time": dt}),
        )
        .await;
        assert_eq!(status, 200, "{seq}");
        let (tl, ts) = (
            line["duration"].as_f64().unwrap(),
            seq["duration"].as_f64().unwrap(),
        );
        assert!((tl - ts).abs() <= dt, "{robot}: {tl} s against {ts} s");
        // The same joints at the same fraction of the duration.
        let sw = seq["waypoints"].as_array().unwrap();
        for w in line["waypoints"].as_array().unwrap() {
            let f = w["t"].as_f64().unwrap() / tl;
            let k = ((f * ts / dt).round() as usize).min(sw.len() - 1);
            let (a, b) = (numbers(&w["joints"]), numbers(&sw[k]["joints"]));
            for j in 0..7 {
                assert!(
                    (a[j] - b[j]).abs() < 2e-3,
                    "{robot}: joint {j} at {f}: {} against {}",
                    a[j],
                    b[j]
                );
            }
        }
        let (v, a) = own_limits(&base, robot).await;
        let v8: Vec<f64> = v.iter().map(|x| x * 0.8).collect();
        assert!(assert_within(&line, &v8, &a, robot) > 0.99);
    }
}

#[tokio::test]
async fn a_line_that_takes_the_long_way_round_says_why() {
    let base = start_server().await;
    let home = [0.0, 30.0 * DEG, 0.0, -60.0 * DEG, 0.0, 45.0 * DEG, 0.0];
    let toward_base = {
        let mut goal = moved(&base, "iiwa14", &home, [0.0; 3]).await;
        goal["position"][0] = json!(0.4);
        goal
    };
    let (status, plan) = post(
        &base,
        "/v1/trajectories/line",
        &json!({"start": {"joints": home}, "goal": toward_base, "robot": {"model": "iiwa14"}}),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    // The travel is the sum of the steps, by the waypoints themselves.
    let w = plan["waypoints"].as_array().unwrap();
    let travel = numbers(&plan["summary"]["joint_travel"]);
    for (j, travelled) in travel.iter().enumerate() {
        let summed: f64 = w
            .windows(2)
            .map(|p| (numbers(&p[1]["joints"])[j] - numbers(&p[0]["joints"])[j]).abs())
            .sum();
        assert!(
            (summed - travelled).abs() < 1e-9,
            "joint {j}: {summed} against {travelled}"
        );
    }
    // A1 and A3 turn round where the goal has joints next to the start's (A2 may not pass 0).
    assert!(
        travel[0] > 90.0 * DEG && travel[2] > 90.0 * DEG,
        "{travel:?}"
    );
    let warnings = plan["warnings"].to_string();
    assert!(
        warnings.contains("long way")
            && warnings.contains("joint 1")
            && warnings.contains("joint 3"),
        "{warnings}"
    );
    // The thesis' X line bends its elbow and stretches it again: no such warning.
    let (status, plan) = post(&base, "/v1/trajectories/line", &common::x_line(100)).await;
    assert_eq!(status, 200, "{plan}");
    assert!(
        !plan["warnings"].to_string().contains("long way"),
        "{}",
        plan["warnings"]
    );
}

/// A pose's joints' smallest distance to a joint limit, over the iiwa14's limits (rad).
fn margin(q: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    (0..7)
        .map(|j| (q[j] - lower[j]).min(upper[j] - q[j]))
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test]
async fn a_ptp_goal_keeps_its_stop_margin_from_the_limits_and_the_constraints() {
    let base = start_server().await;
    let robot: Value = reqwest::get(format!("{base}/v1/robots/iiwa14"))
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let (lower, upper) = (
        numbers(&robot["joint_limits"]["lower"]),
        numbers(&robot["joint_limits"]["upper"]),
    );
    // A goal whose nearest solution puts A6 on its limit (-120 deg).
    let on_limit = [0.3, 0.5, 0.2, -1.2, 0.4, -120.0 * DEG, 0.3];
    let goal = moved(&base, "iiwa14", &on_limit, [0.0; 3]).await;
    let start = [0.3, 0.6, 0.2, -1.2, 0.5, -2.05, 0.3];
    let body = |margin: Value| {
        json!({"robot": {"model": "iiwa14"}, "start": {"joints": start},
               "segments": [{"type": "ptp", "goal": goal}], "stop_margin": margin})
    };
    for (asked, wanted) in [(json!(null), 1.0 * DEG), (json!({"joints": 0.1}), 0.1)] {
        let (status, plan) = post(&base, "/v1/trajectories/sequence", &body(asked.clone())).await;
        assert_eq!(status, 200, "{plan}");
        let last = plan["waypoints"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .clone();
        let q = numbers(&last["joints"]);
        assert!(
            margin(&q, &lower, &upper) >= wanted - 1e-9,
            "{asked}: margin {} of {wanted}",
            margin(&q, &lower, &upper)
        );
        // Still the goal pose: its FK is the goal.
        let (_, fk) = post(
            &base,
            "/v1/fk",
            &json!({"joints": q, "robot": {"model": "iiwa14"}}),
        )
        .await;
        let (p, g) = (numbers(&fk["pose"]["position"]), numbers(&goal["position"]));
        assert!(
            (0..3).all(|i| (p[i] - g[i]).abs() < 1e-9),
            "{p:?} against {g:?}"
        );
    }
    // Without a margin it stops on the limit, the nearest solution.
    let (status, plan) = post(
        &base,
        "/v1/trajectories/sequence",
        &body(json!({"joints": 0.0, "constraints": 0.0})),
    )
    .await;
    assert_eq!(status, 200, "{plan}");
    let last = plan["waypoints"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let bare = margin(&numbers(&last["joints"]), &lower, &upper);
    assert!(
        bare < 1.0 * DEG,
        "the nearest goal is {bare} rad off its limits"
    );
    // A half-space 5 mm beyond that goal's elbow, the start on its free side: the margin
    // (1 cm) moves the goal's elbow off it.
    let goal_y = numbers(&last["elbow"])[1];
    let (_, fk) = post(
        &base,
        "/v1/fk",
        &json!({"joints": start, "robot": {"model": "iiwa14"}}),
    )
    .await;
    let side = if numbers(&fk["points"]["elbow"])[1] < goal_y {
        -1.0
    } else {
        1.0
    };
    // side * y >= offset: the goal's elbow 5 mm inside the free side.
    let offset = side * goal_y - 0.005;
    let mut constrained = body(json!({"joints": 0.0}));
    constrained["elbow_constraints"] =
        json!([{"type": "half_space", "normal": [0.0, side, 0.0], "offset": offset}]);
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &constrained).await;
    assert_eq!(status, 200, "{plan}");
    for w in plan["waypoints"].as_array().unwrap() {
        assert!(
            side * numbers(&w["elbow"])[1] >= offset - 1e-9,
            "{}",
            w["elbow"]
        );
    }
    let last = plan["waypoints"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let clear = side * numbers(&last["elbow"])[1] - offset;
    assert!(
        clear >= 0.01 - 1e-9,
        "the goal's elbow is {clear} m from the plane"
    );
    // Out of range: refused at the member.
    let (status, problem) = post(
        &base,
        "/v1/trajectories/sequence",
        &body(json!({"joints": 2.0})),
    )
    .await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(
        problem["errors"][0]["pointer"], "/stop_margin/joints",
        "{problem}"
    );
}
