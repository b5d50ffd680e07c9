//! Stick/slip after a solve: whether to solve the step again ([`revise`]), the rates of the
//! implicit step ([`implicit_rhs`]), the break-loose test ([`after_solve`]) and the end of the
//! step ([`after_step`]).

use super::{column, RateOf, NORMAL_DROP_REL, STICK_REL, STICK_SPEED};
use crate::body::{Body, BodySet};
use crate::constraint::{Constraint, ConstraintSet};
use crate::solver::{Rows, Solution};
use crate::term::FreeVars;

/// After a solve, before [`after_solve`]: whether the step must be solved again because a
/// slipping parameter's Coulomb force was not admissible — its `f_n` (the previous step's) is
/// above the one this solve gives by more than [`NORMAL_DROP_REL`] (the smaller is used: an
/// impulsive normal force of one step must not become the friction of the next), or its new
/// rate `σ̇⁺` points against its slip direction (the friction would reverse the sliding and
/// feed energy in: it sticks instead, held at rest from this step on).
pub(crate) fn revise(
    set: &mut ConstraintSet,
    bodies: &BodySet,
    rows: &Rows,
    sol: &Solution,
    scale: f64,
    rate: RateOf,
) -> bool {
    let slipping = |c: &Constraint, k: usize| {
        c.slide.friction > 0.0 && c.slide.speed().is_none() && c.slide.vars.get(k).is_some_and(|s| !s.stuck)
    };
    let mut normals = Vec::new();
    for g in &rows.groups {
        let any = g.constraints.iter().any(|id| set.get(*id).is_ok_and(|c| (0..c.owns.len()).any(|k| slipping(c, k))));
        if !any {
            continue;
        }
        let lam = g.raw_lambda(&sol.lambda[g.row0..g.row0 + g.nrows]);
        let mut r0 = 0;
        for &id in &g.constraints {
            let Ok(c) = set.get(id) else { continue };
            let n = c.dirs.len();
            if n <= 3 {
                for (k, f) in c.owns.iter().enumerate() {
                    let Some(j) = g.free.iter().position(|x| x == f) else { continue };
                    if !slipping(c, k) {
                        continue;
                    }
                    let mut col = [0.0; 3];
                    let norm = column(g, j, r0, n, &mut col);
                    if norm == 0.0 {
                        continue;
                    }
                    let l: Vec<f64> = (0..n).map(|r| scale * lam[r0 + r]).collect();
                    let ft: f64 = (0..n).map(|r| l[r] * col[r] / norm).sum();
                    let fn2: f64 = (0..n).map(|r| (l[r] - ft * col[r] / norm).powi(2)).sum();
                    normals.push((id, k, fn2.sqrt()));
                }
            }
            r0 += n;
        }
    }
    let mut again = false;
    let ids: Vec<_> = set.iter().filter(|(_, c)| c.slide.friction > 0.0).map(|(id, _)| id).collect();
    let (cons, free) = set.parts_mut();
    for (id, k, fnow) in normals {
        let s = &mut cons.get_mut(id.0).expect("live").slide.vars[k];
        if fnow < s.normal * (1.0 - NORMAL_DROP_REL) {
            s.normal = fnow;
            again = true;
        }
    }
    for id in ids {
        let c = cons.get_mut(id.0).expect("live");
        if c.slide.speed().is_some() {
            continue;
        }
        for (k, f) in c.owns.iter().enumerate() {
            let s = &mut c.slide.vars[k];
            let v = free.get_mut(f.0).expect("live free variable");
            if s.stuck || v.pinned || v.exited {
                continue;
            }
            let Some(&(_, a)) = sol.sigma_acc.iter().find(|(x, _)| x == f) else { continue };
            let next = match rate {
                RateOf::Explicit(h) => v.velocity + h * a,
                RateOf::ImplicitEpsilon => v.velocity + a,
                RateOf::ImplicitExact => a,
            };
            if next * s.dir < 0.0 {
                s.stuck = true;
                v.held = true;
                v.velocity = 0.0;
                again = true;
            } else if next.abs() < v.velocity.abs() && slip_speed(bodies, v, next) <= STICK_SPEED {
                // The stick test: decelerating, so the force along the curve that holds the
                // ring at rest (without the impulse that stops the rest of its slip) is within
                // μ f_n, and slow enough that stopping it is below the test's resolution.
                s.stuck = true;
                s.caught = true;
                v.held = true;
                v.velocity = 0.0;
                again = true;
            }
        }
    }
    again
}

/// The speed (m/s) of material through the ring at the rate `rate` of free variable `v`:
/// `|rate| |P'(σ)|` (infinite off a curve: never caught).
fn slip_speed(bodies: &BodySet, v: &crate::term::FreeVar, rate: f64) -> f64 {
    let Ok(Body::Curve(curve)) = bodies.get(v.body) else { return f64::INFINITY };
    let d = curve.eval(v.value, 1);
    rate.abs() * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The implicit step's first right-hand side: a held parameter's rate enters the position-level
/// row `L v⁺ + c_j σ̇_j = −β g/h` as `e −= c_j σ̇_j` (its column is not in `Ls`).
pub(crate) fn implicit_rhs(rows: &mut Rows, free: &FreeVars) {
    for g in &mut rows.groups {
        for (j, col) in &g.pinned {
            let v = free.get(g.free[*j].0).expect("live free variable");
            if v.held && v.velocity != 0.0 {
                for (e, c) in g.e_raw.iter_mut().zip(col) {
                    *e -= c * v.velocity;
                }
            }
        }
    }
}

/// After the solve: `f_n`, `f_t` of every parameter with friction or a drive, and the stick
/// test (`scale` turns `λ` into N: 1, or `1/h` for the implicit step's impulses).
pub(crate) fn after_solve(set: &mut ConstraintSet, rows: &Rows, sol: &Solution, scale: f64) {
    let mut updates = Vec::new();
    for g in &rows.groups {
        let any = g.constraints.iter().any(|id| set.get(*id).is_ok_and(|c| c.slide.is_on()));
        if !any {
            continue;
        }
        let lam = g.raw_lambda(&sol.lambda[g.row0..g.row0 + g.nrows]);
        let mut r0 = 0;
        for &id in &g.constraints {
            let Ok(c) = set.get(id) else { continue };
            let n = c.dirs.len();
            if c.slide.is_on() && n <= 3 {
                for (k, f) in c.owns.iter().enumerate() {
                    let Some(j) = g.free.iter().position(|x| x == f) else { continue };
                    let mut col = [0.0; 3];
                    let norm = column(g, j, r0, n, &mut col);
                    if norm == 0.0 {
                        continue;
                    }
                    let mut l = [0.0; 3];
                    for r in 0..n {
                        l[r] = scale * lam[r0 + r];
                    }
                    let ft: f64 = (0..n).map(|r| l[r] * col[r] / norm).sum();
                    let fn2: f64 = (0..n).map(|r| (l[r] - ft * col[r] / norm).powi(2)).sum();
                    updates.push((id, k, ft, fn2.sqrt()));
                }
            }
            r0 += n;
        }
    }
    let (cons, free) = set.parts_mut();
    for (id, k, ft, fnorm) in updates {
        let c = cons.get_mut(id.0).expect("live");
        let (mu, push, driven) = (c.slide.friction, c.slide.push(), c.slide.speed().is_some());
        let held = free.get(c.owns[k].0).is_some_and(|v| v.held || v.pinned);
        let s = &mut c.slide.vars[k];
        if driven || mu == 0.0 {
            // The winch's pull (speed drive), or the force drive alone.
            s.tangential = ft + push;
        } else if s.stuck {
            s.tangential = ft + push;
            // Not in the step that caught it (the stick test, [`revise`]): that solve's f_t
            // also stops what was left of the slip (≤ STICK_SPEED), an impulse, not a force
            // the ring must resist. From the next step on, the held solve's |f_t| > μ f_n
            // breaks it loose as any stuck ring.
            if held && !s.caught && ft.abs() > mu * fnorm * (1.0 + STICK_REL) {
                s.stuck = false;
                s.broke = true;
                s.dir = ft.signum();
            }
        } else {
            // The Coulomb force applied in this step (with the normal force it used).
            s.tangential = ft + push + mu * s.normal * s.dir;
        }
        s.normal = fnorm;
    }
}

/// After the step: a slipping parameter whose rate is no longer along its slip direction is
/// caught by the ring (`σ̇ = 0`, stuck); a slipping one keeps `dir = sign σ̇`.
pub(crate) fn after_step(set: &mut ConstraintSet) {
    let ids: Vec<_> = set.iter().filter(|(_, c)| c.slide.friction > 0.0).map(|(id, _)| id).collect();
    let (cons, free) = set.parts_mut();
    for id in ids {
        let c = cons.get_mut(id.0).expect("live");
        if c.slide.speed().is_some() {
            continue;
        }
        for (k, f) in c.owns.iter().enumerate() {
            let v = free.get_mut(f.0).expect("live free variable");
            let s = &mut c.slide.vars[k];
            s.caught = false;
            if s.broke {
                s.broke = false;
                continue;
            }
            if s.stuck || v.pinned || v.exited {
                continue;
            }
            if v.velocity * s.dir <= 0.0 {
                s.stuck = true;
                v.velocity = 0.0;
            }
        }
    }
}
