//! `GET /metrics`: the service's counters in the Prometheus (OpenMetrics) text format, and the
//! middleware that feeds them.

use std::sync::Arc;
use std::time::Instant;

use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;

use super::AppState;
use super::error::ApiError;

/// The content type of the exposition.
pub const CONTENT_TYPE: &str = "application/openmetrics-text; version=1.0.0; charset=utf-8";

/// Labels of one request series: the route template (not the raw path, so the series stay
/// few), the method and the status.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    /// The matched route, e.g. `/v1/ik`, or `unmatched`.
    pub route: String,
    /// GET, POST, ... or `other`.
    pub method: &'static str,
    /// The response status.
    pub status: u16,
}

/// Every metric the service exports.
#[derive(Debug)]
pub struct Metrics {
    registry: Registry,
    requests: Family<RequestLabels, Counter>,
    latency: Family<RequestLabels, Histogram>,
    in_flight: Gauge,
    shed: Counter,
    timeouts: Counter,
    blocking_running: Gauge,
    blocking_cancelled: Counter,
    sessions_open: Gauge,
    sessions_total: Counter,
    waypoints_streamed: Counter,
    memory_in_use: Gauge,
    memory_budget: Gauge,
}

fn latency_histogram() -> Histogram {
    // 50 us .. about 13 s.
    Histogram::new(exponential_buckets(50e-6, 2.0, 19))
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics::new(super::budget::DEFAULT_BUDGET)
    }
}

impl Metrics {
    /// The metrics of a server whose memory budget is `memory_budget` bytes.
    pub fn new(memory_budget: usize) -> Self {
        let mut registry = Registry::with_prefix("swivel");
        let requests = Family::<RequestLabels, Counter>::default();
        let latency = Family::<RequestLabels, Histogram>::new_with_constructor(
            latency_histogram as fn() -> Histogram,
        );
        let m = Metrics {
            requests,
            latency,
            in_flight: Gauge::default(),
            shed: Counter::default(),
            timeouts: Counter::default(),
            blocking_running: Gauge::default(),
            blocking_cancelled: Counter::default(),
            sessions_open: Gauge::default(),
            sessions_total: Counter::default(),
            waypoints_streamed: Counter::default(),
            memory_in_use: Gauge::default(),
            memory_budget: Gauge::default(),
            registry: Registry::default(),
        };
        m.memory_budget.set(memory_budget as i64);
        registry.register(
            "memory_budget_bytes_in_use",
            "Bytes of the memory budget reserved by plans being built and answers not yet delivered",
            m.memory_in_use.clone(),
        );
        registry.register(
            "memory_budget_bytes",
            "The memory budget (--memory-budget)",
            m.memory_budget.clone(),
        );
        registry.register(
            "http_requests",
            "HTTP requests answered, by route, method and status",
            m.requests.clone(),
        );
        registry.register(
            "http_request_duration_seconds",
            "Time to the response head, by route, method and status",
            m.latency.clone(),
        );
        registry.register(
            "http_requests_in_flight",
            "HTTP requests being answered now",
            m.in_flight.clone(),
        );
        registry.register(
            "http_requests_shed",
            "Requests refused with 503 at the concurrency limit or a full blocking queue",
            m.shed.clone(),
        );
        registry.register(
            "http_requests_timed_out",
            "Requests answered 503 because they ran past the request timeout",
            m.timeouts.clone(),
        );
        registry.register(
            "blocking_jobs_running",
            "CPU-heavy jobs (workspace sampling, trajectory planning) running now",
            m.blocking_running.clone(),
        );
        registry.register(
            "blocking_jobs_cancelled",
            "CPU-heavy jobs stopped early because their client left or timed out",
            m.blocking_cancelled.clone(),
        );
        registry.register(
            "websocket_sessions_open",
            "Trajectory WebSocket sessions open now",
            m.sessions_open.clone(),
        );
        registry.register(
            "websocket_sessions",
            "Trajectory WebSocket sessions opened",
            m.sessions_total.clone(),
        );
        registry.register(
            "websocket_waypoints_streamed",
            "Waypoint messages sent over trajectory WebSockets",
            m.waypoints_streamed.clone(),
        );
        Metrics { registry, ..m }
    }
}

impl Metrics {
    /// The gauge of the memory budget's use (bytes).
    pub fn memory_in_use(&self) -> Gauge {
        self.memory_in_use.clone()
    }

    /// The exposition text.
    pub fn encode(&self) -> String {
        let mut out = String::new();
        // Writing to a String cannot fail.
        let _ = prometheus_client::encoding::text::encode(&mut out, &self.registry);
        out
    }

    /// Count one answered request.
    pub fn observe(&self, labels: RequestLabels, seconds: f64) {
        self.requests.get_or_create(&labels).inc();
        self.latency.get_or_create(&labels).observe(seconds);
    }

    /// Count a request refused by the concurrency limit.
    pub fn count_shed(&self) {
        self.shed.inc();
    }

    /// Count a request that ran past the timeout.
    pub fn count_timeout(&self) {
        self.timeouts.inc();
    }

    /// Count a blocking job stopped by its cancel flag.
    pub fn count_cancelled(&self) {
        self.blocking_cancelled.inc();
    }

    /// Count waypoint messages sent.
    pub fn count_waypoints(&self, n: usize) {
        self.waypoints_streamed.inc_by(n as u64);
    }

    /// Count a WebSocket session as open for as long as the guard lives.
    pub fn session(&self) -> GaugeGuard {
        self.sessions_total.inc();
        GaugeGuard::new(&self.sessions_open)
    }

    /// Count a blocking job as running for as long as the guard lives.
    pub fn blocking_job(&self) -> GaugeGuard {
        GaugeGuard::new(&self.blocking_running)
    }

    /// Blocking jobs running now.
    pub fn blocking_jobs_running(&self) -> i64 {
        self.blocking_running.get()
    }
}

/// Holds a gauge one higher while it lives.
#[derive(Debug)]
pub struct GaugeGuard(Gauge);

impl GaugeGuard {
    fn new(gauge: &Gauge) -> Self {
        gauge.inc();
        GaugeGuard(gauge.clone())
    }
}

impl Drop for GaugeGuard {
    fn drop(&mut self) {
        self.0.dec();
    }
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

/// Middleware: count the request and time it to its response head.
pub async fn record(State(metrics): State<Arc<Metrics>>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let method = method_label(req.method());
    let start = Instant::now();
    let response = {
        let _in_flight = GaugeGuard::new(&metrics.in_flight);
        next.run(req).await
    };
    metrics.observe(
        RequestLabels {
            route,
            method,
            status: response.status().as_u16(),
        },
        start.elapsed().as_secs_f64(),
    );
    response
}

/// The exposition.
#[utoipa::path(get, path = "/metrics", tag = "service",
    responses(
        (status = 200, description = "Prometheus / OpenMetrics text: request counts and latency histograms per route and status, requests in flight, shed and timed-out requests, blocking jobs, WebSocket sessions, waypoints streamed", body = String, content_type = "application/openmetrics-text"),
    ))]
pub async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let mut response = state.metrics().encode().into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(CONTENT_TYPE));
    Ok(response)
}

/// The metrics route.
pub fn router() -> Router<AppState> {
    Router::new().route("/metrics", get(metrics))
}
