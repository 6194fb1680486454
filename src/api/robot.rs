//! The robot of a request (a built-in model with optional overrides) and of a response, and
//! its checks.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use std::f64::consts::PI;

use super::error::ApiError;
use super::pose::PoseIn;
use super::schemas::{
    acceleration_limits_schema, directions_schema, jerk_limits_schema, joints_schema, model_schema,
    names_schema, offsets_schema, velocity_limits_schema,
};
use crate::kinematics::{
    JointLimits, JointMap, LinkLengths, MODELS, Model, Pose, Robot, Sign, SrsRobot, model,
};
use crate::planning::RobotRates;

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
/// With `joint_directions` and `joint_offsets` every joint in and out is the robot's own
/// (`q_dh = direction * q + offset` is the DH model's); with `tool` and `base` every pose in and
/// out is the TCP in the world, and every point is in the world.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotDto {
    /// A named model from `GET /v1/robots` to start from (default `lwa`).
    #[schema(schema_with = model_schema)]
    pub model: Option<String>,
    /// Link lengths replacing the model's.
    pub link_lengths: Option<LinkLengthsDto>,
    /// Joint limits (the robot's own angles) replacing the model's.
    pub joint_limits: Option<JointLimitsDto>,
    /// Largest joint speeds (rad/s, each > 0): the robot's own, which no plan exceeds (a
    /// request's `limits` above them are held to them), and the default of
    /// `limits.joint_velocity`. Default: the model's (`GET /v1/robots`), none for the LWA.
    #[schema(schema_with = velocity_limits_schema)]
    pub joint_velocity_limits: Option<[f64; 7]>,
    /// Largest joint accelerations (rad/s^2, each > 0), as `joint_velocity_limits`. Default:
    /// the model's (the iiwa's), none for the LWA.
    #[schema(schema_with = acceleration_limits_schema)]
    pub joint_acceleration_limits: Option<[f64; 7]>,
    /// Largest joint jerks (rad/s^3, each > 0), as `joint_velocity_limits`. Default: the
    /// model's (none for the built-in models).
    #[schema(schema_with = jerk_limits_schema)]
    pub joint_jerk_limits: Option<[f64; 7]>,
    /// Per joint 1 (turns as the DH model's joint) or -1 (the other way round), replacing the
    /// model's (the iiwa's joint 4 is -1).
    #[schema(schema_with = directions_schema)]
    pub joint_directions: Option<[f64; 7]>,
    /// Per joint the DH model's angle at the robot's zero (rad), replacing the model's (all 0).
    /// With an offset, a joint's limits in the model's angles must stay within [-pi, pi].
    #[schema(schema_with = offsets_schema)]
    pub joint_offsets: Option<[f64; 7]>,
    /// The joints' names, joint 1 first (as the model or the URDF calls them); informational.
    #[schema(schema_with = names_schema)]
    pub joint_names: Option<[String; 7]>,
    /// The TCP relative to the flange (default: the flange). Its rotation must be a rotation
    /// to 1e-9 (no projection).
    pub tool: Option<PoseIn>,
    /// The robot's base relative to the world (default: the world). Its rotation must be a
    /// rotation to 1e-9.
    pub base: Option<PoseIn>,
}

impl RobotDto {
    /// The robot of an optional `robot` member.
    pub fn resolve(dto: &Option<RobotDto>) -> Result<Robot, ApiError> {
        match dto {
            None => Ok(Robot::from(SrsRobot::LWA)),
            Some(d) => d.to_robot("/robot"),
        }
    }

    /// The joint names of an optional `robot` member: its own `joint_names`, else its
    /// model's (`joint_1` .. `joint_7` for the LWA, `A1` .. `A7` for the iiwa).
    pub fn joint_names(dto: &Option<RobotDto>) -> [String; 7] {
        let d = dto.as_ref();
        if let Some(names) = d.and_then(|d| d.joint_names.clone()) {
            return names;
        }
        let m = d
            .and_then(|d| d.model.as_deref())
            .and_then(model)
            .unwrap_or(&MODELS[0]);
        m.joint_names.map(String::from)
    }

    /// The robot's own joint rate limits of an optional `robot` member (each its own, else
    /// its model's), checked by the planner's rule (errors point below `at`, where the member
    /// is).
    pub fn rates(dto: &Option<RobotDto>, at: &str) -> Result<RobotRates, ApiError> {
        match dto {
            Some(d) => d.own_rates(at),
            None => Ok(model_rates(&MODELS[0])),
        }
    }

    /// This robot's own joint rate limits, as [`RobotDto::rates`].
    fn own_rates(&self, at: &str) -> Result<RobotRates, ApiError> {
        let model = self
            .model
            .as_deref()
            .and_then(model)
            .map_or_else(RobotRates::default, model_rates);
        let rates = RobotRates {
            velocity: self.joint_velocity_limits.or(model.velocity),
            acceleration: self.joint_acceleration_limits.or(model.acceleration),
            jerk: self.joint_jerk_limits.or(model.jerk),
        };
        rates.validate().map_err(|e| ApiError::from(e).under(at))?;
        Ok(rates)
    }

    /// The model this description starts from; errors point below `at`.
    fn base_model(&self, at: &str) -> Result<&'static Model, ApiError> {
        let name = self.model.as_deref().unwrap_or("lwa");
        model(name).ok_or_else(|| {
            let known: Vec<&str> = MODELS.iter().map(|r| r.name).collect();
            ApiError::invalid(
                format!("{at}/model"),
                format!("unknown model {name:?}; known: {known:?}"),
            )
        })
    }

    /// The validated robot; errors point below `at`.
    pub fn to_robot(&self, at: &str) -> Result<Robot, ApiError> {
        self.own_rates(at)?;
        let base_model = self.base_model(at)?;
        let mut links = base_model.links;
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
            None => base_model.limits,
        };
        let mut joints = JointMap {
            directions: base_model.directions,
            offsets: [0.0; 7],
        };
        if let Some(d) = self.joint_directions {
            for (j, &v) in d.iter().enumerate() {
                joints.directions[j] = match v {
                    1.0 => Sign::Positive,
                    -1.0 => Sign::Negative,
                    _ => {
                        return Err(ApiError::invalid(
                            format!("{at}/joint_directions/{j}"),
                            format!("must be 1 or -1, got {v:?}"),
                        ));
                    }
                };
            }
        }
        if let Some(o) = self.joint_offsets {
            if let Some(j) = o.iter().position(|v| !(-PI..=PI).contains(v)) {
                return Err(ApiError::invalid(
                    format!("{at}/joint_offsets/{j}"),
                    format!("must be within [-pi, pi], got {:?}", o[j]),
                ));
            }
            joints.offsets = o;
        }
        if let Some(names) = &self.joint_names {
            if let Some(j) = names
                .iter()
                .position(|n| n.is_empty() || n.chars().count() > MAX_NAME)
            {
                return Err(ApiError::invalid(
                    format!("{at}/joint_names/{j}"),
                    format!("must be 1 to {MAX_NAME} characters long"),
                ));
            }
            // A JointTrajectory names each joint once: a controller matches them by name.
            for j in 1..7 {
                if let Some(i) = names[..j].iter().position(|n| *n == names[j]) {
                    return Err(ApiError::invalid(
                        format!("{at}/joint_names/{j}"),
                        format!(
                            "{:?} is joint_names/{i}'s name too: each joint needs its own",
                            names[j]
                        ),
                    ));
                }
            }
        }
        let frame = |pose: &Option<PoseIn>, name: &str| -> Result<Pose, ApiError> {
            let Some(p) = pose else {
                return Ok(Pose::identity());
            };
            let pointer = format!("{at}/{name}");
            let checked = p.to_pose(&pointer)?;
            match checked.warning {
                None => Ok(checked.pose),
                Some(w) => Err(ApiError::invalid(
                    pointer,
                    format!("a robot's {name} frame is used as given, so it must be exact: {w}"),
                )),
            }
        };
        let tool = frame(&self.tool, "tool")?;
        let base = frame(&self.base, "base")?;
        Robot::new(links, limits, joints, tool, base).map_err(|e| ApiError::from(e).under(at))
    }
}

/// A built-in model's own joint rate limits.
fn model_rates(m: &Model) -> RobotRates {
    RobotRates {
        velocity: m.velocity_limits,
        acceleration: m.acceleration_limits,
        jerk: m.jerk_limits,
    }
}

/// Longest joint name accepted (characters).
pub const MAX_NAME: usize = 64;

/// A robot model in a response: a robot description (every member a request's `robot`
/// takes) with its name.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RobotOut {
    /// Name to use as `robot.model`.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Link lengths (m).
    pub link_lengths: LinkLengthsOut,
    /// Joint limits (rad, the robot's own angles).
    pub joint_limits: JointLimitsDto,
    /// Per joint 1 or -1: whether it turns as the DH model's joint.
    pub joint_directions: [f64; 7],
    /// Per joint the DH model's angle at the robot's zero (rad).
    pub joint_offsets: [f64; 7],
    /// The joints' names.
    pub joint_names: [String; 7],
    /// Largest joint speeds (rad/s), the default of `robot.joint_velocity_limits`; null when
    /// the model has none.
    pub joint_velocity_limits: Option<[f64; 7]>,
    /// Largest joint accelerations (rad/s^2), the default of
    /// `robot.joint_acceleration_limits`; null when the model has none.
    pub joint_acceleration_limits: Option<[f64; 7]>,
    /// Largest joint jerks (rad/s^3), the default of `robot.joint_jerk_limits`; null when the
    /// model has none.
    pub joint_jerk_limits: Option<[f64; 7]>,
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

impl From<&LinkLengths> for LinkLengthsOut {
    fn from(l: &LinkLengths) -> Self {
        LinkLengthsOut {
            base_shoulder: l.base_shoulder,
            shoulder_elbow: l.shoulder_elbow,
            elbow_wrist: l.elbow_wrist,
            wrist_tool: l.wrist_tool,
        }
    }
}

impl From<&Model> for RobotOut {
    fn from(r: &Model) -> Self {
        RobotOut {
            name: r.name.into(),
            description: r.description.into(),
            link_lengths: LinkLengthsOut::from(&r.links),
            joint_limits: JointLimitsDto {
                lower: r.limits.lower,
                upper: r.limits.upper,
            },
            joint_directions: r.directions.map(Sign::value),
            joint_offsets: [0.0; 7],
            joint_names: r.joint_names.map(String::from),
            joint_velocity_limits: r.velocity_limits,
            joint_acceleration_limits: r.acceleration_limits,
            joint_jerk_limits: r.jerk_limits,
        }
    }
}
