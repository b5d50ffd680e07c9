//! The sliding parameters' geometric stiffness in the linearly implicit step (the shoelace
//! pulled fast, branch `pull`).
//!
//! **What was missing.** A sliding point `g = P(q, s) − P0` pushes its free parameter with the
//! force `F_s(s) = P'(s) · λ` (the `s`-row of eq. 13, `λ` the force the eyelet applies to the
//! curve). The implicit step (module docs of [`super`]) takes `Ls = P'(s)` at the start of
//! the step, i.e. it integrates `F_s` *explicitly* in `s`: the term
//! `∂F_s/∂s = ∂²(λ · P)/∂s² = λ · P''(s)` is absent from its `s`-block. Where the curve bends at
//! the point (the lace around an eyelet) the eyelet pushes the lace away from its centre of
//! curvature, `λ · P'' < 0`: a restoring stiffness `k = −λ · P''(s)` on `s` of "mass"
//! `ε_j = ε |Ls_j|² / s̄` (`crate::solver::transform`). An explicit spring is stable only for
//! `h² k / m < 4` (`m` the inertia the parameter drags: `ε_j` and, through the rows, the
//! lace's own along the tangent); on the shoelace pulled at 0.27 m/s, `ε_j ≈ 4e-10` and
//! `h² k / ε_j` has median 1.3e5 and maximum 2.9e6 (measured over 200 steps), i.e. `h² k`
//! has median 4.9e-5 and maximum 1.0e-3: once to 21 times the whole lace's tangential inertia
//! `m L² = 4.8e-5` (mass 4.8e-4 kg times `|P'|² ≈ L²`, L = 0.318 m):
//! `σ̇` flips sign every step and grows (the period-2 oscillation of the finding; h = 0.25 ms,
//! 16 times less `h² k`, passed).
//!
//! **The fix: backward Euler on that spring as well.** With `F_s(s⁺) ≈ F_s(s) − k h σ̇⁺`,
//!
//! ```text
//! ε_j (σ̇⁺ − σ̇) = Ls_jᵀ Λ − h² k_j σ̇⁺   ⇔   ε'_j σ̇⁺ = ε_j σ̇ + Ls_jᵀ Λ,   ε'_j = ε_j + h² k_j,
//! ```
//!
//! i.e. the `epsilon` transform with `ε_j → ε'_j` and `σ̇ → σ̇' = (ε_j / ε'_j) σ̇` in the rows'
//! `e = −β g/h − Ls σ̇'` and in the recovery `σ̇⁺ = σ̇' + Ls_jᵀ Λ / ε'_j`: `D` gains
//! `(1/ε'_j − 1/ε_j) Ls_j Ls_jᵀ`. The momentum `ε_j σ̇` is kept (nothing is damped: an
//! undamped implicit spring, dissipating `½ h² k (σ̇⁺)²`-order energy as backward Euler does
//! on the curve's own stiffness). `λ` is the constraint's force from a predictor solve of the
//! same step without the term (`ContactSet::constraint_force`), the linearisation point of
//! `λ · P''` (a quasi-Newton step: the term only weights the `s`-block, the rows stay exact);
//! not the last step's force, which a saved and reloaded scene does not hold. `k` is
//! projected on `k ≥ 0` (a sliding point on the outside of a bend would soften `s`; clamped as
//! the compressed stretch Hessian is, `force::material`).
//!
//! Scope: curve `SlidingPoint`s under the `epsilon` resolution with the linearly implicit step
//! (`newton_iterations = 1`). `exact` (`Lsᵀ Λ = 0`, no `s`-mass) and the explicit integrator are
//! untouched; the mixed term `∂P'/∂q = b'_i(s)` (coupling `v⁺` and `σ̇⁺`) is still left out.

use crate::body::BodySet;
use crate::constraint::{ConstraintSet, Kind};
use crate::contact::ContactSet;
use crate::solver::{Recover, Rows, Solution};
use crate::term::FreeVarId;

/// Solves of a step before its final one: the first without the term, each next one with `k`
/// from the force of the one before (the first one's `λ` alone, from the explicit-in-`s` system,
/// carries its period-2 error: measured worse than the last step's force).
pub const PREDICTOR_SOLVES: usize = 2;

/// One curve sliding point's parameter in this step.
#[derive(Clone, Copy, Debug)]
struct Slide {
    id: FreeVarId,
    /// `k_j = max(0, −λ · P''(s_j))`, N m per unit parameter².
    k: f64,
    /// `σ̇_j` at the start of the step.
    v: f64,
}

/// The geometric stiffness of this step's sliding parameters and the shift of their rates.
#[derive(Default)]
pub struct Geometric {
    slides: Vec<Slide>,
    /// `(free variable, σ̇'_j − σ̇_j)`: added to the recovered increment.
    shift: Vec<(FreeVarId, f64)>,
}

impl Geometric {
    /// No sliding point weighted (the predictor solve of [`Geometric::measure`]'s `λ`).
    pub fn clear(&mut self) {
        self.slides.clear();
        self.shift.clear();
    }

    /// `k_j` of every curve sliding point from its constraint force of the predictor solve
    /// (this step's system without the term; `ContactSet::constraint_force`).
    pub fn measure(&mut self, bodies: &BodySet, set: &ConstraintSet, contacts: &ContactSet) {
        self.slides.clear();
        for (id, c) in set.iter() {
            if c.kind != Kind::SlidingPoint || !c.enabled {
                continue;
            }
            let [fid] = c.owns[..] else { continue };
            let Some(fv) = set.free().get(fid.0) else { continue };
            let Ok(curve) = bodies.curve(fv.body) else { continue };
            let f = contacts.constraint_force(id);
            let p2 = curve.eval(fv.value, 2);
            let k = -(p2[0] * f[0] + p2[1] * f[1] + p2[2] * f[2]);
            if k > 0.0 && k.is_finite() {
                self.slides.push(Slide { id: fid, k, v: fv.velocity });
            }
        }
    }

    /// After the `epsilon` transform: `ε_j → ε_j + h² k_j` in `D`, `σ̇ → σ̇'` in `e` (module docs).
    pub fn apply(&mut self, rows: &mut Rows, h: f64) {
        self.shift.clear();
        for g in &mut rows.groups {
            let (raw, nf) = (g.raw, g.free.len());
            let Recover::Epsilon { cw } = &mut g.recover else { continue };
            for (j, cwj) in cw.iter_mut().enumerate() {
                let Some(sl) = self.slides.iter().find(|sl| sl.id == g.free[j]) else { continue };
                if *cwj <= 0.0 {
                    continue;
                }
                let eps = 1.0 / *cwj;
                let eps2 = eps + h * h * sl.k;
                let cw2 = 1.0 / eps2;
                let dv = (eps / eps2 - 1.0) * sl.v;
                for r in 0..raw {
                    let lr = g.ls[r * nf + j];
                    g.e[r] -= lr * dv;
                    for c in 0..raw {
                        g.d[r * raw + c] += (cw2 - *cwj) * lr * g.ls[c * nf + j];
                    }
                }
                *cwj = cw2;
                self.shift.push((g.free[j], dv));
            }
        }
    }

    /// After the recovery: `σ̇⁺ − σ̇ = (σ̇' − σ̇) + Ls_jᵀ Λ / ε'_j`.
    pub fn recover(&self, sol: &mut Solution) {
        for (id, val) in &mut sol.sigma_acc {
            if let Some(&(_, dv)) = self.shift.iter().find(|(j, _)| j == id) {
                *val += dv;
            }
        }
    }
}
