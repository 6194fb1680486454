//! The path sampled: the pose and its closed-form solver at a path parameter, and the
//! transport of arm planes from one sample to the next.
//!
//! The thesis' arm angle is measured from the reference elbow of the arm with q3 = 0, whose
//! plane turns with q1' = atan2(Wy, Wx): where the wrist point passes over (or near) the base z
//! axis that reference swings by up to pi while the arm need not move at all (section 4.5.1).
//! Samples are therefore joined by the arm plane itself: [`Sample::transport`] says which arm
//! angle here names the plane that arm angle 0 named at another sample, and [`offsets`] turns
//! that into a coordinate phi = psi + offset that is continuous along the path.

use super::error::PlanError;
use super::path::LinePath;
use crate::kinematics::{ArmAngleIk, Pose, SrsRobot};

/// One point of the path: its parameter, the pose there and the pose's solver.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    /// Path parameter in [0, 1].
    pub s: f64,
    /// The flange pose at `s`.
    pub pose: Pose,
    /// Its inverse kinematics at any arm angle.
    pub ik: ArmAngleIk,
}

impl Sample {
    /// The sample at `s`, or the planning error of a wrist point out of reach, reported at
    /// `waypoint`.
    pub fn at(
        robot: &SrsRobot,
        path: &LinePath,
        s: f64,
        waypoint: usize,
    ) -> Result<Sample, PlanError> {
        let pose = path.pose(s);
        let ik = ArmAngleIk::new(robot, &pose).map_err(|e| PlanError::OutOfReach {
            waypoint,
            s,
            distance: e.distance,
            inner: e.inner,
            outer: e.outer,
        })?;
        Ok(Sample { s, pose, ik })
    }

    /// The arm angle here of the arm plane that arm angle 0 names at `from`: an arm at arm
    /// angle psi there is continued here by psi + transport (to first order in the change of
    /// the shoulder-wrist axis between the two).
    pub fn transport(&self, from: &Sample) -> f64 {
        let normal = from.ik.reference().plane_normal();
        self.ik.reference().arm_angle_of_plane(&normal)
    }
}

/// The offsets that make phi = psi + offset continuous along `samples` (the first is 0): the
/// arm planes of equal phi at consecutive samples are the same plane.
pub(crate) fn offsets(samples: &[Sample]) -> Vec<f64> {
    let mut out = Vec::with_capacity(samples.len());
    for (k, sample) in samples.iter().enumerate() {
        out.push(if k == 0 {
            0.0
        } else {
            out[k - 1] - sample.transport(&samples[k - 1])
        });
    }
    out
}
