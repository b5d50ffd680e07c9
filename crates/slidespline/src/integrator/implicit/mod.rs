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
//! springs (projected: a compressed spring's negative transverse term is clamped,
//! `force::springs`) and probes (exact, `force::probe`). Left explicit inside the implicit
//! step: cloth springs, probes on surfaces, and the "wrapped − chord" correction of springs
//! that straddle a kink ring (issue 15: those springs keep their chord Hessian).

use crate::arena::Arena;
use crate::body::{Body, BodySet, Scratch};
use crate::force::probe::Probe;
use crate::math::band::{Band, BandCholesky};
use crate::math::block_band::BlockBand;
use crate::solver::{Rows, Solution, SolverKind};
use crate::term::{FreeVarId, FreeVars};
use faer::dyn_stack::MemBuffer;

use super::explicit::BodyState;
use schur::{add_regularised_d, factor_and_solve, solve_terms};

pub mod geometric;
mod newton;
mod schur;
pub use newton::Newton;

/// How `H⁻¹` is applied to one body.
enum Factor {
    /// Not factored (yet, or it failed).
    None,
    /// `H` couples the axes (a material's Hessian): its Cholesky factor in a `3 × 3` block
    /// band, refactored every step.
    Coupled(BlockBand),
    /// `H = ((1 + hγ) M + h² (α K1 + β K2)) ⊗ I₃` (a curve without material): the `n × n`
    /// band, factored once per `(h, γ, α, β)`.
    Separable { key: [f64; 4], llt: BandCholesky },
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
}

/// Stage 1 of the implicit step: `B` of every body and probe as [`crate::force::accumulate`]
/// and, in the same pass, `H = (1 + hγ) M ⊗ I₃ + h² K` of every coupled body (its lower
/// triangle; factored by [`solve`]). A curve is coupled when a material, springs or an enabled
/// probe act on it: a probe `½ k |P(s) − target|²` adds `h² k w wᵀ ⊗ I₃` (`w_i = b_i(s)`, its
/// exact, constant Hessian). Probes on surfaces stay explicit.
pub fn forces(
    bodies: &BodySet,
    probes: &Arena<Probe>,
    free: &FreeVars,
    gravity: [f64; 3],
    h: f64,
    forces: &mut Vec<Vec<[f64; 3]>>,
    ws: &mut ImplicitWs,
) {
    let nb = bodies.len();
    forces.resize_with(nb, Vec::new);
    ws.hbands.resize_with(nb, || None);
    ws.factors.resize_with(nb, || Factor::None);
    ws.coupled.clear();
    ws.coupled.extend(bodies.as_slice().iter().map(|b| matches!(b, Body::Curve(c) if c.couples_axes())));
    for p in probes.values() {
        if p.enabled && p.stiffness > 0.0 && matches!(bodies[p.body], Body::Curve(_)) {
            ws.coupled[p.body.index()] = true;
        }
    }
    for (b, (body, f)) in bodies.as_slice().iter().zip(forces.iter_mut()).enumerate() {
        f.resize(body.len(), [0.0; 3]);
        // Take back the storage of last step's factor.
        if ws.factors[b].coupled() {
            if let Factor::Coupled(band) = std::mem::replace(&mut ws.factors[b], Factor::None) {
                ws.hbands[b] = Some(band);
            }
        }
        if ws.coupled[b] {
            let band = ws.hbands[b].get_or_insert_with(BlockBand::default);
            body.forces_and_implicit_matrix(gravity, f, &mut ws.scratch, h, band);
        } else {
            body.forces(gravity, f, &mut ws.scratch);
        }
    }
    for p in probes.values() {
        p.add_force(bodies, free, forces);
        let b = p.body.index();
        if let (true, Some(band)) = (ws.coupled[b], ws.hbands[b].as_mut()) {
            p.add_hessian(bodies, free, h * h, band);
        }
    }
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

/// Solve the saddle-point system for `v⁺` (into `sol.acc`, as velocities) and `Λ` (into
/// `sol.lambda`). A matrix that is not positive definite leaves NaN (the step is then refused).
///
/// A coupled body (`H = L Lᵀ` in a block band) needs only the forward substitution of its
/// columns `[M v + h f, C_bᵀ]`: with `Y = L⁻¹ C_bᵀ` and `y₀ = L⁻¹ (M v + h f)`, its share of
/// `S = C H⁻¹ Cᵀ` is `Yᵀ Y` and of `C H⁻¹ (M v + h f)` is `Yᵀ y₀`; then one backward
/// substitution gives `v⁺ = L⁻ᵀ (y₀ + Y Λ)`.
pub fn solve(
    bodies: &BodySet,
    forces: &[Vec<[f64; 3]>],
    rows: &mut Rows,
    h: f64,
    sol: &mut Solution,
    ws: &mut ImplicitWs,
) {
    let bodies = bodies.as_slice();
    let nb = bodies.len();
    let c = rows.nrows;
    ws.cols.resize_with(nb, Vec::new);
    ws.col_of.resize_with(nb, Vec::new);
    ws.row_of.resize_with(nb, Vec::new);
    ws.hbands.resize_with(nb, || None);
    ws.width.clear();
    // 1. Which rows touch which body: one column each.
    for (co, ro) in ws.col_of.iter_mut().zip(ws.row_of.iter_mut()) {
        co.clear();
        co.resize(c, usize::MAX);
        ro.clear();
        ro.push(usize::MAX);
    }
    ws.count.clear();
    ws.count.resize(nb, 1);
    for g in &rows.groups {
        for &t in &g.terms {
            let b = rows.terms[t].body.index();
            for r in 0..g.nrows {
                if ws.col_of[b][g.row0 + r] == usize::MAX {
                    ws.col_of[b][g.row0 + r] = ws.count[b];
                    ws.row_of[b].push(g.row0 + r);
                    ws.count[b] += 1;
                }
            }
        }
    }
    // Columns in order of their first non-zero unknown (`3 ×` the first control point their
    // terms touch): a coupled body's forward substitution and `Yᵀ Y` then skip the zero
    // leading rows of each column (the active columns at unknown `i` are a prefix).
    ws.starts.resize_with(nb, Vec::new);
    for (b, st) in ws.starts.iter_mut().enumerate() {
        st.clear();
        st.resize(ws.count[b], usize::MAX);
        st[0] = 0;
    }
    for g in &rows.groups {
        for &t in &g.terms {
            let td = &rows.terms[t];
            let b = td.body.index();
            let lo = 3 * td.idx[..td.len].iter().copied().min().unwrap_or(0);
            for r in 0..g.nrows {
                let col = ws.col_of[b][g.row0 + r];
                ws.starts[b][col] = ws.starts[b][col].min(lo);
            }
        }
    }
    for b in 0..nb {
        let (st, ro, co) = (&mut ws.starts[b], &mut ws.row_of[b], &mut ws.col_of[b]);
        ws.perm.clear();
        ws.perm.extend(0..st.len());
        ws.perm[1..].sort_by_key(|&j| st[j]);
        ws.tmp_rows.clear();
        ws.tmp_rows.extend(ws.perm.iter().map(|&j| (ro[j], st[j])));
        for (new, &(row, start)) in ws.tmp_rows.iter().enumerate() {
            ro[new] = row;
            st[new] = start;
            if row != usize::MAX {
                co[row] = new;
            }
        }
    }
    sol.acc.resize_with(nb, Vec::new);
    ws.factors.resize_with(nb, || Factor::None);
    // 2. H and its Cholesky factor, per body.
    for (b, body) in bodies.iter().enumerate() {
        let f = &mut ws.factors[b];
        match body {
            Body::Curve(cv) if !ws.coupled.get(b).copied().unwrap_or(false) => {
                let p = cv.params;
                let key = [h, p.damping, p.stretch, p.bend];
                if !matches!(f, Factor::Separable { key: k0, .. } if *k0 == key) {
                    let hb = Band::combine(1.0 + h * p.damping, &cv.mass, h * h, &cv.stiffness);
                    *f = BandCholesky::new(&hb).map_or(Factor::None, |llt| Factor::Separable { key, llt });
                }
            }
            // Factored by an earlier solve of this step (contact's active set solves again with
            // more rows; `H` is the same): `forces` takes the storage back at the next step.
            Body::Curve(_) if ws.hbands[b].is_none() && f.coupled() => {}
            Body::Curve(_) => {
                *f = match ws.hbands[b].take() {
                    Some(mut band) if band.n() == 3 * body.len() => {
                        if band.factor() {
                            Factor::Coupled(band)
                        } else {
                            ws.hbands[b] = Some(band);
                            Factor::None
                        }
                    }
                    // Not assembled by `forces` (the world's integrator changed mid-step).
                    other => {
                        ws.hbands[b] = other;
                        Factor::None
                    }
                };
            }
            Body::Surface(sf) if sf.params.stretch > 0.0 || sf.params.bend > 0.0 => {
                // K constant (membrane, thin plate): H factored once per (h, γ, α, β).
                let p = sf.params;
                let key = [h, p.damping, p.stretch, p.bend];
                if !matches!(f, Factor::Separable { key: k0, .. } if *k0 == key) {
                    let hb = sf.implicit_band(h);
                    *f = BandCholesky::new(&hb).map_or(Factor::None, |llt| Factor::Separable { key, llt });
                }
            }
            Body::Surface(sf) => *f = Factor::Surface(1.0 + h * sf.params.damping),
        }
    }
    let ok = !ws.factors.iter().any(|f| matches!(f, Factor::None));
    if ok && !ws.factors.iter().any(Factor::coupled) {
        solve_terms(bodies, forces, rows, h, sol, ws);
        return;
    }
    for (b, body) in bodies.iter().enumerate() {
        let (n, k) = (body.len(), ws.count[b]);
        ws.width.push(k);
        let f = &ws.factors[b];
        if matches!(f, Factor::None) {
            continue;
        }
        let cp = f.coupled();
        // 3. Columns: M v + h f, then Cᵀ restricted to the body.
        ws.mv.resize(n, [0.0; 3]);
        body.mass_mul3(body.qd(), &mut ws.mv, &mut ws.scratch);
        let buf = &mut ws.cols[b];
        buf.clear();
        buf.resize(3 * n * k, 0.0);
        for i in 0..n {
            for a in 0..3 {
                buf[at(cp, k, i, a, 0)] = ws.mv[i][a] + h * forces[b][i][a];
            }
        }
        for g in &rows.groups {
            let w3 = 3 * g.terms.len();
            for (kt, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                if td.body.index() != b {
                    continue;
                }
                for r in 0..g.nrows {
                    let col = ws.col_of[b][g.row0 + r];
                    for i in 0..td.len {
                        for a in 0..3 {
                            buf[at(cp, k, td.idx[i], a, col)] += g.c[r * w3 + 3 * kt + a] * td.w[i];
                        }
                    }
                }
            }
        }
        match f {
            Factor::Coupled(llt) => llt.forward_rows_from(buf, k, &ws.starts[b]),
            Factor::Separable { llt, .. } => llt.solve_rows_in_place(buf, 3 * k),
            Factor::Surface(cm) => {
                body.mass_solve_rows(buf, 3 * k);
                let inv = 1.0 / *cm;
                buf.iter_mut().for_each(|x| *x *= inv);
            }
            Factor::None => unreachable!("checked above"),
        }
    }
    sol.lambda.clear();
    sol.lambda.resize(c, 0.0);
    if !ok {
        for (b, body) in bodies.iter().enumerate() {
            sol.acc[b].clear();
            sol.acc[b].resize(body.len(), [f64::NAN; 3]);
        }
        return;
    }
    // 4. S = C H⁻¹ Cᵀ + D and e − C H⁻¹ (M v + h f): term by term on the separable bodies,
    //    Yᵀ Y on the coupled ones.
    if c > 0 {
        ws.s.clear();
        ws.s.resize(c * c, 0.0);
        ws.rhs.clear();
        ws.rhs.resize(c, 0.0);
        for g in &rows.groups {
            let w3 = 3 * g.terms.len();
            for r in 0..g.nrows {
                let row = g.row0 + r;
                ws.rhs[row] += g.e[r];
                for (kt, &t) in g.terms.iter().enumerate() {
                    let td = &rows.terms[t];
                    let b = td.body.index();
                    if ws.factors[b].coupled() {
                        continue;
                    }
                    let (k, buf, cof) = (ws.width[b], &ws.cols[b], &ws.col_of[b]);
                    let coef = &g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3];
                    // Row r of C on this term, applied to every column of the body.
                    for i in 0..td.len {
                        for (a, ca) in coef.iter().enumerate() {
                            let cw = ca * td.w[i];
                            if cw == 0.0 {
                                continue;
                            }
                            ws.rhs[row] -= cw * buf[at(false, k, td.idx[i], a, 0)];
                            for (r2, &col) in cof.iter().enumerate() {
                                if col != usize::MAX {
                                    ws.s[r2 * c + row] += cw * buf[at(false, k, td.idx[i], a, col)];
                                }
                            }
                        }
                    }
                }
            }
        }
        for b in 0..nb {
            if !ws.factors[b].coupled() || ws.count[b] == 1 {
                continue;
            }
            let k = ws.count[b];
            ws.gram.clear();
            ws.gram.resize(k * k, 0.0);
            let st = &ws.starts[b];
            let mut m = 0;
            for (i, yr) in ws.cols[b].chunks_exact(k).enumerate() {
                while m < k && st[m] <= i {
                    m += 1;
                }
                for c1 in 0..m {
                    let v = yr[c1];
                    for (gv, y2) in ws.gram[c1 * k + c1..c1 * k + m].iter_mut().zip(&yr[c1..m]) {
                        *gv += v * y2;
                    }
                }
            }
            let ro = &ws.row_of[b];
            for c1 in 1..k {
                ws.rhs[ro[c1]] -= ws.gram[c1];
                for c2 in c1..k {
                    let v = ws.gram[c1 * k + c2];
                    ws.s[ro[c1] * c + ro[c2]] += v;
                    if c2 != c1 {
                        ws.s[ro[c2] * c + ro[c1]] += v;
                    }
                }
            }
        }
        add_regularised_d(rows, c, &mut ws.s);
        factor_and_solve(c, ws);
        sol.lambda.copy_from_slice(&ws.rhs);
    }
    // 6. v⁺ = H⁻¹ (M v + h f) + Σ_r (H⁻¹ C_rᵀ) Λ_r (coupled: L⁻ᵀ (y₀ + Σ_r Y_r Λ_r)).
    for (b, body) in bodies.iter().enumerate() {
        let (k, buf, cof) = (ws.width[b], &ws.cols[b], &ws.col_of[b]);
        let out = &mut sol.acc[b];
        out.clear();
        if let Factor::Coupled(llt) = &ws.factors[b] {
            ws.lam.clear();
            ws.lam.extend(ws.row_of[b][1..].iter().map(|&r| sol.lambda[r]));
            let lam = &ws.lam;
            ws.y.clear();
            ws.y.extend(buf.chunks_exact(k).map(|yr| yr[0] + yr[1..].iter().zip(lam).map(|(a, l)| a * l).sum::<f64>()));
            llt.backward(&mut ws.y);
            out.extend(ws.y.chunks_exact(3).map(|v| [v[0], v[1], v[2]]));
            continue;
        }
        for i in 0..body.len() {
            let mut v = [0.0; 3];
            for (a, va) in v.iter_mut().enumerate() {
                *va = buf[at(false, k, i, a, 0)];
                for (r, &col) in cof.iter().enumerate() {
                    if col != usize::MAX {
                        *va += buf[at(false, k, i, a, col)] * sol.lambda[r];
                    }
                }
            }
            out.push(v);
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
            SolverKind::Exact => val,
        };
        let x = f.value + h * v;
        finite &= v.is_finite() && x.is_finite();
        free_out.push((id, x, v));
    }
    finite
}
