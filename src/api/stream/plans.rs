//! What the stream plans, lines and sequences alike: a plan message's request validated, its
//! plan made (with the memory it holds reserved of the budget, as REST reserves it), and the
//! plan written out as `started`, its waypoint messages and `done`.

use super::super::AppState;
pub use super::super::answer::Answer;
use super::super::error::ApiError;
use super::super::plan_dto::{PlanFormat, WaypointDto};
use super::super::sequence::{self, PreparedSequence};
use super::super::trajectories;
use super::messages::{PlanRequest, ServerMessage};

/// A plan's request, validated: a line's or a sequence's.
pub enum Prepared {
    /// A line.
    Line(Box<trajectories::Prepared>),
    /// A sequence.
    Sequence(Box<PreparedSequence>),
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
    let mut answer = match prepared {
        Prepared::Line(prepared) => trajectories::plan_blocking(state, *prepared).await?,
        Prepared::Sequence(prepared) => sequence::plan_blocking(state, *prepared).await?,
    };
    answer.hold_for_streaming();
    Ok(answer)
}

/// The stream's messages of any plan.
impl Answer {
    /// Its `started` message, for plan `id`.
    pub fn started(&self, id: String) -> ServerMessage {
        ServerMessage::Started {
            id,
            configuration: self.configuration().into(),
            duration: self.duration(),
            waypoints: self.len(),
            joint_names: self.joint_names.clone(),
            fraction: self.fraction(),
            failure: self.failure("/request"),
        }
    }

    /// Waypoint `k`'s message, for plan `id`: the members of REST's waypoint.
    pub fn waypoint(&mut self, id: &str, k: usize) -> ServerMessage {
        let s = self.sample(k);
        ServerMessage::Waypoint {
            id: id.to_owned(),
            waypoint: WaypointDto::new(&s.waypoint, s.band),
            segment: s.segment,
        }
    }

    /// Its `done` message, for plan `id`; what it holds goes with it.
    pub fn done(mut self, id: String) -> ServerMessage {
        ServerMessage::Done {
            id,
            summary: self.summary(),
            warnings: self.warnings(),
            fraction: self.fraction(),
            failure: self.failure("/request"),
            segments: self.segments(),
        }
    }
}
