//! `POST /v1/arm-angle/feasible` and `POST /v1/arm-angle/profile`: the feasible arm-angle set
//! of each configuration and the self-motion profile.

use std::f64::consts::PI;

use axum::Router;
use axum::routing::post;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::AppState;
use super::constraints::{
    ConstraintFeasibilityDto, ElbowConstraintDto, RemovedDto, breakdown, to_constraints,
};
use super::dto::{ConfigurationDto, ReasonDto, check_range, configurations, pairs, warnings};
use super::error::{ApiError, ApiJson, Problem};
use super::pose::{PoseIn, vec3};
use super::robot::RobotDto;
use super::schemas::joints_list_schema;
use crate::kinematics::{Configuration, Extreme, JointKind, Joints, Profile};

/// Feasible arm angles of a pose.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FeasibleRequest {
    /// The TCP pose in the world (the flange without `robot.tool` and `robot.base`).
    pub pose: PoseIn,
    /// Only this configuration (default: all 8).
    pub configuration: Option<ConfigurationDto>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
    /// At most 64 constraints on the elbow and the links (world frame): the intervals are those
    /// that satisfy them too.
    #[schema(max_items = 64)]
    pub elbow_constraints: Option<Vec<ElbowConstraintDto>>,
}

/// An extreme of a joint over the circle.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct ExtremeDto {
    /// Where (null for joint 4, which does not depend on the arm angle).
    pub arm_angle: Option<f64>,
    /// The joint angle (rad).
    pub value: f64,
}

impl From<Extreme> for ExtremeDto {
    fn from(e: Extreme) -> Self {
        ExtremeDto {
            arm_angle: e.arm_angle,
            value: e.value,
        }
    }
}

/// How one joint depends on the arm angle.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct JointFeasibilityDto {
    /// Joint number.
    #[schema(minimum = 1, maximum = 7)]
    pub joint: usize,
    /// `tan` (joints 1, 3, 5, 7), `cos` (2, 6) or `constant` (4).
    #[schema(example = "tan")]
    pub kind: String,
    /// `cyclic`, `monotonic`, `singular` or `constant`.
    #[schema(example = "cyclic")]
    pub profile: String,
    /// Arm angles at which this joint is within its limits.
    pub intervals: Vec<[f64; 2]>,
    /// Smallest value.
    pub min: ExtremeDto,
    /// Largest value.
    pub max: ExtremeDto,
    /// Arm angles of algorithmic singularity.
    pub singular_arm_angles: Vec<f64>,
}

/// The feasible set of one configuration.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ConfigurationFeasibility {
    /// The configuration.
    pub configuration: ConfigurationDto,
    /// Sorted disjoint closed intervals within [-pi, pi]; a set wrapping through +-pi is two
    /// pieces; the whole circle is [[-pi, pi]].
    pub intervals: Vec<[f64; 2]>,
    /// Total length of the intervals (rad).
    pub measure: f64,
    /// The arm angle of largest limit margin (null if the set is empty). With
    /// `elbow_constraints`: of the largest smaller of the joints' margin (rad) and the
    /// constraints' clearance scaled at 5 rad per metre (an arm-angle constraint's margin in
    /// rad as it is), so that 0.1 m of clearance weighs as 0.5 rad of joint margin.
    pub best_arm_angle: Option<f64>,
    /// The joints' margin there: the smallest distance of any joint to its nearer limit (rad).
    pub best_margin: Option<f64>,
    /// With sphere or half-space constraints: their smallest clearance at the best arm angle
    /// (m), how far the nearest part is beyond its region and clearance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_clearance: Option<f64>,
    /// Per joint.
    pub joints: Vec<JointFeasibilityDto>,
    /// With `elbow_constraints`: each constraint's own arm angles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraints: Option<Vec<ConstraintFeasibilityDto>>,
    /// The pieces of the circle outside `intervals`, each with the joints and constraints that
    /// remove it.
    pub removed: Vec<RemovedDto>,
}

/// Feasible arm angles of a pose.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct FeasibleResponse {
    /// |q4| (rad), fixed by the pose; null when the pose is out of reach.
    pub elbow_joint: Option<f64>,
    /// One entry per requested configuration (empty when out of reach).
    pub configurations: Vec<ConfigurationFeasibility>,
    /// Why every set is empty.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<ReasonDto>,
    /// What was changed in the input.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
}

fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Tan => "tan",
        JointKind::Cos => "cos",
        JointKind::Constant => "constant",
    }
}

fn profile_name(p: Profile) -> &'static str {
    match p {
        Profile::Cyclic => "cyclic",
        Profile::Monotonic => "monotonic",
        Profile::Singular => "singular",
        Profile::Constant => "constant",
    }
}

/// The feasible arm-angle set of each configuration.
#[utoipa::path(post, path = "/v1/arm-angle/feasible", tag = "arm angle", request_body(content = FeasibleRequest, example = super::examples::feasible),
    responses(
        (status = 200, description = "Exact feasible intervals per configuration, with per-joint analysis", body = FeasibleResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn feasible(
    ApiJson(req): ApiJson<FeasibleRequest>,
) -> Result<ApiJson<FeasibleResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let checked = req.pose.to_pose("/pose")?;
    let configs = configurations(&req.configuration, "/configuration")?;
    let world = to_constraints(&req.elbow_constraints, "/elbow_constraints")?;
    let constraints = robot.constraints_in_base(&world);
    let warnings = warnings(checked.warning.into_iter().collect());
    let ik = match robot.ik(&checked.pose) {
        Ok(ik) => ik,
        Err(e) => {
            return Ok(ApiJson(FeasibleResponse {
                elbow_joint: None,
                configurations: vec![],
                reason: Some(ReasonDto::out_of_reach(&e)),
                warnings,
            }));
        }
    };
    let at = constraints.at(&ik);
    let any = !constraints.is_empty();
    let out: Vec<ConfigurationFeasibility> = configs
        .iter()
        .map(|&c| {
            let constrained = robot.feasible_set_within(&ik, c, &at);
            let set = &constrained.set;
            let best = robot.best_solution_within(&ik, set, &at);
            ConfigurationFeasibility {
                configuration: c.into(),
                intervals: pairs(&set.intervals),
                measure: set.intervals.measure(),
                best_arm_angle: best.map(|b| b.0),
                best_margin: best.map(|b| b.1),
                best_clearance: best.and_then(|b| at.region_clearance(b.0)),
                constraints: any.then(|| breakdown(&constrained.constraints)),
                removed: constrained.removed().iter().map(RemovedDto::from).collect(),
                joints: set
                    .joints
                    .iter()
                    .map(|j| JointFeasibilityDto {
                        joint: j.joint,
                        kind: kind_name(j.kind).into(),
                        profile: profile_name(j.profile).into(),
                        intervals: pairs(&j.intervals),
                        min: j.min.into(),
                        max: j.max.into(),
                        singular_arm_angles: j.singular_arm_angles.clone(),
                    })
                    .collect(),
            }
        })
        .collect();
    let reason = out
        .iter()
        .all(|c| c.intervals.is_empty())
        .then(|| ReasonDto::from_no_solution(&robot.no_solution_reason_within(&ik, &configs, &at)));
    Ok(ApiJson(FeasibleResponse {
        elbow_joint: Some(ik.reference().elbow_angle),
        configurations: out,
        reason,
        warnings,
    }))
}

/// Largest `samples` of a profile.
pub const MAX_PROFILE_SAMPLES: usize = 100_000;

/// A self-motion profile request.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileRequest {
    /// The TCP pose in the world (the flange without `robot.tool` and `robot.base`).
    pub pose: PoseIn,
    /// The configuration (default +++).
    pub configuration: Option<ConfigurationDto>,
    /// Number of arm angles, 2..100000 (default 361).
    #[schema(minimum = 2, maximum = 100000)]
    #[serde(default, deserialize_with = "super::integers::optional")]
    pub samples: Option<usize>,
    /// First arm angle (default -pi), within [-4 pi, 4 pi].
    #[schema(minimum = -12.566370614359172, maximum = 12.566370614359172)]
    pub from: Option<f64>,
    /// Last arm angle (default pi), within [-4 pi, 4 pi] and above `from`.
    #[schema(minimum = -12.566370614359172, maximum = 12.566370614359172)]
    pub to: Option<f64>,
    /// The robot (default: the LWA).
    pub robot: Option<RobotDto>,
    /// At most 64 constraints on the elbow and the links (world frame).
    #[schema(max_items = 64)]
    pub elbow_constraints: Option<Vec<ElbowConstraintDto>>,
}

/// The joints and elbow over a range of arm angles (figures 5-2, 5-3, 5-5).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct ProfileResponse {
    /// The configuration.
    pub configuration: ConfigurationDto,
    /// The arm angles, evenly spaced from `from` to `to`.
    pub arm_angles: Vec<f64>,
    /// q1..q7 at each arm angle.
    #[schema(schema_with = joints_list_schema)]
    pub joints: Vec<Joints>,
    /// The elbow point at each arm angle (m).
    pub elbow_positions: Vec<[f64; 3]>,
    /// Whether all joints are within limits at each arm angle.
    pub within_limits: Vec<bool>,
    /// With `elbow_constraints`: whether every constraint holds at each arm angle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub within_constraints: Option<Vec<bool>>,
    /// The feasible set of this configuration in [-pi, pi] (under the constraints too).
    pub feasible_intervals: Vec<[f64; 2]>,
    /// Why the profile is empty (the pose is out of reach).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<ReasonDto>,
    /// What was changed in the input.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
}

/// The self-motion profile of one configuration.
#[utoipa::path(post, path = "/v1/arm-angle/profile", tag = "arm angle", request_body(content = ProfileRequest, example = super::examples::profile),
    responses(
        (status = 200, description = "Joints, elbow points and feasibility over the arm angles", body = ProfileResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over 4 MiB", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn profile(
    ApiJson(req): ApiJson<ProfileRequest>,
) -> Result<ApiJson<ProfileResponse>, ApiError> {
    let robot = RobotDto::resolve(&req.robot)?;
    let checked = req.pose.to_pose("/pose")?;
    let c = match &req.configuration {
        Some(c) => c.to_configuration("/configuration")?,
        None => Configuration::PPP,
    };
    let n = req.samples.unwrap_or(361);
    if !(2..=MAX_PROFILE_SAMPLES).contains(&n) {
        return Err(ApiError::invalid(
            "/samples",
            format!("must be within [2, {MAX_PROFILE_SAMPLES}], got {n}"),
        ));
    }
    let from = check_range(req.from.unwrap_or(-PI), -4.0 * PI, 4.0 * PI, "/from")?;
    let to = check_range(req.to.unwrap_or(PI), -4.0 * PI, 4.0 * PI, "/to")?;
    if to <= from {
        return Err(ApiError::invalid(
            "/to",
            format!("must be above `from` ({from:?}), got {to:?}"),
        ));
    }
    let world = to_constraints(&req.elbow_constraints, "/elbow_constraints")?;
    let constraints = robot.constraints_in_base(&world);
    let warnings = warnings(checked.warning.into_iter().collect());
    let ik = match robot.ik(&checked.pose) {
        Ok(ik) => ik,
        Err(e) => {
            return Ok(ApiJson(ProfileResponse {
                configuration: c.into(),
                arm_angles: vec![],
                joints: vec![],
                elbow_positions: vec![],
                within_limits: vec![],
                within_constraints: None,
                feasible_intervals: vec![],
                reason: Some(ReasonDto::out_of_reach(&e)),
                warnings,
            }));
        }
    };
    let limits = robot.limits();
    let at = constraints.at(&ik);
    let arm_angles: Vec<f64> = (0..n)
        .map(|i| {
            if i == n - 1 {
                to
            } else {
                from + (to - from) * i as f64 / (n - 1) as f64
            }
        })
        .collect();
    let joints: Vec<Joints> = arm_angles
        .iter()
        .map(|&psi| robot.solve(&ik, psi, c))
        .collect();
    Ok(ApiJson(ProfileResponse {
        configuration: c.into(),
        elbow_positions: arm_angles
            .iter()
            .map(|&psi| vec3(&robot.elbow(&ik, psi)))
            .collect(),
        within_limits: joints
            .iter()
            .map(|q| (0..7).all(|j| limits.contains(j, q[j])))
            .collect(),
        within_constraints: (!constraints.is_empty()).then(|| {
            arm_angles
                .iter()
                .map(|&psi| at.violated(psi).is_empty())
                .collect()
        }),
        feasible_intervals: pairs(&robot.feasible_set_within(&ik, c, &at).set.intervals),
        arm_angles,
        joints,
        reason: None,
        warnings,
    }))
}

/// The arm-angle routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/arm-angle/feasible", post(feasible))
        .route("/v1/arm-angle/profile", post(profile))
}
