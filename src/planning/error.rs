//! The planning layer's error type: why no plan exists, and where.

use thiserror::Error;

use crate::kinematics::Configuration;

/// Why a line cannot be planned. Each failure says where (waypoint index and path parameter s).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The request itself is invalid.
    #[error("{what}: {detail}")]
    Invalid {
        /// Which member, as a path in the request (`arm_angle/value`).
        what: String,
        /// Why.
        detail: String,
    },
    /// The wrist point leaves the arm's reach.
    #[error(
        "waypoint {waypoint} (s = {s:.6}) is out of reach: the wrist point is {distance:.6} m from the shoulder, \
         the arm reaches {inner:.6} to {outer:.6} m"
    )]
    OutOfReach {
        /// First waypoint out of reach.
        waypoint: usize,
        /// Its path parameter.
        s: f64,
        /// Shoulder-wrist distance there (m).
        distance: f64,
        /// Smallest reachable distance (m).
        inner: f64,
        /// Largest reachable distance (m).
        outer: f64,
    },
    /// The elbow angle the path needs leaves joint 4's limits in every admissible configuration.
    #[error(
        "waypoint {waypoint} (s = {s:.6}) needs |q4| = {elbow_angle:.6} rad, outside joint 4's limits [{lower:.6}, {upper:.6}]"
    )]
    ElbowLimit {
        /// First such waypoint.
        waypoint: usize,
        /// Its path parameter.
        s: f64,
        /// |q4| there (rad).
        elbow_angle: f64,
        /// Joint 4's lower limit.
        lower: f64,
        /// Joint 4's upper limit.
        upper: f64,
    },
    /// The feasible arm-angle band of every admissible configuration ends before the goal.
    #[error(
        "the feasible arm-angle band of configuration {configuration} closes at s = {s:.6} (before waypoint {waypoint}); {}",
        closers_then(.joints, .constraints, "close it", "closes it")
    )]
    BandClosed {
        /// The first waypoint at or after the closure.
        waypoint: usize,
        /// Where the band of the configuration that went farthest closes, to 1e-6.
        s: f64,
        /// The joints whose limits close it (1-based).
        joints: Vec<usize>,
        /// The elbow constraints that close it (indices in the request's list).
        constraints: Vec<usize>,
        /// The configuration that went farthest.
        configuration: Configuration,
    },
    /// The strategy's arm angles would make joints jump (through a +-180 deg stop, through a
    /// shoulder or wrist singularity, or with the arm angle held in the thesis' reference where
    /// the wrist passes over the base axis and the reference turns): the steps do not shrink
    /// however finely the motion is sampled (the continuity check halves it down to 1e-6 in s,
    /// whatever the waypoints).
    #[error(
        "the joints {joints:?} of configuration {configuration} would jump at s = {s:.6} (before waypoint {waypoint}): their steps do not shrink however finely the line is sampled (through a joint's +-180 deg stop or a shoulder or wrist singularity); the continuous strategy joins the arm plane instead of the arm angle and tries every configuration"
    )]
    Discontinuous {
        /// The first waypoint after the jump.
        waypoint: usize,
        /// Where the jump is, to 1e-6.
        s: f64,
        /// The joints that jump (1-based).
        joints: Vec<usize>,
        /// The configuration that went farthest.
        configuration: Configuration,
    },
    /// A fixed arm angle leaves the joint limits or violates elbow constraints.
    #[error(
        "arm angle {arm_angle:.6} rad is infeasible at waypoint {waypoint} (s = {s:.6}): {}",
        broken(.joints, .constraints)
    )]
    FixedArmAngleInfeasible {
        /// First infeasible waypoint.
        waypoint: usize,
        /// Its path parameter.
        s: f64,
        /// The arm angle.
        arm_angle: f64,
        /// The joints out of limits there (1-based).
        joints: Vec<usize>,
        /// The elbow constraints violated there (indices).
        constraints: Vec<usize>,
        /// The configuration that went farthest.
        configuration: Configuration,
    },
    /// Joint speed limits need a longer duration (duration policy `strict`).
    #[error(
        "the plan needs at least {minimum_duration:.6} s to respect the joint velocity and acceleration limits, {requested:.6} s was asked for"
    )]
    TooFast {
        /// The shortest admissible duration (s).
        minimum_duration: f64,
        /// The duration asked for (s).
        requested: f64,
    },
    /// The joints given for the start and the goal (or a requested configuration) are in
    /// different configurations: a plan keeps one.
    #[error(
        "the {first_what} is in configuration {first} and the {second_what} in {second}: a plan keeps one configuration"
    )]
    ConfigurationMismatch {
        /// What has the first (`start joints`, `configuration`).
        first_what: &'static str,
        /// Its configuration.
        first: Configuration,
        /// What has the second (`goal joints`, `start joints`).
        second_what: &'static str,
        /// Its configuration.
        second: Configuration,
    },
    /// The goal joints' arm angle cannot be reached: no path in the band from the start gets
    /// there.
    #[error(
        "the goal joints' arm angle is not reached at waypoint {waypoint} (s = {s}) within the band of configuration {configuration}: no arm plane path from the start gets there"
    )]
    GoalArmAngleUnreachable {
        /// The last waypoint.
        waypoint: usize,
        /// 1.
        s: f64,
        /// The configuration of the goal joints.
        configuration: Configuration,
    },
    /// The start breaks a joint limit or an elbow constraint: the start joints given do, or
    /// every arm angle of the start pose does, in every configuration tried. (A start out of
    /// the arm's reach is [`PlanError::OutOfReach`], one whose elbow angle leaves joint 4's
    /// limits [`PlanError::ElbowLimit`]: no arm angle changes those.)
    #[error("the start is infeasible: {0}")]
    StartInfeasible(Infeasible),
    /// The goal breaks a joint limit or an elbow constraint, as [`PlanError::StartInfeasible`]
    /// says of the start.
    #[error("the goal is infeasible: {0}")]
    GoalInfeasible(Infeasible),
    /// The caller cancelled the work.
    #[error("planning was cancelled")]
    Cancelled,
}

/// Why an end of a motion (its start or goal) is infeasible.
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasible {
    /// The joints (1-based) whose limits it breaks, or that leave no arm angle.
    pub joints: Vec<usize>,
    /// The elbow constraints (indices in the request's list) it violates, or that leave no arm
    /// angle.
    pub constraints: Vec<usize>,
    /// The configuration it is in (given joints), or the one configuration tried; None where
    /// every configuration was.
    pub configuration: Option<Configuration>,
    /// What is broken, in words with the numbers.
    pub why: String,
    /// The request member that gives the joints at fault, as a path in the request
    /// (`start/joints`, `segments/2/goal/joints`); None for an end given as a pose.
    pub member: Option<String>,
}

impl std::fmt::Display for Infeasible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.why)
    }
}

impl PlanError {
    /// Where on the line it fails: the first waypoint at or after the failure, and the
    /// configuration that got farthest (None where it fails in every one). None for failures
    /// that are not on the line (the request, the timing).
    pub fn location(&self) -> Option<(usize, Option<Configuration>)> {
        match *self {
            PlanError::OutOfReach { waypoint, .. } | PlanError::ElbowLimit { waypoint, .. } => {
                Some((waypoint, None))
            }
            PlanError::BandClosed {
                waypoint,
                configuration,
                ..
            }
            | PlanError::Discontinuous {
                waypoint,
                configuration,
                ..
            }
            | PlanError::FixedArmAngleInfeasible {
                waypoint,
                configuration,
                ..
            }
            | PlanError::GoalArmAngleUnreachable {
                waypoint,
                configuration,
                ..
            } => Some((waypoint, Some(configuration))),
            // Nothing before an infeasible end is the part of the line a partial plan could
            // keep: the start has nothing before it, and a goal fixes the line's end.
            PlanError::Invalid { .. }
            | PlanError::TooFast { .. }
            | PlanError::ConfigurationMismatch { .. }
            | PlanError::StartInfeasible(_)
            | PlanError::GoalInfeasible(_)
            | PlanError::Cancelled => None,
        }
    }

    /// The s where it fails on the line, for the failures that have a [`PlanError::location`],
    /// and for an infeasible start (0) or goal (1).
    pub fn location_s(&self) -> Option<f64> {
        match *self {
            PlanError::StartInfeasible(_) => Some(0.0),
            PlanError::GoalInfeasible(_) => Some(1.0),
            PlanError::OutOfReach { s, .. }
            | PlanError::ElbowLimit { s, .. }
            | PlanError::BandClosed { s, .. }
            | PlanError::Discontinuous { s, .. }
            | PlanError::FixedArmAngleInfeasible { s, .. }
            | PlanError::GoalArmAngleUnreachable { s, .. } => Some(s),
            _ => None,
        }
    }

    /// The machine-readable code of the failure.
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::Invalid { .. } => "invalid",
            PlanError::OutOfReach { .. } => "out_of_reach",
            PlanError::ElbowLimit { .. } => "elbow_limit",
            PlanError::BandClosed { .. } => "band_closed",
            PlanError::Discontinuous { .. } => "discontinuous",
            PlanError::FixedArmAngleInfeasible { .. } => "fixed_arm_angle_infeasible",
            PlanError::TooFast { .. } => "too_fast",
            PlanError::ConfigurationMismatch { .. } => "configuration_mismatch",
            PlanError::GoalArmAngleUnreachable { .. } => "goal_arm_angle_unreachable",
            PlanError::StartInfeasible(_) => "start_infeasible",
            PlanError::GoalInfeasible(_) => "goal_infeasible",
            PlanError::Cancelled => "cancelled",
        }
    }
}

/// What a fixed arm angle breaks, in words: "joint 3 leaves its limits", "elbow constraint 0 is
/// violated", or both (an empty list is not said).
fn broken(joints: &[usize], constraints: &[usize]) -> String {
    let joints_part = match joints {
        [] => None,
        [j] => Some(format!("joint {j} leaves its limits")),
        _ => Some(format!("{} leave their limits", listed("joint", joints))),
    };
    let constraints_part = match constraints {
        [] => None,
        [c] => Some(format!("elbow constraint {c} is violated")),
        _ => Some(format!(
            "{} are violated",
            listed("elbow constraint", constraints)
        )),
    };
    match (joints_part, constraints_part) {
        (Some(j), Some(c)) => format!("{j} and {c}"),
        (Some(one), None) | (None, Some(one)) => one,
        (None, None) => "it leaves the joint limits or the elbow constraints".into(),
    }
}

/// `items` after `what` in words: "joint 1", "joints 1 and 5", "elbow constraints 0, 2 and 3".
fn listed(what: &str, items: &[usize]) -> String {
    let names: Vec<String> = items.iter().map(usize::to_string).collect();
    let list = match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    };
    let plural = if items.len() > 1 { "s" } else { "" };
    format!("{what}{plural} {list}")
}

/// What closes a band, in words: "the limits of joints 1 and 5", "elbow constraint 0", both,
/// or neither named (an empty list is not said: "elbow constraints [] close it" reads as a
/// cause).
pub(crate) fn closers(joints: &[usize], constraints: &[usize]) -> String {
    match (joints.is_empty(), constraints.is_empty()) {
        (false, true) => format!("the limits of {}", listed("joint", joints)),
        (true, false) => listed("elbow constraint", constraints),
        (false, false) => format!(
            "the limits of {} and {}",
            listed("joint", joints),
            listed("elbow constraint", constraints)
        ),
        (true, true) => "the joint limits and elbow constraints".into(),
    }
}

/// [`closers`] followed by `verb` in its agreement: `plural` after limits or several
/// constraints, `singular` after one constraint alone ("elbow constraint 0 closes it").
pub(crate) fn closers_then(
    joints: &[usize],
    constraints: &[usize],
    plural: &str,
    singular: &str,
) -> String {
    let one = joints.is_empty() && constraints.len() == 1;
    format!(
        "{} {}",
        closers(joints, constraints),
        if one { singular } else { plural }
    )
}

#[cfg(test)]
mod tests {
    use super::{broken, closers, closers_then};

    #[test]
    fn broken_names_only_what_is_broken() {
        assert_eq!(broken(&[3], &[]), "joint 3 leaves its limits");
        assert_eq!(broken(&[], &[0]), "elbow constraint 0 is violated");
        assert_eq!(
            broken(&[3, 5], &[0, 1]),
            "joints 3 and 5 leave their limits and elbow constraints 0 and 1 are violated"
        );
    }

    #[test]
    fn closers_name_only_what_closes() {
        assert_eq!(
            closers_then(&[], &[0], "close it", "closes it"),
            "elbow constraint 0 closes it"
        );
        assert_eq!(
            closers_then(&[2], &[], "close it", "closes it"),
            "the limits of joint 2 close it"
        );
        assert_eq!(
            closers_then(&[], &[0, 1], "close it", "closes it"),
            "elbow constraints 0 and 1 close it"
        );
        assert_eq!(closers(&[1], &[]), "the limits of joint 1");
        assert_eq!(closers(&[1, 5], &[]), "the limits of joints 1 and 5");
        assert_eq!(closers(&[], &[0, 2, 3]), "elbow constraints 0, 2 and 3");
        assert_eq!(
            closers(&[7], &[1]),
            "the limits of joint 7 and elbow constraint 1"
        );
    }
}
