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
