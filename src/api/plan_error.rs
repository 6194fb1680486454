//! A planning failure as the API answers it: a 422 problem whose extension members say where
//! and why (`code`, `waypoint`, `s`, `blocking_joints`, `configuration`, ...), the one mapping
//! of [`PlanError`] for every endpoint and the stream.

use serde_json::{Map, Value, json};

use super::dto::ConfigurationDto;
use super::error::ApiError;
use crate::kinematics::Configuration;
use crate::planning::PlanError;

/// The members of a failure located at a waypoint in one configuration, with the joints it
/// names under `name`.
fn located(
    ext: &mut Map<String, Value>,
    waypoint: usize,
    s: f64,
    name: &str,
    joints: &[usize],
    configuration: Configuration,
) {
    ext.insert("waypoint".into(), json!(waypoint));
    ext.insert("s".into(), json!(s));
    ext.insert(name.into(), json!(joints));
    ext.insert(
        "configuration".into(),
        json!(ConfigurationDto::from(configuration)),
    );
}

/// A planning failure as a 422 problem whose extension members say where and why.
pub(crate) fn plan_error(e: &PlanError) -> ApiError {
    let mut ext = Map::new();
    let title = match e {
        PlanError::Invalid { what, detail } => {
            return ApiError::invalid(format!("/{what}"), detail.clone());
        }
        PlanError::OutOfReach { waypoint, s, .. } => {
            ext.insert("waypoint".into(), json!(waypoint));
            ext.insert("s".into(), json!(s));
            "Waypoint out of reach"
        }
        PlanError::ElbowLimit { waypoint, s, .. } => {
            ext.insert("waypoint".into(), json!(waypoint));
            ext.insert("s".into(), json!(s));
            "Elbow joint out of its limits"
        }
        PlanError::BandClosed {
            waypoint,
            s,
            joints,
            constraints,
            configuration,
        } => {
            located(
                &mut ext,
                *waypoint,
                *s,
                "blocking_joints",
                joints,
                *configuration,
            );
            ext.insert("blocking_constraints".into(), json!(constraints));
            "The feasible arm-angle band closes"
        }
        PlanError::Discontinuous {
            waypoint,
            s,
            joints,
            configuration,
        } => {
            located(&mut ext, *waypoint, *s, "joints", joints, *configuration);
            "The joints would jump"
        }
        PlanError::FixedArmAngleInfeasible {
            waypoint,
            s,
            joints,
            constraints,
            configuration,
            ..
        } => {
            located(
                &mut ext,
                *waypoint,
                *s,
                "blocking_joints",
                joints,
                *configuration,
            );
            ext.insert("blocking_constraints".into(), json!(constraints));
            "The fixed arm angle leaves the joint limits"
        }
        PlanError::TooFast {
            minimum_duration, ..
        } => {
            ext.insert("minimum_duration".into(), json!(minimum_duration));
            "Too fast for the joint velocity and acceleration limits"
        }
        PlanError::GoalArmAngleUnreachable {
            waypoint,
            s,
            configuration,
        } => {
            located(
                &mut ext,
                *waypoint,
                *s,
                "blocking_joints",
                &[],
                *configuration,
            );
            "The goal joints' arm angle is not reached"
        }
        PlanError::ConfigurationMismatch {
            first_what,
            first,
            second_what,
            second,
        } => {
            // Both configurations, named by what has them.
            let key = |what: &str| what.replace(' ', "_");
            ext.insert(key(first_what), json!(ConfigurationDto::from(*first)));
            ext.insert(key(second_what), json!(ConfigurationDto::from(*second)));
            "The given joints are in different configurations"
        }
        PlanError::StartInfeasible(end) | PlanError::GoalInfeasible(end) => {
            ext.insert("blocking_joints".into(), json!(end.joints));
            ext.insert("blocking_constraints".into(), json!(end.constraints));
            if let Some(c) = end.configuration {
                ext.insert("configuration".into(), json!(ConfigurationDto::from(c)));
            }
            // Located like a 422 `invalid` where joints were given: the member's pointer, in
            // `errors` too.
            if let Some(member) = &end.member {
                let pointer = format!("/{member}");
                ext.insert(
                    "errors".into(),
                    json!([{"pointer": pointer, "message": end.why}]),
                );
                ext.insert("pointer".into(), json!(pointer));
            }
            if matches!(e, PlanError::StartInfeasible(_)) {
                "The start breaks a joint limit or an elbow constraint"
            } else {
                "The goal breaks a joint limit or an elbow constraint"
            }
        }
        PlanError::Cancelled => return ApiError::Internal("planning cancelled".into()),
    };
    ApiError::Unprocessable {
        code: e.code(),
        title,
        detail: e.to_string(),
        extensions: ext,
    }
}

impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        plan_error(&e)
    }
}
