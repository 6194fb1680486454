//! The feasible arm-angle set (Algorithm 2): for a pose and a configuration, the exact set of
//! psi at which every joint is within its limits, with each joint's profile and extremes, and
//! the arm angle of largest limit margin.
//!
//! Instead of the thesis' five-case analysis (fragile at limits of +-90 and +-180 deg and at the
//! atan2 wrap), each joint's boundary arm angles are the exact roots of
//! `n cos(theta_lim) - d sin(theta_lim) = 0` (tan joints) or `c(psi) = cos(theta_lim)` (cos
//! joints), see docs/conventions.md; the arcs between consecutive roots are classified by evaluating the
//! joint at their midpoints. Spurious roots (theta_lim + pi) only add a break that changes
//! nothing, so no root needs filtering.

use std::f64::consts::PI;

use smallvec::SmallVec;

use super::constraints::ConstraintsAt;
use super::intervals::{Interval, IntervalSet, TrigForm, sort_few};
use super::inverse::{ArmAngleIk, JointForm, opposite};
use super::reference::OutOfReach;
use super::robot::{Configuration, J4, JointLimits, Joints};
use super::trig;

/// How a joint depends on the arm angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// theta = atan2(n(psi), d(psi)): joints 1, 3, 5, 7.
    Tan,
    /// theta = +-acos(c(psi)): joints 2 and 6.
    Cos,
    /// Independent of psi: joint 4.
    Constant,
}

/// The shape of a joint's profile over one turn of psi (section 4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Profile {
    /// Has a minimum and a maximum per turn (eq. 4.53 holds, and always for cos joints).
    Cyclic,
    /// Increases or decreases through a full turn (eq. 4.55).
    Monotonic,
    /// Passes through an algorithmic singularity (eq. 4.61; sin theta = 0 for cos joints).
    Singular,
    /// Does not depend on psi.
    Constant,
}

/// An extreme value of a joint and an arm angle where it occurs (`None` for a constant joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    /// Where.
    pub arm_angle: Option<f64>,
    /// The joint angle (rad). A joint that wraps through +-pi has +-pi as its extremes.
    pub value: f64,
}

/// One joint's analysis for one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFeasibility {
    /// Joint number, 1..=7.
    pub joint: usize,
    /// tan, cos or constant.
    pub kind: JointKind,
    /// Cyclic, monotonic, singular or constant.
    pub profile: Profile,
    /// The arm angles at which this joint alone is within its limits.
    pub intervals: IntervalSet,
    /// Smallest value over the circle.
    pub min: Extreme,
    /// Largest value over the circle.
    pub max: Extreme,
    /// Arm angles of algorithmic singularity (eqs. 4.62-4.64).
    pub singular_arm_angles: Vec<f64>,
}

/// The feasible arm angles of one configuration at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibleSet {
    /// The configuration.
    pub configuration: Configuration,
    /// Arm angles at which all seven joints are within limits (and, in a [`ConstrainedSet`],
    /// every constraint holds).
    pub intervals: IntervalSet,
    /// Per-joint analysis.
    pub joints: [JointFeasibility; 7],
}

/// A feasible set under elbow constraints: `set.intervals` satisfy the joint limits and every
/// constraint, and each constraint's own set is beside the joints'. (A separate type rather
/// than a member of [`FeasibleSet`]: the unconstrained set, built at every waypoint of a plan,
/// stays as small as it was.)
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedSet {
    /// The feasible set, its intervals under the constraints too.
    pub set: FeasibleSet,
    /// The arm angles at which each constraint holds, in the constraints' order.
    pub constraints: Vec<IntervalSet>,
}

/// What removes arm angles from a feasible set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cause {
    /// A joint's limits (1-based joint number).
    Joint(usize),
    /// An elbow constraint (0-based index in its list).
    Constraint(usize),
}

/// A piece of the circle outside a feasible set, and everything that removes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Removed {
    /// The piece, within [-pi, pi].
    pub interval: Interval,
    /// The joints and constraints whose own sets leave it out (at least one).
    pub causes: Vec<Cause>,
}

impl ConstrainedSet {
    /// The pieces of the circle outside the set, each split where its causes change, with the
    /// joints and constraints that remove it.
    pub fn removed(&self) -> Vec<Removed> {
        let own: Vec<(Cause, &IntervalSet)> = self
            .set
            .joints
            .iter()
            .map(|j| (Cause::Joint(j.joint), &j.intervals))
            .chain(
                self.constraints
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (Cause::Constraint(i), s)),
            )
            .filter(|(_, s)| !s.is_full())
            .collect();
        let mut breaks: Vec<f64> = vec![-PI, PI];
        for (_, set) in &own {
            for &(lo, hi) in set.intervals() {
                breaks.extend([lo, hi]);
            }
        }
        breaks.sort_unstable_by(f64::total_cmp);
        breaks.dedup();
        let mut out: Vec<Removed> = Vec::new();
        for w in breaks.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let mid = 0.5 * (lo + hi);
            if hi <= lo || self.set.intervals.contains(mid) {
                continue;
            }
            let causes: Vec<Cause> = own
                .iter()
                .filter(|(_, s)| !s.contains(mid))
                .map(|(c, _)| *c)
                .collect();
            match out.last_mut() {
                Some(last) if last.interval.1 == lo && last.causes == causes => {
                    last.interval.1 = hi;
                }
                _ => out.push(Removed {
                    interval: (lo, hi),
                    causes,
                }),
            }
        }
        out
    }
}

/// Relative size of x^2 + y^2 - z^2 (eq. 4.53) below which a tan joint counts as singular.
const DISCRIMINANT_ZERO: f64 = 1e-10;
/// A cos joint whose cosine comes this close to +-1 passes through theta = 0 or pi
/// (sin theta ~ 1.4e-6, the scale of the kinematic singularity threshold).
const COS_SINGULAR: f64 = 1e-12;
/// How far (rad) either side of a tan joint's singular arm angle its values are taken for its
/// extremes: the joint flips by up to pi across that angle, and is not defined on it.
const SINGULAR_SIDE: f64 = 1e-7;

/// The arm angles at which joint `j` (0-based), given by `form`, is within `limits`.
pub(crate) fn joint_intervals(form: &JointForm, j: usize, limits: &JointLimits) -> IntervalSet {
    if limits.is_unbounded(j) {
        return IntervalSet::full();
    }
    if let JointForm::Constant(v) = form {
        return whole_or_none(limits.contains(j, *v));
    }
    JointArcs::new(form, j, limits).set(form, j, limits, false)
}

/// The circle if `inside`, else nothing.
pub(crate) fn whole_or_none(inside: bool) -> IntervalSet {
    if inside {
        IntervalSet::full()
    } else {
        IntervalSet::empty()
    }
}

/// The joint's value for the form turned by pi (tan joints, and the constant first joint of a
/// singular spherical pair: `num` and `den` negated) or negated (cos joints: the other sign),
/// from its value `v` for the form as it is. Flipping a configuration's shoulder or wrist does
/// one or the other to each of its joints (see [`super::symmetry`]).
pub(crate) fn turned(form: &JointForm, v: f64) -> f64 {
    match form {
        JointForm::Cos { .. } => -v,
        _ => opposite(v),
    }
}

/// A bounded joint's boundary arm angles and its value inside each arc between them: all that
/// its own set needs, and the same for the form as it is and turned (the roots of
/// `n cos(lim) - d sin(lim)` are those of its negation, and `c(psi) = cos(lim)` holds for both
/// signs of a cos joint), so one computation serves every configuration that shares the form.
pub(crate) struct JointArcs {
    /// Sorted, from -pi to pi.
    breaks: [f64; 10],
    /// The joint at the middle of each arc (NaN for an empty arc).
    values: [f64; 9],
    len: usize,
}

impl JointArcs {
    /// The arcs of a bounded joint that depends on psi (not a [`JointForm::Constant`]).
    pub(crate) fn new(form: &JointForm, j: usize, limits: &JointLimits) -> Self {
        let (lower, upper) = (limits.lower[j], limits.upper[j]);
        let mut breaks = [0.0; 10];
        let mut n = 0;
        let mut push = |roots: &[f64]| {
            for &r in roots {
                breaks[n] = r;
                n += 1;
            }
        };
        match form {
            JointForm::Constant(_) => {}
            JointForm::Tan { num, den } => {
                for lim in [lower, upper] {
                    if lim.abs() < PI {
                        push(num.rotated_against(den, lim).roots().as_slice());
                    }
                }
                if lower <= -PI || upper >= PI {
                    // One-sided limits: the atan2 wrap from pi to -pi is itself a boundary.
                    push(num.roots().as_slice());
                }
            }
            JointForm::Cos { cos, .. } => {
                for lim in [lower, upper] {
                    if lim.abs() < PI {
                        push(cos.shifted(lim.cos()).roots().as_slice());
                    }
                }
            }
        }
        breaks[n] = -PI;
        breaks[n + 1] = PI;
        let len = n + 2;
        sort_few(&mut breaks[..len]);
        let mut values = [f64::NAN; 9];
        for k in 0..len - 1 {
            let (lo, hi) = (breaks[k], breaks[k + 1]);
            if hi > lo {
                values[k] = form.value(0.5 * (lo + hi));
            }
        }
        JointArcs {
            breaks,
            values,
            len,
        }
    }

    /// The joint's own set for `form` (the one these arcs were built from) as it is, or turned.
    pub(crate) fn set(
        &self,
        form: &JointForm,
        j: usize,
        limits: &JointLimits,
        turn: bool,
    ) -> IntervalSet {
        IntervalSet::from_arc_values(&self.breaks[..self.len], &self.values, |v| {
            limits.contains(j, if turn { turned(form, v) } else { v })
        })
    }
}

fn analyse(form: &JointForm, j: usize, limits: &JointLimits) -> JointFeasibility {
    Analysis::new(form, j, limits).feasibility(form, j, limits, false)
}

/// One joint's analysis, shared by its form as it is and turned (see [`turned`]): its arcs,
/// profile and singular arm angles are the same for both, and its extremes are at the same arm
/// angles with turned values, except where a tan joint wraps through +-pi (its numerator's
/// roots where the denominator is negative; positive for the turned form).
pub(crate) struct Analysis {
    /// `None` for a joint without limits or independent of psi.
    arcs: Option<JointArcs>,
    kind: JointKind,
    profile: Profile,
    /// Arm angles of extremes other than a wrap, with the form's values there.
    candidates: SmallVec<[(f64, f64); 4]>,
    /// A tan joint's numerator roots, with the denominator there.
    wraps: SmallVec<[(f64, f64); 2]>,
    singular_arm_angles: Vec<f64>,
}

impl Analysis {
    pub(crate) fn new(form: &JointForm, j: usize, limits: &JointLimits) -> Self {
        let arcs = (!limits.is_unbounded(j) && !matches!(form, JointForm::Constant(_)))
            .then(|| JointArcs::new(form, j, limits));
        let mut candidates = SmallVec::new();
        let mut wraps = SmallVec::new();
        let mut singular_arm_angles = Vec::new();
        let (kind, profile) = match *form {
            JointForm::Constant(_) => (JointKind::Constant, Profile::Constant),
            JointForm::Tan { num, den } => {
                // eqs. (4.48)-(4.50): d theta / d psi has the sign of x sin psi + y cos psi + z.
                let x = den.b * num.c - num.b * den.c;
                let y = num.a * den.c - den.a * num.c;
                let z = num.a * den.b - den.a * num.b;
                let discriminant = x * x + y * y - z * z;
                let scale = (x * x + y * y + z * z).max(f64::MIN_POSITIVE);
                let profile = if discriminant.abs() <= DISCRIMINANT_ZERO * scale {
                    // eq. (4.62): the critical angles merge at the arm angle where n = d = 0.
                    let psi_t = super::angle::wrap_to_circle(
                        trig::atan2(x, y) + if z > 0.0 { PI } else { 0.0 },
                    );
                    singular_arm_angles.push(psi_t);
                    for side in [-SINGULAR_SIDE, SINGULAR_SIDE] {
                        candidates.push((psi_t + side, form.value(psi_t + side)));
                    }
                    Profile::Singular
                } else if discriminant > 0.0 {
                    Profile::Cyclic
                } else {
                    Profile::Monotonic
                };
                if profile != Profile::Singular {
                    for &psi in TrigForm::new(x, y, z).roots().as_slice() {
                        candidates.push((psi, form.value(psi)));
                    }
                }
                for &psi in num.roots().as_slice() {
                    wraps.push((psi, den.eval(psi)));
                }
                (JointKind::Tan, profile)
            }
            JointForm::Cos { cos, .. } => {
                let r = cos.amplitude();
                let phi = trig::atan2(cos.a, cos.b);
                let opposite = super::angle::wrap_to_circle(phi + PI);
                candidates.push((phi, form.value(phi)));
                candidates.push((opposite, form.value(opposite)));
                if cos.c + r >= 1.0 - COS_SINGULAR {
                    singular_arm_angles.push(phi);
                }
                if cos.c - r <= -1.0 + COS_SINGULAR {
                    singular_arm_angles.push(opposite);
                }
                let profile = if !singular_arm_angles.is_empty() {
                    Profile::Singular
                } else if r < CONSTANT_AMPLITUDE {
                    Profile::Constant
                } else {
                    Profile::Cyclic
                };
                (JointKind::Cos, profile)
            }
        };
        Analysis {
            arcs,
            kind,
            profile,
            candidates,
            wraps,
            singular_arm_angles,
        }
    }

    /// The joint's own set for `form` (the one analysed) as it is, or turned.
    pub(crate) fn intervals(
        &self,
        form: &JointForm,
        j: usize,
        limits: &JointLimits,
        turn: bool,
    ) -> IntervalSet {
        match (&self.arcs, form) {
            (Some(arcs), _) => arcs.set(form, j, limits, turn),
            (None, JointForm::Constant(v)) if !limits.is_unbounded(j) => {
                whole_or_none(limits.contains(j, if turn { turned(form, *v) } else { *v }))
            }
            (None, _) => IntervalSet::full(),
        }
    }

    /// The analysis of `form` (the one analysed) as it is, or turned.
    pub(crate) fn feasibility(
        &self,
        form: &JointForm,
        j: usize,
        limits: &JointLimits,
        turn: bool,
    ) -> JointFeasibility {
        let value = |v: f64| if turn { turned(form, v) } else { v };
        let intervals = self.intervals(form, j, limits, turn);
        let (min, max) = if let JointForm::Constant(v) = form {
            let e = Extreme {
                arm_angle: None,
                value: value(*v),
            };
            (e, e)
        } else {
            let mut candidates: SmallVec<[(f64, f64); 8]> = self
                .candidates
                .iter()
                .map(|&(psi, v)| (psi, value(v)))
                .collect();
            for &(psi, d) in &self.wraps {
                let wraps = if turn { d > 0.0 } else { d < 0.0 };
                if wraps {
                    candidates.push((psi, PI));
                    candidates.push((psi, -PI));
                }
            }
            if candidates.is_empty() {
                candidates.push((-PI, value(form.value(-PI))));
            }
            extremes(&candidates)
        };
        JointFeasibility {
            joint: j + 1,
            kind: self.kind,
            profile: self.profile,
            intervals,
            min,
            max,
            singular_arm_angles: self.singular_arm_angles.clone(),
        }
    }
}

fn extremes(candidates: &[(f64, f64)]) -> (Extreme, Extreme) {
    let pick = |better: fn(f64, f64) -> bool| {
        let mut best = candidates[0];
        for &c in &candidates[1..] {
            if better(c.1, best.1) {
                best = c;
            }
        }
        Extreme {
            arm_angle: Some(best.0),
            value: best.1,
        }
    };
    (pick(|a, b| a < b), pick(|a, b| a > b))
}

/// The feasible set of `configuration` for the pose `ik` was built for.
pub fn feasible_set(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configuration: Configuration,
) -> FeasibleSet {
    let forms = ik.joint_forms(configuration);
    FeasibleSet::from_joints(
        configuration,
        std::array::from_fn(|j| analyse(&forms[j], j, limits)),
    )
}

impl FeasibleSet {
    /// The set of `configuration` whose joints' own analyses are `joints`.
    #[inline(always)]
    pub(crate) fn from_joints(configuration: Configuration, joints: [JointFeasibility; 7]) -> Self {
        let mut intervals = IntervalSet::full();
        for jf in &joints {
            if !jf.intervals.is_full() {
                intervals = intervals.intersect(&jf.intervals);
            }
        }
        FeasibleSet {
            configuration,
            intervals,
            joints,
        }
    }
}

/// The feasible set of `configuration` under the joint limits and the constraints `at` (at the
/// pose `ik` was built for), with each constraint's own set.
pub fn feasible_set_within(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configuration: Configuration,
    at: &ConstraintsAt<'_>,
) -> ConstrainedSet {
    let mut set = feasible_set(ik, limits, configuration);
    if !at.is_empty() {
        set.intervals = set.intervals.intersect(at.intervals());
    }
    ConstrainedSet {
        set,
        constraints: at.sets().to_vec(),
    }
}

/// Only the feasible intervals of `configuration` (no per-joint analysis): the fast path for
/// planners that ask at every waypoint.
pub fn feasible_intervals(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configuration: Configuration,
) -> IntervalSet {
    let forms = ik.joint_forms(configuration);
    let mut intervals = IntervalSet::full();
    for (j, form) in forms.iter().enumerate() {
        if limits.is_unbounded(j) {
            continue;
        }
        let own = joint_intervals(form, j, limits);
        intervals = intervals.intersect(&own);
        if intervals.is_empty() {
            break;
        }
    }
    intervals
}

/// The smallest distance of any joint to its nearer limit at `psi` (rad; negative outside).
pub(crate) fn margin_at(forms: &[JointForm; 7], limits: &JointLimits, psi: f64) -> f64 {
    let (s, c) = trig::sin_cos(psi);
    let mut m = f64::INFINITY;
    for (j, f) in forms.iter().enumerate() {
        m = m.min(limits.margin(j, f.value_sc(s, c)));
    }
    m
}

/// Samples per full turn when looking for the margin's maximum; finer than any joint's own
/// features at ordinary poses, then refined by golden section.
const MARGIN_SAMPLES_PER_TURN: f64 = 96.0;
/// Golden-section steps: shrink the bracket by 0.618^50 ~ 3e-11 of its width.
const GOLDEN_STEPS: usize = 50;

/// A joint whose form's amplitude in psi is below this is taken as independent of psi (the
/// forms' coefficients are entries of rotation products, of scale 1): joint 4 always, others at
/// degenerate poses.
const CONSTANT_AMPLITUDE: f64 = 1e-12;

/// Whether a joint's form does not depend on psi.
fn is_constant(form: &JointForm) -> bool {
    match form {
        JointForm::Constant(_) => true,
        JointForm::Cos { cos, .. } => cos.amplitude() < CONSTANT_AMPLITUDE,
        JointForm::Tan { num, den } => {
            num.amplitude() < CONSTANT_AMPLITUDE && den.amplitude() < CONSTANT_AMPLITUDE
        }
    }
}

/// The arm angle in `intervals` of largest margin under the joint limits and the constraints
/// `at`: the smaller of the joints' margin (rad) and the constraints' scaled clearance (rad, see
/// [`super::CLEARANCE_SCALE`]); with that objective's value. `None` for an empty set.
pub fn best_arm_angle_within(
    ik: &ArmAngleIk,
    configuration: Configuration,
    limits: &JointLimits,
    intervals: &IntervalSet,
    at: &ConstraintsAt<'_>,
) -> Option<(f64, f64)> {
    let forms = &ik.joint_forms(configuration);
    let mut best: Option<(f64, f64)> = None;
    for &(lo, hi) in intervals.intervals() {
        let (psi, m) = max_margin_in_with(forms, limits, lo, hi, |psi| at.margin(psi));
        if best.is_none_or(|(_, bm)| m > bm) {
            best = Some((psi, m));
        }
    }
    best
}

/// The arm angle in `intervals` of largest margin, and that margin; `None` for an empty set.
/// Where a joint that does not depend on psi caps the margin (so that every psi ties), the tie
/// is broken by the margin of the joints that do.
pub fn best_arm_angle(
    ik: &ArmAngleIk,
    configuration: Configuration,
    limits: &JointLimits,
    intervals: &IntervalSet,
) -> Option<(f64, f64)> {
    let forms = &ik.joint_forms(configuration);
    let mut best: Option<(f64, f64)> = None;
    for &(lo, hi) in intervals.intervals() {
        let (psi, m) = max_margin_in(forms, limits, lo, hi);
        if best.is_none_or(|(_, bm)| m > bm) {
            best = Some((psi, m));
        }
    }
    best
}

/// The arm angle of largest margin in [lo, hi] and its margin. The search maximises the margin
/// of the joints that depend on psi; the margin returned is the smaller of that and the margin
/// of the joints that do not (which every psi shares), so ties are broken by the former.
pub(crate) fn max_margin_in(
    forms: &[JointForm; 7],
    limits: &JointLimits,
    lo: f64,
    hi: f64,
) -> (f64, f64) {
    max_margin_in_with(forms, limits, lo, hi, |_| f64::INFINITY)
}

/// [`max_margin_in`] with a further margin `extra(psi)` (rad) that the one maximised is the
/// smaller of: the constraints' scaled clearance.
pub(crate) fn max_margin_in_with(
    forms: &[JointForm; 7],
    limits: &JointLimits,
    lo: f64,
    hi: f64,
    extra: impl Fn(f64) -> f64,
) -> (f64, f64) {
    // The search's limits: a constant joint's are opened to +-infinity, so it never binds.
    let mut searched = *limits;
    let mut fixed_margin = f64::INFINITY;
    for (j, f) in forms.iter().enumerate() {
        if is_constant(f) {
            fixed_margin = fixed_margin.min(limits.margin(j, f.value(lo)));
            searched.lower[j] = f64::NEG_INFINITY;
            searched.upper[j] = f64::INFINITY;
        }
    }
    let (psi, m) = max_varying_margin_in(
        |psi| margin_at(forms, &searched, psi).min(extra(psi)),
        lo,
        hi,
    );
    (psi, m.min(fixed_margin))
}

fn max_varying_margin_in(margin: impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
    let width = hi - lo;
    if width <= 0.0 {
        return (lo, margin(lo));
    }
    let n = ((width / (2.0 * PI) * MARGIN_SAMPLES_PER_TURN).ceil() as usize).max(8);
    let step = width / n as f64;
    let (mut bi, mut bm) = (0, f64::NEG_INFINITY);
    for i in 0..=n {
        let m = margin(lo + step * i as f64);
        if m > bm {
            (bi, bm) = (i, m);
        }
    }
    let (mut a, mut b) = (
        (lo + step * (bi as f64 - 1.0)).max(lo),
        (lo + step * (bi as f64 + 1.0)).min(hi),
    );
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut f1, mut f2) = (margin(x1), margin(x2));
    for _ in 0..GOLDEN_STEPS {
        if f1 < f2 {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + ratio * (b - a);
            f2 = margin(x2);
        } else {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - ratio * (b - a);
            f1 = margin(x1);
        }
    }
    let sampled = lo + step * bi as f64;
    [(x1, f1), (x2, f2), (sampled, bm)]
        .into_iter()
        .fold((sampled, bm), |acc, c| if c.1 > acc.1 { c } else { acc })
}

/// Why a pose has no solution within the limits in the configurations asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoSolution {
    /// The wrist point is beyond the arm's reach (or inside its inner reach).
    OutOfReach(OutOfReach),
    /// q4, fixed by the pose, is outside its limits in every configuration asked for.
    ElbowLimit {
        /// |q4| (rad).
        elbow_angle: f64,
        /// Joint 4's lower limit.
        lower: f64,
        /// Joint 4's upper limit.
        upper: f64,
    },
    /// The elbow is fine but no arm angle keeps all joints within limits.
    JointLimits,
    /// Arm angles keep the joints within their limits, but the elbow constraints remove them all.
    Constraints,
}

/// The reason for an empty answer, given that every configuration in `configurations` has an
/// empty feasible set at a pose whose wrist point is reachable.
pub fn no_solution_reason(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configurations: &[Configuration],
) -> NoSolution {
    elbow_limit(ik, limits, configurations).unwrap_or(NoSolution::JointLimits)
}

/// [`NoSolution::ElbowLimit`] when q4, which the pose fixes (no arm angle changes it), is
/// outside its limits in every one of `configurations`; `None` when one of them keeps it in.
pub fn elbow_limit(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    configurations: &[Configuration],
) -> Option<NoSolution> {
    let q4 = ik.elbow_angle();
    configurations
        .iter()
        .all(|c| !limits.contains(J4, c.elbow.value() * q4))
        .then(|| NoSolution::ElbowLimit {
            elbow_angle: q4,
            lower: limits.lower[J4],
            upper: limits.upper[J4],
        })
}

/// The joint vector of `configuration` at its best arm angle, with that angle and margin.
pub fn best_solution(
    ik: &ArmAngleIk,
    limits: &JointLimits,
    set: &FeasibleSet,
) -> Option<(f64, f64, Joints)> {
    best_arm_angle(ik, set.configuration, limits, &set.intervals)
        .map(|(psi, m)| (psi, m, ik.solve(psi, set.configuration)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Pose, SrsRobot};
    use nalgebra::{Matrix3, Vector3};

    fn dense_check(ik: &ArmAngleIk, limits: &JointLimits, c: Configuration, set: &IntervalSet) {
        let n = 20000;
        for i in 0..=n {
            let psi = -PI + 2.0 * PI * i as f64 / n as f64;
            let q = ik.solve(psi, c);
            let ok = (0..7).all(|j| limits.contains(j, q[j]));
            let near_edge = set
                .intervals()
                .iter()
                .any(|&(lo, hi)| (psi - lo).abs() < 1e-9 || (psi - hi).abs() < 1e-9);
            if !near_edge {
                assert_eq!(
                    ok,
                    set.contains(psi),
                    "config {c} psi {psi}: sampled {ok}, set {:?}",
                    set.intervals()
                );
            }
        }
    }

    #[test]
    fn thesis_pose_5_2_sets_agree_with_sampling() {
        let robot = SrsRobot::LWA;
        let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        for limits in [JointLimits::TABLE_5_1, JointLimits::TABLE_5_2] {
            for c in Configuration::ALL {
                let set = feasible_set(&ik, &limits, c);
                dense_check(&ik, &limits, c, &set.intervals);
                assert_eq!(set.intervals, feasible_intervals(&ik, &limits, c));
            }
        }
    }

    #[test]
    fn best_arm_angle_beats_every_sample() {
        let robot = SrsRobot::LWA;
        let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        let limits = JointLimits::TABLE_5_1;
        let set = feasible_set(&ik, &limits, Configuration::PPP);
        let (psi, m) = best_arm_angle(&ik, Configuration::PPP, &limits, &set.intervals).unwrap();
        assert!(set.intervals.contains(psi));
        for i in 0..=5000 {
            let p = -PI + 2.0 * PI * i as f64 / 5000.0;
            if set.intervals.contains(p) {
                assert!(limits.min_margin(&ik.solve(p, Configuration::PPP)) <= m + 1e-9);
            }
        }
    }

    #[test]
    fn elbow_limit_is_diagnosed() {
        // A wrist point so close to the shoulder that |q4| > 125 deg.
        let robot = SrsRobot::LWA;
        let pose = Pose::new(Matrix3::identity(), Vector3::new(0.1, 0.0, 0.3 + 0.0824));
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        assert!(ik.reference().elbow_angle > 125f64.to_radians());
        for c in Configuration::ALL {
            assert!(
                feasible_set(&ik, &JointLimits::TABLE_5_1, c)
                    .intervals
                    .is_empty()
            );
        }
        assert!(matches!(
            no_solution_reason(&ik, &JointLimits::TABLE_5_1, &Configuration::ALL),
            NoSolution::ElbowLimit { .. }
        ));
    }
}
