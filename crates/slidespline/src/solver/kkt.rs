//! System (*) as one sparse symmetric quasi-definite matrix, factored by `LDLᵀ`
//! with AMD ordering (DESIGN §3). Ordered along the curve, each constraint's
//! rows sit next to the control points they touch, and the factorisation costs
//! `O(n + c)`. The symbolic analysis is kept while the pattern (active rows and
//! the spans their parameters are in) does not change.

use super::{Rows, Solution};
use crate::body::Body;
use crate::math::sparse::{SparseLdlt, UpperCsc};

/// Cached pattern and factorisation.
#[derive(Default)]
pub struct KktWs {
    key: Vec<usize>,
    /// Forces with damping, per body.
    damped: Vec<Vec<[f64; 3]>>,
    tmp: crate::body::Scratch,
    /// Values of the mass blocks in pattern order (constraint entries zero).
    base: Vec<f64>,
    /// Positions in `val` of the constraint entries, in assembly order.
    pos: Vec<usize>,
    ldlt: Option<SparseLdlt>,
    val: Vec<f64>,
    x: Vec<f64>,
    /// Number of analyses so far (a measure of pattern changes).
    pub analyses: usize,
}

fn pattern_key(curves: &[Body], rows: &Rows) -> Vec<usize> {
    let mut key = vec![curves.len()];
    key.extend(curves.iter().map(|c| c.len()));
    for g in &rows.groups {
        key.push(usize::MAX);
        key.push(g.nrows);
        for &t in &g.terms {
            let td = &rows.terms[t];
            key.extend([td.body.index(), td.idx[0], td.len]);
        }
    }
    key
}

/// Visit the constraint entries `(row of A, column in the λ block, value)` in a fixed order.
fn constraint_entries(rows: &Rows, offsets: &[usize], n_dof: usize, mut f: impl FnMut(usize, usize, f64)) {
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let col = n_dof + g.row0 + r;
            for (k, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                for i in 0..td.len {
                    for a in 0..3 {
                        let dof = 3 * (offsets[td.body.index()] + td.idx[i]) + a;
                        f(dof, col, g.c[r * w3 + 3 * k + a] * td.w[i]);
                    }
                }
            }
            for r2 in 0..=r {
                f(n_dof + g.row0 + r2, col, -g.d[r2 * g.nrows + r]);
            }
        }
    }
}

/// Solve (*) for `A` and `λ`.
pub fn solve(curves: &[Body], forces: &[Vec<[f64; 3]>], rows: &Rows, sol: &mut Solution, ws: &mut KktWs) {
    let mut offsets = Vec::with_capacity(curves.len());
    let mut n_dof = 0;
    for c in curves {
        offsets.push(n_dof);
        n_dof += c.len();
    }
    let n_pts = n_dof;
    n_dof *= 3;
    let size = n_dof + rows.nrows;
    // 1. (Re)analyse when the pattern changed.
    let key = pattern_key(curves, rows);
    if ws.ldlt.is_none() || key != ws.key {
        let mut trip = Vec::new();
        for (b, c) in curves.iter().enumerate() {
            for (i, j, v) in c.mass_upper_triplets() {
                for a in 0..3 {
                    trip.push((3 * (offsets[b] + i) + a, 3 * (offsets[b] + j) + a, v));
                }
            }
        }
        let mass_len = trip.len();
        constraint_entries(rows, &offsets, n_dof, |i, j, _| trip.push((i, j, 0.0)));
        let csc = UpperCsc::from_triplets(size, &trip);
        ws.base = vec![0.0; csc.val.len()];
        for &(i, j, v) in &trip[..mass_len] {
            ws.base[csc.position(i, j).expect("in pattern")] += v;
        }
        ws.pos = trip[mass_len..].iter().map(|&(i, j, _)| csc.position(i, j).expect("in pattern")).collect();
        ws.ldlt = Some(SparseLdlt::analyse(&csc, n_dof));
        ws.key = key;
        ws.analyses += 1;
    }
    // 2. Values: mass blocks, then C and −D.
    ws.val.clear();
    ws.val.extend_from_slice(&ws.base);
    let mut k = 0;
    let (val, pos) = (&mut ws.val, &ws.pos);
    constraint_entries(rows, &offsets, n_dof, |_, _, v| {
        val[pos[k]] += v;
        k += 1;
    });
    // 3. Right-hand side [B − γ M q̇; E], factor and solve.
    ws.x.clear();
    ws.damped.resize_with(curves.len(), Vec::new);
    for ((c, f), d) in curves.iter().zip(forces).zip(ws.damped.iter_mut()) {
        d.clone_from(f);
        c.add_damping_force(d, &mut ws.tmp);
        for p in d.iter() {
            ws.x.extend_from_slice(p);
        }
    }
    for g in &rows.groups {
        ws.x.extend_from_slice(&g.e);
    }
    let ok = ws.ldlt.as_mut().expect("analysed").factor_solve(&ws.val, &mut ws.x);
    if !ok {
        ws.x.iter_mut().for_each(|x| *x = f64::NAN);
    }
    sol.acc.resize_with(curves.len(), Vec::new);
    for (b, c) in curves.iter().enumerate() {
        let o = 3 * offsets[b];
        sol.acc[b].clear();
        sol.acc[b].extend((0..c.len()).map(|i| [ws.x[o + 3 * i], ws.x[o + 3 * i + 1], ws.x[o + 3 * i + 2]]));
    }
    debug_assert_eq!(n_pts * 3, n_dof);
    sol.lambda.clear();
    sol.lambda.extend(ws.x[n_dof..].iter().map(|y| -y));
}
