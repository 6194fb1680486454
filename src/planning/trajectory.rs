//! The vocabulary every plan shares, line or sequence: a waypoint, the figures of merit of a
//! plan and the one fold that computes them sample by sample, a joint path along waypoints,
//! the singularity measure, and a waypoint in a robot's terms.

use nalgebra::Vector3;

use crate::kinematics::{
    J2, J4, J6, JointLimits, Joints, LIMIT_TOLERANCE, Pose, Robot, rotation_angle, wrap_to_circle,
};

/// One waypoint of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// 0-based index.
    pub index: usize,
    /// Time from the start (s).
    pub t: f64,
    /// Path parameter.
    pub s: f64,
    /// The planned pose: the flange in the base frame from [`crate::planning::plan_line`], the
    /// TCP in the world from [`crate::planning::plan_robot`].
    pub pose: Pose,
    /// The arm angle (rad, in [-pi, pi]). It is the thesis' arm angle, measured from a
    /// reference that turns with the wrist point's azimuth: where the wrist passes over the
    /// base axis it may leap while the arm itself moves continuously.
    pub arm_angle: f64,
    /// The joints (the DH model's from `plan_line`, the robot's from `plan_robot`).
    pub joints: Joints,
    /// The elbow point (m; in the world from `plan_robot`).
    pub elbow: Vector3<f64>,
    /// dq/dt (rad/s): the joint path's derivative in s (from the closed forms) times ds/dt.
    pub velocities: Joints,
    /// d2q/dt2 (rad/s^2): d2q/ds2 (ds/dt)^2 + dq/ds d2s/dt2. Under the linear time law the
    /// ends' values are those just after the start and just before the stop: the velocity
    /// steps there are not in them.
    pub accelerations: Joints,
}

/// Figures of merit of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Length of the position path (m).
    pub path_length: f64,
    /// Orientation change (rad).
    pub rotation_angle: f64,
    /// Largest |fk(joints) - planned position| (m).
    pub max_position_error: f64,
    /// Largest angle between fk(joints) and the planned orientation (rad).
    pub max_orientation_error: f64,
    /// Largest |q_j(k+1) - q_j(k)| (rad).
    pub max_joint_step: f64,
    /// Largest arm-angle step between waypoints (rad).
    pub max_arm_angle_step: f64,
    /// Smallest distance of any joint to its nearer limit (rad).
    pub min_limit_margin: f64,
    /// Smallest singularity measure min(|sin q2|, |sin q4|, |sin q6|) along the plan: 0 at a
    /// shoulder, elbow (stretched) or wrist singularity.
    pub min_singularity_measure: f64,
    /// Largest |dq/dt| per joint over the waypoints' velocities (rad/s).
    pub max_joint_velocity: Joints,
    /// Largest |d2q/dt2| per joint over the waypoints' accelerations (rad/s^2); None under the
    /// linear time law, whose velocity steps at the ends are unbounded accelerations.
    pub max_joint_acceleration: Option<Joints>,
    /// Each joint's travel along the plan: the sum of |q(k+1) - q(k)| over its waypoints (rad).
    pub joint_travel: Joints,
}

/// One sample as the figures of merit count it.
pub(crate) struct Counted<'a> {
    /// The joints whose steps, travel and limit margin count.
    pub joints: &'a Joints,
    /// Their limit margin ([`JointLimits::min_margin`] of the limits they are in).
    pub margin: f64,
    /// The DH model's joints, whose singularity measure counts.
    pub model: &'a Joints,
    /// The arm angle (rad).
    pub arm_angle: f64,
    /// The planned pose, whose steps make the path's length and rotation (None where they
    /// are known otherwise: a line's).
    pub pose: Option<&'a Pose>,
    /// dq/dt and d2q/dt2.
    pub velocities: &'a Joints,
    /// d2q/dt2.
    pub accelerations: &'a Joints,
    /// The distance (position, orientation) of the joints' pose from the planned one.
    pub error: (f64, f64),
}

/// The figures of merit of a plan, folded over its samples in order: what a [`Summary`] says
/// of any plan, line or sequence, computed in one place.
#[derive(Debug, Clone)]
pub(crate) struct Figures {
    summary: Summary,
    /// The last sample's joints, arm angle and pose.
    before: Option<(Joints, f64, Option<Pose>)>,
}

impl Figures {
    /// No sample counted yet; the accelerations' maxima are kept if `accelerations` (not
    /// under a law whose velocity steps are unbounded accelerations).
    pub(crate) fn new(accelerations: bool) -> Self {
        Figures {
            summary: Summary {
                path_length: 0.0,
                rotation_angle: 0.0,
                max_position_error: 0.0,
                max_orientation_error: 0.0,
                max_joint_step: 0.0,
                max_arm_angle_step: 0.0,
                min_limit_margin: f64::INFINITY,
                min_singularity_measure: f64::INFINITY,
                max_joint_velocity: [0.0; 7],
                max_joint_acceleration: accelerations.then_some([0.0; 7]),
                joint_travel: [0.0; 7],
            },
            before: None,
        }
    }

    /// Count velocities and accelerations into the maxima (a sample's, or those at a time
    /// between samples).
    pub(crate) fn take_rates(&mut self, velocity: &Joints, acceleration: &Joints) {
        let out = &mut self.summary;
        for j in 0..7 {
            let v = &mut out.max_joint_velocity[j];
            *v = v.max(velocity[j].abs());
            if let Some(a) = out.max_joint_acceleration.as_mut() {
                a[j] = a[j].max(acceleration[j].abs());
            }
        }
    }

    /// Count a distance (position, orientation) of a pose from the planned one.
    pub(crate) fn take_error(&mut self, error: (f64, f64)) {
        let out = &mut self.summary;
        out.max_position_error = out.max_position_error.max(error.0);
        out.max_orientation_error = out.max_orientation_error.max(error.1);
    }

    /// Count the next sample.
    pub(crate) fn take(&mut self, c: &Counted) {
        self.take_error(c.error);
        let out = &mut self.summary;
        if let Some((joints, arm_angle, pose)) = &self.before {
            if let (Some(a), Some(b)) = (pose, c.pose) {
                out.path_length += (b.position - a.position).norm();
                out.rotation_angle += rotation_angle(&(a.rotation.transpose() * b.rotation));
            }
            for (j, (a, b)) in c.joints.iter().zip(joints).enumerate() {
                out.max_joint_step = out.max_joint_step.max((a - b).abs());
                out.joint_travel[j] += (a - b).abs();
            }
            out.max_arm_angle_step = out
                .max_arm_angle_step
                .max(wrap_to_circle(c.arm_angle - arm_angle).abs());
        }
        out.min_limit_margin = out.min_limit_margin.min(c.margin);
        out.min_singularity_measure = out
            .min_singularity_measure
            .min(singularity_measure(c.model).min(c.model[J4].sin().abs()));
        self.take_rates(c.velocities, c.accelerations);
        self.before = Some((*c.joints, c.arm_angle, c.pose.copied()));
    }

    /// The figures so far: a joint at its limit to rounding is within it (a fraction of 0 or
    /// 1 puts the arm angle on the band's edge), its margin 0, not -1e-16.
    pub(crate) fn summary(&self) -> Summary {
        let mut out = self.summary.clone();
        if out.min_limit_margin > -LIMIT_TOLERANCE {
            out.min_limit_margin = out.min_limit_margin.max(0.0);
        }
        out
    }
}

/// How many times the straight distance between its ends a joint may travel before a plan
/// says why it is long.
const LONG_TRAVEL: f64 = 3.0;
/// A joint's travel below its ends' distance plus this (rad, a quarter turn) is not long
/// whatever the ratio: on a straight line the elbow bends and stretches again by tens of
/// degrees (40 deg on the thesis' X line) and ends where it began.
const LONG_TRAVEL_SLACK: f64 = std::f64::consts::FRAC_PI_2;

/// A warning for the joints whose `travel` is several times the straight distance between
/// their `first` values and `last` (the goal's joints nearest the start, in any
/// configuration), naming them with both: a line whose joints take the long way (a joint that
/// may not pass through 0 or its stop turns others round instead).
pub(crate) fn long_travel(travel: &Joints, first: &Joints, last: &Joints) -> Option<String> {
    let long: Vec<String> = (0..7)
        .filter_map(|j| {
            // The real difference: a joint moving straight to the goal passes the angles
            // between, never +-pi.
            let straight = (last[j] - first[j]).abs();
            (travel[j] > LONG_TRAVEL * straight && travel[j] > straight + LONG_TRAVEL_SLACK).then(
                || {
                    format!(
                        "joint {} travels {:.1} deg where the goal's nearest joints are {:.1} deg away",
                        j + 1,
                        travel[j].to_degrees(),
                        straight.to_degrees()
                    )
                },
            )
        })
        .collect();
    (!long.is_empty()).then(|| {
        format!(
            "a long way round: {} (a line keeps its configuration, so a joint that may not pass through 0 or its stop turns the others round it; a PTP to the goal, or another configuration, is shorter)",
            long.join(", ")
        )
    })
}

/// An arm angle and a joint vector per waypoint.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct JointPath {
    /// The arm angle of each waypoint (rad, in [-pi, pi]).
    pub psi: Vec<f64>,
    /// The joints of each waypoint.
    pub q: Vec<Joints>,
}

impl JointPath {
    pub(crate) fn with_capacity(n: usize) -> Self {
        JointPath {
            psi: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
        }
    }

    pub(crate) fn push(&mut self, psi: f64, q: Joints) {
        self.psi.push(psi);
        self.q.push(q);
    }

    /// The smallest limit margin along the path.
    pub fn margin(&self, limits: &JointLimits) -> f64 {
        self.q
            .iter()
            .map(|q| limits.min_margin(q))
            .fold(f64::INFINITY, f64::min)
    }
}

/// The measure of the shoulder and wrist singularities: min(|sin q2|, |sin q6|), 0 where axes
/// 1 and 3 (or 5 and 7) line up.
pub fn singularity_measure(q: &Joints) -> f64 {
    q[J2].sin().abs().min(q[J6].sin().abs())
}

/// The model's waypoint `w` in `robot`'s terms: the TCP pose and the elbow in the world, the
/// robot's joints and their rates.
pub(crate) fn in_robot(robot: &Robot, w: &mut Waypoint) {
    w.pose = robot.tcp_in_world(&w.pose);
    w.elbow = robot.point_in_world(&w.elbow);
    w.joints = robot.from_model_joints(&w.joints);
    rates_in_robot(robot, &mut w.velocities);
    rates_in_robot(robot, &mut w.accelerations);
}

/// A rate of the model's joints (any derivative, in time or in s) in `robot`'s terms: turned
/// over where a joint turns the other way.
pub(crate) fn rates_in_robot(robot: &Robot, rates: &mut Joints) {
    for (r, d) in rates.iter_mut().zip(robot.joint_map().directions) {
        *r *= d.value();
    }
}
