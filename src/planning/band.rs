//! The feasible arm-angle band along a path: the planner's joint limits (no passing through
//! +-pi), arcs of the circle, the grid the continuous strategy searches, and where a band closes.

use std::f64::consts::PI;

use crate::kinematics::{
    ArmAngleIk, Configuration, IntervalSet, JointLimits, feasible_intervals, joint_intervals,
};

/// A joint whose limits reach +-pi would pass through its stop to cross the atan2 wrap, so the
/// planner keeps every joint this far (rad) inside +-pi: the wrap becomes a band edge.
pub const WRAP_GUARD: f64 = 1e-6;

/// `limits` with every bound pulled inside (-pi + WRAP_GUARD, pi - WRAP_GUARD).
pub fn guarded(limits: &JointLimits) -> JointLimits {
    let mut g = *limits;
    for j in 0..7 {
        g.lower[j] = g.lower[j].max(-PI + WRAP_GUARD);
        g.upper[j] = g.upper[j].min(PI - WRAP_GUARD);
    }
    g
}

/// An arc of the circle as [lo, hi] with lo in [-pi, pi] and hi - lo <= 2 pi (hi may pass pi).
pub type Arc = (f64, f64);

/// The arcs of a set (a piece ending at pi joined to one starting at -pi), sorted by start.
pub fn arcs(set: &IntervalSet) -> Vec<Arc> {
    let mut a = set.arcs();
    a.sort_by(|x, y| x.0.total_cmp(&y.0));
    a
}

/// `psi` moved by a multiple of 2 pi into [lo, lo + 2 pi).
pub fn lift(psi: f64, lo: f64) -> f64 {
    lo + (psi - lo).rem_euclid(2.0 * PI)
}

/// Whether `arc` contains `psi` (taken modulo 2 pi).
pub fn arc_contains(arc: Arc, psi: f64) -> bool {
    lift(psi, arc.0) <= arc.1
}

/// Length of the overlap of two arcs on the circle (0 when they do not meet).
pub fn overlap(a: Arc, b: Arc) -> f64 {
    let mut best: f64 = -1.0;
    for k in [-2.0 * PI, 0.0, 2.0 * PI] {
        let (lo, hi) = (b.0 + k, b.1 + k);
        let o = a.1.min(hi) - a.0.max(lo);
        best = best.max(o);
    }
    best
}

/// The arc of `arcs` that continues `previous`: the one overlapping it most.
pub fn continuation(arcs: &[Arc], previous: Arc) -> Option<Arc> {
    arcs.iter()
        .copied()
        .map(|a| (a, overlap(a, previous)))
        .filter(|&(_, o)| o >= 0.0)
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(a, _)| a)
}

/// Follow the band arc `alive` at `s_alive` to `s_dead`, subdividing where it moves faster than
/// its own width between the two: the arc it has become at `s_dead`, or, if it ends first,
/// where (to 1e-6 in s) as (last s alive, its arc there, first s gone).
pub fn track(
    ik_at: &dyn Fn(f64) -> Option<ArmAngleIk>,
    limits: &JointLimits,
    configuration: Configuration,
    s_alive: f64,
    alive: Arc,
    s_next: f64,
) -> Result<Arc, (f64, Arc, f64)> {
    let arcs_at = |s: f64| ik_at(s).map(|ik| arcs(&feasible_intervals(&ik, limits, configuration)));
    if let Some(arc) = arcs_at(s_next).and_then(|a| continuation(&a, alive)) {
        return Ok(arc);
    }
    if s_next - s_alive <= 1e-6 {
        return Err((s_alive, alive, s_next));
    }
    let mid = 0.5 * (s_alive + s_next);
    let arc = track(ik_at, limits, configuration, s_alive, alive, mid)?;
    track(ik_at, limits, configuration, mid, arc, s_next)
}

/// Where the band that is `alive` (an arc of it at `s_alive`) has ended by `s_dead`, found by
/// bisection to 1e-6 in s: returns (s of closure, joints blocking just before it).
pub fn locate_closure(
    ik_at: &dyn Fn(f64) -> Option<ArmAngleIk>,
    limits: &JointLimits,
    configuration: Configuration,
    mut s_alive: f64,
    mut alive: Arc,
    mut s_dead: f64,
) -> (f64, Vec<usize>) {
    while s_dead - s_alive > 1e-6 {
        let m = 0.5 * (s_alive + s_dead);
        let next = ik_at(m).and_then(|ik| {
            continuation(
                &arcs(&feasible_intervals(&ik, limits, configuration)),
                alive,
            )
        });
        match next {
            Some(arc) => {
                s_alive = m;
                alive = arc;
            }
            None => s_dead = m,
        }
    }
    let blocking = ik_at(s_alive)
        .map(|ik| blocking_joints(&ik, limits, configuration, alive))
        .unwrap_or_default();
    (s_dead, blocking)
}

/// The joints whose own feasible sets end at an end of `arc` (within 1e-6 rad): the joints whose
/// limits bound the band there.
pub fn blocking_joints(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configuration: Configuration,
    arc: Arc,
) -> Vec<usize> {
    let forms = ik.joint_forms(configuration);
    let ends = [arc.0, arc.1];
    let mut out = Vec::new();
    for (j, form) in forms.iter().enumerate() {
        let own = joint_intervals(form, j, limits);
        if own.is_full() {
            continue;
        }
        let touches = own.is_empty()
            || own.intervals().iter().any(|&(lo, hi)| {
                [lo, hi]
                    .iter()
                    .filter(|e| e.abs() < PI)
                    .any(|&e| ends.iter().any(|&x| (lift(e, x - PI) - x).abs() < 1e-6))
            });
        if touches {
            out.push(j + 1);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guard_pulls_pi_limits_inside() {
        let g = guarded(&JointLimits::TABLE_5_1);
        assert!(g.upper[0] < PI && g.lower[0] > -PI);
        assert_eq!(g.upper[1], JointLimits::TABLE_5_1.upper[1]);
        assert!(!g.is_unbounded(0));
    }

    #[test]
    fn arcs_overlap_across_pi() {
        assert!(overlap((3.0, 3.5), (-3.0, -2.5)) > 0.0);
        assert!(overlap((0.0, 1.0), (2.0, 3.0)) < 0.0);
        assert_eq!(
            continuation(&[(0.0, 1.0), (2.0, 3.0)], (2.5, 2.8)),
            Some((2.0, 3.0))
        );
        assert!(arc_contains((3.0, 3.5), -3.0));
        assert!(!arc_contains((0.0, 1.0), 1.5));
    }
}
