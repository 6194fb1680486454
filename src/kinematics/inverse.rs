//! Closed-form inverse kinematics at an arm angle (Algorithm 1) in all 8 configurations.
//!
//! Every joint is a function of psi of one of two forms (section 4.3): `atan2(n(psi), d(psi))`
//! ("tan" joints 1, 3, 5, 7) or `sign * acos(c(psi))` ("cos" joints 2, 6), where n, d and c
//! are `a sin psi + b cos psi + c`. [`ArmAngleIk`] precomputes the matrices of eq. (4.18)
//! once per pose, so a solution at a new psi costs one `sin_cos` and a few dozen flops.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};

use super::angle::half_open;
use super::intervals::TrigForm;
use super::pose::Pose;
use super::reference::{OutOfReach, Reference};
use super::robot::{Configuration, Joints, Sign, SrsRobot};
use super::trig;

/// R3_4(q4)^T = (Rz(q4) Rx(pi/2))^T from (sin q4, cos q4).
fn r34_transposed((s, c): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(c, s, 0.0, 0.0, 0.0, 1.0, s, -c, 0.0)
}

/// A joint as a function of psi: the two closed forms of section 4.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum JointForm {
    /// theta = atan2(num(psi), den(psi)) (eq. 4.45).
    Tan {
        /// Numerator n(psi).
        num: TrigForm,
        /// Denominator d(psi).
        den: TrigForm,
    },
    /// theta = sign * acos(cos(psi)) (eq. 4.56).
    Cos {
        /// cos(theta) as a function of psi.
        cos: TrigForm,
        /// The joint's sign: the configuration's shoulder or wrist sign.
        sign: Sign,
    },
    /// theta independent of psi (the elbow, joint 4).
    Constant(f64),
}

impl JointForm {
    /// The joint angle at `psi`, in (-pi, pi].
    pub fn value(&self, psi: f64) -> f64 {
        let (s, c) = trig::sin_cos(psi);
        self.value_sc(s, c)
    }

    /// The joint angle from sin psi and cos psi.
    #[inline]
    pub fn value_sc(&self, s: f64, c: f64) -> f64 {
        match self {
            JointForm::Tan { num, den } => {
                half_open(trig::atan2(num.eval_sc(s, c), den.eval_sc(s, c)))
            }
            JointForm::Cos { cos, sign } => {
                sign.value() * trig::acos(cos.eval_sc(s, c).clamp(-1.0, 1.0))
            }
            JointForm::Constant(v) => *v,
        }
    }
}

/// The matrices A, B, C with M(psi) = A sin psi + B cos psi + C.
#[derive(Debug, Clone, Copy)]
struct Trig3 {
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    c: Matrix3<f64>,
}

impl Trig3 {
    #[inline]
    fn eval(&self, s: f64, c: f64) -> Matrix3<f64> {
        self.a * s + self.b * c + self.c
    }

    fn entry(&self, i: usize, j: usize, scale: f64) -> TrigForm {
        TrigForm::new(
            scale * self.a[(i, j)],
            scale * self.b[(i, j)],
            scale * self.c[(i, j)],
        )
    }
}

/// One elbow sign's precomputed matrices.
#[derive(Debug, Clone, Copy)]
struct Branch {
    q4: f64,
    /// R0_3(psi) (eq. 4.18).
    shoulder: Trig3,
    /// R4_7(psi) = R3_4^T R0_3(psi)^T R (eq. 4.33).
    wrist: Trig3,
}

/// The elbow's redundancy circle of one pose: E(psi) = centre + sin psi * `sin` + cos psi *
/// `cos` (the two vectors orthogonal to the shoulder-wrist axis and of the circle's radius), and
/// the shoulder and wrist points, which do not move as psi turns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElbowCircle {
    /// The shoulder point S.
    pub shoulder: Vector3<f64>,
    /// The wrist point W.
    pub wrist: Vector3<f64>,
    /// The circle's centre, on the shoulder-wrist axis.
    pub centre: Vector3<f64>,
    /// The elbow's offset from the centre per sin psi.
    pub sin: Vector3<f64>,
    /// The elbow's offset from the centre per cos psi.
    pub cos: Vector3<f64>,
}

impl ElbowCircle {
    /// The elbow point from sin psi and cos psi.
    #[inline]
    pub fn at_sc(&self, s: f64, c: f64) -> Vector3<f64> {
        self.centre + self.sin * s + self.cos * c
    }

    /// The squared radius (the mean of the two offsets' squares: equal to rounding).
    pub fn radius_squared(&self) -> f64 {
        0.5 * (self.sin.norm_squared() + self.cos.norm_squared())
    }
}

/// Closed-form inverse kinematics for one pose at any arm angle, in any configuration.
#[derive(Debug, Clone, Copy)]
pub struct ArmAngleIk {
    reference: Reference,
    branches: [Branch; 2],
    upper_arm: f64,
}

impl ArmAngleIk {
    /// Precompute the solver for `pose`, or report that its wrist point is out of reach.
    pub fn new(robot: &SrsRobot, pose: &Pose) -> Result<Self, OutOfReach> {
        let reference = Reference::new(robot, pose)?;
        let u = reference.axis;
        let k = u.cross_matrix();
        let r0 = reference.rotation;
        // eq. (4.18): R0_3(psi) = (I + sin psi K + (1 - cos psi) K^2) R0_3'
        //                       = sin psi (K R0_3') - cos psi (K^2 R0_3') + (u u^T) R0_3'.
        let a = k * r0;
        let up = Trig3 {
            a,
            b: -(k * a),
            c: u * (r0.transpose() * u).transpose(),
        };
        // R0_3(psi)^T R, shared by both elbow signs.
        let rotation = pose.rotation;
        let shoulder_t_r = [
            up.a.tr_mul(&rotation),
            up.b.tr_mul(&rotation),
            up.c.tr_mul(&rotation),
        ];
        let (sin4, cos4) = reference.elbow_sin_cos;
        let wrist = |r34_t: Matrix3<f64>, flip: bool| {
            let m = |x: &Matrix3<f64>| {
                if flip {
                    r34_t * flip_rows(x)
                } else {
                    r34_t * x
                }
            };
            Trig3 {
                a: m(&shoulder_t_r[0]),
                b: m(&shoulder_t_r[1]),
                c: m(&shoulder_t_r[2]),
            }
        };
        let elbow_up = Branch {
            q4: reference.elbow_angle,
            shoulder: up,
            wrist: wrist(r34_transposed((sin4, cos4)), false),
        };
        // Elbow -1: the same elbow point with the joint-4 axis reversed, R0_3 diag(-1, 1, -1),
        // and q4 = -q4+.
        let elbow_down = Branch {
            q4: -reference.elbow_angle,
            shoulder: Trig3 {
                a: flip_columns(&up.a),
                b: flip_columns(&up.b),
                c: flip_columns(&up.c),
            },
            wrist: wrist(r34_transposed((-sin4, cos4)), true),
        };
        Ok(ArmAngleIk {
            reference,
            branches: [elbow_up, elbow_down],
            upper_arm: robot.links().shoulder_elbow,
        })
    }

    /// The reference arm of this pose.
    pub(crate) fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The wrist point W of this pose (the flange point moved back along the tool axis).
    pub fn wrist(&self) -> Vector3<f64> {
        self.reference.wrist
    }

    /// q4 of the elbow-up (+) configurations, in [0, pi] (eq. 4.5): the same at every arm
    /// angle.
    pub fn elbow_angle(&self) -> f64 {
        self.reference.elbow_angle
    }

    /// The arm angle of an elbow point of this pose: the right-handed angle about the
    /// shoulder-wrist axis from the reference elbow E0 to it.
    pub fn arm_angle_of_elbow(&self, elbow: &Vector3<f64>) -> f64 {
        self.reference.arm_angle_of_elbow(elbow)
    }

    fn branch(&self, elbow: Sign) -> &Branch {
        &self.branches[usize::from(elbow == Sign::Negative)]
    }

    /// The joint vector of `configuration` at arm angle `psi`.
    pub fn solve(&self, psi: f64, configuration: Configuration) -> Joints {
        let (s, c) = trig::sin_cos(psi);
        self.solve_sc(s, c, configuration)
    }

    /// [`Self::solve`] from sin psi and cos psi (for callers that sweep a fixed grid of arm
    /// angles: `solve(psi)` is this of the sine and cosine it takes from libm's `sincos`).
    #[inline]
    pub fn solve_sc(&self, s: f64, c: f64, configuration: Configuration) -> Joints {
        let base = base_solution(self.branch(configuration.elbow), s, c);
        with_signs(&base, configuration.shoulder, configuration.wrist)
    }

    /// All 8 solutions at `psi`, in the order of [`Configuration::ALL`].
    pub fn solve_all(&self, psi: f64) -> [Joints; 8] {
        let (s, c) = trig::sin_cos(psi);
        self.solve_all_sc(s, c)
    }

    /// All 8 solutions from sin psi and cos psi (for callers that sweep a fixed grid of arm
    /// angles and keep its sines and cosines).
    pub fn solve_all_sc(&self, s: f64, c: f64) -> [Joints; 8] {
        let bases = base_solutions(&self.branches, s, c);
        Configuration::ALL.map(|cfg| {
            with_signs(
                &bases[usize::from(cfg.elbow == Sign::Negative)],
                cfg.shoulder,
                cfg.wrist,
            )
        })
    }

    /// The elbow point at arm angle `psi` (the same for all 8 configurations).
    pub fn elbow(&self, psi: f64) -> Vector3<f64> {
        let (s, c) = trig::sin_cos(psi);
        self.elbow_sc(s, c)
    }

    /// The elbow point from sin psi and cos psi: the upper arm is -y3 of R0_3(psi).
    #[inline]
    pub fn elbow_sc(&self, s: f64, c: f64) -> Vector3<f64> {
        let b = &self.branches[0].shoulder;
        let col = b.a.column(1) * s + b.b.column(1) * c + b.c.column(1);
        self.reference.shoulder - col * self.upper_arm
    }

    /// The circle the elbow moves on as psi turns, with the fixed shoulder and wrist points.
    pub fn elbow_circle(&self) -> ElbowCircle {
        let b = &self.branches[0].shoulder;
        let l = self.upper_arm;
        ElbowCircle {
            shoulder: self.reference.shoulder,
            wrist: self.reference.wrist,
            centre: self.reference.shoulder - b.c.column(1) * l,
            sin: -b.a.column(1) * l,
            cos: -b.b.column(1) * l,
        }
    }

    /// Each joint of `configuration` as a closed form in psi (eqs. 4.26-4.44 with atan2).
    ///
    /// Where the shoulder (or wrist) is singular at every arm angle (q2 = 0, or q6 = 0, for all
    /// psi: a stretched arm along the base axis, or along the tool axis), q1 and q3 (q5 and q7)
    /// are not separately defined and their atan2 forms are rounding over rounding. The solver
    /// then takes q1 = 0 (q5 = 0) and the rest in q3 (q7), and so do these forms, so that the
    /// feasible set describes the joints the solver returns.
    pub(crate) fn joint_forms(&self, configuration: Configuration) -> [JointForm; 7] {
        let b = self.branch(configuration.elbow);
        let g = configuration.shoulder.value();
        let h = configuration.wrist.value();
        let (m, w) = (&b.shoulder, &b.wrist);
        let cos2 = m.entry(2, 1, -1.0);
        let cos6 = w.entry(2, 2, 1.0);
        let (q1, q3) = match singular_everywhere(&m.entry(1, 1, 1.0), &m.entry(0, 1, 1.0), &cos2) {
            Some(c) => singular_pair(m, g, c),
            None => (
                JointForm::Tan {
                    num: m.entry(1, 1, -g),
                    den: m.entry(0, 1, -g),
                },
                JointForm::Tan {
                    num: m.entry(2, 2, g),
                    den: m.entry(2, 0, -g),
                },
            ),
        };
        let (q5, q7) = match singular_everywhere(&w.entry(1, 2, 1.0), &w.entry(0, 2, 1.0), &cos6) {
            Some(c) => singular_pair(w, h, c),
            None => (
                JointForm::Tan {
                    num: w.entry(1, 2, h),
                    den: w.entry(0, 2, h),
                },
                JointForm::Tan {
                    num: w.entry(2, 1, h),
                    den: w.entry(2, 0, -h),
                },
            ),
        };
        [
            q1,
            JointForm::Cos {
                cos: cos2,
                sign: configuration.shoulder,
            },
            q3,
            JointForm::Constant(b.q4),
            q5,
            JointForm::Cos {
                cos: cos6,
                sign: configuration.wrist,
            },
            q7,
        ]
    }
}

/// Below this, sin of a spherical pair's middle joint counts as exactly 0: the pair's first
/// joint is then free, and the solver sets it to 0 (~1e-12 is rounding of an exact zero in
/// entries of rotation products).
const PAIR_SINGULAR: f64 = 1e-12;

/// The first and last joints of a spherical pair singular at every arm angle, with the pair's
/// `sign` and the sign `c` of its middle joint's cosine: the solver's convention, first = 0 (pi
/// when flipped) and last the sum or difference of the two, read from the top-left block of `t`.
fn singular_pair(t: &Trig3, sign: f64, c: f64) -> (JointForm, JointForm) {
    (
        JointForm::Constant(if sign > 0.0 { 0.0 } else { PI }),
        JointForm::Tan {
            num: t.entry(1, 0, sign),
            den: t.entry(0, 0, sign * c),
        },
    )
}

/// The sign of the middle joint's cosine (+1 at 0, -1 at pi) if the pair is singular at every
/// arm angle: the first joint's atan2 arguments `num` and `den` (the middle joint's sine times
/// a sine and a cosine) stay below PAIR_SINGULAR in norm for every psi, so the solver takes its
/// convention everywhere.
fn singular_everywhere(num: &TrigForm, den: &TrigForm, cos: &TrigForm) -> Option<f64> {
    let bound = |f: &TrigForm| f.c.abs() + f.amplitude();
    (bound(num).hypot(bound(den)) < PAIR_SINGULAR).then(|| cos.c.signum())
}

/// `diag(-1, 1, -1) * m`.
fn flip_rows(m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = *m;
    out.row_mut(0).neg_mut();
    out.row_mut(2).neg_mut();
    out
}

/// `m * diag(-1, 1, -1)`.
fn flip_columns(m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = *m;
    out.column_mut(0).neg_mut();
    out.column_mut(2).neg_mut();
    out
}

/// The solution of one elbow branch with shoulder and wrist signs +1.
#[inline]
fn base_solution(b: &Branch, s: f64, c: f64) -> Joints {
    joints_from(&b.shoulder.eval(s, c), b.q4, &b.wrist.eval(s, c))
}

/// The solutions of both elbow branches with shoulder and wrist signs +1, each bit for bit
/// [`base_solution`]'s, with half the arctangents and arc cosines.
///
/// The elbow -1 branch is the +1 one turned: R0_3 diag(-1, 1, -1) keeps R0_3's middle column,
/// so q1 and q2 are the same; R4_7 is diag(-1, -1, 1) R4_7+ (R3_4(-q4) = Ry(pi) R3_4(q4)
/// Rz(pi)), so q6 and q7 are the same and the atan2 arguments of q3 and q5 are negated, which
/// [`trig::atan2_opposed`] answers with one arctangent. The branch's own matrices are still
/// evaluated, and each shared value is taken only where its arguments, computed from them, are
/// the same numbers (or exactly the negated ones): otherwise (a zero of either sign from a
/// cancellation) the joint is solved on its own, so the answer never differs from solving the
/// branch alone (a NaN, from NaN input, is a NaN either way, its payload aside).
#[inline]
fn base_solutions(branches: &[Branch; 2], s: f64, c: f64) -> [Joints; 2] {
    let [up, down] = branches;
    let (m, w) = (up.shoulder.eval(s, c), up.wrist.eval(s, c));
    let (md, wd) = (down.shoulder.eval(s, c), down.wrist.eval(s, c));
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    let opposed = |a: f64, b: f64| a.to_bits() == (-b).to_bits();

    // The shoulder: q1 and q2 from the middle column.
    let c2 = (-m[(2, 1)]).clamp(-1.0, 1.0);
    let s2 = (1.0 - c2 * c2).sqrt();
    let q2 = trig::acos(c2);
    let (n1, d1) = (-m[(1, 1)], -m[(0, 1)]);
    let (q1, s1, c1) = first_angle(n1, d1);
    let c2d = (-md[(2, 1)]).clamp(-1.0, 1.0);
    let (q2d, s2d) = if same(c2d, c2) {
        (q2, s2)
    } else {
        (trig::acos(c2d), (1.0 - c2d * c2d).sqrt())
    };
    let (n1d, d1d) = (-md[(1, 1)], -md[(0, 1)]);
    let (q1d, s1d, c1d) = if same(n1d, n1) && same(d1d, d1) {
        (q1, s1, c1)
    } else {
        first_angle(n1d, d1d)
    };
    let cos3 = c1 * c2 * m[(0, 0)] + s1 * c2 * m[(1, 0)] - s2 * m[(2, 0)];
    let sin3 = -s1 * m[(0, 0)] + c1 * m[(1, 0)];
    let cos3d = c1d * c2d * md[(0, 0)] + s1d * c2d * md[(1, 0)] - s2d * md[(2, 0)];
    let sin3d = -s1d * md[(0, 0)] + c1d * md[(1, 0)];
    let (q3, q3d) = if opposed(sin3d, sin3) && opposed(cos3d, cos3) {
        trig::atan2_opposed(sin3, cos3)
    } else {
        (trig::atan2(sin3, cos3), trig::atan2(sin3d, cos3d))
    };

    // The wrist: q6 from the last column's third entry, q5 from its negated first two.
    let c6 = w[(2, 2)].clamp(-1.0, 1.0);
    let s6 = (1.0 - c6 * c6).sqrt();
    let q6 = trig::acos(c6);
    let c6d = wd[(2, 2)].clamp(-1.0, 1.0);
    let (q6d, s6d) = if same(c6d, c6) {
        (q6, s6)
    } else {
        (trig::acos(c6d), (1.0 - c6d * c6d).sqrt())
    };
    let (n5, d5, n5d, d5d) = (w[(1, 2)], w[(0, 2)], wd[(1, 2)], wd[(0, 2)]);
    let ((q5, s5, c5), (q5d, s5d, c5d)) = if opposed(n5d, n5) && opposed(d5d, d5) {
        first_angles_opposed(n5, d5)
    } else {
        (first_angle(n5, d5), first_angle(n5d, d5d))
    };
    let cos7 = c5 * c6 * w[(0, 0)] + s5 * c6 * w[(1, 0)] - s6 * w[(2, 0)];
    let sin7 = -s5 * w[(0, 0)] + c5 * w[(1, 0)];
    let q7 = trig::atan2(sin7, cos7);
    let cos7d = c5d * c6d * wd[(0, 0)] + s5d * c6d * wd[(1, 0)] - s6d * wd[(2, 0)];
    let sin7d = -s5d * wd[(0, 0)] + c5d * wd[(1, 0)];
    let q7d = if same(sin7d, sin7) && same(cos7d, cos7) {
        q7
    } else {
        trig::atan2(sin7d, cos7d)
    };
    [
        [q1, q2, half_open(q3), up.q4, q5, q6, half_open(q7)],
        [q1d, q2d, half_open(q3d), down.q4, q5d, q6d, half_open(q7d)],
    ]
}

/// [`first_angle`] of (n, d) and of (-n, -d), with one arctangent.
#[inline]
fn first_angles_opposed(n: f64, d: f64) -> ((f64, f64, f64), (f64, f64, f64)) {
    let r = (n * n + d * d).sqrt();
    if r < PAIR_SINGULAR {
        ((0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    } else {
        let (a, b) = trig::atan2_opposed(n, d);
        // (-n) / r as first_angle(-n, -d) divides, not -(n / r) (the same number).
        ((half_open(a), n / r, d / r), (half_open(b), -n / r, -d / r))
    }
}

/// `q + pi` wrapped into (-pi, pi]. A tiny positive `q` minus pi rounds to -pi, which is
/// the same angle as pi: it comes out as pi.
#[inline]
pub(crate) fn opposite(q: f64) -> f64 {
    half_open(if q > 0.0 { q - PI } else { q + PI })
}

/// The solution with the given shoulder and wrist signs, from the (+, +) one of its branch:
/// flipping the shoulder maps (q1, q2, q3) to (q1 + pi, -q2, q3 + pi), the wrist (q5, q6, q7)
/// to (q5 + pi, -q6, q7 + pi) (Rz(pi) Ry(-q) Rz(pi) = Ry(q)), so 8 solutions cost two.
#[inline]
fn with_signs(base: &Joints, shoulder: Sign, wrist: Sign) -> Joints {
    let mut q = *base;
    if shoulder == Sign::Negative {
        q[0] = opposite(q[0]);
        q[1] = -q[1];
        q[2] = opposite(q[2]);
    }
    if wrist == Sign::Negative {
        q[4] = opposite(q[4]);
        q[5] = -q[5];
        q[6] = opposite(q[6]);
    }
    q
}

/// The first of two joints of a spherical pair from a column (n, d) of the form
/// (sin a sin b, cos a sin b): (a, sin a, cos a); a = 0 when sin b is 0 (below PAIR_SINGULAR)
/// and a is free.
#[inline]
fn first_angle(n: f64, d: f64) -> (f64, f64, f64) {
    let r = (n * n + d * d).sqrt();
    if r < PAIR_SINGULAR {
        (0.0, 0.0, 1.0)
    } else {
        (half_open(trig::atan2(n, d)), n / r, d / r)
    }
}

/// Joints from R0_3 (`m`), q4 and R4_7 (`w`) with shoulder and wrist signs +1.
///
/// q1, q2, q5, q6 follow the formulas of docs/conventions.md (eqs. 4.26, 4.27, 4.40, 4.41 with atan2). q3 and q7
/// are read from the residual rotation Rz(q3) = R0_2(q1, q2)^T R0_3 Rx(pi/2) instead of their
/// own atan2 (eqs. 4.30, 4.44): the same angle where both are defined, but exact through the
/// algorithmic singularities sin q2 = 0 and sin q6 = 0, where the atan2 forms are 0/0.
#[inline]
fn joints_from(m: &Matrix3<f64>, q4: f64, w: &Matrix3<f64>) -> Joints {
    let c2 = (-m[(2, 1)]).clamp(-1.0, 1.0);
    let s2 = (1.0 - c2 * c2).sqrt();
    let q2 = trig::acos(c2);
    let (q1, s1, c1) = first_angle(-m[(1, 1)], -m[(0, 1)]);
    // R0_2 = Rz(q1) Ry(q2): columns (c1 c2, s1 c2, -s2) and (-s1, c1, 0).
    let cos3 = c1 * c2 * m[(0, 0)] + s1 * c2 * m[(1, 0)] - s2 * m[(2, 0)];
    let sin3 = -s1 * m[(0, 0)] + c1 * m[(1, 0)];
    let q3 = half_open(trig::atan2(sin3, cos3));

    let c6 = w[(2, 2)].clamp(-1.0, 1.0);
    let s6 = (1.0 - c6 * c6).sqrt();
    let q6 = trig::acos(c6);
    let (q5, s5, c5) = first_angle(w[(1, 2)], w[(0, 2)]);
    let cos7 = c5 * c6 * w[(0, 0)] + s5 * c6 * w[(1, 0)] - s6 * w[(2, 0)];
    let sin7 = -s5 * w[(0, 0)] + c5 * w[(1, 0)];
    let q7 = half_open(trig::atan2(sin7, cos7));
    [q1, q2, q3, q4, q5, q6, q7]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward::{arm_angle, flange_pose, residual};

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    fn pose_5_2() -> Pose {
        Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5))
    }

    #[test]
    fn thesis_pose_5_2_at_zero_arm_angle() {
        let ik = ArmAngleIk::new(&SrsRobot::LWA, &pose_5_2()).unwrap();
        let q = ik.solve(0.0, Configuration::PPP);
        let expected = [90.5729, 9.0346, 0.0, 120.6674, 180.0, 129.7020, 89.4271];
        for j in 0..7 {
            let diff = crate::kinematics::wrap_angle(q[j] - deg(expected[j])).abs();
            assert!(
                diff < deg(1e-4),
                "joint {}: {} deg, expected {}",
                j + 1,
                q[j].to_degrees(),
                expected[j]
            );
        }
    }

    #[test]
    fn reference_arm_reaches_the_wrist() {
        let robot = SrsRobot::LWA;
        let pose = pose_5_2();
        let r = Reference::new(&robot, &pose).unwrap();
        let l = robot.links();
        let forearm = r.rotation
            * Vector3::new(r.elbow_angle.sin(), -r.elbow_angle.cos(), 0.0)
            * l.elbow_wrist;
        let wrist = pose.position - pose.rotation.column(2) * l.wrist_tool;
        assert!((r.elbow + forearm - wrist).norm() < 1e-14);
    }

    #[test]
    fn all_eight_solutions_reach_the_pose_and_share_the_elbow() {
        let robot = SrsRobot::LWA;
        let pose = pose_5_2();
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        for psi in [-3.0, -1.0, 0.0, 0.7, 2.5, PI] {
            let all = ik.solve_all(psi);
            for (i, q) in all.iter().enumerate() {
                let (dp, dr) = residual(&robot, &pose, q);
                assert!(dp < 1e-12 && dr < 1e-12, "config {i} psi {psi}: {dp} {dr}");
                assert_eq!(Configuration::of(q), Configuration::ALL[i]);
                assert_eq!(*q, ik.solve(psi, Configuration::ALL[i]));
                let elbow = crate::kinematics::forward::Frames::new(&robot, q)
                    .points()
                    .elbow;
                assert!((elbow - ik.elbow(psi)).norm() < 1e-12);
                let back = arm_angle(&robot, q).unwrap();
                assert!(crate::kinematics::wrap_angle(back - psi).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn both_branches_at_once_are_each_branch_solved_alone_bit_for_bit() {
        // Random arms within the limits, and the special ones: axis-aligned tools (exact zeros
        // in the rotation), the wrist over the base, a stretched elbow, q2 = 0 and q6 = 0.
        let robot = SrsRobot::LWA;
        let mut uniform = crate::kinematics::test_draws::uniform(0x24_0002);
        let mut poses = vec![pose_5_2()];
        for x in [-0.2, -0.1, 0.0, 0.05, 0.2] {
            poses.push(Pose::new(Matrix3::identity(), Vector3::new(x, -0.6, 0.3)));
            poses.push(Pose::new(Matrix3::identity(), Vector3::new(x, 0.0, 0.8824)));
        }
        let down = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
        poses.push(Pose::new(down, Vector3::new(0.5, 0.1, 0.3)));
        for q in [
            [0.4, 0.0, 0.9, 1.2, -0.6, 0.8, 0.3],
            [0.4, 0.7, 0.9, 1.2, -0.6, 0.0, 0.3],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.2, 0.5, -0.3, 0.0, 0.1, 0.4, 0.0],
        ] {
            poses.push(flange_pose(&robot, &q));
        }
        for _ in 0..400 {
            let q: Joints = std::array::from_fn(|_| uniform(-2.5, 2.5));
            poses.push(flange_pose(&robot, &q));
        }
        let mut angles: Vec<(f64, f64)> = Vec::new();
        for cells in [60, 360] {
            let width = 2.0 * PI / cells as f64;
            angles.extend((0..cells).map(|i| (-PI + (i as f64 + 0.5) * width).sin_cos()));
        }
        angles.extend([0.0, PI, -PI, 0.5 * PI].map(trig::sin_cos));
        let mut solved = 0;
        for pose in &poses {
            let Ok(ik) = ArmAngleIk::new(&robot, pose) else {
                continue;
            };
            let mut mine = angles.clone();
            mine.extend((0..40).map(|_| trig::sin_cos(uniform(-PI, PI))));
            for (s, c) in mine {
                let both = base_solutions(&ik.branches, s, c);
                for (b, got) in both.iter().enumerate() {
                    let alone = base_solution(&ik.branches[b], s, c);
                    assert_eq!(got.map(f64::to_bits), alone.map(f64::to_bits), "{pose:?}");
                }
                solved += 1;
            }
        }
        assert!(solved > 150_000, "{solved}");
    }

    #[test]
    fn joint_forms_agree_with_the_solver() {
        let robot = SrsRobot::LWA;
        let pose = Pose::new(
            nalgebra::Rotation3::from_euler_angles(0.3, -0.5, 1.2).into_inner(),
            Vector3::new(0.3, -0.2, 0.6),
        );
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        for c in Configuration::ALL {
            let forms = ik.joint_forms(c);
            for psi in [-2.9, -1.3, 0.1, 1.7, 3.0] {
                let q = ik.solve(psi, c);
                for j in 0..7 {
                    let d = crate::kinematics::wrap_angle(forms[j].value(psi) - q[j]).abs();
                    assert!(d < 1e-12, "config {c} joint {} psi {psi}", j + 1);
                }
            }
        }
    }

    #[test]
    fn shoulder_singularity_uses_q1_zero() {
        // Wrist point on the base z axis: the reference q1' is undefined and taken as 0.
        let robot = SrsRobot::LWA;
        let pose = Pose::new(
            Matrix3::identity(),
            Vector3::new(0.0, 0.0, 0.3 + 0.5 + 0.0824),
        );
        let r = Reference::new(&robot, &pose).unwrap();
        assert_eq!(r.axis.xy().norm(), 0.0);
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        // Straight above the shoulder q2' = -beta < 0, so at psi = 0 the (-, +, +) solution is
        // the reference arm itself: q1 = q1' = 0 and q3 = 0.
        let q = ik.solve(
            0.0,
            Configuration::new(Sign::Negative, Sign::Positive, Sign::Positive),
        );
        assert!(
            q[0].abs() < 1e-12 && q[2].abs() < 1e-12,
            "q1 = {}, q3 = {}",
            q[0],
            q[2]
        );
        for psi in [-2.0, 0.0, 1.0] {
            for q in ik.solve_all(psi) {
                let (dp, dr) = residual(&robot, &pose, &q);
                assert!(dp < 1e-12 && dr < 1e-12);
            }
        }
    }

    #[test]
    fn algorithmic_singularity_q2_zero_stays_exact() {
        // q2 = 0 exactly: q1 and q3 are only defined through their sum.
        let robot = SrsRobot::LWA;
        let q = [0.4, 0.0, 0.9, 1.2, -0.6, 0.8, 0.3];
        let pose = flange_pose(&robot, &q);
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        let psi = arm_angle(&robot, &q).unwrap();
        let sol = ik.solve(psi, Configuration::PPP);
        let (dp, dr) = residual(&robot, &pose, &sol);
        assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
        assert!(crate::kinematics::wrap_angle(sol[0] + sol[2] - (q[0] + q[2])).abs() < 1e-9);
    }

    #[test]
    fn wrist_beyond_reach_is_out_of_reach() {
        let robot = SrsRobot::LWA;
        let pose = Pose::new(Matrix3::identity(), Vector3::new(0.8, 0.0, 0.3));
        let e = ArmAngleIk::new(&robot, &pose).unwrap_err();
        assert!(e.distance > e.outer);
        let near = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.3 + 0.0824));
        let e = ArmAngleIk::new(&robot, &near).unwrap_err();
        assert!(e.distance < e.inner);
    }

    #[test]
    fn wrist_exactly_at_the_reach_limit_is_stretched() {
        let robot = SrsRobot::LWA;
        let reach = robot.wrist_reach();
        let pose = Pose::new(
            Matrix3::identity(),
            Vector3::new(0.0, 0.0, 0.3 + reach + 0.0824),
        );
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        assert_eq!(ik.reference().elbow_angle, 0.0);
        let q = ik.solve(0.3, Configuration::PPP);
        let (dp, dr) = residual(&robot, &pose, &q);
        assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
        // Inner limit: the arm folded, |W - S| = |se - ew|.
        let inner = robot.wrist_inner_reach();
        let pose = Pose::new(Matrix3::identity(), Vector3::new(inner, 0.0, 0.3 + 0.0824));
        let ik = ArmAngleIk::new(&robot, &pose).unwrap();
        assert!((ik.reference().elbow_angle - PI).abs() < 1e-6);
        for q in ik.solve_all(1.0) {
            let (dp, dr) = residual(&robot, &pose, &q);
            assert!(dp < 1e-9 && dr < 1e-9, "{dp} {dr}");
        }
    }
}
