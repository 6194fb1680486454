//! Poses of the flange: validated construction from a rotation matrix, a quaternion or a
//! homogeneous matrix, with projection of nearly-orthonormal rotations.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use super::error::{KinematicsError, finite};

/// Rotations whose error (max|R^T R - I| or |det R - 1|) is above this are refused: they are
/// not a rounding of any rotation, and projecting them would silently change the request.
pub const ROTATION_REFUSE_TOLERANCE: f64 = 1e-3;
/// Rotations whose error is above this (and at most [`ROTATION_REFUSE_TOLERANCE`]) are projected
/// to the nearest rotation with a warning; below it they are used as given (double rounding).
pub const ROTATION_PROJECT_TOLERANCE: f64 = 1e-9;
/// Largest accepted deviation of a quaternion's norm from 1.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// A flange pose in the base frame: rotation (orthonormal, det +1) and position (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The flange's orientation.
    pub rotation: Matrix3<f64>,
    /// The flange's position (m).
    pub position: Vector3<f64>,
}

/// A pose together with the warning its construction produced, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedPose {
    /// The usable pose.
    pub pose: Pose,
    /// Why the input was changed (projected or normalised), if it was.
    pub warning: Option<String>,
}

impl Pose {
    /// A pose from an exact rotation and a position; no checks (for poses computed here).
    pub fn new(rotation: Matrix3<f64>, position: Vector3<f64>) -> Self {
        Pose { rotation, position }
    }

    /// A pose from a row-major rotation matrix and a position, validated and, when within
    /// [`ROTATION_REFUSE_TOLERANCE`], projected to the nearest rotation.
    pub fn from_rotation_matrix(
        position: [f64; 3],
        rows: [[f64; 3]; 3],
    ) -> Result<CheckedPose, KinematicsError> {
        let position = check_position(position)?;
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                finite(|| format!("rotation[{i}][{j}]"), v)?;
            }
        }
        let m = Matrix3::from_fn(|i, j| rows[i][j]);
        let orthogonality_error = (m.transpose() * m - Matrix3::identity()).abs().max();
        let determinant = m.determinant();
        let error = orthogonality_error.max((determinant - 1.0).abs());
        if error > ROTATION_REFUSE_TOLERANCE || !error.is_finite() {
            return Err(KinematicsError::NotARotation {
                orthogonality_error,
                determinant,
                tolerance: ROTATION_REFUSE_TOLERANCE,
            });
        }
        if error <= ROTATION_PROJECT_TOLERANCE {
            return Ok(CheckedPose {
                pose: Pose::new(m, position),
                warning: None,
            });
        }
        let projected = nearest_rotation(&m);
        let moved = (projected - m).abs().max();
        Ok(CheckedPose {
            pose: Pose::new(projected, position),
            warning: Some(format!(
                "rotation projected to the nearest rotation matrix (max|R^T R - I| was {orthogonality_error:.3e}, \
                 det R was {determinant:.9}; largest entry change {moved:.3e})"
            )),
        })
    }

    /// A pose from a quaternion (w, x, y, z), normalised when its norm is within
    /// [`QUATERNION_NORM_TOLERANCE`] of 1.
    pub fn from_quaternion(
        position: [f64; 3],
        wxyz: [f64; 4],
    ) -> Result<CheckedPose, KinematicsError> {
        let position = check_position(position)?;
        for (name, v) in ["w", "x", "y", "z"].iter().zip(wxyz) {
            finite(|| format!("quaternion.{name}"), v)?;
        }
        let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
        let norm = q.norm();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(KinematicsError::NotAUnitQuaternion {
                norm,
                tolerance: QUATERNION_NORM_TOLERANCE,
            });
        }
        let unit = UnitQuaternion::from_quaternion(q);
        let warning = ((norm - 1.0).abs() > ROTATION_PROJECT_TOLERANCE)
            .then(|| format!("quaternion normalised (its norm was {norm:.12})"));
        Ok(CheckedPose {
            pose: Pose::new(*unit.to_rotation_matrix().matrix(), position),
            warning,
        })
    }

    /// A pose from a row-major homogeneous 4x4 matrix whose last row is 0 0 0 1.
    pub fn from_homogeneous(rows: [[f64; 4]; 4]) -> Result<CheckedPose, KinematicsError> {
        let last = rows[3];
        for (j, &v) in last.iter().enumerate() {
            finite(|| format!("matrix[3][{j}]"), v)?;
        }
        if last != [0.0, 0.0, 0.0, 1.0] {
            return Err(KinematicsError::BadHomogeneousRow { row: last });
        }
        let rotation = [
            [rows[0][0], rows[0][1], rows[0][2]],
            [rows[1][0], rows[1][1], rows[1][2]],
            [rows[2][0], rows[2][1], rows[2][2]],
        ];
        Pose::from_rotation_matrix([rows[0][3], rows[1][3], rows[2][3]], rotation)
    }

    /// The identity: no rotation, at the origin.
    pub fn identity() -> Self {
        Pose::new(Matrix3::identity(), Vector3::zeros())
    }

    /// `self * other`: `other` given in `self`'s frame, expressed in the frame `self` is in.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose::new(
            self.rotation * other.rotation,
            self.rotation * other.position + self.position,
        )
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose::new(rt, -(rt * self.position))
    }

    /// A point given in this pose's frame, expressed in the frame the pose is in.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.position
    }

    /// The orientation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation))
    }

    /// Distance between the positions (m) and angle between the orientations (rad).
    pub fn distance(&self, other: &Pose) -> (f64, f64) {
        (
            (self.position - other.position).norm(),
            rotation_angle(&(self.rotation.transpose() * other.rotation)),
        )
    }
}

/// The angle of a rotation matrix, robust near 0 and pi.
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let sin_part = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
    .norm()
        / 2.0;
    let cos_part = (r.trace() - 1.0) / 2.0;
    sin_part.atan2(cos_part)
}

fn check_position(p: [f64; 3]) -> Result<Vector3<f64>, KinematicsError> {
    for (name, v) in ["x", "y", "z"].iter().zip(p) {
        finite(|| format!("position.{name}"), v)?;
    }
    Ok(Vector3::new(p[0], p[1], p[2]))
}

/// The rotation nearest to `m` in the Frobenius norm: U V^T of its SVD, with det +1.
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u.expect("requested U"), svd.v_t.expect("requested V^T"));
    let mut r = u * v_t;
    if r.determinant() < 0.0 {
        let mut u = u;
        u.column_mut(2).neg_mut();
        r = u * v_t;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    const I: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    #[test]
    fn exact_rotation_is_taken_without_warning() {
        let p = Pose::from_rotation_matrix([0.1, 0.2, 0.3], I).unwrap();
        assert!(p.warning.is_none());
        assert_eq!(p.pose.rotation, Matrix3::identity());
    }

    #[test]
    fn thesis_y_line_rotation_is_projected_with_a_warning() {
        let rows = [[1.0, 0.0, -0.0052], [0.0, 1.0, 0.0], [0.0052, 0.0, 1.0]];
        let p = Pose::from_rotation_matrix([-0.4, -0.2, 0.5], rows).unwrap();
        assert!(p.warning.as_deref().unwrap().contains("projected"));
        let r = p.pose.rotation;
        assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        assert!((r[(0, 2)] + 0.0052).abs() < 1e-4);
    }

    #[test]
    fn printed_z_line_rotation_is_refused() {
        let rows = [[1.0, 0.0, -0.0052], [0.0, -1.0, 0.0], [0.0052, 0.0, -1.0]];
        let err = Pose::from_rotation_matrix([0.5, 0.1, 0.5], rows).unwrap_err();
        assert!(
            matches!(err, KinematicsError::NotARotation { orthogonality_error, .. } if orthogonality_error > 1e-2)
        );
    }

    #[test]
    fn reflection_is_refused() {
        let rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        assert!(Pose::from_rotation_matrix([0.0; 3], rows).is_err());
    }

    #[test]
    fn quaternion_is_normalised_or_refused() {
        let ok = Pose::from_quaternion([0.0; 3], [1.0005, 0.0, 0.0, 0.0]).unwrap();
        assert!(ok.warning.is_some());
        assert!((ok.pose.rotation - Matrix3::identity()).abs().max() < 1e-15);
        assert!(Pose::from_quaternion([0.0; 3], [1.1, 0.0, 0.0, 0.0]).is_err());
        assert!(Pose::from_quaternion([0.0; 3], [0.0, 0.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn homogeneous_matrix_needs_its_last_row() {
        let mut m = [
            [1.0, 0.0, 0.0, 0.1],
            [0.0, 1.0, 0.0, 0.2],
            [0.0, 0.0, 1.0, 0.3],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let p = Pose::from_homogeneous(m).unwrap();
        assert_eq!(p.pose.position, Vector3::new(0.1, 0.2, 0.3));
        m[3][0] = 0.5;
        assert!(matches!(
            Pose::from_homogeneous(m),
            Err(KinematicsError::BadHomogeneousRow { .. })
        ));
    }

    #[test]
    fn non_finite_entries_are_named() {
        let mut rows = I;
        rows[1][2] = f64::INFINITY;
        let err = Pose::from_rotation_matrix([0.0; 3], rows).unwrap_err();
        assert!(err.to_string().contains("rotation[1][2]"));
    }

    #[test]
    fn rotation_angle_is_accurate_near_zero_and_pi() {
        let small = Rotation3::from_axis_angle(&Vector3::z_axis(), 1e-9);
        assert!((rotation_angle(small.matrix()) - 1e-9).abs() < 1e-20);
        let big = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI - 1e-7);
        assert!((rotation_angle(big.matrix()) - (std::f64::consts::PI - 1e-7)).abs() < 1e-12);
    }
}
