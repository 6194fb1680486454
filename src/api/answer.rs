//! A plan as the API answers it, line or sequence, whatever it is written as (JSON, CSV,
//! JointTrajectory, the stream): its waypoints one at a time, the members before them (the
//! head) and after them (the summary, the segments), and the memory it holds. The formats and
//! the stream write any plan through this, without knowing which endpoint made it.

use super::budget::{self, Reservation};
use super::dto::warnings;
use super::error::{ApiError, Problem};
use super::plan_dto::{PlanJson, SegmentSummaryDto, SequenceSummaryDto, SummaryDto};
use super::plan_error::plan_error;
use crate::kinematics::{Configuration, IntervalSet};
use crate::planning::{LazyPlan, LazySequence, PlanError, Waypoint};

/// What a plan is made of, by the planner that made it.
#[derive(Debug)]
pub enum Planned {
    /// A line: its waypoints built as they are sent, and the band at each if asked for
    /// (`include: ["feasible_intervals"]`).
    Line {
        /// The plan.
        plan: LazyPlan,
        /// The band at each waypoint.
        bands: Option<Vec<IntervalSet>>,
    },
    /// A sequence: its samples built as they are sent.
    Sequence(LazySequence),
}

/// A plan as the API answers it: the planner's plan, the robot's joint names and the warnings
/// of the request's input.
#[derive(Debug)]
pub struct Answer {
    /// The plan.
    pub planned: Planned,
    /// The robot's joint names.
    pub joint_names: [String; 7],
    /// What the input conversion changed.
    pub warnings: Vec<String>,
    /// The bytes of the memory budget it holds until it is delivered (None outside a server).
    pub reservation: Option<Reservation>,
}

/// One waypoint of an answer, as every format writes it.
pub struct Sample<'a> {
    /// The waypoint.
    pub waypoint: Waypoint,
    /// A sequence's: the index of the segment it belongs to.
    pub segment: Option<usize>,
    /// The band there, if asked for.
    pub band: Option<&'a IntervalSet>,
}

impl Answer {
    /// An answer of `planned`, holding no reservation yet.
    pub fn new(planned: Planned, joint_names: [String; 7], warnings: Vec<String>) -> Self {
        Answer {
            planned,
            joint_names,
            warnings,
            reservation: None,
        }
    }

    /// How many waypoints.
    pub fn len(&self) -> usize {
        match &self.planned {
            Planned::Line { plan, .. } => plan.len(),
            Planned::Sequence(plan) => plan.len(),
        }
    }

    /// Whether there are none (never: a plan has a waypoint at least).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Waypoint `k`'s time from the start (s); `k` not yet sent.
    pub fn t(&self, k: usize) -> f64 {
        match &self.planned {
            Planned::Line { plan, .. } => plan.t(k),
            Planned::Sequence(plan) => plan.t(k),
        }
    }

    /// Its duration (s).
    pub fn duration(&self) -> f64 {
        match &self.planned {
            Planned::Line { plan, .. } => plan.head().duration,
            Planned::Sequence(plan) => plan.head().duration,
        }
    }

    /// Its configuration (a sequence's at its end).
    pub fn configuration(&self) -> Configuration {
        match &self.planned {
            Planned::Line { plan, .. } => plan.head().configuration,
            Planned::Sequence(plan) => plan.head().configuration,
        }
    }

    /// How far it goes: 1 for a whole plan.
    pub fn fraction(&self) -> f64 {
        match &self.planned {
            Planned::Line { plan, .. } => plan.head().fraction,
            Planned::Sequence(plan) => plan.head().fraction,
        }
    }

    /// A partial plan's failure code.
    pub fn failure_code(&self) -> Option<&'static str> {
        match &self.planned {
            Planned::Line { plan, .. } => plan.head().failure.as_ref().map(PlanError::code),
            Planned::Sequence(plan) => plan.head().failure.as_ref().map(|e| e.code()),
        }
    }

    /// Why a partial plan stops short, as the problem the whole request fails with, its
    /// pointers below `at` (a line's failures name no member: only a sequence's have any).
    pub fn failure(&self, at: &str) -> Option<Problem> {
        let error = match &self.planned {
            Planned::Line { plan, .. } => plan_error(plan.head().failure.as_ref()?),
            Planned::Sequence(plan) => ApiError::from(plan.head().failure.clone()?),
        };
        Some(error.under(at).problem())
    }

    /// Whether its waypoints name their segments (a sequence's).
    pub fn has_segments(&self) -> bool {
        matches!(self.planned, Planned::Sequence(_))
    }

    /// Waypoint `k` (not yet sent), built.
    pub fn sample(&mut self, k: usize) -> Sample<'_> {
        match &mut self.planned {
            Planned::Line { plan, bands } => Sample {
                waypoint: plan.waypoint(k),
                segment: None,
                band: bands.as_ref().map(|b| &b[k]),
            },
            Planned::Sequence(plan) => {
                let w = plan.waypoint(k);
                Sample {
                    waypoint: w.waypoint,
                    segment: Some(w.segment),
                    band: None,
                }
            }
        }
    }

    /// The waypoints before `k` are sent: what they held is given back, with its share of the
    /// memory budget (a line's seeds, a sequence's timed paths).
    pub fn sent_before(&mut self, k: usize) {
        match &mut self.planned {
            Planned::Line { plan, .. } => plan.release_before(k),
            Planned::Sequence(plan) => plan.release_before(k),
        }
        self.hold_for_streaming();
    }

    /// Hold only what the plan needs while it is sent: its build is over, and what it has
    /// released is sent.
    pub fn hold_for_streaming(&mut self) {
        let bytes = match &self.planned {
            Planned::Line { plan, bands } => {
                budget::streamed_bytes(plan.held(), bands.as_ref().map_or(0, Vec::len))
            }
            Planned::Sequence(plan) => budget::sequence_streamed_bytes(plan.held_waypoints()),
        };
        if let Some(r) = self.reservation.as_mut() {
            r.shrink_to(bytes);
        }
    }

    /// Its figures of merit: a sequence's are folded over its waypoints as they are built, and
    /// those not yet built are built for it (written out in order, they all are by now).
    pub fn summary(&mut self) -> SequenceSummaryDto {
        match &mut self.planned {
            Planned::Line { plan, .. } => SequenceSummaryDto {
                summary: SummaryDto::from(&plan.head().summary),
                max_joint_jerk: None,
            },
            Planned::Sequence(plan) => {
                let (summary, max_joint_jerk) = plan.summary();
                SequenceSummaryDto {
                    summary: SummaryDto::from(&summary),
                    max_joint_jerk,
                }
            }
        }
    }

    /// All its warnings: the request's input's first, then the plan's (a partial sequence's
    /// says where it fails and how far it goes); None if there are none.
    pub fn warnings(&self) -> Option<Vec<String>> {
        let mut out = self.warnings.clone();
        match &self.planned {
            Planned::Line { plan, .. } => out.extend(plan.head().warnings.iter().cloned()),
            Planned::Sequence(plan) => {
                let plan = plan.head();
                out.extend(plan.warnings.iter().cloned());
                out.extend(plan.failure.as_ref().map(|e| {
                    format!(
                        "partial plan: {e}; the plan goes to fraction {:.6} and stops there at rest",
                        plan.fraction
                    )
                }));
            }
        }
        warnings(out)
    }

    /// A sequence's segments.
    pub fn segments(&self) -> Option<Vec<SegmentSummaryDto>> {
        match &self.planned {
            Planned::Line { .. } => None,
            Planned::Sequence(plan) => Some(
                plan.head()
                    .segments
                    .iter()
                    .map(SegmentSummaryDto::from)
                    .collect(),
            ),
        }
    }

    /// Its REST answer without the waypoints: the members written before them (`summary`
    /// false: its summary is then a placeholder, not written), or after them too (true: once
    /// they all are written).
    pub fn json(&mut self, summary: bool) -> PlanJson {
        let summary = match (&self.planned, summary) {
            (Planned::Sequence(plan), false) => SequenceSummaryDto {
                summary: SummaryDto::from(&plan.head().summary),
                max_joint_jerk: None,
            },
            _ => self.summary(),
        };
        PlanJson {
            joint_names: self.joint_names.clone(),
            configuration: self.configuration().into(),
            duration: self.duration(),
            warnings: self.warnings(),
            waypoints: Vec::new(),
            summary,
            segments: self.segments(),
            fraction: self.fraction(),
            failure: self.failure(""),
        }
    }
}
