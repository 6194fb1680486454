//! The arm-angle strategies: each turns the sampled path into an arm angle and a joint vector
//! per waypoint for one configuration, or says why it cannot. None of them judges continuity:
//! [`super::continuity`] does that once, for every strategy.

use std::cell::Cell;
use std::f64::consts::PI;

use super::band::{Admissible, Band, Closure, GuardedLimits, continuation, track};
use super::continuity::Rule;
use super::error::PlanError;
use super::escape::{Escapes, Window};
use super::sample::{Sample, SampleRef, Samples, offsets};
use super::spline::{Partition, SMOOTHING_LENGTH, Spline, partition};
use super::trajectory::JointPath;
use std::borrow::Cow;

use super::search::{
    COARSE, COARSE_STEP, CORRIDOR, Ends, FINE, Found, KNOTS, KnotEval, Knots, SearchFailure, search,
};
use crate::kinematics::{
    Arc, Configuration, ConstraintsAt, ElbowConstraints, J2, J6, JointForm, JointLimits, Joints,
    Sign, max_margin_in_with, wrap_to_circle,
};

/// How close (rad) the followed band must come to the goal's arm angle for the goal joints to be
/// the path's continuation.
const GOAL_REACHED: f64 = 1e-9;
/// Knots of the exact fallback of the continuous strategy.
const FALLBACK_KNOTS: usize = 401;
/// Farthest (rad) the fallback's arm angle moves toward the band's middle from one of its
/// knots to the next: 4 rad over the whole path.
const STEER: f64 = 0.01;
/// How far inside the band's ends (rad) the fallback keeps its arm angle where the band is
/// wide enough.
const FALLBACK_INSET: f64 = 0.02;
/// Farthest (rad) a waypoint's interpolated arm angle may be moved into the band.
const MAX_NUDGE: f64 = 0.05;
/// How far inside the band (rad) a moved arm angle lands.
const NUDGE_INSET: f64 = 1e-9;

/// Why one configuration has no path.
#[derive(Debug, Clone)]
pub(crate) enum Failure {
    /// The band followed ended (`None`: it was empty at `s`, the start of the path or of the
    /// strategy's search).
    Closed(Option<Closure>, f64),
    /// A fixed arm angle leaves the limits, or violates constraints, at `waypoint`.
    Fixed {
        waypoint: usize,
        /// The arm angle held there (the strategy's value, or a given end's).
        arm_angle: f64,
        joints: Vec<usize>,
        constraints: Vec<usize>,
    },
    /// The path would jump (see [`super::continuity`]).
    Jump(super::continuity::Jump),
    /// The goal's arm angle (from the goal joints) is not reached within the band.
    Goal,
}

impl Failure {
    /// How far along the path (s) it got.
    pub fn reach(&self, ss: &[f64]) -> f64 {
        match self {
            Failure::Closed(Some(c), _) => c.s_dead,
            Failure::Closed(None, s) => *s,
            Failure::Fixed { waypoint, .. } => ss[*waypoint],
            Failure::Jump(j) => j.s,
            Failure::Goal => 1.0,
        }
    }
}

/// What every strategy works from.
pub(crate) struct Context<'a> {
    /// The sample at any s of the path (None where out of reach).
    pub sample_at: &'a dyn Fn(f64) -> Option<Sample>,
    /// The waypoints.
    pub samples: &'a Samples<'a>,
    /// The robot's limits.
    pub limits: &'a JointLimits,
    /// The planner's guarded limits.
    pub guard: &'a GuardedLimits,
    /// The elbow constraints, in the model's base frame.
    pub constraints: &'a ElbowConstraints,
}

impl<'a> Context<'a> {
    /// The band of configuration `c` under `limits` and the constraints.
    fn band(&self, limits: &'a JointLimits, c: Configuration) -> Band<'a> {
        Band {
            limits,
            constraints: self.constraints,
            configuration: c,
        }
    }

    /// What is violated at `sample` by arm angle `psi` with joints `q`: the joints outside the
    /// robot's limits (1-based) and the constraints (indices); `None` if nothing is.
    fn violations(
        &self,
        sample: &Sample,
        psi: f64,
        q: &Joints,
    ) -> Option<(Vec<usize>, Vec<usize>)> {
        let joints = outside(self.limits, q);
        let admissible = Admissible {
            limits: self.limits,
            constraints: self.constraints,
        };
        let constraints = admissible.violated(&sample.ik, psi);
        (!joints.is_empty() || !constraints.is_empty()).then_some((joints, constraints))
    }
}

/// The joints of `configuration` at `psi` that leave `limits` (1-based).
pub(crate) fn outside(limits: &JointLimits, q: &Joints) -> Vec<usize> {
    limits.violations(q).iter().map(|v| v.joint).collect()
}

/// A strategy's joint path and the rule it follows between waypoints.
pub(crate) type Attempt<'a> = Result<(JointPath, Box<Rule<'a>>), Failure>;

/// A constant arm angle: refused at the first waypoint where a joint leaves its limits or a
/// constraint is violated.
pub(crate) fn fixed<'a>(cx: &Context<'_>, c: Configuration, value: f64) -> Attempt<'a> {
    let mut path = JointPath::with_capacity(cx.samples.len());
    for (k, sample) in cx.samples.iter().enumerate() {
        let q = sample.ik.solve(value, c);
        if let Some((joints, constraints)) = cx.violations(&sample, value, &q) {
            return Err(Failure::Fixed {
                waypoint: k,
                arm_angle: value,
                joints,
                constraints,
            });
        }
        path.push(value, q);
    }
    Ok((
        path,
        Box::new(move |_, _, to| (value, to.ik.solve(value, c))),
    ))
}

/// How a followed path chooses its arm angle in the arc it follows: from the sample, the arc
/// and the previous arm angle carried here (None at the first waypoint).
pub(crate) type Pick<'a> = dyn Fn(&Sample, Arc, Option<f64>) -> f64 + 'a;

/// The fallback's choice at each of its knots (evenly spaced in s, `offsets` their arm-plane
/// offsets): at the first the band's middle (unless the start is given); then the arm angle
/// carried on, moved toward its target by at most STEER per knot and kept inside the arc
/// (FALLBACK_INSET from its ends, or a quarter of its width where it is narrower). The target is
/// the band's middle, or with a goal arm angle the arm plane turning evenly in s from the
/// start's to the goal's, which the last knot takes where the band holds it. (The middle itself
/// leaps where a limit cuts into the arc, and a spline through leaping knots swings; this moves
/// only where the band or the goal makes it.)
struct Steer<'a> {
    offsets: &'a [f64],
    /// The arm plane (phi) at the first knot, once known.
    first: Cell<Option<f64>>,
    /// The goal's arm angle.
    goal: Option<f64>,
}

impl Steer<'_> {
    fn pick(&self, sample: &Sample, arc: Arc, continued: Option<f64>) -> f64 {
        let last = self.offsets.len() - 1;
        let k = ((sample.s * last as f64).round() as usize).min(last);
        let middle = arc.at(0.5);
        let Some(p) = continued else {
            self.first.set(Some(middle + self.offsets[0]));
            return middle;
        };
        let target = match (self.goal, self.first.get()) {
            (Some(g), Some(first)) => {
                let goal = first + wrap_to_circle(g + self.offsets[last] - first);
                wrap_to_circle(first + sample.s * (goal - first) - self.offsets[k])
            }
            _ => middle,
        };
        if k == last && self.goal.is_some() && arc.contains(target) {
            return target;
        }
        let toward = p + wrap_to_circle(target - p).clamp(-STEER, STEER);
        arc.clamp(toward, FALLBACK_INSET.min(0.25 * arc.width()))
    }
}

/// Which arc of the band at the start a followed path begins in.
pub(crate) enum Start {
    /// The arc holding this arm angle, which is also the first one taken.
    At(f64),
    /// The arc holding this arm angle (or the nearest), from which `pick` chooses.
    Near(f64),
    /// The one holding the lowest feasible arm angle (the thesis' "first single interval" of
    /// eqs. 5.4 and 5.5, joined through +-pi where it reaches -pi).
    Lowest,
    /// The arc holding the arm angle of largest margin.
    BestMargin,
}

/// The limits the max-margin strategy measures its margin against: the guarded limits, with
/// q2 and q6 also kept from 0 on the side the configuration's sign leaves open, so that the
/// distance to the shoulder and wrist singularities (axes 1 and 3, or 5 and 7, aligned) counts
/// as a margin beside the distance to a stop. A continuous function of psi, so its maximum
/// moves continuously wherever it is unique.
fn margin_limits(guard: &JointLimits, c: Configuration) -> JointLimits {
    let mut m = *guard;
    for (j, sign) in [(J2, c.shoulder), (J6, c.wrist)] {
        if sign == Sign::Positive {
            m.lower[j] = m.lower[j].max(0.0);
        } else {
            m.upper[j] = m.upper[j].min(0.0);
        }
    }
    m
}

/// The arm angle of largest margin in `arc` and that margin: the joints' (and the
/// singularities'), or the constraints' scaled clearance where smaller.
fn best_in(
    forms: &[JointForm; 7],
    margins: &JointLimits,
    at: &ConstraintsAt<'_>,
    arc: Arc,
) -> (f64, f64) {
    let (psi, m) = if at.is_empty() {
        max_margin_in_with(forms, margins, arc.lo, arc.hi, |_| f64::INFINITY)
    } else {
        max_margin_in_with(forms, margins, arc.lo, arc.hi, |psi| {
            at.margin(wrap_to_circle(psi))
        })
    };
    (wrap_to_circle(psi), m)
}

/// Follow one band component waypoint by waypoint under `limits`, choosing psi in it with
/// `pick(sample, arc, continued)` (`continued`: the previous waypoint's arm angle carried to
/// this one, None at the first); the first waypoint takes the arc `start` says, each later one the arc that
/// continues the previous one through the arm plane (tracked in between where the band moved
/// past its own width).
pub(crate) fn follow<'s>(
    cx: &Context<'_>,
    samples: impl ExactSizeIterator<Item = SampleRef<'s>>,
    band: &Band<'_>,
    start: Start,
    pick: &Pick<'_>,
) -> Result<JointPath, Failure> {
    let mut path = JointPath::with_capacity(samples.len());
    // The previous waypoint's arc, arm angle and sample (the only one a step looks back at).
    let mut previous: Option<(Arc, f64, SampleRef<'s>)> = None;
    for sample in samples {
        let (limits, c) = (band.limits, band.configuration);
        let here = band.at(&sample);
        let arc = match &previous {
            None => match start {
                // The arc holding the lowest feasible arm angle: the one through -pi if any.
                Start::Lowest => here
                    .iter()
                    .copied()
                    .find(|a| a.contains(-PI))
                    .or(here.first().copied()),
                Start::At(v) => here.iter().copied().find(|a| a.contains(v)),
                Start::Near(v) => here
                    .iter()
                    .copied()
                    .min_by(|a, b| a.distance(v).total_cmp(&b.distance(v))),
                Start::BestMargin => {
                    let forms = sample.ik.joint_forms(c);
                    let margins = margin_limits(limits, c);
                    let at = band.constraints.at(&sample.ik);
                    here.iter()
                        .copied()
                        .map(|a| (a, best_in(&forms, &margins, &at, a).1))
                        .max_by(|x, y| x.1.total_cmp(&y.1))
                        .map(|(a, _)| a)
                }
            },
            Some((arc, psi, before)) => {
                let delta = sample.transport(before);
                let turned = arc.turned(delta);
                match continuation(&here, turned, Some(wrap_to_circle(psi + delta))) {
                    Some(a) => Some(a),
                    None => match track(cx.sample_at, band, before, *arc, &sample) {
                        Ok(a) => Some(a),
                        Err(closure) => return Err(Failure::Closed(Some(closure), sample.s)),
                    },
                }
            }
        };
        let Some(arc) = arc else {
            return Err(Failure::Closed(None, sample.s));
        };
        let psi = match (&start, &previous) {
            (Start::At(v), None) => *v,
            (_, None) => wrap_to_circle(pick(&sample, arc, None)),
            (_, Some((_, psi, before))) => {
                let continued = wrap_to_circle(psi + sample.transport(before));
                wrap_to_circle(pick(&sample, arc, Some(continued)))
            }
        };
        path.push(psi, sample.ik.solve(psi, c));
        previous = Some((arc, psi, sample));
    }
    Ok(path)
}

/// The arm angle `follow` takes at `to` after `psi` at `from`: `pick` in the arc continuing the
/// one that holds `psi` (the continued arm angle itself if the band has no such arc there).
fn follow_step(band: &Band<'_>, pick: &Pick<'_>, from: &Sample, psi: f64, to: &Sample) -> f64 {
    let delta = to.transport(from);
    let held = band
        .at(from)
        .into_iter()
        .min_by(|a, b| a.distance(psi).total_cmp(&b.distance(psi)));
    let continued = wrap_to_circle(psi + delta);
    held.and_then(|arc| continuation(&band.at(to), arc.turned(delta), Some(continued)))
        .map_or(continued, |arc| {
            wrap_to_circle(pick(to, arc, Some(continued)))
        })
}

/// The thesis' eqs. (5.4) and (5.5): psi = psi_L + f (psi_U - psi_L) of the band under the
/// joint limits alone, the lowest interval at the start and then the one continuing it.
pub(crate) fn fraction<'a>(cx: &Context<'a>, c: Configuration, f: f64) -> Attempt<'a> {
    let pick = move |_: &Sample, arc: Arc, _: Option<f64>| arc.at(f);
    let band = cx.band(cx.limits, c);
    let path = follow(cx, cx.samples.iter(), &band, Start::Lowest, &pick)?;
    Ok((
        path,
        Box::new(move |from, psi, to| {
            let p = follow_step(&band, &pick, from, psi, to);
            (p, to.ik.solve(p, c))
        }),
    ))
}

/// At each waypoint the arm angle of largest margin (limits and singularity) in the band
/// interval followed.
pub(crate) fn max_margin<'a>(cx: &Context<'a>, c: Configuration) -> Attempt<'a> {
    let limits = cx.guard.get();
    let margins = margin_limits(limits, c);
    let constraints = cx.constraints;
    let pick = move |sample: &Sample, arc: Arc, _: Option<f64>| {
        let at = constraints.at(&sample.ik);
        best_in(&sample.ik.joint_forms(c), &margins, &at, arc).0
    };
    let band = cx.band(limits, c);
    let path = follow(cx, cx.samples.iter(), &band, Start::BestMargin, &pick)?;
    Ok((
        path,
        Box::new(move |from, psi, to| {
            let p = follow_step(&band, &pick, from, psi, to);
            (p, to.ik.solve(p, c))
        }),
    ))
}

/// The continuous strategy's grid: the knots, their offsets and all 8 configurations on the
/// coarse grid at every COARSE_STEP-th knot.
pub(crate) struct Grid {
    samples: Vec<Sample>,
    offsets: Vec<f64>,
    coarse: Vec<KnotEval>,
    coarse_offsets: Vec<f64>,
    /// The elbow constraints every grid cell is judged by (the model's base frame).
    constraints: ElbowConstraints,
    /// The stretch of the path the knots span.
    window: Window,
}

impl Grid {
    /// The grid on KNOTS knots evenly spaced in s.
    pub fn new(
        sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
        guard: &GuardedLimits,
        constraints: &ElbowConstraints,
        window: Window,
        cancelled: &dyn Fn() -> Result<(), PlanError>,
    ) -> Result<Self, PlanError> {
        let samples = knot_samples(sample_at, KNOTS, window)?;
        let offsets = offsets(&samples);
        let admissible = Admissible {
            limits: guard.get(),
            constraints,
        };
        let mut coarse = Vec::with_capacity(KNOTS / COARSE_STEP + 1);
        for sample in samples.iter().step_by(COARSE_STEP) {
            cancelled()?;
            coarse.push(KnotEval::all(&sample.ik, &admissible, &COARSE));
        }
        Ok(Grid {
            coarse_offsets: offsets.iter().copied().step_by(COARSE_STEP).collect(),
            offsets,
            samples,
            coarse,
            constraints: constraints.clone(),
            window,
        })
    }

    /// The coarse search of configuration `cfg` between `ends`.
    pub fn coarse(&self, cfg: usize, ends: Ends) -> Result<Found, SearchFailure> {
        let knots = Knots {
            evals: &self.coarse,
            offsets: &self.coarse_offsets,
            spacing: COARSE_STEP as f64 / (KNOTS - 1) as f64,
        };
        search(&knots, cfg, ends)
    }

    /// The fine grid of configuration `cfg` at every knot, within `reach` fine cells of the
    /// path `phi` (at the coarse knots, in the continuous coordinate).
    fn fine(&self, guard: &JointLimits, cfg: usize, phi: &[f64], reach: usize) -> Vec<KnotEval> {
        let admissible = Admissible {
            limits: guard,
            constraints: &self.constraints,
        };
        self.samples
            .iter()
            .enumerate()
            .map(|(k, sample)| {
                let (i, rest) = (k / COARSE_STEP, k % COARSE_STEP);
                let f = rest as f64 / COARSE_STEP as f64;
                let centre = if rest == 0 {
                    phi[i]
                } else {
                    phi[i] + f * (phi[i + 1] - phi[i])
                };
                let cell = FINE.nearest(centre - self.offsets[k]);
                KnotEval::corridor(&sample.ik, &admissible, &FINE, cfg, cell, reach)
            })
            .collect()
    }
}

/// `count` samples evenly spaced in s over `window`.
fn knot_samples(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    count: usize,
    window: Window,
) -> Result<Vec<Sample>, PlanError> {
    (0..count)
        .map(|i| sample_at(window.s(i as f64 / (count - 1) as f64)))
        .collect()
}

/// The continuous strategy's path: the arm plane in the continuous coordinate phi, a quintic
/// smoothing spline in s of its values at the knots (so the joint path's jerk is continuous and
/// set by the path, not by the knots' noise), kept inside the band at every knot.
struct Corridor<'g> {
    knots: Cow<'g, [Sample]>,
    offsets: Cow<'g, [f64]>,
    phi: Spline,
    guard: JointLimits,
    constraints: &'g ElbowConstraints,
    configuration: Configuration,
    window: Window,
}

/// The offset at `sample` (phi = psi + offset) of the continuous coordinate that `offsets`
/// give at `knots`: each knot's offset continued to here (offset_knot - transport(knot ->
/// here)), averaged with the weights `p` of [`partition`] at the sample. The knots'
/// continuations differ at second order in the turn of the shoulder-wrist axis, smoothly from
/// knot to knot; averaged by a smooth partition that gives back what is linear in the knot's
/// index, the offset is as smooth as phi (a blend of two neighbours would put their difference,
/// divided by the knot spacing squared, into the arm angle's second derivative at every knot).
/// Beyond the first and last knots the continuations are extended linearly in the index.
fn offset_at(knots: &[Sample], offsets: &[f64], sample: &Sample, p: &Partition) -> f64 {
    let n = knots.len();
    let (first, weights) = (p.first(), &p.weights);
    let last = first + weights.len() as isize - 1;
    // The continuations of the knots within 0..n, each unwrapped next to the first's.
    let (lo, hi) = (first.max(0), last.min(n as isize - 1));
    let mut continued = [0.0; 6];
    let mut base = None;
    for i in lo..=hi {
        let c = offsets[i as usize] - sample.transport(&knots[i as usize]);
        let b = *base.get_or_insert(c);
        continued[(i - lo) as usize] = b + wrap_to_circle(c - b);
    }
    let at = |i: isize| continued[(i - lo) as usize];
    weights
        .iter()
        .zip(first..)
        .map(|(w, i)| {
            w * if i < lo {
                at(lo) + (i - lo) as f64 * (at(lo + 1) - at(lo))
            } else if i > hi {
                at(hi) + (i - hi) as f64 * (at(hi) - at(hi - 1))
            } else {
                at(i)
            }
        })
        .sum()
}

impl<'g> Corridor<'g> {
    /// The path fitted to `phi` at `knots` (with their `offsets`): where the fit at a knot
    /// leaves the band under `guard` and the constraints and the knot's own arm angle does
    /// not, the fit is pulled onto that knot.
    fn new(
        knots: Cow<'g, [Sample]>,
        offsets: Cow<'g, [f64]>,
        phi: &[f64],
        guard: JointLimits,
        constraints: &'g ElbowConstraints,
        configuration: Configuration,
        window: Window,
    ) -> Self {
        let admissible = Admissible {
            limits: &guard,
            constraints,
        };
        let keeps = |k: usize, value: f64| {
            let sample = &knots[k];
            let ik = &sample.ik;
            let weights = partition(knots.len(), window.x(sample.s));
            let p = wrap_to_circle(value - offset_at(&knots, &offsets, sample, &weights));
            admissible.admits(ik, p, &ik.solve(p, configuration))
        };
        let phi = Spline::smoothing(phi, SMOOTHING_LENGTH, &keeps);
        Corridor {
            knots,
            offsets,
            phi,
            guard,
            constraints,
            configuration,
            window,
        }
    }

    /// The arm angle at `sample` and the joints there: phi interpolated and turned into this
    /// sample's arm angles, moved inside the band where the band between two knots is narrower
    /// than the interpolated path (None where it is farther than MAX_NUDGE).
    fn psi_at(&self, sample: &Sample) -> Option<(f64, Joints)> {
        // The spline's knots are the corridor's: one partition for both.
        let weights = partition(self.knots.len(), self.window.x(sample.s));
        let offset = offset_at(&self.knots, &self.offsets, sample, &weights);
        let p = wrap_to_circle(self.phi.at_partition(&weights) - offset);
        let c = self.configuration;
        let q = sample.ik.solve(p, c);
        let band = Band {
            limits: &self.guard,
            constraints: self.constraints,
            configuration: c,
        };
        if band.admissible().admits(&sample.ik, p, &q) {
            return Some((p, q));
        }
        band.at(sample)
            .into_iter()
            .min_by(|a, b| a.distance(p).total_cmp(&b.distance(p)))
            .filter(|a| a.distance(p) <= MAX_NUDGE)
            .map(|arc| {
                let p = arc.clamp(p, NUDGE_INSET);
                (p, sample.ik.solve(p, c))
            })
    }
}

/// The arm angle a path that does not move the TCP keeps: the fixed ends' (one, or two that
/// agree); `None` if the TCP moves, no end is fixed, or the ends ask for a self-motion.
fn still_at(grid: &Grid, ends: Ends) -> Option<f64> {
    let first = &grid.samples.first()?.pose;
    let still = grid.samples.iter().all(|s| {
        let (dp, dr) = s.pose.distance(first);
        dp <= STILL && dr <= STILL
    });
    let psi = match (ends.start, ends.goal) {
        (Some(a), Some(b)) if wrap_to_circle(b - a).abs() <= STILL => a,
        (Some(a), None) | (None, Some(a)) => a,
        _ => return None,
    };
    still.then_some(psi)
}

/// How far (m, rad) the knots' poses (and two fixed arm angles) may be apart for a path that
/// does not move the TCP: the rounding of a line between two equal poses.
const STILL: f64 = 1e-12;

/// The continuous strategy for configuration `c`: the grid search at the knots, interpolated
/// to the waypoints in the continuous coordinate, each checked exactly (and moved inside the
/// band where the band between two knots is narrower than the interpolated path). Where the
/// grid cannot pass (a band narrower than a cell, or moving faster than the window), the band
/// is followed exactly instead, at its middle, on FALLBACK_KNOTS knots. Where `escapes` track a
/// given end, the path is theirs there, and the grid's window (and its search's ends) start
/// where they end.
pub(crate) fn continuous<'a>(
    cx: &Context<'_>,
    grid: &'a Grid,
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    c: Configuration,
    ends: Ends,
    coarse: Result<Found, SearchFailure>,
    escapes: &Escapes,
) -> Result<Attempt<'a>, PlanError> {
    let guard = cx.guard.get();
    let last = cx.samples.len() - 1;
    let given = ends;
    let ends = escapes.ends(ends);
    for (k, v) in [(0, given.start), (last, given.goal)] {
        if let Some(v) = v {
            let sample = cx.samples.get(k);
            if let Some((joints, constraints)) = cx.violations(&sample, v, &sample.ik.solve(v, c)) {
                return Ok(Err(Failure::Fixed {
                    waypoint: k,
                    arm_angle: v,
                    joints,
                    constraints,
                }));
            }
        }
    }
    let start = ends.start;
    let fine_search = |phi: &[f64], reach: usize| {
        let evals = grid.fine(guard, c.index(), phi, reach);
        let knots = Knots {
            evals: &evals,
            offsets: &grid.offsets,
            spacing: 1.0 / (KNOTS - 1) as f64,
        };
        search(&knots, c.index(), ends)
    };
    // Fine in the coarse path's corridor; where the corridor is too narrow, fine on the whole
    // circle. Where the TCP stays where it is and the ends fixed agree, nothing moves: the
    // arm angle stays the fixed one (the search's cells would put the knots between up to
    // half a cell off it, and the joints would wander by milliradians).
    let found = match still_at(grid, ends) {
        Some(psi) => Ok(Found {
            phi: grid.offsets.iter().map(|o| psi + o).collect(),
            cost: 0.0,
        }),
        None => coarse.and_then(|c| {
            fine_search(&c.phi, CORRIDOR).or_else(|_| fine_search(&c.phi, FINE.cells() / 2))
        }),
    };
    let corridor = match found {
        Ok(Found { phi, .. }) => Corridor::new(
            Cow::Borrowed(&grid.samples),
            Cow::Borrowed(&grid.offsets),
            &phi,
            *guard,
            &grid.constraints,
            c,
            grid.window,
        ),
        Err(failure) => {
            let dense = knot_samples(sample_at, FALLBACK_KNOTS, grid.window)?;
            let offsets = offsets(&dense);
            let steer = Steer {
                offsets: &offsets,
                first: Cell::new(start.map(|v| v + offsets[0])),
                goal: ends.goal,
            };
            // Start where the search's farthest path started.
            let begin = match (start, failure.first) {
                (Some(v), _) => Start::At(v),
                (None, Some(psi)) => Start::Near(psi),
                (None, None) => Start::BestMargin,
            };
            let band = cx.band(guard, c);
            let knots = dense.iter().map(SampleRef::Kept);
            let followed = follow(cx, knots, &band, begin, &|sample, arc, continued| {
                steer.pick(sample, arc, continued)
            });
            match followed {
                // Following the band's middle steers nowhere: a goal's arm angle elsewhere is
                // not reached.
                Ok(path)
                    if ends.goal.is_some_and(|g| {
                        let reached = path.psi[path.psi.len() - 1];
                        wrap_to_circle(reached - g).abs() > GOAL_REACHED
                    }) =>
                {
                    return Ok(Err(Failure::Goal));
                }
                Ok(path) => {
                    let mut phi: Vec<f64> = Vec::with_capacity(dense.len());
                    for (k, psi) in path.psi.iter().enumerate() {
                        let here = psi + offsets[k];
                        phi.push(match phi.last() {
                            None => here,
                            Some(&p) => p + wrap_to_circle(here - p),
                        });
                    }
                    Corridor::new(
                        Cow::Owned(dense),
                        Cow::Owned(offsets),
                        &phi,
                        *guard,
                        &grid.constraints,
                        c,
                        grid.window,
                    )
                }
                Err(f) => return Ok(Err(f)),
            }
        }
    };
    let mut path = JointPath::with_capacity(cx.samples.len());
    for (k, sample) in cx.samples.iter().enumerate() {
        let fixed = match k {
            0 => given.start,
            k if k == last => given.goal,
            _ => None,
        };
        let (p, q) = match (escapes.covering(sample.s), fixed) {
            (Some(escape), _) => escape.at(&sample),
            (None, Some(v)) => (v, sample.ik.solve(v, c)),
            (None, None) => match corridor.psi_at(&sample) {
                Some(found) => found,
                None => return Ok(Err(Failure::Closed(None, sample.s))),
            },
        };
        path.push(p, q);
    }
    let escapes = escapes.clone();
    Ok(Ok((
        path,
        Box::new(move |from, psi, to| {
            // Within a tracked stretch the branch goes on from the joints at `from`.
            let tracked = escapes
                .covering(to.s)
                .and_then(|e| e.step(&from.ik.solve(psi, c), to));
            tracked.unwrap_or_else(|| {
                corridor
                    .psi_at(to)
                    .unwrap_or_else(|| (psi, to.ik.solve(psi, c)))
            })
        }),
    )))
}
