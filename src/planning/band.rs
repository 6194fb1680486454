//! The feasible arm-angle band along a path: the planner's guarded joint limits, arcs of the
//! circle, how a band continues from one sample to the next (through the arm plane, see
//! [`super::sample`]), and where a band closes.

use std::f64::consts::PI;

use super::sample::Sample;
use crate::kinematics::{
    Arc, ArmAngleIk, Configuration, ElbowConstraints, IntervalSet, JointLimits, Joints,
    feasible_intervals, joint_intervals, lift,
};

/// A joint whose limits reach +-pi would pass through its stop to cross the atan2 wrap, so the
/// planner keeps every joint this far (rad) inside +-pi: the wrap becomes a band edge.
pub const WRAP_GUARD: f64 = 1e-6;
/// How finely (in s) a band's closure is located.
pub const LOCATE_S: f64 = 1e-6;
/// How near (rad) a joint's own interval end must be to an end of the band to count as
/// blocking it.
const BLOCKING_TOLERANCE: f64 = 1e-6;

/// The robot's joint limits with every bound pulled inside (-pi + WRAP_GUARD, pi - WRAP_GUARD):
/// the limits the planner's own choices keep, so that no joint is taken through +-pi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GuardedLimits(JointLimits);

impl GuardedLimits {
    /// `limits`, guarded.
    pub fn new(limits: &JointLimits) -> Self {
        let mut g = *limits;
        for j in 0..7 {
            g.lower[j] = g.lower[j].max(-PI + WRAP_GUARD);
            g.upper[j] = g.upper[j].min(PI - WRAP_GUARD);
        }
        GuardedLimits(g)
    }

    /// The guarded limits as plain limits.
    pub fn get(&self) -> &JointLimits {
        &self.0
    }
}

/// The arcs of a set (a piece ending at pi joined to one starting at -pi), sorted by start.
pub(crate) fn arcs(set: &IntervalSet) -> Vec<Arc> {
    let mut a = set.arcs();
    a.sort_by(|x, y| x.lo.total_cmp(&y.lo));
    a
}

/// What the planner's arm angles must satisfy: joint limits and the elbow constraints (in the
/// model's base frame, where the samples' elbows are). The one place that decides whether an
/// arm angle at a sample is admissible: the bands, the search's grid, the nudge into the band
/// and the rules between waypoints all ask it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Admissible<'a> {
    /// The joint limits.
    pub limits: &'a JointLimits,
    /// The elbow constraints.
    pub constraints: &'a ElbowConstraints,
}

impl Admissible<'_> {
    /// The admissible arm angles of `configuration` at `ik`'s pose.
    pub fn intervals(&self, ik: &ArmAngleIk, configuration: Configuration) -> IntervalSet {
        let joints = feasible_intervals(ik, self.limits, configuration);
        if self.constraints.is_empty() || joints.is_empty() {
            return joints;
        }
        joints.intersect(self.constraints.at(ik).intervals())
    }

    /// The constraints violated by the arm angle `psi` at `ik`'s pose (their indices).
    pub fn violated(&self, ik: &ArmAngleIk, psi: f64) -> Vec<usize> {
        if self.constraints.is_empty() {
            return Vec::new();
        }
        self.constraints.at(ik).violated(psi)
    }

    /// Whether the joints `q` at arm angle `psi` at `ik`'s pose are admissible.
    pub fn admits(&self, ik: &ArmAngleIk, psi: f64, q: &Joints) -> bool {
        self.limits.violations(q).is_empty() && self.violated(ik, psi).is_empty()
    }
}

/// The feasible arm angles of one configuration under some limits and constraints.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Band<'a> {
    /// The limits.
    pub limits: &'a JointLimits,
    /// The elbow constraints.
    pub constraints: &'a ElbowConstraints,
    /// The configuration.
    pub configuration: Configuration,
}

impl<'a> Band<'a> {
    /// What it admits.
    pub fn admissible(&self) -> Admissible<'a> {
        Admissible {
            limits: self.limits,
            constraints: self.constraints,
        }
    }

    /// Its arcs at `sample`, sorted by start.
    pub fn at(&self, sample: &Sample) -> Vec<Arc> {
        arcs(&self.admissible().intervals(&sample.ik, self.configuration))
    }
}

/// The arc of `arcs` that continues `previous` (already turned into this sample's arm angles):
/// the one overlapping it most, preferring one that holds `psi` if given.
pub(crate) fn continuation(arcs: &[Arc], previous: Arc, psi: Option<f64>) -> Option<Arc> {
    arcs.iter()
        .copied()
        .filter(|a| a.overlap(previous) >= 0.0)
        .max_by(|x, y| {
            let key = |a: &Arc| (psi.is_some_and(|p| a.contains(p)), a.overlap(previous));
            let (kx, ky) = (key(x), key(y));
            kx.0.cmp(&ky.0).then(kx.1.total_cmp(&ky.1))
        })
}

/// Where a band ended: alive as `arc` at `s_alive`, gone by `s_dead`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Closure {
    /// The last path parameter at which the band was alive.
    pub s_alive: f64,
    /// The band's arc there.
    pub arc: Arc,
    /// The first path parameter at which it is gone.
    pub s_dead: f64,
}

/// Follow the band arc `arc` at sample `from` to sample `to`, subdividing where it moves faster
/// than its own width between the two: the arc it has become at `to`, or where it ended.
pub(crate) fn track(
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    band: &Band<'_>,
    from: &Sample,
    arc: Arc,
    to: &Sample,
) -> Result<Arc, Closure> {
    let turned = arc.turned(to.transport(from));
    if let Some(next) = continuation(&band.at(to), turned, None) {
        return Ok(next);
    }
    let closure = Closure {
        s_alive: from.s,
        arc,
        s_dead: to.s,
    };
    if to.s - from.s <= LOCATE_S {
        return Err(closure);
    }
    let Some(mid) = sample_at(0.5 * (from.s + to.s)) else {
        return Err(closure);
    };
    let arc = track(sample_at, band, from, arc, &mid)?;
    track(sample_at, band, &mid, arc, to)
}

/// What closes a band: the joints (1-based) and the constraints (indices).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Blocking {
    /// Joints whose limits bound it.
    pub joints: Vec<usize>,
    /// Elbow constraints that bound it.
    pub constraints: Vec<usize>,
}

/// Where the band that is alive as `closure.arc` at `closure.s_alive` ends before
/// `closure.s_dead`, by bisection to LOCATE_S in s: (s of the closure, what blocks it just
/// before).
pub(crate) fn locate_closure(
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    band: &Band<'_>,
    closure: Closure,
) -> (f64, Blocking) {
    let Closure {
        s_alive,
        mut arc,
        mut s_dead,
    } = closure;
    let Some(mut alive) = sample_at(s_alive) else {
        return (s_dead, Blocking::default());
    };
    while s_dead - alive.s > LOCATE_S {
        let Some(mid) = sample_at(0.5 * (alive.s + s_dead)) else {
            s_dead = 0.5 * (alive.s + s_dead);
            continue;
        };
        let turned = arc.turned(mid.transport(&alive));
        match continuation(&band.at(&mid), turned, None) {
            Some(next) => {
                alive = mid;
                arc = next;
            }
            None => s_dead = mid.s,
        }
    }
    (s_dead, blocking(&alive.ik, band, Some(arc)))
}

/// The joints and constraints whose own sets end at an end of `arc` (within
/// BLOCKING_TOLERANCE), or, with no arc (an empty band), whose own sets are empty or do not meet
/// the others': what bounds the band there.
pub(crate) fn blocking(ik: &ArmAngleIk, band: &Band<'_>, arc: Option<Arc>) -> Blocking {
    let forms = ik.joint_forms(band.configuration);
    let mut own: Vec<IntervalSet> = forms
        .iter()
        .enumerate()
        .map(|(j, form)| joint_intervals(form, j, band.limits))
        .collect();
    if !band.constraints.is_empty() {
        own.extend(band.constraints.at(ik).sets().iter().cloned());
    }
    let mut out = Blocking::default();
    for (k, set) in own.iter().enumerate() {
        if set.is_full() {
            continue;
        }
        let blocks = match arc {
            Some(arc) => {
                set.is_empty()
                    || set.intervals().iter().any(|&(lo, hi)| {
                        [lo, hi].iter().filter(|e| e.abs() < PI).any(|&e| {
                            [arc.lo, arc.hi]
                                .iter()
                                .any(|&x| (lift(e, x - PI) - x).abs() < BLOCKING_TOLERANCE)
                        })
                    })
            }
            // Empty where it starts: one blocks if its own set is empty, or if without it the
            // others' sets would meet.
            None => {
                set.is_empty() || {
                    let rest = own
                        .iter()
                        .enumerate()
                        .filter(|&(i, _)| i != k)
                        .fold(IntervalSet::full(), |acc, (_, s)| acc.intersect(s));
                    !rest.is_empty()
                }
            }
        };
        if blocks {
            if k < 7 {
                out.joints.push(k + 1);
            } else {
                out.constraints.push(k - 7);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guard_pulls_pi_limits_inside() {
        let g = GuardedLimits::new(&JointLimits::TABLE_5_1);
        assert!(g.get().upper[0] < PI && g.get().lower[0] > -PI);
        assert_eq!(g.get().upper[1], JointLimits::TABLE_5_1.upper[1]);
        assert!(!g.get().is_unbounded(0));
    }

    #[test]
    fn arcs_overlap_across_pi() {
        let arc = |lo, hi| Arc { lo, hi };
        assert!(arc(3.0, 3.5).overlap(arc(-3.0, -2.5)) > 0.0);
        assert!(arc(0.0, 1.0).overlap(arc(2.0, 3.0)) < 0.0);
        assert_eq!(
            continuation(&[arc(0.0, 1.0), arc(2.0, 3.0)], arc(2.5, 2.8), None),
            Some(arc(2.0, 3.0))
        );
        assert!(arc(3.0, 3.5).contains(-3.0));
        assert!(!arc(0.0, 1.0).contains(1.5));
        assert!((arc(3.0, 3.5).turned(0.5).lo - (3.5 - 2.0 * PI)).abs() < 1e-15);
        assert!((arc(0.0, 1.0).distance(-0.25) - 0.25).abs() < 1e-15);
        assert!((arc(0.0, 1.0).clamp(2.0, 0.1) - 0.9).abs() < 1e-15);
        assert!((arc(0.0, 1.0).clamp(-0.5, 0.1) - 0.1).abs() < 1e-15);
        assert!((arc(0.0, 1.0).clamp(-3.0, 0.1) - 0.9).abs() < 1e-15);
    }
}
