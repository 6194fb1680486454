//! The HTTP layer: routes, request and response types, problem+json errors and the OpenAPI
//! document. Handlers convert JSON to kinematics types and back; the maths lives in
//! [`crate::kinematics`].
//!
//! - `dto`: shared request/response types (configurations, limit violations, reasons);
//!   `pose`, `robot`: the pose and robot of a request and a response; `schemas`: the schemas
//!   written by hand.
//! - `error`: [`ApiError`], problem+json, and the [`ApiJson`] extractor.
//! - `fk`, `ik`, `arm_angle`, `workspace`, `robots`, `urdf`, `trajectories`, `sequence`: one
//!   endpoint group each, with its `router()`; `stream`: the trajectory WebSocket; `web`: the
//!   dashboard's files; `ik_json`: the inverse-kinematics answers written as JSON by hand.
//! - `constraints`: the `elbow_constraints` member and its breakdown in answers; `limits`: the
//!   `limits` member of every plan request.
//! - `answer`: any plan, line or sequence, as it is answered; `plan_dto`: its waypoints,
//!   summaries and segments as answered; `formats`: its REST answer in each format;
//!   `negotiation`: which format a request's `Accept` header allows (406 for none);
//!   `plan_error`: a planning failure as a 422 problem, for every plan endpoint and the stream.
//! - `budget`: the memory budget that plans and undelivered answers reserve; `streamed`:
//!   answers written out as their waypoints are built.
//! - `integers`: integer fields that accept `3.0` as JSON Schema does.
//! - `metrics`: `/metrics` in both text formats; `process`: the process's own metrics;
//!   `access`: the middleware that counts and logs each request at its last byte.
//! - `readiness`: `/readyz`, 503 from the start of shutdown; `write_timeout`: a connection's
//!   socket whose writes fail after the write timeout without progress.
//! - `openapi`: the generated document; `examples`: its request and answer examples.
//! - `state`: [`Settings`] and the [`AppState`] built from them; `server`: the routes with
//!   their middleware, and serving them.

pub mod access;
pub mod answer;
pub mod arm_angle;
pub mod budget;
pub mod constraints;
pub mod dto;
pub mod error;
pub mod examples;
pub mod fk;
pub mod formats;
pub mod ik;
pub mod ik_json;
pub mod integers;
pub mod limits;
pub mod metrics;
pub mod negotiation;
pub mod openapi;
pub mod plan_dto;
pub mod plan_error;
pub mod pose;
pub mod process;
pub mod readiness;
pub mod robot;
pub mod robots;
pub mod schemas;
pub mod sequence;
pub mod server;
pub mod state;
pub mod stream;
pub mod streamed;
pub mod trajectories;
pub mod urdf;
pub mod web;
pub mod workspace;
pub mod write_timeout;

pub use error::{ApiError, ApiJson, FieldError, Problem};
pub use server::{admin, app, layered, routes, serve, serve_router};
pub use state::{AppState, Phase, SessionGuard, Settings};

/// Largest request body (bytes): 4 MiB.
pub const BODY_LIMIT: usize = 4 * 1024 * 1024;
/// Largest number of items in a batch request.
pub const MAX_BATCH: usize = 10_000;
