//! The library's tests, one binary: kinematics, the line planner and motion sequences called
//! as a library, with no server. Each module is a former `tests/*.rs` file; tests/README.md is
//! the map.

#[path = "../common/mod.rs"]
mod common;

mod continuity;
mod edge_cases;
mod elbow;
mod ik_seeded;
mod line_fuzz;
mod near_singular;
mod partial_lin;
mod pick_place_fuzz;
mod planning;
mod properties;
mod ptp_choice;
mod ptp_travel;
mod sequence_blend;
mod sequence_lazy;
mod sequence_planning;
mod smooth_path;
mod stop_margin;
