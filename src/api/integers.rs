//! Integer request fields as JSON Schema counts integers: `3` and `3.0` are the same integer
//! (a generated client, or JavaScript, may well send the latter). serde alone refuses `3.0`.
//!
//! Use with `#[serde(deserialize_with = "integers::exact")]`, or for an optional field
//! `#[serde(default, deserialize_with = "integers::optional")]`.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserialize, Deserializer, Unexpected, Visitor};

/// An integer of type `T`, written with or without a zero fraction.
struct Integer<T>(T);

struct IntegerVisitor<T>(PhantomData<T>);

/// 2^63: every float below it in magnitude with no fraction fits an i64 or a u64.
const TWO_63: f64 = 9_223_372_036_854_775_808.0;

/// An integer type with its range, as a client reads it (not a Rust type's name).
pub trait Whole: TryFrom<u64> + TryFrom<i64> {
    /// The smallest value.
    const LOWEST: i128;
    /// The largest value.
    const HIGHEST: i128;
}

macro_rules! whole {
    ($($t:ty),*) => {$(
        impl Whole for $t {
            const LOWEST: i128 = <$t>::MIN as i128;
            const HIGHEST: i128 = <$t>::MAX as i128;
        }
    )*};
}
whole!(i8, u8, i16, u16, i32, u32, i64, u64, usize);

/// A number as the client wrote it, about: 1e300 as `1e300`, not as its 301 digits.
fn number(v: f64) -> String {
    format!("the number {v:?}")
}

impl<T: Whole> Visitor<'_> for IntegerVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an integer from {} to {}", T::LOWEST, T::HIGHEST)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<T, E> {
        T::try_from(v).map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<T, E> {
        T::try_from(v).map_err(|_| E::invalid_value(Unexpected::Signed(v), &self))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<T, E> {
        if v.fract() != 0.0 || !v.is_finite() {
            return Err(E::invalid_type(Unexpected::Other(&number(v)), &self));
        }
        if (0.0..2.0 * TWO_63).contains(&v) {
            self.visit_u64(v as u64)
        } else if (-TWO_63..0.0).contains(&v) {
            self.visit_i64(v as i64)
        } else {
            Err(E::invalid_value(Unexpected::Other(&number(v)), &self))
        }
    }
}

impl<'de, T: Whole> Deserialize<'de> for Integer<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(IntegerVisitor(PhantomData)).map(Integer)
    }
}

/// A required integer field.
pub fn exact<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Whole,
{
    Integer::deserialize(d).map(|i| i.0)
}

/// An optional integer field (`null` or absent: `None`).
pub fn optional<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Whole,
{
    Option::<Integer<T>>::deserialize(d).map(|o| o.map(|i| i.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    struct Body {
        #[serde(deserialize_with = "exact")]
        small: i8,
        #[serde(default, deserialize_with = "optional")]
        count: Option<usize>,
    }

    fn parse(s: &str) -> Result<Body, String> {
        serde_json::from_str(s).map_err(|e| e.to_string())
    }

    #[test]
    fn integers_with_and_without_a_zero_fraction() {
        assert_eq!(
            parse(r#"{"small": -1.0, "count": 423.0}"#),
            Ok(Body {
                small: -1,
                count: Some(423)
            })
        );
        assert_eq!(
            parse(r#"{"small": 1}"#),
            Ok(Body {
                small: 1,
                count: None
            })
        );
        assert_eq!(parse(r#"{"small": 1, "count": null}"#).unwrap().count, None);
        for bad in [
            r#"{"small": 0.5}"#,
            r#"{"small": 200}"#,
            r#"{"small": -200.0}"#,
            r#"{"small": 1, "count": -1}"#,
            r#"{"small": 1, "count": 1e300}"#,
            r#"{"small": "1"}"#,
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn refusals_speak_the_clients_terms() {
        let e = parse(r#"{"small": 1, "count": -1}"#).unwrap_err();
        assert!(
            e.starts_with(
                "invalid value: integer `-1`, expected an integer from 0 to 18446744073709551615"
            ),
            "{e}"
        );
        let e = parse(r#"{"small": 1, "count": 1e300}"#).unwrap_err();
        assert!(e.contains("the number 1e300,"), "{e}");
        assert!(!e.contains("usize"), "{e}");
        let e = parse(r#"{"small": 0.5}"#).unwrap_err();
        assert!(
            e.contains("the number 0.5, expected an integer from -128 to 127"),
            "{e}"
        );
    }
}
