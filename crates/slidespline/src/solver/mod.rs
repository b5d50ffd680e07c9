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
//! (*) is solved by the Schur complement `(C M⁻¹ Cᵀ + D) λ = E − C M⁻¹ B`
//! (few rows: one banded solve per term, dense `c × c` Cholesky: `O(T n + c³)`), by the
//! condensed profile `LDLᵀ` of the whole matrix ordered by parameter (`O(n + c)`, the
//! default for long curves: [`band`]), or by faer's sparse `LDLᵀ` with AMD ordering (worlds
//! with surfaces and many rows). See [`schur`], [`band`] and [`kkt`]; [`LinearSolver::Auto`]
//! chooses by the cost models [`prefer_band`] and [`prefer_schur`].

pub mod band;
pub mod kkt;
pub mod rows;
pub mod schur;
pub mod transform;

use crate::body::{BodySet, TermData};
use crate::term::{parse_one_of, ConstraintId, FreeVarId};
pub use rows::{Group, Rows};
pub use transform::Recover;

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

impl std::str::FromStr for SolverKind {
    type Err = crate::error::Error;
    /// `"epsilon"` or `"exact"`.
    fn from_str(s: &str) -> crate::error::Result<Self> {
        parse_one_of("solver", s, &["epsilon", "exact"], &[SolverKind::Epsilon, SolverKind::Exact])
    }
}

impl SolverKind {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Epsilon => "epsilon",
            SolverKind::Exact => "exact",
        }
    }
}

/// How system (*) is factored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolver {
    /// By cost: the Schur complement for few rows on short curves, the condensed profile for
    /// long curves, the sparse KKT path for surfaces with many rows.
    #[default]
    Auto,
    /// Always the Schur complement.
    Schur,
    /// Always the sparse KKT factorisation.
    Kkt,
    /// Always the profile (banded) `LDLᵀ` of (*) ordered by parameter ([`band`]).
    Band,
}

impl std::str::FromStr for LinearSolver {
    type Err = crate::error::Error;
    /// `"auto"`, `"schur"`, `"kkt"` or `"band"`.
    fn from_str(s: &str) -> crate::error::Result<Self> {
        parse_one_of(
            "linear_solver",
            s,
            &["auto", "schur", "kkt", "band"],
            &[LinearSolver::Auto, LinearSolver::Schur, LinearSolver::Kkt, LinearSolver::Band],
        )
    }
}

impl LinearSolver {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Auto => "auto",
            LinearSolver::Schur => "schur",
            LinearSolver::Kkt => "kkt",
            LinearSolver::Band => "band",
        }
    }
}

/// Which factorisation [`LinearSolver::Auto`] takes between the Schur complement and the
/// sparse KKT path (worlds with a surface), by a cost model fitted to measurements (2-core Xeon,
/// bench/RESULTS.md): the Schur path costs about `8 ns · T n + 0.028 ns · c³`
/// (`T` terms, `n` control points, `c` rows: one banded solve per term, a dense Cholesky),
/// the sparse KKT path about `0.7 µs · (3n + c)` (factorisation and, when parameters cross
/// spans, a new symbolic analysis). On a 10 000-point rope the switch comes near 500 rows.
pub fn prefer_schur(terms: usize, points: usize, rows: usize) -> bool {
    let c = rows as f64;
    let schur = 8e-9 * (terms * points) as f64 + 2.8e-11 * c * c * c;
    let kkt = 7e-7 * (3 * points + rows) as f64;
    schur <= kkt
}

/// Whether [`LinearSolver::Auto`] takes the condensed profile path ([`band`]) over the Schur
/// complement, for a world of curves only, by the same kind of cost model (2-core Xeon,
/// bench/RESULTS.md, issue 14 section): the profile path costs about `15 ns · n + 0.7 µs · c`
/// (the runs' three-column solves and back-substitution, the reduced profile of the rows'
/// neighbourhoods) plus, for `c_f` rows that couple two bodies or distant spans, one more
/// solve per row, `8 ns · 3 c_f n`; the Schur path as in [`prefer_schur`]. The profile path
/// wins from a few hundred control points with a handful of rows (measured crossover near 300
/// points with 10 sliding points); the shoelace (40 points, 21 rows) stays on the Schur path.
pub fn prefer_band(terms: usize, points: usize, rows: usize, far_rows: usize) -> bool {
    let c = rows as f64;
    let schur = 8e-9 * (terms * points) as f64 + 2.8e-11 * c * c * c;
    let band = 1.5e-8 * points as f64 + 7e-7 * c + 8e-9 * (3 * far_rows * points) as f64;
    band < schur
}

/// The solution of one step.
#[derive(Default, Clone, Debug)]
pub struct Solution {
    /// `A` per body, `(n_b, 3)`.
    pub acc: Vec<Vec<[f64; 3]>>,
    /// `λ` (or `μ`), `(nrows,)`.
    pub lambda: Vec<f64>,
    /// `σ̈` per free variable.
    pub sigma_acc: Vec<(FreeVarId, f64)>,
    /// Constraints whose rows conflict.
    pub conflicts: Vec<ConstraintId>,
}

/// Workspaces of the two factorisations.
#[derive(Default)]
pub struct SolverWs {
    schur: schur::SchurWs,
    kkt: kkt::KktWs,
    band: band::BandWs,
}

impl SolverWs {
    /// Symbolic analyses done by the sparse KKT path so far (pattern changes).
    pub fn kkt_analyses(&self) -> usize {
        self.kkt.analyses
    }
    /// Structure (re)builds done by the profile path so far (pattern changes).
    pub fn band_analyses(&self) -> usize {
        self.band.analyses
    }
    /// The profile path's workspace (its structure, for tests).
    pub fn band(&self) -> &band::BandWs {
        &self.band
    }
}

/// Solve (*) for `A` and `λ` into `sol.acc`, `sol.lambda`, by the Schur complement or the
/// sparse KKT factorisation as `linear` says.
pub fn solve(
    bodies: &BodySet,
    forces: &[Vec<[f64; 3]>],
    rows: &Rows,
    linear: LinearSolver,
    sol: &mut Solution,
    ws: &mut SolverWs,
) {
    let linear = match linear {
        LinearSolver::Auto => auto(bodies, rows),
        l => l,
    };
    match linear {
        LinearSolver::Schur | LinearSolver::Auto => schur::solve(bodies.as_slice(), forces, rows, sol, &mut ws.schur),
        LinearSolver::Kkt => kkt::solve(bodies.as_slice(), forces, rows, sol, &mut ws.kkt),
        LinearSolver::Band => band::solve(bodies.as_slice(), forces, rows, sol, &mut ws.band),
    }
}

/// The path [`LinearSolver::Auto`] takes: with a surface, Schur or sparse KKT
/// ([`prefer_schur`]); curves only, Schur or the condensed profile ([`prefer_band`]).
fn auto(bodies: &BodySet, rows: &Rows) -> LinearSolver {
    let (terms, points, c) = (rows.terms.len(), bodies.point_count(), rows.nrows);
    if bodies.as_slice().iter().any(|b| matches!(b, crate::body::Body::Surface(_))) {
        return if prefer_schur(terms, points, c) { LinearSolver::Schur } else { LinearSolver::Kkt };
    }
    if prefer_band(terms, points, c, 0) && prefer_band(terms, points, c, band::far_rows_count(bodies.as_slice(), rows))
    {
        LinearSolver::Band
    } else {
        LinearSolver::Schur
    }
}

/// `Σ_t Σ_a coef[3t + a] · (Σ_i w_ti x_{first+i, a})`: one row of `C` applied to per-body fields `x`.
pub fn apply_row(coef: &[f64], terms: &[usize], all: &[TermData], x: &[Vec<[f64; 3]>]) -> f64 {
    let mut acc = 0.0;
    for (t, &ti) in terms.iter().enumerate() {
        let td = &all[ti];
        let xb = &x[td.body.index()];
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

#[cfg(test)]
mod tests;
