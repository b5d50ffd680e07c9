//! A surface's mass, forces, energies and the matrices of the implicit step.
//!
//! Without a material every matrix is a sum of Kronecker products of 1-D Gram matrices (module
//! docs of [`super`]). With a material (`force::material::surface`) the mass is
//! `ρ ∫ b_i b_j dA₀` on the rest area, an `n × n` band of half-bandwidth `p_u n_v + p_v`
//! (grid row by row) with its own Cholesky factor, and the membrane's projected Hessian couples
//! the axes: the implicit step then assembles `H = (1 + hγ) M ⊗ I₃ + h² K` in a `3 × 3` block
//! band ([`Surface::forces_and_implicit_matrix`]), like a material curve.

use super::Surface;
use crate::math::band::Band;
use crate::math::block_band::BlockBand;

impl Surface {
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

    /// `K q` (the paper's membrane and thin plate), into `out`.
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
        match &self.mass_band {
            Some((m, _)) => m.mul3(x, out),
            None => Self::kron_add(&self.g[0], &self.g[1], self.params.mass, x, out, tmp),
        }
    }

    /// Solve `M X = B` in place for `B` row-major `(nu · nv) × k`: `G_u⁻¹ ⊗ G_v⁻¹ / m`, or the
    /// material's banded Cholesky factor.
    pub(crate) fn mass_solve_rows(&self, b: &mut [f64], k: usize) {
        if let Some((_, llt)) = &self.mass_band {
            llt.solve_rows_in_place(b, k);
            return;
        }
        let nv = self.bv.len();
        for block in b.chunks_exact_mut(nv * k) {
            self.chol[1].solve_rows_in_place(block, k);
        }
        self.chol[0].solve_rows_in_place(b, nv * k);
        let inv_m = 1.0 / self.params.mass;
        b.iter_mut().for_each(|x| *x *= inv_m);
    }

    /// `M_ij` (zero outside the band).
    pub(crate) fn mass_entry(&self, i: usize, j: usize) -> f64 {
        match &self.mass_band {
            Some((m, _)) => {
                if i.abs_diff(j) > m.bandwidth() {
                    0.0
                } else {
                    m.get(i, j)
                }
            }
            None => {
                let nv = self.bv.len();
                let (a, b) = ((i / nv, i % nv), (j / nv, j % nv));
                let (pu, pv) = (self.g[0].bandwidth(), self.g[1].bandwidth());
                if a.0.abs_diff(b.0) > pu || a.1.abs_diff(b.1) > pv {
                    return 0.0;
                }
                self.params.mass * self.g[0].get(a.0, b.0) * self.g[1].get(a.1, b.1)
            }
        }
    }

    /// `M_ii`.
    pub(crate) fn mass_diag(&self, i: usize) -> f64 {
        self.mass_entry(i, i)
    }

    /// Upper-triangle entries of `M` (for the sparse KKT path).
    pub(crate) fn mass_upper_triplets(&self) -> Vec<(usize, usize, f64)> {
        if let Some((m, _)) = &self.mass_band {
            return m.upper_triplets().filter(|t| t.2 != 0.0).collect();
        }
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

    /// Entry `(i, j)` of the paper's constant stiffness `K` (module docs of [`super`]).
    fn paper_stiffness_entry(&self, i: usize, j: usize) -> f64 {
        let (al, be) = (self.params.stretch, self.params.bend);
        if al == 0.0 && be == 0.0 {
            return 0.0;
        }
        let nv = self.bv.len();
        let ((i1, j1), (i2, j2)) = ((i / nv, i % nv), (j / nv, j % nv));
        let (pu, pv) = (self.g[0].bandwidth(), self.g[1].bandwidth());
        if i1.abs_diff(i2) > pu || j1.abs_diff(j2) > pv {
            return 0.0;
        }
        let ([gu, gv], [k1u, k1v], [k2u, k2v]) = (&self.g, &self.k1, &self.k2);
        let (g, k1, k2) = (gu.get(i1, i2), k1u.get(i1, i2), k2u.get(i1, i2));
        let (gb, k1b, k2b) = (gv.get(j1, j2), k1v.get(j1, j2), k2v.get(j1, j2));
        al * (k1 * gb + g * k1b) + be * (k2 * gb + 2.0 * k1 * k1b + g * k2b)
    }

    /// The matrix of the linearly implicit step `H = (1 + hγ) M + h² K` (the same on x, y and
    /// z; `K` the constant membrane and thin-plate stiffness of the module docs: the elastic
    /// force `−K q` is linear, so its Jacobian is exact), as an `n × n` band of half-bandwidth
    /// `p_u n_v + p_v` (grid row by row). The cloth springs stay explicit. Not for a material
    /// surface (its `H` couples the axes: [`Surface::forces_and_implicit_matrix`]).
    pub(crate) fn implicit_band(&self, h: f64) -> Band {
        let (nu, nv) = self.shape();
        let (pu, pv) = (self.g[0].bandwidth(), self.g[1].bandwidth());
        let mut out = Band::zeros(nu * nv, pu * nv + pv);
        let (cm, h2) = (1.0 + h * self.params.damping, h * h);
        for i1 in 0..nu {
            for i2 in i1.saturating_sub(pu)..(i1 + pu + 1).min(nu) {
                for j1 in 0..nv {
                    for j2 in j1.saturating_sub(pv)..(j1 + pv + 1).min(nv) {
                        let (a, b) = (i1 * nv + j1, i2 * nv + j2);
                        out.add(a, b, cm * self.mass_entry(a, b) + h2 * self.paper_stiffness_entry(a, b));
                    }
                }
            }
        }
        out
    }

    /// Whether the implicit step needs a `3n × 3n` `H` for this surface: a material (its
    /// membrane Hessian couples the axes).
    pub(crate) fn couples_axes(&self) -> bool {
        self.material.is_some()
    }

    /// `B` as [`Surface::forces`] and the matrix of the linearly implicit step
    /// `H = (1 + hγ) M ⊗ I₃ + h² K` into `out` (lower triangle, `3 × 3` blocks of block
    /// half-bandwidth `p_u n_v + p_v`): `K` = the paper's constant stiffness, the material's
    /// constant bending matrix and its projected membrane Hessian (`force::material::surface`).
    /// Cloth springs stay explicit.
    pub(crate) fn forces_and_implicit_matrix(
        &self,
        gravity: [f64; 3],
        f: &mut [[f64; 3]],
        tmp: &mut Vec<f64>,
        h: f64,
        out: &mut BlockBand,
    ) {
        let Some(mat) = &self.material else {
            self.forces(gravity, f, tmp);
            return;
        };
        let n = self.len();
        let reach = mat.reach();
        out.reset(n, reach);
        let (cm, h2) = (1.0 + h * self.params.damping, h * h);
        let kb = mat.bend_matrix();
        for i in 0..n {
            for j in i.saturating_sub(reach)..=i {
                let v = cm * self.mass_entry(i, j) + h2 * (self.paper_stiffness_entry(i, j) + kb.get(i, j));
                if v != 0.0 {
                    out.add_scalar_block(i, j, v);
                }
            }
        }
        self.forces_without_material(gravity, f, tmp);
        mat.add_forces_and_hessian(&self.q, f, h2, out, false);
    }

    /// Gravity, the paper's energies and the cloth springs (not the material).
    fn forces_without_material(&self, gravity: [f64; 3], f: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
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

    /// The forces the implicit step leaves explicit (for its stable-step estimate): the cloth
    /// springs, and the paper's energies (conservatively, as before the material existed).
    pub(crate) fn explicit_forces_of_implicit_step(&self, f: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        self.forces_without_material([0.0; 3], f, tmp);
    }

    /// Generalised forces without damping: gravity, membrane, thin plate, cloth springs and the
    /// material's membrane and bending.
    pub(crate) fn forces(&self, gravity: [f64; 3], f: &mut [[f64; 3]], tmp: &mut Vec<f64>) {
        self.forces_without_material(gravity, f, tmp);
        if let Some(mat) = &self.material {
            mat.add_forces(&self.q, f);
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
    /// Gravity potential `−m g · ∫∫ P` (`−ρ g · ∫ P dA₀` with a material).
    pub fn gravity_energy(&self, g: [f64; 3]) -> f64 {
        let m = self.params.mass;
        -self.q.iter().zip(&self.integrals).map(|(p, i)| m * i * (p[0] * g[0] + p[1] * g[1] + p[2] * g[2])).sum::<f64>()
    }
    /// Membrane + thin-plate energy `½ qᵀ K q`, plus the material's membrane and bending.
    pub fn elastic_energy(&self) -> f64 {
        let mut kq = vec![[0.0; 3]; self.len()];
        self.stiffness_mul(&self.q, &mut kq, &mut Vec::new());
        0.5 * self.q.iter().zip(&kq).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum::<f64>()
            + self.material.as_ref().map_or(0.0, |m| m.energy(&self.q))
    }
    /// Cloth spring energy.
    pub fn spring_energy(&self) -> f64 {
        self.cloth.as_ref().map_or(0.0, |c| c.forces(&self.q, None))
    }
}
