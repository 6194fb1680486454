//! Elbow constraints: regions the elbow point or the arm's links (the upper arm S-E and the
//! forearm E-W, as straight segments) stay out of, and ranges the arm angle stays in, each as
//! the exact set of arm angles that satisfies it at a pose.
//!
//! As psi turns only the elbow moves, on its redundancy circle E(psi) = C + A sin psi + B cos psi
//! ([`ElbowCircle`]); the shoulder S and the wrist W stay where they are. So:
//!
//! - elbow point against a half-space: n . E(psi) - d is `a sin psi + b cos psi + c`;
//! - elbow point against a sphere: |E(psi) - P|^2 - R^2 is of the same form, since
//!   |E - C|^2 is the circle's radius squared at every psi;
//! - a link segment against a half-space: a segment is in a half-space iff both its ends are, and
//!   one end (S or W) is fixed;
//! - a link segment F-E against a sphere (F the fixed end, |E - F| = L the link's length at
//!   every psi): with g = (P - F) . (E - F), the squared distance from P to the segment is
//!   |P - F|^2 for g <= 0, |P - F|^2 - g^2 / L^2 for 0 < g < L^2 and |P - F|^2 - 2 g + L^2
//!   beyond: a continuous function of g alone that never increases. The segment is clear iff
//!   g <= g*, one threshold, and g is again `a sin psi + b cos psi + c`. Every constraint's set
//!   is therefore bounded by the closed-form roots of such forms, exactly; no bracketing or
//!   bisection is needed.

use std::f64::consts::PI;

use nalgebra::Vector3;
use smallvec::SmallVec;
use thiserror::Error;

use super::angle::lift;
use super::intervals::{IntervalSet, TrigForm};
use super::inverse::{ArmAngleIk, ElbowCircle};
use super::pose::Pose;

/// Largest number of constraints of one request: each costs a few root solves per pose, and a
/// workcell's fixtures near the elbow are few.
pub const MAX_CONSTRAINTS: usize = 64;

/// Radians of joint-limit margin one metre of clearance counts as, where the two are weighed
/// against each other (the best arm angle, the planner's cost): 5 rad/m, so that 0.1 m of
/// clearance weighs as 0.5 rad of margin, the margin the planner wants of every joint. Arm-angle
/// constraints' margins are radians already and count as they are.
pub const CLEARANCE_SCALE: f64 = 5.0;

/// Which parts of the arm a region constraint applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parts {
    /// The elbow point E.
    pub elbow: bool,
    /// The upper arm, the segment S-E.
    pub upper_arm: bool,
    /// The forearm, the segment E-W.
    pub forearm: bool,
}

impl Parts {
    /// The elbow point only (the default).
    pub const ELBOW: Parts = Parts {
        elbow: true,
        upper_arm: false,
        forearm: false,
    };
    /// Both links (which include the elbow point).
    pub const LINKS: Parts = Parts {
        elbow: true,
        upper_arm: true,
        forearm: true,
    };

    fn is_empty(&self) -> bool {
        !(self.elbow || self.upper_arm || self.forearm)
    }
}

/// One constraint on the arm's self-motion. Points are in the frame of the poses they are used
/// with (the world for a [`super::Robot`]'s, see [`ElbowConstraints::in_frame`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElbowConstraint {
    /// The parts stay outside the ball |x - center| < radius + clearance.
    Sphere {
        /// Centre (m).
        center: Vector3<f64>,
        /// Radius (m), >= 0.
        radius: f64,
        /// Which parts.
        parts: Parts,
        /// Extra distance the parts keep (m), >= 0: the links thickened by it.
        clearance: f64,
    },
    /// The parts stay where normal . x >= offset (+ clearance |normal|).
    HalfSpace {
        /// The normal, pointing into the allowed side; not zero (made unit by
        /// [`ElbowConstraints::new`], with `offset` divided by its length).
        normal: Vector3<f64>,
        /// The offset (m for a unit normal).
        offset: f64,
        /// Which parts.
        parts: Parts,
        /// Extra distance (m) the parts keep from the plane, >= 0.
        clearance: f64,
    },
    /// The arm angle stays within [min, max] on the circle (min > max wraps through pi).
    ArmAngle {
        /// Where the allowed arc starts (rad, in [-pi, pi]).
        min: f64,
        /// Where it ends (rad, in [-pi, pi]).
        max: f64,
    },
}

/// An invalid constraint list; `index` is the constraint's place in the list.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ConstraintError {
    /// More than MAX_CONSTRAINTS constraints.
    #[error("at most {max} elbow constraints, got {count}")]
    TooMany {
        /// How many were given.
        count: usize,
        /// MAX_CONSTRAINTS.
        max: usize,
    },
    /// A number that must be finite is not.
    #[error("constraint {index}: {member} must be finite, got {value:?}")]
    NotFinite {
        /// The constraint.
        index: usize,
        /// The member (`center/1`, `radius`).
        member: String,
        /// The value.
        value: f64,
    },
    /// A length or coordinate beyond MAX_EXTENT.
    #[error("constraint {index}: {member} must be at most {max:e} m in size, got {value:?}")]
    TooFar {
        /// The constraint.
        index: usize,
        /// The member (`center/1`, `radius`, `clearance`).
        member: String,
        /// The value.
        value: f64,
        /// MAX_EXTENT.
        max: f64,
    },
    /// A half-space's plane farther than MAX_EXTENT from the origin.
    #[error(
        "constraint {index}: the plane's distance from the origin, offset / |normal| = {distance:e} m, must be at most {max:e} m (offset {offset:?})"
    )]
    PlaneTooFar {
        /// The constraint.
        index: usize,
        /// The offset given.
        offset: f64,
        /// The offset over the normal's length (m).
        distance: f64,
        /// MAX_EXTENT.
        max: f64,
    },
    /// A half-space's normal is zero.
    #[error("constraint {index}: the normal must not be zero, got {normal:?}")]
    ZeroNormal {
        /// The constraint.
        index: usize,
        /// The normal given.
        normal: [f64; 3],
    },
    /// A negative length.
    #[error("constraint {index}: {member} must be >= 0 m, got {value:?}")]
    Negative {
        /// The constraint.
        index: usize,
        /// `radius` or `clearance`.
        member: &'static str,
        /// The value.
        value: f64,
    },
    /// An arm-angle bound outside [-pi, pi].
    #[error("constraint {index}: {member} must be within [-pi, pi], got {value:?}")]
    ArmAngleOutOfRange {
        /// The constraint.
        index: usize,
        /// `min` or `max`.
        member: &'static str,
        /// The value.
        value: f64,
    },
    /// A region constraint that applies to no part.
    #[error("constraint {index}: applies_to names no part")]
    NoParts {
        /// The constraint.
        index: usize,
    },
}

impl ConstraintError {
    /// Where in the list: the index, and the member below it (`3/normal`).
    pub fn path(&self) -> String {
        match self {
            ConstraintError::TooMany { .. } => String::new(),
            ConstraintError::NotFinite { index, member, .. }
            | ConstraintError::TooFar { index, member, .. } => format!("{index}/{member}"),
            ConstraintError::ZeroNormal { index, .. } => format!("{index}/normal"),
            ConstraintError::PlaneTooFar { index, .. } => format!("{index}/offset"),
            ConstraintError::Negative { index, member, .. }
            | ConstraintError::ArmAngleOutOfRange { index, member, .. } => {
                format!("{index}/{member}")
            }
            ConstraintError::NoParts { index } => format!("{index}/applies_to"),
        }
    }
}

/// A validated list of constraints (at most MAX_CONSTRAINTS, half-space normals unit).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ElbowConstraints {
    items: Vec<ElbowConstraint>,
}

/// The largest length or coordinate (m) a constraint may have, as a request's poses: farther
/// than any arm reaches by orders of magnitude, and near enough that its squares are finite.
pub const MAX_EXTENT: f64 = 1e6;

fn finite(index: usize, member: &str, value: f64) -> Result<(), ConstraintError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConstraintError::NotFinite {
            index,
            member: member.to_string(),
            value,
        })
    }
}

/// A length or coordinate: finite and within MAX_EXTENT.
fn extent(index: usize, member: &str, value: f64) -> Result<(), ConstraintError> {
    finite(index, member, value)?;
    if value.abs() > MAX_EXTENT {
        return Err(ConstraintError::TooFar {
            index,
            member: member.to_string(),
            value,
            max: MAX_EXTENT,
        });
    }
    Ok(())
}

fn finite3(index: usize, member: &str, v: &Vector3<f64>) -> Result<(), ConstraintError> {
    for k in 0..3 {
        finite(index, &format!("{member}/{k}"), v[k])?;
    }
    Ok(())
}

/// A length: finite, not negative, and within MAX_EXTENT (the sign is told first, so that a
/// large negative one is not told its size).
fn non_negative(index: usize, member: &'static str, value: f64) -> Result<(), ConstraintError> {
    finite(index, member, value)?;
    if value < 0.0 {
        return Err(ConstraintError::Negative {
            index,
            member,
            value,
        });
    }
    extent(index, member, value)
}

impl ElbowConstraints {
    /// No constraints.
    pub fn none() -> Self {
        ElbowConstraints::default()
    }

    /// Validate `items`: at most MAX_CONSTRAINTS, every number finite, radii and clearances not
    /// negative, normals not zero (then made unit, the offset divided by the same length),
    /// arm-angle bounds within [-pi, pi], every region applying to some part.
    pub fn new(items: Vec<ElbowConstraint>) -> Result<Self, ConstraintError> {
        if items.len() > MAX_CONSTRAINTS {
            return Err(ConstraintError::TooMany {
                count: items.len(),
                max: MAX_CONSTRAINTS,
            });
        }
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.into_iter().enumerate() {
            out.push(match item {
                ElbowConstraint::Sphere {
                    center,
                    radius,
                    parts,
                    clearance,
                } => {
                    for k in 0..3 {
                        extent(i, &format!("center/{k}"), center[k])?;
                    }
                    non_negative(i, "radius", radius)?;
                    non_negative(i, "clearance", clearance)?;
                    if parts.is_empty() {
                        return Err(ConstraintError::NoParts { index: i });
                    }
                    item
                }
                ElbowConstraint::HalfSpace {
                    normal,
                    offset,
                    parts,
                    clearance,
                } => {
                    finite3(i, "normal", &normal)?;
                    finite(i, "offset", offset)?;
                    non_negative(i, "clearance", clearance)?;
                    // Only its direction counts: scaled by its largest component first, its
                    // length neither overflows (1e308) nor underflows (1e-308).
                    let scale = normal.amax();
                    if scale == 0.0 {
                        return Err(ConstraintError::ZeroNormal {
                            index: i,
                            normal: [normal.x, normal.y, normal.z],
                        });
                    }
                    let length = (normal / scale).norm();
                    // The plane's distance from the origin: within reach of the numbers too.
                    let distance = offset / scale / length;
                    if distance.abs() > MAX_EXTENT {
                        return Err(ConstraintError::PlaneTooFar {
                            index: i,
                            offset,
                            distance,
                            max: MAX_EXTENT,
                        });
                    }
                    if parts.is_empty() {
                        return Err(ConstraintError::NoParts { index: i });
                    }
                    ElbowConstraint::HalfSpace {
                        normal: normal / scale / length,
                        offset: distance,
                        parts,
                        clearance,
                    }
                }
                ElbowConstraint::ArmAngle { min, max } => {
                    for (member, v) in [("min", min), ("max", max)] {
                        finite(i, member, v)?;
                        if !(-PI..=PI).contains(&v) {
                            return Err(ConstraintError::ArmAngleOutOfRange {
                                index: i,
                                member,
                                value: v,
                            });
                        }
                    }
                    item
                }
            });
        }
        Ok(ElbowConstraints { items: out })
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// The constraints, normals unit.
    pub fn items(&self) -> &[ElbowConstraint] {
        &self.items
    }

    /// The same constraints in the frame whose pose is `frame` (given in the constraints'
    /// frame): a robot's world constraints in its base frame with `frame` = its base.
    pub fn in_frame(&self, frame: &Pose) -> Self {
        let inverse = frame.inverse();
        let items = self
            .items
            .iter()
            .map(|&c| match c {
                ElbowConstraint::Sphere {
                    center,
                    radius,
                    parts,
                    clearance,
                } => ElbowConstraint::Sphere {
                    center: inverse.transform_point(&center),
                    radius,
                    parts,
                    clearance,
                },
                // n . (R x + t) >= d  <=>  (R^T n) . x >= d - n . t
                ElbowConstraint::HalfSpace {
                    normal,
                    offset,
                    parts,
                    clearance,
                } => ElbowConstraint::HalfSpace {
                    normal: frame.rotation.transpose() * normal,
                    offset: offset - normal.dot(&frame.position),
                    parts,
                    clearance,
                },
                arm @ ElbowConstraint::ArmAngle { .. } => arm,
            })
            .collect();
        ElbowConstraints { items }
    }

    /// The constraints at the pose `ik` solves: each one's set of arm angles, and their
    /// intersection.
    ///
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// use swivel::kinematics::{ArmAngleIk, ElbowConstraint, ElbowConstraints, Parts, Pose, SrsRobot};
    /// let pose = Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5));
    /// let ik = ArmAngleIk::new(&SrsRobot::LWA, &pose).unwrap();
    /// // The elbow stays above z = 0.5 (in the frame of the pose: the model's base).
    /// let above = ElbowConstraints::new(vec![ElbowConstraint::HalfSpace {
    ///     normal: Vector3::z(),
    ///     offset: 0.5,
    ///     parts: Parts::ELBOW,
    ///     clearance: 0.0,
    /// }])
    /// .unwrap();
    /// let at = above.at(&ik);
    /// let set = at.intervals();
    /// assert!(!set.is_empty() && !set.is_full());
    /// for k in 0..1000 {
    ///     let psi = -3.14159 + 6.28318 * k as f64 / 1000.0;
    ///     assert_eq!(set.contains(psi), ik.elbow(psi).z >= 0.5);
    /// }
    /// ```
    pub fn at(&self, ik: &ArmAngleIk) -> ConstraintsAt<'_> {
        let circle = ik.elbow_circle();
        let sets: Vec<IntervalSet> = self.items.iter().map(|c| local(c, &circle).set()).collect();
        let mut intervals = IntervalSet::full();
        for set in &sets {
            intervals = intervals.intersect(set);
        }
        ConstraintsAt {
            constraints: self,
            circle,
            sets,
            intervals,
        }
    }
}

/// One constraint's conditions at a pose: psi satisfies it iff every form is >= 0 there (and it
/// is not blocked outright, nor outside its arm-angle set).
#[derive(Debug, Clone)]
enum Local {
    /// A fixed end (S or W) violates it: no psi does.
    Blocked,
    /// Conditions `form(psi) >= 0`.
    Forms(SmallVec<[TrigForm; 3]>),
    /// An arm-angle range.
    Arm(IntervalSet),
}

/// The arm angles of the arc [min, max] (wrapping through pi when min > max).
fn arc_set(min: f64, max: f64) -> IntervalSet {
    if min <= max {
        IntervalSet::from_sorted(vec![(min, max)])
    } else {
        IntervalSet::from_sorted(vec![(-PI, max), (min, PI)])
    }
}

/// g* of a segment F-E of squared length `l2` against a ball of radius `r` around P at squared
/// distance `d2` from F: the segment is clear iff (P - F) . (E - F) <= g*; None if F is inside.
fn segment_threshold(d2: f64, l2: f64, r: f64) -> Option<f64> {
    let room = d2 - r * r;
    if room < 0.0 {
        None
    } else if room <= l2 {
        Some((l2 * room).sqrt())
    } else {
        Some(0.5 * (room + l2))
    }
}

fn local(c: &ElbowConstraint, circle: &ElbowCircle) -> Local {
    let (a, b, cc) = (&circle.sin, &circle.cos, &circle.centre);
    let mut forms: SmallVec<[TrigForm; 3]> = SmallVec::new();
    match *c {
        ElbowConstraint::HalfSpace {
            normal,
            offset,
            parts,
            clearance,
        } => {
            let d = offset + clearance;
            for (on, fixed) in [
                (parts.upper_arm, &circle.shoulder),
                (parts.forearm, &circle.wrist),
            ] {
                if on && normal.dot(fixed) < d {
                    return Local::Blocked;
                }
            }
            forms.push(TrigForm::new(
                normal.dot(a),
                normal.dot(b),
                normal.dot(cc) - d,
            ));
        }
        ElbowConstraint::Sphere {
            center,
            radius,
            parts,
            clearance,
        } => {
            let r = radius + clearance;
            let rho2 = circle.radius_squared();
            let cp = cc - center;
            if parts.elbow {
                forms.push(TrigForm::new(
                    2.0 * a.dot(&cp),
                    2.0 * b.dot(&cp),
                    cp.norm_squared() + rho2 - r * r,
                ));
            }
            for (on, fixed) in [
                (parts.upper_arm, &circle.shoulder),
                (parts.forearm, &circle.wrist),
            ] {
                if !on {
                    continue;
                }
                let pf = center - fixed;
                let cf = cc - fixed;
                let l2 = cf.norm_squared() + rho2;
                let Some(g) = segment_threshold(pf.norm_squared(), l2, r) else {
                    return Local::Blocked;
                };
                forms.push(TrigForm::new(-pf.dot(a), -pf.dot(b), g - pf.dot(&cf)));
            }
        }
        ElbowConstraint::ArmAngle { min, max } => return Local::Arm(arc_set(min, max)),
    }
    Local::Forms(forms)
}

/// The distance from `p` to the segment from `f` to `e`.
fn segment_distance(p: &Vector3<f64>, f: &Vector3<f64>, e: &Vector3<f64>) -> f64 {
    let v = e - f;
    let t = ((p - f).dot(&v) / v.norm_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (p - (f + v * t)).norm()
}

impl ElbowConstraint {
    /// Its clearance with the shoulder, elbow and wrist at `shoulder`, `elbow`, `wrist` and the
    /// arm angle `psi`: for a region the smallest distance (m) of the parts beyond the region and
    /// its clearance, for an arm-angle range the angle (rad) to its nearer end; negative when
    /// violated (minus the depth, or the angle outside).
    pub fn clearance(
        &self,
        shoulder: &Vector3<f64>,
        elbow: &Vector3<f64>,
        wrist: &Vector3<f64>,
        psi: f64,
    ) -> f64 {
        match *self {
            ElbowConstraint::Sphere {
                center,
                radius,
                parts,
                clearance,
            } => {
                let r = radius + clearance;
                let mut d = f64::INFINITY;
                if parts.elbow {
                    d = d.min((elbow - center).norm());
                }
                if parts.upper_arm {
                    d = d.min(segment_distance(&center, shoulder, elbow));
                }
                if parts.forearm {
                    d = d.min(segment_distance(&center, wrist, elbow));
                }
                d - r
            }
            ElbowConstraint::HalfSpace {
                normal,
                offset,
                parts,
                clearance,
            } => {
                let mut h = normal.dot(elbow);
                if parts.upper_arm {
                    h = h.min(normal.dot(shoulder));
                }
                if parts.forearm {
                    h = h.min(normal.dot(wrist));
                }
                h - offset - clearance
            }
            ElbowConstraint::ArmAngle { min, max } => {
                let hi = lift(max, min);
                let p = lift(psi, min);
                if p <= hi {
                    (p - min).min(hi - p)
                } else {
                    -(p - hi).min(min + 2.0 * PI - p)
                }
            }
        }
    }

    /// `clearance` as a margin in radians: metres times CLEARANCE_SCALE, radians as they are.
    pub fn scaled(&self, clearance: f64) -> f64 {
        match self {
            ElbowConstraint::ArmAngle { .. } => clearance,
            _ => CLEARANCE_SCALE * clearance,
        }
    }

    /// Whether it is a region (sphere or half-space), whose clearance is in metres.
    pub fn is_region(&self) -> bool {
        !matches!(self, ElbowConstraint::ArmAngle { .. })
    }
}

impl Local {
    /// The arm angles at which the constraint holds.
    fn set(&self) -> IntervalSet {
        match self {
            Local::Blocked => IntervalSet::empty(),
            Local::Arm(set) => set.clone(),
            Local::Forms(forms) => {
                let mut breaks: SmallVec<[f64; 8]> = SmallVec::new();
                breaks.push(-PI);
                for f in forms {
                    breaks.extend_from_slice(f.roots().as_slice());
                }
                breaks.push(PI);
                breaks.sort_unstable_by(f64::total_cmp);
                IntervalSet::from_arcs(&breaks, |lo, hi| {
                    let mid = 0.5 * (lo + hi);
                    forms.iter().all(|f| f.eval(mid) >= 0.0)
                })
            }
        }
    }
}

/// Constraints at one pose: each one's exact set of arm angles, and clearances at any psi.
#[derive(Debug, Clone)]
pub struct ConstraintsAt<'a> {
    constraints: &'a ElbowConstraints,
    circle: ElbowCircle,
    sets: Vec<IntervalSet>,
    intervals: IntervalSet,
}

impl ConstraintsAt<'_> {
    /// Whether there are no constraints.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// The elbow circle of the pose.
    pub fn circle(&self) -> &ElbowCircle {
        &self.circle
    }

    /// The arm angles at which constraint `i` holds.
    pub fn set(&self, i: usize) -> &IntervalSet {
        &self.sets[i]
    }

    /// Each constraint's set, in order.
    pub fn sets(&self) -> &[IntervalSet] {
        &self.sets
    }

    /// The arm angles at which every constraint holds (the circle with none).
    pub fn intervals(&self) -> &IntervalSet {
        &self.intervals
    }

    /// Constraint `i`'s clearance at psi (see [`ElbowConstraint::clearance`]).
    pub fn clearance(&self, i: usize, psi: f64) -> f64 {
        let (s, c) = super::trig::sin_cos(psi);
        let e = self.circle.at_sc(s, c);
        self.constraints.items[i].clearance(&self.circle.shoulder, &e, &self.circle.wrist, psi)
    }

    /// The smallest scaled clearance (rad) at psi from sin and cos psi (INFINITY with none).
    #[inline]
    pub fn margin_sc(&self, s: f64, c: f64, psi: f64) -> f64 {
        if self.sets.is_empty() {
            return f64::INFINITY;
        }
        let e = self.circle.at_sc(s, c);
        let (sh, w) = (&self.circle.shoulder, &self.circle.wrist);
        self.constraints
            .items
            .iter()
            .map(|k| k.scaled(k.clearance(sh, &e, w, psi)))
            .fold(f64::INFINITY, f64::min)
    }

    /// The smallest scaled clearance (rad) at psi (INFINITY with none).
    pub fn margin(&self, psi: f64) -> f64 {
        let (s, c) = super::trig::sin_cos(psi);
        self.margin_sc(s, c, psi)
    }

    /// The smallest clearance (m) of the region constraints at psi (None without regions).
    pub fn region_clearance(&self, psi: f64) -> Option<f64> {
        (0..self.sets.len())
            .filter(|&i| self.constraints.items[i].is_region())
            .map(|i| self.clearance(i, psi))
            .reduce(f64::min)
    }

    /// The constraints violated at psi (their indices).
    pub fn violated(&self, psi: f64) -> Vec<usize> {
        (0..self.sets.len())
            .filter(|&i| self.clearance(i, psi) < 0.0)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Pose;

    #[test]
    fn segment_threshold_is_where_the_distance_reaches_the_radius() {
        // Against a brute-force minimum over the segment, for the three regions of g.
        let (f, p) = (Vector3::zeros(), Vector3::new(0.3, 0.4, 0.0));
        for (e, r) in [
            (Vector3::new(1.0, 0.0, 0.0), 0.2),
            (Vector3::new(0.2, 0.0, 0.0), 0.1),
            (Vector3::new(-0.5, 0.0, 0.0), 0.45),
        ] {
            let l2: f64 = (e - f).norm_squared();
            let g = (p - f).dot(&(e - f));
            let brute = (0..=100_000)
                .map(|k| (p - (f + (e - f) * (k as f64 / 100_000.0))).norm())
                .fold(f64::INFINITY, f64::min);
            let gs = segment_threshold((p - f).norm_squared(), l2, r).unwrap();
            assert_eq!(
                g <= gs,
                brute >= r,
                "{e:?} {r}: g {g} g* {gs} brute {brute}"
            );
            assert!((segment_distance(&p, &f, &e) - brute).abs() < 1e-5);
        }
    }

    #[test]
    fn lengths_past_a_million_metres_are_refused_and_a_huge_normal_is_a_direction() {
        let sphere = |center: Vector3<f64>, radius: f64| ElbowConstraint::Sphere {
            center,
            radius,
            parts: Parts::ELBOW,
            clearance: 0.0,
        };
        let path = |c: ElbowConstraint| ElbowConstraints::new(vec![c]).unwrap_err().path();
        assert_eq!(
            path(sphere(Vector3::new(0.0, 1e308, 0.0), 0.1)),
            "0/center/1"
        );
        assert_eq!(path(sphere(Vector3::zeros(), 2e6)), "0/radius");
        assert!(ElbowConstraints::new(vec![sphere(Vector3::new(1e6, 0.0, 0.0), 1e6)]).is_ok());
        // A large negative radius is told its sign, not its size; a plane too far is told
        // the offset given beside the distance it makes.
        let told = |c: ElbowConstraint| ElbowConstraints::new(vec![c]).unwrap_err().to_string();
        let negative = told(sphere(Vector3::zeros(), -1e300));
        assert!(negative.contains("radius must be >= 0 m"), "{negative}");
        let far = told(ElbowConstraint::HalfSpace {
            normal: Vector3::new(0.0, 0.0, 1e-300),
            offset: 0.1,
            parts: Parts::ELBOW,
            clearance: 0.0,
        });
        assert!(
            far.contains("offset / |normal| = 1e299 m") && far.contains("(offset 0.1)"),
            "{far}"
        );
        // Offsets of 0.5 m along each unit normal.
        for (normal, offset, want) in [
            (
                Vector3::new(1e308, 1e308, 0.0),
                0.5 * 2f64.sqrt() * 1e308,
                Vector3::new(1.0, 1.0, 0.0),
            ),
            (
                Vector3::new(0.0, 3e-300, 4e-300),
                2.5e-300,
                Vector3::new(0.0, 3.0, 4.0),
            ),
        ] {
            let c = ElbowConstraints::new(vec![ElbowConstraint::HalfSpace {
                normal,
                offset,
                parts: Parts::ELBOW,
                clearance: 0.0,
            }])
            .unwrap();
            let ElbowConstraint::HalfSpace {
                normal: unit,
                offset,
                ..
            } = c.items[0]
            else {
                panic!()
            };
            assert!((unit - want.normalize()).norm() < 1e-6, "{unit:?}");
            assert!((offset - 0.5).abs() < 1e-9, "{offset}");
        }
        // A plane 0.5 m along a normal of length 5e-320 is 1e319 m away.
        let far = ElbowConstraint::HalfSpace {
            normal: Vector3::new(0.0, 3e-320, 4e-320),
            offset: 0.5,
            parts: Parts::ELBOW,
            clearance: 0.0,
        };
        assert_eq!(path(far), "0/offset");
    }

    #[test]
    fn invalid_constraints_name_their_member() {
        let bad = |c: ElbowConstraint| ElbowConstraints::new(vec![c]).unwrap_err().path();
        assert_eq!(
            bad(ElbowConstraint::HalfSpace {
                normal: Vector3::zeros(),
                offset: 0.0,
                parts: Parts::ELBOW,
                clearance: 0.0
            }),
            "0/normal"
        );
        assert_eq!(
            bad(ElbowConstraint::Sphere {
                center: Vector3::zeros(),
                radius: -1.0,
                parts: Parts::ELBOW,
                clearance: 0.0
            }),
            "0/radius"
        );
        assert_eq!(
            bad(ElbowConstraint::Sphere {
                center: Vector3::new(0.0, f64::NAN, 0.0),
                radius: 1.0,
                parts: Parts::ELBOW,
                clearance: 0.0
            }),
            "0/center/1"
        );
        assert_eq!(
            bad(ElbowConstraint::ArmAngle { min: 0.0, max: 4.0 }),
            "0/max"
        );
        let many = vec![ElbowConstraint::ArmAngle { min: 0.0, max: 1.0 }; MAX_CONSTRAINTS + 1];
        assert!(matches!(
            ElbowConstraints::new(many),
            Err(ConstraintError::TooMany { count: 65, .. })
        ));
    }

    #[test]
    fn wrapping_arm_angle_range_and_its_clearance() {
        let c = ElbowConstraint::ArmAngle {
            min: 3.0,
            max: -3.0,
        };
        let z = Vector3::zeros();
        assert!((c.clearance(&z, &z, &z, PI) - (PI - 3.0)).abs() < 1e-15);
        assert!((c.clearance(&z, &z, &z, 0.0) + 3.0).abs() < 1e-15);
        assert_eq!(arc_set(3.0, -3.0).intervals(), &[(-PI, -3.0), (3.0, PI)]);
    }

    #[test]
    fn a_frame_change_keeps_the_clearance() {
        let frame = Pose::new(
            nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.9).into_inner(),
            Vector3::new(0.4, -0.2, 0.9),
        );
        let world = ElbowConstraints::new(vec![
            ElbowConstraint::HalfSpace {
                normal: Vector3::new(0.0, 0.0, 2.0),
                offset: 0.2,
                parts: Parts::ELBOW,
                clearance: 0.0,
            },
            ElbowConstraint::Sphere {
                center: Vector3::new(0.3, 0.1, 0.5),
                radius: 0.1,
                parts: Parts::ELBOW,
                clearance: 0.0,
            },
        ])
        .unwrap();
        let local = world.in_frame(&frame);
        let x = Vector3::new(0.1, 0.2, 0.3);
        let xw = frame.transform_point(&x);
        for i in 0..2 {
            let a = world.items()[i].clearance(&xw, &xw, &xw, 0.0);
            let b = local.items()[i].clearance(&x, &x, &x, 0.0);
            assert!((a - b).abs() < 1e-14, "{i}: {a} {b}");
        }
        // The half-space was normalised: z >= 0.1.
        assert!((world.items()[0].clearance(&xw, &xw, &xw, 0.0) - (xw.z - 0.1)).abs() < 1e-15);
    }
}
