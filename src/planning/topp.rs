//! Time-optimal path parameterisation (TOPP) of a joint path q(s) under joint velocity and
//! acceleration limits, by reachability analysis (TOPP-RA, Pham & Pham 2018): on a grid of s,
//! a backward pass computes the controllable sets (the squared path speeds x = (ds/dt)^2 from
//! which the path can still stop at its end), then a forward pass takes the largest path
//! acceleration that stays in them. Between grid points the path acceleration is constant, so
//! x is linear in s and s(t) is a parabola: the timing is exact between the grid points.
//!
//! TCP speed and acceleration limits join the joints' as constraints of the same form (see
//! [`TcpPath`]). A jerk limit cannot: the time-optimal path acceleration switches between its
//! bounds, so the joints' jerk is unbounded there. [`smooth`] averages s(t) over a sliding
//! window (a moving-average filter, as CNC interpolators smooth their feed), which bounds the
//! path's jerk by the range of its acceleration over the window's width, then slows the result
//! down uniformly in time until every joint's velocity, acceleration and jerk (and the TCP's
//! limits) hold; of the windows it tries it keeps the one with the shortest result.

use super::error::PlanError;
use super::limits::{CartesianLimits, RateLimits};
use crate::kinematics::Joints;

/// A joint's dq/ds below this (rad per unit of s) is taken not to move: its velocity limit
/// puts no bound on the path speed, and its acceleration depends on d2q/ds2 alone. A path's
/// rates are of order 1 (radians over a whole path), so this is far below any that moves.
const STILL: f64 = 1e-12;

/// The largest squared path speed (per s^2) the timing allows where no joint moves: it keeps
/// the sets finite (a path that moves nowhere is timed to 0 by [`topp`] itself), and is
/// reached only at isolated points where every joint's rates vanish together.
pub(super) const SPEED_CAP: f64 = 1e18;

/// The interval of `n` (at least 2) sorted keys that holds `x`: the last k < n - 1 with
/// `key(k) <= x`, else 0 (what a binary search of the keys finds). With a `hint`, the search
/// walks on from it (and leaves it there) when `x` is at or past its key: queries in
/// increasing `x` walk along the keys once instead of searching them each time.
pub(super) fn seek(
    n: usize,
    key: impl Fn(usize) -> f64,
    x: f64,
    hint: Option<&mut usize>,
) -> usize {
    let search = || {
        let (mut lo, mut hi) = (0, n);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if key(mid) <= x {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo.clamp(1, n - 1) - 1
    };
    let Some(hint) = hint else {
        return search();
    };
    let mut i = *hint;
    if i > n - 2 || (i > 0 && key(i) > x) {
        i = search();
    }
    while i + 2 < n && key(i + 1) <= x {
        i += 1;
    }
    *hint = i;
    i
}

/// The joints' rates at one point of the path's grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// The path parameter.
    pub s: f64,
    /// dq/ds (rad per unit of s).
    pub first: Joints,
    /// d2q/ds2.
    pub second: Joints,
}

/// The TCP's rates at one point of the path's grid: the norms of its position's derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpRates {
    /// The path parameter (the grid's).
    pub s: f64,
    /// |dp/ds| (m per unit of s).
    pub first: f64,
    /// |d2p/ds2|.
    pub second: f64,
}

/// The TCP limits of a path and the TCP's rates at each of its grid points (the same s).
///
/// The speed is |p'| ds/dt exactly; the acceleration p' d2s/dt2 + p'' (ds/dt)^2 is bounded
/// by its conservative linear form |p'| |d2s/dt2| + |p''| (ds/dt)^2 <= a (the triangle
/// inequality), which is exact on a straight line (p'' = 0) and keeps TOPP's constraints
/// linear in (x, u) elsewhere.
#[derive(Debug, Clone, Copy)]
pub struct TcpPath<'a> {
    /// The limits.
    pub limits: CartesianLimits,
    /// The TCP's rates, one per grid point.
    pub rates: &'a [TcpRates],
}

impl TcpRates {
    /// The rates at `s` on `rates` (sorted by s, at least one), linear between its points.
    pub fn at(rates: &[TcpRates], s: f64) -> TcpRates {
        Self::at_seeking(rates, s, None)
    }

    /// [`TcpRates::at`], its interval sought from `hint` on (see [`seek`]).
    pub(super) fn at_seeking(rates: &[TcpRates], s: f64, hint: Option<&mut usize>) -> TcpRates {
        let n = rates.len();
        if n < 2 {
            return TcpRates { s, ..rates[0] };
        }
        let i = seek(n, |k| rates[k].s, s, hint);
        let (a, b) = (&rates[i], &rates[i + 1]);
        let f = ((s - a.s) / (b.s - a.s)).clamp(0.0, 1.0);
        TcpRates {
            s,
            first: a.first + f * (b.first - a.first),
            second: a.second + f * (b.second - a.second),
        }
    }
}

// The TCP limits (in `limits`) read against the TCP's rates and a path state, both TOPP's.
impl CartesianLimits {
    /// The largest ratio of the TCP's speed to its limit and of the square root of its
    /// acceleration (the conservative form) to its limit's, at `state` where the TCP's rates
    /// are `tcp`: as [`RateLimits::excess`], time stretched by it brings both within.
    pub fn excess(&self, tcp: &TcpRates, state: &PathState) -> f64 {
        let speed = tcp.first * state.speed.abs();
        let acceleration =
            tcp.first * state.acceleration.abs() + tcp.second * state.speed * state.speed;
        self.excess_of(speed, acceleration)
    }
}

/// Where a timed path is at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathState {
    /// s.
    pub s: f64,
    /// ds/dt.
    pub speed: f64,
    /// d2s/dt2.
    pub acceleration: f64,
    /// d3s/dt3: 0 but for a smoothed timing (a time-optimal one's jerk is impulses where its
    /// acceleration switches).
    pub jerk: f64,
}

impl PathState {
    /// The joints' velocities and accelerations at this state, from the path's rates there:
    /// dq/dt = q' ds/dt, d2q/dt2 = q'' (ds/dt)^2 + q' d2s/dt2.
    pub fn joint_rates(&self, first: &Joints, second: &Joints) -> (Joints, Joints) {
        let v = self.speed;
        (
            first.map(|d| d * v),
            std::array::from_fn(|j| second[j] * v * v + first[j] * self.acceleration),
        )
    }

    /// The joints' jerks at this state, from the path's rates there (`third`: d3q/ds3):
    /// d3q/dt3 = q''' (ds/dt)^3 + 3 q'' ds/dt d2s/dt2 + q' d3s/dt3.
    pub fn joint_jerks(&self, first: &Joints, second: &Joints, third: &Joints) -> Joints {
        let (v, a) = (self.speed, self.acceleration);
        std::array::from_fn(|j| {
            third[j] * v * v * v + 3.0 * second[j] * v * a + first[j] * self.jerk
        })
    }
}

/// The time-optimal s(t) on a grid, from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// The grid's s.
    s: Vec<f64>,
    /// The squared path speed (ds/dt)^2 at each grid point.
    x: Vec<f64>,
    /// The path acceleration d2s/dt2 on each interval (one fewer).
    u: Vec<f64>,
    /// The time at each grid point (s).
    t: Vec<f64>,
    /// The moving average that smooths it, if any.
    filter: Option<Filter>,
}

/// A moving average of a timing's s(t) over a window of `width` (in the timing's time), the
/// result slowed down by `scale`: at time t it is the mean of s over [tau - width, tau] with
/// tau = t / scale, s at rest at its ends outside [0, duration]. Its speed, acceleration and
/// jerk are the differences of s, ds/dt and d2s/dt2 across the window over its width (divided
/// by scale, its square and its cube): the jerk is at most the range of the path acceleration
/// over the width.
#[derive(Debug, Clone, PartialEq)]
struct Filter {
    width: f64,
    scale: f64,
    /// The integral of s over time from 0 to each grid point's time.
    integral: Vec<f64>,
}

/// A straight piece of a lower or upper bound on the path acceleration u as a function of the
/// squared speed x: u >= (or <=) c + d x.
#[derive(Debug, Clone, Copy)]
struct Line {
    c: f64,
    d: f64,
}

impl Line {
    fn at(self, x: f64) -> f64 {
        self.c + self.d * x
    }
}

/// The most lines of either side of [`Bounds`]: two for each joint (at an interval's two
/// ends) and two for the TCP's acceleration.
const MOST_LINES: usize = 16;

/// Up to [`MOST_LINES`] lines, held in place (an interval's bounds are made for every interval
/// of every timing: two allocations each would be a good part of their cost).
#[derive(Debug, Clone, Copy)]
struct Lines {
    lines: [Line; MOST_LINES],
    len: usize,
}

impl Lines {
    fn new() -> Self {
        Lines {
            lines: [Line { c: 0.0, d: 0.0 }; MOST_LINES],
            len: 0,
        }
    }

    /// Adds `line` unless it has no slope (NaN, from a NaN rate): such a line is steeper than
    /// none, so it crosses none (see [`Bounds::controllable`]), and it is at no x the least
    /// of its side (`f64::min` passes over NaN, see [`Bounds::highest`]).
    fn push(&mut self, line: Line) {
        if !line.d.is_nan() {
            self.lines[self.len] = line;
            self.len += 1;
        }
    }

    fn iter(&self) -> impl Iterator<Item = &Line> {
        self.lines[..self.len].iter()
    }

    /// Sorted by decreasing slope: an upper line crosses only the lower ones steeper than
    /// itself, a run at the start of the lower lines sorted so (see
    /// [`Bounds::controllable`]).
    fn steepest_first(mut self) -> Self {
        self.lines[..self.len].sort_unstable_by(|a, b| b.d.total_cmp(&a.d));
        self
    }
}

/// The bounds the limits put on (x, u) at one grid point: x <= `x_max`, and u between the
/// largest `lower` line and the smallest `upper` line.
struct Bounds {
    x_max: f64,
    lower: Lines,
    upper: Lines,
}

impl Bounds {
    /// The bounds on the interval from grid point `p` to `next`: |q'_j sqrt(x)| <= v_j and
    /// |q''_j x + q'_j u| <= a_j for every joint at `p` (Pham & Pham 2018, eq. (4): the
    /// first-order constraints a u + b x + c in C), and the acceleration bounds at `next` too,
    /// where the same u reaches x + 2 delta u (toppra's "interpolation" discretisation): the
    /// limits then hold to second order in the spacing between the points, not first.
    fn new(
        p: &PathPoint,
        next: &PathPoint,
        limits: &RateLimits,
        tcp: Option<(&CartesianLimits, &TcpRates, &TcpRates)>,
    ) -> Self {
        let h = 2.0 * (next.s - p.s);
        let mut x_max = SPEED_CAP;
        let mut lower = Lines::new();
        let mut upper = Lines::new();
        if let Some((cartesian, here, there)) = tcp {
            if let Some(v) = cartesian.velocity {
                if here.first >= STILL {
                    x_max = x_max.min((v / here.first).powi(2));
                }
            }
            if let Some(a) = cartesian.acceleration {
                // |p'| |u| + |p''| x <= a at p, and at next, where x is x + h u: there u >= 0
                // needs (|p'| + |p''| h) u <= a - |p''| x and u < 0 needs (|p'| - |p''| h) (-u)
                // <= a - |p''| x (when |p'| > |p''| h, as on any grid that resolves the
                // path; else p's own bound stands for it).
                for (b, up, down) in [
                    (here.second, here.first, here.first),
                    (
                        there.second,
                        there.first + there.second * h,
                        there.first - there.second * h,
                    ),
                ] {
                    if up < STILL {
                        if b > 0.0 {
                            x_max = x_max.min(a / b);
                        }
                        continue;
                    }
                    upper.push(Line {
                        c: a / up,
                        d: -b / up,
                    });
                    if down >= STILL {
                        lower.push(Line {
                            c: -a / down,
                            d: b / down,
                        });
                    }
                }
            }
        }
        for j in 0..7 {
            let d1 = p.first[j];
            if d1.abs() >= STILL {
                x_max = x_max.min((limits.velocity[j] / d1).powi(2));
            }
            let a = limits.acceleration[j];
            // |b x + c u| <= a at p and at next.
            for (b, c) in [
                (p.second[j], d1),
                (next.second[j], next.second[j] * h + next.first[j]),
            ] {
                if c.abs() < STILL {
                    if b != 0.0 {
                        x_max = x_max.min(a / b.abs());
                    }
                    continue;
                }
                // Divided by c, whose sign swaps the two sides.
                let (lo, hi) = if c > 0.0 { (-a, a) } else { (a, -a) };
                lower.push(Line {
                    c: lo / c,
                    d: -b / c,
                });
                upper.push(Line {
                    c: hi / c,
                    d: -b / c,
                });
            }
        }
        Bounds {
            x_max,
            lower: lower.steepest_first(),
            upper: upper.steepest_first(),
        }
    }

    fn highest(&self, x: f64) -> f64 {
        self.upper
            .iter()
            .map(|l| l.at(x))
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest x <= `x_max` (its own or a cap below it) from which some admissible u reaches [0, `next`] over a step
    /// `delta` in s (x + 2 delta u, eq. (3)): the upper end of the controllable set (its lower
    /// end is 0: u = 0 is admissible at rest). Every pair of an upper line (the bound's or
    /// u <= (next - x) / (2 delta)) and a lower one (the bound's or u >= -x / (2 delta)) must
    /// not cross: each pair is a linear inequality in x, which holds at x = 0.
    fn controllable(&self, x_max: f64, next: f64, delta: f64) -> f64 {
        let h = 2.0 * delta;
        let (reach, rest) = (
            Line {
                c: next / h,
                d: -1.0 / h,
            },
            Line {
                c: 0.0,
                d: -1.0 / h,
            },
        );
        let mut best = x_max;
        // (up.c - low.c) - (low.d - up.d) x >= 0 bounds x where the lower line is the steeper
        // (low.d > up.d, which is when their difference is positive), at the quotient. The
        // division only where that can be below `best`: rise < best fall, which the product (a
        // rounding off) with a margin far above a rounding's keeps, so the least quotient is
        // found exactly.
        let mut cross = |up: &Line, low: &Line| {
            let (rise, fall) = (up.c - low.c, low.d - up.d);
            let bar = best * fall;
            if rise < bar + bar.abs() * 1e-12 {
                best = best.min(rise / fall);
            }
        };
        let lower = &self.lower.lines[..self.lower.len];
        // Both sides steepest first (see `Bounds::new`): the lower lines steeper than an upper
        // one are a run at the start, longer for each upper line in turn.
        let mut steeper = 0;
        for up in self.upper.iter() {
            while steeper < lower.len() && lower[steeper].d > up.d {
                steeper += 1;
            }
            for low in &lower[..steeper] {
                cross(up, low);
            }
            if rest.d > up.d {
                cross(up, &rest);
            }
        }
        for low in lower.iter().chain([&rest]) {
            if low.d > reach.d {
                cross(&reach, low);
            }
        }
        best.max(0.0)
    }
}

/// The time-optimal timing of the joint path sampled on `grid` (its s strictly increasing),
/// from rest at the first point to rest at the last, under `limits` at every grid point.
///
/// ```
/// use swivel::planning::{PathPoint, RateLimits, topp};
/// // q1 moves 1 rad along s at most 1 rad/s and 2 rad/s^2: a trapezoid of 1.5 s.
/// let grid: Vec<PathPoint> = (0..=100)
///     .map(|i| PathPoint { s: i as f64 / 100.0, first: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], second: [0.0; 7] })
///     .collect();
/// let limits = RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] };
/// let timing = topp(&grid, &limits).unwrap();
/// assert!((timing.duration() - 1.5).abs() < 1e-9);
/// ```
pub fn topp(grid: &[PathPoint], limits: &RateLimits) -> Result<Timing, PlanError> {
    topp_limited(grid, limits, None)
}

/// [`topp`] under the TCP's limits too, if given: the TCP's rates at the grid's points.
///
/// ```
/// use swivel::planning::{CartesianLimits, PathPoint, RateLimits, TcpPath, TcpRates, topp_limited};
/// // q1 moves 1 rad along s while the TCP moves 0.5 m; the TCP at most 0.25 m/s: 2 s of
/// // cruise at 0.5 rad/s, 0.25 s to accelerate to it and as long to stop.
/// let grid: Vec<PathPoint> = (0..=100)
///     .map(|i| PathPoint { s: i as f64 / 100.0, first: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], second: [0.0; 7] })
///     .collect();
/// let tcp: Vec<TcpRates> = grid.iter().map(|p| TcpRates { s: p.s, first: 0.5, second: 0.0 }).collect();
/// let limits = RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] };
/// let path = TcpPath {
///     limits: CartesianLimits { velocity: Some(0.25), acceleration: None },
///     rates: &tcp,
/// };
/// let timing = topp_limited(&grid, &limits, Some(&path)).unwrap();
/// // Its switches fall between grid points: a hair slower, never faster.
/// assert!(timing.duration() >= 2.25 - 1e-9 && timing.duration() < 2.25 * 1.001);
/// ```
pub fn topp_limited(
    grid: &[PathPoint],
    limits: &RateLimits,
    tcp: Option<&TcpPath>,
) -> Result<Timing, PlanError> {
    Constraints::new(grid, limits, tcp)?.timing(grid, None)
}

/// What the limits put on a path's timing: the bounds of each interval of its grid, or None
/// where nothing moves.
pub(super) struct Constraints(Option<Vec<Bounds>>);

impl Constraints {
    /// Those of the path on `grid` under `limits` and the TCP's (if given), the grid checked.
    pub(super) fn new(
        grid: &[PathPoint],
        limits: &RateLimits,
        tcp: Option<&TcpPath>,
    ) -> Result<Self, PlanError> {
        let n = grid.len();
        if let Some(path) = tcp {
            if path.rates.len() != n || path.rates.iter().zip(grid).any(|(r, p)| r.s != p.s) {
                return Err(PlanError::Invalid {
                    what: "grid".into(),
                    detail: format!(
                        "the TCP's rates need the grid's {n} points, got {}",
                        path.rates.len()
                    ),
                });
            }
        }
        if n < 2
            || grid
                .windows(2)
                .any(|w| w[1].s.partial_cmp(&w[0].s) != Some(std::cmp::Ordering::Greater))
        {
            return Err(PlanError::Invalid {
                what: "grid".into(),
                detail: format!("needs at least 2 points of strictly increasing s, got {n}"),
            });
        }
        if grid.iter().all(|p| p.first.iter().all(|d| d.abs() < STILL)) {
            return Ok(Constraints(None));
        }
        Ok(Constraints(Some(
            grid.windows(2)
                .enumerate()
                .map(|(i, w)| {
                    let tcp = tcp.map(|p| (&p.limits, &p.rates[i], &p.rates[i + 1]));
                    Bounds::new(&w[0], &w[1], limits, tcp)
                })
                .collect(),
        )))
    }

    /// The time-optimal timing of the path on `grid` (the one these are of) under them, with
    /// the squared path speed at most `caps` at each grid point too, if given.
    pub(super) fn timing(
        &self,
        grid: &[PathPoint],
        caps: Option<&[f64]>,
    ) -> Result<Timing, PlanError> {
        let n = grid.len();
        let s: Vec<f64> = grid.iter().map(|p| p.s).collect();
        let Some(bounds) = &self.0 else {
            // Nothing moves: no time passes.
            return Ok(Timing {
                x: vec![0.0; n],
                u: vec![0.0; n - 1],
                t: vec![0.0; n],
                s,
                filter: None,
            });
        };
        let x_max = |i: usize| caps.map_or(bounds[i].x_max, |c| bounds[i].x_max.min(c[i]));
        // Backward pass: the controllable sets [0, hi_i], hi at the end 0 (it stops there).
        let mut hi = vec![0.0; n];
        for i in (0..n - 1).rev() {
            hi[i] = bounds[i].controllable(x_max(i), hi[i + 1], s[i + 1] - s[i]);
        }
        // Forward pass: from rest, the largest admissible u that stays controllable.
        let mut x = vec![0.0; n];
        let mut u = vec![0.0; n - 1];
        for i in 0..n - 1 {
            let h = 2.0 * (s[i + 1] - s[i]);
            let b = &bounds[i];
            let most = b.highest(x[i]).min((hi[i + 1] - x[i]) / h);
            x[i + 1] = (x[i] + h * most).clamp(0.0, hi[i + 1]);
            // The step taken is the one the clamped x makes: u is what joins x_i to x_{i+1}.
            u[i] = (x[i + 1] - x[i]) / h;
        }
        let mut t = vec![0.0; n];
        for i in 0..n - 1 {
            let (a, b) = (x[i].sqrt(), x[i + 1].sqrt());
            if a + b <= 0.0 {
                // Held at rest by the limits at a point where no joint may move: the sets are
                // all zero from here on.
                return Err(PlanError::Invalid {
                    what: "grid".into(),
                    detail: format!(
                        "the path cannot move at s = {:.6}: a joint's limits allow no speed there",
                        s[i]
                    ),
                });
            }
            t[i + 1] = t[i] + 2.0 * (s[i + 1] - s[i]) / (a + b);
        }
        Ok(Timing {
            s,
            x,
            u,
            t,
            filter: None,
        })
    }
}

impl Timing {
    /// The duration (s).
    pub fn duration(&self) -> f64 {
        let optimal = self.t[self.t.len() - 1];
        match &self.filter {
            None => optimal,
            Some(f) => f.scale * (optimal + f.width),
        }
    }

    /// The squared path speeds at the grid points (of the time-optimal timing, before any
    /// smoothing).
    pub fn squared_speeds(&self) -> &[f64] {
        &self.x
    }

    /// Whether it is smoothed (by [`smooth`]).
    pub fn is_smoothed(&self) -> bool {
        self.filter.is_some()
    }

    /// Where the path is at time `t` (clamped to [0, duration]).
    pub fn at(&self, t: f64) -> PathState {
        self.at_seeking(t, None)
    }

    /// [`Timing::at`], its intervals sought from `hints` on (see [`seek`]): instants taken in
    /// increasing time walk along the timing instead of searching it.
    pub(super) fn at_seeking(&self, t: f64, hints: Option<&mut [usize; 2]>) -> PathState {
        let n = self.s.len();
        let [late_hint, early_hint] = match hints {
            Some([a, b]) => [Some(a), Some(b)],
            None => [None, None],
        };
        let Some(f) = &self.filter else {
            if t >= self.duration() {
                // At the end, at rest, with the last interval's deceleration (its limit from
                // the left).
                return PathState {
                    s: self.s[n - 1],
                    speed: 0.0,
                    acceleration: self.u[n - 2],
                    jerk: 0.0,
                };
            }
            let (s, speed, acceleration, _) = self.optimal(t.max(0.0), late_hint);
            return PathState {
                s,
                speed,
                acceleration,
                jerk: 0.0,
            };
        };
        self.averaged_at(f.width, f.scale, &f.integral, t, [late_hint, early_hint])
    }

    /// Where this timing's time-optimal s(t), averaged over `width` and slowed down by
    /// `scale` (see [`Filter`]), is at time `t`, from its `integral` (see
    /// [`Timing::integral`]), the intervals sought from the hints on: what
    /// [`Timing::filtered`] answers, without its copy of the timing.
    pub(super) fn averaged_at(
        &self,
        width: f64,
        scale: f64,
        integral: &[f64],
        t: f64,
        [late_hint, early_hint]: [Option<&mut usize>; 2],
    ) -> PathState {
        let n = self.s.len();
        if t >= scale * (self.t[n - 1] + width) {
            return PathState {
                s: self.s[n - 1],
                speed: 0.0,
                acceleration: 0.0,
                jerk: 0.0,
            };
        }
        let tau = t.max(0.0) / scale;
        let (late, early) = (
            self.extended(tau, integral, late_hint),
            self.extended(tau - width, integral, early_hint),
        );
        let w = width;
        PathState {
            s: ((late.3 - early.3) / w).clamp(self.s[0], self.s[n - 1]),
            speed: ((late.0 - early.0) / (w * scale)).max(0.0),
            acceleration: (late.1 - early.1) / (w * scale * scale),
            jerk: (late.2 - early.2) / (w * scale * scale * scale),
        }
    }

    /// The time-optimal s, ds/dt, d2s/dt2 and interval at `t` in [0, its duration) (the
    /// interval sought from `hint` on, see [`seek`]).
    fn optimal(&self, t: f64, hint: Option<&mut usize>) -> (f64, f64, f64, usize) {
        let i = seek(self.t.len(), |k| self.t[k], t, hint);
        let tau = t - self.t[i];
        let (v0, u) = (self.x[i].sqrt(), self.u[i]);
        let s = (self.s[i] + v0 * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        (s, (v0 + u * tau).max(0.0), u, i)
    }

    /// The time-optimal s, ds/dt and d2s/dt2 at any `t`, at rest at its ends before 0 and
    /// after its duration, and the integral of s from 0 to `t`.
    fn extended(&self, t: f64, integral: &[f64], hint: Option<&mut usize>) -> (f64, f64, f64, f64) {
        let n = self.s.len();
        let end = self.t[n - 1];
        if t <= 0.0 {
            return (self.s[0], 0.0, 0.0, self.s[0] * t);
        }
        if t >= end {
            return (
                self.s[n - 1],
                0.0,
                0.0,
                integral[n - 1] + self.s[n - 1] * (t - end),
            );
        }
        let (s, speed, u, i) = self.optimal(t, hint);
        let tau = t - self.t[i];
        let v0 = self.x[i].sqrt();
        let area = integral[i] + self.s[i] * tau + v0 * tau * tau / 2.0 + u * tau * tau * tau / 6.0;
        (s, speed, u, area)
    }

    /// The integral of its time-optimal s over time, from 0 to each grid point's time.
    pub(super) fn integral(&self) -> Vec<f64> {
        let mut integral = vec![0.0; self.s.len()];
        for i in 0..self.s.len() - 1 {
            let dt = self.t[i + 1] - self.t[i];
            let v0 = self.x[i].sqrt();
            integral[i + 1] =
                integral[i] + self.s[i] * dt + v0 * dt * dt / 2.0 + self.u[i] * dt * dt * dt / 6.0;
        }
        integral
    }

    /// This timing's time-optimal one, averaged over `width` and slowed down by `scale`.
    pub(super) fn filtered(&self, width: f64, scale: f64) -> Timing {
        Timing {
            filter: Some(Filter {
                width,
                scale,
                integral: self.integral(),
            }),
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::smooth::{smooth, smooth_below, topp_jerk_limited};
    use super::*;

    #[test]
    fn seeking_from_a_hint_finds_what_a_binary_search_finds() {
        // Keys with a repeated value, queries before, on, between and past them, in
        // increasing order (the walk) and then out of order (the hint behind or ahead).
        let keys = [0.0, 0.1, 0.25, 0.25, 0.5, 0.9, 1.0];
        let n = keys.len();
        let searched = |x: f64| keys.partition_point(|&k| k <= x).clamp(1, n - 1) - 1;
        let queries: Vec<f64> = (-2..=24).map(|k| k as f64 * 0.05).collect();
        let mut hint = 0;
        for &x in &queries {
            assert_eq!(seek(n, |k| keys[k], x, Some(&mut hint)), searched(x), "{x}");
        }
        for &x in queries.iter().rev().chain(&[0.3, 1.2, 0.0, 0.95]) {
            assert_eq!(seek(n, |k| keys[k], x, Some(&mut hint)), searched(x), "{x}");
            assert_eq!(seek(n, |k| keys[k], x, None), searched(x), "{x}");
        }
    }

    fn straight(delta: Joints, n: usize) -> Vec<PathPoint> {
        (0..n)
            .map(|i| PathPoint {
                s: i as f64 / (n - 1) as f64,
                first: delta,
                second: [0.0; 7],
            })
            .collect()
    }

    /// The time-optimal straight joint move, worked by hand: a path speed limited to
    /// V = min v_j / |d_j| and acceleration A = min a_j / |d_j|, a trapezoid (1/V + V/A) or a
    /// triangle (2 / sqrt(A)).
    fn trapezoid_time(delta: &Joints, limits: &RateLimits) -> f64 {
        let mut v = f64::INFINITY;
        let mut a = f64::INFINITY;
        for (j, d) in delta.iter().enumerate() {
            if *d != 0.0 {
                v = v.min(limits.velocity[j] / d.abs());
                a = a.min(limits.acceleration[j] / d.abs());
            }
        }
        if v * v / a <= 1.0 {
            1.0 / v + v / a
        } else {
            2.0 / a.sqrt()
        }
    }

    #[test]
    fn a_straight_joint_path_takes_the_hand_worked_trapezoid() {
        let limits = RateLimits {
            velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
            acceleration: [3.0, 2.0, 4.0, 5.0, 6.0, 8.0, 9.0],
        };
        for delta in [
            [0.8, -0.3, 0.0, 1.2, 0.1, -0.6, 0.2],
            [0.05, -0.02, 0.01, 0.0, 0.0, 0.0, 0.03],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -3.0],
        ] {
            let timing = topp(&straight(delta, 101), &limits).unwrap();
            let want = trapezoid_time(&delta, &limits);
            // The grid's u is constant between its points, so where the profile switches
            // between two of them it is a hair slower, never faster.
            assert!(
                timing.duration() >= want * (1.0 - 1e-12) && timing.duration() - want < 1e-4 * want,
                "{delta:?}: {} against {want}",
                timing.duration()
            );
        }
    }

    #[test]
    fn a_path_that_does_not_move_takes_no_time() {
        let limits = RateLimits {
            velocity: [1.0; 7],
            acceleration: [1.0; 7],
        };
        let timing = topp(&straight([0.0; 7], 11), &limits).unwrap();
        assert_eq!(timing.duration(), 0.0);
        // Every instant of it is its end.
        assert_eq!(timing.at(0.0).s, 1.0);
    }

    #[test]
    fn a_grid_that_does_not_increase_is_refused() {
        let limits = RateLimits {
            velocity: [1.0; 7],
            acceleration: [1.0; 7],
        };
        let mut grid = straight([1.0; 7], 5);
        grid[2].s = grid[1].s;
        assert!(matches!(
            topp(&grid, &limits),
            Err(PlanError::Invalid { .. })
        ));
        assert!(topp(&grid[..1], &limits).is_err());
    }

    #[test]
    fn the_state_between_grid_points_follows_the_parabola() {
        let limits = RateLimits {
            velocity: [1.0; 7],
            acceleration: [2.0; 7],
        };
        // Switching at s = 0.25 and 0.75, on the grid.
        let timing = topp(&straight([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 41), &limits).unwrap();
        // Accelerating at 2 from rest for 0.5 s, cruising at 1 for 0.5 s, stopping in 0.5 s.
        for k in 0..=150 {
            let t = k as f64 * 0.01;
            let state = timing.at(t);
            let (s, v) = if t <= 0.5 {
                (t * t, 2.0 * t)
            } else if t <= 1.0 {
                (0.25 + (t - 0.5), 1.0)
            } else {
                let r = 1.5 - t;
                (1.0 - r * r, 2.0 * r)
            };
            assert!((state.s - s).abs() < 1e-9, "{t}: {} against {s}", state.s);
            assert!((state.speed - v).abs() < 1e-9, "{t}");
        }
        assert!(timing.squared_speeds().iter().all(|&x| x <= 1.0 + 1e-12));
    }

    /// A curved joint path in closed form: q_j(s) = A_j sin(w_j s + p_j).
    struct Wave {
        amplitude: Joints,
        frequency: Joints,
        phase: Joints,
    }

    impl Wave {
        fn point(&self, s: f64) -> PathPoint {
            let (a, w, p) = (self.amplitude, self.frequency, self.phase);
            PathPoint {
                s,
                first: std::array::from_fn(|j| a[j] * w[j] * (w[j] * s + p[j]).cos()),
                second: std::array::from_fn(|j| -a[j] * w[j] * w[j] * (w[j] * s + p[j]).sin()),
            }
        }

        fn joints(&self, s: f64) -> Joints {
            std::array::from_fn(|j| {
                self.amplitude[j] * (self.frequency[j] * s + self.phase[j]).sin()
            })
        }
    }

    const WAVE: Wave = Wave {
        amplitude: [0.9, 0.5, 0.3, 0.7, 0.4, 0.6, 0.2],
        frequency: [2.0, 3.0, 1.0, 4.0, 2.5, 5.0, 1.5],
        phase: [0.1, 0.7, -0.4, 1.1, 0.0, -1.3, 0.5],
    };

    const WAVE_LIMITS: RateLimits = RateLimits {
        velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
        acceleration: [3.0, 2.0, 4.0, 5.0, 6.0, 8.0, 9.0],
    };

    /// The phase-plane reference, independent of the reachability sets: on a fine grid,
    /// integrate forward at the largest admissible acceleration under the maximum velocity
    /// curve, then backward at the largest deceleration, and keep the lower of the two; the
    /// duration is the integral of ds / sqrt(x).
    fn phase_plane_duration(wave: &Wave, limits: &RateLimits, n: usize) -> f64 {
        let delta = 1.0 / (n - 1) as f64;
        let points: Vec<PathPoint> = (0..n).map(|i| wave.point(i as f64 * delta)).collect();
        // The largest u and the smallest u at (s, x), straight from the limits.
        let range = |p: &PathPoint, x: f64| {
            let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
            for j in 0..7 {
                let (d1, d2, a) = (p.first[j], p.second[j], limits.acceleration[j]);
                let (l, h) = ((-a - d2 * x) / d1, (a - d2 * x) / d1);
                lo = lo.max(l.min(h));
                hi = hi.min(l.max(h));
            }
            (lo, hi)
        };
        // The maximum velocity curve: the velocity limits, and the largest x with lo <= hi
        // (by bisection).
        let mvc: Vec<f64> = points
            .iter()
            .map(|p| {
                let v = (0..7)
                    .map(|j| (limits.velocity[j] / p.first[j]).powi(2))
                    .fold(f64::INFINITY, f64::min);
                let (mut a, mut b) = (0.0, v);
                if range(p, b).0 > range(p, b).1 {
                    for _ in 0..100 {
                        let m = 0.5 * (a + b);
                        if range(p, m).0 <= range(p, m).1 {
                            a = m
                        } else {
                            b = m
                        }
                    }
                    a
                } else {
                    v
                }
            })
            .collect();
        let mut x = vec![0.0; n];
        for i in 0..n - 1 {
            let up = range(&points[i], x[i]).1;
            x[i + 1] = (x[i] + 2.0 * delta * up).min(mvc[i + 1]).max(0.0);
        }
        x[n - 1] = 0.0;
        for i in (0..n - 1).rev() {
            let down = range(&points[i + 1], x[i + 1]).0;
            x[i] = x[i].min(x[i + 1] - 2.0 * delta * down);
        }
        (0..n - 1)
            .map(|i| 2.0 * delta / (x[i].sqrt() + x[i + 1].sqrt()))
            .sum()
    }

    #[test]
    fn a_curved_path_takes_the_phase_plane_optimum_within_two_percent() {
        let reference = phase_plane_duration(&WAVE, &WAVE_LIMITS, 200_001);
        for n in [101, 401] {
            let grid: Vec<PathPoint> = (0..n)
                .map(|i| WAVE.point(i as f64 / (n - 1) as f64))
                .collect();
            let timing = topp(&grid, &WAVE_LIMITS).unwrap();
            let off = (timing.duration() - reference).abs() / reference;
            assert!(
                off < 0.02,
                "{n} points: {} s against the phase plane's {reference} s",
                timing.duration()
            );
        }
    }

    #[test]
    fn no_limit_is_exceeded_at_the_grid_points_nor_between_them_by_more_than_1e_3() {
        let n = 101;
        let grid: Vec<PathPoint> = (0..n)
            .map(|i| WAVE.point(i as f64 / (n - 1) as f64))
            .collect();
        let timing = topp(&grid, &WAVE_LIMITS).unwrap();
        // Exactly within the limits at the grid points (to rounding).
        for (p, &x) in grid.iter().zip(timing.squared_speeds()) {
            for j in 0..7 {
                assert!((p.first[j] * x.sqrt()).abs() <= WAVE_LIMITS.velocity[j] * (1.0 + 1e-9));
            }
        }
        // Sampled finely in time, the exact derivatives and the central differences of the
        // joints stay within 1e-3 between grid points (the limits hold at both ends of each
        // interval, so in between to second order in its length).
        let dt = 1e-3;
        let steps = (timing.duration() / dt) as usize;
        let mut worst: f64 = 0.0;
        for k in 1..steps {
            let state = timing.at(k as f64 * dt);
            let p = WAVE.point(state.s);
            let (v, a) = state.joint_rates(&p.first, &p.second);
            worst = worst.max(WAVE_LIMITS.excess(&v, &a));
            let q = |t: f64| WAVE.joints(timing.at(t).s);
            let (qa, qb, qc) = (
                q((k - 1) as f64 * dt),
                q(k as f64 * dt),
                q((k + 1) as f64 * dt),
            );
            let dv: Joints = std::array::from_fn(|j| (qc[j] - qa[j]) / (2.0 * dt));
            let da: Joints = std::array::from_fn(|j| (qc[j] - 2.0 * qb[j] + qa[j]) / (dt * dt));
            worst = worst.max(WAVE_LIMITS.excess(&dv, &da));
        }
        assert!(worst < 1.001, "{worst}");
        assert!(worst > 0.99, "the timing is limited somewhere: {worst}");
    }

    /// The TCP's rates of a straight line of `length` over s.
    fn tcp_line(grid: &[PathPoint], length: f64) -> Vec<TcpRates> {
        grid.iter()
            .map(|p| TcpRates {
                s: p.s,
                first: length,
                second: 0.0,
            })
            .collect()
    }

    #[test]
    fn tcp_limits_cap_a_straight_path_to_the_hand_worked_trapezoid() {
        let limits = WAVE_LIMITS;
        let delta = [0.8, -0.3, 0.0, 1.2, 0.1, -0.6, 0.2];
        let grid = straight(delta, 201);
        let length = 0.4;
        let rates = tcp_line(&grid, length);
        for (v, a) in [(Some(0.1), Some(0.3)), (Some(0.2), None), (None, Some(0.5))] {
            let cartesian = CartesianLimits {
                velocity: v,
                acceleration: a,
            };
            let path = TcpPath {
                limits: cartesian,
                rates: &rates,
            };
            let timing = topp_limited(&grid, &limits, Some(&path)).unwrap();
            // The joints' own limits per unit of s, and the TCP's over its length.
            let mut tighter = limits;
            for (j, d) in delta.iter().enumerate() {
                if let Some(v) = v {
                    tighter.velocity[j] = tighter.velocity[j].min(v / length * d.abs());
                }
                if let Some(a) = a {
                    tighter.acceleration[j] = tighter.acceleration[j].min(a / length * d.abs());
                }
            }
            let want = trapezoid_time(&delta, &tighter);
            assert!(
                timing.duration() >= want * (1.0 - 1e-12) && timing.duration() < want * 1.001,
                "{v:?} {a:?}: {} against {want}",
                timing.duration()
            );
            assert!(timing.duration() > topp(&grid, &limits).unwrap().duration());
        }
    }

    #[test]
    fn a_curved_tcp_path_keeps_its_limits_between_the_grid_points() {
        // The TCP on a circle of radius 0.3 m turned 2 rad over s: |p'| = 0.6, |p''| = 1.2.
        let n = 201;
        let grid: Vec<PathPoint> = (0..n)
            .map(|i| WAVE.point(i as f64 / (n - 1) as f64))
            .collect();
        let rates: Vec<TcpRates> = grid
            .iter()
            .map(|p| TcpRates {
                s: p.s,
                first: 0.6,
                second: 1.2,
            })
            .collect();
        let cartesian = CartesianLimits {
            velocity: Some(0.25),
            acceleration: Some(0.4),
        };
        let path = TcpPath {
            limits: cartesian,
            rates: &rates,
        };
        let timing = topp_limited(&grid, &WAVE_LIMITS, Some(&path)).unwrap();
        let (mut worst, mut tcp_worst): (f64, f64) = (0.0, 0.0);
        let dt = 1e-3;
        for k in 1..(timing.duration() / dt) as usize {
            let state = timing.at(k as f64 * dt);
            let p = WAVE.point(state.s);
            let (v, a) = state.joint_rates(&p.first, &p.second);
            worst = worst.max(WAVE_LIMITS.excess(&v, &a));
            // The TCP's true acceleration on the circle, tangential and normal.
            let speed = 0.6 * state.speed;
            let accel = (0.6 * state.acceleration).hypot(1.2 * state.speed * state.speed);
            tcp_worst = tcp_worst
                .max(speed / 0.25)
                .max((accel / 0.4).sqrt())
                .max(cartesian.excess(&rates[0], &state));
        }
        assert!(worst < 1.001, "{worst}");
        assert!(tcp_worst < 1.001 && tcp_worst > 0.99, "{tcp_worst}");
    }

    #[test]
    fn smoothing_a_straight_path_lands_on_the_double_s() {
        // One joint 1 rad at 1 rad/s, 2 rad/s^2 and 4 rad/s^3: the jerk-limited optimum (both
        // limits reached) is d / v + v / a + a / j = 2 s, which the moving average of the
        // trapezoid over a / j is exactly.
        let limits = RateLimits {
            velocity: [1.0; 7],
            acceleration: [2.0; 7],
        };
        let grid = straight([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 201);
        let jerk = [4.0; 7];
        let timing = topp_jerk_limited(&grid, &limits, &jerk, None).unwrap();
        assert!(timing.is_smoothed());
        let want = 2.0;
        assert!(
            timing.duration() >= want * (1.0 - 1e-9) && timing.duration() < want * 1.01,
            "{} against {want}",
            timing.duration()
        );
        let dt = 1e-3;
        let s = |t: f64| timing.at(t).s;
        for k in 0..(timing.duration() / dt) as usize + 2 {
            let t = k as f64 * dt;
            let state = timing.at(t);
            assert!(state.speed <= 1.0 + 1e-9 && state.acceleration.abs() <= 2.0 + 1e-9);
            assert!(
                state.jerk.abs() <= 4.0 * (1.0 + 1e-9),
                "{t}: {}",
                state.jerk
            );
            let third =
                (s(t + 2.0 * dt) - 3.0 * s(t + dt) + 3.0 * s(t) - s(t - dt)) / (dt * dt * dt);
            assert!(third.abs() <= 4.0 * (1.0 + 1e-4), "{t}: {third}");
        }
        assert_eq!(timing.at(timing.duration()).s, 1.0);
        assert_eq!(timing.at(0.0).acceleration, 0.0);
    }

    #[test]
    fn a_smoothed_curved_path_keeps_every_limit_by_its_exact_rates_and_differences() {
        let n = 401;
        let grid: Vec<PathPoint> = (0..n)
            .map(|i| WAVE.point(i as f64 / (n - 1) as f64))
            .collect();
        let jerk = [20.0, 15.0, 25.0, 30.0, 40.0, 50.0, 60.0];
        let timing = topp_jerk_limited(&grid, &WAVE_LIMITS, &jerk, None).unwrap();
        let optimal = topp(&grid, &WAVE_LIMITS).unwrap().duration();
        assert!(timing.duration() > optimal);
        let (a, w, p) = (WAVE.amplitude, WAVE.frequency, WAVE.phase);
        let third = |s: f64| -> Joints {
            std::array::from_fn(|j| -a[j] * w[j].powi(3) * (w[j] * s + p[j]).cos())
        };
        let dt = 1e-3;
        let q = |t: f64| WAVE.joints(timing.at(t).s);
        let (mut worst, mut jerk_worst, mut difference_worst): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for k in 0..(timing.duration() / dt) as usize + 2 {
            let t = k as f64 * dt;
            let state = timing.at(t);
            let point = WAVE.point(state.s);
            let (v, acc) = state.joint_rates(&point.first, &point.second);
            worst = worst.max(WAVE_LIMITS.excess(&v, &acc));
            let jk = state.joint_jerks(&point.first, &point.second, &third(state.s));
            let (qa, qb, qc, qd) = (q(t - dt), q(t), q(t + dt), q(t + 2.0 * dt));
            for j in 0..7 {
                jerk_worst = jerk_worst.max(jk[j].abs() / jerk[j]);
                let d = (qd[j] - 3.0 * qc[j] + 3.0 * qb[j] - qa[j]) / (dt * dt * dt);
                difference_worst = difference_worst.max(d.abs() / jerk[j]);
            }
        }
        assert!(worst < 1.001, "{worst}");
        assert!(jerk_worst < 1.01 && jerk_worst > 0.95, "{jerk_worst}");
        assert!(difference_worst < 1.01, "{difference_worst}");
    }

    #[test]
    fn the_controllable_end_is_the_least_crossing_of_every_pair_of_lines() {
        // Random bounds, with lines of equal slopes (as a joint's upper and lower lines are)
        // and of no slope (NaN), against every pair of lines crossed in turn (what the sets
        // were computed by before the lines were sorted): the same number, bit for bit.
        let mut uniform = crate::kinematics::test_draws::uniform(0x24_0004);
        for case in 0..2000 {
            let (mut lower, mut upper) = (Lines::new(), Lines::new());
            let (mut all_lower, mut all_upper) = (Vec::new(), Vec::new());
            for k in 0..(case % MOST_LINES + 1) {
                let d = if k % 5 == 4 {
                    f64::NAN
                } else {
                    uniform(-3.0, 3.0)
                };
                let (lo, hi) = (
                    Line {
                        c: uniform(-5.0, 0.5),
                        d,
                    },
                    Line {
                        c: uniform(-0.5, 5.0),
                        d: if k % 3 == 0 { d } else { uniform(-3.0, 3.0) },
                    },
                );
                lower.push(lo);
                upper.push(hi);
                all_lower.push(lo);
                all_upper.push(hi);
            }
            let bounds = Bounds {
                x_max: uniform(0.0, 10.0),
                lower: lower.steepest_first(),
                upper: upper.steepest_first(),
            };
            let (next, delta) = (uniform(0.0, 10.0), uniform(1e-3, 0.1));
            let cap = if case % 2 == 0 {
                bounds.x_max
            } else {
                uniform(0.0, 1.0)
            };
            let h = 2.0 * delta;
            all_upper.push(Line {
                c: next / h,
                d: -1.0 / h,
            });
            all_lower.push(Line {
                c: 0.0,
                d: -1.0 / h,
            });
            let mut want = cap;
            for up in &all_upper {
                for low in &all_lower {
                    let slope = up.d - low.d;
                    if slope < 0.0 {
                        want = want.min((up.c - low.c) / -slope);
                    }
                }
            }
            let got = bounds.controllable(cap, next, delta);
            assert_eq!(got.to_bits(), want.max(0.0).to_bits(), "case {case}");
        }
    }

    #[test]
    fn a_bound_on_the_smoothing_changes_no_result_it_lets_through() {
        // The wave's smoothing under a bound just above its own result is that result, bit
        // for bit; under its own result (which it does not beat) none.
        let n = 401;
        let grid: Vec<PathPoint> = (0..n)
            .map(|i| WAVE.point(i as f64 / (n - 1) as f64))
            .collect();
        let jerk = [20.0, 15.0, 25.0, 30.0, 40.0, 50.0, 60.0];
        let free = topp(&grid, &WAVE_LIMITS).unwrap();
        let unbounded = smooth(&free, &grid, &WAVE_LIMITS, &jerk, None);
        let d = unbounded.duration();
        assert!(d > free.duration());
        let above = smooth_below(&free, &grid, &WAVE_LIMITS, &jerk, None, d * (1.0 + 1e-12));
        assert_eq!(above, Some(unbounded));
        assert_eq!(
            smooth_below(&free, &grid, &WAVE_LIMITS, &jerk, None, d),
            None
        );
        assert_eq!(
            smooth_below(&free, &grid, &WAVE_LIMITS, &jerk, None, 0.5 * d),
            None
        );
    }
}
