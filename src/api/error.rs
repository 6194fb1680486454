//! The API's error type: every failure as an RFC 9457 `application/problem+json` body, with
//! each variant mapped to its status in one place.

use axum::extract::FromRequest;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use utoipa::ToSchema;

use crate::kinematics::KinematicsError;

/// The `Retry-After` of an overloaded answer (seconds).
pub const RETRY_AFTER_SECONDS: u32 = 1;

/// One problem with one part of the request.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FieldError {
    /// JSON pointer (RFC 6901) to the offending part of the request body, e.g. `/pose/rotation`.
    pub pointer: String,
    /// What is wrong with it.
    pub message: String,
}

/// An RFC 9457 problem document (its schema, with the extension members declared, is in
/// `schemas.rs`).
#[derive(Debug, Clone, Serialize)]
pub struct Problem {
    /// A URI naming the problem type.
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the problem type.
    pub title: String,
    /// The HTTP status.
    pub status: u16,
    /// What went wrong in this request.
    pub detail: String,
    /// The offending parts of the request, when known.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    /// Extension members (for planning failures: `code`, `waypoint`, `s`, ...).
    #[serde(flatten)]
    pub extensions: Map<String, Value>,
}

/// Everything a handler can fail with.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum ApiError {
    /// The body is not JSON, or holds a number that is not an f64 (400).
    MalformedJson(String),
    /// A document (a URDF) that cannot be read (400).
    MalformedDocument(String),
    /// Well-formed JSON that is not a valid request (422).
    Invalid(Vec<FieldError>),
    /// A valid request that cannot be carried out, with a machine-readable code (422).
    Unprocessable {
        /// The `code` member, snake_case (its problem type is the same in kebab-case).
        code: &'static str,
        /// Summary.
        title: &'static str,
        /// Detail.
        detail: String,
        /// Extension members besides `code` (`waypoint`, `s`, ...).
        extensions: Map<String, Value>,
    },
    /// No such resource (404).
    NotFound(String),
    /// The route exists but not with this method (405).
    MethodNotAllowed,
    /// Body larger than the limit (413).
    PayloadTooLarge,
    /// The request's `Accept` header allows none of the media types the answer can be in (406).
    NotAcceptable {
        /// What it allows and what is offered.
        detail: String,
        /// The media types the answer can be in (the `offered` member).
        offered: Vec<&'static str>,
    },
    /// A WebSocket endpoint asked for without an upgrade (426).
    UpgradeRequired(String),
    /// A WebSocket upgrade from an origin not allowed (403).
    Forbidden(String),
    /// The server is at its concurrency limit (503, with `Retry-After`).
    Overloaded {
        /// What is full.
        detail: String,
    },
    /// The request ran past the request timeout, in seconds (503); its work was cancelled.
    Timeout(f64),
    /// The server is shutting down and takes no new work, or cut this work at the end of its
    /// grace (503, with `Retry-After`: another replica can take it).
    ShuttingDown(String),
    /// A failure of ours (500); the detail is logged, never sent.
    Internal(String),
}

/// What a kind of problem is: its type URN's last part, its title and its status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProblemType {
    /// `urn:swivel:problem:<slug>`.
    pub slug: &'static str,
    /// The problem document's `title`.
    pub title: &'static str,
    /// The HTTP status.
    pub status: StatusCode,
}

const fn kind(slug: &'static str, title: &'static str, status: StatusCode) -> ProblemType {
    ProblemType {
        slug,
        title,
        status,
    }
}

const MALFORMED_JSON: ProblemType =
    kind("malformed-json", "Malformed JSON", StatusCode::BAD_REQUEST);
const MALFORMED_DOCUMENT: ProblemType = kind(
    "malformed-document",
    "Malformed document",
    StatusCode::BAD_REQUEST,
);
const INVALID: ProblemType = kind(
    "invalid-request",
    "Invalid request",
    StatusCode::UNPROCESSABLE_ENTITY,
);
const NOT_FOUND: ProblemType = kind("not-found", "Not found", StatusCode::NOT_FOUND);
const METHOD_NOT_ALLOWED: ProblemType = kind(
    "method-not-allowed",
    "Method not allowed",
    StatusCode::METHOD_NOT_ALLOWED,
);
const PAYLOAD_TOO_LARGE: ProblemType = kind(
    "payload-too-large",
    "Payload too large",
    StatusCode::PAYLOAD_TOO_LARGE,
);
const NOT_ACCEPTABLE: ProblemType = kind(
    "not-acceptable",
    "Not acceptable",
    StatusCode::NOT_ACCEPTABLE,
);
const UPGRADE_REQUIRED: ProblemType = kind(
    "upgrade-required",
    "WebSocket upgrade required",
    StatusCode::UPGRADE_REQUIRED,
);
const FORBIDDEN: ProblemType = kind("forbidden", "Forbidden", StatusCode::FORBIDDEN);
const OVERLOADED: ProblemType = kind(
    "overloaded",
    "Server overloaded",
    StatusCode::SERVICE_UNAVAILABLE,
);
const TIMEOUT: ProblemType = kind(
    "timeout",
    "Request timed out",
    StatusCode::SERVICE_UNAVAILABLE,
);
const SHUTTING_DOWN: ProblemType = kind(
    "shutting-down",
    "Server shutting down",
    StatusCode::SERVICE_UNAVAILABLE,
);
const INTERNAL: ProblemType = kind(
    "internal",
    "Internal server error",
    StatusCode::INTERNAL_SERVER_ERROR,
);

/// The detail of a 500 as the response carries it to the logging middleware (never to the
/// client).
#[derive(Debug, Clone)]
pub struct InternalDetail(pub String);

/// The problem type of an error response (its `type` URN), as the response carries it to the
/// request log, which names it for a 5xx.
#[derive(Debug, Clone)]
pub struct ProblemKind(pub String);

/// The `code` of a plan that can never fit the whole memory budget (422, binding).
pub const TOO_LARGE: &str = "too_large";

impl ApiError {
    /// A 422 with one field error.
    pub fn invalid(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError::Invalid(vec![FieldError {
            pointer: pointer.into(),
            message: message.into(),
        }])
    }

    /// A request whose work can never fit the server's bound on it (`bound`, e.g. the whole
    /// memory budget): 422 `too_large` with the numbers (`needed`, `limit`, in `unit`), since a
    /// retry cannot help. `detail` says what to do instead.
    pub fn too_large(bound: &str, needed: f64, limit: f64, unit: &str, detail: String) -> Self {
        let mut extensions = Map::new();
        extensions.insert("bound".into(), Value::from(bound));
        extensions.insert("needed".into(), Value::from(needed));
        extensions.insert("limit".into(), Value::from(limit));
        extensions.insert("unit".into(), Value::from(unit));
        ApiError::Unprocessable {
            code: TOO_LARGE,
            title: "Too large for this server",
            detail,
            extensions,
        }
    }

    /// The same error found in the member at `pointer`: its field errors' pointers (relative
    /// to that member) are prefixed with it, and so are those of an unprocessable request
    /// located like one (a `pointer` member, and an `errors` member of field errors).
    pub fn under(self, pointer: &str) -> Self {
        match self {
            ApiError::Invalid(errors) => ApiError::Invalid(
                errors
                    .into_iter()
                    .map(|e| FieldError {
                        pointer: format!("{pointer}{}", e.pointer),
                        message: e.message,
                    })
                    .collect(),
            ),
            ApiError::Unprocessable {
                code,
                title,
                detail,
                mut extensions,
            } => {
                let prefix = |member: Option<&mut Value>| {
                    if let Some(Value::String(p)) = member {
                        p.insert_str(0, pointer);
                    }
                };
                prefix(extensions.get_mut("pointer"));
                if let Some(Value::Array(errors)) = extensions.get_mut("errors") {
                    for e in errors {
                        prefix(e.get_mut("pointer"));
                    }
                }
                ApiError::Unprocessable {
                    code,
                    title,
                    detail,
                    extensions,
                }
            }
            other => other,
        }
    }

    /// The kind of problem of each variant (an unprocessable request's is named by its code).
    pub fn problem_type(&self) -> ProblemType {
        match self {
            ApiError::MalformedJson(_) => MALFORMED_JSON,
            ApiError::MalformedDocument(_) => MALFORMED_DOCUMENT,
            ApiError::Invalid(_) => INVALID,
            ApiError::Unprocessable { title, .. } => {
                kind("", title, StatusCode::UNPROCESSABLE_ENTITY)
            }
            ApiError::NotFound(_) => NOT_FOUND,
            ApiError::MethodNotAllowed => METHOD_NOT_ALLOWED,
            ApiError::PayloadTooLarge => PAYLOAD_TOO_LARGE,
            ApiError::NotAcceptable { .. } => NOT_ACCEPTABLE,
            ApiError::UpgradeRequired(_) => UPGRADE_REQUIRED,
            ApiError::Forbidden(_) => FORBIDDEN,
            ApiError::Overloaded { .. } => OVERLOADED,
            ApiError::Timeout(_) => TIMEOUT,
            ApiError::ShuttingDown(_) => SHUTTING_DOWN,
            ApiError::Internal(_) => INTERNAL,
        }
    }

    /// The status of each variant.
    pub fn status(&self) -> StatusCode {
        self.problem_type().status
    }

    /// What went wrong in this request, as the client is told.
    fn detail(&self) -> String {
        match self {
            ApiError::MalformedJson(d)
            | ApiError::MalformedDocument(d)
            | ApiError::NotFound(d)
            | ApiError::NotAcceptable { detail: d, .. }
            | ApiError::Forbidden(d)
            | ApiError::ShuttingDown(d)
            | ApiError::Unprocessable { detail: d, .. } => d.clone(),
            ApiError::Invalid(errors) => errors
                .iter()
                .map(|e| {
                    let at = if e.pointer.is_empty() {
                        "/"
                    } else {
                        &e.pointer
                    };
                    format!("{at}: {}", e.message)
                })
                .collect::<Vec<_>>()
                .join("; "),
            ApiError::MethodNotAllowed => "this path does not accept this method".into(),
            ApiError::PayloadTooLarge => {
                format!("request bodies are limited to {} bytes", super::BODY_LIMIT)
            }
            ApiError::UpgradeRequired(d) => format!("this endpoint speaks WebSocket only: {d}"),
            ApiError::Overloaded { detail } => {
                format!("{detail}; retry after {RETRY_AFTER_SECONDS} s")
            }
            ApiError::Timeout(seconds) => format!(
                "the request was not answered within the {seconds} s request timeout; its work was stopped"
            ),
            ApiError::Internal(_) => {
                "the server failed to answer this request; it has been logged".into()
            }
        }
    }

    /// The problem document of this error.
    pub fn problem(&self) -> Problem {
        let kind = self.problem_type();
        let (slug, errors, extensions) = match self {
            ApiError::Invalid(errors) => (kind.slug.to_string(), errors.clone(), Map::new()),
            ApiError::Unprocessable {
                code, extensions, ..
            } => {
                let mut members = Map::with_capacity(extensions.len() + 1);
                members.insert("code".into(), Value::from(*code));
                members.extend(extensions.clone());
                (code.replace('_', "-"), vec![], members)
            }
            ApiError::NotAcceptable { offered, .. } => {
                let mut members = Map::new();
                members.insert("offered".into(), Value::from(offered.clone()));
                (kind.slug.to_string(), vec![], members)
            }
            _ => (kind.slug.to_string(), vec![], Map::new()),
        };
        Problem {
            kind: format!("urn:swivel:problem:{slug}"),
            title: kind.title.to_string(),
            status: kind.status.as_u16(),
            detail: self.detail(),
            errors,
            extensions,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let problem = self.problem();
        let mut response = problem_response(self.status(), &problem);
        response.extensions_mut().insert(ProblemKind(problem.kind));
        match self {
            ApiError::Overloaded { .. } | ApiError::ShuttingDown(_) => {
                response
                    .headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from(RETRY_AFTER_SECONDS));
            }
            ApiError::Internal(detail) => {
                response.extensions_mut().insert(InternalDetail(detail));
            }
            _ => {}
        }
        response
    }
}

/// Bad kinematics input as a 422 at the member it names, relative to the object that was
/// checked (a robot description's `/link_lengths/...`, or the object itself): prefix it with
/// [`ApiError::under`].
impl From<KinematicsError> for ApiError {
    fn from(e: KinematicsError) -> Self {
        let pointer = match &e {
            KinematicsError::NonPositiveLength { name, .. } => format!("/link_lengths/{name}"),
            KinematicsError::InvertedLimits { joint, .. } => {
                format!("/joint_limits/upper/{}", joint - 1)
            }
            KinematicsError::LimitOutOfRange { joint, bound, .. } => {
                format!("/joint_limits/{bound}/{}", joint - 1)
            }
            KinematicsError::OffsetLimitsWrap { joint, .. } => {
                format!("/joint_offsets/{}", joint - 1)
            }
            _ => String::new(),
        };
        ApiError::invalid(pointer, e.to_string())
    }
}

/// A problem document as a response with the problem+json content type.
pub fn problem_response(status: StatusCode, problem: &Problem) -> Response {
    let body = serde_json::to_vec(problem).unwrap_or_else(|_| b"{}".to_vec());
    let mut response = (status, body).into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/problem+json"),
    );
    response
}

/// JSON in and out. As an extractor every rejection is problem+json: syntax errors and numbers an
/// f64 cannot hold are 400, type and shape errors 422 with a pointer to the offending member,
/// bodies over the limit 413. Content types are not policed: curl's default form type is
/// accepted as JSON.
#[derive(Debug, Clone, Copy, Default)]
pub struct ApiJson<T>(pub T);

impl<T, S> FromRequest<S> for ApiJson<T>
where
    T: DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let bytes = axum::body::Bytes::from_request(req, state)
            .await
            .map_err(|rejection| {
                if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::PayloadTooLarge
                } else {
                    ApiError::MalformedJson(rejection.body_text())
                }
            })?;
        // Every request body is an object: serde would also take a struct from a JSON array of
        // its members in order, which no schema of ours allows.
        let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
        let kind = match first {
            Some(b'[') => Some("an array"),
            Some(b'"') => Some("a string"),
            Some(b'-' | b'0'..=b'9') => Some("a number"),
            Some(b't' | b'f') => Some("a boolean"),
            Some(b'n') => Some("null"),
            _ => None,
        };
        // Only well-formed JSON is a 422; anything else stays the parser's 400.
        if let Some(kind) = kind {
            if serde_json::from_slice::<serde::de::IgnoredAny>(&bytes).is_ok() {
                return Err(ApiError::invalid(
                    "",
                    format!("the request body must be a JSON object, got {kind}"),
                ));
            }
        }
        parse_json(&bytes).map(ApiJson)
    }
}

/// Bytes reserved for a JSON answer up front: most fit, so the buffer is not regrown.
const ANSWER_CAPACITY: usize = 4096;

/// As a response: the value as `application/json`, serialised into a buffer sized once.
impl<T: Serialize> IntoResponse for ApiJson<T> {
    fn into_response(self) -> Response {
        json_response(&self.0, ANSWER_CAPACITY)
    }
}

/// `value` as an `application/json` response, serialised into a buffer of `capacity` bytes
/// (grown only if the answer is larger).
pub fn json_response(value: &impl Serialize, capacity: usize) -> Response {
    let mut body = Vec::with_capacity(capacity);
    match serde_json::to_writer(&mut body, value) {
        Ok(()) => ([(header::CONTENT_TYPE, "application/json")], body).into_response(),
        Err(e) => ApiError::Internal(format!("serialising an answer: {e}")).into_response(),
    }
}

/// Parse a JSON document into `T`, classifying failures as [`ApiJson`] does.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    // The fast path; only a failure pays for tracking the path to the offending member.
    if let Ok(value) = serde_json::from_slice(bytes) {
        return Ok(value);
    }
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|err| {
        let pointer = pointer_of(err.path());
        let inner = err.into_inner();
        match inner.classify() {
            serde_json::error::Category::Data => {
                ApiError::invalid(pointer, strip_position(&inner.to_string()))
            }
            // Well-formed JSON that a typed parse calls a syntax error: a fixed-length array
            // (joints, a position, a rotation's row) with more items than it takes, which
            // serde_json reads as trailing characters after the last one.
            _ => match too_long(bytes, &pointer) {
                Some(detail) => ApiError::invalid(pointer, detail),
                None => ApiError::MalformedJson(inner.to_string()),
            },
        }
    })?;
    de.end()
        .map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    Ok(value)
}

/// What is wrong at `pointer` of a well-formed document whose typed parse failed as a syntax
/// error: an array there of more items than its type takes.
fn too_long(bytes: &[u8], pointer: &str) -> Option<String> {
    let document: serde_json::Value = serde_json::from_slice(bytes).ok()?;
    let items = document.pointer(pointer)?.as_array()?.len();
    Some(format!(
        "invalid length {items}: more items than this array takes"
    ))
}

/// serde_path_to_error's path as a JSON pointer.
fn pointer_of(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                out.push_str(&format!("/{}", key.replace('~', "~0").replace('/', "~1")))
            }
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    out
}

/// serde_json appends " at line L column C"; the pointer says where better.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Body {
        joints: [f64; 7],
        inner: Option<Inner>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        x: f64,
    }

    #[test]
    fn an_internal_detail_goes_to_the_log_not_the_client() {
        let response = ApiError::Internal("the pool is gone".into()).into_response();
        assert_eq!(response.status(), StatusCode::INTERNAL_SERVER_ERROR);
        let detail = response
            .extensions()
            .get::<InternalDetail>()
            .map(|d| d.0.clone());
        assert_eq!(detail.as_deref(), Some("the pool is gone"));
        let problem = ApiError::Internal("the pool is gone".into()).problem();
        assert!(!problem.detail.contains("pool"));
    }

    #[test]
    fn each_variant_has_its_type_and_an_unprocessable_one_its_code() {
        let e = ApiError::Unprocessable {
            code: "band_closed",
            title: "The feasible arm-angle band closes",
            detail: "closes at s = 0.5".into(),
            extensions: Map::new(),
        };
        let p = e.problem();
        assert_eq!(
            (p.kind.as_str(), p.status, p.extensions["code"].as_str()),
            ("urn:swivel:problem:band-closed", 422, Some("band_closed"))
        );
        assert_eq!(
            ApiError::Timeout(2.0).problem().kind,
            "urn:swivel:problem:timeout"
        );
        assert_eq!(
            ApiError::MethodNotAllowed.status(),
            StatusCode::METHOD_NOT_ALLOWED
        );
        let nested = ApiError::from(KinematicsError::NonPositiveLength {
            name: "elbow_wrist",
            value: -1.0,
        })
        .under("/robot");
        let ApiError::Invalid(errors) = nested else {
            panic!("a field error")
        };
        assert_eq!(errors[0].pointer, "/robot/link_lengths/elbow_wrist");
        assert!(
            errors[0].message.contains("got -1.0"),
            "{}",
            errors[0].message
        );
    }

    #[test]
    fn a_located_unprocessable_request_moves_under_a_member() {
        let mut extensions = Map::new();
        extensions.insert("segment".into(), Value::from(3));
        extensions.insert("pointer".into(), Value::from("/segments/3/interim"));
        extensions.insert(
            "errors".into(),
            serde_json::json!([{"pointer": "/segments/3/interim", "message": "on a line"}]),
        );
        let e = ApiError::Unprocessable {
            code: "circle_undefined",
            title: "The CIRC's circle is not defined",
            detail: "segment 3: on a line".into(),
            extensions,
        };
        let p = e.under("/request").problem();
        assert_eq!(p.extensions["pointer"], "/request/segments/3/interim");
        assert_eq!(
            p.extensions["errors"][0]["pointer"],
            "/request/segments/3/interim"
        );
        assert_eq!(
            (p.extensions["segment"].as_u64(), p.detail.as_str()),
            (Some(3), "segment 3: on a line")
        );
    }

    #[test]
    fn syntax_and_overflow_are_400() {
        assert!(matches!(
            parse_json::<Body>(b"{"),
            Err(ApiError::MalformedJson(_))
        ));
        assert!(matches!(
            parse_json::<Body>(b"{\"joints\": [1e999,0,0,0,0,0,0]}"),
            Err(ApiError::MalformedJson(_))
        ));
        assert!(matches!(
            parse_json::<Body>(b"{\"joints\": [0,0,0,0,0,0,0]} x"),
            Err(ApiError::MalformedJson(_))
        ));
    }

    #[test]
    fn shape_errors_are_422_with_a_pointer() {
        let Err(ApiError::Invalid(e)) = parse_json::<Body>(b"{\"joints\": [0,0,0]}") else {
            panic!()
        };
        assert_eq!(e[0].pointer, "/joints");
        let Err(ApiError::Invalid(e)) =
            parse_json::<Body>(b"{\"joints\": [0,0,0,0,0,0,0], \"inner\": {\"y\": 1}}")
        else {
            panic!()
        };
        assert_eq!(e[0].pointer, "/inner/y");
        assert!(e[0].message.contains("unknown field"));
        let Err(ApiError::Invalid(e)) = parse_json::<Body>(b"{\"joints\": [0,0,\"a\",0,0,0,0]}")
        else {
            panic!()
        };
        assert_eq!(e[0].pointer, "/joints/2");
    }

    #[test]
    fn an_array_too_long_is_422_at_it_and_trailing_garbage_stays_400() {
        let Err(ApiError::Invalid(e)) = parse_json::<Body>(b"{\"joints\": [0,0,0,0,0,0,0,0]}")
        else {
            panic!()
        };
        assert_eq!(e[0].pointer, "/joints");
        assert!(
            e[0].message.contains("invalid length 8"),
            "{}",
            e[0].message
        );
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Rows {
            rotation: [[f64; 3]; 3],
        }
        let Err(ApiError::Invalid(e)) =
            parse_json::<Rows>(b"{\"rotation\": [[1,0,0],[0,1,0,0],[0,0,1]]}")
        else {
            panic!()
        };
        assert_eq!(e[0].pointer, "/rotation/1");
        assert!(
            e[0].message.contains("invalid length 4"),
            "{}",
            e[0].message
        );
        assert!(matches!(
            parse_json::<Body>(b"{\"joints\": [0,0,0,0,0,0,0,0}"),
            Err(ApiError::MalformedJson(_))
        ));
        assert!(matches!(
            parse_json::<Body>(b"{\"joints\": [0,0,0,0,0,0,0]} x"),
            Err(ApiError::MalformedJson(_))
        ));
    }
}
