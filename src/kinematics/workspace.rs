//! The Monte Carlo workspace of section 5.2: joint vectors drawn uniformly within the limits
//! (eq. 5.1) from a seeded generator, and where they put the TCP (the flange without a tool),
//! in the world.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::KinematicsError;
use super::mounted::Robot;

/// The sampled workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    /// Number of joint vectors drawn.
    pub samples: usize,
    /// The seed of the generator (ChaCha8, so the same seed gives the same answer everywhere).
    pub seed: u64,
    /// Smallest TCP coordinates seen (x, y, z; world frame).
    pub min: Vector3<f64>,
    /// Largest TCP coordinates seen.
    pub max: Vector3<f64>,
    /// Largest distance of the TCP from the shoulder seen (m).
    pub max_reach: f64,
    /// The first `return_points` TCP positions.
    pub points: Vec<Vector3<f64>>,
}

/// Draw `samples` joint vectors within `robot`'s limits (eq. 5.1) and keep the first
/// `return_points` TCP positions.
///
/// ```
/// use swivel::kinematics::{Robot, SrsRobot, workspace};
/// let lwa = Robot::from(SrsRobot::LWA);
/// let w = workspace(&lwa, 2000, 7, 10).unwrap();
/// assert_eq!(w.points.len(), 10);
/// assert!(w.max_reach <= SrsRobot::LWA.reach() + 1e-12);
/// assert_eq!(w, workspace(&lwa, 2000, 7, 10).unwrap());
/// ```
pub fn workspace(
    robot: &Robot,
    samples: usize,
    seed: u64,
    return_points: usize,
) -> Result<Workspace, KinematicsError> {
    let never = AtomicBool::new(false);
    workspace_until(robot, samples, seed, return_points, &never)
        .map(|w| w.expect("a flag nobody sets does not cancel"))
}

/// Joint vectors checked between two looks at the cancel flag.
const CANCEL_CHECK_EVERY: usize = 4096;

/// [`workspace`], stopping early with `Ok(None)` once `cancel` is set (checked every 4096
/// samples, about 0.1 ms of work).
pub fn workspace_until(
    robot: &Robot,
    samples: usize,
    seed: u64,
    return_points: usize,
    cancel: &AtomicBool,
) -> Result<Option<Workspace>, KinematicsError> {
    if samples == 0 {
        return Err(KinematicsError::BadRange {
            what: "samples",
            detail: "at least one sample is needed".into(),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let limits = robot.limits();
    let shoulder = robot.point_in_world(&Vector3::new(0.0, 0.0, robot.links().base_shoulder));
    let mut min = Vector3::repeat(f64::INFINITY);
    let mut max = Vector3::repeat(f64::NEG_INFINITY);
    let mut max_reach: f64 = 0.0;
    let keep = return_points.min(samples);
    let mut points = Vec::with_capacity(keep);
    for i in 0..samples {
        if i % CANCEL_CHECK_EVERY == 0 && cancel.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let q: [f64; 7] = std::array::from_fn(|j| {
            // eq. (5.1): theta = theta_L + (theta_U - theta_L) rand.
            limits.lower[j] + (limits.upper[j] - limits.lower[j]) * rng.random::<f64>()
        });
        let p = robot.tcp_pose(&q).position;
        min = min.inf(&p);
        max = max.sup(&p);
        max_reach = max_reach.max((p - shoulder).norm());
        if i < keep {
            points.push(p);
        }
    }
    Ok(Some(Workspace {
        samples,
        seed,
        min,
        max,
        max_reach,
        points,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::SrsRobot;

    #[test]
    fn thesis_workspace_bounds() {
        // Section 5.2: reach 0.7334 m, x and y within +-0.7334 m, z up to 1.0334 m.
        let w = workspace(&Robot::from(SrsRobot::LWA), 50_000, 0, 0).unwrap();
        assert!(
            w.max_reach <= 0.7334 + 1e-12 && w.max_reach > 0.70,
            "{}",
            w.max_reach
        );
        assert!(w.max.z <= 1.0334 + 1e-12 && w.max.z > 0.95);
        for k in 0..2 {
            assert!(w.min[k] >= -0.7334 - 1e-12 && w.min[k] < -0.65);
            assert!(w.max[k] <= 0.7334 + 1e-12 && w.max[k] > 0.65);
        }
        assert!(w.min.z < -0.2 && w.min.z > -0.7334 + 0.3);
    }

    #[test]
    fn seeds_differ_and_repeat() {
        let a = workspace(&Robot::from(SrsRobot::LWA), 100, 1, 5).unwrap();
        let b = workspace(&Robot::from(SrsRobot::LWA), 100, 2, 5).unwrap();
        assert_ne!(a.points, b.points);
        assert_eq!(
            a,
            workspace(&Robot::from(SrsRobot::LWA), 100, 1, 5).unwrap()
        );
        assert!(workspace(&Robot::from(SrsRobot::LWA), 0, 1, 5).is_err());
    }

    #[test]
    fn a_set_flag_stops_the_sampling() {
        let stop = AtomicBool::new(true);
        assert_eq!(
            workspace_until(&Robot::from(SrsRobot::LWA), 1_000_000, 0, 0, &stop),
            Ok(None)
        );
    }
}
