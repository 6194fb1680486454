//! Plans for a [`Robot`]: the line is the TCP's in the world, every joint is the robot's own.
//! The planner itself runs on the DH model and the flange; this is the one place a plan's
//! request goes in and its answer comes out in the robot's terms.

use std::sync::atomic::AtomicBool;

use super::ends::{self, End};
use super::error::Infeasible;
use super::error::PlanError;
use super::line::plan_line_lazy;
use super::plan::LazyPlan;
use super::request::LineRequest;
use crate::kinematics::{Configuration, Robot};

/// Plan the line of `req` for `robot` on the line planner, in the robot's terms (see
/// [`crate::planning::plan_robot_lazy`], which also plans a time-optimal line).
pub(crate) fn plan_in_robot(
    robot: &Robot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    let mut model_req = req.clone();
    model_req.start = robot.tcp_in_base(&req.start);
    model_req.goal = robot.tcp_in_base(&req.goal);
    let base = robot.base().inverse();
    model_req.curve = req
        .curve
        .as_ref()
        .map(|c| std::sync::Arc::new(c.transformed(&base)));
    model_req.tool = *robot.tool();
    model_req.configuration = req.configuration.map(|c| robot.configuration(c));
    model_req.elbow_constraints = robot.constraints_in_base(&req.elbow_constraints);
    // Given joints are checked against the robot's own limits, in its own angles.
    for (end, q) in [
        (End::Start, &req.start_joints),
        (End::Goal, &req.goal_joints),
    ] {
        if let Some(q) = q {
            let outside = robot.limits().violations(q);
            if !outside.is_empty() {
                let c = robot.configuration(Configuration::of(&robot.to_model_joints(q)));
                return Err(ends::outside_limits(end, &outside, c));
            }
        }
    }
    model_req.start_joints = req.start_joints.map(|q| robot.to_model_joints(&q));
    model_req.goal_joints = req.goal_joints.map(|q| robot.to_model_joints(&q));
    let mut lazy =
        plan_line_lazy(robot.model(), &model_req, cancel).map_err(|e| robot_error(robot, e))?;
    let plan = lazy.head_mut();
    plan.configuration = robot.configuration(plan.configuration);
    plan.failure = plan.failure.take().map(|e| robot_error(robot, e));
    // Given joints come back exactly as given (not through the offsets' rounding).
    // (A partial plan stops short of the goal.)
    let goal_joints = req.goal_joints.filter(|_| plan.failure.is_none());
    Ok(lazy.in_robot(*robot, [req.start_joints, goal_joints]))
}

/// A failure in the robot's terms: its configurations, and joint 4's limits its own.
fn robot_error(robot: &Robot, e: PlanError) -> PlanError {
    match e {
        PlanError::ElbowLimit {
            waypoint,
            s,
            elbow_angle,
            ..
        } => PlanError::ElbowLimit {
            waypoint,
            s,
            elbow_angle,
            lower: robot.limits().lower[3],
            upper: robot.limits().upper[3],
        },
        PlanError::BandClosed {
            waypoint,
            s,
            joints,
            constraints,
            configuration,
        } => PlanError::BandClosed {
            waypoint,
            s,
            joints,
            constraints,
            configuration: robot.configuration(configuration),
        },
        PlanError::Discontinuous {
            waypoint,
            s,
            joints,
            configuration,
        } => PlanError::Discontinuous {
            waypoint,
            s,
            joints,
            configuration: robot.configuration(configuration),
        },
        PlanError::FixedArmAngleInfeasible {
            waypoint,
            s,
            arm_angle,
            joints,
            constraints,
            configuration,
        } => PlanError::FixedArmAngleInfeasible {
            waypoint,
            s,
            arm_angle,
            joints,
            constraints,
            configuration: robot.configuration(configuration),
        },
        PlanError::StartInfeasible(why) => PlanError::StartInfeasible(Infeasible {
            configuration: why.configuration.map(|c| robot.configuration(c)),
            ..why
        }),
        PlanError::GoalInfeasible(why) => PlanError::GoalInfeasible(Infeasible {
            configuration: why.configuration.map(|c| robot.configuration(c)),
            ..why
        }),
        other => other,
    }
}
