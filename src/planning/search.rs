//! The continuous strategy's search: all 8 configurations evaluated on a fixed grid of arm
//! angles at knots along the path, then a dynamic programme per configuration that trades joint
//! steps against nearness to the joint limits and to the shoulder and wrist singularities.
//!
//! Knots are joined through the arm plane ([`super::sample`]): cell i at one knot continues
//! into the cells around i + shift at the next, where shift is the turn of the arm angle's
//! reference between the two, so the search passes the wrist over the base axis.

use std::f64::consts::PI;
use std::sync::LazyLock;

use crate::kinematics::{ArmAngleIk, J2, J6, JointLimits, Joints, wrap_to_circle};

/// Grid cells over the circle: 1 deg each. The search's answer is refined afterwards
/// (smoothed inside the band, checked exactly at every waypoint).
pub const CELLS: usize = 360;
/// Cell width (rad).
pub const CELL: f64 = 2.0 * PI / CELLS as f64;
/// Knots along the path, evenly spaced in s whatever the number of waypoints.
pub const KNOTS: usize = 51;
/// Largest move of the arm plane between knots, in cells (3 deg per 1/50 of the path).
const WINDOW: usize = 3;
/// Joint step (rad) between knots that costs one unit (summed over the joints, squared).
const JOINT_SCALE: f64 = 0.05;
/// Largest step (rad) of any joint between two joined cells: more is taken for a jump (a pass
/// through +-pi or through a shoulder or wrist singularity), never for motion.
const MAX_CELL_STEP: f64 = 0.5;
/// Limit margin (rad) below which a knot pays, quadratically, for nearness to a limit.
const MARGIN_WANTED: f64 = 0.5;
/// Singularity measure min(|sin q2|, |sin q6|) below which a knot pays, quadratically, for
/// nearness to the shoulder or wrist singularity (0.3: within about 17 deg of it).
pub const SINGULARITY_WANTED: f64 = 0.3;
/// How far (in cells) smoothing may move a knot from the searched path.
const SMOOTHING_REACH: usize = 2;
/// Smoothing passes.
const SMOOTHING_PASSES: usize = 30;

/// The arm angle of cell `i`: -pi + (i + 1/2) CELL.
pub fn cell_angle(i: usize) -> f64 {
    -PI + (i as f64 + 0.5) * CELL
}

/// The cell nearest to `psi`.
pub fn nearest_cell(psi: f64) -> usize {
    (((psi + PI) / CELL - 0.5).round().rem_euclid(CELLS as f64)) as usize % CELLS
}

/// Index `i + d` on the circle of cells.
fn cell_add(i: usize, d: isize) -> usize {
    (i as isize + d).rem_euclid(CELLS as isize) as usize
}

static GRID: LazyLock<Vec<(f64, f64)>> =
    LazyLock::new(|| (0..CELLS).map(|i| cell_angle(i).sin_cos()).collect());

/// The measure of the shoulder and wrist singularities: min(|sin q2|, |sin q6|), 0 where axes
/// 1 and 3 (or 5 and 7) line up.
pub fn singularity_measure(q: &Joints) -> f64 {
    q[J2].sin().abs().min(q[J6].sin().abs())
}

/// What a knot costs for nearness to the limits (margin `m`) and to a singularity (`sing`).
fn node_cost(m: f64, sing: f64) -> f64 {
    let short = (MARGIN_WANTED - m).max(0.0) / MARGIN_WANTED;
    let near = (SINGULARITY_WANTED - sing).max(0.0) / SINGULARITY_WANTED;
    short * short + near * near
}

/// All 8 configurations on the grid at one knot.
pub struct KnotEval {
    /// `margin[c * CELLS + i]`: smallest distance of configuration c's joints at cell i to the
    /// planner's limits (negative outside them).
    margin: Vec<f64>,
    /// `cost[c * CELLS + i]`: the node cost there.
    cost: Vec<f64>,
    /// `link[c * CELLS + i]`: cells i and i + 1 (mod CELLS) are both inside and no joint of
    /// configuration c steps by more than MAX_CELL_STEP between them.
    link: Vec<bool>,
    /// `joints[c * CELLS + i]`: the joints there (single precision: they only price steps).
    joints: Vec<[f32; 7]>,
}

fn narrow(q: &Joints) -> [f32; 7] {
    q.map(|x| x as f32)
}

fn largest_step(a: &[f32; 7], b: &[f32; 7]) -> f32 {
    (0..7).map(|j| (a[j] - b[j]).abs()).fold(0.0, f32::max)
}

impl KnotEval {
    /// Evaluate every cell of the grid for the pose `ik` solves, under the planner's `limits`.
    pub fn new(ik: &ArmAngleIk, limits: &JointLimits) -> Self {
        let mut margin = vec![0.0; 8 * CELLS];
        let mut cost = vec![0.0; 8 * CELLS];
        let mut joints = vec![[0.0f32; 7]; 8 * CELLS];
        for (i, &(s, c)) in GRID.iter().enumerate() {
            for (cfg, q) in ik.solve_all_sc(s, c).iter().enumerate() {
                let m = limits.min_margin(q);
                margin[cfg * CELLS + i] = m;
                cost[cfg * CELLS + i] = node_cost(m, singularity_measure(q));
                joints[cfg * CELLS + i] = narrow(q);
            }
        }
        let mut link = vec![false; 8 * CELLS];
        for cfg in 0..8 {
            for i in 0..CELLS {
                let (a, b) = (cfg * CELLS + i, cfg * CELLS + (i + 1) % CELLS);
                link[a] = margin[a] > 0.0
                    && margin[b] > 0.0
                    && largest_step(&joints[a], &joints[b]) <= MAX_CELL_STEP as f32;
            }
        }
        KnotEval {
            margin,
            cost,
            link,
            joints,
        }
    }

    /// The largest margin of configuration `cfg` at this knot: no path of it does better here.
    pub fn best_margin(&self, cfg: usize) -> f64 {
        self.margin[cfg * CELLS..(cfg + 1) * CELLS]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The knots of a search: the grid at each, and the arm-angle offsets that join them.
pub struct Knots<'a> {
    /// The grid at each knot.
    pub evals: &'a [KnotEval],
    /// The offsets of [`super::sample::offsets`] at the knots.
    pub offsets: &'a [f64],
}

/// Why a search found no path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchFailure {
    /// First knot no path reaches.
    pub knot: usize,
    /// The cell at knot 0 of the cheapest path to the knot before (None when none starts).
    pub first: Option<usize>,
}

/// The searched and smoothed path in the continuous coordinate phi = psi + offset at each knot
/// (consecutive knots differ by less than pi, so linear interpolation between them is the path).
pub fn search(
    knots: &Knots<'_>,
    cfg: usize,
    start: Option<f64>,
) -> Result<Vec<f64>, SearchFailure> {
    let evals = knots.evals;
    let k_count = evals.len();
    let at = |i: usize| cfg * CELLS + i;
    let mut cost = vec![f64::INFINITY; CELLS];
    let e0 = &evals[0];
    match start {
        Some(v) => {
            let i = nearest_cell(v);
            if e0.margin[at(i)] > 0.0 {
                cost[i] = 0.0;
            }
        }
        None => {
            for (i, c) in cost.iter_mut().enumerate() {
                if e0.margin[at(i)] > 0.0 {
                    *c = e0.cost[at(i)];
                }
            }
        }
    }
    if cost.iter().all(|c| !c.is_finite()) {
        return Err(SearchFailure {
            knot: 0,
            first: None,
        });
    }
    let argmin = |cost: &[f64]| {
        cost.iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .expect("the grid has cells")
    };
    // shift[k]: cell i at knot k - 1 is the arm plane of cell i + shift[k] at knot k.
    let shifts: Vec<isize> = (0..k_count)
        .map(|k| {
            if k == 0 {
                0
            } else {
                let delta = knots.offsets[k - 1] - knots.offsets[k];
                (wrap_to_circle(delta) / CELL).round() as isize
            }
        })
        .collect();
    let scale = 1.0 / (JOINT_SCALE * JOINT_SCALE);
    let mut pred = vec![u16::MAX; k_count * CELLS];
    let mut next = vec![f64::INFINITY; CELLS];
    let mut both = vec![false; CELLS];
    for k in 1..k_count {
        let (prev, here) = (&evals[k - 1], &evals[k]);
        let shift = shifts[k];
        // both[j]: cell j here and its plane's cell at the knot before are both linked to
        // their next cell.
        for (j, b) in both.iter_mut().enumerate() {
            *b = here.link[at(j)] && prev.link[at(cell_add(j, -shift))];
        }
        next.fill(f64::INFINITY);
        for j in 0..CELLS {
            if here.margin[at(j)] <= 0.0 {
                continue;
            }
            let qj = &here.joints[at(j)];
            let mut best = f64::INFINITY;
            let mut arg = u16::MAX;
            let mut consider = |jj: usize| {
                let i = cell_add(jj, -shift);
                if !cost[i].is_finite() {
                    return;
                }
                let qi = &prev.joints[at(i)];
                if largest_step(qi, qj) > MAX_CELL_STEP as f32 {
                    return;
                }
                let step: f64 = (0..7)
                    .map(|n| {
                        let d = f64::from(qj[n] - qi[n]);
                        d * d
                    })
                    .sum();
                let total = cost[i] + step * scale;
                if total < best {
                    best = total;
                    arg = i as u16;
                }
            };
            consider(j);
            // Walk out from j while the cells stay joined at both knots.
            let mut jj = j;
            for _ in 1..=WINDOW {
                let left = cell_add(jj, -1);
                if !both[left] {
                    break;
                }
                jj = left;
                consider(jj);
            }
            let mut jj = j;
            for _ in 1..=WINDOW {
                if !both[jj] {
                    break;
                }
                jj = cell_add(jj, 1);
                consider(jj);
            }
            if arg != u16::MAX {
                next[j] = best + here.cost[at(j)];
                pred[k * CELLS + j] = arg;
            }
        }
        if next.iter().all(|c| !c.is_finite()) {
            let mut cell = argmin(&cost);
            for back in (1..k).rev() {
                cell = pred[back * CELLS + cell] as usize;
            }
            return Err(SearchFailure {
                knot: k,
                first: Some(cell),
            });
        }
        std::mem::swap(&mut cost, &mut next);
    }

    let mut cells = vec![argmin(&cost); k_count];
    for k in (1..k_count).rev() {
        cells[k - 1] = pred[k * CELLS + cells[k]] as usize;
    }
    let mut phi = vec![cell_angle(cells[0]) + knots.offsets[0]; k_count];
    for k in 1..k_count {
        let here = cell_angle(cells[k]) + knots.offsets[k];
        phi[k] = phi[k - 1] + wrap_to_circle(here - phi[k - 1]);
    }
    // Smoothing takes out the grid's staircase, moving each knot by at most SMOOTHING_REACH
    // cells and only across cells joined to its own.
    let bounds: Vec<(f64, f64)> = (0..k_count)
        .map(|k| {
            let link = &evals[k].link[cfg * CELLS..(cfg + 1) * CELLS];
            let (mut left, mut right) = (0, 0);
            let mut i = cells[k];
            while left < SMOOTHING_REACH && link[cell_add(i, -1)] {
                left += 1;
                i = cell_add(i, -1);
            }
            let mut i = cells[k];
            while right < SMOOTHING_REACH && link[i] {
                right += 1;
                i = cell_add(i, 1);
            }
            (phi[k] - left as f64 * CELL, phi[k] + right as f64 * CELL)
        })
        .collect();
    if let Some(v) = start {
        phi[0] += wrap_to_circle(v + knots.offsets[0] - phi[0]);
    }
    let last = k_count - 1;
    for _ in 0..SMOOTHING_PASSES {
        if start.is_none() {
            phi[0] = (0.5 * (phi[0] + phi[1])).clamp(bounds[0].0, bounds[0].1);
        }
        for k in 1..last {
            phi[k] = (0.5 * (phi[k - 1] + phi[k + 1])).clamp(bounds[k].0, bounds[k].1);
        }
        phi[last] = (0.5 * (phi[last] + phi[last - 1])).clamp(bounds[last].0, bounds[last].1);
    }
    Ok(phi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_cover_the_circle() {
        assert!((cell_angle(0) + PI - 0.5 * CELL).abs() < 1e-15);
        assert_eq!(nearest_cell(cell_angle(17)), 17);
        assert_eq!(nearest_cell(PI), 0);
        assert_eq!(nearest_cell(-PI + 1e-9), 0);
        assert_eq!(nearest_cell(PI - 1e-9), CELLS - 1);
        assert_eq!(cell_add(0, -1), CELLS - 1);
        assert_eq!(cell_add(CELLS - 1, 2), 1);
    }

    #[test]
    fn singularity_cost_grows_towards_the_singularity() {
        assert_eq!(node_cost(1.0, 1.0), 0.0);
        assert!(node_cost(1.0, 0.01) > node_cost(1.0, 0.2));
        assert!(node_cost(0.1, 1.0) > node_cost(0.4, 1.0));
    }
}
