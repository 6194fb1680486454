//! The server: the routes with their middleware, and serving them on a listener with a
//! drain and a graceful shutdown.

use std::any::Any;
use std::future::Future;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::Router;
use axum::error_handling::HandleErrorLayer;
use axum::extract::DefaultBodyLimit;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::time::Instant;
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::{BoxError, ServiceBuilder};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};

use super::error::ApiError;
use super::metrics::ShedReason;
use super::state::{AppState, Phase};
use super::write_timeout::WriteTimeout;
use super::{
    BODY_LIMIT, access, arm_angle, fk, ik, metrics, negotiation, openapi, readiness, robots,
    sequence, stream, trajectories, urdf, web, workspace,
};

/// The whole application: what `main` serves and the tests call. With
/// [`Settings::metrics_apart`](super::Settings) `/metrics` is not among its routes: it is on
/// the [`admin`] listener.
pub fn app(state: AppState) -> Router {
    let public = if state.settings().metrics_apart {
        api_routes()
    } else {
        routes()
    };
    layered(public, state)
}

/// What the metrics port (`--metrics-addr`) serves: `/metrics`, `/healthz` and `/readyz`,
/// logged and counted like every request but outside the public port's concurrency limit and
/// timeout, so that a probe or a scrape of an overloaded server is still answered.
pub fn admin(state: AppState) -> Router {
    let metrics = state.metrics().clone();
    Router::new()
        .merge(metrics::router())
        .route("/healthz", axum::routing::get(robots::healthz))
        .merge(readiness::router())
        .fallback(|| async { ApiError::NotFound("no such path on the metrics port".into()) })
        .layer(axum::middleware::from_fn_with_state(
            metrics,
            access::observe,
        ))
        .with_state(state)
}

/// Every route, without the middleware.
pub fn routes() -> Router<AppState> {
    api_routes().merge(metrics::router())
}

/// Every route but `/metrics`.
fn api_routes() -> Router<AppState> {
    // The plan endpoints answer JSON or CSV (their `format` is decided with the body:
    // negotiation::plan_shape).
    let plans = Router::new()
        .merge(trajectories::router())
        .merge(sequence::router())
        .layer(axum::middleware::from_fn(negotiation::json_or_csv));
    let json_only = Router::new()
        .merge(robots::v1_router())
        .merge(urdf::router())
        .merge(fk::router())
        .merge(ik::router())
        .merge(arm_angle::router())
        .merge(workspace::router())
        .layer(axum::middleware::from_fn(negotiation::json_only));
    Router::new()
        .merge(robots::service_router())
        .merge(readiness::router())
        .merge(json_only)
        .merge(plans)
        .merge(stream::router())
        .merge(web::router())
        .merge(openapi::router())
        .fallback(|| async { ApiError::NotFound("no such path".into()) })
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed })
}

/// `routes` with the middleware, outermost first: request ids (`x-request-id`, generated
/// unless the client sent one, and echoed), the request log and metrics (taken at the last
/// byte), panics as a 500 problem without their text, load shedding at the concurrency limit
/// (503 with `Retry-After`), the request timeout (503), and the 4 MiB body limit (413, whether
/// or not the body declares its length).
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
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(axum::middleware::from_fn_with_state(
                    metrics.clone(),
                    access::observe,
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

/// The answer to a load-shedding or timeout error of the tower layers.
fn tower_error(metrics: &metrics::Metrics, timeout: Duration, err: BoxError) -> Response {
    if err.is::<tower::load_shed::error::Overloaded>() {
        metrics.count_shed(ShedReason::Concurrency);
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

/// Serve `app(state)` on an already-bound listener until `shutdown` completes, then drain and
/// stop (see [`serve_router`]).
pub async fn serve(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let app = app(state.clone());
    serve_router(listener, state, app, shutdown).await
}

/// After the grace, how long cut WebSocket sessions get to send their `error` and close frame
/// before the server returns.
const CUT_WAIT: Duration = Duration::from_secs(1);

/// [`serve`] for another router built on `state` (with [`layered`]), e.g. one with extra routes.
///
/// When `shutdown` completes the server drains: `/readyz` answers 503 and everything is served
/// for `drain`; then it stops accepting, lets requests in flight and WebSocket plans already
/// started finish within `shutdown_grace` (each WebSocket closes with 1001 once its plan is
/// done), cuts what is left (a WebSocket plan gets an `error` before the close), and returns.
/// Connections that do not send a whole request head within the header timeout are closed
/// (hyper's HTTP/1 server with a timer; `axum::serve` sets none), and so are those whose
/// client takes no byte of its answer for the write timeout.
pub async fn serve_router(
    listener: TcpListener,
    state: AppState,
    app: Router,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let settings = state.settings().clone();
    let (closing_tx, closing_rx) = watch::channel(false);
    let (open_tx, open_rx) = watch::channel(());
    let mut shutdown = std::pin::pin!(shutdown);
    let mut drain_until: Option<Instant> = None;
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
            () = &mut shutdown, if drain_until.is_none() => {
                state.enter(Phase::Draining);
                tracing::info!(
                    drain_s = settings.drain.as_secs_f64(),
                    "shutdown begun: /readyz answers 503; serving on for the drain"
                );
                drain_until = Some(Instant::now() + settings.drain);
                continue;
            }
            () = tokio::time::sleep_until(drain_until.unwrap_or_else(Instant::now)),
                if drain_until.is_some() => break,
        };
        let _ = stream.set_nodelay(true);
        let (io, watch) = WriteTimeout::new(stream, settings.write_timeout);
        let service = TowerToHyperService::new(app.clone());
        let mut builder = hyper::server::conn::http1::Builder::new();
        builder
            .timer(TokioTimer::new())
            .header_read_timeout(settings.header_timeout);
        let mut closing = closing_rx.clone();
        let open = open_rx.clone();
        tokio::spawn(async move {
            let _open = open;
            let conn = builder
                .serve_connection(TokioIo::new(io), service)
                .with_upgrades();
            let mut conn = std::pin::pin!(conn);
            let result = tokio::select! {
                result = conn.as_mut() => Some(result),
                _ = closing.wait_for(|c| *c) => None,
            };
            let result = match result {
                Some(result) => result,
                None => {
                    conn.as_mut().graceful_shutdown();
                    conn.await
                }
            };
            // Served, or upgraded: a WebSocket bounds its writes itself, with a close frame.
            watch.enabled.store(false, Ordering::Relaxed);
            if watch.fired.load(Ordering::Relaxed) {
                tracing::info!(
                    write_timeout_s = settings.write_timeout.as_secs_f64(),
                    "closed a connection whose client took no byte of its answer for the write timeout"
                );
            } else if let Err(e) = result {
                tracing::debug!(error = %e, "connection ended with an error");
            }
        });
    }
    drop(listener);
    state.enter(Phase::Closing);
    tracing::info!(
        grace_s = settings.shutdown_grace.as_secs_f64(),
        "stopped accepting: finishing requests in flight and WebSocket plans already started"
    );
    closing_tx.send_replace(true);
    drop(open_rx);
    let deadline = Instant::now() + settings.shutdown_grace;
    let connections_closed = tokio::time::timeout_at(deadline, open_tx.closed())
        .await
        .is_ok();
    // Upgraded connections are not the server's to wait for: give the sessions the rest.
    while state.open_sessions() > 0 && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let sessions = state.open_sessions();
    if !connections_closed || sessions > 0 {
        tracing::warn!(
            sessions,
            "shutdown grace over: cutting what is still running"
        );
        state.enter(Phase::Cut);
        let cut = Instant::now() + CUT_WAIT;
        while state.open_sessions() > 0 && Instant::now() < cut {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    tracing::info!("stopped");
    Ok(())
}
