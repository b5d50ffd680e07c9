//! Spline bases `b_i(s)`, `s ∈ [0, 1]`, and their derivatives (paper eq. 3).
//!
//! Every kind is stored the same way: a list of spans `[s_j, s_{j+1})`, the
//! index of the first of the `p + 1` basis functions that are non-zero on the
//! span, and for each of them the Taylor coefficients of the polynomial in
//! `x = s − s_j`. Evaluating `b`, `b'`, `b''`, `b'''`, … is then Horner's rule,
//! whatever the kind. The coefficients come from de Boor's recurrence
//! (clamped B-splines, any degree, uniform or user knots) or from the constant
//! basis matrices of the uniform cubic B-spline and of Catmull–Rom.

use crate::error::{Error, Result};

/// Largest supported degree.
pub const MAX_DEGREE: usize = 9;
/// Number of basis functions non-zero on a span, at most.
pub const MAX_SUPPORT: usize = MAX_DEGREE + 1;
/// Highest derivative order an evaluation returns.
pub const MAX_DERIV: usize = 4;

/// `FALLING[k][m] = m!/(m−k)!` (`0` for `m < k`): the factor of `x^{m−k}` in `d^k/dx^k x^m`.
const FALLING: [[f64; MAX_SUPPORT]; MAX_DERIV + 1] = {
    let mut t = [[0.0; MAX_SUPPORT]; MAX_DERIV + 1];
    let mut k = 0;
    while k <= MAX_DERIV {
        let mut m = k;
        while m < MAX_SUPPORT {
            let mut f = 1u64;
            let mut r = m - k + 1;
            while r <= m {
                f *= r as u64;
                r += 1;
            }
            t[k][m] = f as f64;
            m += 1;
        }
        k += 1;
    }
    t
};

/// The kind of a spline curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveKind {
    /// Clamped B-spline of any degree ≥ 2, uniform or user knots.
    BSpline,
    /// Unclamped uniform cubic B-spline.
    UniformBSpline,
    /// Uniform Catmull–Rom: interpolates every control point but the first and last.
    CatmullRom,
}

impl CurveKind {
    /// The name used in the Python API and in scene files.
    pub fn name(self) -> &'static str {
        match self {
            CurveKind::BSpline => "bspline",
            CurveKind::UniformBSpline => "uniform_bspline",
            CurveKind::CatmullRom => "catmull_rom",
        }
    }
}

impl std::str::FromStr for CurveKind {
    type Err = Error;
    /// `"bspline"`, `"uniform_bspline"` or `"catmull_rom"`.
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "bspline" => Ok(CurveKind::BSpline),
            "uniform_bspline" => Ok(CurveKind::UniformBSpline),
            "catmull_rom" => Ok(CurveKind::CatmullRom),
            _ => Err(Error::arg("kind", format!("unknown curve kind {s:?}"))),
        }
    }
}

/// Values of the basis functions non-zero at one parameter and their derivatives.
///
/// `d[k][j]` is `d^k b_{first + j} / ds^k` for `j < len`.
#[derive(Clone, Copy, Debug)]
pub struct BasisEval {
    /// Index of the first non-zero basis function.
    pub first: usize,
    /// Number of non-zero basis functions (`degree + 1`).
    pub len: usize,
    /// `d[k][j]`: k-th derivative of basis function `first + j`.
    pub d: [[f64; MAX_SUPPORT]; MAX_DERIV + 1],
}

impl BasisEval {
    /// `Σ_j d[k][j] · x[first + j]` for a 3-vector field `x` (e.g. control points).
    #[inline]
    pub fn combine(&self, k: usize, x: &[[f64; 3]]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for j in 0..self.len {
            let w = self.d[k][j];
            let p = &x[self.first + j];
            out[0] += w * p[0];
            out[1] += w * p[1];
            out[2] += w * p[2];
        }
        out
    }
}

/// A spline basis on `s ∈ [0, 1]`: `n` functions of degree `degree`.
#[derive(Clone, Debug)]
pub struct Basis {
    kind: CurveKind,
    degree: usize,
    n: usize,
    /// Knot vector rescaled to the domain `[0, 1]` (B-splines only), length `n + degree + 1`.
    knots: Option<Vec<f64>>,
    /// Span boundaries, `spans + 1` values from 0 to 1.
    breaks: Vec<f64>,
    /// First non-zero basis function of each span.
    first: Vec<usize>,
    /// `coef[(span · (p+1) + j) · (p+1) + m]`: coefficient of `x^m` of function `first + j`.
    coef: Vec<f64>,
}

impl Basis {
    /// Clamped B-spline basis of `degree` on `n` control points with uniform knots.
    pub fn bspline(n: usize, degree: usize) -> Result<Self> {
        check_degree(degree)?;
        if n < degree + 1 {
            return Err(Error::arg(
                "points",
                format!("a degree-{degree} B-spline needs at least {} control points, got {n}", degree + 1),
            ));
        }
        let interior = n - degree - 1;
        let mut knots = vec![0.0; degree + 1];
        knots.extend((1..=interior).map(|k| k as f64 / (interior + 1) as f64));
        knots.extend(std::iter::repeat_n(1.0, degree + 1));
        Self::bspline_with_knots(n, degree, &knots)
    }

    /// B-spline basis with a user knot vector of length `n + degree + 1`, rescaled so
    /// that the curve's domain `[t_p, t_n]` becomes `[0, 1]`.
    pub fn bspline_with_knots(n: usize, degree: usize, knots: &[f64]) -> Result<Self> {
        check_degree(degree)?;
        let p = degree;
        if n < p + 1 {
            return Err(Error::arg("points", format!("need at least {} control points, got {n}", p + 1)));
        }
        if knots.len() != n + p + 1 {
            return Err(Error::arg(
                "knots",
                format!("must have n + degree + 1 = {} values, got {}", n + p + 1, knots.len()),
            ));
        }
        if let Some(k) = knots.iter().position(|t| !t.is_finite()) {
            return Err(Error::arg("knots", format!("must be finite, knots[{k}] = {}", knots[k])));
        }
        if let Some(k) = knots.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::arg(
                "knots",
                format!("must be non-decreasing, knots[{}] = {} < knots[{k}] = {}", k + 1, knots[k + 1], knots[k]),
            ));
        }
        let (lo, hi) = (knots[p], knots[n]);
        if hi <= lo {
            return Err(Error::arg("knots", format!("domain [knots[{p}], knots[{n}]] = [{lo}, {hi}] is empty")));
        }
        // Interior knots (strictly inside the domain) of multiplicity > p would break the curve.
        let mut run = 1;
        for k in 1..knots.len() {
            run = if knots[k] == knots[k - 1] { run + 1 } else { 1 };
            if run > p && knots[k] > lo && knots[k] < hi {
                return Err(Error::arg(
                    "knots",
                    format!("interior knot {} has multiplicity > degree {p} (the curve would break)", knots[k]),
                ));
            }
        }
        let u: Vec<f64> = knots.iter().map(|t| (t - lo) / (hi - lo)).collect();

        // One span per non-empty knot interval inside the domain.
        let mut breaks = vec![0.0];
        let mut first = Vec::new();
        let mut coef = Vec::new();
        for i in p..n {
            if u[i + 1] <= u[i] {
                continue;
            }
            let ders = ders_basis_funs(i, u[i], p, p, &u);
            for (j, _) in ders[0].iter().enumerate() {
                let mut fact = 1.0;
                for (m, row) in ders.iter().enumerate() {
                    if m > 0 {
                        fact *= m as f64;
                    }
                    coef.push(row[j] / fact);
                }
            }
            first.push(i - p);
            breaks.push(u[i + 1]);
        }
        *breaks.last_mut().expect("non-empty") = 1.0;
        Ok(Basis { kind: CurveKind::BSpline, degree: p, n, knots: Some(u), breaks, first, coef })
    }

    /// Move interior knots in place (issue 15, a kink that follows a ring): the rescaled knots
    /// `u[lo..lo + values.len()]` become `values`, the rest of the vector is kept. Only the
    /// spans on the knot intervals `[lo − p − 1, lo + len + p)` see these knots (the functions
    /// `N_i` with a moved knot among `u_i … u_{i+p+1}` are `i ∈ [lo − p − 1, lo + len − 1]`):
    /// their polynomials are recomputed, `O(p² · len)`, the others are untouched. Returns the
    /// range of spans recomputed, or `None` (nothing changed) if the knots would leave the
    /// interior, stop being non-decreasing, exceed multiplicity `p` or change the number of
    /// spans (then the whole basis must be rebuilt).
    pub(crate) fn move_knots(&mut self, lo: usize, values: &[f64]) -> Option<std::ops::Range<usize>> {
        let (p, n) = (self.degree, self.n);
        let hi = lo + values.len();
        let u = self.knots.as_mut()?;
        if values.is_empty() || values.len() > MAX_SUPPORT || lo < p + 1 || hi > n {
            return None;
        }
        let (before, after) = (u[lo - 1], u[hi]);
        if values.windows(2).any(|w| w[1] < w[0]) || values[0] < before || values[values.len() - 1] > after {
            return None;
        }
        // Non-empty intervals among [lo − 1, hi] before and after; multiplicities ≤ p.
        let window = lo.saturating_sub(p + 1).max(p)..(hi + p + 1).min(n + 1);
        let count = |u: &[f64]| (lo - 1..hi).filter(|&i| u[i + 1] > u[i]).count();
        let old_count = count(u);
        let mut old = [0.0; MAX_SUPPORT];
        old[..hi - lo].copy_from_slice(&u[lo..hi]);
        u[lo..hi].copy_from_slice(values);
        let mut run = 1;
        let mut bad = count(u) != old_count;
        for k in window.start + 1..window.end {
            run = if u[k] == u[k - 1] { run + 1 } else { 1 };
            bad |= run > p && u[k] > 0.0 && u[k] < 1.0;
        }
        if bad {
            u[lo..hi].copy_from_slice(&old[..hi - lo]);
            return None;
        }
        // Knot intervals whose span polynomials change, and the span of the first of them
        // (the intervals before `lo` are unchanged, so is the span numbering before them).
        let (a, b) = ((lo - p - 1).max(p), (hi + p).min(n));
        let mut span = self.breaks.partition_point(|&x| x < u[a]);
        let first_span = span;
        let p1 = p + 1;
        for i in a..b {
            if u[i + 1] <= u[i] {
                continue;
            }
            let ders = quadrature::ders_basis_funs_fixed(i, u[i], p, u);
            let base = span * p1 * p1;
            for j in 0..p1 {
                let mut fact = 1.0;
                for (m, row) in ders.iter().take(p1).enumerate() {
                    if m > 0 {
                        fact *= m as f64;
                    }
                    self.coef[base + j * p1 + m] = row[j] / fact;
                }
            }
            self.first[span] = i - p;
            self.breaks[span] = u[i];
            self.breaks[span + 1] = if i + 1 == n { 1.0 } else { u[i + 1] };
            span += 1;
        }
        Some(first_span..span)
    }

    /// Unclamped uniform cubic B-spline basis on `n ≥ 4` control points.
    pub fn uniform_bspline(n: usize) -> Result<Self> {
        const C: [[f64; 4]; 4] = [
            [1.0 / 6.0, -0.5, 0.5, -1.0 / 6.0],
            [4.0 / 6.0, 0.0, -1.0, 0.5],
            [1.0 / 6.0, 0.5, 0.5, -0.5],
            [0.0, 0.0, 0.0, 1.0 / 6.0],
        ];
        Self::uniform_cubic(CurveKind::UniformBSpline, n, &C)
    }

    /// Uniform Catmull–Rom basis on `n ≥ 4` control points; the first and last act as handles.
    pub fn catmull_rom(n: usize) -> Result<Self> {
        const C: [[f64; 4]; 4] =
            [[0.0, -0.5, 1.0, -0.5], [1.0, 0.0, -2.5, 1.5], [0.0, 0.5, 2.0, -1.5], [0.0, 0.0, -0.5, 0.5]];
        Self::uniform_cubic(CurveKind::CatmullRom, n, &C)
    }

    /// A uniform cubic kind given by its basis matrix `c[j][m]` (coefficient of `t^m` of `b_j`).
    fn uniform_cubic(kind: CurveKind, n: usize, c: &[[f64; 4]; 4]) -> Result<Self> {
        if n < 4 {
            return Err(Error::arg("points", format!("a {} curve needs at least 4 points, got {n}", kind.name())));
        }
        let spans = n - 3;
        let h = 1.0 / spans as f64;
        let mut coef = Vec::with_capacity(spans * 16);
        for _ in 0..spans {
            for row in c {
                for (m, cm) in row.iter().enumerate() {
                    coef.push(cm / h.powi(m as i32));
                }
            }
        }
        let breaks = (0..=spans).map(|j| j as f64 * h).collect::<Vec<_>>();
        Ok(Basis { kind, degree: 3, n, knots: None, breaks, first: (0..spans).collect(), coef })
    }

    /// A basis of `kind` with `n` functions: `degree` and `knots` are read by
    /// [`CurveKind::BSpline`] only (uniform knots when `None`).
    pub fn of_kind(kind: CurveKind, n: usize, degree: usize, knots: Option<&[f64]>) -> Result<Self> {
        match (kind, knots) {
            (CurveKind::BSpline, None) => Basis::bspline(n, degree),
            (CurveKind::BSpline, Some(k)) => Basis::bspline_with_knots(n, degree, k),
            (CurveKind::UniformBSpline, _) => Basis::uniform_bspline(n),
            (CurveKind::CatmullRom, _) => Basis::catmull_rom(n),
        }
    }

    /// The kind of this basis.
    pub fn kind(&self) -> CurveKind {
        self.kind
    }
    /// Polynomial degree `p`.
    pub fn degree(&self) -> usize {
        self.degree
    }
    /// Number of basis functions (control points) `n`.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Always false: a basis has at least `degree + 1` functions.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The knot vector rescaled to `[0, 1]` (B-splines), length `n + p + 1`.
    pub fn knots(&self) -> Option<&[f64]> {
        self.knots.as_deref()
    }
    /// Span boundaries, from 0 to 1.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }
    /// Number of polynomial spans.
    pub fn spans(&self) -> usize {
        self.first.len()
    }

    /// The span that contains `s` (the last one for `s = 1`).
    #[inline]
    pub fn span_of(&self, s: f64) -> usize {
        let k = self.breaks.partition_point(|&b| b <= s);
        k.saturating_sub(1).min(self.spans() - 1)
    }

    /// [`Basis::span_of`] with a guess: `hint` itself when it contains `s` (two comparisons; the
    /// span of last step's parameter, which rarely crosses a boundary), else the binary search.
    /// The same span as [`Basis::span_of`] in every case.
    #[inline]
    pub fn span_near(&self, s: f64, hint: usize) -> usize {
        let n = self.spans();
        if hint < n && self.breaks[hint] <= s && (hint + 1 == n || s < self.breaks[hint + 1]) {
            return hint;
        }
        self.span_of(s)
    }

    /// First basis function non-zero at `s`; changes only when `s` crosses a span boundary.
    #[inline]
    pub fn first_at(&self, s: f64) -> usize {
        self.first[self.span_of(s)]
    }

    /// Basis functions non-zero at `s` and their derivatives up to order `nd` (≤ [`MAX_DERIV`]).
    /// `s` is clamped to `[0, 1]`.
    pub fn eval(&self, s: f64, nd: usize) -> BasisEval {
        let s = s.clamp(0.0, 1.0);
        let span = self.span_of(s);
        self.eval_in_span(span, s, nd)
    }

    /// Like [`Basis::eval`] with a known span (the falling factorials `m!/(m−k)!` from a table:
    /// the same exact integers as multiplying them out, so the same values bit for bit).
    pub fn eval_in_span(&self, span: usize, s: f64, nd: usize) -> BasisEval {
        let p1 = self.degree + 1;
        let x = s - self.breaks[span];
        let mut out = BasisEval { first: self.first[span], len: p1, d: [[0.0; MAX_SUPPORT]; MAX_DERIV + 1] };
        let base = span * p1 * p1;
        for j in 0..p1 {
            let c = &self.coef[base + j * p1..base + (j + 1) * p1];
            for k in 0..=nd.min(MAX_DERIV) {
                // d^k/dx^k Σ_m c_m x^m = Σ_{m ≥ k} c_m m!/(m−k)! x^{m−k}, by Horner's rule.
                let mut acc = 0.0;
                for m in (k..p1).rev() {
                    acc = acc * x + c[m] * FALLING[k][m];
                }
                out.d[k][j] = acc;
            }
        }
        out
    }

    /// Gram matrix `G_ij = ∫₀¹ b_i^{(a)} b_j^{(b)} ds`, exact (Gauss–Legendre, `p + 1` points per span).
    pub fn gram(&self, a: usize, b: usize) -> crate::math::band::Band {
        let p = self.degree;
        let mut g = crate::math::band::Band::zeros(self.n, p);
        let (nodes, weights) = gauss_legendre(p + 1);
        for span in 0..self.spans() {
            let (lo, hi) = (self.breaks[span], self.breaks[span + 1]);
            let half = 0.5 * (hi - lo);
            for (xi, wi) in nodes.iter().zip(&weights) {
                let s = lo + half * (xi + 1.0);
                let e = self.eval_in_span(span, s, a.max(b));
                for i in 0..=p {
                    for j in 0..=p {
                        g.add(e.first + i, e.first + j, wi * half * e.d[a][i] * e.d[b][j]);
                    }
                }
            }
        }
        g
    }

    /// `∫₀¹ b_i ds` for every `i`.
    pub fn integrals(&self) -> Vec<f64> {
        let p = self.degree;
        let mut out = vec![0.0; self.n];
        let (nodes, weights) = gauss_legendre(p + 1);
        for span in 0..self.spans() {
            let (lo, hi) = (self.breaks[span], self.breaks[span + 1]);
            let half = 0.5 * (hi - lo);
            for (xi, wi) in nodes.iter().zip(&weights) {
                let e = self.eval_in_span(span, lo + half * (xi + 1.0), 0);
                for j in 0..=p {
                    out[e.first + j] += wi * half * e.d[0][j];
                }
            }
        }
        out
    }
}

fn check_degree(degree: usize) -> Result<()> {
    if (2..=MAX_DEGREE).contains(&degree) {
        Ok(())
    } else {
        Err(Error::arg("degree", format!("must be between 2 and {MAX_DEGREE}, got {degree}")))
    }
}

mod quadrature;
use quadrature::ders_basis_funs;
pub use quadrature::gauss_legendre;
pub(crate) use quadrature::gauss_legendre_cached;

#[cfg(test)]
mod tests;
