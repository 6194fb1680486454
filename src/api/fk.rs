//! `POST /v1/fk` and `POST /v1/fk/batch`: forward kinematics.

use axum::Router;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::dto::{ConfigurationDto, LimitViolationDto, batch};
use super::error::{ApiError, ApiJson, Problem};
use super::pose::{PoseOut, vec3};
use super::robot::RobotDto;
use super::schemas::{joints_batch_schema, joints_schema};
use crate::kinematics::{self, Joints, Robot};

/// Forward kinematics of one joint vector.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FkRequest {
    /// q1..q7 (rad).
    #[schema(schema_with = joints_schema)]
    pub joints: Joints,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
}

/// Forward kinematics of many joint vectors on one robot.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FkBatchRequest {
    /// At most 10000 joint vectors.
    #[schema(schema_with = joints_batch_schema)]
    pub items: Vec<Joints>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
}

/// The arm's points (m, world frame: the robot's `base` applied).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct PointsDto {
    /// Shoulder S.
    pub shoulder: [f64; 3],
    /// Elbow E.
    pub elbow: [f64; 3],
    /// Wrist W.
    pub wrist: [f64; 3],
    /// Flange.
    pub flange: [f64; 3],
}

/// One singularity measure.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct SingularityDto {
    /// `measure < 1e-6`.
    pub singular: bool,
    /// The measure.
    pub measure: f64,
}

/// The three kinematic singularities.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct SingularitiesDto {
    /// |sin q4|.
    pub elbow: SingularityDto,
    /// Distance of the wrist point from the base z axis (m).
    pub shoulder: SingularityDto,
    /// |sin q6|.
    pub wrist: SingularityDto,
}

/// Forward kinematics of one joint vector.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FkResponse {
    /// TCP pose in the world (the flange in the base frame without `tool` and `base`).
    pub pose: PoseOut,
    /// Arm angle (rad); null when the arm is stretched (|sin q4| < 1e-9).
    pub arm_angle: Option<f64>,
    /// Signs of q2, q4, q6.
    pub configuration: ConfigurationDto,
    /// Shoulder, elbow, wrist and flange points.
    pub points: PointsDto,
    /// Whether every joint is within its limits.
    pub within_limits: bool,
    /// The joints outside their limits.
    pub limit_violations: Vec<LimitViolationDto>,
    /// 6x7 geometric Jacobian of the TCP in the world frame, rows vx, vy, vz, wx, wy, wz,
    /// columns the robot's joints.
    #[schema(min_items = 6, max_items = 6)]
    pub jacobian: Vec<[f64; 7]>,
    /// sqrt(det(J J^T)).
    pub manipulability: f64,
    /// Singularity measures.
    pub singularity: SingularitiesDto,
}

/// Forward kinematics of many joint vectors.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FkBatchResponse {
    /// One result per item, in order.
    pub results: Vec<FkResponse>,
}

fn fk_one(robot: &Robot, q: &Joints) -> Result<FkResponse, kinematics::KinematicsError> {
    let fk = robot.forward(q)?;
    let s = |m: &kinematics::SingularityMeasure| SingularityDto {
        singular: m.singular,
        measure: m.measure,
    };
    Ok(FkResponse {
        pose: PoseOut::from(&fk.pose),
        arm_angle: fk.arm_angle,
        configuration: fk.configuration.into(),
        points: PointsDto {
            shoulder: vec3(&fk.points.shoulder),
            elbow: vec3(&fk.points.elbow),
            wrist: vec3(&fk.points.wrist),
            flange: vec3(&fk.points.flange),
        },
        within_limits: fk.limit_violations.is_empty(),
        limit_violations: fk
            .limit_violations
            .iter()
            .map(LimitViolationDto::from)
            .collect(),
        jacobian: (0..6)
            .map(|r| std::array::from_fn(|c| fk.jacobian[(r, c)]))
            .collect(),
        manipulability: fk.manipulability,
        singularity: SingularitiesDto {
            elbow: s(&fk.singularity.elbow),
            shoulder: s(&fk.singularity.shoulder),
            wrist: s(&fk.singularity.wrist),
        },
    })
}

/// Forward kinematics of one joint vector.
#[utoipa::path(post, path = "/v1/fk", tag = "kinematics", request_body(content = FkRequest, example = super::examples::fk),
    responses(
        (status = 200, description = "Pose, points, arm angle, Jacobian and singularity measures", body = FkResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn fk(ApiJson(req): ApiJson<FkRequest>) -> Result<ApiJson<FkResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    fk_one(&robot, &req.joints)
        .map(ApiJson)
        .map_err(|e| ApiError::from(e).under("/joints"))
}

/// Forward kinematics of up to 10000 joint vectors; an invalid item fails the whole request.
#[utoipa::path(post, path = "/v1/fk/batch", tag = "kinematics", request_body(content = FkBatchRequest, example = super::examples::fk_batch),
    responses(
        (status = 200, description = "One result per item", body = FkBatchResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request; the pointer names the item", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn fk_batch(
    ApiJson(req): ApiJson<FkBatchRequest>,
) -> Result<ApiJson<FkBatchResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let results = batch(&req.items, |i, q| {
        fk_one(&robot, q).map_err(|e| ApiError::from(e).under(&format!("/items/{i}")))
    })?;
    Ok(ApiJson(FkBatchResponse { results }))
}

/// The forward-kinematics routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/fk", post(fk))
        .route("/v1/fk/batch", post(fk_batch))
}
