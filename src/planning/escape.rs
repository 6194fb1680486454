//! Leaving a shoulder or wrist singularity that a line's given joints sit by (q2 or q6 within
//! CLEAR of 0): the continuous branch is tracked from the given end with the exact seeded IK
//! ([`Robot::nearest`]) in steps of s short enough that each moves the joints at most
//! STEP_TRAVEL, until the singular joint is clear; the continuous strategy plans the rest of
//! the line from there.
//!
//! Next to the singularity q1 and q3 (q5 and q7) turn by about 1/|sin q2| rad per rad of arm
//! angle, so an arm-angle path that leaves the given joints continuously must leave them in
//! the direction the joints already point to a precision of |sin q2| (1e-4 at q2 = 1e-4),
//! which the planner's one-degree grid does not have. The seeded IK has it: the solution
//! nearest the last one in the largest joint travel is the branch's continuation, so a step's
//! travel shrinks with the step. Where it does not (halved down to SMALLEST_STEP, a step still
//! moves a joint more than STEP_TRAVEL) the branch has no continuation there, and the tracking
//! gives up: the line is refused as before.

use super::band::Admissible;
use super::error::PlanError;
use super::sample::Sample;
use super::search::Ends;
use crate::kinematics::{Configuration, J2, J6, Joints, Robot, SrsRobot};

/// |sin q2| and |sin q6| (of joints given for an end) below which the end is left by tracking,
/// and the ones at which the planner takes over, in the order tried (the first whose plan
/// passes wins): beyond CLEAR[0] the planner's arm angle, on a one-degree grid at 1/48 of the
/// path (an error of about 1 rad per unit of s in its rate), turns q1 against q3 (q5 against
/// q7) by at most 1/0.1 = 10 rad per unit of s, far below the continuity check's FLIP_RATE
/// (250), and the search's singularity cost (SINGULARITY_WANTED, 0.3) keeps it from steering
/// back; where the band or the rest of the line does not let the planner start there, it is
/// tried later (0.2: a factor of 2 less amplified) and then earlier (0.05, 20 rad per unit of
/// s, where a short fast stretch may be left that 100 waypoints do not resolve yet).
pub(crate) const CLEAR: [f64; 3] = [0.1, 0.2, 0.05];
/// The hand-overs tried, in turn: at each of CLEAR, then none (the whole line tracked, or as
/// far as its branch goes: a branch that leaves its singularity slowly, or a line too short
/// to leave it on).
pub(crate) const HAND_OVERS: [Option<f64>; 4] =
    [Some(CLEAR[0]), Some(CLEAR[1]), Some(CLEAR[2]), None];
/// The smallest of CLEAR: below it an end is near its singularity.
const NEAR: f64 = 0.05;
/// The largest of CLEAR: where a tracking stops.
const FAR: f64 = 0.2;
/// The largest joint travel (rad) of one tracking step: short enough that the nearest solution
/// is the branch's continuation (the self-motion of an arm by a singularity moves q1 and q3 by
/// about pi, some 300 steps).
const STEP_TRAVEL: f64 = 0.01;
/// The first step (in s) from the given end, and the longest any step grows to (doubling after
/// each step that travels less than a quarter of STEP_TRAVEL): powers of two, so that every
/// tracked s is exact.
const FIRST_STEP: f64 = 1.0 / 1024.0;
/// See FIRST_STEP.
const LONGEST_STEP: f64 = 1.0 / 64.0;
/// The shortest step (in s) tried: a step this short that still travels STEP_TRAVEL moves a
/// joint at 1e7 rad per unit of s, a jump to the arm.
const SMALLEST_STEP: f64 = 1.0 / (1u64 << 30) as f64;

/// Whether joints given for an end sit by a shoulder or wrist singularity: within CLEAR of it.
pub(crate) fn near_singular(q: &Joints) -> bool {
    q[J2].sin().abs() < NEAR || q[J6].sin().abs() < NEAR
}

/// One point of a tracked branch: its s, arm angle and joints.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tracked {
    pub s: f64,
    pub psi: f64,
    pub q: Joints,
}

/// The branch tracked from joints given for an end until their singular joints are clear.
#[derive(Debug, Clone)]
pub(crate) struct Escape {
    robot: Robot,
    configuration: Configuration,
    /// From the given end outward (s increasing from the start, decreasing from the goal).
    points: Vec<Tracked>,
    /// The joints (of q2 and q6) near their singularity at the given end.
    singular: Vec<usize>,
}

impl Escape {
    /// The branch of configuration `c` from the joints `given` at an end (s 0 or 1, at their
    /// arm angle), tracked toward the other end until every joint of q2 and q6 that is within
    /// NEAR of 0 there is FAR from it, each point admitted by `admissible`; it stops early where the
    /// branch has no continuation (a step that does not shrink), leaves the band, or `reach`
    /// (in s from the given end: the whole line, or half of it where both ends are tracked, so that the
    /// two never cross) is reached: `None` if not one step is taken. `sample_at` gives the
    /// path's samples (one out of reach is an error).
    pub fn track(
        robot: &SrsRobot,
        c: Configuration,
        admissible: &Admissible<'_>,
        sample_at: &dyn Fn(f64) -> Result<Sample, PlanError>,
        given: Tracked,
        reach: f64,
    ) -> Result<Option<Self>, PlanError> {
        let robot = Robot::from(*robot);
        let (s0, q) = (given.s, given.q);
        let singular: Vec<usize> = [J2, J6]
            .into_iter()
            .filter(|&j| q[j].sin().abs() < NEAR)
            .collect();
        let direction = if s0 == 0.0 { 1.0 } else { -1.0 };
        let mut points = vec![given];
        let mut h = FIRST_STEP;
        loop {
            let last = points[points.len() - 1];
            let travelled = (last.s - s0).abs();
            if singular.iter().all(|&j| last.q[j].sin().abs() >= FAR) || travelled >= reach {
                break;
            }
            let s = s0 + direction * (travelled + h).min(reach);
            let sample = sample_at(s)?;
            match nearest(&robot, c, &last.q, &sample) {
                Some((psi, q)) if crate::kinematics::joint_distance(&q, &last.q) <= STEP_TRAVEL => {
                    if !admissible.admits(&sample.ik, psi, &q) {
                        break;
                    }
                    if crate::kinematics::joint_distance(&q, &last.q) < 0.25 * STEP_TRAVEL {
                        h = (2.0 * h).min(LONGEST_STEP);
                    }
                    points.push(Tracked { s, psi, q });
                }
                _ => {
                    h *= 0.5;
                    if h < SMALLEST_STEP {
                        break;
                    }
                }
            }
        }
        Ok((points.len() > 1).then_some(Escape {
            robot,
            configuration: c,
            points,
            singular,
        }))
    }

    /// The tracking up to where every singular joint is at least `clear` from its singularity
    /// (|sin|), or the whole tracking for `None`; `None` if it does not get there.
    pub fn until(&self, clear: Option<f64>) -> Option<Escape> {
        let Some(clear) = clear else {
            return Some(self.clone());
        };
        let at = self
            .points
            .iter()
            .position(|p| self.singular.iter().all(|&j| p.q[j].sin().abs() >= clear))?;
        Some(Escape {
            points: self.points[..=at].to_vec(),
            ..self.clone()
        })
    }

    /// Where the tracking ends (s, arm angle): the end the rest of the line is planned from.
    pub fn end(&self) -> (f64, f64) {
        let last = self.points[self.points.len() - 1];
        (last.s, last.psi)
    }

    /// Whether `s` is within the tracked stretch (between the given end and [`Escape::end`]).
    pub fn covers(&self, s: f64) -> bool {
        let (first, last) = (self.points[0].s, self.end().0);
        s >= first.min(last) && s <= first.max(last)
    }

    /// The arm angle and joints of the branch at `sample` (within the tracked stretch): the
    /// tracked point there, or the solution nearest the tracked point before it (from the
    /// given end).
    pub fn at(&self, sample: &Sample) -> (f64, Joints) {
        let before = self
            .points
            .iter()
            .take_while(|p| (p.s - self.points[0].s).abs() <= (sample.s - self.points[0].s).abs())
            .last()
            .unwrap_or(&self.points[0]);
        if before.s == sample.s {
            return (before.psi, before.q);
        }
        self.step(&before.q, sample)
            .unwrap_or((before.psi, before.q))
    }

    /// The branch's continuation from the joints `from` to `to`: the solution nearest them.
    pub fn step(&self, from: &Joints, to: &Sample) -> Option<(f64, Joints)> {
        nearest(&self.robot, self.configuration, from, to)
    }
}

/// The within-limits solution of configuration `c` at `sample` nearest `seed` (largest joint
/// travel): its arm angle and joints.
fn nearest(
    robot: &Robot,
    c: Configuration,
    seed: &Joints,
    sample: &Sample,
) -> Option<(f64, Joints)> {
    robot
        .nearest(&sample.ik, seed, &[c])
        .first()
        .map(|n| (n.arm_angle, n.joints))
}

/// The stretch of the path (in s) the continuous strategy's knots span: the whole line, or
/// what is left of it where a given end is left by tracking ([`Escape`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Window {
    /// Its first s.
    pub lo: f64,
    /// Its last s.
    pub hi: f64,
}

impl Window {
    /// The whole path.
    pub const WHOLE: Window = Window { lo: 0.0, hi: 1.0 };

    /// The path parameter `s` in the knots' own, 0 at `lo` and 1 at `hi` (0 for a window of
    /// no length: a line tracked to its end, whose knots all sit there).
    pub fn x(&self, s: f64) -> f64 {
        if self.hi > self.lo {
            (s - self.lo) / (self.hi - self.lo)
        } else {
            0.0
        }
    }

    /// The knots' own parameter `x` in the path's.
    pub fn s(&self, x: f64) -> f64 {
        self.lo + (self.hi - self.lo) * x
    }
}

/// The trackings of a line's given ends that sit by a singularity (see [`Escape`]): the
/// continuous strategy follows them there and its knots span what is left between them.
#[derive(Debug, Clone, Default)]
pub(crate) struct Escapes {
    /// From the start.
    pub start: Option<Escape>,
    /// From the goal.
    pub goal: Option<Escape>,
}

impl Escapes {
    /// The stretch between the two trackings.
    pub fn window(&self) -> Window {
        Window {
            lo: self.start.as_ref().map_or(0.0, |e| e.end().0),
            hi: self.goal.as_ref().map_or(1.0, |e| e.end().0),
        }
    }

    /// The ends of the window's search: where the trackings end, else the line's `ends`.
    pub fn ends(&self, ends: Ends) -> Ends {
        Ends {
            start: self.start.as_ref().map(|e| e.end().1).or(ends.start),
            goal: self.goal.as_ref().map(|e| e.end().1).or(ends.goal),
        }
    }

    /// The tracking that covers `s`, if any.
    pub fn covering(&self, s: f64) -> Option<&Escape> {
        [&self.start, &self.goal]
            .into_iter()
            .flatten()
            .find(|e| e.covers(s))
    }
}
