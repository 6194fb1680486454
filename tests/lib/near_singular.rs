//! Lines from joints near a singularity: the shoulder's and the wrist's (q2, q6 within a
//! milliradian of 0), whose given joints the arm leaves by a fast self-motion, and the
//! stretched elbow (q4 near 0), whose arm angle the elbow point no longer measures. A plan from
//! them never steps far between waypoints (the doubling test: a continuous plan's largest step
//! halves with twice the intervals), whether it plans does not depend on the waypoints, and the
//! arm angle of nearly stretched joints is their arm plane's, computed here from the joints.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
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

/// |sin q2| and |sin q6| at which the independent tracking below takes a joint as clear of its
/// singularity (the planner's own threshold: beyond it the planner's grid follows the arm).
const CLEAR: f64 = 0.05;
/// The independent tracking's step in s, and the largest joint step it takes for motion (a
/// joint rate of 80 rad per unit of s: a line of 0.2 m turns a joint by 0.08 rad per mm).
const DENSE_STEP: f64 = 2.5e-4;
/// See DENSE_STEP.
const DENSE_TRAVEL: f64 = 0.02;

/// The largest joint travel from `a` to `b`.
fn travel(a: &Joints, b: &Joints) -> f64 {
    (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
}

/// The pose at `s` of the straight line from `a` to `b`: the position linear, the rotation by
/// slerp (the planner's path; whether a continuous path exists does not depend on how s runs
/// along it).
fn on_line(a: &Pose, b: &Pose, s: f64) -> Pose {
    let (ra, rb) = (
        UnitQuaternion::from_matrix(&a.rotation),
        UnitQuaternion::from_matrix(&b.rotation),
    );
    let r = ra.slerp(&rb, s);
    Pose::new(
        *r.to_rotation_matrix().matrix(),
        a.position + s * (b.position - a.position),
    )
}

/// Whether the joints `q` are continued along the line to `goal` until every joint of q2 and
/// q6 near 0 at `q` is CLEAR of it or to the line's end, found independently of the planner: in
/// fixed steps of `step`, at each the joints within the limits nearest the last (largest
/// joint travel) over a window of arm angles about the last one, by a grid of 400 cells
/// refined by golden section about the best, checked by forward kinematics; a step over
/// DENSE_TRAVEL (per DENSE_STEP) is no continuation. Returns the smallest |q2|, |q6| met on the way too.
fn dense_continuation(robot: &SrsRobot, q: Joints, goal: Pose, step: f64) -> (bool, f64) {
    let start = flange_pose(robot, &q);
    let c = Configuration::of(&q);
    let near: Vec<usize> = [1, 5]
        .into_iter()
        .filter(|&j| q[j].sin().abs() < CLEAR)
        .collect();
    let mut psi = forward(robot, &q).unwrap().arm_angle.unwrap();
    let (mut last, mut smallest) = (q, f64::INFINITY);
    let steps = (1.0 / step).round() as usize;
    for i in 1..=steps {
        if near.iter().all(|&j| last[j].sin().abs() >= CLEAR) {
            return (true, smallest);
        }
        let pose = on_line(&start, &goal, i as f64 / steps as f64);
        let Ok(ik) = ArmAngleIk::new(robot, &pose) else {
            return (false, smallest);
        };
        // Joints off the limits, or whose FK is not the pose, are no solution.
        let cost = |p: f64| {
            let j = ik.solve(p, c);
            let (dp, dr) = flange_pose(robot, &j).distance(&pose);
            if robot.limits().violations(&j).is_empty() && dp < 1e-9 && dr < 1e-9 {
                travel(&j, &last)
            } else {
                f64::INFINITY
            }
        };
        let (window, cells) = (0.2, 400);
        let width = 2.0 * window / cells as f64;
        let best = (0..=cells)
            .map(|k| psi - window + k as f64 * width)
            .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
            .unwrap();
        let (mut lo, mut hi) = (best - width, best + width);
        let golden = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..100 {
            let (x1, x2) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
            if cost(x1) <= cost(x2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
        let p = [lo, hi, best]
            .into_iter()
            .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
            .unwrap();
        let next = ik.solve(p, c);
        if cost(p) > DENSE_TRAVEL * step / DENSE_STEP {
            return (false, smallest);
        }
        smallest = near.iter().map(|&j| next[j].abs()).fold(smallest, f64::min);
        (psi, last) = (p, next);
    }
    (true, smallest)
}

/// Starts drawn within `robot`'s limits with q2 and q6 set to each of +-1e-3, +-1e-4, +-1e-5
/// in turn, each to a goal 0.05 to 0.2 m away at a turn of up to 0.3 rad: at 100 and 1000
/// waypoints the same verdict, a plan whose steps halve from 1000 waypoints (a joint leaving
/// its singularity moves fast over the first hundredth of the line, which 100 waypoints do not
/// resolve yet), and a plan where and only where the
/// independent dense tracking continues the start out of its singularity. Returns how many
/// planned and how many were refused.
fn near_singular_starts(name: &str, seed: u64) -> (usize, usize) {
    let robot = *model(name).unwrap().robot().model();
    let limits = robot.limits();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut planned, mut refused, mut disagree) = (0, 0, 0);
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
                let (continues, _) = dense_continuation(&robot, q, goal, DENSE_STEP);
                if a != continues {
                    eprintln!(
                        "{case}: planned {a}, the dense tracking continues the start {continues} ({:?})",
                        at_100.as_ref().err().map(|e| e.to_string())
                    );
                    disagree += 1;
                }
                if at_100.is_ok() {
                    let req = line(&robot, q, goal, 1000);
                    let p = at_1000.as_ref().expect("the same verdict");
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
    eprintln!("{name}: {planned} planned, {refused} refused, {disagree} not as the dense tracking");
    // The planner's tracking (any joint rate, the exact seeded IK) and the dense one (at most
    // 80 rad per unit of s, a grid) part ways only next to q6 = 1e-5, where a wrist joint's
    // rate is near that bound (see the report of the branch `escape`).
    assert!(
        disagree <= 1,
        "{name}: {disagree} verdicts not the dense tracking's"
    );
    (planned, refused)
}

#[test]
fn near_singular_lwa_starts_plan_continuously_or_not_at_all() {
    let (planned, _) = near_singular_starts("lwa", 17);
    // Before the planner tracked such starts out of their singularity, none planned.
    assert!(planned >= 2, "{planned} planned");
}

#[test]
fn near_singular_iiwa14_starts_plan_continuously_or_not_at_all() {
    let (planned, _) = near_singular_starts("iiwa14", 18);
    // Before, 2 of 10 planned.
    assert!(planned >= 5, "{planned} planned");
}

/// The user's line from q2 = 1e-4: in its configuration the branch of its joints runs into the
/// shoulder singularity (the line moves the elbow toward the base axis, and the arm angle that
/// keeps q1 and q3 still takes q2 to 0 within 6e-4 of s), where q1 and q3 must turn by about pi
/// at once. The dense tracking finds no continuation, and the planner refuses it.
#[test]
fn the_users_line_runs_into_the_shoulder_singularity() {
    let robot = SrsRobot::LWA;
    let q = [0.3, 1e-4, -0.2, 1.2, 0.4, 0.9, 0.1];
    let (continues, smallest) = dense_continuation(&robot, q, tool_down(), 1e-5);
    assert!(!continues);
    assert!(smallest < 1e-5, "q2 came down to {smallest:e} only");
    for n in [10, 100, 1000] {
        let result = plan(&robot, &line(&robot, q, tool_down(), n));
        assert!(!verdict(&format!("{n} waypoints"), &result));
    }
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
