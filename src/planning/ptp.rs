//! Point-to-point joint moves. Under velocity and acceleration limits: every joint on its own
//! trapezoidal (or triangular) velocity profile, all stretched to the slowest joint's time so
//! that they start and stop together. No move between the same two joint vectors under the
//! same limits is shorter: each joint alone needs its own minimum time. Under a jerk limit as
//! well: the joints phase-synchronised on the straight line of joint space, its parameter on
//! the time-optimal rest-to-rest "double S" profile (7 phases of constant jerk: jerk up,
//! constant acceleration, jerk down, cruise, and mirrored; Biagiotti & Melchiorri 2008,
//! section 3.4) under the line's own limits, the tightest joint's for each. Either way each
//! joint moves monotonically from its start to its goal, so a move between two joint vectors
//! within box limits stays within them.

use nalgebra::Vector3;

use super::limits::{CartesianLimits, RateLimits};
use crate::kinematics::Joints;

/// Instants at which a move's TCP speed and acceleration are checked against TCP limits.
const TCP_SAMPLES: usize = 400;

/// Relative slack on a move's slow-down for TCP limits: between two of its instants (a 400th
/// of the move apart) the TCP's speed and acceleration change by less than this.
const TCP_SLACK: f64 = 1e-2;

/// One joint's profile over the move's duration: it accelerates at `acceleration` for
/// `ramp` seconds, cruises at `cruise`, and decelerates for `ramp` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    from: f64,
    /// The signed distance (rad).
    distance: f64,
    acceleration: f64,
    cruise: f64,
    ramp: f64,
}

impl Axis {
    /// The shortest time (s) for `distance` (rad) from rest to rest at most `velocity` and
    /// `acceleration`: a trapezoid d / v + v / a, or a triangle 2 sqrt(d / a) when the cruise
    /// speed is not reached.
    fn minimum_time(distance: f64, velocity: f64, acceleration: f64) -> f64 {
        let d = distance.abs();
        if d * acceleration >= velocity * velocity {
            d / velocity + velocity / acceleration
        } else {
            2.0 * (d / acceleration).sqrt()
        }
    }

    /// The profile of `distance` over `duration` (at least its minimum time) at the full
    /// `acceleration` and the cruise speed that makes it end there: d = v (T - v / a).
    fn over(from: f64, distance: f64, acceleration: f64, duration: f64) -> Self {
        let (d, a, t) = (distance.abs(), acceleration, duration);
        let cruise = if d == 0.0 {
            0.0
        } else {
            // The smaller root; at the minimum time of a triangle the discriminant is 0 (to
            // rounding, hence the clamp).
            0.5 * (a * t - (a * a * t * t - 4.0 * a * d).max(0.0).sqrt())
        };
        Axis {
            from,
            distance,
            acceleration: a,
            cruise,
            ramp: if d == 0.0 { 0.0 } else { cruise / a },
        }
    }

    /// Position, velocity and acceleration at `t` in [0, `duration`].
    fn at(&self, t: f64, duration: f64) -> (f64, f64, f64) {
        if self.distance == 0.0 {
            return (self.from, 0.0, 0.0);
        }
        let sign = self.distance.signum();
        let (a, v, r) = (self.acceleration, self.cruise, self.ramp);
        if t >= duration {
            // The goal exactly, braking (the limit from the left).
            return (self.from + self.distance, 0.0, -sign * a);
        }
        let (x, dx, ddx) = if t < r {
            (0.5 * a * t * t, a * t, a)
        } else if t <= duration - r {
            (0.5 * a * r * r + v * (t - r), v, 0.0)
        } else {
            let rest = duration - t;
            (self.distance.abs() - 0.5 * a * rest * rest, a * rest, -a)
        };
        (self.from + sign * x, sign * dx, sign * ddx)
    }
}

/// The time-optimal rest-to-rest profile of a scalar over `distance` under a velocity,
/// acceleration and jerk limit: 7 phases of constant jerk (Biagiotti & Melchiorri 2008,
/// eqs. (3.30)-(3.31)), the constant-acceleration or cruise phases of zero length where the
/// acceleration or the velocity limit is not reached.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DoubleS {
    distance: f64,
    /// Each phase's duration (s) and jerk.
    phases: [(f64, f64); 7],
    /// Position, velocity and acceleration at each phase's start.
    starts: [(f64, f64, f64); 7],
    duration: f64,
}

impl DoubleS {
    /// The fastest profile over `distance` (>= 0) at most `v`, `a` and `j`.
    fn fastest(distance: f64, v: f64, a: f64, j: f64) -> Self {
        let d = distance;
        // The acceleration phase up to speed vp: jerk ramps of tj, ta in all.
        let ramp = |vp: f64| {
            if vp * j >= a * a {
                (a / j, a / j + vp / a)
            } else {
                let tj = (vp / j).sqrt();
                (tj, 2.0 * tj)
            }
        };
        let (mut tj, mut ta) = ramp(v);
        // Accelerating and braking cover v ta together; the cruise the rest.
        let mut tv = d / v - ta;
        if tv < 0.0 {
            // The velocity limit is not reached: the peak is where braking must start.
            tv = 0.0;
            if d >= 2.0 * a * a * a / (j * j) {
                // d = a (ta - tj) ta with tj = a / j.
                tj = a / j;
                ta = 0.5 * (tj + (tj * tj + 4.0 * d / a).sqrt());
            } else {
                // Nor the acceleration limit: d = 2 j tj^3.
                tj = (d / (2.0 * j)).cbrt();
                ta = 2.0 * tj;
            }
        }
        let hold = (ta - 2.0 * tj).max(0.0);
        let phases = [
            (tj, j),
            (hold, 0.0),
            (tj, -j),
            (tv, 0.0),
            (tj, -j),
            (hold, 0.0),
            (tj, j),
        ];
        let mut starts = [(0.0, 0.0, 0.0); 7];
        for k in 1..7 {
            starts[k] = Self::advance(starts[k - 1], phases[k - 1]);
        }
        DoubleS {
            distance: d,
            phases,
            starts,
            duration: phases.iter().map(|p| p.0).sum(),
        }
    }

    /// The state `tau` into a phase of jerk `jerk` from `(x, v, a)`.
    fn advance((x, v, a): (f64, f64, f64), (tau, jerk): (f64, f64)) -> (f64, f64, f64) {
        (
            x + v * tau + a * tau * tau / 2.0 + jerk * tau * tau * tau / 6.0,
            v + a * tau + jerk * tau * tau / 2.0,
            a + jerk * tau,
        )
    }

    /// Position, velocity, acceleration and jerk at `t` (the end, at rest, from the duration
    /// on).
    fn at(&self, t: f64) -> (f64, f64, f64, f64) {
        if t >= self.duration {
            return (self.distance, 0.0, 0.0, 0.0);
        }
        let mut begin = 0.0;
        for (k, &(length, jerk)) in self.phases.iter().enumerate() {
            if t < begin + length || k == 6 {
                let (x, v, a) = Self::advance(self.starts[k], (t - begin, jerk));
                return (x.clamp(0.0, self.distance), v.max(0.0), a, jerk);
            }
            begin += length;
        }
        unreachable!("the last phase takes every t before the end")
    }
}

/// How the joints of a [`JointMove`] move.
#[derive(Debug, Clone, PartialEq)]
enum Profile {
    /// Each joint on its own trapezoid over the move's duration.
    Trapezoids([Axis; 7]),
    /// Every joint on the straight line q = start + s (goal - start), s on `law` (from 0 to
    /// 1) slowed down by `scale` (>= 1): t of the move is t / scale of the law.
    Line { law: DoubleS, scale: f64 },
}

/// A synchronised joint move from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMove {
    start: Joints,
    goal: Joints,
    duration: f64,
    /// The acceleration limits a trapezoid move is stretched with.
    acceleration: Joints,
    profile: Profile,
}

/// A joint move's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// q (rad).
    pub joints: Joints,
    /// dq/dt (rad/s).
    pub velocities: Joints,
    /// d2q/dt2 (rad/s^2).
    pub accelerations: Joints,
}

impl JointMove {
    /// The fastest synchronised move from `start` to `goal` under `limits`.
    ///
    /// ```
    /// use swivel::planning::{JointMove, RateLimits};
    /// let limits = RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] };
    /// // q1 goes 1 rad (1.5 s: a trapezoid), q2 0.5 rad (1 s alone): together in 1.5 s.
    /// let m = JointMove::fastest([0.0; 7], [1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0], &limits);
    /// assert!((m.duration() - 1.5).abs() < 1e-12);
    /// assert_eq!(m.at(m.duration()).joints[1], 0.5);
    /// ```
    pub fn fastest(start: Joints, goal: Joints, limits: &RateLimits) -> Self {
        let duration = (0..7)
            .map(|j| {
                Axis::minimum_time(
                    goal[j] - start[j],
                    limits.velocity[j],
                    limits.acceleration[j],
                )
            })
            .fold(0.0, f64::max);
        JointMove::over(start, goal, limits, duration)
    }

    /// The fastest move from `start` to `goal` under `limits` and the joints' `jerk` limits
    /// (rad/s^3) that keeps the joints phase-synchronised on the straight line between them
    /// (every joint at the same fraction of its way at every instant, as Ruckig's phase
    /// synchronisation): the line's parameter on the double S under the tightest joint's
    /// velocity, acceleration and jerk per unit of the line.
    ///
    /// ```
    /// use swivel::planning::{JointMove, RateLimits};
    /// let limits = RateLimits { velocity: [1.0; 7], acceleration: [2.0; 7] };
    /// // 1 rad at 1 rad/s, 2 rad/s^2 and 4 rad/s^3: both limits reached, 1 + 0.5 + 0.5 s.
    /// let m = JointMove::fastest_jerk_limited([0.0; 7], [1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0], &limits, &[4.0; 7]);
    /// assert!((m.duration() - 2.0).abs() < 1e-12);
    /// assert_eq!(m.at(m.duration()).joints[1], 0.5);
    /// assert!((m.at(0.5 * m.duration()).joints[1] - 0.25).abs() < 1e-12);
    /// ```
    pub fn fastest_jerk_limited(
        start: Joints,
        goal: Joints,
        limits: &RateLimits,
        jerk: &Joints,
    ) -> Self {
        // The line's own limits: joint j at rate r_j per unit of s allows s rates up to r_j
        // over its distance.
        let tightest = |rates: &Joints| {
            (0..7)
                .filter(|&j| goal[j] != start[j])
                .map(|j| rates[j] / (goal[j] - start[j]).abs())
                .fold(f64::INFINITY, f64::min)
        };
        let v = tightest(&limits.velocity);
        let law = if v.is_finite() {
            DoubleS::fastest(1.0, v, tightest(&limits.acceleration), tightest(jerk))
        } else {
            // Nothing moves.
            DoubleS::fastest(0.0, 1.0, 1.0, 1.0)
        };
        JointMove {
            start,
            goal,
            duration: law.duration,
            acceleration: limits.acceleration,
            profile: Profile::Line { law, scale: 1.0 },
        }
    }

    /// The move from `start` to `goal` over `duration` (at least the fastest's), each joint
    /// on its trapezoid at its full acceleration and the cruise speed that ends it then.
    pub fn over(start: Joints, goal: Joints, limits: &RateLimits, duration: f64) -> Self {
        JointMove {
            start,
            goal,
            duration,
            acceleration: limits.acceleration,
            profile: Profile::Trapezoids(std::array::from_fn(|j| {
                Axis::over(
                    start[j],
                    goal[j] - start[j],
                    limits.acceleration[j],
                    duration,
                )
            })),
        }
    }

    /// The same move over `duration` (at least this one's): trapezoids at full acceleration
    /// with a slower cruise, or the jerk-limited line slowed down uniformly in time (its
    /// velocities, accelerations and jerks divided by the stretch, its square and cube).
    pub fn stretched(&self, duration: f64) -> Self {
        match &self.profile {
            Profile::Trapezoids(_) => JointMove::over(
                self.start,
                self.goal,
                &RateLimits {
                    velocity: [f64::INFINITY; 7],
                    acceleration: self.acceleration,
                },
                duration,
            ),
            Profile::Line { law, .. } => JointMove {
                duration,
                profile: Profile::Line {
                    law: *law,
                    scale: if law.duration > 0.0 {
                        duration / law.duration
                    } else {
                        1.0
                    },
                },
                ..self.clone()
            },
        }
    }

    /// The same move slowed down uniformly in time by `factor` (>= 1): at t it is where this
    /// one is at t / factor, its velocities divided by the factor and its accelerations by
    /// its square (a trapezoid at a / factor^2 over factor T is this one's trapezoid slowed
    /// down: its cruise speed comes out v / factor).
    pub fn slowed(&self, factor: f64) -> Self {
        match &self.profile {
            Profile::Trapezoids(_) => JointMove::over(
                self.start,
                self.goal,
                &RateLimits {
                    velocity: [f64::INFINITY; 7],
                    acceleration: self.acceleration.map(|a| a / (factor * factor)),
                },
                self.duration * factor,
            ),
            Profile::Line { .. } => self.stretched(self.duration * factor),
        }
    }

    /// This move slowed down uniformly until the TCP, at `tcp(q)` (m) for the joints q, keeps
    /// `limits` (if any): a joint-space move's TCP speed varies along it, so this is the
    /// fastest move of this shape under them, not the fastest. The TCP's velocity and
    /// acceleration are central differences of its position over a 10^-4 of the move.
    pub fn within_tcp_limits(
        self,
        tcp: impl Fn(&Joints) -> Vector3<f64>,
        limits: &CartesianLimits,
    ) -> Self {
        let duration = self.duration;
        if !limits.any() || duration <= 0.0 {
            return self;
        }
        let at = |t: f64| tcp(&self.at(t).joints);
        let h = duration * 1e-4;
        let mut excess: f64 = 0.0;
        for k in 0..=TCP_SAMPLES {
            let t = duration * k as f64 / TCP_SAMPLES as f64;
            // The move is at rest, and its TCP still, outside [0, duration].
            let (before, here, after) = (at(t - h), at(t), at(t + h));
            excess = excess.max(limits.excess_of(
                (after - before).norm() / (2.0 * h),
                (after - 2.0 * here + before).norm() / (h * h),
            ));
        }
        if excess * (1.0 + TCP_SLACK) > 1.0 {
            self.slowed(excess * (1.0 + TCP_SLACK))
        } else {
            self
        }
    }

    /// The duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The start.
    pub fn start(&self) -> &Joints {
        &self.start
    }

    /// The goal.
    pub fn goal(&self) -> &Joints {
        &self.goal
    }

    /// The state at `t` (clamped to [0, duration]; the goal exactly from the duration on).
    pub fn at(&self, t: f64) -> JointState {
        let t = t.clamp(0.0, self.duration);
        let mut out = JointState {
            joints: self.start,
            velocities: [0.0; 7],
            accelerations: [0.0; 7],
        };
        match &self.profile {
            Profile::Trapezoids(axes) => {
                for (j, axis) in axes.iter().enumerate() {
                    (out.joints[j], out.velocities[j], out.accelerations[j]) =
                        axis.at(t, self.duration);
                }
            }
            Profile::Line { law, scale } => {
                let (s, v, a, _) = law.at(t / scale);
                for j in 0..7 {
                    let d = self.goal[j] - self.start[j];
                    out.joints[j] = self.start[j] + s * d;
                    out.velocities[j] = d * v / scale;
                    out.accelerations[j] = d * a / (scale * scale);
                }
            }
        }
        if t >= self.duration {
            out.joints = self.goal;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: RateLimits = RateLimits {
        velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
        acceleration: [3.0, 2.0, 4.0, 5.0, 6.0, 8.0, 9.0],
    };

    /// One joint alone, the fastest by brute force: from rest, full acceleration up to the
    /// velocity limit, then the latest instant to brake, simulated in steps of `dt`.
    fn simulated_time(distance: f64, v: f64, a: f64, dt: f64) -> f64 {
        let (mut x, mut speed, mut t) = (0.0, 0.0, 0.0);
        while x < distance {
            // Brake when stopping from here reaches the goal.
            let braking = speed * speed / (2.0 * a);
            let accel = if x + braking >= distance {
                -a
            } else if speed < v {
                a
            } else {
                0.0
            };
            speed = (speed + accel * dt).clamp(0.0, v);
            x += speed * dt;
            t += dt;
            if speed == 0.0 && accel < 0.0 {
                break;
            }
        }
        t
    }

    #[test]
    fn the_duration_is_the_slowest_joints_minimum_time_by_simulation() {
        let start = [0.1, -0.4, 0.0, 1.0, 0.2, -0.3, 0.0];
        let goal = [1.3, 0.2, 0.05, -0.5, 0.2, 1.6, -2.5];
        let m = JointMove::fastest(start, goal, &LIMITS);
        let slowest = (0..7)
            .map(|j| {
                simulated_time(
                    (goal[j] - start[j]).abs(),
                    LIMITS.velocity[j],
                    LIMITS.acceleration[j],
                    1e-5,
                )
            })
            .fold(0.0, f64::max);
        assert!(
            (m.duration() - slowest).abs() < 1e-3,
            "{} against {slowest}",
            m.duration()
        );
    }

    #[test]
    fn all_joints_start_and_stop_together_within_their_limits_and_their_box() {
        let start = [0.1, -0.4, 0.0, 1.0, 0.2, -0.3, 0.0];
        let goal = [1.3, 0.2, 0.05, -0.5, 0.2, 1.6, -2.5];
        let m = JointMove::fastest(start, goal, &LIMITS);
        let dt = 1e-3;
        let n = (m.duration() / dt).ceil() as usize;
        // Each moving joint is moving just after the start and just before the stop.
        let early = m.at(dt);
        let late = m.at(m.duration() - dt);
        for j in 0..7 {
            if goal[j] != start[j] {
                assert!(early.velocities[j].abs() > 0.0 && late.velocities[j].abs() > 0.0);
            }
        }
        assert_eq!(m.at(0.0).velocities, [0.0; 7]);
        assert_eq!(m.at(m.duration()).velocities, [0.0; 7]);
        assert_eq!(m.at(m.duration()).joints, goal);
        assert_eq!(m.at(0.0).joints, start);
        for k in 1..n {
            let t = k as f64 * dt;
            let here = m.at(t);
            let (before, after) = (m.at(t - dt), m.at(t + dt));
            for j in 0..7 {
                let (lo, hi) = (start[j].min(goal[j]), start[j].max(goal[j]));
                assert!(here.joints[j] >= lo - 1e-12 && here.joints[j] <= hi + 1e-12);
                assert!(here.velocities[j].abs() <= LIMITS.velocity[j] * (1.0 + 1e-12));
                assert!(here.accelerations[j].abs() <= LIMITS.acceleration[j]);
                let dv = (after.joints[j] - before.joints[j]) / (2.0 * dt);
                let da = (after.joints[j] - 2.0 * here.joints[j] + before.joints[j]) / (dt * dt);
                assert!(dv.abs() <= LIMITS.velocity[j] * (1.0 + 1e-9), "{t} {j}");
                assert!(da.abs() <= LIMITS.acceleration[j] * (1.0 + 1e-6), "{t} {j}");
                // The exact velocity agrees with the central difference to O(dt^2).
                assert!((dv - here.velocities[j]).abs() < 5e-3, "{t} {j}");
            }
        }
    }

    #[test]
    fn a_longer_move_keeps_the_same_ends() {
        let start = [0.0; 7];
        let goal = [0.5, -0.2, 0.0, 0.0, 0.0, 0.0, 0.1];
        let m = JointMove::fastest(start, goal, &LIMITS);
        let slow = JointMove::over(start, goal, &LIMITS, 2.0 * m.duration());
        let end = slow.at(slow.duration() * (1.0 - 1e-12));
        for (q, g) in end.joints.iter().zip(&goal) {
            assert!((q - g).abs() < 1e-9);
        }
        assert!(
            slow.at(0.5 * slow.duration()).velocities[0] < m.at(0.5 * m.duration()).velocities[0]
        );
    }

    const JERK: Joints = [6.0, 5.0, 10.0, 12.0, 20.0, 30.0, 40.0];

    /// The fastest rest-to-rest time of a scalar over `distance` under `v`, `a`, `j`, by
    /// simulation independent of the closed form: the accelerating half is bang-bang in jerk
    /// (full jerk up, hold at `a` if reached, full jerk down just early enough to level off at
    /// the peak speed), integrated in steps of `dt`; the peak speed is the highest (at most `v`)
    /// whose accelerating half covers at most half the distance (by bisection), braking the
    /// mirror image of it, and a cruise at the peak covers the rest.
    fn simulated_double_s(distance: f64, v: f64, a: f64, j: f64, dt: f64) -> f64 {
        let half = |peak: f64| {
            let (mut x, mut speed, mut acc, mut t) = (0.0, 0.0, 0.0, 0.0);
            loop {
                // Levelling off from here takes acc^2 / (2 j) more speed.
                let jerk = if speed + acc * acc / (2.0 * j) >= peak {
                    -j
                } else if acc >= a {
                    0.0
                } else {
                    j
                };
                let next = (acc + jerk * dt).min(a);
                if jerk < 0.0 && next <= 0.0 {
                    return (x, t);
                }
                x += speed * dt + 0.5 * acc * dt * dt;
                speed += 0.5 * (acc + next) * dt;
                acc = next;
                t += dt;
            }
        };
        let (x, t) = half(v);
        let (peak, x, t) = if 2.0 * x <= distance {
            (v, x, t)
        } else {
            let (mut lo, mut hi) = (0.0, v);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if 2.0 * half(mid).0 <= distance {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let (x, t) = half(lo);
            (lo, x, t)
        };
        2.0 * t + (distance - 2.0 * x) / peak
    }

    #[test]
    fn the_double_s_takes_the_simulated_optimum_in_all_four_cases() {
        // (distance, v, a, j): both limits reached; the velocity limit not reached; the
        // acceleration limit not reached (v j < a^2); neither.
        for (d, v, a, j) in [
            (2.0, 1.0, 2.0, 8.0),
            (0.3, 1.0, 2.0, 8.0),
            (2.0, 0.5, 2.0, 4.0),
            (0.05, 1.0, 2.0, 8.0),
        ] {
            let law = DoubleS::fastest(d, v, a, j);
            let want = simulated_double_s(d, v, a, j, 1e-5);
            assert!(
                (law.duration - want).abs() < 1e-3 * want,
                "{d} {v} {a} {j}: {} against {want}",
                law.duration
            );
            let (end, ..) = law.at(law.duration * (1.0 - 1e-12));
            assert!((end - d).abs() < 1e-9, "{end} against {d}");
        }
        // The cases are what they claim: the hold and cruise phases of zero length or not.
        let hold = |d, v, a, j| DoubleS::fastest(d, v, a, j).phases[1].0;
        let cruise = |d, v, a, j| DoubleS::fastest(d, v, a, j).phases[3].0;
        assert!(hold(2.0, 1.0, 2.0, 8.0) > 0.0 && cruise(2.0, 1.0, 2.0, 8.0) > 0.0);
        assert!(hold(0.3, 1.0, 2.0, 8.0) > 0.0 && cruise(0.3, 1.0, 2.0, 8.0) == 0.0);
        assert!(hold(2.0, 0.5, 2.0, 4.0) == 0.0 && cruise(2.0, 0.5, 2.0, 4.0) > 0.0);
        assert!(hold(0.05, 1.0, 2.0, 8.0) == 0.0 && cruise(0.05, 1.0, 2.0, 8.0) == 0.0);
    }

    #[test]
    fn a_jerk_limited_move_is_the_simulated_optimum_of_its_straight_line() {
        let start = [0.1, -0.4, 0.0, 1.0, 0.2, -0.3, 0.0];
        for goal in [
            [1.3, 0.2, 0.05, -0.5, 0.2, 1.6, -2.5],
            [0.15, -0.38, 0.0, 1.0, 0.2, -0.3, 0.01],
        ] {
            let m = JointMove::fastest_jerk_limited(start, goal, &LIMITS, &JERK);
            // The line's limits per unit of s, the tightest joint's, worked out here again.
            let per = |rates: &Joints| {
                (0..7)
                    .filter(|&j| goal[j] != start[j])
                    .map(|j| rates[j] / (goal[j] - start[j]).abs())
                    .fold(f64::INFINITY, f64::min)
            };
            let want = simulated_double_s(
                1.0,
                per(&LIMITS.velocity),
                per(&LIMITS.acceleration),
                per(&JERK),
                1e-5,
            );
            assert!(
                (m.duration() - want).abs() < 1e-3 * want,
                "{} against {want}",
                m.duration()
            );
            // Never faster than the velocity and acceleration optimum without jerk.
            assert!(m.duration() > JointMove::fastest(start, goal, &LIMITS).duration());
        }
    }

    #[test]
    fn a_jerk_limited_move_keeps_every_limit_at_every_sample_by_differences() {
        let start = [0.1, -0.4, 0.0, 1.0, 0.2, -0.3, 0.0];
        let goal = [1.3, 0.2, 0.05, -0.5, 0.2, 1.6, -2.5];
        let fastest = JointMove::fastest_jerk_limited(start, goal, &LIMITS, &JERK);
        for m in [fastest.clone(), fastest.stretched(1.3 * fastest.duration())] {
            let dt = 1e-3;
            let n = (m.duration() / dt).ceil() as usize;
            let q = |t: f64| m.at(t).joints;
            let mut most = [0.0f64; 7];
            for k in 0..=n + 2 {
                let t = k as f64 * dt;
                let here = m.at(t);
                let (before, after) = (q(t - dt), q(t + dt));
                let further = q(t + 2.0 * dt);
                for j in 0..7 {
                    let (lo, hi) = (start[j].min(goal[j]), start[j].max(goal[j]));
                    assert!(here.joints[j] >= lo - 1e-12 && here.joints[j] <= hi + 1e-12);
                    assert!(here.velocities[j].abs() <= LIMITS.velocity[j] * (1.0 + 1e-9));
                    assert!(here.accelerations[j].abs() <= LIMITS.acceleration[j] * (1.0 + 1e-9));
                    let dv = (after[j] - before[j]) / (2.0 * dt);
                    let da = (after[j] - 2.0 * here.joints[j] + before[j]) / (dt * dt);
                    // The third central difference at t + dt / 2.
                    let dj = (further[j] - 3.0 * after[j] + 3.0 * here.joints[j] - before[j])
                        / (dt * dt * dt);
                    assert!(dv.abs() <= LIMITS.velocity[j] * (1.0 + 1e-9), "{t} {j}");
                    assert!(da.abs() <= LIMITS.acceleration[j] * (1.0 + 1e-6), "{t} {j}");
                    assert!(dj.abs() <= JERK[j] * (1.0 + 1e-5), "{t} {j}: {dj}");
                    assert!((dv - here.velocities[j]).abs() < 1e-4, "{t} {j}");
                    most[j] = most[j].max(dj.abs() / JERK[j]);
                }
            }
            // Somewhere a joint's jerk is at its limit (to the differences' smoothing), when
            // the move is the fastest.
            let tightest = most.iter().copied().fold(0.0, f64::max);
            if m.duration() == fastest.duration() {
                assert!(tightest > 0.99, "{most:?}");
            } else {
                assert!(tightest < 1.0 / 1.3f64.powi(3) * 1.001, "{most:?}");
            }
            // Start and stop together: every moving joint moves just after the start and
            // just before the end, and is at rest at both.
            let (early, late) = (m.at(dt), m.at(m.duration() - dt));
            for j in (0..7).filter(|&j| goal[j] != start[j]) {
                assert!(early.velocities[j].abs() > 0.0 && late.velocities[j].abs() > 0.0);
            }
            assert_eq!(m.at(0.0).velocities, [0.0; 7]);
            assert_eq!(m.at(m.duration()).velocities, [0.0; 7]);
            assert_eq!(m.at(m.duration()).accelerations, [0.0; 7]);
            assert_eq!(m.at(m.duration()).joints, goal);
        }
    }

    #[test]
    fn a_slowed_move_is_the_same_move_later() {
        let start = [0.1, -0.4, 0.0, 1.0, 0.2, -0.3, 0.0];
        let goal = [1.3, 0.2, 0.05, -0.5, 0.2, 1.6, -2.5];
        for m in [
            JointMove::fastest(start, goal, &LIMITS),
            JointMove::fastest_jerk_limited(start, goal, &LIMITS, &JERK),
        ] {
            let slow = m.slowed(1.7);
            assert!((slow.duration() - 1.7 * m.duration()).abs() < 1e-12);
            for k in 0..=50 {
                let t = m.duration() * k as f64 / 50.0;
                let (a, b) = (m.at(t), slow.at(1.7 * t));
                for j in 0..7 {
                    assert!((a.joints[j] - b.joints[j]).abs() < 1e-9, "{t} {j}");
                    assert!((a.velocities[j] - 1.7 * b.velocities[j]).abs() < 1e-9);
                    assert!((a.accelerations[j] - 1.7 * 1.7 * b.accelerations[j]).abs() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn a_move_within_tcp_limits_keeps_them_by_differences() {
        // A TCP 0.5 m out on joint 1's arm in the plane: its speed is 0.5 |dq1/dt|.
        let tcp = |q: &Joints| Vector3::new(0.5 * q[0].cos(), 0.5 * q[0].sin(), 0.0);
        let limits = CartesianLimits {
            velocity: Some(0.2),
            acceleration: Some(0.5),
        };
        let (start, goal) = ([0.0; 7], [1.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for m in [
            JointMove::fastest(start, goal, &LIMITS),
            JointMove::fastest_jerk_limited(start, goal, &LIMITS, &JERK),
        ] {
            let slow = m.clone().within_tcp_limits(tcp, &limits);
            assert!(slow.duration() > m.duration());
            let dt = 1e-3;
            let (mut speed, mut accel): (f64, f64) = (0.0, 0.0);
            for k in 0..=(slow.duration() / dt) as usize {
                let t = k as f64 * dt;
                let (a, b, c) = (
                    tcp(&slow.at(t - dt).joints),
                    tcp(&slow.at(t).joints),
                    tcp(&slow.at(t + dt).joints),
                );
                speed = speed.max((c - a).norm() / (2.0 * dt));
                accel = accel.max((c - 2.0 * b + a).norm() / (dt * dt));
            }
            assert!(
                speed <= 0.2 && accel <= 0.5 * (1.0 + 1e-3),
                "{speed} {accel}"
            );
            // One of them binds, to the slack.
            assert!(speed > 0.2 * 0.98 || accel > 0.5 * 0.95, "{speed} {accel}");
        }
        // Without TCP limits the move is unchanged.
        let m = JointMove::fastest(start, goal, &LIMITS);
        assert_eq!(
            m.clone()
                .within_tcp_limits(tcp, &CartesianLimits::default()),
            m
        );
    }
}
