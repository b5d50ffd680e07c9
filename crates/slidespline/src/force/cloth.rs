//! Cloth springs of a surface: points sampled on a grid of `samples` per knot span, joined by
//! structural (grid neighbours), shear (diagonals) and bending (every other sample) springs
//! with rest lengths from the initial shape; forces mapped back by `b_i(u) b_j(v)`.

use crate::basis::Basis;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Cloth springs: structural, shear and bending springs between points sampled on a grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClothParams {
    /// Structural springs (grid neighbours), N/m.
    pub stretch: f64,
    /// Shear springs (grid diagonals), N/m.
    pub shear: f64,
    /// Bending springs (every other sample), N/m.
    pub bend: f64,
    /// Samples per span in each direction.
    pub samples: usize,
}

/// The sampled springs of one surface.
#[derive(Clone, Debug)]
pub(crate) struct Cloth {
    pub(crate) params: ClothParams,
    /// Per sample: control indices and weights `b_i(u) b_j(v)`.
    idx: Vec<usize>,
    w: Vec<f64>,
    support: usize,
    /// Springs `(a, b, rest length, stiffness)` between samples.
    springs: Vec<(usize, usize, f64, f64)>,
}

impl Cloth {
    /// Sample the surface on a grid of `samples` per span; springs with rest lengths from `q`.
    pub(crate) fn new(bu: &Basis, bv: &Basis, q: &[[f64; 3]], params: ClothParams) -> Cloth {
        let grid = |b: &Basis| -> Vec<(usize, f64)> {
            let br = b.breaks();
            let mut out = Vec::new();
            for span in 0..b.spans() {
                for k in 0..params.samples {
                    out.push((span, br[span] + (br[span + 1] - br[span]) * k as f64 / params.samples as f64));
                }
            }
            out.push((b.spans() - 1, 1.0));
            out
        };
        let (su, sv) = (grid(bu), grid(bv));
        let (pu, pv) = (bu.degree() + 1, bv.degree() + 1);
        let nv = bv.len();
        let mut idx = Vec::new();
        let mut w = Vec::new();
        for &(spu, u) in &su {
            let eu = bu.eval_in_span(spu, u, 0);
            for &(spv, v) in &sv {
                let ev = bv.eval_in_span(spv, v, 0);
                for i in 0..pu {
                    for j in 0..pv {
                        idx.push((eu.first + i) * nv + ev.first + j);
                        w.push(eu.d[0][i] * ev.d[0][j]);
                    }
                }
            }
        }
        let support = pu * pv;
        let (mu, mv) = (su.len(), sv.len());
        let at = |a: usize, b: usize| a * mv + b;
        let pos = |k: usize| -> [f64; 3] {
            let mut x = [0.0; 3];
            for t in 0..support {
                let p = q[idx[k * support + t]];
                for d in 0..3 {
                    x[d] += w[k * support + t] * p[d];
                }
            }
            x
        };
        let mut springs = Vec::new();
        let mut add = |a: usize, b: usize, k: f64| {
            if k > 0.0 {
                springs.push((a, b, norm(sub(pos(b), pos(a))), k));
            }
        };
        for a in 0..mu {
            for b in 0..mv {
                if a + 1 < mu {
                    add(at(a, b), at(a + 1, b), params.stretch);
                }
                if b + 1 < mv {
                    add(at(a, b), at(a, b + 1), params.stretch);
                }
                if a + 1 < mu && b + 1 < mv {
                    add(at(a, b), at(a + 1, b + 1), params.shear);
                    add(at(a + 1, b), at(a, b + 1), params.shear);
                }
                if a + 2 < mu {
                    add(at(a, b), at(a + 2, b), params.bend);
                }
                if b + 2 < mv {
                    add(at(a, b), at(a, b + 2), params.bend);
                }
            }
        }
        Cloth { params, idx, w, support, springs }
    }

    /// Cloth spring forces added to `f` (if given); returns the spring energy.
    pub(crate) fn forces(&self, q: &[[f64; 3]], f: Option<&mut [[f64; 3]]>) -> f64 {
        let c = self;
        let ns = c.idx.len() / c.support;
        let mut pts = vec![[0.0; 3]; ns];
        for (k, p) in pts.iter_mut().enumerate() {
            for t in 0..c.support {
                let x = q[c.idx[k * c.support + t]];
                let b = c.w[k * c.support + t];
                p[0] += b * x[0];
                p[1] += b * x[1];
                p[2] += b * x[2];
            }
        }
        let mut fk = vec![[0.0; 3]; ns];
        let mut energy = 0.0;
        for &(a, b, l0, k) in &c.springs {
            let d = sub(pts[b], pts[a]);
            let l = norm(d);
            energy += 0.5 * k * (l - l0) * (l - l0);
            if l > 0.0 {
                let s = k * (l - l0) / l;
                for x in 0..3 {
                    fk[a][x] += s * d[x];
                    fk[b][x] -= s * d[x];
                }
            }
        }
        if let Some(f) = f {
            for (k, force) in fk.iter().enumerate() {
                for t in 0..c.support {
                    let b = c.w[k * c.support + t];
                    let fi = &mut f[c.idx[k * c.support + t]];
                    fi[0] += b * force[0];
                    fi[1] += b * force[1];
                    fi[2] += b * force[2];
                }
            }
        }
        energy
    }
}
