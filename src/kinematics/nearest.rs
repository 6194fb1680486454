//! Inverse kinematics nearest a seed (the robot's current joints): in every configuration, the
//! arm angle in its feasible set whose joints are nearest the seed in the largest joint
//! distance (L-infinity, each joint's difference wrapped).

use std::f64::consts::PI;

use super::angle::wrap_to_circle;
use super::feasible::feasible_intervals;
use super::forward::Frames;
use super::intervals::IntervalSet;
use super::inverse::ArmAngleIk;
use super::mounted::Robot;
use super::robot::{Configuration, Joints};

/// Samples per turn of the arm angle for the coarse pass over each feasible interval.
const SAMPLES_PER_TURN: f64 = 256.0;
/// Golden-section steps refining each candidate: the bracket shrinks by 0.618 per step, from
/// two samples' width (0.05 rad) to under 1e-12 rad.
const GOLDEN_STEPS: usize = 60;
/// Local minima of the coarse pass refined per configuration.
const CANDIDATES: usize = 3;

/// A solution and its distance to the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// The robot's configuration.
    pub configuration: Configuration,
    /// The arm angle (rad).
    pub arm_angle: f64,
    /// The robot's joints there.
    pub joints: Joints,
    /// The largest joint distance to the seed (rad, each difference wrapped into [-pi, pi)).
    pub distance: f64,
}

/// The largest joint distance between `a` and `b` (rad), each difference wrapped.
pub fn joint_distance(a: &Joints, b: &Joints) -> f64 {
    (0..7)
        .map(|j| wrap_to_circle(a[j] - b[j]).abs())
        .fold(0.0, f64::max)
}

impl Robot {
    /// In each of `configurations` (the robot's) with a within-limits solution, the one nearest
    /// `seed`, nearest first. The search is over the exact feasible set: a coarse pass at
    /// SAMPLES_PER_TURN, the interval ends, and the seed's own arm plane, then golden-section
    /// refinement of the best CANDIDATES local minima.
    pub fn nearest(
        &self,
        ik: &ArmAngleIk,
        seed: &Joints,
        configurations: &[Configuration],
    ) -> Vec<Nearest> {
        self.nearest_within(ik, seed, configurations, &IntervalSet::full())
    }

    /// [`Robot::nearest`] over the arm angles of `allowed` only (the elbow constraints' set).
    pub fn nearest_within(
        &self,
        ik: &ArmAngleIk,
        seed: &Joints,
        configurations: &[Configuration],
        allowed: &IntervalSet,
    ) -> Vec<Nearest> {
        // The seed's arm angle at this pose: exact when the pose is the seed's own.
        let elbow = Frames::new(self.model(), &self.to_model_joints(seed))
            .points()
            .elbow;
        let seed_psi = Some(ik.arm_angle_of_elbow(&elbow));
        let mut out: Vec<Nearest> = configurations
            .iter()
            .filter_map(|&c| self.nearest_in(ik, seed, c, seed_psi, allowed))
            .collect();
        out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        out
    }

    fn nearest_in(
        &self,
        ik: &ArmAngleIk,
        seed: &Joints,
        c: Configuration,
        seed_psi: Option<f64>,
        allowed: &IntervalSet,
    ) -> Option<Nearest> {
        let mut set = feasible_intervals(ik, self.model().limits(), self.configuration(c));
        if !allowed.is_full() {
            set = set.intersect(allowed);
        }
        let distance = |psi: f64| joint_distance(&self.solve(ik, psi, c), seed);
        let mut best: Option<(f64, f64)> = None;
        let mut keep = |psi: f64, d: f64| {
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((psi, d));
            }
        };
        for &(lo, hi) in set.intervals() {
            let n = (((hi - lo) / (2.0 * PI) * SAMPLES_PER_TURN).ceil() as usize).max(4);
            let step = (hi - lo) / n as f64;
            let samples: Vec<(f64, f64)> = (0..=n)
                .map(|i| {
                    let psi = if i == n { hi } else { lo + step * i as f64 };
                    (psi, distance(psi))
                })
                .collect();
            for &(psi, d) in [samples[0], samples[n]].iter() {
                keep(psi, d);
            }
            // The best local minima of the samples, each refined inside its neighbours.
            let mut minima: Vec<usize> = (0..=n)
                .filter(|&i| {
                    (i == 0 || samples[i].1 <= samples[i - 1].1)
                        && (i == n || samples[i].1 <= samples[i + 1].1)
                })
                .collect();
            minima.sort_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1));
            for &i in minima.iter().take(CANDIDATES) {
                let (a, b) = (samples[i.saturating_sub(1)].0, samples[(i + 1).min(n)].0);
                let (psi, d) = golden(&distance, a, b);
                keep(psi, d);
            }
            if let Some(p) = seed_psi.filter(|&p| (lo..=hi).contains(&p)) {
                keep(p, distance(p));
            }
        }
        best.map(|(psi, d)| Nearest {
            configuration: c,
            arm_angle: psi,
            joints: self.solve(ik, psi, c),
            distance: d,
        })
    }
}

/// The minimum of `f` on [a, b] by golden-section search (for a function with one minimum
/// there), as (argument, value).
fn golden(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..GOLDEN_STEPS {
        if f1 <= f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - r * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + r * (b - a);
            f2 = f(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}
