//! System (*) ordered *by parameter* and factored by a profile (variable-band) `LDLᵀ`, after
//! condensing the stretches of curve that no row touches: `O(n + c)` per step (issue 14).
//!
//! **Why it is banded.** A control point `q_i` of a degree-`p` curve couples through `M ⊗ I₃`
//! to `q_{i−p} … q_{i+p}` only, and a constraint row evaluated at a parameter `s` touches the
//! `p + 1` control points whose basis functions are non-zero at `s` (one span). Order the
//! unknowns along the curve — the three axes of `q_0`, of `q_1`, … — and insert each *group* of
//! rows (the rows that share free variables, coupled by their `D` block) right after the last
//! control point it touches. Every entry of (*) is then close to the diagonal: a point's row
//! reaches back `3p + 2` unknowns plus the rows inserted among its `p` predecessors, a row back
//! to its first control point. The envelope ("profile") of a symmetric matrix — the first
//! non-zero column `f(k)` of each row `k` — contains its `LDLᵀ` factor (fill never reaches left
//! of `f(k)`; George & Liu 1981, §4.2), so a profile factorisation costs
//! `Σ_k (k − f(k))² / 2` multiply–adds ([`Profile::flops`]): `O((3n + c) w̄²)` for a mean
//! row width `w̄ ≈ 3p + 3` plus the rows per `p` spans. The Schur path instead solves `M X = Cᵀ`
//! for every term, `O(T n)`: that made the step `O(n c)`.
//!
//! **Condensation.** Most of a long curve carries no row. Call *active* the control points a
//! local row touches and *runs* the maximal stretches `R` of other points longer than `2r`
//! (`r` = the mass matrix's reach, `p` for a curve), kept `r` apart so that no two runs couple.
//! A run couples only to the active points `∂` within `r` of its ends, axis by axis through the
//! same `M`, so with `x = (x_R, x_A)` (the rest `A` ordered as above) block elimination gives
//!
//! ```text
//! (K_AA − M_∂R M_RR⁻¹ M_R∂ ⊗ I₃) x_A = b_A − M_∂R z_R,   z_R = M_RR⁻¹ b_R,
//! x_R = z_R − Y x_∂,                                     Y = M_RR⁻¹ M_R∂,
//! ```
//!
//! where `M_RR` (banded, SPD) is factored and `Y` (`|R| × 2r`) and the `2r × 2r` block
//! `M_∂R Y` are formed once per structure (they depend on the mass matrix only). The reduced
//! matrix is the profile above restricted to the active points and the rows, plus the runs'
//! blocks, which couple the last `r` points before a run to the first `r` after it — still a
//! profile of width `≈ 3(2r + p + 1) +` rows; across a long run that block is below round-off
//! and dropped ([`DECOUPLED`]), and the clusters factor independently. Per step: one three-column banded solve and one
//! `2r`-column product per run point (`O(n p)`, the cost of `M⁻¹ B` alone), and a profile
//! factorisation of `O(c)` unknowns of bounded width (`O(c)`). A cluster of `m` rows at one
//! place costs `m²` there, the cost of their own coupling.
//!
//! **Why no pivoting is needed.** (*) is quasi-definite (`M ≻ 0`, `D ⪰ δ I ≻ 0`), so `LDLᵀ`
//! exists for *every* symmetric ordering, with `3n` positive and `c` negative pivots
//! (Vanderbei 1995); the reduced matrix is its Schur complement, quasi-definite too. A row
//! eliminated before the control points it touches would pivot on a bare `−δ` and lose about
//! `δ/s̄ = 1e-8` relative accuracy (measured on the sparse KKT path, `math/sparse.rs`); here
//! every row follows its control points, and the solution agrees with the Schur path to
//! round-off (`solver/tests.rs`, 1e-12).
//!
//! **Damping.** As on the Schur path, the damping force `−γ M q̇` is not formed: (*) with the
//! right-hand side `[B; E + C γ q̇]` has the solution `[A + γ q̇; λ]`.
//!
//! **Rows that are not local.** A group whose terms lie on two bodies (a link, a suture) or far
//! apart on one body (a running knot, a double sliding point: spread above `2r`) would widen the
//! profile to the distance between its terms. Such *far* groups stay out of the profile and are
//! solved by a Schur complement on top of it: with `K_b` the matrix of the mass and the local
//! rows and `F = [C_fᵀ; 0]`,
//!
//! ```text
//! (D_f + Fᵀ K_b⁻¹ F) λ_f = E_f − Fᵀ x_0,   x_0 = K_b⁻¹ [B; E_b],   x = x_0 + K_b⁻¹ F λ_f,
//! ```
//!
//! where `Fᵀ K_b⁻¹ F = C_f P C_fᵀ`, `P = M⁻¹ − M⁻¹ C_bᵀ S_b⁻¹ C_b M⁻¹ ⪰ 0`, so the `c_f × c_f`
//! matrix is positive definite (dense Cholesky); one condensed solve per far row.
//!
//! **Caching.** The ordering, the runs, their factors and the profile depend only on the bodies
//! (sizes; a curve's kinks, whose moves rebuild its mass) and, per group, on its row count and
//! the first control point and length of each term. That key changes when a free parameter
//! crosses a span (its terms move to the next `p + 1` control points) or rows appear, disappear
//! or change rank (the exact resolution's `Nᵀ L` keeps the group's terms, so its rows stay
//! where the group's raw rows were). The structure is rebuilt then, `O(n p²)`
//! ([`BandWs::analyses`] counts the rebuilds); otherwise only the reduced values are refilled.
//!
//! Both resolutions (`epsilon`: `C = L`, `D = Ls ε⁻¹ Lsᵀ + δ I`; `exact`: `C = Nᵀ L`, `D = δ I`)
//! give the same group-local structure. Surfaces fit too, but their mass reaches `p n_v + p`
//! points, so their profile is wide: [`super::LinearSolver::Auto`] keeps worlds with a surface
//! off this path.

mod far;
mod profile;
mod reduced;
mod structure;

pub use profile::Profile;
use structure::{body_key_len, group_span, pattern_key, Structure};

use super::{Rows, Solution};
use crate::body::Body;
use faer::dyn_stack::MemBuffer;

/// `M⁻¹` of a spline mass matrix decays geometrically away from the diagonal — by
/// `ρ = 0.535` per control point for a uniform cubic B-spline (the root inside the unit circle
/// nearest to it of the Gram matrix's symbol `z³ (1 + 120 z + 1191 z² + 2416 z³ + …)`), so
/// across a run of `ℓ` points the block of `M_∂R M_RR⁻¹ M_R∂` between the run's two ends is
/// about `ρ^ℓ` times the mass entries. Below this fraction of the largest mass entry (`ℓ ≳ 74`
/// for a cubic) it is dropped: a perturbation of the reduced matrix 1e-4 times its own round-off
/// (`u ≈ 1e-16` times entries of the size of `M`), so that even a condition number of
/// `1/DELTA_REL = 1e8` leaves the solution within 1e-12 relative. The clusters of rows on the
/// two sides then factor independently (their profile no longer reaches across the run).
pub const DECOUPLED: f64 = 1e-20;

/// Reused structure and buffers of the profile path.
#[derive(Default)]
pub struct BandWs {
    key: Vec<usize>,
    /// This step's key (its buffer kept).
    key_new: Vec<usize>,
    st: Structure,
    /// The right-hand side, then the solution: `3 n_pts` primal unknowns (global point order),
    /// then the rows of (*).
    x: Vec<f64>,
    /// The far rows' columns, same layout, `c_f` per unknown.
    cols: Vec<f64>,
    red: Vec<f64>,
    s: Vec<f64>,
    rhs: Vec<f64>,
    /// `E + C γ q̇` per row.
    e: Vec<f64>,
    mem: Option<MemBuffer>,
    /// Number of structure (re)builds so far.
    pub analyses: usize,
    /// Multiply–adds of one factorisation of the reduced profile.
    pub flops: usize,
}

impl BandWs {
    /// Condensed runs, of which decoupled ([`DECOUPLED`]), and far groups of the current
    /// structure (for tests and diagnostics).
    pub fn runs_and_far(&self) -> (usize, usize, usize) {
        (self.st.runs.len(), self.st.runs.iter().filter(|r| r.split).count(), self.st.far.len())
    }
}

/// How far (in control points) a body's mass matrix couples: `p` for a curve, `p n_v + p` for
/// a surface.
pub fn mass_reach(body: &Body) -> usize {
    match body {
        Body::Curve(c) => c.mass.bandwidth(),
        Body::Surface(_) => body.mass_upper_triplets().iter().map(|&(i, j, _)| i.abs_diff(j)).max().unwrap_or(0),
    }
}

/// Rows of the groups that are not local (two bodies, or spread beyond twice the mass reach),
/// which the profile path solves by a Schur complement on top of its profile.
pub fn far_rows_count(bodies: &[Body], rows: &Rows) -> usize {
    (0..rows.groups.len())
        .filter(|&g| match group_span(rows, g) {
            Some((b, lo, hi)) => hi - lo > 2 * mass_reach(&bodies[b]).max(1),
            None => true,
        })
        .map(|g| rows.groups[g].nrows)
        .sum()
}

/// Solve (*) for `A` (into `sol.acc`) and `λ` (into `sol.lambda`) by the condensed profile
/// `LDLᵀ` (module docs).
pub fn solve(bodies: &[Body], forces: &[Vec<[f64; 3]>], rows: &Rows, sol: &mut Solution, ws: &mut BandWs) {
    solve_system(bodies, None, forces, rows, sol, ws);
}

/// The matrix of another system with the structure of (*): the implicit step's
/// `[H Cᵀ; C −D]` (`integrator/implicit`), `H_b = (1 + hγ) M_b + h² K_b` the same on x, y and z.
pub struct Matrix<'a> {
    /// Each body's `n × n` band `H_b`, asked for only when the structure is rebuilt for new
    /// bodies or a new `key`.
    pub band: &'a dyn Fn(usize) -> crate::math::band::Band,
    /// What `H` depends on besides the bodies' sizes, kinks and masses (the step, damping and
    /// stiffness parameters, as bits): part of the structure's key.
    pub key: &'a [usize],
}

/// Solve `[K Cᵀ; C −D] [x; −λ] = [b; E]` by the condensed profile `LDLᵀ` (module docs), with
/// `K = M` (`matrix = None`: the explicit system (*), `b = B` and the damping folded in as there,
/// `x = A`) or `K = H` (the implicit step: `b = M v + h f`, `E = e`, `x = v⁺`, `λ = Λ`).
pub fn solve_system(
    bodies: &[Body],
    matrix: Option<Matrix<'_>>,
    forces: &[Vec<[f64; 3]>],
    rows: &Rows,
    sol: &mut Solution,
    ws: &mut BandWs,
) {
    let damped = matrix.is_none();
    let c = rows.nrows;
    sol.lambda.clear();
    sol.lambda.resize(c, 0.0);
    sol.acc.resize_with(bodies.len(), Vec::new);
    let mut key = std::mem::take(&mut ws.key_new);
    let extra = matrix.as_ref().map_or(&[][..], |m| m.key);
    pattern_key(bodies, extra, rows, &mut key);
    let mut ok = true;
    if ws.key != key {
        let nb = body_key_len(bodies) + extra.len();
        let same_bodies = ws.key.len() >= nb && ws.key[..nb] == key[..nb];
        let band = matrix.as_ref().map(|m| m.band);
        match Structure::analyse(bodies, rows, std::mem::take(&mut ws.st), same_bodies, band) {
            Some(st) => {
                ws.st = st;
                ws.flops = ws.st.profile.flops();
                ws.analyses += 1;
                std::mem::swap(&mut ws.key, &mut key);
            }
            None => {
                ws.key.clear();
                ok = false;
            }
        }
    }
    ws.key_new = key;
    ok = ok && ws.st.factor(rows);
    if !ok {
        for (b, body) in bodies.iter().enumerate() {
            sol.acc[b].clear();
            sol.acc[b].resize(body.len(), [f64::NAN; 3]);
        }
        sol.lambda.iter_mut().for_each(|l| *l = f64::NAN);
        return;
    }
    // Right-hand side [B; E + C γ q̇; 0]: the damping force −γ M q̇ accelerates by exactly
    // −γ q̇, so (*) with [B − γ M q̇; E] has the solution [A' − γ q̇; λ] (as on the Schur path).
    let st = &ws.st;
    ws.x.clear();
    ws.x.resize(3 * st.npts + c, 0.0);
    for (b, _) in bodies.iter().enumerate() {
        let o = 3 * st.offsets[b];
        for (i, f) in forces[b].iter().enumerate() {
            ws.x[o + 3 * i..o + 3 * i + 3].copy_from_slice(f);
        }
    }
    ws.e.clear();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let mut v = g.e[r];
            for (kt, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                let body = &bodies[td.body.index()];
                let (gamma, qd) = (body.damping(), body.qd());
                if gamma == 0.0 || !damped {
                    continue;
                }
                let coef = &g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3];
                for i in 0..td.len {
                    let u = qd[td.idx[i]];
                    v += gamma * td.w[i] * (coef[0] * u[0] + coef[1] * u[1] + coef[2] * u[2]);
                }
            }
            if st.row_pos[g.row0 + r] != usize::MAX {
                ws.x[3 * st.npts + g.row0 + r] = v;
            }
            ws.e.push(v);
        }
    }
    st.solve(&mut ws.x, 1, &mut ws.red);
    if !st.far.is_empty() {
        far::far_rows(rows, ws);
    }
    let st = &ws.st;
    for (b, body) in bodies.iter().enumerate() {
        let o = 3 * st.offsets[b];
        let g = if damped { body.damping() } else { 0.0 };
        sol.acc[b].clear();
        sol.acc[b].extend(body.qd().iter().enumerate().map(|(i, v)| {
            let x = &ws.x[o + 3 * i..o + 3 * i + 3];
            [x[0] - g * v[0], x[1] - g * v[1], x[2] - g * v[2]]
        }));
    }
    for (r, l) in sol.lambda.iter_mut().enumerate() {
        *l = if st.row_pos[r] != usize::MAX { -ws.x[3 * st.npts + r] } else { 0.0 };
    }
    let mut row = 0;
    for &gi in &st.far {
        let g = &rows.groups[gi];
        sol.lambda[g.row0..g.row0 + g.nrows].copy_from_slice(&ws.rhs[row..row + g.nrows]);
        row += g.nrows;
    }
}
