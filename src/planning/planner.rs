//! The entry of line planning for a [`Robot`]: the thesis' time laws on the line planner, or a
//! time-optimal line on the sequence planner's timing; either way the line is the TCP's in the
//! world and every joint the robot's own.

use std::sync::atomic::AtomicBool;

use super::error::PlanError;
use super::line::plan_line_lazy;
use super::optimal::plan_time_optimal;
use super::plan::{LazyPlan, Plan};
use super::request::LineRequest;
use super::robot::plan_in_robot;
use super::time_law::LineTiming;
use crate::kinematics::{Robot, SrsRobot};

/// Plan the straight line of `req` for the model `robot` (`req.start` and `req.goal` are TCP
/// poses in its base, with `req.tool`, and its joints the model's); `cancel` stops the work
/// early.
///
/// ```
/// use std::sync::atomic::AtomicBool;
/// use nalgebra::{Matrix3, Vector3};
/// use swivel::kinematics::{Pose, SrsRobot};
/// use swivel::planning::{LineRequest, plan_line};
/// let start = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
/// let goal = Pose::new(Matrix3::identity(), Vector3::new(-0.2, -0.6, 0.3));
/// let plan = plan_line(&SrsRobot::LWA, &LineRequest::new(start, goal), &AtomicBool::new(false)).unwrap();
/// assert_eq!(plan.waypoints.len(), 100);
/// assert!(plan.summary.max_position_error < 1e-9);
/// assert!(plan.summary.max_joint_step < 0.05);
/// ```
pub fn plan_line(
    robot: &SrsRobot,
    req: &LineRequest,
    cancel: &AtomicBool,
) -> Result<Plan, PlanError> {
    match req.timing {
        LineTiming::Law(_) => plan_line_lazy(robot, req, cancel),
        LineTiming::TimeOptimal => {
            req.validate()?;
            // The model as the robot with the request's tool: the TCP's line in the model's
            // base, on the sequence planner's timing.
            let robot = Robot::from(*robot).with_tool(req.tool);
            plan_time_optimal(&robot, req, cancel)
        }
    }
    .map(LazyPlan::into_plan)
}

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
    match req.timing {
        LineTiming::Law(_) => plan_in_robot(robot, req, cancel),
        LineTiming::TimeOptimal => {
            req.validate()?;
            plan_time_optimal(robot, req, cancel)
        }
    }
}
