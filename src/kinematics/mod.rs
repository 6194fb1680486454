//! The kinematics of a 7-axis SRS arm, after the thesis' chapters 3-5: plain types, `f64` and
//! nalgebra, no web. The closed forms run on [`SrsRobot`], the DH model; [`Robot`] is the
//! robot a user owns (its own joint angles, tool and base) and maps to and from the model.

mod angle;
mod chain;
mod constraints;
mod error;
mod feasible;
mod forward;
mod intervals;
mod inverse;
mod models;
mod mounted;
mod nearest;
mod pose;
mod readable;
mod reference;
mod robot;
mod symmetry;
#[cfg(test)]
pub(crate) mod test_draws;
pub(crate) mod trig;
mod workspace;

pub(crate) use angle::lift;
pub use angle::{wrap_angle, wrap_to_circle};
pub use chain::{CHAIN_TOLERANCE, Chain, ChainError, ChainJoint, SrsChain, srs_from_chain};
pub use constraints::{
    CLEARANCE_SCALE, ConstraintError, ConstraintsAt, ElbowConstraint, ElbowConstraints,
    MAX_CONSTRAINTS, MAX_EXTENT, Parts,
};
pub use error::KinematicsError;
pub use feasible::{
    Cause, ConstrainedSet, Extreme, FeasibleSet, JointFeasibility, JointKind, NoSolution, Profile,
    Removed, best_arm_angle, best_arm_angle_within, best_solution, elbow_limit, feasible_intervals,
    feasible_set, feasible_set_within, no_solution_reason,
};
pub(crate) use feasible::{joint_intervals, max_margin_in_with};
pub use forward::{
    ArmPoints, ArmState, ForwardSolution, Matrix6x7, NEAR_STRETCHED, SINGULARITY_THRESHOLD,
    STRETCHED_THRESHOLD, Singularities, SingularityMeasure, arm_angle, arm_plane_angle, arm_state,
    flange_pose, forward, residual,
};
pub use intervals::{Arc, Interval, IntervalSet};
pub(crate) use inverse::JointForm;
pub use inverse::{ArmAngleIk, ElbowCircle};
pub use models::{MODELS, Model, model};
pub use mounted::{JointMap, Robot};
pub use nearest::{Nearest, joint_distance};
pub use pose::{
    CheckedPose, Pose, QUATERNION_NORM_TOLERANCE, ROTATION_PROJECT_TOLERANCE,
    ROTATION_REFUSE_TOLERANCE, rotation_angle,
};
pub use readable::Readable;
pub use reference::{OutOfReach, REACH_TOLERANCE};
pub use robot::{
    Configuration, J1, J2, J3, J4, J5, J6, J7, JointLimits, Joints, LIMIT_TOLERANCE,
    LimitViolation, LinkLengths, Sign, SrsRobot,
};
pub use symmetry::{feasible_intervals_all, feasible_sets_all};
pub use workspace::{Workspace, workspace, workspace_until};
