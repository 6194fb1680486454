//! The first phase: each segment planned on a grid and timed (a PTP's joint move, a run of
//! LIN and CIRC segments' path under TOPP-RA), as far as it goes.

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;

use super::super::curve::{Curve, Leg, Shape};
use super::super::ends::End;
use super::super::error::PlanError;
use super::super::joint_path::first_block;
use super::super::limits::{CartesianLimits, RateLimits};
use super::super::ptp::JointMove;
use super::super::request::{ArmAngleStrategy, LineRequest, MAX_WAYPOINTS};
use super::super::smooth::topp_jerk_limited;
use super::super::stop_margin::STOP_MARGIN_WARNING;
use super::super::topp::{TcpPath, TcpRates, Timing, topp_limited};
use super::goals::{
    configuration_of, feasible_joints, nearest_turn, pose_of, ptp_goal, start_joints,
};
use super::grid::{JointGrid, line_request, plan_path, tcp_rates};
use super::types::{
    Segment, SegmentKind, SequenceError, SequenceRequest, TIMING_SPLIT, Target, TriedGoal, check,
    grid_waypoints, located, steps,
};
use crate::kinematics::{Configuration, Joints, Robot};

/// A segment planned and timed, not yet sampled.
#[derive(Debug, Clone)]
pub(super) enum Timed {
    /// A joint move: a PTP, or a LIN that does not move (it stays where it is).
    Ptp {
        motion: Box<JointMove>,
        configuration: Configuration,
        kind: SegmentKind,
    },
    /// A LIN, a CIRC, or a blended run of them.
    Path(Box<TimedPath>),
}

/// A LIN's (or CIRC's, or blended run's) path planned on a grid and timed.
#[derive(Debug, Clone)]
pub(super) struct TimedPath {
    /// Its line request (from the segment's start joints): the TCP path, which the samples'
    /// poses are measured against.
    pub(super) request: LineRequest,
    /// The planned joint path on the timing's grid, interpolated at the samples' s.
    pub(super) path: JointGrid,
    pub(super) timing: Timing,
    /// The TCP's rates on the timing's grid, under the TCP's limits (else empty).
    pub(super) tcp: Vec<TcpRates>,
    pub(super) configuration: Configuration,
    /// The segments the path runs through: one, or a run joined by blends (for a partial
    /// path, those it reaches).
    pub(super) legs: Vec<LegSpan>,
    /// The s it ends at: 1, or less for a partial path.
    pub(super) reach: f64,
}

/// One segment of a timed path: its index, kind, where it ends in the path's s, and the blend
/// it ends with (its radius, and where it starts in s).
#[derive(Debug, Clone, Copy)]
pub(super) struct LegSpan {
    pub(super) segment: usize,
    pub(super) kind: SegmentKind,
    pub(super) end: f64,
    pub(super) blend: Option<(f64, f64)>,
}

impl Timed {
    pub(super) fn optimal_duration(&self) -> f64 {
        match self {
            Timed::Ptp { motion, .. } => motion.duration(),
            Timed::Path(p) => p.timing.duration(),
        }
    }
}

/// A sequence whose segments are planned and timed: [`sample_sequence`] samples it.
#[derive(Debug, Clone)]
pub struct TimedSequence {
    pub(super) segments: Vec<Timed>,
    /// How far it goes, and why it stops short ([`SequencePlan::fraction`] and `failure`).
    pub(super) fraction: f64,
    pub(super) failure: Option<SequenceError>,
    pub(super) limits: RateLimits,
    pub(super) jerk: Option<Joints>,
    pub(super) cartesian: CartesianLimits,
    pub(super) sample_time: f64,
    /// The number of samples after the first of a sequence of one path sampled evenly over
    /// its duration (a time-optimal line's waypoints), instead of every `sample_time`.
    pub(super) steps: Option<usize>,
    /// What the request asks for that the plan does not do ([`SequenceRequest::warnings`]).
    pub(super) warnings: Vec<String>,
}

impl TimedSequence {
    /// This sequence of one LIN (or CIRC, or blended run) sampled at `waypoints` (at least 2)
    /// evenly spaced times over its duration, rather than every `sample_time`.
    pub(crate) fn evenly(self, waypoints: usize) -> Self {
        TimedSequence {
            steps: Some(waypoints.max(2) - 1),
            ..self
        }
    }

    /// Its time-optimal duration (s): the sum of its segments' optima.
    pub(crate) fn optimal_duration(&self) -> f64 {
        self.segments.iter().map(Timed::optimal_duration).sum()
    }

    /// How many line waypoints' worth of memory it holds: every path's joint grid and timing,
    /// counted as in [`SequenceRequest::grid_waypoints`]; a [`super::LazySequence`] holds it
    /// (less what it has released) while its samples are built.
    pub fn held_waypoints(&self) -> usize {
        self.segments
            .iter()
            .map(|s| match s {
                Timed::Path(p) => grid_waypoints(p.path.rates.len()),
                Timed::Ptp { .. } => 0,
            })
            .sum()
    }

    /// How many samples it will have (LIN segments may stretch by a hair more, see
    /// [`sample_sequence`]).
    pub fn samples(&self) -> usize {
        1 + self
            .segments
            .iter()
            .map(|s| steps(s.optimal_duration(), self.sample_time))
            .sum::<usize>()
    }
}

/// The last segment of the run of LIN and CIRC segments from `first`: a segment with a blend
/// radius runs on into the next if that is a LIN or a CIRC.
pub(super) fn run_end(segments: &[Segment], first: usize) -> usize {
    let mut last = first;
    while last + 1 < segments.len()
        && segments[last].blend_radius().is_some()
        && segments[last + 1].is_cartesian()
    {
        last += 1;
    }
    last
}

/// The run of segments `first..=last` (LIN and CIRC) from `from` as one curve, and its legs;
/// None for a lone LIN, which is the line planner's straight line.
pub(super) fn run_curve(
    robot: &Robot,
    from: &Target,
    segments: &[Segment],
    first: usize,
    last: usize,
) -> Result<(Option<Curve>, Vec<LegSpan>), SequenceError> {
    let legs: Vec<Leg> = (first..=last)
        .map(|i| {
            let blend_radius = segments[i].blend_radius().filter(|_| i < last);
            match segments[i] {
                Segment::Circ { goal, through, .. } => Leg {
                    goal,
                    shape: Shape::Arc(through),
                    blend_radius,
                },
                Segment::Lin { goal, .. } => Leg {
                    goal: pose_of(robot, &goal),
                    shape: Shape::Line,
                    blend_radius,
                },
                Segment::Ptp { .. } => unreachable!("a run holds LIN and CIRC segments only"),
            }
        })
        .collect();
    let kind = |i: usize| match segments[i] {
        Segment::Circ { .. } => SegmentKind::Circ,
        _ => SegmentKind::Lin,
    };
    if first == last && kind(first) == SegmentKind::Lin {
        let leg = LegSpan {
            segment: first,
            kind: SegmentKind::Lin,
            end: 1.0,
            blend: None,
        };
        return Ok((None, vec![leg]));
    }
    let curve = Curve::chain(pose_of(robot, from), &legs)
        .map_err(|e| SequenceError::Curve(e.offset(first)))?;
    let spans = (first..=last)
        .map(|i| LegSpan {
            segment: i,
            kind: kind(i),
            end: curve.leg_ends()[i - first],
            blend: curve.blends().get(i - first).map(|b| (b.radius, b.start)),
        })
        .collect();
    Ok((Some(curve), spans))
}

/// Plan each segment of `req` on a grid and time it (the first phase).
pub fn time_sequence(
    robot: &Robot,
    req: &SequenceRequest,
    cancel: &AtomicBool,
) -> Result<TimedSequence, SequenceError> {
    req.validate()?;
    let mut at = req.start;
    match req.start {
        Target::Joints(q) => {
            feasible_joints(robot, &q, End::Start, 0, &req.elbow_constraints)?;
        }
        // The line planner chooses a first LIN's start itself only for this strategy; every
        // other starts from the strategy's joints, as a first PTP does.
        Target::Pose(_) if req.arm_angle == ArmAngleStrategy::Continuous { start: None } => {}
        Target::Pose(p) => at = Target::Joints(start_joints(robot, &p, req.arm_angle)?),
    }
    let n = req.segments.len();
    let mut warnings = req.warnings();
    let mut segments = Vec::with_capacity(n);
    let (mut fraction, mut failure) = (1.0, None);
    let mut i = 0;
    // The runs after a PTP, when choosing the PTP's goal timed them already (and the failure
    // the sequence meets after them, if it meets one).
    let mut pending: Pending = VecDeque::new();
    while i < n {
        check(cancel)?;
        let step = match (req.segments[i], pending.pop_front()) {
            (_, Some(run)) => run,
            (
                Segment::Ptp {
                    goal,
                    configuration,
                },
                None,
            ) => {
                time_ptp_then(robot, req, i, &at, &goal, configuration, cancel).map(|(ptp, run)| {
                    pending = run;
                    ptp
                })
            }
            (Segment::Lin { .. } | Segment::Circ { .. }, None) => {
                time_run(robot, req, i, at, cancel)
            }
        };
        match step {
            Ok(step) => {
                warnings.extend(step.warning);
                segments.push(step.timed);
                if let Some((reached, why)) = step.stop {
                    (fraction, failure) = (reached, Some(why));
                    break;
                }
                at = Target::Joints(step.end);
                i = step.last + 1;
            }
            // What is planned up to segment i stops at rest at its end: the plan goes there.
            Err(e) if req.allow_partial && i > 0 && e.stops_a_partial_plan() => {
                (fraction, failure) = (i as f64 / n as f64, Some(e));
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let timed = TimedSequence {
        segments,
        fraction,
        failure,
        limits: req.limits,
        jerk: req.jerk,
        cartesian: req.cartesian,
        sample_time: req.sample_time,
        steps: None,
        warnings,
    };
    let samples = timed.samples();
    if samples > MAX_WAYPOINTS {
        return Err(SequenceError::TooManySamples {
            duration: (samples - 1) as f64 * req.sample_time,
            samples,
        });
    }
    Ok(timed)
}

/// A segment, or a run of them, timed: where it ends, its last segment, and for a partial plan
/// (with `allow_partial`) the plan's fraction and failure: the sequence stops there.
pub(super) struct Step {
    pub(super) timed: Timed,
    pub(super) end: Joints,
    pub(super) last: usize,
    pub(super) stop: Option<(f64, SequenceError)>,
    /// What the plan could not do as asked here (a PTP goal short of the stop margin).
    pub(super) warning: Option<String>,
}

/// Time PTP segment `i` of `req` from `at` to `goal`.
fn time_ptp(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: &Target,
    goal: &Target,
    configuration: Option<Configuration>,
    cancel: &AtomicBool,
) -> Result<Step, SequenceError> {
    let (from, goal, warning) = ptp_ends(robot, req, i, at, goal, configuration)?;
    ptp_move(robot, req, i, from, goal, warning, cancel)
}

/// Where PTP segment `i` of `req` starts (its joints at `at`) and ends (in `configuration` if
/// given, each joint turned the shortest way), and a warning if its goal is short of the stop
/// margin.
fn ptp_ends(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: &Target,
    goal: &Target,
    configuration: Option<Configuration>,
) -> Result<(Joints, Joints, Option<String>), SequenceError> {
    let from = first_joints(robot, at, req)?;
    let (goal, warning) = ptp_goal(robot, i, goal, configuration, &from, req)?;
    Ok((from, nearest_turn(robot.limits(), &from, &goal), warning))
}

/// PTP segment `i` of `req` from `from` to `goal` timed, unless its path meets an elbow
/// constraint.
fn ptp_move(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    from: Joints,
    goal: Joints,
    warning: Option<String>,
    cancel: &AtomicBool,
) -> Result<Step, SequenceError> {
    let motion = match &req.jerk {
        Some(jerk) => JointMove::fastest_jerk_limited(from, goal, &req.limits, jerk),
        None => JointMove::fastest(from, goal, &req.limits),
    };
    let motion = motion.within_tcp_limits(|q| robot.tcp_pose(q).position, &req.cartesian);
    let constraints = &req.elbow_constraints;
    if let Some(b) = first_block(robot, constraints, &motion, &req.limits.velocity, cancel) {
        return Err(SequenceError::PtpBlocked {
            segment: i,
            t: b.t,
            constraint: b.constraint,
            clearance: b.clearance,
            joints: b.joints,
        });
    }
    check(cancel)?;
    Ok(Step {
        timed: Timed::Ptp {
            motion: Box::new(motion),
            configuration: configuration_of(robot, &goal),
            kind: SegmentKind::Ptp,
        },
        end: goal,
        last: i,
        stop: None,
        warning,
    })
}

/// Segments planned after a PTP: each a step, or the failure the sequence meets there.
type Pending = VecDeque<Result<Step, SequenceError>>;

/// The runs of LIN and CIRC segments after PTP `i` up to the next PTP, planned from its goal:
/// those that plan whole, and the first that does not (a partial run, or its error), if one
/// does not.
struct Onward {
    runs: Pending,
    failure: Option<Result<Step, SequenceError>>,
}

impl Onward {
    fn after(
        robot: &Robot,
        req: &SequenceRequest,
        i: usize,
        ptp: &Step,
        cancel: &AtomicBool,
    ) -> Result<Onward, SequenceError> {
        let cartesian = |j: usize| req.segments.get(j).is_some_and(Segment::is_cartesian);
        let (mut runs, mut j, mut from) = (VecDeque::new(), i + 1, ptp.end);
        while cartesian(j) {
            match time_run(robot, req, j, Target::Joints(from), cancel) {
                Ok(run) if run.stop.is_none() => {
                    (j, from) = (run.last + 1, run.end);
                    runs.push_back(Ok(run));
                }
                Err(SequenceError::Cancelled) => return Err(SequenceError::Cancelled),
                failure => {
                    return Ok(Onward {
                        runs,
                        failure: Some(failure),
                    });
                }
            }
        }
        Ok(Onward {
            runs,
            failure: None,
        })
    }
}

/// The segment that closes the way, and its failure's code, of a run's failure (a partial
/// run, which stops, or an error); `first` where the failure names no segment.
fn closes(failure: &Result<Step, SequenceError>, first: usize) -> (usize, &'static str) {
    let why = match failure {
        Ok(partial) => &partial.stop.as_ref().expect("a partial run stops").1,
        Err(e) => e,
    };
    (why.segment().unwrap_or(first), why.code())
}

/// Whether `e` is the line planner's refusal of the start of segment `first`: joints that a
/// PTP chose, on a limit or a constraint's surface.
fn starts_off(e: &SequenceError, first: usize) -> bool {
    matches!(e, SequenceError::Segment { segment, error: PlanError::StartInfeasible(_) } if *segment == first)
}

/// The nearest goal of a PTP, the runs after it that plan, and the failure that closes them.
struct Closed {
    ptp: Step,
    runs: Pending,
    failure: Result<Step, SequenceError>,
}

/// How the nearest goal of a PTP fails: its path is blocked, or a run after it closes.
enum NearestFails {
    Blocked(SequenceError),
    Closed(Box<Closed>),
}

/// A PTP's goals tried in turn, how each failed, and the nearest's failure.
struct Choice<'a> {
    robot: &'a Robot,
    req: &'a SequenceRequest,
    i: usize,
    from: Joints,
    cancel: &'a AtomicBool,
    tried: Vec<TriedGoal>,
    nearest_fails: Option<NearestFails>,
}

impl Choice<'_> {
    /// The PTP to `goal` (in configuration `c`, with its `warning`) and the runs after it, if
    /// its path is clear and they plan all the way; else None, its failure noted.
    fn goes_on(
        &mut self,
        c: Configuration,
        goal: Joints,
        warning: Option<String>,
    ) -> Result<Option<(Step, Pending)>, SequenceError> {
        let (robot, req, i) = (self.robot, self.req, self.i);
        check(self.cancel)?;
        let ptp = match ptp_move(robot, req, i, self.from, goal, warning, self.cancel) {
            Ok(ptp) => ptp,
            Err(e) if e.stops_a_partial_plan() => {
                self.tried.push(TriedGoal {
                    configuration: c,
                    segment: i,
                    code: e.code(),
                });
                self.nearest_fails.get_or_insert(NearestFails::Blocked(e));
                return Ok(None);
            }
            Err(e) => return Err(e),
        };
        let Onward { mut runs, failure } = Onward::after(robot, req, i, &ptp, self.cancel)?;
        let failure = match failure {
            None => return Ok(Some((ptp, runs))),
            // An invalid run is invalid from anywhere: it says so where it comes. (A run that
            // cannot start where this goal is, is this goal's failure.)
            Some(Err(e)) if !e.stops_a_partial_plan() && !starts_off(&e, i + 1) => {
                runs.push_back(Err(e));
                return Ok(Some((ptp, runs)));
            }
            Some(failure) => failure,
        };
        let (segment, code) = closes(&failure, i + 1);
        self.tried.push(TriedGoal {
            configuration: c,
            segment,
            code,
        });
        self.nearest_fails
            .get_or_insert(NearestFails::Closed(Box::new(Closed {
                ptp,
                runs,
                failure,
            })));
        Ok(None)
    }
}

/// A PTP, and the runs of LIN and CIRC segments after it if choosing its goal timed them. A
/// PTP to a pose that names no configuration arrives where it can go on (issue 23 point 2):
/// its path clear of the elbow constraints, and the Cartesian segments after it (up to the
/// next PTP or the end) planned all the way (a partial run does not count). Its nearest goal
/// first, as a PTP alone; else the goal in each other configuration, nearest in joint distance
/// first. Where none goes on, the nearest goal's failure comes where it happens, as
/// [`SequenceError::NoGoalGoesOn`] with how each configuration tried fails.
fn time_ptp_then(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: &Target,
    goal: &Target,
    configuration: Option<Configuration>,
    cancel: &AtomicBool,
) -> Result<(Step, Pending), SequenceError> {
    if configuration.is_some() || matches!(goal, Target::Joints(_)) {
        let ptp = time_ptp(robot, req, i, at, goal, configuration, cancel)?;
        return Ok((ptp, VecDeque::new()));
    }
    let (from, nearest, warning) = ptp_ends(robot, req, i, at, goal, None)?;
    let chosen = configuration_of(robot, &nearest);
    let mut choice = Choice {
        robot,
        req,
        i,
        from,
        cancel,
        tried: Vec::new(),
        nearest_fails: None,
    };
    if let Some(done) = choice.goes_on(chosen, nearest, warning)? {
        return Ok(done);
    }
    let distance = |q: &Joints| (0..7).map(|j| (q[j] - from[j]).powi(2)).sum::<f64>().sqrt();
    // The other configurations' goals, nearest first; those without one are tried too, and
    // said last.
    let (mut others, mut unreachable) = (Vec::new(), Vec::new());
    for c in Configuration::ALL.into_iter().filter(|&c| c != chosen) {
        match ptp_ends(robot, req, i, at, goal, Some(c)) {
            Ok((_, q, w)) => others.push((distance(&q), c, q, w)),
            Err(e) if e.stops_a_partial_plan() => unreachable.push(TriedGoal {
                configuration: c,
                segment: i,
                code: e.code(),
            }),
            Err(e) => return Err(e),
        }
    }
    others.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, c, q, w) in others {
        if let Some(done) = choice.goes_on(c, q, w)? {
            return Ok(done);
        }
    }
    let Choice {
        mut tried,
        nearest_fails,
        ..
    } = choice;
    tried.extend(unreachable);
    let wrap = |nearest: SequenceError| SequenceError::NoGoalGoesOn {
        nearest: Box::new(nearest),
        tried: tried.clone(),
    };
    match nearest_fails.expect("the nearest goal is tried first") {
        NearestFails::Blocked(e) => Err(wrap(e)),
        NearestFails::Closed(closed) => {
            let Closed {
                ptp,
                mut runs,
                failure,
            } = *closed;
            runs.push_back(match failure {
                Ok(mut partial) => {
                    partial.stop = partial.stop.map(|(reached, why)| (reached, wrap(why)));
                    Ok(partial)
                }
                Err(e) => Err(wrap(e)),
            });
            Ok((ptp, runs))
        }
    }
}

/// The joints a segment starts from at `at`: the joints, or the strategy's at a pose.
fn first_joints(
    robot: &Robot,
    at: &Target,
    req: &SequenceRequest,
) -> Result<Joints, SequenceError> {
    match *at {
        Target::Joints(q) => Ok(q),
        Target::Pose(p) => start_joints(robot, &p, req.arm_angle),
    }
}

/// Distance (m, and rad) below which a LIN's goal pose is where the robot's TCP is.
pub(super) const SAME_POSE: f64 = 1e-9;

/// The joints `at`, if `segment` is a LIN whose goal is where they are: the same joints, or
/// their TCP pose to SAME_POSE.
pub(super) fn still(robot: &Robot, at: &Target, segment: &Segment) -> Option<Joints> {
    let (Target::Joints(q), Segment::Lin { goal, .. }) = (at, segment) else {
        return None;
    };
    let here = match goal {
        Target::Joints(g) => g == q,
        Target::Pose(p) => {
            let (dp, dr) = robot.tcp_pose(q).distance(p);
            dp < SAME_POSE && dr < SAME_POSE
        }
    };
    here.then_some(*q)
}

/// Plan and time the run of LIN and CIRC segments of `req` from segment `i`, starting at `at`:
/// under `allow_partial`, as far as the line planner gets along it.
pub(super) fn time_run(
    robot: &Robot,
    req: &SequenceRequest,
    i: usize,
    at: Target,
    cancel: &AtomicBool,
) -> Result<Step, SequenceError> {
    let last = run_end(&req.segments, i);
    if let Some(q) = still(robot, &at, &req.segments[i]).filter(|_| last == i) {
        // A lone LIN to where the robot is: it stays there, as a PTP to its joints would
        // (the line planner would be free to swing the elbow about a TCP that stays still).
        return Ok(Step {
            timed: Timed::Ptp {
                motion: Box::new(JointMove::fastest(q, q, &req.limits)),
                configuration: configuration_of(robot, &q),
                kind: SegmentKind::Lin,
            },
            end: q,
            last: i,
            stop: None,
            warning: None,
        });
    }
    let (curve, mut legs) = run_curve(robot, &at, &req.segments, i, last)?;
    let goal = match req.segments[last] {
        Segment::Lin { goal, .. } => goal,
        Segment::Circ { goal, .. } => Target::Pose(goal),
        Segment::Ptp { .. } => unreachable!("a run ends with a LIN or a CIRC"),
    };
    let mut request = line_request(robot, at, &goal, curve, &req.elbow_constraints);
    request.allow_partial = req.allow_partial;
    request.stop_margin = req.stop_margin;
    let planned = plan_path(robot, &request, cancel).map_err(|e| located_on(&legs, e))?;
    let reach = planned.reach;
    let stop = planned.failure.map(|why| {
        let why = located_on(&legs, why);
        // The plan stops at rest in the leg it reaches (inside its blend, if it gets that far:
        // the blend stays in its summary), and the legs after it are not reached.
        let reached = leg_index(&legs, reach);
        legs.truncate(reached + 1);
        let leg_start = reached.checked_sub(1).map_or(0.0, |k| legs[k].end);
        let leg = &mut legs[reached];
        if leg.blend.is_some_and(|(_, start)| reach <= start) {
            leg.blend = None;
        }
        let along = ((reach - leg_start) / (leg.end - leg_start)).clamp(0.0, 1.0);
        (
            (leg.segment as f64 + along) / req.segments.len() as f64,
            why,
        )
    });
    // The grid is the line planner's (strictly increasing s): TOPP refuses only a path that a
    // joint's limits hold still, said of the segment.
    let path = planned.grid;
    // Timed on a grid finer than the joints' (TIMING_SPLIT says why).
    let grid = path.refined(TIMING_SPLIT);
    // The TCP's rates are only needed under its limits.
    let tcp = if req.cartesian.any() {
        tcp_rates(&request, &grid)
    } else {
        Vec::new()
    };
    let tcp_path = TcpPath {
        limits: req.cartesian,
        rates: &tcp,
    };
    let tcp_path = req.cartesian.any().then_some(&tcp_path);
    let timing = match &req.jerk {
        Some(jerk) => topp_jerk_limited(&grid, &req.limits, jerk, tcp_path),
        None => topp_limited(&grid, &req.limits, tcp_path),
    }
    .map_err(|e| match e {
        PlanError::Invalid { detail, .. } => SequenceError::Invalid {
            what: format!("segments/{i}"),
            detail,
        },
        e => located_on(&legs, e),
    })?;
    let end = path.joints[path.joints.len() - 1];
    // Of the line planner's warnings only the stop's concerns a sequence (its run is timed
    // under the sequence's own limits).
    let warning = planned
        .warnings
        .iter()
        .find(|w| w.starts_with(STOP_MARGIN_WARNING))
        .map(|w| format!("segment {last}: {w}"));
    let timed = Timed::Path(Box::new(TimedPath {
        request,
        path,
        timing,
        tcp,
        configuration: planned.configuration,
        legs,
        reach,
    }));
    Ok(Step {
        timed,
        end,
        last,
        stop,
        warning,
    })
}

/// The segment of `legs` (a timed path's) at its s: the first that ends at or after it.
pub(super) fn leg_at(legs: &[LegSpan], s: f64) -> usize {
    legs[leg_index(legs, s)].segment
}

/// The index in `legs` of the leg at s: the first that ends at or after it (else the last).
pub(super) fn leg_index(legs: &[LegSpan], s: f64) -> usize {
    legs.iter()
        .position(|l| s <= l.end)
        .unwrap_or(legs.len() - 1)
}

/// A path's line planner failure, located on the segment where it happens (its first if the
/// failure has no place on the path).
pub(super) fn located_on(legs: &[LegSpan], error: PlanError) -> SequenceError {
    let segment = error
        .location_s()
        .map_or(legs[0].segment, |s| leg_at(legs, s));
    located(segment, error)
}
