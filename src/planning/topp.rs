//! Time-optimal path parameterisation (TOPP) of a joint path q(s) under joint velocity and
//! acceleration limits, by reachability analysis (TOPP-RA, Pham & Pham 2018): on a grid of s,
//! a backward pass computes the controllable sets (the squared path speeds x = (ds/dt)^2 from
//! which the path can still stop at its end), then a forward pass takes the largest path
//! acceleration that stays in them. Between grid points the path acceleration is constant, so
//! x is linear in s and s(t) is a parabola: the timing is exact between the grid points.

use super::error::PlanError;
use crate::kinematics::Joints;

/// A joint's dq/ds below this (rad per unit of s) is taken not to move: its velocity limit
/// puts no bound on the path speed, and its acceleration depends on d2q/ds2 alone. A path's
/// rates are of order 1 (radians over a whole path), so this is far below any that moves.
const STILL: f64 = 1e-12;

/// The largest squared path speed (per s^2) the timing allows where no joint moves: it keeps
/// the sets finite (a path that moves nowhere is timed to 0 by [`topp`] itself), and is
/// reached only at isolated points where every joint's rates vanish together.
const SPEED_CAP: f64 = 1e18;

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

/// Joint velocity and acceleration limits (rad/s, rad/s^2), every one positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimits {
    /// Largest |dq/dt| per joint.
    pub velocity: Joints,
    /// Largest |d2q/dt2| per joint.
    pub acceleration: Joints,
}

impl RateLimits {
    /// The largest ratio, over the joints, of |velocity| to its limit and of the square root
    /// of |acceleration| to its limit's: time stretched by this factor (t -> factor t) brings
    /// both within the limits, since velocities scale by 1/factor and accelerations by
    /// 1/factor^2.
    pub fn excess(&self, velocity: &Joints, acceleration: &Joints) -> f64 {
        (0..7)
            .map(|j| {
                (velocity[j].abs() / self.velocity[j])
                    .max((acceleration[j].abs() / self.acceleration[j]).sqrt())
            })
            .fold(0.0, f64::max)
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

/// The bounds the limits put on (x, u) at one grid point: x <= `x_max`, and u between the
/// largest `lower` line and the smallest `upper` line.
struct Bounds {
    x_max: f64,
    lower: Vec<Line>,
    upper: Vec<Line>,
}

impl Bounds {
    /// The bounds on the interval from grid point `p` to `next`: |q'_j sqrt(x)| <= v_j and
    /// |q''_j x + q'_j u| <= a_j for every joint at `p` (Pham & Pham 2018, eq. (4): the
    /// first-order constraints a u + b x + c in C), and the acceleration bounds at `next` too,
    /// where the same u reaches x + 2 delta u (toppra's "interpolation" discretisation): the
    /// limits then hold to second order in the spacing between the points, not first.
    fn new(p: &PathPoint, next: &PathPoint, limits: &RateLimits) -> Self {
        let h = 2.0 * (next.s - p.s);
        let mut x_max = SPEED_CAP;
        let mut lower = Vec::with_capacity(14);
        let mut upper = Vec::with_capacity(14);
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
            lower,
            upper,
        }
    }

    fn highest(&self, x: f64) -> f64 {
        self.upper
            .iter()
            .map(|l| l.at(x))
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest x <= x_max from which some admissible u reaches [0, `next`] over a step
    /// `delta` in s (x + 2 delta u, eq. (3)): the upper end of the controllable set (its lower
    /// end is 0: u = 0 is admissible at rest). Every pair of an upper line (the bound's or
    /// u <= (next - x) / (2 delta)) and a lower one (the bound's or u >= -x / (2 delta)) must
    /// not cross: each pair is a linear inequality in x, which holds at x = 0.
    fn controllable(&self, next: f64, delta: f64) -> f64 {
        let h = 2.0 * delta;
        let upper = self.upper.iter().copied().chain([Line {
            c: next / h,
            d: -1.0 / h,
        }]);
        let mut best = self.x_max;
        for up in upper {
            for low in self.lower.iter().copied().chain([Line {
                c: 0.0,
                d: -1.0 / h,
            }]) {
                // (up.c - low.c) + (up.d - low.d) x >= 0.
                let slope = up.d - low.d;
                if slope < 0.0 {
                    best = best.min((up.c - low.c) / -slope);
                }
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
    let n = grid.len();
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
    let s: Vec<f64> = grid.iter().map(|p| p.s).collect();
    if grid.iter().all(|p| p.first.iter().all(|d| d.abs() < STILL)) {
        // Nothing moves: no time passes.
        return Ok(Timing {
            x: vec![0.0; n],
            u: vec![0.0; n - 1],
            t: vec![0.0; n],
            s,
        });
    }
    let bounds: Vec<Bounds> = grid
        .windows(2)
        .map(|w| Bounds::new(&w[0], &w[1], limits))
        .collect();
    // Backward pass: the controllable sets [0, hi_i], hi at the end 0 (it stops there).
    let mut hi = vec![0.0; n];
    for i in (0..n - 1).rev() {
        hi[i] = bounds[i].controllable(hi[i + 1], s[i + 1] - s[i]);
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
    Ok(Timing { s, x, u, t })
}

impl Timing {
    /// The duration (s).
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The squared path speeds at the grid points.
    pub fn squared_speeds(&self) -> &[f64] {
        &self.x
    }

    /// Where the path is at time `t` (clamped to [0, duration]).
    pub fn at(&self, t: f64) -> PathState {
        let n = self.s.len();
        if t >= self.duration() {
            // At the end, at rest, with the last interval's deceleration (its limit from the
            // left).
            return PathState {
                s: self.s[n - 1],
                speed: 0.0,
                acceleration: self.u[n - 2],
            };
        }
        let t = t.max(0.0);
        let i = self.t.partition_point(|&ti| ti <= t).clamp(1, n - 1) - 1;
        let tau = t - self.t[i];
        let (v0, u) = (self.x[i].sqrt(), self.u[i]);
        let s = (self.s[i] + v0 * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        PathState {
            s,
            speed: (v0 + u * tau).max(0.0),
            acceleration: u,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
