//! Sets of arm angles as sorted disjoint closed intervals of [-pi, pi], and the exact roots of
//! `a sin psi + b cos psi + c = 0` that bound them.

use std::f64::consts::PI;

use smallvec::SmallVec;

use super::angle::{lift, wrap_to_circle};
use super::trig;

/// `a sin psi + b cos psi + c`: every joint's numerator, denominator or cosine (section 4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TrigForm {
    /// Coefficient of sin psi.
    pub a: f64,
    /// Coefficient of cos psi.
    pub b: f64,
    /// Constant term.
    pub c: f64,
}

/// Coefficients below this are rounding of an exact zero: the forms are entries of products
/// of rotation matrices, so their natural scale is 1.
const COEFFICIENT_ZERO: f64 = 1e-14;
/// |cos(psi - phi)| up to 1 + this still counts as a (double) root: the tangent case, where
/// rounding can push the exact value 1 just past it.
const TANGENCY_SLACK: f64 = 1e-12;

impl TrigForm {
    /// The form with these coefficients.
    pub const fn new(a: f64, b: f64, c: f64) -> Self {
        TrigForm { a, b, c }
    }

    /// Its value at psi.
    pub fn eval(&self, psi: f64) -> f64 {
        let (s, c) = trig::sin_cos(psi);
        self.eval_sc(s, c)
    }

    /// Its value from sin psi and cos psi.
    #[inline]
    pub fn eval_sc(&self, s: f64, c: f64) -> f64 {
        self.a * s + self.b * c + self.c
    }

    /// `self - k`.
    pub fn shifted(&self, k: f64) -> Self {
        TrigForm::new(self.a, self.b, self.c - k)
    }

    /// `cos(theta) * self - sin(theta) * other`: zero where atan2(self, other) = theta (or theta + pi).
    pub fn rotated_against(&self, other: &TrigForm, theta: f64) -> Self {
        let (s, c) = trig::sin_cos(theta);
        TrigForm::new(
            c * self.a - s * other.a,
            c * self.b - s * other.b,
            c * self.c - s * other.c,
        )
    }

    /// Amplitude sqrt(a^2 + b^2).
    pub fn amplitude(&self) -> f64 {
        // The coefficients are entries of rotation products (|x| <= 2): no overflow to guard
        // against, so plain sqrt, a fraction of hypot's cost.
        (self.a * self.a + self.b * self.b).sqrt()
    }

    /// The roots in [-pi, pi) (at most two; a double root once). An identically zero form has
    /// no isolated roots and gives none.
    ///
    /// With a sin psi + b cos psi = r cos(psi - phi), phi = atan2(a, b) (the fixed form of
    /// eq. 4.59): psi = phi +- acos(-c / r). atan2 and acos are within an ulp, so the roots are
    /// exact to rounding except near a double root, where no method does better.
    pub fn roots(&self) -> Roots {
        let r = self.amplitude();
        if r <= COEFFICIENT_ZERO {
            return Roots::none();
        }
        let k = -self.c / r;
        if k.abs() > 1.0 + TANGENCY_SLACK {
            return Roots::none();
        }
        let phi = trig::atan2(self.a, self.b);
        let delta = trig::acos(k.clamp(-1.0, 1.0));
        if delta == 0.0 || delta == PI {
            return Roots::one(wrap_to_circle(phi + delta));
        }
        Roots::two(wrap_to_circle(phi - delta), wrap_to_circle(phi + delta))
    }
}

/// Sorts a few arm angles (a joint's or a branch's breaks, tens at most) by insertion, in the
/// order of `f64::total_cmp`: for so few, cheaper than the standard library's general sort.
pub(crate) fn sort_few(v: &mut [f64]) {
    for i in 1..v.len() {
        let x = v[i];
        let mut k = i;
        while k > 0 && x.total_cmp(&v[k - 1]).is_lt() {
            v[k] = v[k - 1];
            k -= 1;
        }
        v[k] = x;
    }
}

/// Up to two roots on the circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Roots {
    values: [f64; 2],
    len: usize,
}

impl Roots {
    fn none() -> Self {
        Roots {
            values: [0.0; 2],
            len: 0,
        }
    }
    fn one(a: f64) -> Self {
        Roots {
            values: [a, 0.0],
            len: 1,
        }
    }
    fn two(a: f64, b: f64) -> Self {
        Roots {
            values: [a, b],
            len: 2,
        }
    }

    /// The roots as a slice.
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

/// A closed interval [lo, hi] of arm angles, lo <= hi, within [-pi, pi].
pub type Interval = (f64, f64);

/// A set of arm angles: sorted, disjoint, closed intervals within [-pi, pi]. A set that wraps
/// through +-pi is two pieces, one ending at pi and one starting at -pi; the circle is
/// `[(-pi, pi)]`.
#[derive(Debug, PartialEq, Default)]
pub struct IntervalSet {
    // Inline up to 4 pieces: sets are built at every waypoint of a plan, and a joint's own set
    // has at most 3.
    intervals: SmallVec<[Interval; 4]>,
}

// By hand: the derived clone extends the copy item by item; the pieces are `Copy`, so one copy
// of the slice does (the 56 per-joint sets of all 8 configurations are cloned from 22).
impl Clone for IntervalSet {
    fn clone(&self) -> Self {
        IntervalSet {
            intervals: SmallVec::from_slice(&self.intervals),
        }
    }
}

impl IntervalSet {
    /// The empty set.
    pub fn empty() -> Self {
        IntervalSet {
            intervals: SmallVec::new(),
        }
    }

    /// The whole circle.
    pub fn full() -> Self {
        IntervalSet {
            intervals: smallvec::smallvec![(-PI, PI)],
        }
    }

    /// A set from intervals that are already sorted, disjoint and within [-pi, pi].
    pub fn from_sorted(intervals: Vec<Interval>) -> Self {
        debug_assert!(intervals.windows(2).all(|w| w[0].1 < w[1].0));
        debug_assert!(
            intervals
                .iter()
                .all(|&(lo, hi)| lo <= hi && lo >= -PI && hi <= PI)
        );
        IntervalSet {
            intervals: intervals.into(),
        }
    }

    /// The set of arcs between consecutive `breaks` (sorted, within [-pi, pi], starting at -pi
    /// and ending at pi) for which `keep` holds, adjacent kept arcs merged.
    pub fn from_arcs(breaks: &[f64], mut keep: impl FnMut(f64, f64) -> bool) -> Self {
        Self::from_numbered_arcs(breaks, |_, lo, hi| keep(lo, hi))
    }

    /// [`IntervalSet::from_arcs`] with a value given for each arc: `values[k]` belongs to the
    /// arc from `breaks[k]` to `breaks[k + 1]`, which is kept where `keep` holds for it.
    pub(crate) fn from_arc_values(
        breaks: &[f64],
        values: &[f64],
        keep: impl Fn(f64) -> bool,
    ) -> Self {
        Self::from_numbered_arcs(breaks, |k, _, _| keep(values[k]))
    }

    /// [`IntervalSet::from_arcs`], `keep` told each arc's index too.
    fn from_numbered_arcs(breaks: &[f64], mut keep: impl FnMut(usize, f64, f64) -> bool) -> Self {
        let mut intervals: SmallVec<[Interval; 4]> = SmallVec::new();
        for (k, w) in breaks.windows(2).enumerate() {
            let (lo, hi) = (w[0], w[1]);
            if hi <= lo || !keep(k, lo, hi) {
                continue;
            }
            match intervals.last_mut() {
                Some(last) if last.1 == lo => last.1 = hi,
                _ => intervals.push((lo, hi)),
            }
        }
        IntervalSet { intervals }
    }

    /// The intervals.
    pub fn intervals(&self) -> &[Interval] {
        &self.intervals
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.intervals.is_empty()
    }

    /// Whether the set is the whole circle.
    pub fn is_full(&self) -> bool {
        self.intervals[..] == [(-PI, PI)]
    }

    /// Total length (rad).
    pub fn measure(&self) -> f64 {
        self.intervals.iter().map(|(lo, hi)| hi - lo).sum()
    }

    /// Whether `psi` (taken in [-pi, pi]) lies in the set.
    pub fn contains(&self, psi: f64) -> bool {
        self.intervals
            .iter()
            .any(|&(lo, hi)| psi >= lo && psi <= hi)
    }

    /// The intersection of two sets.
    pub fn intersect(&self, other: &IntervalSet) -> IntervalSet {
        let (a, b) = (&self.intervals, &other.intervals);
        let (mut i, mut j) = (0, 0);
        let mut out = SmallVec::new();
        while i < a.len() && j < b.len() {
            let lo = a[i].0.max(b[j].0);
            let hi = a[i].1.min(b[j].1);
            if lo <= hi {
                out.push((lo, hi));
            }
            if a[i].1 < b[j].1 { i += 1 } else { j += 1 }
        }
        IntervalSet { intervals: out }
    }

    /// The pieces as arcs of the circle: a set that wraps through +-pi (one piece ends at pi,
    /// another starts at -pi) has those two joined into one arc (lo, hi + 2 pi).
    pub fn arcs(&self) -> Vec<Arc> {
        let v = &self.intervals;
        let arc = |&(lo, hi): &Interval| Arc { lo, hi };
        if v.len() >= 2 && v[0].0 == -PI && v[v.len() - 1].1 == PI {
            let mut arcs: Vec<Arc> = v[1..v.len() - 1].iter().map(arc).collect();
            arcs.push(Arc {
                lo: v[v.len() - 1].0,
                hi: v[0].1 + 2.0 * PI,
            });
            arcs
        } else {
            v.iter().map(arc).collect()
        }
    }
}

/// An arc of the circle [lo, hi]: lo in [-pi, pi], hi - lo in [0, 2 pi] (hi may pass pi). Unlike
/// an [`Interval`] (a piece of [-pi, pi]) it may wrap through +-pi: a distinct type, so the
/// two are never mixed up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Where it starts.
    pub lo: f64,
    /// Where it ends, lo <= hi <= lo + 2 pi.
    pub hi: f64,
}

impl Arc {
    /// Its length (rad).
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// The arm angle a fraction `f` of the way from `lo` to `hi`, in [-pi, pi).
    pub fn at(self, f: f64) -> f64 {
        wrap_to_circle(self.lo + f * (self.hi - self.lo))
    }

    /// Whether it contains `psi` (taken modulo 2 pi).
    pub fn contains(self, psi: f64) -> bool {
        lift(psi, self.lo) <= self.hi
    }

    /// The same arc turned by `delta`.
    pub fn turned(self, delta: f64) -> Arc {
        let lo = wrap_to_circle(self.lo + delta);
        Arc {
            lo,
            hi: lo + self.width(),
        }
    }

    /// Length of its overlap with `other` (negative when they do not meet: minus the gap).
    pub fn overlap(self, other: Arc) -> f64 {
        [-2.0 * PI, 0.0, 2.0 * PI]
            .iter()
            .map(|k| self.hi.min(other.hi + k) - self.lo.max(other.lo + k))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Distance (rad) from `psi` to the arc on the circle; 0 inside.
    pub fn distance(self, psi: f64) -> f64 {
        if self.contains(psi) {
            return 0.0;
        }
        let to_lo = wrap_to_circle(self.lo - psi).abs();
        let to_hi = wrap_to_circle(psi - self.hi).abs();
        to_lo.min(to_hi)
    }

    /// `psi` moved onto the arc, at least `inset` inside its ends (or to its middle if it is
    /// narrower than twice that).
    pub fn clamp(self, psi: f64, inset: f64) -> f64 {
        let inset = inset.min(0.5 * self.width());
        let lifted = lift(psi, self.lo - (PI - 0.5 * self.width()));
        wrap_to_circle(lifted.clamp(self.lo + inset, self.hi - inset))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sort_few_orders_as_total_cmp() {
        let mut v = [3.0, -0.0, 0.0, -PI, 1.5, -2.0, 0.0, PI, -0.0, 1.5];
        let mut w = v;
        sort_few(&mut v);
        w.sort_by(f64::total_cmp);
        assert_eq!(v.map(f64::to_bits), w.map(f64::to_bits));
    }

    #[test]
    fn roots_solve_the_form() {
        let f = TrigForm::new(0.3, -0.8, 0.2);
        let roots = f.roots();
        assert_eq!(roots.as_slice().len(), 2);
        for &r in roots.as_slice() {
            assert!(f.eval(r).abs() < 1e-15, "{}", f.eval(r));
            assert!((-PI..PI).contains(&r));
        }
    }

    #[test]
    fn no_roots_when_the_constant_dominates() {
        assert!(TrigForm::new(0.3, 0.4, 0.6).roots().as_slice().is_empty());
        assert!(TrigForm::new(0.0, 0.0, 0.0).roots().as_slice().is_empty());
    }

    #[test]
    fn tangent_form_has_one_root() {
        let f = TrigForm::new(0.6, 0.8, -1.0);
        let r = f.roots();
        assert_eq!(r.as_slice().len(), 1);
        assert!((r.as_slice()[0] - 0.6f64.atan2(0.8)).abs() < 1e-15);
    }

    #[test]
    fn intersection_and_arcs() {
        let a = IntervalSet::from_sorted(vec![(-PI, -2.0), (-1.0, 1.0), (2.5, PI)]);
        let b = IntervalSet::from_sorted(vec![(-2.5, 0.0), (3.0, PI)]);
        assert_eq!(
            a.intersect(&b).intervals(),
            &[(-2.5, -2.0), (-1.0, 0.0), (3.0, PI)]
        );
        assert_eq!(
            a.arcs(),
            vec![
                Arc { lo: -1.0, hi: 1.0 },
                Arc {
                    lo: 2.5,
                    hi: -2.0 + 2.0 * PI
                }
            ]
        );
        assert!((a.measure() - (PI - 2.0 + 2.0 + PI - 2.5)).abs() < 1e-15);
    }

    #[test]
    fn arcs_merge_when_adjacent() {
        let s = IntervalSet::from_arcs(&[-PI, -1.0, 0.0, 1.0, PI], |lo, _| lo != 0.0);
        assert_eq!(s.intervals(), &[(-PI, 0.0), (1.0, PI)]);
        assert_eq!(
            IntervalSet::from_arcs(&[-PI, PI], |_, _| true),
            IntervalSet::full()
        );
    }
}
