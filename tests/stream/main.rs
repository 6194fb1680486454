//! The trajectory WebSocket's tests against a real server, one binary. Each module is a former
//! `tests/*.rs` file; tests/README.md is the map.

#[path = "../common/mod.rs"]
mod common;

mod stream;
mod stream_sequence;
