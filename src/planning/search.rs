//! The continuous strategy's search: configurations evaluated on a grid of arm angles at knots
//! along the path, then a dynamic programme per configuration that trades joint steps against
//! nearness to the joint limits and to the shoulder and wrist singularities.
//!
//! Knots are joined through the arm plane ([`super::sample`]): cell i at one knot continues
//! into the cells around i + shift at the next, where shift is the turn of the arm angle's
//! reference between the two, so the search passes the wrist over the base axis.
//!
//! It runs coarse to fine: all 8 configurations on a 6-deg grid at every fourth knot choose the
//! configuration and its corridor, then one configuration on a 1-deg grid within CORRIDOR cells
//! of the coarse path at every knot.

use std::f64::consts::PI;
use std::sync::LazyLock;

use super::band::Admissible;
use super::trajectory::singularity_measure;
use crate::kinematics::{ArmAngleIk, J2, J6, JointLimits, Joints, wrap_to_circle};

/// Knots along the path, evenly spaced in s whatever the number of waypoints; KNOTS - 1 is a
/// multiple of COARSE_STEP, so the coarse knots end at the goal.
pub const KNOTS: usize = 49;
/// The coarse pass uses every COARSE_STEP-th knot.
pub const COARSE_STEP: usize = 4;
/// Largest move of the arm plane between knots, in cells of the fine grid (3 deg per 1/48 of
/// the path); the coarse grid's window covers the same angle over its longer knot spacing.
const WINDOW: usize = 3;
/// Half-width (fine cells) of the corridor around the coarse path that the fine pass searches.
pub const CORRIDOR: usize = 7;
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

/// A grid of arm angles over the circle: `cells` cells of equal width.
#[derive(Debug)]
pub struct Resolution {
    cells: usize,
    sin_cos: Vec<(f64, f64)>,
}

impl Resolution {
    fn new(cells: usize) -> Self {
        let mut r = Resolution {
            cells,
            sin_cos: Vec::new(),
        };
        r.sin_cos = (0..cells).map(|i| r.angle(i).sin_cos()).collect();
        r
    }

    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Cell width (rad).
    pub fn width(&self) -> f64 {
        2.0 * PI / self.cells as f64
    }

    /// The arm angle of cell `i`: -pi + (i + 1/2) width.
    pub fn angle(&self, i: usize) -> f64 {
        -PI + (i as f64 + 0.5) * self.width()
    }

    /// The cell nearest to `psi`.
    pub fn nearest(&self, psi: f64) -> usize {
        let n = self.cells;
        (((psi + PI) / self.width() - 0.5)
            .round()
            .rem_euclid(n as f64)) as usize
            % n
    }

    /// Index `i + d` on the circle of cells, for `i` a cell and |d| at most one turn (a
    /// compare, not a division: this is the search's inner loop).
    #[inline]
    pub fn add(&self, i: usize, d: isize) -> usize {
        let n = self.cells as isize;
        debug_assert!(i < self.cells && d.abs() <= n);
        let x = i as isize + d;
        (if x < 0 {
            x + n
        } else if x >= n {
            x - n
        } else {
            x
        }) as usize
    }
}

/// The fine grid: 1 deg. The search's answer is refined afterwards (smoothed inside the band,
/// checked exactly at every waypoint).
pub static FINE: LazyLock<Resolution> = LazyLock::new(|| Resolution::new(360));
/// The coarse grid: 6 deg.
pub static COARSE: LazyLock<Resolution> = LazyLock::new(|| Resolution::new(60));

/// What a knot costs for nearness to the limits (margin `m`) and to a singularity (`sing`).
fn node_cost(m: f64, sing: f64) -> f64 {
    let short = (MARGIN_WANTED - m).max(0.0) / MARGIN_WANTED;
    let near = (SINGULARITY_WANTED - sing).max(0.0) / SINGULARITY_WANTED;
    short * short + near * near
}

/// Some configurations on a grid at one knot.
pub struct KnotEval {
    res: &'static Resolution,
    /// The configurations evaluated (indices of `Configuration::ALL`), in slot order.
    configs: Vec<usize>,
    /// The cells evaluated: `reach` either side of `centre` (half the circle: all of them).
    centre: usize,
    reach: usize,
    /// `margin[slot * cells + i]`: smallest distance of the slot's joints at cell i to the
    /// planner's limits, or the elbow constraints' scaled clearance if smaller (negative outside
    /// them, -inf where not evaluated).
    margin: Vec<f64>,
    /// `cost[slot * cells + i]`: the node cost there.
    cost: Vec<f64>,
    /// `link[slot * cells + i]`: cells i and i + 1 (mod cells) are both inside and no joint
    /// steps by more than MAX_CELL_STEP between them.
    link: Vec<bool>,
    /// `joints[slot * cells + i]`: the joints there (single precision: they only price steps).
    joints: Vec<Lanes>,
}

/// Seven joints in single precision and a zero, eight lanes: a step between two is one vector
/// operation.
type Lanes = [f32; 8];

fn narrow(q: &Joints) -> Lanes {
    let mut l = [0.0; 8];
    for (x, &q) in l.iter_mut().zip(q) {
        *x = q as f32;
    }
    l
}

/// The largest joint step between `a` and `b` and the sum of their squares.
#[inline]
fn step(a: &Lanes, b: &Lanes) -> (f32, f32) {
    let (mut largest, mut squares) = (0.0f32, 0.0f32);
    for n in 0..8 {
        let d = a[n] - b[n];
        largest = largest.max(d.abs());
        squares += d * d;
    }
    (largest, squares)
}

impl KnotEval {
    /// All 8 configurations at every cell of `res` for the pose `ik` solves, under the
    /// planner's limits and constraints.
    pub fn all(ik: &ArmAngleIk, admissible: &Admissible<'_>, res: &'static Resolution) -> Self {
        let n = res.cells;
        let limits = admissible.limits;
        let at = admissible.constraints.at(ik);
        let mut e = KnotEval::empty(res, (0..8).collect(), 0, res.cells / 2);
        for (i, &(s, c)) in res.sin_cos.iter().enumerate() {
            // The elbow is the same in all 8: one clearance per cell.
            let clear = at.margin_sc(s, c, res.angle(i));
            let all = ik.solve_all_sc(s, c);
            // |sin q2| is the same in all 8 (the elbow branches share R0_3's middle column, the
            // signs only negate q2), |sin q6| the same within an elbow branch: three sines, not
            // sixteen.
            let s2 = all[0][J2].sin().abs();
            let sing = [
                s2.min(all[0][J6].sin().abs()),
                s2.min(all[2][J6].sin().abs()),
            ];
            for (cfg, q) in all.iter().enumerate() {
                e.set(cfg * n + i, limits, q, sing[(cfg >> 1) & 1], clear);
            }
        }
        e.link_cells();
        e
    }

    /// Configuration `cfg` only, at the cells of `res` within `reach` of `centre`.
    pub fn corridor(
        ik: &ArmAngleIk,
        admissible: &Admissible<'_>,
        res: &'static Resolution,
        cfg: usize,
        centre: usize,
        reach: usize,
    ) -> Self {
        let configuration = crate::kinematics::Configuration::ALL[cfg];
        let at = admissible.constraints.at(ik);
        let mut e = KnotEval::empty(res, vec![cfg], centre, reach);
        for i in e.evaluated() {
            let psi = res.angle(i);
            let q = ik.solve(psi, configuration);
            let (s, c) = res.sin_cos[i];
            let clear = at.margin_sc(s, c, psi);
            e.set(i, admissible.limits, &q, singularity_measure(&q), clear);
        }
        e.link_cells();
        e
    }

    fn empty(res: &'static Resolution, configs: Vec<usize>, centre: usize, reach: usize) -> Self {
        let size = configs.len() * res.cells;
        KnotEval {
            res,
            configs,
            centre,
            reach: reach.min(res.cells / 2),
            margin: vec![f64::NEG_INFINITY; size],
            cost: vec![0.0; size],
            link: vec![false; size],
            joints: vec![[0.0; 8]; size],
        }
    }

    /// Cell `at` with joints `q`, singularity measure `sing` and the constraints' scaled
    /// clearance `clear` (infinite without constraints).
    fn set(&mut self, at: usize, limits: &JointLimits, q: &Joints, sing: f64, clear: f64) {
        let m = limits.min_margin(q).min(clear);
        self.margin[at] = m;
        self.cost[at] = node_cost(m, sing);
        self.joints[at] = narrow(q);
    }

    fn link_cells(&mut self) {
        let n = self.res.cells;
        for slot in 0..self.configs.len() {
            for i in self.evaluated() {
                let (a, b) = (slot * n + i, slot * n + self.res.add(i, 1));
                self.link[a] = self.margin[a] > 0.0
                    && self.margin[b] > 0.0
                    && step(&self.joints[a], &self.joints[b]).0 <= MAX_CELL_STEP as f32;
            }
        }
    }

    /// The cells evaluated, each once.
    fn evaluated(&self) -> impl Iterator<Item = usize> + use<> {
        let res = self.res;
        let (centre, reach) = (self.centre, self.reach);
        // Half the circle either side covers it, with the opposite cell counted once.
        let right = if 2 * reach >= res.cells {
            res.cells - 1 - reach
        } else {
            reach
        };
        (-(reach as isize)..=right as isize).map(move |d| res.add(centre, d))
    }

    /// The slot of configuration `cfg`.
    fn slot(&self, cfg: usize) -> usize {
        self.configs
            .iter()
            .position(|&c| c == cfg)
            .expect("the configuration was evaluated")
    }
}

/// The knots of a search: the grid at each, and the arm-angle offsets that join them.
pub struct Knots<'a> {
    /// The grid at each knot (all of one resolution).
    pub evals: &'a [KnotEval],
    /// The offsets of [`super::sample::offsets`] at the knots.
    pub offsets: &'a [f64],
    /// Their spacing in s.
    pub spacing: f64,
}

/// Why a search found no path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchFailure {
    /// First knot no path reaches.
    pub knot: usize,
    /// The arm angle at knot 0 of the cheapest path to the knot before (None when none
    /// starts).
    pub first: Option<f64>,
}

/// A searched path.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// The arm plane at each knot in the continuous coordinate, smoothed.
    pub phi: Vec<f64>,
    /// What the unsmoothed path costs (joint steps, nearness to limits and singularities).
    pub cost: f64,
}

/// The arm angles a search must start and end at, if fixed (by the start's or the goal's
/// joints).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ends {
    /// The arm angle at s = 0.
    pub start: Option<f64>,
    /// The arm angle at s = 1.
    pub goal: Option<f64>,
}

/// The searched and smoothed path in the continuous coordinate phi = psi + offset at each knot
/// (consecutive knots differ by less than pi), from and to the `ends` where they are fixed.
pub fn search(knots: &Knots<'_>, cfg: usize, ends: Ends) -> Result<Found, SearchFailure> {
    let Ends { start, goal } = ends;
    let evals = knots.evals;
    let k_count = evals.len();
    let res = evals[0].res;
    let (cells, cell) = (res.cells, res.width());
    let slot = evals[0].slot(cfg);
    let at = |i: usize| slot * cells + i;
    // The window in this grid's cells: WINDOW fine cells per fine knot spacing.
    let window = (WINDOW as f64 * FINE.width() * (KNOTS - 1) as f64 * knots.spacing / cell)
        .round()
        .max(1.0) as usize;
    let mut cost = vec![f64::INFINITY; cells];
    let e0 = &evals[0];
    match start {
        Some(v) => {
            let i = res.nearest(v);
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
                (wrap_to_circle(delta) / cell).round() as isize
            }
        })
        .collect();
    let scale = 1.0 / (JOINT_SCALE * JOINT_SCALE);
    let mut pred = vec![u16::MAX; k_count * cells];
    let mut next = vec![f64::INFINITY; cells];
    let mut both = vec![false; cells];
    for k in 1..k_count {
        let (prev, here) = (&evals[k - 1], &evals[k]);
        let shift = shifts[k];
        // both[j]: cell j here and its plane's cell at the knot before are both linked to
        // their next cell.
        // Cells not evaluated here are not linked: `both` is false there (and reset below).
        for j in here.evaluated() {
            both[j] = here.link[at(j)] && prev.link[at(res.add(j, -shift))];
        }
        next.fill(f64::INFINITY);
        for j in here.evaluated() {
            if here.margin[at(j)] <= 0.0 {
                continue;
            }
            let qj = &here.joints[at(j)];
            let mut best = f64::INFINITY;
            let mut arg = u16::MAX;
            let mut consider = |jj: usize| {
                let i = res.add(jj, -shift);
                if !cost[i].is_finite() {
                    return;
                }
                let (largest, squares) = step(qj, &prev.joints[at(i)]);
                if largest > MAX_CELL_STEP as f32 {
                    return;
                }
                let total = cost[i] + f64::from(squares) * scale;
                if total < best {
                    best = total;
                    arg = i as u16;
                }
            };
            consider(j);
            // Walk out from j while the cells stay joined at both knots.
            let mut jj = j;
            for _ in 1..=window {
                let left = res.add(jj, -1);
                if !both[left] {
                    break;
                }
                jj = left;
                consider(jj);
            }
            let mut jj = j;
            for _ in 1..=window {
                if !both[jj] {
                    break;
                }
                jj = res.add(jj, 1);
                consider(jj);
            }
            if arg != u16::MAX {
                next[j] = best + here.cost[at(j)];
                pred[k * cells + j] = arg;
            }
        }
        for j in here.evaluated() {
            both[j] = false;
        }
        if next.iter().all(|c| !c.is_finite()) {
            let mut cell = argmin(&cost);
            for back in (1..k).rev() {
                cell = pred[back * cells + cell] as usize;
            }
            return Err(SearchFailure {
                knot: k,
                first: Some(res.angle(cell)),
            });
        }
        std::mem::swap(&mut cost, &mut next);
    }

    let end = match goal {
        Some(g) => {
            let i = res.nearest(g);
            if !cost[i].is_finite() {
                // The goal's arm angle is not reached: report where the cheapest path began.
                let mut cell = argmin(&cost);
                for back in (1..k_count).rev() {
                    cell = pred[back * cells + cell] as usize;
                }
                return Err(SearchFailure {
                    knot: k_count - 1,
                    first: Some(res.angle(cell)),
                });
            }
            i
        }
        None => argmin(&cost),
    };
    let total = cost[end];
    let mut path = vec![end; k_count];
    for k in (1..k_count).rev() {
        path[k - 1] = pred[k * cells + path[k]] as usize;
    }
    let mut phi = vec![res.angle(path[0]) + knots.offsets[0]; k_count];
    for k in 1..k_count {
        let here = res.angle(path[k]) + knots.offsets[k];
        phi[k] = phi[k - 1] + wrap_to_circle(here - phi[k - 1]);
    }
    // Smoothing takes out the grid's staircase, moving each knot by at most SMOOTHING_REACH
    // cells and only across cells joined to its own.
    let bounds: Vec<(f64, f64)> = (0..k_count)
        .map(|k| {
            let link = &evals[k].link[slot * cells..(slot + 1) * cells];
            let (mut left, mut right) = (0, 0);
            let mut i = path[k];
            while left < SMOOTHING_REACH && link[res.add(i, -1)] {
                left += 1;
                i = res.add(i, -1);
            }
            let mut i = path[k];
            while right < SMOOTHING_REACH && link[i] {
                right += 1;
                i = res.add(i, 1);
            }
            (phi[k] - left as f64 * cell, phi[k] + right as f64 * cell)
        })
        .collect();
    let last = k_count - 1;
    if let Some(v) = start {
        phi[0] += wrap_to_circle(v + knots.offsets[0] - phi[0]);
    }
    if let Some(v) = goal {
        phi[last] += wrap_to_circle(v + knots.offsets[last] - phi[last]);
    }
    for _ in 0..SMOOTHING_PASSES {
        if start.is_none() {
            phi[0] = (0.5 * (phi[0] + phi[1])).clamp(bounds[0].0, bounds[0].1);
        }
        for k in 1..last {
            phi[k] = (0.5 * (phi[k - 1] + phi[k + 1])).clamp(bounds[k].0, bounds[k].1);
        }
        if goal.is_none() {
            phi[last] = (0.5 * (phi[last] + phi[last - 1])).clamp(bounds[last].0, bounds[last].1);
        }
    }
    Ok(Found { phi, cost: total })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_cover_the_circle() {
        let res = &*FINE;
        assert!((res.angle(0) + PI - 0.5 * res.width()).abs() < 1e-15);
        assert_eq!(res.nearest(res.angle(17)), 17);
        assert_eq!(res.nearest(PI), 0);
        assert_eq!(res.nearest(-PI + 1e-9), 0);
        assert_eq!(res.nearest(PI - 1e-9), 359);
        assert_eq!(res.add(0, -1), 359);
        assert_eq!(res.add(359, 2), 1);
        assert_eq!(COARSE.nearest(FINE.angle(8)), 1);
    }

    #[test]
    fn singularity_cost_grows_towards_the_singularity() {
        assert_eq!(node_cost(1.0, 1.0), 0.0);
        assert!(node_cost(1.0, 0.01) > node_cost(1.0, 0.2));
        assert!(node_cost(0.1, 1.0) > node_cost(0.4, 1.0));
    }
}
