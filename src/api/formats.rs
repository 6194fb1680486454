//! Any plan's REST answer in the shape asked for, each written out as its waypoints are built:
//! the plan's JSON, ROS 2 `trajectory_msgs/msg/JointTrajectory` as JSON, and CSV (one line per
//! waypoint, shortest round-trip decimals), with the headers that say how far it goes.

use std::io::Write;

use axum::body::Body;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::answer::Answer;
use super::negotiation::PlanShape;
use super::plan_dto::{PlanFormat, WaypointDto, WaypointJson};
use super::robot::RobotDto;
use super::schemas::{accelerations_schema, joints_schema, velocities_schema};
use super::streamed;
use crate::planning::Waypoint;

/// A duration as ROS writes it: whole seconds and nanoseconds in [0, 1e9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct RosDuration {
    /// Whole seconds.
    pub sec: i64,
    /// Nanoseconds, in [0, 999999999].
    #[schema(minimum = 0, maximum = 999_999_999)]
    pub nanosec: u32,
}

impl RosDuration {
    /// `t` seconds (t >= 0), to the nearest nanosecond.
    pub fn from_seconds(t: f64) -> Self {
        let total = (t * 1e9).round() as i64;
        RosDuration {
            sec: total.div_euclid(1_000_000_000),
            nanosec: total.rem_euclid(1_000_000_000) as u32,
        }
    }
}

/// A time as ROS writes it (`builtin_interfaces/msg/Time`): seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct RosTime {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 999999999].
    #[schema(minimum = 0, maximum = 999_999_999)]
    pub nanosec: u32,
}

/// A ROS `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct Header {
    /// Zero: a controller starts a trajectory stamped zero as soon as it has it.
    pub stamp: RosTime,
    /// The frame of the plan's poses: `base` (the robot's base frame) when the request's robot
    /// has no `base`, else `world` (the frame its `base` is given in). Rename it to the TF frame
    /// of yours it stands for.
    #[schema(example = "base")]
    pub frame_id: String,
}

/// The frame a plan's poses are in, for the robot of a request: `world` when it has a
/// `base`, else `base`.
pub fn frame_id(robot: &Option<RobotDto>) -> &'static str {
    match robot {
        Some(RobotDto { base: Some(_), .. }) => "world",
        _ => "base",
    }
}

impl Header {
    /// The header of a plan whose poses are in `frame_id`, stamped zero.
    pub fn new(frame_id: &str) -> Self {
        Header {
            stamp: RosTime { sec: 0, nanosec: 0 },
            frame_id: frame_id.into(),
        }
    }
}

/// One point of a JointTrajectory.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct JointTrajectoryPoint {
    /// q1..q7 (rad).
    #[schema(schema_with = joints_schema)]
    pub positions: [f64; 7],
    /// dq/dt (rad/s).
    #[schema(schema_with = velocities_schema)]
    pub velocities: [f64; 7],
    /// d2q/dt2 (rad/s^2).
    #[schema(schema_with = accelerations_schema)]
    pub accelerations: [f64; 7],
    /// Time from the start.
    pub time_from_start: RosDuration,
}

/// A plan as ROS 2 `trajectory_msgs/msg/JointTrajectory`.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct JointTrajectory {
    /// Stamped zero, in the frame of the plan's poses.
    pub header: Header,
    /// The robot's joint names, in order.
    pub joint_names: Vec<String>,
    /// One point per waypoint.
    pub points: Vec<JointTrajectoryPoint>,
}

impl From<&Waypoint> for JointTrajectoryPoint {
    fn from(w: &Waypoint) -> Self {
        JointTrajectoryPoint {
            positions: w.joints,
            velocities: w.velocities,
            accelerations: w.accelerations,
            time_from_start: RosDuration::from_seconds(w.t),
        }
    }
}

/// The answer in `shape` (see [`super::negotiation::plan_shape`]), written out as its
/// waypoints are built, with its `Swivel-Fraction` (and a partial plan's `Swivel-Failure`)
/// header. The body holds the answer (and its reservation) until it has been written out.
pub fn respond(mut answer: Answer, shape: PlanShape, frame: &str) -> Response {
    answer.hold_for_streaming();
    let mut told = fraction_headers(answer.fraction(), answer.failure_code());
    if shape != PlanShape::Json(PlanFormat::Plan) {
        // Neither has a member for them. A proxy limits a response's head to a few KiB: the
        // first MAX_WARNING_HEADERS, then how many more the JSON plan says.
        let warnings = answer.warnings().unwrap_or_default();
        for warning in warnings.iter().take(MAX_WARNING_HEADERS) {
            told.append(WARNING_HEADER, warning_header(warning));
        }
        if let Some(more) = warnings
            .len()
            .checked_sub(MAX_WARNING_HEADERS)
            .filter(|&m| m > 0)
        {
            let text = format!("{more} more warnings: the JSON plan has them all");
            told.append(WARNING_HEADER, warning_header(&text));
        }
    }
    let mut out = match shape {
        PlanShape::Csv => csv_response(answer),
        PlanShape::Json(format) => {
            let body = match format {
                PlanFormat::Plan => plan_body(answer),
                PlanFormat::JointTrajectory => joint_trajectory_body(answer, frame),
            };
            ([(header::CONTENT_TYPE, "application/json")], body).into_response()
        }
    };
    out.headers_mut().extend(told);
    out
}

/// A warning as a header value: its text, each byte outside printable ASCII (and `%`)
/// percent-encoded, so that any text is a valid value and reads back by percent-decoding.
fn warning_header(text: &str) -> HeaderValue {
    let mut out = String::with_capacity(text.len());
    for b in text.bytes() {
        if (0x20..0x7f).contains(&b) && b != b'%' {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    HeaderValue::from_str(&out).expect("printable ASCII is a header value")
}

/// The plan's JSON: the [`super::plan_dto::PlanJson`] it would serialise to, byte for byte,
/// its summary written after its waypoints are built.
fn plan_body(mut answer: Answer) -> Body {
    let (head, _) = streamed::around(&answer.json(false), "waypoints");
    let tail = |a: &mut Answer| streamed::around(&a.json(true), "waypoints").1;
    streamed::body(answer, head, b",", write_waypoint, Box::new(tail))
}

/// Waypoint `k` of `a`, as the plan's JSON has it.
fn write_waypoint(out: &mut Vec<u8>, a: &mut Answer, k: usize) {
    let s = a.sample(k);
    let w = WaypointJson {
        waypoint: WaypointDto::new(&s.waypoint, s.band),
        segment: s.segment,
    };
    streamed::write_json(out, &w);
}

/// The plan as a [`JointTrajectory`] whose poses are in `frame_id`.
fn joint_trajectory_body(a: Answer, frame_id: &str) -> Body {
    let head = JointTrajectory {
        header: Header::new(frame_id),
        joint_names: a.joint_names.to_vec(),
        points: Vec::new(),
    };
    let (head, tail) = streamed::around(&head, "points");
    streamed::body(a, head, b",", write_point, Box::new(move |_| tail))
}

fn write_point(out: &mut Vec<u8>, a: &mut Answer, k: usize) {
    streamed::write_json(out, &JointTrajectoryPoint::from(&a.sample(k).waypoint));
}

/// The CSV header: time, path parameter, joints, velocities, accelerations, the flange
/// position and orientation (unit quaternion, w >= 0), the arm angle.
pub const CSV_HEADER: &str = "t,s,q1,q2,q3,q4,q5,q6,q7,dq1,dq2,dq3,dq4,dq5,dq6,dq7,\
ddq1,ddq2,ddq3,ddq4,ddq5,ddq6,ddq7,x,y,z,qw,qx,qy,qz,psi";

/// Waypoint `k` of `a` as a CSV line: a sequence's ends with its segment.
fn write_csv_line(out: &mut Vec<u8>, a: &mut Answer, k: usize) {
    let s = a.sample(k);
    csv_fields(out, &s.waypoint);
    if let Some(segment) = s.segment {
        // Writing to a Vec cannot fail.
        let _ = write!(out, ",{segment}");
    }
    out.push(b'\n');
}

/// One waypoint's fields in [`CSV_HEADER`]'s order, comma-separated, without the line's end.
/// Numbers are Rust's shortest decimals that read back to the same f64.
pub fn csv_fields(out: &mut Vec<u8>, w: &Waypoint) {
    let p = &w.pose.position;
    let q = super::pose::PoseOut::from(&w.pose).quaternion;
    let fields = [w.t, w.s]
        .into_iter()
        .chain(w.joints)
        .chain(w.velocities)
        .chain(w.accelerations)
        .chain([p.x, p.y, p.z, q.w, q.x, q.y, q.z, w.arm_angle]);
    for (i, x) in fields.enumerate() {
        if i > 0 {
            out.push(b',');
        }
        // Writing to a Vec cannot fail.
        let _ = write!(out, "{x}");
    }
}

/// The plan as a `text/csv` response: the header (a sequence's with its `segment` column),
/// then one line per waypoint.
fn csv_response(a: Answer) -> Response {
    let segment = if a.has_segments() { ",segment" } else { "" };
    let head = format!("{CSV_HEADER}{segment}\n").into_bytes();
    let mut r =
        streamed::body(a, head, b"", write_csv_line, Box::new(|_| Vec::new())).into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/csv; charset=utf-8"),
    );
    r
}

/// The `Swivel-Fraction` header, and `Swivel-Failure` with `failure` if given: how far a CSV
/// or JointTrajectory answer, which have no member for it, goes.
fn fraction_headers(fraction: f64, failure: Option<&'static str>) -> HeaderMap {
    let mut out = HeaderMap::new();
    out.insert(
        FRACTION_HEADER,
        HeaderValue::from_str(&fraction.to_string()).expect("a number is a header value"),
    );
    if let Some(code) = failure {
        out.insert(FAILURE_HEADER, HeaderValue::from_static(code));
    }
    out
}

/// The header with a plan's `fraction`.
pub const FRACTION_HEADER: &str = "swivel-fraction";
/// The header with a partial plan's failure code.
pub const FAILURE_HEADER: &str = "swivel-failure";
/// The header a CSV or JointTrajectory answer carries once per warning of the plan (the
/// JSON plan's `warnings`), percent-encoded where not printable ASCII.
pub const WARNING_HEADER: &str = "swivel-warning";
/// How many warnings a CSV or JointTrajectory answer's headers carry (one more says how many
/// are left out): a response's head stays within the 8 KiB proxies take.
pub const MAX_WARNING_HEADERS: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_warning_header_is_its_text_with_anything_but_printable_ascii_escaped() {
        assert_eq!(
            warning_header("q5 turns 207.6 deg\t\u{b1}1 %")
                .to_str()
                .unwrap(),
            "q5 turns 207.6 deg%09%C2%B11 %25"
        );
    }

    #[test]
    fn ros_durations_carry_into_seconds() {
        assert_eq!(
            RosDuration::from_seconds(1.5),
            RosDuration {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        assert_eq!(
            RosDuration::from_seconds(0.9999999999),
            RosDuration { sec: 1, nanosec: 0 }
        );
        assert_eq!(
            RosDuration::from_seconds(0.0),
            RosDuration { sec: 0, nanosec: 0 }
        );
    }
}
