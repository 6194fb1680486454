//! The one continuity check every plan passes, whatever its strategy: between each two
//! waypoints the strategy's own rule ([`Rule`]) says what the arm angle is, and the joints along
//! that motion must not jump.
//!
//! The check is the doubling test, carried on until the steps are negligible: the segments
//! between waypoints are halved, level by level, and at each level the largest joint step must
//! shrink, to at most SHRINK times the level before's plus JUMP_TOLERANCE (at the first level)
//! or DEEPER_TOLERANCE (deeper), and to RESOLVED_SHRINK times once the pieces are shorter than
//! the planner's resolution, RESOLVED_LENGTH. A continuous path passes: its steps halve with
//! the pieces once the pieces resolve it, and shrink, if more slowly, before (a wrist or an
//! elbow near its singularity moves fast over a short stretch, which 100 waypoints may not
//! resolve where 1000 do), until every piece's step is below JUMP_TOLERANCE or the piece is
//! small (SMOOTH_STEP) and halves as a smooth one does. A jump (a joint through its +-pi stop,
//! a pass through a shoulder or wrist singularity, an arm angle that leaps) keeps its size
//! however small the piece, and is located to LOCATE_S in s. So does a sweep of the joints
//! faster than FLIP_RATE at the planner's resolution where [`Sweeps`] says: a fixed arm angle
//! within millimetres of the base axis, where the arm angle's reference turns by pi, or the arm
//! plane held next to a shoulder or wrist singularity that the given joints at an end sit by
//! (q2 = 1e-4: q1 and q3 turn a radian against each other within 1e-4 of s), which no time law
//! can follow and whose steps shrink at some waypoint counts and not at others.
//!
//! Whether a path passes is so decided at the check's own resolution, down to LOCATE_S, and
//! not at the waypoints' (issue 23 point 4): the waypoints only say where the halving begins.

use std::rc::Rc;

use super::band::LOCATE_S;
use super::error::PlanError;
use super::sample::{Sample, SampleRef, Samples};
use super::trajectory::JointPath;
use crate::kinematics::Joints;

/// A joint step (rad) that is never taken for a jump.
pub const JUMP_TOLERANCE: f64 = 1e-3;
/// A smooth piece's halves: at most this fraction of its step (plus half JUMP_TOLERANCE).
const DOUBLED: f64 = 0.55;
/// At each level the largest step must be at most this fraction of the level before's (plus
/// JUMP_TOLERANCE at the first level, DEEPER_TOLERANCE deeper) while the pieces are longer than
/// RESOLVED_LENGTH: a fast but continuous motion that they do not resolve yet (a wrist or an
/// elbow near its singularity at an end of the line) shrinks by 0.8 to 0.9 a level there. A
/// jump's steps do not shrink.
const SHRINK: f64 = 0.9;
/// The planner's own resolution (in s): pieces this short must shrink their steps as a
/// resolved motion does, to at most RESOLVED_SHRINK of the level before's (0.5 once resolved,
/// 0.71 at a square root, where a band opens from nothing). A sweep that they still do not
/// resolve (a joint turned by a radian within millimetres of a shoulder singularity) is a jump
/// to the arm, and refused as one, however many waypoints the request asks for.
const RESOLVED_LENGTH: f64 = 1e-3;
/// See RESOLVED_LENGTH.
const RESOLVED_SHRINK: f64 = 0.72;
/// The fastest a joint may turn over pieces at the planner's resolution (rad per unit of s):
/// a quarter radian within a thousandth of the path (half a millimetre of a half-metre line) is
/// a flip to the arm, whether or not the pieces resolve it, and is refused as a jump, unless it
/// moves as at a square-root point (a band opening from nothing, see [`square_root_point`]).
const FLIP_RATE: f64 = 250.0;
/// Waypoints whose mean step is over this (rad) are coarse by choice (2 or 3 waypoints for a
/// large motion): the joints need not move uniformly, or even monotonically, between them, so
/// the first COARSE_LEVELS levels (pieces down to 1/16 of a segment) do not judge them; a jump
/// still fails the deeper levels.
const RESOLVED_STEP: f64 = 0.2;
/// See RESOLVED_STEP.
const COARSE_LEVELS: usize = 4;
/// At each deeper level the largest step may be at most SHRINK times the level before's plus
/// this (rad): a continuous path whose rate is unbounded at a point (a band that opens from
/// nothing, where the arm angle grows as a square root) halves its steps there by 0.71 only,
/// which over the few milliradians such a point moves the joints is this much.
const DEEPER_TOLERANCE: f64 = 5e-3;
/// A piece whose halves' steps are at most DOUBLED times its own (plus half the tolerance)
/// halves as a continuous path does, and, if its step is at most this (rad), is taken as smooth
/// and not halved further.
const SMOOTH_STEP: f64 = 0.05;

/// A strategy's arm angle, and the joints there, at a sample `to` between two waypoints, from
/// the arm angle `psi` at the sample `from` before it: the rule the strategy applies at every
/// waypoint, so that checking it between waypoints checks what doubling the waypoints would
/// give.
pub(crate) type Rule<'a> = dyn Fn(&Sample, f64, &Sample) -> (f64, Joints) + 'a;

/// Where a joint path jumps.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Jump {
    /// The first waypoint after the jump.
    pub waypoint: usize,
    /// Where (s, to LOCATE_S).
    pub s: f64,
    /// The joints that jump (1-based).
    pub joints: Vec<usize>,
}

/// The joints (1-based) that step by more than `over` from `a` to `b`: those that jump.
fn stepping(a: &Joints, b: &Joints, over: f64) -> Vec<usize> {
    (0..7)
        .filter(|&j| (a[j] - b[j]).abs() > over)
        .map(|j| j + 1)
        .collect()
}

fn largest_step(a: &Joints, b: &Joints) -> f64 {
    (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
}

/// A sample: a waypoint's, borrowed, or one made here (between waypoints, or a waypoint's
/// made again where the samples are not kept), shared by the two pieces it ends (a sample is
/// over a kilobyte: pieces must not copy it).
#[derive(Clone)]
enum At<'a> {
    Waypoint(&'a Sample),
    Made(Rc<Sample>),
}

impl std::ops::Deref for At<'_> {
    type Target = Sample;
    fn deref(&self) -> &Sample {
        match self {
            At::Waypoint(s) => s,
            At::Made(s) => s,
        }
    }
}

/// One end of a piece: its sample, arm angle and joints.
#[derive(Clone)]
struct End<'a> {
    sample: At<'a>,
    psi: f64,
    q: Joints,
}

/// Where a joint sweep faster than FLIP_RATE is refused as a jump.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sweeps {
    /// Anywhere: for a strategy whose rule holds the arm angle in the thesis' reference (fixed,
    /// a fraction, the largest margin), which turns by pi where the wrist nears the base axis:
    /// the joints then sweep at the rule's whim, and the arm flips.
    Refused,
    /// Within GIVEN_END_REACH of an end whose joints are given (`start`, `goal`): for the
    /// continuous strategy, which joins the arm plane and keeps off singularities. Next to
    /// given joints by a shoulder or wrist singularity the arm plane they fix makes q1 turn
    /// against q3 (or q5 against q7) a radian within 1e-4 of s, which no timing can follow;
    /// elsewhere a fast motion left is the geometry's own (a wrist near its singularity at a
    /// free end), which every path there makes, and is held to the shrinking steps alone.
    NearGiven {
        /// Whether the start's joints are given.
        start: bool,
        /// Whether the goal's joints are given.
        goal: bool,
    },
}

impl Sweeps {
    /// Whether a sweep over the piece from s = `a` to `b` is refused.
    fn refused(self, a: f64, b: f64) -> bool {
        match self {
            Sweeps::Refused => true,
            Sweeps::NearGiven { start, goal } => {
                (start && a <= GIVEN_END_REACH) || (goal && b >= 1.0 - GIVEN_END_REACH)
            }
        }
    }
}

/// How near (in s) to an end whose joints are given a sweep of the continuous strategy is
/// refused ([`Sweeps::NearGiven`]).
const GIVEN_END_REACH: f64 = 0.01;

/// The first jump of `path` (at the waypoints `samples`), if any.
/// `middles[k - 1]` is the path parameter halfway in time between waypoints k - 1 and k;
/// `sample_at` gives the samples between waypoints (one out of reach is an error); `cancelled`
/// is asked once per level.
pub(crate) fn find_jump(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    samples: &Samples<'_>,
    middles: &[f64],
    path: &JointPath,
    rule: &Rule<'_>,
    sweeps: Sweeps,
    cancelled: &dyn Fn() -> Result<(), PlanError>,
) -> Result<Option<Jump>, PlanError> {
    let end = |k: usize| End {
        sample: match samples.get(k) {
            SampleRef::Kept(sample) => At::Waypoint(sample),
            SampleRef::Made(sample) => At::Made(Rc::from(sample)),
        },
        psi: path.psi[k],
        q: path.q[k],
    };
    let (n, ss) = (samples.len(), samples.ss());
    let step = |k: usize| largest_step(&path.q[k - 1], &path.q[k]);
    let mut largest = (1..n).map(step).fold(0.0, f64::max);
    // Coarse by choice: the waypoints' steps are large on average, not only somewhere (a sweep
    // within a few segments of an otherwise resolved plan is judged at every level).
    let mean = (1..n).map(step).sum::<f64>() / (n - 1).max(1) as f64;
    // (waypoint after, start, end) of each piece still above the tolerance, below the
    // waypoints' level (at theirs, the pieces are the segments whose samples are made only
    // where a segment is judged: most are not).
    let mut pieces: Vec<(usize, End<'_>, End<'_>)> = Vec::new();
    let coarse = mean > RESOLVED_STEP;
    let mut first = true;
    let mut level = 0;
    // The largest step the pieces taken as smooth would have at this level, had they been
    // halved on (as their own halving says, by half a level).
    let mut smooth: f64 = 0.0;
    while largest > JUMP_TOLERANCE {
        cancelled()?;
        let mut next = Vec::with_capacity(2 * pieces.len());
        smooth *= 0.5;
        let level_pieces: Box<dyn Iterator<Item = (usize, End<'_>, End<'_>)>> = if first {
            Box::new(
                (1..n)
                    .filter(|&k| step(k) > JUMP_TOLERANCE && ss[k] - ss[k - 1] > LOCATE_S)
                    .map(|k| (k, end(k - 1), end(k))),
            )
        } else {
            Box::new(std::mem::take(&mut pieces).into_iter())
        };
        for (k, a, b) in level_pieces {
            let step = largest_step(&a.q, &b.q);
            if step <= JUMP_TOLERANCE {
                continue;
            }
            let length = b.sample.s - a.sample.s;
            if length <= RESOLVED_LENGTH
                && step > FLIP_RATE * length
                && sweeps.refused(a.sample.s, b.sample.s)
                && !square_root_point(sample_at, rule, &a, &b)?
            {
                // Resolved, and still this fast: a flip to the arm.
                return Ok(Some(Jump {
                    waypoint: k,
                    s: locate(sample_at, rule, a.clone(), b.clone())?,
                    joints: stepping(&a.q, &b.q, FLIP_RATE * length),
                }));
            }
            if length <= LOCATE_S {
                // As small as pieces get: a step still over DEEPER_TOLERANCE here is a jump
                // (a continuous motion that fast is a flip to the arm); a smaller one, the
                // tail of a square root, may be.
                if step > DEEPER_TOLERANCE {
                    return Ok(Some(Jump {
                        waypoint: k,
                        s: b.sample.s,
                        joints: stepping(&a.q, &b.q, DEEPER_TOLERANCE),
                    }));
                }
                continue;
            }
            let s = if first {
                middles[k - 1]
            } else {
                0.5 * (a.sample.s + b.sample.s)
            };
            let mid = middle(sample_at, rule, &a, s)?;
            let halves = largest_step(&a.q, &mid.q).max(largest_step(&mid.q, &b.q));
            if step <= SMOOTH_STEP && halves <= DOUBLED * step + 0.5 * JUMP_TOLERANCE {
                // Smooth: it halves as a continuous path does, and a jump hidden in it would
                // be under (DOUBLED - 1/2) / (1 - DOUBLED) of its step, about 6 mrad.
                smooth = smooth.max(halves);
                continue;
            }
            next.push((k, a, mid.clone()));
            next.push((k, mid, b));
        }
        level += 1;
        // A piece whose steps shrink as a square root does is continuous (a band opening
        // from a point, see square_root_point): it is not halved on.
        let mut kept = Vec::with_capacity(next.len());
        for piece in next {
            if largest_step(&piece.1.q, &piece.2.q) > RESOLVED_SHRINK * largest + JUMP_TOLERANCE
                && square_root_point(sample_at, rule, &piece.1, &piece.2)?
            {
                continue;
            }
            kept.push(piece);
        }
        let next = kept;
        let worst = next
            .iter()
            .max_by(|x, y| largest_step(&x.1.q, &x.2.q).total_cmp(&largest_step(&y.1.q, &y.2.q)));
        let Some((k, a, b)) = worst.cloned() else {
            break;
        };
        let shrink = if b.sample.s - a.sample.s > RESOLVED_LENGTH {
            SHRINK
        } else {
            RESOLVED_SHRINK
        };
        let bound = match (first, coarse) {
            (_, true) if level <= COARSE_LEVELS => f64::INFINITY,
            (true, false) => shrink * largest + JUMP_TOLERANCE,
            _ => shrink * largest + DEEPER_TOLERANCE,
        };
        first = false;
        let new_largest = largest_step(&a.q, &b.q).max(smooth);
        if largest_step(&a.q, &b.q) > bound {
            let joints = stepping(&a.q, &b.q, bound);
            let s = locate(sample_at, rule, a, b)?;
            return Ok(Some(Jump {
                waypoint: k,
                s,
                joints,
            }));
        }
        pieces = next;
        largest = new_largest;
    }
    Ok(None)
}

/// Where in the piece from `a` to `b` its joint step concentrates: halve it, keeping the half
/// with the larger step, until it is LOCATE_S long or its step is negligible.
fn locate(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    rule: &Rule<'_>,
    mut a: End<'_>,
    mut b: End<'_>,
) -> Result<f64, PlanError> {
    while b.sample.s - a.sample.s > LOCATE_S && largest_step(&a.q, &b.q) > JUMP_TOLERANCE {
        let mid = middle(sample_at, rule, &a, 0.5 * (a.sample.s + b.sample.s))?;
        if largest_step(&a.q, &mid.q) >= largest_step(&mid.q, &b.q) {
            b = mid;
        } else {
            a = mid;
        }
    }
    Ok(b.sample.s)
}

/// The end at `s` after `a`, by the strategy's rule.
fn middle<'a>(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    rule: &Rule<'_>,
    a: &End<'_>,
    s: f64,
) -> Result<End<'a>, PlanError> {
    let sample = Rc::new(sample_at(s)?);
    let (psi, q) = rule(&a.sample, a.psi, &sample);
    Ok(End {
        sample: At::Made(sample),
        psi,
        q,
    })
}

/// Levels of even subdivision (2^SQRT_LEVELS pieces) over which a window's steps are watched
/// to tell a square-root point from a jump or a sweep the waypoints do not resolve.
const SQRT_LEVELS: usize = 6;
/// What a window's largest step over 8 and over 2^SQRT_LEVELS equal pieces may be, as a
/// fraction of its whole step, at a square-root point: 8^-1/2 = 0.35 and 64^-1/2 = 0.125, within
/// the factor 1/sqrt(2)..2 of where s0 falls among the pieces and of the smooth motion beside
/// it. A jump keeps its whole step (1), a smooth motion falls as 1/8 and 1/64.
const SQRT_BANDS: [(f64, f64); 2] = [(0.2, 0.75), (0.04, 0.35)];

/// Whether the piece from `a` to `b` moves as at a square-root point: continuous, with a rate
/// that is unbounded at one s0 (a band that opens from a point, and the thesis' fraction of it,
/// psi_U = pi - c sqrt(s - s0)), so that doubling the waypoints keeps 1/sqrt(2) of the steps
/// there, not the half the doubling test asks. Its largest step over 2^L equal pieces falls as
/// 2^(-L/2) (SQRT_BANDS) at every scale: the window is cut into 2^SQRT_LEVELS pieces, judged,
/// and narrowed to the two pieces about the largest step (which hold s0), down to LOCATE_S. A
/// jump keeps its step at every scale; a sweep fast for the waypoints falls as a smooth motion
/// does once the pieces resolve it.
fn square_root_point(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    rule: &Rule<'_>,
    a: &End<'_>,
    b: &End<'_>,
) -> Result<bool, PlanError> {
    let n = 1usize << SQRT_LEVELS;
    let mut start = a.clone();
    let mut end_s = b.sample.s;
    let mut end_q = Some(b.q);
    while end_s - start.sample.s > LOCATE_S {
        let s0 = start.sample.s;
        let mut ends = Vec::with_capacity(n + 1);
        ends.push(start.clone());
        for i in 1..=n {
            let s = s0 + (end_s - s0) * i as f64 / n as f64;
            let mut next = middle(sample_at, rule, &ends[i - 1], s)?;
            if i == n {
                if let Some(q) = end_q {
                    next.q = q;
                }
            }
            ends.push(next);
        }
        let step = |i: usize, j: usize| largest_step(&ends[i].q, &ends[j].q);
        let most = |level: usize| {
            let stride = n >> level;
            (0..1usize << level)
                .map(|j| step(j * stride, (j + 1) * stride))
                .fold(0.0, f64::max)
        };
        let whole = most(0);
        // As small as a piece LOCATE_S long is let through with (see find_jump).
        if whole <= 2.0 * JUMP_TOLERANCE {
            return Ok(true);
        }
        for (level, (lo, hi)) in [3, SQRT_LEVELS].into_iter().zip(SQRT_BANDS) {
            let ratio = most(level) / whole;
            if ratio < lo || ratio > hi {
                return Ok(false);
            }
        }
        let worst = (0..n)
            .max_by(|&i, &j| step(i, i + 1).total_cmp(&step(j, j + 1)))
            .expect("n > 0");
        let first = worst.saturating_sub(1);
        start = ends[first].clone();
        end_s = ends[worst + 1].sample.s;
        end_q = None;
    }
    Ok(true)
}
