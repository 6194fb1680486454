//! A path's joints on the timing's grid: the line planner's joint path q(s) with dq/ds and
//! d2q/ds2 at each grid point (asked of the line planner at those s), interpolated between
//! them, and the TCP's rates there.

use std::sync::Arc;

use super::super::curve::Curve;
use super::super::plan::LazyPlan;
use super::super::request::LineRequest;
use super::super::topp::{PathPoint, TcpRates};
use super::goals::pose_of;
use super::types::{GRID, Target};
use crate::kinematics::{ElbowConstraints, Joints, Robot};

/// A joint path on a grid of s: the joints, dq/ds and d2q/ds2 at each point (the line
/// planner's joint path at its waypoints), interpolated between them by the quintic
/// Hermite polynomial that matches all three at both ends of each interval: C2 in s, and off
/// the joint path by at most h^6 max|q^(6)| / 46080 (6! 4^3; h = 1/600: far below 1e-9 rad).
#[derive(Debug, Clone)]
pub(super) struct JointGrid {
    pub(super) rates: Vec<PathPoint>,
    pub(super) joints: Vec<Joints>,
}

/// A joint path's value and its first two derivatives in s at one s.
pub(super) struct JointPoint {
    pub(super) joints: Joints,
    pub(super) first: Joints,
    pub(super) second: Joints,
}

impl JointGrid {
    /// The joint path of the line planner's `plan` at its waypoints.
    pub(super) fn new(plan: &LazyPlan) -> Self {
        let (rates, joints) = (0..plan.len())
            .map(|k| {
                let p = plan.path_joints(k);
                let rates = PathPoint {
                    s: p.s,
                    first: p.first,
                    second: p.second,
                };
                (rates, p.joints)
            })
            .unzip();
        JointGrid { rates, joints }
    }

    /// The path at s (clamped to the grid; its points exactly there).
    pub(super) fn at(&self, s: f64) -> JointPoint {
        let n = self.rates.len();
        let i = self.rates.partition_point(|p| p.s <= s).clamp(1, n - 1) - 1;
        let (a, b) = (&self.rates[i], &self.rates[i + 1]);
        let h = b.s - a.s;
        let t = ((s - a.s) / h).clamp(0.0, 1.0);
        let (q0, q1) = (&self.joints[i], &self.joints[i + 1]);
        let mut out = JointPoint {
            joints: [0.0; 7],
            first: [0.0; 7],
            second: [0.0; 7],
        };
        for j in 0..7 {
            let (v0, v1) = (h * a.first[j], h * b.first[j]);
            let (a0, a1) = (h * h * a.second[j], h * h * b.second[j]);
            let d = q1[j] - q0[j];
            let c = [
                q0[j],
                v0,
                0.5 * a0,
                10.0 * d - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                -15.0 * d + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                6.0 * d - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
            ];
            out.joints[j] = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
            out.first[j] = (c[1]
                + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5]))))
                / h;
            out.second[j] =
                (2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]))) / (h * h);
        }
        if t == 0.0 {
            out.joints = *q0;
        } else if t == 1.0 {
            out.joints = *q1;
        }
        out
    }
}

/// The line request of a LIN segment (or a run of LIN and CIRC segments along `curve`) from
/// `from` (the robot's joints, or a pose for a sequence that starts at one) to `goal`, its
/// waypoints the timing's grid: GRID evenly spaced s (the line's time law and duration do not
/// matter: the sequence times the joint path itself).
pub(super) fn line_request(
    robot: &Robot,
    from: Target,
    goal: &Target,
    curve: Option<Curve>,
    constraints: &ElbowConstraints,
) -> LineRequest {
    let mut req = LineRequest::new(pose_of(robot, &from), pose_of(robot, goal));
    if let Target::Joints(q) = from {
        req.start_joints = Some(q);
    }
    if let Target::Joints(q) = goal {
        req.goal_joints = Some(*q);
    }
    req.curve = curve.map(Arc::new);
    req.elbow_constraints = constraints.clone();
    let last = (GRID - 1) as f64;
    req.at_path_parameters((0..GRID).map(|k| k as f64 / last).collect())
}

/// Step (in s) of the central differences of the TCP path in [`tcp_rates`]: the path is
/// analytic in s, so the differences' truncation (~h^2 |p'''|) and rounding (~1e-16 / h^2 of
/// the position's scale) are both ~1e-8 of the rates.
pub(super) const TCP_STEP: f64 = 1e-4;

/// The TCP's rates on a path's grid: |dp/ds| and |d2p/ds2| of the TCP path itself (the line,
/// arc or blended curve the request's `path()` follows), by central differences of it (at the
/// ends, at TCP_STEP inside them).
pub(super) fn tcp_rates(request: &LineRequest, grid: &[PathPoint]) -> Vec<TcpRates> {
    let path = request.path();
    let h = TCP_STEP;
    grid.iter()
        .map(|g| {
            let s = g.s.clamp(h, 1.0 - h);
            let (before, here, after) = (
                path.tcp(s - h).position,
                path.tcp(s).position,
                path.tcp(s + h).position,
            );
            TcpRates {
                s: g.s,
                first: ((after - before) / (2.0 * h)).norm(),
                second: ((after - 2.0 * here + before) / (h * h)).norm(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// q_j(s) = sin(3 s + j) and its derivatives, on `n` grid points.
    fn sine_grid(n: usize) -> JointGrid {
        let s: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        JointGrid {
            rates: s
                .iter()
                .map(|&s| PathPoint {
                    s,
                    first: std::array::from_fn(|j| 3.0 * (3.0 * s + j as f64).cos()),
                    second: std::array::from_fn(|j| -9.0 * (3.0 * s + j as f64).sin()),
                })
                .collect(),
            joints: s
                .iter()
                .map(|&s| std::array::from_fn(|j| (3.0 * s + j as f64).sin()))
                .collect(),
        }
    }

    #[test]
    fn the_joint_grid_interpolates_its_path_to_sixth_order() {
        // Between grid points h = 0.1 apart the quintic Hermite is off by at most
        // h^6 max|q^(6)| / 46080 (1.6e-8 here), its derivatives by about one and two orders of
        // h less; ten times finer, the value's error falls by about 1e6 (not a step's 1e1).
        let error = |n: usize| {
            let grid = sine_grid(n);
            let mut worst = [0.0f64; 3];
            for k in 0..=997 {
                let s = k as f64 / 997.0;
                let p = grid.at(s);
                for j in 0..7 {
                    let x = 3.0 * s + j as f64;
                    worst[0] = worst[0].max((p.joints[j] - x.sin()).abs());
                    worst[1] = worst[1].max((p.first[j] - 3.0 * x.cos()).abs());
                    worst[2] = worst[2].max((p.second[j] + 9.0 * x.sin()).abs());
                }
            }
            worst
        };
        let (coarse, fine) = (error(11), error(101));
        assert!(
            coarse[0] < 2e-8 && coarse[1] < 1e-6 && coarse[2] < 1e-4,
            "{coarse:?}"
        );
        assert!(fine[0] < coarse[0] * 1e-4, "{fine:?} against {coarse:?}");
        // The grid's own joints exactly at its points.
        let grid = sine_grid(11);
        for (point, q) in grid.rates.iter().zip(&grid.joints) {
            assert_eq!(grid.at(point.s).joints, *q);
        }
    }
}
