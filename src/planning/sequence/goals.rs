//! Where a sequence's joints are free to choose: the joints of a start pose and of a PTP's goal
//! pose, within the limits and the elbow constraints.

use std::f64::consts::TAU;

use super::super::ends::{self, End};
use super::super::error::PlanError;
use super::super::joint_path::TOUCH;
use super::super::request::ArmAngleStrategy;
use super::super::stop_margin::STOP_MARGIN_WARNING;
use super::types::{SequenceError, SequenceRequest, StopMargin, Target, located};
use crate::kinematics::{
    Configuration, ElbowConstraints, JointLimits, Joints, NoSolution, Pose, Readable, Robot,
    feasible_intervals, wrap_to_circle,
};

/// Joints `q` given for `end` of segment `segment` (the sequence's start, or a PTP's goal:
/// the request's member `start/joints` or `segments/{segment}/goal/joints`),
/// checked against the robot's limits and the elbow constraints' regions (`constraints`, in
/// the world): `start_infeasible` or `goal_infeasible` of the segment if they break one. (An
/// arm-angle range never meets a PTP: a request with both is refused; a LIN's ends are the line
/// planner's to check.)
pub(super) fn feasible_joints(
    robot: &Robot,
    q: &Joints,
    end: End,
    segment: usize,
    constraints: &ElbowConstraints,
) -> Result<(), SequenceError> {
    let configuration = configuration_of(robot, q);
    let member = match end {
        End::Start => "start/joints".to_string(),
        End::Goal => format!("segments/{segment}/goal/joints"),
    };
    let at = |error: PlanError| located(segment, ends::at_member(error, member.clone()));
    let outside = robot.limits().violations(q);
    if !outside.is_empty() {
        return Err(at(ends::outside_limits(end, &outside, configuration)));
    }
    if constraints.is_empty() {
        return Ok(());
    }
    let p = robot.arm_state(q).points;
    let violated: Vec<(usize, f64)> = constraints
        .items()
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_region())
        .map(|(i, c)| (i, c.clearance(&p.shoulder, &p.elbow, &p.wrist, 0.0)))
        .filter(|&(_, clearance)| clearance < -TOUCH)
        .collect();
    if violated.is_empty() {
        Ok(())
    } else {
        Err(at(ends::inside_constraints(
            end,
            constraints,
            &violated,
            configuration,
        )))
    }
}

/// Each joint of `goal` turned by whole turns to the value nearest `from` within `limits`:
/// the same pose, and the shortest way there that the limits allow (a joint with more than a
/// turn of range would otherwise go the long way round). A straight move between two
/// within-limits values stays within box limits.
pub(super) fn nearest_turn(limits: &JointLimits, from: &Joints, goal: &Joints) -> Joints {
    std::array::from_fn(|j| {
        (-2..=2)
            .map(|k| goal[j] + f64::from(k) * TAU)
            .filter(|&v| limits.contains(j, v))
            .min_by(|a, b| (a - from[j]).abs().total_cmp(&(b - from[j]).abs()))
            .unwrap_or(goal[j])
    })
}

/// The robot's configuration at its joints `q`.
pub(super) fn configuration_of(robot: &Robot, q: &Joints) -> Configuration {
    robot.configuration(Configuration::of(&robot.to_model_joints(q)))
}

/// A PTP goal's joints: given, or for a pose the within-limits IK solution nearest `from`
/// (in `configuration` if given), at the arm angle `strategy` chooses in that configuration;
/// for the continuous strategy, the nearest that keeps the request's stop margin, or (with a
/// warning) the nearest at all where none does.
pub(super) fn ptp_goal(
    robot: &Robot,
    segment: usize,
    goal: &Target,
    configuration: Option<Configuration>,
    from: &Joints,
    req: &SequenceRequest,
) -> Result<(Joints, Option<String>), SequenceError> {
    let strategy = req.arm_angle;
    let configs: Vec<Configuration> = match configuration {
        Some(c) => vec![c],
        None => Configuration::ALL.to_vec(),
    };
    match goal {
        Target::Joints(q) => {
            feasible_joints(robot, q, End::Goal, segment, &req.elbow_constraints)?;
            let c = configuration_of(robot, q);
            if configuration.is_some_and(|want| want != c) {
                return Err(SequenceError::Invalid {
                    what: format!("segments/{segment}/configuration"),
                    detail: format!("the goal joints are in configuration {c}"),
                });
            }
            Ok((
                *q,
                given_short_of_margin(robot, segment, q, req.stop_margin),
            ))
        }
        Target::Pose(pose) => {
            let unreachable = |reason: String| SequenceError::GoalUnreachable { segment, reason };
            let ik = robot
                .ik(pose)
                .map_err(|e| unreachable(reason(&NoSolution::OutOfReach(e))))?;
            // The goal keeps the elbow constraints (those in the robot's base frame, where
            // its inverse kinematics are).
            let constraints = robot.constraints_in_base(&req.elbow_constraints);
            let allowed = constraints.at(&ik);
            let nearest = robot.nearest_within(&ik, from, &configs, allowed.intervals());
            let Some(n) = nearest.first() else {
                let why = if constraints.is_empty() {
                    reason(&robot.no_solution_reason(&ik, &configs))
                } else {
                    reason(&robot.no_solution_reason_within(&ik, &configs, &allowed))
                };
                return Err(unreachable(why));
            };
            if let ArmAngleStrategy::Continuous { .. } = strategy {
                let constraints = &req.elbow_constraints;
                let wanted = req.stop_margin;
                if let Some(q) = margined(robot, &ik, from, &configs, constraints, wanted) {
                    return Ok((q, None));
                }
                // The largest margin the pose allows, to a factor of two: the nearest goal
                // within the limits may be on a constraint's surface, where rounding puts the
                // next LIN's start inside it.
                let mut kept = wanted;
                let q = loop {
                    kept = StopMargin {
                        joints: kept.joints / 2.0,
                        constraints: kept.constraints / 2.0,
                    };
                    if kept.joints.max(kept.constraints) < SMALLEST_FALLBACK_MARGIN {
                        kept = StopMargin {
                            joints: 0.0,
                            constraints: 0.0,
                        };
                        break n.joints;
                    }
                    if let Some(q) = margined(robot, &ik, from, &configs, constraints, kept) {
                        break q;
                    }
                };
                return Ok((
                    q,
                    Some(format!(
                        "segment {segment}: {STOP_MARGIN_WARNING}: no joints at the PTP's goal pose keep the stop margin ({:.3} deg from every joint limit, {} m from every elbow constraint): it stops at the nearest that keep {:.3} deg and {} m, {:.3} deg from its nearest limit",
                        wanted.joints.to_degrees(),
                        Readable(wanted.constraints),
                        kept.joints.to_degrees(),
                        Readable(kept.constraints),
                        robot.limits().min_margin(&q).to_degrees()
                    )),
                ));
            }
            let q = chosen(robot, &ik, n.configuration, strategy).map_err(unreachable)?;
            let psi = robot.arm_state(&q).arm_angle;
            if let Some(psi) = psi.filter(|psi| !allowed.intervals().contains(*psi)) {
                return Err(unreachable(format!(
                    "the arm angle {psi} rad the strategy names is outside the elbow constraints' set {:?}",
                    allowed.intervals().intervals()
                )));
            }
            Ok((q, None))
        }
    }
}

/// The smallest stop margin (rad, m) a PTP's goal falls back to before it stops at the nearest
/// goal within the limits: a micrometre is beyond rounding.
const SMALLEST_FALLBACK_MARGIN: f64 = 1e-6;

/// A warning if the goal joints `q` given for PTP segment `segment` are nearer a joint limit than
/// `margin`: given joints are the caller's and are kept as given (they are refused only outside
/// the limits), but a controller stops on its software limit at the limit itself.
fn given_short_of_margin(
    robot: &Robot,
    segment: usize,
    q: &Joints,
    margin: StopMargin,
) -> Option<String> {
    let limits = robot.limits();
    let (joint, nearest) = (0..7)
        .map(|j| (j, limits.margin(j, q[j])))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    (nearest < margin.joints).then(|| {
        format!(
            "segment {segment}: {STOP_MARGIN_WARNING}: the goal joints given are {:.3} deg from joint {}'s limit, less than the stop margin's {:.3} deg; they are kept as given",
            nearest.to_degrees(),
            joint + 1,
            margin.joints.to_degrees()
        )
    })
}

/// The joints at the pose of `ik` nearest `from`, in one of `configs`, that keep `margin`: every
/// joint `margin.joints` inside its limits, and the elbow and links `margin.constraints` beyond
/// each sphere's and half-space's clearance (`constraints` in the world). None where no arm
/// angle of the pose keeps it.
fn margined(
    robot: &Robot,
    ik: &crate::kinematics::ArmAngleIk,
    from: &Joints,
    configs: &[Configuration],
    constraints: &ElbowConstraints,
    margin: StopMargin,
) -> Option<Joints> {
    let inset = margin.inset(robot.model().limits())?;
    let thickened = margin.thickened(constraints);
    let thickened = robot.constraints_in_base(&thickened);
    let allowed = thickened.at(ik);
    configs
        .iter()
        .filter_map(|&c| {
            let inside = feasible_intervals(ik, &inset, robot.configuration(c))
                .intersect(allowed.intervals());
            robot
                .nearest_within(ik, from, &[c], &inside)
                .into_iter()
                .next()
        })
        .min_by(|a, b| a.distance.total_cmp(&b.distance))
        .map(|n| n.joints)
}

/// The joints at the arm angle `strategy` names in configuration `c`'s feasible set at the
/// pose of `ik`: the largest margin's for `MaxMargin` (and `Continuous`), `psi` for
/// `Fixed(psi)`, lo + f (hi - lo) of the lowest feasible arc for `Fraction(f)` (the thesis'
/// eq. 5.4, as the line planner starts it). Why not, in words, if that arm angle is not
/// feasible.
pub(super) fn chosen(
    robot: &Robot,
    ik: &crate::kinematics::ArmAngleIk,
    c: Configuration,
    strategy: ArmAngleStrategy,
) -> Result<Joints, String> {
    let set = robot.feasible_set(ik, c);
    let psi = match strategy {
        ArmAngleStrategy::Fixed(psi) | ArmAngleStrategy::Continuous { start: Some(psi) } => {
            if !set.intervals.contains(psi) {
                return Err(format!(
                    "the arm angle {psi} rad is outside configuration {c}'s feasible set {:?}",
                    set.intervals.intervals()
                ));
            }
            psi
        }
        ArmAngleStrategy::Fraction(f) => {
            let lowest = set
                .intervals
                .arcs()
                .into_iter()
                .min_by(|a, b| a.lo.total_cmp(&b.lo))
                .ok_or_else(|| reason(&robot.no_solution_reason(ik, &[c])))?;
            wrap_to_circle(lowest.at(f))
        }
        ArmAngleStrategy::MaxMargin | ArmAngleStrategy::Continuous { start: None } => {
            return robot
                .best_solution(ik, &set)
                .map(|(_, _, q)| q)
                .ok_or_else(|| reason(&robot.no_solution_reason(ik, &[c])));
        }
    };
    Ok(robot.solve(ik, psi, c))
}

/// Why a pose has no joints, in words with the numbers.
pub(super) fn reason(why: &NoSolution) -> String {
    match why {
        NoSolution::OutOfReach(o) => format!(
            "the wrist point is {:.6} m from the shoulder, the arm reaches {:.6} to {:.6} m",
            o.distance, o.inner, o.outer
        ),
        NoSolution::ElbowLimit {
            elbow_angle,
            lower,
            upper,
        } => format!(
            "it needs |q4| = {elbow_angle:.6} rad, outside joint 4's limits [{lower:.6}, {upper:.6}]"
        ),
        NoSolution::JointLimits => "no arm angle keeps every joint within its limits".to_string(),
        NoSolution::Constraints => {
            "no arm angle within the joint limits keeps the elbow constraints".to_string()
        }
    }
}

/// The TCP pose of a target.
pub(super) fn pose_of(robot: &Robot, target: &Target) -> Pose {
    match target {
        Target::Pose(p) => *p,
        Target::Joints(q) => robot.tcp_pose(q),
    }
}

/// The joints a sequence that starts at a pose starts from, where the line planner does not
/// choose them: in the configuration whose joints at the strategy's arm angle have the largest
/// limit margin (for `Continuous` without a start and `MaxMargin`: the largest margin of all).
pub(super) fn start_joints(
    robot: &Robot,
    pose: &Pose,
    strategy: ArmAngleStrategy,
) -> Result<Joints, SequenceError> {
    let unreachable = |reason: String| SequenceError::Invalid {
        what: "start".into(),
        detail: format!("no joints within the limits reach the start pose: {reason}"),
    };
    let ik = robot
        .ik(pose)
        .map_err(|e| unreachable(reason(&NoSolution::OutOfReach(e))))?;
    let mut why = None;
    let limits = robot.limits();
    Configuration::ALL
        .iter()
        .filter_map(|&c| match chosen(robot, &ik, c, strategy) {
            Ok(q) => Some(q),
            Err(e) => {
                why.get_or_insert(e);
                None
            }
        })
        .max_by(|a, b| limits.min_margin(a).total_cmp(&limits.min_margin(b)))
        .ok_or_else(|| {
            unreachable(match strategy {
                ArmAngleStrategy::Fixed(_) | ArmAngleStrategy::Continuous { start: Some(_) } => {
                    format!(
                        "no configuration's feasible set holds the arm angle ({})",
                        why.unwrap_or_default()
                    )
                }
                _ => reason(&robot.no_solution_reason(&ik, &Configuration::ALL)),
            })
        })
}
