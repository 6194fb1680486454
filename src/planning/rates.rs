//! The joint path's derivatives in s at each waypoint, from the strategy's own rule and the
//! closed-form solver at s +- H, not from the waypoints' spacing: they do not change when the
//! number of waypoints does. The time law turns them into velocities and accelerations.

use super::continuity::Rule;
use super::sample::{Sample, Samples};
use super::time_law::TimeLaw;
use super::trajectory::JointPath;
use crate::kinematics::{Joints, wrap_to_circle};

/// Step in s of the difference quotients: small against the path's curvature (errors of order
/// H^2 times the path's fourth derivative, about 1e-8 relative), large against rounding (which
/// the second derivative divides by H^2: 1e-16 / 1e-8).
const H: f64 = 1e-4;

/// dq/ds and d2q/ds2 at one waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rates {
    /// dq/ds (rad per unit of s).
    pub first: Joints,
    /// d2q/ds2.
    pub second: Joints,
}

/// The rates at every waypoint of `path`, whose arm angle and joints off the waypoints `rule`
/// gives; `sample_at` makes the samples in between (None out of reach).
pub(crate) fn rates(
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    samples: &Samples<'_>,
    path: &JointPath,
    rule: &Rule<'_>,
) -> Vec<Rates> {
    samples
        .iter()
        .enumerate()
        .map(|(k, sample)| at(sample_at, &sample, path.psi[k], &path.q[k], rule))
        .collect()
}

/// With fewer waypoints than this, the joint speed limits are also checked at this many evenly
/// spaced times: a coarse plan's fastest instant falls between its waypoints (with 2 waypoints
/// both are at rest), and the duration must not depend on how coarse it is.
pub(crate) const CHECKED_TIMES: usize = 65;

/// The rates at `count` evenly spaced normalised times tau (s = law(tau)), as (tau, rates), the
/// joints there continued by `rule` from the waypoint at or before them (times out of reach
/// are left out).
pub(crate) fn rates_at_times(
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    samples: &Samples<'_>,
    path: &JointPath,
    rule: &Rule<'_>,
    law: TimeLaw,
    count: usize,
) -> Vec<(f64, Rates)> {
    (0..count)
        .filter_map(|i| {
            let tau = i as f64 / (count - 1) as f64;
            let s = law.s(tau);
            let k = samples.ss().partition_point(|&w| w <= s).saturating_sub(1);
            let here = sample_at(s)?;
            let (psi, q) = rule(&samples.get(k), path.psi[k], &here);
            Some((tau, at(sample_at, &here, psi, &q, rule)))
        })
        .collect()
}

fn at(
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    here: &Sample,
    psi: f64,
    q: &Joints,
    rule: &Rule<'_>,
) -> Rates {
    // The joints at s + d, continued from those here (no joint wraps within H).
    let joints = |d: f64| -> Option<Joints> {
        let s = here.s + d;
        if !(0.0..=1.0).contains(&s) {
            return None;
        }
        let there = sample_at(s)?;
        let (_, qd) = rule(here, psi, &there);
        Some(std::array::from_fn(|j| q[j] + wrap_to_circle(qd[j] - q[j])))
    };
    let rates = |f: &dyn Fn(usize) -> (f64, f64)| {
        let (mut first, mut second) = ([0.0; 7], [0.0; 7]);
        for j in 0..7 {
            (first[j], second[j]) = f(j);
        }
        Rates { first, second }
    };
    // From the joints `b` at s + h and those at s + 2h (or, out of reach, b alone).
    let one_sided = |h: f64, b: &Joints| match joints(2.0 * h) {
        Some(bb) => rates(&|j| {
            (
                (-3.0 * q[j] + 4.0 * b[j] - bb[j]) / (2.0 * h),
                (q[j] - 2.0 * b[j] + bb[j]) / (h * h),
            )
        }),
        None => rates(&|j| ((b[j] - q[j]) / h, 0.0)),
    };
    match (joints(-H), joints(H)) {
        // Central: second order in both.
        (Some(a), Some(b)) => rates(&|j| {
            (
                (b[j] - a[j]) / (2.0 * H),
                (b[j] - 2.0 * q[j] + a[j]) / (H * H),
            )
        }),
        // At an end, one-sided (h = +-H): second order in the first derivative, first in the
        // second.
        (None, Some(b)) => one_sided(H, &b),
        (Some(a), None) => one_sided(-H, &a),
        // Neither side within reach at H: only a path that does not move (start = goal at the
        // edge of the reach) has such a waypoint, and its joints do not change.
        (None, None) => Rates {
            first: [0.0; 7],
            second: [0.0; 7],
        },
    }
}
