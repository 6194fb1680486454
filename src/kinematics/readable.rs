//! Numbers in messages as a person reads them: `Display` of an `f64` writes every digit
//! (f64::MAX is 309 of them) and a fixed `{:.6}` turns a small negative value into
//! "-0.000000", which reads as a sign error; [`Readable`] writes neither.

use std::fmt;

/// Above this magnitude a number is written with an exponent.
const LARGE: f64 = 1e6;
/// Below this magnitude (and above zero) a number is written with an exponent: six decimals
/// would show no significant digit of it.
const SMALL: f64 = 1e-4;

/// An `f64` for a message: up to six decimals with trailing zeros dropped (0.05, 2.094395),
/// four significant digits with an exponent where that shows nothing or too much (-4.000e-9,
/// 1.798e308), and NaN or inf as they are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readable(pub f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() {
            return write!(f, "{x:?}");
        }
        if x == 0.0 {
            return write!(f, "0");
        }
        if x.abs() >= LARGE || x.abs() < SMALL {
            return write!(f, "{x:.3e}");
        }
        let fixed = format!("{x:.6}");
        let trimmed = fixed.trim_end_matches('0').trim_end_matches('.');
        write!(f, "{trimmed}")
    }
}

#[cfg(test)]
mod tests {
    use super::Readable;

    #[test]
    fn numbers_read_as_written_by_hand() {
        let r = |x: f64| Readable(x).to_string();
        assert_eq!(r(0.05), "0.05");
        assert_eq!(r(2.0943951), "2.094395");
        assert_eq!(r(-4e-9), "-4.000e-9");
        assert_eq!(r(f64::MAX), "1.798e308");
        assert_eq!(r(0.0), "0");
        assert_eq!(r(-0.0), "0");
        assert_eq!(r(12.0), "12");
        assert_eq!(r(f64::NAN), "NaN");
    }
}
