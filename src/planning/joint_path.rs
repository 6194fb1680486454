//! Elbow constraints along a joint-space move (a PTP), certified rather than sampled: between
//! two instants checked, no region constraint can be violated, because its clearance is a
//! distance that changes no faster than the arm's points move, and they move no faster than
//! the joints' speed limits allow.
//!
//! A sphere's or a half-space's clearance is 1-Lipschitz in each of the elbow E and wrist W
//! (the shoulder S is fixed; a point of a link moves no faster than the faster of its ends).
//! Joints 1 to 3 turn about axes through S, joint 4 about one through E; so |dE/dt| <= |SE|
//! (|dq1| + |dq2| + |dq3|) and |dW/dt| <= (|SE| + |EW|) (|dq1| + |dq2| + |dq3|) + |EW| |dq4|.
//! With L the larger bound under the speed limits, a clearance c at t holds the constraint
//! over [t, t + c / L): the next instant checked is there, or MIN_STEP on where that is less
//! (a path grazing a constraint, or ending on its boundary as a goal nearest within it does),
//! so that between the instants checked no part goes deeper than L MIN_STEP (a few
//! micrometres) into a region.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::kinematics::{ElbowConstraints, Joints, Robot};

use super::ptp::JointMove;

/// The shortest step between two instants checked (s): 1 us, a few micrometres of the arm's
/// points at their speed bound.
pub const MIN_STEP: f64 = 1e-6;

/// Depth (m) into a region at an instant checked that is rounding, not a violation: a goal
/// nearest within the constraints is on their boundary to rounding.
pub const TOUCH: f64 = 1e-9;

/// How many instants are checked between two looks at the cancel flag.
const CANCEL_EVERY: usize = 4096;

/// Where a move first comes within reach of a constraint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blocked {
    /// When (s from the move's start).
    pub t: f64,
    /// The constraint's index.
    pub constraint: usize,
    /// Its clearance there (m): negative, deeper than TOUCH.
    pub clearance: f64,
    /// The robot's joints there.
    pub joints: Joints,
}

/// The fastest the elbow or wrist of `robot` can move (m/s) with joint speeds at most
/// `speeds` (rad/s).
pub fn point_speed_bound(robot: &Robot, speeds: &Joints) -> f64 {
    let links = robot.model().links();
    let (upper, fore) = (links.shoulder_elbow, links.elbow_wrist);
    let shoulder = speeds[0].abs() + speeds[1].abs() + speeds[2].abs();
    (upper * shoulder).max((upper + fore) * shoulder + fore * speeds[3].abs())
}

/// The first instant of `motion` (from its start) checked at which one of `constraints`'
/// regions (in the world, as `robot`'s points) is entered deeper than TOUCH, or None if the
/// whole move keeps them (to the point speed bound under `speeds` over MIN_STEP between the
/// instants checked). Arm-angle constraints are not
/// checked (the caller refuses them on a joint move: the arm angle is not Lipschitz in the
/// joints near the shoulder singularity). None when cancelled, which the caller checks.
pub fn first_block(
    robot: &Robot,
    constraints: &ElbowConstraints,
    motion: &JointMove,
    speeds: &Joints,
    cancel: &AtomicBool,
) -> Option<Blocked> {
    let regions: Vec<(usize, _)> = constraints
        .items()
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_region())
        .collect();
    if regions.is_empty() {
        return None;
    }
    let bound = point_speed_bound(robot, speeds).max(f64::MIN_POSITIVE);
    let duration = motion.duration();
    let mut t: f64 = 0.0;
    for checked in 0.. {
        if checked % CANCEL_EVERY == CANCEL_EVERY - 1 && cancel.load(Ordering::Relaxed) {
            return None;
        }
        let joints = motion.at(t).joints;
        let p = robot.arm_state(&joints).points;
        let (constraint, clearance) = regions
            .iter()
            .map(|(i, c)| (*i, c.clearance(&p.shoulder, &p.elbow, &p.wrist, 0.0)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("regions is not empty");
        if clearance < -TOUCH {
            return Some(Blocked {
                t,
                constraint,
                clearance,
                joints,
            });
        }
        if t >= duration {
            return None;
        }
        t = (t + (clearance / bound).max(MIN_STEP)).min(duration);
    }
    unreachable!("the loop returns")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{ElbowConstraint, Parts, SrsRobot};
    use crate::planning::RateLimits;
    use nalgebra::Vector3;

    const LIMITS: RateLimits = RateLimits {
        velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
        acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
    };

    fn sphere(center: Vector3<f64>, radius: f64, parts: Parts) -> ElbowConstraints {
        ElbowConstraints::new(vec![ElbowConstraint::Sphere {
            center,
            radius,
            parts,
            clearance: 0.0,
        }])
        .unwrap()
    }

    /// The smallest clearance over `n + 1` evenly spaced instants, and the first instant where
    /// it is negative: the dense reference.
    fn dense(robot: &Robot, c: &ElbowConstraints, m: &JointMove, n: usize) -> (f64, Option<f64>) {
        let mut least = f64::INFINITY;
        let mut first = None;
        for k in 0..=n {
            let t = m.duration() * k as f64 / n as f64;
            let p = robot.arm_state(&m.at(t).joints).points;
            let d = c.items()[0].clearance(&p.shoulder, &p.elbow, &p.wrist, 0.0);
            least = least.min(d);
            if d < 0.0 && first.is_none() {
                first = Some(t);
            }
        }
        (least, first)
    }

    #[test]
    fn the_speed_bound_holds_along_a_move() {
        let robot = Robot::from(SrsRobot::LWA);
        let m = JointMove::fastest(
            [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1],
            [-1.0, -0.4, 1.0, -0.9, 1.5, -1.0, 2.0],
            &LIMITS,
        );
        let bound = point_speed_bound(&robot, &LIMITS.velocity);
        let n = 20_000;
        let dt = m.duration() / n as f64;
        for k in 0..n {
            let a = robot.arm_state(&m.at(k as f64 * dt).joints).points;
            let b = robot.arm_state(&m.at((k + 1) as f64 * dt).joints).points;
            assert!((b.elbow - a.elbow).norm() <= bound * dt * (1.0 + 1e-9));
            assert!((b.wrist - a.wrist).norm() <= bound * dt * (1.0 + 1e-9));
        }
    }

    #[test]
    fn a_block_is_found_no_later_than_dense_sampling_finds_it_and_a_clear_move_passes() {
        let robot = Robot::from(SrsRobot::LWA);
        let (from, to) = (
            [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1],
            [-1.0, 0.6, 0.4, 1.4, 0.2, 0.7, 0.0],
        );
        let m = JointMove::fastest(from, to, &LIMITS);
        let cancel = AtomicBool::new(false);
        // A ball about the elbow's place halfway through the move.
        let halfway = robot.arm_state(&m.at(0.5 * m.duration()).joints).points;
        for (radius, parts) in [(0.05, Parts::ELBOW), (0.03, Parts::LINKS)] {
            let c = sphere(halfway.elbow, radius, parts);
            let (_, first) = dense(&robot, &c, &m, 20_000);
            let first = first.expect("the dense samples go through the ball");
            let b = first_block(&robot, &c, &m, &LIMITS.velocity, &cancel).expect("blocked");
            // No later than the dense samples (but for the last step's MIN_STEP).
            assert!(
                b.t <= first + MIN_STEP && b.t > 0.0,
                "{} against {first}",
                b.t
            );
            assert_eq!(b.constraint, 0);
            assert!(b.clearance < -TOUCH);
            assert_eq!(b.joints, m.at(b.t).joints);
        }
        // A ball beside the path: the dense samples keep clear, and so does the certificate.
        let aside = halfway.elbow + Vector3::new(0.0, 0.0, 0.6);
        let c = sphere(aside, 0.1, Parts::LINKS);
        let (least, first) = dense(&robot, &c, &m, 20_000);
        assert!(first.is_none() && least > 0.05, "{least}");
        assert_eq!(first_block(&robot, &c, &m, &LIMITS.velocity, &cancel), None);
    }
}
