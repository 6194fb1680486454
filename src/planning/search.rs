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
use crate::kinematics::{ArmAngleIk, J2, J6, Joints, trig, wrap_to_circle};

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
    /// The cells' sines and cosines as the solver takes them ([`ArmAngleIk::solve`]'s own
    /// sin_cos, not std's): one configuration's joints at a cell are then `solve`'s at its
    /// angle, bit for bit, without a sin_cos per knot and cell.
    solver_sin_cos: Vec<(f64, f64)>,
}

impl Resolution {
    fn new(cells: usize) -> Self {
        let mut r = Resolution {
            cells,
            sin_cos: Vec::new(),
            solver_sin_cos: Vec::new(),
        };
        r.sin_cos = (0..cells).map(|i| r.angle(i).sin_cos()).collect();
        r.solver_sin_cos = (0..cells).map(|i| trig::sin_cos(r.angle(i))).collect();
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

/// Some configurations on a grid at one knot, at the cells it evaluates: a window of `len`
/// consecutive cells from `first` (the whole circle, or a corridor), each array indexed by the
/// offset o of cell (first + o) mod cells in the window. Cells outside are outside the limits
/// (margin -inf) and unlinked; a corridor stores only its own cells.
pub struct KnotEval {
    res: &'static Resolution,
    /// The configurations evaluated (indices of `Configuration::ALL`), in slot order.
    configs: Vec<usize>,
    /// The window's first cell and length (the whole circle: cell 0 and all cells).
    first: usize,
    len: usize,
    /// `margin[slot * len + o]`: smallest distance of the slot's joints at offset o to the
    /// planner's limits, or the elbow constraints' scaled clearance if smaller (negative
    /// outside them).
    margin: Vec<f64>,
    /// `cost[slot * len + o]`: the node cost there.
    cost: Vec<f64>,
    /// `link[slot * len + o]`: the cell at o and the next cell (mod cells) are both inside and
    /// no joint steps by more than MAX_CELL_STEP between them.
    link: Vec<bool>,
    /// `joints[(slot * 7 + n) * len + o]`: joint n there, in single precision (they only price
    /// steps), one row per joint: the search prices a run of cells against another run at
    /// once, joint by joint, which the compiler vectorises.
    joints: Vec<f32>,
}

impl KnotEval {
    /// All 8 configurations at every cell of `res` for the pose `ik` solves, under the
    /// planner's limits and constraints.
    pub fn all(ik: &ArmAngleIk, admissible: &Admissible<'_>, res: &'static Resolution) -> Self {
        let limits = admissible.limits;
        let at = admissible.constraints.at(ik);
        let mut e = KnotEval::empty(res, (0..8).collect(), 0, res.cells / 2);
        let group = |q: &Joints, joints: std::ops::Range<usize>| {
            joints.fold(f64::INFINITY, |m, j| m.min(limits.margin(j, q[j])))
        };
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
            // The margins by the joints' groups: q1 to q3 depend on the shoulder and elbow signs
            // only (Configuration::ALL's index bits 2 and 1), q4 on the elbow's, q5 to q7 on the
            // elbow's and the wrist's (bits 1 and 0): 10 groups, not 8 configurations' 7
            // joints. The smallest of the same numbers, so the same margin.
            let shoulder: [f64; 4] = std::array::from_fn(|g| group(&all[g << 1], 0..3));
            let elbow: [f64; 2] = std::array::from_fn(|b| group(&all[b << 1], 3..4));
            let wrist: [f64; 4] = std::array::from_fn(|g| group(&all[g], 4..7));
            for (cfg, q) in all.iter().enumerate() {
                let m = shoulder[cfg >> 1]
                    .min(elbow[(cfg >> 1) & 1])
                    .min(wrist[cfg & 3])
                    .min(clear);
                e.put(cfg, i, m, q, sing[(cfg >> 1) & 1]);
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
        for o in 0..e.len {
            let i = e.cell(o);
            let psi = res.angle(i);
            let (s, c) = res.solver_sin_cos[i];
            let q = ik.solve_sc(s, c, configuration);
            let (s, c) = res.sin_cos[i];
            let clear = at.margin_sc(s, c, psi);
            let m = admissible.limits.min_margin(&q).min(clear);
            e.put(0, o, m, &q, singularity_measure(&q));
        }
        e.link_cells();
        e
    }

    /// The cells within `reach` of `centre` (half the circle or more: all of them, from cell 0).
    fn empty(res: &'static Resolution, configs: Vec<usize>, centre: usize, reach: usize) -> Self {
        let (first, len) = if 2 * reach + 1 >= res.cells {
            (0, res.cells)
        } else {
            (res.add(centre, -(reach as isize)), 2 * reach + 1)
        };
        let size = configs.len() * len;
        KnotEval {
            res,
            configs,
            first,
            len,
            margin: vec![f64::NEG_INFINITY; size],
            cost: vec![0.0; size],
            link: vec![false; size],
            joints: vec![0.0; 7 * size],
        }
    }

    /// The cell at offset `o`.
    fn cell(&self, o: usize) -> usize {
        self.res.add(self.first, o as isize)
    }

    /// The offset of cell `i`, if the window holds it.
    fn offset(&self, i: usize) -> Option<usize> {
        let o = self.res.add(i, -(self.first as isize));
        (o < self.len).then_some(o)
    }

    /// Whether the window is the whole circle (offsets wrap around it).
    fn whole(&self) -> bool {
        self.len == self.res.cells
    }

    /// Offset `o` of `slot` with margin `m` (the joints' or the constraints' scaled clearance,
    /// whichever is smaller), joints `q` and singularity measure `sing`.
    fn put(&mut self, slot: usize, o: usize, m: f64, q: &Joints, sing: f64) {
        let len = self.len;
        self.margin[slot * len + o] = m;
        self.cost[slot * len + o] = node_cost(m, sing);
        for (n, &q) in q.iter().enumerate() {
            self.joints[(slot * 7 + n) * len + o] = q as f32;
        }
    }

    /// The seven rows of joints of `slot`.
    fn rows(&self, slot: usize) -> &[f32] {
        &self.joints[slot * 7 * self.len..(slot + 1) * 7 * self.len]
    }

    /// `slot`'s slice of `v` (its margins, costs or links).
    fn of<'v, T>(&self, v: &'v [T], slot: usize) -> &'v [T] {
        &v[slot * self.len..(slot + 1) * self.len]
    }

    /// Whether cell `i` of `slot` is linked to its next cell.
    fn link_at(&self, slot: usize, i: usize) -> bool {
        self.offset(i)
            .is_some_and(|o| self.link[slot * self.len + o])
    }

    fn link_cells(&mut self) {
        let len = self.len;
        // far[o]: some joint steps by more than MAX_CELL_STEP from offset o to o + 1 (the last
        // offset's next is the first's on the whole circle, outside a corridor).
        let mut far = vec![0u32; len];
        for slot in 0..self.configs.len() {
            let base = slot * len;
            far.fill(0);
            for n in 0..7 {
                let row = &self.joints[(slot * 7 + n) * len..][..len];
                for ((f, &a), &b) in far.iter_mut().zip(row).zip(&row[1..]) {
                    // Not `<=`: a NaN step is no step, as in the search's own test.
                    *f |= u32::from((a - b).abs() > MAX_CELL_STEP as f32);
                }
                far[len - 1] |= u32::from((row[len - 1] - row[0]).abs() > MAX_CELL_STEP as f32);
            }
            let margin = &self.margin[base..base + len];
            for (o, link) in self.link[base..base + len].iter_mut().enumerate() {
                *link = if o + 1 < len {
                    margin[o] > 0.0 && margin[o + 1] > 0.0 && far[o] == 0
                } else {
                    self.len == self.res.cells && margin[o] > 0.0 && margin[0] > 0.0 && far[o] == 0
                };
            }
        }
    }

    /// The slot of configuration `cfg`.
    fn slot(&self, cfg: usize) -> usize {
        self.configs
            .iter()
            .position(|&c| c == cfg)
            .expect("the configuration was evaluated")
    }
}

/// Adds the squares of the joint steps `x - y` (one joint, a run of cells) to `squares`.
/// Called joint by joint in order, it sums each cell's squares as one pair of cells would, the
/// same number to the last bit, and the compiler turns it into vector operations.
#[inline]
fn price(squares: &mut [f32], x: &[f32], y: &[f32]) {
    for ((s, &x), &y) in squares.iter_mut().zip(x).zip(y) {
        let d = x - y;
        *s += d * d;
    }
}

/// Whether some joint steps by more than MAX_CELL_STEP between offset `a` of `here` (seven
/// rows of `len_a` cells) and offset `b` of `prev` (rows of `len_b`).
fn far(here: &[f32], len_a: usize, a: usize, prev: &[f32], len_b: usize, b: usize) -> bool {
    // Not `<=`: a NaN step is no step.
    (0..7).any(|n| (here[n * len_a + a] - prev[n * len_b + b]).abs() > MAX_CELL_STEP as f32)
}

/// A step's squares at most this cannot hold a joint step over MAX_CELL_STEP (whose square
/// alone, rounded, is over it): only pairs of cells above it are tested joint by joint.
const NEAR_SQUARES: f32 = (MAX_CELL_STEP * MAX_CELL_STEP) as f32;

/// Runs of offsets of two windows: (a, b, count).
type Runs = smallvec::SmallVec<[(usize, usize, usize); 3]>;

/// The runs (a, b, count) of offsets a in [0, `len_a`) of one window and b = (a + `shift`) mod
/// `cells` in [0, `len_b`) of another, each run consecutive in both.
fn runs(len_a: usize, shift: usize, len_b: usize, cells: usize) -> Runs {
    // b wraps at most once over a window of at most the circle: at most two runs, kept on the
    // stack (this is asked for every way in at every knot).
    let mut out = Runs::new();
    let (mut a, mut b) = (0, shift);
    while a < len_a {
        if b < len_b {
            let count = (len_a - a).min(len_b - b);
            out.push((a, b, count));
            a += count;
            b += count;
        } else {
            a += (len_a - a).min(cells - b);
            b = cells;
        }
        if b == cells {
            b = 0;
        }
    }
    out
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
    // The window in this grid's cells: WINDOW fine cells per fine knot spacing.
    let window = (WINDOW as f64 * FINE.width() * (KNOTS - 1) as f64 * knots.spacing / cell)
        .round()
        .max(1.0) as usize;
    // The costs of the cells of one knot's window, by offset.
    let e0 = &evals[0];
    let mut cost = vec![f64::INFINITY; e0.len];
    let margin0 = e0.of(&e0.margin, slot);
    match start {
        Some(v) => {
            if let Some(o) = e0.offset(res.nearest(v)) {
                if margin0[o] > 0.0 {
                    cost[o] = 0.0;
                }
            }
        }
        None => {
            for (o, c) in cost.iter_mut().enumerate() {
                if margin0[o] > 0.0 {
                    *c = e0.of(&e0.cost, slot)[o];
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
    // The offset of the cheapest cell of knot `k`'s costs, the lowest cell of equal ones.
    let argmin = |k: usize, cost: &[f64]| {
        let e = &evals[k];
        (0..e.len)
            .min_by(|&a, &b| cost[a].total_cmp(&cost[b]).then(e.cell(a).cmp(&e.cell(b))))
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
    let widest = evals.iter().map(|e| e.len).max().expect("knots");
    // pred[k * widest + a]: the offset at knot k - 1 of the cheapest way into offset a at knot
    // k (u16::MAX where none), one allocation for all knots.
    let mut pred = vec![u16::MAX; k_count * widest];
    let mut next = vec![f64::INFINITY; widest];
    let mut both = vec![false; widest + 2 * window];
    // Per offset here: the ways in allowed (d in lo..=hi: the walk out from it while the cells
    // stay joined at both knots, none outside the limits), the cheapest found so far and where
    // it comes from.
    let mut lo = vec![0isize; widest];
    let mut hi = vec![0isize; widest];
    let mut best = vec![f64::INFINITY; widest];
    let mut arg = vec![u16::MAX; widest];
    let mut squares = vec![0.0f32; widest];
    // The ways in, in the order they are tried (the first of equal costs is kept): straight
    // on, then out to the left, then out to the right.
    let order: Vec<isize> = std::iter::once(0)
        .chain((1..=window as isize).map(|d| -d))
        .chain(1..=window as isize)
        .collect();
    for k in 1..k_count {
        let (prev, here) = (&evals[k - 1], &evals[k]);
        let (prev_rows, here_rows) = (prev.rows(slot), here.rows(slot));
        let (here_margin, here_link) = (here.of(&here.margin, slot), here.of(&here.link, slot));
        let prev_link = prev.of(&prev.link, slot);
        let len = here.len;
        let shift = shifts[k];
        // both[a]: the cell at a here and its plane's cell at the knot before are both linked
        // to their next cell; kept at `window + a`, with `window` cells either side that are
        // the circle's own on the whole circle and unlinked beside a corridor.
        let to_prev = res.add(res.add(here.first, -shift), -(prev.first as isize));
        let joined = &mut both[..len + 2 * window];
        joined.fill(false);
        for (a0, b0, count) in runs(len, to_prev, prev.len, cells) {
            let linked = here_link[a0..a0 + count]
                .iter()
                .zip(&prev_link[b0..b0 + count]);
            for (b, (&h, &p)) in joined[window + a0..].iter_mut().zip(linked) {
                *b = h && p;
            }
        }
        if here.whole() {
            for x in 0..window {
                joined[x] = joined[len + x];
                joined[window + len + x] = joined[window + x];
            }
        }
        for a in 0..len {
            // Walk out from a while the cells stay joined at both knots.
            let left = joined[a..window + a]
                .iter()
                .rev()
                .take_while(|&&b| b)
                .count();
            let right = joined[window + a..2 * window + a]
                .iter()
                .take_while(|&&b| b)
                .count();
            (lo[a], hi[a]) = if here_margin[a] > 0.0 {
                (-(left as isize), right as isize)
            } else {
                (1, 0)
            };
            best[a] = f64::INFINITY;
            arg[a] = u16::MAX;
        }
        for &d in &order {
            // Offset a here comes from the cell d - shift from its own at the knot before.
            let from = res.add(
                res.add(res.add(here.first, d), -shift),
                -(prev.first as isize),
            );
            for (a0, b0, count) in runs(len, from, prev.len, cells) {
                let sq = &mut squares[..count];
                sq.fill(0.0);
                for n in 0..7 {
                    price(
                        sq,
                        &here_rows[n * len + a0..][..count],
                        &prev_rows[n * prev.len + b0..][..count],
                    );
                }
                let ways = lo[a0..a0 + count]
                    .iter()
                    .zip(&hi[a0..a0 + count])
                    .zip(best[a0..a0 + count].iter_mut())
                    .zip(arg[a0..a0 + count].iter_mut())
                    .zip(&cost[b0..b0 + count])
                    .zip(sq.iter());
                for (t, (((((&lo, &hi), best), arg), &c), &s)) in ways.enumerate() {
                    // A cell not reached at the knot before costs inf: never taken.
                    let total = c + f64::from(s) * scale;
                    if lo <= d
                        && d <= hi
                        && total < *best
                        && (s <= NEAR_SQUARES
                            || !far(here_rows, len, a0 + t, prev_rows, prev.len, b0 + t))
                    {
                        *best = total;
                        *arg = (b0 + t) as u16;
                    }
                }
            }
        }
        let here_cost = here.of(&here.cost, slot);
        for a in 0..len {
            next[a] = if arg[a] != u16::MAX {
                best[a] + here_cost[a]
            } else {
                f64::INFINITY
            };
        }
        pred[k * widest..k * widest + len].copy_from_slice(&arg[..len]);
        if next[..len].iter().all(|c| !c.is_finite()) {
            let mut o = argmin(k - 1, &cost);
            for back in (1..k).rev() {
                o = pred[back * widest + o] as usize;
            }
            return Err(SearchFailure {
                knot: k,
                first: Some(res.angle(evals[0].cell(o))),
            });
        }
        cost.clear();
        cost.extend_from_slice(&next[..len]);
    }

    let last = k_count - 1;
    let end = match goal {
        Some(g) => {
            let reached = evals[last]
                .offset(res.nearest(g))
                .filter(|&o| cost[o].is_finite());
            let Some(o) = reached else {
                // The goal's arm angle is not reached: report where the cheapest path began.
                let mut o = argmin(last, &cost);
                for back in (1..k_count).rev() {
                    o = pred[back * widest + o] as usize;
                }
                return Err(SearchFailure {
                    knot: last,
                    first: Some(res.angle(evals[0].cell(o))),
                });
            };
            o
        }
        None => argmin(last, &cost),
    };
    let total = cost[end];
    // The path's offsets, then its cells.
    let mut path = vec![end; k_count];
    for k in (1..k_count).rev() {
        path[k - 1] = pred[k * widest + path[k]] as usize;
    }
    let path: Vec<usize> = path
        .iter()
        .enumerate()
        .map(|(k, &o)| evals[k].cell(o))
        .collect();
    let mut phi = vec![res.angle(path[0]) + knots.offsets[0]; k_count];
    for k in 1..k_count {
        let here = res.angle(path[k]) + knots.offsets[k];
        phi[k] = phi[k - 1] + wrap_to_circle(here - phi[k - 1]);
    }
    // Smoothing takes out the grid's staircase, moving each knot by at most SMOOTHING_REACH
    // cells and only across cells joined to its own.
    let bounds: Vec<(f64, f64)> = (0..k_count)
        .map(|k| {
            let link = |i: usize| evals[k].link_at(slot, i);
            let (mut left, mut right) = (0, 0);
            let mut i = path[k];
            while left < SMOOTHING_REACH && link(res.add(i, -1)) {
                left += 1;
                i = res.add(i, -1);
            }
            let mut i = path[k];
            while right < SMOOTHING_REACH && link(i) {
                right += 1;
                i = res.add(i, 1);
            }
            (phi[k] - left as f64 * cell, phi[k] + right as f64 * cell)
        })
        .collect();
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

    /// The dynamic programme as first written, the independent truth for the vectorised one:
    /// each cell's joints as one vector, each pair of cells priced on its own with a running
    /// largest step, the walk taken cell by cell around the circle. Its path's cost, or where
    /// it fails.
    fn plain(knots: &Knots<'_>, cfg: usize, ends: Ends) -> Result<f64, SearchFailure> {
        let evals = knots.evals;
        let res = evals[0].res;
        let (cells, cell) = (res.cells, res.width());
        let slot = evals[0].slot(cfg);
        let window = (WINDOW as f64 * FINE.width() * (KNOTS - 1) as f64 * knots.spacing / cell)
            .round()
            .max(1.0) as usize;
        let margin = |e: &KnotEval, i: usize| {
            e.offset(i)
                .map_or(f64::NEG_INFINITY, |o| e.margin[slot * e.len + o])
        };
        let node = |e: &KnotEval, i: usize| e.cost[slot * e.len + e.offset(i).unwrap()];
        let joints = |e: &KnotEval, i: usize| -> [f32; 7] {
            let o = e.offset(i).unwrap();
            std::array::from_fn(|n| e.rows(slot)[n * e.len + o])
        };
        let argmin = |cost: &[f64]| {
            (0..cells)
                .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
                .unwrap()
        };
        let mut cost = vec![f64::INFINITY; cells];
        match ends.start {
            Some(v) => {
                let i = res.nearest(v);
                if margin(&evals[0], i) > 0.0 {
                    cost[i] = 0.0;
                }
            }
            None => {
                for (i, c) in cost.iter_mut().enumerate() {
                    if margin(&evals[0], i) > 0.0 {
                        *c = node(&evals[0], i);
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
        let scale = 1.0 / (JOINT_SCALE * JOINT_SCALE);
        let mut pred = vec![vec![usize::MAX; cells]; evals.len()];
        let back = |pred: &[Vec<usize>], k: usize, mut i: usize| {
            for b in (1..k).rev() {
                i = pred[b][i];
            }
            res.angle(i)
        };
        for k in 1..evals.len() {
            let (prev, here) = (&evals[k - 1], &evals[k]);
            let delta = knots.offsets[k - 1] - knots.offsets[k];
            let shift = (wrap_to_circle(delta) / cell).round() as isize;
            let both = |j: usize| here.link_at(slot, j) && prev.link_at(slot, res.add(j, -shift));
            let mut next = vec![f64::INFINITY; cells];
            for j in 0..cells {
                if margin(here, j) <= 0.0 {
                    continue;
                }
                let mut ways = vec![j];
                let mut jj = j;
                for _ in 0..window {
                    if !both(res.add(jj, -1)) {
                        break;
                    }
                    jj = res.add(jj, -1);
                    ways.push(jj);
                }
                let mut jj = j;
                for _ in 0..window {
                    if !both(jj) {
                        break;
                    }
                    jj = res.add(jj, 1);
                    ways.push(jj);
                }
                let (qj, mut best, mut arg) = (joints(here, j), f64::INFINITY, None);
                for jj in ways {
                    let i = res.add(jj, -shift);
                    if !cost[i].is_finite() {
                        continue;
                    }
                    let qi = joints(prev, i);
                    let (mut largest, mut squares) = (0.0f32, 0.0f32);
                    for n in 0..7 {
                        let d = qj[n] - qi[n];
                        largest = largest.max(d.abs());
                        squares += d * d;
                    }
                    let total = cost[i] + f64::from(squares) * scale;
                    if largest <= MAX_CELL_STEP as f32 && total < best {
                        (best, arg) = (total, Some(i));
                    }
                }
                if let Some(i) = arg {
                    next[j] = best + node(here, j);
                    pred[k][j] = i;
                }
            }
            if next.iter().all(|c| !c.is_finite()) {
                return Err(SearchFailure {
                    knot: k,
                    first: Some(back(&pred, k, argmin(&cost))),
                });
            }
            cost = next;
        }
        let last = evals.len() - 1;
        match ends.goal {
            Some(g) if !cost[res.nearest(g)].is_finite() => Err(SearchFailure {
                knot: last,
                first: Some(back(&pred, evals.len(), argmin(&cost))),
            }),
            Some(g) => Ok(cost[res.nearest(g)]),
            None => Ok(cost[argmin(&cost)]),
        }
    }

    #[test]
    fn search_costs_what_the_plain_programme_does() {
        use super::super::band::GuardedLimits;
        use super::super::path::LinePath;
        use super::super::sample::{Sample, offsets};
        use crate::kinematics::{ElbowConstraints, SrsRobot, flange_pose};
        let robot = SrsRobot::LWA;
        let guard = GuardedLimits::new(robot.limits());
        let none = ElbowConstraints::none();
        let admissible = Admissible {
            limits: guard.get(),
            constraints: &none,
        };
        let mut uniform = crate::kinematics::test_draws::uniform(0x24_0003);
        let (mut compared, mut found, mut failed) = (0, 0, 0);
        for line in 0..24 {
            let mut q = [[0.0; 7]; 2];
            for end in &mut q {
                for (j, x) in end.iter_mut().enumerate() {
                    *x = uniform(guard.get().lower[j], guard.get().upper[j]);
                }
            }
            let path = LinePath::new(flange_pose(&robot, &q[0]), flange_pose(&robot, &q[1]));
            let Ok(samples) = (0..KNOTS)
                .map(|k| Sample::at(&robot, &path, k as f64 / (KNOTS - 1) as f64, k))
                .collect::<Result<Vec<_>, _>>()
            else {
                continue;
            };
            let all_offsets = offsets(&samples);
            let coarse: Vec<KnotEval> = samples
                .iter()
                .step_by(COARSE_STEP)
                .map(|s| KnotEval::all(&s.ik, &admissible, &COARSE))
                .collect();
            let coarse_offsets: Vec<f64> =
                all_offsets.iter().copied().step_by(COARSE_STEP).collect();
            for cfg in 0..8 {
                let ends = match (line + cfg) % 4 {
                    0 => Ends::default(),
                    1 => Ends {
                        start: Some(uniform(-PI, PI)),
                        goal: None,
                    },
                    2 => Ends {
                        start: None,
                        goal: Some(uniform(-PI, PI)),
                    },
                    _ => Ends {
                        start: Some(uniform(-PI, PI)),
                        goal: Some(uniform(-PI, PI)),
                    },
                };
                let knots = Knots {
                    evals: &coarse,
                    offsets: &coarse_offsets,
                    spacing: COARSE_STEP as f64 / (KNOTS - 1) as f64,
                };
                let mut check = |knots: &Knots<'_>| {
                    let got = search(knots, cfg, ends).map(|f| f.cost);
                    let want = plain(knots, cfg, ends);
                    match (&got, &want) {
                        (Ok(a), Ok(b)) => {
                            assert_eq!(a.to_bits(), b.to_bits(), "line {line} cfg {cfg}")
                        }
                        _ => assert_eq!(got, want, "line {line} cfg {cfg}"),
                    }
                    compared += 1;
                    if got.is_ok() {
                        found += 1;
                    } else {
                        failed += 1;
                    }
                };
                check(&knots);
                // Corridors about a random arm angle at every knot, narrow and half the circle
                // wide, some across the cell that wraps.
                for reach in [CORRIDOR, 40, FINE.cells() / 2] {
                    let centre = FINE.nearest(uniform(-PI, PI));
                    let fine: Vec<KnotEval> = samples
                        .iter()
                        .enumerate()
                        .map(|(k, s)| {
                            let c = FINE.add(centre, (k % 5) as isize - 2);
                            KnotEval::corridor(&s.ik, &admissible, &FINE, cfg, c, reach)
                        })
                        .collect();
                    check(&Knots {
                        evals: &fine,
                        offsets: &all_offsets,
                        spacing: 1.0 / (KNOTS - 1) as f64,
                    });
                }
            }
        }
        // Both answers are exercised, not only one.
        assert!(
            compared > 400 && found > 50 && failed > 50,
            "{compared} {found} {failed}"
        );
    }

    #[test]
    fn singularity_cost_grows_towards_the_singularity() {
        assert_eq!(node_cost(1.0, 1.0), 0.0);
        assert!(node_cost(1.0, 0.01) > node_cost(1.0, 0.2));
        assert!(node_cost(0.1, 1.0) > node_cost(0.4, 1.0));
    }
}
