//! What both benchmark binaries measure, so that each has its peer in the same run.

use std::hint::black_box;

use criterion::Criterion;
use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ArmAngleIk, Pose, SrsRobot};

/// The planning floor: closed-form IK (8 configurations at one arm angle) at each of 100 poses
/// along the thesis' X line.
pub fn ik_100_poses(c: &mut Criterion) {
    let robot = SrsRobot::LWA;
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
