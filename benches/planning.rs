//! Planning benchmarks: `cargo bench --bench planning`. The thesis' X line (section 5.5) with the
//! continuous strategy and automatic configuration, the line over the base (the arm angle's
//! singularity), and the kinematics floor they are built from.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ElbowConstraint, ElbowConstraints, Parts, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArcThrough, ArmAngleStrategy, CartesianLimits, LineRequest, LineTiming, PathPoint, RateLimits,
    Segment, SequenceRequest, Target, TimeLaw, plan_line, plan_sequence, topp,
};

mod common;

fn x_line(waypoints: usize) -> LineRequest {
    let start = Pose::new(Matrix3::identity(), Vector3::new(0.2, -0.6, 0.3));
    let goal = Pose::new(Matrix3::identity(), Vector3::new(-0.2, -0.6, 0.3));
    let mut req = LineRequest::new(start, goal);
    req.waypoints = waypoints;
    req
}

fn lines(c: &mut Criterion) {
    let robot = SrsRobot::LWA;
    let cancel = AtomicBool::new(false);
    for (name, n) in [("line_100", 100), ("line_1000", 1000)] {
        let req = x_line(n);
        c.bench_function(name, |b| {
            b.iter(|| plan_line(&robot, black_box(&req), &cancel).unwrap())
        });
    }
    // The line: the wrist point through the base z axis, 200 waypoints.
    let mut req = LineRequest::new(
        Pose::new(Matrix3::identity(), Vector3::new(-0.1, 0.0, 0.8824)),
        Pose::new(Matrix3::identity(), Vector3::new(0.1, 0.0, 0.8824)),
    );
    req.waypoints = 200;
    c.bench_function("line_overhead_200", |b| {
        b.iter(|| plan_line(&robot, black_box(&req), &cancel).unwrap())
    });
    let mut req = x_line(100);
    req.strategy = ArmAngleStrategy::Fraction(1.0 / 3.0);
    c.bench_function("line_100_fraction", |b| {
        b.iter(|| plan_line(&robot, black_box(&req), &cancel).unwrap())
    });
    // The X line keeping its whole arm 2 cm clear of a 6 cm ball where the unconstrained plan's
    // elbow is halfway, and its elbow above z = 0.1.
    let free = plan_line(&robot, &x_line(100), &cancel).unwrap();
    let mut req = x_line(100);
    req.elbow_constraints = ElbowConstraints::new(vec![
        ElbowConstraint::Sphere {
            center: free.waypoints[50].elbow,
            radius: 0.06,
            parts: Parts::LINKS,
            clearance: 0.02,
        },
        ElbowConstraint::HalfSpace {
            normal: Vector3::z(),
            offset: 0.1,
            parts: Parts::ELBOW,
            clearance: 0.0,
        },
    ])
    .unwrap();
    c.bench_function("line_100_constrained", |b| {
        b.iter(|| plan_line(&robot, black_box(&req), &cancel).unwrap())
    });
    // The floor under any plan: closed-form IK at each of 100 poses.
    common::ik_100_poses(c);
}

/// The time-optimal timing of the 0.4 m X line's joint path on 100 grid points (its rates in s
/// from the line planner under the linear time law over 1 s: dq/ds and d2q/ds2 themselves).
fn timing(c: &mut Criterion) {
    let mut req = x_line(100);
    req.timing = LineTiming::Law(TimeLaw::Linear);
    req.duration = Some(1.0);
    let plan = plan_line(&SrsRobot::LWA, &req, &AtomicBool::new(false)).unwrap();
    let grid: Vec<PathPoint> = plan
        .waypoints
        .iter()
        .map(|w| PathPoint {
            s: w.s,
            first: w.velocities,
            second: w.accelerations,
        })
        .collect();
    let limits = RateLimits {
        velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
        acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
    };
    c.bench_function("topp_100", |b| {
        b.iter(|| topp(black_box(&grid), &limits).unwrap())
    });
}

/// Five-segment pick and places, velocity and acceleration limits, 4 ms samples: PTP, LIN,
/// LIN, PTP, LIN with every segment stopping, and PTP, LIN, LIN, CIRC, LIN with two blends.
fn sequences(c: &mut Criterion) {
    let robot = Robot::from(SrsRobot::LWA);
    let down = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
    let at = |x: f64, y: f64, z: f64| Target::Pose(Pose::new(down, Vector3::new(x, y, z)));
    let req = SequenceRequest::new(
        Target::Joints([0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]),
        vec![
            Segment::Ptp {
                goal: at(0.5, 0.1, 0.4),
                configuration: None,
            },
            Segment::Lin {
                goal: at(0.5, 0.1, 0.3),
                blend_radius: None,
            },
            Segment::Lin {
                goal: at(0.5, 0.1, 0.4),
                blend_radius: None,
            },
            Segment::Ptp {
                goal: at(0.3, -0.4, 0.4),
                configuration: None,
            },
            Segment::Lin {
                goal: at(0.3, -0.4, 0.3),
                blend_radius: None,
            },
        ],
        RateLimits {
            velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
            acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
        },
    );
    let cancel = AtomicBool::new(false);
    c.bench_function("sequence_5_stops", |b| {
        b.iter(|| plan_sequence(&robot, black_box(&req), &cancel).unwrap())
    });
    // The five segments: PTP above the pick, LIN down (it stops), LIN up blended into
    // a CIRC over to above the place, blended into the LIN down (the README's example).
    let req = SequenceRequest {
        segments: vec![
            Segment::Ptp {
                goal: at(0.5, 0.1, 0.4),
                configuration: None,
            },
            Segment::Lin {
                goal: at(0.5, 0.1, 0.3),
                blend_radius: None,
            },
            Segment::Lin {
                goal: at(0.5, 0.1, 0.4),
                blend_radius: Some(0.05),
            },
            Segment::Circ {
                goal: Pose::new(down, Vector3::new(0.3, -0.4, 0.4)),
                through: ArcThrough::Interim(Vector3::new(0.4, -0.15, 0.48)),
                blend_radius: Some(0.05),
            },
            Segment::Lin {
                goal: at(0.3, -0.4, 0.3),
                blend_radius: None,
            },
        ],
        ..req
    };
    c.bench_function("sequence_5", |b| {
        b.iter(|| plan_sequence(&robot, black_box(&req), &cancel).unwrap())
    });
    // The five segments under jerk and TCP limits: double-S PTPs, smoothed timings
    // along the paths.
    let limited = SequenceRequest {
        jerk: Some([15.0, 15.0, 20.0, 25.0, 30.0, 40.0, 40.0]),
        cartesian: CartesianLimits {
            velocity: Some(0.25),
            acceleration: Some(1.0),
        },
        ..req.clone()
    };
    c.bench_function("sequence_5_jerk", |b| {
        b.iter(|| plan_sequence(&robot, black_box(&limited), &cancel).unwrap())
    });
}

criterion_group!(benches, lines, timing, sequences);
criterion_main!(benches);
