//! The world: a facade over a body set, a constraint set (with the free variables), the
//! probes, the settings and the step pipeline ([`crate::pipeline`]); plus energies and
//! snapshots.

use crate::arena::Arena;
use crate::basis::Basis;
use crate::body::{Body, BodySet, Curve, CurveParams, MassSpec, Surface, SurfaceParams};
use crate::constraint::{Constraint, ConstraintSet, ConstraintSpec, FreeState, Kind};
use crate::contact::ContactSet;
use crate::error::{self, Error, Result};
use crate::force::material::{surface::SurfaceMaterialParams, MaterialParams};
use crate::force::{self, probe::Probe, springs::SpringParams};
use crate::guard::{self, Guard};
use crate::integrator::Integrator;
use crate::pipeline::{self, Workspace};
use crate::settings::Settings;
use crate::solver::LinearSolver;
use crate::term::{BodyId, ConstraintId, FreeVar, FreeVars, ProbeId};
use crate::ClothParams;

pub use crate::integrator::explicit::BodyState;
pub use crate::settings::{DEFAULT_EPSILON, DEFAULT_TAU_STEPS, MAX_STABLE_RATIO};

/// Everything that changes while the world runs (for snapshots and rollback).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Simulated time.
    pub time: f64,
    /// Per body: control points and velocities.
    pub bodies: Vec<BodyState>,
    /// Free variables.
    pub free: FreeVars,
    /// Per body: the kink knots of a curve (issue 15), empty otherwise.
    pub kinks: Vec<Vec<f64>>,
    /// The force (N) each constraint applied to its first body in the last step (the solved
    /// multiplier's part, [`ContactSet::constraint_force`]): the next implicit step linearises
    /// the sliding points' `λ · P''(s)` about it (`integrator/implicit/geometric.rs`), so a
    /// restored state continues bit-for-bit. Empty for a world that has not stepped (and for
    /// a scene file saved before it was kept: its first step then runs without that term).
    pub forces: Vec<(ConstraintId, [f64; 3])>,
    /// The contacts' warm start of the next step ([`ContactSet::warm_start`]: each candidate's
    /// closest-point parameter, stick/slip mode and slip direction), which decides where the
    /// next step's active-set solve starts and so its result.
    pub contacts: Vec<crate::contact::WarmStart>,
    /// Per constraint with friction or a drive: its free parameters' stick/slip state and
    /// the known force it applied in the last step ([`crate::constraint::slide`]).
    pub slides: Vec<(ConstraintId, Vec<crate::constraint::slide::VarSlide>, [f64; 3])>,
}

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

    // ---- constraints ----------------------------------------------------------------------

    /// Add a constraint of any kind (see [`ConstraintSpec`]); returns its id.
    pub fn add_constraint(&mut self, spec: &ConstraintSpec) -> Result<ConstraintId> {
        let built = spec.build(&self.bodies, &self.constraints)?;
        self.guard.reset();
        Ok(self.constraints.insert(built))
    }
    /// The constraints and their free variables.
    pub fn constraints(&self) -> &ConstraintSet {
        &self.constraints
    }
    /// A constraint by id.
    pub fn constraint(&self, id: ConstraintId) -> Result<&Constraint> {
        self.constraints.get(id)
    }
    /// Which kind a constraint is.
    pub fn constraint_kind(&self, id: ConstraintId) -> Result<&Kind> {
        Ok(&self.constraints.get(id)?.kind)
    }
    /// Ids of the constraints in the world.
    pub fn constraint_ids(&self) -> Vec<ConstraintId> {
        self.constraints.ids()
    }
    /// Free variables of constraint `id` (owned or shared), with their values.
    pub fn constraint_free_vars(&self, id: ConstraintId) -> Result<Vec<FreeVar>> {
        self.constraints.free_vars_of(id)
    }
    /// Remove a constraint and the free variables it owns (refused while another shares one).
    pub fn remove_constraint(&mut self, id: ConstraintId) -> Result<()> {
        self.guard.reset();
        self.constraints.remove(id)
    }
    /// Whether a constraint takes part in the solve.
    pub fn is_active(&self, id: ConstraintId) -> Result<bool> {
        self.constraints.is_active(id)
    }
    /// Enable or disable a constraint; enabling clears the "exited" state of its free variables.
    pub fn set_active(&mut self, id: ConstraintId, active: bool) -> Result<()> {
        self.guard.reset();
        self.constraints.set_active(id, active)
    }
    /// Let the curve kink at a sliding or fixed point (issue 15): springs straddling it are
    /// measured through it ([`crate::force::kink`]).
    /// A curve with a physical material cannot kink (yet): its rest shape and quadrature belong
    /// to its knots, which a kink would move; refused rather than silently ignored.
    pub fn set_kink(&mut self, id: ConstraintId, on: bool) -> Result<()> {
        let c = self.constraints.get(id)?;
        if let (true, Some(t)) = (on, c.terms.first()) {
            if matches!(&self.bodies[t.body], Body::Curve(cv) if cv.material.is_some()) {
                return Err(Error::arg(
                    "kink",
                    "a curve with a physical material (density=, stretch_stiffness=) cannot kink yet: \
                     its rest shape and quadrature belong to its knots; use kink=False, or the \
                     paper's springs for a curve that kinks",
                ));
            }
        }
        self.constraints.set_kink(id, on)?;
        self.guard.reset();
        Ok(())
    }
    /// Friction `μ` at the free parameters of a constraint ([`crate::constraint::slide`]).
    pub fn set_friction(&mut self, id: ConstraintId, mu: f64) -> Result<()> {
        self.guard.reset();
        self.constraints.set_friction(id, &self.bodies, mu)
    }
    /// Set a constraint's friction state (stick/slip, slip direction, last `f_n`, `f_t`, known
    /// force), as a saved world had it ([`ConstraintSet::set_slide_state`]).
    pub fn set_slide_state(
        &mut self,
        id: ConstraintId,
        vars: &[crate::constraint::slide::VarSlide],
        applied: [f64; 3],
    ) -> Result<()> {
        self.constraints.set_slide_state(id, vars, applied)
    }
    /// Drive the free parameters of a constraint: a speed (m/s) or a force (N) along the curve
    /// ([`crate::constraint::slide`]).
    pub fn set_drive(&mut self, id: ConstraintId, drive: crate::constraint::slide::Drive) -> Result<()> {
        self.guard.reset();
        self.constraints.set_drive(id, &self.bodies, drive)
    }
    /// The force (N) a constraint applied to its first body in the last step: the solved
    /// multiplier's part and the known part of friction and drive ([`crate::constraint::slide`]).
    pub fn constraint_force(&self, id: ConstraintId) -> Result<[f64; 3]> {
        let c = self.constraints.get(id)?;
        let f = self.contacts.constraint_force(id);
        let a = c.slide.applied;
        Ok([f[0] + a[0], f[1] + a[1], f[2] + a[2]])
    }
    /// The force (N) a constraint's multiplier applied to its first body in the last step
    /// (without friction and drive: what [`State::forces`] holds).
    pub fn last_force(&self, id: ConstraintId) -> Result<[f64; 3]> {
        self.constraints.get(id)?;
        Ok(self.contacts.constraint_force(id))
    }
    /// Set that force (a reload of a saved state: the next implicit step's geometric
    /// stiffness reads it). Refused (world unchanged) for an unknown constraint or a force
    /// that is not finite.
    pub fn set_last_force(&mut self, id: ConstraintId, force: [f64; 3]) -> Result<()> {
        self.constraints.get(id)?;
        if !force.iter().all(|x| x.is_finite()) {
            return Err(Error::arg("last_force", format!("must be finite, got {force:?}")));
        }
        self.contacts.set_constraint_force(id, force);
        Ok(())
    }
    /// Whether the curve may kink at this constraint.
    pub fn kink(&self, id: ConstraintId) -> Result<bool> {
        Ok(self.constraints.get(id)?.kink)
    }
    /// Move a constraint's target.
    pub fn set_target(&mut self, id: ConstraintId, target: [f64; 3]) -> Result<()> {
        self.constraints.set_target(id, target)
    }
    /// Set the value of one of a constraint's free variables (`which` = 0 or 1).
    pub fn set_free_value(&mut self, id: ConstraintId, which: usize, value: f64) -> Result<()> {
        self.guard.reset();
        self.constraints.set_free_value(id, which, value)
    }
    /// Set value, rate and end flags of one of a constraint's free variables (a reload).
    pub fn set_free_state(&mut self, id: ConstraintId, which: usize, state: FreeState) -> Result<()> {
        self.guard.reset();
        self.constraints.set_free_state(id, which, state)
    }
    /// Constraints whose rows could not be satisfied together in the last step.
    pub fn conflicts(&self) -> &[ConstraintId] {
        &self.conflicts
    }
    /// `g` of a constraint now (per row).
    pub fn residual_rows(&self, id: ConstraintId) -> Result<Vec<f64>> {
        self.constraints.residual_rows(&self.bodies, id)
    }
    /// `|g|` of a constraint now.
    pub fn residual(&self, id: ConstraintId) -> Result<f64> {
        self.constraints.residual(&self.bodies, id)
    }
    /// Largest `|g|` over the active constraints.
    pub fn max_residual(&self) -> f64 {
        self.constraints.max_residual(&self.bodies)
    }

    // ---- obstacles and contact (`crate::contact`) -----------------------------------------

    /// The obstacles, the last step's contacts and the constraints' forces.
    pub fn contacts(&self) -> &ContactSet {
        &self.contacts
    }
    /// The obstacles, to add, move or remove (each method validates). An edit of the world for
    /// the divergence guard: a kinematic obstacle does work that is not counted, so the guard
    /// takes a new reference after it (as after an edit of a body).
    pub fn contacts_mut(&mut self) -> &mut ContactSet {
        self.guard.reset();
        &mut self.contacts
    }

    // ---- probes ---------------------------------------------------------------------------

    /// Add a probe pulling `P_body(at)` toward `target` (default: where it is now); `at` is
    /// `[s, 0]` on a curve and `[u, v]` on a surface.
    pub fn add_probe(
        &mut self,
        body: BodyId,
        at: [f64; 2],
        target: Option<[f64; 3]>,
        stiffness: f64,
    ) -> Result<ProbeId> {
        let probe = Probe::new(&self.bodies, self.constraints.free(), body, at, target, stiffness)?;
        self.note_probe_edit();
        Ok(ProbeId(self.probes.insert(probe)))
    }
    /// A probe by id.
    pub fn probe(&self, id: ProbeId) -> Result<&Probe> {
        self.probes.get(id.0).ok_or_else(|| unknown_probe(id))
    }
    /// A probe by id, mutable (the caller validates what it writes).
    pub fn probe_mut(&mut self, id: ProbeId) -> Result<&mut Probe> {
        self.note_probe_edit();
        self.probes.get_mut(id.0).ok_or_else(|| unknown_probe(id))
    }
    /// Remove a probe (its slot is reused).
    pub fn remove_probe(&mut self, id: ProbeId) -> Result<()> {
        self.note_probe_edit();
        self.probes.remove(id.0).map(|_| ()).ok_or_else(|| unknown_probe(id))
    }
    /// The probes' energy now.
    fn probe_energy(&self) -> f64 {
        self.probes.values().map(|p| p.energy(&self.bodies, self.constraints.free())).sum()
    }
    /// Before a probe is added, changed or removed: the guard counts the change of the
    /// probes' energy it causes as work done from outside (a drag in the viewer), measured at
    /// the next step.
    fn note_probe_edit(&mut self) {
        if self.guard.probe_before.is_none() {
            self.guard.probe_before = Some(self.probe_energy());
        }
    }
    /// Ids of the probes.
    pub fn probe_ids(&self) -> Vec<ProbeId> {
        self.probes.iter().map(|(k, _)| ProbeId(k)).collect()
    }
    /// Live probes and probe slots (live or vacant).
    pub fn probe_counts(&self) -> (usize, usize) {
        (self.probes.len(), self.probes.slot_count())
    }

    // ---- energy and state -----------------------------------------------------------------

    /// `(kinetic, gravity, elastic, springs, probes)` energies.
    pub fn energies(&self) -> [f64; 5] {
        let mut e = force::energies(&self.bodies, &self.probes, self.constraints.free(), self.settings.gravity());
        // Springs measured through the rings with `kink` on (issue 15).
        let mut wraps = Vec::new();
        self.constraints.kink_wraps(&mut wraps);
        e[3] += force::kink::apply(&self.bodies, &mut wraps, None);
        e
    }
    /// Total energy: kinetic + potential.
    pub fn energy(&self) -> f64 {
        self.energies().iter().sum()
    }
    /// Everything that evolves.
    pub fn state(&self) -> State {
        State {
            time: self.time,
            bodies: self.bodies.as_slice().iter().map(|b| (b.q().to_vec(), b.qd().to_vec())).collect(),
            free: self.constraints.free().clone(),
            kinks: self
                .bodies
                .as_slice()
                .iter()
                .map(|b| match b {
                    crate::body::Body::Curve(c) => c.kinks().to_vec(),
                    _ => Vec::new(),
                })
                .collect(),
            forces: self.contacts.constraint_forces().to_vec(),
            contacts: self.contacts.warm_start(),
            slides: self
                .constraints
                .iter()
                .filter(|(_, c)| !c.slide.vars.is_empty() || c.slide.applied != [0.0; 3])
                .map(|(id, c)| (id, c.slide.vars.clone(), c.slide.applied))
                .collect(),
        }
    }
    /// Put a state back (taken from this world).
    pub fn restore(&mut self, s: &State) -> Result<()> {
        let other = || Error::arg("snapshot", "was taken from a world with other bodies or constraints");
        if s.bodies.len() != self.bodies.len() || s.free.slot_count() != self.constraints.free().slot_count() {
            return Err(other());
        }
        for (c, (q, qd)) in self.bodies.as_slice().iter().zip(&s.bodies) {
            if q.len() != c.len() || qd.len() != c.len() {
                return Err(Error::arg("snapshot", "was taken from a world whose bodies have other sizes"));
            }
        }
        if s.forces.iter().any(|(_, f)| !f.iter().all(|x| x.is_finite())) {
            return Err(Error::arg("snapshot", "holds a constraint force that is not finite"));
        }
        if !self.constraints.restore_free(&s.free) {
            return Err(other());
        }
        self.guard.reset();
        self.contacts.set_constraint_forces(&s.forces);
        // The warm start of the obstacles that still exist (one removed since has no contacts).
        let warm: Vec<_> = s.contacts.iter().filter(|w| self.contacts.get(w.obstacle).is_ok()).copied().collect();
        if self.contacts.set_warm_start(&warm).is_err() {
            // Not finite: not from a state of a world (the next step detects from scratch).
            self.contacts.set_warm_start(&[]).expect("an empty warm start");
        }
        self.constraints.restore_slides(&s.slides);
        self.time = s.time;
        for (k, (b, (q, qd))) in self.bodies.as_mut_slice().iter_mut().zip(&s.bodies).enumerate() {
            // The saved control points belong to the basis with the saved kink knots.
            if let (crate::body::Body::Curve(c), Some(kinks)) = (&mut *b, s.kinks.get(k)) {
                c.set_kinks(kinks, None, false);
            }
            let (bq, bqd) = b.state_mut();
            bq.clone_from(q);
            bqd.clone_from(qd);
        }
        Ok(())
    }

    // ---- dynamics -------------------------------------------------------------------------

    /// Run `n` steps. A blow-up is caught where it starts by the divergence guard
    /// ([`crate::guard`]: energy beyond what the work of the external forces allows, checked
    /// every [`guard::CHECK_EVERY`] steps) and a non-finite state at once; either way the world
    /// is rolled back to the last state that passed the check (or, before any check passed,
    /// to before the failing step) and the error names the quantity, the step and time, and
    /// the largest stable explicit step ([`Error::Diverged`], [`Error::NonFinite`]).
    pub fn step(&mut self, n: usize) -> Result<()> {
        crate::math::fpu::flush_denormals(|| self.step_n(n))
    }

    fn step_n(&mut self, n: usize) -> Result<()> {
        // Settings changed through `settings_mut` are checked here, before anything moves.
        check_linear_solver(self.settings.integrator, self.settings.linear)?;
        let h = self.settings.timestep();
        if let Some(before) = self.guard.probe_before.take() {
            let w = self.probe_energy() - before;
            self.guard.add_external(w);
        }
        for k in 0..n {
            let pre = if self.guard.due() { Some((self.state(), self.energies())) } else { None };
            self.ws.want_stab = pre.is_some();
            let out = pipeline::step(
                &mut self.bodies,
                &mut self.constraints,
                &self.probes,
                &mut self.contacts,
                &self.settings,
                &mut self.ws,
            );
            let Some(conflicts) = out else {
                let t_bad = self.time;
                let back = self.roll_back();
                let hint = self.hint();
                return Err(Error::NonFinite(format!(
                    "step {} of {n} (t = {t_bad}) produced a non-finite state; the world was rolled back to {back} \
                     (time step too large for the stiffness, or a degenerate constraint); {hint}",
                    k + 1,
                )));
            };
            self.conflicts = conflicts;
            let Some((state, e)) = pre else {
                self.guard.add_work(self.ws.work);
                self.time += h;
                continue;
            };
            {
                let floor = if self.guard.has_reference() { 0.0 } else { guard::floor(&self.bodies) };
                let integrator = self.settings.integrator;
                if let Err(v) =
                    self.guard.check(state, e, self.ws.vdotb, self.ws.stab, self.ws.work, h, integrator, floor)
                {
                    let t_bad = self.time;
                    let back = self.roll_back();
                    let hint = self.hint();
                    return Err(Error::Diverged(format!(
                        "diverged at step {} of {n} (t = {t_bad:.6} s): energy {:.4e} J is {:.3e} J above what the \
                         work of the external forces allows (tolerance {:.3e} J); rolled back to {back}; {hint}",
                        k + 1,
                        v.energy,
                        v.excess,
                        v.allowed,
                    )));
                }
            }
            self.time += h;
        }
        Ok(())
    }

    /// Restore the last good state of the guard (the state before the failing step if there
    /// is none: the pipeline leaves it so); describe where the world now is.
    fn roll_back(&mut self) -> String {
        let good = self.guard.last_good().cloned();
        let now = self.time;
        let out = match good {
            Some(s) if self.restore(&s).is_ok() => {
                let back = ((now - s.time) / self.settings.timestep()).round();
                format!("the last good state, t = {:.6} s ({back} steps earlier)", s.time)
            }
            _ => "before the failing step".to_string(),
        };
        self.guard.reset();
        out
    }

    /// The hint of a divergence error: the largest stable explicit step for the current
    /// stiffness and mass, and what to do.
    fn hint(&mut self) -> String {
        let h = self.settings.timestep();
        let explicit = self.stable_timestep(Integrator::Explicit);
        let mut out = format!(
            "largest stable explicit step for the current stiffness and mass ~ {explicit:.3e} s (timestep {h:.3e} s)"
        );
        match self.settings.integrator {
            Integrator::Explicit => {
                if h > explicit {
                    out += &format!("; reduce timestep below {explicit:.3e} s or use integrator='implicit'");
                } else {
                    out += ": within it, so a constraint or a fast edit may be at fault; try a smaller timestep or \
                            integrator='implicit'";
                }
            }
            Integrator::Implicit => {
                let implicit = self.stable_timestep(Integrator::Implicit);
                out += &format!("; with integrator='implicit' the forces it keeps explicit allow ~ {implicit:.3e} s");
            }
        }
        out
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

fn unknown_probe(id: ProbeId) -> Error {
    Error::UnknownHandle(format!("no probe {id} in this world"))
}

/// The `linear_solver` values an integrator can use. The implicit step solves its own
/// saddle-point system (`integrator/implicit/`: `H = (1 + hγ) M + h² K` per body, then the
/// Schur complement `S = C H⁻¹ Cᵀ + D`, or with `kkt` the whole system by sparse `LDLᵀ`), so it
/// takes `auto`, `schur` and `kkt`; the condensed profile path (`solver/band`) factors the
/// explicit system (*) with `M` only.
pub fn check_linear_solver(integrator: Integrator, linear: LinearSolver) -> Result<()> {
    if integrator == Integrator::Implicit && linear == LinearSolver::Band {
        return Err(Error::arg(
            "linear_solver",
            format!(
                "'{}' is not available with integrator='implicit' (the implicit step solves its \
                 saddle-point system with H = (1 + h gamma) M + h^2 K by its Schur complement or \
                 by sparse LDL^T); use 'auto', 'schur' or 'kkt', or integrator='explicit'",
                linear.name()
            ),
        ));
    }
    Ok(())
}
