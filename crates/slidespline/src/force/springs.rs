//! The paper's discrete spring model (§3.2, after Lenoir et al. 2002): points
//! sampled along the curve, joined by stretch springs (neighbours) and bending
//! springs (every other sample), rest lengths taken from the initial shape.
//! Forces on the samples are mapped back to the control points by `b_i(s_k)`.

use crate::basis::Basis;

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

    /// Spring energy of the shape `q`.
    pub fn energy(&self, q: &[[f64; 3]]) -> f64 {
        let mut f = vec![[0.0; 3]; q.len()];
        self.add_forces(q, &mut f, &mut Vec::new(), &mut Vec::new())
    }
}
