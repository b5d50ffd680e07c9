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
//!
//! Split by concern: this file holds the constants and the [`Guard`] with its check;
//! `energy.rs` the energy accounting (target work, stabilisation energy, power, floor);
//! `stable.rs` the stable-step estimate of the hint.

mod energy;
mod stable;

use crate::integrator::Integrator;

pub use energy::{extent, floor, power, stabilisation_energy, target_work, Targets, MAX_DENSE_ROWS};
pub use stable::{omega_max_sq, stable_timestep};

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
