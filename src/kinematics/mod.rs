//! The kinematics of a 7-axis SRS arm, after the thesis' chapters 3-5: plain types, `f64` and
//! nalgebra, no web.

mod error;
mod feasible;
mod forward;
mod intervals;
mod inverse;
mod pose;
mod robot;
mod trig;
mod workspace;

pub use error::KinematicsError;
pub use feasible::{
    Extreme, FeasibleSet, JointFeasibility, JointKind, NoSolution, Profile, best_arm_angle,
    best_solution, feasible_intervals, feasible_set, joint_intervals, margin_at, max_margin_in,
    no_solution_reason,
};
pub use forward::{
    ArmPoints, ForwardSolution, Frames, Matrix6x7, SINGULARITY_THRESHOLD, STRETCHED_THRESHOLD,
    Singularities, SingularityMeasure, arm_angle, flange_pose, forward,
};
pub use intervals::{Interval, IntervalSet, Roots, TrigForm, wrap_to_circle};
pub use inverse::{ArmAngleIk, JointForm, OutOfReach, REACH_TOLERANCE, Reference, residual};
pub use pose::{
    CheckedPose, Pose, QUATERNION_NORM_TOLERANCE, ROTATION_PROJECT_TOLERANCE,
    ROTATION_REFUSE_TOLERANCE, rotation_angle,
};
pub use robot::{
    Configuration, J1, J2, J3, J4, J5, J6, J7, JointLimits, Joints, LIMIT_TOLERANCE,
    LimitViolation, LinkLengths, Sign, SrsRobot, wrap_angle,
};
pub use workspace::{Workspace, workspace, workspace_until};
