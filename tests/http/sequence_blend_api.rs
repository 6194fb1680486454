//! CIRC segments and blends on `POST /v1/trajectories/sequence` against a real server: the
//! README's pick and place with two blends and a CIRC within its limits at every waypoint,
//! `segments[i].blend`, blend waypoints inside their spheres, and `circle_undefined` and
//! `blend_overlap` located on their segment and member.

use crate::common;

use common::{
    lwa_sequence::{ACCELERATION, HOME, VELOCITY, down, pick_and_place},
    numbers, post, start_server,
};
use serde_json::{Value, json};

#[tokio::test]
async fn a_blended_pick_and_place_with_a_circ_plans_within_its_limits() {
    let base = start_server().await;
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &pick_and_place()).await;
    assert_eq!(status, 200, "{plan}");
    let w = plan["waypoints"].as_array().unwrap();
    let dt = 0.004;
    let joints: Vec<Vec<f64>> = w.iter().map(|x| numbers(&x["joints"])).collect();
    for (k, x) in w.iter().enumerate() {
        let (v, a) = (numbers(&x["velocities"]), numbers(&x["accelerations"]));
        for j in 0..7 {
            assert!(v[j].abs() <= VELOCITY[j] * (1.0 + 1e-12), "{k} {j}");
            assert!(a[j].abs() <= ACCELERATION[j] * (1.0 + 1e-12), "{k} {j}");
        }
        if k > 0 {
            assert!(x["t"].as_f64() > w[k - 1]["t"].as_f64(), "{k}");
            assert!(x["segment"].as_u64() >= w[k - 1]["segment"].as_u64(), "{k}");
        }
        if k > 0 && k + 1 < w.len() {
            for j in 0..7 {
                let cv = (joints[k + 1][j] - joints[k - 1][j]) / (2.0 * dt);
                let ca = (joints[k + 1][j] - 2.0 * joints[k][j] + joints[k - 1][j]) / (dt * dt);
                assert!(cv.abs() <= VELOCITY[j] * (1.0 + 1e-6), "{k} {j}: {cv}");
                assert!(ca.abs() <= ACCELERATION[j] * (1.0 + 1e-6), "{k} {j}: {ca}");
            }
        }
    }
    let segments = plan["segments"].as_array().unwrap();
    let kinds: Vec<&str> = segments
        .iter()
        .map(|s| s["type"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["ptp", "lin", "lin", "circ", "lin"]);
    let blends: Vec<Option<f64>> = segments.iter().map(|s| s["blend"].as_f64()).collect();
    assert_eq!(blends, [None, None, Some(0.05), Some(0.05), None]);
    let corners = [[0.5, 0.1, 0.4], [0.3, -0.4, 0.4]];
    for (i, s) in segments.iter().enumerate() {
        let last = s["last_waypoint"].as_u64().unwrap() as usize;
        assert_eq!(w[last]["segment"], i);
        assert_eq!(w[last]["t"], s["end_time"]);
        if i > 0 {
            assert_eq!(s["start_time"], segments[i - 1]["end_time"]);
        }
        let stops = numbers(&w[last]["velocities"]) == vec![0.0; 7];
        let Some(radius) = s["blend"].as_f64() else {
            assert!(stops, "segment {i} stops");
            assert!(s["blend_start_time"].is_null());
            continue;
        };
        assert!(!stops, "segment {i} blends into the next");
        let from = s["blend_start_time"].as_f64().unwrap();
        let corner = corners[i - 2];
        let inside: Vec<&Value> = w
            .iter()
            .filter(|x| x["segment"] == i && x["t"].as_f64().unwrap() >= from)
            .collect();
        assert!(inside.len() > 5, "segment {i}");
        for x in inside {
            let p = numbers(&x["pose"]["position"]);
            let d = (0..3)
                .map(|c| (p[c] - corner[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d <= radius + 1e-9, "segment {i} t {}: {d}", x["t"]);
        }
    }
}

#[tokio::test]
async fn circle_undefined_and_blend_overlap_point_at_their_member() {
    let base = start_server().await;
    let cases = [
        // The interim on the line from above the pick to above the place.
        (
            3,
            "interim",
            json!([0.4, -0.15, 0.4]),
            "circle_undefined",
            "/segments/3/interim",
        ),
        // Half of the 0.1 m line up is 0.05 m.
        (
            2,
            "blend_radius",
            json!(0.06),
            "blend_overlap",
            "/segments/2/blend_radius",
        ),
    ];
    for (segment, member, value, code, pointer) in cases {
        let mut body = pick_and_place();
        body["segments"][segment][member] = value;
        let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
        assert_eq!(status, 422, "{problem}");
        assert_eq!(problem["code"], code, "{problem}");
        assert_eq!(problem["segment"], segment, "{problem}");
        assert_eq!(problem["pointer"], pointer, "{problem}");
        assert_eq!(problem["errors"][0]["pointer"], pointer, "{problem}");
    }
    // A center below the middle: equidistant, it plans; with the goal 1 mm higher, it is
    // 0.35 mm nearer the start than the goal.
    let mut body = pick_and_place();
    let circ = body["segments"][3].as_object_mut().unwrap();
    circ.remove("interim");
    circ.insert("center".into(), json!([0.4, -0.15, 0.3]));
    let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 200, "{plan}");
    body["segments"][3]["goal"] = down(0.3, -0.4, 0.401);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["code"], "circle_undefined", "{problem}");
    assert_eq!(problem["pointer"], "/segments/3/center", "{problem}");
}

#[tokio::test]
async fn a_circ_needs_one_of_interim_and_center_and_radii_are_lengths() {
    let base = start_server().await;
    let pointer = |p: &Value| p["errors"][0]["pointer"].as_str().unwrap_or("").to_string();
    let mut body = pick_and_place();
    body["segments"][3]["center"] = json!([0.4, -0.15, 0.4]);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/segments/3/interim", "{problem}");
    let mut body = pick_and_place();
    body["segments"][2]["blend_radius"] = json!(-0.01);
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(pointer(&problem), "/segments/2/blend_radius", "{problem}");
    // 0, the Pilz planner's "stop here", is no blend: the plan of no radius.
    let mut stops = pick_and_place();
    for s in stops["segments"].as_array_mut().unwrap() {
        s.as_object_mut().unwrap().remove("blend_radius");
    }
    let (status, none) = post(&base, "/v1/trajectories/sequence", &stops).await;
    assert_eq!(status, 200, "{none}");
    for s in stops["segments"].as_array_mut().unwrap() {
        if s["type"] != "ptp" {
            s["blend_radius"] = json!(0);
        }
    }
    let (status, zero) = post(&base, "/v1/trajectories/sequence", &stops).await;
    assert_eq!(status, 200, "{zero}");
    assert_eq!(zero, none);
    // A CIRC's goal is a pose.
    let mut body = pick_and_place();
    body["segments"][3]["goal"] = json!({"joints": HOME});
    let (status, problem) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{problem}");
}

/// Three LINs along y, x and z through corners 0.2 m apart, the middle one blended at both
/// ends with `radii`.
fn corners(radii: [f64; 2]) -> Value {
    let flat = |x: f64, y: f64, z: f64| json!({"position": [x, y, z], "rotation": [[1, 0, 0], [0, -1, 0], [0, 0, -1]]});
    json!({
        "start": {"joints": [0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0]},
        "segments": [
            {"type": "lin", "goal": flat(0.45, -0.2, 0.3)},
            {"type": "lin", "goal": flat(0.45, 0.0, 0.3), "blend_radius": radii[0]},
            {"type": "lin", "goal": flat(0.45, 0.2, 0.3), "blend_radius": radii[1]},
            {"type": "lin", "goal": flat(0.45, 0.2, 0.5)},
        ],
        "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
    })
}

#[tokio::test]
async fn a_blend_of_exactly_half_a_leg_fits_and_a_micrometre_more_does_not() {
    // The legs' lengths come from where the previous LIN's joints put the TCP, a rounding off
    // 0.2 m: half of one is 0.1 m all the same.
    let base = start_server().await;
    for radii in [[0.1, 0.05], [0.05, 0.1], [0.1, 0.1]] {
        let (status, plan) = post(&base, "/v1/trajectories/sequence", &corners(radii)).await;
        assert_eq!(status, 200, "{radii:?}: {plan}");
        // Every waypoint of a blend inside its sphere about its corner.
        let corner = [[0.45, 0.0, 0.3], [0.45, 0.2, 0.3]];
        let segments = plan["segments"].as_array().unwrap();
        for (k, (c, r)) in corner.iter().zip(radii).enumerate() {
            let segment = &segments[k + 1];
            let (from, to) = (
                segment["blend_start_time"].as_f64().unwrap(),
                segment["end_time"].as_f64().unwrap(),
            );
            let inside = plan["waypoints"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|w| (from..to).contains(&w["t"].as_f64().unwrap()))
                .map(|w| numbers(&w["pose"]["position"]))
                .inspect(|p| {
                    let d = (0..3).map(|i| (p[i] - c[i]).powi(2)).sum::<f64>().sqrt();
                    assert!(d <= r + 1e-6, "{radii:?} blend {k}: {d} m from its corner");
                })
                .count();
            assert!(inside > 10, "{radii:?} blend {k}: {inside} waypoints");
        }
    }
    for (radii, segment) in [([0.1 + 1e-6, 0.05], 1), ([0.1, 0.1 + 1e-6], 2)] {
        let (status, problem) = post(&base, "/v1/trajectories/sequence", &corners(radii)).await;
        assert_eq!(status, 422, "{radii:?}: {problem}");
        assert_eq!(problem["code"], "blend_overlap", "{problem}");
        assert_eq!(problem["segment"], segment, "{problem}");
    }
}

#[tokio::test]
async fn a_blend_just_short_of_half_its_leg_takes_the_time_of_half() {
    // A PTP above a corner of two 0.2 m LINs, blended with radius 0.1 m less a little: its
    // junctions a little off the timing grid's points. The duration is continuous in the
    // radius (it was 2.760 s at 1e-8 short and 3.040 s at 1e-9, against 2.420 s at half, and
    // 2.600 s stopping at the corner).
    let base = start_server().await;
    let at = |x: f64, y: f64| json!({"position": [x, y, 0.4], "quaternion": {"w": 0, "x": 0, "y": 1, "z": 0}});
    let duration = |r: f64| {
        let body = json!({
            "start": {"joints": HOME},
            "segments": [
                {"type": "ptp", "goal": at(0.5, 0.2)},
                {"type": "lin", "goal": at(0.5, 0.0), "blend_radius": r},
                {"type": "lin", "goal": at(0.3, 0.0)},
            ],
            "limits": {"joint_velocity": VELOCITY, "joint_acceleration": ACCELERATION},
        });
        let base = base.clone();
        async move {
            let (status, plan) = post(&base, "/v1/trajectories/sequence", &body).await;
            assert_eq!(status, 200, "{r}: {plan}");
            plan["segments"][2]["end_time"].as_f64().unwrap()
        }
    };
    let half = duration(0.1).await;
    let stop = duration(0.0).await;
    assert!(half < stop, "{half} {stop}");
    for short in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12] {
        let d = duration(0.1 - short).await;
        assert!(
            (d - half).abs() <= 0.01 * half,
            "{short} short of half: {d} s, at half {half} s"
        );
    }
}
