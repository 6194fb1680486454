use std::sync::atomic::AtomicBool;
use std::time::Instant;
use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{ElbowConstraints, Pose, Robot, SrsRobot};
use swivel::planning::*;
#[test]
fn zz() {
    let robot = Robot::from(SrsRobot::LWA);
    let down = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
    let at = |x: f64, y: f64, z: f64| Target::Pose(Pose::new(down, Vector3::new(x, y, z)));
    let req = SequenceRequest {
        start: Target::Joints([0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1]),
        segments: vec![
            Segment::Ptp { goal: at(0.5, 0.1, 0.4), configuration: None },
            Segment::Lin { goal: at(0.5, 0.1, 0.3), blend_radius: None },
            Segment::Lin { goal: at(0.5, 0.1, 0.4), blend_radius: Some(0.05) },
            Segment::Circ { goal: Pose::new(down, Vector3::new(0.3, -0.4, 0.4)), through: ArcThrough::Interim(Vector3::new(0.4, -0.15, 0.48)), blend_radius: Some(0.05) },
            Segment::Lin { goal: at(0.3, -0.4, 0.3), blend_radius: None },
        ],
        limits: RateLimits { velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1], acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0] },
        sample_time: 0.004,
        elbow_constraints: ElbowConstraints::none(),
    };
    let c = AtomicBool::new(false);
    for _ in 0..3 {
        let t0 = Instant::now();
        let timed = time_sequence(&robot, &req, &c).unwrap();
        let t1 = Instant::now();
        let plan = sample_sequence(&robot, &timed, &c).unwrap();
        let t2 = Instant::now();
        eprintln!("time {:?} sample {:?} n {}", t1 - t0, t2 - t1, plan.waypoints.len());
    }
    // one line plan on GRID
    let mut lr = LineRequest::new(Pose::new(down, Vector3::new(0.5,0.1,0.3)), Pose::new(down, Vector3::new(0.5,0.1,0.4)));
    lr.time_law = TimeLaw::Linear; lr.duration = Some(1.0);
    for n in [101, 251, 1001] {
        lr.waypoints = n;
        let t0 = Instant::now();
        for _ in 0..10 { plan_robot(&robot, &lr, &c).unwrap(); }
        eprintln!("line {n}: {:?}", (Instant::now() - t0) / 10);
    }
}
