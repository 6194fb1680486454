//! swivel: closed-form arm-angle kinematics and planning for 7-axis SRS arms, served over HTTP.
//!
//! # Layout
//!
//! - [`kinematics`]: the maths of the thesis' chapters 3-5 (robot model, poses, forward
//!   kinematics, arm-angle inverse kinematics in all 8 configurations, feasible arm-angle
//!   intervals, elbow constraints as exact sets of arm angles, the Monte Carlo workspace). No
//!   web types.
//! - [`api`]: the HTTP layer: routes, request and response types, problem+json errors and the
//!   OpenAPI document. It converts JSON to kinematics types and back, nothing more.
//! - [`planning`]: straight-line trajectories inside the feasible arm-angle band, time laws
//!   and joint speed limits. Uses `kinematics`; no web types.
//! - [`config`]: command-line and environment settings of the binary.
//! - [`logging`]: the binary's log lines, text or JSON, the request lines written by hand.
#![warn(missing_docs)]

pub mod api;
pub mod config;
pub mod kinematics;
pub mod logging;
pub mod planning;
