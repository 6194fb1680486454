//! The robot of a request (a built-in model with optional overrides) and of a response, and
//! its checks.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::ApiError;
use super::schemas::{
    acceleration_limits_schema, joints_schema, model_schema, velocity_limits_schema,
};
use crate::kinematics::{JointLimits, MODELS, Model, SrsRobot, model};
use crate::planning::SpeedLimits;

/// Longest link accepted (m): beyond it squared distances lose their digits.
pub const MAX_LINK: f64 = 100.0;

/// Link lengths (m); each part optional in a request (defaults from `model`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkLengthsDto {
    /// Base to shoulder (d1).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub base_shoulder: Option<f64>,
    /// Shoulder to elbow (d3).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub shoulder_elbow: Option<f64>,
    /// Elbow to wrist (d5).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub elbow_wrist: Option<f64>,
    /// Wrist to flange (d7).
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub wrist_tool: Option<f64>,
}

/// Joint limits (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsDto {
    /// Lower limits of joints 1..7.
    #[schema(schema_with = joints_schema)]
    pub lower: [f64; 7],
    /// Upper limits of joints 1..7.
    #[schema(schema_with = joints_schema)]
    pub upper: [f64; 7],
}

/// The robot of a request; every part optional. Defaults: the LWA of tables 3.1 and 5.1.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotDto {
    /// A named model from `GET /v1/robots` to start from (default `lwa`).
    #[schema(schema_with = model_schema)]
    pub model: Option<String>,
    /// Link lengths replacing the model's.
    pub link_lengths: Option<LinkLengthsDto>,
    /// Joint limits replacing the model's.
    pub joint_limits: Option<JointLimitsDto>,
    /// Largest joint speeds (rad/s, each > 0), used by the trajectory planner.
    #[schema(schema_with = velocity_limits_schema)]
    pub joint_velocity_limits: Option<[f64; 7]>,
    /// Largest joint accelerations (rad/s^2, each > 0), used by the trajectory planner.
    #[schema(schema_with = acceleration_limits_schema)]
    pub joint_acceleration_limits: Option<[f64; 7]>,
}

impl RobotDto {
    /// The robot of an optional `robot` member.
    pub fn resolve(dto: &Option<RobotDto>) -> Result<SrsRobot, ApiError> {
        match dto {
            None => Ok(SrsRobot::LWA),
            Some(d) => d.to_robot("/robot"),
        }
    }

    /// The joint names of an optional `robot` member: `joint_1` to `joint_7`.
    pub fn joint_names(_dto: &Option<RobotDto>) -> [String; 7] {
        std::array::from_fn(|j| format!("joint_{}", j + 1))
    }

    /// The joint speed limits of an optional `robot` member, checked by the planner's rule
    /// (errors point below `/robot`).
    pub fn speed_limits(dto: &Option<RobotDto>) -> Result<SpeedLimits, ApiError> {
        let Some(d) = dto else {
            return Ok(SpeedLimits::default());
        };
        let limits = SpeedLimits {
            velocity: d.joint_velocity_limits,
            acceleration: d.joint_acceleration_limits,
        };
        limits
            .validate()
            .map_err(|e| ApiError::from(e).under("/robot"))?;
        Ok(limits)
    }

    /// The validated robot; errors point below `at`.
    pub fn to_robot(&self, at: &str) -> Result<SrsRobot, ApiError> {
        RobotDto::speed_limits(&Some(self.clone()))?;
        let base = match &self.model {
            None => SrsRobot::LWA,
            Some(name) => model(name).map(|r| r.robot).ok_or_else(|| {
                let known: Vec<&str> = MODELS.iter().map(|r| r.name).collect();
                ApiError::invalid(
                    format!("{at}/model"),
                    format!("unknown model {name:?}; known: {known:?}"),
                )
            })?,
        };
        let mut links = *base.links();
        if let Some(l) = &self.link_lengths {
            links.base_shoulder = l.base_shoulder.unwrap_or(links.base_shoulder);
            links.shoulder_elbow = l.shoulder_elbow.unwrap_or(links.shoulder_elbow);
            links.elbow_wrist = l.elbow_wrist.unwrap_or(links.elbow_wrist);
            links.wrist_tool = l.wrist_tool.unwrap_or(links.wrist_tool);
            for (name, value) in [
                ("base_shoulder", l.base_shoulder),
                ("shoulder_elbow", l.shoulder_elbow),
                ("elbow_wrist", l.elbow_wrist),
                ("wrist_tool", l.wrist_tool),
            ] {
                if let Some(v) = value.filter(|v| *v > MAX_LINK) {
                    return Err(ApiError::invalid(
                        format!("{at}/link_lengths/{name}"),
                        format!("must be at most {MAX_LINK} m, got {v:?}"),
                    ));
                }
            }
        }
        let limits = match &self.joint_limits {
            Some(l) => JointLimits {
                lower: l.lower,
                upper: l.upper,
            },
            None => *base.limits(),
        };
        SrsRobot::new(links, limits).map_err(|e| ApiError::from(e).under(at))
    }
}

/// A robot model in a response.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RobotOut {
    /// Name to use as `robot.model`.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Link lengths (m).
    pub link_lengths: LinkLengthsOut,
    /// Joint limits (rad).
    pub joint_limits: JointLimitsDto,
}

/// Link lengths in a response (m).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct LinkLengthsOut {
    /// d1.
    pub base_shoulder: f64,
    /// d3.
    pub shoulder_elbow: f64,
    /// d5.
    pub elbow_wrist: f64,
    /// d7.
    pub wrist_tool: f64,
}

impl From<&Model> for RobotOut {
    fn from(r: &Model) -> Self {
        let l = r.robot.links();
        RobotOut {
            name: r.name.into(),
            description: r.description.into(),
            link_lengths: LinkLengthsOut {
                base_shoulder: l.base_shoulder,
                shoulder_elbow: l.shoulder_elbow,
                elbow_wrist: l.elbow_wrist,
                wrist_tool: l.wrist_tool,
            },
            joint_limits: JointLimitsDto {
                lower: r.robot.limits().lower,
                upper: r.robot.limits().upper,
            },
        }
    }
}
