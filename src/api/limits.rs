//! The `limits` member of every plan request (line, sequence, stream): the joints' and the
//! TCP's limits and their scaling, held to the robot's own by the planner's rule.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::ApiError;
use super::robot::RobotDto;
use super::schemas::{accelerations_schema, jerk_limits_schema, velocities_schema};
use crate::planning::{CartesianLimits, LimitsRequest, Resolved, StopMargin};

/// The limits a plan keeps: each joint's velocity, acceleration and jerk, the TCP's speed and
/// acceleration, and factors that scale the joints' velocity and acceleration limits. Every
/// member is optional: a joint limit defaults to the robot's own (`robot.joint_velocity_limits`,
/// `joint_acceleration_limits`, `joint_jerk_limits`, or its model's), and one above the
/// robot's own is held to it, joint by joint, with a warning: no plan moves a joint faster, or
/// accelerates it harder, than its robot allows.
#[derive(Debug, Clone, Default, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitsDto {
    /// Largest |dq/dt| per joint (rad/s). Default: the robot's `joint_velocity_limits`.
    #[schema(schema_with = velocities_schema)]
    pub joint_velocity: Option<[f64; 7]>,
    /// Largest |d2q/dt2| per joint (rad/s^2). Default: the robot's
    /// `joint_acceleration_limits` (the iiwa's: 10 rad/s^2; none for the LWA: a sequence then
    /// needs them here).
    #[schema(schema_with = accelerations_schema)]
    pub joint_acceleration: Option<[f64; 7]>,
    /// Largest |d3q/dt3| per joint (rad/s^3), within [1e-6, 1e6]. Given, PTP segments move
    /// on the time-optimal jerk-limited profile of their joint-space straight line, and LIN
    /// segments (and a `time_optimal` line) on their time-optimal timing smoothed (a moving
    /// average of s(t)) and slowed down until the jerk holds too. Default: the robot's
    /// `joint_jerk_limits`, else no jerk limit.
    #[schema(schema_with = jerk_limits_schema)]
    pub joint_jerk: Option<[f64; 7]>,
    /// Largest TCP speed (m/s), within [1e-6, 1e6]: a LIN's (and a `time_optimal` line's)
    /// timing is time-optimal under it, a PTP is slowed down uniformly until its TCP keeps it.
    /// Default: none.
    #[schema(minimum = 1e-6, maximum = 1e6)]
    pub cartesian_velocity: Option<f64>,
    /// Largest TCP acceleration (m/s^2), within [1e-6, 1e6], as `cartesian_velocity` (on a
    /// LIN the conservative |p'| |s''| + |p''| s'^2, exact on a straight line). Default: none.
    #[schema(minimum = 1e-6, maximum = 1e6)]
    pub cartesian_acceleration: Option<f64>,
    /// The share of the joint velocity limits in force that the plan may use, in (0, 1]
    /// (MoveIt's and Pilz' `velocity_scaling_factor`). Default 1.
    #[schema(exclusive_minimum = 0.0, maximum = 1.0)]
    pub velocity_scaling: Option<f64>,
    /// The share of the joint acceleration limits in force that the plan may use, in (0, 1].
    /// Default 1.
    #[schema(exclusive_minimum = 0.0, maximum = 1.0)]
    pub acceleration_scaling: Option<f64>,
}

impl LimitsDto {
    /// The planner's form of these limits.
    fn to_request(&self) -> LimitsRequest {
        LimitsRequest {
            joint_velocity: self.joint_velocity,
            joint_acceleration: self.joint_acceleration,
            joint_jerk: self.joint_jerk,
            cartesian: CartesianLimits {
                velocity: self.cartesian_velocity,
                acceleration: self.cartesian_acceleration,
            },
            velocity_scaling: self.velocity_scaling,
            acceleration_scaling: self.acceleration_scaling,
        }
    }
}

/// The limits in force for a request's `limits` and `robot` (both below `at`): the planner's
/// rule, its errors pointing into the request.
pub fn resolve(
    limits: &Option<LimitsDto>,
    robot: &Option<RobotDto>,
    at: &str,
) -> Result<Resolved, ApiError> {
    let own = RobotDto::rates(robot, &format!("{at}/robot"))?;
    limits
        .as_ref()
        .map_or_else(LimitsRequest::default, LimitsDto::to_request)
        .held_to(&own)
        .map_err(|e| ApiError::from(e).under(at))
}

/// How far a stop keeps off its boundaries.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, ToSchema)]
#[serde(
    deny_unknown_fields,
    try_from = "serde_json::Map<String, serde_json::Value>"
)]
pub struct StopMarginDto {
    /// From every joint limit (rad), within [0, 1.5]. Default 1 deg.
    #[schema(minimum = 0.0, maximum = 1.5)]
    pub joints: Option<f64>,
    /// From every elbow constraint's surface, its clearance included (m), within [0, 1].
    /// Default 0.01.
    #[schema(minimum = 0.0, maximum = 1.0)]
    pub constraints: Option<f64>,
}

impl TryFrom<serde_json::Map<String, serde_json::Value>> for StopMarginDto {
    type Error = String;

    /// An object with `joints` and `constraints`, each a number or null: never an array (which
    /// serde would read as the struct's fields in order).
    fn try_from(object: serde_json::Map<String, serde_json::Value>) -> Result<Self, String> {
        let mut out = StopMarginDto::default();
        for (key, value) in object {
            let number = match &value {
                serde_json::Value::Null => None,
                v => Some(
                    v.as_f64()
                        .ok_or_else(|| format!("stop_margin.{key} must be a number"))?,
                ),
            };
            match key.as_str() {
                "joints" => out.joints = number,
                "constraints" => out.constraints = number,
                other => {
                    return Err(format!(
                        "unknown field `{other}`, expected `joints` or `constraints`"
                    ));
                }
            }
        }
        Ok(out)
    }
}

impl StopMarginDto {
    /// The planner's stop margin: each member given, else its default.
    pub fn to_margin(self) -> StopMargin {
        let default = StopMargin::default();
        StopMargin {
            joints: self.joints.unwrap_or(default.joints),
            constraints: self.constraints.unwrap_or(default.constraints),
        }
    }
}
