//! Planning benchmarks: `cargo bench --bench planning`. The thesis' X line (section 5.5) with the
//! continuous strategy and automatic configuration, the line over the base (the arm angle's
//! singularity), and the kinematics floor they are built from.

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ArmAngleIk, ElbowConstraint, ElbowConstraints, Parts, Pose, SrsRobot};
use swivel::planning::{ArmAngleStrategy, LineRequest, plan_line};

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
    let poses: Vec<Pose> = (0..100)
        .map(|k| {
            Pose::new(
                Matrix3::identity(),
                Vector3::new(0.2 - 0.4 * k as f64 / 99.0, -0.6, 0.3),
            )
        })
        .collect();
    c.bench_function("ik_100_poses", |b| {
        b.iter(|| {
            poses
                .iter()
                .map(|p| {
                    ArmAngleIk::new(&robot, black_box(p))
                        .unwrap()
                        .solve_all(0.3)
                })
                .collect::<Vec<_>>()
        })
    });
}

criterion_group!(benches, lines);
criterion_main!(benches);
