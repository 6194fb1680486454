//! The memory budget: one count of the bytes held by plans being built and by answers not yet
//! delivered, across every request and WebSocket session. A plan reserves what it will hold
//! before it starts and gives it back as it is delivered; one that does not fit waits (within
//! the blocking queue's bound) or is refused with 503, so the process never grows past it, and
//! one larger than the whole budget is refused for good (422 `too_large`).

use std::sync::Arc;

use prometheus_client::metrics::gauge::Gauge;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::kinematics::IntervalSet;
use crate::planning::{KEEP_SOLVERS, SEED_BYTES};

/// The unit of the budget's count: a reservation is a whole number of these.
const UNIT: usize = 1024;

/// The default budget: 512 MiB.
pub const DEFAULT_BUDGET: usize = 512 << 20;

/// Bytes a plan of `waypoints` built whole holds at most (a sequence's: its segments' plans and
/// its samples as [`crate::planning::Plan`]s), from the line planner's measure before it built
/// its waypoints when asked for: a 100 000-waypoint line peaked 1.84 KB a waypoint above the
/// idle process, a 1000-waypoint one 3.4 MB; this is 2 KiB a waypoint and 2 MiB more.
pub fn plan_bytes(waypoints: usize) -> usize {
    (2 << 20) + waypoints.saturating_mul(2 * UNIT)
}

/// Bytes a line plan of `waypoints` (with their bands if `bands`) holds at most while it is
/// built and its answer written: the solvers of up to KEEP_SOLVERS waypoints (1.1 KB each,
/// taken as 1.25 KiB), about 260 bytes a waypoint for the search's joint path, its rates and
/// the plan's seeds (350 with bands), and the answer's chunk. Measured as `tests/plan_memory.rs`
/// measures (the peak resident memory above the idle process, VmHWM after a reset, one plan per
/// process, the continuous strategy unless said): 1000 waypoints 1.2 MB, 4096 (the most whose
/// solvers are kept) 5.6 MB, 10 000 4.6 MB, 50 000 13.1 MB, 100 000 25.5 MB (max_margin 26.2,
/// fixed 26.7, fraction with bands 34.9); this is 2 MiB, 1.25 KiB a kept solver and 320 bytes
/// a waypoint (400 with bands).
pub fn line_plan_bytes(waypoints: usize, bands: bool) -> usize {
    let per_waypoint = if bands { 400 } else { 320 };
    (2 << 20)
        + waypoints.min(KEEP_SOLVERS).saturating_mul(1280)
        + waypoints.saturating_mul(per_waypoint)
}

/// Bytes a finished line plan holds while it is sent with `held` waypoints not yet released
/// (their seeds, [`SEED_BYTES`] each) and `bands` bands (they are held until the end): the
/// sizes of the types themselves, and 1 MiB for the messages or the chunk being written.
pub fn streamed_bytes(held: usize, bands: usize) -> usize {
    (1 << 20) + held.saturating_mul(SEED_BYTES) + bands.saturating_mul(size_of::<IntervalSet>())
}

/// Bytes a sequence's answer holds while its samples are built and written out, with
/// `held_waypoints` line waypoints' worth of timed paths not yet released
/// ([`crate::planning::LazySequence::held_waypoints`]): the paths, counted as [`plan_bytes`]
/// counts a plan, its samples' layout (a few hundred bytes a segment) and the messages or the
/// chunk being written, within its 2 MiB.
pub fn sequence_streamed_bytes(held_waypoints: usize) -> usize {
    plan_bytes(held_waypoints)
}

/// The budget and what is reserved of it.
#[derive(Debug, Clone)]
pub struct MemoryBudget {
    units: Arc<Semaphore>,
    total: usize,
    in_use: Gauge,
}

impl MemoryBudget {
    /// A budget of `bytes` (rounded down to whole KiB, at least one), its use shown on
    /// `in_use` (bytes).
    pub fn new(bytes: usize, in_use: Gauge) -> Self {
        let units = (bytes / UNIT).clamp(1, Semaphore::MAX_PERMITS);
        MemoryBudget {
            units: Arc::new(Semaphore::new(units)),
            total: units * UNIT,
            in_use,
        }
    }

    /// The whole budget (bytes).
    pub fn total(&self) -> usize {
        self.total
    }

    /// Bytes reserved now.
    pub fn in_use(&self) -> usize {
        (self.total / UNIT - self.units.available_permits()) * UNIT
    }

    fn units_for(&self, bytes: usize) -> Result<u32, TooLarge> {
        let units = bytes.div_ceil(UNIT).max(1);
        if units * UNIT > self.total {
            return Err(TooLarge {
                bytes,
                budget: self.total,
            });
        }
        Ok(u32::try_from(units).expect("a budget under 4 TiB"))
    }

    /// `bytes` of the budget now, or None if they are not free.
    pub fn try_reserve(&self, bytes: usize) -> Result<Option<Reservation>, TooLarge> {
        let units = self.units_for(bytes)?;
        Ok(self
            .units
            .clone()
            .try_acquire_many_owned(units)
            .ok()
            .map(|permit| self.reservation(permit)))
    }

    /// `bytes` of the budget as soon as they are free.
    pub async fn reserve(&self, bytes: usize) -> Result<Reservation, TooLarge> {
        let units = self.units_for(bytes)?;
        let permit = self
            .units
            .clone()
            .acquire_many_owned(units)
            .await
            .expect("the budget's semaphore is never closed");
        Ok(self.reservation(permit))
    }

    fn reservation(&self, permit: OwnedSemaphorePermit) -> Reservation {
        self.in_use.inc_by((permit.num_permits() * UNIT) as i64);
        Reservation {
            permit,
            in_use: self.in_use.clone(),
        }
    }
}

/// A request for more than the whole budget: it can never fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooLarge {
    /// What was asked for (bytes).
    pub bytes: usize,
    /// The whole budget (bytes).
    pub budget: usize,
}

/// Bytes of the budget held until this is dropped (or shrunk).
#[derive(Debug)]
pub struct Reservation {
    permit: OwnedSemaphorePermit,
    in_use: Gauge,
}

impl Reservation {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.permit.num_permits() * UNIT
    }

    /// Give back all but `bytes` (nothing if it holds no more than that).
    pub fn shrink_to(&mut self, bytes: usize) {
        let keep = bytes.div_ceil(UNIT).max(1);
        let held = self.permit.num_permits();
        if held > keep {
            if let Some(freed) = self.permit.split(held - keep) {
                self.in_use.dec_by(((held - keep) * UNIT) as i64);
                drop(freed);
            }
        }
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        self.in_use.dec_by(self.bytes() as i64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reservations_count_and_give_back() {
        let gauge = Gauge::default();
        let budget = MemoryBudget::new(10 * UNIT, gauge.clone());
        let mut a = budget.try_reserve(4 * UNIT).unwrap().expect("free");
        let b = budget.try_reserve(5000).unwrap().expect("free");
        assert_eq!((budget.in_use(), gauge.get()), (9 * UNIT, 9 * UNIT as i64));
        assert!(
            budget.try_reserve(2 * UNIT).unwrap().is_none(),
            "over the budget"
        );
        a.shrink_to(UNIT);
        assert_eq!(a.bytes(), UNIT);
        assert_eq!(budget.in_use(), 6 * UNIT);
        drop((a, b));
        assert_eq!((budget.in_use(), gauge.get()), (0, 0));
        assert_eq!(
            budget.try_reserve(11 * UNIT).unwrap_err(),
            TooLarge {
                bytes: 11 * UNIT,
                budget: 10 * UNIT
            }
        );
    }

    #[tokio::test]
    async fn a_reservation_waits_for_room() {
        let budget = MemoryBudget::new(4 * UNIT, Gauge::default());
        let held = budget.try_reserve(3 * UNIT).unwrap().unwrap();
        let waiting = {
            let budget = budget.clone();
            tokio::spawn(async move { budget.reserve(2 * UNIT).await.unwrap().bytes() })
        };
        tokio::task::yield_now().await;
        assert!(!waiting.is_finished());
        drop(held);
        assert_eq!(waiting.await.unwrap(), 2 * UNIT);
    }
}
