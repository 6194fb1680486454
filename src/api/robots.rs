//! `GET /healthz`, `GET /v1/robots` and `GET /v1/robots/{name}`.

use axum::Router;
use axum::extract::Path;
use axum::routing::get;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::ApiJson;
use super::AppState;
use super::error::{ApiError, Problem};
use super::robot::RobotOut;
use crate::kinematics::{MODELS, model};

/// Liveness.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// Always `ok`.
    #[schema(example = "ok")]
    pub status: String,
    /// The server's version.
    pub version: String,
}

/// The known robot models.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RobotList {
    /// Every model.
    pub robots: Vec<RobotOut>,
}

/// Liveness check.
#[utoipa::path(get, path = "/healthz", tag = "service",
    responses((status = 200, description = "The server is up", body = Health)))]
pub async fn healthz() -> ApiJson<Health> {
    ApiJson(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
    })
}

/// The robot models usable as `robot.model`.
#[utoipa::path(get, path = "/v1/robots", tag = "robots",
    responses((status = 200, description = "All models", body = RobotList)))]
pub async fn list() -> ApiJson<RobotList> {
    ApiJson(RobotList {
        robots: MODELS.iter().map(RobotOut::from).collect(),
    })
}

/// One robot model.
#[utoipa::path(get, path = "/v1/robots/{name}", tag = "robots",
    params(("name" = String, Path, description = "Model name, e.g. `lwa`")),
    responses(
        (status = 200, description = "The model", body = RobotOut),
        (status = 404, description = "No such model", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn one(Path(name): Path<String>) -> Result<ApiJson<RobotOut>, ApiError> {
    model(&name)
        .map(|r| ApiJson(RobotOut::from(r)))
        .ok_or_else(|| ApiError::NotFound(format!("no robot model named {name:?}")))
}

/// The robot model routes.
pub fn v1_router() -> Router<AppState> {
    Router::new()
        .route("/v1/robots", get(list))
        .route("/v1/robots/{name}", get(one))
}

/// The liveness route (a probe's, answered whatever its `Accept` header says).
pub fn service_router() -> Router<AppState> {
    Router::new().route("/healthz", get(healthz))
}
