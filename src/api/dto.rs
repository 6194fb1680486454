//! Request and response types shared by the endpoints (poses, configurations, robots), and
//! their conversion to and from the kinematics types.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::{ApiError, FieldError};
use crate::kinematics::{self, Configuration, LimitViolation, Robot, Sign};

/// A global configuration: the signs of q2 (shoulder), q4 (elbow) and q6 (wrist), each 1 or -1
/// (0 counts as 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ConfigurationDto {
    /// Sign of q2.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub shoulder: i8,
    /// Sign of q4.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub elbow: i8,
    /// Sign of q6.
    #[schema(minimum = -1, maximum = 1)]
    #[serde(deserialize_with = "super::integers::exact")]
    pub wrist: i8,
}

impl From<Configuration> for ConfigurationDto {
    fn from(c: Configuration) -> Self {
        let v = |s: Sign| if s == Sign::Positive { 1 } else { -1 };
        ConfigurationDto {
            shoulder: v(c.shoulder),
            elbow: v(c.elbow),
            wrist: v(c.wrist),
        }
    }
}

impl ConfigurationDto {
    /// The configuration; errors point below `at`.
    pub fn to_configuration(&self, at: &str) -> Result<Configuration, ApiError> {
        let sign = |v: i8, field: &str| match v {
            1 | 0 => Ok(Sign::Positive),
            -1 => Ok(Sign::Negative),
            _ => Err(FieldError {
                pointer: format!("{at}/{field}"),
                message: format!("must be 1 or -1 (0 counts as 1), got {v}"),
            }),
        };
        let results = [
            sign(self.shoulder, "shoulder"),
            sign(self.elbow, "elbow"),
            sign(self.wrist, "wrist"),
        ];
        let errors: Vec<FieldError> = results.iter().filter_map(|r| r.clone().err()).collect();
        if !errors.is_empty() {
            return Err(ApiError::Invalid(errors));
        }
        let [s, e, w] = results.map(|r| r.unwrap_or(Sign::Positive));
        Ok(Configuration::new(s, e, w))
    }
}

/// The requested configurations: the one given, or all 8.
pub fn configurations(
    c: &Option<ConfigurationDto>,
    at: &str,
) -> Result<Vec<Configuration>, ApiError> {
    match c {
        Some(c) => Ok(vec![c.to_configuration(at)?]),
        None => Ok(Configuration::ALL.to_vec()),
    }
}

/// One joint outside its limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LimitViolationDto {
    /// Joint number.
    #[schema(minimum = 1, maximum = 7)]
    pub joint: usize,
    /// Its angle (rad).
    pub value: f64,
    /// Lower limit (rad).
    pub lower: f64,
    /// Upper limit (rad).
    pub upper: f64,
}

impl From<&LimitViolation> for LimitViolationDto {
    fn from(v: &LimitViolation) -> Self {
        LimitViolationDto {
            joint: v.joint,
            value: v.value,
            lower: v.lower,
            upper: v.upper,
        }
    }
}

/// Violations of the robot's own limits as DTOs.
pub fn violations(robot: &Robot, q: &kinematics::Joints) -> Vec<LimitViolationDto> {
    robot
        .limits()
        .violations(q)
        .iter()
        .map(LimitViolationDto::from)
        .collect()
}

/// Why there is no solution: `out_of_reach`, `elbow_limit`, `joint_limits` or
/// `elbow_constraints`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReasonDto {
    /// Machine-readable code.
    #[schema(example = "out_of_reach")]
    pub code: String,
    /// With the numbers involved.
    pub detail: String,
}

impl ReasonDto {
    /// The reason of an unreachable wrist point.
    pub fn out_of_reach(e: &kinematics::OutOfReach) -> Self {
        let detail = if e.distance > e.outer {
            format!(
                "the wrist point is {:.6} m from the shoulder, beyond the arm's reach of {:.6} m",
                e.distance, e.outer
            )
        } else {
            format!(
                "the wrist point is {:.6} m from the shoulder, closer than the folded arm's {:.6} m",
                e.distance, e.inner
            )
        };
        ReasonDto {
            code: "out_of_reach".into(),
            detail,
        }
    }

    /// The reason of an empty feasible set.
    pub fn from_no_solution(n: &kinematics::NoSolution) -> Self {
        match n {
            kinematics::NoSolution::OutOfReach(e) => ReasonDto::out_of_reach(e),
            kinematics::NoSolution::ElbowLimit {
                elbow_angle,
                lower,
                upper,
            } => ReasonDto {
                code: "elbow_limit".into(),
                detail: format!(
                    "the pose needs |q4| = {elbow_angle:.6} rad ({:.4} deg), outside joint 4's limits [{lower:.6}, {upper:.6}] rad",
                    elbow_angle.to_degrees()
                ),
            },
            kinematics::NoSolution::JointLimits => ReasonDto {
                code: "joint_limits".into(),
                detail: "no arm angle keeps all seven joints within their limits in the configurations asked for".into(),
            },
            kinematics::NoSolution::Constraints => ReasonDto {
                code: "elbow_constraints".into(),
                detail: "arm angles keep the joints within their limits, but the elbow constraints remove them all in the configurations asked for".into(),
            },
        }
    }
}

/// Check an angle parameter lies in [lo, hi].
pub fn check_range(value: f64, lo: f64, hi: f64, pointer: &str) -> Result<f64, ApiError> {
    if value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ApiError::invalid(
            pointer,
            format!("must be within [{lo}, {hi}], got {value:?}"),
        ))
    }
}

/// Check an arm angle lies in [-pi, pi].
pub fn check_arm_angle(value: f64, pointer: &str) -> Result<f64, ApiError> {
    check_range(value, -PI, PI, pointer)
}

/// Answer every item of a batch (at most `MAX_BATCH`) with `answer(index, item)`; the first
/// invalid item fails the whole request.
pub fn batch<T, R>(
    items: &[T],
    answer: impl Fn(usize, &T) -> Result<R, ApiError>,
) -> Result<Vec<R>, ApiError> {
    if items.len() > super::MAX_BATCH {
        return Err(ApiError::invalid(
            "/items",
            format!("at most {} items, got {}", super::MAX_BATCH, items.len()),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| answer(i, item))
        .collect()
}

/// Intervals as JSON pairs.
pub fn pairs(set: &kinematics::IntervalSet) -> Vec<[f64; 2]> {
    set.intervals().iter().map(|&(lo, hi)| [lo, hi]).collect()
}

/// Optional warnings: `None` when there are none, so the member is left out.
pub fn warnings(list: Vec<String>) -> Option<Vec<String>> {
    (!list.is_empty()).then_some(list)
}
