//! Plans that never jump: lines whose wrist point passes over the base z axis (the arm angle's
//! own singularity), exactly and within millimetres, at seeded random orientations and heights,
//! for every strategy. Continuity is judged by doubling the waypoints (a continuous path's
//! largest step halves; a jump's does not), and refusals of the continuous strategy by an
//! independent dense search that joins waypoints through the elbow point.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use swivel::kinematics::{ArmAngleIk, Configuration, JointLimits, Joints, Pose, SrsRobot};
use swivel::planning::{ArmAngleStrategy, LineRequest, Plan, PlanError, plan_line};

use crate::common;

fn plan(req: &LineRequest) -> Result<Plan, PlanError> {
    plan_line(&SrsRobot::LWA, req, &AtomicBool::new(false))
}

fn max_step(plan: &Plan) -> f64 {
    plan.waypoints
        .windows(2)
        .flat_map(|w| (0..7).map(move |j| (w[1].joints[j] - w[0].joints[j]).abs()))
        .fold(0.0, f64::max)
}

/// The doubling test: with twice the intervals between waypoints, a continuous path's largest
/// joint step halves (within 10 % + 1e-3 rad), a jump's does not. A path whose joints move fast
/// for its waypoints may need one more doubling before its steps halve (a jump never gets
/// there), so the test allows that: the steps must shrink at the first doubling and halve at
/// the second. Returns the largest steps at n and 2n - 1 waypoints.
fn assert_continuous(name: &str, req: &LineRequest) -> (f64, f64) {
    let steps: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|m| {
            let mut r = req.clone();
            r.waypoints = m * (req.waypoints - 1) + 1;
            let p = plan(&r).unwrap_or_else(|e| panic!("{name} at {} waypoints: {e}", r.waypoints));
            max_step(&p)
        })
        .collect();
    let (a, b, c) = (steps[0], steps[1], steps[2]);
    let halves = |x: f64, y: f64| y <= 0.55 * x + 1e-3;
    assert!(
        halves(a, b) || (b <= 0.75 * a + 1e-3 && halves(b, c)),
        "{name}: largest joint steps {a:.4}, {b:.4}, {c:.4} rad at {}, {}, {} waypoints",
        req.waypoints,
        2 * req.waypoints - 1,
        4 * req.waypoints - 3
    );
    (a, b)
}

fn identity() -> Matrix3<f64> {
    Matrix3::identity()
}

/// The line: the flange over the shoulder, wrist point through the base z axis.
fn over_the_base() -> LineRequest {
    LineRequest::new(
        Pose::new(identity(), Vector3::new(-0.1, 0.0, 0.8824)),
        Pose::new(identity(), Vector3::new(0.1, 0.0, 0.8824)),
    )
}

#[test]
fn the_line_over_the_base_plans_without_a_jump() {
    let req = over_the_base();
    let (a, _) = assert_continuous("over the base", &req);
    assert!(a < 0.1, "largest step {a}");
    // The reference search agrees that a path exists (so it can tell one from none).
    let c = plan(&req).unwrap().configuration;
    assert!(reference_path_exists(&req, c, 201, 720, 0.2));
    let mut more = req.clone();
    more.waypoints = 101;
    assert_continuous("over the base, 101", &more);
}

/// Seeded lines whose wrist point passes through the base z axis or within `miss` of it, at
/// random orientations (held along the line) and heights.
fn lines_over_the_shoulder(seed: u64, count: usize, miss: f64) -> Vec<LineRequest> {
    let robot = SrsRobot::LWA;
    let wt = robot.links().wrist_tool;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let axis = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let r = Rotation3::new(axis.normalize() * rng.random_range(0.0..PI)).into_inner();
            let height = rng.random_range(0.25..0.6);
            let heading = rng.random_range(-PI..PI);
            let half = rng.random_range(0.03..0.15);
            let offset = rng.random_range(-miss..=miss);
            let along = Vector3::new(heading.cos(), heading.sin(), 0.0);
            let across = Vector3::new(-heading.sin(), heading.cos(), 0.0);
            let centre = Vector3::new(0.0, 0.0, 0.3 + height) + across * offset;
            let flange = |w: Vector3<f64>| Pose::new(r, w + r.column(2) * wt);
            LineRequest::new(flange(centre - along * half), flange(centre + along * half))
        })
        .collect()
}

/// An independent reference for "no continuous path exists": `n` samples along the line, the
/// circle of elbow points at each on a grid of `cells` arm angles, a cell linked to the cells of
/// the next sample around the one whose elbow point is nearest (found from the elbow point, not
/// from the arm angle), when no joint steps by more than `max_step` and both are within the
/// limits. Returns whether some path reaches the end in the one configuration.
fn reference_path_exists(
    req: &LineRequest,
    c: Configuration,
    n: usize,
    cells: usize,
    max_step: f64,
) -> bool {
    let robot = SrsRobot::LWA;
    let limits: &JointLimits = robot.limits();
    let pose_at = |s: f64| {
        let p = req.start.position + (req.goal.position - req.start.position) * s;
        Pose::new(req.start.rotation, p)
    };
    let cell = 2.0 * PI / cells as f64;
    let angle = |i: usize| -PI + (i as f64 + 0.5) * cell;
    let ok = |q: &Joints| (0..7).all(|j| limits.contains(j, q[j]) && q[j].abs() < PI - 1e-6);
    let step = |a: &Joints, b: &Joints| (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f64::max);
    let mut prev: Option<(ArmAngleIk, Vec<Option<Joints>>)> = None;
    let mut alive = vec![true; cells];
    for k in 0..n {
        let Ok(ik) = ArmAngleIk::new(&robot, &pose_at(k as f64 / (n - 1) as f64)) else {
            return false;
        };
        let here: Vec<Option<Joints>> = (0..cells)
            .map(|i| Some(ik.solve(angle(i), c)).filter(ok))
            .collect();
        let mut next = vec![false; cells];
        match &prev {
            None => {
                for i in 0..cells {
                    next[i] = here[i].is_some();
                }
            }
            Some((pik, pq)) => {
                for i in 0..cells {
                    let (true, Some(qa)) = (alive[i], pq[i]) else {
                        continue;
                    };
                    let psi = ik.arm_angle_of_elbow(&pik.elbow(angle(i)));
                    let centre = ((psi + PI) / cell - 0.5).round() as isize;
                    for d in -6..=6 {
                        let j = (centre + d).rem_euclid(cells as isize) as usize;
                        if let Some(qb) = here[j] {
                            if step(&qa, &qb) <= max_step {
                                next[j] = true;
                            }
                        }
                    }
                }
            }
        }
        // Spread along the circle at this sample, both ways round, through neighbouring cells
        // joined without a jump.
        for forward in [true, false] {
            for i in 0..2 * cells {
                let (a, b) = if forward {
                    (i % cells, (i + 1) % cells)
                } else {
                    ((2 * cells - i) % cells, (2 * cells - i - 1) % cells)
                };
                if let (true, Some(qa), Some(qb)) = (next[a], here[a], here[b]) {
                    if step(&qa, &qb) <= max_step {
                        next[b] = true;
                    }
                }
            }
        }
        if !next.iter().any(|&x| x) {
            return false;
        }
        alive = next;
        prev = Some((ik, here));
    }
    true
}

fn strategies() -> [(&'static str, ArmAngleStrategy); 4] {
    [
        ("continuous", ArmAngleStrategy::Continuous { start: None }),
        ("max_margin", ArmAngleStrategy::MaxMargin),
        ("fraction 1/3", ArmAngleStrategy::Fraction(1.0 / 3.0)),
        ("fixed 1.0", ArmAngleStrategy::Fixed(1.0)),
    ]
}

fn over_the_shoulder(seed: u64, miss: f64) {
    let mut planned = 0;
    for (i, line) in lines_over_the_shoulder(seed, 12, miss)
        .into_iter()
        .enumerate()
    {
        for (name, strategy) in strategies() {
            let mut req = line.clone();
            req.strategy = strategy;
            let name = format!("line {i} ({name})");
            match plan(&req) {
                Ok(p) => {
                    planned += 1;
                    assert_continuous(&name, &req);
                    if matches!(strategy, ArmAngleStrategy::Continuous { .. }) {
                        assert!(
                            reference_path_exists(&req, p.configuration, 201, 720, 0.2),
                            "{name}: the reference search finds no path in {}",
                            p.configuration
                        );
                    }
                }
                Err(e) => {
                    let known = [
                        "band_closed",
                        "discontinuous",
                        "fixed_arm_angle_infeasible",
                        "elbow_limit",
                        "out_of_reach",
                    ];
                    assert!(known.contains(&e.code()), "{name}: {e}");
                    if matches!(strategy, ArmAngleStrategy::Continuous { .. })
                        && !matches!(
                            e,
                            PlanError::OutOfReach { .. } | PlanError::ElbowLimit { .. }
                        )
                    {
                        for c in Configuration::ALL {
                            assert!(
                                !reference_path_exists(&req, c, 201, 720, 0.2),
                                "{name}: refused ({e}) but the reference search joins {c}"
                            );
                        }
                    }
                }
            }
        }
    }
    assert!(planned > 12, "only {planned} plans");
}

#[test]
fn lines_exactly_over_the_shoulder_never_jump() {
    over_the_shoulder(9, 0.0);
}

#[test]
fn lines_within_millimetres_of_the_shoulder_never_jump() {
    over_the_shoulder(10, 0.003);
}

#[test]
fn over_the_shoulder_the_default_plan_keeps_its_steps_small() {
    // With 400 waypoints no joint moves more than 0.1 rad between two, wherever a path with
    // steps under 0.15 rad at 200 waypoints exists (the reference search says where).
    let mut checked = 0;
    for (i, line) in lines_over_the_shoulder(11, 12, 0.003)
        .into_iter()
        .enumerate()
    {
        let mut req = line.clone();
        req.waypoints = 400;
        let Ok(p) = plan(&req) else {
            continue;
        };
        let exists = Configuration::ALL
            .into_iter()
            .any(|c| reference_path_exists(&line, c, 200, 720, 0.15));
        if exists {
            checked += 1;
            assert!(max_step(&p) <= 0.1, "line {i}: step {}", max_step(&p));
        }
        assert!(p.summary.min_singularity_measure > 0.0, "line {i}");
    }
    assert!(checked >= 6, "only {checked} lines checked");
}

#[test]
fn a_goal_where_the_band_is_closing_is_reached_without_a_swing() {
    // The thesis' table 5.2 limits between two poses of the arm: the band closes at joint 6
    // at s = 0.8299 of this line. A goal just before that (its band a sliver) once sent the
    // continuous strategy's exact fallback after the band's middle, which leaps where a limit
    // cuts into the arc: a swing of 0.6 rad in the arm angle between two waypoints, or a
    // refusal as discontinuous, depending on the number of waypoints.
    let robot = SrsRobot::LWA_TABLE_5_2;
    let (a, b) = common::closing_band_poses();
    let goal = Pose::new(a.rotation, a.position + 0.8298 * (b.position - a.position));
    let mut req = LineRequest::new(a, goal);
    req.duration = Some(2.0);
    let plan_at = |n: usize| {
        let mut r = req.clone();
        r.waypoints = n;
        plan_line(&robot, &r, &AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("{n} waypoints: {e}"))
    };
    let plans: Vec<Plan> = [100, 199, 397, 793].map(plan_at).into();
    for pair in plans.windows(2) {
        let (x, y) = (max_step(&pair[0]), max_step(&pair[1]));
        assert!(y <= 0.55 * x + 1e-3, "steps {x} then {y}: not halving");
    }
    // The speeds are the path's, not the waypoints': the same at every count.
    let fastest = |p: &Plan| {
        p.summary
            .max_joint_velocity
            .iter()
            .copied()
            .fold(0.0, f64::max)
    };
    let (first, last) = (fastest(&plans[0]), fastest(&plans[3]));
    assert!(
        last < 10.0 && (last - first).abs() < 0.1 * first,
        "{first} {last}"
    );
}
