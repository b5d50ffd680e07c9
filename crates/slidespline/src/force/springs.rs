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
        for span in 0..basis.spans() {
            for k in 0..params.samples {
                let s = breaks[span] + (breaks[span + 1] - breaks[span]) * k as f64 / params.samples as f64;
                evals.push(basis.eval_in_span(span, s, 0));
            }
        }
        evals.push(basis.eval(1.0, 0));
        let pts: Vec<[f64; 3]> = evals.iter().map(|e| e.combine(0, q)).collect();
        let rest_stretch = pts.windows(2).map(|w| norm(sub(w[1], w[0]))).collect();
        let rest_bend = pts.windows(3).map(|w| norm(sub(w[2], w[0]))).collect();
        let support = basis.degree() + 1;
        let first = evals.iter().map(|e| e.first).collect();
        let weights = evals.iter().flat_map(|e| e.d[0][..support].to_vec()).collect();
        Springs { params, first, weights, support, rest_stretch, rest_bend }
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
