//! The sparse path of the implicit step's saddle-point solve (parent module): the whole system
//!
//! ```text
//! [ H   Cᵀ ] [ v⁺ ]   [ M v + h f ]
//! [ C  −D  ] [ −Λ ] = [ e         ]
//! ```
//!
//! (`H = (1 + hγ) M + h² K`: the `3n × 3n` block band of a coupled body, the separable `n × n`
//! band `⊗ I₃`, or `(1 + hγ) M ⊗ I₃` of a surface; `C`, `D`, `e` the transformed rows, eq. 12/13,
//! contact rows included, the free variables already eliminated into `D` as in the dense path)
//! factored by faer's sparse `LDLᵀ` with the constrained AMD ordering of `solver/kkt.rs`. Its
//! cost is `O(n + c)` for rows local along the curves, where the dense Schur complement
//! `S = C H⁻¹ Cᵀ + D` costs `O(T n + c³)` (contact rows on a rope on a plane: 1 177 rows).
//!
//! Eliminating `v⁺` from the first block row gives back `S Λ = e − C H⁻¹ (M v + h f)`, so both
//! paths solve the same system; to agree to round-off they also share the regularisation
//! `δ = DELTA_REL · mean diag(C H⁻¹ Cᵀ)` of each group (`schur::regularise_rows`). Its diagonal
//! needs one `H⁻¹` solve per term (separable); for a coupled body it is read from the entries
//! of `H⁻¹` inside the block band (the selected inverse, `BlockBand::selected_inverse`,
//! `O(n p²)` once per factorisation), `c_rᵀ Z c_r` over the row's own entries, `O(1)` per row
//! whose entries lie within `p` blocks of each other (a contact point, a point constraint); a row
//! spread wider (a constraint joining far points of one curve) takes one forward substitution,
//! `|L⁻¹ c_r|²`. Before the selected inverse every row took the forward substitution, `O(c n)`:
//! 215 ms of a 1 000-point rope's solve with 2 259 contacts (bench/RESULTS.md).

use super::schur::regularise_rows;
use super::{Factor, ImplicitWs};
use crate::body::Body;
use crate::math::sparse::{SparseLdlt, UpperCsc};
use crate::solver::{Rows, Solution};

/// Cached pattern, positions and symbolic analysis of the sparse path.
#[derive(Default)]
pub struct SparseWs {
    key: Vec<usize>,
    pos: Vec<usize>,
    nnz: usize,
    ldlt: Option<SparseLdlt>,
    trip: Vec<(usize, usize, f64)>,
    val: Vec<f64>,
    x: Vec<f64>,
    /// Per coupled body: the upper triangle of `H` (taken before its in-place Cholesky).
    pub(super) coupled_h: Vec<Vec<(usize, usize, f64)>>,
    /// `diag(C H⁻¹ Cᵀ)` per row.
    diag: Vec<f64>,
    z: Vec<f64>,
    /// Number of symbolic analyses so far.
    pub analyses: usize,
    /// Per coupled body: the selected inverse of its `H` and whether it is of the current factor
    /// (cleared where `H` is factored, `saddle.rs`).
    zinv: Vec<crate::math::block_band::BlockBand>,
    pub(super) zinv_ok: Vec<bool>,
    /// A row's (unknown, coefficient) entries on one body.
    ent: Vec<(usize, f64)>,
}

/// The upper triangle of a coupled body's `H` (before [`crate::math::block_band::BlockBand::factor`]).
pub(super) fn coupled_triplets(band: &crate::math::block_band::BlockBand, out: &mut Vec<(usize, usize, f64)>) {
    out.clear();
    let p = band.block_bandwidth();
    for r in 0..band.n() {
        for c in 3 * (r / 3).saturating_sub(p)..=r {
            out.push((c, r, band.get(r, c)));
        }
    }
}

/// `diag(C H⁻¹ Cᵀ)` of every row into `ws.sparse.diag`.
fn schur_diagonal(bodies: &[Body], rows: &Rows, ws: &mut ImplicitWs) {
    let sp = &mut ws.sparse;
    sp.diag.clear();
    sp.diag.resize(rows.nrows, 0.0);
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        // Separable bodies: c_rᵀ H⁻¹ c_r = Σ_a Σ_{t,u} C[r,t,a] C[r,u,a] w_tᵀ Hs⁻¹ w_u.
        for (kt, &t) in g.terms.iter().enumerate() {
            let td = &rows.terms[t];
            let b = td.body.index();
            let f = &ws.factors[b];
            if f.coupled() {
                continue;
            }
            let n = bodies[b].len();
            sp.z.clear();
            sp.z.resize(n, 0.0);
            for i in 0..td.len {
                sp.z[td.idx[i]] += td.w[i];
            }
            match f {
                Factor::Separable { llt, .. } => llt.solve_rows_in_place(&mut sp.z, 1),
                Factor::Surface(cm) => {
                    bodies[b].mass_solve_rows(&mut sp.z, 1);
                    let inv = 1.0 / *cm;
                    sp.z.iter_mut().for_each(|x| *x *= inv);
                }
                Factor::Coupled(_) | Factor::None => unreachable!("separable, factored"),
            }
            for (ku, &u) in g.terms.iter().enumerate() {
                let tu = &rows.terms[u];
                if tu.body != td.body {
                    continue;
                }
                let gtu: f64 = (0..tu.len).map(|i| tu.w[i] * sp.z[tu.idx[i]]).sum();
                for r in 0..g.nrows {
                    let (ct, cu) = (&g.c[r * w3 + 3 * kt..], &g.c[r * w3 + 3 * ku..]);
                    sp.diag[g.row0 + r] += gtu * (ct[0] * cu[0] + ct[1] * cu[1] + ct[2] * cu[2]);
                }
            }
        }
        // Coupled bodies: c_rᵀ Z c_r from the selected inverse `Z` when the row's entries lie in
        // the band, else |L⁻¹ c_r|² (module docs), per row and body.
        for r in 0..g.nrows {
            for (k0, &t) in g.terms.iter().enumerate() {
                let b = rows.terms[t].body.index();
                let Factor::Coupled(llt) = &ws.factors[b] else { continue };
                // Each body once per row: at its first term in the group.
                if g.terms[..k0].iter().any(|&t0| rows.terms[t0].body.index() == b) {
                    continue;
                }
                sp.ent.clear();
                for (kt, &t2) in g.terms.iter().enumerate() {
                    let td = &rows.terms[t2];
                    if td.body.index() != b {
                        continue;
                    }
                    for i in 0..td.len {
                        for a in 0..3 {
                            sp.ent.push((3 * td.idx[i] + a, g.c[r * w3 + 3 * kt + a] * td.w[i]));
                        }
                    }
                }
                let lo = sp.ent.iter().map(|e| e.0 / 3).min().unwrap_or(0);
                let hi = sp.ent.iter().map(|e| e.0 / 3).max().unwrap_or(0);
                if hi - lo <= llt.block_bandwidth() {
                    if sp.zinv.len() <= b {
                        sp.zinv.resize_with(b + 1, Default::default);
                        sp.zinv_ok.resize(b + 1, false);
                    }
                    if !sp.zinv_ok[b] {
                        llt.selected_inverse(&mut sp.zinv[b]);
                        sp.zinv_ok[b] = true;
                    }
                    let z = &sp.zinv[b];
                    let mut q = 0.0;
                    for &(i, ci) in &sp.ent {
                        for &(j, cj) in &sp.ent {
                            q += ci * cj * z.get(i, j);
                        }
                    }
                    sp.diag[g.row0 + r] += q;
                    continue;
                }
                sp.z.clear();
                sp.z.resize(llt.n(), 0.0);
                for (kt, &t2) in g.terms.iter().enumerate() {
                    let td = &rows.terms[t2];
                    if td.body.index() != b {
                        continue;
                    }
                    for i in 0..td.len {
                        for a in 0..3 {
                            sp.z[3 * td.idx[i] + a] += g.c[r * w3 + 3 * kt + a] * td.w[i];
                        }
                    }
                }
                llt.forward_rows(&mut sp.z, 1);
                sp.diag[g.row0 + r] += sp.z.iter().map(|y| y * y).sum::<f64>();
            }
        }
    }
}

fn pattern_key(bodies: &[Body], rows: &Rows, ws: &ImplicitWs) -> Vec<usize> {
    let mut key = vec![bodies.len()];
    for (b, body) in bodies.iter().enumerate() {
        let kind = match &ws.factors[b] {
            Factor::Coupled(llt) => 1 + llt.block_bandwidth(),
            _ => 0,
        };
        key.extend([body.len(), kind]);
    }
    for g in &rows.groups {
        key.extend([usize::MAX, g.nrows]);
        for &t in &g.terms {
            let td = &rows.terms[t];
            key.extend([td.body.index(), td.len]);
            key.extend_from_slice(&td.idx[..td.len]);
        }
    }
    key
}

/// Solve the saddle-point system by the sparse `LDLᵀ` (every factor in `ws.factors` set).
pub(super) fn solve(
    bodies: &[Body],
    forces: &[Vec<[f64; 3]>],
    rows: &mut Rows,
    h: f64,
    sol: &mut Solution,
    ws: &mut ImplicitWs,
) {
    // 1. The regularisation δ of each group, as the dense path sets it.
    schur_diagonal(bodies, rows, ws);
    let diag = std::mem::take(&mut ws.sparse.diag);
    regularise_rows(rows, |r| diag[r]);
    ws.sparse.diag = diag;
    // 2. Triplets of the upper triangle: H per body, then C and −D.
    let mut offsets = Vec::with_capacity(bodies.len());
    let mut n_dof = 0;
    for body in bodies {
        offsets.push(n_dof);
        n_dof += 3 * body.len();
    }
    let size = n_dof + rows.nrows;
    let mut trip = std::mem::take(&mut ws.sparse.trip);
    trip.clear();
    for (b, body) in bodies.iter().enumerate() {
        let o = offsets[b];
        let mut push3 = |i: usize, j: usize, v: f64| {
            for a in 0..3 {
                trip.push((o + 3 * i + a, o + 3 * j + a, v));
            }
        };
        match (&ws.factors[b], body) {
            (Factor::Coupled(_), _) => {
                trip.extend(ws.sparse.coupled_h[b].iter().map(|&(i, j, v)| (o + i, o + j, v)));
            }
            (Factor::Separable { .. }, Body::Curve(cv)) => {
                cv.implicit_separable_band(h).upper_triplets().for_each(|(i, j, v)| push3(i, j, v));
            }
            (Factor::Separable { .. }, Body::Surface(sf)) => {
                sf.implicit_band(h).upper_triplets().for_each(|(i, j, v)| push3(i, j, v));
            }
            (Factor::Surface(cm), _) => {
                body.mass_upper_triplets().into_iter().for_each(|(i, j, v)| push3(i, j, cm * v));
            }
            (Factor::None, _) => unreachable!("factored"),
        }
    }
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let col = n_dof + g.row0 + r;
            for (k, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                for i in 0..td.len {
                    for a in 0..3 {
                        trip.push((
                            offsets[td.body.index()] + 3 * td.idx[i] + a,
                            col,
                            g.c[r * w3 + 3 * k + a] * td.w[i],
                        ));
                    }
                }
            }
            for r2 in 0..=r {
                trip.push((n_dof + g.row0 + r2, col, -g.d[r2 * g.nrows + r]));
            }
        }
    }
    // 3. (Re)analyse when the pattern changed.
    let key = pattern_key(bodies, rows, ws);
    let sp = &mut ws.sparse;
    if sp.ldlt.is_none() || key != sp.key || sp.pos.len() != trip.len() {
        let csc = UpperCsc::from_triplets(size, &trip);
        sp.pos = trip.iter().map(|&(i, j, _)| csc.position(i, j).expect("in pattern")).collect();
        sp.nnz = csc.val.len();
        sp.ldlt = Some(SparseLdlt::analyse(&csc, n_dof));
        sp.key = key;
        sp.analyses += 1;
    }
    sp.val.clear();
    sp.val.resize(sp.nnz, 0.0);
    for (&(_, _, v), &p) in trip.iter().zip(&sp.pos) {
        sp.val[p] += v;
    }
    ws.sparse.trip = trip;
    // 4. Right-hand side [M v + h f; e], factor and solve.
    let sp = &mut ws.sparse;
    sp.x.clear();
    for (b, body) in bodies.iter().enumerate() {
        ws.mv.resize(body.len(), [0.0; 3]);
        body.mass_mul3(body.qd(), &mut ws.mv, &mut ws.scratch);
        for (m, f) in ws.mv.iter().zip(&forces[b]) {
            sp.x.extend((0..3).map(|a| m[a] + h * f[a]));
        }
    }
    for g in &rows.groups {
        sp.x.extend_from_slice(&g.e[..g.nrows]);
    }
    if !sp.ldlt.as_mut().expect("analysed").factor_solve(&sp.val, &mut sp.x) {
        sp.x.iter_mut().for_each(|x| *x = f64::NAN);
    }
    sol.acc.resize_with(bodies.len(), Vec::new);
    for (b, body) in bodies.iter().enumerate() {
        let o = offsets[b];
        sol.acc[b].clear();
        sol.acc[b].extend((0..body.len()).map(|i| [sp.x[o + 3 * i], sp.x[o + 3 * i + 1], sp.x[o + 3 * i + 2]]));
    }
    sol.lambda.clear();
    sol.lambda.extend(sp.x[n_dof..].iter().map(|y| -y));
}
