//! The HTTP layer: routes, request and response types, problem+json errors and the OpenAPI
//! document. Handlers convert JSON to kinematics types and back; the maths lives in
//! [`crate::kinematics`].
//!
//! - `dto`: shared request/response types (poses, configurations, robots).
//! - `error`: [`ApiError`], problem+json, and the [`ApiJson`] extractor.
//! - `fk`, `ik`, `arm_angle`, `workspace`, `robots`, `trajectories`: one endpoint group each,
//!   with its `router()`; `stream`: the trajectory WebSocket; `web`: the dashboard's files.
//! - `integers`: integer fields that accept `3.0` as JSON Schema does.
//! - `metrics`: `/metrics` and the middleware that counts requests.
//! - `openapi`: the generated document.

use std::any::Any;
use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use axum::Router;
use axum::error_handling::HandleErrorLayer;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::{Semaphore, watch};
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::{BoxError, ServiceBuilder};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};

pub mod arm_angle;
pub mod dto;
pub mod error;
pub mod fk;
pub mod ik;
pub mod integers;
pub mod metrics;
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

/// How the server bounds its work: the operator's settings (see `swivel serve --help`).
#[derive(Debug, Clone)]
pub struct Settings {
    /// A request not answered within this long gets 503; its CPU work is cancelled.
    pub request_timeout: Duration,
    /// A connection that has not sent a whole request head within this long is closed.
    pub header_timeout: Duration,
    /// Requests in flight at once; more are refused with 503 and `Retry-After`.
    pub concurrency_limit: usize,
    /// CPU-heavy jobs (workspace sampling, trajectory planning) at once.
    pub blocking_limit: usize,
    /// Jobs that may wait for a blocking slot; more are refused with 503.
    pub blocking_queue: usize,
    /// After shutdown begins, how long requests in flight and WebSockets get to finish.
    pub shutdown_grace: Duration,
    /// WebSocket sessions open at once; more are refused with 503 before the upgrade.
    pub max_sessions: usize,
    /// Origins (`scheme://host[:port]`) allowed to open the WebSocket besides the server's own;
    /// `*` allows any.
    pub allowed_origins: Vec<String>,
    /// WebSocket keep-alive and flow control.
    pub stream: stream::StreamSettings,
}

impl Settings {
    /// The default `blocking_queue` for a blocking limit: 8 waiting per slot.
    pub fn queue_for(blocking_limit: usize) -> usize {
        8 * blocking_limit.max(1)
    }
}

impl Default for Settings {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Settings {
            request_timeout: Duration::from_secs(30),
            header_timeout: Duration::from_secs(10),
            concurrency_limit: 256,
            blocking_limit: cores,
            blocking_queue: Settings::queue_for(cores),
            shutdown_grace: Duration::from_secs(30),
            max_sessions: 1024,
            allowed_origins: Vec::new(),
            stream: stream::StreamSettings::default(),
        }
    }
}

/// What the handlers share: the settings and bounds on work, since the service is stateless.
#[derive(Debug, Clone)]
pub struct AppState {
    settings: Arc<Settings>,
    blocking: Arc<Semaphore>,
    waiting: Arc<AtomicUsize>,
    sessions: Arc<AtomicUsize>,
    shutdown: Arc<watch::Sender<bool>>,
    metrics: Arc<metrics::Metrics>,
}

impl AppState {
    /// A state with the default settings but `blocking_limit` CPU-heavy jobs at once.
    pub fn new(blocking_limit: usize) -> Self {
        AppState::with_settings(Settings {
            blocking_limit,
            blocking_queue: Settings::queue_for(blocking_limit),
            ..Settings::default()
        })
    }

    /// A state with these settings.
    pub fn with_settings(settings: Settings) -> Self {
        let settings = Settings {
            blocking_limit: settings.blocking_limit.max(1),
            concurrency_limit: settings.concurrency_limit.max(1),
            ..settings
        };
        AppState {
            blocking: Arc::new(Semaphore::new(settings.blocking_limit)),
            waiting: Arc::new(AtomicUsize::new(0)),
            sessions: Arc::new(AtomicUsize::new(0)),
            settings: Arc::new(settings),
            shutdown: Arc::new(watch::channel(false).0),
            metrics: Arc::new(metrics::Metrics::default()),
        }
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The service's metrics.
    pub fn metrics(&self) -> &Arc<metrics::Metrics> {
        &self.metrics
    }

    /// Tell every WebSocket session that the server is going away (they close with 1001).
    pub fn begin_shutdown(&self) {
        self.shutdown.send_replace(true);
    }

    /// A receiver that changes when shutdown begins.
    pub fn shutdown_signal(&self) -> watch::Receiver<bool> {
        self.shutdown.subscribe()
    }

    /// Count a WebSocket session for as long as the guard lives, or refuse it (503) when
    /// `max_sessions` are open.
    pub fn session(&self) -> Result<SessionGuard, ApiError> {
        let max = self.settings.max_sessions;
        let Some(slot) = CountGuard::enter(&self.sessions, max) else {
            self.metrics.count_shed();
            return Err(ApiError::Overloaded {
                detail: format!("{max} WebSocket sessions are open, the most this server takes"),
            });
        };
        Ok(SessionGuard {
            _slot: slot,
            _gauge: self.metrics.session(),
        })
    }

    /// WebSocket sessions open now.
    pub fn open_sessions(&self) -> usize {
        self.sessions.load(Ordering::SeqCst)
    }

    /// This state with other WebSocket timings.
    pub fn with_stream_settings(self, stream: stream::StreamSettings) -> Self {
        AppState::with_settings(Settings {
            stream,
            ..(*self.settings).clone()
        })
    }

    /// The WebSocket timings.
    pub fn stream_settings(&self) -> stream::StreamSettings {
        self.settings.stream
    }

    /// Run CPU-heavy `work` on the blocking pool, at most `blocking_limit` at a time, with at
    /// most `blocking_queue` waiting (beyond that: 503). `work` gets a flag that is set when
    /// the caller goes away (client gone, request timed out); it should stop early then.
    pub async fn blocking<T: Send + 'static>(
        &self,
        work: impl FnOnce(&AtomicBool) -> T + Send + 'static,
    ) -> Result<T, ApiError> {
        let permit = match self.blocking.clone().try_acquire_owned() {
            Ok(permit) => permit,
            Err(_) => {
                let Some(_waiting) = CountGuard::enter(&self.waiting, self.settings.blocking_queue)
                else {
                    self.metrics.count_shed();
                    return Err(ApiError::Overloaded {
                        detail: format!(
                            "all {} slots for CPU-heavy work are busy and {} requests are waiting",
                            self.settings.blocking_limit, self.settings.blocking_queue
                        ),
                    });
                };
                self.blocking
                    .clone()
                    .acquire_owned()
                    .await
                    .map_err(|e| ApiError::Internal(format!("blocking pool closed: {e}")))?
            }
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let _cancel_on_drop = CancelOnDrop(cancel.clone());
        let metrics = self.metrics.clone();
        tokio::task::spawn_blocking(move || {
            // The slot is the job's until it stops, even if its caller has gone.
            let _permit = permit;
            let _running = metrics.blocking_job();
            let out = work(&cancel);
            if cancel.load(Ordering::Relaxed) {
                metrics.count_cancelled();
            }
            out
        })
        .await
        .map_err(|e| ApiError::Internal(format!("blocking task failed: {e}")))
    }
}

impl Default for AppState {
    fn default() -> Self {
        AppState::with_settings(Settings::default())
    }
}

/// Sets its flag when dropped: a handler future dropped by a timeout or a client that left
/// cancels the blocking work it started.
#[derive(Debug)]
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// One open WebSocket session, counted for the limit and in the metrics while it lives.
#[derive(Debug)]
pub struct SessionGuard {
    _slot: CountGuard,
    _gauge: metrics::GaugeGuard,
}

/// One of at most `limit` holders of a count (waiters, sessions).
#[derive(Debug)]
struct CountGuard(Arc<AtomicUsize>);

impl CountGuard {
    fn enter(count: &Arc<AtomicUsize>, limit: usize) -> Option<Self> {
        count
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                (n < limit).then_some(n + 1)
            })
            .ok()
            .map(|_| CountGuard(count.clone()))
    }
}

impl Drop for CountGuard {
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
        .merge(metrics::router())
        .merge(openapi::router())
        .fallback(|| async { ApiError::NotFound("no such path".into()) })
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
}

/// `routes` with the middleware, outermost first: request ids (`x-request-id`, generated
/// unless the client sent one, and echoed), tracing, metrics, panics as a 500 problem without
/// their text, load shedding at the concurrency limit (503 with `Retry-After`), the request
/// timeout (503), and the 4 MiB body limit (413, whether or not the body declares its length).
pub fn layered(routes: Router<AppState>, state: AppState) -> Router {
    let timeout = state.settings().request_timeout;
    let concurrency_limit = state.settings().concurrency_limit;
    let metrics = state.metrics().clone();
    let on_error = {
        let metrics = metrics.clone();
        move |err: BoxError| {
            let metrics = metrics.clone();
            async move { tower_error(&metrics, timeout, err) }
        }
    };
    routes
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(
            ServiceBuilder::new()
                .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
                .layer(
                    TraceLayer::new_for_http()
                        .make_span_with(request_span)
                        .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
                )
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(axum::middleware::map_response(log_server_error))
                .layer(axum::middleware::from_fn_with_state(
                    metrics.clone(),
                    metrics::record,
                ))
                .layer(CatchPanicLayer::custom(panic_response))
                .layer(HandleErrorLayer::new(on_error))
                .layer(LoadShedLayer::new())
                .layer(GlobalConcurrencyLimitLayer::new(concurrency_limit))
                .layer(tower::timeout::TimeoutLayer::new(timeout))
                .layer(axum::middleware::map_response(body_limit_problem))
                .layer(RequestBodyLimitLayer::new(BODY_LIMIT)),
        )
        .with_state(state)
}

fn request_span(req: &Request) -> tracing::Span {
    let id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("-");
    tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
}

/// The answer to a load-shedding or timeout error of the tower layers.
fn tower_error(metrics: &metrics::Metrics, timeout: Duration, err: BoxError) -> Response {
    if err.is::<tower::load_shed::error::Overloaded>() {
        metrics.count_shed();
        ApiError::Overloaded {
            detail: "too many requests in flight".into(),
        }
        .into_response()
    } else if err.is::<tower::timeout::error::Elapsed>() {
        metrics.count_timeout();
        ApiError::Timeout(timeout.as_secs_f64()).into_response()
    } else {
        ApiError::Internal(format!("middleware: {err}")).into_response()
    }
}

/// Every 5xx answer is logged once, here, in the request's span: a 500 with the detail its
/// error carried (which the client is not told), a 503 as a warning.
async fn log_server_error<B>(response: axum::http::Response<B>) -> axum::http::Response<B> {
    let status = response.status();
    if status.is_server_error() {
        match response.extensions().get::<error::InternalDetail>() {
            Some(error::InternalDetail(detail)) => {
                tracing::error!(status = status.as_u16(), %detail, "internal error")
            }
            None => tracing::warn!(status = status.as_u16(), "server error"),
        }
    }
    response
}

/// `RequestBodyLimitLayer` refuses a declared length over the limit with a plain-text 413; say
/// it as a problem like every other error.
async fn body_limit_problem<B>(response: axum::http::Response<B>) -> Response
where
    B: axum::body::HttpBody<Data = axum::body::Bytes> + Send + 'static,
    B::Error: Into<BoxError>,
{
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if response.status() == StatusCode::PAYLOAD_TOO_LARGE && !is_problem {
        ApiError::PayloadTooLarge.into_response()
    } else {
        response.map(axum::body::Body::new)
    }
}

fn panic_response(panic: Box<dyn Any + Send + 'static>) -> Response {
    let detail = panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a handler panicked".into());
    ApiError::Internal(format!("panic: {detail}")).into_response()
}

/// Serve `app(state)` on an already-bound listener until `shutdown` completes: then stop
/// accepting, let requests in flight finish, close WebSockets with 1001, and return, all
/// within the shutdown grace. Connections that do not send a whole request head within the
/// header timeout are closed (hyper's HTTP/1 server with a timer; `axum::serve` sets none).
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let app = app(state.clone());
    serve_router(listener, state, app, shutdown).await
}

/// [`serve`] for another router built on `state` (with [`layered`]), e.g. one with extra routes.
pub async fn serve_router(
    listener: TcpListener,
    state: AppState,
    app: Router,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let header_timeout = state.settings().header_timeout;
    let shutdown_grace = state.settings().shutdown_grace;
    let (closing_tx, closing_rx) = watch::channel(false);
    let (open_tx, open_rx) = watch::channel(());
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of file descriptors and the like: wait, do not die.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(app.clone());
        let mut builder = hyper::server::conn::http1::Builder::new();
        builder
            .timer(TokioTimer::new())
            .header_read_timeout(header_timeout);
        let mut closing = closing_rx.clone();
        let open = open_rx.clone();
        tokio::spawn(async move {
            let _open = open;
            let conn = builder
                .serve_connection(TokioIo::new(stream), service)
                .with_upgrades();
            let mut conn = std::pin::pin!(conn);
            tokio::select! {
                result = conn.as_mut() => {
                    if let Err(e) = result {
                        tracing::debug!(error = %e, "connection ended with an error");
                    }
                    return;
                }
                _ = closing.wait_for(|c| *c) => conn.as_mut().graceful_shutdown(),
            }
            if let Err(e) = conn.await {
                tracing::debug!(error = %e, "connection ended with an error");
            }
        });
    }
    drop(listener);
    tracing::info!("shutting down: no new connections; finishing requests in flight");
    state.begin_shutdown();
    closing_tx.send_replace(true);
    drop(open_rx);
    let deadline = tokio::time::Instant::now() + shutdown_grace;
    if tokio::time::timeout_at(deadline, open_tx.closed())
        .await
        .is_err()
    {
        tracing::warn!("shutdown grace over with connections still open");
    }
    // Upgraded connections are not the server's to wait for: give the sessions the rest.
    while state.open_sessions() > 0 && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    Ok(())
}
