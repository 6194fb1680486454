//! The robot a user owns: the DH model of table 3.1 seen through the robot's own joint angles
//! (a direction and a zero offset per joint), with a tool (the TCP on the flange) and a base
//! frame (where the robot stands in the world). This is the one place where the user's joints
//! and frames meet the model's: the closed forms stay on the model, and everything in and out
//! of [`Robot`] is the robot's own.
//!
//! The model's joint is `q_dh = direction * q + offset`; a pose in is the TCP in the world, and
//! the model solves for the flange in the base frame, `flange = base^-1 * tcp * tool^-1`.

use nalgebra::{Matrix6, Vector3};

use super::angle::wrap_angle;
use super::constraints::{ConstraintsAt, ElbowConstraints};
use super::error::{KinematicsError, finite};
use super::feasible::{
    ConstrainedSet, Extreme, FeasibleSet, NoSolution, best_arm_angle, best_arm_angle_within,
    feasible_set, feasible_set_within, no_solution_reason,
};
use super::forward::{ArmPoints, ArmState, ForwardSolution, arm_state, flange_pose, forward};
use super::inverse::ArmAngleIk;
use super::pose::Pose;
use super::reference::OutOfReach;
use super::robot::{Configuration, J2, J4, J6, JointLimits, Joints, LinkLengths, Sign, SrsRobot};

/// Slack (rad) on the model's limits of a joint with an offset: limits given to the digits of a
/// document (a URDF's 2.96706) shifted by an offset of pi may land a few ulps past pi.
const OFFSET_LIMIT_SLACK: f64 = 1e-12;

/// How the robot's joints map to the model's: `q_dh = direction * q + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMap {
    /// Whether each joint turns as the model's (`Positive`) or the other way round.
    pub directions: [Sign; 7],
    /// The model's angle of each joint at the robot's zero (rad).
    pub offsets: Joints,
}

impl JointMap {
    /// The model's own joints: all directions positive, no offsets.
    pub const IDENTITY: JointMap = JointMap {
        directions: [Sign::Positive; 7],
        offsets: [0.0; 7],
    };

    /// The model's joint angles of the robot's `q` (not wrapped: the model is periodic).
    pub fn to_model(&self, q: &Joints) -> Joints {
        std::array::from_fn(|j| self.directions[j].value() * q[j] + self.offsets[j])
    }

    /// The robot's joint angles of the model's `q_dh`, in (-pi, pi].
    pub fn from_model(&self, q_dh: &Joints) -> Joints {
        std::array::from_fn(|j| self.one_from_model(j, q_dh[j]))
    }

    fn one_from_model(&self, j: usize, value: f64) -> f64 {
        if self.offsets[j] == 0.0 {
            // Exact: the model's angle, or its negative, both already in (-pi, pi].
            wrap_angle(self.directions[j].value() * value)
        } else {
            wrap_angle(self.directions[j].value() * (value - self.offsets[j]))
        }
    }

    /// The model's configuration of the robot's `c`, and (the map is its own inverse) the
    /// robot's of the model's: each sign turned with its joint's direction.
    pub fn configuration(&self, c: Configuration) -> Configuration {
        let turn = |s: Sign, j: usize| {
            if self.directions[j] == Sign::Positive {
                s
            } else if s == Sign::Positive {
                Sign::Negative
            } else {
                Sign::Positive
            }
        };
        Configuration::new(turn(c.shoulder, J2), turn(c.elbow, J4), turn(c.wrist, J6))
    }

    /// The robot's limits in the model's angles: a reversed joint swaps and negates its
    /// limits, an offset shifts them. With an offset they must stay within [-pi, pi].
    pub fn model_limits(&self, limits: &JointLimits) -> Result<JointLimits, KinematicsError> {
        let mut out = *limits;
        for j in 0..7 {
            let d = self.directions[j].value();
            let o = self.offsets[j];
            let (a, b) = (d * limits.lower[j] + o, d * limits.upper[j] + o);
            let (lower, upper) = if a <= b { (a, b) } else { (b, a) };
            if o != 0.0 {
                let pi = std::f64::consts::PI + OFFSET_LIMIT_SLACK;
                if lower < -pi || upper > pi {
                    return Err(KinematicsError::OffsetLimitsWrap {
                        joint: j + 1,
                        offset: o,
                        lower,
                        upper,
                    });
                }
            }
            out.lower[j] = lower;
            out.upper[j] = upper;
        }
        Ok(out)
    }
}

impl Default for JointMap {
    fn default() -> Self {
        JointMap::IDENTITY
    }
}

/// A robot: its DH model, its own joints and limits, its tool and its base.
/// Immutable and `Send + Sync`, like the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// The DH model, with the limits in the model's angles.
    model: SrsRobot,
    /// The robot's own limits.
    limits: JointLimits,
    joints: JointMap,
    /// The TCP relative to the flange.
    tool: Pose,
    /// The robot's base relative to the world.
    base: Pose,
}

impl From<SrsRobot> for Robot {
    /// The model as a robot: its own joints, the flange as TCP, the base as world.
    fn from(model: SrsRobot) -> Self {
        Robot {
            model,
            limits: *model.limits(),
            joints: JointMap::IDENTITY,
            tool: Pose::identity(),
            base: Pose::identity(),
        }
    }
}

impl Robot {
    /// A robot from its link lengths, its own joint limits, the map of its joints to the
    /// model's, its tool and its base; validated as [`SrsRobot::new`] (the limits as given and
    /// in the model's angles) and [`JointMap::model_limits`], offsets finite.
    ///
    /// ```
    /// use swivel::kinematics::{JointLimits, JointMap, LinkLengths, Pose, Robot, Sign, SrsRobot};
    /// let mut joints = JointMap::IDENTITY;
    /// joints.directions[3] = Sign::Negative;
    /// let robot = Robot::new(LinkLengths::LWA, JointLimits::TABLE_5_1, joints,
    ///     Pose::identity(), Pose::identity()).unwrap();
    /// let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
    /// let lwa = Robot::from(SrsRobot::LWA);
    /// let mut mirrored = q;
    /// mirrored[3] = -0.4;
    /// assert_eq!(robot.tcp_pose(&mirrored), lwa.tcp_pose(&q));
    /// ```
    pub fn new(
        links: LinkLengths,
        limits: JointLimits,
        joints: JointMap,
        tool: Pose,
        base: Pose,
    ) -> Result<Self, KinematicsError> {
        SrsRobot::new(links, limits)?;
        for (j, &o) in joints.offsets.iter().enumerate() {
            finite(|| format!("offset of joint {}", j + 1), o)?;
        }
        let model = SrsRobot::new(links, joints.model_limits(&limits)?)?;
        Ok(Robot {
            model,
            limits,
            joints,
            tool,
            base,
        })
    }

    /// The DH model the closed forms run on (limits in the model's angles).
    pub fn model(&self) -> &SrsRobot {
        &self.model
    }

    /// The link lengths.
    pub fn links(&self) -> &LinkLengths {
        self.model.links()
    }

    /// The robot's own joint limits.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// How the robot's joints map to the model's.
    pub fn joint_map(&self) -> &JointMap {
        &self.joints
    }

    /// The TCP relative to the flange.
    pub fn tool(&self) -> &Pose {
        &self.tool
    }

    /// This robot with `tool` as its TCP relative to the flange.
    pub fn with_tool(self, tool: Pose) -> Self {
        Robot { tool, ..self }
    }

    /// The base relative to the world.
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The model's joints of the robot's `q`.
    pub fn to_model_joints(&self, q: &Joints) -> Joints {
        self.joints.to_model(q)
    }

    /// The robot's joints of the model's `q_dh`, each in (-pi, pi].
    pub fn from_model_joints(&self, q_dh: &Joints) -> Joints {
        self.joints.from_model(q_dh)
    }

    /// The model's configuration of the robot's (and the robot's of the model's).
    pub fn configuration(&self, c: Configuration) -> Configuration {
        self.joints.configuration(c)
    }

    /// The TCP in the base frame of a TCP pose in the world (what the planner's line joins).
    pub fn tcp_in_base(&self, tcp: &Pose) -> Pose {
        self.base.inverse().compose(tcp)
    }

    /// The flange in the base frame (what the model solves for) of a TCP pose in the world.
    pub fn flange_in_base(&self, tcp: &Pose) -> Pose {
        self.tcp_in_base(tcp).compose(&self.tool.inverse())
    }

    /// The TCP in the world of the model's flange pose in the base frame.
    pub fn tcp_in_world(&self, flange: &Pose) -> Pose {
        self.base.compose(flange).compose(&self.tool)
    }

    /// A point of the model's base frame (an elbow, a wrist) in the world.
    pub fn point_in_world(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.base.transform_point(p)
    }

    /// The TCP in the world at the robot's joints `q`: the fast path.
    pub fn tcp_pose(&self, q: &Joints) -> Pose {
        self.tcp_in_world(&flange_pose(&self.model, &self.to_model_joints(q)))
    }

    /// The TCP pose, the arm's points (in the world) and the arm angle of the robot's `q`,
    /// without the Jacobian: the same numbers as [`Robot::forward`]'s.
    pub fn arm_state(&self, q: &Joints) -> ArmState {
        let model = arm_state(&self.model, &self.to_model_joints(q));
        ArmState {
            pose: self.tcp_in_world(&model.pose),
            points: self.points_in_world(&model.points),
            arm_angle: model.arm_angle,
        }
    }

    /// The arm's points of the model (base frame) in the world.
    fn points_in_world(&self, p: &ArmPoints) -> ArmPoints {
        ArmPoints {
            shoulder: self.point_in_world(&p.shoulder),
            elbow: self.point_in_world(&p.elbow),
            wrist: self.point_in_world(&p.wrist),
            flange: self.point_in_world(&p.flange),
        }
    }

    /// Position (m) and orientation (rad) residual of the robot's `q` against a TCP pose in
    /// the world.
    pub fn residual(&self, tcp: &Pose, q: &Joints) -> (f64, f64) {
        self.tcp_pose(q).distance(tcp)
    }

    /// Full forward kinematics of the robot's `q`, everything in the robot's terms: the TCP
    /// pose and the points in the world, the configuration of its joints, its limits, and the
    /// Jacobian of the TCP in the world frame with respect to its joints.
    pub fn forward(&self, q: &Joints) -> Result<ForwardSolution, KinematicsError> {
        for (j, &v) in q.iter().enumerate() {
            finite(|| format!("joint {}", j + 1), v)?;
        }
        let fk = forward(&self.model, &self.to_model_joints(q))?;
        // The TCP moves as the flange plus w x r, r the tool offset in the base frame; a
        // reversed joint's column turns over; the base turns both rows.
        let r = fk.pose.rotation * self.tool.position;
        let rb = self.base.rotation;
        let mut jacobian = fk.jacobian;
        for i in 0..7 {
            let d = self.joints.directions[i].value();
            let v = fk.jacobian.fixed_view::<3, 1>(0, i).into_owned();
            let w = fk.jacobian.fixed_view::<3, 1>(3, i).into_owned();
            let v_tcp = rb * (v + w.cross(&r)) * d;
            let w_tcp = rb * w * d;
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&v_tcp);
            jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&w_tcp);
        }
        let jjt: Matrix6<f64> = jacobian * jacobian.transpose();
        Ok(ForwardSolution {
            pose: self.tcp_in_world(&fk.pose),
            points: self.points_in_world(&fk.points),
            arm_angle: fk.arm_angle,
            configuration: self.configuration(fk.configuration),
            limit_violations: self.limits.violations(q),
            jacobian,
            manipulability: jjt.determinant().max(0.0).sqrt(),
            singularity: fk.singularity,
        })
    }

    /// The model's solver for a TCP pose in the world, or why its wrist point is out of reach.
    pub fn ik(&self, tcp: &Pose) -> Result<ArmAngleIk, OutOfReach> {
        ArmAngleIk::new(&self.model, &self.flange_in_base(tcp))
    }

    /// The robot's joints at arm angle `psi` in the robot's configuration `c`.
    pub fn solve(&self, ik: &ArmAngleIk, psi: f64, c: Configuration) -> Joints {
        self.from_model_joints(&ik.solve(psi, self.configuration(c)))
    }

    /// The elbow point in the world at arm angle `psi`.
    pub fn elbow(&self, ik: &ArmAngleIk, psi: f64) -> Vector3<f64> {
        self.point_in_world(&ik.elbow(psi))
    }

    /// The feasible set of the robot's configuration `c`, in the robot's terms: its
    /// configuration, and each joint's extremes in its own angles.
    pub fn feasible_set(&self, ik: &ArmAngleIk, c: Configuration) -> FeasibleSet {
        self.in_robot_terms(
            feasible_set(ik, self.model.limits(), self.configuration(c)),
            c,
        )
    }

    /// World constraints in the base frame, where the model (and [`ElbowConstraints::at`] with
    /// this robot's [`Robot::ik`]) measures them.
    pub fn constraints_in_base(&self, world: &ElbowConstraints) -> ElbowConstraints {
        world.in_frame(&self.base)
    }

    /// [`Robot::feasible_set`] under the constraints `at` (in the base frame, at `ik`'s pose):
    /// each constraint's own set beside the joints'.
    pub fn feasible_set_within(
        &self,
        ik: &ArmAngleIk,
        c: Configuration,
        at: &ConstraintsAt<'_>,
    ) -> ConstrainedSet {
        let ConstrainedSet { set, constraints } =
            feasible_set_within(ik, self.model.limits(), self.configuration(c), at);
        ConstrainedSet {
            set: self.in_robot_terms(set, c),
            constraints,
        }
    }

    fn in_robot_terms(&self, mut set: FeasibleSet, c: Configuration) -> FeasibleSet {
        set.configuration = c;
        for jf in set.joints.iter_mut() {
            let j = jf.joint - 1;
            // A joint that passes +-pi has -pi and pi as its extremes; without an offset they
            // stay -pi and pi (the joints' own map takes -pi to pi, and the minimum would be
            // the maximum).
            let map = |e: Extreme| Extreme {
                arm_angle: e.arm_angle,
                value: if self.joints.offsets[j] == 0.0 {
                    self.joints.directions[j].value() * e.value
                } else {
                    self.joints.one_from_model(j, e.value)
                },
            };
            let (min, max) = (map(jf.min), map(jf.max));
            (jf.min, jf.max) = if self.joints.directions[j] == Sign::Positive {
                (min, max)
            } else {
                (max, min)
            };
        }
        set
    }

    /// The robot's joints at the best arm angle of a feasible set from
    /// [`Robot::feasible_set`], with that angle and its margin.
    pub fn best_solution(&self, ik: &ArmAngleIk, set: &FeasibleSet) -> Option<(f64, f64, Joints)> {
        let c = set.configuration;
        best_arm_angle(
            ik,
            self.configuration(c),
            self.model.limits(),
            &set.intervals,
        )
        .map(|(psi, m)| (psi, m, self.solve(ik, psi, c)))
    }

    /// The robot's joints at the best arm angle of the set of a [`ConstrainedSet`] from
    /// [`Robot::feasible_set_within`] under the same constraints `at`: the arm angle where the
    /// smaller of the joints' margin and the constraints' scaled clearance is largest, with that
    /// arm angle, the joints' own margin there (rad) and the joints.
    pub fn best_solution_within(
        &self,
        ik: &ArmAngleIk,
        set: &FeasibleSet,
        at: &ConstraintsAt<'_>,
    ) -> Option<(f64, f64, Joints)> {
        let c = set.configuration;
        best_arm_angle_within(
            ik,
            self.configuration(c),
            self.model.limits(),
            &set.intervals,
            at,
        )
        .map(|(psi, _)| {
            let q = self.solve(ik, psi, c);
            (psi, self.limits.min_margin(&q), q)
        })
    }

    /// [`Robot::no_solution_reason`] when the constraints `at` may be what empties the sets:
    /// [`NoSolution::Constraints`] if some configuration has arm angles within the joint limits.
    pub fn no_solution_reason_within(
        &self,
        ik: &ArmAngleIk,
        configurations: &[Configuration],
        at: &ConstraintsAt<'_>,
    ) -> NoSolution {
        let joints_allow = configurations.iter().any(|&c| {
            !super::feasible::feasible_intervals(ik, self.model.limits(), self.configuration(c))
                .is_empty()
        });
        if !at.is_empty() && joints_allow {
            NoSolution::Constraints
        } else {
            self.no_solution_reason(ik, configurations)
        }
    }

    /// Why no configuration of `configurations` (the robot's) has a solution, with joint 4's
    /// limits the robot's own.
    pub fn no_solution_reason(
        &self,
        ik: &ArmAngleIk,
        configurations: &[Configuration],
    ) -> NoSolution {
        let model: Vec<Configuration> = configurations
            .iter()
            .map(|&c| self.configuration(c))
            .collect();
        match no_solution_reason(ik, self.model.limits(), &model) {
            NoSolution::ElbowLimit { elbow_angle, .. } => NoSolution::ElbowLimit {
                elbow_angle,
                lower: self.limits.lower[J4],
                upper: self.limits.upper[J4],
            },
            other => other,
        }
    }
}

/// A test robot whose joints differ from the model's in every way a joint map allows
/// (reversed joints, offsets) and whose limits are its own, with `tool` and `base`.
#[cfg(test)]
pub(crate) fn mapped_robot(tool: Pose, base: Pose) -> Robot {
    let joints = JointMap {
        directions: [
            Sign::Negative,
            Sign::Positive,
            Sign::Positive,
            Sign::Negative,
            Sign::Positive,
            Sign::Negative,
            Sign::Positive,
        ],
        offsets: [0.3, 0.0, -0.2, 0.0, 0.1, 0.0, 1.0],
    };
    let limits = JointLimits {
        lower: [-2.5, -2.0, -2.8, -2.0, -2.9, -2.0, -2.0],
        upper: [2.5, 2.0, 2.8, 2.0, 2.9, 2.0, 2.0],
    };
    Robot::new(LinkLengths::LWA, limits, joints, tool, base).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use std::f64::consts::PI;

    fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle)
            .into_inner()
    }

    fn tool() -> Pose {
        Pose::new(
            axis_rotation(&Vector3::new(1.0, 2.0, 0.5), 0.7),
            Vector3::new(0.02, -0.03, 0.15),
        )
    }

    fn base() -> Pose {
        Pose::new(
            axis_rotation(&Vector3::new(0.3, -1.0, 0.2), 2.1),
            Vector3::new(0.5, 1.0, 0.8),
        )
    }

    fn mapped() -> Robot {
        mapped_robot(tool(), base())
    }

    #[test]
    fn the_arm_state_is_what_forward_kinematics_shows() {
        let robot = mapped();
        for q in [
            [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1],
            [-2.0, -0.4, 1.1, -0.7, 2.5, -1.2, 3.0],
            // Stretched: no arm angle.
            [0.0, 0.5, 0.0, 0.0, 0.0, 0.3, 0.0],
        ] {
            let fk = robot.forward(&q).unwrap();
            let state = robot.arm_state(&q);
            assert_eq!(state.pose, fk.pose);
            assert_eq!(state.points, fk.points);
            assert_eq!(state.arm_angle, fk.arm_angle);
        }
    }

    #[test]
    fn joints_round_trip_and_stay_in_range() {
        let robot = mapped();
        for q in [
            [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7],
            [PI, -PI + 1e-9, 2.9, -3.0, 3.1, 0.0, -2.0],
        ] {
            let back = robot.from_model_joints(&robot.to_model_joints(&q));
            for j in 0..7 {
                assert!(back[j] > -PI && back[j] <= PI);
                assert!(
                    wrap_angle(back[j] - q[j]).abs() < 1e-15,
                    "{q:?} -> {back:?}"
                );
            }
        }
    }

    #[test]
    fn model_limits_swap_negate_and_shift() {
        let robot = mapped();
        let m = robot.model().limits();
        assert_eq!((m.lower[0], m.upper[0]), (-2.5 + 0.3, 2.5 + 0.3));
        assert_eq!((m.lower[3], m.upper[3]), (-2.0, 2.0));
        assert_eq!((m.lower[6], m.upper[6]), (-2.0 + 1.0, 2.0 + 1.0));
        // Every joint vector within the robot's limits is within the model's, and back.
        for q in [
            [2.5, 2.0, 2.8, -2.0, -2.9, 2.0, 2.0],
            [-2.5, -2.0, -2.8, 2.0, 2.9, -2.0, -2.0],
        ] {
            assert!(robot.limits().violations(&q).is_empty());
            assert!(m.violations(&robot.to_model_joints(&q)).is_empty());
        }
    }

    #[test]
    fn an_offset_that_takes_the_limits_past_pi_is_refused() {
        let mut joints = JointMap::IDENTITY;
        joints.offsets[1] = 1.0;
        let e = Robot::new(
            LinkLengths::LWA,
            JointLimits::TABLE_5_1,
            joints,
            Pose::identity(),
            Pose::identity(),
        )
        .unwrap_err();
        assert!(
            matches!(e, KinematicsError::OffsetLimitsWrap { joint: 2, offset, upper, .. }
                if offset == 1.0 && (upper - (123f64.to_radians() + 1.0)).abs() < 1e-15),
            "{e:?}"
        );
    }

    #[test]
    fn forward_of_ik_is_the_tcp_pose_with_tool_and_base() {
        let robot = mapped();
        let q0 = [0.4, 0.7, -0.3, 1.1, 0.5, -0.9, 0.2];
        let tcp = robot.tcp_pose(&q0);
        let ik = robot.ik(&tcp).unwrap();
        for c in Configuration::ALL {
            for psi in [-2.0, 0.0, 1.3] {
                let q = robot.solve(&ik, psi, c);
                let (dp, dr) = robot.residual(&tcp, &q);
                assert!(dp < 1e-12 && dr < 1e-12, "{c} {psi}: {dp} {dr}");
                assert_eq!(robot.forward(&q).unwrap().configuration, c);
            }
        }
    }

    #[test]
    fn jacobian_is_the_tcp_velocity_in_the_world() {
        let robot = mapped();
        let q = [0.4, 0.7, -0.3, 1.1, 0.5, -0.9, 0.2];
        let fk = robot.forward(&q).unwrap();
        let h = 1e-6;
        for i in 0..7 {
            let (mut a, mut b) = (q, q);
            a[i] += h;
            b[i] -= h;
            let (pa, pb) = (robot.tcp_pose(&a), robot.tcp_pose(&b));
            let v = (pa.position - pb.position) / (2.0 * h);
            let dr = (pa.rotation - pb.rotation) / (2.0 * h) * fk.pose.rotation.transpose();
            let w = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            for k in 0..3 {
                assert!((fk.jacobian[(k, i)] - v[k]).abs() < 1e-8, "v {i} {k}");
                assert!((fk.jacobian[(k + 3, i)] - w[k]).abs() < 1e-8, "w {i} {k}");
            }
        }
    }

    #[test]
    fn points_are_in_the_world() {
        let robot = mapped();
        let q = [0.4, 0.7, -0.3, 1.1, 0.5, -0.9, 0.2];
        let fk = robot.forward(&q).unwrap();
        let flange = robot
            .base()
            .compose(&flange_pose(robot.model(), &robot.to_model_joints(&q)));
        assert!((fk.points.flange - flange.position).norm() < 1e-15);
        let tcp = flange.transform_point(&robot.tool().position);
        assert!((fk.pose.position - tcp).norm() < 1e-15);
    }

    #[test]
    fn feasible_sets_and_extremes_are_in_the_robots_joints() {
        let robot = mapped();
        let tcp = robot.tcp_pose(&[0.4, 0.7, -0.3, 1.1, 0.5, -0.9, 0.2]);
        let ik = robot.ik(&tcp).unwrap();
        for c in Configuration::ALL {
            let set = robot.feasible_set(&ik, c);
            assert_eq!(set.configuration, c);
            let n = 4000;
            for i in 0..=n {
                let psi = -PI + 2.0 * PI * i as f64 / n as f64;
                let q = robot.solve(&ik, psi, c);
                let near_edge = set
                    .intervals
                    .intervals()
                    .iter()
                    .any(|&(lo, hi)| (psi - lo).abs() < 1e-6 || (psi - hi).abs() < 1e-6);
                if !near_edge {
                    let inside = robot.limits().violations(&q).is_empty();
                    assert_eq!(inside, set.intervals.contains(psi), "{c} psi {psi}");
                }
                // Joints without an offset: each value within its extremes.
                for jf in set
                    .joints
                    .iter()
                    .filter(|jf| robot.joint_map().offsets[jf.joint - 1] == 0.0)
                {
                    let v = q[jf.joint - 1];
                    assert!(
                        v >= jf.min.value - 1e-9 && v <= jf.max.value + 1e-9,
                        "{c} joint {}",
                        jf.joint
                    );
                }
            }
            if let Some((psi, margin, q)) = robot.best_solution(&ik, &set) {
                assert!(set.intervals.contains(psi));
                assert_eq!(q, robot.solve(&ik, psi, c));
                assert!((robot.limits().min_margin(&q) - margin).abs() < 1e-9);
            }
        }
    }

    /// The robot's extremes of each joint against a dense sampling of its own joints over the
    /// whole turn of psi: the LWA's q3 and q5 at the README's pose pass +-pi, their extremes
    /// -pi and pi (the minimum was reported as +pi); the iiwa's joints run the other way.
    #[test]
    fn a_robots_extremes_agree_with_sampling_also_where_a_joint_wraps() {
        use crate::kinematics::Profile;
        let poses = [
            Pose::new(Matrix3::identity(), Vector3::new(-0.003, 0.3, 0.5)),
            Pose::new(
                Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
                Vector3::new(0.3, 0.2, 0.5),
            ),
        ];
        let n = 100_000;
        for name in ["lwa", "iiwa14"] {
            let robot = crate::kinematics::model(name).unwrap().robot();
            for pose in &poses {
                let ik = robot.ik(pose).unwrap();
                for c in Configuration::ALL {
                    let set = robot.feasible_set(&ik, c);
                    // The sampled extremes, and each joint's largest step between samples (a
                    // wrap's excepted): the sampled extremes are that near the true ones.
                    let (mut lo, mut hi) = ([f64::INFINITY; 7], [f64::NEG_INFINITY; 7]);
                    let mut step = [0.0f64; 7];
                    let mut last: Option<Joints> = None;
                    for i in 0..=n {
                        let q = robot.solve(&ik, -PI + 2.0 * PI * i as f64 / n as f64, c);
                        for j in 0..7 {
                            lo[j] = lo[j].min(q[j]);
                            hi[j] = hi[j].max(q[j]);
                            if let Some(p) = last {
                                let d = (q[j] - p[j]).abs();
                                if d < PI {
                                    step[j] = step[j].max(d);
                                }
                            }
                        }
                        last = Some(q);
                    }
                    for (j, f) in set.joints.iter().enumerate() {
                        if f.profile == Profile::Singular {
                            continue;
                        }
                        let slack = step[j] + 1e-9;
                        assert!(
                            (f.min.value - lo[j]).abs() <= slack
                                && (f.max.value - hi[j]).abs() <= slack,
                            "{name} {c} joint {}: reported [{}, {}], sampled [{}, {}]",
                            j + 1,
                            f.min.value,
                            f.max.value,
                            lo[j],
                            hi[j]
                        );
                    }
                }
            }
        }
    }
}
