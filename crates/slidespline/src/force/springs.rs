//! The paper's discrete spring model (§3.2, after Lenoir et al. 2002): points
//! sampled along the curve, joined by stretch springs (neighbours) and bending
//! springs (every other sample), rest lengths taken from the initial shape.
//! Forces on the samples are mapped back to the control points by `b_i(s_k)`.

use crate::basis::{Basis, MAX_SUPPORT};
use crate::math::block_band::BlockBand;

/// Parameters of the discrete spring model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringParams {
    /// Stiffness of the stretch springs between neighbouring samples (N/m).
    pub stretch: f64,
    /// Stiffness of the bending springs between samples `k` and `k + 2` (N/m).
    pub bend: f64,
    /// Samples per polynomial span (≥ 1).
    pub samples: usize,
}

/// Springs attached to one curve.
#[derive(Clone, Debug)]
pub struct Springs {
    /// The parameters.
    pub params: SpringParams,
    /// First control point of each sample, `(K,)`, and its `p + 1` weights `b_i(s_k)`, `(K, p + 1)`.
    first: Vec<usize>,
    weights: Vec<f64>,
    support: usize,
    /// Rest lengths of the stretch springs `(K − 1,)` and bending springs `(K − 2,)`.
    rest_stretch: Vec<f64>,
    rest_bend: Vec<f64>,
    /// Parameter `s_k` of each sample, increasing, `(K,)` (read by [`super::kink`]).
    params_s: Vec<f64>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Springs {
    /// Sample the curve `q` on `basis`; rest lengths from this shape.
    pub fn new(basis: &Basis, q: &[[f64; 3]], params: SpringParams) -> Self {
        let breaks = basis.breaks();
        let mut evals = Vec::new();
        let mut sk = Vec::new();
        for span in 0..basis.spans() {
            for k in 0..params.samples {
                let s = breaks[span] + (breaks[span + 1] - breaks[span]) * k as f64 / params.samples as f64;
                evals.push(basis.eval_in_span(span, s, 0));
                sk.push(s);
            }
        }
        evals.push(basis.eval(1.0, 0));
        sk.push(1.0);
        let pts: Vec<[f64; 3]> = evals.iter().map(|e| e.combine(0, q)).collect();
        let rest_stretch = pts.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
        let rest_bend = pts.windows(3).map(|w| norm(sub(w[2], w[0]))).collect();
        let support = basis.degree() + 1;
        let first = evals.iter().map(|e| e.first).collect();
        let weights = evals.iter().flat_map(|e| e.d[0][..support].to_vec()).collect();
        Springs { params, first, weights, support, rest_stretch, rest_bend, params_s: sk }
    }

    /// The same springs (rest lengths, sample parameters) on a new basis of the same curve:
    /// only the weights `b_i(s_k)` are recomputed (a sample is a material point; issue 15).
    pub(crate) fn reweight(&mut self, basis: &Basis) {
        let p1 = basis.degree() + 1;
        debug_assert_eq!(p1, self.support);
        for (k, &s) in self.params_s.iter().enumerate() {
            let e = basis.eval(s, 0);
            self.first[k] = e.first;
            self.weights[k * p1..(k + 1) * p1].copy_from_slice(&e.d[0][..p1]);
        }
    }

    /// [`Springs::reweight`] for the samples with `lo ≤ s_k < hi` only (the spans a moved knot
    /// changed, issue 15): `O(log K + samples in [lo, hi))`.
    pub(crate) fn reweight_range(&mut self, basis: &Basis, lo: f64, hi: f64) {
        let p1 = self.support;
        let a = self.params_s.partition_point(|&s| s < lo);
        let b = self.params_s.partition_point(|&s| s < hi);
        for k in a..b {
            let e = basis.eval(self.params_s[k], 0);
            self.first[k] = e.first;
            self.weights[k * p1..(k + 1) * p1].copy_from_slice(&e.d[0][..p1]);
        }
    }

    /// Parameters `s_k` of the samples, increasing.
    pub fn sample_params(&self) -> &[f64] {
        &self.params_s
    }
    /// Rest length and stiffness of the spring from sample `a` to `a + gap` (`gap` = 1: stretch,
    /// 2: bend).
    pub(crate) fn spring(&self, a: usize, gap: usize) -> (f64, f64) {
        if gap == 1 {
            (self.rest_stretch[a], self.params.stretch)
        } else {
            (self.rest_bend[a], self.params.bend)
        }
    }
    /// Position of sample `k`, `P(s_k) = Σ b_i(s_k) q_i`.
    pub(crate) fn sample(&self, q: &[[f64; 3]], k: usize) -> [f64; 3] {
        let p1 = self.support;
        let i0 = self.first[k];
        let mut x = [0.0; 3];
        for (b, qi) in self.weights[k * p1..(k + 1) * p1].iter().zip(&q[i0..i0 + p1]) {
            for a in 0..3 {
                x[a] += b * qi[a];
            }
        }
        x
    }
    /// Add the force `F` on sample `k` to the control points, `f_i += b_i(s_k) F`.
    pub(crate) fn spread(&self, k: usize, force: [f64; 3], f: &mut [[f64; 3]]) {
        let p1 = self.support;
        let i0 = self.first[k];
        for (b, fi) in self.weights[k * p1..(k + 1) * p1].iter().zip(&mut f[i0..i0 + p1]) {
            for a in 0..3 {
                fi[a] += b * force[a];
            }
        }
    }

    /// Add the spring forces on the control points to `f`; returns the spring energy.
    /// `pts` and `fk` are scratch buffers (resized to the sample count).
    pub fn add_forces(
        &self,
        q: &[[f64; 3]],
        f: &mut [[f64; 3]],
        pts: &mut Vec<[f64; 3]>,
        fk: &mut Vec<[f64; 3]>,
    ) -> f64 {
        // Sample positions P(s_k).
        let p1 = self.support;
        pts.clear();
        pts.extend(self.first.iter().zip(self.weights.chunks_exact(p1)).map(|(&i0, w)| {
            let mut x = [0.0; 3];
            for (b, qi) in w.iter().zip(&q[i0..i0 + p1]) {
                x[0] += b * qi[0];
                x[1] += b * qi[1];
                x[2] += b * qi[2];
            }
            x
        }));
        fk.clear();
        fk.resize(pts.len(), [0.0; 3]);
        // Forces on the samples: ½ k (|d| − l0)² for neighbours (stretch) and every other (bend).
        let mut energy = 0.0;
        for (gap, rest, k) in [(1, &self.rest_stretch, self.params.stretch), (2, &self.rest_bend, self.params.bend)] {
            if k == 0.0 {
                continue;
            }
            for (a, l0) in rest.iter().enumerate() {
                let d = sub(pts[a + gap], pts[a]);
                let l = norm(d);
                energy += 0.5 * k * (l - l0) * (l - l0);
                if l > 0.0 {
                    let c = k * (l - l0) / l;
                    for x in 0..3 {
                        fk[a][x] += c * d[x];
                        fk[a + gap][x] -= c * d[x];
                    }
                }
            }
        }
        // Back to the control points by b_i(s_k).
        for ((&i0, w), force) in self.first.iter().zip(self.weights.chunks_exact(p1)).zip(fk.iter()) {
            for (b, fi) in w.iter().zip(&mut f[i0..i0 + p1]) {
                fi[0] += b * force[0];
                fi[1] += b * force[1];
                fi[2] += b * force[2];
            }
        }
        energy
    }

    /// Block half-bandwidth of the springs' Hessian: the farthest apart two control points
    /// that one spring joins (at least the degree).
    pub(crate) fn reach(&self) -> usize {
        let p = self.support - 1;
        let gap = if self.params.bend > 0.0 { 2 } else { 1 };
        let far = self.first.windows(gap + 1).map(|w| w[gap] - w[0]).max().unwrap_or(0);
        far + p
    }

    /// Add `scale · K` (the springs' projected Hessian) to the lower triangle of `out`
    /// (unknown `3i + a` = axis `a` of control point `i`; block half-bandwidth ≥
    /// [`Springs::reach`]).
    ///
    /// A spring `E = ½ k (|d| − l₀)²` on `d = x_b − x_a = Σ_i c_i q_i`, `c_i = b_i(s_b) − b_i(s_a)`,
    /// has `∂²E/∂d² = k [d̂d̂ᵀ + (1 − l₀/|d|)(I − d̂d̂ᵀ)]` and `K_ij = c_i c_j ∂²E/∂d²`. Under
    /// compression (`|d| < l₀`) the transverse term is negative and `K` indefinite (a
    /// compressed spring buckles sideways); it is clamped to `max(1 − l₀/|d|, 0)`: exact in
    /// tension, positive semi-definite always (the same projection as the material's stretch,
    /// Choi–Ko 2002). Springs that straddle a kink ring (issue 15) keep their chord Hessian.
    pub(crate) fn add_hessian(&self, q: &[[f64; 3]], scale: f64, out: &mut BlockBand) {
        let p1 = self.support;
        let nk = self.first.len();
        let mut c = [0.0; 2 * MAX_SUPPORT];
        for (gap, rest, k) in [(1, &self.rest_stretch, self.params.stretch), (2, &self.rest_bend, self.params.bend)] {
            if k == 0.0 || nk <= gap {
                continue;
            }
            for (a, l0) in rest.iter().enumerate() {
                let b = a + gap;
                let d = sub(self.sample(q, b), self.sample(q, a));
                let l = norm(d);
                if l == 0.0 {
                    continue;
                }
                let dh = [d[0] / l, d[1] / l, d[2] / l];
                let tr = (1.0 - l0 / l).max(0.0);
                let mut hd = [[0.0; 3]; 3];
                for (x, row) in hd.iter_mut().enumerate() {
                    for (y, v) in row.iter_mut().enumerate() {
                        let id = if x == y { 1.0 } else { 0.0 };
                        *v = scale * k * (dh[x] * dh[y] + tr * (id - dh[x] * dh[y]));
                    }
                }
                let (fa, fb) = (self.first[a], self.first[b]);
                let len = fb + p1 - fa;
                c[..len].iter_mut().for_each(|v| *v = 0.0);
                for i in 0..p1 {
                    c[fb - fa + i] += self.weights[b * p1 + i];
                    c[i] -= self.weights[a * p1 + i];
                }
                for i in 0..len {
                    for j in 0..=i {
                        let cc = c[i] * c[j];
                        if cc == 0.0 {
                            continue;
                        }
                        let blk = hd.map(|row| row.map(|v| cc * v));
                        out.add_block(fa + i, fa + j, &blk);
                    }
                }
            }
        }
    }

    /// Add `scale · K̄` to the `n × n` band `out` (half-bandwidth ≥ [`Springs::reach`]): the
    /// constant, separable upper bound of the springs' Hessian used by the linearly implicit
    /// step, `K̄ ⊗ I₃` with `K̄ = Σ_springs k c cᵀ`, `c_i = b_i(s_b) − b_i(s_a)`.
    ///
    /// Per spring the projected `∂²E/∂d² = k [d̂d̂ᵀ + τ (I − d̂d̂ᵀ)]` ([`Springs::add_hessian`])
    /// has `τ = max(1 − l₀/|d|, 0) ∈ [0, 1)`, so `∂²E/∂d² ⪯ k I₃` and
    /// `K_proj ⪯ K̄ ⊗ I₃`, with equality along `d̂` (the stretch direction) and a surplus
    /// `k (1 − τ)(I − d̂d̂ᵀ)` (`k min(l₀/|d|, 1)`) transverse to it. `K̄` is the exact Hessian
    /// of zero-rest-length springs: it depends only on the sample weights, not on the state.
    pub(crate) fn add_bound(&self, scale: f64, out: &mut crate::math::band::Band) {
        let p1 = self.support;
        let nk = self.first.len();
        let mut c = [0.0; 2 * MAX_SUPPORT];
        for (gap, k) in [(1, self.params.stretch), (2, self.params.bend)] {
            if k == 0.0 || nk <= gap {
                continue;
            }
            for a in 0..nk - gap {
                let b = a + gap;
                let (fa, fb) = (self.first[a], self.first[b]);
                let len = fb + p1 - fa;
                c[..len].iter_mut().for_each(|v| *v = 0.0);
                for i in 0..p1 {
                    c[fb - fa + i] += self.weights[b * p1 + i];
                    c[i] -= self.weights[a * p1 + i];
                }
                for i in 0..len {
                    for j in 0..len {
                        let v = scale * k * c[i] * c[j];
                        if v != 0.0 {
                            out.add(fa + i, fa + j, v);
                        }
                    }
                }
            }
        }
    }

    /// `vᵀ K̄ v = Σ_springs k (c · v)²` for one scalar field `v` on the control points (`K̄` of
    /// [`Springs::add_bound`]): the bound's stiffness on a displacement `v` along any axis.
    pub(crate) fn bound_quadratic(&self, v: &[f64]) -> f64 {
        let p1 = self.support;
        let nk = self.first.len();
        let at = |k: usize| -> f64 { (0..p1).map(|i| self.weights[k * p1 + i] * v[self.first[k] + i]).sum() };
        let mut e = 0.0;
        for (gap, k) in [(1, self.params.stretch), (2, self.params.bend)] {
            if k == 0.0 || nk <= gap {
                continue;
            }
            e += (0..nk - gap).map(|a| k * (at(a + gap) - at(a)).powi(2)).sum::<f64>();
        }
        e
    }

    /// Spring energy of the shape `q`.
    pub fn energy(&self, q: &[[f64; 3]]) -> f64 {
        let mut f = vec![[0.0; 3]; q.len()];
        self.add_forces(q, &mut f, &mut Vec::new(), &mut Vec::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the force with step 1e-6 on forces of order 10²: truncation
    /// `δ² f'''` ≈ 1e-10, round-off `u f/δ` ≈ 1e-8; 1e-6 relative to the largest entry.
    const FD_REL: f64 = 1e-6;
    const FD_STEP: f64 = 1e-6;
    /// Two sums of the same ~10² products of O(1) terms in different orders: round-off.
    const SUM_REL: f64 = 1e-12;

    fn shape(n: usize, stretch: f64, wave: f64) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64;
                [stretch * t, wave * (3.0 * t).sin(), 0.5 * wave * (5.0 * t).cos()]
            })
            .collect()
    }

    fn setup(samples: usize) -> (Basis, Springs) {
        let basis = Basis::bspline(8, 3).unwrap();
        let sp = Springs::new(&basis, &shape(8, 1.0, 0.05), SpringParams { stretch: 200.0, bend: 20.0, samples });
        (basis, sp)
    }

    fn force(sp: &Springs, q: &[[f64; 3]]) -> Vec<f64> {
        let mut f = vec![[0.0; 3]; q.len()];
        sp.add_forces(q, &mut f, &mut Vec::new(), &mut Vec::new());
        f.iter().flatten().copied().collect()
    }

    /// `−∂f/∂q` by central differences, dense `3n × 3n`.
    fn fd_hessian(sp: &Springs, q: &[[f64; 3]]) -> Vec<Vec<f64>> {
        (0..3 * q.len())
            .map(|k| {
                let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
                qp[k / 3][k % 3] += FD_STEP;
                qm[k / 3][k % 3] -= FD_STEP;
                let (fp, fm) = (force(sp, &qp), force(sp, &qm));
                fp.iter().zip(&fm).map(|(a, b)| -(a - b) / (2.0 * FD_STEP)).collect()
            })
            .collect()
    }

    fn hessian(sp: &Springs, q: &[[f64; 3]]) -> BlockBand {
        let mut b = BlockBand::default();
        b.reset(q.len(), sp.reach());
        sp.add_hessian(q, 1.0, &mut b);
        b
    }

    /// Every spring stretched (the shape scaled by 1.1): the projection drops nothing and the
    /// Hessian is exact, for one and two samples per span (bending springs then join samples
    /// one or two spans apart: the reach covers them).
    #[test]
    fn spring_hessian_is_exact_in_tension() {
        for samples in [1, 2] {
            let (_, sp) = setup(samples);
            let q = shape(8, 1.1, 0.06);
            let (h, fd) = (hessian(&sp, &q), fd_hessian(&sp, &q));
            let scale = fd.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(scale > 10.0, "loaded: {scale}");
            for (j, col) in fd.iter().enumerate() {
                for (i, v) in col.iter().enumerate() {
                    assert!(
                        (h.get(i, j) - v).abs() < FD_REL * scale,
                        "samples {samples}, ({i}, {j}): {} vs {v}",
                        h.get(i, j)
                    );
                }
            }
        }
    }

    /// Compressed (the shape scaled by 0.9): the exact Hessian is indefinite (a transverse
    /// bump lowers its quadratic form below zero), the projected one is positive
    /// semi-definite, and they differ only by the clamped transverse term, which is negative
    /// semi-definite: `vᵀ (K_proj − K_exact) v ≥ 0`.
    #[test]
    fn spring_hessian_projection_is_psd_under_compression() {
        let (_, sp) = setup(2);
        let q = shape(8, 0.9, 0.05);
        let (h, fd) = (hessian(&sp, &q), fd_hessian(&sp, &q));
        let n3 = 3 * q.len();
        let quad_h =
            |v: &[f64]| -> f64 { (0..n3).map(|i| (0..n3).map(|j| v[i] * h.get(i, j) * v[j]).sum::<f64>()).sum() };
        let quad_fd =
            |v: &[f64]| -> f64 { (0..n3).map(|i| (0..n3).map(|j| v[i] * fd[j][i] * v[j]).sum::<f64>()).sum() };
        let scale = fd.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        let mut min_exact = f64::INFINITY;
        for t in 0..100 {
            let v: Vec<f64> = (0..n3).map(|k| ((k * 7 + t * 13) as f64 * 0.37).sin()).collect();
            let (a, b) = (quad_h(&v), quad_fd(&v));
            assert!(a >= -FD_REL * scale * n3 as f64, "projected form {a}");
            assert!(a - b >= -FD_REL * scale * n3 as f64, "projected − exact {}", a - b);
            min_exact = min_exact.min(b);
        }
        for axis in 1..3 {
            let v: Vec<f64> = (0..n3)
                .map(|k| if k % 3 == axis { (std::f64::consts::PI * (k / 3) as f64 / 7.0).sin() } else { 0.0 })
                .collect();
            assert!(quad_h(&v) >= 0.0);
            min_exact = min_exact.min(quad_fd(&v));
        }
        assert!(min_exact < 0.0, "the exact compressive Hessian should be indefinite on some vector");
    }

    /// The separable bound of the linearly implicit step: `vᵀ (K̄ ⊗ I₃) v` is
    /// `Σ k |P_v(s_b) − P_v(s_a)|²` of the springs' samples of the displacement `v` (summed
    /// independently here with [`Springs::sample`]), and `K̄ ⊗ I₃ − K_proj` is positive
    /// semi-definite in tension and in compression (`K_proj ⪯ K̄ ⊗ I₃`, the springs' doc).
    #[test]
    fn spring_bound_is_the_zero_rest_length_hessian_and_dominates_the_projected_one() {
        use crate::math::band::Band;
        for (stretch, samples) in [(1.1, 1), (0.9, 2), (1.0, 2)] {
            let (_, sp) = setup(samples);
            let q = shape(8, stretch, 0.06);
            let n = q.len();
            let mut bound = Band::zeros(n, sp.reach());
            sp.add_bound(1.0, &mut bound);
            let proj = hessian(&sp, &q);
            let scale = (0..3 * n).fold(0.0f64, |a, i| a.max(proj.get(i, i)));
            for t in 0..50 {
                let v: Vec<[f64; 3]> =
                    (0..n).map(|i| [0, 1, 2].map(|a| ((i * 3 + a) as f64 * 0.71 + t as f64 * 1.3).sin())).collect();
                let quad_bound: f64 = (0..3)
                    .map(|a| {
                        (0..n).map(|i| (0..n).map(|j| v[i][a] * bound.get(i, j) * v[j][a]).sum::<f64>()).sum::<f64>()
                    })
                    .sum();
                let mut direct = 0.0;
                for (gap, k) in [(1, sp.params.stretch), (2, sp.params.bend)] {
                    for a in 0..sp.sample_params().len() - gap {
                        let d = sub(sp.sample(&v, a + gap), sp.sample(&v, a));
                        direct += k * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                    }
                }
                assert!((quad_bound - direct).abs() <= SUM_REL * direct.abs().max(1.0), "{quad_bound} vs {direct}");
                let flat: Vec<f64> = v.iter().flatten().copied().collect();
                let quad_proj: f64 =
                    (0..3 * n).map(|i| (0..3 * n).map(|j| flat[i] * proj.get(i, j) * flat[j]).sum::<f64>()).sum();
                assert!(quad_bound - quad_proj >= -FD_REL * scale, "bound − projected {}", quad_bound - quad_proj);
            }
        }
    }
}
