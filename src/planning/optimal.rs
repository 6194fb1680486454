//! A time-optimal line: the line planned and timed as a sequence of one LIN (the same joint
//! path, the same timing), its waypoints evenly spaced in time over the optimal duration.

use std::sync::atomic::AtomicBool;

use super::band::GuardedLimits;
use super::error::PlanError;
use super::plan::{LazyPlan, Plan};
use super::request::LineRequest;
use super::request::MAX_WAYPOINTS;
use super::sequence::{
    MAX_SAMPLE_TIME, Segment, SequenceError, SequenceRequest, Target, sample_sequence,
    time_sequence,
};
use crate::kinematics::Robot;

/// Plan the line of `req` (TCP poses in the world, the robot's joints, as
/// [`crate::planning::plan_robot`] takes it) time-optimally under its `limits`.
pub(crate) fn plan_time_optimal(
    robot: &Robot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    let limits = &req.limits;
    let rates = limits.rates()?;
    let target = |pose, joints| match joints {
        Some(q) => Target::Joints(q),
        None => Target::Pose(pose),
    };
    let sequence = SequenceRequest {
        // Its samples are the line's waypoints, evenly spaced in time; the sample time only
        // bounds how long the timing may be (MAX_WAYPOINTS of them).
        sample_time: MAX_SAMPLE_TIME,
        jerk: limits.jerk,
        cartesian: limits.cartesian,
        elbow_constraints: req.elbow_constraints.clone(),
        arm_angle: req.strategy,
        allow_partial: req.allow_partial,
        ..SequenceRequest::new(
            target(req.start, req.start_joints),
            vec![Segment::Lin {
                goal: target(req.goal, req.goal_joints),
                blend_radius: None,
            }],
            rates,
        )
    };
    let timed = time_sequence(robot, &sequence, cancel).map_err(line_error)?;
    if timed.optimal_duration() == 0.0 {
        return Err(PlanError::Invalid {
            what: "goal".into(),
            detail: "the goal is where the line starts: a time-optimal line has no motion to time"
                .into(),
        });
    }
    let plan = sample_sequence(robot, &timed.evenly(req.waypoints), cancel).map_err(line_error)?;
    if let (Some(asked), Some(_)) = (req.configuration, req.start_joints) {
        if asked != plan.configuration {
            return Err(PlanError::ConfigurationMismatch {
                first_what: "configuration",
                first: asked,
                second_what: "start joints",
                second: plan.configuration,
            });
        }
    }
    let model = robot.model();
    let head = Plan {
        configuration: plan.configuration,
        duration: plan.duration,
        warnings: Vec::new(),
        waypoints: Vec::new(),
        summary: plan.summary,
        band_limits: *GuardedLimits::new(model.limits()).get(),
        fraction: plan.fraction,
        failure: plan.failure.map(line_error),
        band_constraints: robot.constraints_in_base(&req.elbow_constraints),
    };
    Ok(LazyPlan::built(
        head,
        plan.waypoints.into_iter().map(|w| w.waypoint).collect(),
    ))
}

/// The sequence planner's error for its one LIN, as the line's.
fn line_error(e: SequenceError) -> PlanError {
    match e {
        SequenceError::Segment { error, .. } => error,
        SequenceError::Cancelled => PlanError::Cancelled,
        // The LIN's own members are the line's; its sampling is the line's waypoints.
        SequenceError::Invalid { what, detail } => PlanError::Invalid {
            what: match what.as_str() {
                "segments/0" => "time_scaling".into(),
                "sample_time" => "waypoints".into(),
                _ => what
                    .strip_prefix("segments/0/")
                    .map_or_else(|| what.clone(), String::from),
            },
            detail,
        },
        SequenceError::TooManySamples { duration, .. } => PlanError::Invalid {
            what: "limits".into(),
            detail: format!(
                "the time-optimal line takes {duration:.0} s under these limits: longer than the {:.0} s a time-optimal line may take",
                MAX_WAYPOINTS as f64 * MAX_SAMPLE_TIME
            ),
        },
        other => PlanError::Invalid {
            what: "goal".into(),
            detail: other.to_string(),
        },
    }
}
