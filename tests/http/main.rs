//! The tests that run the server, its router or its binary over HTTP, one binary. Each module
//! is a former `tests/*.rs` file; tests/README.md is the map.

#[path = "../common/mod.rs"]
mod common;

mod api;
mod binary;
mod elbow_api;
mod execution;
mod faults;
mod fuzz;
mod lifecycle;
mod limits;
mod memory_budget;
mod negotiation;
mod openapi_examples;
mod operations;
mod partial;
mod plan_answers;
mod pose_forms;
mod ptp_tried;
mod robots;
mod sequence_api;
mod sequence_blend_api;
mod sequence_formats;
mod sequence_hostile;
mod sequence_limits;
mod sequence_partial;
mod sequence_strategy;
mod stops;
mod true_causes;
mod urdf_messages;
