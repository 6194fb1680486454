//! `POST /v1/ik` and `POST /v1/ik/batch`: closed-form inverse kinematics at an arm angle, or
//! at each configuration's best arm angle.

use std::cell::OnceCell;

use axum::Router;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::constraints::{ElbowConstraintDto, to_constraints};
use super::dto::{
    ConfigurationDto, ReasonDto, batch, check_arm_angle, configurations, violations, warnings,
};
use super::error::{ApiError, ApiJson, Problem};
use super::ik_json::{IkBatchResponse, IkResponse, IkSolution, ResidualDto, Written};
use super::pose::PoseIn;
use super::robot::RobotDto;
use super::schemas::{MAX_SEED, arm_angle_schema, seed_schema};
use crate::kinematics::{Configuration, ElbowConstraints, Joints, NoSolution, Pose, Robot};

/// One inverse-kinematics query.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IkRequest {
    /// The TCP pose in the world (the flange without `robot.tool` and `robot.base`).
    pub pose: PoseIn,
    /// Arm angle psi in [-pi, pi]. Omitted: each configuration at its best arm angle.
    #[schema(schema_with = arm_angle_schema)]
    pub arm_angle: Option<f64>,
    /// The robot's current joints (rad), instead of `arm_angle`: the within-limits solutions
    /// nearest them, nearest first, each with its `distance`.
    #[schema(schema_with = seed_schema)]
    pub seed: Option<[f64; 7]>,
    /// Only this configuration (default: all 8).
    pub configuration: Option<ConfigurationDto>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
    /// At most 64 constraints on the elbow and the links (world frame), without `arm_angle`:
    /// only solutions that satisfy them (at the best arm angle within them, or nearest the
    /// `seed` within them).
    #[schema(max_items = 64)]
    pub elbow_constraints: Option<Vec<ElbowConstraintDto>>,
}

/// One item of a batch: an [`IkRequest`] without its robot.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IkItem {
    /// The TCP pose in the world (the flange without `robot.tool` and `robot.base`).
    pub pose: PoseIn,
    /// Arm angle psi in [-pi, pi].
    #[schema(schema_with = arm_angle_schema)]
    pub arm_angle: Option<f64>,
    /// The robot's current joints (rad), instead of `arm_angle`.
    #[schema(schema_with = seed_schema)]
    pub seed: Option<[f64; 7]>,
    /// Only this configuration.
    pub configuration: Option<ConfigurationDto>,
}

/// Where on each configuration's self-motion a query wants its solution.
#[derive(Debug, Clone, Copy)]
enum At {
    /// At this arm angle.
    ArmAngle(f64),
    /// At the arm angle of largest margin.
    Best,
    /// Within the limits and nearest these joints.
    Seed(Joints),
}

/// Many inverse-kinematics queries on one robot.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IkBatchRequest {
    /// At most 10000 queries.
    #[schema(max_items = 10000)]
    pub items: Vec<IkItem>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
}

fn solution(robot: &Robot, pose: &Pose, c: Configuration, psi: f64, q: Joints) -> IkSolution {
    let (position, orientation) = robot.residual(pose, &q);
    let limit_violations = violations(robot, &q);
    IkSolution {
        configuration: c.into(),
        arm_angle: psi,
        joints: q,
        within_limits: limit_violations.is_empty(),
        limit_violations,
        residual: ResidualDto {
            position,
            orientation,
        },
        distance: None,
    }
}

fn solve(
    robot: &Robot,
    pose: &Pose,
    at: At,
    configs: &[Configuration],
    warning: Option<String>,
    constraints: &ElbowConstraints,
) -> IkResponse {
    let warnings = warnings(warning.into_iter().collect());
    let ik = match robot.ik(pose) {
        Ok(ik) => ik,
        Err(e) => {
            return IkResponse {
                solutions: vec![],
                reason: Some(ReasonDto::out_of_reach(&e)),
                warnings,
            };
        }
    };
    // The constraints' sets at this pose, built when first needed: a query at an arm angle
    // needs them only for a reason, which it never gives (it answers every configuration it
    // asks for, within the limits or not).
    let within = OnceCell::new();
    let within = || within.get_or_init(|| constraints.at(&ik));
    let solutions: Vec<IkSolution> = match at {
        At::ArmAngle(psi) => configs
            .iter()
            .map(|&c| solution(robot, pose, c, psi, robot.solve(&ik, psi, c)))
            .collect(),
        At::Seed(seed) => robot
            .nearest_within(&ik, &seed, configs, within().intervals())
            .into_iter()
            .map(|n| IkSolution {
                distance: Some(n.distance),
                ..solution(robot, pose, n.configuration, n.arm_angle, n.joints)
            })
            .collect(),
        At::Best => configs
            .iter()
            .filter_map(|&c| {
                let within = within();
                let set = robot.feasible_set_within(&ik, c, within).set;
                robot
                    .best_solution_within(&ik, &set, within)
                    .map(|(psi, _, q)| solution(robot, pose, c, psi, q))
            })
            .collect(),
    };
    let reason = solutions.is_empty().then(|| {
        let why: NoSolution = robot.no_solution_reason_within(&ik, configs, within());
        ReasonDto::from_no_solution(&why)
    });
    IkResponse {
        solutions,
        reason,
        warnings,
    }
}

/// The answer to one query; its errors' pointers are relative to the query (the caller puts
/// them under the query's place in its request, on the error path only).
fn answer(
    robot: &Robot,
    item: &IkItem,
    constraints: &ElbowConstraints,
) -> Result<IkResponse, ApiError> {
    let checked = item.pose.to_pose("/pose")?;
    let psi = item
        .arm_angle
        .map(|a| check_arm_angle(a, "/arm_angle"))
        .transpose()?;
    let configs = configurations(&item.configuration, "/configuration")?;
    let query = match (psi, item.seed) {
        (Some(_), Some(_)) => {
            return Err(ApiError::invalid(
                "/seed",
                "give `arm_angle` or `seed`, not both",
            ));
        }
        (Some(_), None) if !constraints.is_empty() => {
            return Err(ApiError::invalid(
                "/elbow_constraints",
                "apply without `arm_angle` (they choose it): give one or the other",
            ));
        }
        (Some(psi), None) => At::ArmAngle(psi),
        (None, Some(seed)) => At::Seed(checked_seed(seed)?),
        (None, None) => At::Best,
    };
    Ok(solve(
        robot,
        &checked.pose,
        query,
        &configs,
        checked.warning,
        constraints,
    ))
}

/// A seed whose joints are within [-MAX_SEED, MAX_SEED] (every joint limit is).
fn checked_seed(seed: Joints) -> Result<Joints, ApiError> {
    for (j, q) in seed.iter().enumerate() {
        if q.abs() > MAX_SEED {
            return Err(ApiError::invalid(
                format!("/seed/{j}"),
                format!(
                    "must be within [-2 pi, 2 pi] = [-{MAX_SEED}, {MAX_SEED}] rad (every joint \
                     limit is), got {q:?}: a seed is the robot's joints in radians"
                ),
            ));
        }
    }
    Ok(seed)
}

/// Inverse kinematics of one pose.
#[utoipa::path(post, path = "/v1/ik", tag = "kinematics", request_body(content = IkRequest, example = super::examples::ik),
    responses(
        (status = 200, description = "Solutions, or none with a reason (out_of_reach, elbow_limit, joint_limits)", body = IkResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn ik(ApiJson(req): ApiJson<IkRequest>) -> Result<Written<IkResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let world = to_constraints(&req.elbow_constraints, "/elbow_constraints")?;
    let constraints = robot.constraints_in_base(&world);
    let item = IkItem {
        pose: req.pose,
        arm_angle: req.arm_angle,
        seed: req.seed,
        configuration: req.configuration,
    };
    answer(&robot, &item, &constraints).map(Written)
}

/// Inverse kinematics of up to 10000 poses; an invalid item fails the whole request.
#[utoipa::path(post, path = "/v1/ik/batch", tag = "kinematics", request_body(content = IkBatchRequest, example = super::examples::ik_batch),
    responses(
        (status = 200, description = "One response per item", body = IkBatchResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request; the pointer names the item", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn ik_batch(
    ApiJson(req): ApiJson<IkBatchRequest>,
) -> Result<Written<IkBatchResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let none = ElbowConstraints::none();
    let results = batch(&req.items, |i, item| {
        answer(&robot, item, &none).map_err(|e| e.under(&format!("/items/{i}")))
    })?;
    Ok(Written(IkBatchResponse { results }))
}

/// The inverse-kinematics routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/ik", post(ik))
        .route("/v1/ik/batch", post(ik_batch))
}
