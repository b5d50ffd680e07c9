//! Constraint solve: from the rows `g`, `L`, `Ls`, `E` of the active
//! constraints to the accelerations `A`, `σ̈` and multipliers `λ`.
//!
//! Both resolutions of the paper end in the same quasi-definite system
//!
//! ```text
//! [ M_g   Cᵀ ] [ A  ]   [ B ]
//! [ C    −D  ] [ −λ ] = [ E ]                (*)
//! ```
//!
//! * `epsilon` (eq. 13): `ε σ̈ = Lsᵀ λ` gives `σ̈ = Lsᵀ λ / ε`, so `C = L` and
//!   `D = Ls ε⁻¹ Lsᵀ + δ I` — `σ̈` is eliminated row-group by row-group.
//! * `exact` (system 12, `Lsᵀ λ = 0`): `λ = N μ` with `N` an orthonormal basis
//!   of `range(Ls)⊥`, so `C = Nᵀ L`, `E ← Nᵀ E`, `D = δ I`; afterwards
//!   `σ̈ = Ls⁺ (E − L A)`.
//!
//! `ε` is dimensionless (DESIGN §2): the free variable `σ_j` gets the inertia
//! `ε_j = ε · |Ls_j|² / s̄`, where `s̄` is the mean of the rows' `L M⁻¹ Lᵀ`
//! diagonal (estimated with `diag M`), so a 1 cm thread and a 10 m rope behave
//! alike. `δ = 1e-8 · s̄` keeps redundant or conflicting rows finite; a row whose
//! regularisation carries a noticeable part of `E` is reported as a conflict.
//!
//! (*) is solved either by the Schur complement `(C M⁻¹ Cᵀ + D) λ = E − C M⁻¹ B`
//! (few rows: one banded solve per term, dense `c × c` Cholesky) or by a sparse
//! `LDLᵀ` of the whole matrix with AMD ordering (many rows: `O(n + c)` for
//! curves). See [`schur`] and [`kkt`].

pub mod kkt;
pub mod schur;

/// Relative regularisation `δ / s̄` of every constraint row.
pub const DELTA_REL: f64 = 1e-8;
/// A row is in conflict when `|δ λ|` exceeds this fraction of `|E| + |C A| + |C diag(M)⁻¹ B|`.
pub const CONFLICT_REL: f64 = 1e-3;
/// ... and when the residual it would sustain, `|δ λ| τ²`, exceeds this (m): round-off in a
/// world at rest is not a conflict.
pub const CONFLICT_RESIDUAL: f64 = 1e-9;

/// The resolution of the free variables' equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// Paper eq. 13: free variables with a small inertia `ε`.
    Epsilon,
    /// Paper system 12: `Lsᵀ λ = 0` imposed exactly.
    Exact,
}

impl SolverKind {
    /// Parse `"epsilon"` or `"exact"`.
    pub fn parse(s: &str) -> crate::error::Result<Self> {
        match s {
            "epsilon" => Ok(SolverKind::Epsilon),
            "exact" => Ok(SolverKind::Exact),
            _ => Err(crate::error::Error::arg("solver", format!("must be \"epsilon\" or \"exact\", got {s:?}"))),
        }
    }
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Epsilon => "epsilon",
            SolverKind::Exact => "exact",
        }
    }
}

/// How system (*) is factored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinearSolver {
    /// Schur complement for few rows, sparse KKT otherwise.
    Auto,
    /// Always the Schur complement.
    Schur,
    /// Always the sparse KKT factorisation.
    Kkt,
}

/// Which factorisation [`LinearSolver::Auto`] takes, by a cost model fitted to measurements
/// (2-core Xeon, bench/RESULTS.md): the Schur path costs about `8 ns · T n + 0.028 ns · c³`
/// (`T` terms, `n` control points, `c` rows: one banded solve per term, a dense Cholesky),
/// the sparse KKT path about `0.7 µs · (3n + c)` (factorisation and, when parameters cross
/// spans, a new symbolic analysis). On a 10 000-point rope the switch comes near 500 rows.
pub fn prefer_schur(terms: usize, points: usize, rows: usize) -> bool {
    let c = rows as f64;
    let schur = 8e-9 * (terms * points) as f64 + 2.8e-11 * c * c * c;
    let kkt = 7e-7 * (3 * points + rows) as f64;
    schur <= kkt
}

pub use crate::body::TermData;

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

/// A group of constraint rows that share free variables, after the solver's transform.
#[derive(Clone, Debug, Default)]
pub struct Group {
    /// Constraints of the group.
    pub constraints: Vec<usize>,
    /// Terms of the group: indices into [`Rows::terms`].
    pub terms: Vec<usize>,
    /// Free variables of the group (world ids).
    pub free: Vec<usize>,
    /// Offset of the group's rows in `λ`.
    pub row0: usize,
    /// Number of rows of (*) (after the transform).
    pub nrows: usize,
    /// `C`, `nrows × 3T` row-major: row `r`, term `t`, axis `a` at `r · 3T + 3t + a`.
    pub c: Vec<f64>,
    /// `E`, `(nrows,)`.
    pub e: Vec<f64>,
    /// `D`, `nrows × nrows` row-major (includes `δ` on the diagonal).
    pub d: Vec<f64>,
    /// `δ_r`, `(nrows,)`.
    pub delta: Vec<f64>,
    /// `|C diag(M)⁻¹ B|` per row: the scale of the unconstrained acceleration, for the conflict test.
    pub accel_scale: Vec<f64>,
    /// The same per raw row.
    pub accel_raw: Vec<f64>,
    /// Estimate of `(L M⁻¹ Lᵀ)_rr` per raw row (with `diag M`).
    pub s_rows: Vec<f64>,
    /// Raw rows: count, `C_raw` (`raw × 3T`), `E_raw`, `Ls` (`raw × nfree` row-major).
    pub raw: usize,
    /// See above.
    pub c_raw: Vec<f64>,
    /// See above.
    pub e_raw: Vec<f64>,
    /// See above.
    pub ls: Vec<f64>,
    /// How `σ̈` comes back.
    pub recover: Recover,
    /// Pinned free variables (clamped at an end): position in `free` and their true `∂g/∂σ`
    /// column (raw rows), kept to see when the constraint force pulls them back inside.
    pub pinned: Vec<(usize, Vec<f64>)>,
}

/// Every active row of one step.
#[derive(Default, Clone, Debug)]
pub struct Rows {
    /// Terms with their weights.
    pub terms: Vec<TermData>,
    /// Groups.
    pub groups: Vec<Group>,
    /// Total rows of (*).
    pub nrows: usize,
}

/// The solution of one step.
#[derive(Default, Clone, Debug)]
pub struct Solution {
    /// `A` per body, `(n_b, 3)`.
    pub acc: Vec<Vec<[f64; 3]>>,
    /// `λ` (or `μ`), `(nrows,)`.
    pub lambda: Vec<f64>,
    /// `σ̈` per free variable id.
    pub sigma_acc: Vec<(usize, f64)>,
    /// Constraints whose rows conflict.
    pub conflicts: Vec<usize>,
}

impl Default for Recover {
    fn default() -> Self {
        Recover::Epsilon { cw: Vec::new() }
    }
}

impl Group {
    /// Empty the group for new rows (keeping its buffers), with `constraints` starting at row `row0`.
    pub fn reset(&mut self, constraints: &[usize], row0: usize) {
        self.constraints.clear();
        self.constraints.extend_from_slice(constraints);
        self.row0 = row0;
        self.raw = 0;
        self.nrows = 0;
        for v in [&mut self.c_raw, &mut self.e_raw, &mut self.ls, &mut self.accel_raw, &mut self.s_rows] {
            v.clear();
        }
        self.terms.clear();
        self.free.clear();
        self.pinned.clear();
    }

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
                    if norm > 1e-10 * norm0 && norm > 0.0 {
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
                    if norm > 1e-8 {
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
    pub fn sigma_acc(&self, lambda: &[f64], la_raw: &[f64], out: &mut Vec<(usize, f64)>) {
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

/// `Σ_t Σ_a coef[3t + a] · (Σ_i w_ti x_{first+i, a})`: one row of `C` applied to per-body fields `x`.
pub fn apply_row(coef: &[f64], terms: &[usize], all: &[TermData], x: &[Vec<[f64; 3]>]) -> f64 {
    let mut acc = 0.0;
    for (t, &ti) in terms.iter().enumerate() {
        let td = &all[ti];
        let xb = &x[td.body];
        let mut v = [0.0; 3];
        for i in 0..td.len {
            let p = &xb[td.idx[i]];
            v[0] += td.w[i] * p[0];
            v[1] += td.w[i] * p[1];
            v[2] += td.w[i] * p[2];
        }
        acc += coef[3 * t] * v[0] + coef[3 * t + 1] * v[1] + coef[3 * t + 2] * v[2];
    }
    acc
}
