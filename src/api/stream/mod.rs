//! `GET /v1/trajectories/stream`: the trajectory planner over a WebSocket. Plans (of a line, or
//! of a sequence with `endpoint: sequence`) run in order; each streams `started`, its waypoints
//! (exactly those of the REST endpoint) and `done`, or `error`; `cancel` stops one. The server
//! pings, closes idle clients, closes with 1009 on a message over 1 MiB, and holds no more than
//! what is not yet sent of the plan being sent (a line's waypoints are built as they go out,
//! and given back in chunks once sent; a sequence's, built together, are held until its
//! `done`, with their share of the memory budget). A slow reader, whose socket takes none of the
//! next 16 KiB within the send timeout, is closed with 1008 and a reason; once the server stops
//! accepting, the plan being sent goes on to its `done` (or, cut at the end of the grace, an
//! `error`) before the close 1001. Every close by the server is logged and counted.
//!
//! Layout: `messages` (what travels, and its schemas), `plans` (lines and sequences validated,
//! planned and written out as messages), `session` (the protocol as a state machine, without
//! the socket); here, the route, the upgrade and the loop that feeds the session the socket's
//! messages, the planner's results and the timers, and sends its answers.

mod messages;
mod plans;
mod session;

use std::future::Future;
use std::pin::Pin;
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade, close_code};
use axum::http::{HeaderMap, header};
use axum::response::Response;
use axum::routing::get;
use futures_util::stream::SplitSink;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::mpsc;
use tokio::time::Instant;
use tungstenite::error::{CapacityError, Error as WsError};

use super::error::{ApiError, Problem};
use super::metrics::CloseReason;
use super::state::Phase;
pub use super::state::StreamSettings;
use super::{AppState, SessionGuard};

pub use messages::{
    CancelMessage, ClientMessage, Endpoint, Pace, PlanMessage, PlanRequest, Refusal, ServerMessage,
};
pub use plans::{Answer, Prepared};
pub use session::{Due, Planned, Planner, Session, Turn};

/// Largest inbound message (bytes).
pub const MAX_MESSAGE: usize = 1 << 20;

/// Bytes the socket buffers for reading and, before it writes them out, for writing. A client
/// is slow when the socket takes none of the next [`WRITE_BUFFER`] bytes within the send
/// timeout: a reader that takes 16 KiB (about 30 waypoint messages) every 10 s is never cut.
/// They are also what an idle session holds, with tungstenite's defaults of 128 KiB each.
const READ_BUFFER: usize = 16 << 10;
const WRITE_BUFFER: usize = 16 << 10;

/// Why the server closes a socket: the close frame's code and reason, and the metric's label.
#[derive(Debug, Clone, Copy)]
struct Close {
    code: u16,
    reason: &'static str,
    why: CloseReason,
}

/// An inbound message over [`MAX_MESSAGE`].
const TOO_BIG: Close = Close {
    code: close_code::SIZE,
    reason: "message too big: the limit is 1 MiB",
    why: CloseReason::TooBig,
};
/// The server is stopping.
const SHUTTING_DOWN: Close = Close {
    code: close_code::AWAY,
    reason: "server shutting down",
    why: CloseReason::Shutdown,
};
/// The client was silent for the idle timeout.
const IDLE: Close = Close {
    code: close_code::NORMAL,
    reason: "idle timeout",
    why: CloseReason::Idle,
};
/// The client did not read for the send timeout.
const SLOW: Close = Close {
    code: close_code::POLICY,
    reason: "slow reader: the socket took none of the next 16 KiB within the send timeout",
    why: CloseReason::SlowReader,
};

/// What the reader task hands the loop.
enum Inbound {
    Text(String),
    Binary,
    Alive,
    TooBig,
    Closed,
}

/// Whether a receive error is a message (or frame) over the limit: tungstenite's
/// `MessageTooLong`, found by type anywhere in the chain of sources of axum's error.
fn too_long(e: &axum::Error) -> bool {
    std::iter::successors(Some(e as &(dyn std::error::Error + 'static)), |&e| {
        e.source()
    })
    .any(|e| {
        matches!(
            e.downcast_ref::<WsError>(),
            Some(WsError::Capacity(CapacityError::MessageTooLong { .. }))
        )
    })
}

/// What one turn of the loop sends.
enum Step {
    /// The session's answer to an event.
    Answer(Turn),
    /// A keep-alive ping.
    Ping,
}

/// The plan being planned, on the blocking pool; dropping it sets the planner's cancel flag.
type Planning = Pin<Box<dyn Future<Output = Planned> + Send>>;

/// Plan lines and sequences over a WebSocket.
#[utoipa::path(get, path = "/v1/trajectories/stream", tag = "trajectories",
    description = "WebSocket. Client messages: `ClientMessage` (`plan`, of a line or with `endpoint: sequence` of a \
                   sequence; `cancel`). Server messages: `ServerMessage` (`started`, then one `waypoint` per waypoint, \
                   then `done`; or `error`; `cancelled`): a sequence's waypoints carry their `segment`, its `done` the \
                   `segments`, as REST answers them. Plans on one \
                   socket run in order; a `plan` with the id of one still open is refused (`duplicate_id`). Inbound \
                   messages are limited to 1 MiB (close 1009).",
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
        .read_buffer_size(READ_BUFFER)
        .write_buffer_size(WRITE_BUFFER)
        .on_upgrade(move |socket| run(socket, state, counted)))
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

/// How a delivery ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Delivery {
    /// Every message went to the socket.
    Sent,
    /// The socket took none of the next [`WRITE_BUFFER`] bytes within the timeout.
    Slow,
    /// The connection is gone.
    Gone,
}

/// Send messages and flush once. Each step (a message into the write buffer, which writes the
/// buffer out once it holds [`WRITE_BUFFER`] bytes; the last flush) gets `timeout`, so the
/// whole may take longer for a reader that keeps taking bytes.
async fn deliver(
    tx: &mut SplitSink<WebSocket, Message>,
    timeout: Duration,
    msgs: Vec<Message>,
) -> Delivery {
    let step = |r: Result<Result<(), axum::Error>, tokio::time::error::Elapsed>| match r {
        Ok(Ok(())) => None,
        Ok(Err(_)) => Some(Delivery::Gone),
        Err(_) => Some(Delivery::Slow),
    };
    for m in msgs {
        if let Some(failed) = step(tokio::time::timeout(timeout, tx.feed(m)).await) {
            return failed;
        }
    }
    step(tokio::time::timeout(timeout, tx.flush()).await).unwrap_or(Delivery::Sent)
}

/// The close for a delivery that did not go through: a slow reader is told why; a connection
/// that is gone gets nothing.
fn undelivered(delivery: Delivery) -> Option<Close> {
    match delivery {
        Delivery::Slow => Some(SLOW),
        Delivery::Sent | Delivery::Gone => None,
    }
}

/// Read the socket into a channel, so that the loop can wait on it beside its timers.
fn read(
    mut rx: futures_util::stream::SplitStream<WebSocket>,
) -> (mpsc::Receiver<Inbound>, tokio::task::JoinHandle<()>) {
    let (in_tx, in_rx) = mpsc::channel::<Inbound>(8);
    let reader = tokio::spawn(async move {
        loop {
            let inbound = match rx.next().await {
                Some(Ok(Message::Text(t))) => Inbound::Text(t.to_string()),
                Some(Ok(Message::Binary(_))) => Inbound::Binary,
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => Inbound::Alive,
                Some(Ok(Message::Close(_))) | None => Inbound::Closed,
                Some(Err(e)) if too_long(&e) => Inbound::TooBig,
                Some(Err(_)) => Inbound::Closed,
            };
            let last = matches!(inbound, Inbound::Closed | Inbound::TooBig);
            if in_tx.send(inbound).await.is_err() || last {
                break;
            }
        }
    });
    (in_rx, reader)
}

/// One socket: every event goes to the [`Session`]; what it answers is sent, and its planner
/// orders carried out.
async fn run(socket: WebSocket, state: AppState, _counted: SessionGuard) {
    let mut phase = state.phase_signal();
    // A session that opens while the server is already closing learns it on the first turn.
    phase.mark_changed();
    let settings = state.stream_settings();
    let (mut tx, rx) = socket.split();
    let (mut in_rx, reader) = read(rx);
    let mut session = Session::default();
    let mut planning: Option<Planning> = None;
    let mut last_seen = Instant::now();
    let mut ping = tokio::time::interval(settings.ping_interval);
    ping.tick().await;

    let close = loop {
        let due = session.due();
        let step = tokio::select! {
            biased;
            inbound = in_rx.recv() => match inbound {
                None | Some(Inbound::Closed) => break None,
                Some(Inbound::TooBig) => break Some(TOO_BIG),
                Some(Inbound::Alive) => {
                    last_seen = Instant::now();
                    continue;
                }
                Some(Inbound::Binary) => {
                    last_seen = Instant::now();
                    Step::Answer(session.on_binary())
                }
                Some(Inbound::Text(raw)) => {
                    last_seen = Instant::now();
                    Step::Answer(session.on_text(&raw))
                }
            },
            planned = async { planning.as_mut().expect("guarded by the branch condition").as_mut().await }, if planning.is_some() => {
                planning = None;
                Step::Answer(session.on_planned(planned, std::time::Instant::now()))
            },
            changed = phase.changed() => {
                if changed.is_err() {
                    break Some(SHUTTING_DOWN);
                }
                let now = *phase.borrow_and_update();
                match now {
                    Phase::Serving | Phase::Draining => continue,
                    Phase::Closing => Step::Answer(session.on_closing()),
                    Phase::Cut => Step::Answer(session.on_cut()),
                }
            },
            // Due now: no timer (a timer's millisecond tick would cap the stream near 1000
            // messages a second).
            _ = async {
                if let Some(Due::At(at)) = due {
                    tokio::time::sleep_until(Instant::from_std(at)).await;
                }
            }, if due.is_some() => Step::Answer(session.on_send_slot()),
            _ = ping.tick() => {
                if last_seen.elapsed() > settings.idle_timeout {
                    break Some(IDLE);
                }
                Step::Ping
            },
        };
        let Step::Answer(turn) = step else {
            // A ping proves nothing about the client: it does not count as seen.
            let ping = vec![Message::Ping(Vec::new().into())];
            match deliver(&mut tx, settings.send_timeout, ping).await {
                Delivery::Sent => continue,
                failed => break undelivered(failed),
            }
        };
        let waypoints = turn.waypoints();
        let Turn { send, planner } = turn;
        match planner {
            Planner::Keep => {}
            Planner::Stop => planning = None,
            Planner::Start(prepared) => {
                let state = state.clone();
                planning = Some(Box::pin(
                    async move { plans::plan(&state, *prepared).await },
                ));
            }
        }
        if !send.is_empty() {
            let messages = send
                .iter()
                .map(|m| Message::Text(m.to_json().into()))
                .collect();
            let delivered = deliver(&mut tx, settings.send_timeout, messages).await;
            if delivered != Delivery::Sent {
                break undelivered(delivered);
            }
            state.metrics().count_waypoints(waypoints);
            // A client that takes the plan it asked for is not idle.
            last_seen = Instant::now();
        }
        if session.is_finished() {
            break Some(SHUTTING_DOWN);
        }
    };
    if let Some(Close { code, reason, why }) = close {
        state.metrics().count_closed(why);
        match why {
            CloseReason::SlowReader | CloseReason::TooBig => {
                tracing::warn!(
                    code,
                    reason = why.as_str(),
                    detail = reason,
                    "closing a WebSocket"
                )
            }
            CloseReason::Shutdown | CloseReason::Idle => {
                tracing::info!(
                    code,
                    reason = why.as_str(),
                    detail = reason,
                    "closing a WebSocket"
                )
            }
        }
        let frame = CloseFrame {
            code,
            reason: reason.into(),
        };
        deliver(
            &mut tx,
            settings.send_timeout,
            vec![Message::Close(Some(frame))],
        )
        .await;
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
    fn an_oversize_message_is_known_by_its_type() {
        let long = WsError::Capacity(CapacityError::MessageTooLong {
            size: MAX_MESSAGE + 1,
            max_size: MAX_MESSAGE,
        });
        assert!(too_long(&axum::Error::new(long)));
        assert!(!too_long(&axum::Error::new(WsError::ConnectionClosed)));
        // The words alone are not the error.
        let words = std::io::Error::other("Message too long: 2 > 1 (Space limit exceeded)");
        assert!(!too_long(&axum::Error::new(words)));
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
