//! A quintic smoothing spline through values at evenly spaced knots on [0, 1]: the continuous
//! strategy's arm plane between its knots. Its third derivative is continuous (the spline is
//! C4), so the joint path's jerk is bounded by the path's geometry, not by the knots' spacing;
//! and it fits the knots rather than passing through them, because they come from a search on
//! a grid and are noisy: a curve through them would turn their noise, divided by the cube of
//! their spacing, into jerk.
//!
//! It minimises sum_i w_i (f(x_i) - y_i)^2 + lambda * integral of f'''(x)^2 over [0, 1], its
//! ends pinned to the first and last values, over the uniform quintic B-splines with a knot at
//! every value: the smoothing spline of that criterion (Reinsch's, one order up), which is a
//! quintic spline with knots at the data. Lambda is set by a length in s: wiggles shorter than
//! it are damped, longer ones followed (the fit is a low-pass filter whose gain is
//! 1 / (1 + lambda omega^6) at angular frequency omega).

use std::f64::consts::PI;

/// Wiggles of the knots' values shorter than this (in s, the path parameter) are smoothed
/// away, longer ones followed: a fifth of the path, so that the arm plane still bends where
/// the band makes it within the path's quarter, and the sawtooth of a search on a 1-deg grid
/// at 1/48 of the path is gone.
pub(crate) const SMOOTHING_LENGTH: f64 = 0.2;

/// How many times the weight of a knot whose fitted value a caller refuses is raised (by
/// WEIGHT_STEP each time) before the fit is taken as it is: 1e8 at the end, where the fit
/// passes through the knot to within its rounding.
const ROUNDS: usize = 4;
const WEIGHT_STEP: f64 = 100.0;

/// Coefficients of a B-spline span: the degree plus one.
const SPAN: usize = 6;

/// A uniform quintic B-spline on [0, 1] with a knot at each of `count` evenly spaced values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spline {
    /// Its coefficients, count + 4 of them: span k (between values k and k + 1) is made of
    /// coefficients k..k + 6.
    coefficients: Vec<f64>,
    count: usize,
}

/// The uniform B-spline basis of degree N - 1 on one span at t in [0, 1]: the weights of its
/// N coefficients (de Boor's triangle; on unit knot spacing every denominator is the degree
/// of its row).
fn basis<const N: usize>(t: f64) -> [f64; N] {
    let mut b = [0.0; N];
    b[0] = 1.0;
    for j in 1..N {
        let mut saved = 0.0;
        for (r, x) in b.iter_mut().enumerate().take(j) {
            let temp = *x / j as f64;
            // (right[r + 1], left[j - r]) of the recursion: (r + 1 - t, t + j - r - 1).
            *x = saved + (r as f64 + 1.0 - t) * temp;
            saved = (t + (j - r) as f64 - 1.0) * temp;
        }
        b[j] = saved;
    }
    b
}

/// A partition of unity over `count` evenly spaced knots on [0, 1] that is as smooth as the
/// spline (C4): at `x` (clamped), the weights of knots `first..first + 6`, which reach two
/// knots before the first and three after the last near the ends (the caller extends its
/// values there). Weighted by it, values that are a linear function of the knot's index give
/// that function back, at any x.
pub(crate) fn partition(count: usize, x: f64) -> Partition {
    let u = x.clamp(0.0, 1.0) * (count - 1) as f64;
    let span = (u.floor() as usize).min(count - 2);
    Partition {
        span,
        weights: quintic(u - span as f64),
    }
}

/// [`basis`] of degree 5 by its polynomials (the uniform B-spline's matrix, times 120), each
/// by Horner's rule: the planner evaluates it several times a waypoint.
fn quintic(t: f64) -> [f64; SPAN] {
    const M: [[f64; SPAN]; SPAN] = [
        [1.0, -5.0, 10.0, -10.0, 5.0, -1.0],
        [26.0, -50.0, 20.0, 20.0, -20.0, 5.0],
        [66.0, 0.0, -60.0, 0.0, 30.0, -10.0],
        [26.0, 50.0, 20.0, -20.0, -20.0, 10.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, -5.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    ];
    M.map(|c| (c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))) / 120.0)
}

/// The weights of [`partition`] at one x: also those of the spline's coefficients there.
pub(crate) struct Partition {
    /// The span holding x (between knots span and span + 1).
    span: usize,
    /// The weights of knots first()..first() + 6.
    pub weights: [f64; SPAN],
}

impl Partition {
    /// The knot of the first weight: weight r stands at knot span + r - 2 (its coefficient's
    /// Greville abscissa).
    pub fn first(&self) -> isize {
        self.span as isize - 2
    }
}

/// A symmetric positive definite matrix of half-bandwidth SPAN - 1: `rows[i][d]` is A[i][i + d].
#[derive(Clone)]
struct Banded {
    rows: Vec<[f64; SPAN]>,
}

impl Banded {
    fn zeros(n: usize) -> Self {
        Banded {
            rows: vec![[0.0; SPAN]; n],
        }
    }

    /// A += weight * a a^T, `a` the weights of coefficients `first..first + SPAN`.
    fn add_outer(&mut self, first: usize, a: &[f64; SPAN], weight: f64) {
        for p in 0..SPAN {
            for q in p..SPAN {
                self.rows[first + p][q - p] += weight * a[p] * a[q];
            }
        }
    }

    /// A x.
    fn mul(&self, x: &[f64]) -> Vec<f64> {
        let n = self.rows.len();
        let mut y = vec![0.0; n];
        for i in 0..n {
            y[i] += self.rows[i][0] * x[i];
            for d in 1..SPAN.min(n - i) {
                y[i] += self.rows[i][d] * x[i + d];
                y[i + d] += self.rows[i][d] * x[i];
            }
        }
        y
    }

    /// Its Cholesky factor U (A = U^T U), in the same band.
    fn cholesky(mut self) -> Self {
        let n = self.rows.len();
        for i in 0..n {
            for d in 0..SPAN {
                let j = i + d;
                if j >= n {
                    break;
                }
                let mut s = self.rows[i][d];
                for k in j.saturating_sub(SPAN - 1)..i {
                    s -= self.rows[k][i - k] * self.rows[k][j - k];
                }
                self.rows[i][d] = if d == 0 {
                    s.sqrt()
                } else {
                    s / self.rows[i][0]
                };
            }
        }
        self
    }

    /// x with U^T U x = b, self being U.
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.rows.len();
        let mut y = b.to_vec();
        for i in 0..n {
            let before: f64 = (i.saturating_sub(SPAN - 1)..i)
                .map(|k| self.rows[k][i - k] * y[k])
                .sum();
            y[i] = (y[i] - before) / self.rows[i][0];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for d in 1..SPAN.min(n - i) {
                s -= self.rows[i][d] * y[i + d];
            }
            y[i] = s / self.rows[i][0];
        }
        y
    }
}

/// The weights of the coefficients of f''' (in units of the knot spacing) at t in a span:
/// f''' is the quadratic B-spline of the coefficients' third differences.
fn third(t: f64) -> [f64; SPAN] {
    let b = basis::<3>(t);
    let mut a = [0.0; SPAN];
    for r in 0..3 {
        a[r] -= b[r];
        a[r + 1] += 3.0 * b[r];
        a[r + 2] -= 3.0 * b[r];
        a[r + 3] += b[r];
    }
    a
}

impl Spline {
    /// The smoothing spline of `values` (at least three) at x = i / (n - 1), damping wiggles
    /// shorter than `length` (in x), through the first and last values. Where the fit at a
    /// knot is refused by `keeps(i, fitted)` (and the knot's own value is not), that knot's
    /// weight is raised and the fit made again, until none is refused or the weights have
    /// been raised ROUNDS times.
    pub fn smoothing(values: &[f64], length: f64, keeps: &dyn Fn(usize, f64) -> bool) -> Self {
        let n = values.len();
        // Two values leave a quadratic of the penalty's null space undetermined.
        assert!(n >= 3, "a smoothing spline needs three knots");
        // The penalty in units of the knot spacing: the gain is 1/2 at the wavelength `length`
        // when lambda (2 pi / wavelength)^6 = 1.
        let lambda = (length * (n - 1) as f64 / (2.0 * PI)).powi(6);
        let mut weights = vec![1.0; n];
        let mut spline = Spline::fit(values, &weights, lambda);
        // Which knots' own values are refused: those are not what a raised weight can mend.
        let mut own: Vec<Option<bool>> = vec![None; n];
        for _ in 0..ROUNDS {
            let mut raised = false;
            for i in 1..n - 1 {
                let x = i as f64 / (n - 1) as f64;
                if keeps(i, spline.at(x)) {
                    continue;
                }
                if *own[i].get_or_insert_with(|| keeps(i, values[i])) {
                    weights[i] *= WEIGHT_STEP;
                    raised = true;
                }
            }
            if !raised {
                break;
            }
            spline = Spline::fit(values, &weights, lambda);
        }
        spline
    }

    /// The minimiser of the criterion with knot weights `weights` and penalty `lambda`, its
    /// ends pinned.
    fn fit(values: &[f64], weights: &[f64], lambda: f64) -> Self {
        let n = values.len();
        let m = n + SPAN - 2;
        let mut normal = Banded::zeros(m);
        let mut rhs = vec![0.0; m];
        // The fitted value at knot i: span i (the last knot ends span n - 2).
        let at_knot = |i: usize| {
            let k = i.min(n - 2);
            (k, basis::<SPAN>((i - k) as f64))
        };
        for (i, (&y, &w)) in values.iter().zip(weights).enumerate() {
            let (k, b) = at_knot(i);
            normal.add_outer(k, &b, w);
            for (r, &br) in b.iter().enumerate() {
                rhs[k + r] += w * y * br;
            }
        }
        // The integral of f'''^2, exactly by 3-point Gauss-Legendre on each span (f''' is
        // quadratic there).
        let g = 0.5 * (0.6f64).sqrt();
        let gauss = [
            (0.5 - g, 5.0 / 18.0),
            (0.5, 8.0 / 18.0),
            (0.5 + g, 5.0 / 18.0),
        ];
        for k in 0..n - 1 {
            for &(t, w) in &gauss {
                normal.add_outer(k, &third(t), lambda * w);
            }
        }
        let factor = normal.clone().cholesky();
        // One step of refinement after each solve: a long smoothing length makes the normal
        // matrix ill-conditioned along the penalty's null space (the quadratics), where a bare
        // solve loses 1e-9 of the values.
        let solve = |b: &[f64]| {
            let mut x = factor.solve(b);
            let r: Vec<f64> = normal.mul(&x).iter().zip(b).map(|(ax, b)| b - ax).collect();
            for (x, d) in x.iter_mut().zip(factor.solve(&r)) {
                *x += d;
            }
            x
        };
        // The ends pinned by Lagrange multipliers: c = z - Z mu, with A z = rhs and A Z = G^T
        // for the two rows G of the end values, and G c = the ends.
        let ends = [(at_knot(0), values[0]), (at_knot(n - 1), values[n - 1])];
        let row = |(k, b): (usize, [f64; SPAN])| {
            let mut r = vec![0.0; m];
            r[k..k + SPAN].copy_from_slice(&b);
            r
        };
        let dot = |(k, b): (usize, [f64; SPAN]), c: &[f64]| -> f64 {
            b.iter().zip(&c[k..k + SPAN]).map(|(b, c)| b * c).sum()
        };
        let z = solve(&rhs);
        let zs = [solve(&row(ends[0].0)), solve(&row(ends[1].0))];
        let s = [
            [dot(ends[0].0, &zs[0]), dot(ends[0].0, &zs[1])],
            [dot(ends[1].0, &zs[0]), dot(ends[1].0, &zs[1])],
        ];
        let pin = |c: &mut Vec<f64>| {
            let r = [dot(ends[0].0, c) - ends[0].1, dot(ends[1].0, c) - ends[1].1];
            let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
            let mu = [
                (s[1][1] * r[0] - s[0][1] * r[1]) / det,
                (s[0][0] * r[1] - s[1][0] * r[0]) / det,
            ];
            for (i, x) in c.iter_mut().enumerate() {
                *x -= zs[0][i] * mu[0] + zs[1][i] * mu[1];
            }
        };
        let mut coefficients = z;
        // Twice: the second takes out what rounding left of the first (the ends then hold to
        // a few ulps).
        pin(&mut coefficients);
        pin(&mut coefficients);
        Spline {
            coefficients,
            count: n,
        }
    }

    /// The value at `x` in [0, 1] (clamped).
    pub fn at(&self, x: f64) -> f64 {
        self.at_partition(&partition(self.count, x))
    }

    /// The value where `p`, the [`partition`] of as many knots, was taken.
    pub fn at_partition(&self, p: &Partition) -> f64 {
        p.weights
            .iter()
            .zip(&self.coefficients[p.span..p.span + SPAN])
            .map(|(b, c)| b * c)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keep_all(_: usize, _: f64) -> bool {
        true
    }

    #[test]
    fn the_basis_is_a_partition_of_unity_and_reproduces_a_line() {
        for t in [0.0, 0.3, 0.5, 1.0] {
            let b = basis::<SPAN>(t);
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            // Coefficient j of span k at knot k + j - 2 (its Greville abscissa).
            let x: f64 = b
                .iter()
                .enumerate()
                .map(|(j, b)| b * (j as f64 - 2.0))
                .sum();
            assert!((x - t).abs() < 1e-15, "{t}: {x}");
        }
        // At a knot the quintic's weights are 1, 26, 66, 26, 1 over 120.
        let b = basis::<SPAN>(0.0);
        for (got, want) in b.iter().zip([1.0, 26.0, 66.0, 26.0, 1.0, 0.0]) {
            assert!((got - want / 120.0).abs() < 1e-15);
        }
    }

    #[test]
    fn the_quintic_polynomials_are_de_boors_basis() {
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            for (a, b) in quintic(t).iter().zip(basis::<SPAN>(t)) {
                assert!((a - b).abs() < 1e-15, "{t}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_quadratic_is_fitted_exactly_whatever_the_smoothing() {
        // A quadratic has no third derivative: the penalty does not see it. On 21 knots and on
        // the fallback's 401 (whose penalty, lambda = 4e6 at SMOOTHING_LENGTH, is the largest
        // the planner uses, and whose conditioning leaves about 1e-9 of rounding: nothing
        // against the 1-deg grid the knots come from).
        for (n, length) in [
            (21, 0.05),
            (21, SMOOTHING_LENGTH),
            (21, 2.0),
            (401, SMOOTHING_LENGTH),
        ] {
            let quadratic = |x: f64| 0.3 - 1.2 * x + 2.5 * x * x;
            let values: Vec<f64> = (0..n)
                .map(|i| quadratic(i as f64 / (n - 1) as f64))
                .collect();
            let s = Spline::smoothing(&values, length, &keep_all);
            for k in 0..=200 {
                let x = k as f64 / 200.0;
                let error = s.at(x) - quadratic(x);
                assert!(error.abs() < 1e-8, "{n} {length} {x}: {error}");
            }
        }
    }

    /// The third derivative of `s` at `x` by a central difference of step `h`.
    fn third_difference(s: &Spline, x: f64, h: f64) -> f64 {
        (s.at(x + 2.0 * h) - 2.0 * s.at(x + h) + 2.0 * s.at(x - h) - s.at(x - 2.0 * h))
            / (2.0 * h * h * h)
    }

    #[test]
    fn the_fit_of_noisy_knots_has_a_continuous_small_third_derivative_and_pinned_ends() {
        // sin(3x) on 49 knots with a 1e-3 rad sawtooth of the grid's kind added.
        let n = 49;
        let truth = |x: f64| (3.0 * x).sin();
        let values: Vec<f64> = (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                truth(x) + if i % 2 == 0 { 1e-3 } else { -1e-3 }
            })
            .collect();
        let s = Spline::smoothing(&values, SMOOTHING_LENGTH, &keep_all);
        assert!((s.at(0.0) - values[0]).abs() < 1e-15);
        assert!((s.at(1.0) - values[n - 1]).abs() < 1e-15);
        let h = 2e-4;
        for i in 1..n - 1 {
            let x = i as f64 / (n - 1) as f64;
            // Near the curve the noise was added to, away from the pinned ends.
            if (0.1..=0.9).contains(&x) {
                assert!((s.at(x) - truth(x)).abs() < 3e-3, "{x}: {}", s.at(x));
            }
            // Across a knot the third derivative does not step (a cubic spline's steps by
            // 6 (second difference of the values) / spacing^3, here about 3e4)...
            let (left, right) = (
                third_difference(&s, x - 3.0 * h, h),
                third_difference(&s, x + 3.0 * h, h),
            );
            assert!((left - right).abs() < 1.0, "knot {i}: {left} vs {right}");
            // ... and stays of the order of the truth's, 27.
            assert!(left.abs() < 60.0, "knot {i}: {left}");
        }
    }

    #[test]
    fn a_refused_fit_is_pulled_onto_its_knot() {
        // A spike the smoothing would cut: the caller keeps only values near the knots.
        let mut values = vec![0.0; 25];
        values[12] = 0.5;
        let near = |i: usize, v: f64| (v - values[i]).abs() < 1e-3;
        let free = Spline::smoothing(&values, SMOOTHING_LENGTH, &keep_all);
        assert!(free.at(0.5) < 0.4, "{}", free.at(0.5));
        let held = Spline::smoothing(&values, SMOOTHING_LENGTH, &near);
        assert!((held.at(0.5) - 0.5).abs() < 1e-3, "{}", held.at(0.5));
    }
}
