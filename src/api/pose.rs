//! Poses in requests (position with a rotation matrix or a quaternion, or a homogeneous
//! matrix) and in responses, and their checks.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use utoipa::openapi::{ArrayBuilder, ObjectBuilder, RefOr, Schema, Type};

use super::error::ApiError;
use super::schemas::{matrix_schema, numbers_schema};
use crate::kinematics::{CheckedPose, KinematicsError, Pose};

/// Largest coordinate accepted in a pose (m).
pub const MAX_COORDINATE: f64 = 1e6;
/// How far apart (largest difference of their matrices' entries) a pose's `rotation` and
/// `quaternion` may be when both are given. A response's pose carries both, computed from one
/// rotation, so they agree to rounding (~1e-16); 1e-9 is the projection tolerance, below which a
/// rotation counts as exact, so both name the same orientation as far as the planner can tell.
pub const ORIENTATION_AGREEMENT: f64 = 1e-9;
/// A unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionDto {
    /// Scalar part.
    pub w: f64,
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A pose (of the TCP in the world, or a tool or base frame). Give `position` with `rotation`
/// (row-major 3x3), `quaternion`, or both when they agree to [`ORIENTATION_AGREEMENT`] (a
/// response's pose pasted as it is), or give `matrix` alone (row-major homogeneous 4x4, last row 0 0 0 1). A rotation off by more
/// than 1e-3 (max|R^T R - I| or |det R - 1|) is refused; between 1e-9 and 1e-3 it is projected
/// to the nearest rotation with a warning. A quaternion's norm may be off 1 by at most 1e-3.
/// (`null` counts as absent.) Its schema, by hand below, is the `oneOf` of the three forms.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseIn {
    /// Position [x, y, z] (m): a target's is the TCP's, in the world.
    pub position: Option<[f64; 3]>,
    /// Rotation matrix, row-major.
    pub rotation: Option<[[f64; 3]; 3]>,
    /// Orientation as a unit quaternion.
    pub quaternion: Option<QuaternionDto>,
    /// Homogeneous transform, row-major.
    pub matrix: Option<[[f64; 4]; 4]>,
}

impl utoipa::PartialSchema for PoseIn {
    fn schema() -> RefOr<Schema> {
        let position = || {
            numbers_schema(
                3,
                MAX_COORDINATE,
                "Position [x, y, z] (m): a target's is the TCP's, in the world.",
            )
        };
        let rotation = || {
            matrix_schema(
                3,
                1.0 + 1e-3,
                "Rotation matrix, row-major (orthonormal, det 1).",
            )
        };
        // Rows as `items` with exact counts, the form generators read (tuple schemas with
        // `prefixItems` are not); the last row's 0 0 0 1 is in the description and checked.
        let matrix = || {
            ArrayBuilder::new()
                .items(RefOr::T(Schema::Array(numbers_schema(
                    4,
                    MAX_COORDINATE,
                    "a row",
                ))))
                .min_items(Some(4))
                .max_items(Some(4))
                .description(Some(
                    "Homogeneous transform, row-major: rotation, position, last row 0 0 0 1.",
                ))
                .build()
        };
        let quaternion = || RefOr::Ref(utoipa::openapi::Ref::from_schema_name("QuaternionDto"));
        let form = |title: &str, given: Vec<(&str, RefOr<Schema>)>, absent: &[&str]| {
            let mut o = ObjectBuilder::new()
                .title(Some(title))
                .additional_properties(Some(
                    utoipa::openapi::schema::AdditionalProperties::FreeForm(false),
                ));
            for (name, schema) in given {
                o = o.property(name, schema).required(name);
            }
            for name in absent {
                o = o.property(
                    *name,
                    ObjectBuilder::new()
                        .schema_type(Type::Null)
                        .description(Some("absent or null in this form")),
                );
            }
            o
        };
        let array = |a: utoipa::openapi::Array| RefOr::T(Schema::Array(a));
        utoipa::openapi::OneOfBuilder::new()
            .description(Some(
                "A pose: `position` with `rotation`, with `quaternion` or with both (they must \
                 agree to 1e-9, as a response's pose does), or `matrix` alone. A rotation off by more than 1e-3 (max|R^T R - I| or |det R - 1|) is refused; \
                 between 1e-9 and 1e-3 it is projected to the nearest rotation with a warning. \
                 A quaternion's norm may be off 1 by at most 1e-3.",
            ))
            .item(form(
                "position and rotation",
                vec![
                    ("position", array(position())),
                    ("rotation", array(rotation())),
                ],
                &["quaternion", "matrix"],
            ))
            .item(form(
                "position and quaternion",
                vec![
                    ("position", array(position())),
                    ("quaternion", quaternion()),
                ],
                &["rotation", "matrix"],
            ))
            .item(form(
                "position, rotation and quaternion",
                vec![
                    ("position", array(position())),
                    ("rotation", array(rotation())),
                    ("quaternion", quaternion()),
                ],
                &["matrix"],
            ))
            .item(form(
                "homogeneous matrix",
                vec![("matrix", array(matrix()))],
                &["position", "rotation", "quaternion"],
            ))
            .into()
    }
}

impl ToSchema for PoseIn {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.push((
            QuaternionDto::name().into(),
            <QuaternionDto as utoipa::PartialSchema>::schema(),
        ));
    }
}

/// A pose in a response: position, rotation matrix (row-major) and quaternion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PoseOut {
    /// [x, y, z] (m).
    pub position: [f64; 3],
    /// Row-major rotation matrix.
    pub rotation: [[f64; 3]; 3],
    /// The same orientation as a unit quaternion (w >= 0).
    pub quaternion: QuaternionDto,
}

impl From<&Pose> for PoseOut {
    fn from(p: &Pose) -> Self {
        let q = p.quaternion();
        let q = if q.w < 0.0 {
            -q.into_inner()
        } else {
            q.into_inner()
        };
        PoseOut {
            position: vec3(&p.position),
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| p.rotation[(i, j)])),
            quaternion: QuaternionDto {
                w: q.w,
                x: q.i,
                y: q.j,
                z: q.k,
            },
        }
    }
}

/// A 3-vector as an array.
pub fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The first coordinate of point `p` (m) past MAX_COORDINATE, as an error at `pointer_at(i)`.
pub fn far(p: [f64; 3], pointer_at: &dyn Fn(usize) -> String) -> Option<ApiError> {
    p.iter().position(|x| x.abs() > MAX_COORDINATE).map(|i| {
        ApiError::invalid(
            pointer_at(i),
            format!(
                "must be within [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}] m, got {:?}",
                p[i]
            ),
        )
    })
}

impl PoseIn {
    /// The validated pose; errors point below `at` (e.g. `/pose`).
    pub fn to_pose(&self, at: &str) -> Result<CheckedPose, ApiError> {
        let pointer = |field: &str| format!("{at}/{field}");
        let position_far = self
            .position
            .and_then(|p| far(p, &|i| format!("{}/{i}", pointer("position"))));
        let translation_far = self.matrix.and_then(|m| {
            far([m[0][3], m[1][3], m[2][3]], &|i| {
                format!("{}/{i}/3", pointer("matrix"))
            })
        });
        if let Some(e) = position_far.or(translation_far) {
            return Err(e);
        }
        let map = |e: KinematicsError, field: &str| ApiError::from(e).under(&pointer(field));
        match (self.position, self.rotation, self.quaternion, self.matrix) {
            (Some(p), Some(r), None, None) => {
                Pose::from_rotation_matrix(p, r).map_err(|e| map(e, "rotation"))
            }
            (Some(p), None, Some(q), None) => {
                Pose::from_quaternion(p, [q.w, q.x, q.y, q.z]).map_err(|e| map(e, "quaternion"))
            }
            (None, None, None, Some(m)) => Pose::from_homogeneous(m).map_err(|e| map(e, "matrix")),
            (None, None, None, None) => Err(ApiError::invalid(
                at,
                "a pose needs `position` with `rotation` or `quaternion`, or `matrix`",
            )),
            (_, _, _, Some(_)) => Err(ApiError::invalid(
                pointer("matrix"),
                "`matrix` carries position and rotation: give it alone",
            )),
            (None, _, _, None) => Err(ApiError::invalid(pointer("position"), "missing `position`")),
            (Some(_), None, None, None) => Err(ApiError::invalid(
                at,
                "a pose with `position` needs `rotation` or `quaternion`",
            )),
            (Some(p), Some(r), Some(q), None) => {
                let by_rotation =
                    Pose::from_rotation_matrix(p, r).map_err(|e| map(e, "rotation"))?;
                let by_quaternion = Pose::from_quaternion(p, [q.w, q.x, q.y, q.z])
                    .map_err(|e| map(e, "quaternion"))?;
                let difference = (by_rotation.pose.rotation - by_quaternion.pose.rotation).amax();
                if difference > ORIENTATION_AGREEMENT {
                    return Err(ApiError::invalid(
                        pointer("quaternion"),
                        format!(
                            "`rotation` and `quaternion` disagree: their matrices differ by up to \
                             {difference:.3e}, more than {ORIENTATION_AGREEMENT:e} (give one, or both as a \
                             response's pose has them)"
                        ),
                    ));
                }
                Ok(by_rotation)
            }
        }
    }
}
