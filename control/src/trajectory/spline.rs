//! The cubic spline through the waypoints (chord-length parameter).

#[allow(unused_imports)]
use super::*;

// ---------------------------------------------------------------------------------------------
// Spline
// ---------------------------------------------------------------------------------------------

/// End condition of the cubic spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplineEnd {
    /// Clamped to the chord directions: `p'(σ_0)` = unit direction of the first leg,
    /// `p'(σ_N)` = unit direction of the last leg. The path starts and ends exactly along the
    /// first / last leg (a vehicle at the first waypoint pointing along the first leg is on the
    /// path with zero heading error).
    #[default]
    ChordTangent,
    /// Natural: `p''(σ_0) = p''(σ_N) = 0`.
    Natural,
}

/// Position and derivatives with respect to the spline parameter σ (chord length) [m, –, 1/m,
/// 1/m²], NED.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineDerivatives {
    /// `p(σ)` \[m\].
    pub position: [f64; 3],
    /// `dp/dσ` \[–\].
    pub d1: [f64; 3],
    /// `d²p/dσ²` \[1/m\].
    pub d2: [f64; 3],
    /// `d³p/dσ³` \[1/m²\] (piecewise constant, jumps at the waypoints).
    pub d3: [f64; 3],
}

/// A C² cubic spline through the waypoints, one cubic per coordinate, parametrised by the
/// cumulative chord length σ \[m\] (see the module docs for the equations).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline3 {
    /// `σ_i` at each waypoint \[m\]; `σ_0 = 0`.
    pub(super) knots: Vec<f64>,
    /// Per segment the coefficients `[a, b, c, d]` of `a + bτ + cτ² + dτ³`, τ = σ − σ_i.
    pub(super) coeffs: Vec<[Vector3<f64>; 4]>,
    /// Per segment `[b, 2c, 3d]`, the coefficients of `p'(τ)` (the arc-length inversion
    /// evaluates `|p'|` a dozen times per call; the products are exact hoists, same bits).
    pub(super) derivative_coeffs: Vec<[Vector3<f64>; 3]>,
    /// Per segment `max |p''|` (p'' is linear in τ, so its norm is largest at an end), which
    /// bounds `|d|p'|/dσ|`: the arc-length inversion's Newton error bound.
    pub(super) second_derivative_bound: Vec<f64>,
}

impl CubicSpline3 {
    /// Builds the spline through every waypoint with the given end condition.
    pub fn new(waypoints: &Waypoints, end: SplineEnd) -> Self {
        let pts: Vec<Vector3<f64>> = waypoints.points().iter().map(|p| v3(*p)).collect();
        let n_seg = pts.len() - 1;
        let h: Vec<f64> = pts.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let mut knots = Vec::with_capacity(pts.len());
        let mut sigma = 0.0;
        knots.push(0.0);
        for hi in &h {
            sigma += hi;
            knots.push(sigma);
        }
        let delta: Vec<Vector3<f64>> = (0..n_seg).map(|i| (pts[i + 1] - pts[i]) / h[i]).collect();

        // Tridiagonal system lower[i] M[i-1] + diag[i] M[i] + upper[i] M[i+1] = rhs[i].
        let n = pts.len();
        let mut lower = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut upper = vec![0.0; n];
        let mut rhs = vec![Vector3::zeros(); n];
        for i in 1..n - 1 {
            lower[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            upper[i] = h[i];
            rhs[i] = 6.0 * (delta[i] - delta[i - 1]);
        }
        match end {
            SplineEnd::Natural => {
                diag[0] = 1.0;
                diag[n - 1] = 1.0;
            }
            SplineEnd::ChordTangent => {
                // 2h0 M0 + h0 M1 = 6(Δ0 − p'0) with p'0 = Δ0: right-hand side zero; same at the end.
                diag[0] = 2.0 * h[0];
                upper[0] = h[0];
                lower[n - 1] = h[n_seg - 1];
                diag[n - 1] = 2.0 * h[n_seg - 1];
            }
        }
        // Thomas algorithm; the matrix is strictly diagonally dominant, so no pivoting needed.
        let mut c_prime = vec![0.0; n];
        let mut d_prime = vec![Vector3::zeros(); n];
        c_prime[0] = upper[0] / diag[0];
        d_prime[0] = rhs[0] / diag[0];
        for i in 1..n {
            let denom = diag[i] - lower[i] * c_prime[i - 1];
            c_prime[i] = upper[i] / denom;
            d_prime[i] = (rhs[i] - d_prime[i - 1] * lower[i]) / denom;
        }
        let mut m = vec![Vector3::zeros(); n];
        m[n - 1] = d_prime[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = d_prime[i] - m[i + 1] * c_prime[i];
        }

        let coeffs = (0..n_seg)
            .map(|i| {
                let hi = h[i];
                let a = pts[i];
                let b = delta[i] - (2.0 * m[i] + m[i + 1]) * (hi / 6.0);
                let c = m[i] * 0.5;
                let d = (m[i + 1] - m[i]) / (6.0 * hi);
                [a, b, c, d]
            })
            .collect::<Vec<_>>();
        let derivative_coeffs = coeffs
            .iter()
            .map(|[_, b, c, d]| [*b, 2.0 * c, 3.0 * d])
            .collect();
        let second_derivative_bound = coeffs
            .iter()
            .zip(&h)
            .map(|([_, _, c, d], hi)| (2.0 * c).norm().max((2.0 * c + 6.0 * d * *hi).norm()))
            .collect();
        Self {
            knots,
            coeffs,
            derivative_coeffs,
            second_derivative_bound,
        }
    }

    /// Number of segments (waypoints − 1).
    pub fn segment_count(&self) -> usize {
        self.coeffs.len()
    }

    /// `σ_i` at each waypoint \[m\] (cumulative chord length, `σ_0 = 0`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Total chord length `σ_N` \[m\].
    pub fn chord_length(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// Segment index containing σ (clamped to the spline), the segment to the right at a knot.
    fn segment_of(&self, sigma: f64) -> usize {
        let idx = self.knots.partition_point(|k| *k <= sigma);
        idx.saturating_sub(1).min(self.segment_count() - 1)
    }

    /// Evaluates segment `segment` (clamped to the valid range) at local parameter
    /// `local = σ − σ_segment` \[m\]. Evaluating segment `i − 1` at `local = h_{i−1}` and segment
    /// `i` at 0 gives the left and right limits at knot `i`.
    pub fn evaluate_on_segment(&self, segment: usize, local: f64) -> SplineDerivatives {
        let e = self.eval_v(segment, local);
        SplineDerivatives {
            position: arr(e[0]),
            d1: arr(e[1]),
            d2: arr(e[2]),
            d3: arr(e[3]),
        }
    }

    /// Evaluates at σ \[m\] (clamped to `[0, σ_N]`).
    pub fn evaluate(&self, sigma: f64) -> SplineDerivatives {
        let sigma = sigma.clamp(0.0, self.chord_length());
        let seg = self.segment_of(sigma);
        self.evaluate_on_segment(seg, sigma - self.knots[seg])
    }

    pub(super) fn eval_v(&self, segment: usize, t: f64) -> [Vector3<f64>; 4] {
        let [a, b, c, d] = self.coeffs[segment.min(self.coeffs.len() - 1)];
        let p = a + (b + (c + d * t) * t) * t;
        let d1 = b + (2.0 * c + 3.0 * d * t) * t;
        let d2 = 2.0 * c + 6.0 * d * t;
        let d3 = 6.0 * d;
        [p, d1, d2, d3]
    }

    pub(super) fn speed(&self, segment: usize, t: f64) -> f64 {
        let [b, c2, d3] = self.derivative_coeffs[segment];
        (b + (c2 + d3 * t) * t).norm()
    }
}
