//! `POST /v1/workspace`: the Monte Carlo workspace, computed off the async executor.

use axum::Router;
use axum::extract::State;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::error::{ApiError, ApiJson, Problem};
use super::pose::vec3;
use super::robot::RobotDto;
use crate::kinematics;

/// Largest `samples`.
pub const MAX_SAMPLES: usize = 1_000_000;
/// Largest `seed`: 2^53 - 1, the largest integer every JSON client holds exactly.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// Largest `return_points`.
pub const MAX_RETURN_POINTS: usize = 50_000;

/// A workspace request.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceRequest {
    /// Joint vectors to draw, 1..1000000 (default 50000).
    #[schema(minimum = 1, maximum = 1000000)]
    #[serde(default, deserialize_with = "super::integers::optional")]
    pub samples: Option<usize>,
    /// Seed of the generator, 0..2^53-1 (default 0; exact in any JSON client); the same seed
    /// gives the same answer.
    #[schema(minimum = 0, maximum = 9007199254740991_u64)]
    #[serde(default, deserialize_with = "super::integers::optional")]
    pub seed: Option<u64>,
    /// How many TCP points to return, 0..50000 (default 2000; at most `samples`).
    #[schema(minimum = 0, maximum = 50000)]
    #[serde(default, deserialize_with = "super::integers::optional")]
    pub return_points: Option<usize>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
}

/// Bounds of the sampled TCP positions (world frame).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct BoundsDto {
    /// [min, max] of x (m).
    pub x: [f64; 2],
    /// [min, max] of y (m).
    pub y: [f64; 2],
    /// [min, max] of z (m).
    pub z: [f64; 2],
}

/// The sampled workspace.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct WorkspaceResponse {
    /// Joint vectors drawn.
    pub samples: usize,
    /// The seed used.
    pub seed: u64,
    /// TCP position bounds.
    pub bounds: BoundsDto,
    /// Largest TCP distance from the shoulder (m).
    pub max_reach: f64,
    /// The first `return_points` TCP positions (world frame).
    pub points: Vec<[f64; 3]>,
}

/// Sample the workspace (section 5.2).
#[utoipa::path(post, path = "/v1/workspace", tag = "workspace", request_body(content = WorkspaceRequest, example = super::examples::workspace),
    responses(
        (status = 200, description = "Bounds, reach and sample points", body = WorkspaceResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn workspace(
    State(state): State<AppState>,
    ApiJson(req): ApiJson<WorkspaceRequest>,
) -> Result<ApiJson<WorkspaceResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let samples = req.samples.unwrap_or(50_000);
    if !(1..=MAX_SAMPLES).contains(&samples) {
        return Err(ApiError::invalid(
            "/samples",
            format!("must be within [1, {MAX_SAMPLES}], got {samples}"),
        ));
    }
    let return_points = req.return_points.unwrap_or(2000);
    if return_points > MAX_RETURN_POINTS {
        return Err(ApiError::invalid(
            "/return_points",
            format!("must be within [0, {MAX_RETURN_POINTS}], got {return_points}"),
        ));
    }
    let seed = req.seed.unwrap_or(0);
    if seed > MAX_SEED {
        return Err(ApiError::invalid(
            "/seed",
            format!("must be within [0, 2^53 - 1 = {MAX_SEED}], got {seed}"),
        ));
    }
    let w = state
        .blocking(move |cancel| {
            kinematics::workspace_until(&robot, samples, seed, return_points, cancel)
        })
        .await?
        .map_err(|e| ApiError::from(e).under("/samples"))?
        // Only a dropped request sets the flag, and then nobody reads this.
        .ok_or_else(|| ApiError::Internal("workspace sampling cancelled".into()))?;
    Ok(ApiJson(WorkspaceResponse {
        samples: w.samples,
        seed: w.seed,
        bounds: BoundsDto {
            x: [w.min.x, w.max.x],
            y: [w.min.y, w.max.y],
            z: [w.min.z, w.max.z],
        },
        max_reach: w.max_reach,
        points: w.points.iter().map(vec3).collect(),
    }))
}

/// The workspace route.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/workspace", post(workspace))
}
