//! The HTTP layer: routes, request and response types, problem+json errors and the OpenAPI
//! document. Handlers convert JSON to kinematics types and back; the maths lives in
//! [`crate::kinematics`].
//!
//! - `dto`: shared request/response types (poses, configurations, robots).
//! - `error`: [`ApiError`], problem+json, and the [`ApiJson`] extractor.
//! - `fk`, `ik`, `arm_angle`, `workspace`, `robots`, `trajectories`: one endpoint group each,
//!   with its `router()`; `stream`: the trajectory WebSocket; `web`: the dashboard's files.
//! - `openapi`: the generated document.

use std::future::Future;
use std::sync::Arc;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tower_http::trace::TraceLayer;

pub mod arm_angle;
pub mod dto;
pub mod error;
pub mod fk;
pub mod ik;
pub mod openapi;
pub mod robots;
pub mod stream;
pub mod trajectories;
pub mod web;
pub mod workspace;

pub use error::{ApiError, ApiJson, FieldError, Problem};

/// Largest request body (bytes): 4 MiB.
pub const BODY_LIMIT: usize = 4 * 1024 * 1024;
/// Largest number of items in a batch request.
pub const MAX_BATCH: usize = 10_000;

/// What the handlers share: only bounds on work, since the service is stateless.
#[derive(Debug, Clone)]
pub struct AppState {
    blocking: Arc<Semaphore>,
    stream: stream::StreamSettings,
}

impl AppState {
    /// A state allowing `blocking_limit` CPU-heavy jobs at once.
    pub fn new(blocking_limit: usize) -> Self {
        AppState {
            blocking: Arc::new(Semaphore::new(blocking_limit.max(1))),
            stream: stream::StreamSettings::default(),
        }
    }

    /// This state with other WebSocket timings.
    pub fn with_stream_settings(mut self, settings: stream::StreamSettings) -> Self {
        self.stream = settings;
        self
    }

    /// The WebSocket timings.
    pub fn stream_settings(&self) -> stream::StreamSettings {
        self.stream
    }

    /// Run CPU-heavy `work` on the blocking pool, at most `blocking_limit` at a time.
    pub async fn blocking<T: Send + 'static>(
        &self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let _permit = self
            .blocking
            .clone()
            .acquire_owned()
            .await
            .map_err(|e| ApiError::Internal(format!("blocking pool closed: {e}")))?;
        tokio::task::spawn_blocking(work)
            .await
            .map_err(|e| ApiError::Internal(format!("blocking task failed: {e}")))
    }
}

impl Default for AppState {
    fn default() -> Self {
        AppState::new(std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

/// The whole application: what `main` serves and the tests call.
pub fn app(state: AppState) -> Router {
    Router::new()
        .merge(robots::router())
        .merge(fk::router())
        .merge(ik::router())
        .merge(arm_angle::router())
        .merge(workspace::router())
        .merge(trajectories::router())
        .merge(stream::router())
        .merge(web::router())
        .merge(openapi::router())
        .fallback(|| async { ApiError::NotFound("no such path".into()) })
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

/// Serve `app(state)` on an already-bound listener until `shutdown` completes.
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    axum::serve(listener, app(state))
        .with_graceful_shutdown(shutdown)
        .await
}
