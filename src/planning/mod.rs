//! Straight-line Cartesian plans for SRS arms (the thesis' section 5.5): one configuration for
//! the whole path, an arm angle inside the feasible band at every waypoint, no joint jumps, and
//! a time law that slows down to respect joint speed limits. Uses [`crate::kinematics`]; no web.
//!
//! - `path`: the line (linear position, slerp orientation).
//! - `time_law`: s(t).
//! - `band`: the planner's limits, arcs of the band, and where a band closes.
//! - `search`: the continuous strategy's grid search over all 8 configurations.
//! - `line`: the planner and its result types.
//! - `error`: [`PlanError`].

mod band;
mod error;
mod line;
mod path;
mod search;
mod time_law;

pub use error::PlanError;
pub use line::{
    ArmAngleStrategy, DurationPolicy, LineRequest, MAX_WAYPOINTS, Plan, SpeedLimits, Summary,
    Waypoint, plan_line,
};
pub use path::LinePath;
pub use time_law::TimeLaw;
