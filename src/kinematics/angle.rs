//! Every angle-wrapping rule of the crate, in one place. Two conventions, each with its reason:
//!
//! - joints are reported in (-pi, pi] ([`wrap_angle`], [`half_open`]), as the API promises;
//! - arm angles and differences of angles live on the circle [-pi, pi) ([`wrap_to_circle`]), the
//!   convention of the feasible intervals, whose arcs start at -pi;
//!
//! and [`lift`] puts an angle into the turn that starts at a given angle, to compare it with an
//! arc's ends.

use std::f64::consts::PI;

/// An angle wrapped into (-pi, pi] (a joint's range); an angle already there is returned as is.
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let r = a.rem_euclid(2.0 * PI);
    if r > PI { r - 2.0 * PI } else { r }
}

/// -pi (which atan2 returns for a -0.0 numerator) as pi: an angle already in [-pi, pi] into
/// (-pi, pi], without a division.
#[inline]
pub(crate) fn half_open(a: f64) -> f64 {
    if a == -PI { PI } else { a }
}

/// An angle wrapped into [-pi, pi) (the circle of arm angles).
pub fn wrap_to_circle(a: f64) -> f64 {
    // Inputs here are mostly sums of two angles in [-pi, pi]: one step of 2 pi suffices, and is
    // exact where fmod would cost more than the rest of a root.
    let r = if (-3.0 * PI..=3.0 * PI).contains(&a) {
        if a < -PI {
            a + 2.0 * PI
        } else if a >= PI {
            a - 2.0 * PI
        } else {
            a
        }
    } else {
        (a + PI).rem_euclid(2.0 * PI) - PI
    };
    if r >= PI { -PI } else { r }
}

/// `psi` moved by a multiple of 2 pi into [lo, lo + 2 pi).
pub(crate) fn lift(psi: f64, lo: f64) -> f64 {
    lo + (psi - lo).rem_euclid(2.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_land_in_minus_pi_excluded_pi_included() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert_eq!(half_open(-PI), PI);
        assert_eq!(half_open(-3.0), -3.0);
    }

    #[test]
    fn arm_angles_land_in_minus_pi_included_pi_excluded() {
        assert_eq!(wrap_to_circle(PI), -PI);
        assert!((wrap_to_circle(3.0) - 3.0).abs() < 1e-15);
        assert!((wrap_to_circle(-4.0) - (2.0 * PI - 4.0)).abs() < 1e-15);
        assert!((wrap_to_circle(1e6) - wrap_angle(1e6)).abs() < 1e-9);
    }

    #[test]
    fn lift_lands_in_the_turn_from_lo() {
        assert!((lift(-3.0, 2.0) - (2.0 * PI - 3.0)).abs() < 1e-15);
        assert_eq!(lift(2.0, 2.0), 2.0);
    }
}
