//! The fully implicit option: Newton iterations of backward Euler with the constraint rows in
//! the same system (`Settings::newton_iterations > 1`).
//!
//! Backward Euler with the constraints holds, with `q⁺ = q + h v⁺`, `σ⁺ = σ + h σ̇⁺`:
//!
//! ```text
//! (1 + hγ) M v⁺ − M v − h f(q⁺) − L(q⁺, σ⁺)ᵀ Λ = 0
//! ε_j (σ̇⁺ − σ̇)_j − (Ls(q⁺, σ⁺)ᵀ Λ)_j = 0                     (epsilon; exact: Ls⁺ᵀ Λ = 0)
//! g(q⁺, σ⁺) = (1 − β) g(q, σ)                                  (drift β; β = 1: g⁺ = 0)
//! ```
//!
//! Newton's iterate `k` is `w^k = (v^k, σ̇^k)` at the state `q_k = q + h v^k`,
//! `σ_k = σ + h σ̇^k` (`w⁰ = 0`). Linearising `f(q⁺) ≈ f(q_k) − h K_k (v⁺ − v^k)` and
//! `g(x⁺) ≈ g_k + h J_k (w⁺ − w^k)` (`J = [L, Ls]` at the iterate) gives the linearly
//! implicit system of the parent module at the iterate, with two changes of its right-hand
//! sides:
//!
//! ```text
//! H_k v⁺ − L_kᵀ Λ = M v + h f(q_k) + h² K_k v^k             (H_k = (1 + hγ) M + h² K_k)
//! L_k v⁺ + Ls_k σ̇⁺ = J_k w^k − (g_k − (1 − β) g₀)/h
//! ```
//!
//! so iteration 0 is exactly the linearly implicit step, and a fixed point of the iteration
//! solves backward Euler. The term `h² K_k v^k` is `(H_k − (1 + hγ) M) v^k`, read from `H_k`
//! before it is factored. Newton stops when an iteration moves no control point by more than
//! the tolerance, `h max_i |v^{k+1}_i − v^k_i| < tol` (and the same for `h σ̇`), or after
//! `newton_iterations`.
//!
//! **Convergence.** Quadratic where `K_k` and `J_k` are the exact Jacobians: springs and
//! material in tension, straight rest shape at rest curvature, constraints linear in the state
//! (fixed points, fixed control points), `tests/test_implicit.py` (step norms 1e-1, 3e-3,
//! 7e-6, 3e-10, 5e-16 m). Linear otherwise, to the same solution: the projected Hessians
//! drop the compressive (spring, stretch) and `(κ − κ₀)·∂²κ` (bending) terms, and the
//! Jacobian leaves out the constraint curvature `Σ Λ_r ∇²g_r` of a sliding point (its `L`
//! depends on `σ`, its `Ls` on `q`). Measured: a compressed spring thread contracts by about
//! 0.45 per iteration, a material thread through a sliding ring (EI = 10⁻³ N·m²) by 0.9.

use super::ImplicitWs;
use crate::body::BodySet;
use crate::solver::{apply_row, Rows, Solution, SolverKind};
use crate::term::{FreeVarId, FreeVars};

/// The iterates and the start-of-step state of a Newton solve.
#[derive(Default)]
pub struct Newton {
    q0: Vec<Vec<[f64; 3]>>,
    /// Every live free variable: `(id, σ, σ̇)` at the start of the step.
    sigma0: Vec<(FreeVarId, f64, f64)>,
    vk: Vec<Vec<[f64; 3]>>,
    /// `σ̇^k` of the free variables of the rows.
    sdk: Vec<(FreeVarId, f64)>,
    /// `g` per raw row at the start of the step.
    g0: Vec<f64>,
    extra: Vec<[f64; 3]>,
    mv: Vec<[f64; 3]>,
    /// The step norms `h max |w^{k+1} − w^k|` of the last step's iterations.
    pub history: Vec<f64>,
}

impl Newton {
    /// Save the start-of-step state; the first iterate is `w⁰ = 0`.
    pub fn begin(&mut self, bodies: &BodySet, free: &FreeVars) {
        self.q0.resize_with(bodies.len(), Vec::new);
        self.vk.resize_with(bodies.len(), Vec::new);
        for ((b, q0), vk) in bodies.as_slice().iter().zip(&mut self.q0).zip(&mut self.vk) {
            q0.clear();
            q0.extend_from_slice(b.q());
            vk.clear();
            vk.resize(b.len(), [0.0; 3]);
        }
        self.sigma0.clear();
        self.sigma0.extend(free.iter().map(|(id, f)| (FreeVarId(id), f.value, f.velocity)));
        self.sdk.clear();
        self.history.clear();
    }

    /// `σ̇^k` of a free variable (0 before the first iteration).
    fn sigma_rate(&self, id: FreeVarId) -> f64 {
        self.sdk.iter().find(|(i, _)| *i == id).map_or(0.0, |x| x.1)
    }

    /// Move the bodies and free variables to the iterate `q_k = q + h v^k`, `σ_k = σ + h σ̇^k`
    /// (`σ_k` kept in `[0, 1]`, where the basis is defined; velocities stay those of the start).
    pub fn set_iterate(&self, bodies: &mut BodySet, free: &mut FreeVars, h: f64) {
        for ((b, q0), vk) in bodies.as_mut_slice().iter_mut().zip(&self.q0).zip(&self.vk) {
            let (q, _) = b.state_mut();
            for ((x, x0), v) in q.iter_mut().zip(q0).zip(vk) {
                *x = [x0[0] + h * v[0], x0[1] + h * v[1], x0[2] + h * v[2]];
            }
        }
        for &(id, s0, _) in &self.sigma0 {
            if let Some(f) = free.get_mut(id.0) {
                f.value = (s0 + h * self.sigma_rate(id)).clamp(0.0, 1.0);
            }
        }
    }

    /// Back to the start-of-step state (the step then advances from it with the last `w`).
    pub fn end(&self, bodies: &mut BodySet, free: &mut FreeVars) {
        for (b, q0) in bodies.as_mut_slice().iter_mut().zip(&self.q0) {
            b.state_mut().0.copy_from_slice(q0);
        }
        for &(id, s0, _) in &self.sigma0 {
            if let Some(f) = free.get_mut(id.0) {
                f.value = s0;
            }
        }
    }

    /// Add `h K_k v^k` to `forces` (so that the solve's `M v + h f` gains `h² K_k v^k`), with
    /// `h² K_k = H_k − (1 + hγ) M` of the assembled, not yet factored `H_k` (coupled bodies),
    /// (material curves and surfaces, springs), `h² (α K1 + β K2)` (curves) or `h² K`
    /// (surfaces) for the others.
    pub fn add_jacobian_term(&mut self, bodies: &BodySet, ws: &mut ImplicitWs, h: f64, forces: &mut [Vec<[f64; 3]>]) {
        for (b, body) in bodies.as_slice().iter().enumerate() {
            let vk = &self.vk[b];
            self.extra.clear();
            self.extra.resize(body.len(), [0.0; 3]);
            match (body, ws.hbands.get(b).and_then(Option::as_ref)) {
                (_, Some(band)) if ws.coupled[b] => {
                    band.mul3(vk, &mut self.extra);
                    self.mv.resize(body.len(), [0.0; 3]);
                    body.mass_mul3(vk, &mut self.mv, &mut ws.scratch);
                    let cm = 1.0 + h * body.damping();
                    for (e, m) in self.extra.iter_mut().zip(&self.mv) {
                        for a in 0..3 {
                            e[a] -= cm * m[a];
                        }
                    }
                }
                _ => {
                    body.stiffness_mul3(vk, &mut self.extra, &mut ws.scratch);
                    self.extra.iter_mut().flatten().for_each(|x| *x *= h * h);
                }
            }
            for (f, e) in forces[b].iter_mut().zip(&self.extra) {
                for a in 0..3 {
                    f[a] += e[a] / h;
                }
            }
        }
    }

    /// The rows' right-hand side at the iterate (module docs), replacing
    /// [`super::prepare`]'s: `e = J_k w^k − (g_k − (1 − β) g₀)/h (− Ls_k σ̇ for epsilon)`.
    /// On the first iteration `g₀ = g_k` is recorded and this is `prepare` exactly.
    pub fn prepare(&mut self, rows: &mut Rows, free: &FreeVars, solver: SolverKind, h: f64, beta: f64, first: bool) {
        if first {
            self.g0.clear();
            for g in &rows.groups {
                self.g0.extend_from_slice(&g.g_raw[..g.raw]);
            }
        }
        let mut at = 0;
        for g in &mut rows.groups {
            let nf = g.free.len();
            let w3 = 3 * g.terms.len();
            for r in 0..g.raw {
                let jw = if first {
                    0.0
                } else {
                    let lv = apply_row(&g.c_raw[r * w3..(r + 1) * w3], &g.terms, &rows.terms, &self.vk);
                    let ls: f64 = g.free.iter().enumerate().map(|(j, f)| g.ls[r * nf + j] * self.sigma_rate(*f)).sum();
                    lv + ls
                };
                let mut e = jw - (g.g_raw[r] - (1.0 - beta) * self.g0[at + r]) / h;
                if solver == SolverKind::Epsilon {
                    for (j, f) in g.free.iter().enumerate() {
                        e -= g.ls[r * nf + j] * free.get(f.0).expect("live free variable").velocity;
                    }
                }
                g.e_raw[r] = e;
                g.accel_raw[r] *= h;
            }
            at += g.raw;
        }
    }

    /// Take the new iterate `w^{k+1}` from the solution (`sol.acc`, `sol.sigma_acc` as for
    /// [`super::advance`]) and return the step norm `h max |w^{k+1} − w^k|`.
    pub fn record(&mut self, sol: &Solution, free: &FreeVars, solver: SolverKind, h: f64) -> f64 {
        let mut step: f64 = 0.0;
        for (vk, v) in self.vk.iter_mut().zip(&sol.acc) {
            for (a, b) in vk.iter_mut().zip(v) {
                for x in 0..3 {
                    step = step.max((b[x] - a[x]).abs());
                }
                *a = *b;
            }
        }
        for &(id, val) in &sol.sigma_acc {
            let f = free.get(id.0).expect("live free variable");
            let rate = match solver {
                SolverKind::Epsilon => f.velocity + val,
                SolverKind::Exact if f.held => f.velocity,
                SolverKind::Exact => val,
            };
            step = step.max((rate - self.sigma_rate(id)).abs());
            match self.sdk.iter_mut().find(|(i, _)| *i == id) {
                Some(x) => x.1 = rate,
                None => self.sdk.push((id, rate)),
            }
        }
        let norm = h * step;
        self.history.push(norm);
        norm
    }
}
