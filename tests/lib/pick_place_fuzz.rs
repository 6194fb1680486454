//! The sequence planner's pick-and-place fuzz (issue 23, "Tests", the pick-and-place part):
//! seeded random pick and places (PTP above a pick point, LIN down, LIN up, PTP above a place
//! point, LIN down; tool pointing down) on the iiwa14 and the LWA, each without elbow
//! constraints, with a half-space the elbow stays in and with a ball the elbow and both links
//! keep clear of, checked against a reference search written apart from the planner.
//!
//! The reference works on a dense grid of arm angles (every configuration) at poses every
//! ROW along each LIN, with the joints from the closed-form inverse kinematics and the elbow
//! and links from the forward kinematics, the constraints measured by its own geometry. A
//! cell is admissible when its joints are INSIDE the limits and the arm CLEAR of the
//! constraint; cells of neighbouring rows are joined when the arm angle moves by at most REACH
//! cells and no joint by more than JOINED. A PTP is a way on when its goal cell is joined by
//! admissible cells all the way down its LIN (the LIN back up is that path reversed), and, with
//! a constraint, its straight joint-space path from where the arm is (the planner's PTP under a
//! jerk limit) keeps clear of it, checked with a step no longer than the clearance allows.
//!
//! A PTP's choice is the planner's per PTP (issue 23 point 2: the segments after it up to the
//! next PTP), so the second PTP is judged from where the plan is when it starts. Asserted: no
//! refusal where the reference finds a way; every stop keeps `stop_margin` (1 deg from every
//! joint limit, 1 cm beyond every constraint's surface and clearance) where the reference finds
//! such a stop on the way, and warns where it does not keep it; the arm on the right side of its
//! constraint at every sample.
//!
//! The reference is conservative (coarser than the planner, a margin from every boundary, no
//! joint through +-pi), so a plan where it finds no way is not an error.

use std::f64::consts::{PI, TAU};
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{
    Configuration, ElbowConstraint, ElbowConstraints, JointLimits, Joints, Parts, Pose, Robot,
    SrsRobot, model,
};
use swivel::planning::{
    ArmAngleStrategy, RateLimits, Segment, SequenceError, SequencePlan, SequenceRequest,
    StopMargin, Target, plan_sequence,
};

use crate::common::SplitMix as Rng;

/// Cells of the reference grid around the circle of arm angles (1 deg).
const CELLS: usize = 360;
/// Distance between the reference's rows along a LIN (m).
const ROW: f64 = 0.005;
/// How many cells the arm angle may move from one row to the next (3 deg per 5 mm).
const REACH: usize = 3;
/// The largest joint step (rad) between joined cells: more is a jump, not motion.
const JOINED: f64 = 0.2;
/// How far inside its limits (rad) every joint of an admissible cell is.
const INSIDE: f64 = 0.01;
/// How far beyond the constraint's surface (clearance included, m) an admissible arm is.
const CLEAR: f64 = 0.001;
/// What the reference adds to the stop margin before it holds a stop to it (rad, m): a stop
/// the reference finds only on the margin's edge is not one to hold the planner to.
const SPARE: (f64, f64) = (0.002, 0.002);
/// How far a LIN goes down (m).
const LIFT: f64 = 0.15;
/// How far (m) a sample's arm may be on the wrong side of its constraint's surface: the
/// sequence's samples interpolate its grid, a micrometre off the planned joints.
const SIDE: f64 = 1e-6;

/// An elbow constraint of the fuzz, measured by the reference's own geometry.
#[derive(Debug, Clone, Copy)]
enum Obstacle {
    None,
    /// The elbow stays where normal . x >= offset.
    Plane {
        normal: Vector3<f64>,
        offset: f64,
    },
    /// The elbow and both links stay `clearance` outside the ball.
    Ball {
        center: Vector3<f64>,
        radius: f64,
        clearance: f64,
    },
}

/// The distance from `p` to the segment from `a` to `b`.
fn to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let v = b - a;
    let t = ((p - a).dot(&v) / v.norm_squared()).clamp(0.0, 1.0);
    (p - (a + v * t)).norm()
}

impl Obstacle {
    /// How far (m) the arm at the robot's joints `q` is beyond the constraint's surface, its
    /// clearance included (negative inside).
    fn clearance(&self, robot: &Robot, q: &Joints) -> f64 {
        if let Obstacle::None = self {
            return f64::INFINITY;
        }
        let p = robot.arm_state(q).points;
        match *self {
            Obstacle::None => f64::INFINITY,
            Obstacle::Plane { normal, offset } => normal.dot(&p.elbow) - offset,
            Obstacle::Ball {
                center,
                radius,
                clearance,
            } => {
                to_segment(&center, &p.shoulder, &p.elbow)
                    .min(to_segment(&center, &p.elbow, &p.wrist))
                    - radius
                    - clearance
            }
        }
    }

    /// The request's constraints.
    fn constraints(&self) -> ElbowConstraints {
        let items = match *self {
            Obstacle::None => vec![],
            Obstacle::Plane { normal, offset } => vec![ElbowConstraint::HalfSpace {
                normal,
                offset,
                parts: Parts::ELBOW,
                clearance: 0.0,
            }],
            Obstacle::Ball {
                center,
                radius,
                clearance,
            } => vec![ElbowConstraint::Sphere {
                center,
                radius,
                parts: Parts::LINKS,
                clearance,
            }],
        };
        ElbowConstraints::new(items).expect("valid constraints")
    }
}

/// How far `q` is inside `limits` (rad): its nearest joint's distance (minus infinity for
/// joints that are not numbers).
fn joint_margin(limits: &JointLimits, q: &Joints) -> f64 {
    if q.iter().any(|v| !v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    (0..7)
        .map(|j| (q[j] - limits.lower[j]).min(limits.upper[j] - q[j]))
        .fold(f64::INFINITY, f64::min)
}

/// One row of the reference grid: at each arm angle cell, each configuration's joints
/// (`Configuration::ALL` order), whether they are admissible, and whether they keep the stop
/// margin (with SPARE).
struct Row {
    q: Vec<[Joints; 8]>,
    ok: Vec<[bool; 8]>,
    keeps: Vec<[bool; 8]>,
}

fn row(robot: &Robot, pose: &Pose, obstacle: &Obstacle, margin: &StopMargin) -> Option<Row> {
    let ik = robot.ik(pose).ok()?;
    let limits = robot.limits();
    let (mut q, mut ok, mut keeps) = (
        Vec::with_capacity(CELLS),
        Vec::with_capacity(CELLS),
        Vec::with_capacity(CELLS),
    );
    for i in 0..CELLS {
        let psi = -PI + TAU * (i as f64 + 0.5) / CELLS as f64;
        let (mut qs, mut oks, mut ks) = ([[0.0; 7]; 8], [false; 8], [false; 8]);
        for (k, &c) in Configuration::ALL.iter().enumerate() {
            qs[k] = robot.solve(&ik, psi, c);
            let inside = joint_margin(limits, &qs[k]);
            if inside < INSIDE {
                continue;
            }
            let clear = obstacle.clearance(robot, &qs[k]);
            oks[k] = clear >= CLEAR;
            ks[k] = inside >= margin.joints + SPARE.0 && clear >= margin.constraints + SPARE.1;
        }
        q.push(qs);
        ok.push(oks);
        keeps.push(ks);
    }
    Some(Row { q, ok, keeps })
}

/// The reference's rows along the LIN from `a` to `b` (tool orientation `rotation`), `a`'s
/// first; None where a pose of it is out of reach.
fn line_rows(
    robot: &Robot,
    rotation: &Matrix3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    obstacle: &Obstacle,
    margin: &StopMargin,
) -> Option<Vec<Row>> {
    let n = ((b - a).norm() / ROW).ceil().max(1.0) as usize;
    (0..=n)
        .map(|r| {
            let p = a + (b - a) * (r as f64 / n as f64);
            row(robot, &Pose::new(*rotation, p), obstacle, margin)
        })
        .collect()
}

fn joined(a: &Joints, b: &Joints) -> bool {
    (0..7).all(|j| (a[j] - b[j]).abs() <= JOINED)
}

/// The cells of the last of `rows` that configuration `c` reaches from the cells `seed` of
/// the first through admissible joined cells.
fn flood(rows: &[&Row], c: usize, seed: Vec<bool>) -> Vec<bool> {
    let mut reach: Vec<bool> = (0..CELLS).map(|i| seed[i] && rows[0].ok[i][c]).collect();
    for r in 1..rows.len() {
        let (before, here) = (rows[r - 1], rows[r]);
        reach = (0..CELLS)
            .map(|i| {
                here.ok[i][c]
                    && (0..=2 * REACH).any(|d| {
                        let k = (i + CELLS + d - REACH) % CELLS;
                        reach[k] && joined(&before.q[k][c], &here.q[i][c])
                    })
            })
            .collect();
        if !reach.iter().any(|&b| b) {
            break;
        }
    }
    reach
}

/// The cells of `row` in configuration `c` joined to the joints `q` (where the arm is).
fn cells_at(row: &Row, c: usize, q: &Joints) -> Vec<bool> {
    (0..CELLS).map(|i| joined(&row.q[i][c], q)).collect()
}

/// Each joint of `goal` turned by a whole turn where that keeps it within the limits and brings
/// it nearer `from`: the goal a PTP goes to.
fn turned(limits: &JointLimits, from: &Joints, goal: &Joints) -> Joints {
    std::array::from_fn(|j| {
        [goal[j] - TAU, goal[j], goal[j] + TAU]
            .into_iter()
            .filter(|&v| v >= limits.lower[j] && v <= limits.upper[j])
            .min_by(|a, b| (a - from[j]).abs().total_cmp(&(b - from[j]).abs()))
            .unwrap_or(goal[j])
    })
}

/// Whether the straight joint-space path from `from` to `to` keeps the arm CLEAR of the
/// obstacle. `lever` (m/rad) bounds how far the elbow and the wrist move per radian of the
/// largest joint's turn, so a point with clearance h is followed by none inside within h/lever.
fn ptp_clear(robot: &Robot, from: &Joints, to: &Joints, obstacle: &Obstacle, lever: f64) -> bool {
    let span = (0..7).map(|j| (to[j] - from[j]).abs()).fold(0.0, f64::max);
    let mut u = 0.0;
    loop {
        let q: Joints = std::array::from_fn(|j| from[j] + u * (to[j] - from[j]));
        let h = obstacle.clearance(robot, &q);
        if h < CLEAR {
            return false;
        }
        if u >= 1.0 {
            return true;
        }
        u = (u + ((h - CLEAR) / lever).max(1e-4) / span.max(1e-12)).min(1.0);
    }
}

/// What the reference finds for a PTP to the top of a LIN (`rows`, top first) from `from`.
struct Way {
    /// Per configuration, the cells at the top from which the LIN goes down all the way.
    on: Vec<Vec<bool>>,
    /// Whether one of them is a PTP's goal whose path from `from` keeps clear of the obstacle.
    found: bool,
}

fn way(robot: &Robot, from: &Joints, rows: &[Row], obstacle: &Obstacle, lever: f64) -> Way {
    let back: Vec<&Row> = rows.iter().rev().collect();
    let on: Vec<Vec<bool>> = (0..8).map(|c| flood(&back, c, vec![true; CELLS])).collect();
    let limits = robot.limits();
    let on_ref = &on;
    let mut goals: Vec<(f64, Joints)> = (0..8)
        .flat_map(|c| {
            (0..CELLS)
                .filter(move |&i| on_ref[c][i])
                .map(move |i| (c, i))
        })
        .map(|(c, i)| {
            let goal = turned(limits, from, &rows[0].q[i][c]);
            let d = (0..7).map(|j| (goal[j] - from[j]).powi(2)).sum::<f64>();
            (d, goal)
        })
        .collect();
    goals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let found = match obstacle {
        Obstacle::None => !goals.is_empty(),
        _ => goals
            .iter()
            .any(|(_, goal)| ptp_clear(robot, from, goal, obstacle, lever)),
    };
    Way { on, found }
}

/// A pick and place: the start, the pick and place points (TCP positions at the bottom of
/// their LINs) and the tool's orientation at each.
struct Task {
    start: Joints,
    pick: (Vector3<f64>, Matrix3<f64>),
    place: (Vector3<f64>, Matrix3<f64>),
}

fn up(p: &Vector3<f64>) -> Vector3<f64> {
    p + Vector3::new(0.0, 0.0, LIFT)
}

/// The tool pointing down, turned by `yaw` about the vertical.
fn down(yaw: f64) -> Matrix3<f64> {
    let (s, c) = yaw.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
        * Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
}

fn random_point(rng: &mut Rng) -> (Vector3<f64>, Matrix3<f64>) {
    let (r, azimuth, z) = (
        rng.uniform(0.42, 0.65),
        rng.uniform(-2.2, 2.2),
        rng.uniform(0.0, 0.25),
    );
    (
        Vector3::new(r * azimuth.cos(), r * azimuth.sin(), z),
        down(rng.uniform(-PI / 2.0, PI / 2.0)),
    )
}

/// A random obstacle of `kind` (1 a plane, 2 a ball) that the start keeps clear of by 2 cm:
/// a plane 2 to 25 cm beyond the start's elbow (vertical, or a floor under it), or a ball of
/// 4 to 8 cm with 2 cm clearance near the elbow of a random arm angle above the pick or the
/// place point.
fn random_obstacle(robot: &Robot, rng: &mut Rng, task: &Task, kind: usize) -> Obstacle {
    let elbow = robot.arm_state(&task.start).points.elbow;
    for _ in 0..100 {
        let o = if kind == 1 {
            let normal = if rng.uniform(0.0, 3.0) < 1.0 {
                Vector3::z()
            } else {
                let a = rng.uniform(-PI, PI);
                Vector3::new(a.cos(), a.sin(), 0.0)
            };
            Obstacle::Plane {
                normal,
                offset: normal.dot(&elbow) - rng.uniform(0.02, 0.25),
            }
        } else {
            let (p, rotation) = if rng.uniform(0.0, 1.0) < 0.5 {
                &task.pick
            } else {
                &task.place
            };
            let Ok(ik) = robot.ik(&Pose::new(*rotation, up(p))) else {
                continue;
            };
            let c = Configuration::ALL[(rng.next() % 8) as usize];
            let q = robot.solve(&ik, rng.uniform(-PI, PI), c);
            let offset = Vector3::new(
                rng.uniform(-0.05, 0.05),
                rng.uniform(-0.05, 0.05),
                rng.uniform(-0.05, 0.05),
            );
            Obstacle::Ball {
                center: robot.arm_state(&q).points.elbow + offset,
                radius: rng.uniform(0.04, 0.08),
                clearance: 0.02,
            }
        };
        if o.clearance(robot, &task.start) >= 0.02 {
            return o;
        }
    }
    Obstacle::None
}

fn request(task: &Task, obstacle: &Obstacle, segments: usize) -> SequenceRequest {
    let at = |p: &Vector3<f64>, r: &Matrix3<f64>| Target::Pose(Pose::new(*r, *p));
    let ptp = |p: &Vector3<f64>, r: &Matrix3<f64>| Segment::Ptp {
        goal: at(p, r),
        configuration: None,
    };
    let lin = |p: &Vector3<f64>, r: &Matrix3<f64>| Segment::Lin {
        goal: at(p, r),
        blend_radius: None,
    };
    let ((a, ra), (b, rb)) = (&task.pick, &task.place);
    let mut all = vec![
        ptp(&up(a), ra),
        lin(a, ra),
        lin(&up(a), ra),
        ptp(&up(b), rb),
        lin(b, rb),
    ];
    all.truncate(segments);
    SequenceRequest {
        start: Target::Joints(task.start),
        segments: all,
        limits: RateLimits {
            velocity: [1.0; 7],
            acceleration: [3.0; 7],
        },
        // Under a jerk limit a PTP moves on the straight line of joint space, the reference's
        // PTP; without a constraint its path does not matter, and the default is kept.
        jerk: match obstacle {
            Obstacle::None => None,
            _ => Some([20.0; 7]),
        },
        cartesian: Default::default(),
        sample_time: 0.01,
        elbow_constraints: obstacle.constraints(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: StopMargin::default(),
    }
}

/// What the fuzz found.
#[derive(Default, Debug)]
struct Findings {
    plans: usize,
    reference_ways: usize,
    planned: usize,
    false_refusals: Vec<String>,
    /// Stops short of the margin where the reference finds a stop that keeps it.
    short_stops: Vec<String>,
    /// Stops short of the margin without a warning.
    unwarned: Vec<String>,
    /// Samples on the wrong side of the constraint.
    wrong_side: Vec<String>,
    stops_judged: usize,
}

/// The joints where `plan`'s segment `k` stops.
fn stop(plan: &SequencePlan, k: usize) -> Joints {
    plan.waypoints[plan.segments[k].last_waypoint]
        .waypoint
        .joints
}

fn index_of(c: Configuration) -> usize {
    Configuration::ALL
        .iter()
        .position(|&x| x == c)
        .expect("a configuration")
}

/// Judge one pick and place with one obstacle.
fn judge(robot: &Robot, task: &Task, obstacle: &Obstacle, what: &str, found: &mut Findings) {
    let cancel = AtomicBool::new(false);
    let margin = StopMargin::default();
    let points = robot.arm_state(&task.start).points;
    let (upper, fore) = (
        (points.elbow - points.shoulder).norm(),
        (points.wrist - points.elbow).norm(),
    );
    // Axes 1 to 3 pass through the shoulder, axis 4 through the elbow.
    let lever = 3.0 * (upper + fore) + fore;
    let rows =
        |(p, r): &(Vector3<f64>, Matrix3<f64>)| line_rows(robot, r, &up(p), p, obstacle, &margin);
    let (pick, place) = (rows(&task.pick), rows(&task.place));
    found.plans += 1;
    let plan = plan_sequence(robot, &request(task, obstacle, 5), &cancel);
    // The reference for the first PTP from the start; for the second from where the plan is
    // when it starts (the first three segments' plan, whole or alone).
    let first = pick
        .as_ref()
        .map(|rows| way(robot, &task.start, rows, obstacle, lever));
    let before_second = match &plan {
        Ok(plan) => Some(stop(plan, 2)),
        Err(_) => plan_sequence(robot, &request(task, obstacle, 3), &cancel)
            .ok()
            .map(|p| stop(&p, 2)),
    };
    let second = match (&place, before_second) {
        (Some(rows), Some(from)) => Some(way(robot, &from, rows, obstacle, lever)),
        _ => None,
    };
    let first_found = first.as_ref().is_some_and(|w| w.found);
    let second_found = second.as_ref().is_some_and(|w| w.found);
    let ways = first_found && (before_second.is_none() || second_found);
    if first_found && second_found {
        found.reference_ways += 1;
    }
    let plan = match plan {
        Ok(plan) => plan,
        Err(SequenceError::Cancelled) => unreachable!("nothing cancels"),
        Err(e) => {
            let segment = match e.cause() {
                SequenceError::Segment { segment, .. }
                | SequenceError::GoalUnreachable { segment, .. }
                | SequenceError::PtpBlocked { segment, .. } => Some(*segment),
                _ => None,
            };
            // A refusal in the first three segments is judged by the first PTP's reference,
            // in the last two by the second's.
            let false_refusal = match segment {
                Some(s) if s <= 2 => first_found,
                Some(_) => second_found,
                None => ways,
            };
            if false_refusal {
                found.false_refusals.push(format!(
                    "{what}: refused ({}: {e}) though the reference finds a way",
                    e.code()
                ));
            }
            return;
        }
    };
    found.planned += 1;

    // The arm on the right side of its constraint at every sample.
    if !matches!(obstacle, Obstacle::None) {
        if let Some((k, h)) = plan
            .waypoints
            .iter()
            .map(|w| {
                (
                    w.waypoint.index,
                    obstacle.clearance(robot, &w.waypoint.joints),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, h)| h < -SIDE)
        {
            found.wrong_side.push(format!(
                "{what}: sample {k} is {h:e} m inside the constraint"
            ));
        }
    }

    // Every stop: keeps the margin where the reference finds a stop that keeps it on the way,
    // and warns where it does not keep it.
    let (Some(first), Some(second), Some(pick), Some(place)) = (first, second, pick, place) else {
        return;
    };
    let warned = plan
        .warnings
        .iter()
        .any(|w| w.contains("stop margin") || w.contains("stop_margin"));
    let limits = robot.limits();
    for k in 0..5 {
        let q = stop(&plan, k);
        let c = index_of(plan.segments[k].configuration);
        let kept = joint_margin(limits, &q) >= margin.joints - 1e-9
            && obstacle.clearance(robot, &q) >= margin.constraints - 1e-9;
        let allowed = match k {
            // A PTP's goal: a cell on the way that keeps the margin.
            0 | 3 => {
                let (way, rows) = if k == 0 {
                    (&first, &pick)
                } else {
                    (&second, &place)
                };
                (0..CELLS).any(|i| way.on[c][i] && rows[0].keeps[i][c])
            }
            // A LIN's goal: a cell that keeps it, reached from where the LIN starts.
            _ => {
                let rows: Vec<&Row> = match k {
                    1 => pick.iter().collect(),
                    2 => pick.iter().rev().collect(),
                    _ => place.iter().collect(),
                };
                let seed = cells_at(rows[0], c, &stop(&plan, k - 1));
                let end = flood(&rows, c, seed);
                let last = rows[rows.len() - 1];
                (0..CELLS).any(|i| end[i] && last.keeps[i][c])
            }
        };
        if allowed {
            found.stops_judged += 1;
        }
        if kept {
            continue;
        }
        let at = format!(
            "{what}: segment {k} stops {:.3} deg from a limit, {:.4} m beyond the constraint",
            joint_margin(limits, &q).to_degrees(),
            obstacle.clearance(robot, &q)
        );
        if allowed {
            found.short_stops.push(at.clone());
        }
        if !warned {
            found.unwarned.push(at);
        }
    }
}

fn iiwa14() -> Robot {
    model("iiwa14").expect("the iiwa14 model").robot()
}

/// `count` random pick and places on `robot` from `start`, each without a constraint, with a
/// plane and with a ball.
fn fuzz(robot: &Robot, name: &str, start: Joints, seed: u64, count: usize) -> Findings {
    let mut rng = Rng(seed);
    let mut found = Findings::default();
    for n in 0..count {
        let task = Task {
            start,
            pick: random_point(&mut rng),
            place: random_point(&mut rng),
        };
        for kind in 0..3 {
            let obstacle = match kind {
                0 => Obstacle::None,
                _ => random_obstacle(robot, &mut rng, &task, kind),
            };
            let what = format!(
                "{name} {n} pick {:?} place {:?} {obstacle:?}",
                task.pick.0.as_slice(),
                task.place.0.as_slice()
            );
            judge(robot, &task, &obstacle, &what, &mut found);
        }
    }
    found
}

fn report(name: &str, found: &Findings) {
    eprintln!(
        "{name}: {} plans, {} with a reference way, {} planned, {} false refusals, {} stops judged, {} short of the margin, {} unwarned, {} on the wrong side",
        found.plans,
        found.reference_ways,
        found.planned,
        found.false_refusals.len(),
        found.stops_judged,
        found.short_stops.len(),
        found.unwarned.len(),
        found.wrong_side.len()
    );
    for line in found
        .false_refusals
        .iter()
        .chain(&found.short_stops)
        .chain(&found.unwarned)
        .chain(&found.wrong_side)
    {
        eprintln!("  {line}");
    }
}

fn check(name: &str, found: &Findings) {
    report(name, found);
    assert!(
        found.reference_ways * 2 >= found.plans,
        "{name}: the reference finds a way on only {} of {} plans",
        found.reference_ways,
        found.plans
    );
    assert!(
        found.false_refusals.is_empty(),
        "{name}: {} false refusals: {:#?}",
        found.false_refusals.len(),
        found.false_refusals
    );
    assert!(
        found.short_stops.is_empty(),
        "{name}: stops short of the margin the reference keeps: {:#?}",
        found.short_stops
    );
    assert!(
        found.unwarned.is_empty(),
        "{name}: stops short of the margin without a warning: {:#?}",
        found.unwarned
    );
    assert!(
        found.wrong_side.is_empty(),
        "{name}: samples on the wrong side: {:#?}",
        found.wrong_side
    );
}

/// The iiwa14's start, [0, 30, 0, -60, 0, 45, 0] deg (the issue's).
fn iiwa_home() -> Joints {
    [0.0f64, 30.0, 0.0, -60.0, 0.0, 45.0, 0.0].map(f64::to_radians)
}

/// The LWA's start (the issue's).
const LWA_HOME: Joints = [0.0, 0.4, 0.0, 1.6, 0.0, 1.1, 0.0];

/// 25 random pick and places on each arm (50 in all), each planned without a constraint, with
/// a plane and with a ball: no refusal where the reference finds a way, every stop off its
/// boundaries where the reference finds it can be, the arm on the right side at every sample.
#[test]
fn random_pick_and_places_plan_and_stop_off_their_boundaries() {
    check(
        "iiwa14",
        &fuzz(&iiwa14(), "iiwa14", iiwa_home(), 0x23_5001, 25),
    );
    check(
        "lwa",
        &fuzz(&Robot::from(SrsRobot::LWA), "lwa", LWA_HOME, 0x23_5002, 25),
    );
}

/// The same on 100 more pick and places per arm (other seeds). `.ci/run` includes the ignored
/// tests, so this runs in CI too (about a minute); ignored so that a plain `cargo test` stays
/// quick.
#[test]
#[ignore = "a minute: the larger count of the fuzz"]
fn many_random_pick_and_places() {
    check(
        "iiwa14",
        &fuzz(&iiwa14(), "iiwa14", iiwa_home(), 0x23_6001, 100),
    );
    check(
        "lwa",
        &fuzz(&Robot::from(SrsRobot::LWA), "lwa", LWA_HOME, 0x23_6002, 100),
    );
}
