//! The limits a plan keeps: what a request asks for (or its robot's own by default), scaled,
//! and held to what the robot allows, joint by joint. One set of limits for every plan, line or
//! sequence, checked once.

use super::error::PlanError;
use super::time_law::{LineTiming, TimeLaw};
use crate::kinematics::Joints;

/// Smallest joint velocity (rad/s), acceleration (rad/s^2) or jerk (rad/s^3) limit, or TCP
/// limit, accepted.
pub const MIN_RATE: f64 = 1e-6;
/// Largest such limit accepted.
pub const MAX_RATE: f64 = 1e6;

/// Joint velocity and acceleration limits (rad/s, rad/s^2), every one positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimits {
    /// Largest |dq/dt| per joint.
    pub velocity: Joints,
    /// Largest |d2q/dt2| per joint.
    pub acceleration: Joints,
}

impl RateLimits {
    /// The largest ratio, over the joints, of |velocity| to its limit and of the square root
    /// of |acceleration| to its limit's: time stretched by this factor (t -> factor t) brings
    /// both within the limits, since velocities scale by 1/factor and accelerations by
    /// 1/factor^2.
    pub fn excess(&self, velocity: &Joints, acceleration: &Joints) -> f64 {
        // The root of the largest ratio is the largest root (the root is increasing), so it
        // is taken once.
        peak_ratio(velocity, &self.velocity)
            .max(peak_ratio(acceleration, &self.acceleration).sqrt())
    }

    /// The largest ratio, over the joints, of the chord |b - a| / dt between two samples
    /// `dt` apart to the velocity limit: the mean speed between them, which a controller
    /// interpolating the samples runs at.
    pub fn chord_excess(&self, a: &Joints, b: &Joints, dt: f64) -> f64 {
        (0..7)
            .map(|j| (b[j] - a[j]).abs() / dt / self.velocity[j])
            .fold(0.0, f64::max)
    }
}

/// The largest ratio, over the joints, of |value| to its (positive) limit: of rates to their
/// limits, the factor that a rate scaling with 1 / stretch (velocities), 1 / stretch^2
/// (accelerations) or 1 / stretch^3 (jerks) asks of the stretch, to that power.
pub(super) fn peak_ratio(values: &Joints, limits: &Joints) -> f64 {
    (0..7)
        .map(|j| values[j].abs() / limits[j])
        .fold(0.0, f64::max)
}

/// TCP speed and acceleration limits, each optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CartesianLimits {
    /// Largest TCP speed |dp/dt| (m/s).
    pub velocity: Option<f64>,
    /// Largest TCP acceleration |d2p/dt2| (m/s^2).
    pub acceleration: Option<f64>,
}

impl CartesianLimits {
    /// Whether any is given.
    pub fn any(&self) -> bool {
        self.velocity.is_some() || self.acceleration.is_some()
    }

    /// The same ratio for a TCP `speed` (m/s) and `acceleration` (m/s^2).
    pub fn excess_of(&self, speed: f64, acceleration: f64) -> f64 {
        let v = self.velocity.map_or(0.0, |v| speed / v);
        let a = self.acceleration.map_or(0.0, |a| (acceleration / a).sqrt());
        v.max(a)
    }
}

/// A robot's own joint rate limits: the ceilings no plan exceeds, and the defaults of a
/// request's limits. Each optional (the thesis' LWA has none; a URDF carries only speeds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotRates {
    /// Largest |dq/dt| per joint (rad/s).
    pub velocity: Option<Joints>,
    /// Largest |d2q/dt2| per joint (rad/s^2).
    pub acceleration: Option<Joints>,
    /// Largest |d3q/dt3| per joint (rad/s^3).
    pub jerk: Option<Joints>,
}

/// The limits a request asks for: each joint's and the TCP's, every one optional (the robot's
/// own by default), and factors in (0, 1] that scale the joints' velocity and acceleration
/// limits in force (MoveIt's and Pilz' `velocity_scaling` and `acceleration_scaling`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitsRequest {
    /// Largest |dq/dt| per joint (rad/s).
    pub joint_velocity: Option<Joints>,
    /// Largest |d2q/dt2| per joint (rad/s^2).
    pub joint_acceleration: Option<Joints>,
    /// Largest |d3q/dt3| per joint (rad/s^3).
    pub joint_jerk: Option<Joints>,
    /// The TCP's speed and acceleration limits.
    pub cartesian: CartesianLimits,
    /// The share of the joint velocity limits a plan may use, in (0, 1].
    pub velocity_scaling: Option<f64>,
    /// The share of the joint acceleration limits a plan may use, in (0, 1].
    pub acceleration_scaling: Option<f64>,
}

/// The limits in force for one plan: within the robot's own, joint by joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// Largest |dq/dt| per joint (rad/s), if any.
    pub velocity: Option<Joints>,
    /// Largest |d2q/dt2| per joint (rad/s^2), if any.
    pub acceleration: Option<Joints>,
    /// Largest |d3q/dt3| per joint (rad/s^3), if any.
    pub jerk: Option<Joints>,
    /// The TCP's.
    pub cartesian: CartesianLimits,
}

/// Limits resolved for a plan, and what the resolution changed (a request above the robot's
/// own limits, held to them).
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The limits in force.
    pub limits: Limits,
    /// Which of them come from the request (the others are the robot's own, or none).
    pub requested: Requested,
    /// What was held to the robot's limits, in words with the joints and numbers.
    pub warnings: Vec<String>,
}

/// Which joint limits in force a request asked for itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Requested {
    /// `joint_velocity` (or `velocity_scaling`).
    pub velocity: bool,
    /// `joint_acceleration` (or `acceleration_scaling`).
    pub acceleration: bool,
    /// `joint_jerk`.
    pub jerk: bool,
}

/// `limits` (per joint) within [MIN_RATE, MAX_RATE]; the error names `what/j`.
pub(crate) fn check_rates(what: &str, limits: Option<Joints>) -> Result<(), PlanError> {
    let Some(l) = limits else { return Ok(()) };
    match l.iter().position(|v| !(MIN_RATE..=MAX_RATE).contains(v)) {
        Some(j) => Err(PlanError::Invalid {
            what: format!("{what}/{j}"),
            detail: format!(
                "must be within [{MIN_RATE:e}, {MAX_RATE:e}], got {:?}",
                l[j]
            ),
        }),
        None => Ok(()),
    }
}

impl RobotRates {
    /// Check every limit is within [MIN_RATE, MAX_RATE]; the error names the robot
    /// description's member (`joint_velocity_limits/3`: the fourth joint's).
    pub fn validate(&self) -> Result<(), PlanError> {
        check_rates("joint_velocity_limits", self.velocity)?;
        check_rates("joint_acceleration_limits", self.acceleration)?;
        check_rates("joint_jerk_limits", self.jerk)
    }
}

/// The TCP's limits within [MIN_RATE, MAX_RATE]; the error names `limits/cartesian_...`.
fn check_cartesian(cartesian: &CartesianLimits) -> Result<(), PlanError> {
    for (what, limit) in [
        ("limits/cartesian_velocity", cartesian.velocity),
        ("limits/cartesian_acceleration", cartesian.acceleration),
    ] {
        if let Some(v) = limit.filter(|v| !(MIN_RATE..=MAX_RATE).contains(v)) {
            return Err(PlanError::Invalid {
                what: what.into(),
                detail: format!("must be within [{MIN_RATE:e}, {MAX_RATE:e}], got {v:?}"),
            });
        }
    }
    Ok(())
}

/// Why a thesis time law does not keep a limit: it is kept by a time-optimal timing only.
fn only_optimal(member: &str, what: &str) -> (String, String) {
    (
        format!("limits/{member}"),
        format!(
            "{what} is kept by `time_scaling: time_optimal` only (the thesis' time laws are stretched to the joints' velocity and acceleration limits)"
        ),
    )
}

/// Why the linear time law cannot keep an acceleration limit (`whose`).
fn linear_unbounded(whose: &str) -> (String, String) {
    (
        "time_scaling".into(),
        format!(
            "the linear time law starts and stops with a velocity step, an unbounded acceleration: it cannot respect {whose} (use trapezoidal, quintic or time_optimal)"
        ),
    )
}

impl Limits {
    /// Check every limit is within [MIN_RATE, MAX_RATE]; the error names the member below a
    /// request's `limits` (`limits/joint_velocity/3`).
    pub fn validate(&self) -> Result<(), PlanError> {
        check_rates("limits/joint_velocity", self.velocity)?;
        check_rates("limits/joint_acceleration", self.acceleration)?;
        check_rates("limits/joint_jerk", self.jerk)?;
        check_cartesian(&self.cartesian)
    }

    /// The joints' velocity and acceleration limits, both of which a time-optimal timing (a
    /// sequence's, a time-optimal line's) needs: the error names the one missing.
    pub fn rates(&self) -> Result<RateLimits, PlanError> {
        let need = |what: &str| PlanError::Invalid {
            what: format!("limits/joint_{what}"),
            detail: format!(
                "a time-optimal plan needs joint {what} limits: give them here or as the robot's joint_{what}_limits"
            ),
        };
        Ok(RateLimits {
            velocity: self.velocity.ok_or_else(|| need("velocity"))?,
            acceleration: self.acceleration.ok_or_else(|| need("acceleration"))?,
        })
    }

    /// The member and the reason of a limit that the thesis time law `law` cannot keep (a
    /// jerk or TCP limit, or under `linear` an acceleration limit), if any: every limit here
    /// taken as asked for.
    pub fn unkept_by(&self, law: TimeLaw) -> Option<(String, String)> {
        self.unkept(law, true)
    }

    /// [`Limits::unkept_by`], the acceleration limits named as the request's own
    /// (`asked_acceleration`) or the robot's.
    fn unkept(&self, law: TimeLaw, asked_acceleration: bool) -> Option<(String, String)> {
        if self.cartesian.velocity.is_some() {
            return Some(only_optimal("cartesian_velocity", "a TCP speed limit"));
        }
        if self.cartesian.acceleration.is_some() {
            return Some(only_optimal(
                "cartesian_acceleration",
                "a TCP acceleration limit",
            ));
        }
        if self.jerk.is_some() {
            return Some(only_optimal("joint_jerk", "a jerk limit"));
        }
        if !law.starts_at_rest() && self.acceleration.is_some() {
            return Some(linear_unbounded(if asked_acceleration {
                "limits.joint_acceleration"
            } else {
                "the robot's own joint acceleration limits"
            }));
        }
        None
    }
}

impl Resolved {
    /// The limits a line timed by `timing` keeps (all of them, time-optimally), with what it says
    /// of the others: a thesis time law is stretched to the joints' velocity and acceleration
    /// limits, so a jerk or TCP limit the request asks for is refused there, the robot's own
    /// jerk limit is said not to be kept, and `linear`, whose velocity steps at its ends are
    /// unbounded accelerations, is refused under any acceleration limit, the request's or the
    /// robot's own.
    pub fn for_line(&self, timing: LineTiming) -> Result<Limits, PlanError> {
        let LineTiming::Law(law) = timing else {
            return Ok(self.limits);
        };
        let limits = Limits {
            jerk: self.requested.jerk.then_some(self.limits.jerk).flatten(),
            ..self.limits
        };
        match limits.unkept(law, self.requested.acceleration) {
            None => Ok(limits),
            Some((what, detail)) => Err(PlanError::Invalid { what, detail }),
        }
    }

    /// The warning that the robot's own jerk limits are not kept by a thesis time law, if the
    /// line is timed by one and the robot has them.
    pub fn jerk_not_kept(&self, timing: LineTiming) -> Option<String> {
        let by_law = matches!(timing, LineTiming::Law(_));
        (by_law && !self.requested.jerk && self.limits.jerk.is_some()).then(|| {
            "the robot's joint_jerk_limits are not kept by this time law: use `time_scaling: time_optimal` to keep them"
                .to_string()
        })
    }
}

impl LimitsRequest {
    /// Check every limit is within [MIN_RATE, MAX_RATE] and each scaling factor within
    /// (0, 1]; the error names the member below the request's `limits`
    /// (`limits/joint_velocity/3`).
    pub fn validate(&self) -> Result<(), PlanError> {
        check_rates("limits/joint_velocity", self.joint_velocity)?;
        check_rates("limits/joint_acceleration", self.joint_acceleration)?;
        check_rates("limits/joint_jerk", self.joint_jerk)?;
        check_cartesian(&self.cartesian)?;
        for (what, factor) in [
            ("limits/velocity_scaling", self.velocity_scaling),
            ("limits/acceleration_scaling", self.acceleration_scaling),
        ] {
            if let Some(f) = factor.filter(|f| !(*f > 0.0 && *f <= 1.0)) {
                return Err(PlanError::Invalid {
                    what: what.into(),
                    detail: format!("must be within (0, 1], got {f:?}"),
                });
            }
        }
        Ok(())
    }

    /// The limits in force for `robot`: each the request's, held to the robot's own joint by
    /// joint (with a warning naming the joints), or the robot's own; the joints' velocity and
    /// acceleration limits then scaled. A scaling factor needs a limit to scale (else the
    /// error names it).
    pub fn held_to(&self, robot: &RobotRates) -> Result<Resolved, PlanError> {
        self.validate()?;
        let mut warnings = Vec::new();
        let mut hold = |what: &str, unit: &str, asked: Option<Joints>, own: Option<Joints>| {
            let (Some(asked), Some(own)) = (asked, own) else {
                return asked.or(own);
            };
            let above: Vec<usize> = (0..7).filter(|&j| asked[j] > own[j]).collect();
            if !above.is_empty() {
                let named: Vec<String> = above
                    .iter()
                    .map(|&j| format!("joint {} {:.4} > {:.4}", j + 1, asked[j], own[j]))
                    .collect();
                warnings.push(format!(
                    "limits/{what} is above the robot's own limit on {} ({unit}): held to the robot's",
                    named.join(", ")
                ));
            }
            Some(std::array::from_fn(|j| asked[j].min(own[j])))
        };
        let velocity = hold(
            "joint_velocity",
            "rad/s",
            self.joint_velocity,
            robot.velocity,
        );
        let acceleration = hold(
            "joint_acceleration",
            "rad/s^2",
            self.joint_acceleration,
            robot.acceleration,
        );
        let jerk = hold("joint_jerk", "rad/s^3", self.joint_jerk, robot.jerk);
        let scaled = |what: &str, limits: Option<Joints>, factor: Option<f64>| match factor {
            None => Ok(limits),
            Some(f) => match limits {
                Some(l) => {
                    let l = l.map(|x| x * f);
                    // A factor that puts a limit below the least accepted is named, not the
                    // limit it scales.
                    match l.iter().position(|&x| x < MIN_RATE) {
                        Some(j) => Err(PlanError::Invalid {
                            what: format!("limits/{what}_scaling"),
                            detail: format!(
                                "puts joint {}'s {what} limit at {:e}, below {MIN_RATE:e}",
                                j + 1,
                                l[j]
                            ),
                        }),
                        None => Ok(Some(l)),
                    }
                }
                None => Err(PlanError::Invalid {
                    what: format!("limits/{what}_scaling"),
                    detail: format!(
                        "scales the joint {what} limits, and neither the request nor the robot has any: give limits.joint_{what}"
                    ),
                }),
            },
        };
        Ok(Resolved {
            limits: Limits {
                velocity: scaled("velocity", velocity, self.velocity_scaling)?,
                acceleration: scaled("acceleration", acceleration, self.acceleration_scaling)?,
                jerk,
                cartesian: self.cartesian,
            },
            requested: Requested {
                velocity: self.joint_velocity.is_some() || self.velocity_scaling.is_some(),
                acceleration: self.joint_acceleration.is_some()
                    || self.acceleration_scaling.is_some(),
                jerk: self.joint_jerk.is_some(),
            },
            warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OWN: Joints = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 3.0];

    #[test]
    fn a_request_above_the_robot_is_held_to_it_joint_by_joint() {
        let asked = LimitsRequest {
            joint_velocity: Some([1.5; 7]),
            ..LimitsRequest::default()
        };
        let robot = RobotRates {
            velocity: Some(OWN),
            ..RobotRates::default()
        };
        let r = asked.held_to(&robot).unwrap();
        assert_eq!(r.limits.velocity, Some([1.0, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5]));
        assert_eq!(r.warnings.len(), 1);
        assert!(r.warnings[0].contains("limit"), "{}", r.warnings[0]);
        assert!(r.warnings[0].contains("joint 1") && r.warnings[0].contains("joint 2"));
        assert!(!r.warnings[0].contains("joint 3"));
        assert!(r.requested.velocity && !r.requested.acceleration);
    }

    #[test]
    fn the_robots_own_limits_are_the_default_and_scale() {
        let robot = RobotRates {
            velocity: Some(OWN),
            acceleration: Some([10.0; 7]),
            jerk: None,
        };
        let asked = LimitsRequest {
            velocity_scaling: Some(0.5),
            acceleration_scaling: Some(0.25),
            ..LimitsRequest::default()
        };
        let r = asked.held_to(&robot).unwrap();
        assert_eq!(r.limits.velocity, Some(OWN.map(|v| v * 0.5)));
        assert_eq!(r.limits.acceleration, Some([2.5; 7]));
        assert!(r.warnings.is_empty());
        let none = LimitsRequest::default().held_to(&robot).unwrap();
        assert_eq!(none.limits.velocity, Some(OWN));
        assert_eq!(none.requested, Requested::default());
    }

    #[test]
    fn scaling_nothing_and_bad_factors_are_refused_at_their_member() {
        let asked = LimitsRequest {
            acceleration_scaling: Some(0.5),
            ..LimitsRequest::default()
        };
        match asked.held_to(&RobotRates::default()) {
            Err(PlanError::Invalid { what, .. }) => assert_eq!(what, "limits/acceleration_scaling"),
            other => panic!("{other:?}"),
        }
        for bad in [0.0, -0.1, 1.5, f64::NAN] {
            let asked = LimitsRequest {
                velocity_scaling: Some(bad),
                ..LimitsRequest::default()
            };
            match asked.validate() {
                Err(PlanError::Invalid { what, .. }) => assert_eq!(what, "limits/velocity_scaling"),
                other => panic!("{bad}: {other:?}"),
            }
        }
        let asked = LimitsRequest {
            joint_jerk: Some([1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]),
            ..LimitsRequest::default()
        };
        match asked.validate() {
            Err(PlanError::Invalid { what, .. }) => assert_eq!(what, "limits/joint_jerk/2"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_thesis_time_law_keeps_the_joints_speed_and_says_what_it_does_not() {
        let robot = RobotRates {
            velocity: Some(OWN),
            acceleration: Some([10.0; 7]),
            jerk: Some([100.0; 7]),
        };
        let own = LimitsRequest::default().held_to(&robot).unwrap();
        // The robot's own jerk limit is dropped, and said to be; all kept when time-optimal.
        let line = own.for_line(LineTiming::Law(TimeLaw::Trapezoidal)).unwrap();
        assert_eq!((line.velocity, line.jerk), (Some(OWN), None));
        assert!(
            own.jerk_not_kept(LineTiming::default())
                .unwrap()
                .contains("joint_jerk_limits")
        );
        assert_eq!(own.for_line(LineTiming::TimeOptimal).unwrap(), own.limits);
        assert_eq!(own.jerk_not_kept(LineTiming::TimeOptimal), None);
        // Linear under the robot's own acceleration limits, or the request's.
        let (what, detail) = member(own.for_line(LineTiming::Law(TimeLaw::Linear)));
        assert_eq!(what, "time_scaling");
        assert!(detail.contains("robot's own"), "{detail}");
        let asked = LimitsRequest {
            joint_acceleration: Some([5.0; 7]),
            ..LimitsRequest::default()
        };
        let (_, detail) = member(
            asked
                .held_to(&robot)
                .unwrap()
                .for_line(LineTiming::Law(TimeLaw::Linear)),
        );
        assert!(detail.contains("limits.joint_acceleration"), "{detail}");
        // A jerk or TCP limit asked of a thesis law is refused at its member.
        for (asked, at) in [
            (
                LimitsRequest {
                    joint_jerk: Some([50.0; 7]),
                    ..LimitsRequest::default()
                },
                "limits/joint_jerk",
            ),
            (
                LimitsRequest {
                    cartesian: CartesianLimits {
                        velocity: Some(0.1),
                        acceleration: None,
                    },
                    ..LimitsRequest::default()
                },
                "limits/cartesian_velocity",
            ),
        ] {
            let resolved = asked.held_to(&robot).unwrap();
            assert_eq!(
                member(resolved.for_line(LineTiming::Law(TimeLaw::Quintic))).0,
                at
            );
            assert!(resolved.for_line(LineTiming::TimeOptimal).is_ok());
            // A library caller's request with the limit is refused by its own check too.
            assert_eq!(resolved.limits.unkept_by(TimeLaw::Quintic).unwrap().0, at);
        }
    }

    /// The member a refusal names.
    fn member(r: Result<Limits, PlanError>) -> (String, String) {
        match r {
            Err(PlanError::Invalid { what, detail }) => (what, detail),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_linear_law_is_refused_under_acceleration_limits_only_and_names_whose() {
        let speed_only = RobotRates {
            velocity: Some(OWN),
            ..RobotRates::default()
        };
        let own = LimitsRequest::default().held_to(&speed_only).unwrap();
        assert_eq!(
            own.for_line(LineTiming::Law(TimeLaw::Linear))
                .unwrap()
                .velocity,
            Some(OWN)
        );
        let accelerating = RobotRates {
            acceleration: Some([10.0; 7]),
            ..speed_only
        };
        // A scaling factor is the request's own limit too.
        let scaled = LimitsRequest {
            acceleration_scaling: Some(0.5),
            ..LimitsRequest::default()
        };
        let (what, detail) = member(
            scaled
                .held_to(&accelerating)
                .unwrap()
                .for_line(LineTiming::Law(TimeLaw::Linear)),
        );
        assert_eq!(what, "time_scaling");
        assert!(detail.contains("limits.joint_acceleration"), "{detail}");
    }

    #[test]
    fn a_tcp_or_jerk_limit_is_refused_before_the_linear_law() {
        let robot = RobotRates {
            acceleration: Some([10.0; 7]),
            ..RobotRates::default()
        };
        let tcp = LimitsRequest {
            cartesian: CartesianLimits {
                velocity: None,
                acceleration: Some(1.0),
            },
            joint_jerk: Some([50.0; 7]),
            ..LimitsRequest::default()
        };
        let resolved = tcp.held_to(&robot).unwrap();
        assert_eq!(
            member(resolved.for_line(LineTiming::Law(TimeLaw::Linear))).0,
            "limits/cartesian_acceleration"
        );
        let jerk = LimitsRequest {
            joint_jerk: Some([50.0; 7]),
            ..LimitsRequest::default()
        };
        let resolved = jerk.held_to(&robot).unwrap();
        assert_eq!(
            member(resolved.for_line(LineTiming::Law(TimeLaw::Linear))).0,
            "limits/joint_jerk"
        );
        // Asked for, it is refused, not said to be dropped; a robot without one says nothing.
        assert_eq!(resolved.jerk_not_kept(LineTiming::default()), None);
        let none = LimitsRequest::default().held_to(&robot).unwrap();
        assert_eq!(none.jerk_not_kept(LineTiming::default()), None);
    }

    #[test]
    fn a_scaling_factor_that_puts_a_limit_below_the_least_is_named() {
        let robot = RobotRates {
            velocity: Some([1e-6; 7]),
            ..RobotRates::default()
        };
        let asked = LimitsRequest {
            velocity_scaling: Some(0.5),
            ..LimitsRequest::default()
        };
        match asked.held_to(&robot) {
            Err(PlanError::Invalid { what, detail }) => {
                assert_eq!(what, "limits/velocity_scaling");
                assert!(
                    detail.contains("joint 1") && detail.contains("5e-7"),
                    "{detail}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
