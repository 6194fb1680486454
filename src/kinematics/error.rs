//! The one error type of the kinematics layer: bad input, with the numbers involved.

use thiserror::Error;

use super::readable::Readable;

/// Invalid input to the kinematics library. Unreachable poses are *not* errors (they are
/// answers with a reason); only input that cannot describe a robot, pose or joint vector is.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A number that must be finite was NaN or infinite.
    #[error("{what} must be finite, got {value:?}")]
    NotFinite {
        /// Which quantity.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A link length was zero or negative.
    #[error("link length {name} must be > 0, got {value:?}")]
    NonPositiveLength {
        /// Which link.
        name: &'static str,
        /// Its value in metres.
        value: f64,
    },
    /// A joint's lower limit was not below its upper limit.
    #[error("joint {joint}: lower limit {lower:?} must be below upper limit {upper:?}")]
    InvertedLimits {
        /// Joint number, 1..=7.
        joint: usize,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A joint limit outside [-2 pi, 2 pi]; joints are revolute and reported in (-pi, pi].
    #[error("joint {joint}: {bound} limit {value:?} is outside [-2 pi, 2 pi]")]
    LimitOutOfRange {
        /// Joint number, 1..=7.
        joint: usize,
        /// Which limit: `lower` or `upper`.
        bound: &'static str,
        /// The offending limit (rad).
        value: f64,
    },
    /// A joint with a non-zero offset whose limits, in the model's angles, leave [-pi, pi]: the
    /// model's joints are reported in (-pi, pi], so such a range would be one arc through
    /// +-pi, which the feasible-set maths does not take.
    #[error(
        "joint {joint}: with offset {offset:?} rad its limits are [{lower:?}, {upper:?}] rad in \
         the model's angles (direction * q + offset), which leave [-pi, pi]"
    )]
    OffsetLimitsWrap {
        /// Joint number, 1..=7.
        joint: usize,
        /// Its offset (rad).
        offset: f64,
        /// The lower limit in the model's angles (rad).
        lower: f64,
        /// The upper limit in the model's angles (rad).
        upper: f64,
    },
    /// A rotation matrix too far from orthonormal to be projected.
    #[error(
        "rotation is not a rotation matrix: max|R^T R - I| = {orthogonality_error:.3e}, \
         det R = {determinant:.6} (tolerance {tolerance:.0e})"
    )]
    NotARotation {
        /// max |R^T R - I| over the entries.
        orthogonality_error: f64,
        /// det R.
        determinant: f64,
        /// The largest error accepted.
        tolerance: f64,
    },
    /// A quaternion whose norm is too far from 1.
    #[error("quaternion norm is {}, more than {tolerance:.0e} away from 1", Readable(*.norm))]
    NotAUnitQuaternion {
        /// Its norm.
        norm: f64,
        /// The largest deviation accepted.
        tolerance: f64,
    },
    /// A homogeneous matrix whose last row is not 0 0 0 1.
    #[error("the last row of a homogeneous matrix must be [0, 0, 0, 1], got {row:?}")]
    BadHomogeneousRow {
        /// The row given.
        row: [f64; 4],
    },
    /// A sampling range or count that makes no sense.
    #[error("{what}: {detail}")]
    BadRange {
        /// Which parameter.
        what: &'static str,
        /// Why it is refused.
        detail: String,
    },
}

/// Check that `value` is finite, naming it in the error.
pub(crate) fn finite(what: impl Fn() -> String, value: f64) -> Result<f64, KinematicsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(KinematicsError::NotFinite {
            what: what(),
            value,
        })
    }
}
