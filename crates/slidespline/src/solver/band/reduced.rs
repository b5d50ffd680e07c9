//! The per-step part of the condensed path: the reduced profile's values (its constant base
//! plus the local rows), factored, and the solve `K_b X = B` through the runs and the profile
//! (parent module, "Condensation").

use super::structure::Structure;
use crate::solver::Rows;

impl Structure {
    /// The reduced profile's values for `rows` (the constant base, then `C` and `−D` of the
    /// local rows), factored. Only the rows that depend on the constraint rows (`self.dep`) are
    /// refilled and refactored: the others hold their constant factor since the structure was
    /// built ([`Structure::fill_base`]). False on a zero pivot.
    pub(super) fn factor(&mut self, rows: &Rows) -> bool {
        let pr = &mut self.profile;
        for &k in &self.dep {
            let (a, b) = (pr.start[k], pr.start[k + 1]);
            pr.val[a..b].copy_from_slice(&self.base[a..b]);
        }
        for g in &rows.groups {
            if g.nrows == 0 || self.row_pos[g.row0] == usize::MAX {
                continue;
            }
            let w3 = 3 * g.terms.len();
            for r in 0..g.nrows {
                let k = self.row_pos[g.row0 + r];
                for (kt, &t) in g.terms.iter().enumerate() {
                    let td = &rows.terms[t];
                    let o = self.offsets[td.body.index()];
                    let coef = &g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3];
                    for i in 0..td.len {
                        let base = self.red_pos[o + td.idx[i]];
                        for (a, ca) in coef.iter().enumerate() {
                            let at = pr.pos(k, base + a);
                            pr.val[at] += ca * td.w[i];
                        }
                    }
                }
                for r2 in 0..=r {
                    let at = pr.pos(k, self.row_pos[g.row0 + r2]);
                    pr.val[at] -= g.d[r * g.nrows + r2];
                }
            }
        }
        self.dep.iter().all(|&k| pr.factor_row(k))
    }

    /// Solve `K_b X = B` in place (`K_b`: mass and local rows; module docs) for `B` with `m`
    /// columns, row-major, `3 n_pts` primal unknowns then the rows of (*) (far rows untouched):
    /// runs solved with their own factors, their boundaries condensed, the reduced profile
    /// solved, then the runs back-substituted with `Y`.
    pub(super) fn solve(&self, b: &mut [f64], m: usize, red: &mut Vec<f64>) {
        let w = 3 * m;
        // z_R = M_RR⁻¹ b_R, and b_∂ −= M_∂R z_R.
        for run in &self.runs {
            let o = self.offsets[run.body];
            let (mass, r) = (&self.mass[run.body], self.reach[run.body]);
            let (head, rest) = b.split_at_mut((o + run.start) * w);
            let (zr, tail) = rest.split_at_mut((run.end - run.start) * w);
            if m == 1 {
                run.llt.solve_fixed_in_place::<3>(zr);
            } else {
                run.llt.solve_rows_in_place(zr, w);
            }
            for &u in &run.bnd {
                let bu = if u < run.start {
                    &mut head[(o + u) * w..(o + u + 1) * w]
                } else {
                    &mut tail[(u - run.end) * w..(u - run.end + 1) * w]
                };
                for i in u.saturating_sub(r).max(run.start)..(u + r + 1).min(run.end) {
                    let c = mass.get(u, i);
                    let zi = &zr[(i - run.start) * w..(i - run.start + 1) * w];
                    bu.iter_mut().zip(zi).for_each(|(x, z)| *x -= c * z);
                }
            }
        }
        // The reduced system.
        let nred = self.profile.n();
        red.clear();
        red.resize(nred * m, 0.0);
        for (p, &k) in self.red_pos.iter().enumerate() {
            if k != usize::MAX {
                red[k * m..(k + 3) * m].copy_from_slice(&b[p * w..(p + 1) * w]);
            }
        }
        let o = self.npts * w;
        for (r, &k) in self.row_pos.iter().enumerate() {
            if k != usize::MAX {
                red[k * m..(k + 1) * m].copy_from_slice(&b[o + r * m..o + (r + 1) * m]);
            }
        }
        self.profile.solve_rows(red, m);
        for (p, &k) in self.red_pos.iter().enumerate() {
            if k != usize::MAX {
                b[p * w..(p + 1) * w].copy_from_slice(&red[k * m..(k + 3) * m]);
            }
        }
        for (r, &k) in self.row_pos.iter().enumerate() {
            if k != usize::MAX {
                b[o + r * m..o + (r + 1) * m].copy_from_slice(&red[k * m..(k + 1) * m]);
            }
        }
        // x_R = z_R − Y x_∂ (x_∂ gathered first: one short dense product per point).
        let mut xb = Vec::new();
        for run in &self.runs {
            let o = self.offsets[run.body];
            let nb = run.bnd.len();
            if nb == 0 {
                continue; // a body no row touches: x_R = z_R
            }
            xb.clear();
            for &u in &run.bnd {
                xb.extend_from_slice(&b[(o + u) * w..(o + u + 1) * w]);
            }
            let zr = &mut b[(o + run.start) * w..(o + run.end) * w];
            if m == 1 {
                for (zi, yi) in zr.chunks_exact_mut(3).zip(run.y.chunks_exact(nb)) {
                    let mut acc = [0.0; 3];
                    for (c, x) in yi.iter().zip(xb.chunks_exact(3)) {
                        acc[0] += c * x[0];
                        acc[1] += c * x[1];
                        acc[2] += c * x[2];
                    }
                    zi[0] -= acc[0];
                    zi[1] -= acc[1];
                    zi[2] -= acc[2];
                }
            } else {
                for (zi, yi) in zr.chunks_exact_mut(w).zip(run.y.chunks_exact(nb)) {
                    for (c, x) in yi.iter().zip(xb.chunks_exact(w)) {
                        zi.iter_mut().zip(x).for_each(|(z, x)| *z -= c * x);
                    }
                }
            }
        }
    }
}
