//! The paper's discrete spring model (§3.2, after Lenoir et al. 2002): points
//! sampled along the curve, joined by stretch springs (neighbours) and bending
//! springs (every other sample), rest lengths taken from the initial shape.
//! Forces on the samples are mapped back to the control points by `b_i(s_k)`.

use crate::basis::{Basis, BasisEval};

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
    /// Basis at each sample, shape `(K,)`.
    evals: Vec<BasisEval>,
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
        Springs { params, evals, rest_stretch, rest_bend }
    }

    /// Sample positions `(K, 3)` for control points `q`.
    fn samples(&self, q: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.evals.iter().map(|e| e.combine(0, q)).collect()
    }

    /// Add the spring forces on the control points to `f`; returns the spring energy.
    pub fn add_forces(&self, q: &[[f64; 3]], f: &mut [[f64; 3]]) -> f64 {
        let pts = self.samples(q);
        let mut fk = vec![[0.0; 3]; pts.len()];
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
        for (e, force) in self.evals.iter().zip(&fk) {
            for j in 0..e.len {
                for x in 0..3 {
                    f[e.first + j][x] += e.d[0][j] * force[x];
                }
            }
        }
        energy
    }

    /// Spring energy of the shape `q`.
    pub fn energy(&self, q: &[[f64; 3]]) -> f64 {
        let mut f = vec![[0.0; 3]; q.len()];
        self.add_forces(q, &mut f)
    }
}
