//! A natural cubic spline through values at evenly spaced knots on [0, 1]: the continuous
//! strategy's arm plane between its knots, so that the joint path is twice differentiable and
//! every waypoint's acceleration is finite (straight pieces would put a kink, an unbounded
//! acceleration, at every knot).

/// The spline through `values[i]` at x = i / (n - 1), with zero second derivative at both ends.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spline {
    values: Vec<f64>,
    /// The second derivative at each knot (in units of the knot spacing).
    second: Vec<f64>,
}

impl Spline {
    /// The natural spline through `values` (at least two).
    pub fn natural(values: Vec<f64>) -> Self {
        let n = values.len();
        assert!(n >= 2, "a spline needs two knots");
        // Thomas' algorithm on M[i-1] + 4 M[i] + M[i+1] = 6 (y[i-1] - 2 y[i] + y[i+1]) for the
        // inner knots, M = 0 at both ends.
        let mut second = vec![0.0; n];
        if n > 2 {
            let inner = n - 2;
            let mut diag = vec![4.0; inner];
            let mut rhs: Vec<f64> = (1..n - 1)
                .map(|i| 6.0 * (values[i - 1] - 2.0 * values[i] + values[i + 1]))
                .collect();
            for i in 1..inner {
                let w = 1.0 / diag[i - 1];
                diag[i] -= w;
                rhs[i] -= w * rhs[i - 1];
            }
            second[inner] = rhs[inner - 1] / diag[inner - 1];
            for i in (0..inner - 1).rev() {
                second[i + 1] = (rhs[i] - second[i + 2]) / diag[i];
            }
        }
        Spline { values, second }
    }

    /// The value at `x` in [0, 1] (clamped).
    pub fn at(&self, x: f64) -> f64 {
        let n = self.values.len();
        let u = x.clamp(0.0, 1.0) * (n - 1) as f64;
        let i = (u.floor() as usize).min(n - 2);
        let t = u - i as f64;
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let (m0, m1) = (self.second[i], self.second[i + 1]);
        let r = 1.0 - t;
        r * y0 + t * y1 + ((r * r * r - r) * m0 + (t * t * t - t) * m1) / 6.0
    }

    /// The values at the knots.
    pub fn knots(&self) -> &[f64] {
        &self.values
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_its_knots_and_reproduces_a_line() {
        let s = Spline::natural(vec![0.0, 0.5, 1.0, 1.5, 2.0]);
        for i in 0..5 {
            assert!((s.at(i as f64 / 4.0) - 0.5 * i as f64).abs() < 1e-15);
        }
        assert!((s.at(0.3) - 0.6).abs() < 1e-15);
    }

    #[test]
    fn is_twice_differentiable_across_a_knot() {
        // Samples of a smooth curve: the spline's second difference is continuous at the knots
        // (the linear interpolant's would be a spike there).
        let values: Vec<f64> = (0..11).map(|i| (i as f64 / 10.0 * 3.0).sin()).collect();
        let s = Spline::natural(values);
        let h = 1e-4;
        let second = |x: f64| (s.at(x + h) - 2.0 * s.at(x) + s.at(x - h)) / (h * h);
        for k in 1..10 {
            let x = k as f64 / 10.0;
            let (left, right) = (second(x - 3.0 * h), second(x + 3.0 * h));
            assert!((left - right).abs() < 0.05, "knot {k}: {left} vs {right}");
            // Near the true second derivative, -9 sin(3x), away from the free ends.
            if (3..=7).contains(&k) {
                let truth = -9.0 * (3.0 * x).sin();
                assert!(
                    (second(x) - truth).abs() < 0.05 * truth.abs(),
                    "knot {k}: {} vs {truth}",
                    second(x)
                );
            }
        }
        let two = Spline::natural(vec![1.0, 3.0]);
        assert!((two.at(0.25) - 1.5).abs() < 1e-15);
    }
}
