//! The saddle-point solve of the implicit step (parent module): one column per row touching a
//! body, `H⁻¹` applied per body (block-band forward substitution for a coupled body), the dense
//! `S = C H⁻¹ Cᵀ + D`, and the back-substitution for `v⁺`.

use super::schur::{add_regularised_d, factor_and_solve, solve_terms};
use super::{at, Factor, ImplicitWs};
use crate::body::{Body, BodySet};
use crate::math::band::BandCholesky;
use crate::solver::{LinearSolver, Rows, Solution};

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
    // The sparse path (`sparse.rs`) for many rows, or when asked for.
    let points: usize = bodies.iter().map(Body::len).sum();
    let use_sparse = match ws.linear {
        LinearSolver::Kkt => true,
        LinearSolver::Auto => super::prefer_sparse(rows.terms.len(), points, c),
        LinearSolver::Schur | LinearSolver::Band => false,
    };
    ws.sparse.coupled_h.resize_with(nb, Vec::new);
    // 2. H and its Cholesky factor, per body.
    for (b, body) in bodies.iter().enumerate() {
        let f = &mut ws.factors[b];
        let coupled = ws.coupled.get(b).copied().unwrap_or(false);
        match body {
            // Factored by an earlier solve of this step (contact's active set solves again with
            // more rows; `H` is the same): `forces` takes the storage back at the next step.
            _ if coupled && ws.hbands[b].is_none() && f.coupled() => {}
            _ if coupled => {
                *f = match ws.hbands[b].take() {
                    Some(mut band) if band.n() == 3 * body.len() => {
                        // Its values, for the sparse path (also on a later solve of this step;
                        // none when this solve takes the dense path: a later one then stays
                        // dense too, below).
                        if use_sparse {
                            super::sparse::coupled_triplets(&band, &mut ws.sparse.coupled_h[b]);
                        } else {
                            ws.sparse.coupled_h[b].clear();
                        }
                        if band.factor() {
                            // Its selected inverse (`sparse.rs`) is of the old factor.
                            ws.sparse.zinv_ok.iter_mut().for_each(|z| *z = false);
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
            Body::Curve(cv) => {
                // Refactored when (h, γ, α, β) or the basis change (kinks move the knots: M, K
                // and the springs' weights change with them).
                let p = cv.params;
                let key = [h, p.damping, p.stretch, p.bend];
                let same =
                    matches!(f, Factor::Separable { key: k0, kinks, .. } if *k0 == key && kinks[..] == *cv.kinks());
                if !same {
                    let hb = cv.implicit_separable_band(h);
                    *f = BandCholesky::new(&hb).map_or(Factor::None, |llt| Factor::Separable {
                        key,
                        kinks: cv.kinks().to_vec(),
                        llt,
                    });
                }
            }
            Body::Surface(sf) if sf.params.stretch > 0.0 || sf.params.bend > 0.0 => {
                // K constant (membrane, thin plate): H factored once per (h, γ, α, β).
                let p = sf.params;
                let key = [h, p.damping, p.stretch, p.bend];
                if !matches!(f, Factor::Separable { key: k0, .. } if *k0 == key) {
                    let hb = sf.implicit_band(h);
                    *f = BandCholesky::new(&hb).map_or(Factor::None, |llt| Factor::Separable {
                        key,
                        kinks: Vec::new(),
                        llt,
                    });
                }
            }
            Body::Surface(sf) => *f = Factor::Surface(1.0 + h * sf.params.damping),
        }
    }
    let ok = !ws.factors.iter().any(|f| matches!(f, Factor::None));
    // The condensed profile path (`band.rs`) when every H is separable: asked for, or chosen for
    // a world of curves by the explicit path's cost model (`O(n + c)` against one banded solve
    // per term).
    let use_band = match ws.linear {
        LinearSolver::Band => true,
        LinearSolver::Auto => {
            let terms = rows.terms.len();
            bodies.iter().all(|b| matches!(b, Body::Curve(_)))
                && crate::solver::prefer_band(terms, points, c, 0)
                && crate::solver::prefer_band(terms, points, c, crate::solver::band::far_rows_count(bodies, rows))
        }
        LinearSolver::Schur | LinearSolver::Kkt => false,
    };
    if ok && use_band && super::band::usable(bodies, &ws.factors) {
        super::band::solve(bodies, forces, rows, h, sol, ws);
        return;
    }
    if ok && use_sparse {
        // Coupled bodies factored by an earlier solve of this step without their values kept
        // (the world's linear_solver changed mid-step) stay on the dense path.
        let have_h = ws
            .factors
            .iter()
            .zip(&ws.sparse.coupled_h)
            .zip(bodies)
            .all(|((f, t), body)| !f.coupled() || !t.is_empty() || body.is_empty());
        if have_h {
            super::sparse::solve(bodies, forces, rows, h, sol, ws);
            return;
        }
    }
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
            gram(&ws.cols[b], k, &ws.starts[b], &mut ws.gram);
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

/// The upper triangle of `G = Yᵀ Y` (`k × k`, row-major, `G[c1][c2]` for `c1 ≤ c2`) of the
/// row-major `Y` (`k` columns, column `c` zero above row `starts[c]`, `starts` increasing).
/// Up to 8 columns every product of a row is accumulated (a fixed width vectorises; the zero
/// entries add exact zeros, so the sums are the same to the bit as skipping them), beyond
/// that only the active prefix of each row.
fn gram(y: &[f64], k: usize, starts: &[usize], g: &mut Vec<f64>) {
    g.clear();
    g.resize(k * k, 0.0);
    fn fixed<const K: usize>(y: &[f64], g: &mut [f64]) {
        let mut acc = [[0.0; K]; K];
        for yr in y.chunks_exact(K) {
            for c1 in 0..K {
                let v = yr[c1];
                for c2 in 0..K {
                    acc[c1][c2] += v * yr[c2];
                }
            }
        }
        for (row, a) in g.chunks_exact_mut(K).zip(&acc) {
            row.copy_from_slice(a);
        }
    }
    match k {
        1 => fixed::<1>(y, g),
        2 => fixed::<2>(y, g),
        3 => fixed::<3>(y, g),
        4 => fixed::<4>(y, g),
        5 => fixed::<5>(y, g),
        6 => fixed::<6>(y, g),
        7 => fixed::<7>(y, g),
        8 => fixed::<8>(y, g),
        _ => {
            let mut m = 0;
            for (i, yr) in y.chunks_exact(k).enumerate() {
                while m < k && starts[m] <= i {
                    m += 1;
                }
                for c1 in 0..m {
                    let v = yr[c1];
                    for (gv, y2) in g[c1 * k + c1..c1 * k + m].iter_mut().zip(&yr[c1..m]) {
                        *gv += v * y2;
                    }
                }
            }
        }
    }
}
