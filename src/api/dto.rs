//! Request and response types shared by the endpoints (poses, configurations, robots), and
//! their conversion to and from the kinematics types.

use std::f64::consts::PI;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::{ApiError, FieldError};
use crate::kinematics::{
    self, CheckedPose, Configuration, JointLimits, KinematicsError, LimitViolation, MODELS, Model,
    Pose, Sign, SrsRobot, model,
};
use utoipa::openapi::{ArrayBuilder, ObjectBuilder, RefOr, Schema, Type};

use crate::planning::SpeedLimits;

/// Schema of a joint vector: exactly seven numbers (rad).
pub fn joints_schema() -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(ObjectBuilder::new().schema_type(Type::Number))
        .min_items(Some(7))
        .max_items(Some(7))
        .description(Some("q1..q7 (rad)"))
        .build()
}

/// Longest link accepted (m): beyond it squared distances lose their digits.
pub const MAX_LINK: f64 = 100.0;
/// Largest flange coordinate accepted in a pose (m).
pub const MAX_COORDINATE: f64 = 1e6;
/// Smallest joint velocity or acceleration limit accepted.
pub const MIN_RATE: f64 = 1e-6;
/// Largest joint velocity or acceleration limit accepted.
pub const MAX_RATE: f64 = 1e6;

/// Schema of optional joint velocity limits: null, or seven numbers in [1e-6, 1e6] rad/s.
pub fn velocity_limits_schema() -> utoipa::openapi::Array {
    rates_schema("rad/s")
}

/// Schema of optional joint acceleration limits: null, or seven numbers in [1e-6, 1e6] rad/s^2.
pub fn acceleration_limits_schema() -> utoipa::openapi::Array {
    rates_schema("rad/s^2")
}

/// Schema of optional per-joint rate limits in `unit`: null, or seven numbers in [1e-6, 1e6].
fn rates_schema(unit: &str) -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .schema_type(utoipa::openapi::schema::SchemaType::from_iter([
            Type::Array,
            Type::Null,
        ]))
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(MIN_RATE))
                .maximum(Some(MAX_RATE)),
        )
        .min_items(Some(7))
        .max_items(Some(7))
        .description(Some(format!("joints 1..7, each within [1e-6, 1e6] {unit}")))
        .build()
}

/// Schema of an optional model name: null, or one of [`MODELS`].
pub fn model_schema() -> utoipa::openapi::Object {
    ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::SchemaType::from_iter([
            Type::String,
            Type::Null,
        ]))
        .enum_values(Some(
            MODELS
                .iter()
                .map(|r| serde_json::Value::from(r.name))
                .chain([serde_json::Value::Null]),
        ))
        .description(Some(
            "A named model from `GET /v1/robots` to start from (default `lwa`).",
        ))
        .build()
}

/// Schema of an optional arm angle: null, or a number in [-pi, pi] (rad).
pub fn arm_angle_schema() -> utoipa::openapi::Object {
    ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::SchemaType::from_iter([
            Type::Number,
            Type::Null,
        ]))
        .minimum(Some(-PI))
        .maximum(Some(PI))
        .description(Some("arm angle psi (rad), within [-pi, pi]"))
        .build()
}

/// Schema of a list of joint vectors.
pub fn joints_list_schema() -> impl Into<RefOr<Schema>> {
    ArrayBuilder::new().items(RefOr::T(Schema::Array(joints_schema())))
}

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

/// A flange pose. Give `position` with either `rotation` (row-major 3x3) or `quaternion`, or
/// give `matrix` alone (row-major homogeneous 4x4, last row 0 0 0 1). A rotation off by more
/// than 1e-3 (max|R^T R - I| or |det R - 1|) is refused; between 1e-9 and 1e-3 it is projected
/// to the nearest rotation with a warning. A quaternion's norm may be off 1 by at most 1e-3.
/// (`null` counts as absent.) Its schema, by hand below, is the `oneOf` of the three forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseIn {
    /// Flange position [x, y, z] (m).
    pub position: Option<[f64; 3]>,
    /// Rotation matrix, row-major.
    pub rotation: Option<[[f64; 3]; 3]>,
    /// Orientation as a unit quaternion.
    pub quaternion: Option<QuaternionDto>,
    /// Homogeneous transform, row-major.
    pub matrix: Option<[[f64; 4]; 4]>,
}

/// Schema of `n` numbers exactly, each within [-bound, bound].
pub fn numbers_schema(n: usize, bound: f64, description: &str) -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(-bound))
                .maximum(Some(bound)),
        )
        .min_items(Some(n))
        .max_items(Some(n))
        .description(Some(description))
        .build()
}

/// Schema of a row-major `n` x `n` matrix.
pub fn matrix_schema(n: usize, bound: f64, description: &str) -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(RefOr::T(Schema::Array(numbers_schema(n, bound, "a row"))))
        .min_items(Some(n))
        .max_items(Some(n))
        .description(Some(description))
        .build()
}

impl utoipa::PartialSchema for PoseIn {
    fn schema() -> RefOr<Schema> {
        let position = || numbers_schema(3, MAX_COORDINATE, "Flange position [x, y, z] (m).");
        let rotation = || {
            matrix_schema(
                3,
                1.0 + 1e-3,
                "Rotation matrix, row-major (orthonormal, det 1).",
            )
        };
        let matrix = || {
            let row = || Schema::Array(numbers_schema(4, MAX_COORDINATE, "a row"));
            let last = ObjectBuilder::new()
                .schema_type(Type::Array)
                .enum_values(Some([serde_json::json!([0, 0, 0, 1])]))
                .description(Some("the last row, 0 0 0 1"));
            ArrayBuilder::new()
                .prefix_items([row(), row(), row(), Schema::Object(last.build())])
                .items(utoipa::openapi::schema::ArrayItems::False)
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
                "A flange pose: `position` with `rotation` or with `quaternion`, or `matrix` alone. \
                 A rotation off by more than 1e-3 (max|R^T R - I| or |det R - 1|) is refused; \
                 between 1e-9 and 1e-3 it is projected to the nearest rotation with a warning. \
                 A quaternion's norm may be off 1 by at most 1e-3.",
            ))
            .item(form(
                "position and rotation",
                vec![("position", array(position())), ("rotation", array(rotation()))],
                &["quaternion", "matrix"],
            ))
            .item(form(
                "position and quaternion",
                vec![("position", array(position())), ("quaternion", quaternion())],
                &["rotation", "matrix"],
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

impl PoseIn {
    /// The validated pose; errors point below `at` (e.g. `/pose`).
    pub fn to_pose(&self, at: &str) -> Result<CheckedPose, ApiError> {
        let pointer = |field: &str| format!("{at}/{field}");
        // A coordinate past the bound, as an error at `pointer_at(i)`.
        let far = |p: [f64; 3], pointer_at: &dyn Fn(usize) -> String| {
            p.iter().position(|x| x.abs() > MAX_COORDINATE).map(|i| {
                ApiError::invalid(
                    pointer_at(i),
                    format!(
                        "must be within [-{MAX_COORDINATE:e}, {MAX_COORDINATE:e}] m, got {:?}",
                        p[i]
                    ),
                )
            })
        };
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
            (Some(_), Some(_), Some(_), None) => Err(ApiError::invalid(
                pointer("quaternion"),
                "give `rotation` or `quaternion`, not both",
            )),
        }
    }
}

/// A global configuration: the signs of q2 (shoulder), q4 (elbow) and q6 (wrist), each 1 or -1
/// (0 counts as 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ConfigurationDto {
    /// Sign of q2.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub shoulder: i8,
    /// Sign of q4.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub elbow: i8,
    /// Sign of q6.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub wrist: i8,
}

impl From<Configuration> for ConfigurationDto {
    fn from(c: Configuration) -> Self {
        let v = |s: Sign| if s == Sign::Positive { 1 } else { -1 };
        ConfigurationDto {
            shoulder: v(c.shoulder),
            elbow: v(c.elbow),
            wrist: v(c.wrist),
        }
    }
}

impl ConfigurationDto {
    /// The configuration; errors point below `at`.
    pub fn to_configuration(&self, at: &str) -> Result<Configuration, ApiError> {
        let sign = |v: i8, field: &str| match v {
            1 | 0 => Ok(Sign::Positive),
            -1 => Ok(Sign::Negative),
            _ => Err(FieldError {
                pointer: format!("{at}/{field}"),
                message: format!("must be 1 or -1 (0 counts as 1), got {v}"),
            }),
        };
        let results = [
            sign(self.shoulder, "shoulder"),
            sign(self.elbow, "elbow"),
            sign(self.wrist, "wrist"),
        ];
        let errors: Vec<FieldError> = results.iter().filter_map(|r| r.clone().err()).collect();
        if !errors.is_empty() {
            return Err(ApiError::Invalid(errors));
        }
        let [s, e, w] = results.map(|r| r.unwrap_or(Sign::Positive));
        Ok(Configuration::new(s, e, w))
    }
}

/// The requested configurations: the one given, or all 8.
pub fn configurations(
    c: &Option<ConfigurationDto>,
    at: &str,
) -> Result<Vec<Configuration>, ApiError> {
    match c {
        Some(c) => Ok(vec![c.to_configuration(at)?]),
        None => Ok(Configuration::ALL.to_vec()),
    }
}

/// Link lengths (m); each part optional in a request (defaults from `model`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkLengthsDto {
    /// Base to shoulder (d1).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub base_shoulder: Option<f64>,
    /// Shoulder to elbow (d3).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub shoulder_elbow: Option<f64>,
    /// Elbow to wrist (d5).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub elbow_wrist: Option<f64>,
    /// Wrist to flange (d7).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub wrist_tool: Option<f64>,
}

/// Joint limits (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsDto {
    /// Lower limits of joints 1..7.
    #[schema(schema_with = joints_schema)]
    pub lower: [f64; 7],
    /// Upper limits of joints 1..7.
    #[schema(schema_with = joints_schema)]
    pub upper: [f64; 7],
}

/// The robot of a request; every part optional. Defaults: the LWA of tables 3.1 and 5.1.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotDto {
    /// A named model from `GET /v1/robots` to start from (default `lwa`).
    #[schema(schema_with = model_schema)]
    pub model: Option<String>,
    /// Link lengths replacing the model's.
    pub link_lengths: Option<LinkLengthsDto>,
    /// Joint limits replacing the model's.
    pub joint_limits: Option<JointLimitsDto>,
    /// Largest joint speeds (rad/s, each > 0), used by the trajectory planner.
    #[schema(schema_with = velocity_limits_schema)]
    pub joint_velocity_limits: Option<[f64; 7]>,
    /// Largest joint accelerations (rad/s^2, each > 0), used by the trajectory planner.
    #[schema(schema_with = acceleration_limits_schema)]
    pub joint_acceleration_limits: Option<[f64; 7]>,
}

impl RobotDto {
    /// The robot of an optional `robot` member.
    pub fn resolve(dto: &Option<RobotDto>) -> Result<SrsRobot, ApiError> {
        match dto {
            None => Ok(SrsRobot::LWA),
            Some(d) => d.to_robot("/robot"),
        }
    }

    /// The joint speed limits of an optional `robot` member, validated.
    pub fn speed_limits(dto: &Option<RobotDto>) -> Result<SpeedLimits, ApiError> {
        let Some(d) = dto else {
            return Ok(SpeedLimits::default());
        };
        let check = |v: Option<[f64; 7]>, field: &str| -> Result<Option<[f64; 7]>, ApiError> {
            if let Some(values) = v {
                if let Some(j) = values
                    .iter()
                    .position(|x| !(MIN_RATE..=MAX_RATE).contains(x))
                {
                    return Err(ApiError::invalid(
                        format!("/robot/{field}/{j}"),
                        format!(
                            "must be within [{MIN_RATE:e}, {MAX_RATE:e}], got {:?}",
                            values[j]
                        ),
                    ));
                }
            }
            Ok(v)
        };
        Ok(SpeedLimits {
            velocity: check(d.joint_velocity_limits, "joint_velocity_limits")?,
            acceleration: check(d.joint_acceleration_limits, "joint_acceleration_limits")?,
        })
    }

    /// The validated robot; errors point below `at`.
    pub fn to_robot(&self, at: &str) -> Result<SrsRobot, ApiError> {
        RobotDto::speed_limits(&Some(self.clone()))?;
        let base = match &self.model {
            None => SrsRobot::LWA,
            Some(name) => model(name).map(|r| r.robot).ok_or_else(|| {
                let known: Vec<&str> = MODELS.iter().map(|r| r.name).collect();
                ApiError::invalid(
                    format!("{at}/model"),
                    format!("unknown model {name:?}; known: {known:?}"),
                )
            })?,
        };
        let mut links = *base.links();
        if let Some(l) = &self.link_lengths {
            links.base_shoulder = l.base_shoulder.unwrap_or(links.base_shoulder);
            links.shoulder_elbow = l.shoulder_elbow.unwrap_or(links.shoulder_elbow);
            links.elbow_wrist = l.elbow_wrist.unwrap_or(links.elbow_wrist);
            links.wrist_tool = l.wrist_tool.unwrap_or(links.wrist_tool);
            for (name, value) in [
                ("base_shoulder", l.base_shoulder),
                ("shoulder_elbow", l.shoulder_elbow),
                ("elbow_wrist", l.elbow_wrist),
                ("wrist_tool", l.wrist_tool),
            ] {
                if let Some(v) = value.filter(|v| *v > MAX_LINK) {
                    return Err(ApiError::invalid(
                        format!("{at}/link_lengths/{name}"),
                        format!("must be at most {MAX_LINK} m, got {v:?}"),
                    ));
                }
            }
        }
        let limits = match &self.joint_limits {
            Some(l) => JointLimits {
                lower: l.lower,
                upper: l.upper,
            },
            None => *base.limits(),
        };
        SrsRobot::new(links, limits).map_err(|e| ApiError::from(e).under(at))
    }
}

/// A robot model in a response.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RobotOut {
    /// Name to use as `robot.model`.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Link lengths (m).
    pub link_lengths: LinkLengthsOut,
    /// Joint limits (rad).
    pub joint_limits: JointLimitsDto,
}

/// Link lengths in a response (m).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct LinkLengthsOut {
    /// d1.
    pub base_shoulder: f64,
    /// d3.
    pub shoulder_elbow: f64,
    /// d5.
    pub elbow_wrist: f64,
    /// d7.
    pub wrist_tool: f64,
}

impl From<&Model> for RobotOut {
    fn from(r: &Model) -> Self {
        let l = r.robot.links();
        RobotOut {
            name: r.name.into(),
            description: r.description.into(),
            link_lengths: LinkLengthsOut {
                base_shoulder: l.base_shoulder,
                shoulder_elbow: l.shoulder_elbow,
                elbow_wrist: l.elbow_wrist,
                wrist_tool: l.wrist_tool,
            },
            joint_limits: JointLimitsDto {
                lower: r.robot.limits().lower,
                upper: r.robot.limits().upper,
            },
        }
    }
}

/// One joint outside its limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LimitViolationDto {
    /// Joint number.
    #[schema(minimum = 1, maximum = 7)]
    pub joint: usize,
    /// Its angle (rad).
    pub value: f64,
    /// Lower limit (rad).
    pub lower: f64,
    /// Upper limit (rad).
    pub upper: f64,
}

impl From<&LimitViolation> for LimitViolationDto {
    fn from(v: &LimitViolation) -> Self {
        LimitViolationDto {
            joint: v.joint,
            value: v.value,
            lower: v.lower,
            upper: v.upper,
        }
    }
}

/// Violations as DTOs.
pub fn violations(robot: &SrsRobot, q: &kinematics::Joints) -> Vec<LimitViolationDto> {
    robot
        .limits()
        .violations(q)
        .iter()
        .map(LimitViolationDto::from)
        .collect()
}

/// Why there is no solution: `out_of_reach`, `elbow_limit` or `joint_limits`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReasonDto {
    /// Machine-readable code.
    #[schema(example = "out_of_reach")]
    pub code: String,
    /// With the numbers involved.
    pub detail: String,
}

impl ReasonDto {
    /// The reason of an unreachable wrist point.
    pub fn out_of_reach(e: &kinematics::OutOfReach) -> Self {
        let detail = if e.distance > e.outer {
            format!(
                "the wrist point is {:.6} m from the shoulder, beyond the arm's reach of {:.6} m",
                e.distance, e.outer
            )
        } else {
            format!(
                "the wrist point is {:.6} m from the shoulder, closer than the folded arm's {:.6} m",
                e.distance, e.inner
            )
        };
        ReasonDto {
            code: "out_of_reach".into(),
            detail,
        }
    }

    /// The reason of an empty feasible set.
    pub fn from_no_solution(n: &kinematics::NoSolution) -> Self {
        match n {
            kinematics::NoSolution::OutOfReach(e) => ReasonDto::out_of_reach(e),
            kinematics::NoSolution::ElbowLimit {
                elbow_angle,
                lower,
                upper,
            } => ReasonDto {
                code: "elbow_limit".into(),
                detail: format!(
                    "the pose needs |q4| = {elbow_angle:.6} rad ({:.4} deg), outside joint 4's limits [{lower:.6}, {upper:.6}] rad",
                    elbow_angle.to_degrees()
                ),
            },
            kinematics::NoSolution::JointLimits => ReasonDto {
                code: "joint_limits".into(),
                detail: "no arm angle keeps all seven joints within their limits in the configurations asked for".into(),
            },
        }
    }
}

/// Check an angle parameter lies in [lo, hi].
pub fn check_range(value: f64, lo: f64, hi: f64, pointer: &str) -> Result<f64, ApiError> {
    if value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ApiError::invalid(
            pointer,
            format!("must be within [{lo}, {hi}], got {value:?}"),
        ))
    }
}

/// Check an arm angle lies in [-pi, pi].
pub fn check_arm_angle(value: f64, pointer: &str) -> Result<f64, ApiError> {
    check_range(value, -PI, PI, pointer)
}

/// Answer every item of a batch (at most `MAX_BATCH`) with `answer(index, item)`; the first
/// invalid item fails the whole request.
pub fn batch<T, R>(
    items: &[T],
    answer: impl Fn(usize, &T) -> Result<R, ApiError>,
) -> Result<Vec<R>, ApiError> {
    if items.len() > super::MAX_BATCH {
        return Err(ApiError::invalid(
            "/items",
            format!("at most {} items, got {}", super::MAX_BATCH, items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| answer(i, item))
        .collect()
}

/// Optional warnings: `None` when there are none, so the member is left out.
pub fn warnings(list: Vec<String>) -> Option<Vec<String>> {
    (!list.is_empty()).then_some(list)
}
