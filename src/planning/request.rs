//! What a line plan is asked for: the request, its strategies and policies, and their checks.

use std::f64::consts::PI;

use super::error::PlanError;
use super::time_law::TimeLaw;
use crate::kinematics::{Configuration, Joints, Pose};

/// Largest number of waypoints of one plan.
pub const MAX_WAYPOINTS: usize = 100_000;

/// How the arm angle is chosen along the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmAngleStrategy {
    /// Smooth: a dynamic programme over a grid of arm planes at 49 knots along the path (6 deg
    /// at every fourth knot for all 8 configurations, then 1 deg around that path)
    /// (joined through the arm plane, not the arm angle's reference, so it passes the wrist over
    /// the base axis), minimising joint steps while paying for limit margins below 0.5 rad and
    /// for nearness to the shoulder and wrist singularities, then smoothed inside the band and
    /// checked exactly at every waypoint. `start` fixes the arm angle at the start.
    Continuous {
        /// The arm angle at s = 0, if fixed.
        start: Option<f64>,
    },
    /// The thesis' eqs. (5.4) and (5.5): psi = psi_L + f (psi_U - psi_L) of the feasible
    /// interval under the joint limits, the lowest one at the start and then the one continuing
    /// it.
    Fraction(f64),
    /// At each waypoint the arm angle of largest limit and singularity margin in the band
    /// interval followed.
    MaxMargin,
    /// A constant arm angle.
    Fixed(f64),
}

/// What to do when joint speed limits need more time than asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DurationPolicy {
    /// Lengthen the duration to the smallest that respects the limits, with a warning.
    #[default]
    Stretch,
    /// Refuse the plan (`too_fast`).
    Strict,
}

/// Optional joint speed limits (rad/s, rad/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedLimits {
    /// Largest |dq/dt| per joint (rad/s).
    pub velocity: Option<Joints>,
    /// Largest |d2q/dt2| per joint (rad/s^2).
    pub acceleration: Option<Joints>,
}

/// A straight-line planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRequest {
    /// Start pose.
    pub start: Pose,
    /// Goal pose.
    pub goal: Pose,
    /// Number of waypoints, 2..=MAX_WAYPOINTS.
    pub waypoints: usize,
    /// s(t).
    pub time_law: TimeLaw,
    /// Duration (s), if given.
    pub duration: Option<f64>,
    /// What to do when it is too short.
    pub duration_policy: DurationPolicy,
    /// The configuration, or `None` to choose the best.
    pub configuration: Option<Configuration>,
    /// How to choose the arm angle.
    pub strategy: ArmAngleStrategy,
    /// Joint speed limits.
    pub speed: SpeedLimits,
    /// Whether each waypoint carries its feasible intervals.
    pub include_intervals: bool,
}

impl LineRequest {
    /// A request with the defaults: 100 waypoints, trapezoidal, continuous, any configuration.
    pub fn new(start: Pose, goal: Pose) -> Self {
        LineRequest {
            start,
            goal,
            waypoints: 100,
            time_law: TimeLaw::Trapezoidal,
            duration: None,
            duration_policy: DurationPolicy::Stretch,
            configuration: None,
            strategy: ArmAngleStrategy::Continuous { start: None },
            speed: SpeedLimits::default(),
            include_intervals: false,
        }
    }

    /// The path parameter of each waypoint: the time law at evenly spaced times, the last
    /// exactly 1.
    pub(crate) fn path_parameters(&self) -> Vec<f64> {
        let n = self.waypoints;
        (0..n)
            .map(|k| {
                if k == n - 1 {
                    1.0
                } else {
                    self.time_law.s(k as f64 / (n - 1) as f64)
                }
            })
            .collect()
    }

    /// The path parameter halfway in time between each two waypoints.
    pub(crate) fn middle_parameters(&self) -> Vec<f64> {
        let n = self.waypoints;
        (1..n)
            .map(|k| self.time_law.s((k as f64 - 0.5) / (n - 1) as f64))
            .collect()
    }

    /// Check what the planner needs of the request; the error names the member.
    pub(crate) fn validate(&self) -> Result<(), PlanError> {
        let invalid = |what: &'static str, detail: String| Err(PlanError::Invalid { what, detail });
        if !(2..=MAX_WAYPOINTS).contains(&self.waypoints) {
            return invalid(
                "waypoints",
                format!(
                    "must be within [2, {MAX_WAYPOINTS}], got {}",
                    self.waypoints
                ),
            );
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return invalid(
                    "duration",
                    format!("must be a finite number of seconds > 0, got {d:?}"),
                );
            }
        }
        match self.strategy {
            ArmAngleStrategy::Fraction(f) if !(0.0..=1.0).contains(&f) => {
                return invalid(
                    "arm_angle/fraction",
                    format!("must be within [0, 1], got {f:?}"),
                );
            }
            ArmAngleStrategy::Fixed(v) | ArmAngleStrategy::Continuous { start: Some(v) }
                if !(-PI..=PI).contains(&v) =>
            {
                return invalid(
                    "arm_angle/value",
                    format!("must be within [-pi, pi], got {v:?}"),
                );
            }
            _ => {}
        }
        for (what, limits) in [
            ("robot/joint_velocity_limits", self.speed.velocity),
            ("robot/joint_acceleration_limits", self.speed.acceleration),
        ] {
            if let Some(l) = limits {
                if let Some(j) = l.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                    return invalid(
                        what,
                        format!("joint {}: must be finite and > 0, got {:?}", j + 1, l[j]),
                    );
                }
            }
        }
        Ok(())
    }
}
