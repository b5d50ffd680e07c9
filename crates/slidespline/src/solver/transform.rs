//! Stage "transform" (eq. 12/13): each group's raw rows become the rows of (*), and, after
//! the solve, `σ̈` comes back from `λ` (see the module docs of [`crate::solver`]).
//!
//! * `epsilon` (eq. 13): `C = L`, `D = Σ_j Ls_j Ls_jᵀ / ε_j + δ I`, `ε_j = ε |Ls_j|² / s̄`;
//!   `σ̈_j = Ls_jᵀ λ / ε_j`.
//! * `exact` (system 12): `Ls = Q R`, `N` an orthonormal basis of `range(Ls)⊥`, `C = Nᵀ L`,
//!   `E ← Nᵀ E`, `D = δ I`; `σ̈ = R⁻¹ Qᵀ (E_raw − L_raw A)`.

use super::{apply_row, Group, Rows, Solution, SolverKind, CONFLICT_REL, CONFLICT_RESIDUAL, DELTA_REL};
use crate::term::{FreeVarId, FreeVars};

/// A column of `Ls` whose part orthogonal to the previous ones is below this fraction of its
/// norm is dependent (a repeated free variable's column); it gets no `σ̈` of its own.
const RANK_REL: f64 = 1e-10;
/// A unit vector `e_k` whose part orthogonal to `range(Ls)` and to the basis so far is below
/// this is already spanned: `N` needs no column for it (the vectors are of unit length).
const NULL_BASIS_MIN: f64 = 1e-8;

/// Transform every group for `solver` and lay their rows out one after the other in `λ`.
pub fn apply(rows: &mut Rows, solver: SolverKind, epsilon: f64) {
    rows.nrows = 0;
    for g in &mut rows.groups {
        g.row0 = rows.nrows;
        g.transform(solver, epsilon);
        rows.nrows += g.nrows;
    }
}

/// After the solve: `σ̈` of every free variable (into `sol.sigma_acc`), the constraints
/// whose rows conflict (into `sol.conflicts`: the regularisation `δ λ` carries a noticeable
/// part of the row's acceleration scale), and pinned (clamped) parameters released when the
/// force on them, `Ls_jᵀ λ`, points back into `[0, 1]`. `inv_tau2 = 1/τ²`.
pub fn recover(rows: &Rows, sol: &mut Solution, free: &mut FreeVars, inv_tau2: f64) {
    sol.sigma_acc.clear();
    sol.conflicts.clear();
    for g in &rows.groups {
        let lam = &sol.lambda[g.row0..g.row0 + g.nrows];
        // C A per row (conflict check) and L_raw A per raw row (exact σ̈).
        let w3 = 3 * g.terms.len();
        // The group's acceleration scale (its rows share units): |E| + |C A| + |C diag(M)⁻¹ B|.
        let mut scale = f64::MIN_POSITIVE;
        for r in 0..g.nrows {
            let row = &g.c[r * w3..(r + 1) * w3];
            let ca = apply_row(row, &g.terms, &rows.terms, &sol.acc);
            scale = scale.max(g.e[r].abs() + ca.abs() + g.accel_scale[r]);
        }
        let floor = CONFLICT_RESIDUAL * inv_tau2;
        let conflict = (0..g.nrows).any(|r| (g.delta[r] * lam[r]).abs() > (CONFLICT_REL * scale).max(floor));
        if conflict {
            sol.conflicts.extend_from_slice(&g.constraints);
        }
        let la_raw: Vec<f64> = match g.recover {
            Recover::Exact { .. } => {
                (0..g.raw).map(|r| apply_row(&g.c_raw[r * w3..(r + 1) * w3], &g.terms, &rows.terms, &sol.acc)).collect()
            }
            Recover::Epsilon { .. } => Vec::new(),
        };
        g.sigma_acc(lam, &la_raw, &mut sol.sigma_acc);
        if !g.pinned.is_empty() {
            let lam_raw = g.raw_lambda(lam);
            for (j, col) in &g.pinned {
                let force: f64 = col.iter().zip(&lam_raw).map(|(a, b)| a * b).sum();
                let f = free.get_mut(g.free[*j].0).expect("live free variable");
                if (f.value >= 1.0 && force < 0.0) || (f.value <= 0.0 && force > 0.0) {
                    f.pinned = false;
                }
            }
        }
    }
}

/// How `σ̈` is recovered from the solution of (*).
#[derive(Clone, Debug)]
pub enum Recover {
    /// `σ̈_j = cw_j · Ls_jᵀ λ`, `cw_j = 1/ε_j`.
    Epsilon {
        /// `1/ε_j` per free variable of the group (0 for a degenerate one).
        cw: Vec<f64>,
    },
    /// `σ̈ = R⁻¹ Qᵀ (E_raw − L_raw A)`, `Ls = Q R`; `λ_raw = N μ`.
    Exact {
        /// `Q`, raw rows × rank, column-major.
        q: Vec<f64>,
        /// `R`, rank × rank upper triangular, column-major.
        r: Vec<f64>,
        /// Which free variables (positions in `Group::free`) the rank columns are.
        cols: Vec<usize>,
        /// `N`, raw rows × rows, column-major.
        n: Vec<f64>,
    },
}

impl Default for Recover {
    fn default() -> Self {
        Recover::Epsilon { cw: Vec::new() }
    }
}

impl Group {
    /// Transform the raw rows for `solver` (see the module docs).
    pub fn transform(&mut self, solver: SolverKind, epsilon: f64) {
        let (raw, nf, w3) = (self.raw, self.free.len(), 3 * self.terms.len());
        let s_rows = &self.s_rows;
        let s_bar = s_rows.iter().sum::<f64>() / raw.max(1) as f64;
        let delta = DELTA_REL * s_bar.max(f64::MIN_POSITIVE);
        match solver {
            SolverKind::Epsilon => {
                // D = Σ_j Ls_j Ls_jᵀ / ε_j + δ I, with ε_j = ε |Ls_j|² / s̄.
                let mut cw = match std::mem::take(&mut self.recover) {
                    Recover::Epsilon { cw } => cw,
                    Recover::Exact { .. } => Vec::new(),
                };
                cw.clear();
                cw.resize(nf, 0.0);
                let mut d = std::mem::take(&mut self.d);
                d.clear();
                d.resize(raw * raw, 0.0);
                for (j, cwj) in cw.iter_mut().enumerate() {
                    let l2: f64 = (0..raw).map(|r| self.ls[r * nf + j].powi(2)).sum();
                    if l2 > 0.0 && l2.is_finite() {
                        *cwj = s_bar / (epsilon * l2);
                        for r in 0..raw {
                            for k in 0..raw {
                                d[r * raw + k] += *cwj * self.ls[r * nf + j] * self.ls[k * nf + j];
                            }
                        }
                    }
                }
                for r in 0..raw {
                    d[r * raw + r] += delta;
                }
                self.nrows = raw;
                self.c.clone_from(&self.c_raw);
                self.e.clone_from(&self.e_raw);
                self.d = d;
                self.delta.clear();
                self.delta.resize(raw, delta);
                self.accel_scale.clear();
                self.accel_scale.extend(self.accel_raw.iter().map(|a| a.abs()));
                self.recover = Recover::Epsilon { cw };
            }
            SolverKind::Exact => {
                // Ls = Q R by modified Gram–Schmidt, dropping dependent columns; then N = range(Q)⊥.
                let mut q: Vec<Vec<f64>> = Vec::new();
                let mut cols = Vec::new();
                let mut rcols: Vec<Vec<f64>> = Vec::new();
                for j in 0..nf {
                    let mut v: Vec<f64> = (0..raw).map(|r| self.ls[r * nf + j]).collect();
                    let norm0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                    let mut rc = Vec::with_capacity(q.len() + 1);
                    for qk in &q {
                        let dot: f64 = qk.iter().zip(&v).map(|(a, b)| a * b).sum();
                        v.iter_mut().zip(qk).for_each(|(x, y)| *x -= dot * y);
                        rc.push(dot);
                    }
                    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if norm > RANK_REL * norm0 && norm > 0.0 {
                        v.iter_mut().for_each(|x| *x /= norm);
                        rc.push(norm);
                        q.push(v);
                        cols.push(j);
                        rcols.push(rc);
                    }
                }
                let rank = q.len();
                let mut n: Vec<Vec<f64>> = Vec::new();
                for k in 0..raw {
                    if n.len() + rank == raw {
                        break;
                    }
                    let mut v = vec![0.0; raw];
                    v[k] = 1.0;
                    for b in q.iter().chain(n.iter()) {
                        let dot: f64 = b.iter().zip(&v).map(|(a, b)| a * b).sum();
                        v.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
                    }
                    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if norm > NULL_BASIS_MIN {
                        v.iter_mut().for_each(|x| *x /= norm);
                        n.push(v);
                    }
                }
                let nr = n.len();
                self.nrows = nr;
                self.c = vec![0.0; nr * w3];
                self.e = vec![0.0; nr];
                self.delta = vec![0.0; nr];
                self.accel_scale = vec![0.0; nr];
                for (k, nk) in n.iter().enumerate() {
                    for r in 0..raw {
                        for x in 0..w3 {
                            self.c[k * w3 + x] += nk[r] * self.c_raw[r * w3 + x];
                        }
                        self.e[k] += nk[r] * self.e_raw[r];
                        self.accel_scale[k] += nk[r] * self.accel_raw[r];
                    }
                    self.accel_scale[k] = self.accel_scale[k].abs();
                    self.delta[k] = delta;
                }
                self.d = vec![0.0; nr * nr];
                for k in 0..nr {
                    self.d[k * nr + k] = delta;
                }
                let mut r = vec![0.0; rank * rank];
                for (c, rc) in rcols.iter().enumerate() {
                    for (i, v) in rc.iter().enumerate() {
                        r[c * rank + i] = *v;
                    }
                }
                self.recover = Recover::Exact { q: q.concat(), r, cols, n: n.concat() };
            }
        }
    }

    /// `λ` on the raw rows (`N μ` for the exact solver).
    pub fn raw_lambda(&self, lambda: &[f64]) -> Vec<f64> {
        match &self.recover {
            Recover::Epsilon { .. } => lambda.to_vec(),
            Recover::Exact { n, .. } => {
                (0..self.raw).map(|r| (0..self.nrows).map(|k| n[k * self.raw + r] * lambda[k]).sum()).collect()
            }
        }
    }

    /// `σ̈` of the group's free variables from `λ` (this group's slice) and
    /// `la_raw = L_raw A` (raw rows).
    pub fn sigma_acc(&self, lambda: &[f64], la_raw: &[f64], out: &mut Vec<(FreeVarId, f64)>) {
        let (raw, nf) = (self.raw, self.free.len());
        match &self.recover {
            Recover::Epsilon { cw } => {
                for (j, &id) in self.free.iter().enumerate() {
                    let dot: f64 = (0..raw).map(|r| self.ls[r * nf + j] * lambda[r]).sum();
                    out.push((id, cw[j] * dot));
                }
            }
            Recover::Exact { q, r, cols, .. } => {
                let rank = cols.len();
                // y = Qᵀ (E_raw − L_raw A), then back-substitute R x = y.
                let mut y: Vec<f64> =
                    (0..rank).map(|k| (0..raw).map(|i| q[k * raw + i] * (self.e_raw[i] - la_raw[i])).sum()).collect();
                for k in (0..rank).rev() {
                    let mut v = y[k];
                    for j in (k + 1)..rank {
                        v -= r[j * rank + k] * y[j];
                    }
                    y[k] = v / r[k * rank + k];
                }
                for (j, &id) in self.free.iter().enumerate() {
                    let v = cols.iter().position(|&c| c == j).map_or(0.0, |k| y[k]);
                    out.push((id, v));
                }
            }
        }
    }
}
