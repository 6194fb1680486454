//! The path sampled: the pose and its closed-form solver at a path parameter, the waypoints'
//! samples ([`Samples`]), and the transport of arm planes from one sample to the next.
//!
//! The thesis' arm angle is measured from the reference elbow of the arm with q3 = 0, whose
//! plane turns with q1' = atan2(Wy, Wx): where the wrist point passes over (or near) the base z
//! axis that reference swings by up to pi while the arm need not move at all (section 4.5.1).
//! Samples are therefore joined by the arm plane itself: [`Sample::transport`] says which arm
//! angle here names the plane that arm angle 0 named at another sample, and [`offsets`] turns
//! that into a coordinate phi = psi + offset that is continuous along the path.

use std::ops::Deref;

use super::error::PlanError;
use super::path::LinePath;
use crate::kinematics::{ArmAngleIk, Pose, SrsRobot};

/// Plans of up to this many waypoints keep every waypoint's sample (4.6 MB of solvers at
/// 1.1 KB each); longer ones make a sample again each time it is used. A solver costs about
/// 0.4 us to make (a few 3x3 products), a small part of what the search does with it, but the
/// search visits each waypoint several times: at `line_100` sizes keeping them is what the
/// benches measure, at 100 000 waypoints keeping them would be 110 MB.
pub const KEEP_SOLVERS: usize = 4096;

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

/// The samples of a plan's waypoints, at `ss` along a path: held for up to [`KEEP_SOLVERS`]
/// waypoints, made again from the pose when asked for beyond that (the same sample, bit for
/// bit: [`Sample::at`] is a function of the path and s).
pub(crate) struct Samples<'a> {
    robot: &'a SrsRobot,
    path: &'a LinePath,
    ss: &'a [f64],
    /// Every waypoint's sample, or none.
    kept: Vec<Sample>,
}

impl<'a> Samples<'a> {
    /// The samples of `path` at `ss` for `robot`, each made once to find the first waypoint
    /// out of reach (the error); `check(k)` is asked before waypoint k (a cancel flag).
    pub fn new(
        robot: &'a SrsRobot,
        path: &'a LinePath,
        ss: &'a [f64],
        check: &dyn Fn(usize) -> Result<(), PlanError>,
    ) -> Result<Self, PlanError> {
        let keep = ss.len() <= KEEP_SOLVERS;
        let mut kept = Vec::with_capacity(if keep { ss.len() } else { 0 });
        for (k, &s) in ss.iter().enumerate() {
            check(k)?;
            let sample = Sample::at(robot, path, s, k)?;
            if keep {
                kept.push(sample);
            }
        }
        Ok(Samples {
            robot,
            path,
            ss,
            kept,
        })
    }

    /// How many waypoints.
    pub fn len(&self) -> usize {
        self.ss.len()
    }

    /// Waypoint `k`'s sample.
    pub fn get(&self, k: usize) -> SampleRef<'_> {
        match self.kept.get(k) {
            Some(sample) => SampleRef::Kept(sample),
            None => SampleRef::Made(Box::new(
                Sample::at(self.robot, self.path, self.ss[k], k)
                    .expect("every waypoint was within reach when the samples were made"),
            )),
        }
    }

    /// The samples in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = SampleRef<'_>> + '_ {
        (0..self.len()).map(|k| self.get(k))
    }

    /// Each waypoint's s.
    pub fn ss(&self) -> &[f64] {
        self.ss
    }
}

/// A waypoint's sample: one of those kept, or one made again, boxed (a sample is over a
/// kilobyte, and the search moves these from step to step).
pub(crate) enum SampleRef<'a> {
    Kept(&'a Sample),
    Made(Box<Sample>),
}

impl Deref for SampleRef<'_> {
    type Target = Sample;
    fn deref(&self) -> &Sample {
        match self {
            SampleRef::Kept(sample) => sample,
            SampleRef::Made(sample) => sample,
        }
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
