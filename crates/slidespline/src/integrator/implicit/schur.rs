//! The Schur-complement solve of the implicit step's saddle-point system (see the parent
//! module): `H⁻¹` applied per body (one column per term when `H` is the same on x, y and z),
//! the dense `S = C H⁻¹ Cᵀ + D` with its regularisation rescaled to the implicit rows, and its
//! Cholesky.

use super::{Factor, ImplicitWs};
use crate::body::Body;
use crate::solver::{Rows, Solution, DELTA_REL};

/// Apply `H⁻¹` in place to a body's `n × k` row-major buffer (separable or surface factor).
fn solve_separable(f: &Factor, body: &Body, buf: &mut [f64], k: usize) {
    match f {
        Factor::Separable { llt, .. } => llt.solve_rows_in_place(buf, k),
        Factor::Surface(cm) => {
            body.mass_solve_rows(buf, k);
            let inv = 1.0 / *cm;
            buf.iter_mut().for_each(|x| *x *= inv);
        }
        Factor::Coupled(_) | Factor::None => unreachable!("separable bodies only"),
    }
}

/// [`solve`] when every `H` is the same on x, y and z (no material curve): as the explicit
/// Schur path (`solver/schur.rs`), one column per *term* (`H⁻¹ w_t`, shared by the term's x, y
/// and z rows) instead of one per row, three times fewer solves.
pub(super) fn solve_terms(
    bodies: &[Body],
    forces: &[Vec<[f64; 3]>],
    rows: &mut Rows,
    h: f64,
    sol: &mut Solution,
    ws: &mut ImplicitWs,
) {
    let nb = bodies.len();
    let c = rows.nrows;
    // Columns per body: 3 for M v + h f, then one per term on the body.
    let mut count = vec![3usize; nb];
    ws.term_col.clear();
    for t in &rows.terms {
        ws.term_col.push(count[t.body.index()]);
        count[t.body.index()] += 1;
    }
    ws.width.clear();
    ws.width.extend_from_slice(&count);
    for (b, body) in bodies.iter().enumerate() {
        let (n, k) = (body.len(), count[b]);
        ws.mv.resize(n, [0.0; 3]);
        body.mass_mul3(body.qd(), &mut ws.mv, &mut ws.scratch);
        let buf = &mut ws.cols[b];
        buf.clear();
        buf.resize(n * k, 0.0);
        for i in 0..n {
            for a in 0..3 {
                buf[i * k + a] = ws.mv[i][a] + h * forces[b][i][a];
            }
        }
        for (t, td) in rows.terms.iter().enumerate() {
            if td.body.index() == b {
                for i in 0..td.len {
                    buf[td.idx[i] * k + ws.term_col[t]] = td.w[i];
                }
            }
        }
        solve_separable(&ws.factors[b], body, buf, k);
    }
    // x0 = H⁻¹ (M v + h f).
    for (b, body) in bodies.iter().enumerate() {
        let k = count[b];
        sol.acc[b].clear();
        sol.acc[b].extend(ws.cols[b].chunks_exact(k).take(body.len()).map(|r| [r[0], r[1], r[2]]));
    }
    sol.lambda.clear();
    sol.lambda.resize(c, 0.0);
    if c == 0 {
        return;
    }
    // S = C (G ⊗ I₃) Cᵀ with G_tu = w_tᵀ H⁻¹ w_u (same body only); rhs = e − C x0.
    let gram = |t: usize, u: usize| -> f64 {
        let (tt, tu) = (&rows.terms[t], &rows.terms[u]);
        if tt.body != tu.body {
            return 0.0;
        }
        let (k, col) = (count[tt.body.index()], ws.term_col[u]);
        let buf = &ws.cols[tt.body.index()];
        (0..tt.len).map(|i| tt.w[i] * buf[tt.idx[i] * k + col]).sum()
    };
    crate::solver::schur::constraint_block(rows, c, gram, &mut ws.s);
    ws.rhs.clear();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            ws.rhs.push(g.e[r] - crate::solver::apply_row(&g.c[r * w3..(r + 1) * w3], &g.terms, &rows.terms, &sol.acc));
        }
    }
    add_regularised_d(rows, c, &mut ws.s);
    factor_and_solve(c, ws);
    sol.lambda.copy_from_slice(&ws.rhs);
    // v⁺ = x0 + Σ_t (H⁻¹ w_t) ⊗ f_t, f_t = Σ_r C[r, t] Λ_r.
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for (kt, &t) in g.terms.iter().enumerate() {
            let td = &rows.terms[t];
            let mut f = [0.0; 3];
            for r in 0..g.nrows {
                let l = sol.lambda[g.row0 + r];
                for (a, fa) in f.iter_mut().enumerate() {
                    *fa += g.c[r * w3 + 3 * kt + a] * l;
                }
            }
            let (k, col) = (count[td.body.index()], ws.term_col[t]);
            for (v, row) in sol.acc[td.body.index()].iter_mut().zip(ws.cols[td.body.index()].chunks_exact(k)) {
                let u = row[col];
                v[0] += u * f[0];
                v[1] += u * f[1];
                v[2] += u * f[2];
            }
        }
    }
}

/// Add each group's `D` to `S`, with the regularisation `δ` rescaled to the implicit system:
/// the rows' scale is `diag(C H⁻¹ Cᵀ)`, far below the explicit `s̄ = diag(L M⁻¹ Lᵀ)` when
/// `h² K` dominates `M` (a stiff thread at a large step); the explicit `δ = 1e-8 s̄` would then
/// let a clamp held against a large load drift by `h δ Λ` (1e-6 m on a cantilever).
pub(super) fn add_regularised_d(rows: &mut Rows, c: usize, s: &mut [f64]) {
    regularise_rows(rows, |r| s[r * c + r]);
    for g in rows.groups.iter() {
        let nr = g.nrows;
        for r in 0..nr {
            for r2 in 0..nr {
                s[(g.row0 + r2) * c + g.row0 + r] += g.d[r * nr + r2];
            }
        }
    }
}

/// Set each group's `δ = DELTA_REL · s̄` into its `D`, `s̄` the mean of `diag(C H⁻¹ Cᵀ)` over
/// the group's rows (`diag(row)`): shared by the dense path ([`add_regularised_d`]) and the
/// sparse one (`sparse.rs`), so that both regularise the same system.
pub(super) fn regularise_rows(rows: &mut Rows, diag: impl Fn(usize) -> f64) {
    for g in rows.groups.iter_mut() {
        let nr = g.nrows;
        if nr == 0 {
            continue;
        }
        let s_bar = (0..nr).map(|r| diag(g.row0 + r)).sum::<f64>() / nr as f64;
        let delta = DELTA_REL * s_bar.max(f64::MIN_POSITIVE);
        for r in 0..nr {
            g.d[r * nr + r] += delta - g.delta[r];
            g.delta[r] = delta;
        }
    }
}

/// Dense Cholesky of `ws.s` (`c × c`, column-major) and the solve of `ws.rhs` in place (NaN if
/// `S` is not positive definite).
pub(super) fn factor_and_solve(c: usize, ws: &mut ImplicitWs) {
    if !crate::math::dense::spd_solve_in_place(&mut ws.s, &mut ws.rhs, c, &mut ws.mem) {
        ws.rhs.iter_mut().for_each(|x| *x = f64::NAN);
    }
}
