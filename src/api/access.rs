//! The request log and the request metrics, both taken when a response's last byte is handed to
//! the connection (or when it is given up): one compact line per request, and the count and
//! latency by route, method and how it ended.
//!
//! A request is logged at INFO, `/healthz`, `/readyz` and `/metrics` at DEBUG (probes and
//! scrapes would otherwise be most of the log), a 503 at WARN naming its problem type, a 500 at
//! ERROR with the detail its client was not told. Nothing the server does on purpose (shedding,
//! a timeout, a refusal) is an ERROR.

use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Instant;

use axum::body::{Body, Bytes};
use axum::extract::{MatchedPath, Request, State};
use axum::http::{Method, StatusCode, Uri};
use axum::middleware::Next;
use axum::response::Response;
use http_body::{Body as HttpBody, Frame, SizeHint};

use super::error::{InternalDetail, ProblemKind};
use super::metrics::{GaugeGuard, Metrics, Outcome, RequestLabels};

/// Paths asked for by machines on a schedule, logged at DEBUG.
const QUIET: [&str; 3] = ["/healthz", "/readyz", "/metrics"];

/// Middleware: pass the request on, and count and log it once its response has been written
/// whole or given up.
pub async fn observe(State(metrics): State<Arc<Metrics>>, req: Request, next: Next) -> Response {
    let start = Instant::now();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let method = req.method().clone();
    let uri = req.uri().clone();
    let request_id = req
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("-")
        .to_owned();
    let in_flight = metrics.in_flight();
    let response = next.run(req).await;
    let (mut parts, body) = response.into_parts();
    let record = Record {
        metrics,
        start,
        route,
        head_only: method == Method::HEAD,
        method,
        uri,
        request_id,
        status: parts.status,
        problem: parts.extensions.remove::<ProblemKind>().map(|p| p.0),
        detail: parts.extensions.remove::<InternalDetail>().map(|d| d.0),
        _in_flight: in_flight,
    };
    Response::from_parts(
        parts,
        Body::new(Observed {
            body,
            record: Some(record),
        }),
    )
}

/// What is known of a request when its response starts.
struct Record {
    metrics: Arc<Metrics>,
    start: Instant,
    route: String,
    method: Method,
    uri: Uri,
    request_id: String,
    status: StatusCode,
    head_only: bool,
    problem: Option<String>,
    detail: Option<String>,
    _in_flight: GaugeGuard,
}

fn method_label(method: &Method) -> &'static str {
    match *method {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::HEAD => "HEAD",
        Method::OPTIONS => "OPTIONS",
        Method::PATCH => "PATCH",
        _ => "other",
    }
}

impl Record {
    /// Count and log the request as ended, whole or not.
    fn finish(self, whole: bool) {
        let elapsed = self.start.elapsed();
        let status = self.status.as_u16();
        self.metrics.observe(
            RequestLabels {
                route: self.route,
                method: method_label(&self.method),
                status: if whole {
                    Outcome::Status(status)
                } else {
                    Outcome::Aborted
                },
            },
            elapsed.as_secs_f64(),
        );
        // Microseconds, as a number of milliseconds.
        let latency_ms = (elapsed.as_secs_f64() * 1e6).round() / 1e3;
        let (method, uri, id) = (self.method.as_str(), &self.uri, self.request_id.as_str());
        let problem = self.problem.as_deref().unwrap_or("");
        if !whole {
            tracing::info!(method, %uri, status, latency_ms, request_id = id, aborted = true,
                "response aborted before its last byte: the client left or stopped reading");
        } else if let Some(detail) = &self.detail {
            tracing::error!(method, %uri, status, latency_ms, request_id = id, problem, %detail,
                "internal error");
        } else if self.status.is_server_error() {
            tracing::warn!(method, %uri, status, latency_ms, request_id = id, problem, "request");
        } else if QUIET.contains(&uri.path()) {
            tracing::debug!(method, %uri, status, latency_ms, request_id = id, "request");
        } else {
            tracing::info!(method, %uri, status, latency_ms, request_id = id, "request");
        }
    }
}

/// A response body that finishes its [`Record`] when its last frame is taken (whole), or when
/// it is dropped before (given up: the client left, or the write timeout closed it).
struct Observed {
    body: Body,
    record: Option<Record>,
}

impl Observed {
    fn finish(&mut self, whole: bool) {
        if let Some(record) = self.record.take() {
            record.finish(whole);
        }
    }
}

impl HttpBody for Observed {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        let polled = Pin::new(&mut self.body).poll_frame(cx);
        match &polled {
            Poll::Ready(None) => self.finish(true),
            Poll::Ready(Some(Err(_))) => self.finish(false),
            // The connection stops asking once the body says it has ended.
            Poll::Ready(Some(Ok(_))) if self.body.is_end_stream() => self.finish(true),
            _ => {}
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.body.size_hint()
    }
}

impl Drop for Observed {
    fn drop(&mut self) {
        // An empty body (a 101, a 204) and the answer to a HEAD are never polled.
        let whole = self.body.is_end_stream() || self.record.as_ref().is_some_and(|r| r.head_only);
        self.finish(whole);
    }
}
