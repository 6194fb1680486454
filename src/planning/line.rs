//! The line planner: waypoints along a [`LinePath`] at the times of a [`TimeLaw`], one
//! configuration for the whole path, an arm angle per waypoint from the feasible band, and the
//! duration that respects the joint speed limits.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector3;

use super::band::{
    Arc, arc_contains, arcs, blocking_joints, guarded, lift, locate_closure, overlap, track,
};
use super::error::PlanError;
use super::path::LinePath;
use super::search::{KNOTS, KnotEval, SearchFailure, cell_angle, search};
use super::time_law::TimeLaw;
use crate::kinematics::{
    ArmAngleIk, Configuration, IntervalSet, J4, JointLimits, Joints, Pose, SrsRobot,
    feasible_intervals, flange_pose, max_margin_in, wrap_to_circle,
};

/// Largest number of waypoints of one plan.
pub const MAX_WAYPOINTS: usize = 100_000;
/// Knots of the exact fallback of the continuous strategy.
const FALLBACK_KNOTS: usize = 401;
/// Farthest (rad) a waypoint's interpolated arm angle may be moved into the band.
const MAX_NUDGE: f64 = 0.05;
/// How far inside the band (rad) a moved arm angle lands.
const NUDGE_INSET: f64 = 1e-9;
/// Relative slack on the stretched duration, so the speeds at it are within the limits after
/// rounding.
const DURATION_SLACK: f64 = 1e-12;

/// How the arm angle is chosen along the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmAngleStrategy {
    /// Smooth: a dynamic programme over a 1-deg grid of arm angles at 51 knots along the path,
    /// minimising elbow travel and arm-angle steps while paying for limit margins below 0.5 rad,
    /// then smoothed inside the band and checked exactly at every waypoint. `start` fixes the
    /// arm angle at the start.
    Continuous {
        /// The arm angle at s = 0, if fixed.
        start: Option<f64>,
    },
    /// psi = lo + f (hi - lo) of the band interval followed (eqs. 5.4 and 5.5 for f = 1/3, 2/3).
    Fraction(f64),
    /// At each waypoint the arm angle of largest limit margin in the band interval followed.
    MaxMargin,
    /// A constant arm angle.
    Fixed(f64),
}

/// What to do when joint speed limits need more time than asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DurationPolicy {
    /// Lengthen the duration to the smallest that respects the limits, with a warning.
    #[default]
    Stretch,
    /// Refuse the plan (`too_fast`).
    Strict,
}

/// Optional joint speed limits (rad/s, rad/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedLimits {
    /// Largest |dq/dt| per joint.
    pub velocity: Option<Joints>,
    /// Largest |d2q/dt2| per joint.
    pub acceleration: Option<Joints>,
}

/// A straight-line planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRequest {
    /// Start pose.
    pub start: Pose,
    /// Goal pose.
    pub goal: Pose,
    /// Number of waypoints, 2..=MAX_WAYPOINTS.
    pub waypoints: usize,
    /// s(t).
    pub time_law: TimeLaw,
    /// Duration (s), if given.
    pub duration: Option<f64>,
    /// What to do when it is too short.
    pub duration_policy: DurationPolicy,
    /// The configuration, or `None` to choose the best.
    pub configuration: Option<Configuration>,
    /// How to choose the arm angle.
    pub strategy: ArmAngleStrategy,
    /// Joint speed limits.
    pub speed: SpeedLimits,
    /// Whether each waypoint carries its feasible intervals.
    pub include_intervals: bool,
}

impl LineRequest {
    /// A request with the defaults: 100 waypoints, trapezoidal, continuous, any configuration.
    pub fn new(start: Pose, goal: Pose) -> Self {
        LineRequest {
            start,
            goal,
            waypoints: 100,
            time_law: TimeLaw::Trapezoidal,
            duration: None,
            duration_policy: DurationPolicy::Stretch,
            configuration: None,
            strategy: ArmAngleStrategy::Continuous { start: None },
            speed: SpeedLimits::default(),
            include_intervals: false,
        }
    }
}

/// One waypoint of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// 0-based index.
    pub index: usize,
    /// Time from the start (s).
    pub t: f64,
    /// Path parameter.
    pub s: f64,
    /// The planned flange pose.
    pub pose: Pose,
    /// The arm angle (rad, in [-pi, pi]).
    pub arm_angle: f64,
    /// The joints.
    pub joints: Joints,
    /// The elbow point (m).
    pub elbow: Vector3<f64>,
    /// The feasible arm angles of the plan's configuration here, if asked for.
    pub feasible_intervals: Option<IntervalSet>,
}

/// Figures of merit of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Length of the position path (m).
    pub path_length: f64,
    /// Orientation change (rad).
    pub rotation_angle: f64,
    /// Largest |fk(joints) - planned position| (m).
    pub max_position_error: f64,
    /// Largest angle between fk(joints) and the planned orientation (rad).
    pub max_orientation_error: f64,
    /// Largest |q_j(k+1) - q_j(k)| (rad).
    pub max_joint_step: f64,
    /// Largest arm-angle step between waypoints (rad).
    pub max_arm_angle_step: f64,
    /// Smallest distance of any joint to its nearer limit (rad).
    pub min_limit_margin: f64,
    /// Largest |dq/dt| per joint (finite differences, rad/s).
    pub max_joint_velocity: Joints,
    /// Largest |d2q/dt2| per joint (finite differences, rad/s^2).
    pub max_joint_acceleration: Joints,
}

/// A feasible plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The one configuration of the whole path.
    pub configuration: Configuration,
    /// Duration (s).
    pub duration: f64,
    /// What was changed (a stretched duration).
    pub warnings: Vec<String>,
    /// The waypoints.
    pub waypoints: Vec<Waypoint>,
    /// Figures of merit.
    pub summary: Summary,
}

/// Why one configuration has no plan.
#[derive(Debug, Clone)]
enum Failure {
    /// The band followed is alive at `s_alive` (as `arc`, `None` if empty at the start) and gone
    /// by `s_dead`.
    Closed {
        s_alive: f64,
        arc: Option<Arc>,
        s_dead: f64,
    },
    /// A fixed arm angle leaves the limits at `waypoint`.
    Fixed { waypoint: usize, joints: Vec<usize> },
}

impl Failure {
    fn reach(&self, ss: &[f64]) -> f64 {
        match self {
            Failure::Closed { s_dead, .. } => *s_dead,
            Failure::Fixed { waypoint, .. } => ss[*waypoint],
        }
    }
}

fn invalid(what: &'static str, detail: String) -> PlanError {
    PlanError::Invalid { what, detail }
}

fn check(cancel: &AtomicBool) -> Result<(), PlanError> {
    if cancel.load(Ordering::Relaxed) {
        Err(PlanError::Cancelled)
    } else {
        Ok(())
    }
}

fn validate(req: &LineRequest) -> Result<(), PlanError> {
    if !(2..=MAX_WAYPOINTS).contains(&req.waypoints) {
        return Err(invalid(
            "waypoints",
            format!("must be within [2, {MAX_WAYPOINTS}], got {}", req.waypoints),
        ));
    }
    if let Some(d) = req.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(invalid(
                "duration",
                format!("must be a finite number of seconds > 0, got {d}"),
            ));
        }
    }
    match req.strategy {
        ArmAngleStrategy::Fraction(f) if !(0.0..=1.0).contains(&f) => {
            return Err(invalid(
                "fraction",
                format!("must be within [0, 1], got {f}"),
            ));
        }
        ArmAngleStrategy::Fixed(v) | ArmAngleStrategy::Continuous { start: Some(v) }
            if !(-std::f64::consts::PI..=std::f64::consts::PI).contains(&v) =>
        {
            return Err(invalid(
                "value",
                format!("must be within [-pi, pi], got {v}"),
            ));
        }
        _ => {}
    }
    for (what, limits) in [
        ("joint_velocity_limits", req.speed.velocity),
        ("joint_acceleration_limits", req.speed.acceleration),
    ] {
        if let Some(l) = limits {
            if let Some(j) = l.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(invalid(
                    what,
                    format!("joint {}: must be finite and > 0, got {}", j + 1, l[j]),
                ));
            }
        }
    }
    Ok(())
}

/// The joints outside `limits` at `q` (1-based).
fn outside(limits: &JointLimits, q: &Joints) -> Vec<usize> {
    (0..7)
        .filter(|&j| !limits.contains(j, q[j]))
        .map(|j| j + 1)
        .collect()
}

/// The joints that jump by more than pi between `a` and `b`: a pass through +-pi.
fn wraps(a: &Joints, b: &Joints) -> Vec<usize> {
    (0..7)
        .filter(|&j| (b[j] - a[j]).abs() > std::f64::consts::PI)
        .map(|j| j + 1)
        .collect()
}

/// Plan the straight line of `req` for `robot`; `cancel` stops the work early.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use nalgebra::{Matrix3, Vector3};
/// use swivel::kinematics::{Pose, SrsRobot};
/// use swivel::planning::{LineRequest, plan_line};
/// let start = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
/// let goal = Pose::new(Matrix3::identity(), Vector3::new(-0.2, -0.6, 0.3));
/// let plan = plan_line(&SrsRobot::LWA, &LineRequest::new(start, goal), &AtomicBool::new(false)).unwrap();
/// assert_eq!(plan.waypoints.len(), 100);
/// assert!(plan.summary.max_position_error < 1e-9);
/// assert!(plan.summary.max_joint_step < 0.05);
/// ```
pub fn plan_line(
    robot: &SrsRobot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<Plan, PlanError> {
    validate(req)?;
    let n = req.waypoints;
    let path = LinePath::new(req.start, req.goal);
    let ss: Vec<f64> = (0..n)
        .map(|k| {
            if k == n - 1 {
                1.0
            } else {
                req.time_law.s(k as f64 / (n - 1) as f64)
            }
        })
        .collect();
    let poses: Vec<Pose> = ss.iter().map(|&s| path.pose(s)).collect();
    let mut iks = Vec::with_capacity(n);
    for (k, pose) in poses.iter().enumerate() {
        if k % 256 == 0 {
            check(cancel)?;
        }
        iks.push(
            ArmAngleIk::new(robot, pose).map_err(|e| PlanError::OutOfReach {
                waypoint: k,
                s: ss[k],
                distance: e.distance,
                inner: e.inner,
                outer: e.outer,
            })?,
        );
    }
    let limits = robot.limits();
    let configs: Vec<Configuration> = match req.configuration {
        Some(c) => vec![c],
        None => Configuration::ALL.to_vec(),
    };
    for (k, ik) in iks.iter().enumerate() {
        let q4 = ik.reference().elbow_angle;
        if configs
            .iter()
            .all(|c| !limits.contains(J4, c.elbow.value() * q4))
        {
            return Err(PlanError::ElbowLimit {
                waypoint: k,
                s: ss[k],
                elbow_angle: q4,
                lower: limits.lower[J4],
                upper: limits.upper[J4],
            });
        }
    }
    let guard = guarded(limits);
    let knots = match req.strategy {
        ArmAngleStrategy::Continuous { .. } => {
            let knots = knot_solvers(robot, &path, &ss, KNOTS)?;
            let mut evals = Vec::with_capacity(knots.len());
            for (_, ik) in &knots {
                check(cancel)?;
                evals.push(KnotEval::new(ik, &guard));
            }
            Some((knots, evals))
        }
        _ => None,
    };
    let context = Context {
        robot,
        path: &path,
        iks: &iks,
        ss: &ss,
        guard: &guard,
        limits,
    };
    let (best, failures) = attempt_all(req, &configs, knots.as_ref(), &context, cancel)?;
    let Some((configuration, psis, joints, _)) = best else {
        return Err(explain(&failures, &path, robot, &guard, &ss, req.strategy));
    };
    finish(
        req,
        &path,
        robot,
        configuration,
        &ss,
        poses,
        &iks,
        psis,
        joints,
    )
}

/// What every strategy works from.
struct Context<'a> {
    robot: &'a SrsRobot,
    path: &'a LinePath,
    iks: &'a [ArmAngleIk],
    ss: &'a [f64],
    guard: &'a JointLimits,
    limits: &'a JointLimits,
}

/// Try every admissible configuration with the request's strategy; the best plan (largest
/// smallest margin) and the failures of the others.
#[allow(clippy::type_complexity)]
fn attempt_all(
    req: &LineRequest,
    configs: &[Configuration],
    knots: Option<&(Vec<(f64, ArmAngleIk)>, Vec<KnotEval>)>,
    cx: &Context<'_>,
    cancel: &AtomicBool,
) -> Result<
    (
        Option<(Configuration, Vec<f64>, Vec<Joints>, f64)>,
        Vec<(Configuration, Failure)>,
    ),
    PlanError,
> {
    let (iks, ss, limits) = (cx.iks, cx.ss, cx.limits);
    // For the continuous search, the best margin at each knot bounds what any path of a
    // configuration can achieve: try the most promising first and skip those that cannot win.
    let mut bounds = [f64::INFINITY; 8];
    if let Some((_, evals)) = knots {
        for (cfg, b) in bounds.iter_mut().enumerate() {
            *b = evals
                .iter()
                .map(|e| e.best_margin(cfg))
                .fold(f64::INFINITY, f64::min);
        }
    }
    let bound = |c: &Configuration| bounds[c.index()];
    let mut configs = configs.to_vec();
    configs.sort_by(|a, b| bound(b).total_cmp(&bound(a)));
    let mut best: Option<(Configuration, Vec<f64>, Vec<Joints>, f64)> = None;
    let mut failures: Vec<(Configuration, Failure)> = Vec::new();
    for &c in &configs {
        check(cancel)?;
        if best.as_ref().is_some_and(|b| bound(&c) <= b.3) {
            continue;
        }
        let attempt = match req.strategy {
            ArmAngleStrategy::Continuous { start } => {
                let (knots, evals) = knots.expect("knots exist for the continuous strategy");
                continuous(cx, knots, evals, c, start)?
            }
            ArmAngleStrategy::Fraction(f) => follow(cx, iks, ss, c, Start::Lowest, |_, arc| {
                arc.0 + f * (arc.1 - arc.0)
            }),
            ArmAngleStrategy::MaxMargin => {
                follow(cx, iks, ss, c, Start::BestMargin(limits), |k, arc| {
                    max_margin_in(&iks[k].joint_forms(c), limits, arc.0, arc.1).0
                })
            }
            ArmAngleStrategy::Fixed(value) => fixed(iks, c, limits, value),
        };
        match attempt {
            Ok((psis, joints)) => {
                let margin = joints
                    .iter()
                    .map(|q| limits.min_margin(q))
                    .fold(f64::INFINITY, f64::min);
                if best.as_ref().is_none_or(|b| margin > b.3) {
                    best = Some((c, psis, joints, margin));
                }
            }
            Err(f) => failures.push((c, f)),
        }
    }
    Ok((best, failures))
}

/// The solvers at the knots of the continuous search; a knot out of reach is reported at the
/// first waypoint at or after it.
fn knot_solvers(
    robot: &SrsRobot,
    path: &LinePath,
    ss: &[f64],
    count: usize,
) -> Result<Vec<(f64, ArmAngleIk)>, PlanError> {
    (0..count)
        .map(|i| {
            let s = i as f64 / (count - 1) as f64;
            ArmAngleIk::new(robot, &path.pose(s))
                .map(|ik| (s, ik))
                .map_err(|e| {
                    let waypoint = ss.iter().position(|&x| x >= s).unwrap_or(ss.len() - 1);
                    PlanError::OutOfReach {
                        waypoint,
                        s,
                        distance: e.distance,
                        inner: e.inner,
                        outer: e.outer,
                    }
                })
        })
        .collect()
}

type Attempt = Result<(Vec<f64>, Vec<Joints>), Failure>;

/// Which arc of the band at the start a followed path begins in.
enum Start<'a> {
    /// The arc holding this arm angle, which is also the first one taken.
    At(f64),
    /// The arc holding this arm angle (or the nearest), from which `pick` chooses.
    Near(f64),
    /// The lowest (the thesis' choice for eqs. 5.4 and 5.5).
    Lowest,
    /// The arc holding the arm angle of largest margin under these limits.
    BestMargin(&'a JointLimits),
}

/// Follow one band component waypoint by waypoint, choosing psi in it with `pick(k, arc)`; the
/// first waypoint takes the arc `start` says, each later one the arc holding the previous arm
/// angle (or, if the band moved past it, the arc overlapping the previous one most).
fn follow(
    cx: &Context<'_>,
    iks: &[ArmAngleIk],
    ss: &[f64],
    c: Configuration,
    start: Start<'_>,
    pick: impl Fn(usize, Arc) -> f64,
) -> Attempt {
    let guard = cx.guard;
    let ik_at = |s: f64| ArmAngleIk::new(cx.robot, &cx.path.pose(s)).ok();
    let mut psis = Vec::with_capacity(iks.len());
    let mut joints: Vec<Joints> = Vec::with_capacity(iks.len());
    let mut previous: Option<(Arc, f64)> = None;
    for (k, ik) in iks.iter().enumerate() {
        let here = arcs(&feasible_intervals(ik, guard, c));
        let arc = match previous {
            None => match start {
                Start::Lowest => here.first().copied(),
                Start::At(v) => here.iter().copied().find(|&a| arc_contains(a, v)),
                Start::Near(v) => here
                    .iter()
                    .copied()
                    .min_by(|a, b| arc_distance(*a, v).total_cmp(&arc_distance(*b, v))),
                Start::BestMargin(limits) => {
                    let forms = ik.joint_forms(c);
                    here.iter()
                        .copied()
                        .map(|a| (a, max_margin_in(&forms, limits, a.0, a.1).1))
                        .max_by(|x, y| x.1.total_cmp(&y.1))
                        .map(|(a, _)| a)
                }
            },
            Some((arc, psi)) => {
                // The arcs the previous one continues into; the one holding the previous arm
                // angle if it splits. Where it moved past its own width, track it in between.
                let next = here
                    .iter()
                    .copied()
                    .filter(|&a| overlap(a, arc) >= 0.0)
                    .max_by(|x, y| {
                        (arc_contains(*x, psi), overlap(*x, arc))
                            .partial_cmp(&(arc_contains(*y, psi), overlap(*y, arc)))
                            .unwrap_or(std::cmp::Ordering::Equal)
                    });
                match next {
                    Some(a) => Some(a),
                    None => match track(&ik_at, guard, c, ss[k - 1], arc, ss[k]) {
                        Ok(a) => Some(a),
                        Err((s_alive, alive, s_dead)) => {
                            return Err(Failure::Closed {
                                s_alive,
                                arc: Some(alive),
                                s_dead,
                            });
                        }
                    },
                }
            }
        };
        let Some(arc) = arc else {
            return Err(Failure::Closed {
                s_alive: if k == 0 { 0.0 } else { ss[k - 1] },
                arc: previous.map(|p| p.0),
                s_dead: ss[k],
            });
        };
        let psi = match (&start, previous) {
            (Start::At(v), None) => *v,
            _ => wrap_to_circle(pick(k, arc)),
        };
        let q = ik.solve(psi, c);
        if let Some(prev) = joints.last() {
            if !wraps(prev, &q).is_empty() {
                return Err(Failure::Closed {
                    s_alive: ss[k - 1],
                    arc: previous.map(|p| p.0),
                    s_dead: ss[k],
                });
            }
        }
        psis.push(psi);
        joints.push(q);
        previous = Some((arc, psi));
    }
    Ok((psis, joints))
}

/// A constant arm angle: refused at the first waypoint where a joint leaves its limits or
/// passes through +-pi.
fn fixed(iks: &[ArmAngleIk], c: Configuration, limits: &JointLimits, value: f64) -> Attempt {
    let mut joints: Vec<Joints> = Vec::with_capacity(iks.len());
    for (k, ik) in iks.iter().enumerate() {
        let q = ik.solve(value, c);
        let mut bad = outside(limits, &q);
        if let Some(prev) = joints.last() {
            bad.extend(wraps(prev, &q));
        }
        if !bad.is_empty() {
            bad.sort_unstable();
            bad.dedup();
            return Err(Failure::Fixed {
                waypoint: k,
                joints: bad,
            });
        }
        joints.push(q);
    }
    Ok((vec![value; iks.len()], joints))
}

/// The continuous strategy for configuration `c`: the grid search at the knots, interpolated
/// to the waypoints, each checked exactly (and moved inside the band where the band between two
/// knots is narrower than the interpolated path). Where the grid cannot pass (a band narrower
/// than a cell, or moving faster than the window), the band is followed exactly instead, at its
/// middle, on FALLBACK_KNOTS knots.
fn continuous(
    cx: &Context<'_>,
    knots: &[(f64, ArmAngleIk)],
    evals: &[KnotEval],
    c: Configuration,
    start: Option<f64>,
) -> Result<Attempt, PlanError> {
    let (iks, ss, guard, limits) = (cx.iks, cx.ss, cx.guard, cx.limits);
    if let Some(v) = start {
        let q = knots[0].1.solve(v, c);
        let bad = outside(limits, &q);
        if !bad.is_empty() {
            return Ok(Err(Failure::Fixed {
                waypoint: 0,
                joints: bad,
            }));
        }
    }
    let psi = match search(evals, c.index(), start) {
        Ok(psi) => psi,
        Err(SearchFailure::Closed { first, .. }) => {
            let dense = knot_solvers(cx.robot, cx.path, ss, FALLBACK_KNOTS)?;
            let (dense_s, dense_iks): (Vec<f64>, Vec<ArmAngleIk>) = dense.into_iter().unzip();
            // Start where the search's farthest path started.
            let begin = match (start, first) {
                (Some(v), _) => Start::At(v),
                (None, Some(cell)) => Start::Near(cell_angle(cell)),
                (None, None) => Start::BestMargin(limits),
            };
            match follow(cx, &dense_iks, &dense_s, c, begin, |_, arc| {
                0.5 * (arc.0 + arc.1)
            }) {
                Ok((psis, _)) => unwrap_angles(&psis),
                Err(f) => return Ok(Err(f)),
            }
        }
    };
    let k_count = psi.len();
    let mut psis = Vec::with_capacity(iks.len());
    let mut joints: Vec<Joints> = Vec::with_capacity(iks.len());
    for (k, ik) in iks.iter().enumerate() {
        let x = ss[k] * (k_count - 1) as f64;
        let i0 = (x.floor() as usize).min(k_count - 2);
        let f = x - i0 as f64;
        let mut p = wrap_to_circle(psi[i0] + f * (psi[i0 + 1] - psi[i0]));
        if k == 0 {
            if let Some(v) = start {
                p = v;
            }
        }
        let mut q = ik.solve(p, c);
        if !outside(guard, &q).is_empty() {
            // Between knots the band can be narrower than the interpolated path: step inside.
            let here = arcs(&feasible_intervals(ik, guard, c));
            let nearest = here
                .iter()
                .copied()
                .min_by(|a, b| arc_distance(*a, p).total_cmp(&arc_distance(*b, p)));
            let s_alive = ss[k.saturating_sub(1)];
            let Some(arc) = nearest.filter(|&a| arc_distance(a, p) <= MAX_NUDGE) else {
                return Ok(Err(Failure::Closed {
                    s_alive,
                    arc: None,
                    s_dead: ss[k],
                }));
            };
            let inset = NUDGE_INSET.min(0.25 * (arc.1 - arc.0));
            p = wrap_to_circle(
                lift(p, arc.0 - std::f64::consts::PI).clamp(arc.0 + inset, arc.1 - inset),
            );
            q = ik.solve(p, c);
        }
        if let Some(prev) = joints.last() {
            if !wraps(prev, &q).is_empty() {
                return Ok(Err(Failure::Closed {
                    s_alive: ss[k - 1],
                    arc: None,
                    s_dead: ss[k],
                }));
            }
        }
        psis.push(p);
        joints.push(q);
    }
    Ok(Ok((psis, joints)))
}

/// Angles in [-pi, pi] made continuous (each within pi of the one before).
fn unwrap_angles(angles: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(angles.len());
    for (k, &a) in angles.iter().enumerate() {
        out.push(if k == 0 {
            a
        } else {
            out[k - 1] + wrap_to_circle(a - out[k - 1])
        });
    }
    out
}

/// Distance (rad) from `psi` to `arc` on the circle; 0 inside.
fn arc_distance(arc: Arc, psi: f64) -> f64 {
    if arc_contains(arc, psi) {
        return 0.0;
    }
    let to_lo = (wrap_to_circle(arc.0 - psi)).abs();
    let to_hi = (wrap_to_circle(psi - arc.1)).abs();
    to_lo.min(to_hi)
}

/// Turn the failures of every configuration into the error of the one that went farthest.
fn explain(
    failures: &[(Configuration, Failure)],
    path: &LinePath,
    robot: &SrsRobot,
    guard: &JointLimits,
    ss: &[f64],
    strategy: ArmAngleStrategy,
) -> PlanError {
    let first_waypoint = |s: f64| {
        ss.iter()
            .position(|&x| x >= s - 1e-12)
            .unwrap_or(ss.len() - 1)
    };
    let (c, failure) = failures
        .iter()
        .max_by(|a, b| a.1.reach(ss).total_cmp(&b.1.reach(ss)))
        .cloned()
        .expect("at least one configuration was tried");
    match failure {
        Failure::Fixed { waypoint, joints } => {
            let value = match strategy {
                ArmAngleStrategy::Fixed(v) | ArmAngleStrategy::Continuous { start: Some(v) } => v,
                _ => f64::NAN,
            };
            PlanError::FixedArmAngleInfeasible {
                waypoint,
                s: ss[waypoint],
                arm_angle: value,
                joints,
            }
        }
        Failure::Closed {
            s_alive,
            arc,
            s_dead,
        } => {
            let ik_at = |s: f64| ArmAngleIk::new(robot, &path.pose(s)).ok();
            let (s, blocking) = match arc {
                Some(arc) => locate_closure(&ik_at, guard, c, s_alive, arc, s_dead),
                None => {
                    // Empty where it starts: the joints whose own limits exclude the arm angles.
                    let blocking = ik_at(s_dead)
                        .map(|ik| blocking_joints(&ik, guard, c, (0.0, 0.0)))
                        .unwrap_or_default();
                    (s_dead, blocking)
                }
            };
            PlanError::BandClosed {
                waypoint: first_waypoint(s),
                s,
                blocking_joints: blocking,
                configuration: c.to_string(),
            }
        }
    }
}

/// Time the joint path, check its speeds and build the plan.
#[allow(clippy::too_many_arguments)]
fn finish(
    req: &LineRequest,
    path: &LinePath,
    robot: &SrsRobot,
    configuration: Configuration,
    ss: &[f64],
    poses: Vec<Pose>,
    iks: &[ArmAngleIk],
    psis: Vec<f64>,
    joints: Vec<Joints>,
) -> Result<Plan, PlanError> {
    let n = joints.len();
    let intervals = (n - 1) as f64;
    let mut step = [0.0f64; 7];
    let mut second = [0.0f64; 7];
    for k in 1..n {
        for j in 0..7 {
            step[j] = step[j].max((joints[k][j] - joints[k - 1][j]).abs());
            if k + 1 < n {
                let d2 = joints[k + 1][j] - 2.0 * joints[k][j] + joints[k - 1][j];
                second[j] = second[j].max(d2.abs());
            }
        }
    }
    // With t_k = k T / (n - 1), velocities scale as 1/T and accelerations as 1/T^2.
    let mut minimum: f64 = 0.0;
    if let Some(v) = req.speed.velocity {
        for j in 0..7 {
            minimum = minimum.max(step[j] * intervals / v[j]);
        }
    }
    if let Some(a) = req.speed.acceleration {
        for j in 0..7 {
            minimum = minimum.max((second[j] * intervals * intervals / a[j]).sqrt());
        }
    }
    let minimum = minimum * (1.0 + DURATION_SLACK);
    let limited = req.speed.velocity.is_some() || req.speed.acceleration.is_some();
    let mut warnings = Vec::new();
    let duration = match req.duration {
        Some(d) if limited && d < minimum => match req.duration_policy {
            DurationPolicy::Strict => {
                return Err(PlanError::TooFast {
                    minimum_duration: minimum,
                    requested: d,
                });
            }
            DurationPolicy::Stretch => {
                warnings.push(format!(
                    "duration stretched from {d:.6} s to {minimum:.6} s to respect the joint speed limits"
                ));
                minimum
            }
        },
        Some(d) => d,
        None if limited && minimum > 0.0 => minimum,
        None => 1.0,
    };
    let dt = duration / intervals;
    let limits = robot.limits();
    let mut summary = Summary {
        path_length: path.length(),
        rotation_angle: path.rotation_angle(),
        max_position_error: 0.0,
        max_orientation_error: 0.0,
        max_joint_step: step.iter().copied().fold(0.0, f64::max),
        max_arm_angle_step: 0.0,
        min_limit_margin: f64::INFINITY,
        max_joint_velocity: step.map(|x| x / dt),
        max_joint_acceleration: second.map(|x| x / (dt * dt)),
    };
    let mut waypoints = Vec::with_capacity(n);
    for (k, ((pose, q), &psi)) in poses.into_iter().zip(joints).zip(&psis).enumerate() {
        let (dp, dr) = flange_pose(robot, &q).distance(&pose);
        summary.max_position_error = summary.max_position_error.max(dp);
        summary.max_orientation_error = summary.max_orientation_error.max(dr);
        summary.min_limit_margin = summary.min_limit_margin.min(limits.min_margin(&q));
        if k > 0 {
            summary.max_arm_angle_step = summary
                .max_arm_angle_step
                .max(wrap_to_circle(psi - psis[k - 1]).abs());
        }
        waypoints.push(Waypoint {
            index: k,
            t: if k == n - 1 { duration } else { k as f64 * dt },
            s: ss[k],
            pose,
            arm_angle: psi,
            joints: q,
            elbow: iks[k].elbow(psi),
            feasible_intervals: req
                .include_intervals
                .then(|| feasible_intervals(&iks[k], limits, configuration)),
        });
    }
    Ok(Plan {
        configuration,
        duration,
        warnings,
        waypoints,
        summary,
    })
}
