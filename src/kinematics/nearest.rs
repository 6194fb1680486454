//! Inverse kinematics nearest a seed (the robot's current joints): in every configuration, the
//! arm angle in its feasible set whose joints are nearest the seed in the largest joint travel
//! (L-infinity of the real differences |q_j - s_j|).
//!
//! The travel is measured on the real line, not around the circle: a joint moves from the seed
//! to the goal through the angles between them, and no joint passes +-pi (every limit is within
//! [-pi, pi]: the model's, and a mounted robot's with offsets). A joint whose limits reach past
//! +-pi (a URDF's, up to [-2 pi, 2 pi]) is still reported in (-pi, pi], the API's convention, and
//! its travel is the one to the value reported: a lift q + 2 k pi nearer the seed is not taken
//! (the planners downstream take the reported joints as the goal).
//!
//! The search is exact, not sampled. Each joint's travel |q_j(psi) - s_j| changes direction
//! only where q_j turns (its stationary arm angles, closed forms of section 4.3) or passes
//! through s_j (roots of `a sin psi + b cos psi + c` forms), and jumps only where q_j wraps
//! from pi to -pi (an atan2 joint whose numerator vanishes) or turns by pi across a singular
//! shoulder or wrist. Between consecutive such arm angles (shared by the four configurations
//! of an elbow branch: flipping the shoulder or the wrist turns a joint by pi or negates it, so
//! a break of one configuration is taken for all four) every joint's travel is monotonic and
//! continuous, so on each piece of a feasible interval the largest travel is smallest at an
//! end or where the largest increasing travel meets the largest decreasing one: one bracketed
//! root. A piece is refined only if the bound from its ends beats the best found so far.
//!
//! The search compares nearness, the negated travel (largest is nearest), so that the largest
//! travel is the smallest nearness.

use std::cell::OnceCell;
use std::f64::consts::PI;

use smallvec::SmallVec;

use super::angle::wrap_to_circle;
use super::intervals::{IntervalSet, TrigForm};
use super::inverse::{ArmAngleIk, JointForm, opposite};
use super::mounted::Robot;
use super::robot::{Configuration, J4, JointLimits, Joints, Sign};
use super::symmetry::JointSets;
use super::trig;

/// Width (rad of arm angle) of a crossing's bracket at which its refinement stops: a few ulps
/// of pi, below anything the joints resolve.
const PSI_TOLERANCE: f64 = 1e-13;
/// Gap in travel (rad) between a piece's bound and the best found at which refinement stops:
/// far inside the contract's 1e-6 rad, far above the rounding of atan2 and acos (~1e-16).
const TRAVEL_TOLERANCE: f64 = 1e-10;
/// A safety cap on the false-position steps of one crossing (Anderson-Bjorck takes ~6 on
/// average here).
const MAX_STEPS: usize = 100;
/// A tan joint whose atan2 arguments have a norm below this at an arm angle is singular there:
/// it turns by pi across it (a shoulder or wrist through q2 or q6 = 0), so its travel jumps.
/// The arguments are of scale 1 times sin q2 (sin q6): 1e-10 is far above their rounding.
const SINGULAR_NORM: f64 = 1e-10;
/// How far (rad) either side of a singular or wrapping arm angle a piece ends: the joint that
/// jumps there is within ~1e-9 rad of its one-sided limit, far inside the contract's 1e-6 rad.
const SINGULAR_SIDE: f64 = 1e-9;
/// How far (rad of arm angle) [`Robot::settle`] looks for joints within the limits: far
/// beyond the rounding of an interval's end (~1e-16 rad), which is all it has to undo. Its
/// steps double from 4 ulps, so it stops at most twice as far as needed.
const SETTLE_REACH: f64 = 1e-9;
/// A joint's value within this (rad) of +-pi may be pi in the forms and -pi in the solver's
/// own arithmetic (or the other way round): a travel that differs by twice the seed. A point
/// kept there is measured by the solver's joints. Far above the two computations' rounding
/// next to a singular shoulder or wrist (~1e-16 over an atan2 argument norm of ~1e-9).
const AT_PI: f64 = 1e-6;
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
    /// The largest joint travel from the seed (rad, each joint's real difference, not
    /// wrapped: no joint passes +-pi).
    pub distance: f64,
}

/// The largest joint travel between `a` and `b` (rad): each joint's real difference
/// |a_j - b_j|, not wrapped, since a joint moves through the angles between its two values.
pub fn joint_distance(a: &Joints, b: &Joints) -> f64 {
    (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max)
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
        // Travels are the same in the model's joints: q = direction * (q_dh - offset) keeps
        // |q - seed| = |q_dh - seed_dh| (the model's limits of a joint with an offset are
        // within [-pi, pi], so the map from the model does not wrap inside them).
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
                    let floor = best.map_or(f64::NEG_INFINITY, |b| b.0.near);
                    let p = b.nearest_in(ik, limits, model, &signs, (lo, hi), floor);
                    if p.near > floor {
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

/// How one configuration's joints follow from its elbow branch's (+, elbow, +) ones, as the
/// solver's `with_signs` does: flipping the shoulder (wrist) turns q1, q3 (q5, q7) by pi and
/// negates q2 (q6).
struct Signs {
    flip: [bool; 7],
    negate: [bool; 7],
    /// The joints flipped, as bits (joint j is bit j), to match a break's wraps.
    flipped: u8,
}

impl Signs {
    fn of(model: Configuration) -> Self {
        let (g, h) = (
            model.shoulder == Sign::Negative,
            model.wrist == Sign::Negative,
        );
        let flip = [g, false, g, false, h, false, h];
        let flipped = (0..7).filter(|&j| flip[j]).fold(0u8, |m, j| m | 1 << j);
        Signs {
            flip,
            negate: [false, g, false, false, false, h, false],
            flipped,
        }
    }

    /// Joint `j` of this configuration from the branch's (+, elbow, +) value `q`.
    #[inline]
    fn value(&self, j: usize, q: f64) -> f64 {
        if self.flip[j] {
            opposite(q)
        } else if self.negate[j] {
            -q
        } else {
            q
        }
    }
}

/// One elbow branch's (+, elbow, +) joints at one arm angle, which every configuration of the
/// branch shares up to [`Signs`].
#[derive(Debug, Clone, Copy)]
struct Parts {
    q: [f64; 7],
    /// Whether a tan joint is singular here (its value is then not its limit from either side).
    singular: bool,
}

/// An arm angle with the smallest nearness of its joints (the largest travel's, negated).
#[derive(Debug, Clone, Copy)]
struct Point {
    psi: f64,
    near: f64,
}

/// The arm angles and nearnesses of a piece's ends.
#[derive(Debug, Clone, Copy)]
struct End {
    psi: f64,
    near: [f64; 7],
    /// Whether a joint is within AT_PI of +-pi here.
    at_pi: bool,
    /// Whether a singular or wrapping arm angle lies between this end and the next (the piece
    /// is no piece: a joint jumps inside it).
    jumps: bool,
}

/// A break: an arm angle where some joint's travel changes direction or jumps in some
/// configuration of the branch.
struct Break {
    psi: f64,
    /// The joints (bits) whose (+, elbow, +) value wraps from pi to -pi here.
    wraps: u8,
    /// The joints (bits) whose value turned by pi (their flipped configurations') wraps here.
    wraps_flipped: u8,
    parts: OnceCell<Parts>,
}

impl Break {
    /// Whether some joint of the configuration of `signs` jumps here.
    fn wraps_in(&self, signs: &Signs) -> bool {
        (self.wraps & !signs.flipped) | (self.wraps_flipped & signs.flipped) != 0
    }
}

/// The (+, elbow, +) configuration's joint forms against the seed, and the arm angles where
/// some joint's travel from the seed changes direction or jumps in any configuration of the
/// branch.
struct Branch {
    forms: [JointForm; 7],
    /// The seed in the model's joints.
    seed_dh: Joints,
    /// Sorted breaks in [-pi, pi), their parts evaluated only where some feasible interval of
    /// the branch holds the break.
    breaks: SmallVec<[Break; 32]>,
}

impl Branch {
    fn new(ik: &ArmAngleIk, elbow: Sign, seed: &Joints) -> Self {
        let forms = ik.joint_forms(Configuration::new(Sign::Positive, elbow, Sign::Positive));
        // (psi, joints wrapping as they are, joints wrapping when flipped).
        let mut psis: SmallVec<[(f64, u8, u8); 32]> = SmallVec::new();
        let plain = |psis: &mut SmallVec<[(f64, u8, u8); 32]>, roots: &[f64]| {
            psis.extend(roots.iter().map(|&psi| (psi, 0, 0)));
        };
        for (j, form) in forms.iter().enumerate() {
            let (ss, cs) = trig::sin_cos(seed[j]);
            match form {
                JointForm::Tan { num, den } => {
                    // q_j = s_j or s_j + pi (the flipped configurations' q_j + pi = s_j):
                    // n cos s_j - d sin s_j = 0.
                    let through = TrigForm::new(
                        cs * num.a - ss * den.a,
                        cs * num.b - ss * den.b,
                        cs * num.c - ss * den.c,
                    );
                    plain(&mut psis, through.roots().as_slice());
                    plain(&mut psis, stationary(num, den).roots().as_slice());
                    // n = 0: q_j is pi or 0 there; at pi (d < 0) it wraps as it is, at 0
                    // (d > 0) its flipped value, opposite(q_j), wraps.
                    for &psi in num.roots().as_slice() {
                        let (sp, cp) = trig::sin_cos(psi);
                        let d = den.eval_sc(sp, cp);
                        let bit = 1u8 << j;
                        psis.push(if d < 0.0 {
                            (psi, bit, 0)
                        } else {
                            (psi, 0, bit)
                        });
                    }
                }
                JointForm::Cos { cos, .. } if cos.amplitude() > FLAT => {
                    // cos q_j = cos s_j (q_j = s_j in the configurations of either sign), and
                    // the two extremes of cos q_j; acos never wraps.
                    plain(&mut psis, cos.shifted(cs).roots().as_slice());
                    let phi = trig::atan2(cos.a, cos.b);
                    plain(&mut psis, &[wrap_to_circle(phi), wrap_to_circle(phi + PI)]);
                }
                _ => {}
            }
        }
        psis.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut breaks: SmallVec<[Break; 32]> = SmallVec::new();
        for (psi, wraps, wraps_flipped) in psis {
            match breaks.last_mut() {
                Some(last) if last.psi == psi => {
                    last.wraps |= wraps;
                    last.wraps_flipped |= wraps_flipped;
                }
                _ => breaks.push(Break {
                    psi,
                    wraps,
                    wraps_flipped,
                    parts: OnceCell::new(),
                }),
            }
        }
        Branch {
            forms,
            seed_dh: *seed,
            breaks,
        }
    }

    /// The (+, elbow, +) joints at `psi`.
    fn parts(&self, psi: f64) -> Parts {
        let (s, c) = trig::sin_cos(psi);
        let mut q = [0.0; 7];
        let mut singular = false;
        for (j, qj) in q.iter_mut().enumerate() {
            let (v, sj) = self.joint(j, s, c);
            *qj = v;
            singular |= sj;
        }
        Parts { q, singular }
    }

    /// Joint `j`'s (+, elbow, +) value from sin psi and cos psi, and whether it is a singular
    /// tan joint there.
    #[inline]
    fn joint(&self, j: usize, s: f64, c: f64) -> (f64, bool) {
        match &self.forms[j] {
            JointForm::Tan { num, den } => {
                let (n, d) = (num.eval_sc(s, c), den.eval_sc(s, c));
                let q = super::angle::half_open(trig::atan2(n, d));
                (q, n * n + d * d < SINGULAR_NORM * SINGULAR_NORM)
            }
            JointForm::Cos { cos, .. } => (trig::acos(cos.eval_sc(s, c).clamp(-1.0, 1.0)), false),
            JointForm::Constant(v) => (*v, false),
        }
    }

    /// The nearness of each joint of the configuration of `signs`, from the branch's joints.
    /// The elbow's (joint 4's) is 0: it does not depend on psi, so it cannot change which arm
    /// angle is nearest, and leaving it out lets the other joints decide among arm angles
    /// where it is the farthest.
    fn nearness(&self, parts: &Parts, signs: &Signs) -> [f64; 7] {
        std::array::from_fn(|j| {
            if j == J4 {
                0.0
            } else {
                -(signs.value(j, parts.q[j]) - self.seed_dh[j]).abs()
            }
        })
    }

    /// Whether a joint of the configuration of `signs` is within AT_PI of +-pi.
    fn at_pi(&self, parts: &Parts, signs: &Signs) -> bool {
        (0..7).any(|j| j != J4 && signs.value(j, parts.q[j]).abs() > PI - AT_PI)
    }

    /// The smallest nearness (J4's left out, as in [`Branch::nearness`]) of the solver's own
    /// joints of `model` at `psi`.
    fn measured(&self, ik: &ArmAngleIk, model: Configuration, psi: f64) -> f64 {
        self.nearness_of(&ik.solve(psi, model))
    }

    /// The nearness (J4's left out) of joints `q` of the model.
    fn nearness_of(&self, q: &Joints) -> f64 {
        -(0..7)
            .filter(|&j| j != J4)
            .map(|j| (q[j] - self.seed_dh[j]).abs())
            .fold(0.0, f64::max)
    }

    /// The arm angle in [lo, hi] (a feasible interval) nearest the seed, with its nearness.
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
            near: f64::NEG_INFINITY,
        };
        let mut keep = |p: Point| {
            if p.near > best.near {
                best = p;
            }
        };
        let mut push = |ends: &mut SmallVec<[End; 36]>, psi: f64, parts: &Parts, wraps: bool| {
            if !parts.singular && !wraps {
                // A break within a jump's sides (a cluster next to a singular shoulder or
                // wrist) lies in the piece that is not refined.
                if ends.last().is_some_and(|e| e.psi >= psi) {
                    return;
                }
                ends.push(End {
                    psi,
                    near: self.nearness(parts, signs),
                    at_pi: self.at_pi(parts, signs),
                    jumps: false,
                });
                return;
            }
            // A singular or wrapping arm angle counts with the solver's own joints there (its
            // convention for the free joint, or for pi against -pi, which the forms need not
            // follow, so its limits are checked again), and the pieces on either side end
            // just off it, where the joint that jumps has its one-sided value.
            let q = ik.solve(psi, model);
            if (0..7).all(|j| limits.contains(j, q[j])) {
                keep(Point {
                    psi,
                    near: self.nearness_of(&q),
                });
            }
            for side in [psi - SINGULAR_SIDE, psi + SINGULAR_SIDE] {
                if side > lo && side < hi && ends.last().is_none_or(|e| e.psi < side) {
                    let parts = self.parts(side);
                    ends.push(End {
                        psi: side,
                        near: self.nearness(&parts, signs),
                        at_pi: self.at_pi(&parts, signs),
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
        // An interval's end can be a break itself (a limit's root at the arm angle where a
        // joint wraps, or the circle's -pi = pi): where some joint jumps there, the end counts
        // as a wrapping arm angle too, so that the piece next to it starts just off it, on its
        // own side, and is not bounded by the joint's value on the other side.
        let wraps_at = |psi: f64| {
            let at = |x: f64| {
                let i = self.breaks.partition_point(|b| b.psi < x);
                self.breaks
                    .get(i)
                    .is_some_and(|b| b.psi == x && b.wraps_in(signs))
            };
            at(psi) || (psi == PI && at(-PI))
        };
        push(&mut ends, lo, &self.parts(lo), wraps_at(lo));
        let first = self.breaks.partition_point(|b| b.psi <= lo);
        for b in self.breaks[first..].iter().take_while(|b| b.psi < hi) {
            let parts = b.parts.get_or_init(|| self.parts(b.psi));
            push(&mut ends, b.psi, parts, b.wraps_in(signs));
        }
        if hi > lo {
            push(&mut ends, hi, &self.parts(hi), wraps_at(hi));
        }
        for e in &ends {
            keep(Point {
                psi: e.psi,
                near: if e.at_pi {
                    self.measured(ik, model, e.psi)
                } else {
                    smallest(&e.near)
                },
            });
        }
        // Each piece's bound: a nearness is at most the larger of its values at the ends (it
        // is monotonic between them). Only pieces that could beat the best so far (here or in
        // the configuration's other intervals, `floor`) are refined, best bounds first.
        let beaten = |bound: f64, best: &Point| bound <= best.near.max(floor) + TRAVEL_TOLERANCE;
        let mut pieces: SmallVec<[(f64, usize); 36]> = ends
            .windows(2)
            .enumerate()
            .filter(|(_, w)| !w[0].jumps)
            .map(|(i, w)| {
                let bound = (0..7)
                    .map(|j| w[0].near[j].max(w[1].near[j]))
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
            self.refine(ik, model, signs, &ends[i], &ends[i + 1], &mut best);
        }
        best
    }

    /// The crossing of a piece's increasing and decreasing envelopes by false position
    /// (Illinois), keeping the best point in `best`.
    fn refine(
        &self,
        ik: &ArmAngleIk,
        model: Configuration,
        signs: &Signs,
        left: &End,
        right: &End,
        best: &mut Point,
    ) {
        let env = Envelope::new(left, right);
        let (mut a, mut b) = (left.psi, right.psi);
        let (inc_a, mut dec_a) = env.split(&left.near);
        let (mut inc_b, dec_b) = env.split(&right.near);
        let (mut ha, mut hb) = (inc_a - dec_a, inc_b - dec_b);
        // The smallest nearness is largest at an end (already counted) unless the envelopes
        // cross inside.
        if ha >= 0.0 || hb <= 0.0 {
            return;
        }
        let mut kept = 0i8;
        for _ in 0..MAX_STEPS {
            if b - a <= PSI_TOLERANCE || inc_b.min(dec_a) <= best.near + TRAVEL_TOLERANCE {
                return;
            }
            let mut x = (a * hb - b * ha) / (hb - ha);
            if !(x > a && x < b) {
                x = 0.5 * (a + b);
            }
            // Every joint, not only those that can be the smallest on a monotonic piece: the
            // point kept is measured as it is.
            let parts = self.parts(x);
            let near = self.nearness(&parts, signs);
            let (inc, dec) = env.split(&near);
            let mut m = inc.min(dec);
            if m > best.near && self.at_pi(&parts, signs) {
                m = self.measured(ik, model, x);
            }
            if m > best.near {
                *best = Point { psi: x, near: m };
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

/// Which joints' nearness increases over a piece (their travel decreases) and which decreases.
struct Envelope {
    increasing: [bool; 7],
}

impl Envelope {
    fn new(left: &End, right: &End) -> Self {
        let increasing: [bool; 7] = std::array::from_fn(|j| right.near[j] > left.near[j]);
        Envelope { increasing }
    }

    /// The smallest increasing and the smallest decreasing nearness of `near`.
    fn split(&self, near: &[f64; 7]) -> (f64, f64) {
        let (mut inc, mut dec) = (f64::INFINITY, f64::INFINITY);
        for (&up, &c) in self.increasing.iter().zip(near) {
            if up {
                inc = inc.min(c);
            } else {
                dec = dec.min(c);
            }
        }
        (inc, dec)
    }
}

/// The smallest of seven nearnesses.
fn smallest(near: &[f64; 7]) -> f64 {
    near.iter().copied().fold(f64::INFINITY, f64::min)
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
                        "{what} {c}: {} at {} ({:?}, seed {seed:?}) but the search found {d}",
                        n.distance,
                        n.arm_angle,
                        n.joints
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
