//! The rest shape and the quadrature layout of a material curve, kept apart from the
//! discretisation so that the curve's basis may change (issue 15: a kink knot that follows a
//! ring, later adaptive resolution).
//!
//! The material coordinate is the curve parameter `u = s`, and the rest shape is a fixed
//! function of it, `P₀(u) = Σ q0_i N⁰_i(u)` on the basis the curve was made with (the *rest
//! basis*, its spans the *rest spans* `[β_k, β_{k+1}]`). Whatever the current basis `b_i` is,
//!
//! ```text
//! ℓ₀(u) = |P₀'(u)|,   κ₀(u) = κ(P₀', P₀''),   E = ∫ e(P'(u), P''(u); ℓ₀, κ₀) du,   M_ij = ρA ∫ b_i b_j ℓ₀ du
//! ```
//!
//! The rule: on each rest span, Gauss–Legendre with `p + 1` points on every interval between
//! the rest span's ends and the current basis' breaks inside it (a kink at `κ` splits the rest
//! span that holds it in two), so the integrand is smooth on every interval (`P₀` is smooth
//! inside a rest span, `P` inside a span of the current basis). The weights of a split rest span
//! are scaled by `λ_k / Σ w`, `λ_k = ∫ ℓ₀` over the span by its own unsplit rule (computed once):
//! the rest length of every rest span, hence the total mass `ρA Σ λ_k` and the mass of every rest
//! span, are the same whatever the kinks (to round-off; without the scaling they would change
//! by the quadrature error of `∫ ℓ₀`, zero for a rest shape of polynomial speed such as a
//! straight line at its Greville abscissae, about `10⁻¹²` relative for a smooth curved one).
//! A rest span the current basis does not split has exactly the rule of the rest basis, so a
//! curve without kinks is unchanged bit for bit.
//!
//! Cost of a move: only the rest spans that held the kink before or hold it now are rebuilt
//! (`2 (p + 1)` points each), `O(p²)`; they meet only the `2p + 1` basis functions that contain
//! the kink knot, so the mass matrix changes only in their rows (`body::curve::kink_move`).

use super::{curvature, dot, Material, QPoint};
use crate::basis::{gauss_legendre_cached, Basis};
use crate::error::{Error, Result};
use crate::math::band::Band;

/// The rest curve and the quadrature layout (module docs).
#[derive(Clone, Debug)]
pub(crate) struct Rest {
    basis: Basis,
    q0: Vec<[f64; 3]>,
    /// `λ_k = ∫ ℓ₀` over rest span `k` by its unsplit rule.
    span_len: Vec<f64>,
    /// Weight scale of rest span `k` in the current rule (1 when not split).
    factor: Vec<f64>,
    /// Index of the first quadrature point of each rest span, and the end (`spans + 1` values).
    start: Vec<usize>,
}

impl Rest {
    /// The rest curve `q0` on `basis`. Errors if it has a point of zero speed `|P₀'| = 0`
    /// (repeated control points): the strain is undefined there.
    pub(crate) fn new(basis: &Basis, q0: &[[f64; 3]]) -> Result<Self> {
        let spans = basis.spans();
        let mut rest = Rest {
            basis: basis.clone(),
            q0: q0.to_vec(),
            span_len: vec![0.0; spans],
            factor: vec![1.0; spans],
            start: Vec::new(),
        };
        let p = basis.degree();
        let (nodes, weights) = gauss_legendre_cached(p + 1);
        let b = basis.breaks();
        for k in 0..spans {
            let half = 0.5 * (b[k + 1] - b[k]);
            for (xi, wi) in nodes.iter().zip(weights) {
                let s = b[k] + half * (xi + 1.0);
                let (l0, _) = rest.at(k, s)?;
                rest.span_len[k] += wi * half * l0;
            }
        }
        Ok(rest)
    }

    /// Number of rest spans.
    pub(crate) fn spans(&self) -> usize {
        self.span_len.len()
    }

    /// Total rest length `Σ λ_k`.
    pub(crate) fn length(&self) -> f64 {
        self.span_len.iter().sum()
    }

    /// The rest span that holds `s` (the last for `s = 1`).
    pub(crate) fn span_of(&self, s: f64) -> usize {
        self.basis.span_of(s)
    }

    /// `(ℓ₀, κ₀)` at `s` in rest span `k`.
    fn at(&self, k: usize, s: f64) -> Result<(f64, [f64; 3])> {
        let e = self.basis.eval_in_span(k, s, 2);
        let (x, y) = (e.combine(1, &self.q0), e.combine(2, &self.q0));
        let l0 = dot(x, x).sqrt();
        if !(l0 > 0.0 && l0.is_finite()) {
            return Err(Error::arg(
                "points",
                format!(
                    "the rest shape has zero speed |P'| at s = {s:.6} (repeated control points?): \
                     a physical material needs a regular rest shape"
                ),
            ));
        }
        Ok((l0, curvature(x, y).0))
    }

    /// The weight of the rest arc length at `s` in the current rule, `ℓ₀(s) · factor_k`
    /// (for quadratures other than the material's own, e.g. a projection of the state).
    pub(crate) fn weight(&self, s: f64) -> f64 {
        let k = self.span_of(s);
        let x = self.basis.eval_in_span(k, s, 1).combine(1, &self.q0);
        dot(x, x).sqrt() * self.factor[k]
    }

    /// The quadrature points of rest spans `spans` on the current `basis` (module docs); sets
    /// their weight factors. Appends each span's point count to `counts`. `old`: the points
    /// these spans had and the index of the first of them; an unsplit span that was unsplit keeps its rest data (`w`, `ℓ₀`, `κ₀`
    /// at the same parameters), only the basis is evaluated again.
    fn points(
        &mut self,
        basis: &Basis,
        spans: std::ops::Range<usize>,
        old: Option<(&[QPoint], usize)>,
        out: &mut Vec<QPoint>,
        counts: &mut Vec<usize>,
    ) {
        let p = basis.degree();
        let (nodes, weights) = gauss_legendre_cached(p + 1);
        let br = basis.breaks();
        let mut cuts: Vec<f64> = Vec::with_capacity(8);
        for k in spans {
            let (a, b) = (self.basis.breaks()[k], self.basis.breaks()[k + 1]);
            cuts.clear();
            cuts.push(a);
            cuts.extend(br[br.partition_point(|&x| x <= a)..br.partition_point(|&x| x < b)].iter().copied());
            cuts.push(b);
            let from = out.len();
            let p1 = nodes.len();
            if let (2, Some((old, base))) = (cuts.len(), old) {
                let at = self.start[k] - base;
                if self.start[k + 1] - self.start[k] == p1 && self.factor[k] == 1.0 {
                    let span = basis.span_of(0.5 * (a + b));
                    let half = 0.5 * (b - a);
                    for (xi, pt) in nodes.iter().zip(&old[at..at + p1]) {
                        let e = basis.eval_in_span(span, a + half * (xi + 1.0), 2);
                        out.push(QPoint { first: e.first, d0: e.d[0], d1: e.d[1], d2: e.d[2], ..*pt });
                    }
                    counts.push(p1);
                    continue;
                }
            }
            let mut sum = 0.0;
            for c in cuts.windows(2) {
                let (mid, half) = (0.5 * (c[0] + c[1]), 0.5 * (c[1] - c[0]));
                let span = basis.span_of(mid);
                for (xi, wi) in nodes.iter().zip(weights) {
                    let s = c[0] + half * (xi + 1.0);
                    let e = basis.eval_in_span(span, s, 2);
                    // Regular by construction (checked at the rest rule's points); a split
                    // span's points are inside the same smooth piece of P₀.
                    let (l0, kappa0) = self.at(k, s).unwrap_or((f64::MIN_POSITIVE, [0.0; 3]));
                    let w = wi * half * l0;
                    sum += w;
                    out.push(QPoint { first: e.first, d0: e.d[0], d1: e.d[1], d2: e.d[2], w, l0, kappa0 });
                }
            }
            let f = if cuts.len() > 2 { self.span_len[k] / sum } else { 1.0 };
            self.factor[k] = f;
            if f != 1.0 {
                out[from..].iter_mut().for_each(|pt| pt.w *= f);
            }
            counts.push(out.len() - from);
        }
    }
}

impl Material {
    /// All quadrature points on `basis` (a new material, or a rebuilt basis).
    pub(crate) fn rebuild_points(&mut self, basis: &Basis) {
        let mut pts = Vec::with_capacity(self.pts.len());
        let mut counts = Vec::with_capacity(self.rest.spans());
        self.rest.points(basis, 0..self.rest.spans(), None, &mut pts, &mut counts);
        self.rest.start.clear();
        self.rest.start.push(0);
        for c in counts {
            let last = *self.rest.start.last().expect("non-empty");
            self.rest.start.push(last + c);
        }
        self.pts = pts;
    }

    /// Rebuild the quadrature points of the rest spans that meet `(lo, hi)` on the current
    /// `basis` (a kink moved inside it: the functions whose support it is changed, and the
    /// split of the rest spans that held the kink or hold it now; module docs), `O(p²)` per
    /// span. With `mass`, the entries of the mass matrix `M_ij = ρA Σ w b_i b_j` and of
    /// `int_i = scale Σ w b_i` in the rows and columns `rows` (the changed functions) are updated
    /// by the difference of the new and old points' contributions, so that they stay the
    /// assembly of the current rule; the others are left as they are, bit for bit (their
    /// functions and, outside the split spans, their rule are unchanged, and the split spans
    /// meet only the functions `rows`).
    pub(crate) fn rediscretise(
        &mut self,
        basis: &Basis,
        lo: f64,
        hi: f64,
        rows: std::ops::Range<usize>,
        mass: Option<(&mut Band, &mut [f64], f64)>,
    ) {
        let rb = self.rest.basis.breaks();
        let a = rb.partition_point(|&x| x <= lo).saturating_sub(1);
        let b = rb.partition_point(|&x| x < hi).clamp(a + 1, self.rest.spans());
        let mut new = Vec::with_capacity((b - a) * 2 * self.support);
        let mut counts = Vec::with_capacity(b - a);
        let (from, to) = (self.rest.start[a], self.rest.start[b]);
        self.rest.points(basis, a..b, Some((&self.pts[from..to], from)), &mut new, &mut counts);
        if let Some((m, int, scale)) = mass {
            let rho = self.params.density;
            let inr = |g: usize| rows.contains(&g);
            for (sign, pts) in [(-1.0, &self.pts[from..to]), (1.0, &new[..])] {
                for pt in pts {
                    for r in 0..self.support {
                        let gr = pt.first + r;
                        if inr(gr) {
                            int[gr] += sign * scale * pt.w * pt.d0[r];
                        }
                        for c in 0..self.support {
                            if inr(gr) || inr(pt.first + c) {
                                m.add(gr, pt.first + c, sign * rho * pt.w * pt.d0[r] * pt.d0[c]);
                            }
                        }
                    }
                }
            }
        }
        if new.len() == to - from {
            self.pts[from..to].copy_from_slice(&new);
        } else {
            self.pts.splice(from..to, new.iter().copied());
            let shift = new.len() as isize - (to - from) as isize;
            for s in &mut self.rest.start[b..] {
                *s = (*s as isize + shift) as usize;
            }
        }
        for (k, c) in (a..b).zip(&counts) {
            self.rest.start[k + 1] = self.rest.start[k] + c;
        }
    }

    /// The rest arc length weight `ℓ₀(s)` of the current rule at `s` ([`Rest::weight`]).
    pub(crate) fn rest_weight(&self, s: f64) -> f64 {
        self.rest.weight(s)
    }

    /// The breaks of the rest basis (the rest spans' ends).
    pub(crate) fn rest_breaks(&self) -> &[f64] {
        self.rest.basis.breaks()
    }
}
