//! `POST /v1/robots/urdf`: a URDF document in (as `application/xml` or `text/xml`; like the
//! JSON endpoints, the content type is not policed, so curl's default works too), the robot description every request takes as
//! `robot` out. The document is read with `urdf-rs`; the chain from its root to the tip is
//! handed to [`crate::kinematics::srs_from_chain`], which says whether it is an SRS arm.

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
    request_body(description = "A URDF document", content(
        (String = "application/xml", example = "<robot name=\"arm\">...</robot>"),
        (String = "text/xml"),
    )),
    responses(
        (status = 200, description = "The robot description (link lengths, joint directions and offsets, limits, speed limits, names, tool and base frames)", body = RobotDto),
        (status = 400, description = "Not a URDF document", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "No such tip, or the chain is not an SRS arm: `code` `not_srs` with the `joint`, what its axis `misses` and the `offset` (m), or the `angle` (rad) to the `previous` joint's axis", body = Problem, content_type = "application/problem+json"),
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
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ApiError::MalformedDocument(format!("not a URDF document: {e}")))?;
    let chain = chain_of(&robot, query.tip.as_deref())?;
    let srs = srs_from_chain(&chain)?;
    Ok(ApiJson(description(&srs)))
}

/// The import route.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/robots/urdf", post(import))
}
