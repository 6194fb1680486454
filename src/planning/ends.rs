//! Whether a motion's ends are feasible: the one place that tells a start or goal that breaks
//! a joint limit or an elbow constraint (`start_infeasible`, `goal_infeasible`) from a path
//! that cannot go on (`band_closed`, `discontinuous`) or a pose out of reach (`out_of_reach`,
//! `elbow_limit`, which no arm angle changes).
//!
//! An end is infeasible when the joints given for it leave the robot's limits (beyond
//! [`LIMIT_TOLERANCE`](crate::kinematics::LIMIT_TOLERANCE)) or put a part of the arm inside an
//! elbow constraint, or, for an end given as a pose, when no arm angle of the pose keeps the
//! limits and the constraints in any configuration tried (every one, or the one the request
//! fixes): the band of the path is then empty at that end, so it never opens, and naming it
//! "closed" would send the user along the path for a cause that is at its end.

use super::band::{Admissible, Band, blocking};
use super::error::{Infeasible, PlanError, closers_then};
use crate::kinematics::{
    ArmAngleIk, Configuration, ElbowConstraints, J2, J4, J6, JointLimits, Joints, LimitViolation,
    Readable, wrap_to_circle,
};

/// Given joints with |sin| of q2, q4 or q6 below this are named as at that singularity when the
/// solver does not give them back: within a milliradian of it the solver's rounding is
/// amplified by its inverse (q1 and q3, q5 and q7) or its square root (q4) past the end's
/// tolerance.
const NEAR_SINGULAR: f64 = 1e-3;

/// Where |sin q4| of both the given and the solved joints is below this, the pose fixes the
/// joints only to Q4_FROM_POSE: the shoulder-wrist distance, which is what the pose says of q4,
/// falls short of the stretched arm's by (se ew / 2 (se + ew)) q4^2, about 0.08 q4^2 m, which
/// a rounding of 1e-16 m in the wrist point leaves uncertain by some 3e-8 rad of q4, and the
/// forearm's direction, which the wrist joints are solved from, turns with it.
const STRETCHED_Q4: f64 = 1e-6;
/// See STRETCHED_Q4: three times the uncertainty there, a tenth of a micro-radian.
const Q4_FROM_POSE: f64 = 1e-7;

/// How far the joints `solved` at an end's arm angle are from the joints `given` for it (rad):
/// the largest joint difference, counted for a nearly stretched arm only beyond what its pose
/// fixes (STRETCHED_Q4).
pub(crate) fn off_given(solved: &Joints, given: &Joints) -> f64 {
    let stretched = solved[J4].sin().abs().max(given[J4].sin().abs()) < STRETCHED_Q4;
    let unknown = if stretched { Q4_FROM_POSE } else { 0.0 };
    (0..7)
        .map(|j| (wrap_to_circle(solved[j] - given[j]).abs() - unknown).max(0.0))
        .fold(0.0, f64::max)
}

/// Why the solver does not give the `given` joints of an end back at their own arm angle (off
/// by `off` rad), naming the singularity they are near.
pub(crate) fn not_given_back(given: &Joints, off: f64) -> String {
    let near = [
        (
            J2,
            "a shoulder singularity (q2 near 0), where only q1 + q3 is defined",
        ),
        (
            J4,
            "a stretched elbow (q4 near 0), where the pose fixes q4 only to its square root",
        ),
        (
            J6,
            "a wrist singularity (q6 near 0), where only q5 + q7 is defined",
        ),
    ];
    let named: Vec<&str> = near
        .iter()
        .filter(|(j, _)| given[*j].sin().abs() < NEAR_SINGULAR)
        .map(|(_, why)| *why)
        .collect();
    let cause = if named.is_empty() {
        "none of q2, q4 and q6 is near 0: the arm angle of these joints is not theirs".to_string()
    } else {
        format!("they are at {}", named.join(" and "))
    };
    format!(
        "the solver does not give these joints back at their own arm angle (off by {off:.3e} rad): {cause}; move off it"
    )
}

/// Which end of a motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum End {
    /// Its start.
    Start,
    /// Its goal.
    Goal,
}

impl End {
    /// The error that says this end is infeasible for `why`.
    pub(crate) fn infeasible(self, why: Infeasible) -> PlanError {
        match self {
            End::Start => PlanError::StartInfeasible(why),
            End::Goal => PlanError::GoalInfeasible(why),
        }
    }

    /// The member of a line request that gives this end's joints.
    fn member(self) -> String {
        format!("{}/joints", self.name())
    }

    fn name(self) -> &'static str {
        match self {
            End::Start => "start",
            End::Goal => "goal",
        }
    }
}

/// `error` (an end's infeasibility) with its joints given by the request's `member`: where a
/// caller other than the line endpoint names them (a sequence's start or PTP goal).
pub(crate) fn at_member(error: PlanError, member: String) -> PlanError {
    match error {
        PlanError::StartInfeasible(why) => PlanError::StartInfeasible(Infeasible {
            member: Some(member),
            ..why
        }),
        PlanError::GoalInfeasible(why) => PlanError::GoalInfeasible(Infeasible {
            member: Some(member),
            ..why
        }),
        other => other,
    }
}

/// What a joint vector's limit violations are, in words with the numbers.
fn in_words(outside: &[LimitViolation]) -> String {
    let named: Vec<String> = outside
        .iter()
        .map(|v| {
            // The excess too: a joint a rounding past its limit reads the same as the limit
            // to 6 decimals.
            let excess = (v.lower - v.value).max(v.value - v.upper);
            format!(
                "q{} = {:.6} rad ({:.3} deg) outside [{:.6}, {:.6}] rad ([{:.3}, {:.3}] deg) by {} rad",
                v.joint,
                v.value,
                v.value.to_degrees(),
                v.lower,
                v.upper,
                v.lower.to_degrees(),
                v.upper.to_degrees(),
                Readable(excess)
            )
        })
        .collect();
    format!("joints outside their limits: {}", named.join(", "))
}

/// Joints given for `end`, outside the robot's limits: which, with their values and limits.
pub(crate) fn outside_limits(
    end: End,
    outside: &[LimitViolation],
    configuration: Configuration,
) -> PlanError {
    end.infeasible(Infeasible {
        joints: outside.iter().map(|v| v.joint).collect(),
        constraints: Vec::new(),
        configuration: Some(configuration),
        why: in_words(outside),
        member: Some(end.member()),
    })
}

/// Joints given for `end` that violate the elbow constraints `violated`, each with its
/// clearance there (m for a region, rad for an arm-angle range; negative: inside).
pub(crate) fn inside_constraints(
    end: End,
    constraints: &ElbowConstraints,
    violated: &[(usize, f64)],
    configuration: Configuration,
) -> PlanError {
    let each: Vec<String> = violated
        .iter()
        .map(|&(i, clearance)| {
            let region = constraints.items()[i].is_region();
            if region {
                format!(
                    "elbow constraint {i} is violated ({} m inside its clearance)",
                    Readable(-clearance)
                )
            } else {
                format!(
                    "elbow constraint {i} is violated (the arm angle {} rad outside its range)",
                    Readable(-clearance)
                )
            }
        })
        .collect();
    end.infeasible(Infeasible {
        joints: Vec::new(),
        constraints: violated.iter().map(|v| v.0).collect(),
        configuration: Some(configuration),
        why: format!(
            "the {} joints put the arm where {}",
            end.name(),
            each.join(", ")
        ),
        member: Some(end.member()),
    })
}

/// Whether the constraints hold at arm angle `psi` of the pose of `ik`, for joints given for
/// `end`: the infeasibility if not.
pub(crate) fn check_given(
    end: End,
    ik: &ArmAngleIk,
    psi: f64,
    constraints: &ElbowConstraints,
    configuration: Configuration,
) -> Result<(), PlanError> {
    if constraints.is_empty() {
        return Ok(());
    }
    let at = constraints.at(ik);
    let violated: Vec<(usize, f64)> = at
        .violated(psi)
        .into_iter()
        .map(|i| (i, at.clearance(i, psi)))
        .collect();
    if violated.is_empty() {
        Ok(())
    } else {
        Err(inside_constraints(
            end,
            constraints,
            &violated,
            configuration,
        ))
    }
}

/// Whether some configuration of `configs` has an admissible arm angle at the pose of `ik`
/// (for `end` given as a pose) under `limits` and `constraints`: the infeasibility, with what
/// leaves none in each configuration, if none has.
pub(crate) fn check_pose(
    end: End,
    ik: &ArmAngleIk,
    configs: &[Configuration],
    limits: &JointLimits,
    constraints: &ElbowConstraints,
) -> Result<(), PlanError> {
    let admissible = Admissible {
        limits,
        constraints,
    };
    if configs
        .iter()
        .any(|&c| !admissible.intervals(ik, c).is_empty())
    {
        return Ok(());
    }
    let (mut joints, mut blocking_constraints) = (Vec::new(), Vec::new());
    for &c in configs {
        let band = Band {
            limits,
            constraints,
            configuration: c,
        };
        let b = blocking(ik, &band, None);
        joints.extend(b.joints);
        blocking_constraints.extend(b.constraints);
    }
    joints.sort_unstable();
    joints.dedup();
    blocking_constraints.sort_unstable();
    blocking_constraints.dedup();
    let (configuration, which) = match configs {
        [c] => (Some(*c), format!("configuration {c}")),
        _ => (None, "any configuration".to_string()),
    };
    let by = if joints.is_empty() && blocking_constraints.is_empty() {
        String::new()
    } else {
        format!(
            " ({})",
            closers_then(&joints, &blocking_constraints, "leave none", "leaves none")
        )
    };
    Err(end.infeasible(Infeasible {
        joints,
        constraints: blocking_constraints,
        configuration,
        why: format!(
            "no arm angle of the {} pose keeps the joint limits and the elbow constraints in {which}{by}",
            end.name()
        ),
        member: None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_violation_in_words_says_by_how_much() {
        let upper = 2.0943951023931953;
        let words = in_words(&[LimitViolation {
            joint: 2,
            value: upper + 1.6e-9,
            lower: -upper,
            upper,
        }]);
        assert!(words.contains("q2 = 2.094395 rad"), "{words}");
        assert!(words.ends_with("by 1.600e-9 rad"), "{words}");
        let words = in_words(&[LimitViolation {
            joint: 6,
            value: -2.5,
            lower: -2.0,
            upper: 2.0,
        }]);
        assert!(words.ends_with("by 0.5 rad"), "{words}");
    }
}
