//! Time laws s(tau): how the path parameter advances with normalised time tau = t / duration,
//! and how a line is timed (by one, or time-optimally).

/// The shape of s(tau) on [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeLaw {
    /// Constant-acceleration blends around a cruise at 1.5 times the average speed, each blend a
    /// third of the duration (like the Robotics Toolbox's `ctraj` with a trapezoidal profile).
    #[default]
    Trapezoidal,
    /// 10 tau^3 - 15 tau^4 + 6 tau^5: zero velocity and acceleration at both ends.
    Quintic,
    /// s = tau.
    Linear,
}

/// Cruise speed of the trapezoidal law in units of the average speed.
const CRUISE: f64 = 1.5;
/// Blend time of the trapezoidal law as a fraction of the duration: (CRUISE - 1) / CRUISE.
const BLEND: f64 = 1.0 / 3.0;

impl TimeLaw {
    /// s(tau) for tau in [0, 1] (clamped outside).
    pub fn s(self, tau: f64) -> f64 {
        let t = tau.clamp(0.0, 1.0);
        match self {
            TimeLaw::Linear => t,
            TimeLaw::Quintic => t * t * t * (10.0 + t * (-15.0 + 6.0 * t)),
            TimeLaw::Trapezoidal => {
                let accel = CRUISE / BLEND;
                if t <= BLEND {
                    0.5 * accel * t * t
                } else if t <= 1.0 - BLEND {
                    0.5 * accel * BLEND * BLEND + CRUISE * (t - BLEND)
                } else {
                    let r = 1.0 - t;
                    1.0 - 0.5 * accel * r * r
                }
            }
        }
    }

    /// ds/dtau at `tau` in [0, 1].
    pub fn rate(self, tau: f64) -> f64 {
        let t = tau.clamp(0.0, 1.0);
        match self {
            TimeLaw::Linear => 1.0,
            TimeLaw::Quintic => 30.0 * t * t * (1.0 + t * (-2.0 + t)),
            TimeLaw::Trapezoidal => {
                let accel = CRUISE / BLEND;
                if t <= BLEND {
                    accel * t
                } else if t <= 1.0 - BLEND {
                    CRUISE
                } else {
                    accel * (1.0 - t)
                }
            }
        }
    }

    /// d2s/dtau2 at `tau` in [0, 1] (the trapezoid's steps at tau = 1/3 and 2/3 taken from
    /// the blend side). The linear law's is 0 between its ends and unbounded at them, where
    /// it starts and stops with a velocity step: see [`TimeLaw::starts_at_rest`].
    pub fn acceleration(self, tau: f64) -> f64 {
        let t = tau.clamp(0.0, 1.0);
        match self {
            TimeLaw::Linear => 0.0,
            TimeLaw::Quintic => 60.0 * t * (1.0 + t * (-3.0 + 2.0 * t)),
            TimeLaw::Trapezoidal => {
                let accel = CRUISE / BLEND;
                if t <= BLEND {
                    accel
                } else if t < 1.0 - BLEND {
                    0.0
                } else {
                    -accel
                }
            }
        }
    }

    /// The normalised time tau in [0, 1] at which the law reaches `s` (clamped to [0, 1]): its
    /// inverse, by bisection to rounding (every law is strictly increasing inside (0, 1)).
    pub fn tau(self, s: f64) -> f64 {
        let s = s.clamp(0.0, 1.0);
        if self == TimeLaw::Linear || s == 0.0 || s == 1.0 {
            return s;
        }
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        while hi - lo > f64::EPSILON {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.s(mid) < s { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    }

    /// Whether it starts and stops at rest (ds/dtau = 0 at both ends), so that its
    /// accelerations are bounded: all but the linear law.
    pub fn starts_at_rest(self) -> bool {
        self != TimeLaw::Linear
    }
}

/// How a line is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineTiming {
    /// By a thesis time law s(t): over the request's `duration` if it gives one (its
    /// `duration_policy` saying what to do when that is too short for the limits), else over
    /// the shortest duration the joints' velocity and acceleration limits allow.
    Law(TimeLaw),
    /// Time-optimally under every limit of the request, as a sequence of one LIN
    /// ([`crate::planning::plan_robot`] plans it so), its waypoints evenly spaced in time; the
    /// request then gives no duration.
    TimeOptimal,
}

impl Default for LineTiming {
    /// Trapezoidal.
    fn default() -> Self {
        LineTiming::Law(TimeLaw::Trapezoidal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn derivative(law: TimeLaw, t: f64) -> f64 {
        let h = 1e-6;
        (law.s((t + h).min(1.0)) - law.s((t - h).max(0.0))) / ((t + h).min(1.0) - (t - h).max(0.0))
    }

    #[test]
    fn every_law_goes_from_0_to_1_monotonically() {
        for law in [TimeLaw::Trapezoidal, TimeLaw::Quintic, TimeLaw::Linear] {
            assert_eq!(law.s(0.0), 0.0);
            assert!((law.s(1.0) - 1.0).abs() < 1e-15);
            assert!((law.s(0.5) - 0.5).abs() < 1e-15, "{law:?} is symmetric");
            let mut last = 0.0;
            for i in 1..=1000 {
                let s = law.s(i as f64 / 1000.0);
                assert!(s >= last);
                last = s;
            }
        }
    }

    #[test]
    fn trapezoid_cruises_at_one_and_a_half_times_the_average() {
        let law = TimeLaw::Trapezoidal;
        assert!((derivative(law, 0.5) - 1.5).abs() < 1e-6);
        assert!((derivative(law, 0.4) - 1.5).abs() < 1e-6);
        assert!(derivative(law, 0.0) < 1e-5 && derivative(law, 1.0) < 1e-5);
        // Each blend takes a third: the acceleration phase ends at tau = 1/3, s = 1/4.
        assert!((law.s(1.0 / 3.0) - 0.25).abs() < 1e-15);
        assert!((law.s(2.0 / 3.0) - 0.75).abs() < 1e-15);
    }

    #[test]
    fn rates_and_accelerations_are_the_derivatives() {
        for law in [TimeLaw::Trapezoidal, TimeLaw::Quintic, TimeLaw::Linear] {
            for i in 1..100 {
                let t = i as f64 / 100.0;
                if (t - 1.0 / 3.0).abs() < 0.02 || (t - 2.0 / 3.0).abs() < 0.02 {
                    continue;
                }
                assert!(
                    (derivative(law, t) - law.rate(t)).abs() < 1e-6,
                    "{law:?} {t}"
                );
                let h = 1e-4;
                let second = (law.rate(t + h) - law.rate(t - h)) / (2.0 * h);
                assert!((second - law.acceleration(t)).abs() < 1e-5, "{law:?} {t}");
            }
            assert_eq!(
                law.starts_at_rest(),
                law.rate(0.0) == 0.0 && law.rate(1.0) == 0.0
            );
        }
    }

    #[test]
    fn tau_inverts_every_law() {
        for law in [TimeLaw::Trapezoidal, TimeLaw::Quintic, TimeLaw::Linear] {
            assert_eq!(law.tau(0.0), 0.0);
            assert_eq!(law.tau(1.0), 1.0);
            for k in 1..200 {
                let tau = k as f64 / 200.0;
                assert!((law.tau(law.s(tau)) - tau).abs() < 1e-7, "{law:?} {tau}");
                let s = k as f64 / 200.0;
                assert!((law.s(law.tau(s)) - s).abs() < 1e-14, "{law:?} {s}");
            }
        }
    }

    #[test]
    fn quintic_starts_and_ends_at_rest() {
        let law = TimeLaw::Quintic;
        assert!(derivative(law, 0.0) < 1e-5 && derivative(law, 1.0) < 1e-5);
        assert!((derivative(law, 0.5) - 1.875).abs() < 1e-6);
    }
}
