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

/// An RFC 9457 problem document.
#[derive(Debug, Clone, Serialize, ToSchema)]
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
    #[schema(value_type = Object)]
    pub extensions: Map<String, Value>,
}

/// Everything a handler can fail with.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum ApiError {
    /// The body is not JSON, or holds a number that is not an f64 (400).
    MalformedJson(String),
    /// Well-formed JSON that is not a valid request (422).
    Invalid(Vec<FieldError>),
    /// A valid request that cannot be carried out, with a machine-readable code (422).
    Unprocessable {
        /// Summary.
        title: String,
        /// Detail.
        detail: String,
        /// Extension members (`code`, ...).
        extensions: Map<String, Value>,
    },
    /// No such resource (404).
    NotFound(String),
    /// The route exists but not with this method (405).
    MethodNotAllowed,
    /// Body larger than the limit (413).
    PayloadTooLarge,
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
    /// A failure of ours (500); the detail is logged, never sent.
    Internal(String),
}

impl ApiError {
    /// A 422 with one field error.
    pub fn invalid(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError::Invalid(vec![FieldError {
            pointer: pointer.into(),
            message: message.into(),
        }])
    }

    /// The status of each variant.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::MalformedJson(_) => StatusCode::BAD_REQUEST,
            ApiError::Invalid(_) | ApiError::Unprocessable { .. } => {
                StatusCode::UNPROCESSABLE_ENTITY
            }
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::PayloadTooLarge => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::UpgradeRequired(_) => StatusCode::UPGRADE_REQUIRED,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::Overloaded { .. } | ApiError::Timeout(_) => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The problem document of this error.
    pub fn problem(&self) -> Problem {
        let status = self.status().as_u16();
        let (slug, title, detail, errors, extensions) = match self {
            ApiError::MalformedJson(d) => (
                "malformed-json",
                "Malformed JSON",
                d.clone(),
                vec![],
                Map::new(),
            ),
            ApiError::Invalid(errors) => {
                let detail = errors
                    .iter()
                    .map(|e| {
                        format!(
                            "{}: {}",
                            if e.pointer.is_empty() {
                                "/"
                            } else {
                                &e.pointer
                            },
                            e.message
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ");
                (
                    "invalid-request",
                    "Invalid request",
                    detail,
                    errors.clone(),
                    Map::new(),
                )
            }
            ApiError::Unprocessable {
                title,
                detail,
                extensions,
            } => {
                let slug = extensions
                    .get("code")
                    .and_then(Value::as_str)
                    .unwrap_or("unprocessable");
                return Problem {
                    kind: format!("urn:swivel:problem:{}", slug.replace('_', "-")),
                    title: title.clone(),
                    status,
                    detail: detail.clone(),
                    errors: vec![],
                    extensions: extensions.clone(),
                };
            }
            ApiError::NotFound(d) => ("not-found", "Not found", d.clone(), vec![], Map::new()),
            ApiError::MethodNotAllowed => (
                "method-not-allowed",
                "Method not allowed",
                "this path does not accept this method".to_string(),
                vec![],
                Map::new(),
            ),
            ApiError::PayloadTooLarge => (
                "payload-too-large",
                "Payload too large",
                format!("request bodies are limited to {} bytes", super::BODY_LIMIT),
                vec![],
                Map::new(),
            ),
            ApiError::UpgradeRequired(d) => (
                "upgrade-required",
                "WebSocket upgrade required",
                format!("this endpoint speaks WebSocket only: {d}"),
                vec![],
                Map::new(),
            ),
            ApiError::Forbidden(d) => ("forbidden", "Forbidden", d.clone(), vec![], Map::new()),
            ApiError::Overloaded { detail } => (
                "overloaded",
                "Server overloaded",
                format!("{detail}; retry after {RETRY_AFTER_SECONDS} s"),
                vec![],
                Map::new(),
            ),
            ApiError::Timeout(seconds) => (
                "timeout",
                "Request timed out",
                format!(
                    "the request was not answered within the {seconds} s request timeout; its work was stopped"
                ),
                vec![],
                Map::new(),
            ),
            ApiError::Internal(_) => (
                "internal",
                "Internal server error",
                "the server failed to answer this request; it has been logged".to_string(),
                vec![],
                Map::new(),
            ),
        };
        Problem {
            kind: format!("urn:swivel:problem:{slug}"),
            title: title.to_string(),
            status,
            detail,
            errors,
            extensions,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal(detail) = &self {
            tracing::error!(%detail, "internal error");
        }
        let mut response = problem_response(self.status(), &self.problem());
        if let ApiError::Overloaded { .. } = self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(RETRY_AFTER_SECONDS));
        }
        response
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
            _ => ApiError::MalformedJson(inner.to_string()),
        }
    })?;
    de.end()
        .map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    Ok(value)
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
}
