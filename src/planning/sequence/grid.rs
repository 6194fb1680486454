//! A path's joints on the timing's grid: the line planner's joint path q(s) with dq/ds and
//! d2q/ds2 at each grid point (asked of the line planner at those s), interpolated between
//! them, and the TCP's rates there.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::super::curve::Curve;
use super::super::error::PlanError;
use super::super::plan::LazyPlan;
use super::super::request::LineRequest;
use super::super::robot::plan_in_robot;
use super::super::topp::{PathPoint, TcpRates};
use super::goals::pose_of;
use super::types::{GRID, LOCATE, Target};
use crate::kinematics::{Configuration, ElbowConstraints, Joints, Robot};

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
    /// The joint path of the line planner's `plan` at its waypoints whose s are among `only`
    /// (sorted; all of them if None) and its last, in the s of a path of which the plan's line
    /// is the start up to `reach` (s of the plan's line times `reach`: dq/ds over it, d2q/ds2
    /// over its square).
    pub(super) fn new(plan: &LazyPlan, reach: f64, only: Option<&[f64]>) -> Self {
        let last = plan.len() - 1;
        let (mut next, end) = (0, plan.path_joints(last).s);
        let (rates, joints) = (0..=last)
            .map(|k| plan.path_joints(k))
            .filter(|p| {
                let Some(only) = only else { return true };
                while next < only.len() && only[next] < p.s {
                    next += 1;
                }
                only.get(next) == Some(&p.s) || p.s == end
            })
            .map(|p| {
                let rates = PathPoint {
                    s: p.s * reach,
                    first: p.first.map(|d| d / reach),
                    second: p.second.map(|d| d / (reach * reach)),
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

impl JointGrid {
    /// The path's rates on a grid `split` times as fine: its own points and `split - 1` more
    /// evenly between each two, interpolated as [`JointGrid::at`] does (what the samples
    /// follow).
    pub(super) fn refined(&self, split: usize) -> Vec<PathPoint> {
        let rate = |s: f64| {
            let p = self.at(s);
            PathPoint {
                s,
                first: p.first,
                second: p.second,
            }
        };
        let mut out = Vec::with_capacity((self.rates.len() - 1) * split + 1);
        for w in self.rates.windows(2) {
            out.push(w[0]);
            let h = w[1].s - w[0].s;
            out.extend((1..split).map(|m| rate(w[0].s + h * m as f64 / split as f64)));
        }
        out.extend(self.rates.last().copied());
        out
    }
}

/// `n` evenly spaced path parameters from 0 to 1.
pub(super) fn evenly(n: usize) -> Vec<f64> {
    let last = (n - 1) as f64;
    (0..n).map(|k| k as f64 / last).collect()
}

/// `base` (path parameters from 0 to 1) and where the pieces of `curve` join inside it (each
/// blend's ends), in order: the joint path is as smooth as the TCP path, which is C2 at a
/// blend's ends and not beyond, so the grid's interpolation, which matches q, dq/ds and d2q/ds2
/// at its points, keeps its sixth order only between points that no junction separates.
pub(super) fn with_junctions(base: Vec<f64>, curve: Option<&Curve>) -> Vec<f64> {
    let Some(curve) = curve else {
        return base;
    };
    // A grid point near a junction would make an interval much shorter than its neighbours,
    // whose quotients are noise (a blend a micrometre short of half its leg made the timing's
    // d2q/ds2 of an interval of 2.5e-8 in s 0.16 off, and the plan 25 % slower): the junction
    // stands for every point within NEAR_JUNCTION of the spacing (the ends stay the grid's
    // own), and junctions within SAME_S of each other (blends that meet) are one.
    let mut junctions: Vec<f64> = curve
        .blends()
        .iter()
        .flat_map(|b| [b.start, b.end])
        .filter(|&s| s > SAME_S && s < 1.0 - SAME_S)
        .collect();
    junctions.sort_by(f64::total_cmp);
    junctions.dedup_by(|b, a| *b - *a <= SAME_S);
    let n = base.len();
    let mut out: Vec<f64> = (0..n)
        .filter(|&k| {
            let spacing = |i: usize, m: usize| (base[i] - base[m]).abs();
            let h = match k {
                0 => return true,
                k if k == n - 1 => return true,
                k => spacing(k, k - 1).min(spacing(k, k + 1)),
            };
            junctions
                .iter()
                .all(|j| (base[k] - j).abs() > (NEAR_JUNCTION * h).max(SAME_S))
        })
        .map(|k| base[k])
        .collect();
    out.extend(junctions);
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// How near (in s) two junctions are for one to stand for both, and a grid point to a
/// junction at the least.
const SAME_S: f64 = 1e-9;
/// How near a grid point is to a junction, as a share of its spacing from its neighbours, for
/// the junction to stand for it: the intervals next to a junction are then at least this
/// share of the grid's and at most 1 + this share.
const NEAR_JUNCTION: f64 = 0.25;

/// The line request of a LIN segment (or a run of LIN and CIRC segments along `curve`) from
/// `from` (the robot's joints, or a pose for a sequence that starts at one) to `goal`, its
/// waypoints the timing's grid: GRID evenly spaced s and the curve's junctions (the line's
/// time law and duration do not matter: the sequence times the joint path itself).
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
    let grid = with_junctions(evenly(GRID), curve.as_ref());
    req.curve = curve.map(Arc::new);
    req.elbow_constraints = constraints.clone();
    req.at_path_parameters(grid)
}

/// `n` path parameters from 0 to 1 that close in on 1 as a parabola does on its vertex: the
/// k-th 1 - (1 - k / (n - 1))^2, the last step (n - 1)^-2, the first twice an even grid's.
pub(super) fn toward_the_end(n: usize) -> Vec<f64> {
    let last = (n - 1) as f64;
    (0..n)
        .map(|k| {
            let rest = (n - 1 - k) as f64 / last;
            1.0 - rest * rest
        })
        .collect()
}

/// The request of the start of `request`'s path up to `reach` (its s), as a line of its own
/// in `configuration`: the request a partial plan of `request` plans its part with, the
/// goal's joints chosen there (as a partial plan chooses them), on GRID points that close in
/// on its end ([`toward_the_end`]). A partial plan stops where the arm nears what it cannot
/// do (its stretch, a joint or constraint that closes its band), where the joint path turns
/// fastest: like a square root of the distance to there, whose derivatives an even grid's
/// interpolation does not follow within a step or two of it.
pub(super) fn reached_part(
    request: &LineRequest,
    reach: f64,
    configuration: Configuration,
) -> LineRequest {
    let mut part = request.clone();
    part.goal = request.path().tcp(reach);
    part.goal_joints = None;
    part.curve = request.curve.as_ref().map(|c| Arc::new(c.until(reach)));
    part.configuration = Some(configuration);
    let grid = with_junctions(toward_the_end(GRID), part.curve.as_deref());
    part.at_path_parameters(grid)
}

/// A path's joints planned on the timing's grid, and what the line planner says of them.
pub(super) struct PlannedPath {
    pub(super) grid: JointGrid,
    /// The s it ends at: 1, or less for a partial plan.
    pub(super) reach: f64,
    pub(super) configuration: Configuration,
    /// Why a partial plan stops short: the whole line's failure.
    pub(super) failure: Option<PlanError>,
    pub(super) warnings: Vec<String>,
}

/// The joint path of `request` (on the timing's grid, GRID points) for `robot`. A line that
/// fails is planned again on LOCATE points, so that its failure, or a partial plan's reach
/// (with `allow_partial`), is placed to a LOCATE-th of s whatever GRID is; a partial plan's
/// reached part is then planned again as a line of its own on GRID points over it
/// ([`reached_part`]), so that its timing's grid is as fine as a whole line's, however short
/// the part (the line planner's partial plan keeps the points of the whole line's grid up to
/// its reach). Where that part does not plan (it plans as a partial plan's part did, on
/// more points), the partial plan's grid is timed, thinned to GRID points at most.
pub(super) fn plan_path(
    robot: &Robot,
    request: &LineRequest,
    cancel: &AtomicBool,
) -> Result<PlannedPath, PlanError> {
    const _: () = assert!(
        (LOCATE - 1) % (GRID - 1) == 0,
        "GRID's even points are LOCATE's"
    );
    let planned = |lazy: &LazyPlan, grid: JointGrid, reach: f64| PlannedPath {
        grid,
        reach,
        configuration: lazy.head().configuration,
        failure: lazy.head().failure.clone(),
        warnings: lazy.head().warnings.clone(),
    };
    match plan_in_robot(robot, request, cancel) {
        Ok(lazy) if lazy.head().failure.is_none() => {
            let grid = JointGrid::new(&lazy, 1.0, None);
            return Ok(planned(&lazy, grid, 1.0));
        }
        Err(PlanError::Cancelled) => return Err(PlanError::Cancelled),
        _ => {}
    }
    let curve = request.curve.as_deref();
    let fine = request
        .clone()
        .at_path_parameters(with_junctions(evenly(LOCATE), curve));
    let lazy = plan_in_robot(robot, &fine, cancel)?;
    let grid = with_junctions(evenly(GRID), curve);
    let thinned = JointGrid::new(&lazy, 1.0, Some(&grid));
    let mut path = planned(&lazy, thinned, lazy.head().fraction);
    if path.failure.is_none() {
        return Ok(path);
    }
    // One plan held at a time.
    drop(lazy);
    let part = reached_part(request, path.reach, path.configuration);
    match plan_in_robot(robot, &part, cancel) {
        Ok(part) => {
            let head = part.head();
            path.grid = JointGrid::new(&part, path.reach, None);
            path.reach *= head.fraction;
            path.warnings = head.warnings.clone();
            Ok(path)
        }
        Err(PlanError::Cancelled) => Err(PlanError::Cancelled),
        Err(_) => Ok(path),
    }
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
