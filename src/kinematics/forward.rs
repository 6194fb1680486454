//! Forward kinematics of the DH chain of table 3.1: flange pose, arm points, the geometric
//! Jacobian, manipulability, singularity measures and the arm angle of a joint vector.

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3};

/// The 6x7 geometric Jacobian.
pub type Matrix6x7 = SMatrix<f64, 6, 7>;

use super::error::{KinematicsError, finite};
use super::pose::Pose;
use super::reference::Reference;
use super::robot::{Configuration, J4, J6, Joints, LimitViolation, SrsRobot};
use super::trig;

/// Below this, a singularity measure (|sin q4|, |sin q6|, or the wrist's distance in m from
/// the base z axis) flags the arm as singular: at 1e-6 the Jacobian's conditioning is already
/// past what a controller can use.
pub const SINGULARITY_THRESHOLD: f64 = 1e-6;
/// Below this |sin q4| the elbow lies on the shoulder-wrist line and the arm angle is undefined.
pub const STRETCHED_THRESHOLD: f64 = 1e-9;
/// Below this |sin q4| the arm angle of a joint vector is measured by its arm plane (the
/// joint-4 axis, from q1..q3 alone) and not by its elbow point: the elbow's offset from the
/// shoulder-wrist line is then under a sixth of a millimetre, and the reference elbow's, which
/// the pose gives through the triangle's angle (set by how much shorter than the stretched arm
/// the shoulder-wrist distance is, a deficit of order q4^2), is lost in rounding below
/// q4 ~ 1e-8, so that the angle between the two elbows' offsets is noise (2.99 rad off at
/// q4 = 1e-9). The plane is exact there; above this the two agree to rounding.
pub const NEAR_STRETCHED: f64 = 1e-3;

/// The twist of each joint's frame: alpha_i of table 3.1 as -1 (-pi/2), +1 (+pi/2) or 0.
const ALPHA_SIGN: [i8; 7] = [-1, 1, -1, 1, -1, 1, 0];

/// `r * Rz(q) * Rx(alpha)` for alpha in {-pi/2, pi/2, 0}, done on columns (no full product).
#[inline]
fn step(r: &Matrix3<f64>, q: f64, alpha_sign: i8) -> Matrix3<f64> {
    let (s, c) = trig::sin_cos(q);
    let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
    let x = c0 * c + c1 * s;
    let y = c1 * c - c0 * s;
    let z = c2.into_owned();
    match alpha_sign {
        -1 => Matrix3::from_columns(&[x, -z, y]),
        1 => Matrix3::from_columns(&[x, z, -y]),
        _ => Matrix3::from_columns(&[x, y, z]),
    }
}

/// The frames of the chain: `rotations[i]` is R0_i (i = 0..=7) and `origins[i]` the origin of
/// frame i in the base frame.
#[derive(Debug, Clone)]
pub(crate) struct Frames {
    /// R0_0 = I up to R0_7 (the flange).
    pub rotations: [Matrix3<f64>; 8],
    /// Origins of frames 0..=7.
    pub origins: [Vector3<f64>; 8],
}

impl Frames {
    /// All frames of joint vector `q`.
    pub fn new(robot: &SrsRobot, q: &Joints) -> Self {
        let l = robot.links();
        let d = [
            l.base_shoulder,
            0.0,
            l.shoulder_elbow,
            0.0,
            l.elbow_wrist,
            0.0,
            l.wrist_tool,
        ];
        let mut rotations = [Matrix3::identity(); 8];
        let mut origins = [Vector3::zeros(); 8];
        for i in 0..7 {
            // T(i, i+1) = Rz(q) Tz(d) Rx(alpha): the origin moves along z_i, then the frame turns.
            origins[i + 1] = origins[i] + rotations[i].column(2) * d[i];
            rotations[i + 1] = step(&rotations[i], q[i], ALPHA_SIGN[i]);
        }
        Frames { rotations, origins }
    }

    /// The four named points.
    pub fn points(&self) -> ArmPoints {
        ArmPoints {
            shoulder: self.origins[2],
            elbow: self.origins[4],
            wrist: self.origins[6],
            flange: self.origins[7],
        }
    }

    /// The joint-4 axis z3, the normal of the arm plane (it depends on q1..q3 alone).
    pub fn joint4_axis(&self) -> Vector3<f64> {
        self.rotations[3].column(2).into_owned()
    }

    /// The flange pose.
    pub fn pose(&self) -> Pose {
        Pose::new(self.rotations[7], self.origins[7])
    }

    /// The 6x7 geometric Jacobian in the base frame (rows vx, vy, vz, wx, wy, wz).
    pub fn jacobian(&self) -> Matrix6x7 {
        let tip = self.origins[7];
        let mut j = Matrix6x7::zeros();
        for i in 0..7 {
            let z = self.rotations[i].column(2).into_owned();
            let v = z.cross(&(tip - self.origins[i]));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
        }
        j
    }
}

/// The flange pose of `q`: the fast path (no Jacobian, no points).
pub fn flange_pose(robot: &SrsRobot, q: &Joints) -> Pose {
    let l = robot.links();
    let mut r = Matrix3::identity();
    let mut p = Vector3::new(0.0, 0.0, l.base_shoulder);
    for (i, &alpha) in ALPHA_SIGN.iter().enumerate() {
        r = step(&r, q[i], alpha);
        let d = match i {
            1 => l.shoulder_elbow,
            3 => l.elbow_wrist,
            5 => l.wrist_tool,
            _ => continue,
        };
        p += r.column(2) * d;
    }
    Pose::new(r, p)
}

/// The shoulder, elbow, wrist and flange points (m, base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPoints {
    /// Origin of frames 1 and 2.
    pub shoulder: Vector3<f64>,
    /// Origin of frames 3 and 4.
    pub elbow: Vector3<f64>,
    /// Origin of frames 5 and 6.
    pub wrist: Vector3<f64>,
    /// Origin of frame 7.
    pub flange: Vector3<f64>,
}

/// One singularity measure and whether it is below [`SINGULARITY_THRESHOLD`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularityMeasure {
    /// The measure (dimensionless for elbow and wrist, metres for the shoulder).
    pub measure: f64,
    /// `measure < SINGULARITY_THRESHOLD`.
    pub singular: bool,
}

impl SingularityMeasure {
    fn new(measure: f64) -> Self {
        SingularityMeasure {
            measure,
            singular: measure < SINGULARITY_THRESHOLD,
        }
    }
}

/// The three kinematic singularities of an SRS arm (section 4.5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularities {
    /// |sin q4|: the arm stretched or folded.
    pub elbow: SingularityMeasure,
    /// Distance of the wrist point from the base z axis (m).
    pub shoulder: SingularityMeasure,
    /// |sin q6|: the wrist straight.
    pub wrist: SingularityMeasure,
}

/// Everything forward kinematics tells about one joint vector.
#[derive(Debug, Clone)]
pub struct ForwardSolution {
    /// The flange pose.
    pub pose: Pose,
    /// The arm's points.
    pub points: ArmPoints,
    /// The arm angle of this joint vector; `None` when the arm is stretched
    /// (|sin q4| < [`STRETCHED_THRESHOLD`]) and the elbow lies on the shoulder-wrist line.
    pub arm_angle: Option<f64>,
    /// Signs of q2, q4, q6.
    pub configuration: Configuration,
    /// Joints outside their limits.
    pub limit_violations: Vec<LimitViolation>,
    /// Geometric Jacobian, base frame.
    pub jacobian: Matrix6x7,
    /// sqrt(det(J J^T)).
    pub manipulability: f64,
    /// Singularity measures.
    pub singularity: Singularities,
}

/// Full forward kinematics of `q`; refuses non-finite joints.
pub fn forward(robot: &SrsRobot, q: &Joints) -> Result<ForwardSolution, KinematicsError> {
    for (j, &v) in q.iter().enumerate() {
        finite(|| format!("joint {}", j + 1), v)?;
    }
    let frames = Frames::new(robot, q);
    let points = frames.points();
    let pose = frames.pose();
    let jacobian = frames.jacobian();
    let jjt: Matrix6<f64> = jacobian * jacobian.transpose();
    let manipulability = jjt.determinant().max(0.0).sqrt();
    let singularity = Singularities {
        elbow: SingularityMeasure::new(q[J4].sin().abs()),
        shoulder: SingularityMeasure::new(points.wrist.xy().norm()),
        wrist: SingularityMeasure::new(q[J6].sin().abs()),
    };
    Ok(ForwardSolution {
        pose,
        points,
        arm_angle: arm_angle_of_frames(robot, &frames, q),
        configuration: Configuration::of(q),
        limit_violations: robot.limits().violations(q),
        jacobian,
        manipulability,
        singularity,
    })
}

/// What forward kinematics shows of one joint vector without the Jacobian: the flange pose, the
/// arm's points and the arm angle (as in [`ForwardSolution`]), at the cost of the frames alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmState {
    /// The flange pose.
    pub pose: Pose,
    /// The arm's points.
    pub points: ArmPoints,
    /// The arm angle; `None` when the arm is stretched.
    pub arm_angle: Option<f64>,
}

/// The [`ArmState`] of `q`: the same numbers as [`forward`]'s for finite joints.
pub fn arm_state(robot: &SrsRobot, q: &Joints) -> ArmState {
    let frames = Frames::new(robot, q);
    let (pose, points) = (frames.pose(), frames.points());
    ArmState {
        pose,
        points,
        arm_angle: arm_angle_of_frames(robot, &frames, q),
    }
}

/// The arm angle of joint vector `q` (the inverse map of inverse kinematics), or `None` when
/// the arm is stretched.
pub fn arm_angle(robot: &SrsRobot, q: &Joints) -> Option<f64> {
    let frames = Frames::new(robot, q);
    arm_angle_of_frames(robot, &frames, q)
}

/// The arm angle of the arm plane of `q` (the plane of shoulder, elbow and wrist, named by the
/// joint-4 axis): the same as [`arm_angle`] where that is defined, and defined for a stretched
/// arm too, whose elbow point names no plane. None only for a wrist point out of reach
/// (rounding at the edge of the shell).
pub fn arm_plane_angle(robot: &SrsRobot, q: &Joints) -> Option<f64> {
    let frames = Frames::new(robot, q);
    let reference = Reference::new(robot, &frames.pose()).ok()?;
    Some(plane_angle(&reference, &frames.joint4_axis(), q))
}

/// The arm angle of `q` (with its `frames`): by the elbow point, or by the arm plane where the
/// arm is nearly stretched (NEAR_STRETCHED); None where it is stretched.
fn arm_angle_of_frames(robot: &SrsRobot, frames: &Frames, q: &Joints) -> Option<f64> {
    let bend = q[J4].sin().abs();
    if bend < STRETCHED_THRESHOLD {
        return None;
    }
    let reference = Reference::new(robot, &frames.pose()).ok()?;
    if bend < NEAR_STRETCHED {
        return Some(plane_angle(&reference, &frames.joint4_axis(), q));
    }
    Some(reference.arm_angle_of_elbow(&frames.origins[4]))
}

/// The arm angle of the arm plane of normal `z3` (the joint-4 axis of `q`) in `reference`.
fn plane_angle(reference: &Reference, z3: &Vector3<f64>, q: &Joints) -> f64 {
    let psi = reference.arm_angle_of_plane(z3);
    // An elbow bent the other way (q4 < 0) turns the joint-4 axis by pi against the reference's.
    if q[J4] < 0.0 {
        super::angle::wrap_angle(psi + std::f64::consts::PI)
    } else {
        psi
    }
}

/// Position (m) and orientation (rad) residual of `q` against `pose`, by forward kinematics.
pub fn residual(robot: &SrsRobot, pose: &Pose, q: &Joints) -> (f64, f64) {
    flange_pose(robot, q).distance(pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arm_planes_angle_is_the_arm_angle_and_is_defined_stretched() {
        let robot = SrsRobot::LWA;
        for (i, q4) in [1.2, -0.7, 0.3, 2.0].into_iter().enumerate() {
            let x = i as f64;
            let q = [
                0.4 - x,
                0.9 + 0.1 * x,
                -0.3 * x,
                q4,
                0.6,
                1.0 - 0.3 * x,
                -0.2,
            ];
            let (a, b) = (
                arm_angle(&robot, &q).unwrap(),
                arm_plane_angle(&robot, &q).unwrap(),
            );
            let d = (a - b + 3.0 * std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            assert!(d.abs() < 1e-9, "{q:?}: {a} vs {b}");
        }
        // Stretched: the elbow names no plane, the joint-4 axis does; the solver at that arm
        // angle gives the joints back.
        let q = [0.4, 0.9, -0.3, 0.0, 0.6, 1.0, -0.2];
        assert_eq!(arm_angle(&robot, &q), None);
        let psi = arm_plane_angle(&robot, &q).unwrap();
        let ik = crate::kinematics::ArmAngleIk::new(&robot, &flange_pose(&robot, &q)).unwrap();
        let back = ik.solve(psi, crate::kinematics::Configuration::PPP);
        for j in 0..7 {
            assert!(
                (back[j] - q[j]).abs() < 1e-7,
                "joint {}: {} vs {}",
                j + 1,
                back[j],
                q[j]
            );
        }
    }

    #[test]
    fn zero_joints_point_straight_up() {
        let p = flange_pose(&SrsRobot::LWA, &[0.0; 7]);
        assert!((p.position - Vector3::new(0.0, 0.0, 1.0334)).norm() < 1e-15);
        assert!((p.rotation - Matrix3::identity()).abs().max() < 1e-15);
    }

    #[test]
    fn fast_path_equals_frames() {
        let q = [0.3, -0.7, 1.1, 1.9, -2.5, 0.4, 2.9];
        let a = flange_pose(&SrsRobot::LWA, &q);
        let b = Frames::new(&SrsRobot::LWA, &q).pose();
        assert!((a.position - b.position).norm() < 1e-15);
        assert!((a.rotation - b.rotation).abs().max() < 1e-15);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let robot = SrsRobot::LWA;
        let q = [0.3, -0.7, 1.1, 1.9, -2.5, 0.4, 2.9];
        let j = Frames::new(&robot, &q).jacobian();
        let h = 1e-6;
        for i in 0..7 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (pp, pm) = (flange_pose(&robot, &qp), flange_pose(&robot, &qm));
            let v = (pp.position - pm.position) / (2.0 * h);
            // dR R^T = [w]x
            let dr = (pp.rotation - pm.rotation) / (2.0 * h)
                * flange_pose(&robot, &q).rotation.transpose();
            let w = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            for k in 0..3 {
                assert!((j[(k, i)] - v[k]).abs() < 1e-8, "v joint {i}");
                assert!((j[(k + 3, i)] - w[k]).abs() < 1e-8, "w joint {i}");
            }
        }
    }

    #[test]
    fn stretched_arm_has_no_arm_angle_and_is_singular() {
        let fk = forward(&SrsRobot::LWA, &[0.0; 7]).unwrap();
        assert_eq!(fk.arm_angle, None);
        assert!(
            fk.singularity.elbow.singular
                && fk.singularity.shoulder.singular
                && fk.singularity.wrist.singular
        );
        assert!(fk.manipulability < 1e-6);
    }

    #[test]
    fn non_finite_joint_is_refused() {
        let mut q = [0.0; 7];
        q[4] = f64::NAN;
        assert!(
            forward(&SrsRobot::LWA, &q)
                .unwrap_err()
                .to_string()
                .contains("joint 5")
        );
    }
}
