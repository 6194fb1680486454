//! The `elbow_constraints` member of the IK, arm-angle and trajectory requests: regions the elbow
//! (or the links) stay out of and arm-angle ranges, in the world frame, and their per-constraint
//! breakdown in answers.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::error::ApiError;
use crate::kinematics::{
    Cause, ConstraintError, ElbowConstraint, ElbowConstraints, IntervalSet, Parts, Removed,
};

/// A part of the arm a region constraint applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PartDto {
    /// The elbow point.
    Elbow,
    /// The segment shoulder-elbow.
    UpperArm,
    /// The segment elbow-wrist.
    Forearm,
}

/// One elbow constraint, in the world frame (the robot's `base` places the robot in it).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ElbowConstraintDto {
    /// The parts stay outside the sphere (by `clearance` more).
    Sphere {
        /// Centre [x, y, z] (m).
        #[schema(schema_with = super::schemas::center_schema)]
        center: [f64; 3],
        /// Radius (m), in [0, 1e6].
        #[schema(minimum = 0.0, maximum = 1e6)]
        radius: f64,
        /// The parts it applies to (default `["elbow"]`); a link is its straight segment.
        applies_to: Option<Vec<PartDto>>,
        /// Extra distance the parts keep (m, default 0, at most 1e6): the links thickened by
        /// it.
        #[schema(minimum = 0.0, maximum = 1e6)]
        clearance: Option<f64>,
    },
    /// The parts stay where normal . x >= offset (by `clearance` m more).
    HalfSpace {
        /// The normal, into the allowed side; not zero.
        #[schema(schema_with = super::schemas::normal_schema)]
        normal: [f64; 3],
        /// The offset d of n . x >= d (m for a unit normal).
        offset: f64,
        /// The parts it applies to (default `["elbow"]`).
        applies_to: Option<Vec<PartDto>>,
        /// Extra distance from the plane (m, default 0, at most 1e6).
        #[schema(minimum = 0.0, maximum = 1e6)]
        clearance: Option<f64>,
    },
    /// The arm angle stays within [min, max] on the circle; min > max wraps through pi.
    ArmAngle {
        /// Start of the allowed arc (rad, in [-pi, pi]).
        #[schema(schema_with = super::schemas::arm_angle_bound_schema)]
        min: f64,
        /// End of the allowed arc (rad, in [-pi, pi]).
        #[schema(schema_with = super::schemas::arm_angle_bound_schema)]
        max: f64,
    },
}

fn parts(list: &Option<Vec<PartDto>>) -> Parts {
    match list {
        None => Parts::ELBOW,
        Some(list) => Parts {
            elbow: list.contains(&PartDto::Elbow),
            upper_arm: list.contains(&PartDto::UpperArm),
            forearm: list.contains(&PartDto::Forearm),
        },
    }
}

impl From<&ElbowConstraintDto> for ElbowConstraint {
    fn from(c: &ElbowConstraintDto) -> Self {
        match c {
            ElbowConstraintDto::Sphere {
                center,
                radius,
                applies_to,
                clearance,
            } => ElbowConstraint::Sphere {
                center: Vector3::from(*center),
                radius: *radius,
                parts: parts(applies_to),
                clearance: clearance.unwrap_or(0.0),
            },
            ElbowConstraintDto::HalfSpace {
                normal,
                offset,
                applies_to,
                clearance,
            } => ElbowConstraint::HalfSpace {
                normal: Vector3::from(*normal),
                offset: *offset,
                parts: parts(applies_to),
                clearance: clearance.unwrap_or(0.0),
            },
            ElbowConstraintDto::ArmAngle { min, max } => ElbowConstraint::ArmAngle {
                min: *min,
                max: *max,
            },
        }
    }
}

/// The constraints of a request's `elbow_constraints` member (at `pointer`), validated by the
/// kinematics layer; its errors point at the offending item's member.
pub fn to_constraints(
    list: &Option<Vec<ElbowConstraintDto>>,
    pointer: &str,
) -> Result<ElbowConstraints, ApiError> {
    let Some(list) = list else {
        return Ok(ElbowConstraints::none());
    };
    ElbowConstraints::new(list.iter().map(ElbowConstraint::from).collect()).map_err(
        |e: ConstraintError| {
            let path = e.path();
            let at = if path.is_empty() {
                pointer.to_string()
            } else {
                format!("{pointer}/{path}")
            };
            ApiError::invalid(at, e.to_string())
        },
    )
}

/// One constraint's part of a feasible set.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ConstraintFeasibilityDto {
    /// Its index in `elbow_constraints`.
    pub constraint: usize,
    /// The arm angles at which it holds.
    pub intervals: Vec<[f64; 2]>,
}

/// What removes an arm angle: `{"joint": n}` (1-based) or `{"constraint": i}` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CauseDto {
    /// A joint's limits.
    Joint(usize),
    /// An elbow constraint.
    Constraint(usize),
}

/// A piece of the circle outside the feasible set and what removes it.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct RemovedDto {
    /// [lo, hi] within [-pi, pi].
    pub interval: [f64; 2],
    /// Every joint and constraint whose own set leaves it out.
    pub causes: Vec<CauseDto>,
}

impl From<&Removed> for RemovedDto {
    fn from(r: &Removed) -> Self {
        RemovedDto {
            interval: [r.interval.0, r.interval.1],
            causes: r
                .causes
                .iter()
                .map(|c| match *c {
                    Cause::Joint(j) => CauseDto::Joint(j),
                    Cause::Constraint(i) => CauseDto::Constraint(i),
                })
                .collect(),
        }
    }
}

/// Each constraint's own set as DTOs.
pub fn breakdown(sets: &[IntervalSet]) -> Vec<ConstraintFeasibilityDto> {
    sets.iter()
        .enumerate()
        .map(|(i, s)| ConstraintFeasibilityDto {
            constraint: i,
            intervals: super::dto::pairs(s),
        })
        .collect()
}
