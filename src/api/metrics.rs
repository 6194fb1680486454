//! `GET /metrics`: the service's counters, in the Prometheus text format 0.0.4 (the default, and
//! what `Accept: text/plain` gets) or OpenMetrics 1.0 (when the scraper asks for it), with the
//! process's own (`process_*`) beside them.

use std::fmt::Write as _;

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use prometheus_client::encoding::{EncodeLabelSet, EncodeLabelValue, LabelValueEncoder};
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::metrics::info::Info;
use prometheus_client::registry::Registry;

use super::AppState;
use super::process::ProcessCollector;

/// The content type of the OpenMetrics exposition.
pub const OPENMETRICS: &str = "application/openmetrics-text; version=1.0.0; charset=utf-8";
/// The content type of the Prometheus text exposition (0.0.4).
pub const PROMETHEUS_TEXT: &str = prometheus_client::encoding::prometheus_text::CONTENT_TYPE;

/// How a request ended: its response's status once its last byte was written, or aborted
/// (the client left or stopped reading for the write timeout before the last byte).
#[derive(Debug, Clone, Copy, Hash, PartialEq, Eq)]
pub enum Outcome {
    /// Written whole, with this status.
    Status(u16),
    /// Not written whole.
    Aborted,
}

impl EncodeLabelValue for Outcome {
    fn encode(&self, encoder: &mut LabelValueEncoder) -> Result<(), std::fmt::Error> {
        match self {
            Outcome::Status(code) => write!(encoder, "{code}"),
            Outcome::Aborted => encoder.write_str("aborted"),
        }
    }
}

/// Labels of one request series: the route template (not the raw path, so the series stay
/// few), the method and how it ended.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    /// The matched route, e.g. `/v1/ik`, or `unmatched`.
    pub route: String,
    /// GET, POST, ... or `other`.
    pub method: &'static str,
    /// The response status, or `aborted`.
    pub status: Outcome,
}

/// Why work was refused with 503 before it started.
#[derive(Debug, Clone, Copy, Hash, PartialEq, Eq)]
pub enum ShedReason {
    /// `--concurrency-limit` requests were in flight.
    Concurrency,
    /// Every blocking slot was busy and `--blocking-queue` jobs were waiting.
    BlockingQueue,
    /// `--max-sessions` WebSocket sessions were open.
    Sessions,
    /// The memory budget had no room and `--blocking-queue` plans were waiting for it.
    Memory,
}

impl EncodeLabelValue for ShedReason {
    fn encode(&self, encoder: &mut LabelValueEncoder) -> Result<(), std::fmt::Error> {
        encoder.write_str(match self {
            ShedReason::Concurrency => "concurrency",
            ShedReason::BlockingQueue => "blocking_queue",
            ShedReason::Sessions => "sessions",
            ShedReason::Memory => "memory",
        })
    }
}

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct ShedLabels {
    reason: ShedReason,
}

/// Why the server closed a WebSocket.
#[derive(Debug, Clone, Copy, Hash, PartialEq, Eq)]
pub enum CloseReason {
    /// The server is shutting down (1001).
    Shutdown,
    /// The client sent nothing, not even a pong, for the idle timeout (1000).
    Idle,
    /// The client did not take a message within the send timeout (1008).
    SlowReader,
    /// The client sent a message over the limit (1009).
    TooBig,
}

impl EncodeLabelValue for CloseReason {
    fn encode(&self, encoder: &mut LabelValueEncoder) -> Result<(), std::fmt::Error> {
        encoder.write_str(self.as_str())
    }
}

impl CloseReason {
    /// The label value, and the log's `reason`.
    pub fn as_str(self) -> &'static str {
        match self {
            CloseReason::Shutdown => "shutdown",
            CloseReason::Idle => "idle",
            CloseReason::SlowReader => "slow_reader",
            CloseReason::TooBig => "too_big",
        }
    }
}

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct CloseLabels {
    reason: CloseReason,
}

/// Every metric the service exports.
#[derive(Debug)]
pub struct Metrics {
    registry: Registry,
    requests: Family<RequestLabels, Counter>,
    latency: Family<RequestLabels, Histogram>,
    in_flight: Gauge,
    shed: Family<ShedLabels, Counter>,
    timeouts: Counter,
    blocking_running: Gauge,
    blocking_waiting: Gauge,
    memory_waiting: Gauge,
    blocking_cancelled: Counter,
    sessions_open: Gauge,
    sessions_total: Counter,
    sessions_closed: Family<CloseLabels, Counter>,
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
        let mut registry = Registry::default();
        let m = Metrics {
            requests: Family::default(),
            latency: Family::new_with_constructor(latency_histogram as fn() -> Histogram),
            in_flight: Gauge::default(),
            shed: Family::default(),
            timeouts: Counter::default(),
            blocking_running: Gauge::default(),
            blocking_waiting: Gauge::default(),
            memory_waiting: Gauge::default(),
            blocking_cancelled: Counter::default(),
            sessions_open: Gauge::default(),
            sessions_total: Counter::default(),
            sessions_closed: Family::default(),
            waypoints_streamed: Counter::default(),
            memory_in_use: Gauge::default(),
            memory_budget: Gauge::default(),
            registry: Registry::default(),
        };
        m.memory_budget.set(memory_budget as i64);
        // Every reason's series from the start, at 0: a rate over a series that appears only
        // with its first event misses that event.
        for reason in [
            ShedReason::Concurrency,
            ShedReason::BlockingQueue,
            ShedReason::Sessions,
            ShedReason::Memory,
        ] {
            let _ = m.shed.get_or_create(&ShedLabels { reason });
        }
        for reason in [
            CloseReason::Shutdown,
            CloseReason::Idle,
            CloseReason::SlowReader,
            CloseReason::TooBig,
        ] {
            let _ = m.sessions_closed.get_or_create(&CloseLabels { reason });
        }
        registry.register_collector(Box::new(ProcessCollector::new()));
        let swivel = registry.sub_registry_with_prefix("swivel");
        swivel.register(
            "build",
            "The running build: its version",
            Info::new(vec![("version", env!("CARGO_PKG_VERSION"))]),
        );
        swivel.register(
            "memory_budget_bytes_in_use",
            "Bytes of the memory budget reserved now by plans being built, answers not yet delivered and open WebSocket sessions",
            m.memory_in_use.clone(),
        );
        swivel.register(
            "memory_budget_bytes",
            "The memory budget (--memory-budget)",
            m.memory_budget.clone(),
        );
        swivel.register(
            "memory_budget_waiting",
            "Plans waiting now for room in the memory budget",
            m.memory_waiting.clone(),
        );
        swivel.register(
            "http_requests",
            "HTTP requests ended, by route, method and status: the response's status once its last byte was written, or aborted (the client left, or did not read for --write-timeout)",
            m.requests.clone(),
        );
        swivel.register(
            "http_request_duration_seconds",
            "Time from a request's arrival to its response's last byte written (or its abort), by route, method and status",
            m.latency.clone(),
        );
        swivel.register(
            "http_requests_in_flight",
            "HTTP requests being answered now, until their last byte is written",
            m.in_flight.clone(),
        );
        swivel.register(
            "http_requests_shed",
            "Work refused with 503 and Retry-After before it started, by reason: concurrency (--concurrency-limit), blocking_queue (--blocking-queue full), sessions (--max-sessions), memory (no room in the memory budget and --blocking-queue plans waiting for it; WebSocket plans too)",
            m.shed.clone(),
        );
        swivel.register(
            "http_requests_timed_out",
            "Requests answered 503 because they ran past --request-timeout",
            m.timeouts.clone(),
        );
        swivel.register(
            "blocking_jobs_running",
            "CPU-heavy jobs (workspace sampling, trajectory planning) running now",
            m.blocking_running.clone(),
        );
        swivel.register(
            "blocking_queue_depth",
            "CPU-heavy jobs waiting now for a blocking slot (at most --blocking-queue)",
            m.blocking_waiting.clone(),
        );
        swivel.register(
            "blocking_jobs_cancelled",
            "CPU-heavy jobs stopped early because their client left or timed out",
            m.blocking_cancelled.clone(),
        );
        swivel.register(
            "websocket_sessions_open",
            "Trajectory WebSocket sessions open now",
            m.sessions_open.clone(),
        );
        swivel.register(
            "websocket_sessions",
            "Trajectory WebSocket sessions opened",
            m.sessions_total.clone(),
        );
        swivel.register(
            "websocket_closed_by_server",
            "Trajectory WebSockets the server closed, by reason: shutdown, idle, slow_reader, too_big",
            m.sessions_closed.clone(),
        );
        swivel.register(
            "websocket_waypoints_streamed",
            "Waypoint messages sent over trajectory WebSockets",
            m.waypoints_streamed.clone(),
        );
        Metrics { registry, ..m }
    }
}

/// The format of an exposition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Prometheus text 0.0.4.
    PrometheusText,
    /// OpenMetrics 1.0 text.
    OpenMetrics,
}

impl Format {
    /// The format an `Accept` header asks for: OpenMetrics if it names
    /// `application/openmetrics-text` with a quality at least that of any other range it
    /// names, else Prometheus text (also without the header).
    pub fn negotiate(accept: Option<&str>) -> Format {
        let Some(accept) = accept else {
            return Format::PrometheusText;
        };
        let (mut openmetrics, mut other) = (0.0_f64, 0.0_f64);
        for range in accept.split(',') {
            let mut parts = range.split(';').map(str::trim);
            let media = parts.next().unwrap_or("").to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.strip_prefix("q="))
                .find_map(|q| q.parse::<f64>().ok())
                .unwrap_or(1.0);
            if media == "application/openmetrics-text" {
                openmetrics = openmetrics.max(q);
            } else {
                other = other.max(q);
            }
        }
        if openmetrics > 0.0 && openmetrics >= other {
            Format::OpenMetrics
        } else {
            Format::PrometheusText
        }
    }

    /// Its content type.
    pub fn content_type(self) -> &'static str {
        match self {
            Format::PrometheusText => PROMETHEUS_TEXT,
            Format::OpenMetrics => OPENMETRICS,
        }
    }
}

impl Metrics {
    /// The gauge of the memory budget's use (bytes).
    pub fn memory_in_use(&self) -> Gauge {
        self.memory_in_use.clone()
    }

    /// The exposition in `format`.
    pub fn encode(&self, format: Format) -> String {
        let mut out = String::with_capacity(16 << 10);
        // Writing to a String cannot fail.
        let _ = match format {
            Format::PrometheusText => {
                prometheus_client::encoding::prometheus_text::encode(&mut out, &self.registry)
            }
            Format::OpenMetrics => {
                prometheus_client::encoding::text::encode(&mut out, &self.registry)
            }
        };
        out
    }

    /// Count one request that ended, `seconds` after it arrived.
    pub fn observe(&self, labels: RequestLabels, seconds: f64) {
        self.latency.get_or_create(&labels).observe(seconds);
        self.requests.get_or_create(&labels).inc();
    }

    /// Count work refused for `reason`.
    pub fn count_shed(&self, reason: ShedReason) {
        self.shed.get_or_create(&ShedLabels { reason }).inc();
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

    /// Count a WebSocket the server closed.
    pub fn count_closed(&self, reason: CloseReason) {
        self.sessions_closed
            .get_or_create(&CloseLabels { reason })
            .inc();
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

    /// Count a job as waiting for a blocking slot for as long as the guard lives.
    pub fn blocking_wait(&self) -> GaugeGuard {
        GaugeGuard::new(&self.blocking_waiting)
    }

    /// Count a plan as waiting for room in the memory budget for as long as the guard lives.
    pub fn memory_wait(&self) -> GaugeGuard {
        GaugeGuard::new(&self.memory_waiting)
    }

    /// Count a request as in flight for as long as the guard lives.
    pub fn in_flight(&self) -> GaugeGuard {
        GaugeGuard::new(&self.in_flight)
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

/// The exposition.
#[utoipa::path(get, path = "/metrics", tag = "service",
    params(("accept" = Option<String>, Header, description = "`application/openmetrics-text` for OpenMetrics 1.0; anything else, or none, gets the Prometheus text format 0.0.4")),
    responses(
        (status = 200, description = "Prometheus text 0.0.4 (default) or OpenMetrics 1.0 text: request counts and latency histograms (to the last byte) per route and status, requests in flight, shed requests by reason, timed-out requests, blocking jobs and queue depth, WebSocket sessions and server closes by reason, waypoints streamed, the memory budget, the build and the process (CPU, resident memory, open file descriptors, start time)", content(
            (String = "text/plain"),
            (String = "application/openmetrics-text"),
        )),
    ))]
pub async fn metrics(State(state): State<AppState>, headers: HeaderMap) -> Response {
    let format = Format::negotiate(headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()));
    let mut response = state.metrics().encode(format).into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(format.content_type()),
    );
    response
}

/// The metrics route.
pub fn router() -> Router<AppState> {
    Router::new().route("/metrics", get(metrics))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prometheus_asks_for_openmetrics_and_everyone_else_gets_text() {
        let prometheus = "application/openmetrics-text;version=1.0.0,application/openmetrics-text;version=0.0.1;q=0.75,text/plain;version=0.0.4;q=0.5,*/*;q=0.1";
        assert_eq!(Format::negotiate(Some(prometheus)), Format::OpenMetrics);
        for text in [
            None,
            Some("text/plain"),
            Some("text/plain; version=0.0.4"),
            Some("*/*"),
            Some("text/plain, application/openmetrics-text; q=0.5"),
            Some("application/openmetrics-text; q=0"),
        ] {
            assert_eq!(Format::negotiate(text), Format::PrometheusText, "{text:?}");
        }
    }

    #[test]
    fn counters_are_named_for_each_format() {
        let m = Metrics::default();
        m.count_shed(ShedReason::Memory);
        m.observe(
            RequestLabels {
                route: "/healthz".into(),
                method: "GET",
                status: Outcome::Aborted,
            },
            0.001,
        );
        let text = m.encode(Format::PrometheusText);
        assert!(
            text.contains("# TYPE swivel_http_requests_shed_total counter\n"),
            "{text}"
        );
        assert!(text.contains("swivel_http_requests_shed_total{reason=\"memory\"} 1\n"));
        assert!(text.contains(
            "swivel_http_requests_total{route=\"/healthz\",method=\"GET\",status=\"aborted\"} 1\n"
        ));
        assert!(text.contains("# TYPE swivel_build_info gauge\n"));
        assert!(!text.contains("# EOF"));
        let open = m.encode(Format::OpenMetrics);
        assert!(
            open.contains("# TYPE swivel_http_requests_shed counter\n"),
            "{open}"
        );
        assert!(open.contains("# TYPE swivel_build info\n"));
        assert!(open.ends_with("# EOF\n"));
    }
}
