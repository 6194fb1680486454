//! The robot models known by name: the arms of the thesis and the KUKA LBR iiwa 7 and 14, with
//! the controller's own joint angles, names, speed and acceleration limits.

use std::f64::consts::PI;

use super::mounted::{JointMap, Robot};
use super::pose::Pose;
use super::robot::{JointLimits, Joints, LinkLengths, Sign};

/// A robot model known by name.
#[derive(Debug, Clone, Copy)]
pub struct Model {
    /// Its name (`robot.model` in the API).
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The DH model (link lengths, and the limits in the model's angles).
    pub links: LinkLengths,
    /// The robot's own joint limits.
    pub limits: JointLimits,
    /// How its joints turn against the DH model's (every built-in model's offsets are 0).
    pub directions: [Sign; 7],
    /// Its joints' names, joint 1 first.
    pub joint_names: [&'static str; 7],
    /// Its largest joint speeds (rad/s), the default of a request's velocity limits.
    pub velocity_limits: Option<Joints>,
    /// Its largest joint accelerations (rad/s^2), the default of a request's acceleration
    /// limits and their ceiling.
    pub acceleration_limits: Option<Joints>,
    /// Its largest joint jerks (rad/s^3), the default of a request's jerk limits.
    pub jerk_limits: Option<Joints>,
}

impl Model {
    /// The robot: its joints, the flange as TCP, its base as the world.
    pub fn robot(&self) -> Robot {
        let joints = JointMap {
            directions: self.directions,
            offsets: [0.0; 7],
        };
        Robot::new(
            self.links,
            self.limits,
            joints,
            Pose::identity(),
            Pose::identity(),
        )
        .expect("the built-in models are valid")
    }
}

const fn deg(d: f64) -> f64 {
    d * PI / 180.0
}

/// Limits of +-d (deg) per joint, in rad.
const fn symmetric(d: [f64; 7]) -> JointLimits {
    let upper = speeds(d);
    let mut lower = upper;
    let mut j = 0;
    while j < 7 {
        lower[j] = -upper[j];
        j += 1;
    }
    JointLimits { lower, upper }
}

/// Per-joint values in deg, in rad.
const fn speeds(d: [f64; 7]) -> Joints {
    let mut r = [0.0; 7];
    let mut j = 0;
    while j < 7 {
        r[j] = deg(d[j]);
        j += 1;
    }
    r
}

/// The LBR iiwa's position limits (deg), the same for the 7 and the 14.
const IIWA_LIMITS: [f64; 7] = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0];

/// The iiwa's joint 4 turns the other way round from the LWA's DH model (its URDF axis is -y
/// where the DH chain's is +y); every other joint turns as the model's.
const IIWA_DIRECTIONS: [Sign; 7] = [
    Sign::Positive,
    Sign::Positive,
    Sign::Positive,
    Sign::Negative,
    Sign::Positive,
    Sign::Positive,
    Sign::Positive,
];

/// The iiwa's joint accelerations (rad/s^2): KUKA publishes none. These are the values of a
/// well-known public configuration of the arm, the MoveIt configurations of the LBR FRI ROS 2
/// stack (lbr_fri_ros2_stack, `lbr_moveit_config/iiwa7_moveit_config` and
/// `iiwa14_moveit_config`, `config/joint_limits.yaml`: 10 rad/s^2 on every joint), whose speeds
/// are the ones below. A user who knows their arm's payload should set their own.
const IIWA_ACCELERATIONS: Joints = [10.0; 7];

const IIWA_NAMES: [&str; 7] = ["A1", "A2", "A3", "A4", "A5", "A6", "A7"];
const LWA_NAMES: [&str; 7] = [
    "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "joint_7",
];

/// The models known by name.
pub const MODELS: [Model; 4] = [
    Model {
        name: "lwa",
        description: "Schunk LWA: link lengths of table 3.1, joint limits of table 5.1",
        links: LinkLengths::LWA,
        limits: JointLimits::TABLE_5_1,
        directions: [Sign::Positive; 7],
        joint_names: LWA_NAMES,
        velocity_limits: None,
        acceleration_limits: None,
        jerk_limits: None,
    },
    Model {
        name: "lwa-strict",
        description: "Schunk LWA with the stricter joint limits of table 5.2 (q6 in [50, 100] deg)",
        links: LinkLengths::LWA,
        limits: JointLimits::TABLE_5_2,
        directions: [Sign::Positive; 7],
        joint_names: LWA_NAMES,
        velocity_limits: None,
        acceleration_limits: None,
        jerk_limits: None,
    },
    Model {
        name: "iiwa7",
        description: "KUKA LBR iiwa 7 R800 with the media flange, in the controller's joint angles (A4 reversed against the DH model)",
        links: LinkLengths {
            base_shoulder: 0.34,
            shoulder_elbow: 0.40,
            elbow_wrist: 0.40,
            wrist_tool: 0.126,
        },
        limits: symmetric(IIWA_LIMITS),
        directions: IIWA_DIRECTIONS,
        joint_names: IIWA_NAMES,
        velocity_limits: Some(speeds([98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0])),
        acceleration_limits: Some(IIWA_ACCELERATIONS),
        jerk_limits: None,
    },
    Model {
        name: "iiwa14",
        description: "KUKA LBR iiwa 14 R820 with the media flange, in the controller's joint angles (A4 reversed against the DH model)",
        links: LinkLengths {
            base_shoulder: 0.36,
            shoulder_elbow: 0.42,
            elbow_wrist: 0.40,
            wrist_tool: 0.126,
        },
        limits: symmetric(IIWA_LIMITS),
        directions: IIWA_DIRECTIONS,
        joint_names: IIWA_NAMES,
        velocity_limits: Some(speeds([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0])),
        acceleration_limits: Some(IIWA_ACCELERATIONS),
        jerk_limits: None,
    },
];

/// The model of this name.
pub fn model(name: &str) -> Option<&'static Model> {
    MODELS.iter().find(|r| r.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::SrsRobot;

    #[test]
    fn the_lwa_models_are_the_thesis_arms() {
        assert_eq!(model("lwa").unwrap().robot().model(), &SrsRobot::LWA);
        assert_eq!(
            model("lwa-strict").unwrap().robot().model(),
            &SrsRobot::LWA_TABLE_5_2
        );
    }

    #[test]
    fn iiwa_limits_are_symmetric_so_the_model_keeps_them() {
        for name in ["iiwa7", "iiwa14"] {
            let m = model(name).unwrap();
            let r = m.robot();
            assert_eq!(r.model().limits(), r.limits());
            assert!((r.limits().upper[6] - 175f64.to_radians()).abs() < 1e-15);
        }
    }
}
