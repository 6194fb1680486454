//! The schemas written by hand: where a derive cannot say what the code checks (exact
//! lengths, bounds, the built-in model names, a homogeneous matrix's last row).

use std::f64::consts::PI;

use utoipa::openapi::{ArrayBuilder, ObjectBuilder, RefOr, Schema, Type};

use crate::kinematics::MODELS;
use crate::planning::{MAX_RATE, MIN_RATE};

/// Schema of a joint vector: exactly seven numbers (rad).
pub fn joints_schema() -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(ObjectBuilder::new().schema_type(Type::Number))
        .min_items(Some(7))
        .max_items(Some(7))
        .description(Some("q1..q7 (rad)"))
        .build()
}

/// Whether a member may be null (absent) besides its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Null {
    Allowed,
    Refused,
}

/// Seven `items`, one per joint, described by `description` (which names the unit).
fn seven_of(items: ObjectBuilder, description: &str, null: Null) -> utoipa::openapi::Array {
    let mut b = ArrayBuilder::new();
    if null == Null::Allowed {
        b = b.schema_type(utoipa::openapi::schema::SchemaType::from_iter([
            Type::Array,
            Type::Null,
        ]));
    }
    b.items(items)
        .min_items(Some(7))
        .max_items(Some(7))
        .description(Some(description))
        .build()
}

/// Seven numbers, one per joint.
fn seven(description: &str, null: Null) -> utoipa::openapi::Array {
    seven_of(
        ObjectBuilder::new().schema_type(Type::Number),
        description,
        null,
    )
}

/// Schema of joint velocities: seven numbers (rad/s).
pub fn velocities_schema() -> utoipa::openapi::Array {
    seven("dq1/dt..dq7/dt (rad/s)", Null::Refused)
}

/// Schema of each joint's travel: seven numbers (rad).
pub fn travel_schema() -> utoipa::openapi::Array {
    seven(
        "each joint's sum of |q(k+1) - q(k)| over the plan (rad)",
        Null::Refused,
    )
}

/// Schema of joint accelerations: seven numbers (rad/s^2).
pub fn accelerations_schema() -> utoipa::openapi::Array {
    seven("d2q1/dt2..d2q7/dt2 (rad/s^2)", Null::Refused)
}

/// Schema of the largest joint accelerations: seven numbers (rad/s^2), or null where they are
/// unbounded (the linear time law).
pub fn max_accelerations_schema() -> utoipa::openapi::Array {
    seven(
        "largest |d2q/dt2| per joint (rad/s^2); null for the linear time law, whose velocity steps at the ends are unbounded accelerations",
        Null::Allowed,
    )
}

/// Schema of a seed: null, or seven numbers (rad) within [-MAX_SEED, MAX_SEED].
pub fn seed_schema() -> utoipa::openapi::Array {
    let within = ObjectBuilder::new()
        .schema_type(Type::Number)
        .minimum(Some(-MAX_SEED))
        .maximum(Some(MAX_SEED));
    seven_of(
        within,
        "q1..q7 (rad), each within [-2 pi, 2 pi] (every joint limit is)",
        Null::Allowed,
    )
}

/// The largest |q| of a seed joint (rad): 2 pi, beyond any joint's limits (a URDF's are
/// clamped to it). Past it a seed is in the wrong unit (degrees), and the nearest solutions to
/// it would be an answer to nothing.
pub const MAX_SEED: f64 = 2.0 * std::f64::consts::PI;

/// Schema of optional joint velocity limits: null, or seven numbers in [1e-6, 1e6] rad/s.
pub fn velocity_limits_schema() -> utoipa::openapi::Array {
    rates_schema("rad/s")
}

/// Schema of optional joint acceleration limits: null, or seven numbers in [1e-6, 1e6] rad/s^2.
pub fn acceleration_limits_schema() -> utoipa::openapi::Array {
    rates_schema("rad/s^2")
}

/// Schema of optional joint jerk limits: null, or seven numbers in [1e-6, 1e6] rad/s^3.
pub fn jerk_limits_schema() -> utoipa::openapi::Array {
    rates_schema("rad/s^3")
}

/// Schema of the largest joint jerks: seven numbers (rad/s^3).
pub fn jerks_schema() -> utoipa::openapi::Array {
    seven(
        "largest |change of d2q/dt2| between two waypoints over the sample time, per joint (rad/s^3)",
        Null::Refused,
    )
}

/// Schema of optional per-joint rate limits in `unit`: null, or seven numbers in [1e-6, 1e6].
fn rates_schema(unit: &str) -> utoipa::openapi::Array {
    let within = ObjectBuilder::new()
        .schema_type(Type::Number)
        .minimum(Some(MIN_RATE))
        .maximum(Some(MAX_RATE));
    seven_of(
        within,
        &format!("joints 1..7, each within [1e-6, 1e6] {unit}"),
        Null::Allowed,
    )
}

/// Schema of optional joint directions: null, or seven numbers each 1 or -1.
pub fn directions_schema() -> utoipa::openapi::Array {
    let sign = ObjectBuilder::new()
        .schema_type(Type::Number)
        .enum_values(Some([serde_json::json!(-1), serde_json::json!(1)]));
    seven_of(
        sign,
        "joints 1..7: 1 turns as the DH model's joint, -1 the other way round",
        Null::Allowed,
    )
}

/// Schema of optional joint offsets: null, or seven numbers in [-pi, pi] (rad).
pub fn offsets_schema() -> utoipa::openapi::Array {
    let angle = ObjectBuilder::new()
        .schema_type(Type::Number)
        .minimum(Some(-PI))
        .maximum(Some(PI));
    seven_of(
        angle,
        "joints 1..7: the DH model's angle at the robot's zero, within [-pi, pi] (rad)",
        Null::Allowed,
    )
}

/// Schema of optional joint names: null, or seven strings of 1 to 64 characters.
pub fn names_schema() -> utoipa::openapi::Array {
    let name = ObjectBuilder::new()
        .schema_type(Type::String)
        .min_length(Some(1))
        .max_length(Some(64));
    let mut names = seven_of(
        name,
        "the names of joints 1..7, all different",
        Null::Allowed,
    );
    names.unique_items = true;
    names
}

/// Schema of a half-space's normal: three numbers, not all zero (its length does not count).
pub fn normal_schema() -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(ObjectBuilder::new().schema_type(Type::Number))
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some(
            "The normal [x, y, z], into the allowed side; not zero, any length",
        ))
        .build()
}

/// Schema of a sphere constraint's centre: three coordinates within
/// [`crate::kinematics::MAX_EXTENT`] (m).
pub fn center_schema() -> utoipa::openapi::Array {
    numbers_schema(
        3,
        crate::kinematics::MAX_EXTENT,
        "Centre [x, y, z] (m), each within [-1e6, 1e6]",
    )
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

/// Schema of a required arm angle in [-pi, pi].
pub fn arm_angle_bound_schema() -> utoipa::openapi::Object {
    ObjectBuilder::new()
        .schema_type(Type::Number)
        .minimum(Some(-PI))
        .maximum(Some(PI))
        .description(Some("arm angle psi (rad), within [-pi, pi]"))
        .build()
}

/// Schema of a list of joint vectors.
pub fn joints_list_schema() -> impl Into<RefOr<Schema>> {
    ArrayBuilder::new().items(RefOr::T(Schema::Array(joints_schema())))
}

/// Schema of a batch of joint vectors: at most [`super::MAX_BATCH`].
pub fn joints_batch_schema() -> impl Into<RefOr<Schema>> {
    ArrayBuilder::new()
        .items(RefOr::T(Schema::Array(joints_schema())))
        .max_items(Some(super::MAX_BATCH))
        .description(Some("At most 10000 joint vectors."))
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

/// A problem's extension member: its name and schema.
fn member(schema_type: Type, description: &str) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(schema_type)
        .description(Some(description))
}

/// An array of `items` described by `description`.
fn list_of(items: ObjectBuilder, description: &str) -> utoipa::openapi::Array {
    ArrayBuilder::new()
        .items(items)
        .description(Some(description))
        .build()
}

/// The problem document's schema, its extension members declared (a generated client reads
/// them as fields) and further members allowed, since a problem may gain members.
impl utoipa::PartialSchema for super::error::Problem {
    fn schema() -> RefOr<Schema> {
        let index = || {
            ObjectBuilder::new()
                .schema_type(Type::Integer)
                .minimum(Some(0))
        };
        let configuration = |description: &str| {
            RefOr::Ref(
                utoipa::openapi::schema::RefBuilder::new()
                    .ref_location_from_schema_name("ConfigurationDto")
                    .description(Some(description))
                    .build(),
            )
        };
        let field_errors = ArrayBuilder::new()
            .items(RefOr::Ref(utoipa::openapi::Ref::from_schema_name(
                "FieldError",
            )))
            .description(Some(
                "The offending parts of the request, when known (a 422 `invalid-request` always has one).",
            ));
        let o = ObjectBuilder::new()
            .description(Some(
                "An RFC 9457 problem document. Besides the standard members, a refusal carries \
                 extension members saying where and why; which ones depends on its `code` (see \
                 each operation's 422).",
            ))
            .property(
                "type",
                member(Type::String, "A URI naming the problem type (`urn:swivel:problem:<slug>`)."),
            )
            .required("type")
            .property("title", member(Type::String, "Short summary of the problem type."))
            .required("title")
            .property(
                "status",
                ObjectBuilder::new()
                    .schema_type(Type::Integer)
                    .minimum(Some(400))
                    .maximum(Some(599))
                    .description(Some("The HTTP status.")),
            )
            .required("status")
            .property("detail", member(Type::String, "What went wrong in this request."))
            .required("detail")
            .property("errors", field_errors)
            .property(
                "code",
                member(
                    Type::String,
                    "A 422's machine-readable cause, snake_case (out_of_reach, band_closed, \
                     discontinuous, start_infeasible, goal_infeasible, not_srs, ptp_blocked, ...); \
                     its `type` is the same in kebab-case. `start_infeasible` / `goal_infeasible`: \
                     the start (or a given goal) breaks a joint limit or an elbow constraint: the \
                     joints given for it do, or no arm angle of the start pose keeps them in any \
                     configuration tried; with `blocking_joints`, `blocking_constraints`, the \
                     `configuration` where known, and for given joints `pointer` and `errors`.",
                ),
            )
            .property(
                "waypoint",
                index().description(Some("The first waypoint at or after the failure.")),
            )
            .property(
                "s",
                member(Type::Number, "Where along the line (or the segment) it fails, in [0, 1]."),
            )
            .property(
                "segment",
                index().description(Some("A sequence's failing segment (0-based).")),
            )
            .property(
                "configuration",
                configuration("The configuration that went farthest, or the one asked for."),
            )
            .property(
                "blocking_joints",
                list_of(index(), "The joints (1-based) whose limits stop it."),
            )
            .property(
                "blocking_constraints",
                list_of(
                    index(),
                    "The elbow constraints (indices in the request's list) that stop it.",
                ),
            )
            .property(
                "joints",
                list_of(
                    ObjectBuilder::new().schema_type(Type::Number),
                    "`discontinuous`: the joints (1-based) that would jump; `ptp_blocked`: the \
                     robot's joints where the path meets the constraint (rad).",
                ),
            )
            .property(
                "start_joints",
                configuration("`configuration_mismatch`: the start joints' configuration."),
            )
            .property(
                "goal_joints",
                configuration("`configuration_mismatch`: the goal joints' configuration."),
            )
            .property(
                "minimum_duration",
                member(Type::Number, "`too_fast`: the shortest duration the limits allow (s)."),
            )
            .property(
                "t",
                member(Type::Number, "`ptp_blocked`: when, from the segment's start (s)."),
            )
            .property(
                "constraint",
                index().description(Some("`ptp_blocked`: the constraint's index.")),
            )
            .property(
                "clearance",
                member(Type::Number, "`ptp_blocked`: its clearance there (m; negative inside it)."),
            )
            .property(
                "tried",
                ArrayBuilder::new()
                    .items(
                        ObjectBuilder::new()
                            .property(
                                "configuration",
                                configuration("The configuration of the PTP's goal tried."),
                            )
                            .required("configuration")
                            .property(
                                "segment",
                                index().description(Some(
                                    "The segment that fails from there (the PTP's own where its \
                                     path is blocked or it has no goal in that configuration).",
                                )),
                            )
                            .required("segment")
                            .property(
                                "code",
                                member(Type::String, "That failure's `code`."),
                            )
                            .required("code"),
                    )
                    .description(Some(
                        "A sequence refused after a PTP to a pose without `configuration`: the \
                         goal in each configuration the planner tried, the nearest first (whose \
                         failure is the answer's `code` and `segment`), and how each fails.",
                    )),
            )
            .property(
                "offered",
                ArrayBuilder::new()
                    .items(ObjectBuilder::new().schema_type(Type::String))
                    .description(Some(
                        "A 406 `not-acceptable`: the media types the answer can be in, none of \
                         which the `Accept` header allows.",
                    )),
            )
            .property(
                "duration",
                member(Type::Number, "`too_many_samples`: the sequence's duration (s)."),
            )
            .property(
                "samples",
                index().description(Some("`too_many_samples`: how many samples it would take.")),
            )
            .property(
                "pointer",
                member(
                    Type::String,
                    "`circle_undefined`, `blend_overlap`: the JSON pointer of the member at fault.",
                ),
            )
            .property(
                "joint",
                member(Type::String, "`not_srs`: the URDF joint at fault, by name."),
            )
            .property(
                "misses",
                member(
                    Type::String,
                    "`not_srs`: what its axis misses (`shoulder`, `elbow`, `wrist` or `axis of joint <name>`).",
                ),
            )
            .property(
                "offset",
                member(Type::Number, "`not_srs`: by how much (m)."),
            )
            .property(
                "previous",
                member(Type::String, "`not_srs`: the joint before it, by name."),
            )
            .property(
                "angle",
                member(Type::Number, "`not_srs`: the angle between their axes (rad)."),
            )
            .property(
                "id",
                member(Type::String, "On the WebSocket: the plan's id."),
            )
            .additional_properties(Some(
                utoipa::openapi::schema::AdditionalProperties::FreeForm(true),
            ));
        RefOr::T(Schema::Object(o.build()))
    }
}

impl utoipa::ToSchema for super::error::Problem {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        use utoipa::PartialSchema;
        schemas.push(("FieldError".into(), super::error::FieldError::schema()));
    }
}
