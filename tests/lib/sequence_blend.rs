//! CIRC segments and blends in motion sequences, in the planning library: a CIRC's TCP on its
//! circle (through the interim; about a center, the shorter arc), blends inside their spheres
//! with the TCP never stopping in them, every limit respected at every sample (returned and by
//! central differences), joints continuous through the blends (doubling the sampling rate
//! halves the largest step), forward kinematics of every sample's joints at its pose, and the
//! failures (`circle_undefined`, `blend_overlap`) on their segment and member.

use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ElbowConstraints, Joints, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArcThrough, ArmAngleStrategy, RateLimits, Segment, SegmentKind, SequenceError, SequencePlan,
    SequenceRequest, StopMargin, Target, plan_sequence,
};

use crate::common;
use common::assert_sequence_within_limits;

const LIMITS: RateLimits = RateLimits {
    velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
    acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
};

const HOME: Joints = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];

/// The TCP pointing down.
fn down(x: f64, y: f64, z: f64) -> Pose {
    Pose::new(
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
        Vector3::new(x, y, z),
    )
}

fn robot() -> Robot {
    Robot::from(SrsRobot::LWA)
}

fn plan(req: &SequenceRequest) -> Result<SequencePlan, SequenceError> {
    plan_sequence(&robot(), req, &AtomicBool::new(false))
}

/// The arc's interim point: above the middle of the move across.
const INTERIM: [f64; 3] = [0.4, -0.15, 0.48];

/// Pick and place with two blends: PTP above the pick, LIN down (it stops), LIN up blended
/// into a CIRC across (through INTERIM), blended into the LIN down to the place.
fn blended(sample_time: f64, radius: f64) -> SequenceRequest {
    SequenceRequest {
        start: Target::Joints(HOME),
        segments: vec![
            Segment::Ptp {
                goal: Target::Pose(down(0.5, 0.1, 0.4)),
                configuration: None,
            },
            Segment::Lin {
                goal: Target::Pose(down(0.5, 0.1, 0.3)),
                blend_radius: None,
            },
            Segment::Lin {
                goal: Target::Pose(down(0.5, 0.1, 0.4)),
                blend_radius: Some(radius),
            },
            Segment::Circ {
                goal: down(0.3, -0.4, 0.4),
                through: ArcThrough::Interim(INTERIM.into()),
                blend_radius: Some(radius),
            },
            Segment::Lin {
                goal: Target::Pose(down(0.3, -0.4, 0.3)),
                blend_radius: None,
            },
        ],
        limits: LIMITS,
        sample_time,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: StopMargin::default(),
        jerk: None,
        cartesian: Default::default(),
    }
}

fn max_joint_step(plan: &SequencePlan) -> f64 {
    plan.waypoints
        .windows(2)
        .flat_map(|p| {
            (0..7).map(move |j| (p[1].waypoint.joints[j] - p[0].waypoint.joints[j]).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_blended_pick_and_place_respects_every_limit_and_never_stops_in_a_blend() {
    let (dt, radius) = (0.004, 0.05);
    let plan = plan(&blended(dt, radius)).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, dt);
    let w = &plan.waypoints;
    assert_eq!(w[0].waypoint.joints, HOME);
    for (k, pair) in w.windows(2).enumerate() {
        assert!(pair[1].waypoint.t > pair[0].waypoint.t, "{k}");
        assert!(pair[1].segment >= pair[0].segment, "{k}");
    }
    // Every sample's joints put the TCP at its pose.
    let robot = robot();
    for (k, sw) in w.iter().enumerate() {
        let (dp, dr) = robot
            .tcp_pose(&sw.waypoint.joints)
            .distance(&sw.waypoint.pose);
        assert!(dp < 1e-9 && dr < 1e-9, "sample {k}: {dp} m, {dr} rad");
    }
    let kinds: Vec<SegmentKind> = plan.segments.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [
            SegmentKind::Ptp,
            SegmentKind::Lin,
            SegmentKind::Lin,
            SegmentKind::Circ,
            SegmentKind::Lin
        ]
    );
    let corners = [Vector3::new(0.5, 0.1, 0.4), Vector3::new(0.3, -0.4, 0.4)];
    for (i, s) in plan.segments.iter().enumerate() {
        assert_eq!(w[s.last_waypoint].segment, i);
        assert!((w[s.last_waypoint].waypoint.t - s.end_time).abs() < 1e-12);
        let stops = w[s.last_waypoint].waypoint.velocities == [0.0; 7];
        match i {
            2 | 3 => {
                let blend = s.blend.expect("segments 2 and 3 end with a blend");
                assert_eq!(blend.radius, radius);
                assert!(!stops, "segment {i} blends into the next");
                assert!(blend.start_time > s.start_time && blend.start_time < s.end_time);
                // Inside the sphere from the blend's start to the next segment, and moving:
                // the TCP covers at least 0.4 mm every sample, 0.1 m/s (it does not stop).
                let corner = corners[i - 2];
                let inside: Vec<_> = w[s.first_waypoint..=s.last_waypoint]
                    .iter()
                    .filter(|sw| sw.waypoint.t >= blend.start_time)
                    .collect();
                assert!(inside.len() >= 5, "segment {i}: {} samples", inside.len());
                for sw in &inside {
                    let d = (sw.waypoint.pose.position - corner).norm();
                    assert!(d <= radius + 1e-9, "segment {i} t {}: {d}", sw.waypoint.t);
                }
                for pair in inside.windows(2) {
                    let step =
                        (pair[1].waypoint.pose.position - pair[0].waypoint.pose.position).norm();
                    assert!(step > 4e-4, "segment {i} t {}: {step}", pair[0].waypoint.t);
                }
                // The one sample after the blend is outside the sphere again (the blend ends
                // where the sphere does).
                let after = &w[s.last_waypoint + 1].waypoint;
                assert!((after.pose.position - corner).norm() > radius - 1e-9);
            }
            _ => {
                assert!(s.blend.is_none());
                assert!(stops, "segment {i} stops at its goal");
            }
        }
    }
    // Outside the blends the TCP is on its segment: the lines down, and the circle.
    let on_line = |sw: &&swivel::planning::SequenceWaypoint, x: f64, y: f64| {
        let p = sw.waypoint.pose.position;
        (p.x - x).abs().max((p.y - y).abs())
    };
    for sw in w.iter().filter(|sw| sw.segment == 1) {
        assert!(on_line(&sw, 0.5, 0.1) < 1e-8, "t {}", sw.waypoint.t);
    }
    for sw in w.iter().filter(|sw| sw.segment == 4) {
        assert!(on_line(&sw, 0.3, -0.4) < 1e-8, "t {}", sw.waypoint.t);
    }
    let (center, circle) = circumcircle(corners[0], INTERIM.into(), corners[1]);
    let blend = plan.segments[3].blend.unwrap();
    let on_arc: Vec<_> = w
        .iter()
        .filter(|sw| sw.segment == 3 && sw.waypoint.t < blend.start_time)
        .collect();
    assert!(on_arc.len() > 100);
    for sw in on_arc {
        let d = (sw.waypoint.pose.position - center).norm();
        assert!((d - circle).abs() < 1e-8, "t {}: {d}", sw.waypoint.t);
    }
    // One configuration through the blended run.
    assert_eq!(
        plan.segments[2].configuration,
        plan.segments[4].configuration
    );
}

#[test]
fn blending_is_faster_than_stopping() {
    let blended = plan(&blended(0.004, 0.05)).unwrap();
    let mut stopping = self::blended(0.004, 0.05);
    for s in stopping.segments.iter_mut() {
        match s {
            Segment::Lin { blend_radius, .. } | Segment::Circ { blend_radius, .. } => {
                *blend_radius = None
            }
            Segment::Ptp { .. } => {}
        }
    }
    let stopping = plan(&stopping).unwrap();
    assert!(
        blended.duration < stopping.duration - 0.02,
        "{} against {}",
        blended.duration,
        stopping.duration
    );
}

#[test]
fn joints_are_continuous_through_the_blends() {
    // A continuous path's largest step halves with the sample time; a jump's would not.
    let coarse = max_joint_step(&plan(&blended(0.004, 0.05)).unwrap());
    let fine = max_joint_step(&plan(&blended(0.002, 0.05)).unwrap());
    assert!(fine < 0.6 * coarse, "{fine} against {coarse}");
    assert!(coarse < 0.05, "{coarse}");
}

/// A lone CIRC from the pose above the pick.
fn lone_circ(through: ArcThrough, goal: Pose) -> SequenceRequest {
    SequenceRequest {
        start: Target::Pose(down(0.5, 0.1, 0.4)),
        segments: vec![Segment::Circ {
            goal,
            through,
            blend_radius: None,
        }],
        limits: LIMITS,
        sample_time: 0.004,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: StopMargin::default(),
        jerk: None,
        cartesian: Default::default(),
    }
}

/// The circle through three points: center and radius (the circumcenter, by the
/// perpendicular bisector planes).
fn circumcircle(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> (Vector3<f64>, f64) {
    let n = (b - a).cross(&(c - a));
    let m = Matrix3::from_rows(&[(b - a).transpose(), (c - a).transpose(), n.transpose()]);
    let rhs = Vector3::new(
        0.5 * (b.norm_squared() - a.norm_squared()),
        0.5 * (c.norm_squared() - a.norm_squared()),
        n.dot(&a),
    );
    let center = m.lu().solve(&rhs).unwrap();
    (center, (a - center).norm())
}

#[test]
fn a_circ_moves_the_tcp_on_the_circle_through_its_interim() {
    let (a, m, b) = (
        Vector3::new(0.5, 0.1, 0.4),
        Vector3::from(INTERIM),
        Vector3::new(0.3, -0.4, 0.4),
    );
    let plan = plan(&lone_circ(ArcThrough::Interim(m), down(b.x, b.y, b.z))).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, 0.004);
    let (center, radius) = circumcircle(a, m, b);
    let normal = (m - a).cross(&(b - a)).normalize();
    let mut nearest_interim = f64::INFINITY;
    for (k, sw) in plan.waypoints.iter().enumerate() {
        let p = sw.waypoint.pose.position;
        assert!(((p - center).norm() - radius).abs() < 1e-6, "sample {k}");
        assert!((p - center).dot(&normal).abs() < 1e-6, "sample {k}");
        nearest_interim = nearest_interim.min((p - m).norm());
    }
    // Samples are less than 1 cm apart: the arc passes the interim.
    assert!(nearest_interim < 5e-3, "{nearest_interim}");
    assert!((plan.waypoints[0].waypoint.pose.position - a).norm() < 1e-12);
    let end = plan.waypoints.last().unwrap().waypoint.pose.position;
    assert!((end - b).norm() < 1e-9);
    assert_eq!(plan.segments[0].kind, SegmentKind::Circ);
}

#[test]
fn a_circ_about_a_center_takes_the_shorter_arc() {
    // A quarter circle of radius 0.15 in the horizontal plane at z = 0.4.
    let center = Vector3::new(0.5, -0.05, 0.4);
    let goal = down(0.35, -0.05, 0.4);
    let plan = plan(&lone_circ(ArcThrough::Center(center), goal)).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, 0.004);
    for (k, sw) in plan.waypoints.iter().enumerate() {
        let p = sw.waypoint.pose.position;
        assert!(((p - center).norm() - 0.15).abs() < 1e-6, "sample {k}");
        assert!((p.z - 0.4).abs() < 1e-9, "sample {k}");
        // The shorter arc from (0.5, 0.1) to (0.35, -0.05) about (0.5, -0.05) stays in the
        // quadrant x <= 0.5, y >= -0.05.
        assert!(p.x <= 0.5 + 1e-9 && p.y >= -0.05 - 1e-9, "sample {k}: {p}");
    }
    let length = plan.summary.path_length;
    let quarter = 0.15 * std::f64::consts::FRAC_PI_2;
    assert!(
        (length - quarter).abs() < 1e-4,
        "{length} against {quarter}"
    );
}

fn curve_error(req: &SequenceRequest) -> (usize, &'static str, &'static str) {
    match plan(req) {
        Err(SequenceError::Curve(e)) => (e.leg(), e.code(), e.member()),
        other => panic!("expected a curve error, got {other:?}"),
    }
}

#[test]
fn an_undefined_circle_is_refused_on_its_segment() {
    // The interim on the line from the start to the goal.
    let mut req = blended(0.004, 0.05);
    req.segments[3] = Segment::Circ {
        goal: down(0.3, -0.4, 0.4),
        through: ArcThrough::Interim(Vector3::new(0.4, -0.15, 0.4)),
        blend_radius: Some(0.05),
    };
    assert_eq!(curve_error(&req), (3, "circle_undefined", "interim"));
    // A center 1 mm nearer the goal than the start.
    let center = Vector3::new(0.5, -0.05, 0.4);
    let req = lone_circ(ArcThrough::Center(center), down(0.351, -0.05, 0.4));
    assert_eq!(curve_error(&req), (0, "circle_undefined", "center"));
    // The goal at the start.
    let req = lone_circ(
        ArcThrough::Interim(Vector3::new(0.4, 0.0, 0.4)),
        down(0.5, 0.1, 0.4),
    );
    assert_eq!(curve_error(&req), (0, "circle_undefined", "interim"));
}

#[test]
fn blends_that_do_not_fit_are_refused_on_their_segment() {
    // 0.06 m is more than half of the 0.1 m line up.
    let req = blended(0.004, 0.06);
    assert_eq!(curve_error(&req), (2, "blend_overlap", "blend_radius"));
    // Two blends on a half circle of radius 0.1 (0.31 m long, its ends 0.2 m apart) between
    // two 0.25 m lines: 0.11 m each fit half of every segment, but their spheres overlap.
    let arc = |radius| Segment::Circ {
        goal: down(0.4, -0.1, 0.4),
        through: ArcThrough::Interim(Vector3::new(0.3, 0.0, 0.4)),
        blend_radius: Some(radius),
    };
    let mut req = SequenceRequest::new(
        Target::Pose(down(0.4, 0.35, 0.4)),
        vec![
            Segment::Lin {
                goal: Target::Pose(down(0.4, 0.1, 0.4)),
                blend_radius: Some(0.11),
            },
            arc(0.11),
            Segment::Lin {
                goal: Target::Pose(down(0.4, -0.35, 0.4)),
                blend_radius: None,
            },
        ],
        LIMITS,
    );
    assert_eq!(curve_error(&req), (1, "blend_overlap", "blend_radius"));
    // Smaller, they fit, and the blended path plans.
    req.segments[0] = Segment::Lin {
        goal: Target::Pose(down(0.4, 0.1, 0.4)),
        blend_radius: Some(0.05),
    };
    req.segments[1] = arc(0.05);
    let plan = plan(&req).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, 0.004);
    assert!(plan.segments[0].blend.is_some() && plan.segments[1].blend.is_some());
}

#[test]
fn a_blend_radius_before_a_ptp_or_at_the_end_stops_there() {
    let mut req = blended(0.004, 0.05);
    req.segments[1] = Segment::Lin {
        goal: Target::Pose(down(0.5, 0.1, 0.3)),
        blend_radius: Some(0.02),
    };
    req.segments[4] = Segment::Lin {
        goal: Target::Pose(down(0.3, -0.4, 0.3)),
        blend_radius: Some(0.02),
    };
    req.segments.insert(
        2,
        Segment::Ptp {
            goal: Target::Pose(down(0.5, 0.1, 0.28)),
            configuration: None,
        },
    );
    let plan = plan(&req).unwrap();
    for i in [1, 5] {
        let s = &plan.segments[i];
        assert!(s.blend.is_none(), "segment {i}");
        assert_eq!(
            plan.waypoints[s.last_waypoint].waypoint.velocities,
            [0.0; 7]
        );
    }
}
