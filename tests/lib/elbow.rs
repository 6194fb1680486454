//! Elbow constraints against independent truth: the shoulder, elbow and wrist points of forward
//! kinematics, and the distances of points and segments to spheres and planes computed here, on
//! dense samples of the arm angle at seeded random poses of a robot mounted off the origin.

use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3};
use swivel::kinematics::{
    CLEARANCE_SCALE, Cause, Configuration, ElbowConstraint, ElbowConstraints, IntervalSet,
    JointLimits, JointMap, Joints, LinkLengths, Parts, Pose, Robot,
};

/// A small seeded generator (xorshift): the inputs are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn joints(&mut self, limits: &JointLimits) -> Joints {
        std::array::from_fn(|j| self.range(limits.lower[j], limits.upper[j]))
    }
    fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.norm() > 0.2 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }
}

/// The LWA standing on a table in a workcell: base 0.7 m up, turned about z.
fn mounted() -> Robot {
    let base = Pose::new(
        Rotation3::from_euler_angles(0.0, 0.0, 0.8).into_inner(),
        Vector3::new(1.0, -0.5, 0.7),
    );
    Robot::new(
        LinkLengths::LWA,
        JointLimits::TABLE_5_1,
        JointMap::IDENTITY,
        Pose::identity(),
        base,
    )
    .unwrap()
}

/// The distance from `p` to the segment a-b.
fn segment_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let v = b - a;
    let t = ((p - a).dot(&v) / v.dot(&v)).clamp(0.0, 1.0);
    (p - (a + v * t)).norm()
}

/// The truth of one constraint at the robot's joints `q` (arm angle `psi`): its clearance, from
/// forward kinematics' points, in metres (rad for an arm-angle range); >= 0 where it holds.
fn truth(robot: &Robot, c: &ElbowConstraint, q: &Joints, psi: f64) -> f64 {
    let p = robot.forward(q).unwrap().points;
    let (s, e, w) = (p.shoulder, p.elbow, p.wrist);
    match *c {
        ElbowConstraint::Sphere {
            center,
            radius,
            parts,
            clearance,
        } => {
            let mut d = f64::INFINITY;
            if parts.elbow {
                d = d.min((e - center).norm());
            }
            if parts.upper_arm {
                d = d.min(segment_distance(&center, &s, &e));
            }
            if parts.forearm {
                d = d.min(segment_distance(&center, &e, &w));
            }
            d - radius - clearance
        }
        ElbowConstraint::HalfSpace {
            normal,
            offset,
            parts,
            clearance,
        } => {
            // n . x >= d as given (any length of n), in metres.
            let h = |x: &Vector3<f64>| (normal.dot(x) - offset) / normal.norm();
            let mut m = h(&e);
            if parts.upper_arm {
                m = m.min(h(&s));
            }
            if parts.forearm {
                m = m.min(h(&w));
            }
            m - clearance
        }
        ElbowConstraint::ArmAngle { min, max } => {
            let inside = if min <= max {
                psi >= min && psi <= max
            } else {
                psi >= min || psi <= max
            };
            let to = |a: f64| {
                let d = (psi - a).rem_euclid(2.0 * PI);
                d.min(2.0 * PI - d)
            };
            let d = to(min).min(to(max));
            if inside { d } else { -d }
        }
    }
}

/// The elbow point at `psi` in the world, from forward kinematics.
fn elbow_at(robot: &Robot, ik: &swivel::kinematics::ArmAngleIk, psi: f64) -> Vector3<f64> {
    let q = robot.solve(ik, psi, Configuration::PPP);
    robot.forward(&q).unwrap().points.elbow
}

const PARTS: [Parts; 4] = [
    Parts::ELBOW,
    Parts {
        elbow: false,
        upper_arm: true,
        forearm: false,
    },
    Parts {
        elbow: false,
        upper_arm: false,
        forearm: true,
    },
    Parts::LINKS,
];

/// Random constraints that cut the self-motion of the pose `ik` solves: spheres around points
/// near its elbow circle, planes through such points, and an arm-angle range.
fn constraints_near(
    rng: &mut Rng,
    robot: &Robot,
    ik: &swivel::kinematics::ArmAngleIk,
) -> Vec<ElbowConstraint> {
    let mut out = Vec::new();
    for parts in PARTS {
        let e = elbow_at(robot, ik, rng.range(-PI, PI));
        let w = robot
            .forward(&robot.solve(ik, 0.0, Configuration::PPP))
            .unwrap()
            .points
            .wrist;
        // Around the elbow, or around a point of the forearm.
        let centre = if rng.next() < 0.5 {
            e + rng.unit() * 0.05
        } else {
            e + (w - e) * rng.range(0.2, 0.8) + rng.unit() * 0.05
        };
        out.push(ElbowConstraint::Sphere {
            center: centre,
            radius: rng.range(0.03, 0.15),
            parts,
            clearance: if rng.next() < 0.5 { 0.0 } else { 0.02 },
        });
        let n = rng.unit() * rng.range(0.5, 3.0);
        let through = elbow_at(robot, ik, rng.range(-PI, PI));
        out.push(ElbowConstraint::HalfSpace {
            normal: n,
            offset: n.dot(&through) - 0.03,
            parts,
            clearance: if rng.next() < 0.5 { 0.0 } else { 0.01 },
        });
    }
    let (a, b) = (rng.range(-PI, PI), rng.range(-PI, PI));
    out.push(ElbowConstraint::ArmAngle { min: a, max: b });
    out
}

fn ends(sets: &[&IntervalSet]) -> Vec<f64> {
    sets.iter()
        .flat_map(|s| s.intervals().iter().flat_map(|&(lo, hi)| [lo, hi]))
        .collect()
}

/// Every psi of a dense grid (away from the sets' ends): inside each constraint's own set iff it
/// holds (to 1e-9 m); inside the feasible set iff every joint and every constraint holds.
fn dense_check(robot: &Robot, pose: &Pose, items: &[ElbowConstraint], samples: usize) -> usize {
    let world = ElbowConstraints::new(items.to_vec()).unwrap();
    let base = robot.constraints_in_base(&world);
    let ik = robot.ik(pose).unwrap();
    let at = base.at(&ik);
    let mut cut = 0;
    for c in Configuration::ALL {
        let constrained = robot.feasible_set_within(&ik, c, &at);
        let set = &constrained.set;
        assert_eq!(constrained.constraints.len(), items.len());
        let mut all: Vec<&IntervalSet> = constrained.constraints.iter().collect();
        all.extend(set.joints.iter().map(|j| &j.intervals));
        let edges = ends(&all);
        for k in 0..=samples {
            let psi = -PI + 2.0 * PI * k as f64 / samples as f64;
            if edges.iter().any(|e| (psi - e).abs() < 1e-7) {
                continue;
            }
            let q = robot.solve(&ik, psi, c);
            let mut ok = robot.limits().violations(&q).is_empty();
            for (i, item) in items.iter().enumerate() {
                let t = truth(robot, item, &q, psi);
                let own = constrained.constraints[i].contains(psi);
                if own {
                    assert!(
                        t >= -1e-9,
                        "{c} psi {psi}: constraint {i} {item:?} violated by {t}"
                    );
                } else {
                    assert!(
                        t < 0.0,
                        "{c} psi {psi}: constraint {i} {item:?} holds ({t}) outside its set"
                    );
                    cut += 1;
                }
                ok &= t >= 0.0;
            }
            assert_eq!(ok, set.intervals.contains(psi), "{c} psi {psi}");
        }
        // The removed pieces and the set cover the circle, and each piece's causes are exactly
        // what fails at its middle.
        let removed = constrained.removed();
        let covered = set.intervals.measure()
            + removed
                .iter()
                .map(|r| r.interval.1 - r.interval.0)
                .sum::<f64>();
        assert!((covered - 2.0 * PI).abs() < 1e-9, "{c}: covered {covered}");
        for r in &removed {
            let mid = 0.5 * (r.interval.0 + r.interval.1);
            let q = robot.solve(&ik, mid, c);
            let violations: Vec<usize> = robot
                .limits()
                .violations(&q)
                .iter()
                .map(|v| v.joint)
                .collect();
            let mut expected: Vec<Cause> = violations.into_iter().map(Cause::Joint).collect();
            for (i, item) in items.iter().enumerate() {
                if truth(robot, item, &q, mid) < 0.0 {
                    expected.push(Cause::Constraint(i));
                }
            }
            assert_eq!(r.causes, expected, "{c}: removed {:?}", r.interval);
        }
    }
    cut
}

#[test]
fn every_constraint_type_agrees_with_dense_sampling_at_random_poses() {
    let robot = mounted();
    let mut rng = Rng(0x5eed_e1b0);
    let mut cut = 0;
    for _ in 0..12 {
        let q = rng.joints(robot.limits());
        let pose = robot.tcp_pose(&q);
        let ik = robot.ik(&pose).unwrap();
        let items = constraints_near(&mut rng, &robot, &ik);
        cut += dense_check(&robot, &pose, &items, 3000);
    }
    // The constraints did cut: the test saw both sides of them.
    assert!(cut > 10_000, "only {cut} samples were cut");
}

/// The table the robot stands on (its top at z = 0.7 in the world) and a person's head.
fn table_and_head() -> Vec<ElbowConstraint> {
    vec![
        ElbowConstraint::HalfSpace {
            normal: Vector3::new(0.0, 0.0, 1.0),
            offset: 0.8,
            parts: Parts::ELBOW,
            clearance: 0.0,
        },
        ElbowConstraint::Sphere {
            center: Vector3::new(1.35, -0.1, 1.15),
            radius: 0.15,
            parts: Parts::LINKS,
            clearance: 0.05,
        },
    ]
}

#[test]
fn elbow_above_the_table_and_away_from_a_head() {
    let robot = mounted();
    let pose = robot.tcp_pose(&[0.3, 0.9, 0.2, 1.4, -0.3, 0.8, 0.1]);
    let items = table_and_head();
    let cut = dense_check(&robot, &pose, &items, 20_000);
    assert!(cut > 0);
    let world = ElbowConstraints::new(items.clone()).unwrap();
    let base = robot.constraints_in_base(&world);
    let ik = robot.ik(&pose).unwrap();
    let at = base.at(&ik);
    let set = robot.feasible_set_within(&ik, Configuration::PPP, &at);
    let own_sets = &set.constraints;
    let set = &set.set;
    let unconstrained = robot.feasible_set(&ik, Configuration::PPP);
    assert!(!set.intervals.is_empty());
    assert!(set.intervals.measure() < unconstrained.intervals.measure() - 0.1);
    // Both constraints cut something at this pose.
    for own in own_sets {
        assert!(!own.is_full() && !own.is_empty(), "{:?}", own.intervals());
    }
}

#[test]
fn best_arm_angle_maximises_the_smaller_of_margin_and_scaled_clearance() {
    let robot = mounted();
    let mut rng = Rng(77);
    for _ in 0..6 {
        let pose = robot.tcp_pose(&rng.joints(robot.limits()));
        let items = table_and_head();
        let world = ElbowConstraints::new(items.clone()).unwrap();
        let base = robot.constraints_in_base(&world);
        let ik = robot.ik(&pose).unwrap();
        let at = base.at(&ik);
        for c in Configuration::ALL {
            let set = robot.feasible_set_within(&ik, c, &at).set;
            let objective = |psi: f64| {
                let q = robot.solve(&ik, psi, c);
                let clearance = items
                    .iter()
                    .map(|i| CLEARANCE_SCALE * truth(&robot, i, &q, psi))
                    .fold(f64::INFINITY, f64::min);
                robot.limits().min_margin(&q).min(clearance)
            };
            let Some((psi, margin, q)) = robot.best_solution_within(&ik, &set, &at) else {
                assert!(set.intervals.is_empty());
                continue;
            };
            assert!(set.intervals.contains(psi));
            assert_eq!(q, robot.solve(&ik, psi, c));
            assert!((margin - robot.limits().min_margin(&q)).abs() < 1e-12);
            let best = objective(psi);
            for k in 0..=2000 {
                let p = -PI + 2.0 * PI * k as f64 / 2000.0;
                if set.intervals.contains(p) {
                    assert!(objective(p) <= best + 1e-7, "{c}: {p} beats {psi}");
                }
            }
        }
    }
}

#[test]
fn a_constraint_no_arm_angle_meets_empties_the_set() {
    // A half-space the shoulder itself is outside of, for the upper arm: no psi.
    let robot = mounted();
    let pose = robot.tcp_pose(&[0.3, 0.9, 0.2, 1.4, -0.3, 0.8, 0.1]);
    let world = ElbowConstraints::new(vec![ElbowConstraint::HalfSpace {
        normal: Vector3::new(0.0, 0.0, 1.0),
        offset: 2.0,
        parts: Parts::LINKS,
        clearance: 0.0,
    }])
    .unwrap();
    let base = robot.constraints_in_base(&world);
    let ik = robot.ik(&pose).unwrap();
    let at = base.at(&ik);
    for c in Configuration::ALL {
        assert!(
            robot
                .feasible_set_within(&ik, c, &at)
                .set
                .intervals
                .is_empty()
        );
    }
    assert_eq!(
        robot.no_solution_reason_within(&ik, &Configuration::ALL, &at),
        swivel::kinematics::NoSolution::Constraints
    );
}

mod plans {
    use super::*;
    use std::sync::atomic::AtomicBool;
    use swivel::planning::{ArmAngleStrategy, LineRequest, Plan, PlanError, plan_robot};

    fn plan(robot: &Robot, req: &LineRequest) -> Result<Plan, PlanError> {
        plan_robot(robot, req, &AtomicBool::new(false))
    }

    /// A line 0.3 m long that the unconstrained planner can plan.
    fn line(robot: &Robot) -> LineRequest {
        let q0 = [0.3, 0.9, 0.2, 1.4, -0.3, 0.8, 0.1];
        let start = robot.tcp_pose(&q0);
        // Toward the shoulder and sideways: within reach all along.
        let p = robot.forward(&q0).unwrap().points;
        let inward = p.shoulder - p.wrist;
        let side = inward.cross(&Vector3::z()).normalize();
        let goal = Pose::new(start.rotation, start.position + inward * 0.25 + side * 0.15);
        LineRequest::new(start, goal)
    }

    /// The smallest truth of every constraint over the plan's waypoints.
    fn worst(robot: &Robot, plan: &Plan, items: &[ElbowConstraint]) -> f64 {
        plan.waypoints
            .iter()
            .flat_map(|w| {
                items
                    .iter()
                    .map(|c| truth(robot, c, &w.joints, w.arm_angle))
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn every_strategy_keeps_clear_of_an_obstacle_on_the_line() {
        let robot = mounted();
        let free = plan(&robot, &line(&robot)).unwrap();
        // A sphere around the unconstrained plan's elbow halfway, for the whole arm, and the
        // table: the unconstrained plan passes through the sphere.
        let middle = &free.waypoints[free.waypoints.len() / 2];
        let items = vec![
            ElbowConstraint::Sphere {
                center: middle.elbow,
                radius: 0.08,
                parts: Parts::LINKS,
                clearance: 0.02,
            },
            ElbowConstraint::HalfSpace {
                normal: Vector3::new(0.0, 0.0, 1.0),
                offset: 0.8,
                parts: Parts::ELBOW,
                clearance: 0.0,
            },
        ];
        assert!(worst(&robot, &free, &items[..1]) < -0.05);
        for strategy in [
            ArmAngleStrategy::Continuous { start: None },
            ArmAngleStrategy::MaxMargin,
            ArmAngleStrategy::Fraction(0.5),
        ] {
            let mut req = line(&robot);
            req.strategy = strategy;
            req.elbow_constraints = ElbowConstraints::new(items.clone()).unwrap();
            let planned = plan(&robot, &req).unwrap_or_else(|e| panic!("{strategy:?}: {e}"));
            let w = worst(&robot, &planned, &items);
            assert!(
                w >= -1e-9,
                "{strategy:?}: a waypoint violates a constraint by {w}"
            );
            assert!(planned.summary.max_joint_step < 0.1, "{strategy:?}");
            // The band the plan reports is the constrained one.
            for wp in planned.waypoints.iter().step_by(17) {
                let band = planned.band_at(&robot, wp);
                assert!(
                    band.contains(wp.arm_angle)
                        || band
                            .intervals()
                            .iter()
                            .any(|&(lo, hi)| (wp.arm_angle - lo).abs() < 1e-6
                                || (wp.arm_angle - hi).abs() < 1e-6)
                );
                let ik = robot.ik(&wp.pose).unwrap();
                let n = 720;
                for k in 0..n {
                    let psi = -PI + 2.0 * PI * (k as f64 + 0.5) / n as f64;
                    if band.contains(psi) {
                        let q = robot.solve(&ik, psi, planned.configuration);
                        for c in &items {
                            assert!(truth(&robot, c, &q, psi) >= -1e-9);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_fixed_arm_angle_through_the_obstacle_names_the_constraint() {
        let robot = mounted();
        let free = {
            let mut req = line(&robot);
            req.strategy = ArmAngleStrategy::Fixed(0.4);
            req.configuration = Some(Configuration::PPP);
            plan(&robot, &req).unwrap()
        };
        let k = free.waypoints.len() / 3;
        let mut req = line(&robot);
        req.strategy = ArmAngleStrategy::Fixed(0.4);
        req.configuration = Some(Configuration::PPP);
        req.elbow_constraints = ElbowConstraints::new(vec![ElbowConstraint::Sphere {
            center: free.waypoints[k].elbow,
            radius: 0.05,
            parts: Parts::ELBOW,
            clearance: 0.0,
        }])
        .unwrap();
        match plan(&robot, &req) {
            Err(PlanError::FixedArmAngleInfeasible {
                waypoint,
                joints,
                constraints,
                ..
            }) => {
                assert!(joints.is_empty());
                assert_eq!(constraints, vec![0]);
                // The first waypoint whose elbow is inside the sphere.
                let first = free
                    .waypoints
                    .iter()
                    .position(|w| (w.elbow - free.waypoints[k].elbow).norm() < 0.05)
                    .unwrap();
                assert_eq!(waypoint, first);
            }
            other => panic!("{other:?}"),
        }
    }

    /// The elbow circle's points at `s` of the line, from forward kinematics.
    fn circle(robot: &Robot, req: &LineRequest, s: f64, n: usize) -> Vec<Vector3<f64>> {
        let pose = Pose::new(
            req.start.rotation,
            req.start.position + (req.goal.position - req.start.position) * s,
        );
        let ik = robot.ik(&pose).unwrap();
        (0..n)
            .map(|k| elbow_at(robot, &ik, -PI + 2.0 * PI * k as f64 / n as f64))
            .collect()
    }

    #[test]
    fn a_sphere_that_swallows_the_elbow_circle_closes_the_band_where_it_does() {
        let robot = mounted();
        let req = line(&robot);
        plan(&robot, &req).unwrap();
        // A ball around the circle's centre at the goal, 3 cm wider than the circle there.
        let end = circle(&robot, &req, 1.0, 360);
        let centre = end.iter().sum::<Vector3<f64>>() / end.len() as f64;
        let radius = end.iter().map(|e| (e - centre).norm()).fold(0.0, f64::max) + 0.03;
        let inside = |s: f64| {
            circle(&robot, &req, s, 720)
                .iter()
                .all(|e| (e - centre).norm() < radius)
        };
        assert!(!inside(0.0) && inside(1.0));
        // Where the whole circle is first inside, by bisection on s (independent of the planner).
        let (mut a, mut b) = (0.0, 1.0);
        while b - a > 1e-7 {
            let m = 0.5 * (a + b);
            if inside(m) { b = m } else { a = m }
        }
        let mut constrained = req.clone();
        constrained.elbow_constraints = ElbowConstraints::new(vec![
            ElbowConstraint::ArmAngle { min: -PI, max: PI },
            ElbowConstraint::Sphere {
                center: centre,
                radius,
                parts: Parts::ELBOW,
                clearance: 0.0,
            },
        ])
        .unwrap();
        match plan(&robot, &constrained) {
            Err(PlanError::BandClosed {
                s,
                constraints,
                configuration,
                ..
            }) => {
                assert!(constraints.contains(&1), "{constraints:?}");
                assert!(!constraints.contains(&0), "{constraints:?}");
                assert!(
                    s <= b + 1e-5,
                    "closed at {s}, the circle is inside from {b}"
                );
                // Just before, the configuration still had arm angles within its limits and
                // clear of the ball.
                let before = (s - 1e-4).max(0.0);
                let pose = Pose::new(
                    req.start.rotation,
                    req.start.position + (req.goal.position - req.start.position) * before,
                );
                let ik = robot.ik(&pose).unwrap();
                let open = (0..7200).any(|k| {
                    let psi = -PI + 2.0 * PI * k as f64 / 7200.0;
                    let q = robot.solve(&ik, psi, configuration);
                    let e = robot.forward(&q).unwrap().points.elbow;
                    robot.limits().violations(&q).is_empty() && (e - centre).norm() >= radius
                });
                assert!(
                    open,
                    "no band at s = {before} (closure reported at {s}, circle inside from {b})"
                );
            }
            other => panic!("{other:?}"),
        }
    }
}
