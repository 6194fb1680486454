//! Time laws s(tau): how the path parameter advances with normalised time tau = t / duration.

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
    fn quintic_starts_and_ends_at_rest() {
        let law = TimeLaw::Quintic;
        assert!(derivative(law, 0.0) < 1e-5 && derivative(law, 1.0) < 1e-5);
        assert!((derivative(law, 0.5) - 1.875).abs() < 1e-6);
    }
}
