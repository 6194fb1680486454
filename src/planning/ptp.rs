//! Point-to-point joint moves: every joint on its own trapezoidal (or triangular) velocity
//! profile under its velocity and acceleration limits, all stretched to the slowest joint's
//! time so that they start and stop together. No move between the same two joint vectors
//! under the same limits is shorter: each joint alone needs its own minimum time. Each joint
//! moves monotonically from its start to its goal, so a move between two joint vectors within
//! box limits stays within them.

use super::topp::RateLimits;
use crate::kinematics::Joints;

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

/// A synchronised joint move from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMove {
    start: Joints,
    goal: Joints,
    duration: f64,
    axes: [Axis; 7],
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

    /// The move from `start` to `goal` over `duration` (at least the fastest's), each joint
    /// at its full acceleration and the cruise speed that ends it then.
    pub fn over(start: Joints, goal: Joints, limits: &RateLimits, duration: f64) -> Self {
        JointMove {
            start,
            goal,
            duration,
            axes: std::array::from_fn(|j| {
                Axis::over(
                    start[j],
                    goal[j] - start[j],
                    limits.acceleration[j],
                    duration,
                )
            }),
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
        for (j, axis) in self.axes.iter().enumerate() {
            (out.joints[j], out.velocities[j], out.accelerations[j]) = axis.at(t, self.duration);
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
}
