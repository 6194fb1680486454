//! Plans for a [`Robot`]: the line is the TCP's in the world, every joint is the robot's own.
//! The planner itself runs on the DH model and the flange; this is the one place a plan's
//! request goes in and its answer comes out in the robot's terms.

use std::sync::atomic::AtomicBool;

use super::error::PlanError;
use super::line::{outside_limits, plan_line_lazy};
use super::optimal::plan_time_optimal;
use super::plan::{LazyPlan, Plan, Waypoint};
use super::request::LineRequest;
use crate::kinematics::Robot;

/// Plan the straight TCP line of `req` for `robot`: `req.start` and `req.goal` are TCP poses in
/// the world and `req.configuration` is in the robot's joints (`req.tool` is replaced by the
/// robot's tool). The plan's waypoints carry the TCP poses, the elbow points in the world and
/// the robot's joints; its configuration and those of its failures are the robot's.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use nalgebra::{Matrix3, Vector3};
/// use swivel::kinematics::{Pose, model};
/// use swivel::planning::{LineRequest, plan_robot};
/// let iiwa = model("iiwa7").unwrap().robot();
/// let start = Pose::new(Matrix3::identity(), Vector3::new(0.3, -0.5, 0.4));
/// let goal = Pose::new(Matrix3::identity(), Vector3::new(-0.3, -0.5, 0.4));
/// let plan = plan_robot(&iiwa, &LineRequest::new(start, goal), &AtomicBool::new(false)).unwrap();
/// let middle = &plan.waypoints[50];
/// assert!((iiwa.tcp_pose(&middle.joints).position - middle.pose.position).norm() < 1e-9);
/// ```
pub fn plan_robot(
    robot: &Robot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<Plan, PlanError> {
    plan_robot_lazy(robot, req, cancel).map(LazyPlan::into_plan)
}

/// [`plan_robot`] with the waypoints built when asked for: what an answer written out as it is
/// built, or a stream, holds.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use nalgebra::{Matrix3, Vector3};
/// use swivel::kinematics::{Pose, model};
/// use swivel::planning::{LineRequest, plan_robot, plan_robot_lazy};
/// let iiwa = model("iiwa7").unwrap().robot();
/// let start = Pose::new(Matrix3::identity(), Vector3::new(0.3, -0.5, 0.4));
/// let goal = Pose::new(Matrix3::identity(), Vector3::new(-0.3, -0.5, 0.4));
/// let req = LineRequest::new(start, goal);
/// let lazy = plan_robot_lazy(&iiwa, &req, &AtomicBool::new(false)).unwrap();
/// let plan = plan_robot(&iiwa, &req, &AtomicBool::new(false)).unwrap();
/// assert_eq!(lazy.len(), plan.waypoints.len());
/// assert_eq!(lazy.waypoint(50), plan.waypoints[50]);
/// assert_eq!(lazy.head().summary, plan.summary);
/// ```
pub fn plan_robot_lazy(
    robot: &Robot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<LazyPlan, PlanError> {
    if let Some(limits) = &req.optimal {
        req.validate()?;
        return plan_time_optimal(robot, req, limits, cancel);
    }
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
    for (what, q) in [("start", &req.start_joints), ("goal", &req.goal_joints)] {
        if let Some(q) = q {
            let outside = robot.limits().violations(q);
            if !outside.is_empty() {
                return Err(PlanError::Invalid {
                    what: format!("{what}/joints"),
                    detail: outside_limits(&outside),
                });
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

/// The model's waypoint `w` in `robot`'s terms: the TCP pose and the elbow in the world, the
/// robot's joints and their rates.
pub(crate) fn waypoint_in_robot(robot: &Robot, w: &mut Waypoint) {
    let directions = robot.joint_map().directions.map(|d| d.value());
    w.pose = robot.tcp_in_world(&w.pose);
    w.joints = robot.from_model_joints(&w.joints);
    w.elbow = robot.point_in_world(&w.elbow);
    for (j, d) in directions.iter().enumerate() {
        w.velocities[j] *= d;
        w.accelerations[j] *= d;
    }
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
        other => other,
    }
}
