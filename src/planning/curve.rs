//! TCP curves other than one straight line: a chain of legs (lines and circular arcs) from a
//! start pose, consecutive legs joined by blends inside spheres about their corners. The
//! curve is parameterised by its position's arc length (s in [0, 1] of the whole), so dp/ds
//! keeps its length through every junction; the orientation slerps along each leg and is
//! blended with the position.
//!
//! A blend between legs A and B with radius r about their corner C runs from where A enters the
//! sphere of radius r about C to where B leaves it. Both legs are extrapolated past the corner
//! and run at unit speed in a common parameter x in [0, X] (A's entry at 0, B's exit at X), and
//! p(x) = (1 - w) pA(x) + w pB(x), R(x) = RA(x) exp(w log(RA(x)^T RB(x))), with the quintic
//! smoothstep w(x / X) = 10 u^3 - 15 u^4 + 6 u^5: w, w' and w'' vanish at both ends, so the
//! blend meets both legs C2 in position and orientation. For two lines
//! |p - C| <= (1 - w) |pA - C| + w |pB - C| = |x - r| <= r: inside the sphere.

use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::kinematics::{Pose, Readable, rotation_angle};

/// How far the interim point of an arc must be from the line through its start and goal, and
/// how far apart its start and goal must be, and how equidistant a center from both (m): the
/// issue's 1e-6 m, a thousandth of a millimetre, far below any cell's accuracy.
pub const CIRCLE_TOLERANCE: f64 = 1e-6;

/// Smallest sine of the angle start-center-goal of an arc about a center: below it the start
/// and goal are (nearly) opposite, the shorter arc has no well-defined plane.
const MIN_ARC_SINE: f64 = 1e-6;

/// Slack (m) on a blend's fit: a radius of exactly half a leg, or two blends that meet, fit
/// though the leg's length, computed from its ends (a LIN's start is where the previous one's
/// joints put the TCP), is a rounding (~1e-16 m) short of it. Far below any cell's accuracy.
const BLEND_SLACK: f64 = 1e-9;

/// Chords a blend's length and rotation angle are summed over (a leg's are exact): their
/// relative error is about (turn / FIGURE_POINTS)^2 / 24, under 1e-5 for a quarter turn.
const FIGURE_POINTS: usize = 256;

/// How a leg's circle is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArcThrough {
    /// A point the arc passes through between its start and goal.
    Interim(Vector3<f64>),
    /// The circle's center: the shorter arc.
    Center(Vector3<f64>),
}

/// The shape of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A straight line.
    Line,
    /// A circular arc.
    Arc(ArcThrough),
}

/// One leg of a chain: from where the last one ended to `goal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    /// Its goal pose (of the TCP).
    pub goal: Pose,
    /// Line or arc.
    pub shape: Shape,
    /// The radius of the blend into the next leg (m): none on the last leg.
    pub blend_radius: Option<f64>,
}

/// Why a chain cannot be built; `leg` is the index of the leg whose member is wrong.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CurveError {
    /// The interim point is on the line through the start and the goal (or they coincide).
    #[error(
        "the interim point is {distance:.3e} m from the line through the start and goal ({chord:.3e} m apart): no circle is defined (at least {CIRCLE_TOLERANCE:e} m both)"
    )]
    Collinear {
        /// The leg.
        leg: usize,
        /// The interim's distance from the line (m).
        distance: f64,
        /// The start's distance from the goal (m).
        chord: f64,
    },
    /// The center is not equidistant from the start and the goal, or is no center of a plane.
    #[error(
        "the center is {start_radius:.9} m from the start and {goal_radius:.9} m from the goal (sine of the arc's angle {sine:.3e}): no shorter arc about it joins them (equal to {CIRCLE_TOLERANCE:e} m, the start and goal neither equal nor opposite)"
    )]
    NotACenter {
        /// The leg.
        leg: usize,
        /// The start's distance from the center (m).
        start_radius: f64,
        /// The goal's distance from the center (m).
        goal_radius: f64,
        /// Sine of the angle start-center-goal.
        sine: f64,
    },
    /// A blend radius exceeds half of one of the legs it joins.
    #[error(
        "the blend radius {} m exceeds half of leg {of}'s length {} m",
        Readable(*.radius),
        Readable(*.length)
    )]
    BlendTooLarge {
        /// The leg that ends with the blend.
        leg: usize,
        /// The radius (m).
        radius: f64,
        /// The leg too short for it (this one or the next).
        of: usize,
        /// Its length (m).
        length: f64,
    },
    /// Two blend spheres overlap: the corners are closer than the sum of their radii, or the
    /// first blend leaves a leg after the second enters it.
    #[error(
        "the blend sphere of radius {} m overlaps the previous one's ({} m): their corners are {} m apart",
        Readable(*.radius),
        Readable(*.previous_radius),
        Readable(*.distance)
    )]
    BlendsOverlap {
        /// The leg that ends with the second blend.
        leg: usize,
        /// Its radius (m).
        radius: f64,
        /// The previous blend's radius (m).
        previous_radius: f64,
        /// The corners' distance (m).
        distance: f64,
    },
    /// An arc's blend sphere holds the whole circle: the arc never leaves it.
    #[error(
        "the blend radius {} m is more than the diameter {} m of leg {of}'s circle: the arc never leaves the sphere",
        Readable(*.radius),
        Readable(*.diameter)
    )]
    SphereHoldsCircle {
        /// The leg that ends with the blend.
        leg: usize,
        /// The radius (m).
        radius: f64,
        /// The arc's leg.
        of: usize,
        /// Its circle's diameter (m).
        diameter: f64,
    },
    /// A blend radius that is not a positive finite length.
    #[error("the blend radius must be a positive length (m), got {radius:?}")]
    BadRadius {
        /// The leg.
        leg: usize,
        /// The radius.
        radius: f64,
    },
}

impl CurveError {
    /// The machine-readable code: `circle_undefined` or `blend_overlap` (`invalid` for a
    /// radius that is no length).
    pub fn code(&self) -> &'static str {
        match self {
            CurveError::Collinear { .. } | CurveError::NotACenter { .. } => "circle_undefined",
            CurveError::BadRadius { .. } => "invalid",
            _ => "blend_overlap",
        }
    }

    /// The leg whose member is wrong.
    pub fn leg(&self) -> usize {
        match *self {
            CurveError::Collinear { leg, .. }
            | CurveError::NotACenter { leg, .. }
            | CurveError::BlendTooLarge { leg, .. }
            | CurveError::BlendsOverlap { leg, .. }
            | CurveError::SphereHoldsCircle { leg, .. }
            | CurveError::BadRadius { leg, .. } => leg,
        }
    }

    /// The leg's member that is wrong: `interim`, `center` or `blend_radius`.
    pub fn member(&self) -> &'static str {
        match self {
            CurveError::Collinear { .. } => "interim",
            CurveError::NotACenter { .. } => "center",
            _ => "blend_radius",
        }
    }

    /// This error with its leg moved by `offset` (a chain that starts at leg `offset` of a
    /// longer list).
    pub fn offset(mut self, offset: usize) -> Self {
        match &mut self {
            CurveError::Collinear { leg, .. }
            | CurveError::NotACenter { leg, .. }
            | CurveError::BadRadius { leg, .. }
            | CurveError::BlendsOverlap { leg, .. } => *leg += offset,
            CurveError::BlendTooLarge { leg, of, .. }
            | CurveError::SphereHoldsCircle { leg, of, .. } => {
                *leg += offset;
                *of += offset;
            }
        }
        self
    }
}

/// A leg's geometry, in its arc length x (m), defined beyond [0, length] too: a blend
/// extrapolates its legs past their corner.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Primitive {
    Line {
        start: Vector3<f64>,
        /// Unit direction.
        direction: Vector3<f64>,
        orientation: Slerp,
    },
    Arc {
        center: Vector3<f64>,
        /// Unit vector from the center to the start.
        e1: Vector3<f64>,
        /// Unit vector in the plane, a quarter turn on in the direction of travel.
        e2: Vector3<f64>,
        /// Radius at the start and its change per radian (a center given to 1e-6 m: the
        /// radius turns into the goal's so that the goal is met exactly).
        radius: f64,
        radius_rate: f64,
        /// Mean radius: x / mean is the angle.
        mean: f64,
        orientation: Slerp,
    },
}

/// The orientation along a leg: R(x) = R0 exp(x / length * angle * axis) (axis in R0's frame).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slerp {
    start: Matrix3<f64>,
    axis: Unit<Vector3<f64>>,
    /// Radians per metre of the leg.
    rate: f64,
}

impl Slerp {
    fn new(start: &Matrix3<f64>, goal: &Matrix3<f64>, length: f64) -> Self {
        let relative = start.transpose() * goal;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(relative));
        let (axis, angle) = q.axis_angle().unwrap_or((Vector3::z_axis(), 0.0));
        Slerp {
            start: *start,
            axis,
            // A leg that does not move has no length to turn over (a chain refuses it).
            rate: if length > 0.0 { angle / length } else { 0.0 },
        }
    }

    fn at(&self, x: f64) -> Matrix3<f64> {
        self.start * Rotation3::from_axis_angle(&self.axis, self.rate * x).into_inner()
    }
}

impl Primitive {
    fn at(&self, x: f64) -> (Vector3<f64>, Matrix3<f64>) {
        match self {
            Primitive::Line {
                start,
                direction,
                orientation,
            } => (start + direction * x, orientation.at(x)),
            Primitive::Arc {
                center,
                e1,
                e2,
                radius,
                radius_rate,
                mean,
                orientation,
            } => {
                let theta = x / mean;
                let r = radius + radius_rate * theta;
                (
                    center + (e1 * theta.cos() + e2 * theta.sin()) * r,
                    orientation.at(x),
                )
            }
        }
    }

    /// The arc length from either end of the leg to where it crosses the sphere of radius `r`
    /// about that end, or None if the sphere holds the whole circle.
    fn reach_of_sphere(&self, r: f64) -> Option<f64> {
        match self {
            Primitive::Line { .. } => Some(r),
            // A chord of length r spans the arc 2 rho asin(r / (2 rho)).
            Primitive::Arc { mean, .. } => {
                (r <= 2.0 * mean).then(|| 2.0 * mean * (r / (2.0 * mean)).asin())
            }
        }
    }

    fn transformed(&self, frame: &Pose) -> Self {
        let rot = |s: &Slerp| Slerp {
            start: frame.rotation * s.start,
            ..*s
        };
        match self {
            Primitive::Line {
                start,
                direction,
                orientation,
            } => Primitive::Line {
                start: frame.transform_point(start),
                direction: frame.rotation * direction,
                orientation: rot(orientation),
            },
            Primitive::Arc {
                center,
                e1,
                e2,
                radius,
                radius_rate,
                mean,
                orientation,
            } => Primitive::Arc {
                center: frame.transform_point(center),
                e1: frame.rotation * e1,
                e2: frame.rotation * e2,
                radius: *radius,
                radius_rate: *radius_rate,
                mean: *mean,
                orientation: rot(orientation),
            },
        }
    }
}

/// A leg from `start` to `goal`, and its length (m).
fn primitive(
    leg: usize,
    start: &Pose,
    goal: &Pose,
    shape: Shape,
) -> Result<(Primitive, f64), CurveError> {
    let (a, b) = (start.position, goal.position);
    match shape {
        Shape::Line => {
            let length = (b - a).norm();
            let direction = if length > 0.0 {
                (b - a) / length
            } else {
                Vector3::zeros()
            };
            Ok((
                Primitive::Line {
                    start: a,
                    direction,
                    orientation: Slerp::new(&start.rotation, &goal.rotation, length),
                },
                length,
            ))
        }
        Shape::Arc(through) => {
            let (center, normal) = match through {
                ArcThrough::Interim(m) => {
                    let (u, v) = (m - a, b - a);
                    let chord = v.norm();
                    let distance = if chord > 0.0 {
                        (u - v * (u.dot(&v) / (chord * chord))).norm()
                    } else {
                        u.norm()
                    };
                    if chord < CIRCLE_TOLERANCE || distance < CIRCLE_TOLERANCE {
                        return Err(CurveError::Collinear {
                            leg,
                            distance,
                            chord,
                        });
                    }
                    let n = u.cross(&v);
                    let center = a
                        + (v * u.norm_squared() - u * v.norm_squared()).cross(&n)
                            / (2.0 * n.norm_squared());
                    (center, n.normalize())
                }
                ArcThrough::Center(c) => {
                    let (ra, rb) = ((a - c).norm(), (b - c).norm());
                    let n = (a - c).cross(&(b - c));
                    let sine = if ra > 0.0 && rb > 0.0 {
                        n.norm() / (ra * rb)
                    } else {
                        0.0
                    };
                    if (ra - rb).abs() > CIRCLE_TOLERANCE
                        || ra < CIRCLE_TOLERANCE
                        || sine < MIN_ARC_SINE
                    {
                        return Err(CurveError::NotACenter {
                            leg,
                            start_radius: ra,
                            goal_radius: rb,
                            sine,
                        });
                    }
                    (c, n.normalize())
                }
            };
            let (ra, rb) = ((a - center).norm(), (b - center).norm());
            let e1 = (a - center) / ra;
            let e2 = normal.cross(&e1);
            let to = b - center;
            let mut angle = to.dot(&e2).atan2(to.dot(&e1));
            if angle <= 0.0 {
                angle += std::f64::consts::TAU;
            }
            let mean = 0.5 * (ra + rb);
            let length = angle * mean;
            Ok((
                Primitive::Arc {
                    center,
                    e1,
                    e2,
                    radius: ra,
                    radius_rate: (rb - ra) / angle,
                    mean,
                    orientation: Slerp::new(&start.rotation, &goal.rotation, length),
                },
                length,
            ))
        }
    }
}

/// One piece of the chain, over its own parameter x in [0, span].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// Leg `leg` from its arc length `from` on.
    Part { leg: usize, from: f64 },
    /// The blend from leg `leg` (at its arc length `from_a` + x) into leg `leg + 1` (at its
    /// `from_b` + x, negative before its start).
    Blend {
        leg: usize,
        from_a: f64,
        from_b: f64,
    },
}

/// The quintic smoothstep and its value at u in [0, 1].
fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// Where a blend runs, in s of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlendSpan {
    /// The leg that ends with it.
    pub leg: usize,
    /// Its radius (m).
    pub radius: f64,
    /// The corner it rounds (the leg's goal position).
    pub corner: Vector3<f64>,
    /// Where it leaves the leg (s of the curve).
    pub start: f64,
    /// Where it joins the next leg.
    pub end: f64,
}

/// A chain of legs from a start pose, blended at the corners that ask for it, parameterised by
/// arc length over s in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    start: Pose,
    goal: Pose,
    primitives: Vec<Primitive>,
    pieces: Vec<Piece>,
    /// The parameter at each piece's start, and the total at the end (m).
    knots: Vec<f64>,
    /// The parameter (m) that s = 1 is: the total, or less for the curve's start up to there
    /// ([`Curve::until`]).
    end: f64,
    /// Each leg's end in s (of its last piece: after the blend it ends with).
    leg_ends: Vec<f64>,
    blends: Vec<BlendSpan>,
    length: f64,
    rotation_angle: f64,
}

impl Curve {
    /// The chain from `start` through `legs`. A leg without a blend radius other than the
    /// last is a corner the TCP would stop at: a chain's inner legs all have radii (a
    /// sequence breaks it there), so such a leg is refused as a zero radius.
    ///
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// use swivel::kinematics::Pose;
    /// use swivel::planning::{ArcThrough, Curve, Leg, Shape};
    /// let at = |x, y| Pose::new(Matrix3::identity(), Vector3::new(x, y, 0.3));
    /// let curve = Curve::chain(at(0.0, 0.0), &[
    ///     Leg { goal: at(0.2, 0.0), shape: Shape::Line, blend_radius: Some(0.05) },
    ///     Leg { goal: at(0.4, 0.2), shape: Shape::Arc(ArcThrough::Center(Vector3::new(0.2, 0.2, 0.3))), blend_radius: None },
    /// ]).unwrap();
    /// assert_eq!(curve.tcp(1.0).position, Vector3::new(0.4, 0.2, 0.3));
    /// let corner = Vector3::new(0.2, 0.0, 0.3);
    /// assert!((0..=100).all(|k| (curve.tcp(k as f64 / 100.0).position - corner).norm() > 1e-4));
    /// ```
    pub fn chain(start: Pose, legs: &[Leg]) -> Result<Curve, CurveError> {
        let mut primitives = Vec::with_capacity(legs.len());
        let mut lengths = Vec::with_capacity(legs.len());
        let mut from = start;
        for (i, leg) in legs.iter().enumerate() {
            let (p, length) = primitive(i, &from, &leg.goal, leg.shape)?;
            primitives.push(p);
            lengths.push(length);
            from = leg.goal;
        }
        let last = legs.len() - 1;
        // Arc length of each blend's entry on its leg, back from the leg's end, and of its
        // exit on the next, from its start.
        let mut reaches: Vec<(f64, f64)> = Vec::with_capacity(last);
        for i in 0..last {
            let r = legs[i].blend_radius.unwrap_or(0.0);
            if !(r.is_finite() && r > 0.0) {
                return Err(CurveError::BadRadius { leg: i, radius: r });
            }
            for of in [i, i + 1] {
                if r > 0.5 * lengths[of] + BLEND_SLACK {
                    return Err(CurveError::BlendTooLarge {
                        leg: i,
                        radius: r,
                        of,
                        length: lengths[of],
                    });
                }
            }
            let cross = |of: usize| {
                primitives[of]
                    .reach_of_sphere(r)
                    .ok_or(CurveError::SphereHoldsCircle {
                        leg: i,
                        radius: r,
                        of,
                        diameter: match primitives[of] {
                            Primitive::Arc { mean, .. } => 2.0 * mean,
                            Primitive::Line { .. } => f64::INFINITY,
                        },
                    })
            };
            reaches.push((cross(i)?, cross(i + 1)?));
            if i > 0 {
                let previous = legs[i - 1].blend_radius.unwrap_or(0.0);
                let distance = (legs[i].goal.position - legs[i - 1].goal.position).norm();
                if previous + r > distance + BLEND_SLACK
                    || reaches[i - 1].1 + reaches[i].0 > lengths[i] + BLEND_SLACK
                {
                    return Err(CurveError::BlendsOverlap {
                        leg: i,
                        radius: r,
                        previous_radius: previous,
                        distance,
                    });
                }
            }
        }
        let mut pieces = Vec::with_capacity(2 * legs.len());
        let mut knots = vec![0.0];
        let mut leg_ends = Vec::with_capacity(legs.len());
        let mut blend_knots = Vec::with_capacity(last);
        for i in 0..=last {
            let from = if i == 0 { 0.0 } else { reaches[i - 1].1 };
            // Within BLEND_SLACK of a leg's half, or of the previous blend's exit, a part of
            // the leg is no part (never one of negative length).
            let to = if i == last {
                lengths[i]
            } else {
                lengths[i] - reaches[i].0
            }
            .max(from);
            pieces.push(Piece::Part { leg: i, from });
            knots.push(knots[knots.len() - 1] + (to - from));
            if i < last {
                let (a, b) = reaches[i];
                pieces.push(Piece::Blend {
                    leg: i,
                    from_a: lengths[i] - a,
                    from_b: -a,
                });
                blend_knots.push(knots.len() - 1);
                knots.push(knots[knots.len() - 1] + a + b);
            }
            leg_ends.push(knots.len() - 1);
        }
        let total = knots[knots.len() - 1];
        let mut curve = Curve {
            start,
            goal: legs[last].goal,
            primitives,
            pieces,
            leg_ends: leg_ends.iter().map(|&k| knots[k] / total).collect(),
            blends: blend_knots
                .iter()
                .enumerate()
                .map(|(i, &k)| BlendSpan {
                    leg: i,
                    radius: legs[i].blend_radius.unwrap_or(0.0),
                    corner: legs[i].goal.position,
                    start: knots[k] / total,
                    end: knots[k + 1] / total,
                })
                .collect(),
            knots,
            end: total,
            length: 0.0,
            rotation_angle: 0.0,
        };
        for (k, piece) in curve.pieces.iter().enumerate() {
            let (from, to) = (curve.knots[k], curve.knots[k + 1]);
            match *piece {
                // A leg's part: its arc length is its span, its turn the slerp's rate times it.
                Piece::Part { leg, .. } => {
                    let rate = match &curve.primitives[leg] {
                        Primitive::Line { orientation, .. }
                        | Primitive::Arc { orientation, .. } => orientation.rate,
                    };
                    curve.length += to - from;
                    curve.rotation_angle += rate.abs() * (to - from);
                }
                Piece::Blend { .. } => {
                    let mut before = curve.tcp(from / total);
                    for i in 1..=FIGURE_POINTS {
                        let x = from + (to - from) * i as f64 / FIGURE_POINTS as f64;
                        let here = curve.tcp(x / total);
                        curve.length += (here.position - before.position).norm();
                        curve.rotation_angle +=
                            rotation_angle(&(before.rotation.transpose() * here.rotation));
                        before = here;
                    }
                }
            }
        }
        Ok(curve)
    }

    /// The TCP pose at s in [0, 1] (s = 0 and s = 1 give the start and goal exactly).
    pub fn tcp(&self, s: f64) -> Pose {
        if s <= 0.0 {
            return self.start;
        }
        if s >= 1.0 {
            return self.goal;
        }
        let x = s * self.end;
        let k = (self.knots.partition_point(|&knot| knot <= x) - 1).min(self.pieces.len() - 1);
        let x = x - self.knots[k];
        let (position, rotation) = match self.pieces[k] {
            Piece::Part { leg, from } => self.primitives[leg].at(from + x),
            Piece::Blend {
                leg,
                from_a,
                from_b,
            } => {
                let span = self.knots[k + 1] - self.knots[k];
                let w = smoothstep(x / span);
                let (pa, ra) = self.primitives[leg].at(from_a + x);
                let (pb, rb) = self.primitives[leg + 1].at(from_b + x);
                // The turn from ra to rb as a rotation vector, through the quaternion: the
                // rotation matrix's own log takes acos of (trace - 1) / 2, which rounding puts
                // above 1 where the two orientations are equal (a blend between legs of one
                // orientation), and every pose of the blend would be NaN.
                let relative = UnitQuaternion::from_rotation_matrix(
                    &Rotation3::from_matrix_unchecked(ra.transpose() * rb),
                );
                let turn = Rotation3::new(relative.scaled_axis() * w).into_inner();
                (pa * (1.0 - w) + pb * w, ra * turn)
            }
        };
        Pose::new(rotation, position)
    }

    /// The same curve from its start up to `reach` (its s, in (0, 1]), as a curve of its own:
    /// s = 1 of the result is s = `reach` of this one, its goal the pose there, its legs and
    /// blends those it reaches (their ends in its s, the last 1). Its length and rotation are
    /// this one's in proportion to s (through a blend s is not quite proportional to the arc
    /// length: to a few per cent).
    pub(crate) fn until(&self, reach: f64) -> Curve {
        let legs = self
            .leg_ends
            .iter()
            .position(|&e| e >= reach)
            .map_or(self.leg_ends.len(), |i| i + 1);
        let mut leg_ends: Vec<f64> = self.leg_ends[..legs].iter().map(|e| e / reach).collect();
        if let Some(last) = leg_ends.last_mut() {
            *last = 1.0;
        }
        Curve {
            goal: self.tcp(reach),
            end: self.end * reach,
            leg_ends,
            blends: self
                .blends
                .iter()
                .filter(|b| b.start < reach)
                .map(|b| BlendSpan {
                    start: b.start / reach,
                    end: (b.end / reach).min(1.0),
                    ..*b
                })
                .collect(),
            length: self.length * reach,
            rotation_angle: self.rotation_angle * reach,
            ..self.clone()
        }
    }

    /// Where each leg ends in s: after the blend it ends with, if any (the last is 1).
    pub fn leg_ends(&self) -> &[f64] {
        &self.leg_ends
    }

    /// The blends, in order.
    pub fn blends(&self) -> &[BlendSpan] {
        &self.blends
    }

    /// The start pose.
    pub fn start(&self) -> &Pose {
        &self.start
    }

    /// The goal pose.
    pub fn goal(&self) -> &Pose {
        &self.goal
    }

    /// Length of the TCP's position path (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Angle the orientation turns through along it (rad).
    pub fn rotation_angle(&self) -> f64 {
        self.rotation_angle
    }

    /// The same curve in another frame: every pose P becomes `frame` P.
    pub fn transformed(&self, frame: &Pose) -> Curve {
        Curve {
            start: frame.compose(&self.start),
            goal: frame.compose(&self.goal),
            primitives: self
                .primitives
                .iter()
                .map(|p| p.transformed(frame))
                .collect(),
            blends: self
                .blends
                .iter()
                .map(|b| BlendSpan {
                    corner: frame.transform_point(&b.corner),
                    ..*b
                })
                .collect(),
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down(x: f64, y: f64, z: f64) -> Pose {
        Pose::new(
            Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
            Vector3::new(x, y, z),
        )
    }

    fn turned(pose: Pose, axis: Unit<Vector3<f64>>, angle: f64) -> Pose {
        Pose::new(
            pose.rotation * Rotation3::from_axis_angle(&axis, angle).into_inner(),
            pose.position,
        )
    }

    fn line(goal: Pose, blend_radius: Option<f64>) -> Leg {
        Leg {
            goal,
            shape: Shape::Line,
            blend_radius,
        }
    }

    /// Up, an arc across (through a point above the middle) with a turn of the TCP, and down:
    /// line-arc and arc-line blends of radius 0.04.
    fn up_across_down() -> Curve {
        let start = down(0.5, 0.1, 0.3);
        Curve::chain(
            start,
            &[
                line(down(0.5, 0.1, 0.4), Some(0.04)),
                Leg {
                    goal: turned(down(0.3, -0.4, 0.4), Vector3::z_axis(), 1.0),
                    shape: Shape::Arc(ArcThrough::Interim(Vector3::new(0.4, -0.15, 0.48))),
                    blend_radius: Some(0.04),
                },
                line(turned(down(0.3, -0.4, 0.3), Vector3::z_axis(), 1.0), None),
            ],
        )
        .unwrap()
    }

    /// Two lines at a right angle with a turn, and a third.
    fn corners() -> Curve {
        let start = down(0.4, 0.2, 0.4);
        Curve::chain(
            start,
            &[
                line(
                    turned(down(0.4, 0.0, 0.4), Vector3::x_axis(), 0.5),
                    Some(0.05),
                ),
                line(down(0.2, 0.0, 0.4), Some(0.08)),
                line(down(0.2, 0.0, 0.2), None),
            ],
        )
        .unwrap()
    }

    #[test]
    fn blends_stay_inside_their_spheres_and_start_and_end_on_them() {
        for curve in [up_across_down(), corners()] {
            for b in curve.blends() {
                let n = 2000;
                for k in 0..=n {
                    let s = b.start + (b.end - b.start) * k as f64 / n as f64;
                    let d = (curve.tcp(s).position - b.corner).norm();
                    assert!(d <= b.radius + 1e-12, "leg {} s {s}: {d}", b.leg);
                }
                for s in [b.start, b.end] {
                    let d = (curve.tcp(s).position - b.corner).norm();
                    assert!((d - b.radius).abs() < 1e-9, "leg {}: {d}", b.leg);
                }
                // Outside the sphere just before and after.
                for s in [b.start - 1e-4, b.end + 1e-4] {
                    assert!((curve.tcp(s).position - b.corner).norm() > b.radius);
                }
            }
        }
    }

    /// One-sided derivatives of position and orientation at s, by finite differences of step h
    /// from the left and from the right.
    fn sides(curve: &Curve, s: f64, h: f64) -> [(Vector3<f64>, Matrix3<f64>); 2] {
        let d = |a: f64, b: f64| {
            let (pa, pb) = (curve.tcp(a), curve.tcp(b));
            (
                (pb.position - pa.position) / (b - a),
                (pb.rotation - pa.rotation) / (b - a),
            )
        };
        [d(s - 2.0 * h, s - h), d(s + h, s + 2.0 * h)]
    }

    #[test]
    fn a_curves_start_up_to_its_reach_is_the_curve_there() {
        let curve = up_across_down();
        // Inside the first blend: the first leg and its blend, cut short.
        let blend = curve.blends()[0];
        let reach = 0.5 * (blend.start + blend.end);
        let part = curve.until(reach);
        for k in 0..=64 {
            let s = k as f64 / 64.0;
            let (dp, dr) = part.tcp(s).distance(&curve.tcp(reach * s));
            assert!(dp < 1e-15 && dr < 1e-15, "{s}: {dp} {dr}");
        }
        assert_eq!(part.goal(), &curve.tcp(reach));
        assert_eq!(part.leg_ends(), &[1.0]);
        assert_eq!(part.blends().len(), 1);
        assert_eq!(part.blends()[0].start, blend.start / reach);
        assert_eq!(part.blends()[0].end, 1.0);
        // Its own start up to half of it is this one's up to a quarter.
        let (half, quarter) = (part.until(0.5), curve.until(0.5 * reach));
        assert!(half.tcp(0.3).distance(&quarter.tcp(0.3)).0 < 1e-15);
    }

    #[test]
    fn the_tangent_and_the_turn_rate_are_continuous_at_every_junction() {
        for curve in [up_across_down(), corners()] {
            let total = curve.knots[curve.knots.len() - 1];
            for &knot in &curve.knots[1..curve.knots.len() - 1] {
                let s = knot / total;
                let h = 1e-7;
                let [(pl, rl), (pr, rr)] = sides(&curve, s, h);
                // The arc-length parameter: |dp/ds| is the total on every piece's ends.
                assert!(
                    (pl.norm() - total).abs() < 1e-5 * total,
                    "{s}: {}",
                    pl.norm()
                );
                assert!((pl - pr).norm() < 1e-5 * total, "{s}: {pl} {pr}");
                assert!((rl - rr).norm() < 1e-5 * total, "{s}: {rl} {rr}");
                // And a jump in either would show at 1e-3: the curve does turn there.
                let [(far_l, _), (far_r, _)] = sides(&curve, s, 2e-3);
                assert!((far_l - far_r).norm() < 0.1 * total, "{s}");
            }
        }
    }

    #[test]
    fn the_curvature_is_continuous_at_the_blends_ends() {
        // The quintic smoothstep: w'' = 0 at both ends, so d2p/ds2 is the neighbour's there.
        let curve = corners();
        let second = |s: f64, h: f64| {
            (curve.tcp(s + h).position - curve.tcp(s).position * 2.0 + curve.tcp(s - h).position)
                / (h * h)
        };
        for b in curve.blends() {
            for s in [b.start, b.end] {
                let h = 1e-4;
                let (left, right) = (second(s - 2.0 * h, h), second(s + 2.0 * h, h));
                // On the lines it is 0; inside the blend it grows as (x / X)^1: at 2e-4 of s
                // the difference is a small fraction of the blend's peak.
                let peak = (0..=100)
                    .map(|k| second(b.start + (b.end - b.start) * k as f64 / 100.0, h).norm())
                    .fold(0.0, f64::max);
                assert!((left - right).norm() < 0.05 * peak, "{s}: {left} {right}");
            }
        }
    }

    #[test]
    fn ends_are_exact_and_the_arc_keeps_its_radius() {
        let curve = up_across_down();
        assert_eq!(curve.tcp(0.0), down(0.5, 0.1, 0.3));
        assert_eq!(
            curve.tcp(1.0),
            turned(down(0.3, -0.4, 0.3), Vector3::z_axis(), 1.0)
        );
        let Primitive::Arc { center, mean, .. } = curve.primitives[1] else {
            panic!("leg 1 is an arc");
        };
        for p in [
            Vector3::new(0.5, 0.1, 0.4),
            Vector3::new(0.4, -0.15, 0.48),
            Vector3::new(0.3, -0.4, 0.4),
        ] {
            assert!(((p - center).norm() - mean).abs() < 1e-12);
        }
        // Between the blends the TCP is on the circle.
        let (from, to) = (curve.blends()[0].end, curve.blends()[1].start);
        for k in 0..=100 {
            let s = from + (to - from) * k as f64 / 100.0;
            let d = (curve.tcp(s).position - center).norm();
            assert!((d - mean).abs() < 1e-12, "{s}: {d}");
        }
    }

    #[test]
    fn a_center_a_hair_off_turns_its_radius_into_the_goal() {
        // The goal 0.5 um nearer the center than the start: within the tolerance.
        let center = Vector3::new(0.5, -0.05, 0.4);
        let goal = down(0.3500005, -0.05, 0.4);
        let curve = Curve::chain(
            down(0.5, 0.1, 0.4),
            &[Leg {
                goal,
                shape: Shape::Arc(ArcThrough::Center(center)),
                blend_radius: None,
            }],
        )
        .unwrap();
        let mut before = curve.tcp(0.0).position;
        for k in 1..=1000 {
            let p = curve.tcp(k as f64 / 1000.0).position;
            assert!(((p - center).norm() - 0.15).abs() < 1e-6);
            assert!((p - before).norm() < 3e-4, "{k}");
            before = p;
        }
        // The shorter arc: a quarter turn.
        assert!((curve.length() - 0.15 * std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn opposite_ends_about_a_center_name_no_arc() {
        let center = Vector3::new(0.5, 0.0, 0.4);
        let legs = [Leg {
            goal: down(0.5, -0.1, 0.4),
            shape: Shape::Arc(ArcThrough::Center(center)),
            blend_radius: None,
        }];
        let e = Curve::chain(down(0.5, 0.1, 0.4), &legs).unwrap_err();
        assert_eq!(
            (e.code(), e.member(), e.leg()),
            ("circle_undefined", "center", 0)
        );
    }

    #[test]
    fn in_another_frame_every_pose_is_carried_there() {
        let frame = Pose::new(
            Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7).into_inner(),
            Vector3::new(0.1, -0.2, 0.3),
        );
        let curve = up_across_down();
        let moved = curve.transformed(&frame);
        for k in 0..=200 {
            let s = k as f64 / 200.0;
            let (dp, dr) = moved.tcp(s).distance(&frame.compose(&curve.tcp(s)));
            assert!(dp < 1e-12 && dr < 1e-12, "{s}: {dp} {dr}");
        }
        assert!((moved.length() - curve.length()).abs() < 1e-12);
    }
}
