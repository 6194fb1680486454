//! Content negotiation (RFC 9110 section 12.5.1): which of the shapes an endpoint answers in
//! the client's `Accept` header allows, and a 406 when it allows none of them.
//!
//! Every `/v1` endpoint answers JSON (`application/json`); the plan endpoints also answer CSV
//! (`text/csv`), the plan's columns, and their `format: joint_trajectory` asks for a ROS 2
//! JointTrajectory, which is JSON. A media type's quality is that of the most specific range that matches
//! it (`text/csv` before `text/*` before `*/*`), 0 where none does; without an `Accept`
//! header, everything is acceptable. Errors are problem documents whatever the header says
//! (section 15.5.7 allows it: a client that can read the answer can read what went wrong).

use axum::extract::Request;
use axum::http::{HeaderMap, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::plan_dto::PlanFormat;

/// The JSON media type every `/v1` endpoint answers in.
pub const JSON: &str = "application/json";
/// The media type of the plan endpoints' CSV.
pub const CSV: &str = "text/csv";

/// How much a client wants one media type: the quality of the most specific range of its
/// `Accept` header that matches it, and that range's place in the header (an earlier range
/// wins a tie).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Wanted {
    quality: f64,
    position: usize,
}

impl Wanted {
    fn acceptable(self) -> bool {
        self.quality > 0.0
    }

    /// Whether this is preferred to `other`: a higher quality, or the same and listed first.
    fn preferred_to(self, other: Wanted) -> bool {
        self.acceptable()
            && (self.quality > other.quality
                || (self.quality == other.quality && self.position < other.position))
    }
}

/// What a request's `Accept` header allows of JSON and of CSV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accepted {
    json: Wanted,
    csv: Wanted,
    /// Whether the request has an `Accept` header.
    told: bool,
}

/// The quality a range gives `media` (`type/subtype`, lowercase) and how specific its match
/// is (3 exact, 2 `type/*`, 1 `*/*`), if it matches.
fn matches(range: &str, media: &str) -> Option<u8> {
    let (kind, _) = media.split_once('/')?;
    if range == media {
        Some(3)
    } else if range.strip_suffix("/*") == Some(kind) {
        Some(2)
    } else if range == "*/*" {
        Some(1)
    } else {
        None
    }
}

impl Accepted {
    /// The `Accept` headers of a request (several are one list).
    pub fn of(headers: &HeaderMap) -> Self {
        let mut ranges = headers
            .get_all(header::ACCEPT)
            .iter()
            .map(|v| v.to_str().unwrap_or(""))
            .flat_map(|v| v.split(','))
            .filter(|r| !r.trim().is_empty())
            .peekable();
        if ranges.peek().is_none() {
            let all = Wanted {
                quality: 1.0,
                position: 0,
            };
            return Accepted {
                json: all,
                csv: all,
                told: false,
            };
        }
        // Per media type: the most specific match so far, with its quality and place.
        let mut best: [Option<(u8, Wanted)>; 2] = [None, None];
        for (position, range) in ranges.enumerate() {
            let mut parts = range.split(';');
            let media = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            // A quality that does not parse is no quality given (1); one outside [0, 1] is
            // taken at the nearer end.
            let quality = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .find_map(|q| q.trim().parse::<f64>().ok())
                .filter(|q| !q.is_nan())
                .map_or(1.0, |q| q.clamp(0.0, 1.0));
            for (slot, wanted) in best.iter_mut().zip([JSON, CSV]) {
                if let Some(specific) = matches(&media, wanted) {
                    if slot.is_none_or(|(s, _)| specific > s) {
                        *slot = Some((specific, Wanted { quality, position }));
                    }
                }
            }
        }
        let none = Wanted {
            quality: 0.0,
            position: usize::MAX,
        };
        Accepted {
            json: best[0].map_or(none, |(_, w)| w),
            csv: best[1].map_or(none, |(_, w)| w),
            told: true,
        }
    }

    /// Whether JSON is acceptable.
    pub fn json(&self) -> bool {
        self.json.acceptable()
    }

    /// Whether the client prefers CSV to JSON (a higher quality, or the same and listed
    /// first); without an `Accept` header, JSON.
    pub fn prefers_csv(&self) -> bool {
        self.told && self.csv.preferred_to(self.json)
    }

    /// The 406 of a request that accepts none of `offered`.
    fn refusal(&self, headers: &HeaderMap, offered: &[&'static str], why: &str) -> ApiError {
        let sent: Vec<&str> = headers
            .get_all(header::ACCEPT)
            .iter()
            .map(|v| v.to_str().unwrap_or("(not visible ASCII)"))
            .collect();
        ApiError::NotAcceptable {
            detail: format!(
                "the Accept header `{}` allows none of what {why}: {}",
                sent.join(", "),
                offered.join(", ")
            ),
            offered: offered.to_vec(),
        }
    }
}

/// The shape a plan is answered in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanShape {
    /// JSON, in the `format` asked for.
    Json(PlanFormat),
    /// CSV, one line per waypoint.
    Csv,
}

/// The shape of a plan's answer for a request with these headers and `format`: a
/// JointTrajectory is JSON; the plan is CSV where the client prefers it to JSON. 406 where
/// the shape asked for is not acceptable.
pub fn plan_shape(headers: &HeaderMap, format: PlanFormat) -> Result<PlanShape, ApiError> {
    let accepted = Accepted::of(headers);
    match format {
        PlanFormat::JointTrajectory if accepted.json() => Ok(PlanShape::Json(format)),
        PlanFormat::JointTrajectory => Err(accepted.refusal(
            headers,
            &[JSON],
            "`format: joint_trajectory` is answered in (the plan's CSV is `format: plan`)",
        )),
        PlanFormat::Plan if accepted.prefers_csv() => Ok(PlanShape::Csv),
        PlanFormat::Plan if accepted.json() => Ok(PlanShape::Json(format)),
        PlanFormat::Plan => Err(accepted.refusal(headers, &[JSON, CSV], "a plan is answered in")),
    }
}

/// Middleware of the endpoints that answer JSON only: a 406 before the body is read when the
/// request does not accept JSON.
pub async fn json_only(request: Request, next: Next) -> Response {
    let accepted = Accepted::of(request.headers());
    if !accepted.json() {
        return accepted
            .refusal(request.headers(), &[JSON], "this endpoint answers in")
            .into_response();
    }
    next.run(request).await
}

/// Middleware of the plan endpoints: a 406 before the body is read when the request accepts
/// neither JSON nor CSV (which of them, and whether its `format` can be CSV, the handler
/// decides with [`plan_shape`]).
pub async fn json_or_csv(request: Request, next: Next) -> Response {
    let accepted = Accepted::of(request.headers());
    if !accepted.json() && !accepted.csv.acceptable() {
        return accepted
            .refusal(request.headers(), &[JSON, CSV], "a plan is answered in")
            .into_response();
    }
    next.run(request).await
}

#[cfg(test)]
mod tests {
    use axum::http::HeaderValue;

    use super::*;

    fn headers(values: &[&str]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for v in values {
            h.append(header::ACCEPT, HeaderValue::from_str(v).unwrap());
        }
        h
    }

    fn shape(values: &[&str], format: PlanFormat) -> Option<PlanShape> {
        plan_shape(&headers(values), format).ok()
    }

    const PLAN: Option<PlanShape> = Some(PlanShape::Json(PlanFormat::Plan));
    const TRAJECTORY: Option<PlanShape> = Some(PlanShape::Json(PlanFormat::JointTrajectory));

    #[test]
    fn csv_only_where_preferred() {
        assert_eq!(shape(&[], PlanFormat::Plan), PLAN);
        assert_eq!(shape(&["text/csv"], PlanFormat::Plan), Some(PlanShape::Csv));
        assert_eq!(
            shape(
                &["text/csv; charset=utf-8, application/json;q=0.5"],
                PlanFormat::Plan
            ),
            Some(PlanShape::Csv)
        );
        assert_eq!(
            shape(&["application/json, text/csv"], PlanFormat::Plan),
            PLAN
        );
        assert_eq!(
            shape(&["application/json;q=0.1, text/csv"], PlanFormat::Plan),
            Some(PlanShape::Csv)
        );
        assert_eq!(shape(&["text/csv;q=0"], PlanFormat::Plan), None);
        assert_eq!(shape(&["text/csv;q=0, */*"], PlanFormat::Plan), PLAN);
        assert_eq!(
            shape(&["text/csv;q=0.9, */*;q=0.8"], PlanFormat::Plan),
            Some(PlanShape::Csv)
        );
        assert_eq!(shape(&["text/*"], PlanFormat::Plan), Some(PlanShape::Csv));
        assert_eq!(shape(&["*/*"], PlanFormat::Plan), PLAN);
        // Two headers are one list.
        assert_eq!(
            shape(&["application/json;q=0.2", "text/csv"], PlanFormat::Plan),
            Some(PlanShape::Csv)
        );
    }

    #[test]
    fn the_most_specific_range_sets_the_quality() {
        // JSON refused by name, though `*/*` would allow it.
        assert!(!Accepted::of(&headers(&["application/json;q=0, */*"])).json());
        assert!(!Accepted::of(&headers(&["*/*, application/*;q=0"])).json());
        assert!(Accepted::of(&headers(&["application/xml, application/*;q=0.1"])).json());
        assert!(!Accepted::of(&headers(&["application/xml"])).json());
        assert!(!Accepted::of(&headers(&["text/html"])).json());
        // Media types are case-insensitive; a quality that does not parse is 1.
        assert!(Accepted::of(&headers(&["Application/JSON"])).json());
        assert!(Accepted::of(&headers(&["application/json;q=x"])).json());
        assert!(!Accepted::of(&headers(&["application/json;q=-1"])).json());
    }

    #[test]
    fn a_joint_trajectory_is_json_and_refused_where_json_is_not_acceptable() {
        let jt = PlanFormat::JointTrajectory;
        assert_eq!(shape(&[], jt), TRAJECTORY);
        assert_eq!(shape(&["text/csv, application/json;q=0.5"], jt), TRAJECTORY);
        assert_eq!(shape(&["text/csv"], jt), None);
        assert_eq!(shape(&["application/xml"], PlanFormat::Plan), None);
        let refused = plan_shape(&headers(&["text/csv"]), jt).unwrap_err();
        let detail = refused.problem().detail;
        assert!(
            detail.contains("`text/csv`") && detail.contains(JSON),
            "{detail}"
        );
        assert_eq!(refused.status().as_u16(), 406);
    }
}
