//! The divergence guard (issue 9 §2): a blow-up is caught where it starts, the world is rolled
//! back to the last state that was good, and the error names the quantity, its value, the
//! step and a hint (the largest stable explicit step for the current stiffness and mass).
//!
//! **Energy balance.** Over one step of either integrator, with `B(q)` the forces of
//! [`crate::force::accumulate`] (gravity, elasticity, springs, probes: all conservative, their
//! energies are in [`crate::force::energies`]), everything else that acts on the bodies
//! (constraint forces, with moving targets and Baumgarte terms; damping `−γ M q̇`; the implicit
//! step's `−h K v⁺`) does the work
//!
//! ```text
//! w = (q⁺ − q) · (M (v⁺ − v)/h − B(q)) = v⁺ · (M (v⁺ − v) − h B(q))       (one step)
//! ```
//!
//! since `M (v⁺ − v)/h` is the total force of the step. The energy `E = ½ v M v + U(q)` then
//! changes by `w` plus the integrator's error. Semi-implicit Euler does not conserve `E` but
//! the shadow energy `Ẽ = E + (h/2) v · B(q)` (exactly, for linear forces: for
//! `v⁺ = v + h M⁻¹ B(q)`, `q⁺ = q + h v⁺`, `B = −K q`, the quadratic form
//! `½ vᵀM v + ½ qᵀK q − (h/2) vᵀK q` is invariant). Near the stability edge `hω → 2` the true
//! `E` of a stable run swings by `(1 + hω/2)/(1 − hω/2)` (39× at `hω = 1.9`), while `Ẽ` stays
//! flat; an unstable mode (`hω > 2`, eigenvalue `< −1`) makes `Ẽ` grow geometrically. The
//! implicit step dissipates: its `E` only decreases but for `w`, and `Ẽ = E` there.
//!
//! **The check.** Every [`CHECK_EVERY`] steps the guard measures the excess
//!
//! ```text
//! X = Ẽ_n − Ẽ_ref − Σ w        (since the reference: the first check after any edit)
//! ```
//!
//! and flags the step when `X > ENERGY_TOLERANCE · S + floor` — or when the true energy
//! `E − Σ w` rose above its lowest value by more than `TRUE_ENERGY_TOLERANCE · S + floor`
//! (a linear instability keeps `Ẽ` constant, see [`TRUE_ENERGY_TOLERANCE`]), `S` the largest energy scale
//! seen at a passing check (kinetic + elastic + springs + probes + |ΔU_gravity|) or the
//! positive work put in so far, `floor` a round-off level ([`ROUND_OFF_SPEED`]). Non-finite
//! states are caught as before, and also rolled back to the last good state.
//!
//! **Rollback.** At every passing check the state before the step is kept; the two latest are
//! kept, and on a flag the world returns to the older of the two: at least [`CHECK_EVERY`]
//! steps before the last state that passed, so an unstable mode that had started to grow but
//! was still below the tolerance is thrown away with it.
//!
//! **Hint.** [`stable_timestep`]: `h_max = 2/ω_max`, `ω_max² ` the largest eigenvalue of
//! `M⁻¹K` (power iteration, `K = −∂B/∂q` by central differences of the forces at the current
//! state): `h_max ∝ √(m/k)`. For the implicit integrator only the forces that stay explicit
//! count (a curve's discrete springs; a surface's elasticity and cloth).

use crate::body::{Body, BodySet, Scratch};
use crate::constraint::ConstraintSet;
use crate::integrator::Integrator;
use crate::solver::rows::{Group, Rows};
use crate::solver::transform::Recover;
use crate::term::ConstraintId;

/// Steps after a reset (a new world, any edit) before the guard takes its reference: a scene
/// that starts off its constraints, or an edit that opens a residual, is pulled back by the
/// stabilisation within them (Baumgarte with `τ = 2h` removes a quarter of `g` per step: 10 %
/// is left after 8), and that transient's energy is not judged (the stabilisation-energy
/// estimate of [`stabilisation_energy`] uses `diag M`, and is low by up to 10× on the
/// registry's test scenes). A non-finite state in them is still caught.
pub const SETTLE_STEPS: u64 = 8;
/// Steps between two energy checks (each check costs one energy evaluation and one snapshot
/// copy, about a force evaluation; at 8 the overhead is within 3 %, see `bench/RESULTS.md`).
pub const CHECK_EVERY: u64 = 8;
/// Largest accepted unexplained energy, as a fraction of the energy scale `S`. Stable runs of
/// the shipped scenes and of the edge sweep (`tests/test_divergence.py`) stay below 0.02 `S`
/// (measured there); a growing mode passes 0.25 `S` within a few checks of its start.
pub const ENERGY_TOLERANCE: f64 = 0.5;
/// Largest accepted growth of the true energy `E − Σ w` above its lowest value, as a fraction
/// of the scale `S`. The shadow energy `Ẽ` is invariant under semi-implicit Euler for linear
/// forces whether the step is stable or not (for `hω > 2` its quadratic form is indefinite and
/// the orbit runs off along a hyperbola of constant `Ẽ`), so a linear instability is seen by
/// the true energy, which it makes grow geometrically; a stable run's true energy swings by
/// `(1 + hω/2)/(1 − hω/2)` per mode: by 2c/(1 + c) of its largest value, `c = hω/2`, which
/// is 0.57 for a randomly deformed curve stepped at 0.4 of its limit (measured 0.53 S in
/// `tests/test_bodies.py`), hence the whole scale `S`.
pub const TRUE_ENERGY_TOLERANCE: f64 = 1.0;
/// Round-off floor of the check: the kinetic energy of every body moving at
/// `ROUND_OFF_SPEED × its size` per second (1e-6 /s; a body at rest has an energy of 1e-30 J
/// made of round-off, which no relative tolerance can judge).
pub const ROUND_OFF_SPEED: f64 = 1e-6;
/// Power iterations of [`stable_timestep`] (the Rayleigh quotient converges as the square of
/// the eigenvector; 60 iterations from an alternating start give `ω_max²` to < 1 % on chains
/// of 10–200 points, measured against a dense eigen-solve in `tests/test_divergence.py`).
pub const POWER_ITERATIONS: usize = 60;
/// Work bound of [`omega_max_sq`]: at most `POWER_WORK / n` iterations (but 8) on a body of
/// `n` control points, so that a 10⁶-point body costs 16 force evaluations, not 120.
pub const POWER_WORK: usize = 200_000;
/// Stability limit `h ω_max < 2` of semi-implicit Euler (and of the forces the implicit step
/// keeps explicit): eigenvalues `μ` of its map satisfy `μ² − (2 − h²ω²) μ + 1 = 0`.
pub const EXPLICIT_LIMIT: f64 = 2.0;

/// The energy accounting of the guard between two edits of the world.
#[derive(Clone, Debug, Default)]
struct Reference {
    /// Smallest `Ẽ − Σ w` at a passing check.
    low: f64,
    /// Smallest `E − Σ w` (the true energy) at a passing check.
    low_true: f64,
    /// Gravity energy at the reference.
    gravity: f64,
    /// Work `Σ w` of the moving targets since the reference, and its positive part.
    work: f64,
    work_pos: f64,
    /// Largest energy scale at a passing check.
    scale: f64,
    /// Round-off floor.
    floor: f64,
}

/// What a failed check reports.
#[derive(Clone, Debug)]
pub struct Verdict {
    /// The unexplained energy `X` (J).
    pub excess: f64,
    /// The allowed `ENERGY_TOLERANCE · S + floor` (J).
    pub allowed: f64,
    /// The energy that decided (`Ẽ` or `E`, J).
    pub energy: f64,
    /// `Σ w` since the reference.
    pub work: f64,
}

/// Divergence guard state of a world (see the module docs).
#[derive(Clone, Debug)]
pub struct Guard {
    /// Whether the energy check runs (the non-finite check always does).
    pub enabled: bool,
    reference: Option<Reference>,
    /// Steps since the reference.
    steps: u64,
    /// Work since the last check (added into the reference at the check).
    pending_work: f64,
    pending_pos: f64,
    /// The last two states that passed a check, oldest first.
    good: Vec<crate::world::State>,
    /// Steps still to run before the reference is taken (after a reset).
    settle: u64,
    /// The probes' energy before an edit of the probes since the last step (see
    /// `World::note_probe_edit`).
    pub probe_before: Option<f64>,
}

impl Default for Guard {
    fn default() -> Self {
        Guard {
            enabled: true,
            reference: None,
            steps: 0,
            pending_work: 0.0,
            pending_pos: 0.0,
            good: Vec::new(),
            probe_before: None,
            settle: SETTLE_STEPS,
        }
    }
}

impl Guard {
    /// Forget the reference and the good states (after any edit of the world: energy may jump,
    /// snapshots may no longer fit).
    pub fn reset(&mut self) {
        self.reference = None;
        self.steps = 0;
        self.pending_work = 0.0;
        self.pending_pos = 0.0;
        self.good.clear();
        self.probe_before = None;
        self.settle = SETTLE_STEPS;
    }
    /// Work done from outside between steps (an edit of the probes): counted, no step.
    pub fn add_external(&mut self, w: f64) {
        self.pending_work += w;
        self.pending_pos += w.max(0.0);
    }
    /// Whether the coming step starts at a checked state.
    pub fn due(&self) -> bool {
        self.enabled && self.settle == 0 && (self.reference.is_none() || self.steps % CHECK_EVERY == 0)
    }
    /// Add the work of one step's moving targets ([`target_work`]).
    pub fn add_work(&mut self, w: f64) {
        self.settle = self.settle.saturating_sub(1);
        self.steps += 1;
        self.pending_work += w;
        self.pending_pos += w.max(0.0);
    }
    /// Whether the reference is taken (the round-off floor is only needed to take it).
    pub fn has_reference(&self) -> bool {
        self.reference.is_some()
    }
    /// The last good state (the older of the two kept), if any.
    pub fn last_good(&self) -> Option<&crate::world::State> {
        self.good.first()
    }

    /// Judge the state `pre` before the step just taken: `e` its energies
    /// `(kinetic, gravity, elastic, springs, probes)`, `vdotb = v · B(q)` at it, `h` the step,
    /// `floor` the round-off floor of the bodies ([`floor`]), `stab` the stabilisation energy
    /// at it ([`stabilisation_energy`]), `w_step` the target work of the step just taken
    /// ([`target_work`]; the caller adds the work of unchecked steps with [`Guard::add_work`]).
    /// On a pass, `pre` becomes a good state.
    ///
    /// `D = Ẽ − Σ w` can only fall (damping, the implicit step's dissipation, a released
    /// constraint) but for the integrator's error; the check is `D − min D ≤ tol · S + floor`.
    #[allow(clippy::too_many_arguments)]
    pub fn check(
        &mut self,
        pre: crate::world::State,
        e: [f64; 5],
        vdotb: f64,
        stab: f64,
        w_step: f64,
        h: f64,
        integrator: Integrator,
        floor: f64,
    ) -> Result<(), Verdict> {
        self.steps += 1;
        let total: f64 = e.iter().sum::<f64>() + stab;
        let shadow = match integrator {
            Integrator::Explicit => total + 0.5 * h * vdotb,
            Integrator::Implicit => total,
        };
        let Some(r) = self.reference.as_mut() else {
            let scale = e[0] + e[2] + e[3] + e[4] + stab;
            self.reference = Some(Reference {
                low: shadow,
                low_true: total,
                gravity: e[1],
                scale,
                floor,
                work: w_step,
                work_pos: w_step.max(0.0),
            });
            self.steps = 1;
            self.pending_work = 0.0;
            self.pending_pos = 0.0;
            self.good.clear();
            self.good.push(pre);
            return Ok(());
        };
        // The work of the steps since the last check and of the step just taken (the residual
        // its target moves opened is in `stab` already).
        r.work += self.pending_work + w_step;
        r.work_pos += self.pending_pos + w_step.max(0.0);
        self.pending_work = 0.0;
        self.pending_pos = 0.0;
        let d = shadow - r.work;
        let d_true = total - r.work;
        let scale = r.scale.max(r.work_pos);
        let allowed = ENERGY_TOLERANCE * scale + r.floor;
        let allowed_true = TRUE_ENERGY_TOLERANCE * scale + r.floor;
        // The larger of the two excesses relative to its allowance decides.
        let (excess, allowed, energy) = if (d_true - r.low_true) * allowed > (d - r.low) * allowed_true {
            (d_true - r.low_true, allowed_true, total)
        } else {
            (d - r.low, allowed, shadow)
        };
        if excess.is_nan() || excess > allowed || !shadow.is_finite() {
            return Err(Verdict { excess, allowed, energy, work: r.work });
        }
        r.low = r.low.min(d);
        r.low_true = r.low_true.min(d_true);
        let scale = e[0] + e[2] + e[3] + e[4] + stab + (e[1] - r.gravity).abs();
        r.scale = r.scale.max(scale);
        if self.good.len() == 2 {
            self.good.remove(0);
        }
        self.good.push(pre);
        Ok(())
    }
}

/// The previous step's target of each constraint slot: `(id, step, target)`.
pub type Targets = Vec<Option<(ConstraintId, u64, [f64; 3])>>;

/// The work done on the bodies and free variables by the constraints' moving targets over the
/// step whose rows and multipliers are `rows`, `lambda`: a constraint
/// `g = D (Σ_t sign_t P_t − A)` held at `g = 0` while its target `A` moves applies the force
/// `R = Σ_r λ_r d_r` (`d_r` the rows of `D`: the force on the bodies is `C_rawᵀ λ`) at points
/// whose signed sum moves with `A`, so its power is `R · Ȧ` and over the step
/// `w = Σ_r λ_r d_r · ΔA` (`ΔA` the target's change since the previous step). A fixed target
/// does no work (ideal, frictionless constraints); links between bodies have no target and
/// only move energy between bodies. `lambda_scale` is 1 for forces (explicit step) and `1/h`
/// for impulses (implicit step). The residual a move opens or closes changes the
/// stabilisation energy ([`stabilisation_energy`], rate `inv_tau2`) by
/// `½ (g_new² − g_old²)/(τ² (L M⁻¹ Lᵀ)_rr)`: that is the target's doing too, and is counted
/// with its work. `prev` keeps the targets for the next step; `step` numbers
/// the steps (a target last seen before the previous step counts as not moved).
pub fn target_work(
    set: &ConstraintSet,
    rows: &Rows,
    lambda: &[f64],
    lambda_scale: f64,
    inv_tau2: f64,
    prev: &mut Targets,
    step: u64,
) -> f64 {
    let mut w = 0.0;
    for g in &rows.groups {
        let lam = &lambda[g.row0..g.row0 + g.nrows];
        let raw_owned;
        let lam_raw: &[f64] = match g.recover {
            Recover::Epsilon { .. } => lam,
            Recover::Exact { .. } => {
                raw_owned = g.raw_lambda(lam);
                &raw_owned
            }
        };
        let mut r = 0;
        let mut moved = false;
        let mut g_old = Vec::new();
        for &id in &g.constraints {
            let Ok(c) = set.get(id) else { continue };
            let slot = id.0.slot();
            if prev.len() <= slot {
                prev.resize(slot + 1, None);
            }
            let dx = match prev[slot] {
                Some((pid, ps, a)) if pid == id && ps + 1 == step => {
                    [c.target[0] - a[0], c.target[1] - a[1], c.target[2] - a[2]]
                }
                _ => [0.0; 3],
            };
            prev[slot] = Some((id, step, c.target));
            for d in &c.dirs {
                let ddx = d[0] * dx[0] + d[1] * dx[1] + d[2] * dx[2];
                if let (Some(l), Some(gr)) = (lam_raw.get(r), g.g_raw.get(r)) {
                    w += lambda_scale * l * ddx;
                    // The residual before the move: g_old = g_new + d·ΔA.
                    g_old.push(gr + ddx);
                    moved |= ddx != 0.0;
                }
                r += 1;
            }
        }
        if moved && g_old.len() == g.g_raw.len() {
            w += inv_tau2 * (group_energy(g, &g.g_raw) - group_energy(g, &g_old));
        }
    }
    w
}

/// `½ xᵀ S⁻¹ x` for the raw-row vector `x` of group `g`, `S` the inverse effective mass of
/// its rows in (*): the bodies' part `L M⁻¹ Lᵀ` (estimated by its diagonal with `diag M`,
/// `Group::s_rows`) plus the free variables' `Σ_j Ls_j Ls_jᵀ / ε_j` (eq. 13: their inertia
/// `ε_j`; `Group::d`, with `δ I`). A residual along `Ls` is closed by a free variable of
/// little inertia and stores little. With the exact solver (`ε → 0`) only the rows `Nᵀ`
/// orthogonal to `Ls` carry inertia (`D = δ I` there): `½ Σ_k (N_kᵀ x)² / (N_kᵀ diag(s) N_k)`.
fn group_energy(g: &Group, x: &[f64]) -> f64 {
    let raw = g.raw.min(x.len()).min(g.s_rows.len());
    match &g.recover {
        Recover::Epsilon { .. } if g.d.len() == raw * raw && raw <= MAX_DENSE_ROWS => {
            // S = diag(s) + D, Cholesky in place (raw is small: the rows of one group).
            let mut a = g.d.clone();
            for r in 0..raw {
                a[r * raw + r] += g.s_rows[r];
            }
            for c in 0..raw {
                for k in 0..c {
                    let l = a[c * raw + k];
                    for r in c..raw {
                        a[r * raw + c] -= a[r * raw + k] * l;
                    }
                }
                let p = a[c * raw + c];
                if p.is_nan() || p <= 0.0 {
                    return 0.0;
                }
                let sp = p.sqrt();
                for r in c..raw {
                    a[r * raw + c] /= sp;
                }
            }
            // ½ |L⁻¹ x|².
            let mut y = x[..raw].to_vec();
            for r in 0..raw {
                for k in 0..r {
                    y[r] -= a[r * raw + k] * y[k];
                }
                y[r] /= a[r * raw + r];
            }
            0.5 * y.iter().map(|v| v * v).sum::<f64>()
        }
        Recover::Epsilon { .. } => {
            (0..raw).filter(|&r| g.s_rows[r] > 0.0).map(|r| 0.5 * x[r] * x[r] / (g.s_rows[r] + g.d[r * raw + r])).sum()
        }
        Recover::Exact { n, .. } => {
            let mut u = 0.0;
            for k in 0..g.nrows {
                let col = &n[k * raw..(k + 1) * raw];
                let nx: f64 = col.iter().zip(x).map(|(a, b)| a * b).sum();
                let ns: f64 = col.iter().zip(&g.s_rows).map(|(a, b)| a * a * b).sum();
                if ns > 0.0 {
                    u += 0.5 * nx * nx / ns;
                }
            }
            u
        }
    }
}

/// Largest group (raw rows) whose stabilisation energy uses the full `S`; beyond it, its
/// diagonal (a group is the rows of constraints sharing free variables: a few in practice).
pub const MAX_DENSE_ROWS: usize = 48;

/// The energy of the constraint stabilisation: Baumgarte's `g̈ + (2/τ) ġ + (1/τ²) g = 0`
/// (eq. 8) is a spring–damper on the rows `g`, of effective mass `S⁻¹` (see
/// [`group_energy`]: bodies and free variables) and stiffness `S⁻¹/τ²`; a residual `g`
/// stores `½ gᵀ S⁻¹ g / τ²`, which the constraint force turns into motion when it closes it
/// (a scene that starts off its constraints gains that energy), and a residual that grows
/// costs it. `inv_tau2` is `1/τ²` (explicit step) or `(β/h)²` (implicit step: it closes the
/// fraction `β` of `g` in one step). Called after the transform (the free variables' `ε_j`).
pub fn stabilisation_energy(rows: &Rows, inv_tau2: f64) -> f64 {
    rows.groups.iter().map(|g| inv_tau2 * group_energy(g, &g.g_raw)).sum()
}

/// `Σ v · B(q)` of every body (for the shadow energy).
pub fn power(bodies: &BodySet, forces: &[Vec<[f64; 3]>]) -> f64 {
    let mut p = 0.0;
    for (b, f) in bodies.as_slice().iter().zip(forces) {
        for (v, fi) in b.qd().iter().zip(f) {
            p += v[0] * fi[0] + v[1] * fi[1] + v[2] * fi[2];
        }
    }
    p
}

/// Round-off floor of the energy check: `½ Σ_b m_b (ROUND_OFF_SPEED · L_b)²`, `m_b = 1ᵀM1`
/// the body's mass and `L_b` the diagonal of its control points' bounding box.
pub fn floor(bodies: &BodySet) -> f64 {
    let mut scratch = Scratch::default();
    let mut total = 0.0;
    for b in bodies.as_slice() {
        let ones = vec![[1.0, 0.0, 0.0]; b.len()];
        let mut m1 = vec![[0.0; 3]; b.len()];
        b.mass_mul3(&ones, &mut m1, &mut scratch);
        let mass: f64 = m1.iter().map(|x| x[0]).sum();
        let l = extent(b.q());
        total += 0.5 * mass * (ROUND_OFF_SPEED * l).powi(2);
    }
    total
}

/// Diagonal of the bounding box of `q`.
pub fn extent(q: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in q {
        for x in 0..3 {
            lo[x] = lo[x].min(p[x]);
            hi[x] = hi[x].max(p[x]);
        }
    }
    (0..3).map(|x| (hi[x] - lo[x]).powi(2)).sum::<f64>().sqrt()
}

/// The forces whose stiffness bounds the step of `integrator`: all of `B` for the explicit one;
/// for the implicit one, those it keeps explicit: none of a curve (its energies, springs and
/// material are linearised, `integrator::implicit`), everything of a surface but its material
/// (conservative: its cloth stays explicit; its material is linearised). Gravity is left out (it has no stiffness).
fn stiff_forces(body: &Body, integrator: Integrator, f: &mut [[f64; 3]], scratch: &mut Scratch) {
    match (body, integrator) {
        (Body::Curve(_), Integrator::Implicit) => f.iter_mut().for_each(|x| *x = [0.0; 3]),
        // A surface's material is linearised; the rest as before.
        (Body::Surface(s), Integrator::Implicit) => s.explicit_forces_of_implicit_step(f, &mut scratch.flat),
        _ => body.forces([0.0; 3], f, scratch),
    }
}

/// `ω_max²` of `M⁻¹K` for `body` at its current state, `K = −∂B/∂q` of the forces that
/// bound `integrator`'s step (central differences, displacement `1e-7 ×` the body's size), by
/// power iteration. The body's state is restored exactly.
pub fn omega_max_sq(body: &mut Body, integrator: Integrator) -> f64 {
    let n = body.len();
    if n == 0 {
        return 0.0;
    }
    let q0 = body.q().to_vec();
    let size = extent(&q0).max(q0.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()))).max(1e-3);
    let mut scratch = Scratch::default();
    // The highest mode of chains and grids alternates in sign; a slightly irregular
    // alternating start is close to it and never orthogonal to it.
    let mut x: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            let t = i as f64;
            [s * (1.0 + 0.3 * (0.7 * t).sin()), s * (1.0 + 0.3 * (1.3 * t).cos()), s * (0.8 + 0.2 * (0.37 * t).sin())]
        })
        .collect();
    let (mut fp, mut fm, mut mx) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    let mut lambda = 0.0f64;
    // Bounded work on very large bodies (each iteration is two force evaluations).
    let iterations = POWER_ITERATIONS.min((POWER_WORK / n).max(8));
    for _ in 0..iterations {
        let norm = x.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        if !(norm > 0.0 && norm.is_finite()) {
            break;
        }
        x.iter_mut().flatten().for_each(|v| *v /= norm);
        let eps = 1e-7 * size;
        for (sign, out) in [(1.0, &mut fp), (-1.0, &mut fm)] {
            {
                let (q, _) = body.state_mut();
                for ((qi, q0i), xi) in q.iter_mut().zip(&q0).zip(&x) {
                    for a in 0..3 {
                        qi[a] = q0i[a] + sign * eps * xi[a];
                    }
                }
            }
            stiff_forces(body, integrator, out, &mut scratch);
        }
        // K x = −(B(q + εx) − B(q − εx)) / 2ε.
        let kx: Vec<[f64; 3]> =
            fp.iter().zip(&fm).map(|(a, b)| std::array::from_fn(|k| -(a[k] - b[k]) / (2.0 * eps))).collect();
        body.mass_mul3(&x, &mut mx, &mut scratch);
        let xkx: f64 = x.iter().zip(&kx).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum();
        let xmx: f64 = x.iter().zip(&mx).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum();
        lambda = lambda.max(xkx / xmx);
        let mut flat: Vec<f64> = kx.iter().flatten().copied().collect();
        body.mass_solve_rows(&mut flat, 3);
        for (xi, c) in x.iter_mut().zip(flat.chunks_exact(3)) {
            *xi = [c[0], c[1], c[2]];
        }
    }
    body.state_mut().0.clone_from(&q0);
    if lambda.is_finite() {
        lambda.max(0.0)
    } else {
        f64::INFINITY
    }
}

/// The largest stable step of `integrator` for `body` (`EXPLICIT_LIMIT / ω_max`), infinite
/// when no force bounds it.
pub fn stable_timestep(body: &mut Body, integrator: Integrator) -> f64 {
    let w2 = omega_max_sq(body, integrator);
    if w2 > 0.0 {
        EXPLICIT_LIMIT / w2.sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;
    use crate::body::{Curve, CurveParams};

    fn rope(stretch: f64, mass: f64) -> Body {
        let n = 12;
        let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
        let params = CurveParams { mass, stretch, bend: 0.0, damping: 0.0 };
        Body::Curve(Box::new(Curve::new(Basis::bspline(n, 3).expect("basis"), q, params, None).expect("curve")))
    }

    #[test]
    fn the_stable_step_scales_as_sqrt_m_over_k() {
        let h = stable_timestep(&mut rope(10.0, 0.1), Integrator::Explicit);
        let h4k = stable_timestep(&mut rope(40.0, 0.1), Integrator::Explicit);
        let h4m = stable_timestep(&mut rope(10.0, 0.4), Integrator::Explicit);
        // Linear forces (α K1), the same start vector: the ratios are exact to round-off of
        // the central differences (relative 1e-7 displacement: ~1e-9).
        assert!((h4k / h - 0.5).abs() < 1e-6, "{h4k} / {h}");
        assert!((h4m / h - 2.0).abs() < 1e-6, "{h4m} / {h}");
        // The implicit step takes α K1 implicitly: no bound from it.
        assert_eq!(stable_timestep(&mut rope(10.0, 0.1), Integrator::Implicit), f64::INFINITY);
    }

    #[test]
    fn the_shadow_energy_of_semi_implicit_euler_is_invariant_for_linear_forces() {
        // v⁺ = v − h ω² x, x⁺ = x + h v⁺: E + (h/2) v·B(x) is constant, stable (hω = 1.9) or not
        // (hω = 2.1: the true energy grows, which is why the guard also watches it).
        for (hw, grows) in [(1.9, false), (2.1, true)] {
            let (w, h) = (1.0, hw);
            let (mut x, mut v) = (1.0f64, 0.0f64);
            let shadow = |x: f64, v: f64| 0.5 * v * v + 0.5 * w * w * x * x + 0.5 * h * v * (-w * w * x);
            let s0 = {
                v -= h * w * w * x;
                x += h * v;
                shadow(x, v)
            };
            let mut e_max = 0.0f64;
            for _ in 0..40 {
                v -= h * w * w * x;
                x += h * v;
                let s = shadow(x, v);
                assert!((s - s0).abs() <= 1e-9 * s0.abs().max(1.0) * (1.0 + x.abs() * v.abs()), "{s} vs {s0}");
                e_max = e_max.max(0.5 * v * v + 0.5 * w * w * x * x);
            }
            assert_eq!(e_max > 1e3, grows, "hω = {hw}: largest energy {e_max}");
        }
    }
}
