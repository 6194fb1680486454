//! The jerk-limited timing of a path: a time-optimal timing (see [`super::topp`]) with its
//! s(t) averaged over a sliding window and slowed down uniformly until every limit holds, of
//! the windows tried the one whose result is shortest, and the path speed capped first where
//! the path's own third derivative is large ([`topp_jerk_limited`]).

use super::error::PlanError;
use super::limits::{RateLimits, peak_ratio};
use super::topp::{Constraints, PathPoint, SPEED_CAP, TcpPath, TcpRates, Timing, seek};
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

/// A window's instants are judged in `LEVELS` rounds, each between the last one's (every
/// 8th, then the 4th, 2nd and 1st of every 8, 4 and 2): the window whose instants so far ask
/// the least is judged further first, so that a window that cannot be among the best is
/// stopped after few of its instants (see [`Peaks`]).
const LEVELS: usize = 4;
const FIRST_STRIDE: usize = 1 << (LEVELS - 1);

/// How far above a threshold (relatively) a window's slow-down must be for [`smooth`] to stop
/// judging it: the duration it is compared with is its slow-down's product with two factors,
/// a few roundings (1e-16 each) away from the product of the exact numbers.
const STOP_MARGIN: f64 = 1e-9;

/// The path's rates at s on `grid`: dq/ds and d2q/ds2 linear between its points, d3q/ds3
/// (`third`, one an interval) the slope of d2q/ds2 between them (the interval sought from
/// `hint` on, see [`seek`]).
fn rates_at(
    grid: &[PathPoint],
    third: &[Joints],
    s: f64,
    hint: &mut usize,
) -> (Joints, Joints, Joints) {
    let i = seek(grid.len(), |k| grid[k].s, s, Some(hint));
    let (a, b) = (&grid[i], &grid[i + 1]);
    let f = ((s - a.s) / (b.s - a.s)).clamp(0.0, 1.0);
    (
        std::array::from_fn(|j| a.first[j] + f * (b.first[j] - a.first[j])),
        std::array::from_fn(|j| a.second[j] + f * (b.second[j] - a.second[j])),
        third[i],
    )
}

/// The largest ratios a window's instants have met so far: of the joints' velocities to their
/// limits, of their accelerations to theirs and of their jerks to theirs, and the TCP's excess
/// (see [`super::limits::CartesianLimits::excess_of`]). The slow-down they ask for is the
/// largest of the first, the square root of the second, the cube root of the third and the
/// fourth (the roots are increasing, so they are taken once, of the largest ratios). Each only
/// grows as instants are added, so the duration of a window judged on some of its instants is
/// at most the one judged on all of them: once it is above the duration a window must beat,
/// the rest of its instants cannot bring it back.
#[derive(Debug, Clone, Copy, Default)]
struct Peaks {
    speed: f64,
    acceleration: f64,
    jerk: f64,
    tcp: f64,
}

impl Peaks {
    fn slow_down(&self) -> f64 {
        self.tcp
            .max(self.speed)
            .max(self.acceleration.sqrt())
            .max(self.jerk.cbrt())
    }

    /// Whether its slow-down is above `most` (with [`STOP_MARGIN`]), by the ratios themselves
    /// (`most`'s square and cube for the accelerations' and jerks'), without a root.
    fn above(&self, most: &Ceiling) -> bool {
        self.speed > most.speed
            || self.tcp > most.speed
            || self.acceleration > most.acceleration
            || self.jerk > most.jerk
    }
}

/// A slow-down (with [`STOP_MARGIN`]) and its square and cube, to compare [`Peaks`] with.
struct Ceiling {
    speed: f64,
    acceleration: f64,
    jerk: f64,
}

impl Ceiling {
    fn new(slow_down: f64) -> Self {
        let speed = slow_down * (1.0 + STOP_MARGIN);
        Ceiling {
            speed,
            acceleration: speed * speed,
            jerk: speed * speed * speed,
        }
    }
}

/// One window tried: its width, on how many instants it is judged, the peaks of those judged
/// so far (of its first `level` rounds, all of them once `whole`) and the duration they ask
/// for; `stopped` once it cannot be kept.
#[derive(Debug, Clone, Copy)]
struct Window {
    width: f64,
    samples: usize,
    peaks: Peaks,
    level: usize,
    duration: f64,
    stopped: bool,
}

impl Window {
    /// A window of `width` on `samples` instants, none judged yet.
    fn new(width: f64, samples: usize) -> Self {
        Window {
            width,
            samples,
            peaks: Peaks::default(),
            level: 0,
            duration: 0.0,
            stopped: false,
        }
    }

    fn whole(&self) -> bool {
        self.level == LEVELS
    }
}

/// The instants k of round `level` (from 0) of a window judged on `samples` instants (k
/// samples' span apart, k from 1, see [`LEVELS`]).
fn round(level: usize, samples: usize) -> std::iter::StepBy<std::ops::Range<usize>> {
    if level == 0 {
        (FIRST_STRIDE..samples).step_by(FIRST_STRIDE)
    } else {
        let stride = FIRST_STRIDE >> (level - 1);
        (stride / 2..samples).step_by(stride)
    }
}

/// What [`smooth`] judges its windows with: the time-optimal timing, its integral (the moving
/// averages' running sums) and the path's rates and limits.
struct Judge<'a> {
    timing: &'a Timing,
    integral: Vec<f64>,
    grid: &'a [PathPoint],
    /// d3q/ds3 on each of the grid's intervals.
    third: Vec<Joints>,
    limits: &'a RateLimits,
    jerk: &'a Joints,
    tcp: Option<&'a TcpPath<'a>>,
    optimal: f64,
}

impl Judge<'_> {
    fn span(&self, width: f64) -> f64 {
        self.optimal + width
    }

    /// The duration a window takes, slowed down by what its `peaks` ask for, and the factor.
    fn duration(&self, width: f64, peaks: &Peaks) -> (f64, f64) {
        let scale = peaks.slow_down() * (1.0 + SMOOTH_SLACK);
        (scale * self.span(width), scale)
    }

    /// The slow-down above which a window of `width` takes longer than `duration`.
    fn ceiling(&self, width: f64, duration: f64) -> Ceiling {
        Ceiling::new(duration / (self.span(width) * (1.0 + SMOOTH_SLACK)))
    }

    /// Adds to `peaks` the ratios at instants k span / `samples` of the window of `width` (k
    /// increasing), stopping (false) as soon as they are above `ceiling`.
    fn judge(
        &self,
        width: f64,
        samples: usize,
        instants: impl Iterator<Item = usize>,
        peaks: &mut Peaks,
        ceiling: &Ceiling,
    ) -> bool {
        let span = self.span(width);
        // The instants come in increasing time, and their s in increasing s: each search
        // walks on from the last instant's interval.
        let (mut late, mut early, mut in_grid) = (0, 0, 0);
        for k in instants {
            let state = self.timing.averaged_at(
                width,
                1.0,
                &self.integral,
                span * k as f64 / samples as f64,
                [Some(&mut late), Some(&mut early)],
            );
            let (first, second, third) = rates_at(self.grid, &self.third, state.s, &mut in_grid);
            let (v, a) = state.joint_rates(&first, &second);
            let jk = state.joint_jerks(&first, &second, &third);
            peaks.speed = peaks.speed.max(peak_ratio(&v, &self.limits.velocity));
            peaks.acceleration = peaks
                .acceleration
                .max(peak_ratio(&a, &self.limits.acceleration));
            peaks.jerk = peaks.jerk.max(peak_ratio(&jk, self.jerk));
            if let Some(path) = self.tcp {
                // The TCP's rates are on the grid's points (see `TcpPath`): the grid's interval
                // is theirs, and the search walks no key from there.
                let mut in_tcp = in_grid;
                let rates = TcpRates::at_seeking(path.rates, state.s, Some(&mut in_tcp));
                peaks.tcp = peaks.tcp.max(path.limits.excess(&rates, &state));
            }
            if peaks.above(ceiling) {
                return false;
            }
        }
        true
    }

    /// Judges the windows of `windows` from index `from` on (each new, see [`Window::new`])
    /// round by round, the one whose instants so far ask the least first, until each is whole
    /// or stopped once it is above the duration `most` says it must beat, given the windows
    /// judged so far. What `most` says may only fall as windows are judged whole.
    fn settle(
        &self,
        windows: &mut [Window],
        from: usize,
        most: impl Fn(&[Window], &Window) -> f64,
    ) {
        while let Some(i) = (from..windows.len())
            .filter(|&i| !windows[i].whole() && !windows[i].stopped)
            .min_by(|&a, &b| windows[a].duration.total_cmp(&windows[b].duration))
        {
            let w = windows[i];
            let ceiling = self.ceiling(w.width, most(windows, &w));
            let mut peaks = w.peaks;
            let on = !peaks.above(&ceiling)
                && self.judge(
                    w.width,
                    w.samples,
                    round(w.level, w.samples),
                    &mut peaks,
                    &ceiling,
                );
            windows[i] = Window {
                peaks,
                level: w.level + usize::from(on),
                duration: self.duration(w.width, &peaks).0,
                stopped: !on,
                ..w
            };
        }
    }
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
    smooth_below(timing, grid, limits, jerk, tcp, f64::INFINITY)
        .expect("every result is shorter than forever")
}

/// [`smooth`]'s search, stopped where it cannot give a result shorter than `bound` (s): its
/// windows are left as soon as they can no longer be kept, nor shorter than `bound`. None if
/// no result is shorter than `bound`; else a result at most as long as [`smooth`]'s (the same
/// with no bound), so None only where [`smooth`]'s is not shorter than `bound` either.
///
/// Why: the windows are
/// ranked on their coarse instants, the best of the geometric ones sets where the refinement
/// goes and the two best of all are judged on the fine instants. A window stops being judged
/// only when its duration on part of its instants (at most its duration on all of them, see
/// [`Peaks`]) is above a duration it must beat: among the geometric windows, that of the best
/// judged whole so far (it cannot be the best) and also that of the second best or `bound`,
/// whichever is shorter; among the refinement's, the shorter of the second best and `bound`.
/// A window stopped by the second best is not a finalist. One stopped by `bound` (only where
/// its coarse instants are among the fine ones, so that its fine duration is at least its
/// coarse one) would not have beaten `bound` as a finalist either; in its place the next best
/// is judged, which can only make the result shorter. Among the finalists, the second stops
/// once it is above the first or `bound`.
pub(super) fn smooth_below(
    timing: &Timing,
    grid: &[PathPoint],
    limits: &RateLimits,
    jerk: &Joints,
    tcp: Option<&TcpPath>,
    bound: f64,
) -> Option<Timing> {
    let optimal = timing.duration();
    if optimal <= 0.0 || grid.len() < 2 {
        return (optimal < bound).then(|| timing.clone());
    }
    let judge = Judge {
        timing,
        integral: timing.integral(),
        grid,
        third: grid
            .windows(2)
            .map(|w| std::array::from_fn(|j| (w[1].second[j] - w[0].second[j]) / (w[1].s - w[0].s)))
            .collect(),
        limits,
        jerk,
        tcp,
        optimal,
    };
    let search = |width: f64| {
        ((2.0 * (optimal + width) / width).ceil() as usize)
            .clamp(SEARCH_SAMPLES, SMOOTH_SAMPLES / 2)
    };
    // Where a window's coarse instants are among the fine ones, its coarse duration is at most
    // its fine one, and `bound` may stop it.
    let bound_for = |w: &Window| {
        if SMOOTH_SAMPLES % w.samples == 0 {
            bound
        } else {
            f64::INFINITY
        }
    };
    let fraction = |k: usize| 2.0 * (2.0 * WINDOW_RANGE).powf(-(k as f64) / (WINDOWS - 1) as f64);
    // The shortest and second shortest durations of the windows judged whole.
    let best_two = |windows: &[Window]| {
        let mut two = [f64::INFINITY; 2];
        for d in windows.iter().filter(|w| w.whole()).map(|w| w.duration) {
            if d < two[0] {
                two = [d, two[0]];
            } else if d < two[1] {
                two[1] = d;
            }
        }
        two
    };
    let mut tried: Vec<Window> = (0..WINDOWS)
        .map(|k| {
            let width = fraction(k) * optimal;
            Window::new(width, search(width))
        })
        .collect();
    judge.settle(&mut tried, 0, |windows, w| {
        let [first, second] = best_two(windows);
        first.max(second.min(bound_for(w)))
    });
    let best = (0..WINDOWS)
        .filter(|&k| tried[k].whole())
        .min_by(|&a, &b| tried[a].duration.total_cmp(&tried[b].duration))
        .expect("the first window judged whole has no bound");
    // Between the best one's neighbours, evenly.
    let (wide, narrow) = (
        fraction(best.saturating_sub(1)) * optimal,
        fraction((best + 1).min(WINDOWS - 1)) * optimal,
    );
    for k in 1..REFINE {
        let width = narrow + (wide - narrow) * k as f64 / REFINE as f64;
        tried.push(Window::new(width, search(width)));
    }
    judge.settle(&mut tried, WINDOWS, |windows, w| {
        best_two(windows)[1].min(bound_for(w))
    });
    // The coarse instants can miss a narrow window's peaks: the best few are judged again on
    // the fine ones (those already judged at some of them kept).
    let mut ranked: Vec<Window> = tried.into_iter().filter(|w| w.whole()).collect();
    ranked.sort_by(|a, b| a.duration.total_cmp(&b.duration));
    let mut kept: Option<(f64, f64, f64)> = None;
    for w in ranked.into_iter().take(FINALISTS) {
        let most = kept.map_or(bound, |(d, ..)| d.min(bound));
        let ceiling = judge.ceiling(w.width, most);
        let shared = SMOOTH_SAMPLES % w.samples == 0;
        let (mut peaks, step) = if shared {
            (w.peaks, SMOOTH_SAMPLES / w.samples)
        } else {
            (Peaks::default(), 0)
        };
        let rest = (1..SMOOTH_SAMPLES).filter(|k| step == 0 || k % step != 0);
        if !judge.judge(w.width, SMOOTH_SAMPLES, rest, &mut peaks, &ceiling) {
            continue;
        }
        let (duration, scale) = judge.duration(w.width, &peaks);
        if duration < most {
            kept = Some((duration, w.width, scale));
        }
    }
    kept.map(|(_, width, scale)| timing.filtered(width, scale))
}

/// Shares of the jerk limit [`topp_jerk_limited`] tries to give the path's own third
/// derivative (the q''' (ds/dt)^3 term), the rest left to the timing's.
const JERK_SHARES: [f64; 2] = [0.4, 0.7];

/// The fastest timing of the path on `grid` that [`smooth`] finds under `limits`, the joints'
/// `jerk` limits (rad/s^3) and the TCP's (if `tcp`). A joint path's third derivative makes jerk
/// at any speed (q''' (ds/dt)^3), which no smoothing of s(t) takes away: where it is large the
/// path speed is capped first, squared at most (share J / |q'''|)^(2/3) for a share of the
/// limit, so that only those stretches of the path slow down, then the capped time-optimal
/// timing is smoothed; of the shares tried (and no cap) the shortest result.
///
/// ```
/// use swivel::planning::{PathPoint, RateLimits, topp, topp_jerk_limited};
/// let grid: Vec<PathPoint> = (0..=100)
///     .map(|i| PathPoint { s: i as f64 / 100.0, first: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], second: [0.0; 7] })
///     .collect();
/// let limits = RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] };
/// let timing = topp_jerk_limited(&grid, &limits, &[4.0; 7], None).unwrap();
/// // The double S of the same limits takes 2 s; a moving average is a few % slower.
/// assert!(timing.duration() > 2.0 && timing.duration() < 2.0 * 1.1);
/// assert!(timing.duration() > topp(&grid, &limits).unwrap().duration());
/// ```
pub fn topp_jerk_limited(
    grid: &[PathPoint],
    limits: &RateLimits,
    jerk: &Joints,
    tcp: Option<&TcpPath>,
) -> Result<Timing, PlanError> {
    // The caps change only the largest speeds: the bounds are made once for every timing.
    let constraints = Constraints::new(grid, limits, tcp)?;
    let free = constraints.timing(grid, None)?;
    let mut best = smooth(&free, grid, limits, jerk, tcp);
    if grid.len() < 2 {
        return Ok(best);
    }
    // The largest |q'''_j| / J_j about each grid point (over its intervals).
    let n = grid.len();
    let slope: Vec<f64> = grid
        .windows(2)
        .map(|w| {
            (0..7)
                .map(|j| (w[1].second[j] - w[0].second[j]).abs() / (w[1].s - w[0].s) / jerk[j])
                .fold(0.0, f64::max)
        })
        .collect();
    let third: Vec<f64> = (0..n)
        .map(|i| {
            let before = if i > 0 { slope[i - 1] } else { 0.0 };
            before.max(slope.get(i).copied().unwrap_or(0.0))
        })
        .collect();
    for share in JERK_SHARES {
        let caps: Vec<f64> = third
            .iter()
            .map(|&r| {
                if r > 0.0 {
                    (share / r).powf(2.0 / 3.0)
                } else {
                    SPEED_CAP
                }
            })
            .collect();
        // Where the free timing is within the caps already, the capped one is the free one
        // (the largest admissible speeds under fewer bounds lie within more): smoothed, it
        // would be `best` again. On a smooth path the caps bind only where its own jerk is a
        // large share of the limit.
        if free
            .squared_speeds()
            .iter()
            .zip(&caps)
            .all(|(x, cap)| x <= cap)
        {
            continue;
        }
        let capped = constraints.timing(grid, Some(&caps))?;
        if let Some(smoothed) = smooth_below(&capped, grid, limits, jerk, tcp, best.duration()) {
            best = smoothed;
        }
    }
    Ok(best)
}
