//! A tensor-product spline surface (paper §7): `P(u, v) = Σ_ij q_ij b_i(u) b_j(v)`.
//!
//! Control points are stored row by row, `q[i · nv + j]`, shape `(nu · nv, 3)`. Every
//! matrix of the surface is a sum of Kronecker products of 1-D Gram matrices, so
//! nothing `n² × n²` is ever formed (DESIGN §3):
//!
//! ```text
//! M  = m (G_u ⊗ G_v)                                                mass (§7)
//! K  = α (K1_u ⊗ G_v + G_u ⊗ K1_v)                                  ½ α ∫∫ |P_u|² + |P_v|²
//!    + β (K2_u ⊗ G_v + 2 K1_u ⊗ K1_v + G_u ⊗ K2_v)                  ½ β ∫∫ |P_uu|² + 2|P_uv|² + |P_vv|²
//! ```
//!
//! with `G = ∫ b b`, `K1 = ∫ b' b'`, `K2 = ∫ b'' b''` per direction. `(A ⊗ B) x` is
//! `A X Bᵀ` on the `nu × nv` grid: banded products along `v` inside each row of the
//! grid, then along `u` across rows. `M⁻¹` is the same with the two 1-D Cholesky
//! factors: `O(nu nv p)` per solve.

use crate::basis::{Basis, BasisEval};
use crate::error::{self, Error, Result};
use crate::force::cloth::Cloth;
pub use crate::force::cloth::ClothParams;
use crate::math::band::{Band, BandCholesky};

/// Largest degree per direction of a surface (a term then has at most 36 weights).
pub const MAX_SURFACE_DEGREE: usize = 5;

/// Physical parameters of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Total mass (kg), spread over `(u, v)`.
    pub mass: f64,
    /// Membrane weight `α`.
    pub stretch: f64,
    /// Thin-plate weight `β`.
    pub bend: f64,
    /// Viscous damping `γ` (1/s).
    pub damping: f64,
}

/// A spline surface body.
pub struct Surface {
    pub(crate) bu: Basis,
    pub(crate) bv: Basis,
    pub(crate) params: SurfaceParams,
    pub(crate) q: Vec<[f64; 3]>,
    pub(crate) qd: Vec<[f64; 3]>,
    g: [Band; 2],
    k1: [Band; 2],
    k2: [Band; 2],
    chol: [BandCholesky; 2],
    /// `∫ b_i(u) du · ∫ b_j(v) dv`, `(nu · nv,)`.
    pub(crate) integrals: Vec<f64>,
    cloth: Option<Cloth>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Surface {
    /// A surface on bases `bu × bv` through the control grid `q` (`nu · nv` points, row by row).
    pub fn new(
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
    ) -> Result<Self> {
        error::positive("mass", params.mass)?;
        error::non_negative("stretch", params.stretch)?;
        error::non_negative("bend", params.bend)?;
        error::non_negative("damping", params.damping)?;
        for (name, b) in [("degree[0]", &bu), ("degree[1]", &bv)] {
            if b.degree() > MAX_SURFACE_DEGREE {
                return Err(Error::arg(
                    name,
                    format!("surface degree must be <= {MAX_SURFACE_DEGREE}, got {}", b.degree()),
                ));
            }
        }
        let (nu, nv) = (bu.len(), bv.len());
        if q.len() != nu * nv {
            return Err(Error::arg("grid", format!("expected {nu} × {nv} control points, got {}", q.len())));
        }
        if let Some(i) = q.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::arg("grid", format!("must be finite, grid[{}, {}] = {:?}", i / nv, i % nv, q[i])));
        }
        if let Some(c) = &cloth {
            error::non_negative("cloth.stretch", c.stretch)?;
            error::non_negative("cloth.shear", c.shear)?;
            error::non_negative("cloth.bend", c.bend)?;
            if c.samples == 0 || c.samples > 16 {
                return Err(Error::arg("cloth.samples", format!("must be in 1..=16, got {}", c.samples)));
            }
        }
        let g = [bu.gram(0, 0), bv.gram(0, 0)];
        let chol = [
            BandCholesky::new(&g[0]).ok_or_else(|| Error::arg("grid", "singular mass matrix along u"))?,
            BandCholesky::new(&g[1]).ok_or_else(|| Error::arg("grid", "singular mass matrix along v"))?,
        ];
        let (iu, iv) = (bu.integrals(), bv.integrals());
        let integrals = iu.iter().flat_map(|a| iv.iter().map(move |b| a * b)).collect();
        let mut s = Surface {
            k1: [bu.gram(1, 1), bv.gram(1, 1)],
            k2: [bu.gram(2, 2), bv.gram(2, 2)],
            g,
            chol,
            integrals,
            qd: vec![[0.0; 3]; q.len()],
            q,
            bu,
            bv,
            params,
            cloth: None,
        };
        s.cloth = cloth.map(|c| Cloth::new(&s.bu, &s.bv, &s.q, c));
        Ok(s)
    }

    /// `(nu, nv)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.bu.len(), self.bv.len())
    }
    /// Number of control points `nu · nv`.
    pub fn len(&self) -> usize {
        self.q.len()
    }
    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
    /// The bases along `u` and `v`.
    pub fn bases(&self) -> (&Basis, &Basis) {
        (&self.bu, &self.bv)
    }
    /// Physical parameters.
    pub fn params(&self) -> SurfaceParams {
        self.params
    }
    /// Cloth spring parameters, if any.
    pub fn cloth_params(&self) -> Option<ClothParams> {
        self.cloth.as_ref().map(|c| c.params)
    }
    /// Control points, `(nu · nv, 3)` row by row.
    pub fn control_points(&self) -> &[[f64; 3]] {
        &self.q
    }
    /// Velocities, `(nu · nv, 3)`.
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.qd
    }
    /// Change stretch, bend and damping.
    pub fn set_params(&mut self, stretch: f64, bend: f64, damping: f64) -> Result<()> {
        error::non_negative("stretch", stretch)?;
        error::non_negative("bend", bend)?;
        error::non_negative("damping", damping)?;
        self.params = SurfaceParams { stretch, bend, damping, ..self.params };
        Ok(())
    }
    /// Replace control points or velocities (`which`); all-or-nothing.
    pub fn set_state(&mut self, which: &str, x: &[[f64; 3]]) -> Result<()> {
        if x.len() != self.q.len() {
            let (nu, nv) = self.shape();
            return Err(Error::arg(which, format!("expected shape ({nu}, {nv}, 3), got {} points", x.len())));
        }
        if x.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::arg(which, "must be finite"));
        }
        match which {
            "velocities" => self.qd.copy_from_slice(x),
            _ => self.q.copy_from_slice(x),
        }
        Ok(())
    }

    /// `∂^{ku+kv} P / ∂u^{ku} ∂v^{kv}` at `(u, v)`.
    pub fn eval(&self, u: f64, v: f64, ku: usize, kv: usize) -> [f64; 3] {
        let (eu, ev) = (self.bu.eval(u, ku), self.bv.eval(v, kv));
        self.combine(&eu, ku, &ev, kv, &self.q)
    }

    /// `Σ_ij eu.d[ku][i] ev.d[kv][j] x_(first_u + i, first_v + j)`.
    pub fn combine(&self, eu: &BasisEval, ku: usize, ev: &BasisEval, kv: usize, x: &[[f64; 3]]) -> [f64; 3] {
        let nv = self.bv.len();
        let mut out = [0.0; 3];
        for i in 0..eu.len {
            let row = &x[(eu.first + i) * nv..];
            let mut acc = [0.0; 3];
            for j in 0..ev.len {
                let b = ev.d[kv][j];
                let p = &row[ev.first + j];
                acc[0] += b * p[0];
                acc[1] += b * p[1];
                acc[2] += b * p[2];
            }
            let a = eu.d[ku][i];
            out[0] += a * acc[0];
            out[1] += a * acc[1];
            out[2] += a * acc[2];
        }
        out
    }

    /// The unit normal `P_u × P_v / |P_u × P_v|` at `(u, v)` (`None` where it degenerates).
    pub fn normal(&self, u: f64, v: f64) -> Option<[f64; 3]> {
        let (a, b) = (self.eval(u, v, 1, 0), self.eval(u, v, 0, 1));
        let n = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let l = norm(n);
        (l > 0.0 && l.is_finite()).then(|| [n[0] / l, n[1] / l, n[2] / l])
    }

    /// `Y += c (A ⊗ B) X` for the grid `X` (`(nu · nv, 3)`), with `tmp` as scratch.
    fn kron_add(a: &Band, b: &Band, c: f64, x: &[[f64; 3]], y: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        let (nu, nv) = (a.n(), b.n());
        let flat: &[f64] = x.as_flattened();
        tmp.resize(2 * nu * nv * 3, 0.0);
        let (z, w) = tmp.split_at_mut(nu * nv * 3);
        // Z = X Bᵀ: along v inside each grid row (rows of nv × 3).
        for (zi, xi) in z.chunks_exact_mut(nv * 3).zip(flat.chunks_exact(nv * 3)) {
            b.mul_rows(xi, 3, zi);
        }
        // W = A Z: along u across grid rows (rows of nv · 3).
        a.mul_rows(z, nv * 3, w);
        for (yi, wi) in y.iter_mut().zip(w.chunks_exact(3)) {
            yi[0] += c * wi[0];
            yi[1] += c * wi[1];
            yi[2] += c * wi[2];
        }
    }

    /// `K q` (membrane and thin plate), into `out`.
    pub(crate) fn stiffness_mul(&self, x: &[[f64; 3]], out: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        out.iter_mut().for_each(|o| *o = [0.0; 3]);
        let (al, be) = (self.params.stretch, self.params.bend);
        let [gu, gv] = &self.g;
        let [k1u, k1v] = &self.k1;
        let [k2u, k2v] = &self.k2;
        if al > 0.0 {
            Self::kron_add(k1u, gv, al, x, out, tmp);
            Self::kron_add(gu, k1v, al, x, out, tmp);
        }
        if be > 0.0 {
            Self::kron_add(k2u, gv, be, x, out, tmp);
            Self::kron_add(k1u, k1v, 2.0 * be, x, out, tmp);
            Self::kron_add(gu, k2v, be, x, out, tmp);
        }
    }

    /// `M x` into `out`.
    pub(crate) fn mass_mul(&self, x: &[[f64; 3]], out: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        out.iter_mut().for_each(|o| *o = [0.0; 3]);
        Self::kron_add(&self.g[0], &self.g[1], self.params.mass, x, out, tmp);
    }

    /// Solve `M X = B` in place for `B` row-major `(nu · nv) × k`: `G_u⁻¹ ⊗ G_v⁻¹ / m`.
    pub(crate) fn mass_solve_rows(&self, b: &mut [f64], k: usize) {
        let nv = self.bv.len();
        for block in b.chunks_exact_mut(nv * k) {
            self.chol[1].solve_rows_in_place(block, k);
        }
        self.chol[0].solve_rows_in_place(b, nv * k);
        let inv_m = 1.0 / self.params.mass;
        b.iter_mut().for_each(|x| *x *= inv_m);
    }

    /// `M_ii`.
    pub(crate) fn mass_diag(&self, i: usize) -> f64 {
        let nv = self.bv.len();
        self.params.mass * self.g[0].get(i / nv, i / nv) * self.g[1].get(i % nv, i % nv)
    }

    /// Upper-triangle entries of `M` (for the sparse KKT path).
    pub(crate) fn mass_upper_triplets(&self) -> Vec<(usize, usize, f64)> {
        let (nu, nv) = self.shape();
        let (pu, pv) = (self.g[0].bandwidth(), self.g[1].bandwidth());
        let mut out = Vec::new();
        for i1 in 0..nu {
            for i2 in i1.saturating_sub(pu)..(i1 + pu + 1).min(nu) {
                for j1 in 0..nv {
                    for j2 in j1.saturating_sub(pv)..(j1 + pv + 1).min(nv) {
                        let (a, b) = (i1 * nv + j1, i2 * nv + j2);
                        if a <= b {
                            out.push((a, b, self.params.mass * self.g[0].get(i1, i2) * self.g[1].get(j1, j2)));
                        }
                    }
                }
            }
        }
        out
    }

    /// The matrix of the linearly implicit step `H = (1 + hγ) M + h² K` (the same on x, y and
    /// z; `K` the constant membrane and thin-plate stiffness of the module docs: the elastic
    /// force `−K q` is linear, so its Jacobian is exact), as an `n × n` band of half-bandwidth
    /// `p_u n_v + p_v` (grid row by row). The cloth springs stay explicit.
    pub(crate) fn implicit_band(&self, h: f64) -> Band {
        let (nu, nv) = self.shape();
        let (pu, pv) = (self.g[0].bandwidth(), self.g[1].bandwidth());
        let mut out = Band::zeros(nu * nv, pu * nv + pv);
        let (cm, h2) = ((1.0 + h * self.params.damping) * self.params.mass, h * h);
        let (al, be) = (self.params.stretch, self.params.bend);
        let ([gu, gv], [k1u, k1v], [k2u, k2v]) = (&self.g, &self.k1, &self.k2);
        for i1 in 0..nu {
            for i2 in i1.saturating_sub(pu)..(i1 + pu + 1).min(nu) {
                let (g, k1, k2) = (gu.get(i1, i2), k1u.get(i1, i2), k2u.get(i1, i2));
                for j1 in 0..nv {
                    for j2 in j1.saturating_sub(pv)..(j1 + pv + 1).min(nv) {
                        let (gb, k1b, k2b) = (gv.get(j1, j2), k1v.get(j1, j2), k2v.get(j1, j2));
                        let k = al * (k1 * gb + g * k1b) + be * (k2 * gb + 2.0 * k1 * k1b + g * k2b);
                        out.add(i1 * nv + j1, i2 * nv + j2, cm * g * gb + h2 * k);
                    }
                }
            }
        }
        out
    }

    /// Generalised forces without damping: gravity, membrane, thin plate, cloth springs.
    pub(crate) fn forces(&self, gravity: [f64; 3], f: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        self.stiffness_mul(&self.q, f, tmp);
        let m = self.params.mass;
        for (fi, int) in f.iter_mut().zip(&self.integrals) {
            for x in 0..3 {
                fi[x] = m * int * gravity[x] - fi[x];
            }
        }
        if let Some(c) = &self.cloth {
            c.forces(&self.q, Some(f));
        }
    }

    /// Add `−γ M q̇` to `f`.
    pub(crate) fn add_damping_force(&self, f: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        let g = self.params.damping;
        if g == 0.0 {
            return;
        }
        let mut mq = vec![[0.0; 3]; self.len()];
        self.mass_mul(&self.qd, &mut mq, tmp);
        for (fi, m) in f.iter_mut().zip(&mq) {
            for x in 0..3 {
                fi[x] -= g * m[x];
            }
        }
    }

    /// Kinetic energy `½ q̇ᵀ M q̇`.
    pub fn kinetic_energy(&self) -> f64 {
        let mut mq = vec![[0.0; 3]; self.len()];
        self.mass_mul(&self.qd, &mut mq, &mut Vec::new());
        0.5 * self.qd.iter().zip(&mq).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum::<f64>()
    }
    /// Gravity potential `−m g · ∫∫ P`.
    pub fn gravity_energy(&self, g: [f64; 3]) -> f64 {
        let m = self.params.mass;
        -self.q.iter().zip(&self.integrals).map(|(p, i)| m * i * (p[0] * g[0] + p[1] * g[1] + p[2] * g[2])).sum::<f64>()
    }
    /// Membrane + thin-plate energy `½ qᵀ K q`.
    pub fn elastic_energy(&self) -> f64 {
        let mut kq = vec![[0.0; 3]; self.len()];
        self.stiffness_mul(&self.q, &mut kq, &mut Vec::new());
        0.5 * self.q.iter().zip(&kq).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum::<f64>()
    }
    /// Cloth spring energy.
    pub fn spring_energy(&self) -> f64 {
        self.cloth.as_ref().map_or(0.0, |c| c.forces(&self.q, None))
    }

    /// The parameters `(u, v)` of the surface point closest to `target` (grid search, then Newton).
    pub fn closest_parameter(&self, target: [f64; 3]) -> [f64; 2] {
        let d2 = |u: f64, v: f64| {
            let p = self.eval(u, v, 0, 0);
            (0..3).map(|k| (p[k] - target[k]).powi(2)).sum::<f64>()
        };
        let (mu, mv) = (16 * self.bu.spans(), 16 * self.bv.spans());
        let mut best = ([0.0, 0.0], f64::INFINITY);
        for a in 0..=mu {
            for b in 0..=mv {
                let (u, v) = (a as f64 / mu as f64, b as f64 / mv as f64);
                let d = d2(u, v);
                if d < best.1 {
                    best = ([u, v], d);
                }
            }
        }
        // Gauss–Newton on P(u, v) ≈ target.
        let [mut u, mut v] = best.0;
        for _ in 0..20 {
            let r = sub(self.eval(u, v, 0, 0), target);
            let (pu, pv) = (self.eval(u, v, 1, 0), self.eval(u, v, 0, 1));
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let (a, b, c) = (dot(pu, pu), dot(pu, pv), dot(pv, pv));
            let det = a * c - b * b;
            if det.abs() < 1e-300 {
                break;
            }
            let (gu, gv) = (dot(pu, r), dot(pv, r));
            let du = (c * gu - b * gv) / det;
            let dv = (a * gv - b * gu) / det;
            let (nu_, nv_) = ((u - du).clamp(0.0, 1.0), (v - dv).clamp(0.0, 1.0));
            if (nu_ - u).abs() + (nv_ - v).abs() < 1e-15 {
                break;
            }
            u = nu_;
            v = nv_;
        }
        if d2(u, v) <= best.1 {
            [u, v]
        } else {
            best.0
        }
    }
}

#[cfg(test)]
#[path = "surface_tests.rs"]
mod tests;
