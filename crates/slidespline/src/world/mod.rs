//! The world: a facade over a body set, a constraint set (with the free variables), the
//! probes, the settings and the step pipeline ([`crate::pipeline`]); plus energies and
//! snapshots.
//!
//! Split by concern: this file holds the world itself, its settings and clock, its bodies and
//! the checks of time step and linear solver; `constraints.rs` the constraints and obstacles,
//! `probes.rs` the probes, `state.rs` [`State`], energies and snapshots, `step.rs` the dynamics.

mod constraints;
mod probes;
mod state;
mod step;

use crate::arena::Arena;
use crate::basis::Basis;
use crate::body::{Body, BodySet, Curve, CurveParams, MassSpec, Surface, SurfaceParams};
use crate::constraint::ConstraintSet;
use crate::contact::ContactSet;
use crate::error::{self, Error, Result};
use crate::force::material::{surface::SurfaceMaterialParams, MaterialParams};
use crate::force::{probe::Probe, springs::SpringParams};
use crate::guard::{self, Guard};
use crate::integrator::Integrator;
use crate::pipeline::Workspace;
use crate::settings::Settings;
use crate::solver::LinearSolver;
use crate::term::{BodyId, ConstraintId};
use crate::ClothParams;

pub use crate::integrator::explicit::BodyState;
pub use crate::settings::{DEFAULT_EPSILON, DEFAULT_TAU_STEPS, MAX_STABLE_RATIO};

pub use state::State;

/// A simulation world.
pub struct World {
    settings: Settings,
    time: f64,
    bodies: BodySet,
    constraints: ConstraintSet,
    probes: Arena<Probe>,
    conflicts: Vec<ConstraintId>,
    ws: Workspace,
    contacts: ContactSet,
    guard: Guard,
    timestep_check: bool,
    warnings: Vec<String>,
}

impl World {
    /// A world with time step `h` and gravity `g`.
    pub fn new(h: f64, gravity: [f64; 3]) -> Result<Self> {
        Ok(World {
            settings: Settings::new(h, gravity)?,
            time: 0.0,
            bodies: BodySet::default(),
            constraints: ConstraintSet::default(),
            probes: Arena::default(),
            conflicts: Vec::new(),
            ws: Workspace::default(),
            contacts: ContactSet::default(),
            guard: Guard::default(),
            timestep_check: true,
            warnings: Vec::new(),
        })
    }

    // ---- settings and clock ---------------------------------------------------------------

    /// Time step, gravity, solver choices.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// The settings, to change (each setter validates). [`World::set_timestep`] and
    /// [`World::set_integrator`] also check the step against the bodies' stiffness and mass.
    pub fn settings_mut(&mut self) -> &mut Settings {
        self.guard.reset();
        &mut self.settings
    }
    /// Change the time step (refused above [`crate::settings::MAX_TIMESTEP`]); a step that
    /// cannot be stable for the bodies with the current integrator ([`World::check_timestep`])
    /// is accepted with a warning naming `timestep` ([`World::take_warnings`]).
    pub fn set_timestep(&mut self, h: f64) -> Result<()> {
        let mut s = self.settings;
        s.set_timestep(h)?;
        self.warn_timestep(h, self.settings.integrator);
        self.guard.reset();
        self.settings = s;
        Ok(())
    }
    /// Change the integrator; a time step that cannot be stable with it for the bodies gives
    /// a warning naming `timestep`.
    pub fn set_integrator(&mut self, integrator: Integrator) -> Result<()> {
        if check_linear_solver(integrator, self.settings.linear).is_err() {
            return Err(Error::arg(
                "integrator",
                format!(
                    "'{}' cannot use linear_solver='{}' (set linear_solver to 'auto', 'schur' or 'kkt' first)",
                    integrator.name(),
                    self.settings.linear.name()
                ),
            ));
        }
        self.warn_timestep(self.settings.timestep(), integrator);
        self.guard.reset();
        self.settings.integrator = integrator;
        Ok(())
    }
    /// Change how system (*) is factored; refused (world unchanged) for a value the world's
    /// integrator cannot use ([`check_linear_solver`]).
    pub fn set_linear_solver(&mut self, linear: LinearSolver) -> Result<()> {
        check_linear_solver(self.settings.integrator, linear)?;
        self.settings.linear = linear;
        Ok(())
    }
    /// Warnings given since the last call (a time step beyond the bodies' stability limit:
    /// the step is kept, as tests of one step and studies of the limit need it; the divergence
    /// guard then catches the blow-up where it starts).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }
    fn warn_timestep(&mut self, h: f64, integrator: Integrator) {
        if let Err(e) = self.check_timestep(h, integrator) {
            self.warnings.push(e.to_string());
        }
    }
    /// The largest stable step of `integrator` for the bodies at their current state
    /// (`2/ω_max`, [`guard::stable_timestep`]; infinite when no force bounds it).
    pub fn stable_timestep(&mut self, integrator: Integrator) -> f64 {
        self.bodies
            .as_mut_slice()
            .iter_mut()
            .map(|b| guard::stable_timestep(b, integrator))
            .fold(f64::INFINITY, f64::min)
    }
    /// Refuse a time step `h` that cannot be stable with `integrator` for the bodies.
    pub fn check_timestep(&mut self, h: f64, integrator: Integrator) -> Result<()> {
        if !self.timestep_check {
            return Ok(());
        }
        for (k, b) in self.bodies.as_mut_slice().iter_mut().enumerate() {
            check_body_timestep(h, integrator, b, k)?;
        }
        Ok(())
    }
    /// Whether a time step beyond the bodies' stability limit gives a warning when it is set, a
    /// body is added or the integrator changes (default on).
    pub fn timestep_check(&self) -> bool {
        self.timestep_check
    }
    /// Turn the set-time warning on or off.
    pub fn set_timestep_check(&mut self, on: bool) {
        self.timestep_check = on;
    }
    /// Whether the divergence guard's energy check runs ([`crate::guard`]; default on).
    pub fn divergence_check(&self) -> bool {
        self.guard.enabled
    }
    /// Turn the divergence guard's energy check on or off (non-finite states are always caught).
    pub fn set_divergence_check(&mut self, on: bool) {
        self.guard.reset();
        self.guard.enabled = on;
    }
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Set the clock (e.g. when a saved scene is loaded); nothing in the dynamics depends on it.
    pub fn set_time(&mut self, t: f64) -> Result<()> {
        self.time = error::non_negative("time", t)?;
        Ok(())
    }
    /// Number of symbolic analyses done by the sparse KKT path so far (pattern changes).
    pub fn kkt_analyses(&self) -> usize {
        self.ws.kkt_analyses()
    }
    /// The Newton step norms (m) of the last implicit step with `newton_iterations > 1`.
    pub fn newton_history(&self) -> &[f64] {
        self.ws.newton_history()
    }

    // ---- bodies ---------------------------------------------------------------------------

    /// Add a curve; returns its id.
    pub fn add_curve(
        &mut self,
        basis: Basis,
        q: Vec<[f64; 3]>,
        params: CurveParams,
        springs: Option<SpringParams>,
    ) -> Result<BodyId> {
        self.push_body(Body::Curve(Box::new(Curve::new(basis, q, params, springs)?)))
    }
    /// Push a body, with a warning if the time step cannot be stable for it
    /// ([`World::check_timestep`]).
    fn push_body(&mut self, mut body: Body) -> Result<BodyId> {
        if self.timestep_check {
            if let Err(e) =
                check_body_timestep(self.settings.timestep(), self.settings.integrator, &mut body, self.bodies.len())
            {
                self.warnings.push(e.to_string());
            }
        }
        self.guard.reset();
        Ok(self.bodies.push(body))
    }
    /// Add a curve with a physical material (rest shape = `q`; see
    /// [`crate::force::material`]); returns its id.
    pub fn add_material_curve(
        &mut self,
        basis: Basis,
        q: Vec<[f64; 3]>,
        params: CurveParams,
        springs: Option<SpringParams>,
        mass: MassSpec,
        material: MaterialParams,
    ) -> Result<BodyId> {
        let c = Curve::with_material(basis, q, params, springs, mass, material)?;
        self.push_body(Body::Curve(Box::new(c)))
    }
    /// Add a surface on bases `bu × bv` through the control grid `q` (row by row); returns its id.
    pub fn add_surface(
        &mut self,
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
    ) -> Result<BodyId> {
        self.push_body(Body::Surface(Box::new(Surface::new(bu, bv, q, params, cloth)?)))
    }
    /// Add a surface with a physical material (rest shape = `q`; see
    /// [`crate::force::material::surface`]); returns its id.
    #[allow(clippy::too_many_arguments)]
    pub fn add_material_surface(
        &mut self,
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
        mass: MassSpec,
        material: SurfaceMaterialParams,
    ) -> Result<BodyId> {
        let s = Surface::with_material(bu, bv, q, params, cloth, mass, material)?;
        self.push_body(Body::Surface(Box::new(s)))
    }
    /// The bodies.
    pub fn bodies(&self) -> &BodySet {
        &self.bodies
    }
    /// A body by id.
    pub fn body(&self, id: BodyId) -> Result<&Body> {
        self.bodies.get(id)
    }
    /// A curve by id.
    pub fn curve(&self, id: BodyId) -> Result<&Curve> {
        self.bodies.curve(id)
    }
    /// A curve by id, mutable.
    pub fn curve_mut(&mut self, id: BodyId) -> Result<&mut Curve> {
        self.guard.reset();
        self.bodies.curve_mut(id)
    }
    /// A surface by id.
    pub fn surface(&self, id: BodyId) -> Result<&Surface> {
        self.bodies.surface(id)
    }
    /// A surface by id, mutable.
    pub fn surface_mut(&mut self, id: BodyId) -> Result<&mut Surface> {
        self.guard.reset();
        self.bodies.surface_mut(id)
    }
}

/// Refuse `h` for body number `k` when it exceeds the largest stable step of `integrator`
/// ([`guard::stable_timestep`]), naming `timestep`.
fn check_body_timestep(h: f64, integrator: Integrator, body: &mut Body, k: usize) -> Result<()> {
    let limit = guard::stable_timestep(body, integrator);
    if h <= limit {
        return Ok(());
    }
    let other = match integrator {
        Integrator::Explicit => {
            let imp = guard::stable_timestep(body, Integrator::Implicit);
            if imp.is_finite() {
                format!(" or use integrator='implicit' (its limit here: {imp:.3e} s, set by the discrete springs)")
            } else {
                " or use integrator='implicit' (no limit here)".to_string()
            }
        }
        Integrator::Implicit => String::new(),
    };
    Err(Error::arg(
        "timestep",
        format!(
            "{h:e} s cannot be stable with integrator='{}' for body #{k} ({} control points): its largest stable \
             step is 2/omega_max = {limit:.3e} s (omega_max from its stiffness and mass); use timestep <= {limit:.3e}{other}",
            integrator.name(),
            body.len(),
        ),
    ))
}

/// The `linear_solver` values an integrator can use: every one with the explicit step; with
/// the implicit step (`integrator/implicit/`: `H = (1 + hγ) M + h² K` per body, then the Schur
/// complement `S = C H⁻¹ Cᵀ + D`, the sparse `LDLᵀ` of the whole system with `kkt`, or the
/// condensed profile path with `band`) every one too, `band` only for worlds whose bodies are
/// all curves without a material ([`check_band_bodies`]).
pub fn check_linear_solver(_integrator: Integrator, _linear: LinearSolver) -> Result<()> {
    Ok(())
}

/// `linear_solver="band"` with `integrator="implicit"` factors `[H Cᵀ; C −D]` on the condensed
/// profile path, which needs each body's `H` to be the same `n × n` band on x, y and z
/// (`integrator/implicit/band.rs`): refused for a surface and for a curve with a material (its
/// `H` is a `3n × 3n` block band that changes every step). Curves whose `H` couples the axes
/// only at some steps (an enabled probe, springs too stiff for their separable bound at this
/// time step) take the Schur path at those steps.
fn check_band_bodies(bodies: &BodySet) -> Result<()> {
    for (k, b) in bodies.as_slice().iter().enumerate() {
        let why = match b {
            crate::body::Body::Surface(_) => "a surface",
            crate::body::Body::Curve(c) if c.material.is_some() => "a curve with a material",
            crate::body::Body::Curve(_) => continue,
        };
        return Err(Error::arg(
            "linear_solver",
            format!(
                "'band' with integrator='implicit' needs every body's H = (1 + h gamma) M + h^2 K to be the same \
                 n x n band on x, y and z; body #{k} is {why}, whose H couples the axes (a 3n x 3n block band); \
                 use 'auto', 'schur' or 'kkt', or integrator='explicit'"
            ),
        ));
    }
    Ok(())
}
