//! The stream's messages: what a client sends and what the server answers, each an internally
//! tagged enum (`"type"` names the variant), with their OpenAPI schemas.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder, Ref, Schema, Type};
use utoipa::{PartialSchema, ToSchema};

use super::super::dto::ConfigurationDto;
use super::super::error::{ApiError, Problem, parse_json};
use super::super::plan_dto::{SegmentSummaryDto, SequenceSummaryDto, WaypointDto};
use super::super::sequence::SequenceRequestDto;
use super::super::trajectories::LineRequestDto;

/// How fast waypoints are sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Pace {
    /// As fast as the client reads (default).
    #[default]
    Immediate,
    /// Each waypoint at its time t after `started`.
    Realtime,
}

/// The REST endpoint whose body a plan's `request` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Endpoint {
    /// `POST /v1/trajectories/line` (default).
    #[default]
    Line,
    /// `POST /v1/trajectories/sequence`.
    Sequence,
}

/// Any message a client sends (JSON text). It is read by [`ClientMessage::parse`]: how a
/// plan's `request` is read depends on its `endpoint`.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientMessage {
    /// `plan`: plan a line or a sequence.
    Plan(Box<PlanMessage>),
    /// `cancel`: cancel a plan.
    Cancel(CancelMessage),
}

/// The `type` of a [`ClientMessage::Plan`], as serde's `rename_all` spells it.
const PLAN: &str = "plan";
/// The `type` of a [`ClientMessage::Cancel`].
const CANCEL: &str = "cancel";

/// Client `plan`: plan a line or a sequence. (`type` is [`ClientMessage`]'s tag.)
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanMessage {
    /// Any string; every answer about this plan carries it. Unique among the socket's plans
    /// still queued, planning or streaming.
    pub id: String,
    /// `line` (default) or `sequence`: the endpoint whose body `request` is. The waypoint
    /// messages of a sequence carry their `segment`, and its `done` the `segments`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub endpoint: Option<Endpoint>,
    /// The body of the endpoint: as `endpoint` says ([`ClientMessage::parse`] reads it so).
    #[schema(schema_with = plan_request_schema)]
    pub request: PlanRequest,
    /// `immediate` (default) or `realtime`.
    pub pace: Option<Pace>,
}

/// A plan's request: the body of `POST /v1/trajectories/line` or of
/// `POST /v1/trajectories/sequence`.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum PlanRequest {
    /// A line's.
    Line(Box<LineRequestDto>),
    /// A sequence's.
    Sequence(Box<SequenceRequestDto>),
}

impl From<LineRequestDto> for PlanRequest {
    fn from(request: LineRequestDto) -> Self {
        PlanRequest::Line(Box::new(request))
    }
}

impl From<SequenceRequestDto> for PlanRequest {
    fn from(request: SequenceRequestDto) -> Self {
        PlanRequest::Sequence(Box::new(request))
    }
}

/// The schema of a plan's `request`: either body (each denies members of the other).
fn plan_request_schema() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(Ref::from_schema_name(LineRequestDto::name()))
        .item(Ref::from_schema_name(SequenceRequestDto::name()))
        .description(Some(
            "The body of `POST /v1/trajectories/line` with `endpoint` `line` (or none), of \
             `POST /v1/trajectories/sequence` with `endpoint` `sequence`.",
        ))
        .into()
}

/// Client `cancel`: cancel a plan (queued, being planned or streaming).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CancelMessage {
    /// The plan's id.
    pub id: String,
}

/// A client message as read when a plan's request is an `R`: [`ClientMessage`] on the wire.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum Wire<R> {
    Plan(Box<PlanWire<R>>),
    Cancel(CancelMessage),
}

/// A [`PlanMessage`] on the wire, its request an `R`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanWire<R> {
    id: String,
    endpoint: Option<Endpoint>,
    request: R,
    pace: Option<Pace>,
}

impl<R: Into<PlanRequest>> From<Wire<R>> for ClientMessage {
    fn from(wire: Wire<R>) -> Self {
        match wire {
            Wire::Plan(plan) => {
                let PlanWire {
                    id,
                    endpoint,
                    request,
                    pace,
                } = *plan;
                ClientMessage::Plan(Box::new(PlanMessage {
                    id,
                    endpoint,
                    request: request.into(),
                    pace,
                }))
            }
            Wire::Cancel(cancel) => ClientMessage::Cancel(cancel),
        }
    }
}

/// A client message the server does not take: the problem, and the plan id it named, if any.
#[derive(Debug, Clone)]
pub struct Refusal {
    /// The message's `id`, when it was a `plan` or `cancel` with a string `id`.
    pub id: Option<String>,
    /// What is wrong with it.
    pub error: ApiError,
}

impl ClientMessage {
    /// Parse one message. A message that is taken is parsed once (after a look at its
    /// `endpoint`, which says what its request is); one that is refused is looked at again, to
    /// say which member is wrong: serde loses the path into an internally tagged enum's
    /// fields, so the JSON pointer comes from parsing its variant's members alone.
    pub fn parse(raw: &str) -> Result<Self, Refusal> {
        // serde would also take an internally tagged enum from a JSON array whose first element
        // is the tag; a message is an object.
        let object = raw.trim_start().starts_with('{');
        let parsed = if !object {
            Err(needs_type())
        } else if named_endpoint(raw) == Some(Endpoint::Sequence) {
            parse_json::<Wire<SequenceRequestDto>>(raw.as_bytes()).map(ClientMessage::from)
        } else {
            parse_json::<Wire<LineRequestDto>>(raw.as_bytes()).map(ClientMessage::from)
        };
        parsed.map_err(|tagged| refusal(raw, tagged))
    }
}

/// The endpoint `raw` names, if it is an object that names a known one.
fn named_endpoint(raw: &str) -> Option<Endpoint> {
    #[derive(Deserialize)]
    struct Named {
        endpoint: Option<Endpoint>,
    }
    serde_json::from_str::<Named>(raw).ok()?.endpoint
}

fn needs_type() -> ApiError {
    ApiError::invalid("/type", "a message needs a `type`: plan or cancel")
}

/// Why `raw` was refused; `tagged` is the error of parsing it as a [`ClientMessage`], the
/// answer when a variant's members alone parse (a key given twice, which a JSON value keeps
/// once).
fn refusal(raw: &str, tagged: ApiError) -> Refusal {
    let value: Value = match parse_json(raw.as_bytes()) {
        Ok(value) => value,
        Err(error) => return Refusal { id: None, error },
    };
    let id = value.get("id").and_then(Value::as_str).map(str::to_owned);
    let members = match value.get("type").and_then(Value::as_str) {
        Some(PLAN) => {
            let endpoint = value.get("endpoint").map(Option::<Endpoint>::deserialize);
            match endpoint {
                None | Some(Ok(None | Some(Endpoint::Line))) => {
                    members_error::<PlanWire<LineRequestDto>>(value)
                }
                Some(Ok(Some(Endpoint::Sequence))) => {
                    members_error::<PlanWire<SequenceRequestDto>>(value)
                }
                // Said first, whatever else is wrong: the request's errors would be those of
                // a guess.
                Some(Err(_)) => {
                    let error = ApiError::invalid(
                        "/endpoint",
                        format!(
                            "unknown endpoint {}; expected line or sequence",
                            value["endpoint"]
                        ),
                    );
                    return Refusal { id, error };
                }
            }
        }
        Some(CANCEL) => members_error::<CancelMessage>(value),
        Some(other) => {
            let error = ApiError::invalid(
                "/type",
                format!("unknown message type {other:?}; expected plan or cancel"),
            );
            return Refusal { id: None, error };
        }
        None => {
            return Refusal {
                id: None,
                error: needs_type(),
            };
        }
    };
    Refusal {
        id,
        error: members.unwrap_or(tagged),
    }
}

/// The error of parsing a message's members, without its `type`, as `T`, if they do not parse.
fn members_error<T: DeserializeOwned>(mut value: Value) -> Option<ApiError> {
    if let Some(members) = value.as_object_mut() {
        members.remove("type");
    }
    let bytes = serde_json::to_vec(&value).ok()?;
    parse_json::<T>(&bytes).err()
}

/// `schema` (an object's) with a required `type` member whose one value is `tag`: the shape of
/// an internally tagged variant. utoipa derives it as `allOf` of the members' schema and the
/// tag's, which cannot both hold when the members deny unknown fields (as the server does).
fn tagged(tag: &str, schema: RefOr<Schema>) -> RefOr<Schema> {
    let mut schema = schema;
    if let RefOr::T(Schema::Object(object)) = &mut schema {
        let kind = ObjectBuilder::new()
            .schema_type(Type::String)
            .enum_values(Some([tag]))
            .description(Some(format!("`{tag}`.")));
        object.properties.insert("type".into(), kind.into());
        object.required.insert(0, "type".into());
    }
    schema
}

impl PartialSchema for ClientMessage {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(tagged(PLAN, PlanMessage::schema()))
            .item(tagged(CANCEL, CancelMessage::schema()))
            .description(Some(
                "Any message a client sends (JSON text), by its `type`.",
            ))
            .into()
    }
}

impl ToSchema for ClientMessage {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        PlanMessage::schemas(schemas);
        CancelMessage::schemas(schemas);
    }
}

/// Any message the server sends (JSON text).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// The plan exists and streaming begins.
    Started {
        /// The plan's id.
        id: String,
        /// Its configuration (a sequence's: at its end).
        configuration: ConfigurationDto,
        /// Its duration (s).
        duration: f64,
        /// How many waypoint messages follow.
        waypoints: usize,
        /// The robot's joint names, in the order of every joint vector.
        joint_names: [String; 7],
        /// How far along the line (s) the plan goes: 1.0, or less for a partial plan
        /// (`allow_partial`); a sequence's `fraction`, as REST's.
        fraction: f64,
        /// Why a partial plan stops short (the problem the whole line, or sequence, fails
        /// with; a sequence's pointers into `/request`).
        #[serde(skip_serializing_if = "Option::is_none")]
        failure: Option<Problem>,
    },
    /// One waypoint (the members of a REST waypoint, with `type` and `id`): a line's, or a
    /// sequence's with its `segment`.
    Waypoint {
        /// The plan's id.
        id: String,
        /// The waypoint.
        #[serde(flatten)]
        waypoint: WaypointDto,
        /// A sequence's only: the index of the segment it belongs to, as in REST's waypoint.
        #[serde(skip_serializing_if = "Option::is_none")]
        segment: Option<usize>,
    },
    /// Every waypoint was sent.
    Done {
        /// The plan's id.
        id: String,
        /// Figures of merit, as REST's `summary` (a sequence's has `max_joint_jerk` under a
        /// jerk limit).
        summary: SequenceSummaryDto,
        /// What was changed.
        #[serde(skip_serializing_if = "Option::is_none")]
        warnings: Option<Vec<String>>,
        /// How far along the line the plan went (as in `started`).
        fraction: f64,
        /// Why a partial plan stopped short (as in `started`).
        #[serde(skip_serializing_if = "Option::is_none")]
        failure: Option<Problem>,
        /// A sequence's only: each segment, as REST's `segments`.
        #[serde(skip_serializing_if = "Option::is_none")]
        segments: Option<Vec<SegmentSummaryDto>>,
    },
    /// A plan failed (nothing more comes for it), or a message was refused (`id` null).
    Error {
        /// The failed plan's id; null when a message was refused (not understood, or a `plan`
        /// with the id of one still open).
        id: Option<String>,
        /// The problem document, as REST would answer.
        problem: Problem,
    },
    /// A plan was cancelled; nothing more comes for it.
    Cancelled {
        /// The plan's id.
        id: String,
    },
}

impl ServerMessage {
    /// The answer to a refused message.
    pub fn refused(refusal: Refusal) -> Self {
        ServerMessage::error(refusal.id, &refusal.error)
    }

    /// An `error` about plan `id` (None: about no plan). A failure of ours is logged here with
    /// its detail, as the HTTP middleware logs a 500: the client is not told the detail.
    pub fn error(id: Option<String>, e: &ApiError) -> Self {
        if let ApiError::Internal(detail) = e {
            tracing::error!(id = id.as_deref().unwrap_or("-"), %detail, "internal error in a stream");
        }
        ServerMessage::Error {
            id,
            problem: e.problem(),
        }
    }

    /// The message as JSON text.
    pub fn to_json(&self) -> String {
        // Nothing in a server message fails to serialise (serde_json writes a non-finite
        // number as null); an empty object is what a client would see if it ever did.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn x_line() -> Value {
        let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": i},
               "goal": {"position": [-0.2, -0.6, 0.3], "rotation": i}, "waypoints": 3})
    }

    fn refusal_of(message: Value) -> Refusal {
        ClientMessage::parse(&message.to_string()).expect_err("refused")
    }

    fn pointer(refusal: &Refusal) -> String {
        refusal.error.problem().errors[0].pointer.clone()
    }

    #[test]
    fn messages_parse_by_their_type() {
        let plan = json!({"type": "plan", "id": "a", "request": x_line(), "pace": "realtime"});
        let Ok(ClientMessage::Plan(p)) = ClientMessage::parse(&plan.to_string()) else {
            panic!("a plan")
        };
        assert_eq!((p.id.as_str(), p.pace), ("a", Some(Pace::Realtime)));
        let cancel = ClientMessage::parse(r#"{"id": "a", "type": "cancel"}"#);
        assert!(matches!(cancel, Ok(ClientMessage::Cancel(c)) if c.id == "a"));
    }

    #[test]
    fn the_schema_tags_are_the_ones_serde_writes() {
        let plan = ClientMessage::Plan(Box::new(PlanMessage {
            id: "a".into(),
            endpoint: None,
            request: PlanRequest::Line(Box::new(serde_json::from_value(x_line()).unwrap())),
            pace: None,
        }));
        let cancel = ClientMessage::Cancel(CancelMessage { id: "a".into() });
        let schema = serde_json::to_value(ClientMessage::schema()).unwrap();
        for (i, message) in [plan, cancel].iter().enumerate() {
            let written = serde_json::to_value(message).unwrap();
            let variant = &schema["oneOf"][i];
            assert_eq!(
                variant["properties"]["type"]["enum"],
                json!([written["type"]])
            );
            assert_eq!(variant["required"][0], "type");
            assert_eq!(variant["additionalProperties"], false);
        }
    }

    #[test]
    fn a_refused_plan_names_its_id_and_the_member_at_fault() {
        let mut bad = json!({"type": "plan", "id": "s", "request": x_line()});
        bad["request"]["start"] = json!(1);
        let r = refusal_of(bad);
        assert_eq!(r.id.as_deref(), Some("s"));
        assert_eq!(pointer(&r), "/request/start");
        let r = refusal_of(json!({"type": "plan", "id": "p", "request": x_line(), "pace": "slow"}));
        assert_eq!(
            (r.id.as_deref(), pointer(&r).as_str()),
            (Some("p"), "/pace")
        );
        let r = refusal_of(json!({"type": "plan", "id": "u", "request": x_line(), "extra": 1}));
        assert_eq!(
            (r.id.as_deref(), pointer(&r).as_str()),
            (Some("u"), "/extra")
        );
        let r = refusal_of(json!({"type": "cancel", "id": 5}));
        assert_eq!((r.id.as_deref(), pointer(&r).as_str()), (None, "/id"));
        assert_eq!(r.error.status(), 422);
    }

    fn x_sequence() -> Value {
        let i = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        json!({"start": {"position": [0.2, -0.6, 0.3], "rotation": i},
               "segments": [{"type": "lin", "goal": {"position": [-0.2, -0.6, 0.3], "rotation": i}}],
               "limits": {"joint_velocity": ([1.0; 7]), "joint_acceleration": ([2.0; 7])}})
    }

    #[test]
    fn the_endpoint_says_what_the_request_is() {
        let parsed = |message: Value| match ClientMessage::parse(&message.to_string()) {
            Ok(ClientMessage::Plan(p)) => p,
            other => panic!("a plan, not {other:?}"),
        };
        let p = parsed(
            json!({"type": "plan", "id": "s", "request": x_sequence(), "endpoint": "sequence"}),
        );
        assert!(matches!(
            (p.endpoint, &p.request),
            (Some(Endpoint::Sequence), PlanRequest::Sequence(_))
        ));
        for endpoint in [json!("line"), Value::Null] {
            let p = parsed(
                json!({"type": "plan", "id": "l", "endpoint": endpoint, "request": x_line()}),
            );
            assert!(matches!(p.request, PlanRequest::Line(_)), "{endpoint}");
        }
        // Each body is refused as the other endpoint's, at a member the other lacks.
        let r = refusal_of(json!({"type": "plan", "id": "l", "request": x_sequence()}));
        assert_eq!(r.id.as_deref(), Some("l"));
        assert!(
            ["/request/limits", "/request/segments"].contains(&pointer(&r).as_str()),
            "{}",
            pointer(&r)
        );
        let r = refusal_of(
            json!({"type": "plan", "id": "s", "endpoint": "sequence", "request": x_line()}),
        );
        assert_eq!(r.id.as_deref(), Some("s"));
        assert!(
            ["/request/goal", "/request/waypoints"].contains(&pointer(&r).as_str()),
            "{}",
            pointer(&r)
        );
    }

    #[test]
    fn an_unknown_endpoint_is_refused_before_the_request_is_read() {
        for endpoint in [json!("arc"), json!(3), json!({"line": true})] {
            // The request is neither endpoint's: the endpoint is what is wrong first.
            let r = refusal_of(
                json!({"type": "plan", "id": "e", "request": {"x": 1}, "endpoint": endpoint}),
            );
            assert_eq!(
                (r.id.as_deref(), pointer(&r).as_str()),
                (Some("e"), "/endpoint"),
                "{endpoint}"
            );
            assert!(r.error.problem().detail.contains(&endpoint.to_string()));
        }
        let r = refusal_of(json!({"type": "cancel", "id": "c", "endpoint": "sequence"}));
        assert_eq!(pointer(&r), "/endpoint");
    }

    #[test]
    fn a_sequence_request_is_refused_where_rest_refuses_it() {
        let mut bad = x_sequence();
        bad["segments"][0]["type"] = json!("spline");
        let rest = parse_json::<SequenceRequestDto>(bad.to_string().as_bytes())
            .expect_err("REST refuses it")
            .problem();
        let r =
            refusal_of(json!({"type": "plan", "id": "s", "endpoint": "sequence", "request": bad}));
        let stream = r.error.problem();
        assert_eq!(stream.errors.len(), 1);
        assert_eq!(
            stream.errors[0].pointer,
            format!("/request{}", rest.errors[0].pointer)
        );
        assert_eq!(stream.errors[0].message, rest.errors[0].message);
    }

    #[test]
    fn a_message_without_a_known_type_is_refused_without_an_id() {
        for raw in [
            r#"{"type": "dance", "id": "x"}"#,
            r#"{"id": "x"}"#,
            r#"{"type": 3, "id": "x"}"#,
            // serde would read these as a cancel of "x": the tag, then the members in order.
            r#"["cancel", "x"]"#,
            r#"  ["cancel", "x"]"#,
        ] {
            let r = ClientMessage::parse(raw).expect_err(raw);
            assert_eq!(
                (r.id.as_deref(), pointer(&r).as_str()),
                (None, "/type"),
                "{raw}"
            );
        }
        let r = ClientMessage::parse("{not json").expect_err("malformed");
        assert_eq!((r.id, r.error.status().as_u16()), (None, 400));
    }

    #[test]
    fn a_key_given_twice_is_refused() {
        let r = ClientMessage::parse(r#"{"type": "cancel", "id": "a", "id": "b"}"#)
            .expect_err("a duplicate key");
        assert!(r.error.problem().detail.contains("duplicate field `id`"));
    }

    #[test]
    fn server_messages_are_written_as_the_protocol_says() {
        let cancelled = ServerMessage::Cancelled { id: "a".into() };
        assert_eq!(cancelled.to_json(), r#"{"type":"cancelled","id":"a"}"#);
        let refused = ServerMessage::refused(Refusal {
            id: None,
            error: ApiError::NotFound("nothing".into()),
        });
        assert_eq!(
            refused.to_json(),
            r#"{"type":"error","id":null,"problem":{"type":"urn:swivel:problem:not-found","title":"Not found","status":404,"detail":"nothing"}}"#
        );
        let started = ServerMessage::Started {
            id: "a".into(),
            configuration: ConfigurationDto {
                shoulder: 1,
                elbow: -1,
                wrist: 1,
            },
            duration: 1.0,
            waypoints: 3,
            joint_names: std::array::from_fn(|j| format!("A{}", j + 1)),
            fraction: 1.0,
            failure: None,
        };
        assert_eq!(
            started.to_json(),
            r#"{"type":"started","id":"a","configuration":{"shoulder":1,"elbow":-1,"wrist":1},"duration":1.0,"waypoints":3,"joint_names":["A1","A2","A3","A4","A5","A6","A7"],"fraction":1.0}"#
        );
    }
}
