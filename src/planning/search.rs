//! The continuous strategy's search: all 8 configurations evaluated on a fixed grid of arm
//! angles at knots along the path, then a dynamic programme per configuration that trades elbow
//! travel and arm-angle steps against nearness to the joint limits.

use std::f64::consts::PI;
use std::sync::LazyLock;

use nalgebra::Vector3;

use crate::kinematics::{ArmAngleIk, JointLimits, Joints};

/// Grid cells over the circle: 1 deg each. The search's answer is refined afterwards
/// (smoothed inside the band, checked exactly at every waypoint).
pub const CELLS: usize = 360;
/// Cell width (rad).
pub const CELL: f64 = 2.0 * PI / CELLS as f64;
/// Knots along the path, evenly spaced in s whatever the number of waypoints.
pub const KNOTS: usize = 51;
/// Largest arm-angle move between knots, in cells (3 deg per 1/50 of the path).
const WINDOW: usize = 3;
/// Elbow travel (m) between knots that costs one unit.
const ELBOW_SCALE: f64 = 0.02;
/// Arm-angle step (rad) between knots that costs one unit.
const PSI_SCALE: f64 = 0.1;
/// Limit margin (rad) below which a knot pays, quadratically, for nearness to a limit.
const MARGIN_WANTED: f64 = 0.5;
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

static GRID: LazyLock<Vec<(f64, f64)>> =
    LazyLock::new(|| (0..CELLS).map(|i| cell_angle(i).sin_cos()).collect());

/// All 8 configurations on the grid at one knot.
pub struct KnotEval {
    /// `margin[c * CELLS + i]`: smallest distance of configuration c's joints at cell i to the
    /// planner's limits (negative outside them).
    margin: Vec<f64>,
    /// `link[c * CELLS + i]`: cells i and i + 1 (mod CELLS) are both inside and no joint of
    /// configuration c jumps by more than pi between them (which would be a pass through +-pi).
    link: Vec<bool>,
    /// The elbow point at each cell (the same in every configuration).
    elbow: Vec<Vector3<f64>>,
}

impl KnotEval {
    /// Evaluate every cell of the grid for the pose `ik` solves, under the planner's `limits`.
    pub fn new(ik: &ArmAngleIk, limits: &JointLimits) -> Self {
        let mut margin = vec![0.0; 8 * CELLS];
        let mut link = vec![false; 8 * CELLS];
        let mut elbow = Vec::with_capacity(CELLS);
        let first = ik.solve_all_sc(GRID[0].0, GRID[0].1);
        let mut previous = first;
        for i in 0..CELLS {
            let (s, c) = GRID[i];
            let all = if i == 0 { first } else { ik.solve_all_sc(s, c) };
            elbow.push(ik.elbow_sc(s, c));
            for (cfg, q) in all.iter().enumerate() {
                margin[cfg * CELLS + i] = limits.min_margin(q);
                if i > 0 {
                    link[cfg * CELLS + i - 1] = joined(&previous[cfg], q);
                }
            }
            previous = all;
        }
        for cfg in 0..8 {
            link[cfg * CELLS + CELLS - 1] = joined(&previous[cfg], &first[cfg]);
            for i in 0..CELLS {
                let next = (i + 1) % CELLS;
                link[cfg * CELLS + i] &=
                    margin[cfg * CELLS + i] > 0.0 && margin[cfg * CELLS + next] > 0.0;
            }
        }
        KnotEval {
            margin,
            link,
            elbow,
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

fn joined(a: &Joints, b: &Joints) -> bool {
    (0..7).all(|j| (a[j] - b[j]).abs() <= PI)
}

/// Why a search found no path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SearchFailure {
    /// No path reaches knot `knot`; `alive` is the cheapest cell at the knot before (None at
    /// the start).
    Closed {
        /// First knot no path reaches.
        knot: usize,
        /// The cheapest cell at `knot - 1`.
        alive: Option<usize>,
        /// The cell at knot 0 of the cheapest path to `alive`.
        first: Option<usize>,
    },
}

/// The searched and smoothed arm angle at each knot (unwrapped: consecutive knots differ by
/// less than pi, so linear interpolation between them is the path).
pub fn search(
    evals: &[KnotEval],
    cfg: usize,
    start: Option<f64>,
) -> Result<Vec<f64>, SearchFailure> {
    let k_count = evals.len();
    let at = |i: usize| cfg * CELLS + i;
    let node = |m: f64| {
        let short = (MARGIN_WANTED - m).max(0.0) / MARGIN_WANTED;
        short * short
    };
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
                let m = e0.margin[at(i)];
                if m > 0.0 {
                    *c = node(m);
                }
            }
        }
    }
    if cost.iter().all(|c| !c.is_finite()) {
        return Err(SearchFailure::Closed {
            knot: 0,
            alive: None,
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
    let mut pred = vec![u16::MAX; k_count * CELLS];
    let mut next = vec![f64::INFINITY; CELLS];
    let mut both = vec![false; CELLS];
    for k in 1..k_count {
        let (prev, here) = (&evals[k - 1], &evals[k]);
        for (i, b) in both.iter_mut().enumerate() {
            *b = prev.link[at(i)] && here.link[at(i)];
        }
        next.fill(f64::INFINITY);
        for j in 0..CELLS {
            let m = here.margin[at(j)];
            if m <= 0.0 || prev.margin[at(j)] <= 0.0 {
                continue;
            }
            let e = here.elbow[j];
            let mut best = f64::INFINITY;
            let mut arg = u16::MAX;
            let mut consider = |i: usize, d: usize| {
                if cost[i].is_finite() {
                    let step = d as f64 * CELL / PSI_SCALE;
                    let total = cost[i]
                        + (e - prev.elbow[i]).norm_squared() / (ELBOW_SCALE * ELBOW_SCALE)
                        + step * step;
                    if total < best {
                        best = total;
                        arg = i as u16;
                    }
                }
            };
            consider(j, 0);
            // Walk out from j while the cells stay joined at both knots.
            let mut i = j;
            for d in 1..=WINDOW {
                let left = (i + CELLS - 1) % CELLS;
                if !both[left] {
                    break;
                }
                i = left;
                consider(i, d);
            }
            let mut i = j;
            for d in 1..=WINDOW {
                if !both[i] {
                    break;
                }
                i = (i + 1) % CELLS;
                consider(i, d);
            }
            if arg != u16::MAX {
                next[j] = best + node(m);
                pred[k * CELLS + j] = arg;
            }
        }
        if next.iter().all(|c| !c.is_finite()) {
            let alive = argmin(&cost);
            let mut cell = alive;
            for back in (1..k).rev() {
                cell = pred[back * CELLS + cell] as usize;
            }
            return Err(SearchFailure::Closed {
                knot: k,
                alive: Some(alive),
                first: Some(cell),
            });
        }
        std::mem::swap(&mut cost, &mut next);
    }

    let mut cells = vec![argmin(&cost); k_count];
    for k in (1..k_count).rev() {
        cells[k - 1] = pred[k * CELLS + cells[k]] as usize;
    }
    let mut psi = vec![cell_angle(cells[0]); k_count];
    for k in 1..k_count {
        let d = crate::kinematics::wrap_to_circle(cell_angle(cells[k]) - cell_angle(cells[k - 1]));
        psi[k] = psi[k - 1] + d;
    }
    // Smoothing takes out the grid's staircase, moving each knot by at most SMOOTHING_REACH
    // cells and only across cells joined to its own.
    let bounds: Vec<(f64, f64)> = (0..k_count)
        .map(|k| {
            let link = &evals[k].link[cfg * CELLS..(cfg + 1) * CELLS];
            let (mut left, mut right) = (0, 0);
            let mut i = cells[k];
            while left < SMOOTHING_REACH && link[(i + CELLS - 1) % CELLS] {
                left += 1;
                i = (i + CELLS - 1) % CELLS;
            }
            let mut i = cells[k];
            while right < SMOOTHING_REACH && link[i] {
                right += 1;
                i = (i + 1) % CELLS;
            }
            (psi[k] - left as f64 * CELL, psi[k] + right as f64 * CELL)
        })
        .collect();
    if let Some(v) = start {
        psi[0] += crate::kinematics::wrap_to_circle(v - psi[0]);
    }
    let last = k_count - 1;
    for _ in 0..SMOOTHING_PASSES {
        if start.is_none() {
            psi[0] = (0.5 * (psi[0] + psi[1])).clamp(bounds[0].0, bounds[0].1);
        }
        for k in 1..last {
            psi[k] = (0.5 * (psi[k - 1] + psi[k + 1])).clamp(bounds[k].0, bounds[k].1);
        }
        psi[last] = (0.5 * (psi[last] + psi[last - 1])).clamp(bounds[last].0, bounds[last].1);
    }
    Ok(psi)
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
    }
}
