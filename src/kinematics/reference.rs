//! The reference arm of a pose (section 4.2.2), which forward and inverse kinematics both
//! measure the arm angle against: the wrist point, the shoulder-wrist axis, the elbow angle from
//! the shoulder-elbow-wrist triangle, and the shoulder rotation R0_3' of the arm with q3 = 0.

use nalgebra::{Matrix3, Vector3};

use super::pose::Pose;
use super::robot::SrsRobot;
use super::trig;

/// A wrist point farther than the stretched arm's reach by at most this much (m) is taken as
/// exactly at the reach: it is rounding in the caller's arithmetic, not a request to go farther.
pub const REACH_TOLERANCE: f64 = 1e-12;

/// The wrist point lies outside the spherical shell the arm can reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfReach {
    /// Distance from the shoulder to the wrist point (m).
    pub distance: f64,
    /// Smallest reachable distance |se - ew| (m).
    pub inner: f64,
    /// Largest reachable distance se + ew (m).
    pub outer: f64,
}

/// The reference arm of a pose (section 4.2.2): the wrist point, the shoulder-wrist axis and
/// the shoulder rotation R0_3' of the arm with q3 = 0 and q4 >= 0.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reference {
    /// Shoulder point S.
    pub shoulder: Vector3<f64>,
    /// Wrist point W = p - wt R e_z.
    pub wrist: Vector3<f64>,
    /// Unit vector from S to W.
    pub axis: Vector3<f64>,
    /// q4 of the elbow-up (+) configurations, in [0, pi] (eq. 4.5).
    pub elbow_angle: f64,
    /// (sin, cos) of `elbow_angle`, exact from the triangle (no trigonometry).
    pub elbow_sin_cos: (f64, f64),
    /// R0_3' of the reference arm.
    pub rotation: Matrix3<f64>,
    /// The reference elbow point E0.
    pub elbow: Vector3<f64>,
}

/// (s, c) scaled to unit length, so that matrices built from it are rotations to rounding.
fn unit(s: f64, c: f64) -> (f64, f64) {
    let r = (s * s + c * c).sqrt();
    (s / r, c / r)
}

impl Reference {
    /// The reference arm for `pose`, or why the wrist point cannot be reached.
    pub fn new(robot: &SrsRobot, pose: &Pose) -> Result<Self, OutOfReach> {
        let l = robot.links();
        let (se, ew) = (l.shoulder_elbow, l.elbow_wrist);
        let shoulder = Vector3::new(0.0, 0.0, l.base_shoulder);
        let wrist = pose.position - pose.rotation.column(2) * l.wrist_tool;
        let sw = wrist - shoulder;
        let raw = sw.norm();
        let (inner, outer) = (robot.wrist_inner_reach(), robot.wrist_reach());
        if !(raw <= outer + REACH_TOLERANCE && raw >= inner - REACH_TOLERANCE) || raw == 0.0 {
            return Err(OutOfReach {
                distance: raw,
                inner,
                outer,
            });
        }
        let distance = raw.clamp(inner, outer);
        let axis = sw / raw;
        let t = Triangle::new(se, ew, distance);
        let (sin4, cos4) = unit(t.sin_gamma, -t.cos_gamma);
        let elbow_angle = trig::atan2(sin4, cos4);
        // eqs. (4.11)-(4.13) as sines and cosines. q1' = atan2(Wy, Wx), taken as 0 on the base z
        // axis (the shoulder singularity, section 4.5.1).
        let rxy = wrist.x.hypot(wrist.y);
        let (s1, c1) = if rxy == 0.0 {
            (0.0, 1.0)
        } else {
            (wrist.y / rxy, wrist.x / rxy)
        };
        // alpha = asin((Wz - bs) / |W - S|) with cos alpha = rxy / |W - S| >= 0.
        let (sa, ca) = unit(sw.z, rxy);
        let (sb, cb) = unit(t.sin_beta, t.cos_beta);
        // q2' = pi/2 - alpha - beta: sin q2' = cos(alpha + beta), cos q2' = sin(alpha + beta).
        let (s2, c2) = unit(ca * cb - sa * sb, sa * cb + ca * sb);
        // R0_3' = Rz(q1') Rx(-pi/2) Rz(q2') Rx(pi/2) Rz(0) Rx(-pi/2) = Rz(q1') Ry(q2') Rx(-pi/2).
        let rotation = Matrix3::new(
            c1 * c2,
            -c1 * s2,
            -s1, //
            s1 * c2,
            -s1 * s2,
            c1, //
            -s2,
            -c2,
            0.0,
        );
        // The upper arm points along -y3.
        let elbow = shoulder - rotation.column(1) * se;
        Ok(Reference {
            shoulder,
            wrist,
            axis,
            elbow_angle,
            elbow_sin_cos: (sin4, cos4),
            rotation,
            elbow,
        })
    }

    /// The arm angle of an elbow point: the right-handed angle about the axis from E0 to it.
    pub fn arm_angle_of_elbow(&self, elbow: &Vector3<f64>) -> f64 {
        self.angle_about_axis(&(self.elbow - self.shoulder), &(elbow - self.shoulder))
    }

    /// The right-handed angle about the shoulder-wrist axis from `from` to `to`, both projected
    /// onto the plane normal to it.
    fn angle_about_axis(&self, from: &Vector3<f64>, to: &Vector3<f64>) -> f64 {
        let u = &self.axis;
        let project = |v: &Vector3<f64>| v - u * u.dot(v);
        let (v0, v) = (project(from), project(to));
        trig::atan2(u.dot(&v0.cross(&v)), v0.dot(&v))
    }

    /// The normal of the reference arm's plane (S, E0, W): the joint-4 axis z3 of R0_3', at
    /// right angles to the shoulder-wrist axis. At arm angle psi the arm plane's normal is this
    /// turned by psi about the axis, so it names the arm plane even where the arm is stretched
    /// and the elbow point cannot.
    pub fn plane_normal(&self) -> Vector3<f64> {
        self.rotation.column(2).into_owned()
    }

    /// The arm angle whose arm plane is nearest to the plane of normal `normal` (a plane
    /// through the shoulder): the right-handed angle about the axis from this pose's reference
    /// normal to `normal` projected normal to the axis.
    pub fn arm_angle_of_plane(&self, normal: &Vector3<f64>) -> f64 {
        self.angle_about_axis(&self.plane_normal(), normal)
    }
}

/// The angles of the triangle shoulder-elbow-wrist with sides `se`, `ew` and `l`: gamma at the
/// elbow (q4+ = pi - gamma, eq. 4.5) and beta at the shoulder, as sines and cosines.
///
/// The law of cosines alone puts both through `acos` near +-1 when the arm is nearly stretched,
/// where a rounding of 1e-16 becomes an angle error of 1e-8; taking both sines from the one
/// triangle area (Kahan's stable Heron formula) keeps the two angles consistent and exact.
struct Triangle {
    sin_gamma: f64,
    cos_gamma: f64,
    sin_beta: f64,
    cos_beta: f64,
}

impl Triangle {
    fn new(se: f64, ew: f64, l: f64) -> Self {
        let mut sides = [se, ew, l];
        sides.sort_unstable_by(|a, b| b.total_cmp(a));
        let [a, b, c] = sides;
        let product = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
        let area = 0.25 * product.max(0.0).sqrt();
        Triangle {
            sin_gamma: 2.0 * area / (se * ew),
            cos_gamma: (se * se + ew * ew - l * l) / (2.0 * se * ew),
            sin_beta: 2.0 * area / (se * l),
            cos_beta: (se * se + l * l - ew * ew) / (2.0 * se * l),
        }
    }
}
