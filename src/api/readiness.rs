//! `GET /readyz`: whether the server takes work. It answers 200 while serving and 503 from the
//! moment shutdown begins, while the server still serves for `--drain`, so that a load
//! balancer stops sending it work before it stops accepting. `/healthz` is liveness: it stays
//! 200 for as long as the server answers at all.

use axum::Json;
use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing::get;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::state::Phase;

/// Readiness.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct Readiness {
    /// `ready`, or `draining` once shutdown has begun.
    #[schema(example = "ready")]
    pub status: ReadinessStatus,
}

/// Whether the server takes work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReadinessStatus {
    /// Taking work.
    Ready,
    /// Shutting down: send work elsewhere.
    Draining,
}

/// Readiness check.
#[utoipa::path(get, path = "/readyz", tag = "service",
    responses(
        (status = 200, description = "The server takes work", body = Readiness),
        (status = 503, description = "Shutdown has begun (SIGTERM): the server finishes what it has and should get no more", body = Readiness),
    ))]
pub async fn readyz(State(state): State<AppState>) -> (StatusCode, Json<Readiness>) {
    if state.phase() == Phase::Serving {
        (
            StatusCode::OK,
            Json(Readiness {
                status: ReadinessStatus::Ready,
            }),
        )
    } else {
        (
            StatusCode::SERVICE_UNAVAILABLE,
            Json(Readiness {
                status: ReadinessStatus::Draining,
            }),
        )
    }
}

/// The readiness route.
pub fn router() -> Router<AppState> {
    Router::new().route("/readyz", get(readyz))
}
