//! What a line plan is asked for: the request, its strategies and policies, and their checks.

use std::f64::consts::PI;
use std::sync::Arc;

use super::curve::Curve;
use super::error::PlanError;
use super::limits::Limits;
use super::path::LinePath;
use super::stop_margin::StopMargin;
use super::time_law::{LineTiming, TimeLaw};
use crate::kinematics::{Configuration, ElbowConstraints, Joints, Pose, SrsRobot, flange_pose};

/// Largest number of waypoints of one plan.
pub const MAX_WAYPOINTS: usize = 100_000;
/// Shortest duration accepted (s): shorter ones put accelerations past any float.
pub const MIN_DURATION: f64 = 1e-3;
/// Longest duration accepted (s): eleven and a half days.
pub const MAX_DURATION: f64 = 1e6;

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

impl ArmAngleStrategy {
    /// The member (below the request: `arm_angle/fraction` or `arm_angle/value`) whose number
    /// is out of its range, and why; None if both are in range.
    pub(crate) fn out_of_range(&self) -> Option<(&'static str, String)> {
        match *self {
            ArmAngleStrategy::Fraction(f) if !(0.0..=1.0).contains(&f) => Some((
                "arm_angle/fraction",
                format!("must be within [0, 1], got {f:?}"),
            )),
            ArmAngleStrategy::Fixed(v) | ArmAngleStrategy::Continuous { start: Some(v) }
                if !(-PI..=PI).contains(&v) =>
            {
                Some((
                    "arm_angle/value",
                    format!("must be within [-pi, pi], got {v:?}"),
                ))
            }
            _ => None,
        }
    }
}

impl Default for ArmAngleStrategy {
    /// Continuous, its start free.
    fn default() -> Self {
        ArmAngleStrategy::Continuous { start: None }
    }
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

/// A straight-line planning request.
#[derive(Debug, Clone, PartialEq)]
pub struct LineRequest {
    /// Start pose of the TCP.
    pub start: Pose,
    /// Goal pose of the TCP.
    pub goal: Pose,
    /// The TCP relative to the flange (identity: the flange): the line is the TCP's, and the
    /// flange follows it wherever the tool puts it.
    pub tool: Pose,
    /// Number of waypoints, 2..=MAX_WAYPOINTS.
    pub waypoints: usize,
    /// How the line is timed: a thesis time law, or time-optimally.
    pub timing: LineTiming,
    /// Duration (s) of a line timed by a law, if given.
    pub duration: Option<f64>,
    /// What to do when it is too short.
    pub duration_policy: DurationPolicy,
    /// The configuration, or `None` to choose the best.
    pub configuration: Option<Configuration>,
    /// How to choose the arm angle.
    pub strategy: ArmAngleStrategy,
    /// The limits the line keeps: under a thesis time law the joints' velocity and
    /// acceleration limits (the duration stretched to them; a jerk or TCP limit is refused
    /// there: [`crate::planning::Resolved::for_line`] says which a law keeps), under
    /// `LineTiming::TimeOptimal` every one.
    pub limits: Limits,
    /// The robot's joints at the start, when the line starts from them (`start` is then their
    /// pose): the first waypoint's joints are these, in their configuration, at their arm
    /// angle.
    pub start_joints: Option<Joints>,
    /// The joints at the goal, when it is given by them (`goal` is then their pose): the last
    /// waypoint's joints are these.
    pub goal_joints: Option<Joints>,
    /// Whether a line that fails part of the way is planned as far as it goes: the plan's
    /// [`crate::planning::Plan::fraction`] and [`crate::planning::Plan::failure`] say how far
    /// and why.
    pub allow_partial: bool,
    /// Constraints on the elbow and the links, in the frame of `start` and `goal` (the model's
    /// base for [`crate::planning::plan_line`], the world for [`crate::planning::plan_robot`]):
    /// every waypoint satisfies them, and the band every strategy follows is the constrained one.
    pub elbow_constraints: ElbowConstraints,
    /// The path parameters of the waypoints, when they are given (strictly increasing from 0
    /// to 1, as many as `waypoints`) instead of the time law's at evenly spaced times: a
    /// sequence samples a line where its own timing puts the samples.
    pub path_parameters: Option<Vec<f64>>,
    /// The curve the TCP follows from `start` to `goal` (its ends), when not the straight line
    /// between them: an arc, or a chain of lines and arcs joined by blends (a sequence's).
    pub curve: Option<Arc<Curve>>,
    /// How far the ends the planner chooses (the goal's arm angle, and the start's when the
    /// start is a pose) keep off the joint limits and the elbow constraints, where the pose
    /// allows it (the continuous strategy; the others' rules choose the arm angle).
    pub stop_margin: StopMargin,
}

impl LineRequest {
    /// A request with the defaults: 100 waypoints, trapezoidal, continuous, any configuration.
    pub fn new(start: Pose, goal: Pose) -> Self {
        LineRequest {
            start,
            goal,
            tool: Pose::identity(),
            waypoints: 100,
            timing: LineTiming::default(),
            duration: None,
            duration_policy: DurationPolicy::Stretch,
            configuration: None,
            strategy: ArmAngleStrategy::default(),
            limits: Limits::default(),
            start_joints: None,
            goal_joints: None,
            allow_partial: false,
            elbow_constraints: ElbowConstraints::none(),
            path_parameters: None,
            curve: None,
            stop_margin: StopMargin::default(),
        }
    }

    /// The TCP's path: the curve if there is one, else the line from `start` to `goal`.
    pub(crate) fn path(&self) -> LinePath {
        match &self.curve {
            Some(curve) => LinePath::along(curve.clone(), &self.tool),
            None => LinePath::with_tool(self.start, self.goal, &self.tool),
        }
    }

    /// This request with its waypoints at the path parameters `s` (strictly increasing from 0
    /// to 1): as many waypoints as there are of them.
    pub fn at_path_parameters(mut self, s: Vec<f64>) -> Self {
        self.waypoints = s.len();
        self.path_parameters = Some(s);
        self
    }

    /// This request starting from the model's joints `q` (and their TCP pose for `robot`,
    /// with this request's `tool`: set it first).
    ///
    /// ```
    /// use std::sync::atomic::AtomicBool;
    /// use swivel::kinematics::SrsRobot;
    /// use swivel::planning::{LineRequest, plan_line};
    /// let (robot, q) = (SrsRobot::LWA, [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]);
    /// let goal = [0.6, 0.9, -0.1, 1.0, 0.2, 1.1, 0.3];
    /// let pose = swivel::kinematics::flange_pose(&robot, &q);
    /// let req = LineRequest::new(pose, pose)
    ///     .from_start_joints(&robot, q)
    ///     .to_goal_joints(&robot, goal);
    /// let plan = plan_line(&robot, &req, &AtomicBool::new(false)).unwrap();
    /// assert_eq!(plan.waypoints[0].joints, q);
    /// assert_eq!(plan.waypoints[plan.waypoints.len() - 1].joints, goal);
    /// ```
    pub fn from_start_joints(mut self, robot: &SrsRobot, q: Joints) -> Self {
        self.start = flange_pose(robot, &q).compose(&self.tool);
        self.start_joints = Some(q);
        self
    }

    /// This request ending at the model's joints `q` (and their TCP pose for `robot`, with
    /// this request's `tool`).
    pub fn to_goal_joints(mut self, robot: &SrsRobot, q: Joints) -> Self {
        self.goal = flange_pose(robot, &q).compose(&self.tool);
        self.goal_joints = Some(q);
        self
    }

    /// The path parameter of each waypoint: `law` at evenly spaced times, the last exactly 1.
    pub(crate) fn path_parameters(&self, law: TimeLaw) -> Vec<f64> {
        if let Some(s) = &self.path_parameters {
            return s.clone();
        }
        let n = self.waypoints;
        (0..n)
            .map(|k| {
                if k == n - 1 {
                    1.0
                } else {
                    law.s(k as f64 / (n - 1) as f64)
                }
            })
            .collect()
    }

    /// The path parameter halfway in time (by `law`) between each two waypoints (halfway in s
    /// between given path parameters).
    pub(crate) fn middle_parameters(&self, law: TimeLaw) -> Vec<f64> {
        if let Some(s) = &self.path_parameters {
            return s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        }
        let n = self.waypoints;
        (1..n)
            .map(|k| law.s((k as f64 - 0.5) / (n - 1) as f64))
            .collect()
    }

    /// Check what the planner needs of the request; the error names the member (a path in
    /// the request: `arm_angle/value`, `limits/joint_velocity/3`).
    pub fn validate(&self) -> Result<(), PlanError> {
        let invalid = |what: &str, detail: String| {
            Err(PlanError::Invalid {
                what: what.to_string(),
                detail,
            })
        };
        if !(2..=MAX_WAYPOINTS).contains(&self.waypoints) {
            return invalid(
                "waypoints",
                format!(
                    "must be within [2, {MAX_WAYPOINTS}], got {}",
                    self.waypoints
                ),
            );
        }
        self.stop_margin.validate()?;
        if let Some(s) = &self.path_parameters {
            let increasing = s.windows(2).all(|w| w[1] > w[0]);
            if s.len() != self.waypoints || s[0] != 0.0 || s[s.len() - 1] != 1.0 || !increasing {
                return invalid(
                    "path_parameters",
                    format!(
                        "must be {} strictly increasing values from 0 to 1",
                        self.waypoints
                    ),
                );
            }
        }
        if let Some(d) = self.duration {
            if !(MIN_DURATION..=MAX_DURATION).contains(&d) {
                return invalid(
                    "duration",
                    format!("must be within [{MIN_DURATION}, {MAX_DURATION}] s, got {d:?}"),
                );
            }
        }
        self.limits.validate()?;
        if let LineTiming::Law(law) = self.timing {
            if let Some((what, detail)) = self.limits.unkept_by(law) {
                return invalid(&what, detail);
            }
        }
        if let Some((what, detail)) = self.strategy.out_of_range() {
            return invalid(what, detail);
        }
        if self.timing == LineTiming::TimeOptimal {
            if self.duration.is_some() {
                return invalid(
                    "duration",
                    "a time-optimal line takes the shortest duration its limits allow: give no duration"
                        .into(),
                );
            }
            if !matches!(self.strategy, ArmAngleStrategy::Continuous { start: None }) {
                return invalid(
                    "arm_angle/strategy",
                    "a time-optimal line is planned as a sequence's LIN, on the continuous strategy from its start"
                        .into(),
                );
            }
            if self.configuration.is_some() && self.start_joints.is_none() {
                return invalid(
                    "configuration",
                    "a time-optimal line from a pose chooses its configuration as a sequence's first LIN does: give start joints in the configuration wanted"
                        .into(),
                );
            }
            if self.path_parameters.is_some() || self.curve.is_some() {
                return invalid(
                    "time_scaling",
                    "a time-optimal line is a straight line sampled evenly in time".into(),
                );
            }
        }
        Ok(())
    }
}
