//! Lines from joints near a singularity: the shoulder's and the wrist's (q2, q6 within a
//! milliradian of 0), whose given joints the arm leaves by a fast self-motion, and the
//! stretched elbow (q4 near 0), whose arm angle the elbow point no longer measures. A plan from
//! them never steps far between waypoints (the doubling test: a continuous plan's largest step
//! halves with twice the intervals), whether it plans does not depend on the waypoints, and the
//! arm angle of nearly stretched joints is their arm plane's, computed here from the joints.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swivel::kinematics::{
    ArmAngleIk, Configuration, Joints, Pose, SrsRobot, arm_plane_angle, flange_pose, forward, model,
};
use swivel::planning::{LineRequest, Plan, PlanError, plan_line};

fn plan(robot: &SrsRobot, req: &LineRequest) -> Result<Plan, PlanError> {
    plan_line(robot, req, &AtomicBool::new(false))
}

fn max_step(plan: &Plan) -> f64 {
    plan.waypoints
        .windows(2)
        .flat_map(|w| (0..7).map(move |j| (w[1].joints[j] - w[0].joints[j]).abs()))
        .fold(0.0, f64::max)
}

/// The line from the joints `q` to `goal` with `n` waypoints.
fn line(robot: &SrsRobot, q: Joints, goal: Pose, n: usize) -> LineRequest {
    let mut req = LineRequest::new(goal, goal).from_start_joints(robot, q);
    req.goal = goal;
    req.waypoints = n;
    req
}

/// The goal: the tool pointing down (the quaternion y = 1) at (0.3, 0.2, 0.5).
fn tool_down() -> Pose {
    Pose::new(
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
        Vector3::new(0.3, 0.2, 0.5),
    )
}

/// The doubling test on a plan that planned at `n` waypoints: at 2n - 1 it plans too, and its
/// largest step is at most 0.6 of the one at n (plus 1 mrad, the steps of a nearly still arm),
/// as a continuous path's do and a jump's do not. Returns the largest step at n.
fn assert_halves(name: &str, robot: &SrsRobot, req: &LineRequest, at_n: &Plan) -> f64 {
    let mut doubled = req.clone();
    doubled.waypoints = 2 * req.waypoints - 1;
    let twice = plan(robot, &doubled).unwrap_or_else(|e| {
        panic!(
            "{name}: plans at {} but not at {}: {e}",
            req.waypoints, doubled.waypoints
        )
    });
    let (a, b) = (max_step(at_n), max_step(&twice));
    assert!(
        b <= 0.6 * a + 1e-3,
        "{name}: the largest step {a:.4} rad at {} waypoints is {b:.4} at {}: not a continuous plan",
        req.waypoints,
        doubled.waypoints
    );
    a
}

/// The verdict of a line: planned (true) or refused as `discontinuous`; any other refusal
/// fails the test.
fn verdict(name: &str, result: &Result<Plan, PlanError>) -> bool {
    match result {
        Ok(_) => true,
        Err(PlanError::Discontinuous { .. }) => false,
        Err(e) => panic!("{name}: neither a plan nor `discontinuous`: {e}"),
    }
}

#[test]
fn a_line_near_the_shoulder_singularity_has_one_verdict_at_every_waypoint_count() {
    let robot = SrsRobot::LWA;
    let q = [0.3, 1e-4, -0.2, 1.2, 0.4, 0.9, 0.1];
    let counts = [3, 10, 50, 100, 101, 200, 500, 1000];
    let verdicts: Vec<bool> = counts
        .iter()
        .map(|&n| {
            let req = line(&robot, q, tool_down(), n);
            let result = plan(&robot, &req);
            let planned = verdict(&format!("{n} waypoints"), &result);
            if let Ok(p) = &result {
                assert_eq!(p.waypoints[0].joints, q);
                // A plan's steps at 10 ms never approach the radian the shoulder's self-motion
                // (q1 + q3 kept) would take.
                assert!(
                    max_step(p) < 0.3,
                    "{n} waypoints: a step of {} rad",
                    max_step(p)
                );
                if n <= 200 {
                    assert_halves(&format!("{n} waypoints"), &robot, &req, p);
                }
            }
            planned
        })
        .collect();
    assert!(
        verdicts.iter().all(|&v| v == verdicts[0]),
        "the verdict depends on the waypoints: {:?}",
        counts.iter().zip(&verdicts).collect::<Vec<_>>()
    );
}

/// Starts drawn within `robot`'s limits with q2 and q6 set to each of +-1e-3, +-1e-4, +-1e-5
/// in turn, each to a goal 0.05 to 0.2 m away at a turn of up to 0.3 rad: at 100 and 1000
/// waypoints the same verdict, and a plan whose steps halve.
fn near_singular_starts(name: &str, seed: u64) {
    let robot = *model(name).unwrap().robot().model();
    let limits = robot.limits();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut planned, mut refused) = (0, 0);
    for joint in [1, 5] {
        for size in [1e-3, 1e-4, 1e-5] {
            for sign in [1.0, -1.0] {
                let mut q = [0.0; 7];
                for (j, v) in q.iter_mut().enumerate() {
                    let (lo, hi) = (limits.lower[j].max(-2.5), limits.upper[j].min(2.5));
                    *v = rng.random_range(lo..hi);
                }
                q[joint] = sign * size;
                // Keep the elbow bent, clear of the stretched arm.
                q[3] = q[3].signum() * q[3].abs().max(0.5);
                let start = flange_pose(&robot, &q);
                let dir = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize();
                let axis = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize();
                let turn = Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    rng.random_range(0.0..0.3),
                );
                let goal = Pose::new(
                    turn.matrix() * start.rotation,
                    start.position + dir * rng.random_range(0.05..0.2),
                );
                let case = format!("{name} q{} = {:e}, start {q:?}", joint + 1, sign * size);
                let req = line(&robot, q, goal, 100);
                let at_100 = plan(&robot, &req);
                // Goals out of reach or outside the band say nothing of continuity.
                if matches!(&at_100, Err(e) if !matches!(e, PlanError::Discontinuous { .. })) {
                    continue;
                }
                let at_1000 = plan(&robot, &line(&robot, q, goal, 1000));
                let (a, b) = (verdict(&case, &at_100), verdict(&case, &at_1000));
                assert_eq!(a, b, "{case}: planned at 100 waypoints {a}, at 1000 {b}");
                if let Ok(p) = &at_100 {
                    assert_halves(&case, &robot, &req, p);
                    planned += 1;
                } else {
                    refused += 1;
                }
            }
        }
    }
    // The cases must be more than refusals of goals out of reach.
    assert!(
        planned + refused >= 6,
        "{name}: {planned} planned, {refused} refused"
    );
}

#[test]
fn near_singular_lwa_starts_plan_continuously_or_not_at_all() {
    near_singular_starts("lwa", 17);
}

#[test]
fn near_singular_iiwa14_starts_plan_continuously_or_not_at_all() {
    near_singular_starts("iiwa14", 18);
}

/// The arm angle of `q` computed from the joints alone: the angle about the shoulder-wrist
/// axis from the reference arm plane's normal (the joint-4 axis of the arm with q3 = 0, which
/// lies in the base's xy plane at the wrist's azimuth plus pi/2) to the joint-4 axis of `q`,
/// plus pi for an elbow bent the other way.
fn exact_arm_angle(robot: &SrsRobot, q: &Joints) -> f64 {
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let r03 = rz(q[0]) * rx(-PI / 2.0) * rz(q[1]) * rx(PI / 2.0) * rz(q[2]) * rx(-PI / 2.0);
    let z3 = r03.matrix().column(2).into_owned();
    let wrist = forward(robot, q).unwrap().points.wrist;
    let shoulder = Vector3::new(0.0, 0.0, robot.links().base_shoulder);
    let u = (wrist - shoulder).normalize();
    let azimuth = wrist.y.atan2(wrist.x);
    let n0 = Vector3::new(-azimuth.sin(), azimuth.cos(), 0.0);
    let psi = u.dot(&n0.cross(&z3)).atan2(n0.dot(&z3));
    let psi = if q[3] < 0.0 { psi + PI } else { psi };
    (psi + PI).rem_euclid(2.0 * PI) - PI
}

fn circle_distance(a: f64, b: f64) -> f64 {
    ((a - b + PI).rem_euclid(2.0 * PI) - PI).abs()
}

#[test]
fn the_arm_angle_of_nearly_stretched_joints_is_their_arm_planes() {
    let robot = SrsRobot::LWA;
    for exponent in 3..=12 {
        for sign in [1.0, -1.0] {
            let q4 = sign * 10f64.powi(-exponent);
            let q = [0.3, 0.8, -0.2, q4, 0.4, 0.9, 0.1];
            let exact = exact_arm_angle(&robot, &q);
            let fk = forward(&robot, &q).unwrap();
            // FK leaves a stretched arm's (|sin q4| < 1e-9) null; its plane is the planner's.
            let measured = fk.arm_angle.or(arm_plane_angle(&robot, &q)).unwrap();
            assert_eq!(fk.arm_angle.is_none(), q4.abs() < 1e-9, "q4 = {q4:e}");
            assert!(
                circle_distance(measured, exact) < 1e-9,
                "q4 = {q4:e}: arm angle {measured}, the joints' {exact}"
            );
            // The solver at that arm angle gives back the joints' plane (q1..q3) and wrist.
            let ik = ArmAngleIk::new(&robot, &fk.pose).unwrap();
            let back = ik.solve(measured, Configuration::of(&q));
            for j in [0, 1, 2, 4, 5, 6] {
                assert!(
                    (back[j] - q[j]).abs() < 1e-6,
                    "q4 = {q4:e}: joint {} back as {} for {}",
                    j + 1,
                    back[j],
                    q[j]
                );
            }
        }
    }
}

#[test]
fn lines_from_a_nearly_stretched_arm_plan() {
    let robot = SrsRobot::LWA;
    for q4 in [1e-9, 3e-9, 1e-8, 1e-7, 1e-6, -1e-9, -1e-7, 0.0] {
        let q = [0.3, 0.8, -0.2, q4, 0.4, 0.9, 0.1];
        let req = line(&robot, q, tool_down(), 100);
        let p = plan(&robot, &req).unwrap_or_else(|e| panic!("q4 = {q4:e}: {e}"));
        assert_eq!(p.waypoints[0].joints, q);
        assert_halves(&format!("q4 = {q4:e}"), &robot, &req, &p);
    }
}
