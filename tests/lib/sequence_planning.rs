//! Motion sequences in the planning library: every limit respected at every sample (the
//! returned derivatives and the joints' central differences), joints continuous through the
//! stops (doubling the sampling rate halves the steps), LIN durations against an independent
//! phase-plane reference on a fine grid, PTP joints that start and stop together in the
//! slowest joint's minimum time, failures located on their segment, and a line over the
//! shoulder singularity inside a sequence.

use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{Configuration, ElbowConstraints, Joints, Pose, Robot, SrsRobot};
use swivel::planning::{
    ArmAngleStrategy, Limits, LineRequest, LineTiming, PlanError, RateLimits, Segment, SegmentKind,
    SequenceError, SequencePlan, SequenceRequest, StopMargin, Target, TimeLaw, plan_line,
    plan_robot, plan_sequence,
};

use crate::common;
use common::assert_sequence_within_limits;

const LIMITS: RateLimits = RateLimits {
    velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
    acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
};

const HOME: Joints = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];

fn robot() -> Robot {
    Robot::from(SrsRobot::LWA)
}

fn moved(pose: &Pose, dx: f64, dy: f64, dz: f64) -> Pose {
    Pose::new(pose.rotation, pose.position + Vector3::new(dx, dy, dz))
}

/// Pick and place: down, up, across (PTP), down, up.
fn pick_and_place(sample_time: f64) -> SequenceRequest {
    let robot = robot();
    let pick = robot.tcp_pose(&HOME);
    let place = moved(&pick, -0.25, 0.1, 0.0);
    SequenceRequest {
        start: Target::Joints(HOME),
        segments: vec![
            Segment::Lin {
                goal: Target::Pose(moved(&pick, 0.0, 0.0, -0.12)),
                blend_radius: None,
            },
            Segment::Lin {
                goal: Target::Pose(pick),
                blend_radius: None,
            },
            Segment::Ptp {
                goal: Target::Pose(place),
                configuration: None,
            },
            Segment::Lin {
                goal: Target::Pose(moved(&place, 0.0, 0.0, -0.12)),
                blend_radius: None,
            },
            Segment::Lin {
                goal: Target::Pose(place),
                blend_radius: None,
            },
        ],
        limits: LIMITS,
        jerk: None,
        cartesian: Default::default(),
        sample_time,
        elbow_constraints: ElbowConstraints::none(),
        arm_angle: ArmAngleStrategy::default(),
        allow_partial: false,
        stop_margin: StopMargin::default(),
    }
}

fn plan(req: &SequenceRequest) -> Result<SequencePlan, SequenceError> {
    plan_sequence(&robot(), req, &AtomicBool::new(false))
}

#[test]
fn pick_and_place_respects_every_limit_at_every_sample() {
    let dt = 0.004;
    let plan = plan(&pick_and_place(dt)).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, dt);
    let w = &plan.waypoints;
    assert_eq!(w[0].waypoint.joints, HOME);
    // Evenly spaced, strictly increasing times; segments in order, each ending at rest.
    for (k, pair) in w.windows(2).enumerate() {
        let step = pair[1].waypoint.t - pair[0].waypoint.t;
        assert!((step - dt).abs() < 1e-9, "{k}: {step}");
        assert!(pair[1].segment >= pair[0].segment);
        assert_eq!(pair[1].waypoint.index, k + 1);
    }
    assert_eq!(plan.segments.len(), 5);
    for (i, s) in plan.segments.iter().enumerate() {
        let last = &w[s.last_waypoint];
        assert_eq!(last.segment, i);
        assert_eq!(last.waypoint.velocities, [0.0; 7], "segment {i} stops");
        assert!((last.waypoint.t - s.end_time).abs() < 1e-12);
        assert!(s.end_time - s.start_time >= s.optimal_duration - 1e-12);
        // Rounded up to whole samples, and then some only if a sample exceeded a limit.
        assert!(s.end_time - s.start_time < s.optimal_duration * 1.01 + dt);
        if i > 0 {
            assert_eq!(s.first_waypoint, plan.segments[i - 1].last_waypoint);
        }
    }
    assert_eq!(plan.segments[2].kind, SegmentKind::Ptp);
    assert!((plan.duration - w[w.len() - 1].waypoint.t).abs() < 1e-12);
    // Every LIN's TCP is on its line, its goal reached.
    let robot = robot();
    for (i, s) in plan.segments.iter().enumerate() {
        let (a, b) = (
            w[s.first_waypoint].waypoint.pose.position,
            w[s.last_waypoint].waypoint.pose.position,
        );
        if s.kind != SegmentKind::Lin {
            continue;
        }
        let u = (b - a).normalize();
        for sw in &w[s.first_waypoint..=s.last_waypoint] {
            let p = robot.tcp_pose(&sw.waypoint.joints).position;
            let off = ((p - a) - u * (p - a).dot(&u)).norm();
            assert!(off < 1e-9, "segment {i}: {off} m off its line");
        }
    }
    let place = moved(&robot.tcp_pose(&HOME), -0.25, 0.1, 0.0);
    let (dp, dr) = robot
        .tcp_pose(&w[w.len() - 1].waypoint.joints)
        .distance(&place);
    assert!(dp < 1e-9 && dr < 1e-9);
}

#[test]
fn doubling_the_sampling_rate_halves_the_joint_steps() {
    let coarse = plan(&pick_and_place(0.004)).unwrap();
    let fine = plan(&pick_and_place(0.002)).unwrap();
    let (a, b) = (coarse.summary.max_joint_step, fine.summary.max_joint_step);
    assert!(b < 0.55 * a && b > 0.45 * a, "{a} then {b}");
    assert_sequence_within_limits(&fine, &LIMITS, 0.002);
    // The same motion: the durations agree to the rounding of whole samples.
    assert!((coarse.duration - fine.duration).abs() < 5.0 * 0.004);
}

/// The phase-plane reference for one LIN, independent of the reachability sets: the line's
/// joint path on 4001 grid points, integrated forward at the largest admissible path
/// acceleration under the maximum velocity curve and backward at the largest deceleration.
fn reference_duration(from: Joints, goal: &Pose) -> f64 {
    let robot = robot();
    let n = 4001;
    let mut req = LineRequest::new(robot.tcp_pose(&from), *goal);
    req.start_joints = Some(from);
    req.timing = LineTiming::Law(TimeLaw::Linear);
    req.duration = Some(1.0);
    req.waypoints = n;
    let line = plan_robot(&robot, &req, &AtomicBool::new(false)).unwrap();
    let delta = 1.0 / (n - 1) as f64;
    let w = &line.waypoints;
    let range = |k: usize, x: f64| {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for j in 0..7 {
            let (d1, d2, a) = (
                w[k].velocities[j],
                w[k].accelerations[j],
                LIMITS.acceleration[j],
            );
            if d1.abs() < 1e-12 {
                continue;
            }
            let (l, h) = ((-a - d2 * x) / d1, (a - d2 * x) / d1);
            lo = lo.max(l.min(h));
            hi = hi.min(l.max(h));
        }
        (lo, hi)
    };
    let mvc: Vec<f64> = (0..n)
        .map(|k| {
            let v = (0..7)
                .map(|j| (LIMITS.velocity[j] / w[k].velocities[j]).powi(2))
                .fold(f64::INFINITY, f64::min);
            let feasible = |x: f64| range(k, x).0 <= range(k, x).1;
            if feasible(v) {
                return v;
            }
            let (mut a, mut b) = (0.0, v);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                if feasible(m) { a = m } else { b = m }
            }
            a
        })
        .collect();
    let mut x = vec![0.0; n];
    for k in 0..n - 1 {
        x[k + 1] = (x[k] + 2.0 * delta * range(k, x[k]).1)
            .min(mvc[k + 1])
            .max(0.0);
    }
    x[n - 1] = 0.0;
    for k in (0..n - 1).rev() {
        x[k] = x[k].min(x[k + 1] - 2.0 * delta * range(k + 1, x[k + 1]).0);
    }
    (0..n - 1)
        .map(|k| 2.0 * delta / (x[k].sqrt() + x[k + 1].sqrt()))
        .sum()
}

#[test]
fn a_lin_takes_the_phase_plane_optimum_within_two_percent() {
    let robot = robot();
    let start = robot.tcp_pose(&HOME);
    // A long line with a turn of the orientation: the joints' rates vary along it.
    let goal = Pose::new(
        nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.6).into_inner() * start.rotation,
        start.position + Vector3::new(-0.3, 0.2, 0.05),
    );
    let req = SequenceRequest {
        sample_time: 0.001,
        ..SequenceRequest::new(
            Target::Joints(HOME),
            vec![Segment::Lin {
                goal: Target::Pose(goal),
                blend_radius: None,
            }],
            LIMITS,
        )
    };
    let plan = plan(&req).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, 0.001);
    let reference = reference_duration(HOME, &goal);
    let optimal = plan.segments[0].optimal_duration;
    assert!(
        (optimal - reference).abs() < 0.02 * reference,
        "{optimal} s against the phase plane's {reference} s"
    );
    assert!((plan.duration - reference).abs() < 0.02 * reference + 0.001);
}

#[test]
fn a_time_optimal_line_of_the_model_takes_the_phase_plane_optimum_with_its_tool() {
    // `plan_line` (the model's base, the request's tool) used to time such a line by the
    // default trapezoid and say nothing: now it is a sequence of one LIN, as `plan_robot`'s.
    let model = SrsRobot::LWA;
    let start = robot().tcp_pose(&HOME);
    let goal = Pose::new(
        nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.6).into_inner() * start.rotation,
        start.position + Vector3::new(-0.3, 0.2, 0.05),
    );
    let no_tool = LineRequest {
        timing: LineTiming::TimeOptimal,
        start_joints: Some(HOME),
        waypoints: 401,
        limits: Limits {
            velocity: Some(LIMITS.velocity),
            acceleration: Some(LIMITS.acceleration),
            ..Limits::default()
        },
        ..LineRequest::new(start, goal)
    };
    let plan = plan_line(&model, &no_tool, &AtomicBool::new(false)).unwrap();
    let reference = reference_duration(HOME, &goal);
    assert!(
        (plan.duration - reference).abs() < 0.02 * reference,
        "{} s against the phase plane's {reference} s",
        plan.duration
    );
    // A 0.1 m tool along the flange's z: the waypoints are the tool's on the same line.
    let tool = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, 0.1));
    let tooled = LineRequest {
        tool,
        ..no_tool.clone()
    }
    .from_start_joints(&model, HOME);
    let plan = plan_line(&model, &tooled, &AtomicBool::new(false)).unwrap();
    let (a, b) = (tooled.start.position, tooled.goal.position);
    for w in &plan.waypoints {
        let p = swivel::kinematics::flange_pose(&model, &w.joints)
            .compose(&tool)
            .position;
        let along = (p - a).dot(&(b - a)) / (b - a).norm_squared();
        assert!(
            (a + along * (b - a) - p).norm() < 1e-6,
            "{p:?} off the line"
        );
        for j in 0..7 {
            assert!(w.velocities[j].abs() <= LIMITS.velocity[j] * (1.0 + 1e-6));
        }
    }
    let steps: Vec<f64> = plan.waypoints.windows(2).map(|w| w[1].t - w[0].t).collect();
    assert!(
        steps.iter().all(|dt| (dt - steps[0]).abs() < 1e-9),
        "evenly in time"
    );
}

#[test]
fn a_slow_time_optimal_line_is_planned_on_its_waypoints_not_refused_for_samples() {
    // At 0.9 mm/s the thesis' X line (0.4 m) takes ~445 s: 111 000 samples at a sequence's
    // default sample time, but a line has only its 100 waypoints.
    let robot = robot();
    let at = |x: f64| Pose::new(Matrix3::identity(), Vector3::new(x, -0.6, 0.3));
    let mut limits = Limits {
        velocity: Some(LIMITS.velocity),
        acceleration: Some(LIMITS.acceleration),
        ..Limits::default()
    };
    limits.cartesian.velocity = Some(0.0009);
    let req = LineRequest {
        timing: LineTiming::TimeOptimal,
        limits,
        ..LineRequest::new(at(0.2), at(-0.2))
    };
    let plan = plan_robot(&robot, &req, &AtomicBool::new(false)).unwrap();
    assert_eq!(plan.waypoints.len(), 100);
    let least = 0.4 / 0.0009;
    assert!(
        plan.duration >= least && plan.duration < 1.01 * least,
        "{} s against the {least} s of the TCP's limit",
        plan.duration
    );
    for w in plan.waypoints.windows(2) {
        let speed = (w[1].pose.position - w[0].pose.position).norm() / (w[1].t - w[0].t);
        assert!(speed <= 0.0009 * (1.0 + 1e-6), "{speed} m/s");
    }
}

/// One joint's minimum time from rest to rest: a trapezoid or a triangle.
fn minimum_time(d: f64, v: f64, a: f64) -> f64 {
    let d = d.abs();
    if d * a >= v * v {
        d / v + v / a
    } else {
        2.0 * (d / a).sqrt()
    }
}

#[test]
fn a_ptp_moves_every_joint_together_in_the_slowest_joints_minimum_time() {
    let goal = [-0.6, 0.3, 0.4, 1.9, -0.5, 0.2, 1.4];
    let req = SequenceRequest::new(
        Target::Joints(HOME),
        vec![Segment::Ptp {
            goal: Target::Joints(goal),
            configuration: None,
        }],
        LIMITS,
    );
    let plan = plan(&req).unwrap();
    assert_sequence_within_limits(&plan, &LIMITS, 0.004);
    let w = &plan.waypoints;
    let slowest = (0..7)
        .map(|j| {
            minimum_time(
                goal[j] - HOME[j],
                LIMITS.velocity[j],
                LIMITS.acceleration[j],
            )
        })
        .fold(0.0, f64::max);
    assert!(plan.duration >= slowest && plan.duration < slowest + 0.004);
    assert_eq!(w[w.len() - 1].waypoint.joints, goal);
    // All start together and stop together.
    for j in 0..7 {
        assert!(w[1].waypoint.velocities[j].abs() > 0.0, "joint {j} starts");
        assert!(
            w[w.len() - 2].waypoint.velocities[j].abs() > 0.0,
            "joint {j} is still moving"
        );
        // Each joint moves one way only: it stays between its start and goal.
        for sw in w {
            let q = sw.waypoint.joints[j];
            assert!(q >= HOME[j].min(goal[j]) - 1e-12 && q <= HOME[j].max(goal[j]) + 1e-12);
        }
    }
}

#[test]
fn a_ptp_to_a_pose_in_another_configuration_gets_there() {
    let robot = robot();
    let goal_joints = [0.5, -0.7, 0.3, 1.1, -0.2, 0.8, 0.0];
    let goal = robot.tcp_pose(&goal_joints);
    let wanted = Configuration::of(&goal_joints);
    let req = SequenceRequest::new(
        Target::Joints(HOME),
        vec![Segment::Ptp {
            goal: Target::Pose(goal),
            configuration: Some(wanted),
        }],
        LIMITS,
    );
    let plan = plan(&req).unwrap();
    let last = &plan.waypoints[plan.waypoints.len() - 1].waypoint;
    let (dp, dr) = robot.tcp_pose(&last.joints).distance(&goal);
    assert!(dp < 1e-9 && dr < 1e-9, "{dp} {dr}");
    assert_eq!(Configuration::of(&last.joints), wanted);
    assert_eq!(plan.segments[0].configuration, wanted);
    assert_sequence_within_limits(&plan, &LIMITS, 0.004);
}

#[test]
fn failures_name_their_segment() {
    let robot = robot();
    let pick = robot.tcp_pose(&HOME);
    // The second LIN leaves the reach.
    let mut req = pick_and_place(0.004);
    req.segments[1] = Segment::Lin {
        goal: Target::Pose(moved(&pick, 2.0, 0.0, 0.0)),
        blend_radius: None,
    };
    match plan(&req) {
        Err(SequenceError::Segment {
            segment: 1,
            error: PlanError::OutOfReach { .. },
        }) => {}
        other => panic!("{other:?}"),
    }
    // A LIN cannot change the configuration: only a PTP can. A PTP that names none arrives in
    // the one the LIN after it goes on in (issue 23 point 2); one that names another is where
    // the LIN is refused.
    let mut req = pick_and_place(0.004);
    let lin_goal = [0.5, -0.7, 0.3, 1.1, -0.2, 0.8, 0.0];
    req.segments[3] = Segment::Lin {
        goal: Target::Joints(lin_goal),
        blend_radius: None,
    };
    let chosen = plan(&req).expect("the PTP arrives where the LIN goes on");
    assert_eq!(
        chosen.segments[2].configuration,
        swivel::kinematics::Configuration::of(&lin_goal)
    );
    let Segment::Ptp { configuration, .. } = &mut req.segments[2] else {
        panic!("segment 2 is a PTP");
    };
    *configuration = Some(plan(&pick_and_place(0.004)).unwrap().segments[2].configuration);
    assert_ne!(*configuration, Some(chosen.segments[2].configuration));
    match plan(&req) {
        Err(SequenceError::Segment {
            segment: 3,
            error: PlanError::ConfigurationMismatch { .. },
        }) => {}
        other => panic!("{other:?}"),
    }
    // A PTP to a pose out of reach.
    let mut req = pick_and_place(0.004);
    req.segments[2] = Segment::Ptp {
        goal: Target::Pose(moved(&pick, 0.0, 0.0, 2.0)),
        configuration: None,
    };
    match plan(&req) {
        Err(e @ SequenceError::GoalUnreachable { segment: 2, .. }) => {
            assert_eq!(e.code(), "goal_unreachable");
        }
        other => panic!("{other:?}"),
    }
    // Goal joints outside the limits are the segment's infeasible goal, and point at
    // themselves.
    let mut req = pick_and_place(0.004);
    req.segments[2] = Segment::Ptp {
        goal: Target::Joints([0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.0]),
        configuration: None,
    };
    match plan(&req) {
        Err(SequenceError::Segment {
            segment: 2,
            error: PlanError::GoalInfeasible(why),
        }) => {
            assert_eq!(why.member.as_deref(), Some("segments/2/goal/joints"));
            assert_eq!(why.joints, vec![4]);
        }
        other => panic!("{other:?}"),
    }
    let req = pick_and_place(0.0);
    assert!(
        matches!(plan(&req), Err(SequenceError::Invalid { what, .. }) if what == "sample_time")
    );
}

#[test]
fn a_sequence_over_the_shoulder_singularity_stays_continuous_and_within_limits() {
    // The wrist point through the base z axis (the arm angle's own singularity), there and
    // back, then a PTP home.
    let a = Pose::new(Matrix3::identity(), Vector3::new(-0.1, 0.0, 0.8824));
    let b = Pose::new(Matrix3::identity(), Vector3::new(0.1, 0.0, 0.8824));
    let req = |dt: f64| SequenceRequest {
        sample_time: dt,
        ..SequenceRequest::new(
            Target::Pose(a),
            vec![
                Segment::Lin {
                    goal: Target::Pose(b),
                    blend_radius: None,
                },
                Segment::Lin {
                    goal: Target::Pose(a),
                    blend_radius: None,
                },
                Segment::Ptp {
                    goal: Target::Joints(HOME),
                    configuration: None,
                },
            ],
            LIMITS,
        )
    };
    let coarse = plan(&req(0.004)).unwrap();
    let fine = plan(&req(0.002)).unwrap();
    assert_sequence_within_limits(&coarse, &LIMITS, 0.004);
    assert_sequence_within_limits(&fine, &LIMITS, 0.002);
    let (x, y) = (coarse.summary.max_joint_step, fine.summary.max_joint_step);
    assert!(y < 0.55 * x, "{x} then {y}");
    let robot = robot();
    let (dp, _) = robot
        .tcp_pose(
            &coarse.waypoints[coarse.segments[0].last_waypoint]
                .waypoint
                .joints,
        )
        .distance(&b);
    assert!(dp < 1e-9);
}

#[test]
fn a_line_at_given_path_parameters_has_the_joints_and_rates_of_the_line_there() {
    // The linear law at 41 waypoints puts them at s = k / 40; the same s given explicitly must
    // give the same joints and rates (the joint path is a function of s alone).
    let robot = robot();
    let goal = moved(&robot.tcp_pose(&HOME), -0.2, 0.1, 0.05);
    let mut even = LineRequest::new(robot.tcp_pose(&HOME), goal);
    even.start_joints = Some(HOME);
    even.timing = LineTiming::Law(TimeLaw::Linear);
    even.duration = Some(1.0);
    even.waypoints = 41;
    let given = even
        .clone()
        .at_path_parameters((0..=40).map(|k| k as f64 / 40.0).collect());
    let cancel = AtomicBool::new(false);
    let (a, b) = (
        plan_robot(&robot, &even, &cancel).unwrap(),
        plan_robot(&robot, &given, &cancel).unwrap(),
    );
    for (x, y) in a.waypoints.iter().zip(&b.waypoints) {
        assert_eq!(x.s, y.s);
        for j in 0..7 {
            assert!((x.joints[j] - y.joints[j]).abs() < 1e-12);
            assert!((x.velocities[j] - y.velocities[j]).abs() < 1e-9);
        }
    }
    // Uneven ones too, and the checks refuse what is not strictly increasing from 0 to 1.
    let squares: Vec<f64> = (0..=40).map(|k| (k as f64 / 40.0).powi(2)).collect();
    let uneven = even.clone().at_path_parameters(squares.clone());
    let p = plan_robot(&robot, &uneven, &cancel).unwrap();
    assert_eq!(p.waypoints.len(), 41);
    assert!(p.waypoints.iter().zip(&squares).all(|(w, s)| w.s == *s));
    for bad in [
        vec![0.0, 0.5, 0.5, 1.0],
        vec![0.1, 0.5, 1.0],
        vec![0.0, 0.5, 0.9],
    ] {
        let req = even.clone().at_path_parameters(bad);
        assert!(matches!(
            plan_robot(&robot, &req, &cancel),
            Err(PlanError::Invalid { what, .. }) if what == "path_parameters"
        ));
    }
}

#[test]
fn a_lin_to_where_the_robot_is_stays_still() {
    let robot = robot();
    let here = robot.tcp_pose(&HOME);
    let mut req = pick_and_place(0.004);
    let down = Segment::Lin {
        goal: Target::Pose(moved(&here, 0.0, 0.0, -0.12)),
        blend_radius: None,
    };
    req.segments = vec![
        Segment::Lin {
            goal: Target::Joints(HOME),
            blend_radius: None,
        },
        Segment::Lin {
            goal: Target::Pose(here),
            blend_radius: None,
        },
        down,
    ];
    let still = plan(&req).unwrap();
    req.segments = vec![down];
    let moving = plan(&req).unwrap();
    assert_eq!(still.duration, moving.duration);
    for s in &still.segments[..2] {
        assert_eq!(s.kind, SegmentKind::Lin);
        assert_eq!(s.end_time, 0.0);
        for w in &still.waypoints[s.first_waypoint..=s.last_waypoint] {
            assert_eq!(w.waypoint.joints, HOME);
            assert_eq!(w.waypoint.velocities, [0.0; 7]);
        }
    }
    let n = still.waypoints.len();
    assert_eq!(n, moving.waypoints.len());
    assert_eq!(
        still.waypoints[n - 1].waypoint.joints,
        moving.waypoints[n - 1].waypoint.joints
    );
}
