//! The line planner's fuzz (issue 23, "Tests", the line part): seeded random lines on the LWA
//! and the iiwa14, each planned with the continuous strategy and checked against a reference
//! search written apart from the planner. The reference is a dense (s, arm angle) grid per
//! configuration, flood-filled from s = 0 through cells whose joints are inside the limits and
//! whose neighbours' joints differ by little (no joint jumps), with the arm angle moving at a
//! bounded rate: where it reaches s = 1 a continuous path exists, and a refusal is false. Every
//! plan must also be free of jumps: doubling its waypoints halves its largest step.
//!
//! The reference is conservative (it does not follow the arm angle's reference through a turn
//! over the base axis, and keeps a margin from the limits), so a plan where it finds no path is
//! not an error; a refusal where it finds one is.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use swivel::kinematics::{
    ArmAngleIk, Configuration, JointLimits, Joints, Pose, SrsRobot, flange_pose, model,
};
use swivel::planning::{LinePath, LineRequest, LineTiming, Plan, PlanError, TimeLaw, plan_line};

use crate::common::SplitMix as Rng;

/// Rows of the reference grid along the line (s = 0, 1/ROWS, ..., 1).
const ROWS: usize = 200;
/// Cells of the reference grid around the circle of arm angles (0.5 deg).
const CELLS: usize = 720;
/// How many cells the arm angle may move from one row to the next (3 deg per 1/200 of the
/// line: 600 deg over the whole line, far more than any plan turns it).
const REACH: usize = 6;
/// The largest joint step (rad) between joined cells: more is a jump (a pass through +-pi or
/// through a singularity), not motion resolved by the grid.
const JOINED: f64 = 0.2;
/// How far inside its limits (rad) every joint of a reference cell is: the planner keeps a
/// guard from the limits, and a path that only grazes them is not one to hold it to.
const INSIDE: f64 = 0.01;

fn inside(limits: &JointLimits, q: &Joints) -> bool {
    (0..7).all(|j| q[j] >= limits.lower[j] + INSIDE && q[j] <= limits.upper[j] - INSIDE)
}

/// Whether the reference search finds a continuous path along the line from `start` to
/// `goal` in some configuration, and in which (indices of `Configuration::ALL`).
fn reference(robot: &SrsRobot, start: &Pose, goal: &Pose) -> Vec<usize> {
    let path = LinePath::new(*start, *goal);
    let limits = robot.limits();
    let mut rows: Vec<Vec<[Joints; 8]>> = Vec::with_capacity(ROWS + 1);
    for r in 0..=ROWS {
        let Ok(ik) = ArmAngleIk::new(robot, &path.pose(r as f64 / ROWS as f64)) else {
            return Vec::new();
        };
        rows.push(
            (0..CELLS)
                .map(|i| ik.solve_all(-PI + 2.0 * PI * (i as f64 + 0.5) / CELLS as f64))
                .collect(),
        );
    }
    let joined = |a: &Joints, b: &Joints| (0..7).all(|j| (a[j] - b[j]).abs() <= JOINED);
    (0..8)
        .filter(|&cfg| {
            let mut reach: Vec<bool> = rows[0].iter().map(|q| inside(limits, &q[cfg])).collect();
            for r in 1..=ROWS {
                let (before, here) = (&rows[r - 1], &rows[r]);
                let next: Vec<bool> = (0..CELLS)
                    .map(|i| {
                        inside(limits, &here[i][cfg])
                            && (0..=2 * REACH).any(|d| {
                                let k = (i + CELLS + d - REACH) % CELLS;
                                reach[k] && joined(&before[k][cfg], &here[i][cfg])
                            })
                    })
                    .collect();
                if !next.iter().any(|&b| b) {
                    return false;
                }
                reach = next;
            }
            true
        })
        .collect()
}

/// A random line: the flange poses of two random joint vectors inside the limits, the second
/// either anywhere (a long line, as the issue's examples) or near the first.
fn random_line(robot: &SrsRobot, rng: &mut Rng, near: bool) -> (Joints, Joints) {
    let limits = robot.limits();
    let mut a = [0.0; 7];
    let mut b = [0.0; 7];
    for j in 0..7 {
        let (lo, hi) = (limits.lower[j].max(-PI), limits.upper[j].min(PI));
        a[j] = rng.uniform(lo, hi);
        b[j] = if near {
            (a[j] + rng.uniform(-0.6, 0.6)).clamp(lo, hi)
        } else {
            rng.uniform(lo, hi)
        };
    }
    (a, b)
}

fn request(start: Pose, goal: Pose, waypoints: usize) -> LineRequest {
    let mut req = LineRequest::new(start, goal);
    req.waypoints = waypoints;
    req.timing = LineTiming::Law(TimeLaw::Linear);
    req
}

fn largest_step(plan: &Plan) -> f64 {
    plan.waypoints
        .windows(2)
        .flat_map(|w| (0..7).map(move |j| (w[1].joints[j] - w[0].joints[j]).abs()))
        .fold(0.0, f64::max)
}

/// What the fuzz found.
#[derive(Default, Debug)]
struct Findings {
    lines: usize,
    reference_paths: usize,
    planned: usize,
    false_refusals: Vec<String>,
    jumps: Vec<String>,
    /// Lines that plan at 100 waypoints and are refused at 200 in the same configuration
    /// (issue 23 point 4: the answer must not depend on the waypoints).
    resolution: Vec<String>,
}

fn fuzz(robot: &SrsRobot, name: &str, seed: u64, count: usize) -> Findings {
    let mut rng = Rng(seed);
    let mut found = Findings::default();
    let cancel = AtomicBool::new(false);
    for n in 0..count {
        let (a, b) = random_line(robot, &mut rng, n % 2 == 1);
        let (start, goal) = (flange_pose(robot, &a), flange_pose(robot, &b));
        found.lines += 1;
        let paths = reference(robot, &start, &goal);
        if !paths.is_empty() {
            found.reference_paths += 1;
        }
        match plan_line(robot, &request(start, goal, 100), &cancel) {
            Ok(plan) => {
                found.planned += 1;
                // The doubling test in the plan's own configuration (another may be chosen at
                // 200 waypoints: that is a question of point 4, not a jump).
                let mut twice = request(start, goal, 200);
                twice.configuration = Some(plan.configuration);
                let doubled = match plan_line(robot, &twice, &cancel) {
                    Ok(doubled) => doubled,
                    Err(e) => {
                        found.resolution.push(format!(
                            "{name} line {n} {a:?} -> {b:?}: plans at 100 waypoints in {}, refused at 200 ({e})",
                            plan.configuration
                        ));
                        continue;
                    }
                };
                let (s100, s200) = (largest_step(&plan), largest_step(&doubled));
                // A continuous path's steps halve when the waypoints double, or shrink by 0.71
                // where a band opens from nothing and the arm angle grows as a square root.
                // Where a wrist or elbow near its singularity moves fast over a short stretch
                // at an end, 100 waypoints do not resolve it yet and the steps shrink by 0.8
                // at first: doubled on to 1600 waypoints, they shrink to a third at least (a square
                // root's to a quarter).
                // A jump's steps keep their size however many waypoints.
                if s200 > 0.72 * s100 + 2e-3 {
                    let mut finer = s200;
                    let mut waypoints = 200;
                    while waypoints < 1600 {
                        waypoints *= 2;
                        let mut req = request(start, goal, waypoints);
                        req.configuration = Some(plan.configuration);
                        match plan_line(robot, &req, &cancel) {
                            Ok(p) => finer = largest_step(&p),
                            Err(e) => {
                                found.resolution.push(format!(
                                    "{name} line {n} {a:?} -> {b:?}: plans at 100 waypoints in {}, refused at {waypoints} ({e})",
                                    plan.configuration
                                ));
                                break;
                            }
                        }
                    }
                    if finer > 0.35 * s100 + 2e-3 {
                        found.jumps.push(format!(
                            "{name} line {n} {a:?} -> {b:?}: largest step {s100:.4} at 100 waypoints, {s200:.4} at 200, {finer:.4} at {waypoints}"
                        ));
                    }
                }
            }
            Err(e) if !paths.is_empty() => found.false_refusals.push(format!(
                "{name} line {n} {a:?} -> {b:?}: refused ({}: {e}) though the reference finds a path in configurations {paths:?}",
                e.code()
            )),
            Err(PlanError::Cancelled) => unreachable!("nothing cancels"),
            Err(_) => {}
        }
    }
    found
}

fn report(found: &Findings) {
    eprintln!(
        "{} lines, {} with a reference path, {} planned, {} false refusals, {} jumps, {} refused at 200 waypoints",
        found.lines,
        found.reference_paths,
        found.planned,
        found.false_refusals.len(),
        found.jumps.len(),
        found.resolution.len()
    );
    for line in found
        .false_refusals
        .iter()
        .chain(&found.jumps)
        .chain(&found.resolution)
    {
        eprintln!("  {line}");
    }
}

fn iiwa14() -> SrsRobot {
    *model("iiwa14").expect("the iiwa14 model").robot().model()
}

/// 100 lines on each arm, half long, half short: no refusal where the reference finds a path
/// (issue 23 point 1), no plan that jumps, and no answer that depends on the waypoints.
#[test]
fn random_lines_plan_where_a_continuous_path_exists() {
    let mut all = Findings::default();
    for (robot, name, seed) in [
        (SrsRobot::LWA, "lwa", 0x23_0001),
        (iiwa14(), "iiwa14", 0x23_0002),
    ] {
        let found = fuzz(&robot, name, seed, 100);
        report(&found);
        all.lines += found.lines;
        all.reference_paths += found.reference_paths;
        all.planned += found.planned;
        all.false_refusals.extend(found.false_refusals);
        all.jumps.extend(found.jumps);
        all.resolution.extend(found.resolution);
    }
    // The fuzz means something only if the reference finds paths on many of the lines.
    assert!(
        all.reference_paths >= all.lines / 4,
        "the reference finds paths on only {} of {} lines",
        all.reference_paths,
        all.lines
    );
    assert!(all.jumps.is_empty(), "plans that jump: {:#?}", all.jumps);
    assert!(
        all.resolution.is_empty(),
        "answers that depend on the waypoints: {:#?}",
        all.resolution
    );
    assert!(
        all.false_refusals.is_empty(),
        "{} false refusals: {:#?}",
        all.false_refusals.len(),
        all.false_refusals
    );
}

/// The same on 300 more lines per arm (other seeds). `.ci/run` includes the ignored tests, so
/// this runs in CI too (about two minutes); ignored so that a plain `cargo test` stays quick.
#[test]
#[ignore = "two minutes: the larger count of the fuzz"]
fn many_random_lines() {
    let (mut false_refusals, mut resolution) = (Vec::new(), 0);
    for (robot, name, seed) in [
        (SrsRobot::LWA, "lwa", 0x23_1001),
        (iiwa14(), "iiwa14", 0x23_1002),
    ] {
        let found = fuzz(&robot, name, seed, 300);
        report(&found);
        assert!(
            found.jumps.is_empty(),
            "plans that jump: {:#?}",
            found.jumps
        );
        false_refusals.extend(found.false_refusals);
        resolution += found.resolution.len();
    }
    assert!(
        false_refusals.is_empty(),
        "{} false refusals: {false_refusals:#?}",
        false_refusals.len()
    );
    assert_eq!(
        resolution, 0,
        "{resolution} lines refused at 200 waypoints that plan at 100"
    );
}

/// The issue's two example lines on the LWA (start and goal the flange poses of these joints,
/// 100 waypoints, linear law): the reference finds continuous paths in four configurations of
/// each; the planner plans both, in a configuration the reference has a path in, and the plan
/// is continuous (its steps shrink as the waypoints double).
#[test]
#[allow(clippy::approx_constant)] // the issue's joints, not log10(e)
fn the_issues_example_lines_plan() {
    let cancel = AtomicBool::new(false);
    let robot = SrsRobot::LWA;
    for (a, b) in [
        (
            [-2.6194, -0.15, -2.1279, 1.1628, -2.4688, -0.3294, -2.5455],
            [-0.1766, 1.6603, 1.694, -0.1129, 2.646, -0.0595, -1.4335],
        ),
        (
            [1.6011, 0.5291, 0.4343, 0.0608, 0.1554, 0.4219, 2.8615],
            [-2.9389, 1.5076, 2.6569, 1.0183, 2.4778, -0.3629, 1.1859],
        ),
    ] {
        let (start, goal) = (flange_pose(&robot, &a), flange_pose(&robot, &b));
        let paths = reference(&robot, &start, &goal);
        assert_eq!(
            paths.len(),
            4,
            "{a:?} -> {b:?}: the reference's configurations {paths:?}"
        );
        let plan = plan_line(&robot, &request(start, goal, 100), &cancel)
            .unwrap_or_else(|e| panic!("{a:?} -> {b:?} refused: {e}"));
        let index = Configuration::ALL
            .iter()
            .position(|&c| c == plan.configuration)
            .expect("a configuration");
        assert!(
            paths.contains(&index),
            "{a:?} -> {b:?} planned in {}, where the reference finds no path",
            plan.configuration
        );
        let mut steps = Vec::new();
        for waypoints in [100, 200, 400, 800, 1600] {
            let mut req = request(start, goal, waypoints);
            req.configuration = Some(plan.configuration);
            let plan = plan_line(&robot, &req, &cancel).expect("plans at every resolution");
            steps.push(largest_step(&plan));
        }
        assert!(
            steps.windows(2).all(|w| w[1] < 0.9 * w[0]) && steps[4] < 0.35 * steps[0],
            "{a:?} -> {b:?}: largest steps at 100..1600 waypoints {steps:?}"
        );
    }
}

/// Whether a line plans does not depend on how coarsely it is sampled (issue 23 point 4): the
/// iiwa14 from [0, 30, 0, -60, 0, 45, 0] deg to the joints [0.3, 0.6, 0, -1.0, 0, 0.8, 0.2]
/// plans with 2 to 6 waypoints as with 101, and the coarse plans' waypoints are the fine
/// plan's samples at the same path parameters.
#[test]
fn whether_a_line_plans_does_not_depend_on_its_waypoints() {
    let robot = iiwa14();
    let cancel = AtomicBool::new(false);
    let start = [0.0f64, 30.0, 0.0, -60.0, 0.0, 45.0, 0.0].map(f64::to_radians);
    let goal = [0.3, 0.6, 0.0, -1.0, 0.0, 0.8, 0.2];
    let at = |waypoints: usize| {
        let mut req = LineRequest::new(flange_pose(&robot, &start), flange_pose(&robot, &goal))
            .from_start_joints(&robot, start)
            .to_goal_joints(&robot, goal);
        req.waypoints = waypoints;
        plan_line(&robot, &req, &cancel)
            .unwrap_or_else(|e| panic!("refused with {waypoints} waypoints: {e}"))
    };
    let fine = at(101);
    for waypoints in 2..=6 {
        let plan = at(waypoints);
        let mut compared = 0;
        for w in &plan.waypoints {
            // The fine plan's waypoint at the same time (so the same s), where there is one.
            let Some(f) = fine.waypoints.iter().find(|f| (f.s - w.s).abs() < 1e-12) else {
                continue;
            };
            compared += 1;
            let off = (0..7)
                .map(|j| (w.joints[j] - f.joints[j]).abs())
                .fold(0.0, f64::max);
            assert!(
                off < 1e-9,
                "{waypoints} waypoints: the joints at s = {} differ from the fine plan's by {off:e}",
                w.s
            );
        }
        // Both ends, and the middle of an odd count (s = 0.5 at 3 and 5 waypoints).
        assert!(
            compared >= 2 + waypoints % 2,
            "{waypoints} waypoints: {compared} compared"
        );
    }
}
