//! What a sample of a sequence is: a PTP's, a still line's, or a timed path's, that path
//! stretched until its samples keep every limit (or evenly spaced, for a time-optimal line).
//! [`super::lazy_sequence`] lays the timed segments out on them.

use std::sync::atomic::AtomicBool;

use super::super::limits::{CartesianLimits, RateLimits};
use super::super::path::LinePath;
use super::super::ptp::JointMove;
use super::super::topp::{PathState, TcpRates};
use super::super::trajectory::Waypoint;
use super::grid::JointPoint;
use super::timing::{LegSpan, TimedPath};
use super::types::{GRID, STRETCH_SLACKS, STRETCHES, SequenceError, check, steps};
use crate::kinematics::{Joints, Robot, arm_plane_angle};

/// A waypoint at the robot's joints `q`: its TCP pose, arm angle and elbow from them.
pub(super) fn joint_waypoint(
    robot: &Robot,
    q: &Joints,
    velocities: Joints,
    accelerations: Joints,
    t: f64,
    s: f64,
) -> Waypoint {
    let fk = robot.arm_state(q);
    Waypoint {
        index: 0,
        t,
        s,
        pose: fk.pose,
        // A stretched arm's elbow names no plane; its joint-4 axis does.
        arm_angle: fk
            .arm_angle
            .or_else(|| arm_plane_angle(robot.model(), &robot.to_model_joints(q)))
            .unwrap_or(0.0),
        joints: *q,
        elbow: fk.points.elbow,
        velocities,
        accelerations,
    }
}

/// The limits a path's samples are checked against.
pub(super) struct SampleLimits<'a> {
    pub(super) rates: &'a RateLimits,
    pub(super) jerk: Option<&'a Joints>,
    pub(super) cartesian: &'a CartesianLimits,
    /// The TCP's rates on the path's grid.
    pub(super) tcp: &'a [TcpRates],
}

/// A timed path's samples: `steps` of `dt` after the first, over `duration`, the optimal
/// timing's time t / `scale` at the stretched time t.
#[derive(Debug, Clone, Copy)]
pub(super) struct PathFit {
    pub(super) steps: usize,
    pub(super) dt: f64,
    pub(super) duration: f64,
    pub(super) scale: f64,
}

impl PathFit {
    /// Sample `k`'s time on the path (s).
    pub(super) fn t(&self, k: usize) -> f64 {
        if k == self.steps {
            self.duration
        } else {
            k as f64 * self.dt
        }
    }

    /// Sample `k`'s time, and the path's state there under the stretched timing (its s the
    /// path's ends exactly at the first and last).
    pub(super) fn state(&self, timed: &TimedPath, k: usize) -> (f64, PathState) {
        let t = self.t(k);
        let optimal = timed.timing.duration();
        let state = timed.timing.at(if k == self.steps {
            optimal
        } else {
            t / self.scale
        });
        let s = match k {
            0 => 0.0,
            _ if k == self.steps => timed.reach,
            _ => state.s,
        };
        let scale = self.scale;
        let state = PathState {
            s,
            speed: state.speed / scale,
            acceleration: state.acceleration / (scale * scale),
            jerk: state.jerk / (scale * scale * scale),
        };
        (t, state)
    }

    /// Sample `k`: its time, the path's state, the joint path there and the joints' rates.
    pub(super) fn sample(
        &self,
        timed: &TimedPath,
        k: usize,
    ) -> (f64, PathState, JointPoint, Joints, Joints) {
        let (t, state) = self.state(timed, k);
        let here = timed.path.at(state.s);
        let (velocities, accelerations) = state.joint_rates(&here.first, &here.second);
        (t, state, here, velocities, accelerations)
    }
}

/// A LIN's (or a blended run's) samples: its grid's joint path at the timing's s every `dt`,
/// over whole samples (or, with `fixed`, at that many steps over its duration), stretched
/// until no sample exceeds a limit (a jerk limit by the change of the samples' accelerations
/// over `dt`, the TCP's by its rates) and no chord between two samples exceeds a joint's
/// speed limit (what a controller interpolating the samples runs at). Only the joints and
/// their rates are made here: the samples' poses are made when they are built.
pub(super) fn fit_path(
    timed: &TimedPath,
    limits: &SampleLimits,
    dt: f64,
    fixed: Option<usize>,
    cancel: &AtomicBool,
) -> Result<PathFit, SequenceError> {
    let segment = timed.legs[0].segment;
    let optimal = timed.timing.duration();
    let mut stretch = 1.0;
    let mut last_excess = 1.0;
    for attempt in 0..STRETCHES {
        check(cancel)?;
        let (steps, dt) = match fixed {
            Some(n) => (n, optimal * stretch / n as f64),
            None => (steps(optimal * stretch, dt).max(1), dt),
        };
        let duration = steps as f64 * dt;
        let fit = PathFit {
            steps,
            dt,
            duration,
            // Time t of the stretched segment is time t / scale of the optimal timing.
            scale: duration / optimal,
        };
        let mut excess: f64 = 0.0;
        let mut jerks = [0.0f64; 7];
        let mut before: Option<(f64, Joints, Joints)> = None;
        for k in 0..=steps {
            let (_, state, here, velocities, accelerations) = fit.sample(timed, k);
            if let Some((s, q, a)) = &before {
                if state.s <= *s {
                    return Err(SequenceError::Invalid {
                        what: "sample_time".into(),
                        detail: format!(
                            "segment {segment} is too short to sample at {dt} s apart in strictly increasing path parameters"
                        ),
                    });
                }
                excess = excess.max(limits.rates.chord_excess(q, &here.joints, dt));
                for (j, most) in jerks.iter_mut().enumerate() {
                    *most = most.max((accelerations[j] - a[j]).abs() / dt);
                }
            }
            excess = excess.max(limits.rates.excess(&velocities, &accelerations));
            if limits.cartesian.any() {
                let tcp = TcpRates::at(limits.tcp, state.s);
                excess = excess.max(limits.cartesian.excess(&tcp, &state));
            }
            before = Some((state.s, here.joints, accelerations));
        }
        if let Some(jerk) = limits.jerk {
            // The cube root of the largest ratio of a joint's jerk to its limit: time stretched
            // by it brings the jerks within.
            excess = excess.max(
                (0..7)
                    .map(|j| (jerks[j] / jerk[j]).cbrt())
                    .fold(0.0, f64::max),
            );
        }
        if excess <= 1.0 {
            return Ok(fit);
        }
        last_excess = excess;
        let Some(slack) = STRETCH_SLACKS.get(attempt) else {
            break;
        };
        stretch = fit.scale * excess * (1.0 + slack);
    }
    Err(SequenceError::Invalid {
        what: format!("segments/{segment}"),
        detail: format!(
            "the line's samples exceed a joint, jerk or TCP limit (by {:.4} %) after {} stretches: its joint path turns faster than its {GRID} grid points resolve",
            100.0 * (last_excess - 1.0),
            STRETCH_SLACKS.len()
        ),
    })
}

/// How one timed segment's samples are made.
#[derive(Debug, Clone)]
pub(super) enum Source {
    /// A PTP's move, stretched to end on a sample after `steps` of `dt`.
    Ptp {
        motion: Box<JointMove>,
        steps: usize,
        dt: f64,
    },
    /// A line that does not move: its one sample, at `q` and the path's s `reach`.
    Still { q: Joints, reach: f64 },
    /// A path's samples, and its TCP path, which their poses are measured against.
    Path {
        timed: Box<TimedPath>,
        line: Box<LinePath>,
        fit: PathFit,
    },
    /// Given back: its samples are sent.
    Released,
}

/// One timed segment laid out on the sequence's samples.
#[derive(Debug, Clone)]
pub(super) struct Piece {
    /// The sequence's index of its first sample written (its sample `skip`).
    pub(super) first: usize,
    /// 1 where its first sample is the last one's last, not written again; else 0.
    pub(super) skip: usize,
    /// Its samples, the skipped one included.
    pub(super) samples: usize,
    /// When it starts in the sequence (s).
    pub(super) start_time: f64,
    /// The segments it runs through.
    pub(super) legs: Vec<LegSpan>,
    pub(super) source: Source,
}

impl Piece {
    /// How many of its samples are written.
    pub(super) fn written(&self) -> usize {
        self.samples - self.skip
    }

    /// Its sample `k`'s time from its start (s) and s.
    pub(super) fn t_s(&self, k: usize) -> (f64, f64) {
        match &self.source {
            Source::Ptp { steps, dt, .. } => {
                let duration = *steps as f64 * dt;
                let t = if k == *steps { duration } else { k as f64 * dt };
                (t, if *steps == 0 { 1.0 } else { t / duration })
            }
            Source::Still { reach, .. } => (0.0, *reach),
            Source::Path { timed, fit, .. } => {
                let (t, state) = fit.state(timed, k);
                (t, state.s)
            }
            Source::Released => unreachable!("a released piece's samples are not asked for"),
        }
    }

    /// The index of the segment its sample at `s` belongs to: the first of its segments that
    /// does not end before `s` (a PTP's s is its normalised time, and a lone segment has
    /// nothing to split).
    pub(super) fn segment_at(&self, s: f64) -> usize {
        let last = self.legs.len() - 1;
        let i = self.legs[..last]
            .iter()
            .position(|leg| s <= leg.end)
            .unwrap_or(last);
        self.legs[i].segment
    }
}
