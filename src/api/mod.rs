//! The HTTP layer: routes, request and response types, problem+json errors and the OpenAPI
//! document. Handlers convert JSON to kinematics types and back; the maths lives in
//! [`crate::kinematics`].
//!
//! - `dto`: shared request/response types (poses, configurations, robots).
//! - `error`: [`ApiError`], problem+json, and the [`ApiJson`] extractor.
//! - `fk`, `ik`, `arm_angle`, `workspace`, `robots`, `trajectories`: one endpoint group each,
//!   with its `router()`; `stream`: the trajectory WebSocket; `web`: the dashboard's files.
//! - `openapi`: the generated document.

use std::any::Any;
use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::response::{IntoResponse, Response};
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, watch};
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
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
    shutdown: Arc<watch::Sender<bool>>,
    sessions: Arc<AtomicUsize>,
}

impl AppState {
    /// A state allowing `blocking_limit` CPU-heavy jobs at once.
    pub fn new(blocking_limit: usize) -> Self {
        AppState {
            blocking: Arc::new(Semaphore::new(blocking_limit.max(1))),
            stream: stream::StreamSettings::default(),
            shutdown: Arc::new(watch::channel(false).0),
            sessions: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// Tell every WebSocket session that the server is going away (they close with 1001).
    pub fn begin_shutdown(&self) {
        self.shutdown.send_replace(true);
    }

    /// A receiver that changes when shutdown begins.
    pub fn shutdown_signal(&self) -> watch::Receiver<bool> {
        self.shutdown.subscribe()
    }

    /// Count a WebSocket session for as long as the guard lives.
    pub fn session(&self) -> SessionGuard {
        self.sessions.fetch_add(1, Ordering::SeqCst);
        SessionGuard(self.sessions.clone())
    }

    /// WebSocket sessions open now.
    pub fn open_sessions(&self) -> usize {
        self.sessions.load(Ordering::SeqCst)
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

/// Counts one open WebSocket session.
#[derive(Debug)]
pub struct SessionGuard(Arc<AtomicUsize>);

impl Drop for SessionGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The whole application: what `main` serves and the tests call.
pub fn app(state: AppState) -> Router {
    layered(routes(), state)
}

/// Every route, without the middleware.
pub fn routes() -> Router<AppState> {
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
}

/// `routes` with the middleware: body limit, request ids (`x-request-id`, generated unless the
/// client sent one, and echoed), tracing, and panics turned into a 500 problem without their text.
pub fn layered(routes: Router<AppState>, state: AppState) -> Router {
    routes
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(
            ServiceBuilder::new()
                .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
                .layer(TraceLayer::new_for_http())
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(CatchPanicLayer::custom(panic_response)),
        )
        .with_state(state)
}

fn panic_response(panic: Box<dyn Any + Send + 'static>) -> Response {
    let detail = panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a handler panicked".into());
    ApiError::Internal(format!("panic: {detail}")).into_response()
}

/// How long open WebSocket sessions get, after shutdown begins, to send their close frames.
const SESSION_GRACE: Duration = Duration::from_secs(5);

/// Serve `app(state)` on an already-bound listener until `shutdown` completes: then stop
/// accepting, let requests in flight finish, close WebSockets with 1001, and return.
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let notify = state.clone();
    let graceful = async move {
        shutdown.await;
        notify.begin_shutdown();
    };
    axum::serve(listener, app(state.clone()))
        .with_graceful_shutdown(graceful)
        .await?;
    // Upgraded connections are not the server's to wait for: give the sessions their grace.
    let deadline = tokio::time::Instant::now() + SESSION_GRACE;
    while state.open_sessions() > 0 && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    Ok(())
}
