//! The settings of a world's step, validated when set.

use crate::error::{self, Error, Result};
use crate::integrator::Integrator;
use crate::solver::{LinearSolver, SolverKind};

/// The default Baumgarte time constant, in time steps: `τ = 2 h`.
///
/// With semi-implicit Euler the constraint error obeys a linear map with
/// eigenvalues `λ² − (2 − 2r − r²) λ + (1 − 2r) = 0`, `r = h/τ`. The paper's
/// `τ = h` (`r = 1`) gives `(−1 ± √5)/2` and diverges; the map is stable for
/// `r < 0.83`. `r = ½` gives the eigenvalues `0` and `¾`: no oscillation, a
/// quarter of the error removed per step, and a wide margin.
pub const DEFAULT_TAU_STEPS: f64 = 2.0;
/// Largest stable `h/τ` for the integrator (see [`DEFAULT_TAU_STEPS`]).
pub const MAX_STABLE_RATIO: f64 = 0.83;
/// Default dimensionless inertia of the free variables (paper eq. 13).
pub const DEFAULT_EPSILON: f64 = 1e-3;

/// Time step, gravity and the solver's choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    h: f64,
    gravity: [f64; 3],
    /// The free variables' resolution (eq. 12 or 13).
    pub solver: SolverKind,
    epsilon: f64,
    tau: Option<f64>,
    /// How (*) is factored.
    pub linear: LinearSolver,
    /// The time integrator: explicit (semi-implicit Euler, the paper's) or linearly implicit.
    pub integrator: Integrator,
    /// Drift correction `β` of the implicit step (`L v⁺ + Ls σ̇⁺ = −β g/h`), in `(0, 1]`.
    drift: f64,
    /// Newton iterations of backward Euler per implicit step (1: the linearly implicit step).
    newton_iterations: usize,
    /// Newton stops when an iteration moves no control point (and no `h σ̇`) by more (m).
    newton_tolerance: f64,
}

/// Default Newton iterations of the implicit step: one (the linearly implicit step).
pub const DEFAULT_NEWTON_ITERATIONS: usize = 1;
/// Default Newton tolerance (m): a nanometre, far below any visible motion and above the
/// round-off of positions of order 1 m (1e-16 m) amplified by the condition of `H`.
pub const DEFAULT_NEWTON_TOLERANCE: f64 = 1e-9;

/// Default drift correction `β` of the implicit step: the linearised residual after the step
/// is `(1 − β) g`, so `β = 1` removes the whole residual each step (the error map is then
/// `g⁺ = O(h² |v|² |∂²g|)`; see `integrator/implicit/`).
pub const DEFAULT_DRIFT: f64 = 1.0;

impl Settings {
    /// Time step `h` and gravity `g`; `epsilon` solver, default `ε` and `τ`, automatic factorisation.
    pub fn new(h: f64, gravity: [f64; 3]) -> Result<Self> {
        Ok(Settings {
            h: check_timestep(h)?,
            gravity: error::finite3("gravity", gravity)?,
            solver: SolverKind::Epsilon,
            epsilon: DEFAULT_EPSILON,
            tau: None,
            linear: LinearSolver::Auto,
            integrator: Integrator::Explicit,
            drift: DEFAULT_DRIFT,
            newton_iterations: DEFAULT_NEWTON_ITERATIONS,
            newton_tolerance: DEFAULT_NEWTON_TOLERANCE,
        })
    }
    /// Time step `h`.
    pub fn timestep(&self) -> f64 {
        self.h
    }
    /// Change the time step (keeps an explicit `τ` stable or refuses).
    pub fn set_timestep(&mut self, h: f64) -> Result<()> {
        check_timestep(h)?;
        if let Some(tau) = self.tau {
            check_tau(tau, h)?;
        }
        self.h = h;
        Ok(())
    }
    /// Gravity.
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity
    }
    /// Change gravity.
    pub fn set_gravity(&mut self, g: [f64; 3]) -> Result<()> {
        self.gravity = error::finite3("gravity", g)?;
        Ok(())
    }
    /// Dimensionless `ε` of eq. 13.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    /// Change `ε` (`≥` [`EPSILON_MIN`]); the settings are unchanged on error.
    pub fn set_epsilon(&mut self, e: f64) -> Result<()> {
        error::positive("epsilon", e)?;
        if e < EPSILON_MIN {
            return Err(Error::arg(
                "epsilon",
                format!(
                    "{e:e} is below {EPSILON_MIN:e}: the free variables' rows are then weighted \
                     1/epsilon against the curve's, and their acceleration carries a relative \
                     round-off of u/epsilon > 1e-4 (the solve stops being finite near 1e-16); \
                     use solver=\"exact\" for the epsilon -> 0 limit"
                ),
            ));
        }
        self.epsilon = e;
        Ok(())
    }
    /// Baumgarte time constant `τ` in seconds (default `2 h`).
    pub fn tau(&self) -> f64 {
        self.tau.unwrap_or(DEFAULT_TAU_STEPS * self.h)
    }
    /// Set `τ` (`None`: follow the time step, `2 h`).
    pub fn set_tau(&mut self, tau: Option<f64>) -> Result<()> {
        if let Some(t) = tau {
            check_tau(t, self.h)?;
        }
        self.tau = tau;
        Ok(())
    }
}

/// Smallest accepted dimensionless `ε` (docs/epsilon-stability.md §5–6).
///
/// A small `ε` adds no stability bound to the explicit step (the sliding mode's inertia is
/// `ε_j + a ≈ (1 + ε)·|Ls|²/s̄`, not `ε_j`), but `σ̈ = Lsᵀλ/ε_j` is recovered from a component
/// of `λ` that is a fraction `ε` of the others: its relative round-off is `u/ε`
/// (`u = 1.1·10⁻¹⁶`). At `ε = 10⁻¹²` that is `1.1·10⁻⁴`; near `10⁻¹⁶` the solve is not finite.
pub const EPSILON_MIN: f64 = 1e-12;

impl Settings {
    /// Drift correction `β` of the implicit step.
    pub fn drift(&self) -> f64 {
        self.drift
    }
    /// Set `β` in `(0, 1]`: the implicit step's residual map `g⁺ = (1 − β) g` is a contraction
    /// for `β ∈ (0, 2)`; above 1 it overshoots (alternating sign), so `(0, 1]` is allowed.
    pub fn set_drift(&mut self, beta: f64) -> Result<()> {
        error::positive("drift", beta)?;
        if beta > 1.0 {
            return Err(Error::arg("drift", format!("must be in (0, 1], got {beta}")));
        }
        self.drift = beta;
        Ok(())
    }
}

impl Settings {
    /// Largest number of Newton iterations of the implicit step (`1`: linearly implicit).
    pub fn newton_iterations(&self) -> usize {
        self.newton_iterations
    }
    /// Set it, in `1..=100`; unchanged on error.
    pub fn set_newton_iterations(&mut self, k: usize) -> Result<()> {
        if !(1..=100).contains(&k) {
            return Err(Error::arg("newton_iterations", format!("must be in 1..=100, got {k}")));
        }
        self.newton_iterations = k;
        Ok(())
    }
    /// Newton tolerance (m): the largest move of a control point in the last iteration.
    pub fn newton_tolerance(&self) -> f64 {
        self.newton_tolerance
    }
    /// Set it (positive, finite); unchanged on error.
    pub fn set_newton_tolerance(&mut self, tol: f64) -> Result<()> {
        self.newton_tolerance = error::positive("newton_tolerance", tol)?;
        Ok(())
    }
}

/// Largest time step of any world, 1 s (the scene files' range, `scene/limits.py`). No body
/// of this engine is stable beyond it with the explicit integrator unless its stiffness over
/// mass is below 4 s⁻² (`h < 2/ω`); per-body bounds are checked when a body is added or the
/// step or integrator changes (`World::check_timestep`, [`crate::guard::stable_timestep`]).
pub const MAX_TIMESTEP: f64 = 1.0;

fn check_timestep(h: f64) -> Result<f64> {
    error::positive("timestep", h)?;
    if h > MAX_TIMESTEP {
        return Err(Error::arg(
            "timestep",
            format!(
                "{h:e} s is above the largest accepted step {MAX_TIMESTEP} s (a step cannot be stable beyond it \
                 for the bodies' stiffness and mass; the explicit limit is 2/omega_max)"
            ),
        ));
    }
    Ok(h)
}

fn check_tau(tau: f64, h: f64) -> Result<()> {
    error::positive("tau", tau)?;
    if h / tau >= MAX_STABLE_RATIO {
        return Err(Error::arg(
            "tau",
            format!(
                "{tau} is unstable with time step {h}: semi-implicit Euler needs timestep/tau < {MAX_STABLE_RATIO} \
                 (tau > {:.3e}); the default is 2·timestep",
                h / MAX_STABLE_RATIO
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_below_the_round_off_bound_is_refused_and_changes_nothing() {
        let mut s = Settings::new(1e-3, [0.0, 0.0, -9.81]).expect("settings");
        s.set_epsilon(EPSILON_MIN).expect("the bound itself is accepted");
        for e in [EPSILON_MIN / 2.0, 1e-16, 0.0, -1.0, f64::NAN] {
            let err = s.set_epsilon(e).expect_err("refused").to_string();
            assert!(err.contains("epsilon"), "{err}");
            assert_eq!(s.epsilon(), EPSILON_MIN, "a refused epsilon left the settings changed");
        }
    }
}
