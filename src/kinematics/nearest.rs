//! Inverse kinematics nearest a seed (the robot's current joints): in every configuration, the
//! arm angle in its feasible set whose joints are nearest the seed in the largest joint
//! distance (L-infinity, each joint's difference wrapped).
//!
//! The search is exact, not sampled. Each joint's distance to the seed, |wrap(q_j(psi) - s_j)|,
//! changes direction only where q_j turns (its stationary arm angles, closed forms of section
//! 4.3) or where q_j passes through s_j or s_j + pi (roots of `a sin psi + b cos psi + c`
//! forms). Between consecutive such arm angles (shared by the four configurations of an elbow
//! branch: flipping the shoulder or the wrist turns a joint by pi or negates it) every joint's
//! distance is monotonic, so on each piece of a feasible interval the largest distance is
//! smallest at an end or where the largest increasing distance meets the largest decreasing
//! one: one bracketed root. A piece is refined only if the bound from its ends beats the best
//! found so far.
//!
//! Distances are compared by their cosines, cos(q_j - s_j), which need no atan2: from a joint's
//! atan2 arguments (n, d) it is (d cos s_j + n sin s_j) / |(n, d)|, and from a cos joint's
//! cosine c it is c cos s_j + sign sqrt(1 - c^2) sin s_j. The largest distance is the smallest
//! cosine.

use std::cell::OnceCell;

use smallvec::SmallVec;

use super::angle::wrap_to_circle;
use super::intervals::{IntervalSet, TrigForm, sort_few};
use super::inverse::{ArmAngleIk, JointForm};
use super::mounted::Robot;
use super::robot::{Configuration, J4, JointLimits, Joints, Sign};
use super::symmetry::JointSets;
use super::trig;

/// Width (rad of arm angle) of a crossing's bracket at which its refinement stops: a few ulps
/// of pi, below anything the joints resolve.
const PSI_TOLERANCE: f64 = 1e-13;
/// Gap in cosine between a piece's bound and the best found at which refinement stops:
/// 1e-14 in cosine is at most sqrt(2e-14) ~ 1.4e-7 rad in distance (at distance 0, where the
/// cosine is flattest; 1e-14 / sin d elsewhere), inside the contract's 1e-6 rad.
const COS_TOLERANCE: f64 = 1e-14;
/// A safety cap on the false-position steps of one crossing (Anderson-Bjorck takes ~6 on
/// average here).
const MAX_STEPS: usize = 100;
/// A tan joint whose atan2 arguments have a norm below this at an arm angle is singular there:
/// it turns by pi across it (a shoulder or wrist through q2 or q6 = 0), so its distance jumps.
/// The arguments are of scale 1 times sin q2 (sin q6): 1e-10 is far above their rounding.
const SINGULAR_NORM: f64 = 1e-10;
/// How far (rad) either side of a singular arm angle a piece ends: the joint that jumps there
/// is within ~1e-9 rad of its one-sided limit, far inside the contract's 1e-6 rad.
const SINGULAR_SIDE: f64 = 1e-9;
/// How far (rad of arm angle) [`Robot::settle`] looks for joints within the limits: far
/// beyond the rounding of an interval's end (~1e-16 rad), which is all it has to undo. Its
/// steps double from 4 ulps, so it stops at most twice as far as needed.
const SETTLE_REACH: f64 = 1e-9;
/// A cos joint's cosine form with amplitude below this does not depend on psi (its
/// coefficients are entries of rotation products, of scale 1).
const FLAT: f64 = 1e-14;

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
    /// `seed`, nearest first: exact over each configuration's feasible set (see the module's
    /// documentation for how).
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
        // Distances are the same in the model's joints: q = direction * (q_dh - offset) keeps
        // |wrap(q - seed)| = |wrap(q_dh - seed_dh)|.
        let seed_dh = self.to_model_joints(seed);
        let limits = self.model().limits();
        let mut out = Vec::with_capacity(configurations.len());
        let elbows: SmallVec<[Sign; 8]> = configurations
            .iter()
            .map(|&c| self.configuration(c).elbow)
            .collect();
        let sets = JointSets::new(ik, limits, &elbows);
        for elbow in [Sign::Positive, Sign::Negative] {
            let wanted: SmallVec<[(Configuration, Configuration); 4]> = configurations
                .iter()
                .map(|&c| (c, self.configuration(c)))
                .filter(|(_, m)| m.elbow == elbow)
                .collect();
            if wanted.is_empty() {
                continue;
            }
            let mut branch: Option<Branch> = None;
            for (c, model) in wanted {
                let mut set = sets.intervals(model);
                if !allowed.is_full() {
                    set = set.intersect(allowed);
                }
                if set.is_empty() {
                    continue;
                }
                let b = branch.get_or_insert_with(|| Branch::new(ik, elbow, &seed_dh));
                let signs = Signs::of(model);
                let mut best: Option<(Point, f64, f64)> = None;
                for &(lo, hi) in set.intervals() {
                    let floor = best.map_or(f64::NEG_INFINITY, |b| b.0.cos);
                    let p = b.nearest_in(ik, limits, model, &signs, (lo, hi), floor);
                    if p.cos > floor {
                        best = Some((p, lo, hi));
                    }
                }
                if let Some((p, lo, hi)) = best {
                    let (psi, joints) = self.settle(ik, c, p.psi, lo, hi);
                    out.push(Nearest {
                        configuration: c,
                        arm_angle: psi,
                        joints,
                        distance: joint_distance(&joints, seed),
                    });
                }
            }
        }
        out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
        out
    }

    /// The arm angle nearest `psi` in [lo, hi] where the solver's joints of `c` are within the
    /// robot's limits, and those joints. An interval's end is a root of a joint's form, exact
    /// to rounding in psi; where that joint turns fast (next to a singular shoulder or wrist,
    /// ~1e8 rad per rad) the rounding alone can put it past its limit by more than
    /// LIMIT_TOLERANCE. Steps inward from an ulp, doubling, up to SETTLE_REACH; past that, `psi`
    /// as found.
    fn settle(
        &self,
        ik: &ArmAngleIk,
        c: Configuration,
        psi: f64,
        lo: f64,
        hi: f64,
    ) -> (f64, Joints) {
        let joints = self.solve(ik, psi, c);
        if self.limits().violations(&joints).is_empty() {
            return (psi, joints);
        }
        let mut step = 4.0 * f64::EPSILON;
        while step < SETTLE_REACH {
            for p in [psi + step, psi - step] {
                if (lo..=hi).contains(&p) {
                    let q = self.solve(ik, p, c);
                    if self.limits().violations(&q).is_empty() {
                        return (p, q);
                    }
                }
            }
            step *= 2.0;
        }
        (psi, joints)
    }
}

/// The joints of one configuration from its elbow branch's [`Parts`]: cos(q_j - s_j) is
/// `flip[j] * p[j] + sign[j] * b[j]`. Flipping the shoulder (wrist) turns q1, q3 (q5, q7) by
/// pi, which negates their cosines, and negates q2 (q6), which flips the sign of its sine part.
struct Signs {
    flip: [f64; 7],
    sign: [f64; 7],
}

impl Signs {
    fn of(model: Configuration) -> Self {
        let (g, h) = (model.shoulder.value(), model.wrist.value());
        Signs {
            flip: [g, 1.0, g, 1.0, h, 1.0, h],
            sign: [0.0, g, 0.0, 0.0, 0.0, h, 0.0],
        }
    }
}

/// One elbow branch's joints at one arm angle, as the pieces of cos(q_j - s_j) that every
/// configuration of the branch shares.
#[derive(Debug, Clone, Copy)]
struct Parts {
    p: [f64; 7],
    b: [f64; 7],
    /// Whether a tan joint is singular here (its cosine is then not its limit from either side).
    singular: bool,
}

impl Parts {
    /// cos(q_j - s_j) of the joints that depend on psi (joint 4 does not: 1.0 in its place).
    fn cosines(&self, s: &Signs) -> [f64; 7] {
        let mut c = [1.0; 7];
        for j in (0..7).filter(|&j| j != J4) {
            c[j] = s.flip[j] * self.p[j] + s.sign[j] * self.b[j];
        }
        c
    }
}

/// An arm angle with the smallest cosine of its joints' distances (the largest distance's).
#[derive(Debug, Clone, Copy)]
struct Point {
    psi: f64,
    cos: f64,
}

/// The arm angles and cosines of a piece's ends.
#[derive(Debug, Clone, Copy)]
struct End {
    psi: f64,
    cos: [f64; 7],
    /// Whether a singular arm angle lies between this end and the next (the piece is no
    /// piece: a joint jumps inside it).
    jumps: bool,
}

/// The (+, elbow, +) configuration's joint forms against the seed, and the arm angles where
/// some joint's distance to the seed changes direction in any configuration of the branch.
struct Branch {
    forms: [JointForm; 7],
    /// The seed in the model's joints.
    seed_dh: Joints,
    /// (sin, cos) of each seed joint.
    seed: [(f64, f64); 7],
    /// Sorted breaks in [-pi, pi), with their parts, evaluated only where some feasible
    /// interval of the branch holds the break.
    breaks: SmallVec<[(f64, OnceCell<Parts>); 32]>,
}

impl Branch {
    fn new(ik: &ArmAngleIk, elbow: Sign, seed: &Joints) -> Self {
        let forms = ik.joint_forms(Configuration::new(Sign::Positive, elbow, Sign::Positive));
        let sines: [(f64, f64); 7] = std::array::from_fn(|j| trig::sin_cos(seed[j]));
        let mut psis: SmallVec<[f64; 32]> = SmallVec::new();
        for (j, form) in forms.iter().enumerate() {
            let (ss, cs) = sines[j];
            match form {
                JointForm::Tan { num, den } => {
                    // q_j = s_j or s_j + pi: n cos s_j - d sin s_j = 0 (TrigForm::rotated_against,
                    // with the seed's sine and cosine the branch already has).
                    let through = TrigForm::new(
                        cs * num.a - ss * den.a,
                        cs * num.b - ss * den.b,
                        cs * num.c - ss * den.c,
                    );
                    psis.extend_from_slice(through.roots().as_slice());
                    psis.extend_from_slice(stationary(num, den).roots().as_slice());
                }
                JointForm::Cos { cos, .. } if cos.amplitude() > FLAT => {
                    // cos q_j = +-cos s_j, and the two extremes of cos q_j.
                    psis.extend_from_slice(cos.shifted(cs).roots().as_slice());
                    psis.extend_from_slice(cos.shifted(-cs).roots().as_slice());
                    let phi = trig::atan2(cos.a, cos.b);
                    psis.push(wrap_to_circle(phi));
                    psis.push(wrap_to_circle(phi + std::f64::consts::PI));
                }
                _ => {}
            }
        }
        sort_few(&mut psis);
        psis.dedup();
        Branch {
            forms,
            seed_dh: *seed,
            seed: sines,
            breaks: psis.iter().map(|&psi| (psi, OnceCell::new())).collect(),
        }
    }

    /// The parts of cos(q_j - s_j) at `psi`.
    fn parts(&self, psi: f64) -> Parts {
        let (s, c) = trig::sin_cos(psi);
        let mut p = [0.0; 7];
        let mut b = [0.0; 7];
        let mut singular = false;
        for j in (0..7).filter(|&j| j != J4) {
            let (pj, bj, sj) = self.joint_parts(j, s, c);
            (p[j], b[j]) = (pj, bj);
            singular |= sj;
        }
        Parts { p, b, singular }
    }

    /// Joint `j`'s parts of cos(q_j - s_j) from sin psi and cos psi, and whether it is a
    /// singular tan joint there.
    #[inline]
    fn joint_parts(&self, j: usize, s: f64, c: f64) -> (f64, f64, bool) {
        let (ss, cs) = self.seed[j];
        match &self.forms[j] {
            JointForm::Tan { num, den } => {
                let (n, d) = (num.eval_sc(s, c), den.eval_sc(s, c));
                let r = (n * n + d * d).sqrt();
                let p = if r > 0.0 { (d * cs + n * ss) / r } else { cs };
                (p, 0.0, r < SINGULAR_NORM)
            }
            JointForm::Cos { cos, .. } => {
                let k = cos.eval_sc(s, c).clamp(-1.0, 1.0);
                (k * cs, (1.0 - k * k).sqrt() * ss, false)
            }
            JointForm::Constant(v) => {
                let (sv, cv) = trig::sin_cos(*v);
                (cv * cs + sv * ss, 0.0, false)
            }
        }
    }

    /// [`Parts::cosines`] at `psi` of the joints in `active` only, the others +infinity.
    fn active_cosines(&self, psi: f64, signs: &Signs, active: &[bool; 7]) -> [f64; 7] {
        let (s, c) = trig::sin_cos(psi);
        let mut cos = [f64::INFINITY; 7];
        for j in (0..7).filter(|&j| active[j]) {
            cos[j] = if j == J4 {
                1.0
            } else {
                let (p, b, _) = self.joint_parts(j, s, c);
                signs.flip[j] * p + signs.sign[j] * b
            };
        }
        cos
    }

    /// The arm angle in [lo, hi] (a feasible interval) nearest the seed, with its cosine.
    fn nearest_in(
        &self,
        ik: &ArmAngleIk,
        limits: &JointLimits,
        model: Configuration,
        signs: &Signs,
        (lo, hi): (f64, f64),
        floor: f64,
    ) -> Point {
        let mut ends: SmallVec<[End; 36]> = SmallVec::new();
        let mut best = Point {
            psi: lo,
            cos: f64::NEG_INFINITY,
        };
        let mut keep = |p: Point| {
            if p.cos > best.cos {
                best = p;
            }
        };
        let mut push = |ends: &mut SmallVec<[End; 36]>, psi: f64, parts: &Parts| {
            if !parts.singular {
                ends.push(End {
                    psi,
                    cos: parts.cosines(signs),
                    jumps: false,
                });
                return;
            }
            // A singular arm angle counts with the solver's own joints there (its convention
            // for the free joint, which the forms do not follow, so its limits are checked
            // again), and the pieces on either side end just off it, where the joint that
            // jumps has its one-sided value.
            let q = ik.solve(psi, model);
            if (0..7).all(|j| limits.contains(j, q[j])) {
                let d = joint_distance(&q, &self.seed_dh);
                keep(Point { psi, cos: d.cos() });
            }
            for side in [psi - SINGULAR_SIDE, psi + SINGULAR_SIDE] {
                if side > lo && side < hi && ends.last().is_none_or(|e| e.psi < side) {
                    ends.push(End {
                        psi: side,
                        cos: self.parts(side).cosines(signs),
                        jumps: false,
                    });
                }
                // The piece from the last end to the far side crosses the jump.
                if side < psi {
                    if let Some(last) = ends.last_mut() {
                        last.jumps = true;
                    }
                }
            }
        };
        push(&mut ends, lo, &self.parts(lo));
        let first = self.breaks.partition_point(|(psi, _)| *psi <= lo);
        for (psi, parts) in self.breaks[first..].iter().take_while(|(psi, _)| *psi < hi) {
            push(&mut ends, *psi, parts.get_or_init(|| self.parts(*psi)));
        }
        if hi > lo {
            push(&mut ends, hi, &self.parts(hi));
        }
        for e in &ends {
            keep(Point {
                psi: e.psi,
                cos: smallest(&e.cos),
            });
        }
        // Each piece's bound: a cosine is at most the larger of its values at the ends (it is
        // monotonic between them). Only pieces that could beat the best so far (here or in
        // the configuration's other intervals, `floor`) are refined, best bounds first.
        let beaten = |bound: f64, best: &Point| bound <= best.cos.max(floor) + COS_TOLERANCE;
        let mut pieces: SmallVec<[(f64, usize); 36]> = ends
            .windows(2)
            .enumerate()
            .filter(|(_, w)| !w[0].jumps)
            .map(|(i, w)| {
                let bound = (0..7)
                    .map(|j| w[0].cos[j].max(w[1].cos[j]))
                    .fold(f64::INFINITY, f64::min);
                (bound, i)
            })
            .filter(|&(bound, _)| !beaten(bound, &best))
            .collect();
        pieces.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
        for (bound, i) in pieces {
            if beaten(bound, &best) {
                break;
            }
            self.refine(signs, &ends[i], &ends[i + 1], &mut best);
        }
        best
    }

    /// The crossing of a piece's increasing and decreasing envelopes by false position
    /// (Illinois), keeping the best point in `best`.
    fn refine(&self, signs: &Signs, left: &End, right: &End, best: &mut Point) {
        let env = Envelope::new(left, right);
        let (mut a, mut b) = (left.psi, right.psi);
        let (inc_a, mut dec_a) = env.split(&left.cos);
        let (mut inc_b, dec_b) = env.split(&right.cos);
        let (mut ha, mut hb) = (inc_a - dec_a, inc_b - dec_b);
        // The smallest cosine is largest at an end (already counted) unless the envelopes
        // cross inside.
        if ha >= 0.0 || hb <= 0.0 {
            return;
        }
        let mut kept = 0i8;
        for _ in 0..MAX_STEPS {
            if b - a <= PSI_TOLERANCE || inc_b.min(dec_a) <= best.cos + COS_TOLERANCE {
                return;
            }
            let mut x = (a * hb - b * ha) / (hb - ha);
            if !(x > a && x < b) {
                x = 0.5 * (a + b);
            }
            let cos = self.active_cosines(x, signs, &env.active);
            let (inc, dec) = env.split(&cos);
            let m = inc.min(dec);
            if m > best.cos {
                *best = Point { psi: x, cos: m };
            }
            let h = inc - dec;
            // Anderson-Bjorck: an end kept twice has its value scaled down, so that the next
            // step lands on its other side.
            let scale = |h: f64, old: f64| {
                let m = 1.0 - h / old;
                if m > 0.0 { m } else { 0.5 }
            };
            if h < 0.0 {
                if kept == -1 {
                    hb *= scale(h, ha);
                }
                (a, ha, dec_a) = (x, h, dec);
                kept = -1;
            } else if h > 0.0 {
                if kept == 1 {
                    ha *= scale(h, hb);
                }
                (b, hb, inc_b) = (x, h, inc);
                kept = 1;
            } else {
                return;
            }
        }
    }
}

/// Which joints' cosines increase over a piece (their distances decrease) and which decrease,
/// and which can be the smallest of either kind somewhere on the piece.
struct Envelope {
    increasing: [bool; 7],
    /// A joint is inactive where its cosine stays above another of its kind over the whole
    /// piece (its smallest value, at one end, above the other's largest, at the other end): it
    /// is never the smallest, so the piece's envelopes, and the refinement's every step, are
    /// the same without it, and it is not evaluated.
    active: [bool; 7],
}

impl Envelope {
    fn new(left: &End, right: &End) -> Self {
        let increasing: [bool; 7] = std::array::from_fn(|j| right.cos[j] > left.cos[j]);
        // The largest value of the smallest increasing cosine (at the right end), and of the
        // smallest decreasing one (at the left end).
        let (mut cap_inc, mut cap_dec) = (f64::INFINITY, f64::INFINITY);
        for (j, &up) in increasing.iter().enumerate() {
            if up {
                cap_inc = cap_inc.min(right.cos[j]);
            } else {
                cap_dec = cap_dec.min(left.cos[j]);
            }
        }
        // COS_TOLERANCE keeps a joint that rounding could make the smallest.
        let active = std::array::from_fn(|j| {
            if increasing[j] {
                left.cos[j] <= cap_inc + COS_TOLERANCE
            } else {
                right.cos[j] <= cap_dec + COS_TOLERANCE
            }
        });
        Envelope { increasing, active }
    }

    /// The smallest increasing and the smallest decreasing cosine of `cos`.
    fn split(&self, cos: &[f64; 7]) -> (f64, f64) {
        let (mut inc, mut dec) = (f64::INFINITY, f64::INFINITY);
        for (&up, &c) in self.increasing.iter().zip(cos) {
            if up {
                inc = inc.min(c);
            } else {
                dec = dec.min(c);
            }
        }
        (inc, dec)
    }
}

/// The smallest of seven cosines.
fn smallest(cos: &[f64; 7]) -> f64 {
    cos.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The form whose sign is that of d theta / d psi for theta = atan2(num, den) (eqs. 4.48-4.50):
/// its roots are the joint's stationary arm angles.
fn stationary(num: &TrigForm, den: &TrigForm) -> TrigForm {
    TrigForm::new(
        den.b * num.c - num.b * den.c,
        num.a * den.c - den.a * num.c,
        num.a * den.b - den.a * num.b,
    )
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use nalgebra::{Matrix3, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::kinematics::{JointLimits, Pose, SrsRobot};

    /// Arm angles of the dense search per configuration: the independent truth.
    const DENSE: usize = 20_000;
    /// Samples of the fine search around the dense search's best arm angle, within one dense
    /// step either side (a resolution of ~1.6e-7 rad).
    const FINE: usize = 4_000;
    /// The contract's exactness in the distance (rad).
    const EXACT: f64 = 1e-6;

    fn within(robot: &Robot, q: &Joints) -> bool {
        robot.limits().violations(q).is_empty()
    }

    /// The smallest distance to `seed` over within-limits samples of `c`: a dense search, then
    /// a fine one around its best; `None` when no sample is within the limits.
    fn searched(robot: &Robot, ik: &ArmAngleIk, seed: &Joints, c: Configuration) -> Option<f64> {
        let step = 2.0 * PI / DENSE as f64;
        let at = |psi: f64| {
            let q = robot.solve(ik, psi, c);
            within(robot, &q).then(|| joint_distance(&q, seed))
        };
        let (psi, d) = (0..DENSE)
            .filter_map(|i| {
                let psi = -PI + step * i as f64;
                at(psi).map(|d| (psi, d))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let fine = (0..=FINE)
            .filter_map(|i| at(psi - step + 2.0 * step * i as f64 / FINE as f64))
            .fold(d, f64::min);
        Some(fine)
    }

    /// The answer for every configuration against the searches: a configuration with a
    /// within-limits sample is answered, within the limits, at the pose, no farther than the
    /// search's best, with its distance the one of its joints; nearest first. Returns the answer.
    fn check(robot: &Robot, pose: &Pose, seed: &Joints, what: &str) -> Vec<Nearest> {
        let ik = robot.ik(pose).unwrap();
        let out = robot.nearest(&ik, seed, &Configuration::ALL);
        assert!(
            out.windows(2).all(|w| w[0].distance <= w[1].distance),
            "{what}: not nearest first"
        );
        for c in Configuration::ALL {
            let ours = out
                .iter()
                .filter(|n| n.configuration == c)
                .collect::<Vec<_>>();
            assert!(ours.len() <= 1, "{what} {c}: answered twice");
            match (searched(robot, &ik, seed, c), ours.first()) {
                (None, _) => {}
                (Some(d), None) => panic!("{what} {c}: unanswered, the search found {d}"),
                (Some(d), Some(n)) => {
                    assert!(
                        n.distance <= d + EXACT,
                        "{what} {c}: {} but the search found {d}",
                        n.distance
                    );
                    assert!(
                        within(robot, &n.joints),
                        "{what} {c}: outside the limits at {} ({:?}): {:?} {:?}",
                        n.arm_angle,
                        n.joints,
                        robot.limits().violations(&n.joints),
                        robot.feasible_set(&ik, c).intervals
                    );
                    assert_eq!(n.joints, robot.solve(&ik, n.arm_angle, c), "{what} {c}");
                    assert_eq!(n.distance, joint_distance(&n.joints, seed), "{what} {c}");
                    // At q2 or q6 = 0, acos of a cosine near 1 keeps half the digits: the
                    // solver's residual there is ~1e-9, elsewhere ~1e-15.
                    let (dp, dr) = robot.residual(pose, &n.joints);
                    assert!(dp < 1e-7 && dr < 1e-7, "{what} {c}: residual {dp} {dr}");
                }
            }
        }
        // An answered configuration has a within-limits solution.
        assert!(out.iter().all(|n| within(robot, &n.joints)));
        out
    }

    fn random_joints(rng: &mut ChaCha8Rng, limits: &JointLimits) -> Joints {
        std::array::from_fn(|j| rng.random_range(limits.lower[j]..limits.upper[j]))
    }

    fn mapped() -> Robot {
        super::super::mounted::mapped_robot(
            Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.05)),
            Pose::identity(),
        )
    }

    fn robots() -> [(&'static str, Robot); 3] {
        [
            ("lwa", Robot::from(SrsRobot::LWA)),
            ("lwa table 5.2", Robot::from(SrsRobot::LWA_TABLE_5_2)),
            ("mapped", mapped()),
        ]
    }

    #[test]
    fn random_poses_and_seeds_match_a_dense_search() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for (name, robot) in robots() {
            for k in 0..40 {
                let q = random_joints(&mut rng, robot.limits());
                // Unrelated seeds, and seeds near the pose's own joints.
                let seed = if k % 2 == 0 {
                    random_joints(&mut rng, robot.limits())
                } else {
                    std::array::from_fn(|j| q[j] + rng.random_range(-0.3..0.3))
                };
                check(
                    &robot,
                    &robot.tcp_pose(&q),
                    &seed,
                    &format!("{name} case {k}"),
                );
            }
        }
    }

    #[test]
    fn seed_at_its_own_pose_comes_back() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (name, robot) in robots() {
            for k in 0..20 {
                let q = random_joints(&mut rng, robot.limits());
                let out = check(&robot, &robot.tcp_pose(&q), &q, &format!("{name} own {k}"));
                assert!(
                    out[0].distance < 1e-9,
                    "{name} own {k}: {}",
                    out[0].distance
                );
                assert!(joint_distance(&out[0].joints, &q) < 1e-9);
            }
        }
    }

    #[test]
    fn seeds_at_limits_and_at_the_wrap_match_a_dense_search() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (name, robot) in robots() {
            let limits = *robot.limits();
            for k in 0..24 {
                let q = random_joints(&mut rng, &limits);
                let random = random_joints(&mut rng, &limits);
                let seed: Joints = std::array::from_fn(|j| match (k + j) % 5 {
                    0 => limits.lower[j],
                    1 => limits.upper[j],
                    2 => PI - 1e-9 * (j + 1) as f64,
                    3 => -PI,
                    _ => random[j],
                });
                check(
                    &robot,
                    &robot.tcp_pose(&q),
                    &seed,
                    &format!("{name} edge {k}"),
                );
                // The same seed at its own pose, where that is within the limits.
                if within(&robot, &seed) {
                    let out = check(
                        &robot,
                        &robot.tcp_pose(&seed),
                        &seed,
                        &format!("{name} own edge {k}"),
                    );
                    assert!(
                        out[0].distance < 1e-9,
                        "{name} own edge {k}: {}",
                        out[0].distance
                    );
                }
            }
        }
    }

    #[test]
    fn poses_near_singularities_match_a_dense_search() {
        let robot = Robot::from(SrsRobot::LWA);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut poses = Vec::new();
        for tiny in [0.0, 1e-9, 1e-5, 1e-3] {
            for _ in 0..3 {
                let mut q = random_joints(&mut rng, robot.limits());
                q[1] = tiny; // shoulder: q2 near 0
                poses.push((format!("q2 = {tiny}"), q));
                let mut q = random_joints(&mut rng, robot.limits());
                q[5] = -tiny; // wrist: q6 near 0
                poses.push((format!("q6 = -{tiny}"), q));
                let mut q = random_joints(&mut rng, robot.limits());
                q[3] = tiny; // stretched arm: q4 near 0
                poses.push((format!("q4 = {tiny}"), q));
            }
        }
        for (what, q) in &poses {
            let pose = robot.tcp_pose(q);
            check(
                &robot,
                &pose,
                &random_joints(&mut rng, robot.limits()),
                what,
            );
            let near: Joints = std::array::from_fn(|j| q[j] + rng.random_range(-0.05..0.05));
            check(&robot, &pose, &near, &format!("{what}, seed near"));
        }
        // The wrist point over the base axis (a singular shoulder at every arm angle), a
        // stretched arm along it, and a wrist along the tool axis.
        let l = *robot.links();
        for (i, pose) in [
            Pose::new(
                Matrix3::identity(),
                Vector3::new(0.0, 0.0, 0.3 + 0.5 + 0.0824),
            ),
            Pose::new(
                Matrix3::identity(),
                Vector3::new(
                    0.0,
                    0.0,
                    l.base_shoulder + robot.model().wrist_reach() + l.wrist_tool,
                ),
            ),
            robot.tcp_pose(&[0.2, 0.7, -0.4, 1.1, 0.3, 0.0, 0.5]),
        ]
        .iter()
        .enumerate()
        {
            for k in 0..4 {
                let seed = random_joints(&mut rng, robot.limits());
                check(&robot, pose, &seed, &format!("singular pose {i}, seed {k}"));
            }
        }
    }
}
