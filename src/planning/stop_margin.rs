//! How far the arm keeps off its boundaries where it stops: a PTP's goal, a line's ends and the
//! end of a sequence's Cartesian run. A controller stops on its software limit at the limit
//! itself, and a stop exactly on a constraint's surface is on its wrong side after rounding, so
//! the planner places stops this far inside wherever the stop's pose allows it.

use super::band::Band;
use super::error::PlanError;
use super::sample::Sample;
use crate::kinematics::{
    Arc, Configuration, ElbowConstraint, ElbowConstraints, JointLimits, Joints,
};

/// How far the arm keeps off its boundaries where it stops, where the stop's pose allows it:
/// from every joint limit (rad) and from every elbow constraint's surface (m, beyond its
/// clearance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopMargin {
    /// From each joint's limits (rad).
    pub joints: f64,
    /// From each sphere's and half-space's surface, clearance included (m).
    pub constraints: f64,
}

/// The largest stop margin from the joint limits accepted (rad), near a quarter turn.
pub const MAX_STOP_MARGIN_JOINTS: f64 = 1.5;
/// The largest stop margin from the elbow constraints accepted (m).
pub const MAX_STOP_MARGIN_CONSTRAINTS: f64 = 1.0;

impl Default for StopMargin {
    /// 1 deg from every joint limit (a controller's software limit is on the limit itself),
    /// 1 cm from every constraint's surface.
    fn default() -> Self {
        StopMargin {
            joints: 1f64.to_radians(),
            constraints: 0.01,
        }
    }
}

impl StopMargin {
    /// The member that is out of its range, and why, if one is (`stop_margin/joints` or
    /// `stop_margin/constraints`).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for (what, value, max) in [
            ("stop_margin/joints", self.joints, MAX_STOP_MARGIN_JOINTS),
            (
                "stop_margin/constraints",
                self.constraints,
                MAX_STOP_MARGIN_CONSTRAINTS,
            ),
        ] {
            if !(0.0..=max).contains(&value) {
                return Err((what, format!("must be within [0, {max}], got {value:?}")));
            }
        }
        Ok(())
    }

    /// As [`StopMargin::check`], as a plan error.
    pub(crate) fn validate(&self) -> Result<(), PlanError> {
        self.check().map_err(|(what, detail)| PlanError::Invalid {
            what: what.into(),
            detail,
        })
    }

    /// `limits` with every bound moved `joints` inside (None where a joint's range is no wider
    /// than twice the margin).
    pub fn inset(&self, limits: &JointLimits) -> Option<JointLimits> {
        let m = self.joints;
        if (0..7).any(|j| limits.upper[j] - limits.lower[j] <= 2.0 * m) {
            return None;
        }
        Some(JointLimits {
            lower: limits.lower.map(|l| l + m),
            upper: limits.upper.map(|u| u - m),
        })
    }

    /// `constraints` with every sphere's and half-space's clearance grown by `constraints`.
    pub fn thickened(&self, constraints: &ElbowConstraints) -> ElbowConstraints {
        let grown: Vec<ElbowConstraint> = constraints
            .items()
            .iter()
            .map(|c| match *c {
                ElbowConstraint::Sphere {
                    center,
                    radius,
                    parts,
                    clearance,
                } => ElbowConstraint::Sphere {
                    center,
                    radius,
                    parts,
                    clearance: clearance + self.constraints,
                },
                ElbowConstraint::HalfSpace {
                    normal,
                    offset,
                    parts,
                    clearance,
                } => ElbowConstraint::HalfSpace {
                    normal,
                    offset,
                    parts,
                    clearance: clearance + self.constraints,
                },
                other => other,
            })
            .collect();
        // Grown clearances of valid constraints are valid (the margin is checked finite and
        // bounded): the list is the same list.
        ElbowConstraints::new(grown).unwrap_or_else(|_| constraints.clone())
    }
}

/// What a stop keeps: the margin's band of one configuration (the limits inset, the
/// constraints thickened), asked at the stop.
pub(crate) struct StopBand {
    limits: JointLimits,
    constraints: ElbowConstraints,
    configuration: Configuration,
}

impl StopBand {
    /// The band of `configuration` that keeps `margin` inside `limits` and off `constraints`
    /// (None where the limits leave no room for it).
    pub fn new(
        margin: &StopMargin,
        limits: &JointLimits,
        constraints: &ElbowConstraints,
        configuration: Configuration,
    ) -> Option<Self> {
        Some(StopBand {
            limits: margin.inset(limits)?,
            constraints: margin.thickened(constraints),
            configuration,
        })
    }

    fn band(&self) -> Band<'_> {
        Band {
            limits: &self.limits,
            constraints: &self.constraints,
            configuration: self.configuration,
        }
    }

    /// Whether the joints `q` at arm angle `psi` at `sample` keep the margin.
    pub fn keeps(&self, sample: &Sample, psi: f64, q: &Joints) -> bool {
        self.band().admissible().admits(&sample.ik, psi, q)
    }

    /// The elbow constraints (indices) that the arm angle `psi` at `sample` is within the
    /// margin of.
    pub fn constraints_near(&self, sample: &Sample, psi: f64) -> Vec<usize> {
        self.band().admissible().violated(&sample.ik, psi)
    }

    /// The arm angle nearest `psi` at `sample` that keeps the margin, a hair inside the arc
    /// (None where none does).
    pub fn nearest(&self, sample: &Sample, psi: f64) -> Option<f64> {
        self.band()
            .at(sample)
            .into_iter()
            .min_by(|a: &Arc, b: &Arc| a.distance(psi).total_cmp(&b.distance(psi)))
            .map(|arc| arc.clamp(psi, INSIDE))
    }
}

/// How the line planner's warning of a stop that does not keep its margin begins.
pub(crate) const STOP_MARGIN_WARNING: &str = "stop_margin not kept";

/// How far inside the margin's arc a moved stop is placed (rad of arm angle): rounding on the
/// arc's edge must not put it back outside.
const INSIDE: f64 = 1e-4;
