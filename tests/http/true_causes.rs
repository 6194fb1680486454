//! Issue 23, points 5 and 6, against independent truth: a start (or given goal) that breaks a
//! joint limit or an elbow constraint is `start_infeasible` (`goal_infeasible`) with the joints
//! and constraints at fault, on the line and sequence endpoints, REST and stream alike (judged by
//! the joints' own forward kinematics and dense sampling of the arm angle, not the planner); the
//! thesis' fraction plans on the Z line (figures 5-13 and 5-14); every strategy's plan is
//! continuous (doubling the waypoints shrinks its steps) or refused; messages carry readable
//! numbers; a blend between legs of one orientation is never NaN.

use crate::common;

use std::f64::consts::{PI, TAU};
use std::sync::atomic::AtomicBool;

use common::{connect, next, post, send, start_server};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};
use swivel::kinematics::{
    ArmAngleIk, Configuration, Joints, Pose, Robot, SrsRobot, flange_pose, model,
};
use swivel::planning::{ArmAngleStrategy, Curve, Leg, LineRequest, Shape, plan_line};

const DEG: f64 = PI / 180.0;
/// The iiwa14's home: the elbow well above the table.
const HOME: [f64; 7] = [0.0, 30.0 * DEG, 0.0, -60.0 * DEG, 0.0, 45.0 * DEG, 0.0];

fn iiwa14() -> Robot {
    model("iiwa14").expect("the iiwa14 model").robot()
}

/// A half-space that the elbow of `q` (the iiwa14's, by its own forward kinematics) is 3 cm
/// inside: its normal up, its plane 3 cm above the elbow.
fn plane_above_elbow(q: &Joints) -> Value {
    let elbow = iiwa14().arm_state(q).points.elbow;
    json!([{"type": "half_space", "normal": [0.0, 0.0, 1.0], "offset": elbow.z + 0.03,
            "applies_to": ["elbow"]}])
}

fn pose_json(p: &Pose) -> Value {
    let r: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| p.rotation[(i, j)]).collect())
        .collect();
    json!({"position": [p.position.x, p.position.y, p.position.z], "rotation": r})
}

/// The same request on the stream: its error message's problem.
async fn streamed(base: &str, endpoint: &str, request: &Value) -> Value {
    let mut ws = connect(base).await;
    send(
        &mut ws,
        json!({"type": "plan", "id": "t", "endpoint": endpoint, "request": request}),
    )
    .await;
    let e = next(&mut ws).await;
    assert_eq!(e["type"], "error", "{e}");
    e["problem"].clone()
}

/// REST and stream answer `code` with these blocking members.
async fn refused_alike(
    base: &str,
    endpoint: &str,
    body: &Value,
    code: &str,
    joints: Value,
    constraints: Value,
) -> Value {
    let (status, p) = post(base, &format!("/v1/trajectories/{endpoint}"), body).await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["code"], code, "{p}");
    assert_eq!(p["blocking_joints"], joints, "{p}");
    assert_eq!(p["blocking_constraints"], constraints, "{p}");
    let s = streamed(base, endpoint, body).await;
    assert_eq!(s["code"], code, "{s}");
    assert_eq!(s["blocking_joints"], p["blocking_joints"], "{s}");
    assert_eq!(s["blocking_constraints"], p["blocking_constraints"], "{s}");
    readable(&p);
    p
}

/// A problem's detail says numbers as a person reads them.
fn readable(p: &Value) {
    let detail = p["detail"].as_str().expect("a detail");
    for bad in ["NaN", "[]", "-0.000000"] {
        assert!(!detail.contains(bad), "{bad} in {detail}");
    }
    let longest = detail
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest < 20, "a {longest}-digit number in {detail}");
}

#[tokio::test]
async fn a_line_start_inside_a_half_space_is_the_starts_fault() {
    let base = start_server().await;
    let goal = iiwa14().tcp_pose(&[0.3, 0.6, 0.0, -1.0, 0.0, 0.8, 0.2]);
    let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": HOME},
                      "goal": pose_json(&goal), "elbow_constraints": plane_above_elbow(&HOME)});
    let p = refused_alike(
        &base,
        "line",
        &body,
        "start_infeasible",
        json!([]),
        json!([0]),
    )
    .await;
    assert_eq!(p["type"], "urn:swivel:problem:start-infeasible");
    assert_eq!(p["errors"][0]["pointer"], "/start/joints", "{p}");
    // Without the plane the same line plans: the start was the cause.
    let mut free = body.clone();
    free.as_object_mut().unwrap().remove("elbow_constraints");
    let (status, plan) = post(&base, "/v1/trajectories/line", &free).await;
    assert_eq!(status, 200, "{plan}");
}

#[tokio::test]
async fn joints_outside_the_limits_name_the_joint_at_either_end() {
    let base = start_server().await;
    let limits = iiwa14().limits().upper;
    let mut bent = HOME;
    bent[3] = -(limits[3] + 0.1);
    assert!(bent[3].abs() > limits[3], "joint 4 is outside its limits");
    let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": bent},
                      "goal": {"joints": HOME}});
    let p = refused_alike(
        &base,
        "line",
        &body,
        "start_infeasible",
        json!([4]),
        json!([]),
    )
    .await;
    assert_eq!(p["errors"][0]["pointer"], "/start/joints", "{p}");
    let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": HOME},
                      "goal": {"joints": bent}});
    let p = refused_alike(
        &base,
        "line",
        &body,
        "goal_infeasible",
        json!([4]),
        json!([]),
    )
    .await;
    assert_eq!(p["errors"][0]["pointer"], "/goal/joints", "{p}");
}

#[tokio::test]
async fn a_sequence_start_inside_a_half_space_is_the_starts_fault_before_a_ptp_or_a_lin() {
    let base = start_server().await;
    let above = iiwa14().tcp_pose(&[0.3, 0.6, 0.0, -1.0, 0.0, 0.8, 0.2]);
    let mut down = above;
    down.position.z -= 0.1;
    for first in ["ptp", "lin"] {
        let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": HOME},
            "segments": [{"type": first, "goal": pose_json(&above)},
                         {"type": "lin", "goal": pose_json(&down)}],
            "elbow_constraints": plane_above_elbow(&HOME)});
        let p = refused_alike(
            &base,
            "sequence",
            &body,
            "start_infeasible",
            json!([]),
            json!([0]),
        )
        .await;
        assert_eq!(p["segment"], 0, "{first}: {p}");
    }
    // A PTP's goal joints inside it are that PTP's goal's fault, pointed at.
    let mut lowered = HOME;
    lowered[1] = 80.0 * DEG;
    lowered[3] = -100.0 * DEG;
    let home_elbow = iiwa14().arm_state(&HOME).points.elbow.z;
    let low_elbow = iiwa14().arm_state(&lowered).points.elbow.z;
    assert!(low_elbow < home_elbow - 0.05, "{low_elbow} {home_elbow}");
    let plane = json!([{"type": "half_space", "normal": [0.0, 0.0, 1.0],
                        "offset": 0.5 * (low_elbow + home_elbow), "applies_to": ["elbow"]}]);
    let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": {"joints": lowered}}],
        "elbow_constraints": plane});
    let p = refused_alike(
        &base,
        "sequence",
        &body,
        "goal_infeasible",
        json!([]),
        json!([0]),
    )
    .await;
    assert_eq!(p["segment"], 0, "{p}");
    assert_eq!(p["errors"][0]["pointer"], "/segments/0/goal/joints", "{p}");
}

/// A start pose the stricter table 5.2 leaves no arm angle for (densely sampled, in every
/// configuration) is the start's fault, with the joints that leave none.
#[tokio::test]
async fn a_start_pose_with_no_arm_angle_is_infeasible_not_a_closing_band() {
    let base = start_server().await;
    let strict = SrsRobot::LWA_TABLE_5_2;
    let start = flange_pose(
        &strict,
        &[0.9959, 0.7117, 2.2901, 1.8801, 2.8047, -2.0735, 1.0553],
    );
    let ik = ArmAngleIk::new(&strict, &start).unwrap();
    let feasible_somewhere = Configuration::ALL.iter().any(|&c| {
        (0..=20_000).any(|i| {
            let q = ik.solve(-PI + TAU * i as f64 / 20_000.0, c);
            common::within(strict.limits(), &q)
        })
    });
    assert!(!feasible_somewhere, "the reference finds an arm angle");
    let mut goal = start;
    goal.position.z -= 0.05;
    let body = json!({"robot": {"model": "lwa-strict"}, "start": pose_json(&start),
                      "goal": pose_json(&goal)});
    let (status, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(status, 422, "{p}");
    assert_eq!(p["code"], "start_infeasible", "{p}");
    assert!(!p["blocking_joints"].as_array().unwrap().is_empty(), "{p}");
    assert!(
        p.get("pointer").is_none(),
        "a pose names no joints member: {p}"
    );
    readable(&p);
}

#[tokio::test]
async fn a_huge_blend_radius_and_a_fixed_arm_angle_are_said_readably() {
    let base = start_server().await;
    let above = iiwa14().tcp_pose(&[0.3, 0.6, 0.0, -1.0, 0.0, 0.8, 0.2]);
    let (mut down, mut side) = (above, above);
    down.position.z -= 0.1;
    side.position.y += 0.1;
    let body = json!({"robot": {"model": "iiwa14"}, "start": {"joints": HOME},
        "segments": [{"type": "ptp", "goal": pose_json(&above)},
                     {"type": "lin", "goal": pose_json(&down), "blend_radius": f64::MAX},
                     {"type": "lin", "goal": pose_json(&side)}]});
    let (status, p) = post(&base, "/v1/trajectories/sequence", &body).await;
    assert_eq!(status, 422, "{p}");
    readable(&p);
    let body = json!({"start": {"joints": [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]},
        "goal": {"position": [-0.4, -0.3, 0.3], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
        "arm_angle": {"strategy": "fixed", "value": 2.5}});
    let (status, p) = post(&base, "/v1/trajectories/line", &body).await;
    assert_eq!(status, 422, "{p}");
    readable(&p);
}

/// Rotations that are orthogonal only to rounding (products of several), for which the
/// rotation matrix's own log of R^T R takes acos of more than 1 (NaN): a blend between two legs
/// of that one orientation is still finite, on its orientation and in its corner's plane.
#[test]
fn a_blend_between_legs_of_one_orientation_is_never_nan() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut rounding_seen = 0;
    for _ in 0..200 {
        let mut r: Matrix3<f64> = Matrix3::identity();
        for _ in 0..5 {
            let axis = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            r *= Rotation3::new(axis.normalize() * rng.random_range(0.0..PI)).into_inner();
        }
        let relative = r.transpose() * r;
        if (relative.trace() - 1.0) / 2.0 > 1.0 {
            rounding_seen += 1;
        }
        let at = |x: f64, y: f64| Pose::new(r, Vector3::new(x, y, 0.4));
        let curve = Curve::chain(
            at(0.3, 0.0),
            &[
                Leg {
                    goal: at(0.5, 0.0),
                    shape: Shape::Line,
                    blend_radius: Some(0.05),
                },
                Leg {
                    goal: at(0.5, 0.2),
                    shape: Shape::Line,
                    blend_radius: None,
                },
            ],
        )
        .unwrap();
        for k in 0..=400 {
            let p = curve.tcp(k as f64 / 400.0);
            assert!(p.position.iter().all(|x| x.is_finite()), "{p:?}");
            assert!((p.rotation - r).abs().max() < 1e-12, "{p:?}");
            assert!((p.position.z - 0.4).abs() < 1e-12, "{p:?}");
        }
    }
    assert!(
        rounding_seen > 0,
        "no rotation had the rounding that made NaN"
    );
}

/// The thesis' Z line (R13 = +0.0052, see docs/conventions.md).
fn z_line(f: f64, waypoints: usize) -> LineRequest {
    let z = Matrix3::new(1.0, 0.0, 0.0052, 0.0, -1.0, 0.0, 0.0052, 0.0, -1.0);
    let r = Rotation3::from_matrix(&z).into_inner();
    let mut req = LineRequest::new(
        Pose::new(r, Vector3::new(0.5, 0.1, 0.5)),
        Pose::new(r, Vector3::new(0.5, 0.1, 0.0)),
    );
    req.strategy = ArmAngleStrategy::Fraction(f);
    req.waypoints = waypoints;
    req
}

fn max_step(q: &[Joints]) -> f64 {
    q.windows(2)
        .flat_map(|w| (0..7).map(move |j| (w[1][j] - w[0][j]).abs()))
        .fold(0.0, f64::max)
}

/// Figures 5-13 and 5-14: the fractions 1/3 and 2/3 plan with every joint inside its limits,
/// 1 (psi = psi_U) with joint 3 on its 180 deg stop and a warning that says so; each plan's
/// poses are its joints' (forward kinematics), and its steps shrink when the waypoints grow,
/// as at a square-root point (the band opens from the full circle at s = 0.478), not a jump.
#[test]
fn the_thesis_fraction_plans_on_the_z_line() {
    let robot = SrsRobot::LWA;
    for f in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
        let plan = plan_line(&robot, &z_line(f, 100), &AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("f {f}: {e}"));
        let q: Vec<Joints> = plan.waypoints.iter().map(|w| w.joints).collect();
        for w in &plan.waypoints {
            let (dp, dr) = flange_pose(&robot, &w.joints).distance(&w.pose);
            assert!(dp < 1e-9 && dr < 1e-9, "f {f}: waypoint {}", w.index);
            assert!(common::within(robot.limits(), &w.joints), "f {f}");
        }
        let on_limit = plan
            .warnings
            .iter()
            .any(|w| w.contains("runs on a joint limit"));
        if f < 1.0 {
            assert!(plan.summary.min_limit_margin > 0.05, "f {f}");
            assert!(!on_limit, "f {f}: {:?}", plan.warnings);
        } else {
            assert!(
                q.iter().any(|qk| (qk[2].abs() - PI).abs() < 1e-9),
                "joint 3 reaches its stop"
            );
            assert!(on_limit, "{:?}", plan.warnings);
        }
        // (At f = 1 joint 3 runs on its +-180 deg stop, where its side is rounding's: only the
        // thesis' own 100 waypoints are asked of it.)
        if f == 1.0 {
            continue;
        }
        let finer = plan_line(&robot, &z_line(f, 2000), &AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("f {f} at 2000 waypoints: {e}"));
        let fine: Vec<Joints> = finer.waypoints.iter().map(|w| w.joints).collect();
        // 20 times the waypoints: a square root's steps fall to 1/sqrt(20) = 0.22, a jump's not.
        assert!(
            max_step(&fine) < 0.35 * max_step(&q),
            "f {f}: {} at 100, {} at 2000 waypoints",
            max_step(&q),
            max_step(&fine)
        );
    }
}

/// Random lines for `robot` (a DH model) from the forward kinematics of random joints, moved by
/// 5 to 25 cm; half of them with the wrist near the base axis (q2 near 0 and q4 small), where
/// the arm angle's reference turns.
fn random_lines(robot: &SrsRobot, seed: u64, count: usize) -> Vec<(Pose, Pose)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let limits = robot.limits();
    (0..count)
        .map(|i| {
            let mut q: Joints = std::array::from_fn(|j| {
                rng.random_range(0.9 * limits.lower[j]..0.9 * limits.upper[j])
            });
            if i % 2 == 0 {
                q[1] = rng.random_range(-0.05..0.05);
                q[3] = rng.random_range(0.2..0.6) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            }
            let a = flange_pose(robot, &q);
            let dir = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let mut b = a;
            b.position += dir * rng.random_range(0.05..0.25);
            (a, b)
        })
        .collect()
}

/// max_margin and fraction never return a jump: each random line on the LWA and the iiwa14
/// either is refused or plans with steps that shrink when the waypoints quadruple (to 0.6 of
/// them: a smooth path's fall to 1/4, a square root's to 1/2, a jump's stay), the plan at 4
/// times the waypoints also planning. A line whose steps do not shrink so from 50 to 197
/// waypoints is doubled on to 3136: a fast but continuous motion that 197 waypoints do not
/// resolve yet halves its steps at every doubling there, a jump keeps them. (iiwa14 line 2
/// under max_margin is such a line: q5 passes near 0 at s = 0.87 and joint 1 turns there by
/// 0.031 rad a step at 50 and at 200 waypoints, 0.020 at 400, then 0.0106, 0.0054, 0.0027,
/// 0.0014 at 800 to 6400; it was counted a jump by the single quadrupling.)
#[test]
fn max_margin_and_fraction_plans_never_jump() {
    let iiwa = *iiwa14().model();
    let mut planned = 0;
    let mut jumps = Vec::new();
    for (name, robot, seed) in [("lwa", SrsRobot::LWA, 51), ("iiwa14", iiwa, 52)] {
        for (i, (a, b)) in random_lines(&robot, seed, 24).into_iter().enumerate() {
            for strategy in [
                ArmAngleStrategy::MaxMargin,
                ArmAngleStrategy::Fraction(1.0 / 3.0),
            ] {
                let mut req = LineRequest::new(a, b);
                req.strategy = strategy;
                req.waypoints = 50;
                let Ok(plan) = plan_line(&robot, &req, &AtomicBool::new(false)) else {
                    continue;
                };
                planned += 1;
                req.waypoints = 4 * 49 + 1;
                let finer = plan_line(&robot, &req, &AtomicBool::new(false)).unwrap_or_else(|e| {
                    panic!("{name} line {i} {strategy:?}: plans at 50, not at 197: {e}")
                });
                let coarse: Vec<Joints> = plan.waypoints.iter().map(|w| w.joints).collect();
                let fine: Vec<Joints> = finer.waypoints.iter().map(|w| w.joints).collect();
                let (x, y) = (max_step(&coarse), max_step(&fine));
                if y > 0.6 * x + 1e-3 {
                    let steps: Vec<f64> = [784, 1568, 3136]
                        .into_iter()
                        .map(|n| {
                            req.waypoints = n;
                            let plan = plan_line(&robot, &req, &AtomicBool::new(false))
                                .unwrap_or_else(|e| {
                                    panic!("{name} line {i} {strategy:?}: not at {n}: {e}")
                                });
                            let q: Vec<Joints> = plan.waypoints.iter().map(|w| w.joints).collect();
                            max_step(&q)
                        })
                        .collect();
                    if steps.windows(2).any(|w| w[1] > 0.6 * w[0]) {
                        jumps.push(format!(
                            "{name} line {i} {strategy:?}: largest steps {x:.4} at 50, {y:.4} at 197, {steps:.4?} at 784, 1568, 3136 waypoints"
                        ));
                    }
                }
            }
        }
    }
    assert!(planned >= 40, "only {planned} plans");
    eprintln!("{planned} plans, {} jump: {jumps:#?}", jumps.len());
    assert!(jumps.is_empty(), "{} plans jump: {jumps:#?}", jumps.len());
}
