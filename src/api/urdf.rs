//! `POST /v1/robots/urdf`: a URDF document in (as `application/xml` or `text/xml`; like the
//! JSON endpoints, the content type is not policed, so curl's default works too), the robot description every request takes as
//! `robot` out. The document is first read as XML (`xml-rs`, which knows where it breaks) and
//! checked for what `urdf-rs` would let through unsaid (a root that is not `<robot>`, xacro
//! macros, joints without their `<limit>`, links nobody declared); then read with `urdf-rs`,
//! and the chain from its root to the tip handed to [`crate::kinematics::srs_from_chain`],
//! which says whether it is an SRS arm.

use std::collections::HashSet;

use axum::Router;
use axum::body::Bytes;
use axum::extract::Query;
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::http::StatusCode;
use axum::routing::post;
use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;
use serde_json::{Map, json};
use utoipa::IntoParams;

use super::AppState;
use super::error::{ApiError, ApiJson, Problem};
use super::pose::PoseIn;
use super::robot::{JointLimitsDto, LinkLengthsDto, RobotDto};
use crate::kinematics::{Chain, ChainError, ChainJoint, Pose, Sign, SrsChain, srs_from_chain};

/// The XML namespace of xacro, the macro language URDFs are often written in.
const XACRO_NAMESPACE: &str = "http://www.ros.org/wiki/xacro";

/// What running xacro would fix, said once.
const RUN_XACRO: &str = "this is a xacro file: expand it first (`xacro robot.urdf.xacro > robot.urdf`) and import the URDF it prints";

/// Joint types that URDF requires a `<limit>` of.
const LIMITED_TYPES: [&str; 2] = ["revolute", "prismatic"];

/// The document read as XML and checked as URDF as far as `urdf-rs` does not: well-formed
/// (else the line and column where it breaks), rooted in `<robot>`, free of xacro, and with a
/// `<limit>` on every joint whose type needs one (`urdf-rs` reads a missing one as all zeros).
/// Each failure is a 400 `malformed-document` saying what to change.
fn check_document(text: &str) -> Result<(), ApiError> {
    use xml::common::Position;
    use xml::reader::{EventReader, XmlEvent};
    let malformed = |detail: String| ApiError::MalformedDocument(detail);
    let mut depth = 0usize;
    // The joint being read (name, whether it needs a limit, whether it has one), at depth 2.
    let mut joint: Option<(String, bool, bool)> = None;
    let mut parser = EventReader::new(text.as_bytes());
    loop {
        let event = parser.next().map_err(|e| {
            let at = e.position();
            if e.msg().contains("xacro:") {
                return malformed(RUN_XACRO.into());
            }
            malformed(format!(
                "not well-formed XML at line {}, column {}: {}",
                at.row + 1,
                at.column + 1,
                e.msg()
            ))
        })?;
        match event {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                let xacro = name.namespace.as_deref() == Some(XACRO_NAMESPACE)
                    || name.prefix.as_deref() == Some("xacro")
                    || attributes.iter().any(|a| a.value.contains("${"));
                if xacro {
                    return Err(malformed(RUN_XACRO.into()));
                }
                if depth == 0 && (name.local_name != "robot" || name.prefix.is_some()) {
                    return Err(malformed(format!(
                        "not a URDF document: its root element is <{name}>, a URDF's is <robot>"
                    )));
                }
                if depth == 1 && name.local_name == "joint" {
                    let attribute = |key: &str| {
                        attributes
                            .iter()
                            .find(|a| a.name.local_name == key)
                            .map(|a| a.value.clone())
                    };
                    let kind = attribute("type").unwrap_or_default();
                    joint = Some((
                        attribute("name").unwrap_or_default(),
                        LIMITED_TYPES.contains(&kind.as_str()),
                        false,
                    ));
                }
                if depth == 2 && name.local_name == "limit" {
                    if let Some((_, _, has)) = joint.as_mut() {
                        *has = true;
                    }
                }
                depth += 1;
            }
            XmlEvent::EndElement { .. } => {
                depth -= 1;
                if depth == 1 {
                    if let Some((name, true, false)) = joint.take() {
                        return Err(malformed(format!(
                            "joint {name:?} has no <limit>: URDF requires one on a revolute \
                             joint (`<limit lower=\"..\" upper=\"..\" effort=\"..\" velocity=\"..\"/>`, \
                             rad and rad/s); a joint without limits is `continuous`"
                        )));
                    }
                }
            }
            XmlEvent::EndDocument => return Ok(()),
            _ => {}
        }
    }
}

/// Every joint's parent and child link declared by a `<link>`: `urdf-rs` reads a joint whose
/// link is not, and the chain would then end there without a word.
fn check_links(robot: &urdf_rs::Robot) -> Result<(), ApiError> {
    let declared: HashSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for j in &robot.joints {
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !declared.contains(link.as_str()) {
                return Err(ApiError::MalformedDocument(format!(
                    "joint {:?} names the {role} link {link:?}, which no <link name={link:?}/> declares",
                    j.name
                )));
            }
        }
    }
    Ok(())
}

/// A URDF the import answers 200: the LBR iiwa 14 R820 (the built-in model's joints, its
/// joint limits and speeds rounded to 1e-4), the OpenAPI document's example.
pub const URDF_EXAMPLE: &str = r#"<robot name="lbr_iiwa14_r820">
  <link name="link_0"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="link_7"/>
  <link name="tool0"/>
  <joint name="A1" type="revolute"><parent link="link_0"/><child link="link_1"/><origin xyz="0 0 0.1575"/><axis xyz="0 0 1"/><limit lower="-2.9671" upper="2.9671" effort="300" velocity="1.4835"/></joint>
  <joint name="A2" type="revolute"><parent link="link_1"/><child link="link_2"/><origin xyz="0 0 0.2025"/><axis xyz="0 1 0"/><limit lower="-2.0944" upper="2.0944" effort="300" velocity="1.4835"/></joint>
  <joint name="A3" type="revolute"><parent link="link_2"/><child link="link_3"/><origin xyz="0 0 0.2045"/><axis xyz="0 0 1"/><limit lower="-2.9671" upper="2.9671" effort="300" velocity="1.7453"/></joint>
  <joint name="A4" type="revolute"><parent link="link_3"/><child link="link_4"/><origin xyz="0 0 0.2155"/><axis xyz="0 -1 0"/><limit lower="-2.0944" upper="2.0944" effort="300" velocity="1.3090"/></joint>
  <joint name="A5" type="revolute"><parent link="link_4"/><child link="link_5"/><origin xyz="0 0 0.1845"/><axis xyz="0 0 1"/><limit lower="-2.9671" upper="2.9671" effort="300" velocity="2.2689"/></joint>
  <joint name="A6" type="revolute"><parent link="link_5"/><child link="link_6"/><origin xyz="0 0 0.2155"/><axis xyz="0 1 0"/><limit lower="-2.0944" upper="2.0944" effort="300" velocity="2.3562"/></joint>
  <joint name="A7" type="revolute"><parent link="link_6"/><child link="link_7"/><origin xyz="0 0 0.081"/><axis xyz="0 0 1"/><limit lower="-3.0543" upper="3.0543" effort="300" velocity="2.3562"/></joint>
  <joint name="flange" type="fixed"><parent link="link_7"/><child link="tool0"/><origin xyz="0 0 0.045"/></joint>
</robot>
"#;

/// The document as bytes (`application/octet-stream`): its schema says `format: binary`, which
/// client generators read as a file or bytes to send.
pub struct DocumentBytes;

impl utoipa::PartialSchema for DocumentBytes {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::Schema> {
        use utoipa::openapi::schema::{KnownFormat, SchemaFormat};
        utoipa::openapi::ObjectBuilder::new()
            .schema_type(utoipa::openapi::Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .description(Some("A URDF document, UTF-8."))
            .into()
    }
}

impl utoipa::ToSchema for DocumentBytes {}

/// The query of an import.
#[derive(Debug, Clone, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct UrdfQuery {
    /// The link whose frame is the TCP (default: the chain's one leaf link).
    pub tip: Option<String>,
}

fn pose_of(origin: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = *origin.xyz;
    let [roll, pitch, yaw] = *origin.rpy;
    // URDF's rpy: Rz(yaw) Ry(pitch) Rx(roll), about the fixed axes.
    Pose::new(
        Rotation3::from_euler_angles(roll, pitch, yaw).into_inner(),
        Vector3::new(x, y, z),
    )
}

/// The chain from the document's root to `tip` (or its one leaf), with its fixed joints folded
/// into the next joint's origin or the tip; errors are 422s naming the link or joint.
fn chain_of(robot: &urdf_rs::Robot, tip: Option<&str>) -> Result<Chain, ApiError> {
    let unprocessable =
        |code: &'static str, title: &'static str, detail: String| ApiError::Unprocessable {
            code,
            title,
            detail,
            extensions: Map::new(),
        };
    let parents: HashSet<&str> = robot
        .joints
        .iter()
        .map(|j| j.parent.link.as_str())
        .collect();
    let tip = match tip {
        Some(t) => {
            if !robot.links.iter().any(|l| l.name == t) {
                return Err(ApiError::invalid(
                    "/tip",
                    format!("the document has no link named {t:?}"),
                ));
            }
            t.to_string()
        }
        None => {
            let leaves: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|l| !parents.contains(l))
                .collect();
            match leaves.as_slice() {
                [one] => one.to_string(),
                _ => {
                    return Err(ApiError::invalid(
                        "/tip",
                        format!(
                            "the document has {} leaf links ({leaves:?}): name the tip with ?tip=LINK",
                            leaves.len()
                        ),
                    ));
                }
            }
        }
    };
    let mut path = Vec::new();
    let mut link = tip.as_str();
    while let Some(j) = robot.joints.iter().find(|j| j.child.link == link) {
        if path.len() > robot.joints.len() {
            return Err(unprocessable(
                "not_a_chain",
                "Not a serial chain",
                format!("the joints above link {tip:?} form a loop"),
            ));
        }
        path.push(j);
        link = &j.parent.link;
    }
    path.reverse();
    let mut joints = Vec::new();
    let mut mount = None;
    let mut pending = Pose::identity();
    for j in path {
        let origin = pending.compose(&pose_of(&j.origin));
        match j.joint_type {
            urdf_rs::JointType::Fixed => pending = origin,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let [a, b, c] = *j.axis.xyz;
                let continuous = j.joint_type == urdf_rs::JointType::Continuous;
                let velocity = j.limit.velocity;
                // The fixed frames before the first moving joint are the robot's mount.
                let origin = match mount {
                    None => {
                        mount = Some(pending);
                        pose_of(&j.origin)
                    }
                    Some(_) => origin,
                };
                joints.push(ChainJoint {
                    name: j.name.clone(),
                    origin,
                    axis: Vector3::new(a, b, c),
                    limits: (!continuous).then_some((j.limit.lower, j.limit.upper)),
                    velocity: (velocity.is_finite() && velocity > 0.0).then_some(velocity),
                });
                pending = Pose::identity();
            }
            ref other => {
                return Err(unprocessable(
                    "not_srs",
                    "Not an SRS arm",
                    format!(
                        "joint {:?} is {other:?}: an SRS arm's chain has revolute joints only",
                        j.name
                    ),
                ));
            }
        }
    }
    Ok(Chain {
        mount: mount.unwrap_or_else(Pose::identity),
        joints,
        tip: pending,
    })
}

impl From<ChainError> for ApiError {
    fn from(e: ChainError) -> Self {
        let mut extensions = Map::new();
        match &e {
            ChainError::AxisOffset {
                joint,
                point,
                offset,
            } => {
                extensions.insert("joint".into(), json!(joint));
                extensions.insert("misses".into(), json!(point));
                extensions.insert("offset".into(), json!(offset));
            }
            ChainError::NotPerpendicular {
                joint,
                previous,
                angle,
            } => {
                extensions.insert("joint".into(), json!(joint));
                extensions.insert("previous".into(), json!(previous));
                extensions.insert("angle".into(), json!(angle));
            }
            ChainError::NoAxis { joint } => {
                extensions.insert("joint".into(), json!(joint));
            }
            // An SRS arm whose numbers the model refuses: not a question of its shape.
            ChainError::Limits { joint, .. } => {
                extensions.insert("joint".into(), json!(joint));
                return ApiError::Unprocessable {
                    code: "invalid_limits",
                    title: "A joint's limits are refused",
                    detail: e.to_string(),
                    extensions,
                };
            }
            ChainError::Model(_) => {
                return ApiError::Unprocessable {
                    code: "invalid_robot",
                    title: "The robot the document describes is refused",
                    detail: e.to_string(),
                    extensions,
                };
            }
            _ => {}
        }
        ApiError::Unprocessable {
            code: "not_srs",
            title: "Not an SRS arm",
            detail: e.to_string(),
            extensions,
        }
    }
}

fn pose_in(p: &Pose) -> Option<PoseIn> {
    (*p != Pose::identity()).then(|| PoseIn {
        position: Some([p.position.x, p.position.y, p.position.z]),
        rotation: Some(std::array::from_fn(|i| {
            std::array::from_fn(|j| p.rotation[(i, j)])
        })),
        quaternion: None,
        matrix: None,
    })
}

/// The description of an SRS chain as a request's `robot`.
fn description(srs: &SrsChain) -> RobotDto {
    let l = &srs.links;
    RobotDto {
        model: None,
        link_lengths: Some(LinkLengthsDto {
            base_shoulder: Some(l.base_shoulder),
            shoulder_elbow: Some(l.shoulder_elbow),
            elbow_wrist: Some(l.elbow_wrist),
            wrist_tool: Some(l.wrist_tool),
        }),
        joint_limits: Some(JointLimitsDto {
            lower: srs.limits.lower,
            upper: srs.limits.upper,
        }),
        joint_velocity_limits: srs.velocity_limits,
        joint_acceleration_limits: None,
        joint_jerk_limits: None,
        joint_directions: Some(srs.joints.directions.map(Sign::value)),
        joint_offsets: Some(srs.joints.offsets),
        joint_names: Some(srs.names.clone()),
        tool: pose_in(&srs.tool),
        base: pose_in(&srs.base),
    }
}

/// Import a URDF: the robot description of its SRS chain, to send as `robot` with every request.
#[utoipa::path(post, path = "/v1/robots/urdf", tag = "robots",
    params(UrdfQuery),
    request_body(description = "A URDF document (xacro expanded). The content type is not checked: `application/octet-stream` is listed for clients that send bytes.", content(
        (String = "application/xml", example = json!(URDF_EXAMPLE)),
        (String = "text/xml"),
        (DocumentBytes = "application/octet-stream"),
    )),
    responses(
        (status = 200, description = "The robot description (link lengths, joint directions and offsets, limits, speed limits, names, tool and base frames)", body = RobotDto),
        (status = 400, description = "`malformed-document`: not well-formed XML (the line and column where it breaks), not URDF (the root is not `<robot>`), a xacro file (expand it first), a revolute or prismatic joint without `<limit>` (named), a joint naming a link no `<link>` declares (named)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "No such tip, or the chain is not an SRS arm: `code` `not_srs` with the `joint`, what its axis `misses` and the `offset` (m), or the `angle` (rad) to the `previous` joint's axis; `invalid_limits` with the `joint` whose `<limit>` is not finite or not lower below upper; `invalid_robot` for other numbers the model refuses", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn import(
    query: Result<Query<UrdfQuery>, QueryRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<ApiJson<RobotDto>, ApiError> {
    let Query(query) = query.map_err(|r| ApiError::invalid("/tip", r.body_text()))?;
    let body = body.map_err(|r| {
        if r.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::PayloadTooLarge
        } else {
            ApiError::MalformedDocument(r.body_text())
        }
    })?;
    let text = std::str::from_utf8(&body)
        .map_err(|e| ApiError::MalformedDocument(format!("the document is not UTF-8: {e}")))?;
    check_document(text)?;
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ApiError::MalformedDocument(format!("not a URDF document: {e}")))?;
    check_links(&robot)?;
    let chain = chain_of(&robot, query.tip.as_deref())?;
    let srs = srs_from_chain(&chain)?;
    Ok(ApiJson(description(&srs)))
}

/// The import route.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/robots/urdf", post(import))
}
