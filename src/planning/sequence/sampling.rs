//! The second phase: the timed segments sampled every `sample_time` (or evenly, for a
//! time-optimal line), within every limit, and the plan's figures.

use std::sync::atomic::AtomicBool;

use super::super::ptp::JointMove;
use super::super::topp::{CartesianLimits, RateLimits, TcpRates};
use super::super::trajectory::{Summary, Waypoint, singularity_measure};
use super::timing::{LegSpan, Timed, TimedPath, TimedSequence};
use super::types::{
    Blend, GRID, STRETCH_SLACKS, STRETCHES, SegmentSummary, SequenceError, SequencePlan,
    SequenceWaypoint, check, steps,
};
use crate::kinematics::{
    Joints, LIMIT_TOLERANCE, Robot, arm_plane_angle, rotation_angle, wrap_to_circle,
};

/// One segment's samples after the first (at `dt`, `2 dt`, ..., its end).
pub(super) struct Samples {
    pub(super) waypoints: Vec<Waypoint>,
    pub(super) max_position_error: f64,
    pub(super) max_orientation_error: f64,
}

/// A PTP's samples over `steps` samples of `dt`: the move stretched to end on a sample.
pub(super) fn ptp_samples(robot: &Robot, motion: &JointMove, steps: usize, dt: f64) -> Samples {
    let duration = steps as f64 * dt;
    let motion = motion.stretched(duration);
    let waypoints = (0..=steps)
        .map(|k| {
            let t = if k == steps { duration } else { k as f64 * dt };
            let state = motion.at(t);
            joint_waypoint(
                robot,
                &state.joints,
                state.velocities,
                state.accelerations,
                t,
                if steps == 0 { 1.0 } else { t / duration },
            )
        })
        .collect();
    Samples {
        waypoints,
        max_position_error: 0.0,
        max_orientation_error: 0.0,
    }
}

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

/// A LIN's (or a blended run's) samples: its grid's joint path at the timing's s every `dt`,
/// over whole samples (or, with `fixed`, at that many steps over its duration), stretched
/// until no sample exceeds a limit (a jerk limit by the change of the samples' accelerations
/// over `dt`, the TCP's by its rates) and no chord between two samples exceeds a joint's
/// speed limit (what a controller interpolating the samples runs at).
pub(super) fn path_samples(
    robot: &Robot,
    timed: &TimedPath,
    limits: &SampleLimits,
    dt: f64,
    fixed: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Samples, SequenceError> {
    let TimedPath {
        request,
        path,
        timing,
        legs,
        ..
    } = timed;
    let segment = legs[0].segment;
    let optimal = timing.duration();
    let tcp_path = request.path();
    let mut stretch = 1.0;
    let mut last_excess = 1.0;
    for attempt in 0..STRETCHES {
        check(cancel)?;
        let (steps, dt) = match fixed {
            Some(n) => (n, optimal * stretch / n as f64),
            None => (steps(optimal * stretch, dt).max(1), dt),
        };
        let duration = steps as f64 * dt;
        // Time t of the stretched segment is time t / scale of the optimal timing.
        let scale = duration / optimal;
        let mut excess: f64 = 0.0;
        let (mut position_error, mut orientation_error): (f64, f64) = (0.0, 0.0);
        let mut waypoints: Vec<Waypoint> = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let t = if k == steps { duration } else { k as f64 * dt };
            let state = timing.at(if k == steps { optimal } else { t / scale });
            let s = match k {
                0 => 0.0,
                _ if k == steps => timed.reach,
                _ => state.s,
            };
            if k > 0 && s <= waypoints[k - 1].s {
                return Err(SequenceError::Invalid {
                    what: "sample_time".into(),
                    detail: format!(
                        "segment {segment} is too short to sample at {dt} s apart in strictly increasing path parameters"
                    ),
                });
            }
            let state = super::super::topp::PathState {
                s,
                speed: state.speed / scale,
                acceleration: state.acceleration / (scale * scale),
                jerk: state.jerk / (scale * scale * scale),
            };
            let here = path.at(s);
            let (velocities, accelerations) = state.joint_rates(&here.first, &here.second);
            excess = excess.max(limits.rates.excess(&velocities, &accelerations));
            if limits.cartesian.any() {
                let tcp = TcpRates::at(limits.tcp, state.s);
                excess = excess.max(limits.cartesian.excess(&tcp, &state));
            }
            if let Some(before) = waypoints.last() {
                excess = excess.max(limits.rates.chord_excess(&before.joints, &here.joints, dt));
            }
            let w = joint_waypoint(robot, &here.joints, velocities, accelerations, t, s);
            let (dp, dr) = w.pose.distance(&tcp_path.tcp(s));
            position_error = position_error.max(dp);
            orientation_error = orientation_error.max(dr);
            waypoints.push(w);
        }
        if let Some(jerk) = limits.jerk {
            excess = excess.max(jerk_excess(&waypoints, jerk, dt));
        }
        if excess <= 1.0 {
            return Ok(Samples {
                waypoints,
                max_position_error: position_error,
                max_orientation_error: orientation_error,
            });
        }
        last_excess = excess;
        let Some(slack) = STRETCH_SLACKS.get(attempt) else {
            break;
        };
        stretch = scale * excess * (1.0 + slack);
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

/// The largest |change of acceleration| over `dt` between consecutive `waypoints`, per joint.
pub(super) fn max_jerks<'a>(waypoints: impl Iterator<Item = &'a Waypoint>, dt: f64) -> Joints {
    let mut most = [0.0f64; 7];
    let mut before: Option<&Waypoint> = None;
    for w in waypoints {
        if let Some(b) = before {
            for (j, m) in most.iter_mut().enumerate() {
                *m = m.max((w.accelerations[j] - b.accelerations[j]).abs() / dt);
            }
        }
        before = Some(w);
    }
    most
}

/// The cube root of the largest ratio of a joint's jerk between `waypoints` (the change of
/// acceleration over `dt`) to its limit: time stretched by it brings the jerks within.
pub(super) fn jerk_excess(waypoints: &[Waypoint], jerk: &Joints, dt: f64) -> f64 {
    let most = max_jerks(waypoints.iter(), dt);
    (0..7)
        .map(|j| (most[j] / jerk[j]).cbrt())
        .fold(0.0, f64::max)
}

/// Sample a timed sequence every `sample_time` (the second phase): each segment's duration
/// rounded up to whole samples, a LIN's stretched further if a sample would exceed a limit.
pub fn sample_sequence(
    robot: &Robot,
    timed: &TimedSequence,
    cancel: &AtomicBool,
) -> Result<SequencePlan, SequenceError> {
    let dt = timed.sample_time;
    let mut waypoints: Vec<SequenceWaypoint> = Vec::with_capacity(timed.samples() + 16);
    let mut segments = Vec::with_capacity(timed.segments.len());
    let (mut position_error, mut orientation_error): (f64, f64) = (0.0, 0.0);
    let mut start_time = 0.0;
    for segment in &timed.segments {
        check(cancel)?;
        let samples = match segment {
            Timed::Ptp { motion, .. } => {
                let steps = steps(motion.duration(), dt);
                ptp_samples(robot, motion, steps, dt)
            }
            Timed::Path(p) => {
                if p.timing.duration() == 0.0 {
                    // A line that does not move: its one sample.
                    let q = p.path.joints[0];
                    Samples {
                        waypoints: vec![joint_waypoint(
                            robot, &q, [0.0; 7], [0.0; 7], 0.0, p.reach,
                        )],
                        max_position_error: 0.0,
                        max_orientation_error: 0.0,
                    }
                } else {
                    let limits = SampleLimits {
                        rates: &timed.limits,
                        jerk: timed.jerk.as_ref(),
                        cartesian: &timed.cartesian,
                        tcp: &p.tcp,
                    };
                    path_samples(robot, p, &limits, dt, timed.steps, cancel)?
                }
            }
        };
        position_error = position_error.max(samples.max_position_error);
        orientation_error = orientation_error.max(samples.max_orientation_error);
        let last = samples.waypoints.len() - 1;
        let end_time = start_time + samples.waypoints[last].t;
        let (legs, configuration) = match segment {
            Timed::Ptp {
                configuration,
                kind,
                ..
            } => (
                vec![LegSpan {
                    segment: segments.len(),
                    kind: *kind,
                    end: 1.0,
                    blend: None,
                }],
                *configuration,
            ),
            Timed::Path(p) => (p.legs.clone(), p.configuration),
        };
        // A segment's first sample is the last one's last: it is already there.
        let skip = usize::from(!waypoints.is_empty());
        let sampled = samples.waypoints[last].t;
        let optimal = segment.optimal_duration();
        let mut first_waypoint = waypoints.len().saturating_sub(skip);
        let mut leg_start = start_time;
        let mut blend_start: Option<f64> = None;
        let mut legs = legs.iter().peekable();
        let mut close = |leg: &LegSpan,
                         waypoints: &[SequenceWaypoint],
                         blend_start: Option<f64>| {
            let last_waypoint = waypoints.len() - 1;
            let end = waypoints[last_waypoint].waypoint.t;
            segments.push(SegmentSummary {
                kind: leg.kind,
                start_time: leg_start,
                end_time: end,
                configuration,
                first_waypoint,
                last_waypoint,
                // A run's optimum shared out in proportion to its segments' sampled times.
                optimal_duration: if sampled > 0.0 && (leg.end < 1.0 || leg_start > start_time) {
                    optimal * (end - leg_start) / sampled
                } else {
                    optimal
                },
                blend: leg.blend.map(|(radius, _)| Blend {
                    radius,
                    start_time: blend_start.unwrap_or(end),
                }),
            });
            first_waypoint = last_waypoint;
            leg_start = end;
        };
        for (k, w) in samples.waypoints.into_iter().enumerate() {
            let mut leg = *legs.peek().expect("a path has a leg");
            // A PTP's s is its normalised time, and a lone segment has nothing to split.
            while legs.len() > 1 && w.s > leg.end {
                close(leg, &waypoints, blend_start.take());
                legs.next();
                leg = *legs.peek().expect("a leg before the last");
            }
            if let Some((_, from)) = leg.blend {
                if blend_start.is_none() && w.s >= from {
                    blend_start = Some(start_time + w.t);
                }
            }
            if k >= skip {
                let index = waypoints.len();
                waypoints.push(SequenceWaypoint {
                    segment: leg.segment,
                    waypoint: Waypoint {
                        index,
                        t: start_time + w.t,
                        ..w
                    },
                });
            }
        }
        for leg in legs {
            close(leg, &waypoints, blend_start.take());
        }
        start_time = end_time;
    }
    let summary = summary(robot, &waypoints, position_error, orientation_error);
    let configuration = segments[segments.len() - 1].configuration;
    let max_joint_jerk = timed
        .jerk
        .map(|_| max_jerks(waypoints.iter().map(|w| &w.waypoint), dt));
    Ok(SequencePlan {
        duration: start_time,
        waypoints,
        segments,
        summary,
        configuration,
        max_joint_jerk,
        fraction: timed.fraction,
        failure: timed.failure.clone(),
        warnings: timed.warnings.clone(),
    })
}

/// The figures of merit over the samples.
pub(super) fn summary(
    robot: &Robot,
    waypoints: &[SequenceWaypoint],
    max_position_error: f64,
    max_orientation_error: f64,
) -> Summary {
    let limits = robot.limits();
    let mut out = Summary {
        path_length: 0.0,
        rotation_angle: 0.0,
        max_position_error,
        max_orientation_error,
        max_joint_step: 0.0,
        max_arm_angle_step: 0.0,
        min_limit_margin: f64::INFINITY,
        min_singularity_measure: f64::INFINITY,
        max_joint_velocity: [0.0; 7],
        max_joint_acceleration: Some([0.0; 7]),
        joint_travel: [0.0; 7],
    };
    let mut max_acceleration = [0.0f64; 7];
    for (k, sw) in waypoints.iter().enumerate() {
        let w = &sw.waypoint;
        let q = &w.joints;
        if k > 0 {
            let before = &waypoints[k - 1].waypoint;
            out.path_length += (w.pose.position - before.pose.position).norm();
            out.rotation_angle +=
                rotation_angle(&(before.pose.rotation.transpose() * w.pose.rotation));
            for (j, (a, b)) in q.iter().zip(&before.joints).enumerate() {
                out.max_joint_step = out.max_joint_step.max((a - b).abs());
                out.joint_travel[j] += (a - b).abs();
            }
            out.max_arm_angle_step = out
                .max_arm_angle_step
                .max(wrap_to_circle(w.arm_angle - before.arm_angle).abs());
        }
        out.min_limit_margin = out.min_limit_margin.min(limits.min_margin(q));
        let model = robot.to_model_joints(q);
        out.min_singularity_measure = out
            .min_singularity_measure
            .min(singularity_measure(&model).min(model[3].sin().abs()));
        for (j, most) in max_acceleration.iter_mut().enumerate() {
            out.max_joint_velocity[j] = out.max_joint_velocity[j].max(w.velocities[j].abs());
            *most = most.max(w.accelerations[j].abs());
        }
    }
    out.max_joint_acceleration = Some(max_acceleration);
    // A joint at its limit to rounding is within it.
    if out.min_limit_margin > -LIMIT_TOLERANCE {
        out.min_limit_margin = out.min_limit_margin.max(0.0);
    }
    out
}
