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
//! on the curve's own stiffness). `λ` is the constraint's force of the **last step**
//! (`ContactSet::constraint_force`), the linearisation point of `λ · P''` (a quasi-Newton step:
//! the term only weights the `s`-block, the rows stay exact), with `P''` at the current `s_j`.
//! That force is part of the world's state (`World::state`, `State::forces`; the scene files'
//! `last_force`), so a restored or reloaded world continues bit-for-bit, and the step solves
//! its system once. (Session 3 took `λ` from two predictor solves of the same step instead, to
//! depend on the old state only: three solves per step, 21–23 µs instead of 9–10 on the
//! shoelace-like step; bench/RESULTS.md, session 4.) A step where an active sliding point has
//! no force of a last step (a world's first step, a sliding point just added or enabled, a
//! scene file saved without `last_force`) takes it from one predictor solve of the same step
//! without the term first (in a world without obstacles; with obstacles `k = 0` for that
//! step): measured, a shoelace pulled at 1 m/s and reloaded mid-pull without its forces
//! diverged two steps later with `k = 0`. `k` is projected on `k ≥ 0` (a sliding point on the
//! outside of a bend would soften `s`; clamped as the compressed stretch Hessian is,
//! `force::material`).
//!
//! **The lag, and the factor [`LAG_SAFETY`].** A linearly implicit step with a stiffness `k̃`
//! in place of the true `k` never gains energy on that spring when `k̃ ≥ ½ k` (module docs of
//! [`super`]: `E⁺ − E = −h² σ̇⁺ (k̃ − ½ k) σ̇⁺ − …`). Last step's force lags this step's: on
//! the shoelace pulled at 1.5 m/s the eyelets' force grows by ×2–4 from one step to the next
//! (eyelet 5: 0.31, 1.24, 4.13, 8.43 N over steps 1–4), so `k̃ = k(λ_{n−1})` breaks the
//! condition and the run diverged at step 32 (bench/RESULTS.md, session 4). `k̃ = 2 k(λ_{n−1})`
//! keeps it for a growth up to ×4 per step; its price is the extra backward-Euler damping
//! `h (k̃ − k)` on `σ̇` where `λ` is steady (measured: the hand's work over the 0.27 m/s ramp
//! 0.54 J instead of 0.40 J; the eyelets' residual and the energy balance stay within the
//! test's bounds at every ramp speed tried, 0.27–1.5 m/s).
//!
//! Scope: curve `SlidingPoint`s under the `epsilon` resolution with the linearly implicit step
//! (`newton_iterations = 1`). `exact` (`Lsᵀ Λ = 0`, no `s`-mass) and the explicit integrator are
//! untouched; the mixed term `∂P'/∂q = b'_i(s)` (coupling `v⁺` and `σ̇⁺`) is still left out.

use crate::body::BodySet;
use crate::constraint::{ConstraintSet, Kind};
use crate::contact::ContactSet;
use crate::solver::{Recover, Rows, Solution};
use crate::term::FreeVarId;

/// `k̃ = LAG_SAFETY · max(0, −λ_{n−1} · P''(s_n))` (module docs: the last step's force lags
/// this step's by up to ×4 on a fast pull; the energy condition `k̃ ≥ ½ k` then needs 2).
pub const LAG_SAFETY: f64 = 2.0;

/// One curve sliding point's parameter in this step.
#[derive(Clone, Copy, Debug)]
struct Slide {
    id: FreeVarId,
    /// `k̃_j = LAG_SAFETY · max(0, −λ · P''(s_j))`, N m per unit parameter².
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
    /// No sliding point weighted (the geometric term off for this step).
    pub fn clear(&mut self) {
        self.slides.clear();
        self.shift.clear();
    }

    /// `k_j` of every curve sliding point from its constraint force of the last step
    /// (`ContactSet::constraint_force`, part of the world's state) and `P''(s_j)` now. True if
    /// an active one has no force of a last step (a world's first step, a sliding point just
    /// added or enabled, a state without forces: a scene file saved before they were kept).
    pub fn measure(&mut self, bodies: &BodySet, set: &ConstraintSet, contacts: &ContactSet) -> bool {
        self.slides.clear();
        let mut missing = false;
        for (id, c) in set.iter() {
            if c.kind != Kind::SlidingPoint || !set.is_active(id).unwrap_or(false) {
                continue;
            }
            missing |= !contacts.constraint_forces().iter().any(|(k, _)| *k == id);
            let [fid] = c.owns[..] else { continue };
            let Some(fv) = set.free().get(fid.0) else { continue };
            let Ok(curve) = bodies.curve(fv.body) else { continue };
            let f = contacts.constraint_force(id);
            let p2 = curve.eval(fv.value, 2);
            let k = -LAG_SAFETY * (p2[0] * f[0] + p2[1] * f[1] + p2[2] * f[2]);
            if k > 0.0 && k.is_finite() {
                self.slides.push(Slide { id: fid, k, v: fv.velocity });
            }
        }
        missing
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
