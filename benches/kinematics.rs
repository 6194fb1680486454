//! Kinematics benchmarks with their peers, in one run: `cargo bench --bench kinematics`.
//!
//! Inputs are drawn once from a seeded generator within the LWA's joint limits (table 5.1);
//! each iteration takes the next input, cycling, so no answer is reused.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swivel::kinematics::{
    ArmAngleIk, Configuration, ElbowConstraint, ElbowConstraints, Joints, Parts, Pose, SrsRobot,
    best_arm_angle, feasible_intervals, feasible_intervals_all, feasible_set, feasible_set_within,
    feasible_sets_all, flange_pose, residual,
};

mod common;

const INPUTS: usize = 1024;

struct Inputs {
    joints: Vec<Joints>,
    poses: Vec<Pose>,
    arm_angles: Vec<f64>,
}

fn inputs() -> Inputs {
    let robot = SrsRobot::LWA;
    let limits = robot.limits();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let joints: Vec<Joints> = (0..INPUTS)
        .map(|_| std::array::from_fn(|j| rng.random_range(limits.lower[j]..limits.upper[j])))
        .collect();
    let poses = joints.iter().map(|q| flange_pose(&robot, q)).collect();
    let arm_angles = (0..INPUTS)
        .map(|_| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
        .collect();
    Inputs {
        joints,
        poses,
        arm_angles,
    }
}

fn ours(c: &mut Criterion) {
    let robot = SrsRobot::LWA;
    let limits = *robot.limits();
    let inp = inputs();
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % INPUTS;
        i
    };
    c.bench_function("fk", |b| {
        b.iter(|| flange_pose(&robot, black_box(&inp.joints[next()])))
    });
    c.bench_function("ik_one", |b| {
        b.iter(|| {
            let k = next();
            ArmAngleIk::new(&robot, black_box(&inp.poses[k]))
                .map(|ik| ik.solve(inp.arm_angles[k], Configuration::PPP))
        })
    });
    c.bench_function("ik_all8", |b| {
        b.iter(|| {
            let k = next();
            ArmAngleIk::new(&robot, black_box(&inp.poses[k]))
                .map(|ik| ik.solve_all(inp.arm_angles[k]))
        })
    });
    c.bench_function("ik_all8_checked", |b| {
        b.iter(|| {
            let k = next();
            let pose = black_box(&inp.poses[k]);
            ArmAngleIk::new(&robot, pose).map(|ik| {
                ik.solve_all(inp.arm_angles[k])
                    .map(|q| (q, residual(&robot, pose, &q)))
            })
        })
    });
    c.bench_function("feasible_one", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()]))
                .map(|ik| feasible_set(&ik, &limits, Configuration::PPP))
        })
    });
    // All 8 at once, each joint's roots shared by the configurations whose form it is.
    c.bench_function("feasible_all8", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()]))
                .map(|ik| feasible_sets_all(&ik, &limits))
        })
    });
    c.bench_function("feasible_intervals_all8", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()]))
                .map(|ik| feasible_intervals_all(&ik, &limits))
        })
    });
    // The same, one configuration at a time (what a caller of `feasible_set` pays for 8).
    c.bench_function("feasible_all8_each", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()]))
                .map(|ik| Configuration::ALL.map(|c| feasible_set(&ik, &limits, c)))
        })
    });
    c.bench_function("feasible_intervals_all8_each", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()]))
                .map(|ik| Configuration::ALL.map(|c| feasible_intervals(&ik, &limits, c)))
        })
    });
    c.bench_function("best_arm_angle_all8", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()])).map(|ik| {
                Configuration::ALL
                    .map(|c| best_arm_angle(&ik, c, &limits, &feasible_intervals(&ik, &limits, c)))
            })
        })
    });
    // `feasible_all8` under 8 elbow constraints (4 spheres and 4 half-spaces around the
    // workspace), then the same 8 on the link segments.
    let elbow = workcell(Parts::ELBOW);
    c.bench_function("feasible_all8_constrained", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()])).map(|ik| {
                let at = elbow.at(&ik);
                Configuration::ALL.map(|c| feasible_set_within(&ik, &limits, c, &at))
            })
        })
    });
    let links = workcell(Parts::LINKS);
    c.bench_function("feasible_all8_constrained_links", |b| {
        b.iter(|| {
            ArmAngleIk::new(&robot, black_box(&inp.poses[next()])).map(|ik| {
                let at = links.at(&ik);
                Configuration::ALL.map(|c| feasible_set_within(&ik, &limits, c, &at))
            })
        })
    });
    // IK nearest a seed (the next input's joints): one pose, all 8 configurations.
    let mounted = swivel::kinematics::Robot::from(robot);
    c.bench_function("ik_seeded", |b| {
        b.iter(|| {
            let k = next();
            let seed = inp.joints[(k + 1) % INPUTS];
            mounted
                .ik(black_box(&inp.poses[k]))
                .map(|ik| mounted.nearest(&ik, &seed, &Configuration::ALL))
        })
    });
    // Its peer in the same run: the planning bench's floor.
    common::ik_100_poses(c);
}

/// 4 balls of 10 cm around the arm and 4 planes (a table, a ceiling, two walls), for `parts`.
fn workcell(parts: Parts) -> ElbowConstraints {
    let mut items = Vec::new();
    for centre in [
        [0.4, 0.0, 0.5],
        [-0.3, 0.3, 0.6],
        [0.0, -0.4, 0.4],
        [0.2, 0.2, 0.9],
    ] {
        items.push(ElbowConstraint::Sphere {
            center: Vector3::from(centre),
            radius: 0.1,
            parts,
            clearance: 0.0,
        });
    }
    for (normal, offset) in [
        ([0.0, 0.0, 1.0], 0.05),
        ([0.0, 0.0, -1.0], -1.2),
        ([1.0, 0.0, 0.0], -0.7),
        ([0.0, 1.0, 0.0], -0.7),
    ] {
        items.push(ElbowConstraint::HalfSpace {
            normal: Vector3::from(normal),
            offset,
            parts,
            clearance: 0.0,
        });
    }
    ElbowConstraints::new(items).unwrap()
}

/// ik-geo's `spherical_two_intersecting` on the LWA with q3 = 0: joints 1, 2, 4, 5, 6, 7 as a
/// 6-axis arm whose first two axes meet at the shoulder and whose wrist is spherical.
fn peer_ikgeo(c: &mut Criterion) {
    use ik_geo::nalgebra::{Matrix3, Matrix3x6, SMatrix, Vector3};
    use ik_geo::robot::IKSolver;
    let (z, y) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 1.0, 0.0));
    let h = Matrix3x6::from_columns(&[z, y, y, z, y, z]);
    let l = SrsRobot::LWA.links().to_owned();
    let p = SMatrix::<f64, 3, 7>::from_columns(&[
        Vector3::new(0.0, 0.0, l.base_shoulder),
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, l.shoulder_elbow),
        Vector3::new(0.0, 0.0, l.elbow_wrist),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, l.wrist_tool),
    ]);
    let solver = ik_geo::robot::spherical_two_intersecting(h, p);
    let robot = SrsRobot::LWA;
    let targets: Vec<(Matrix3<f64>, Vector3<f64>)> = inputs()
        .joints
        .iter()
        .map(|q| {
            let pose = flange_pose(&robot, &[q[0], q[1], 0.0, q[3], q[4], q[5], q[6]]);
            (
                Matrix3::from_fn(|i, j| pose.rotation[(i, j)]),
                Vector3::new(pose.position.x, pose.position.y, pose.position.z),
            )
        })
        .collect();
    // Sanity: the peer's solutions reach the same poses (it is solving the same arm).
    let (r, t) = targets[0];
    let sols = solver.ik(r, t);
    assert!(
        !sols.is_empty(),
        "ik-geo found no solution for a reachable pose"
    );
    let mut i = 0;
    c.bench_function("peer_ikgeo_q3_fixed", |b| {
        b.iter(|| {
            i = (i + 1) % INPUTS;
            let (r, t) = targets[i];
            solver.ik(black_box(r), black_box(t))
        })
    });
}

/// The k crate's Jacobian IK on the same chain, from a fixed seed configuration.
fn peer_k(c: &mut Criterion) {
    use k::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use k::{JointType, NodeBuilder, SerialChain, connect};
    let l = *SrsRobot::LWA.links();
    let joint = |name: &str, axis: k::nalgebra::Unit<Vector3<f64>>, dz: f64| -> k::Node<f64> {
        NodeBuilder::new()
            .name(name)
            .joint_type(JointType::Rotational { axis })
            .translation(Translation3::new(0.0, 0.0, dz))
            .finalize()
            .into()
    };
    let (z, y) = (Vector3::z_axis(), Vector3::y_axis());
    let j1 = joint("j1", z, 0.0);
    let j2 = joint("j2", y, l.base_shoulder);
    let j3 = joint("j3", z, 0.0);
    let j4 = joint("j4", y, l.shoulder_elbow);
    let j5 = joint("j5", z, 0.0);
    let j6 = joint("j6", y, l.elbow_wrist);
    let j7 = joint("j7", z, 0.0);
    let tool: k::Node<f64> = NodeBuilder::new()
        .name("tool")
        .joint_type(JointType::Fixed)
        .translation(Translation3::new(0.0, 0.0, l.wrist_tool))
        .finalize()
        .into();
    connect![j1 => j2 => j3 => j4 => j5 => j6 => j7 => tool];
    let arm = SerialChain::from_end(&tool);
    let robot = SrsRobot::LWA;
    let inp = inputs();
    // Sanity: k's chain has our forward kinematics.
    arm.set_joint_positions(&inp.joints[0]).unwrap();
    let theirs = arm.end_transform();
    let mine = flange_pose(&robot, &inp.joints[0]);
    assert!(
        (theirs.translation.vector
            - Vector3::new(mine.position.x, mine.position.y, mine.position.z))
        .norm()
            < 1e-12
    );
    let targets: Vec<Isometry3<f64>> = inp
        .poses
        .iter()
        .map(|p| {
            let r = k::nalgebra::Matrix3::from_fn(|i, j| p.rotation[(i, j)]);
            let q = UnitQuaternion::from_matrix(&r);
            Isometry3::from_parts(
                Translation3::new(p.position.x, p.position.y, p.position.z),
                q,
            )
        })
        .collect();
    let solver = k::JacobianIkSolver::default();
    let seed = [0.0, 0.5, 0.0, 1.2, 0.0, 0.5, 0.0];
    let mut i = 0;
    c.bench_function("peer_k_jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % INPUTS;
            arm.set_joint_positions_clamped(&seed);
            let _ = k::InverseKinematicsSolver::solve(&solver, &arm, black_box(&targets[i]));
        })
    });
}

/// The load script's `/v1/ik` query and `/healthz` through the whole router with its
/// middleware, in process (no socket, no log subscriber): what a request costs the server
/// besides the connection and the log line; and the answer's JSON alone, both ways.
fn http(c: &mut Criterion) {
    use axum::body::{Body, Bytes};
    use axum::http::{Request, header};
    use swivel::api::ik_json::IkResponse;
    use swivel::api::ik_json::WriteJson;
    use tower::ServiceExt;

    const IK: &str = r#"{"pose": {"position": [-0.003, 0.3, 0.5], "rotation": [[1,0,0],[0,1,0],[0,0,1]]}, "arm_angle": 0}"#;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let _runtime = rt.enter();
    let app = swivel::api::app(swivel::api::AppState::new(Default::default()));
    let call = |req: Request<Body>| -> Bytes {
        rt.block_on(async {
            let r = app.clone().oneshot(req).await.unwrap();
            assert!(r.status().is_success());
            axum::body::to_bytes(r.into_body(), usize::MAX)
                .await
                .unwrap()
        })
    };
    let healthz = || Request::get("/healthz").body(Body::empty()).unwrap();
    let ik = || {
        Request::post("/v1/ik")
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(IK))
            .unwrap()
    };
    c.bench_function("http_healthz", |b| b.iter(|| call(healthz())));
    c.bench_function("http_ik", |b| b.iter(|| call(ik())));
    let answer: IkResponse = serde_json::from_slice(&call(ik())).unwrap();
    assert_eq!(answer.solutions.len(), 8);
    c.bench_function("ik_json_serde", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(4096);
            serde_json::to_writer(&mut out, black_box(&answer)).unwrap();
            out
        })
    });
    c.bench_function("ik_json_written", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(4096);
            black_box(&answer).write_json(&mut out).unwrap();
            out
        })
    });
}

criterion_group!(benches, ours, peer_ikgeo, peer_k, http);
criterion_main!(benches);
