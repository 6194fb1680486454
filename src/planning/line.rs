//! The line planner: waypoints along a [`LinePath`] at the times of a time law, one
//! configuration for the whole path, an arm angle per waypoint from the strategy asked for,
//! one continuity check for all of them, and the duration that respects the joint speed limits.

use std::sync::atomic::{AtomicBool, Ordering};

use super::band::GuardedLimits;
use super::continuity::find_jump;
use super::error::PlanError;
use super::explain::explain;
use super::path::LinePath;
use super::plan::{Finished, Plan};
use super::request::{ArmAngleStrategy, LineRequest};
use super::sample::Sample;
use super::search::{Found, SearchFailure};
use super::strategies::{
    Context, Failure, Grid, JointPath, continuous, fixed, fraction, max_margin,
};
use crate::kinematics::{Configuration, NoSolution, SrsRobot, elbow_limit};

/// How often (in samples) the planner looks at its cancel flag.
const CANCEL_EVERY: usize = 256;

/// A configuration's plan: its joint path and the smallest limit margin along it.
struct Candidate {
    configuration: Configuration,
    path: JointPath,
    margin: f64,
}

fn check(cancel: &AtomicBool) -> Result<(), PlanError> {
    if cancel.load(Ordering::Relaxed) {
        Err(PlanError::Cancelled)
    } else {
        Ok(())
    }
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
    req.validate()?;
    let path = LinePath::with_tool(req.start, req.goal, &req.tool);
    let ss = req.path_parameters();
    let sample_at = |s: f64, waypoint: usize| Sample::at(robot, &path, s, waypoint);
    let mut samples = Vec::with_capacity(ss.len());
    for (k, &s) in ss.iter().enumerate() {
        if k % CANCEL_EVERY == 0 {
            check(cancel)?;
        }
        samples.push(sample_at(s, k)?);
    }
    let limits = robot.limits();
    let configs: Vec<Configuration> = match req.configuration {
        Some(c) => vec![c],
        None => Configuration::ALL.to_vec(),
    };
    for (k, sample) in samples.iter().enumerate() {
        if let Some(NoSolution::ElbowLimit {
            elbow_angle,
            lower,
            upper,
        }) = elbow_limit(&sample.ik, limits, &configs)
        {
            return Err(PlanError::ElbowLimit {
                waypoint: k,
                s: ss[k],
                elbow_angle,
                lower,
                upper,
            });
        }
    }
    let guard = GuardedLimits::new(limits);
    let middles = req.middle_parameters();
    let sample_near = |s: f64| Sample::at(robot, &path, s, 0).ok();
    // A sample between waypoints out of reach is reported at the first waypoint after it.
    let sample_between = |s: f64| {
        let waypoint = ss.iter().position(|&x| x >= s).unwrap_or(ss.len() - 1);
        Sample::at(robot, &path, s, waypoint)
    };
    let cx = Context {
        sample_at: &sample_near,
        samples: &samples,
        limits,
        guard: &guard,
    };
    let grid = match req.strategy {
        ArmAngleStrategy::Continuous { .. } => {
            Some(Grid::new(&sample_between, &guard, &|| check(cancel))?)
        }
        _ => None,
    };
    // The continuous strategy ranks the configurations by what their coarse paths cost and
    // takes the first that passes; the others take the one of largest smallest margin.
    let mut coarse: Vec<Option<Result<Found, SearchFailure>>> = match (&grid, req.strategy) {
        (Some(grid), ArmAngleStrategy::Continuous { start }) => configs
            .iter()
            .map(|&c| Some(grid.coarse(c.index(), start)))
            .collect(),
        _ => vec![None; configs.len()],
    };
    let rank = |r: &Option<Result<Found, SearchFailure>>| match r {
        Some(Ok(found)) => found.cost,
        Some(Err(_)) => f64::INFINITY,
        None => 0.0,
    };
    let mut order: Vec<usize> = (0..configs.len()).collect();
    order.sort_by(|&a, &b| rank(&coarse[a]).total_cmp(&rank(&coarse[b])));
    let first_wins = grid.is_some();
    let mut best: Option<Candidate> = None;
    let mut failures: Vec<(Configuration, Failure)> = Vec::new();
    for i in order {
        let c = configs[i];
        check(cancel)?;
        if first_wins && best.is_some() {
            break;
        }
        let attempt = match (req.strategy, &grid, coarse[i].take()) {
            (ArmAngleStrategy::Continuous { start }, Some(grid), Some(found)) => {
                continuous(&cx, grid, &sample_between, c, start, found)?
            }
            (ArmAngleStrategy::Continuous { .. }, ..) => {
                unreachable!("the continuous strategy has its grid and coarse paths")
            }
            (ArmAngleStrategy::Fraction(f), ..) => fraction(&cx, c, f),
            (ArmAngleStrategy::MaxMargin, ..) => max_margin(&cx, c),
            (ArmAngleStrategy::Fixed(value), ..) => fixed(&cx, c, value),
        };
        let (path, rule) = match attempt {
            Ok(found) => found,
            Err(f) => {
                failures.push((c, f));
                continue;
            }
        };
        let margin = path.margin(limits);
        if best.as_ref().is_some_and(|b| margin <= b.margin) {
            continue;
        }
        check(cancel)?;
        match find_jump(
            &sample_between,
            &samples,
            &middles,
            &path,
            c,
            rule.as_ref(),
            &|| check(cancel),
        )? {
            Some(jump) => failures.push((c, Failure::Jump(jump))),
            None => {
                best = Some(Candidate {
                    configuration: c,
                    path,
                    margin,
                })
            }
        }
    }
    // The band the strategy used: the joint limits alone for the thesis' fractions.
    let band_limits = match req.strategy {
        ArmAngleStrategy::Fraction(_) => limits,
        _ => guard.get(),
    };
    let Some(best) = best else {
        return Err(explain(
            &failures,
            &sample_near,
            band_limits,
            &ss,
            req.strategy,
        ));
    };
    Finished {
        req,
        path: &path,
        robot,
        configuration: best.configuration,
        samples,
        joints: best.path,
        band_limits: *band_limits,
    }
    .plan()
}
