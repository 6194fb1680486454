//! The continuous strategy's arm angle is smooth along the path: on the thesis' X line the
//! joints' accelerations change little from one waypoint to the next (no sawtooth at the
//! knots), and a jerk-limited LIN takes close to the least time any timing of its joints could,
//! a bound computed here joint by joint from the limits alone.

use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Vector3};
use swivel::kinematics::{Joints, Pose, Robot, SrsRobot};
use swivel::planning::{
    LineRequest, LineTiming, RateLimits, Segment, SequencePlan, SequenceRequest, Target, TimeLaw,
    plan_line, plan_sequence,
};

const LIMITS: RateLimits = RateLimits {
    velocity: [1.5, 1.5, 1.7, 2.2, 2.4, 3.1, 3.1],
    acceleration: [3.0, 3.0, 4.0, 5.0, 6.0, 8.0, 8.0],
};
const JERK: Joints = [15.0, 15.0, 20.0, 25.0, 30.0, 40.0, 40.0];
const HOME: Joints = [0.3, 0.8, -0.2, 1.2, 0.4, 0.9, 0.1];

/// Per joint, the largest change of acceleration between neighbouring waypoints of the
/// thesis' X line at 1000 waypoints under `law`, as a fraction of the range of that joint's
/// accelerations over the plan.
fn acceleration_steps(law: TimeLaw) -> [f64; 7] {
    let i = Matrix3::identity();
    let mut req = LineRequest::new(
        Pose::new(i, Vector3::new(0.2, -0.6, 0.3)),
        Pose::new(i, Vector3::new(-0.2, -0.6, 0.3)),
    );
    req.waypoints = 1000;
    req.timing = LineTiming::Law(law);
    let plan = plan_line(&SrsRobot::LWA, &req, &AtomicBool::new(false)).unwrap();
    std::array::from_fn(|j| {
        let a: Vec<f64> = plan.waypoints.iter().map(|w| w.accelerations[j]).collect();
        let range =
            a.iter().copied().fold(f64::MIN, f64::max) - a.iter().copied().fold(f64::MAX, f64::min);
        let step = a
            .windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0, f64::max);
        step / range
    })
}

#[test]
fn the_x_line_accelerations_have_no_sawtooth() {
    // Under laws whose d2s/dt2 is continuous (the trapezoid's steps at a third and two thirds
    // of the duration are steps of every joint's acceleration, whatever the path). A spline
    // whose third derivative stepped at the 49 knots put a sawtooth of +-10 deg/s^2 on the
    // +-20 of q3 and q5 here, steps of 10 % of their range from one waypoint to the next.
    for law in [TimeLaw::Quintic, TimeLaw::Linear] {
        let steps = acceleration_steps(law);
        for (j, step) in steps.iter().enumerate() {
            assert!(
                *step <= 0.02,
                "{law:?}: joint {} steps by {:.2} % of its range: {steps:?}",
                j + 1,
                100.0 * step
            );
        }
    }
}

/// The least time in which one joint can move `d` from rest to rest under speed `v`,
/// acceleration `a` and, if given, jerk `j`: accelerate to a peak speed and brake again
/// symmetrically, cruising at `v` between if the distance allows it (the time-optimal
/// profiles of a double and a triple integrator).
fn one_joint_bound(d: f64, v: f64, a: f64, j: Option<f64>) -> f64 {
    // The time and distance to reach speed x from rest, ending with no acceleration.
    let ramp = |x: f64| -> (f64, f64) {
        let t = match j {
            None => x / a,
            Some(j) if x >= a * a / j => x / a + a / j,
            Some(j) => 2.0 * (x / j).sqrt(),
        };
        (t, x * t / 2.0)
    };
    let peak = if 2.0 * ramp(v).1 <= d {
        v
    } else {
        let (mut lo, mut hi) = (0.0, v);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if 2.0 * ramp(mid).1 > d {
                hi = mid
            } else {
                lo = mid
            }
        }
        lo
    };
    let (t, x) = ramp(peak);
    2.0 * t + (d - 2.0 * x) / peak
}

/// One LIN of `length` m straight down from the joints `from`, under LIMITS and `jerk`.
fn lin_down(robot: &Robot, from: Joints, length: f64, jerk: Option<Joints>) -> SequencePlan {
    let top = robot.tcp_pose(&from);
    let goal = Pose::new(top.rotation, top.position - Vector3::new(0.0, 0.0, length));
    let lin = Segment::Lin {
        goal: Target::Pose(goal),
        blend_radius: None,
    };
    let req = SequenceRequest {
        jerk,
        ..SequenceRequest::new(Target::Joints(from), vec![lin], LIMITS)
    };
    plan_sequence(robot, &req, &AtomicBool::new(false)).unwrap()
}

#[test]
fn a_jerk_limited_lin_takes_close_to_the_least_time_its_joints_allow() {
    // The 0.1 m LIN: straight down from where the benches' PTP puts the arm above
    // the pick.
    let robot = Robot::from(SrsRobot::LWA);
    let down = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
    let to_pick = Segment::Ptp {
        goal: Target::Pose(Pose::new(down, Vector3::new(0.5, 0.1, 0.4))),
        configuration: None,
    };
    let ptp = SequenceRequest::new(Target::Joints(HOME), vec![to_pick], LIMITS);
    let above = plan_sequence(&robot, &ptp, &AtomicBool::new(false)).unwrap();
    let from = above.waypoints.last().unwrap().waypoint.joints;
    for start in [from, HOME] {
        let free = lin_down(&robot, start, 0.1, None);
        let limited = lin_down(&robot, start, 0.1, Some(JERK));
        let (q0, q1) = (
            limited.waypoints[0].waypoint.joints,
            limited.waypoints.last().unwrap().waypoint.joints,
        );
        // No timing of these joints can be faster than its slowest joint alone.
        let bound = |jerk: Option<&Joints>| {
            (0..7)
                .map(|j| {
                    let d = (q1[j] - q0[j]).abs();
                    let (v, a) = (LIMITS.velocity[j], LIMITS.acceleration[j]);
                    one_joint_bound(d, v, a, jerk.map(|jk| jk[j]))
                })
                .fold(0.0, f64::max)
        };
        let (free_bound, jerk_bound) = (bound(None), bound(Some(&JERK)));
        assert!(
            free.duration >= free_bound && free.duration <= 1.05 * free_bound,
            "{start:?}: {} without the jerk limit, the bound {free_bound}",
            free.duration
        );
        // A moving average of s(t) with one time scale cannot shape every joint's profile
        // optimally: within a quarter of the bound. The path's own third derivative adds
        // little: its q''' (ds/dt)^3 is about 1 % of the limit where the jerk binds.
        assert!(
            limited.duration >= jerk_bound && limited.duration <= 1.25 * jerk_bound,
            "{start:?}: {} under the jerk limit, the bound {jerk_bound}",
            limited.duration
        );
        // The jerk limit itself, not the path, costs these short LINs half their time again:
        // the least any jerk-limited timing can take is over 1.4 times the plan without it
        // (the joint that decides moves 0.12 to 0.16 rad, in which its acceleration of
        // 3 rad/s^2 needs most of the time the jerk of 15 rad/s^3 takes to build it).
        assert!(jerk_bound > 1.4 * free.duration, "{start:?}: {jerk_bound}");
    }
}
