//! A line's plan as the API answers it, whatever it is written as (JSON, CSV, JointTrajectory,
//! the stream): the planner's plan, its bands, names and warnings, and the memory it holds.

use super::budget::{self, Reservation};
use crate::kinematics::IntervalSet;
use crate::planning::LazyPlan;

/// A plan as the API answers it: the planner's plan (its waypoints built as they are sent),
/// the band at each waypoint if asked for, and the warnings of the request's input.
#[derive(Debug)]
pub struct Answer {
    /// The plan.
    pub plan: LazyPlan,
    /// The band at each waypoint (`include: ["feasible_intervals"]`).
    pub bands: Option<Vec<IntervalSet>>,
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// What the input conversion changed.
    pub warnings: Vec<String>,
    /// The bytes of the memory budget it holds until it is delivered (None outside a server).
    pub reservation: Option<Reservation>,
}

impl Answer {
    /// Hold only what the plan needs while it is sent: its build is over, and what it has
    /// released is sent.
    pub fn hold_for_streaming(&mut self) {
        let bands = self.bands.as_ref().map_or(0, Vec::len);
        let bytes = budget::streamed_bytes(self.plan.held(), bands);
        if let Some(r) = self.reservation.as_mut() {
            r.shrink_to(bytes);
        }
    }
}
