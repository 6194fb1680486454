//! The server: the routes with their middleware, and serving them on a listener with a
//! graceful shutdown.

use std::any::Any;
use std::future::Future;
use std::time::Duration;

use axum::Router;
use axum::error_handling::HandleErrorLayer;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tower::limit::GlobalConcurrencyLimitLayer;
use tower::load_shed::LoadShedLayer;
use tower::{BoxError, ServiceBuilder};
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};

use super::error::{self, ApiError};
use super::state::AppState;
use super::{
    BODY_LIMIT, arm_angle, fk, ik, metrics, openapi, robots, sequence, stream, trajectories, urdf,
    web, workspace,
};

/// The whole application: what `main` serves and the tests call.
pub fn app(state: AppState) -> Router {
    layered(routes(), state)
}

/// Every route, without the middleware.
pub fn routes() -> Router<AppState> {
    Router::new()
        .merge(robots::router())
        .merge(urdf::router())
        .merge(fk::router())
        .merge(ik::router())
        .merge(arm_angle::router())
        .merge(workspace::router())
        .merge(trajectories::router())
        .merge(sequence::router())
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
