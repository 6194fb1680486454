//! The second phase: a timed sequence laid out on its samples every `sample_time`, and a
//! sequence whose samples are built when they are asked for, in order, from its timed paths:
//! what an answer written out as it is built, or a stream, holds. Its figures of merit are
//! folded over its samples as they are built.

use super::super::trajectory::{Counted, Figures, Summary, Waypoint};
use std::sync::atomic::AtomicBool;

use super::sampling::{Piece, SampleLimits, Source, fit_path, joint_waypoint};
use super::timing::{LegSpan, Timed, TimedSequence};
use super::types::{
    Blend, SegmentSummary, SequenceError, SequencePlan, SequenceWaypoint, check, grid_waypoints,
    steps,
};
use crate::kinematics::{Joints, Robot};

/// A planned sequence whose samples are built when asked for: its duration, segments,
/// configuration, fraction, failure and warnings are known, its samples are made from the
/// timed paths (a grid of `GRID` points each, and a blended run's junctions) as they are taken, and its figures of merit
/// ([`LazySequence::summary`]) are folded over them as they are. A stream gives back the
/// paths it has sent ([`LazySequence::release_before`]); [`LazySequence::into_plan`] builds
/// every sample.
#[derive(Debug, Clone)]
pub struct LazySequence {
    robot: Robot,
    pieces: Vec<Piece>,
    /// The plan without its samples (`waypoints` is empty), its summary and jerk folded so
    /// far.
    head: SequencePlan,
    len: usize,
    fold: Fold,
}

/// The figures of merit over the samples built so far, in order.
#[derive(Debug, Clone)]
struct Fold {
    /// The next sample to count.
    next: usize,
    figures: Figures,
    /// The last sample's accelerations.
    before: Option<Joints>,
    /// Under a jerk limit: the largest change of acceleration over `dt`, per joint.
    jerk: Option<Joints>,
    dt: f64,
}

impl Fold {
    /// Count sample `w` of `robot`, at `error` (position, orientation) from its planned pose.
    fn take(&mut self, robot: &Robot, w: &Waypoint, error: (f64, f64)) {
        if let (Some(most), Some(before)) = (self.jerk.as_mut(), &self.before) {
            for (j, m) in most.iter_mut().enumerate() {
                *m = m.max((w.accelerations[j] - before[j]).abs() / self.dt);
            }
        }
        let model = robot.to_model_joints(&w.joints);
        self.figures.take(&Counted {
            joints: &w.joints,
            margin: robot.limits().min_margin(&w.joints),
            model: &model,
            arm_angle: w.arm_angle,
            pose: Some(&w.pose),
            velocities: &w.velocities,
            accelerations: &w.accelerations,
            error,
        });
        self.before = Some(w.accelerations);
        self.next += 1;
    }
}

impl LazySequence {
    pub(super) fn new(
        robot: Robot,
        pieces: Vec<Piece>,
        head: SequencePlan,
        len: usize,
        dt: f64,
    ) -> Self {
        let fold = Fold {
            next: 0,
            figures: Figures::new(true),
            before: None,
            jerk: head.max_joint_jerk,
            dt,
        };
        LazySequence {
            robot,
            pieces,
            head,
            len,
            fold,
        }
    }

    /// The plan without its samples (its `waypoints` is empty) and, until every sample is
    /// built, without its summary and jerk ([`LazySequence::summary`] has them).
    pub fn head(&self) -> &SequencePlan {
        &self.head
    }

    /// How many samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (never: a plan has a sample at least).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// How many line waypoints' worth of memory it holds: the grids of its paths not yet
    /// released, counted as [`super::TimedSequence::held_waypoints`] counts them.
    pub fn held_waypoints(&self) -> usize {
        self.pieces
            .iter()
            .map(|p| match &p.source {
                Source::Path { timed, .. } => grid_waypoints(timed.path.rates.len()),
                _ => 0,
            })
            .sum()
    }

    /// The piece sample `k` is written by, and its index there.
    fn piece(&self, k: usize) -> (&Piece, usize) {
        assert!(k < self.len, "sample {k} of {}", self.len);
        let i = self.pieces.partition_point(|p| p.first <= k) - 1;
        let piece = &self.pieces[i];
        (piece, k - piece.first + piece.skip)
    }

    /// Sample `k`'s time (s).
    pub fn t(&self, k: usize) -> f64 {
        let (piece, local) = self.piece(k);
        piece.start_time + piece.t_s(local).0
    }

    /// Sample `k` of `piece` (its own index), its time from the piece's start, and its
    /// distance from its planned pose (position, orientation).
    fn build(&self, piece: &Piece, k: usize) -> (Waypoint, (f64, f64)) {
        match &piece.source {
            Source::Ptp { motion, .. } => {
                let (t, s) = piece.t_s(k);
                let state = motion.at(t);
                let w = joint_waypoint(
                    &self.robot,
                    &state.joints,
                    state.velocities,
                    state.accelerations,
                    t,
                    s,
                );
                (w, (0.0, 0.0))
            }
            Source::Still { q, reach } => {
                let w = joint_waypoint(&self.robot, q, [0.0; 7], [0.0; 7], 0.0, *reach);
                (w, (0.0, 0.0))
            }
            Source::Path { timed, line, fit } => {
                let (t, state, here, velocities, accelerations) = fit.sample(timed, k);
                let s = state.s;
                let w = joint_waypoint(&self.robot, &here.joints, velocities, accelerations, t, s);
                let error = w.pose.distance(&line.tcp(s));
                (w, error)
            }
            Source::Released => unreachable!("a released piece's samples are not asked for"),
        }
    }

    /// Sample `k` (below [`LazySequence::len`], not released), built: the same as
    /// [`LazySequence::into_plan`]'s. The samples are counted into the summary as they are
    /// built in order.
    pub fn waypoint(&mut self, k: usize) -> SequenceWaypoint {
        let (piece, local) = self.piece(k);
        let (w, error) = self.build(piece, local);
        let sample = SequenceWaypoint {
            segment: piece.segment_at(w.s),
            waypoint: Waypoint {
                index: k,
                t: piece.start_time + w.t,
                ..w
            },
        };
        // A piece's first sample, where it is the last one's last, is not written again; its
        // distance from the path's own start pose counts with the piece's first written.
        let skipped =
            (k == self.fold.next && piece.skip == 1 && local == 1).then(|| self.build(piece, 0).1);
        if k == self.fold.next {
            if let Some(error) = skipped {
                self.fold.figures.take_error(error);
            }
            self.fold.take(&self.robot, &sample.waypoint, error);
        }
        sample
    }

    /// Give back the timed paths of the samples before `k`: they can no longer be built. A
    /// stream calls this as it sends.
    pub fn release_before(&mut self, k: usize) {
        for piece in &mut self.pieces {
            if piece.first + piece.written() <= k {
                piece.source = Source::Released;
            }
        }
    }

    /// Its figures of merit over every sample, and under a jerk limit its largest change of
    /// acceleration between two samples over the sample time, per joint: the samples not yet
    /// built are built (and counted) first.
    pub fn summary(&mut self) -> (Summary, Option<Joints>) {
        while self.fold.next < self.len {
            self.waypoint(self.fold.next);
        }
        (self.fold.figures.summary(), self.fold.jerk)
    }

    /// The plan with all its samples built (none released).
    pub fn into_plan(mut self) -> SequencePlan {
        let waypoints: Vec<SequenceWaypoint> = (0..self.len).map(|k| self.waypoint(k)).collect();
        let (summary, max_joint_jerk) = self.summary();
        SequencePlan {
            waypoints,
            summary,
            max_joint_jerk,
            ..self.head
        }
    }
}

/// Lay a timed sequence out on samples every `sample_time` (the second phase): each segment's
/// duration rounded up to whole samples, a LIN's stretched further if a sample would exceed a
/// limit; each segment's times and first and last samples. The samples are built when asked
/// for.
pub fn lazy_sequence(
    robot: &Robot,
    timed: TimedSequence,
    cancel: &AtomicBool,
) -> Result<LazySequence, SequenceError> {
    let dt = timed.sample_time;
    let mut pieces: Vec<Piece> = Vec::with_capacity(timed.segments.len());
    let mut segments = Vec::with_capacity(timed.segments.len());
    // How many samples are written so far, and the last one's time.
    let (mut written, mut last_t) = (0usize, 0.0);
    let mut start_time = 0.0;
    let TimedSequence {
        segments: timed_segments,
        fraction,
        failure,
        limits,
        jerk,
        cartesian,
        sample_time,
        steps: fixed,
        warnings,
    } = timed;
    for segment in timed_segments {
        check(cancel)?;
        let optimal = segment.optimal_duration();
        let (source, samples, legs, configuration) = match segment {
            Timed::Ptp {
                motion,
                configuration,
                kind,
            } => {
                let steps = steps(motion.duration(), dt);
                let motion = Box::new(motion.stretched(steps as f64 * dt));
                let legs = vec![LegSpan {
                    segment: segments.len(),
                    kind,
                    end: 1.0,
                    blend: None,
                }];
                (
                    Source::Ptp { motion, steps, dt },
                    steps + 1,
                    legs,
                    configuration,
                )
            }
            Timed::Path(p) => {
                let (legs, configuration) = (p.legs.clone(), p.configuration);
                if p.timing.duration() == 0.0 {
                    let source = Source::Still {
                        q: p.path.joints[0],
                        reach: p.reach,
                    };
                    (source, 1, legs, configuration)
                } else {
                    let sample_limits = SampleLimits {
                        rates: &limits,
                        jerk: jerk.as_ref(),
                        cartesian: &cartesian,
                        tcp: &p.tcp,
                    };
                    let fit = fit_path(&p, &sample_limits, dt, fixed, cancel)?;
                    let line = Box::new(p.request.path());
                    let source = Source::Path {
                        timed: p,
                        line,
                        fit,
                    };
                    (source, fit.steps + 1, legs, configuration)
                }
            }
        };
        // A segment's first sample is the last one's last: it is already there.
        let skip = usize::from(written > 0);
        let piece = Piece {
            first: written,
            skip,
            samples,
            start_time,
            legs,
            source,
        };
        let sampled = piece.t_s(samples - 1).0;
        let end_time = start_time + sampled;
        let mut first_waypoint = written.saturating_sub(skip);
        let mut leg_start = start_time;
        let mut blend_start: Option<f64> = None;
        let mut legs = piece.legs.iter().peekable();
        let mut close = |leg: &LegSpan, written: usize, end: f64, blend_start: Option<f64>| {
            let last_waypoint = written - 1;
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
        for k in 0..samples {
            let (t, s) = piece.t_s(k);
            let mut leg = *legs.peek().expect("a path has a leg");
            while legs.len() > 1 && s > leg.end {
                close(leg, written, last_t, blend_start.take());
                legs.next();
                leg = *legs.peek().expect("a leg before the last");
            }
            if let Some((_, from)) = leg.blend {
                if blend_start.is_none() && s >= from {
                    blend_start = Some(start_time + t);
                }
            }
            if k >= skip {
                written += 1;
                last_t = start_time + t;
            }
        }
        for leg in legs {
            close(leg, written, last_t, blend_start.take());
        }
        pieces.push(piece);
        start_time = end_time;
    }
    let configuration = segments[segments.len() - 1].configuration;
    Ok(LazySequence::new(
        *robot,
        pieces,
        SequencePlan {
            duration: start_time,
            waypoints: Vec::new(),
            segments,
            summary: Figures::new(true).summary(),
            configuration,
            max_joint_jerk: jerk.map(|_| [0.0; 7]),
            fraction,
            failure,
            warnings,
        },
        written,
        sample_time,
    ))
}

/// Sample a timed sequence every `sample_time`, all its samples built: [`lazy_sequence`] with
/// every sample made.
pub fn sample_sequence(
    robot: &Robot,
    timed: &TimedSequence,
    cancel: &AtomicBool,
) -> Result<SequencePlan, SequenceError> {
    Ok(lazy_sequence(robot, timed.clone(), cancel)?.into_plan())
}
