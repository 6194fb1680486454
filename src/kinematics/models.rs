//! The robot models known by name: the arms of the thesis as built in.

use super::robot::SrsRobot;

/// A robot model known by name.
#[derive(Debug, Clone, Copy)]
pub struct Model {
    /// Its name (`robot.model` in the API).
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The model.
    pub robot: SrsRobot,
}

/// The models known by name.
pub const MODELS: [Model; 2] = [
    Model {
        name: "lwa",
        description: "Schunk LWA: link lengths of table 3.1, joint limits of table 5.1",
        robot: SrsRobot::LWA,
    },
    Model {
        name: "lwa-strict",
        description: "Schunk LWA with the stricter joint limits of table 5.2 (q6 in [50, 100] deg)",
        robot: SrsRobot::LWA_TABLE_5_2,
    },
];

/// The model of this name.
pub fn model(name: &str) -> Option<&'static Model> {
    MODELS.iter().find(|r| r.name == name)
}
