//! The known tangential forces of friction and drive in a step: the held parameters before
//! it ([`before_step`]) and the force drive and sliding friction into `B` ([`apply_forces`]).

use super::column;
use crate::body::{Body, BodySet};
use crate::constraint::ConstraintSet;
use crate::solver::Rows;

/// Stage 0: mark the held parameters and set their rates (stuck: 0; speed drive: `v/|P'|`).
pub(crate) fn before_step(set: &mut ConstraintSet, bodies: &BodySet) {
    let active: Vec<_> = set.iter().filter(|(_, c)| c.slide.is_on()).map(|(id, _)| id).collect();
    for id in active {
        let on = set.is_active(id).unwrap_or(false);
        let (cons, free) = set.parts_mut();
        let c = cons.get_mut(id.0).expect("live");
        for (k, f) in c.owns.iter().enumerate() {
            let v = free.get_mut(f.0).expect("live free variable");
            v.held = false;
            if !on || v.pinned || v.exited {
                continue;
            }
            if let Some(speed) = c.slide.speed() {
                let Ok(Body::Curve(curve)) = bodies.get(v.body) else { continue };
                let d = curve.eval(v.value, 1);
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                v.held = true;
                v.velocity = if norm > 0.0 { speed / norm } else { 0.0 };
            } else if c.slide.friction > 0.0 && c.slide.vars[k].stuck {
                v.held = true;
                v.velocity = 0.0;
            }
        }
    }
}

/// After the rows: the known tangential forces (force drive, sliding friction) into `B`
/// (`B += Lᵀ Λ_f`), and into each constraint's `slide.applied`.
pub(crate) fn apply_forces(set: &mut ConstraintSet, rows: &Rows, forces: &mut [Vec<[f64; 3]>]) {
    let mut applied = Vec::new();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        let (mut r0, mut t0) = (0, 0);
        for &id in &g.constraints {
            let Ok(c) = set.get(id) else { continue };
            let n = c.dirs.len();
            if c.slide.is_on() && c.slide.speed().is_none() && n <= 3 {
                let mut lam_f = [0.0; 3];
                for (k, f) in c.owns.iter().enumerate() {
                    let Some(j) = g.free.iter().position(|x| x == f) else { continue };
                    let v = set.free().get(f.0).expect("live free variable");
                    if v.pinned || v.exited {
                        continue;
                    }
                    let s = &c.slide.vars[k];
                    let mut alpha = c.slide.push();
                    if c.slide.friction > 0.0 && !s.stuck {
                        alpha += c.slide.friction * s.normal * s.dir;
                    }
                    let mut col = [0.0; 3];
                    let norm = column(g, j, r0, n, &mut col);
                    if alpha == 0.0 || norm == 0.0 {
                        continue;
                    }
                    for r in 0..n {
                        lam_f[r] += alpha * col[r] / norm;
                    }
                }
                // B += C_rawᵀ Λ_f on the constraint's own terms.
                for (k, _) in c.terms.iter().enumerate() {
                    let td = &rows.terms[g.terms[t0 + k]];
                    let fb = &mut forces[td.body.index()];
                    let mut fx = [0.0; 3];
                    for (r, l) in lam_f.iter().enumerate().take(n) {
                        for (a, x) in fx.iter_mut().enumerate() {
                            *x += l * g.c_raw[(r0 + r) * w3 + 3 * (t0 + k) + a];
                        }
                    }
                    for i in 0..td.len {
                        for a in 0..3 {
                            fb[td.idx[i]][a] += td.w[i] * fx[a];
                        }
                    }
                }
                let sign = c.terms.first().map_or(1.0, |t| t.sign);
                let mut out = [0.0; 3];
                for (r, d) in c.dirs.iter().enumerate() {
                    for a in 0..3 {
                        out[a] += sign * lam_f[r] * d[a];
                    }
                }
                applied.push((id, out));
            }
            r0 += n;
            t0 += c.terms.len();
        }
    }
    let ids: Vec<_> = set.iter().filter(|(_, c)| c.slide.is_on()).map(|(id, _)| id).collect();
    let (cons, _) = set.parts_mut();
    for id in ids {
        let c = cons.get_mut(id.0).expect("live");
        c.slide.applied = applied.iter().find(|(k, _)| *k == id).map_or([0.0; 3], |(_, f)| *f);
    }
}

/// Whether any constraint has friction or a drive (then the pipeline keeps `B` before
/// [`apply_forces`], to solve a step again after [`revise`]).
pub(crate) fn any_on(set: &ConstraintSet) -> bool {
    set.iter().any(|(_, c)| c.slide.is_on())
}
