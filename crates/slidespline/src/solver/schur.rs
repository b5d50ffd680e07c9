//! System (*) by its Schur complement: `(C M⁻¹ Cᵀ + D) λ = E − C A_t`,
//! `A = A_t + M⁻¹ Cᵀ λ`, `A_t = M⁻¹ B` (the paper's acceleration decomposition, §5).
//!
//! Every row of `C` is a combination of few *terms* `w ⊗ e_a` with the same
//! `M` on x, y and z, so `M⁻¹ Cᵀ` needs one banded solve per term (not per
//! row): `O(T n)` for the solves, `O(c²)` for the matrix, `O(c³)` for its
//! Cholesky factorisation — the right choice while `c` is small.

use super::{Rows, Solution};
use crate::body::Body;
use faer::dyn_stack::MemBuffer;

/// Reused buffers.
#[derive(Default)]
pub struct SchurWs {
    /// Per body: row-major `n_b × k_b`, `k_b = 3 + T_b`: `B` then the weight columns, solved in place.
    cols: Vec<Vec<f64>>,
    /// Per body: `k_b`.
    width: Vec<usize>,
    /// Per term: its column in its body's buffer.
    col_of: Vec<usize>,
    /// Per term: its group and its position in the group.
    owner: Vec<(usize, usize)>,
    /// `S`, column-major `c × c`, and the right-hand side.
    s: Vec<f64>,
    rhs: Vec<f64>,
    mem: Option<MemBuffer>,
}

/// Solve (*) for `A` (into `sol.acc`) and `λ` (into `sol.lambda`).
pub fn solve(curves: &[Body], forces: &[Vec<[f64; 3]>], rows: &Rows, sol: &mut Solution, ws: &mut SchurWs) {
    let nb = curves.len();
    // 1. Weight columns next to the forces, per body; one multi-column banded solve per body.
    ws.cols.resize_with(nb, Vec::new);
    let mut count = vec![3usize; nb];
    ws.col_of.clear();
    for t in &rows.terms {
        ws.col_of.push(count[t.body.index()]);
        count[t.body.index()] += 1;
    }
    // Rows padded to a multiple of 4 columns: the solve's inner loop is then whole SIMD lanes.
    count.iter_mut().for_each(|k| *k = k.div_ceil(4) * 4);
    for (b, curve) in curves.iter().enumerate() {
        let (n, k) = (curve.len(), count[b]);
        let buf = &mut ws.cols[b];
        buf.clear();
        buf.resize(n * k, 0.0);
        for (i, f) in forces[b].iter().enumerate() {
            buf[i * k..i * k + 3].copy_from_slice(f);
        }
        for (t, td) in rows.terms.iter().enumerate() {
            if td.body.index() == b {
                let col = ws.col_of[t];
                for i in 0..td.len {
                    buf[td.idx[i] * k + col] = td.w[i];
                }
            }
        }
        curve.mass_solve_rows(buf, k);
    }
    ws.width.clone_from(&count);
    // A_t = M⁻¹ B − γ q̇ (the damping force −γ M q̇ accelerates by exactly −γ q̇).
    sol.acc.resize_with(nb, Vec::new);
    for (b, curve) in curves.iter().enumerate() {
        let (k, g) = (count[b], curve.damping());
        sol.acc[b].clear();
        sol.acc[b].extend(
            ws.cols[b]
                .chunks_exact(k)
                .zip(curve.qd())
                .map(|(r, v)| [r[0] - g * v[0], r[1] - g * v[1], r[2] - g * v[2]]),
        );
    }
    let c = rows.nrows;
    sol.lambda.clear();
    sol.lambda.resize(c, 0.0);
    if c == 0 {
        return;
    }
    // 2. S = C (G ⊗ I₃) Cᵀ + D with G_tu = w_tᵀ M⁻¹ w_u (same body only).
    ws.owner.clear();
    ws.owner.resize(rows.terms.len(), (0, 0));
    for (g, group) in rows.groups.iter().enumerate() {
        for (k, &t) in group.terms.iter().enumerate() {
            ws.owner[t] = (g, k);
        }
    }
    let gram = |t: usize, u: usize| -> f64 {
        let (tt, tu) = (&rows.terms[t], &rows.terms[u]);
        if tt.body != tu.body {
            return 0.0;
        }
        let (k, col) = (ws.width[tt.body.index()], ws.col_of[u]);
        let buf = &ws.cols[tt.body.index()];
        (0..tt.len).map(|i| tt.w[i] * buf[tt.idx[i] * k + col]).sum()
    };
    constraint_block(rows, c, gram, &mut ws.s);
    for g in &rows.groups {
        for r in 0..g.nrows {
            for r2 in 0..g.nrows {
                ws.s[(g.row0 + r2) * c + g.row0 + r] += g.d[r * g.nrows + r2];
            }
        }
    }
    // 3. Right-hand side E − C A_t.
    ws.rhs.clear();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            ws.rhs.push(g.e[r] - super::apply_row(&g.c[r * w3..(r + 1) * w3], &g.terms, &rows.terms, &sol.acc));
        }
    }
    // 4. Dense Cholesky of S (symmetric positive definite: D ≥ δ I).
    if !crate::math::dense::spd_solve_in_place(&mut ws.s, &mut ws.rhs, c, &mut ws.mem) {
        sol.lambda.iter_mut().for_each(|l| *l = f64::NAN);
        return;
    }
    sol.lambda.copy_from_slice(&ws.rhs);
    // 5. A = A_t + Σ_t (M⁻¹ w_t) ⊗ f_t, with f_t = Σ_r C[r, t] λ_r.
    for (t, td) in rows.terms.iter().enumerate() {
        let (gi, k) = ws.owner[t];
        let g = &rows.groups[gi];
        let w3 = 3 * g.terms.len();
        let mut f = [0.0; 3];
        for r in 0..g.nrows {
            let l = sol.lambda[g.row0 + r];
            for (a, fa) in f.iter_mut().enumerate() {
                *fa += g.c[r * w3 + 3 * k + a] * l;
            }
        }
        let (k, col) = (ws.width[td.body.index()], ws.col_of[t]);
        for (acc, row) in sol.acc[td.body.index()].iter_mut().zip(ws.cols[td.body.index()].chunks_exact(k)) {
            let u = row[col];
            acc[0] += u * f[0];
            acc[1] += u * f[1];
            acc[2] += u * f[2];
        }
    }
}

/// `S = C (G ⊗ I₃) Cᵀ` (`c × c`, column-major, overwritten), `G_tu = gram(t, u)` the Gram entry
/// `w_tᵀ X⁻¹ w_u` of two terms (zero across bodies): the constraint block of the Schur
/// complement, shared by this solve (`X = M`) and the implicit step (`X = H`). Pairs of groups
/// are visited once and mirrored.
pub(crate) fn constraint_block(rows: &Rows, c: usize, gram: impl Fn(usize, usize) -> f64, s: &mut Vec<f64>) {
    s.clear();
    s.resize(c * c, 0.0);
    for (gi, g) in rows.groups.iter().enumerate() {
        let w3g = 3 * g.terms.len();
        for (hi, h) in rows.groups.iter().enumerate().skip(gi) {
            let w3h = 3 * h.terms.len();
            for (kt, &t) in g.terms.iter().enumerate() {
                for (ku, &u) in h.terms.iter().enumerate() {
                    let gtu = gram(t, u);
                    if gtu == 0.0 {
                        continue;
                    }
                    for r in 0..g.nrows {
                        let cr = &g.c[r * w3g + 3 * kt..r * w3g + 3 * kt + 3];
                        for r2 in 0..h.nrows {
                            let cr2 = &h.c[r2 * w3h + 3 * ku..r2 * w3h + 3 * ku + 3];
                            let v = gtu * (cr[0] * cr2[0] + cr[1] * cr2[1] + cr[2] * cr2[2]);
                            let (i, j) = (g.row0 + r, h.row0 + r2);
                            s[j * c + i] += v;
                            if gi != hi {
                                s[i * c + j] += v;
                            }
                        }
                    }
                }
            }
        }
    }
}
