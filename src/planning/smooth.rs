//! The smoothing of a time-optimal timing under jerk limits: its s(t) averaged over a sliding
//! window and slowed down uniformly until every limit holds, of the windows tried the one
//! whose result is shortest (see [`super::topp`]).

use super::limits::RateLimits;
use super::topp::{PathPoint, TcpPath, TcpRates, Timing, seek};
use crate::kinematics::Joints;

/// Instants (evenly spread) at which [`smooth`] evaluates the limits of each window it tries
/// (at least 2 a window's width, where its jerk's plateaus are, up to half the finer count:
/// enough to rank the windows), and of the `FINALISTS` best of those, judged again on the
/// finer count, which sets the slow-down of the one kept.
const SEARCH_SAMPLES: usize = 300;
const SMOOTH_SAMPLES: usize = 1200;
const FINALISTS: usize = 2;

/// Windows [`smooth`] tries, as fractions of the time-optimal duration: geometric from
/// `1 / WINDOW_RANGE` to 2, then `REFINE - 1` evenly between the best one's neighbours.
const WINDOWS: usize = 16;
const REFINE: usize = 8;
const WINDOW_RANGE: f64 = 1000.0;

/// Relative slack on the slow-down [`smooth`] finds at its instants: between two of them
/// (a 1200th of the duration apart) a joint's jerk moves on by less than this fraction of its
/// peak on the paths swivel plans; the sampler's own check catches the rest.
const SMOOTH_SLACK: f64 = 5e-3;

/// The path's rates at s on `grid`: dq/ds and d2q/ds2 linear between its points, d3q/ds3 the
/// slope of d2q/ds2 between them (the interval sought from `hint` on, see [`seek`]).
fn rates_at(grid: &[PathPoint], s: f64, hint: &mut usize) -> (Joints, Joints, Joints) {
    let i = seek(grid.len(), |k| grid[k].s, s, Some(hint));
    let (a, b) = (&grid[i], &grid[i + 1]);
    let h = b.s - a.s;
    let f = ((s - a.s) / h).clamp(0.0, 1.0);
    (
        std::array::from_fn(|j| a.first[j] + f * (b.first[j] - a.first[j])),
        std::array::from_fn(|j| a.second[j] + f * (b.second[j] - a.second[j])),
        std::array::from_fn(|j| (b.second[j] - a.second[j]) / h),
    )
}

/// The time-optimal `timing` of the path on `grid` smoothed so that the joints' jerk stays
/// within `jerk` (rad/s^3) too: s(t) averaged over a window and slowed down uniformly until
/// the joints' velocities, accelerations and jerks, and the TCP's speed and acceleration (if
/// `tcp`), are within their limits at every one of [`SMOOTH_SAMPLES`] instants (with
/// [`SMOOTH_SLACK`] to spare), of the windows tried the one whose result is shortest. The
/// result starts and ends at rest with zero acceleration.
pub fn smooth(
    timing: &Timing,
    grid: &[PathPoint],
    limits: &RateLimits,
    jerk: &Joints,
    tcp: Option<&TcpPath>,
) -> Timing {
    let optimal = timing.duration();
    if optimal <= 0.0 || grid.len() < 2 {
        return timing.clone();
    }
    // The slow-down a window needs: its worst excess over the limits, velocities scaling by
    // 1 / scale, accelerations by its square and jerks by its cube.
    let needs = |width: f64, samples: usize| {
        let candidate = timing.filtered(width, 1.0);
        let span = optimal + width;
        // The instants come in increasing time, and their s in increasing s: each search
        // walks on from the last instant's interval.
        let (mut in_timing, mut in_grid, mut in_tcp) = ([0, 0], 0, 0);
        // The largest ratios over the instants and joints: of the velocities to their limits,
        // the accelerations to theirs and the jerks to theirs, whose square and cube roots
        // (increasing) are taken once, of the largest, instead of at every instant.
        let (mut speed, mut acceleration, mut jerks): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut worst: f64 = 0.0;
        for k in 1..samples {
            let state =
                candidate.at_seeking(span * k as f64 / samples as f64, Some(&mut in_timing));
            let (first, second, third) = rates_at(grid, state.s, &mut in_grid);
            let (v, a) = state.joint_rates(&first, &second);
            let jk = state.joint_jerks(&first, &second, &third);
            for j in 0..7 {
                speed = speed.max(v[j].abs() / limits.velocity[j]);
                acceleration = acceleration.max(a[j].abs() / limits.acceleration[j]);
                jerks = jerks.max(jk[j].abs() / jerk[j]);
            }
            if let Some(path) = tcp {
                let rates = TcpRates::at_seeking(path.rates, state.s, Some(&mut in_tcp));
                worst = worst.max(path.limits.excess(&rates, &state));
            }
        }
        let worst = worst.max(speed).max(acceleration.sqrt()).max(jerks.cbrt());
        let scale = worst * (1.0 + SMOOTH_SLACK);
        (scale * span, scale)
    };
    let search = |width: f64| {
        ((2.0 * (optimal + width) / width).ceil() as usize)
            .clamp(SEARCH_SAMPLES, SMOOTH_SAMPLES / 2)
    };
    let fraction = |k: usize| 2.0 * (2.0 * WINDOW_RANGE).powf(-(k as f64) / (WINDOWS - 1) as f64);
    let mut tried: Vec<(f64, f64, f64)> = (0..WINDOWS)
        .map(|k| {
            let width = fraction(k) * optimal;
            let (duration, scale) = needs(width, search(width));
            (duration, width, scale)
        })
        .collect();
    let best = (0..WINDOWS)
        .min_by(|&a, &b| tried[a].0.total_cmp(&tried[b].0))
        .expect("windows are tried");
    // Between the best one's neighbours, evenly.
    let (wide, narrow) = (
        fraction(best.saturating_sub(1)) * optimal,
        fraction((best + 1).min(WINDOWS - 1)) * optimal,
    );
    for k in 1..REFINE {
        let width = narrow + (wide - narrow) * k as f64 / REFINE as f64;
        let (duration, scale) = needs(width, search(width));
        tried.push((duration, width, scale));
    }
    // The coarse instants can miss a narrow window's peaks: the best few are judged again on
    // the fine ones.
    tried.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (_, width, scale) = tried
        .iter()
        .take(FINALISTS)
        .map(|&(_, width, _)| {
            let (duration, scale) = needs(width, SMOOTH_SAMPLES);
            (duration, width, scale)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("windows are tried");
    timing.filtered(width, scale)
}
