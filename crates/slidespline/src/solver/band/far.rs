//! Rows that are not local (parent module, "Rows that are not local"): a Schur complement on
//! top of the condensed profile.

use super::BandWs;
use crate::solver::Rows;

/// The far rows' Schur complement: columns `K_b⁻¹ [C_fᵀ; 0]`, `S = D_f + C_f P C_fᵀ`, its
/// Cholesky, `λ_f` into `ws.rhs`, and `x ← x + K_b⁻¹ [C_fᵀ; 0] λ_f`.
pub(super) fn far_rows(rows: &Rows, ws: &mut BandWs) {
    let st = &ws.st;
    let n = 3 * st.npts + rows.nrows;
    let cf: usize = st.far.iter().map(|&g| rows.groups[g].nrows).sum();
    // Each far row as a sparse list of (primal unknown, value).
    let mut entries: Vec<Vec<(usize, f64)>> = Vec::with_capacity(cf);
    for &gi in &st.far {
        let g = &rows.groups[gi];
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let mut e = Vec::new();
            for (kt, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                let o = st.offsets[td.body.index()];
                for i in 0..td.len {
                    for a in 0..3 {
                        e.push((3 * (o + td.idx[i]) + a, g.c[r * w3 + 3 * kt + a] * td.w[i]));
                    }
                }
            }
            entries.push(e);
        }
    }
    ws.cols.clear();
    ws.cols.resize(n * cf, 0.0);
    for (r, e) in entries.iter().enumerate() {
        for &(p, v) in e {
            ws.cols[p * cf + r] += v;
        }
    }
    st.solve(&mut ws.cols, cf, &mut ws.red);
    // S = D_f + C_f P C_fᵀ (column-major), rhs = E_f − C_f x_0.
    ws.s.clear();
    ws.s.resize(cf * cf, 0.0);
    ws.rhs.clear();
    for (r, e) in entries.iter().enumerate() {
        let mut v = 0.0;
        for &(p, c) in e {
            v += c * ws.x[p];
            for r2 in 0..cf {
                ws.s[r2 * cf + r] += c * ws.cols[p * cf + r2];
            }
        }
        ws.rhs.push(-v);
    }
    let mut row = 0;
    for &gi in &ws.st.far {
        let g = &rows.groups[gi];
        for r in 0..g.nrows {
            ws.rhs[row + r] += ws.e[g.row0 + r];
            for r2 in 0..g.nrows {
                ws.s[(row + r2) * cf + row + r] += g.d[r * g.nrows + r2];
            }
        }
        row += g.nrows;
    }
    // Symmetrise (round-off) and factor.
    for i in 0..cf {
        for j in 0..i {
            let m = 0.5 * (ws.s[j * cf + i] + ws.s[i * cf + j]);
            ws.s[j * cf + i] = m;
            ws.s[i * cf + j] = m;
        }
    }
    if !crate::math::dense::spd_solve_in_place(&mut ws.s, &mut ws.rhs, cf, &mut ws.mem) {
        ws.rhs.iter_mut().for_each(|x| *x = f64::NAN);
        ws.x.iter_mut().for_each(|x| *x = f64::NAN);
        return;
    }
    // x ← x + K_b⁻¹ [C_fᵀ; 0] λ_f (the primal part is P C_fᵀ λ_f; the local rows' part is the
    // change of their −λ).
    for k in 0..n {
        let col = &ws.cols[k * cf..(k + 1) * cf];
        ws.x[k] += col.iter().zip(&ws.rhs).map(|(a, b)| a * b).sum::<f64>();
    }
}
