//! The inverse-kinematics answers written as JSON by hand: byte for byte what their serde
//! derives write (the tests below hold the two equal), without serde_json's work per token
//! (every key escaped, every bracket and comma its own write), which was most of the cost of
//! writing a `/v1/ik` answer. The numbers are written by serde_json's own formatter, and the
//! rare string members (a reason, warnings) by serde_json itself. The answers' types are here
//! too, with the derives the OpenAPI document and the tests read.

use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::ser::{CompactFormatter, Formatter};
use utoipa::ToSchema;

use super::ApiError;
use super::dto::{ConfigurationDto, LimitViolationDto, ReasonDto};
use super::schemas::joints_schema;
use crate::kinematics::Joints;

/// Forward-kinematics check of a solution.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub struct ResidualDto {
    /// |fk(q).position - pose.position| (m).
    pub position: f64,
    /// Angle of fk(q).rotation^T pose.rotation (rad).
    pub orientation: f64,
}

/// One solution.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct IkSolution {
    /// Its configuration.
    pub configuration: ConfigurationDto,
    /// The arm angle it was computed at.
    pub arm_angle: f64,
    /// q1..q7 (rad), each in (-pi, pi].
    #[schema(schema_with = joints_schema)]
    pub joints: Joints,
    /// Whether every joint is within its limits.
    pub within_limits: bool,
    /// The joints outside their limits.
    pub limit_violations: Vec<LimitViolationDto>,
    /// Forward-kinematics residual.
    pub residual: ResidualDto,
    /// With a `seed`: the largest joint travel from it (rad, each joint's real difference, not
    /// wrapped: no joint passes +-pi).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<f64>,
}

/// The solutions of one query.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct IkResponse {
    /// The solutions, in configuration order +++, ++-, +-+, +--, -++, -+-, --+, ---.
    pub solutions: Vec<IkSolution>,
    /// Why `solutions` is empty.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<ReasonDto>,
    /// What was changed in the input (a projected rotation, a normalised quaternion).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warnings: Option<Vec<String>>,
}

/// The solutions of many queries.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct IkBatchResponse {
    /// One response per item, in order.
    pub results: Vec<IkResponse>,
}

/// Bytes reserved for an answer up front: one query's answer fits (eight solutions are about
/// 2.7 KB), so its buffer is not regrown.
const ANSWER_CAPACITY: usize = 4096;

/// An answer this module writes.
pub trait WriteJson {
    /// Append the answer's JSON to `out`, as `serde_json::to_writer` would.
    fn write_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()>;
}

/// As a response: the answer as `application/json`, written by [`WriteJson`].
#[derive(Debug)]
pub struct Written<T>(pub T);

impl<T: WriteJson> IntoResponse for Written<T> {
    fn into_response(self) -> Response {
        let mut body = Vec::with_capacity(ANSWER_CAPACITY);
        match self.0.write_json(&mut body) {
            Ok(()) => ([(header::CONTENT_TYPE, "application/json")], body).into_response(),
            Err(e) => ApiError::Internal(format!("serialising an answer: {e}")).into_response(),
        }
    }
}

impl WriteJson for IkResponse {
    fn write_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        self.write_with(out, &mut Numbers::new())
    }
}

impl IkResponse {
    fn write_with(&self, out: &mut Vec<u8>, numbers: &mut Numbers) -> serde_json::Result<()> {
        out.extend_from_slice(b"{\"solutions\":[");
        for (i, s) in self.solutions.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            solution(out, numbers, s)?;
        }
        out.push(b']');
        if let Some(reason) = &self.reason {
            out.extend_from_slice(b",\"reason\":");
            serde_json::to_writer(&mut *out, reason)?;
        }
        if let Some(warnings) = &self.warnings {
            out.extend_from_slice(b",\"warnings\":");
            serde_json::to_writer(&mut *out, warnings)?;
        }
        out.push(b'}');
        Ok(())
    }
}

impl WriteJson for IkBatchResponse {
    fn write_json(&self, out: &mut Vec<u8>) -> serde_json::Result<()> {
        out.extend_from_slice(b"{\"results\":[");
        let numbers = &mut Numbers::new();
        for (i, r) in self.results.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            r.write_with(out, numbers)?;
        }
        out.extend_from_slice(b"]}");
        Ok(())
    }
}

/// The members in the order `IkSolution` declares them, as its derive writes them.
fn solution(out: &mut Vec<u8>, numbers: &mut Numbers, s: &IkSolution) -> serde_json::Result<()> {
    out.extend_from_slice(b"{\"configuration\":");
    configuration(out, &s.configuration)?;
    out.extend_from_slice(b",\"arm_angle\":");
    numbers.write(out, s.arm_angle)?;
    out.extend_from_slice(b",\"joints\":[");
    for (i, &q) in s.joints.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        numbers.write(out, q)?;
    }
    out.extend_from_slice(if s.within_limits {
        b"],\"within_limits\":true,\"limit_violations\":["
    } else {
        b"],\"within_limits\":false,\"limit_violations\":["
    });
    for (i, v) in s.limit_violations.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        violation(out, numbers, v)?;
    }
    out.extend_from_slice(b"],\"residual\":{\"position\":");
    numbers.write(out, s.residual.position)?;
    out.extend_from_slice(b",\"orientation\":");
    numbers.write(out, s.residual.orientation)?;
    out.push(b'}');
    if let Some(d) = s.distance {
        out.extend_from_slice(b",\"distance\":");
        numbers.write(out, d)?;
    }
    out.push(b'}');
    Ok(())
}

fn configuration(out: &mut Vec<u8>, c: &ConfigurationDto) -> serde_json::Result<()> {
    out.extend_from_slice(b"{\"shoulder\":");
    CompactFormatter
        .write_i8(out, c.shoulder)
        .map_err(serde_json::Error::io)?;
    out.extend_from_slice(b",\"elbow\":");
    CompactFormatter
        .write_i8(out, c.elbow)
        .map_err(serde_json::Error::io)?;
    out.extend_from_slice(b",\"wrist\":");
    CompactFormatter
        .write_i8(out, c.wrist)
        .map_err(serde_json::Error::io)?;
    out.push(b'}');
    Ok(())
}

fn violation(
    out: &mut Vec<u8>,
    numbers: &mut Numbers,
    v: &LimitViolationDto,
) -> serde_json::Result<()> {
    out.extend_from_slice(b"{\"joint\":");
    CompactFormatter
        .write_u64(out, v.joint as u64)
        .map_err(serde_json::Error::io)?;
    out.extend_from_slice(b",\"value\":");
    numbers.write(out, v.value)?;
    out.extend_from_slice(b",\"lower\":");
    numbers.write(out, v.lower)?;
    out.extend_from_slice(b",\"upper\":");
    numbers.write(out, v.upper)?;
    out.push(b'}');
    Ok(())
}

/// How many magnitudes an answer's writer keeps: enough that the distinct numbers of eight
/// solutions (a dozen joint values, sixteen residuals) seldom take each other's slot.
const SLOTS: usize = 64;
/// The longest float serde_json writes (`-1.7976931348623157e308` is 23 bytes).
const FLOAT_BYTES: usize = 24;
/// A slot's bits when it holds nothing: a NaN, which is never formatted (it is `null`).
const EMPTY: u64 = u64::MAX;

/// The floats of one answer as serde_json writes them (shortest round-trip form, `null` if not
/// finite), each magnitude formatted once: an answer repeats its numbers (its solutions' arm
/// angle, and the joints the configurations of an SRS arm share up to their sign), and
/// formatting a float was most of the cost of writing one. A float is its sign and its
/// magnitude's digits, so the digits are kept by magnitude.
struct Numbers {
    bits: [u64; SLOTS],
    len: [u8; SLOTS],
    text: [[u8; FLOAT_BYTES]; SLOTS],
}

impl Numbers {
    fn new() -> Self {
        Numbers {
            bits: [EMPTY; SLOTS],
            len: [0; SLOTS],
            text: [[0; FLOAT_BYTES]; SLOTS],
        }
    }

    fn write(&mut self, out: &mut Vec<u8>, v: f64) -> serde_json::Result<()> {
        if !v.is_finite() {
            out.extend_from_slice(b"null");
            return Ok(());
        }
        if v.is_sign_negative() {
            out.push(b'-');
        }
        let bits = v.abs().to_bits();
        // Fibonacci hashing: the top bits of the product pick the slot.
        let i = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize;
        if self.bits[i] == bits {
            out.extend_from_slice(&self.text[i][..usize::from(self.len[i])]);
            return Ok(());
        }
        let start = out.len();
        CompactFormatter
            .write_f64(out, v.abs())
            .map_err(serde_json::Error::io)?;
        let digits = &out[start..];
        self.text[i][..digits.len()].copy_from_slice(digits);
        self.len[i] = digits.len() as u8;
        self.bits[i] = bits;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::ResidualDto;
    use super::*;
    use crate::api::dto::ReasonDto;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Floats of every kind serde_json tells apart: any bit pattern (subnormals, huge and tiny
    /// exponents, NaNs of any payload), the infinities, both zeros, integers, angles.
    fn float(rng: &mut ChaCha8Rng) -> f64 {
        match rng.random_range(0..8) {
            0 => f64::from_bits(rng.random()),
            1 => [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.0, -0.0][rng.random_range(0..5)],
            2 => rng.random_range(-1e6..1e6_f64).round(),
            3 => f64::from_bits(rng.random_range(0..1u64 << 52)),
            // The same magnitudes again and again, of either sign, as an SRS arm's solutions
            // share their joints.
            4 | 5 => {
                let pool = [
                    0.0,
                    0.1,
                    1.5807959934815619,
                    std::f64::consts::PI,
                    5.6e-19,
                    1e300,
                ];
                let sign = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
                sign * pool[rng.random_range(0..pool.len())]
            }
            _ => rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        }
    }

    /// Strings with what JSON escapes: quotes, backslashes, control characters, non-ASCII.
    fn text(rng: &mut ChaCha8Rng) -> String {
        let pieces = [
            "a", "\"", "\\", "\n", "\u{1}", "\u{1f}", "é", "\u{2028}", " m", "{}", "/",
        ];
        (0..rng.random_range(0..12))
            .map(|_| pieces[rng.random_range(0..pieces.len())])
            .collect()
    }

    fn solution(rng: &mut ChaCha8Rng) -> IkSolution {
        let sign = |rng: &mut ChaCha8Rng| [1, -1, 0, i8::MIN, i8::MAX][rng.random_range(0..5)];
        IkSolution {
            configuration: ConfigurationDto {
                shoulder: sign(rng),
                elbow: sign(rng),
                wrist: sign(rng),
            },
            arm_angle: float(rng),
            joints: std::array::from_fn(|_| float(rng)),
            within_limits: rng.random(),
            limit_violations: (0..rng.random_range(0..4))
                .map(|_| LimitViolationDto {
                    joint: [1, 7, usize::MAX][rng.random_range(0..3)],
                    value: float(rng),
                    lower: float(rng),
                    upper: float(rng),
                })
                .collect(),
            residual: ResidualDto {
                position: float(rng),
                orientation: float(rng),
            },
            distance: rng.random_bool(0.5).then(|| float(rng)),
        }
    }

    fn response(rng: &mut ChaCha8Rng) -> IkResponse {
        IkResponse {
            solutions: (0..rng.random_range(0..9)).map(|_| solution(rng)).collect(),
            reason: rng.random_bool(0.3).then(|| ReasonDto {
                code: text(rng),
                detail: text(rng),
            }),
            warnings: rng
                .random_bool(0.3)
                .then(|| (0..rng.random_range(0..3)).map(|_| text(rng)).collect()),
        }
    }

    fn written(answer: &impl WriteJson) -> Vec<u8> {
        let mut out = Vec::new();
        answer.write_json(&mut out).unwrap();
        out
    }

    #[test]
    fn an_answer_is_written_as_its_serde_derive_writes_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(24);
        for _ in 0..2000 {
            let r = response(&mut rng);
            let by_serde = serde_json::to_vec(&r).unwrap();
            assert_eq!(
                String::from_utf8(written(&r)).unwrap(),
                String::from_utf8(by_serde).unwrap()
            );
        }
    }

    #[test]
    fn a_batch_is_written_as_its_serde_derive_writes_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(25);
        for n in [0, 1, 2, 7] {
            let b = IkBatchResponse {
                results: (0..n).map(|_| response(&mut rng)).collect(),
            };
            assert_eq!(written(&b), serde_json::to_vec(&b).unwrap());
        }
    }
}
