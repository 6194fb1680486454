//! One socket's protocol as a state machine, without the socket: plans queued in order, the one
//! being planned, the one streaming. Each event (a client message, a plan finished, the socket
//! free to take more) goes in; what to send, and what to do with the planner, comes out.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use serde_json::{Map, Value};

use super::super::error::ApiError;
use super::messages::{CancelMessage, ClientMessage, Pace, PlanMessage, Refusal, ServerMessage};
use super::plans::{Answer, Prepared};

/// Waypoint messages sent per turn at immediate pace: between batches the loop looks at the
/// client's messages, so a cancel takes effect at once.
const STREAM_BATCH: usize = 64;

/// What planning ends with: the answer, or the problem.
pub type Planned = Result<Answer, ApiError>;

/// What to do with the planner after an event.
pub enum Planner {
    /// Leave it as it is.
    Keep,
    /// Plan this; whatever was being planned is dropped (its cancel flag set).
    Start(Box<Prepared>),
    /// Drop what is being planned.
    Stop,
}

/// The answer to one event.
pub struct Turn {
    /// Messages to send, in order.
    pub send: Vec<ServerMessage>,
    /// What to do with the planner.
    pub planner: Planner,
}

impl Turn {
    fn new() -> Self {
        Turn {
            send: Vec::new(),
            planner: Planner::Keep,
        }
    }

    /// How many waypoint messages it sends.
    pub fn waypoints(&self) -> usize {
        self.send
            .iter()
            .filter(|m| matches!(m, ServerMessage::Waypoint { .. }))
            .count()
    }
}

/// When the streaming plan's next message is due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Due {
    /// As soon as the socket takes it (immediate pace).
    Now,
    /// At this instant (realtime pace: the waypoint's t after `started`).
    At(Instant),
}

/// A plan being planned.
struct Planning {
    id: String,
    pace: Pace,
}

/// A plan being sent.
struct Streaming {
    id: String,
    answer: Answer,
    /// The index of the next waypoint to send.
    next: usize,
    started: Instant,
    pace: Pace,
}

/// Where an open plan is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Queued,
    Planning,
    Streaming,
}

impl Stage {
    fn describe(self) -> &'static str {
        match self {
            Stage::Queued => "queued",
            Stage::Planning => "being planned",
            Stage::Streaming => "streaming",
        }
    }
}

/// One socket's plans. At most one is planned and one streamed at a time, and not both: the
/// next plan is planned once the previous one has been sent. Once the server stops accepting,
/// the session is closing: the plan started goes on, and no other starts.
#[derive(Default)]
pub struct Session {
    queue: VecDeque<PlanMessage>,
    planning: Option<Planning>,
    streaming: Option<Streaming>,
    closing: bool,
}

/// The refusal of a plan that has not started when the server stops accepting.
fn not_started(id: &str) -> ApiError {
    ApiError::ShuttingDown(format!(
        "the server is shutting down and starts no new plan: plan {id:?} on another connection"
    ))
}

impl Session {
    /// A JSON text message from the client.
    pub fn on_text(&mut self, raw: &str) -> Turn {
        match ClientMessage::parse(raw) {
            Ok(message) => self.on_message(message),
            Err(refusal) => refused(refusal),
        }
    }

    /// A binary message from the client (not understood).
    pub fn on_binary(&mut self) -> Turn {
        refused(Refusal {
            id: None,
            error: ApiError::invalid("", "binary messages are not understood: send JSON text"),
        })
    }

    /// A parsed message from the client.
    pub fn on_message(&mut self, message: ClientMessage) -> Turn {
        match message {
            ClientMessage::Plan(plan) => self.on_plan(*plan),
            ClientMessage::Cancel(cancel) => self.on_cancel(cancel),
        }
    }

    /// The plan being planned is finished, at `now`. Without one (it was cancelled and the
    /// result is stale) nothing happens.
    pub fn on_planned(&mut self, planned: Planned, now: Instant) -> Turn {
        let mut turn = Turn::new();
        let Some(Planning { id, pace }) = self.planning.take() else {
            return turn;
        };
        match planned {
            Ok(answer) => {
                turn.send.push(answer.started(id.clone()));
                self.streaming = Some(Streaming {
                    id,
                    answer,
                    next: 0,
                    started: now,
                    pace,
                });
            }
            Err(e) => {
                // The planner's own checks name members of the request, which is `/request` here.
                let e = e.under("/request");
                turn.send.push(ServerMessage::error(Some(id), &e));
                self.advance(&mut turn);
            }
        }
        turn
    }

    /// When the streaming plan's next message is due; `None` when nothing is streaming.
    pub fn due(&self) -> Option<Due> {
        let s = self.streaming.as_ref()?;
        Some(match s.pace {
            Pace::Immediate => Due::Now,
            Pace::Realtime => {
                let t = if s.next < s.answer.len() {
                    s.answer.t(s.next)
                } else {
                    s.answer.duration()
                };
                Due::At(s.started + Duration::from_secs_f64(t))
            }
        })
    }

    /// The socket can take the streaming plan's next messages (they are [`due`](Self::due)):
    /// a batch of waypoints, or, after the last, `done`.
    pub fn on_send_slot(&mut self) -> Turn {
        let mut turn = Turn::new();
        let Some(s) = self.streaming.as_mut() else {
            return turn;
        };
        let total = s.answer.len();
        if s.next < total {
            let batch = match s.pace {
                Pace::Immediate => STREAM_BATCH,
                Pace::Realtime => 1,
            };
            let end = (s.next + batch).min(total);
            turn.send
                .extend((s.next..end).map(|k| s.answer.waypoint(&s.id, k)));
            s.next = end;
            // What is sent is given back where it can be: a line's seeds, with their share of
            // the memory budget.
            s.answer.sent_before(end);
        } else if let Some(s) = self.streaming.take() {
            turn.send.push(s.answer.done(s.id));
            self.advance(&mut turn);
        }
        turn
    }

    /// The server stops accepting: the plans queued are refused (`error`, 503
    /// `shutting-down`), the one planning or streaming goes on, and no other is taken.
    pub fn on_closing(&mut self) -> Turn {
        self.closing = true;
        let mut turn = Turn::new();
        for plan in self.queue.drain(..) {
            turn.send.push(ServerMessage::error(
                Some(plan.id.clone()),
                &not_started(&plan.id),
            ));
        }
        turn
    }

    /// The shutdown grace is over: the plan planning or streaming is cut, with an `error`
    /// saying how far it got.
    pub fn on_cut(&mut self) -> Turn {
        let mut turn = self.on_closing();
        if self.planning.is_some() {
            turn.planner = Planner::Stop;
        }
        if let Some(Planning { id, .. }) = self.planning.take() {
            let e = ApiError::ShuttingDown(format!(
                "the server shut down before plan {id:?} was planned"
            ));
            turn.send.push(ServerMessage::error(Some(id), &e));
        }
        if let Some(s) = self.streaming.take() {
            let e = ApiError::ShuttingDown(format!(
                "the server shut down before plan {:?} was sent whole: {} of its {} waypoints were sent",
                s.id,
                s.next,
                s.answer.len()
            ));
            turn.send.push(ServerMessage::error(Some(s.id), &e));
        }
        turn
    }

    /// Whether the server stops accepting and this session has nothing left to send.
    pub fn is_finished(&self) -> bool {
        self.closing && self.queue.is_empty() && self.planning.is_none() && self.streaming.is_none()
    }

    fn on_plan(&mut self, plan: PlanMessage) -> Turn {
        if let Some(stage) = self.stage_of(&plan.id) {
            return refused(duplicate(&plan.id, stage));
        }
        if self.closing {
            let mut turn = Turn::new();
            turn.send.push(ServerMessage::error(
                Some(plan.id.clone()),
                &not_started(&plan.id),
            ));
            return turn;
        }
        self.queue.push_back(plan);
        let mut turn = Turn::new();
        self.advance(&mut turn);
        turn
    }

    fn on_cancel(&mut self, CancelMessage { id }: CancelMessage) -> Turn {
        let mut turn = Turn::new();
        match self.stage_of(&id) {
            Some(Stage::Streaming) => self.streaming = None,
            Some(Stage::Planning) => {
                self.planning = None;
                turn.planner = Planner::Stop;
            }
            Some(Stage::Queued) => self.queue.retain(|q| q.id != id),
            None => {
                let e =
                    ApiError::NotFound(format!("no plan {id:?} is queued, planning or streaming"));
                turn.send.push(ServerMessage::error(Some(id), &e));
                return turn;
            }
        }
        turn.send.push(ServerMessage::Cancelled { id });
        self.advance(&mut turn);
        turn
    }

    /// Where the open plan `id` is; ids are unique among open plans, so there is one at most.
    fn stage_of(&self, id: &str) -> Option<Stage> {
        if self.streaming.as_ref().is_some_and(|s| s.id == id) {
            Some(Stage::Streaming)
        } else if self.planning.as_ref().is_some_and(|p| p.id == id) {
            Some(Stage::Planning)
        } else if self.queue.iter().any(|q| q.id == id) {
            Some(Stage::Queued)
        } else {
            None
        }
    }

    /// With nothing planned or streaming, start the next queued plan; a request that does not
    /// validate is answered in its turn, and the next one tried.
    fn advance(&mut self, turn: &mut Turn) {
        if self.planning.is_some() || self.streaming.is_some() {
            return;
        }
        while let Some(PlanMessage {
            id, request, pace, ..
        }) = self.queue.pop_front()
        {
            match Prepared::new(&request) {
                Ok(prepared) => {
                    self.planning = Some(Planning {
                        id,
                        pace: pace.unwrap_or_default(),
                    });
                    turn.planner = Planner::Start(Box::new(prepared));
                    return;
                }
                Err(e) => turn.send.push(ServerMessage::error(Some(id), &e)),
            }
        }
    }
}

fn refused(refusal: Refusal) -> Turn {
    let mut turn = Turn::new();
    turn.send.push(ServerMessage::refused(refusal));
    turn
}

/// A `plan` whose id is that of an open plan: refused, since a cancel must name one plan. Its
/// `id` is null: the plan that has it goes on, and an error with its id would say it ended.
fn duplicate(id: &str, stage: Stage) -> Refusal {
    let mut extensions = Map::new();
    extensions.insert("id".into(), Value::String(id.to_owned()));
    Refusal {
        id: None,
        error: ApiError::Unprocessable {
            code: "duplicate_id",
            title: "Duplicate plan id",
            detail: format!(
                "a plan with id {id:?} is already {} on this socket; an id is free again once its \
                 plan is done, cancelled or failed",
                stage.describe()
            ),
            extensions,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;

    use serde_json::{Value, json};

    use crate::api::answer::Planned as Plan;
    use crate::api::plan_dto::{SummaryDto, WaypointDto};
    use crate::api::sequence::PreparedSequence;
    use crate::api::trajectories;
    use crate::planning::{lazy_sequence, time_sequence};

    fn x_line(waypoints: usize) -> Value {
        let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": i},
               "goal": {"position": [-0.2, -0.6, 0.3], "rotation": i}, "waypoints": waypoints})
    }

    fn plan(id: &str, waypoints: usize) -> String {
        json!({"type": "plan", "id": id, "request": x_line(waypoints)}).to_string()
    }

    fn cancel(id: &str) -> String {
        json!({"type": "cancel", "id": id}).to_string()
    }

    /// The X line there and back as a sequence of two LINs, `sample_time` 0.02 s.
    fn x_sequence(id: &str) -> Value {
        let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let at = |x: f64| json!({"position": [x, -0.6, 0.3], "rotation": i});
        json!({"type": "plan", "id": id, "endpoint": "sequence", "request": {
            "start": at(0.2),
            "segments": [{"type": "lin", "goal": at(-0.2)}, {"type": "lin", "goal": at(0.2)}],
            "limits": {"joint_velocity": ([1.5; 7]), "joint_acceleration": ([3.0; 7])},
            "sample_time": 0.02,
        }})
    }

    /// What the planner answers for a started plan, planned here on this thread.
    fn run(prepared: Prepared) -> Planned {
        let cancel = AtomicBool::new(false);
        Ok(match prepared {
            Prepared::Line(p) => trajectories::plan(*p, &cancel)?,
            Prepared::Sequence(p) => {
                let PreparedSequence {
                    robot,
                    request,
                    joint_names,
                    warnings,
                } = *p;
                let timed = time_sequence(&robot, &request, &cancel)?;
                Answer::new(
                    Plan::Sequence(lazy_sequence(&robot, timed, &cancel)?),
                    joint_names,
                    warnings,
                )
            }
        })
    }

    /// The messages as (type, id) pairs, waypoints as ("waypoint", index).
    fn kinds(messages: &[ServerMessage]) -> Vec<(String, String)> {
        messages
            .iter()
            .map(|m| {
                let v = serde_json::to_value(m).unwrap();
                let tag = v["type"].as_str().unwrap().to_owned();
                let id = match m {
                    ServerMessage::Waypoint { waypoint, .. } => waypoint.index.to_string(),
                    _ => v["id"].as_str().unwrap_or("null").to_owned(),
                };
                (tag, id)
            })
            .collect()
    }

    fn pairs(expected: &[(&str, &str)]) -> Vec<(String, String)> {
        expected
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    /// Play the planner and the socket from `first` until the session has nothing more to do;
    /// every message sent, in order.
    fn drain(session: &mut Session, first: Turn) -> Vec<ServerMessage> {
        let mut sent = Vec::new();
        let mut turn = first;
        loop {
            sent.append(&mut turn.send);
            turn = match std::mem::replace(&mut turn.planner, Planner::Keep) {
                Planner::Start(prepared) => session.on_planned(run(*prepared), Instant::now()),
                Planner::Keep | Planner::Stop if session.due().is_some() => session.on_send_slot(),
                Planner::Keep | Planner::Stop => return sent,
            };
        }
    }

    #[test]
    fn plans_run_in_the_order_they_came() {
        let mut s = Session::default();
        let first = s.on_text(&plan("a", 2));
        assert!(matches!(first.planner, Planner::Start(_)));
        for (id, n) in [("b", 3), ("c", 2)] {
            let t = s.on_text(&plan(id, n));
            assert!(
                t.send.is_empty() && matches!(t.planner, Planner::Keep),
                "{id}"
            );
        }
        let sent = drain(&mut s, first);
        assert_eq!(
            kinds(&sent),
            pairs(&[
                ("started", "a"),
                ("waypoint", "0"),
                ("waypoint", "1"),
                ("done", "a"),
                ("started", "b"),
                ("waypoint", "0"),
                ("waypoint", "1"),
                ("waypoint", "2"),
                ("done", "b"),
                ("started", "c"),
                ("waypoint", "0"),
                ("waypoint", "1"),
                ("done", "c"),
            ])
        );
        assert!(s.due().is_none());
    }

    #[test]
    fn a_long_plan_goes_out_in_batches() {
        let mut s = Session::default();
        let Planner::Start(prepared) = s.on_text(&plan("a", 150)).planner else {
            panic!("started")
        };
        s.on_planned(run(*prepared), Instant::now());
        let sizes: Vec<usize> = (0..4).map(|_| s.on_send_slot().waypoints()).collect();
        assert_eq!(
            sizes,
            [STREAM_BATCH, STREAM_BATCH, 150 - 2 * STREAM_BATCH, 0]
        );
        assert!(s.due().is_none(), "done after the last batch");
    }

    #[test]
    fn an_invalid_request_is_answered_in_its_turn() {
        let mut s = Session::default();
        let first = s.on_text(&plan("a", 2));
        let bad = json!({"type": "plan", "id": "bad", "request": x_line(1)}).to_string();
        assert!(s.on_text(&bad).send.is_empty(), "queued behind a");
        s.on_text(&plan("c", 2));
        let sent = drain(&mut s, first);
        let order: Vec<_> = kinds(&sent)
            .into_iter()
            .filter(|(tag, _)| tag != "waypoint")
            .collect();
        assert_eq!(
            order,
            pairs(&[
                ("started", "a"),
                ("done", "a"),
                ("error", "bad"),
                ("started", "c"),
                ("done", "c"),
            ])
        );
    }

    #[test]
    fn cancel_of_a_queued_plan_takes_it_out_and_keeps_the_order() {
        let mut s = Session::default();
        let first = s.on_text(&plan("a", 2));
        s.on_text(&plan("b", 2));
        s.on_text(&plan("c", 2));
        let t = s.on_text(&cancel("b"));
        assert_eq!(kinds(&t.send), pairs(&[("cancelled", "b")]));
        assert!(
            matches!(t.planner, Planner::Keep),
            "a is still being planned"
        );
        let ends: Vec<_> = kinds(&drain(&mut s, first))
            .into_iter()
            .filter(|(tag, _)| tag == "done")
            .collect();
        assert_eq!(ends, pairs(&[("done", "a"), ("done", "c")]));
    }

    #[test]
    fn cancel_while_planning_stops_the_planner_and_starts_the_next() {
        let mut s = Session::default();
        let Planner::Start(prepared_a) = s.on_text(&plan("a", 2)).planner else {
            panic!("a starts")
        };
        let t = s.on_text(&cancel("a"));
        assert_eq!(kinds(&t.send), pairs(&[("cancelled", "a")]));
        assert!(matches!(t.planner, Planner::Stop));
        // A result that comes in anyway is stale: nothing is sent for a.
        assert!(
            s.on_planned(run(*prepared_a), Instant::now())
                .send
                .is_empty()
        );
        s.on_text(&plan("b", 2));
        s.on_text(&plan("c", 2));
        let t = s.on_text(&cancel("b"));
        assert_eq!(kinds(&t.send), pairs(&[("cancelled", "b")]));
        assert!(
            matches!(t.planner, Planner::Start(_)),
            "c replaces b in the planner"
        );
        let sent = drain(&mut s, t);
        assert_eq!(
            kinds(&sent)[..2],
            pairs(&[("cancelled", "b"), ("started", "c")])
        );
    }

    #[test]
    fn cancel_while_streaming_ends_the_stream_at_once() {
        let mut s = Session::default();
        let Planner::Start(prepared) = s.on_text(&plan("a", 200)).planner else {
            panic!("a starts")
        };
        s.on_text(&plan("b", 2));
        s.on_planned(run(*prepared), Instant::now());
        assert_eq!(s.on_send_slot().waypoints(), STREAM_BATCH);
        let t = s.on_text(&cancel("a"));
        assert_eq!(kinds(&t.send), pairs(&[("cancelled", "a")]));
        assert!(matches!(t.planner, Planner::Start(_)), "b is next");
        assert!(s.due().is_none(), "nothing more of a is due");
        let sent = drain(&mut s, t);
        // After the cancel, only b: its start, its waypoints, its end.
        let ids: Vec<Value> = sent[1..]
            .iter()
            .map(|m| serde_json::to_value(m).unwrap()["id"].clone())
            .collect();
        assert_eq!(ids, vec![json!("b"); 4]);
    }

    #[test]
    fn cancel_of_an_unknown_id_is_a_404_naming_it() {
        let mut s = Session::default();
        let first = s.on_text(&plan("a", 2));
        drain(&mut s, first);
        // "a" is done: cancelling it now names no plan.
        for id in ["nothing", "a"] {
            let t = s.on_text(&cancel(id));
            let [
                ServerMessage::Error {
                    id: Some(named),
                    problem,
                },
            ] = &t.send[..]
            else {
                panic!("one error")
            };
            assert_eq!((named.as_str(), problem.status), (id, 404));
            assert!(
                problem.detail.contains(&format!("{id:?}")),
                "{}",
                problem.detail
            );
        }
    }

    #[test]
    fn a_duplicate_id_is_refused_while_its_plan_is_open() {
        let mut s = Session::default();
        let Planner::Start(prepared) = s.on_text(&plan("a", 100)).planner else {
            panic!("a starts")
        };
        s.on_text(&plan("q", 2));
        let refused = |s: &mut Session, id: &str, stage: &str| {
            let t = s.on_text(&plan(id, 2));
            assert!(matches!(t.planner, Planner::Keep));
            let [ServerMessage::Error { id: None, problem }] = &t.send[..] else {
                panic!("one error without an id")
            };
            assert_eq!(problem.status, 422);
            assert_eq!(problem.extensions["code"], "duplicate_id");
            assert_eq!(problem.extensions["id"], id);
            assert!(
                problem
                    .detail
                    .contains(&format!("{id:?} is already {stage}")),
                "{}",
                problem.detail
            );
        };
        refused(&mut s, "a", "being planned");
        refused(&mut s, "q", "queued");
        s.on_planned(run(*prepared), Instant::now());
        refused(&mut s, "a", "streaming");
        // The refusals queued nothing: a, then q, once each.
        let sent = drain(&mut s, Turn::new());
        let ends: Vec<_> = kinds(&sent)
            .into_iter()
            .filter(|(tag, _)| tag != "waypoint")
            .collect();
        assert_eq!(
            ends,
            pairs(&[("done", "a"), ("started", "q"), ("done", "q")])
        );
        // Done, cancelled or failed, an id is free again.
        let t = s.on_text(&plan("a", 2));
        assert!(matches!(t.planner, Planner::Start(_)));
        assert!(s.on_text(&cancel("a")).send.len() == 1);
        assert!(matches!(
            s.on_text(&plan("a", 2)).planner,
            Planner::Start(_)
        ));
        let failed = s.on_planned(Err(ApiError::NotFound("gone".into())), Instant::now());
        assert_eq!(kinds(&failed.send), pairs(&[("error", "a")]));
        assert!(matches!(
            s.on_text(&plan("a", 2)).planner,
            Planner::Start(_)
        ));
    }

    #[test]
    fn closing_lets_the_started_plan_finish_and_refuses_the_rest() {
        let mut s = Session::default();
        let first = s.on_text(&plan("a", 100));
        s.on_text(&plan("b", 2));
        let t = s.on_closing();
        let [
            ServerMessage::Error {
                id: Some(b),
                problem,
            },
        ] = &t.send[..]
        else {
            panic!("b refused")
        };
        assert_eq!((b.as_str(), problem.status), ("b", 503));
        assert_eq!(problem.kind, "urn:swivel:problem:shutting-down");
        assert!(!s.is_finished(), "a is still being planned");
        let late = s.on_text(&plan("c", 2));
        assert_eq!(kinds(&late.send), pairs(&[("error", "c")]));
        let sent = drain(&mut s, first);
        let ends: Vec<_> = kinds(&sent)
            .into_iter()
            .filter(|(tag, _)| tag != "waypoint")
            .collect();
        assert_eq!(ends, pairs(&[("started", "a"), ("done", "a")]));
        assert!(s.is_finished());
    }

    #[test]
    fn a_cut_plan_gets_an_error_saying_how_far_it_got() {
        let mut s = Session::default();
        let Planner::Start(prepared) = s.on_text(&plan("a", 200)).planner else {
            panic!("a starts")
        };
        s.on_planned(run(*prepared), Instant::now());
        assert_eq!(s.on_send_slot().waypoints(), STREAM_BATCH);
        s.on_closing();
        let t = s.on_cut();
        let [
            ServerMessage::Error {
                id: Some(a),
                problem,
            },
        ] = &t.send[..]
        else {
            panic!("a cut")
        };
        assert_eq!((a.as_str(), problem.status), ("a", 503));
        assert!(
            problem
                .detail
                .contains(&format!("{STREAM_BATCH} of its 200 waypoints")),
            "{}",
            problem.detail
        );
        assert!(s.is_finished() && s.due().is_none());
        // Cut while planning: the planner is stopped.
        let mut s = Session::default();
        s.on_text(&plan("p", 2));
        let t = s.on_cut();
        assert!(matches!(t.planner, Planner::Stop));
        assert_eq!(kinds(&t.send), pairs(&[("error", "p")]));
    }

    #[test]
    fn realtime_waypoints_are_due_at_their_time() {
        let mut s = Session::default();
        let message = json!({"type": "plan", "id": "r", "request": x_line(5), "pace": "realtime"});
        let Planner::Start(prepared) = s.on_text(&message.to_string()).planner else {
            panic!("r starts")
        };
        let t0 = Instant::now();
        let Ok(answer) = run(*prepared) else {
            panic!("planned")
        };
        let times: Vec<f64> = (0..answer.len()).map(|k| answer.t(k)).collect();
        let duration = answer.duration();
        s.on_planned(Ok(answer), t0);
        for t in times {
            assert_eq!(s.due(), Some(Due::At(t0 + Duration::from_secs_f64(t))));
            assert_eq!(s.on_send_slot().waypoints(), 1);
        }
        assert_eq!(
            s.due(),
            Some(Due::At(t0 + Duration::from_secs_f64(duration)))
        );
        assert_eq!(kinds(&s.on_send_slot().send), pairs(&[("done", "r")]));
    }

    #[test]
    fn a_sequence_streams_its_waypoints_with_their_segments_then_its_segments() {
        let mut s = Session::default();
        let first = s.on_text(&x_sequence("q").to_string());
        assert!(
            matches!(&first.planner, Planner::Start(p) if matches!(**p, Prepared::Sequence(_)))
        );
        s.on_text(&plan("l", 2));
        let sent: Vec<Value> = drain(&mut s, first)
            .iter()
            .map(|m| serde_json::to_value(m).unwrap())
            .collect();
        let n = sent[0]["waypoints"].as_u64().unwrap() as usize;
        assert_eq!(sent[0]["type"], "started");
        let (waypoints, rest) = sent[1..].split_at(n);
        let segments: Vec<u64> = waypoints
            .iter()
            .map(|w| w["segment"].as_u64().expect("a segment"))
            .collect();
        assert!(segments.windows(2).all(|p| p[0] <= p[1]), "{segments:?}");
        assert_eq!((segments[0], segments[n - 1]), (0, 1));
        let done = &rest[0];
        assert_eq!(done["type"], "done");
        assert_eq!(done["segments"].as_array().map(Vec::len), Some(2));
        assert_eq!(done["segments"][1]["last_waypoint"], n - 1);
        // The line after it is written as before: no segment, no segments.
        assert_eq!(rest[1]["id"], "l");
        assert!(rest[2].get("segment").is_none() && rest[4].get("segments").is_none());
    }

    #[test]
    fn a_sequence_that_does_not_validate_points_into_its_request() {
        let mut s = Session::default();
        let mut both = x_sequence("c");
        both["request"]["segments"][0] = json!({"type": "circ",
            "goal": both["request"]["segments"][0]["goal"], "interim": [0.0, -0.7, 0.3],
            "center": [0.0, -0.6, 0.3]});
        let mut ros = x_sequence("r");
        ros["request"]["format"] = json!("joint_trajectory");
        for (message, pointer) in [
            (both, "/request/segments/0/interim"),
            (ros, "/request/format"),
        ] {
            let t = s.on_text(&message.to_string());
            assert!(matches!(t.planner, Planner::Keep));
            let [
                ServerMessage::Error {
                    id: Some(_),
                    problem,
                },
            ] = &t.send[..]
            else {
                panic!("one error about the plan")
            };
            assert_eq!(problem.errors[0].pointer, pointer);
        }
        assert!(s.due().is_none());
    }

    #[test]
    fn a_lines_messages_are_written_as_before_sequences_came() {
        let mut s = Session::default();
        let Planner::Start(prepared) = s.on_text(&plan("a", 3)).planner else {
            panic!("a starts")
        };
        let Ok(answer) = run(*prepared) else {
            panic!("a line")
        };
        let Plan::Line { plan, .. } = &answer.planned else {
            panic!("a line's plan")
        };
        // The line's own DTOs, with the message's `type` and `id` before their members.
        let waypoint = serde_json::to_string(&WaypointDto::new(&plan.waypoint(1), None)).unwrap();
        let summary = serde_json::to_string(&SummaryDto::from(&plan.head().summary)).unwrap();
        let warnings = crate::api::dto::warnings(plan.head().warnings.clone());
        // The LWA has no acceleration limits: the plan says so.
        let warnings =
            serde_json::to_string(&warnings.expect("the unbounded-acceleration warning")).unwrap();
        s.on_planned(Ok(answer), Instant::now());
        let sent: Vec<String> = drain(&mut s, Turn::new())
            .iter()
            .map(ServerMessage::to_json)
            .collect();
        assert_eq!(
            sent[1],
            format!(r#"{{"type":"waypoint","id":"a",{}"#, &waypoint[1..])
        );
        assert_eq!(
            sent[3],
            format!(
                r#"{{"type":"done","id":"a","summary":{summary},"warnings":{warnings},"fraction":1.0}}"#
            )
        );
    }
}
