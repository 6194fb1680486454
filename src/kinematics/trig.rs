//! The trigonometric functions of the hot paths, from the `libm` crate (the Rust port of
//! musl's, within 1 ulp). Measured here 1.7x faster than glibc's for `sincos` and `atan2`,
//! which dominate forward kinematics and the closed forms.

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// atan2(y, x) in [-pi, pi].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// acos(x) for x in [-1, 1].
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// The low part of libm's atan2's two-part pi (1.2246467991473532e-16, its own bits).
const PI_LO: f64 = f64::from_bits(0x3ca1_a626_3314_5c07);

/// (atan2(y, x), atan2(-y, -x)), bit for bit what [`atan2`] gives for each, at the cost of one
/// arctangent where the two share it: libm's atan2 takes atan(|y/x|) for both (the quotient of
/// the negated pair is the same number) and only its quadrant step differs. Its special cases
/// (a zero, an infinity, a NaN, |x| = 1, or |y/x| beyond 2^+-64 in exponent, where the quadrant
/// also decides the arctangent) are left to it, twice.
#[inline]
pub fn atan2_opposed(y: f64, x: f64) -> (f64, f64) {
    let ix = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    let iy = ((y.to_bits() >> 32) as u32) & 0x7fff_ffff;
    let general = x.is_finite()
        && y.is_finite()
        && x != 0.0
        && y != 0.0
        && x.abs() != 1.0
        && ix + (64 << 20) >= iy
        && iy + (64 << 20) >= ix;
    if !general {
        return (atan2(y, x), atan2(-y, -x));
    }
    let z = libm::atan((y / x).abs());
    // libm's quadrant step for m = 2 sign(x) + sign(y).
    let quadrant = |m: u64| match m {
        0 => z,
        1 => -z,
        2 => std::f64::consts::PI - (z - PI_LO),
        _ => (z - PI_LO) - std::f64::consts::PI,
    };
    let m = (y.to_bits() >> 63) | ((x.to_bits() >> 62) & 2);
    (quadrant(m), quadrant(m ^ 3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_opposed_is_libms_atan2_of_both_bit_for_bit() {
        // Seeded random bit patterns (every exponent and sign), random angles'
        // sines and cosines (the solver's inputs), and the special values.
        let mut next = crate::kinematics::test_draws::split_mix(0x24_0001);
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            1e300,
            -1e-300,
            0.5,
            2.0f64.powi(64),
            2.0f64.powi(-64),
            -2.0f64.powi(65),
            3.0 * 2.0f64.powi(-66),
        ];
        let mut pairs: Vec<(f64, f64)> = Vec::new();
        for &a in &special {
            for &b in &special {
                pairs.push((a, b));
            }
        }
        for _ in 0..200_000 {
            pairs.push((f64::from_bits(next()), f64::from_bits(next())));
            let t = (next() >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0;
            let r = 1.0 + (next() >> 11) as f64 / (1u64 << 53) as f64;
            pairs.push((r * t.sin(), r * t.cos()));
            // Ratios near the 2^64 cut, both ways.
            let e = (next() % 140) as i32 - 70;
            pairs.push((t.sin() * 2.0f64.powi(e), t.cos()));
        }
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for (y, x) in pairs {
            let (a, b) = atan2_opposed(y, x);
            assert!(same(a, atan2(y, x)), "atan2({y:e}, {x:e})");
            assert!(same(b, atan2(-y, -x)), "atan2(-{y:e}, -{x:e})");
        }
    }
}
