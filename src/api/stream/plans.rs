//! What the stream plans, lines and sequences alike: a plan message's request validated, its
//! plan made (with the memory it holds reserved of the budget, as REST reserves it), and the
//! plan written out as `started`, its waypoint messages and `done`.

use super::super::AppState;
use super::super::budget::Reservation;
use super::super::error::{ApiError, Problem};
use super::super::sequence::{self, PreparedSequence, SequenceSummaryDto};
use super::super::trajectories::{self, PlanFormat, WaypointDto, failure, summary};
use super::messages::{PlanRequest, ServerMessage};
use crate::planning::SequencePlan;

/// A plan's request, validated: a line's or a sequence's.
pub enum Prepared {
    /// A line.
    Line(Box<trajectories::Prepared>),
    /// A sequence.
    Sequence(Box<PreparedSequence>),
}

/// A plan made, being sent: a line's (its waypoints built as they go) or a sequence's.
#[derive(Debug)]
pub enum Answer {
    /// A line.
    Line(Box<trajectories::Answer>),
    /// A sequence.
    Sequence(Box<SequenceAnswer>),
}

/// A planned sequence as the stream sends it.
#[derive(Debug)]
pub struct SequenceAnswer {
    /// The plan (its waypoints all built).
    pub plan: SequencePlan,
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// What the input conversion changed.
    pub warnings: Vec<String>,
    /// The bytes of the memory budget its samples hold, until it is dropped (None outside a
    /// server).
    pub reservation: Option<Reservation>,
}

/// The stream's refusal of `format: joint_trajectory`, a format of REST's `endpoint`.
fn joint_trajectory_refused(endpoint: &str) -> ApiError {
    ApiError::invalid(
        "/request/format",
        format!(
            "the stream sends waypoint messages (with velocities and accelerations): \
             joint_trajectory is a format of POST /v1/trajectories/{endpoint}"
        ),
    )
}

impl Prepared {
    /// Validate `request`; errors point into the message (`/request/...`).
    pub fn new(request: &PlanRequest) -> Result<Self, ApiError> {
        match request {
            PlanRequest::Line(r) if r.format == Some(PlanFormat::JointTrajectory) => {
                Err(joint_trajectory_refused("line"))
            }
            PlanRequest::Line(r) => Ok(Prepared::Line(Box::new(r.prepare("/request")?))),
            PlanRequest::Sequence(r) if r.format == Some(PlanFormat::JointTrajectory) => {
                Err(joint_trajectory_refused("sequence"))
            }
            PlanRequest::Sequence(r) => Ok(Prepared::Sequence(Box::new(
                r.prepare().map_err(|e| e.under("/request"))?,
            ))),
        }
    }
}

/// Plan on the blocking pool, cancelled if the future is dropped, reserving of the memory
/// budget what REST reserves for the same request: a line what it holds while it is sent
/// (given back as it is), a sequence its segments' grids and then its samples (held until it
/// is sent whole). Errors are REST's, their pointers relative to the request.
pub async fn plan(state: &AppState, prepared: Prepared) -> Result<Answer, ApiError> {
    match prepared {
        Prepared::Line(prepared) => {
            let mut answer = trajectories::plan_blocking(state, *prepared).await?;
            answer.hold_for_streaming();
            Ok(Answer::Line(Box::new(answer)))
        }
        Prepared::Sequence(prepared) => {
            let (joint_names, warnings) = (prepared.joint_names.clone(), prepared.warnings.clone());
            let (plan, reservation) = sequence::plan_blocking(state, *prepared).await?;
            Ok(Answer::Sequence(Box::new(SequenceAnswer {
                plan,
                joint_names,
                warnings,
                reservation: Some(reservation),
            })))
        }
    }
}

impl SequenceAnswer {
    /// Why a partial plan stops short, as the problem of the whole sequence, its pointers
    /// into the message's `/request` (as an `error`'s).
    fn failure(&self) -> Option<Problem> {
        let e = self.plan.failure.clone()?;
        Some(ApiError::from(e).under("/request").problem())
    }
}

impl Answer {
    /// How many waypoints it has.
    pub fn waypoints(&self) -> usize {
        match self {
            Answer::Line(a) => a.plan.len(),
            Answer::Sequence(a) => a.plan.waypoints.len(),
        }
    }

    /// Waypoint `k`'s time from the start (s).
    pub fn t(&self, k: usize) -> f64 {
        match self {
            Answer::Line(a) => a.plan.t(k),
            Answer::Sequence(a) => a.plan.waypoints[k].waypoint.t,
        }
    }

    /// Its duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            Answer::Line(a) => a.plan.head().duration,
            Answer::Sequence(a) => a.plan.duration,
        }
    }

    /// Its `started` message, for plan `id`.
    pub fn started(&self, id: String) -> ServerMessage {
        let waypoints = self.waypoints();
        match self {
            Answer::Line(a) => {
                let plan = a.plan.head();
                ServerMessage::Started {
                    id,
                    configuration: plan.configuration.into(),
                    duration: plan.duration,
                    waypoints,
                    joint_names: a.joint_names.clone(),
                    fraction: plan.fraction,
                    failure: failure(plan),
                }
            }
            Answer::Sequence(a) => ServerMessage::Started {
                id,
                configuration: a.plan.configuration.into(),
                duration: a.plan.duration,
                waypoints,
                joint_names: a.joint_names.clone(),
                fraction: a.plan.fraction,
                failure: a.failure(),
            },
        }
    }

    /// Waypoint `k`'s message, for plan `id`: the members of REST's waypoint.
    pub fn waypoint(&self, id: &str, k: usize) -> ServerMessage {
        let id = id.to_owned();
        match self {
            Answer::Line(a) => ServerMessage::Waypoint {
                id,
                waypoint: WaypointDto::new(&a.plan.waypoint(k), a.bands.as_ref().map(|b| &b[k])),
                segment: None,
            },
            Answer::Sequence(a) => {
                let w = &a.plan.waypoints[k];
                ServerMessage::Waypoint {
                    id,
                    waypoint: WaypointDto::new(&w.waypoint, None),
                    segment: Some(w.segment),
                }
            }
        }
    }

    /// The waypoints before `k` are sent: a line gives back what they held, with its share of
    /// the memory budget (a sequence's waypoints were built together and go together).
    pub fn sent_before(&mut self, k: usize) {
        if let Answer::Line(a) = self {
            a.plan.release_before(k);
            a.hold_for_streaming();
        }
    }

    /// Its `done` message, for plan `id`; what it holds goes with it.
    pub fn done(self, id: String) -> ServerMessage {
        match self {
            Answer::Line(a) => {
                let plan = a.plan.head();
                let (summary, warnings) = summary(plan, a.warnings);
                ServerMessage::Done {
                    id,
                    summary: SequenceSummaryDto {
                        summary,
                        max_joint_jerk: None,
                    },
                    warnings,
                    fraction: plan.fraction,
                    failure: failure(plan),
                    segments: None,
                }
            }
            Answer::Sequence(a) => {
                let failure = a.failure();
                let plan = &a.plan;
                ServerMessage::Done {
                    id,
                    summary: SequenceSummaryDto::from(plan),
                    warnings: sequence::plan_warnings(plan, a.warnings),
                    fraction: plan.fraction,
                    failure,
                    segments: Some(sequence::segments(plan)),
                }
            }
        }
    }
}
