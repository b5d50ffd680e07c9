//! The linearly implicit step (DESIGN §5, issue 14): one Newton step of backward Euler with the
//! constraints, solved for the new velocities `v⁺`, the free-parameter rates `σ̇⁺` and the
//! constraint impulses `Λ = h λ` in one symmetric saddle-point system.
//!
//! **Derivation.** Backward Euler on `M q̈ = f(q) − γ M q̇ + Lᵀ λ`, linearised once about the
//! current state (`f(q⁺) ≈ f(q) − h K v⁺`, `K = −∂f/∂q`, the projected Hessian of the energies):
//!
//! ```text
//! H v⁺ − Lᵀ Λ = M v + h f(q),            H = (1 + hγ) M + h² K          (velocities)
//! ε_j (σ̇⁺ − σ̇)_j = Ls_jᵀ Λ                                               (free variables, eq. 13)
//! L v⁺ + Ls σ̇⁺ = −β g / h                                                (position-level row)
//! ```
//!
//! then `q⁺ = q + h v⁺`, `σ⁺ = σ + h σ̇⁺`. Eliminating `σ̇⁺` leaves exactly the structure of the
//! explicit system (*) (`crate::solver`) with `M → H`, `B → M v + h f`, `E → e`:
//!
//! * `epsilon`: `C = L`, `D = Ls ε⁻¹ Lsᵀ + δ I`, `e = −β g/h − Ls σ̇`; `σ̇⁺ = σ̇ + ε⁻¹ Lsᵀ Λ`;
//! * `exact` (`Lsᵀ Λ = 0`, `Λ = N μ`): `C = Nᵀ L`, `e = Nᵀ(−β g/h)`, `D = δ I`;
//!   `σ̇⁺ = Ls⁺ (−β g/h − L v⁺)` (least squares by `Ls = Q R`),
//!
//! so the same transform (`crate::solver::transform`) serves both resolutions. The system is
//! solved by its Schur complement: one Cholesky `H = L Lᵀ` per body (`3n × 3n` in `3 × 3`
//! blocks of block half-bandwidth `p`, since `K` couples the axes: `math::block_band`), the
//! forward substitution `Y = L⁻¹ [M v + h f, C_bᵀ]` of the body's columns (its share of
//! `S` is `Yᵀ Y`), one backward substitution for `v⁺`,
//! a dense Cholesky of `S = C H⁻¹ Cᵀ + D` (SPD: `H` is SPD because `K` is projected PSD).
//!
//! **Error map of the drift correction.** With `w = (v⁺, σ̇⁺)` and `J = [L, Ls]`, Taylor's
//! theorem gives `g(x + h w) = g + h J w + ½ h² wᵀ ∇²g w + O(h³)`, and the row imposes
//! `J w = −β g/h − δ Λ` (the `δ` regularisation of the rows), so
//!
//! ```text
//! g⁺ = (1 − β) g − h δ Λ + ½ h² wᵀ ∇²g w + O(h³).
//! ```
//!
//! For a constraint linear in the state (a fixed point, a fixed control point) `∇²g = 0` and the
//! map is exactly `g⁺ = (1 − β) g` up to `h δ Λ` (tested below): a contraction for any `h`,
//! with no Baumgarte limit `h/τ < 0.83` as in the explicit step. For a sliding point the
//! curvature term is the geometric drift `½ κ (h |Ls| σ̇)²` of sliding along a bent curve, which
//! `β = 1` removes at the next step instead of accumulating it.
//!
//! **Energy.** Backward Euler dissipates: with `f = −∇E` and `K` the exact Hessian, a step of
//! the unconstrained, undamped system loses `½ (v⁺ − v)ᵀ H (v⁺ − v) ≥ 0` to second order; the
//! projection only adds positive definite terms. Stability at any time step follows for the
//! linear part; the tests check it on stiff threads with sliding points.
//!
//! **What is linearised** (`K`, every Hessian checked against finite differences next to its
//! force): the paper's `α K1 + β K2` (constant) on curves and surfaces (a surface with
//! `α, β > 0` then factors its `n × n` band `H` once per `(h, γ, α, β)`,
//! `Surface::implicit_band`); a curve's material (projected, `force::material`), discrete
//! springs (below) and probes (exact, `force::probe`); a surface's material (its membrane
//! projected, its bending matrix constant, `force::material::surface`) and the probes on a
//! material surface. Left explicit inside the implicit step: cloth springs, probes on
//! surfaces without material, and the "wrapped − chord" correction of springs
//! that straddle a kink ring (issue 15: those springs keep their chord Hessian).
//!
//! **Springs: a constant separable bound.** A linearly implicit step may use any `K̃` in
//! place of `K`: its fixed point is still `f + Lᵀ λ = 0` (at rest `v = 0`, `H v⁺ = h f`), and
//! it stays stable. With `u = h v` and the undamped linear system, the step is
//! `M(u⁺ − u) + h²(K̃ − K) u⁺ + h² K x⁺ = 0`; its product with `u⁺ = x⁺ − x` gives
//!
//! ```text
//! E⁺ − E = −h² v⁺ᵀ (K̃ − ½ K) v⁺ − ½ |v⁺ − v|²_M,        E = ½ vᵀ M v + ½ xᵀ K x,
//! ```
//!
//! so energy never rises when `K̃ ⪰ ½ K` (`K̃ = K`: backward Euler, numerical damping `½ h K`).
//! The springs' projected Hessian `K_proj` (a compressed spring's negative transverse term
//! clamped, `force::springs`) is bounded by `K̄ ⊗ I₃`, `K̄ = Σ k c cᵀ`
//! (`Springs::add_bound`: the exact Hessian of zero-rest-length springs), which is the same
//! on x, y and z and does not depend on the state: `H` is then the `n × n` band of a curve
//! without material, factored once per `(h, γ, α, β)` and basis, and the Schur solve takes one
//! column per term (`schur::solve_terms`) instead of one per row on a `3n × 3n` band. The
//! price is the damping `h (K̄ − K_proj)`, i.e. `h k min(l₀/|d|, 1)` per spring on the
//! relative transverse velocity of its two samples (zero along the spring), on a mode `v` at
//! most `h vᵀK̄v / vᵀMv`. It is taken only when that is small: on the half-sine (an upper
//! estimate of the slowest transverse mode's), `h ω̃₁² ≤ γ`, the curve's own damping rate
//! (`Curve::spring_bound_rate`); otherwise, and for Newton iterations (which need the exact
//! Jacobian), the projected Hessian stays. Measured (bench_step): the shoelace-like thread
//! (`ω̃₁² = 601 s⁻²`, `γ = 2/s`) at 1 ms adds 0.6/s and costs 9 µs per step instead of 36 µs;
//! at 1/60 s (10/s) it keeps the projected Hessian (a thread of 1e4 N/m springs at 1/60 s
//! with the bound, 1.1e3/s against 5/s, was still 6 % of its weight out of balance after 8 s).

use crate::math::band::BandCholesky;
use crate::math::block_band::BlockBand;
use crate::solver::{LinearSolver, Rows, Solution, SolverKind};
use crate::term::{FreeVarId, FreeVars};
use faer::dyn_stack::MemBuffer;

use super::explicit::BodyState;
use crate::body::{BodySet, Scratch};

mod assemble;
mod band;
pub mod geometric;
mod newton;
mod saddle;
mod schur;
mod sparse;
#[cfg(test)]
mod tests;
pub use assemble::forces;
use assemble::BoundKey;
pub use newton::Newton;
pub use saddle::solve;
pub use sparse::SparseWs;

/// How `H⁻¹` is applied to one body.
enum Factor {
    /// Not factored (yet, or it failed).
    None,
    /// `H` couples the axes (a material's Hessian): its Cholesky factor in a `3 × 3` block
    /// band, refactored every step.
    Coupled(BlockBand),
    /// `H = ((1 + hγ) M + h² (α K1 + β K2)) ⊗ I₃` (a curve without material): the `n × n`
    /// band, factored once per `(h, γ, α, β)`.
    /// With springs, `K` includes their constant separable bound (module docs).
    Separable { key: [f64; 4], kinks: Vec<f64>, llt: BandCholesky },
    /// A surface: `H = (1 + hγ) M ⊗ I₃`, solved with the mass matrix's Kronecker factors.
    Surface(f64),
}

impl Factor {
    fn coupled(&self) -> bool {
        matches!(self, Factor::Coupled(_))
    }
}

/// Position of entry `(point i, axis a, column col)` in a body's buffer of `k` columns: row
/// `3i + a` of a `3n × k` matrix (coupled), or columns `3 col + a` of row `i` of `n × 3k`.
#[inline]
fn at(coupled: bool, k: usize, i: usize, a: usize, col: usize) -> usize {
    if coupled {
        (3 * i + a) * k + col
    } else {
        i * 3 * k + 3 * col + a
    }
}

/// Reused buffers of the implicit step.
#[derive(Default)]
pub struct ImplicitWs {
    /// The Newton iterations' state (fully implicit option).
    pub newton: Newton,
    /// Linearise the springs with their projected Hessian, never their separable bound (set
    /// for Newton iterations, which need the exact Jacobian).
    pub exact_springs: bool,
    factors: Vec<Factor>,
    /// Per body: `H` assembled by [`forces`] (coupled bodies), factored in place by [`solve`].
    hbands: Vec<Option<BlockBand>>,
    /// Per body, row-major `3n × k`: column 0 `M v + h f`, then one column per row touching it.
    cols: Vec<Vec<f64>>,
    width: Vec<usize>,
    /// Per body: the column of each row of (*) in `cols` (`usize::MAX`: the row does not touch it).
    col_of: Vec<Vec<usize>>,
    /// Per body: the row of (*) of each column (`usize::MAX` for column 0).
    row_of: Vec<Vec<usize>>,
    count: Vec<usize>,
    /// Per body: the first non-zero unknown of each column, increasing.
    starts: Vec<Vec<usize>>,
    perm: Vec<usize>,
    tmp_rows: Vec<(usize, usize)>,
    /// Per body: whether `H` couples the axes (set by [`forces`]).
    coupled: Vec<bool>,
    /// Per body: whether its springs take the separable bound ([`spring_bound_ok`]).
    bound_ok: Vec<Option<BoundKey>>,
    gram: Vec<f64>,
    y: Vec<f64>,
    lam: Vec<f64>,
    mv: Vec<[f64; 3]>,
    /// Per term: its column in its body's buffer ([`solve_terms`]).
    term_col: Vec<usize>,
    scratch: Scratch,
    s: Vec<f64>,
    rhs: Vec<f64>,
    mem: Option<MemBuffer>,
    /// The sparse `LDLᵀ` path of the saddle-point solve (`sparse.rs`).
    sparse: sparse::SparseWs,
    /// The condensed profile path (`band.rs`): its structure and buffers, per body `H⁻¹` inside
    /// the band of `H` (with the factor's key and kinks), the rows' `diag(C H⁻¹ Cᵀ)`, one
    /// column for a far pair of terms, the right-hand side `M v + h f` and the key of `H`.
    band: crate::solver::band::BandWs,
    band_inv: Vec<Option<band::Inverse>>,
    band_diag: Vec<f64>,
    band_col: Vec<f64>,
    band_rhs: Vec<Vec<[f64; 3]>>,
    band_key: Vec<usize>,
    /// The world's `linear_solver`: `Kkt` takes the sparse path, `Band` the condensed profile
    /// path (`band.rs`) when every `H` is separable, `Auto` chooses between them and the Schur
    /// complement by the cost models [`prefer_sparse`] and [`crate::solver::prefer_band`] (the
    /// latter for worlds of curves), `Schur` keeps the dense Schur complement (set before each
    /// solve by the pipeline).
    pub linear: LinearSolver,
}

/// Whether [`LinearSolver::Auto`] takes the sparse path (`sparse.rs`) of the saddle solve
/// over the dense Schur complement, by the explicit step's cost model
/// ([`crate::solver::prefer_schur`]: `8 ns · T n + 28 ps · c³` against `0.7 µs · (3n + c)`,
/// `T` terms, `n` control points, `c` rows; bench/RESULTS.md, implicit saddle section).
pub fn prefer_sparse(terms: usize, points: usize, rows: usize) -> bool {
    !crate::solver::prefer_schur(terms, points, rows)
}

/// Replace the explicit step's right-hand side `E` (eq. 10) by the implicit step's `e`
/// (module docs), before the transform: `−β g/h − Ls σ̇` (`epsilon`) or `−β g/h` (`exact`).
/// The rows' acceleration scales become velocity scales (`× h`) for the conflict test.
pub fn prepare(rows: &mut Rows, free: &FreeVars, solver: SolverKind, h: f64, beta: f64) {
    for g in &mut rows.groups {
        let nf = g.free.len();
        for r in 0..g.raw {
            let mut e = -beta * g.g_raw[r] / h;
            if solver == SolverKind::Epsilon {
                for (j, f) in g.free.iter().enumerate() {
                    e -= g.ls[r * nf + j] * free.get(f.0).expect("live free variable").velocity;
                }
            }
            g.e_raw[r] = e;
            g.accel_raw[r] *= h;
        }
    }
}

/// The new state into `spare` and `free_out` from `v⁺` (`sol.acc`) and the recovered
/// `σ̇⁺` (`sol.sigma_acc`: an increment `ε⁻¹ Lsᵀ Λ` for `epsilon`, the rate itself for `exact`):
/// `q⁺ = q + h v⁺`, `σ⁺ = σ + h σ̇⁺`. False if any of it is not finite.
pub fn advance(
    bodies: &BodySet,
    free: &FreeVars,
    sol: &Solution,
    solver: SolverKind,
    h: f64,
    spare: &mut Vec<BodyState>,
    free_out: &mut Vec<(FreeVarId, f64, f64)>,
) -> bool {
    spare.resize_with(bodies.len(), Default::default);
    let mut finite = true;
    for ((b, vel), (q, qd)) in bodies.as_slice().iter().zip(&sol.acc).zip(spare.iter_mut()) {
        qd.clear();
        q.clear();
        for (x, v) in b.q().iter().zip(vel) {
            let xn = [x[0] + h * v[0], x[1] + h * v[1], x[2] + h * v[2]];
            finite &= v.iter().chain(&xn).all(|a| a.is_finite());
            qd.push(*v);
            q.push(xn);
        }
    }
    free_out.clear();
    for &(id, val) in &sol.sigma_acc {
        let f = free.get(id.0).expect("live free variable");
        let v = match solver {
            SolverKind::Epsilon => f.velocity + val,
            // A held parameter (no Ls column) keeps its prescribed rate.
            SolverKind::Exact if f.held => f.velocity,
            SolverKind::Exact => val,
        };
        let x = f.value + h * v;
        finite &= v.is_finite() && x.is_finite();
        free_out.push((id, x, v));
    }
    finite
}
