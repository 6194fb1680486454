//! What a line plan is: its waypoints, its figures of merit, and the timing that builds them
//! from a joint path; a [`LazyPlan`] builds its waypoints only when they are asked for.

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::error::PlanError;
use super::path::LinePath;
use super::rates::Rates;
use super::request::{DurationPolicy, LineRequest};
use super::sample::Samples;
use super::time_law::TimeLaw;
use super::trajectory::{
    Counted, Figures, JointPath, Summary, Waypoint, in_robot, long_travel, rates_in_robot,
};
use crate::kinematics::{
    Configuration, ElbowConstraints, IntervalSet, JointLimits, Joints, Robot, SrsRobot,
    feasible_intervals, flange_pose,
};

/// Relative slack on the stretched duration, so the speeds at it are within the limits after
/// rounding.
const DURATION_SLACK: f64 = 1e-12;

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
    /// The limits of the band the strategy followed (in the DH model's angles): the joint
    /// limits for `fraction`, the planner's guarded ones otherwise.
    pub band_limits: JointLimits,
    /// How far along the line (s) the plan goes: 1 for a whole plan, the last good waypoint's
    /// s for a partial one (with [`crate::planning::LineRequest::allow_partial`]).
    pub fraction: f64,
    /// Why a partial plan stops: the error the whole line fails with. None for a whole plan.
    pub failure: Option<PlanError>,
    /// The elbow constraints of the band, in the model's base frame.
    pub band_constraints: ElbowConstraints,
}

impl Plan {
    /// The feasible arm angles of the plan's configuration at `waypoint`: the band the strategy
    /// followed there. `robot` is the one planned for by [`crate::planning::plan_robot`] (an
    /// empty set for a pose it cannot reach, which a plan for it never holds).
    pub fn band_at(&self, robot: &Robot, waypoint: &Waypoint) -> IntervalSet {
        robot.ik(&waypoint.pose).map_or_else(
            |_| IntervalSet::empty(),
            |ik| {
                let joints = feasible_intervals(
                    &ik,
                    &self.band_limits,
                    robot.configuration(self.configuration),
                );
                if self.band_constraints.is_empty() {
                    joints
                } else {
                    joints.intersect(self.band_constraints.at(&ik).intervals())
                }
            },
        )
    }
}

/// A plan whose waypoints are built when they are asked for, from what the planner keeps of
/// each: its s, time, joints, arm angle, elbow and rates in s (a [`Seed`], 232 bytes, where a
/// [`Waypoint`] is 320 and its JSON 700), the pose made again from the line. Its figures,
/// duration and failure are known: only the waypoints are not built. A 100 000-waypoint plan
/// is so written out, or streamed, without being held whole, and a stream gives back what it
/// has sent ([`LazyPlan::release_before`]); [`LazyPlan::into_plan`] builds them all.
#[derive(Debug, Clone)]
pub struct LazyPlan {
    /// The plan without its waypoints (`waypoints` is empty).
    head: Plan,
    source: Source,
}

/// Bytes a [`LazyPlan`] holds per waypoint not yet released.
pub const SEED_BYTES: usize = size_of::<Seed>();

/// Waypoints to a chunk of a [`LazyPlan`]'s seeds: what a stream gives back at once (about
/// 240 KB).
const CHUNK: usize = 1024;

/// What one waypoint is built from.
#[derive(Debug, Clone, Copy)]
struct Seed {
    /// s on the part of the line planned (the pose's).
    s: f64,
    /// s on the whole line (the waypoint's).
    line_s: f64,
    /// Time (s).
    t: f64,
    /// Normalised time t / duration.
    tau: f64,
    psi: f64,
    q: Joints,
    /// dq/ds and d2q/ds2.
    rates: Rates,
    elbow: Vector3<f64>,
}

/// Items in chunks of CHUNK (the last fewer), from chunk `released` on: those before are given
/// back.
#[derive(Debug, Clone)]
struct Chunks<T> {
    /// How many items, given back or not.
    len: usize,
    chunks: VecDeque<Box<[T]>>,
    released: usize,
}

impl<T> Chunks<T> {
    /// Item `k`, not released.
    fn get(&self, k: usize) -> &T {
        let chunk = (k / CHUNK)
            .checked_sub(self.released)
            .expect("a waypoint not yet released");
        &self.chunks[chunk][k % CHUNK]
    }

    /// Give back the whole chunks before item `k`.
    fn release_before(&mut self, k: usize) {
        while (self.released + 1) * CHUNK <= k && self.chunks.pop_front().is_some() {
            self.released += 1;
        }
    }
}

/// What the waypoints of a [`LazyPlan`] are built from: the line planner's seeds, or the
/// waypoints themselves where another planner built them (a time-optimal line's, sampled by
/// the sequence planner, in the robot's terms already).
// One per plan, its size no matter: boxing the seeds would only make the answer that holds a
// plan or a sequence lopsided instead.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Source {
    Seeds(Seeds),
    Built(Chunks<Waypoint>),
}

/// The line planner's seeds of a plan's waypoints, and what builds waypoints from them.
#[derive(Debug, Clone)]
struct Seeds {
    /// The line planned (the part of it the plan covers), in the model's base frame.
    path: LinePath,
    law: TimeLaw,
    duration: f64,
    /// How far along the whole line (its s) the part planned ends.
    reach: f64,
    seeds: Chunks<Seed>,
    /// The joints the first and the last waypoint have exactly (given joints, the model's).
    model_ends: [Option<Joints>; 2],
    /// The robot whose terms the waypoints are in, with the joints its ends have exactly (its
    /// own); None for the model's.
    robot: Option<(Robot, [Option<Joints>; 2])>,
}

/// `v` without its items from `from` on, the memory they took given back.
fn cut<T>(v: &mut Vec<T>, from: usize) {
    v.truncate(from);
    v.shrink_to_fit();
}

/// The joint path of a plan at one of its waypoints: the joints and their first two
/// derivatives in s of the whole line, what a time law makes velocities and accelerations of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PathJoints {
    /// s on the whole line.
    pub s: f64,
    pub joints: Joints,
    /// dq/ds.
    pub first: Joints,
    /// d2q/ds2.
    pub second: Joints,
}

impl Seeds {
    /// The seeds of the waypoints at `part`, with `joints`, `rates` and `elbows`, timed by
    /// `law` over `duration`: built chunk by chunk from the last, each taken off the ends of
    /// the vectors it comes from, so that the two are never held whole together.
    fn new(
        path: LinePath,
        law: TimeLaw,
        duration: f64,
        part: &Part,
        joints: JointPath,
        mut rates: Vec<Rates>,
        mut elbows: Vec<Vector3<f64>>,
    ) -> Self {
        let len = joints.q.len();
        let JointPath { mut psi, mut q } = joints;
        let mut chunks = VecDeque::with_capacity(len.div_ceil(CHUNK));
        for from in (0..len).step_by(CHUNK).rev() {
            let to = (from + CHUNK).min(len);
            let chunk: Box<[Seed]> = (from..to)
                .map(|k| Seed {
                    s: part.ss[k],
                    line_s: part.line_s[k],
                    t: part.t(k, duration),
                    tau: part.tau(k),
                    psi: psi[k],
                    q: q[k],
                    rates: rates[k],
                    elbow: elbows[k],
                })
                .collect();
            cut(&mut psi, from);
            cut(&mut q, from);
            cut(&mut rates, from);
            cut(&mut elbows, from);
            chunks.push_front(chunk);
        }
        Seeds {
            path,
            law,
            duration,
            reach: part.reach,
            seeds: Chunks {
                len,
                chunks,
                released: 0,
            },
            model_ends: [None, None],
            robot: None,
        }
    }

    /// The joints given exactly at waypoint `k` (`ends`' first or last), if any.
    fn end(&self, k: usize, ends: &[Option<Joints>; 2]) -> Option<Joints> {
        match k {
            0 => ends[0],
            k if k == self.seeds.len - 1 => ends[1],
            _ => None,
        }
    }

    fn waypoint(&self, k: usize) -> Waypoint {
        let seed = self.seeds.get(k);
        let (velocities, accelerations) =
            tau_rates(self.law, seed.tau, &seed.rates).over(self.duration);
        let mut w = Waypoint {
            index: k,
            t: seed.t,
            s: seed.line_s,
            pose: self.path.pose(seed.s),
            arm_angle: seed.psi,
            joints: self.end(k, &self.model_ends).unwrap_or(seed.q),
            elbow: seed.elbow,
            velocities,
            accelerations,
        };
        self.in_robot_terms(k, &mut w);
        w
    }

    /// `w` (waypoint `k`'s) in the robot's terms, if the plan is in a robot's.
    fn in_robot_terms(&self, k: usize, w: &mut Waypoint) {
        if let Some((robot, ends)) = &self.robot {
            in_robot(robot, w);
            if let Some(q) = self.end(k, ends) {
                w.joints = q;
            }
        }
    }

    fn path_joints(&self, k: usize) -> PathJoints {
        let seed = self.seeds.get(k);
        // The rates are in s of the part planned, which is the whole line's over `reach`.
        let reach = self.reach;
        let mut first = seed.rates.first.map(|x| x / reach);
        let mut second = seed.rates.second.map(|x| x / (reach * reach));
        let mut joints = self.end(k, &self.model_ends).unwrap_or(seed.q);
        if let Some((robot, ends)) = &self.robot {
            joints = self
                .end(k, ends)
                .unwrap_or(robot.from_model_joints(&joints));
            rates_in_robot(robot, &mut first);
            rates_in_robot(robot, &mut second);
        }
        PathJoints {
            s: seed.line_s,
            joints,
            first,
            second,
        }
    }
}

impl LazyPlan {
    /// The plan without its waypoints (its `waypoints` is empty).
    pub fn head(&self) -> &Plan {
        &self.head
    }

    pub(crate) fn head_mut(&mut self) -> &mut Plan {
        &mut self.head
    }

    /// How many waypoints.
    pub fn len(&self) -> usize {
        match &self.source {
            Source::Seeds(seeds) => seeds.seeds.len,
            Source::Built(built) => built.len,
        }
    }

    /// Whether there are none (never: a plan has at least 2 waypoints).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// How many waypoints are held (as seeds, or built): all but those released.
    pub fn held(&self) -> usize {
        let released = match &self.source {
            Source::Seeds(seeds) => seeds.seeds.released,
            Source::Built(built) => built.released,
        };
        self.len().saturating_sub(released * CHUNK)
    }

    /// Waypoint `k`'s time (s); `k` not released.
    pub fn t(&self, k: usize) -> f64 {
        match &self.source {
            Source::Seeds(seeds) => seeds.seeds.get(k).t,
            Source::Built(built) => built.get(k).t,
        }
    }

    /// A plan whose waypoints another planner has built (in the terms they are answered in):
    /// `head` without waypoints, and them.
    pub(crate) fn built(head: Plan, waypoints: Vec<Waypoint>) -> Self {
        let len = waypoints.len();
        let mut chunks = VecDeque::with_capacity(len.div_ceil(CHUNK));
        let mut rest = waypoints.into_iter();
        loop {
            let chunk: Box<[Waypoint]> = rest.by_ref().take(CHUNK).collect();
            if chunk.is_empty() {
                break;
            }
            chunks.push_back(chunk);
        }
        LazyPlan {
            head,
            source: Source::Built(Chunks {
                len,
                chunks,
                released: 0,
            }),
        }
    }

    /// Give back the seeds of the waypoints before `k` (whole chunks of them): they can no
    /// longer be built. A stream calls this as it sends.
    pub fn release_before(&mut self, k: usize) {
        match &mut self.source {
            Source::Seeds(seeds) => seeds.seeds.release_before(k),
            Source::Built(built) => built.release_before(k),
        }
    }

    /// Waypoint `k` (below [`LazyPlan::len`], not released), built: the same as
    /// [`LazyPlan::into_plan`]'s.
    pub fn waypoint(&self, k: usize) -> Waypoint {
        match &self.source {
            Source::Seeds(seeds) => seeds.waypoint(k),
            Source::Built(built) => built.get(k).clone(),
        }
    }

    /// The waypoints in order, each built as it is taken (none released).
    pub fn waypoints(&self) -> impl Iterator<Item = Waypoint> + '_ {
        (0..self.len()).map(|k| self.waypoint(k))
    }

    /// The plan with all its waypoints built (none released).
    pub fn into_plan(self) -> Plan {
        let waypoints = self.waypoints().collect();
        Plan {
            waypoints,
            ..self.head
        }
    }

    /// The line planner's joint path at waypoint `k` (not released): the joints and their
    /// derivatives in s, whatever the time law; in the terms the waypoints are.
    pub(crate) fn path_joints(&self, k: usize) -> PathJoints {
        self.seeds().path_joints(k)
    }

    /// The line planner's seeds (a plan it made has them).
    fn seeds(&self) -> &Seeds {
        match &self.source {
            Source::Seeds(seeds) => seeds,
            Source::Built(_) => panic!("a plan another planner built has no joint path in s"),
        }
    }

    fn seeds_mut(&mut self) -> &mut Seeds {
        match &mut self.source {
            Source::Seeds(seeds) => seeds,
            Source::Built(_) => panic!("a plan another planner built has no joint path in s"),
        }
    }

    /// Waypoint `k`'s joints as the strategy planned them (the model's, before given ends).
    pub(crate) fn planned_joints(&self, k: usize) -> Joints {
        self.seeds().seeds.get(k).q
    }

    /// The first (`k` = 0) or last waypoint has the model's joints `q` exactly.
    pub(crate) fn give_end(&mut self, k: usize, q: Joints) {
        self.seeds_mut().model_ends[usize::from(k != 0)] = Some(q);
    }

    /// The plan in `robot`'s terms (its poses and elbows in the world, its joints, rates and
    /// configuration; the model's plan in), its first and last waypoints with `ends` exactly.
    pub(crate) fn in_robot(mut self, robot: Robot, ends: [Option<Joints>; 2]) -> Self {
        self.seeds_mut().robot = Some((robot, ends));
        self
    }
}

/// Where the plan's figures and timing come from.
pub(crate) struct Finished<'a> {
    pub req: &'a LineRequest,
    pub path: &'a LinePath,
    pub robot: &'a SrsRobot,
    pub configuration: Configuration,
    pub samples: &'a Samples<'a>,
    pub joints: JointPath,
    /// dq/ds and d2q/ds2 at each waypoint.
    pub rates: Vec<Rates>,
    /// The same at more times (tau, rates), where the waypoints are too few to find the
    /// fastest instant: checked against the speed limits, not reported.
    pub checked_times: Vec<(f64, Rates)>,
    /// The limits of the band the strategy followed.
    pub band_limits: JointLimits,
    /// The stretch of the line planned: each waypoint's normalised time and s.
    pub part: &'a Part,
    /// The elbow constraints of the band, in the model's base frame.
    pub band_constraints: ElbowConstraints,
}

/// The stretch of a line a plan covers, the time law it is timed by, and when it passes each
/// waypoint: the whole line, or its start up to a waypoint of the whole line's (a partial
/// plan), with the whole line's waypoints and s up to there, timed afresh to stop there.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Part {
    /// The time law s(t) of the part.
    pub law: TimeLaw,
    /// How far along the whole line (its s) the part ends.
    pub reach: f64,
    /// Each waypoint's s on the part (s of the line over `reach`; the last exactly 1).
    pub ss: Vec<f64>,
    /// Each waypoint's s on the whole line.
    pub line_s: Vec<f64>,
    /// Each waypoint's normalised time t / duration: None for evenly spaced times.
    taus: Option<Vec<f64>>,
    /// The s on the part halfway in time between each two waypoints.
    pub middles: Vec<f64>,
}

impl Part {
    /// The whole line of `req` timed by `law`: its waypoints evenly spaced in time.
    pub fn whole(req: &LineRequest, law: TimeLaw) -> Self {
        let ss = req.path_parameters(law);
        Part {
            law,
            reach: 1.0,
            line_s: ss.clone(),
            ss,
            taus: None,
            middles: req.middle_parameters(law),
        }
    }

    /// The start of the `whole` line up to its waypoint `last` (at least 1), with the whole
    /// line's waypoints and the points between them that its continuity is checked at, timed
    /// by the whole line's law from rest to rest over the part.
    pub fn until(whole: &Part, last: usize) -> Self {
        let law = whole.law;
        let line_s = &whole.line_s[..=last];
        let reach = line_s[last];
        let ss: Vec<f64> = (0..=last)
            .map(|k| if k == last { 1.0 } else { line_s[k] / reach })
            .collect();
        Part {
            law,
            reach,
            taus: Some(ss.iter().map(|&s| law.tau(s)).collect()),
            ss,
            line_s: line_s.to_vec(),
            middles: whole.middles[..last].iter().map(|s| s / reach).collect(),
        }
    }

    /// Waypoint `k`'s normalised time.
    fn tau(&self, k: usize) -> f64 {
        match &self.taus {
            Some(taus) => taus[k],
            None => k as f64 / (self.ss.len() - 1) as f64,
        }
    }

    /// Waypoint `k`'s time (s) over `duration` (the last exactly `duration`).
    fn t(&self, k: usize, duration: f64) -> f64 {
        let n = self.ss.len();
        match &self.taus {
            _ if k == n - 1 => duration,
            Some(taus) => taus[k] * duration,
            None => k as f64 * (duration / (n - 1) as f64),
        }
    }
}

/// The joints' rates in normalised time tau = t / T at one waypoint: velocities are these over
/// T, accelerations `second` over T^2.
struct TauRates {
    first: Joints,
    second: Joints,
}

impl TauRates {
    /// The velocities and accelerations over a duration `t` (s).
    fn over(&self, t: f64) -> (Joints, Joints) {
        (self.first.map(|x| x / t), self.second.map(|x| x / (t * t)))
    }
}

fn tau_rates(law: TimeLaw, tau: f64, r: &Rates) -> TauRates {
    let (rate, accel) = (law.rate(tau), law.acceleration(tau));
    TauRates {
        first: r.first.map(|d| d * rate),
        second: std::array::from_fn(|j| r.second[j] * rate * rate + r.first[j] * accel),
    }
}

/// The shortest duration (s) at which the velocities and accelerations at the waypoints (and
/// the checked times between them) stay within the request's limits, and so do every chord
/// |q[k+1] - q[k]| / (t[k+1] - t[k]) between two waypoints (the speed a controller
/// interpolating them runs at, the mean of the path's between them) and every second
/// difference of three (the mean acceleration a controller sees over them); 0 without limits.
/// In normalised time a chord scales as 1/T and a second difference as 1/T^2.
fn minimum_duration(
    req: &LineRequest,
    tau: impl Iterator<Item = TauRates>,
    chords: impl Iterator<Item = (f64, Joints)> + Clone,
) -> f64 {
    let mut minimum: f64 = 0.0;
    for r in tau {
        if let Some(v) = req.limits.velocity {
            for (rate, limit) in r.first.iter().zip(v) {
                minimum = minimum.max(rate.abs() / limit);
            }
        }
        if let Some(a) = req.limits.acceleration {
            for (rate, limit) in r.second.iter().zip(a) {
                minimum = minimum.max((rate.abs() / limit).sqrt());
            }
        }
    }
    if let Some(v) = req.limits.velocity {
        for (dtau, step) in chords.clone() {
            for (dq, limit) in step.iter().zip(v) {
                minimum = minimum.max(dq.abs() / (dtau * limit));
            }
        }
    }
    if let Some(a) = req.limits.acceleration {
        for ((h0, d0), (h1, d1)) in chords.clone().zip(chords.skip(1)) {
            for j in 0..7 {
                let second = 2.0 * (d1[j] / h1 - d0[j] / h0) / (h0 + h1);
                minimum = minimum.max((second.abs() / a[j]).sqrt());
            }
        }
    }
    minimum * (1.0 + DURATION_SLACK)
}

impl Finished<'_> {
    /// Time the joint path, check its speeds and build the plan (its waypoints when asked for).
    pub fn plan(self) -> Result<LazyPlan, PlanError> {
        let Finished {
            req,
            path,
            robot,
            configuration,
            samples,
            joints,
            rates,
            checked_times,
            band_limits,
            part,
            band_constraints,
        } = self;
        let q = &joints.q;
        let n = q.len();
        // In normalised time, at the waypoints and the checked times: made when used, not kept.
        let tau = |k: usize| tau_rates(part.law, part.tau(k), &rates[k]);
        let between = || {
            checked_times
                .iter()
                .map(|(t, r)| tau_rates(part.law, *t, r))
        };
        // Each chord in normalised time: the step between two waypoints over their tau apart.
        let chords = (1..n).map(|k| {
            (
                part.tau(k) - part.tau(k - 1),
                std::array::from_fn(|j| q[k][j] - q[k - 1][j]),
            )
        });
        let minimum = minimum_duration(req, (0..n).map(tau).chain(between()), chords);
        let limited = req.limits.velocity.is_some() || req.limits.acceleration.is_some();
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
                        "duration stretched from {d:.6} s to {minimum:.6} s to respect the joint velocity and acceleration limits"
                    ));
                    minimum
                }
            },
            Some(d) => d,
            None if limited && minimum > 0.0 => minimum,
            None => 1.0,
        };
        let limits = robot.limits();
        let mut figures = Figures::new(part.law.starts_at_rest());
        // Too few waypoints to see the fastest instant: the maxima include the checked times.
        for r in between() {
            let (velocity, acceleration) = r.over(duration);
            figures.take_rates(&velocity, &acceleration);
        }
        let mut elbows = Vec::with_capacity(n);
        for (k, sample) in samples.iter().enumerate() {
            let (qk, psi) = (q[k], joints.psi[k]);
            let (velocity, acceleration) = tau(k).over(duration);
            figures.take(&Counted {
                joints: &qk,
                margin: limits.min_margin(&qk),
                model: &qk,
                arm_angle: psi,
                pose: None,
                velocities: &velocity,
                accelerations: &acceleration,
                error: flange_pose(robot, &qk).distance(&sample.pose),
            });
            elbows.push(sample.ik.elbow(psi));
        }
        // The line's length and rotation are its path's own, not its waypoints' chords.
        let summary = Summary {
            path_length: path.length(),
            rotation_angle: path.rotation_angle(),
            ..figures.summary()
        };
        // Against the goal pose's joints nearest the start, in any configuration: the joints a
        // move in joint space would take.
        let nearest = Robot::from(*robot)
            .nearest_within(
                &samples.get(n - 1).ik,
                &q[0],
                &Configuration::ALL,
                &IntervalSet::full(),
            )
            .into_iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
            .map_or(q[n - 1], |n| n.joints);
        warnings.extend(long_travel(&summary.joint_travel, &q[0], &nearest));
        warnings.extend(on_limits(limits, q));
        if part.law.starts_at_rest() && req.limits.acceleration.is_none() {
            warnings.push(
                "no joint acceleration limit bounds this plan: its accelerations are the time \
                 law's over the duration (give limits.joint_acceleration, or the robot's \
                 joint_acceleration_limits)"
                    .to_string(),
            );
        }
        if !part.law.starts_at_rest() {
            warnings.push(
                "the linear time law starts and stops with a velocity step, an unbounded \
                 acceleration: max_joint_acceleration is not reported (use trapezoidal or \
                 quintic to start and stop at rest)"
                    .to_string(),
            );
        }
        Ok(LazyPlan {
            head: Plan {
                configuration,
                duration,
                warnings,
                waypoints: Vec::new(),
                summary,
                band_limits,
                fraction: part.reach,
                failure: None,
                band_constraints,
            },
            source: Source::Seeds(Seeds::new(
                path.clone(),
                part.law,
                duration,
                part,
                joints,
                rates,
                elbows,
            )),
        })
    }
}

/// How close (rad) to its limit a joint is on it: a fraction of 0 or 1 puts the arm angle on
/// the band's edge, where a joint is at its limit to rounding.
const ON_LIMIT: f64 = 1e-9;

/// The warning that the joints `q` run on a limit of `limits` (within ON_LIMIT) at some
/// waypoints, naming the joints and how many waypoints: within the limits, but a controller
/// stops on its software limit there.
fn on_limits(limits: &JointLimits, q: &[Joints]) -> Option<String> {
    let on: Vec<(usize, usize)> = (0..7)
        .map(|j| {
            let count = q
                .iter()
                .filter(|qk| (qk[j] - limits.lower[j]).min(limits.upper[j] - qk[j]) <= ON_LIMIT)
                .count();
            (j + 1, count)
        })
        .filter(|&(_, count)| count > 0)
        .collect();
    if on.is_empty() {
        return None;
    }
    let each: Vec<String> = on
        .iter()
        .map(|(j, count)| format!("joint {j} at {count} of {} waypoints", q.len()))
        .collect();
    Some(format!(
        "the plan runs on a joint limit ({}, within {ON_LIMIT:e} rad of it): within the limits, but a controller stops on its software limit there (a fraction below 1 and above 0, or another strategy, keeps off it)",
        each.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use nalgebra::{Matrix3, Vector3};

    use super::super::line::plan_line_lazy;
    use super::super::request::LineRequest;
    use super::super::time_law::LineTiming;
    use super::*;
    use crate::kinematics::Pose;

    /// The X line in `n` waypoints.
    fn x_line(n: usize) -> LazyPlan {
        let at = |x: f64| Pose::new(Matrix3::identity(), Vector3::new(x, -0.6, 0.3));
        let mut req = LineRequest::new(at(0.2), at(-0.2));
        req.waypoints = n;
        plan_line_lazy(&SrsRobot::LWA, &req, &AtomicBool::new(false)).unwrap()
    }

    #[test]
    fn the_joint_path_in_s_is_the_waypoints_differentiated_whatever_the_law() {
        // The X line under the default trapezoidal law: its joint path in s against central
        // differences of its own waypoints' joints (h = 1e-3: errors ~h^2 |d3q/ds3|, ~1e-6), and
        // against the velocities and accelerations of the same line under the linear law over
        // 1 s, which are dq/ds and d2q/ds2 themselves.
        let n = 1001;
        let plan = x_line(n);
        let at = |x: f64| Pose::new(Matrix3::identity(), Vector3::new(x, -0.6, 0.3));
        let mut req = LineRequest::new(at(0.2), at(-0.2));
        req.waypoints = n;
        req.path_parameters = Some((0..n).map(|k| k as f64 / (n - 1) as f64).collect());
        let in_s = plan_line_lazy(&SrsRobot::LWA, &req, &AtomicBool::new(false)).unwrap();
        req.path_parameters = None;
        req.timing = LineTiming::Law(TimeLaw::Linear);
        req.duration = Some(1.0);
        let linear = plan_line_lazy(&SrsRobot::LWA, &req, &AtomicBool::new(false))
            .unwrap()
            .into_plan();
        let (mut first, mut second) = (0.0f64, 0.0f64);
        for k in 1..n - 1 {
            let p = in_s.path_joints(k);
            let w = &linear.waypoints[k];
            assert_eq!(p.s, w.s);
            assert_eq!(
                (p.joints, p.first, p.second),
                (w.joints, w.velocities, w.accelerations)
            );
            let (before, after) = (in_s.path_joints(k - 1), in_s.path_joints(k + 1));
            let h = 0.5 * (after.s - before.s);
            for j in 0..7 {
                let d1 = (after.joints[j] - before.joints[j]) / (2.0 * h);
                let d2 = (after.joints[j] - 2.0 * p.joints[j] + before.joints[j]) / (h * h);
                first = first.max((d1 - p.first[j]).abs());
                second = second.max((d2 - p.second[j]).abs());
            }
        }
        assert!(first < 1e-4 && second < 1e-2, "{first:e} {second:e}");
        // The law changes when the waypoints pass, not the path: halfway in time, the
        // trapezoidal plan is halfway along the same joint path.
        let mid = plan.path_joints(n / 2);
        assert!((mid.s - 0.5).abs() < 1e-12, "{}", mid.s);
        let same = in_s.path_joints(n / 2).joints;
        assert!(
            mid.joints
                .iter()
                .zip(same)
                .all(|(a, b)| (a - b).abs() < 1e-9)
        );
    }

    #[test]
    fn a_partial_plan_in_a_robots_terms_has_its_joint_path_in_the_whole_lines_s() {
        // The iiwa14 (joints that turn the other way) on a line that leaves its reach: the
        // joint path in s of the whole line, against the linear law over 1 s (whose partial
        // part runs over `reach` s, so its rates are dq/ds of the whole line's s too) and
        // against central differences of its joints before the stretch.
        let iiwa = crate::kinematics::model("iiwa14")
            .expect("the iiwa14 model")
            .robot();
        let q0 = [0.0, 0.5, 0.0, -1.0, 0.0, 0.8, 0.0];
        let start = iiwa.tcp_pose(&q0);
        let goal = Pose::new(start.rotation, start.position + Vector3::new(1.5, 0.0, 0.0));
        let n = 601;
        let mut req = LineRequest::new(start, goal);
        req.start_joints = Some(q0);
        req.allow_partial = true;
        req.waypoints = n;
        req.path_parameters = Some((0..n).map(|k| k as f64 / (n - 1) as f64).collect());
        let cancel = AtomicBool::new(false);
        let in_s = super::super::robot::plan_in_robot(&iiwa, &req, &cancel).unwrap();
        let reach = in_s.head().fraction;
        assert!(reach < 0.9 && in_s.head().failure.is_some(), "{reach}");
        req.path_parameters = None;
        req.timing = LineTiming::Law(TimeLaw::Linear);
        req.duration = Some(1.0);
        let linear = super::super::robot::plan_in_robot(&iiwa, &req, &cancel)
            .unwrap()
            .into_plan();
        assert_eq!(linear.waypoints.len(), in_s.len());
        let last = in_s.len() - 1;
        assert_eq!(in_s.path_joints(0).joints, q0);
        let mut first = 0.0f64;
        for k in 0..=last {
            let p = in_s.path_joints(k);
            let w = &linear.waypoints[k];
            assert_eq!((p.s, p.joints), (w.s, w.joints));
            for j in 0..7 {
                let scale = 1.0 + w.velocities[j].abs() + w.accelerations[j].abs();
                assert!(
                    (p.first[j] - w.velocities[j]).abs() < 1e-12 * scale,
                    "{k} {j}"
                );
                assert!(
                    (p.second[j] - w.accelerations[j]).abs() < 1e-12 * scale,
                    "{k} {j}"
                );
            }
            // Central differences away from where the arm stretches at the reach (its joints
            // turn like a square root there, which differences do not follow).
            if (1..last * 9 / 10).contains(&k) {
                let (before, after) = (in_s.path_joints(k - 1), in_s.path_joints(k + 1));
                for j in 0..7 {
                    let d1 = (after.joints[j] - before.joints[j]) / (after.s - before.s);
                    first = first.max((d1 - p.first[j]).abs() / (1.0 + p.first[j].abs()));
                }
            }
        }
        // The path turns fast this near its reach (d2q/ds2 ~ 400): differences over 1/600 of
        // s are within 1e-2 of it, where rates in the part's own s would be 1 / reach (13x) off.
        assert!(first < 1e-2, "{first:e}");
    }

    #[test]
    fn released_waypoints_are_given_back_in_whole_chunks() {
        let n = 2 * CHUNK + CHUNK / 2;
        let mut lazy = x_line(n);
        let whole = lazy.clone().into_plan();
        assert_eq!(whole.waypoints.len(), n);
        assert_eq!(lazy.held(), n);
        // Up to a waypoint inside the second chunk: the first chunk goes, the rest is built as
        // it was.
        lazy.release_before(CHUNK + 10);
        assert_eq!(lazy.held(), n - CHUNK);
        for k in [CHUNK, CHUNK + 10, n - 1] {
            assert_eq!(lazy.waypoint(k), whole.waypoints[k]);
        }
        lazy.release_before(n);
        assert_eq!(lazy.held(), n - 2 * CHUNK);
        assert_eq!(lazy.waypoint(n - 1), whole.waypoints[n - 1]);
    }

    #[test]
    #[should_panic(expected = "a waypoint not yet released")]
    fn a_released_waypoint_cannot_be_built() {
        let mut lazy = x_line(CHUNK + 2);
        lazy.release_before(CHUNK);
        lazy.waypoint(CHUNK - 1);
    }
}
