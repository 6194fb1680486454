//! `GET /v1/trajectories/stream`: the trajectory planner over a WebSocket. Plans run in order;
//! each streams `started`, its waypoints (exactly those of the REST endpoint) and `done`, or
//! `error`; `cancel` stops one. The server pings, closes idle clients, closes with 1009 on a
//! message over 1 MiB, and never holds more than the plan being sent: a client that does not
//! read is closed after the send timeout.

use std::collections::VecDeque;
use std::future::Future;
use std::pin::Pin;
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::http::{HeaderMap, header};
use axum::response::Response;
use axum::routing::get;
use futures_util::stream::SplitSink;
use futures_util::{SinkExt, StreamExt};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use tokio::sync::mpsc;
use tokio::time::Instant;
use utoipa::ToSchema;

use super::dto::ConfigurationDto;
use super::error::{ApiError, Problem, parse_json};
use super::trajectories::{LineRequestDto, SummaryDto, WaypointDto, plan_blocking, summary};
use super::{AppState, SessionGuard};
use crate::planning::Plan;

/// Largest inbound message (bytes).
pub const MAX_MESSAGE: usize = 1 << 20;
/// Waypoint messages sent per turn of a session's loop at immediate pace.
const STREAM_BATCH: usize = 64;

/// Timing of the stream's keep-alive and flow control.
#[derive(Debug, Clone, Copy)]
pub struct StreamSettings {
    /// How often the server pings.
    pub ping_interval: Duration,
    /// A client silent (no message, no pong) for this long is closed.
    pub idle_timeout: Duration,
    /// A message the client does not take within this long closes the socket.
    pub send_timeout: Duration,
}

impl Default for StreamSettings {
    fn default() -> Self {
        StreamSettings {
            ping_interval: Duration::from_secs(15),
            idle_timeout: Duration::from_secs(45),
            send_timeout: Duration::from_secs(10),
        }
    }
}

/// How fast waypoints are sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Pace {
    /// As fast as the client reads (default).
    #[default]
    Immediate,
    /// Each waypoint at its time t after `started`.
    Realtime,
}

/// `"plan"`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanTag {
    /// The tag.
    Plan,
}

/// `"cancel"`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CancelTag {
    /// The tag.
    Cancel,
}

/// Client: plan a line.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanMessage {
    /// `plan`.
    #[serde(rename = "type")]
    pub kind: PlanTag,
    /// Any string; every answer about this plan carries it.
    pub id: String,
    /// The same body as `POST /v1/trajectories/line`.
    pub request: LineRequestDto,
    /// `immediate` (default) or `realtime`.
    pub pace: Option<Pace>,
}

/// Client: cancel a plan (queued, being planned or streaming).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CancelMessage {
    /// `cancel`.
    #[serde(rename = "type")]
    pub kind: CancelTag,
    /// The plan's id.
    pub id: String,
}

/// Any message a client sends (JSON text).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(untagged)]
pub enum ClientMessage {
    /// Plan.
    Plan(Box<PlanMessage>),
    /// Cancel.
    Cancel(CancelMessage),
}

/// The tags of server messages.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ServerTag {
    /// `started`.
    Started,
    /// `waypoint`.
    Waypoint,
    /// `done`.
    Done,
    /// `error`.
    Error,
    /// `cancelled`.
    Cancelled,
}

/// Server: the plan exists and streaming begins.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct StartedMessage {
    /// `started`.
    #[serde(rename = "type")]
    pub kind: ServerTag,
    /// The plan's id.
    pub id: String,
    /// Its configuration.
    pub configuration: ConfigurationDto,
    /// Its duration (s).
    pub duration: f64,
    /// How many waypoint messages follow.
    pub waypoints: usize,
}

/// Server: one waypoint (the fields of a REST waypoint, with `type` and `id`).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct WaypointMessage {
    /// `waypoint`.
    #[serde(rename = "type")]
    pub kind: ServerTag,
    /// The plan's id.
    pub id: String,
    /// The waypoint.
    #[serde(flatten)]
    pub waypoint: WaypointDto,
}

/// Server: every waypoint was sent.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct DoneMessage {
    /// `done`.
    #[serde(rename = "type")]
    pub kind: ServerTag,
    /// The plan's id.
    pub id: String,
    /// Figures of merit.
    pub summary: SummaryDto,
    /// What was changed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
}

/// Server: a plan failed, or a message was not understood (`id` null).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ErrorMessage {
    /// `error`.
    #[serde(rename = "type")]
    pub kind: ServerTag,
    /// The plan's id, or null when the message had none.
    pub id: Option<String>,
    /// The problem document, as REST would answer.
    pub problem: Problem,
}

/// Server: a plan was cancelled; nothing more comes for it.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct CancelledMessage {
    /// `cancelled`.
    #[serde(rename = "type")]
    pub kind: ServerTag,
    /// The plan's id.
    pub id: String,
}

/// Any message the server sends (JSON text).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(untagged)]
pub enum ServerMessage {
    /// started.
    Started(StartedMessage),
    /// waypoint.
    Waypoint(WaypointMessage),
    /// done.
    Done(DoneMessage),
    /// error.
    Error(ErrorMessage),
    /// cancelled.
    Cancelled(CancelledMessage),
}

/// What the reader task hands the session.
enum Inbound {
    Text(String),
    Binary,
    Alive,
    TooBig,
    Closed,
}

type Planning = Pin<Box<dyn Future<Output = Result<(Plan, Vec<String>), ApiError>> + Send>>;

struct Streaming {
    id: String,
    plan: Plan,
    warnings: Vec<String>,
    next: usize,
    started: Instant,
    pace: Pace,
}

/// Plan lines over a WebSocket.
#[utoipa::path(get, path = "/v1/trajectories/stream", tag = "trajectories",
    description = "WebSocket. Client messages: `ClientMessage` (`plan`, `cancel`). Server messages: `ServerMessage` \
                   (`started`, then one `waypoint` per waypoint, then `done`; or `error`; `cancelled`). Plans on one \
                   socket run in order. Inbound messages are limited to 1 MiB (close 1009).",
    responses(
        (status = 101, description = "Switching to the WebSocket protocol"),
        (status = 403, description = "The `Origin` is neither the server's own nor in `--allowed-origins`", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "`--max-sessions` sessions are open (with `Retry-After`)", body = Problem, content_type = "application/problem+json"),
        (status = 426, description = "Not a WebSocket upgrade request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn stream(
    State(state): State<AppState>,
    headers: HeaderMap,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let upgrade = upgrade.map_err(|e| ApiError::UpgradeRequired(e.body_text()))?;
    check_origin(&headers, &state.settings().allowed_origins)?;
    // Counted from here, so a burst of upgrades cannot overshoot the limit.
    let counted = state.session()?;
    Ok(upgrade
        .max_message_size(MAX_MESSAGE)
        .max_frame_size(MAX_MESSAGE)
        .on_upgrade(move |socket| session(socket, state, counted)))
}

/// Browsers send `Origin` with a WebSocket handshake; a page from another site must not drive
/// the planner (cross-site WebSocket hijacking). Allowed: no `Origin` (curl, services), the
/// server's own origin (same authority as `Host`), and the operator's list (`*`: any).
fn check_origin(headers: &HeaderMap, allowed: &[String]) -> Result<(), ApiError> {
    let Some(origin) = headers.get(header::ORIGIN) else {
        return Ok(());
    };
    let origin = origin
        .to_str()
        .unwrap_or("")
        .trim_end_matches('/')
        .to_ascii_lowercase();
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    let authority = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"));
    let same = authority.is_some_and(|a| !a.is_empty() && a.eq_ignore_ascii_case(host));
    let listed = allowed
        .iter()
        .any(|a| a == "*" || a.eq_ignore_ascii_case(&origin));
    if same || listed {
        Ok(())
    } else {
        Err(ApiError::Forbidden(format!(
            "WebSocket connections from origin {origin:?} are not allowed (host {host:?}); \
             the operator can allow it with --allowed-origins"
        )))
    }
}

fn text(msg: &impl Serialize) -> Message {
    Message::Text(
        serde_json::to_string(msg)
            .unwrap_or_else(|_| "{}".into())
            .into(),
    )
}

fn error_message(id: Option<String>, e: &ApiError) -> Message {
    text(&ErrorMessage {
        kind: ServerTag::Error,
        id,
        problem: e.problem(),
    })
}

fn cancelled(id: String) -> Message {
    text(&CancelledMessage {
        kind: ServerTag::Cancelled,
        id,
    })
}

/// A parsed client message, or the error to answer it with (and the id it named, if any).
fn parse(raw: &str) -> Result<ClientMessage, (Option<String>, ApiError)> {
    let value: Value = parse_json(raw.as_bytes()).map_err(|e| (None, e))?;
    let id = value.get("id").and_then(Value::as_str).map(str::to_owned);
    match value.get("type").and_then(Value::as_str) {
        Some("plan") => parse_json(raw.as_bytes())
            .map(ClientMessage::Plan)
            .map_err(|e| (id, e)),
        Some("cancel") => parse_json(raw.as_bytes())
            .map(ClientMessage::Cancel)
            .map_err(|e| (id, e)),
        Some(other) => Err((
            None,
            ApiError::invalid(
                "/type",
                format!("unknown message type {other:?}; expected plan or cancel"),
            ),
        )),
        None => Err((
            None,
            ApiError::invalid("/type", "a message needs a `type`: plan or cancel"),
        )),
    }
}

/// Send one message, giving up after `timeout`; whether it went.
/// Send messages and flush once, giving up after `timeout`; whether they went.
async fn deliver_all(
    tx: &mut SplitSink<WebSocket, Message>,
    timeout: Duration,
    msgs: Vec<Message>,
) -> bool {
    let all = async {
        for m in msgs {
            tx.feed(m).await?;
        }
        tx.flush().await
    };
    matches!(tokio::time::timeout(timeout, all).await, Ok(Ok(())))
}

async fn deliver(tx: &mut SplitSink<WebSocket, Message>, timeout: Duration, msg: Message) -> bool {
    deliver_all(tx, timeout, vec![msg]).await
}

async fn session(socket: WebSocket, state: AppState, _counted: SessionGuard) {
    let mut shutdown = state.shutdown_signal();
    let settings = state.stream_settings();
    let (mut tx, mut rx) = socket.split();
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(8);
    let reader = tokio::spawn(async move {
        loop {
            let inbound = match rx.next().await {
                Some(Ok(Message::Text(t))) => Inbound::Text(t.to_string()),
                Some(Ok(Message::Binary(_))) => Inbound::Binary,
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => Inbound::Alive,
                Some(Ok(Message::Close(_))) | None => Inbound::Closed,
                Some(Err(e)) => {
                    let m = e.to_string();
                    if m.contains("too long") || m.contains("Space limit") {
                        Inbound::TooBig
                    } else {
                        Inbound::Closed
                    }
                }
            };
            let last = matches!(inbound, Inbound::Closed | Inbound::TooBig);
            if in_tx.send(inbound).await.is_err() || last {
                break;
            }
        }
    });

    let mut queue: VecDeque<(String, LineRequestDto, Pace)> = VecDeque::new();
    let mut planning: Option<(String, Pace, Planning)> = None;
    let mut current: Option<Streaming> = None;
    let mut last_seen = Instant::now();
    let mut ping = tokio::time::interval(settings.ping_interval);
    ping.tick().await;
    let mut close: Option<(u16, &'static str)> = None;

    loop {
        if planning.is_none() && current.is_none() {
            if let Some((id, request, pace)) = queue.pop_front() {
                match request.prepare("/request") {
                    Ok(prepared) => {
                        let st = state.clone();
                        planning = Some((
                            id,
                            pace,
                            Box::pin(async move { plan_blocking(&st, prepared).await }),
                        ));
                    }
                    Err(e) => {
                        if !deliver(&mut tx, settings.send_timeout, error_message(Some(id), &e))
                            .await
                        {
                            break;
                        }
                        continue;
                    }
                }
            }
        }
        let deadline = current.as_ref().map(|c| match c.pace {
            Pace::Immediate => Instant::now(),
            Pace::Realtime => {
                let t = c
                    .plan
                    .waypoints
                    .get(c.next)
                    .map_or(c.plan.duration, |w| w.t);
                c.started + Duration::from_secs_f64(t)
            }
        });
        let mut outgoing: Vec<Message> = Vec::new();
        let mut waypoints_out = 0;
        tokio::select! {
            biased;
            inbound = in_rx.recv() => match inbound {
                None | Some(Inbound::Closed) => break,
                Some(Inbound::TooBig) => {
                    close = Some((1009, "message too big: the limit is 1 MiB"));
                    break;
                }
                Some(Inbound::Alive) => last_seen = Instant::now(),
                Some(Inbound::Binary) => {
                    last_seen = Instant::now();
                    outgoing.push(error_message(None, &ApiError::invalid("", "binary messages are not understood: send JSON text")));
                }
                Some(Inbound::Text(raw)) => {
                    last_seen = Instant::now();
                    match parse(&raw) {
                        Err((id, e)) => outgoing.push(error_message(id, &e)),
                        Ok(ClientMessage::Plan(p)) => {
                            let p = *p;
                            queue.push_back((p.id, p.request, p.pace.unwrap_or_default()));
                        }
                        Ok(ClientMessage::Cancel(c)) => {
                            if current.as_ref().is_some_and(|s| s.id == c.id) {
                                current = None;
                                outgoing.push(cancelled(c.id));
                            } else if planning.as_ref().is_some_and(|p| p.0 == c.id) {
                                // Dropping the future sets the planner's cancel flag.
                                planning = None;
                                outgoing.push(cancelled(c.id));
                            } else if let Some(i) = queue.iter().position(|q| q.0 == c.id) {
                                queue.remove(i);
                                outgoing.push(cancelled(c.id));
                            } else {
                                let e = ApiError::NotFound(format!("no plan {:?} is queued, planning or streaming", c.id));
                                outgoing.push(error_message(Some(c.id), &e));
                            }
                        }
                    }
                }
            },
            result = async { planning.as_mut().expect("guarded by the branch condition").2.as_mut().await }, if planning.is_some() => {
                let (id, pace, _) = planning.take().expect("planning was running");
                match result {
                    Ok((plan, warnings)) => {
                        outgoing.push(text(&StartedMessage {
                            kind: ServerTag::Started,
                            id: id.clone(),
                            configuration: plan.configuration.into(),
                            duration: plan.duration,
                            waypoints: plan.waypoints.len(),
                        }));
                        current = Some(Streaming { id, plan, warnings, next: 0, started: Instant::now(), pace });
                    }
                    Err(e) => outgoing.push(error_message(Some(id), &e)),
                }
            },
            _ = shutdown.wait_for(|&going| going) => {
                close = Some((1001, "server shutting down"));
                break;
            },
            // Due now: no timer (a timer's millisecond tick would cap the stream near 1000
            // messages a second).
            _ = async { if let Some(d) = deadline.filter(|&d| d > Instant::now()) { tokio::time::sleep_until(d).await } }, if deadline.is_some() => {
                let s = current.as_mut().expect("a deadline means a plan is streaming");
                if s.next < s.plan.waypoints.len() {
                    // Immediate pace sends a batch per turn of the loop; between batches the
                    // loop looks at the client's messages (a cancel takes effect at once).
                    let batch = if s.pace == Pace::Immediate { STREAM_BATCH } else { 1 };
                    for w in s.plan.waypoints.iter().skip(s.next).take(batch) {
                        outgoing.push(text(&WaypointMessage {
                            kind: ServerTag::Waypoint,
                            id: s.id.clone(),
                            waypoint: WaypointDto::from(w),
                        }));
                    }
                    let next = (s.next + batch).min(s.plan.waypoints.len());
                    waypoints_out = next - s.next;
                    s.next = next;
                } else {
                    let s = current.take().expect("streaming");
                    let (summary, warnings) = summary(&s.plan, s.warnings);
                    outgoing.push(text(&DoneMessage {
                        kind: ServerTag::Done,
                        id: s.id,
                        summary,
                        warnings,
                    }));
                }
            },
            _ = ping.tick() => {
                if last_seen.elapsed() > settings.idle_timeout {
                    close = Some((1000, "idle timeout"));
                    break;
                }
                outgoing.push(Message::Ping(Vec::new().into()));
            },
        }
        if !outgoing.is_empty() {
            // A client that takes the plan it asked for is not idle (a ping proves nothing).
            let data = outgoing.iter().any(|m| !matches!(m, Message::Ping(_)));
            if !deliver_all(&mut tx, settings.send_timeout, outgoing).await {
                break;
            }
            state.metrics().count_waypoints(waypoints_out);
            if data {
                last_seen = Instant::now();
            }
        }
    }
    if let Some((code, reason)) = close {
        let frame = CloseFrame {
            code,
            reason: reason.into(),
        };
        deliver(&mut tx, settings.send_timeout, Message::Close(Some(frame))).await;
    }
    drop(planning);
    reader.abort();
}

/// The stream's route.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/trajectories/stream", get(stream))
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(origin: Option<&str>, host: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::HOST, HeaderValue::from_str(host).unwrap());
        if let Some(o) = origin {
            h.insert(header::ORIGIN, HeaderValue::from_str(o).unwrap());
        }
        h
    }

    #[test]
    fn origins() {
        let none: &[String] = &[];
        let listed = ["https://dash.example".to_string()];
        let any = ["*".to_string()];
        assert!(check_origin(&headers(None, "127.0.0.1:8080"), none).is_ok());
        assert!(
            check_origin(
                &headers(Some("http://127.0.0.1:8080"), "127.0.0.1:8080"),
                none
            )
            .is_ok()
        );
        assert!(
            check_origin(
                &headers(Some("HTTPS://Swivel.example"), "swivel.example"),
                none
            )
            .is_ok()
        );
        for foreign in [
            "http://evil.example",
            "http://127.0.0.1:8081",
            "null",
            "http://",
        ] {
            let e = check_origin(&headers(Some(foreign), "127.0.0.1:8080"), none).unwrap_err();
            assert_eq!(e.status(), 403, "{foreign}");
        }
        assert!(check_origin(&headers(Some("https://dash.example/"), "h:1"), &listed).is_ok());
        assert!(check_origin(&headers(Some("https://other.example"), "h:1"), &listed).is_err());
        assert!(check_origin(&headers(Some("null"), "h:1"), &any).is_ok());
    }
}
