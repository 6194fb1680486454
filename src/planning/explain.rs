//! Why no plan exists: the failures of every configuration tried, turned into the error of the
//! one that went farthest.

use super::band::{Band, blocking, locate_closure};
use super::error::PlanError;
use super::sample::Sample;
use super::strategies::Failure;
use crate::kinematics::{Configuration, ElbowConstraints, JointLimits};

/// Slack (in s) when looking for the first waypoint at or after a located failure.
const WAYPOINT_SLACK: f64 = 1e-12;

/// The error of the failure that reached farthest along the path.
pub(crate) fn explain(
    failures: &[(Configuration, Failure)],
    sample_at: &dyn Fn(f64) -> Option<Sample>,
    limits: &JointLimits,
    constraints: &ElbowConstraints,
    ss: &[f64],
) -> PlanError {
    let first_waypoint = |s: f64| {
        ss.iter()
            .position(|&x| x >= s - WAYPOINT_SLACK)
            .unwrap_or(ss.len() - 1)
    };
    let (configuration, failure) = failures
        .iter()
        .max_by(|a, b| a.1.reach(ss).total_cmp(&b.1.reach(ss)))
        .cloned()
        .expect("at least one configuration was tried");
    match failure {
        Failure::Fixed {
            waypoint,
            arm_angle,
            joints,
            constraints,
        } => PlanError::FixedArmAngleInfeasible {
            waypoint,
            s: ss[waypoint],
            arm_angle,
            joints,
            constraints,
            configuration,
        },
        Failure::Goal => PlanError::GoalArmAngleUnreachable {
            waypoint: ss.len() - 1,
            s: 1.0,
            configuration,
        },
        Failure::Jump(jump) => PlanError::Discontinuous {
            waypoint: jump.waypoint,
            s: jump.s,
            joints: jump.joints,
            configuration,
        },
        Failure::Closed(closure, s_empty) => {
            let band = Band {
                limits,
                constraints,
                configuration,
            };
            let (s, blocking) = match closure {
                Some(closure) => locate_closure(sample_at, &band, closure),
                None => {
                    let blocking = sample_at(s_empty)
                        .map(|sample| blocking(&sample.ik, &band, None))
                        .unwrap_or_default();
                    (s_empty, blocking)
                }
            };
            PlanError::BandClosed {
                waypoint: first_waypoint(s),
                s,
                joints: blocking.joints,
                constraints: blocking.constraints,
                configuration,
            }
        }
    }
}
