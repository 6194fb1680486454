//! The one continuity check every plan passes, whatever its strategy: between each two
//! waypoints the strategy's own rule ([`Rule`]) says what the arm angle is, and the joints along
//! that motion must not jump.
//!
//! The check is the doubling test itself, carried on until the steps are negligible: the
//! segments between waypoints are halved, level by level, and at each level the largest joint
//! step must be at most RESOLVED times the level before's plus JUMP_TOLERANCE. A continuous
//! path passes, since its steps halve with the pieces, until every piece's step is below
//! JUMP_TOLERANCE. A jump (a joint through its +-pi stop, a pass through a shoulder or wrist
//! singularity, an arm angle that leaps) keeps its size however small the piece, and is located
//! to LOCATE_S in s. So does a sweep of the joints that the waypoints do not resolve (a fixed
//! arm angle within millimetres of the base axis, where the arm angle's reference turns by pi):
//! doubling the waypoints would not halve its steps either.

use std::rc::Rc;

use super::band::LOCATE_S;
use super::error::PlanError;
use super::sample::Sample;
use super::strategies::JointPath;
use crate::kinematics::{Configuration, Joints};

/// A joint step (rad) that is never taken for a jump.
pub const JUMP_TOLERANCE: f64 = 1e-3;
/// A half-segment's joint step may be at most this fraction of the plan's largest step.
const RESOLVED: f64 = 0.75;

/// A strategy's arm angle at a sample `to` between two waypoints, from the arm angle `psi` at
/// the sample `from` before it: the rule the strategy applies at every waypoint, so that
/// checking it between waypoints checks what doubling the waypoints would give.
pub(crate) type Rule<'a> = dyn Fn(&Sample, f64, &Sample) -> f64 + 'a;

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

fn largest_step(a: &Joints, b: &Joints) -> f64 {
    (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
}

/// A sample: a waypoint's, borrowed, or one made between waypoints, shared by the two pieces
/// it ends (a sample is over a kilobyte: pieces must not copy it).
#[derive(Clone)]
enum At<'a> {
    Waypoint(&'a Sample),
    Between(Rc<Sample>),
}

impl std::ops::Deref for At<'_> {
    type Target = Sample;
    fn deref(&self) -> &Sample {
        match self {
            At::Waypoint(s) => s,
            At::Between(s) => s,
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

/// The first jump of `path` (for `configuration`, at the waypoints `samples`), if any.
/// `middles[k - 1]` is the path parameter halfway in time between waypoints k - 1 and k;
/// `sample_at` gives the samples between waypoints (one out of reach is an error).
pub(crate) fn find_jump(
    sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
    samples: &[Sample],
    middles: &[f64],
    path: &JointPath,
    configuration: Configuration,
    rule: &Rule<'_>,
) -> Result<Option<Jump>, PlanError> {
    let end = |k: usize| End {
        sample: At::Waypoint(&samples[k]),
        psi: path.psi[k],
        q: path.q[k],
    };
    // (waypoint after, start, end) of each piece still above the tolerance.
    let mut pieces: Vec<(usize, End<'_>, End<'_>)> = (1..samples.len())
        .map(|k| (k, end(k - 1), end(k)))
        .collect();
    let mut largest = pieces
        .iter()
        .map(|(_, a, b)| largest_step(&a.q, &b.q))
        .fold(0.0, f64::max);
    let mut first = true;
    while largest > JUMP_TOLERANCE {
        let mut next = Vec::with_capacity(2 * pieces.len());
        for (k, a, b) in pieces {
            // A piece LOCATE_S long whose step stays above the tolerance without failing the
            // bound is a jump of at most about 2 JUMP_TOLERANCE: let it be.
            if largest_step(&a.q, &b.q) <= JUMP_TOLERANCE || b.sample.s - a.sample.s <= LOCATE_S {
                continue;
            }
            let s = if first {
                middles[k - 1]
            } else {
                0.5 * (a.sample.s + b.sample.s)
            };
            let mid = middle(sample_at, rule, configuration, &a, s)?;
            next.push((k, a, mid.clone()));
            next.push((k, mid, b));
        }
        first = false;
        let bound = RESOLVED * largest + JUMP_TOLERANCE;
        let worst = next
            .iter()
            .max_by(|x, y| largest_step(&x.1.q, &x.2.q).total_cmp(&largest_step(&y.1.q, &y.2.q)));
        let Some((k, a, b)) = worst.cloned() else {
            break;
        };
        let new_largest = largest_step(&a.q, &b.q);
        if new_largest > bound {
            let joints = (0..7)
                .filter(|&j| (a.q[j] - b.q[j]).abs() > bound)
                .map(|j| j + 1)
                .collect();
            let s = locate(sample_at, rule, configuration, a, b)?;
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
    c: Configuration,
    mut a: End<'_>,
    mut b: End<'_>,
) -> Result<f64, PlanError> {
    while b.sample.s - a.sample.s > LOCATE_S && largest_step(&a.q, &b.q) > JUMP_TOLERANCE {
        let mid = middle(sample_at, rule, c, &a, 0.5 * (a.sample.s + b.sample.s))?;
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
    c: Configuration,
    a: &End<'_>,
    s: f64,
) -> Result<End<'a>, PlanError> {
    let sample = Rc::new(sample_at(s)?);
    let psi = rule(&a.sample, a.psi, &sample);
    let q = sample.ik.solve(psi, c);
    Ok(End {
        sample: At::Between(sample),
        psi,
        q,
    })
}
