//! The line planner: waypoints along a [`LinePath`](super::LinePath) at the times of a time law, one
//! configuration for the whole path, an arm angle per waypoint from the strategy asked for,
//! one continuity check for all of them, and the duration that respects the joint speed limits.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, Ordering};

use super::band::{Admissible, GuardedLimits, WRAP_GUARD};
use super::continuity::{Rule, Sweeps, find_jump};
use super::ends::{self, End};
use super::error::PlanError;
use super::escape::{self, Escape, Escapes, Tracked, Window};
use super::explain::explain;
use super::plan::{Finished, LazyPlan, Part};
use super::rates::{CHECKED_TIMES, rates, rates_at_times};
use super::request::{ArmAngleStrategy, LineRequest};
use super::sample::{Sample, Samples};
use super::search::{Ends, Found, SearchFailure};
use super::stop_margin::{STOP_MARGIN_WARNING, StopBand, StopMargin};
use super::strategies::{Context, Failure, Grid, continuous, fixed, fraction, max_margin};
use super::time_law::LineTiming;
use super::trajectory::JointPath;
use nalgebra::Vector3;

use crate::kinematics::{
    Configuration, J4, Joints, NEAR_STRETCHED, NoSolution, Pose, SrsRobot, arm_plane_angle,
    elbow_limit, forward,
};

/// How often (in samples) the planner looks at its cancel flag.
const CANCEL_EVERY: usize = 256;

/// A configuration's plan: its joint path, the rule it follows between waypoints, and the
/// smallest limit margin along it.
struct Candidate<'a> {
    configuration: Configuration,
    path: JointPath,
    rule: Box<Rule<'a>>,
    margin: f64,
}

fn check(cancel: &AtomicBool) -> Result<(), PlanError> {
    if cancel.load(Ordering::Relaxed) {
        Err(PlanError::Cancelled)
    } else {
        Ok(())
    }
}

/// [`crate::planning::plan_line`] of a line timed by a thesis time law, with the waypoints
/// built when asked for.
pub(crate) fn plan_line_lazy(
    robot: &SrsRobot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    req.validate()?;
    // A time-optimal line is timed as a sequence, by `plan_line` and `plan_robot` (whose
    // lines are each timed by a law): it never comes here.
    let LineTiming::Law(law) = req.timing else {
        return Err(PlanError::Invalid {
            what: "time_scaling".into(),
            detail: "a time-optimal line is planned as a sequence of one LIN, not by the line planner's time laws".into(),
        });
    };
    let whole = Part::whole(req, law);
    let failure = match plan_part(robot, req, &whole, cancel) {
        Err(e) if req.allow_partial => e,
        whole_plan => return whole_plan,
    };
    plan_partial(robot, req, &whole, failure, cancel)
}

/// How far back along the line (in s) from the waypoint before a failure a partial plan ends,
/// in turn, until one plans: the first try ends at that waypoint; an end that close to where
/// the band closes can leave its last arc too narrow to steer into, and a little earlier
/// the path is free again.
const BACKOFF: [f64; 8] = [0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0];

/// The plan of the `whole` line of `req` as far as it goes, given the `failure` of the whole
/// line: its start up to the waypoint before the failure, in the configuration that got
/// farthest, stopping there (and if that fails, up to a waypoint BACKOFF earlier). A failure
/// before the second waypoint, or one that is not located on the line, leaves nothing to plan:
/// it is the answer, as it is where no end BACKOFF gives plans.
fn plan_partial(
    robot: &SrsRobot,
    req: &LineRequest,
    whole: &Part,
    failure: PlanError,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    let Some((failed, configuration)) = failure.location() else {
        return Err(failure);
    };
    let mut part_req = req.clone();
    part_req.goal_joints = None;
    part_req.configuration = configuration.or(req.configuration);
    let limited = req.limits.velocity.is_some() || req.limits.acceleration.is_some();
    let mut tried: Option<usize> = None;
    for back in BACKOFF {
        let Some(before) = failed.checked_sub(1) else {
            break;
        };
        // The last waypoint at least `back` before the one before the failure.
        let end = whole.line_s[..=before].partition_point(|&s| s <= whole.line_s[before] - back);
        let Some(last) = end
            .checked_sub(1)
            .filter(|&l| l >= 1 && tried.is_none_or(|t| l < t))
        else {
            continue;
        };
        tried = Some(last);
        let part = Part::until(whole, last);
        // As long as the whole plan takes to get there (at least, under speed limits).
        let to_there = whole.law.tau(part.reach);
        part_req.duration = match req.duration {
            Some(d) => Some(d * to_there),
            None if limited => None,
            None => Some(to_there),
        };
        match plan_part(robot, &part_req, &part, cancel) {
            Ok(mut lazy) => {
                let plan = lazy.head_mut();
                plan.warnings.push(format!(
                    "partial plan: the line fails at s = {:.6} ({}); the plan goes to s = {:.6} (waypoint {last}){}",
                    failure.location_s().unwrap_or(f64::NAN),
                    failure.code(),
                    part.reach,
                    if whole.law.starts_at_rest() {
                        " and stops there at rest"
                    } else {
                        ""
                    },
                ));
                plan.failure = Some(failure);
                return Ok(lazy);
            }
            Err(e) if e.location().is_some() => {}
            Err(e) => return Err(e),
        }
    }
    Err(failure)
}

/// Plan `part` of the line of `req`.
fn plan_part(
    robot: &SrsRobot,
    req: &LineRequest,
    part: &Part,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    let start_end = req
        .start_joints
        .map(|q| JointEnd::new(robot, q, End::Start, &req.start, &req.tool))
        .transpose()?;
    let goal_end = req
        .goal_joints
        .map(|q| JointEnd::new(robot, q, End::Goal, &req.goal, &req.tool))
        .transpose()?;
    let path = req.path().until(part.reach);
    let ss = &part.ss;
    let samples = Samples::new(robot, &path, ss, &|k| {
        if k % CANCEL_EVERY == 0 {
            check(cancel)
        } else {
            Ok(())
        }
    })?;
    let start_end = start_end.map(|e| e.seen_by(&samples.get(0)));
    let goal_end = goal_end.map(|e| e.seen_by(&samples.get(samples.len() - 1)));
    let limits = robot.limits();
    // Given joints fix the configuration: one for the whole plan.
    let mut pinned: Option<(&'static str, Configuration)> =
        req.configuration.map(|c| ("configuration", c));
    for (what, end) in [("start joints", &start_end), ("goal joints", &goal_end)] {
        if let Some(end) = end {
            match pinned {
                Some((first_what, first)) if first != end.configuration => {
                    return Err(PlanError::ConfigurationMismatch {
                        first_what,
                        first,
                        second_what: what,
                        second: end.configuration,
                    });
                }
                _ => pinned = Some((what, end.configuration)),
            }
        }
    }
    let configs: Vec<Configuration> = match pinned {
        Some((_, c)) => vec![c],
        None => Configuration::ALL.to_vec(),
    };
    // The continuous strategy starts (and ends) at the given joints' arm angles.
    let ends = match req.strategy {
        ArmAngleStrategy::Continuous { start: Some(_) } if start_end.is_some() => {
            return Err(PlanError::Invalid {
                what: "arm_angle/value".into(),
                detail: "the start joints fix the start's arm angle: give one or the other".into(),
            });
        }
        ArmAngleStrategy::Continuous { start } => Ends {
            start: start_end.as_ref().map(|e| e.psi).or(start),
            goal: goal_end.as_ref().map(|e| e.psi),
        },
        _ => Ends::default(),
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
    // The band the strategy uses: the joint limits alone for the thesis' fractions and a fixed
    // arm angle (which the robot's limits judge), the guarded limits for the others.
    let end_limits = match req.strategy {
        ArmAngleStrategy::Fraction(_) | ArmAngleStrategy::Fixed(_) => limits,
        _ => guard.get(),
    };
    // An end that breaks the limits or the constraints is the cause, not a band that "closes"
    // where it never opened.
    let last = samples.len() - 1;
    for (end, given, k) in [(End::Start, &start_end, 0), (End::Goal, &goal_end, last)] {
        let ik = &samples.get(k).ik;
        match given {
            Some(e) => ends::check_given(end, ik, e.psi, &req.elbow_constraints, e.configuration)?,
            // A goal pose with no arm angle is where the band closes before it: `band_closed`
            // says where, and a partial plan goes that far.
            None if end == End::Goal => {}
            None => ends::check_pose(end, ik, &configs, end_limits, &req.elbow_constraints)?,
        }
    }
    let middles = &part.middles;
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
        constraints: &req.elbow_constraints,
    };
    let grid = match req.strategy {
        ArmAngleStrategy::Continuous { .. } => Some(Grid::new(
            &sample_between,
            &guard,
            &req.elbow_constraints,
            Window::WHOLE,
            &|| check(cancel),
        )?),
        _ => None,
    };
    // The continuous strategy ranks the configurations by what their coarse paths cost and
    // takes the first that passes; the others take the one of largest smallest margin.
    let mut coarse: Vec<Option<Result<Found, SearchFailure>>> = match (&grid, req.strategy) {
        (Some(grid), ArmAngleStrategy::Continuous { .. }) => configs
            .iter()
            .map(|&c| Some(grid.coarse(c.index(), ends)))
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
    // The grid of a line whose given ends are tracked out of a singularity (below): it
    // outlives the candidates that borrow it.
    let mut escape_grid: Option<Grid> = None;
    let mut best: Option<Candidate> = None;
    let mut failures: Vec<(Configuration, Failure)> = Vec::new();
    for i in order {
        let c = configs[i];
        check(cancel)?;
        if first_wins && best.is_some() {
            break;
        }
        let attempt = match (req.strategy, &grid, coarse[i].take()) {
            (ArmAngleStrategy::Continuous { .. }, Some(grid), Some(found)) => continuous(
                &cx,
                grid,
                &sample_between,
                c,
                ends,
                found,
                &Escapes::default(),
            )?,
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
        let sweeps = match req.strategy {
            ArmAngleStrategy::Continuous { .. } => near_given(ends),
            _ => Sweeps::Refused,
        };
        match find_jump(
            &sample_between,
            &samples,
            middles,
            &path,
            rule.as_ref(),
            sweeps,
            &|| check(cancel),
        )? {
            Some(jump) => failures.push((c, Failure::Jump(jump))),
            None => {
                best = Some(Candidate {
                    configuration: c,
                    path,
                    rule,
                    margin,
                })
            }
        }
    }
    // Given joints by a shoulder or wrist singularity, where the line does not plan from them
    // as it is: their branch tracked out of it, and the rest planned from there (escape.rs).
    let mut escapes = Escapes::default();
    if let (None, Some(_), [c]) = (&best, &grid, configs.as_slice()) {
        let c = *c;
        let admissible = Admissible {
            limits: guard.get(),
            constraints: &req.elbow_constraints,
        };
        let near =
            |end: &Option<JointEnd>| end.as_ref().is_some_and(|e| escape::near_singular(&e.q));
        let reach = if near(&start_end) && near(&goal_end) {
            0.5
        } else {
            1.0
        };
        let track = |end: &Option<JointEnd>, s0: f64| match end {
            Some(e) if escape::near_singular(&e.q) => Escape::track(
                robot,
                c,
                &admissible,
                &sample_between,
                Tracked {
                    s: s0,
                    psi: e.psi,
                    q: e.q,
                },
                reach,
            ),
            _ => Ok(None),
        };
        let tracked = (track(&start_end, 0.0)?, track(&goal_end, 1.0)?);
        let grid_of = |tried: &Escapes| {
            Grid::new(
                &sample_between,
                &guard,
                &req.elbow_constraints,
                tried.window(),
                &|| check(cancel),
            )
        };
        // The planner takes over where the trackings reach each of escape::CLEAR in turn; the
        // first that passes the continuity check is planned again (its grid outlives it).
        let mut winner: Option<Escapes> = None;
        for clear in escape::HAND_OVERS {
            if tracked.0.is_none() && tracked.1.is_none() {
                break;
            }
            let cut = |e: &Option<Escape>| e.as_ref().map(|e| e.until(clear));
            let (start, goal) = (cut(&tracked.0), cut(&tracked.1));
            if matches!(start, Some(None)) || matches!(goal, Some(None)) {
                continue;
            }
            let tried = Escapes {
                start: start.flatten(),
                goal: goal.flatten(),
            };
            check(cancel)?;
            let g = grid_of(&tried)?;
            let coarse = g.coarse(c.index(), tried.ends(ends));
            if let Ok((path, rule)) = continuous(&cx, &g, &sample_between, c, ends, coarse, &tried)?
            {
                let jump = find_jump(
                    &sample_between,
                    &samples,
                    middles,
                    &path,
                    rule.as_ref(),
                    near_given(ends),
                    &|| check(cancel),
                )?;
                if jump.is_none() {
                    winner = Some(tried);
                    break;
                }
            }
        }
        if let Some(tried) = winner {
            escape_grid = Some(grid_of(&tried)?);
            let g = escape_grid.as_ref().expect("just made");
            let coarse = g.coarse(c.index(), tried.ends(ends));
            if let Ok((path, rule)) = continuous(&cx, g, &sample_between, c, ends, coarse, &tried)?
            {
                let margin = path.margin(limits);
                best = Some(Candidate {
                    configuration: c,
                    path,
                    rule,
                    margin,
                });
                escapes = tried;
            }
        }
    }
    // The band the strategy used: the joint limits alone for the thesis' fractions.
    let band_limits = match req.strategy {
        ArmAngleStrategy::Fraction(_) => limits,
        _ => guard.get(),
    };
    let Some(mut best) = best else {
        return Err(explain(
            &failures,
            &sample_near,
            band_limits,
            &req.elbow_constraints,
            ss,
        ));
    };
    check(cancel)?;
    let mut stop_warnings = Vec::new();
    if let Some(grid) = escape_grid.as_ref().or(grid.as_ref()) {
        (best, stop_warnings) = keep_off_boundaries(
            &cx,
            grid,
            &sample_between,
            middles,
            best,
            ends,
            &escapes,
            &req.stop_margin,
            cancel,
        )?;
    }
    let Candidate {
        configuration,
        path: joints,
        rule,
        ..
    } = best;
    let rates = rates(&sample_near, &samples, &joints, rule.as_ref());
    let checked_times = if samples.len() < CHECKED_TIMES {
        rates_at_times(
            &sample_near,
            &samples,
            &joints,
            rule.as_ref(),
            part.law,
            CHECKED_TIMES,
        )
    } else {
        Vec::new()
    };
    let mut plan = Finished {
        req,
        path: &path,
        robot,
        configuration,
        samples: &samples,
        joints,
        rates,
        checked_times,
        band_limits: *band_limits,
        part,
        band_constraints: req.elbow_constraints.clone(),
    }
    .plan()?;
    plan.head_mut().warnings.extend(stop_warnings);
    // The plan begins and ends at the given joints exactly (the solver reproduces them to
    // rounding; another strategy may not choose them at all).
    for (end, k) in [(&start_end, 0), (&goal_end, plan.len() - 1)] {
        if let Some(end) = end {
            let planned = plan.planned_joints(k);
            let off = ends::off_given(&planned, &end.q);
            if off > END_TOLERANCE {
                return Err(match req.strategy {
                    ArmAngleStrategy::Continuous { .. } => PlanError::Invalid {
                        what: format!("{}/joints", end.what),
                        detail: ends::not_given_back(&end.q, off),
                    },
                    _ => PlanError::Invalid {
                        what: "arm_angle/strategy".into(),
                        detail: format!(
                            "the {} joints are not what this strategy chooses there (they differ by {off:.3e} rad): only `continuous` plans on from given joints",
                            end.what
                        ),
                    },
                });
            }
            plan.give_end(k, end.q);
        }
    }
    Ok(plan)
}

/// The continuous strategy's plan with its free ends (the goal's arm angle, and the start's
/// where the start is a pose) inside `margin` of the joint limits and the elbow constraints:
/// where the planned end is not and its pose has arm angles that are, the line is planned again
/// with that end fixed at the nearest of them. Where that cannot be (no such arm angle, or the
/// line so fixed does not plan), the plan as it was, with a warning that says how near its
/// boundaries the end is.
#[allow(clippy::too_many_arguments)]
fn keep_off_boundaries<'a>(
    cx: &Context<'_>,
    grid: &'a Grid,
    sample_between: &dyn Fn(f64) -> Result<Sample, PlanError>,
    middles: &[f64],
    best: Candidate<'a>,
    ends: Ends,
    escapes: &Escapes,
    margin: &StopMargin,
    cancel: &AtomicBool,
) -> Result<(Candidate<'a>, Vec<String>), PlanError> {
    let c = best.configuration;
    let last = cx.samples.len() - 1;
    let free = [(0, ends.start), (last, ends.goal)]
        .into_iter()
        .filter(|(_, fixed)| fixed.is_none())
        .map(|(k, _)| k);
    let Some(band) = StopBand::new(margin, cx.limits, cx.constraints, c) else {
        let warnings = free
            .map(|k| {
                format!(
                    "{STOP_MARGIN_WARNING}: {:.3} deg from every limit leaves no room within joint {}'s range; the {} keeps {:.3} deg",
                    margin.joints.to_degrees(),
                    narrowest(cx.limits) + 1,
                    end_name(k),
                    cx.limits.min_margin(&best.path.q[k]).to_degrees()
                )
            })
            .collect();
        return Ok((best, warnings));
    };
    let mut moved = ends;
    let mut unkept: Vec<usize> = Vec::new();
    for k in free {
        let sample = cx.samples.get(k);
        if band.keeps(&sample, best.path.psi[k], &best.path.q[k]) {
            continue;
        }
        match band.nearest(&sample, best.path.psi[k]) {
            Some(v) if k == 0 => moved.start = Some(v),
            Some(v) => moved.goal = Some(v),
            None => unkept.push(k),
        }
    }
    let mut best = best;
    if moved != ends {
        check(cancel)?;
        let coarse = grid.coarse(c.index(), escapes.ends(moved));
        let replanned = match continuous(cx, grid, sample_between, c, moved, coarse, escapes)? {
            Ok((path, rule)) => find_jump(
                sample_between,
                cx.samples,
                middles,
                &path,
                rule.as_ref(),
                // The ends given, not those fixed here: a sweep by an end the planner chose is
                // judged as at a free end.
                near_given(ends),
                &|| check(cancel),
            )?
            .is_none()
            .then_some((path, rule)),
            Err(_) => None,
        };
        match replanned {
            Some((path, rule)) => {
                let margin = path.margin(cx.limits);
                best = Candidate {
                    configuration: c,
                    path,
                    rule,
                    margin,
                };
            }
            None => unkept.extend(
                [
                    (0, moved.start != ends.start),
                    (last, moved.goal != ends.goal),
                ]
                .into_iter()
                .filter(|&(_, m)| m)
                .map(|(k, _)| k),
            ),
        }
    }
    unkept.sort_unstable();
    let warnings = unkept
        .into_iter()
        .map(|k| {
            let q = &best.path.q[k];
            let sample = cx.samples.get(k);
            let near = band.constraints_near(&sample, best.path.psi[k]);
            let (j, kept) = nearest_limit(cx.limits, q);
            format!(
                "{STOP_MARGIN_WARNING} at the {}: no arm angle there keeps {:.3} deg from every joint limit and {} m from every elbow constraint in configuration {c} and plans on; it {} {:.3} deg from joint {}'s limit{}",
                end_name(k),
                margin.joints.to_degrees(),
                margin.constraints,
                if k == 0 { "starts" } else { "stops" },
                kept.to_degrees(),
                j + 1,
                match near.len() {
                    0 => String::new(),
                    _ => format!(", within the margin of elbow constraint(s) {near:?}"),
                }
            )
        })
        .collect();
    Ok((best, warnings))
}

/// "start" or "goal", for the end at waypoint `k`.
fn end_name(k: usize) -> &'static str {
    if k == 0 { "start" } else { "goal" }
}

/// The joint (0-based) of `q` nearest its limits, and how near (rad).
fn nearest_limit(limits: &crate::kinematics::JointLimits, q: &Joints) -> (usize, f64) {
    (0..7)
        .map(|j| (j, limits.margin(j, q[j])))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("seven joints")
}

/// The joint (0-based) of the narrowest range.
fn narrowest(limits: &crate::kinematics::JointLimits) -> usize {
    (0..7)
        .min_by(|&a, &b| {
            (limits.upper[a] - limits.lower[a]).total_cmp(&(limits.upper[b] - limits.lower[b]))
        })
        .expect("seven joints")
}

/// How far a plan's first or last joints (rad) may be from the given ones before the strategy
/// is taken to have chosen others, and a given end's pose from its joints' (m, rad): rounding
/// is far below it.
const END_TOLERANCE: f64 = 1e-9;

/// Joints given for the start or the goal: their configuration and arm angle.
struct JointEnd {
    what: &'static str,
    q: Joints,
    configuration: Configuration,
    psi: f64,
    /// The elbow point (None for a stretched arm, whose elbow names no plane).
    elbow: Option<Vector3<f64>>,
}

impl JointEnd {
    /// The joints `q` given for the `what` (`start` or `goal`) whose TCP pose (with `tool`) is
    /// `pose`.
    fn new(
        robot: &SrsRobot,
        q: Joints,
        end: End,
        pose: &Pose,
        tool: &Pose,
    ) -> Result<Self, PlanError> {
        let what = match end {
            End::Start => "start",
            End::Goal => "goal",
        };
        let invalid = |detail: String| PlanError::Invalid {
            what: format!("{what}/joints"),
            detail,
        };
        let fk = forward(robot, &q).map_err(|e| invalid(e.to_string()))?;
        let outside = robot.limits().violations(&q);
        if !outside.is_empty() {
            return Err(ends::outside_limits(end, &outside, fk.configuration));
        }
        // At the +-180 deg wrap itself the side of the stop a joint is on is not defined: the
        // planner keeps every joint WRAP_GUARD inside it.
        if let Some(j) = (0..7).find(|&j| q[j].abs() > PI - WRAP_GUARD) {
            return Err(invalid(format!(
                "q{} = {:?} is at the +-180 deg wrap, where the planner cannot tell which side of the stop it is on: give it at least {WRAP_GUARD:e} rad inside +-pi",
                j + 1,
                q[j]
            )));
        }
        let (dp, dr) = fk.pose.compose(tool).distance(pose);
        if dp > END_TOLERANCE || dr > END_TOLERANCE {
            return Err(PlanError::Invalid {
                what: what.into(),
                detail: format!(
                    "the {what} pose is not the pose of the {what} joints (off by {dp:.3e} m, {dr:.3e} rad)"
                ),
            });
        }
        // A stretched arm's elbow names no plane; its joint-4 axis does.
        let psi = fk
            .arm_angle
            .or_else(|| arm_plane_angle(robot, &q))
            .ok_or_else(|| invalid("the wrist point of these joints is out of reach".into()))?;
        Ok(JointEnd {
            what,
            q,
            configuration: fk.configuration,
            psi,
            // Nearly stretched, the elbow point's offset from the shoulder-wrist line is too small
            // to measure the arm angle by: the plane's (in `psi`) stands.
            elbow: (q[J4].sin().abs() >= NEAR_STRETCHED).then_some(fk.points.elbow),
        })
    }

    /// The same end with its arm angle measured from the reference of `sample`, the planner's
    /// own at this end. Where the wrist point is over the base axis (the arm angle's own
    /// singularity: the iiwa's home pose [0, 30, 0, 60, 0, 45, 0] deg puts it there exactly)
    /// the reference turns with the sign of a rounding error in the wrist's x and y, so the
    /// pose of these joints and the request's pose, equal to rounding, can name arm angles pi
    /// apart; the sample's reference is the one the plan's joints are solved in.
    fn seen_by(self, sample: &Sample) -> Self {
        match self.elbow {
            Some(elbow) => JointEnd {
                psi: sample.ik.arm_angle_of_elbow(&elbow),
                ..self
            },
            None => self,
        }
    }
}

/// The continuous strategy's sweep check for a line whose ends given are those of `ends` (not
/// any the planner fixed on the way): refused next to them only ([`Sweeps::NearGiven`]).
fn near_given(ends: Ends) -> Sweeps {
    Sweeps::NearGiven {
        start: ends.start.is_some(),
        goal: ends.goal.is_some(),
    }
}
