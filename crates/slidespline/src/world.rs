//! The world: bodies, forces, constraints, free variables and the integrator.
//!
//! One step (semi-implicit Euler, DESIGN §2):
//! 1. generalised forces `B` of every body;
//! 2. the rows `g`, `L`, `Ls`, `E` of every active constraint (eq. 8–10);
//! 3. the constraint solve (eq. 12 or 13, see [`crate::solver`]) for `A`, `σ̈`;
//! 4. `q̇ += h A`, `q += h q̇`, `σ̇ += h σ̈`, `σ += h σ̇`;
//! 5. free variables that left `[0, 1]` release or clamp their constraints.

use crate::basis::Basis;
use crate::body::{Body, Scratch};
use crate::constraint::{self, Built, Constraint, FreeVar, Kind, OnExit, Param};
use crate::curve::{Curve, CurveParams};
use crate::error::{self, Error, Result};
use crate::probe::Probe;
use crate::solver::kkt::KktWs;
use crate::solver::schur::SchurWs;
use crate::solver::{self, Group, LinearSolver, Recover, Rows, Solution, SolverKind};
use crate::springs::SpringParams;
use crate::surface::{ClothParams, Surface, SurfaceParams};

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

/// Control points and velocities of one body, each `(n, 3)`.
pub type BodyState = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// Everything that changes while the world runs (for snapshots and rollback).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Simulated time.
    pub time: f64,
    /// Per body: control points and velocities.
    pub bodies: Vec<BodyState>,
    /// Free variables (by id; `None` once removed).
    pub free: Vec<Option<FreeVar>>,
}

/// A simulation world.
pub struct World {
    h: f64,
    gravity: [f64; 3],
    solver: SolverKind,
    epsilon: f64,
    tau: Option<f64>,
    linear: LinearSolver,
    time: f64,
    bodies: Vec<Body>,
    constraints: Vec<Option<Constraint>>,
    free: Vec<Option<FreeVar>>,
    probes: Vec<Option<Probe>>,
    conflicts: Vec<usize>,
    ws: Workspace,
}

#[derive(Default)]
struct Workspace {
    forces: Vec<Vec<[f64; 3]>>,
    scratch: Scratch,
    rows: Rows,
    sol: Solution,
    schur: SchurWs,
    kkt: KktWs,
    spare: Vec<BodyState>,
    /// Constraint ids of each group.
    members: Vec<Vec<usize>>,
    /// Basis at each term's free parameter (assembly scratch).
    evals: Vec<crate::body::TermEval>,
    /// `∂(Σ sign V)/∂σ_j` of one constraint (assembly scratch).
    dsig: Vec<[f64; 3]>,
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl World {
    /// A world with time step `h` and gravity `g`.
    pub fn new(h: f64, gravity: [f64; 3]) -> Result<Self> {
        error::positive("timestep", h)?;
        error::finite3("gravity", gravity)?;
        Ok(World {
            h,
            gravity,
            solver: SolverKind::Epsilon,
            epsilon: DEFAULT_EPSILON,
            tau: None,
            linear: LinearSolver::Auto,
            time: 0.0,
            bodies: Vec::new(),
            constraints: Vec::new(),
            free: Vec::new(),
            probes: Vec::new(),
            conflicts: Vec::new(),
            ws: Workspace::default(),
        })
    }

    // ---- settings ------------------------------------------------------------------------

    /// Time step `h`.
    pub fn timestep(&self) -> f64 {
        self.h
    }
    /// Change the time step (keeps an explicit `τ` stable or refuses).
    pub fn set_timestep(&mut self, h: f64) -> Result<()> {
        error::positive("timestep", h)?;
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
    /// The free variables' resolution.
    pub fn solver(&self) -> SolverKind {
        self.solver
    }
    /// Change the free variables' resolution.
    pub fn set_solver(&mut self, s: SolverKind) {
        self.solver = s;
    }
    /// How (*) is factored.
    pub fn linear_solver(&self) -> LinearSolver {
        self.linear
    }
    /// Force the Schur or the KKT path (tests and benchmarks).
    pub fn set_linear_solver(&mut self, l: LinearSolver) {
        self.linear = l;
    }
    /// Dimensionless `ε` of eq. 13.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    /// Change `ε` (> 0).
    pub fn set_epsilon(&mut self, e: f64) -> Result<()> {
        self.epsilon = error::positive("epsilon", e)?;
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
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Set the clock (e.g. when a saved scene is loaded); nothing in the dynamics depends on it.
    pub fn set_time(&mut self, t: f64) -> Result<()> {
        self.time = error::non_negative("time", t)?;
        Ok(())
    }
    /// Number of rows analysed by the sparse KKT path so far (pattern changes).
    pub fn kkt_analyses(&self) -> usize {
        self.ws.kkt.analyses
    }

    // ---- bodies --------------------------------------------------------------------------

    /// Add a curve; returns its id.
    pub fn add_curve(
        &mut self,
        basis: Basis,
        q: Vec<[f64; 3]>,
        params: CurveParams,
        springs: Option<SpringParams>,
    ) -> Result<usize> {
        self.bodies.push(Body::Curve(Box::new(Curve::new(basis, q, params, springs)?)));
        Ok(self.bodies.len() - 1)
    }
    /// Add a surface on bases `bu × bv` through the control grid `q` (row by row); returns its id.
    pub fn add_surface(
        &mut self,
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
    ) -> Result<usize> {
        self.bodies.push(Body::Surface(Box::new(Surface::new(bu, bv, q, params, cloth)?)));
        Ok(self.bodies.len() - 1)
    }
    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }
    /// A body by id.
    pub fn body(&self, id: usize) -> Result<&Body> {
        self.bodies.get(id).ok_or_else(|| Error::UnknownHandle(format!("no body #{id} in this world")))
    }
    /// A curve by id.
    pub fn curve(&self, id: usize) -> Result<&Curve> {
        match self.body(id)? {
            Body::Curve(c) => Ok(c.as_ref()),
            Body::Surface(_) => Err(Error::arg("curve", format!("body #{id} is a surface, not a curve"))),
        }
    }
    /// A curve by id, mutable.
    pub fn curve_mut(&mut self, id: usize) -> Result<&mut Curve> {
        match self.bodies.get_mut(id) {
            Some(Body::Curve(c)) => Ok(c.as_mut()),
            Some(Body::Surface(_)) => Err(Error::arg("curve", format!("body #{id} is a surface, not a curve"))),
            None => Err(Error::UnknownHandle(format!("no body #{id} in this world"))),
        }
    }
    /// A surface by id.
    pub fn surface(&self, id: usize) -> Result<&Surface> {
        match self.body(id)? {
            Body::Surface(s) => Ok(s.as_ref()),
            Body::Curve(_) => Err(Error::arg("surface", format!("body #{id} is a curve, not a surface"))),
        }
    }
    /// A surface by id, mutable.
    pub fn surface_mut(&mut self, id: usize) -> Result<&mut Surface> {
        match self.bodies.get_mut(id) {
            Some(Body::Surface(s)) => Ok(s.as_mut()),
            Some(Body::Curve(_)) => Err(Error::arg("surface", format!("body #{id} is a curve, not a surface"))),
            None => Err(Error::UnknownHandle(format!("no body #{id} in this world"))),
        }
    }

    // ---- constraints ---------------------------------------------------------------------

    /// Insert a built constraint; returns its id.
    pub fn insert(&mut self, built: Built) -> Result<usize> {
        let mut ids = Vec::new();
        for fv in &built.new_free {
            self.free.push(Some(*fv));
            ids.push(self.free.len() - 1);
        }
        let terms = built
            .terms
            .iter()
            .map(|t| {
                let mut t = *t;
                for p in t.param.iter_mut() {
                    if let Param::NewFree(k) = *p {
                        *p = Param::Free(ids[k]);
                    }
                }
                t
            })
            .collect();
        self.constraints.push(Some(Constraint {
            kind: built.kind,
            terms,
            dirs: built.dirs,
            target: built.target,
            enabled: true,
            owns: ids,
        }));
        Ok(self.constraints.len() - 1)
    }

    /// [`constraint::fixed_point`].
    pub fn add_fixed_point(&mut self, body: usize, s: f64, target: Option<[f64; 3]>, axes: &str) -> Result<usize> {
        let b = constraint::fixed_point::build(self, body, s, target, axes)?;
        self.insert(b)
    }
    /// [`constraint::fixed_control_point`].
    pub fn add_fixed_control_point(
        &mut self,
        body: usize,
        index: usize,
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> Result<usize> {
        let b = constraint::fixed_control_point::build(self, body, index, target, axes)?;
        self.insert(b)
    }
    /// [`constraint::sliding_point`].
    pub fn add_sliding_point(
        &mut self,
        body: usize,
        s: Option<f64>,
        target: Option<[f64; 3]>,
        on_exit: OnExit,
    ) -> Result<usize> {
        let b = constraint::sliding_point::build(self, body, s, target, on_exit)?;
        self.insert(b)
    }
    /// [`constraint::running_knot`].
    pub fn add_running_knot(&mut self, body: usize, s: f64, anchor: f64, on_exit: OnExit) -> Result<usize> {
        let b = constraint::running_knot::build(self, body, s, anchor, on_exit)?;
        self.insert(b)
    }
    /// [`constraint::double_sliding`].
    pub fn add_double_sliding(&mut self, body: usize, s1: f64, s2: f64, on_exit: OnExit) -> Result<usize> {
        let b = constraint::double_sliding::build(self, body, s1, s2, on_exit)?;
        self.insert(b)
    }
    /// [`constraint::tangent_sliding`].
    pub fn add_tangent_sliding(&mut self, of: usize, tangent: Option<[f64; 3]>, direction_only: bool) -> Result<usize> {
        let b = constraint::tangent_sliding::build(self, of, tangent, direction_only)?;
        self.insert(b)
    }
    /// [`constraint::curvature_sliding`].
    pub fn add_curvature_sliding(&mut self, of: usize, curvature: Option<[f64; 3]>) -> Result<usize> {
        let b = constraint::curvature_sliding::build(self, of, curvature)?;
        self.insert(b)
    }

    /// [`constraint::fixed_point::build_surface`].
    pub fn add_surface_fixed_point(
        &mut self,
        body: usize,
        uv: [f64; 2],
        target: Option<[f64; 3]>,
        axes: &str,
    ) -> Result<usize> {
        let b = constraint::fixed_point::build_surface(self, body, uv, target, axes)?;
        self.insert(b)
    }
    /// [`constraint::sliding_point::build_surface`].
    pub fn add_surface_sliding_point(
        &mut self,
        body: usize,
        uv: Option<[f64; 2]>,
        target: Option<[f64; 3]>,
        on_exit: OnExit,
    ) -> Result<usize> {
        let b = constraint::sliding_point::build_surface(self, body, uv, target, on_exit)?;
        self.insert(b)
    }
    /// [`constraint::link`].
    pub fn add_link(&mut self, a: constraint::link::Side, b: constraint::link::Side, on_exit: OnExit) -> Result<usize> {
        let built = constraint::link::build(self, a, b, on_exit)?;
        self.insert(built)
    }
    /// [`constraint::tangent_sliding::build_along_normal`].
    pub fn add_tangent_along_normal(&mut self, of: usize, surface: usize, uv: [f64; 2]) -> Result<usize> {
        let b = constraint::tangent_sliding::build_along_normal(self, of, surface, uv)?;
        self.insert(b)
    }

    /// Re-orient the rows of constraints that follow a moving frame (a tangent held along a
    /// surface normal): `D` is taken constant within a step.
    fn update_moving_frames(&mut self) {
        for c in self.constraints.iter_mut().flatten() {
            if let Kind::TangentSliding { normal_of: Some((sb, uv)), tangent, .. } = &mut c.kind {
                if let Some(Body::Surface(s)) = self.bodies.get(*sb) {
                    if let Some(n) = s.normal(uv[0], uv[1]) {
                        if let Ok(rows) = constraint::tangent_sliding::perpendiculars(n) {
                            c.dirs = rows.to_vec();
                            *tangent = n;
                        }
                    }
                }
            }
        }
    }

    /// A constraint by id.
    pub fn constraint(&self, id: usize) -> Result<&Constraint> {
        self.constraints.get(id).and_then(Option::as_ref).ok_or_else(|| {
            Error::UnknownHandle(format!("no constraint #{id} in this world (removed, or of another world)"))
        })
    }
    fn constraint_mut(&mut self, id: usize) -> Result<&mut Constraint> {
        self.constraints.get_mut(id).and_then(Option::as_mut).ok_or_else(|| {
            Error::UnknownHandle(format!("no constraint #{id} in this world (removed, or of another world)"))
        })
    }
    /// Ids of the constraints in the world.
    pub fn constraint_ids(&self) -> Vec<usize> {
        (0..self.constraints.len()).filter(|&i| self.constraints[i].is_some()).collect()
    }
    /// The single free variable of constraint `of` (for tangent/curvature constraints that share it).
    pub fn shared_free_var(&self, of: usize, arg: &str) -> Result<(usize, usize)> {
        let c = self.constraint(of).map_err(|_| Error::arg(arg, format!("constraint #{of} is not in this world")))?;
        match c.owns.as_slice() {
            [id] => Ok((self.free_var(*id)?.body, *id)),
            _ => Err(Error::arg(
                arg,
                format!(
                    "must be a constraint with one free parameter (SlidingPoint or RunningKnot), got a {}",
                    c.kind.name()
                ),
            )),
        }
    }
    /// A free variable by id.
    pub fn free_var(&self, id: usize) -> Result<&FreeVar> {
        self.free
            .get(id)
            .and_then(Option::as_ref)
            .ok_or_else(|| Error::UnknownHandle(format!("no free variable #{id}")))
    }
    /// Free variables of constraint `id` (owned or shared), with their values.
    pub fn constraint_free_vars(&self, id: usize) -> Result<Vec<FreeVar>> {
        self.constraint(id)?.free_vars().iter().map(|&f| self.free_var(f).copied()).collect()
    }
    /// Remove a constraint (and the free variables it owns). Refused while another
    /// constraint shares one of them.
    pub fn remove_constraint(&mut self, id: usize) -> Result<()> {
        let owns = self.constraint(id)?.owns.clone();
        for (k, c) in self.constraints.iter().enumerate() {
            if let Some(c) = c {
                if k != id && c.free_vars().iter().any(|f| owns.contains(f)) {
                    return Err(Error::arg(
                        "constraint",
                        format!("constraint #{k} ({}) uses its free parameter: remove that one first", c.kind.name()),
                    ));
                }
            }
        }
        for f in owns {
            self.free[f] = None;
        }
        self.constraints[id] = None;
        Ok(())
    }
    /// Whether a constraint takes part in the solve: enabled, and none of its free variables left `[0, 1]`.
    pub fn is_active(&self, id: usize) -> Result<bool> {
        let c = self.constraint(id)?;
        Ok(c.enabled && c.free_vars().iter().all(|&f| self.free[f].is_some_and(|v| !v.exited)))
    }
    /// Enable or disable a constraint; enabling clears the "exited" state of its free variables.
    pub fn set_active(&mut self, id: usize, active: bool) -> Result<()> {
        let free = self.constraint(id)?.free_vars();
        self.constraint_mut(id)?.enabled = active;
        if active {
            for f in free {
                if let Some(v) = self.free[f].as_mut() {
                    v.exited = false;
                    v.pinned = false;
                }
            }
        }
        Ok(())
    }
    /// Move a constraint's target.
    pub fn set_target(&mut self, id: usize, target: [f64; 3]) -> Result<()> {
        self.constraint_mut(id)?.set_target(target)
    }
    /// Set the value of one of a constraint's free variables (`which` = 0 or 1).
    pub fn set_free_value(&mut self, id: usize, which: usize, value: f64) -> Result<()> {
        error::unit("s", value)?;
        let f = *self
            .constraint(id)?
            .free_vars()
            .get(which)
            .ok_or_else(|| Error::arg("s", "this constraint has no free parameter to set"))?;
        let v = self.free[f].as_mut().expect("live free variable");
        v.value = value;
        v.velocity = 0.0;
        Ok(())
    }
    /// Constraints whose rows could not be satisfied together in the last step.
    pub fn conflicts(&self) -> &[usize] {
        &self.conflicts
    }

    /// `g` of a constraint now (per row).
    pub fn residual_rows(&self, id: usize) -> Result<Vec<f64>> {
        let c = self.constraint(id)?;
        let mut v = [0.0; 3];
        for t in &c.terms {
            let p = self.bodies[t.body].term_value(t, &self.free);
            for x in 0..3 {
                v[x] += t.sign * p[x];
            }
        }
        let d = [v[0] - c.target[0], v[1] - c.target[1], v[2] - c.target[2]];
        Ok(c.dirs.iter().map(|r| dot3(*r, d)).collect())
    }
    /// `|g|` of a constraint now.
    pub fn residual(&self, id: usize) -> Result<f64> {
        Ok(self.residual_rows(id)?.iter().map(|x| x * x).sum::<f64>().sqrt())
    }
    /// Largest `|g|` over the active constraints.
    pub fn max_residual(&self) -> f64 {
        self.constraint_ids()
            .into_iter()
            .filter(|&i| self.is_active(i).unwrap_or(false))
            .map(|i| self.residual(i).unwrap_or(0.0))
            .fold(0.0, f64::max)
    }

    // ---- probes --------------------------------------------------------------------------

    /// Add a probe pulling `P_body(at)` toward `target` (default: where it is now); `at` is
    /// `[s, 0]` on a curve and `[u, v]` on a surface.
    pub fn add_probe(&mut self, body: usize, at: [f64; 2], target: Option<[f64; 3]>, stiffness: f64) -> Result<usize> {
        let b = self.body(body)?;
        if matches!(b, Body::Surface(_)) {
            error::unit("uv[0]", at[0])?;
            error::unit("uv[1]", at[1])?;
        } else {
            error::unit("s", at[0])?;
        }
        error::non_negative("stiffness", stiffness)?;
        let probe = Probe { body, at, target: [0.0; 3], stiffness, enabled: true };
        let target = match target {
            Some(t) => error::finite3("target", t)?,
            None => b.term_value(&probe.term(), &self.free),
        };
        self.probes.push(Some(Probe { target, ..probe }));
        Ok(self.probes.len() - 1)
    }
    /// A probe by id.
    pub fn probe(&self, id: usize) -> Result<&Probe> {
        self.probes
            .get(id)
            .and_then(Option::as_ref)
            .ok_or_else(|| Error::UnknownHandle(format!("no probe #{id} in this world")))
    }
    /// A probe by id, mutable (the caller validates what it writes).
    pub fn probe_mut(&mut self, id: usize) -> Result<&mut Probe> {
        self.probes
            .get_mut(id)
            .and_then(Option::as_mut)
            .ok_or_else(|| Error::UnknownHandle(format!("no probe #{id} in this world")))
    }
    /// Remove a probe.
    pub fn remove_probe(&mut self, id: usize) -> Result<()> {
        self.probe(id)?;
        self.probes[id] = None;
        Ok(())
    }
    /// Ids of the probes.
    pub fn probe_ids(&self) -> Vec<usize> {
        (0..self.probes.len()).filter(|&i| self.probes[i].is_some()).collect()
    }

    // ---- energy --------------------------------------------------------------------------

    /// `(kinetic, gravity, elastic, springs, probes)` energies.
    pub fn energies(&self) -> [f64; 5] {
        let mut e = [0.0; 5];
        for b in &self.bodies {
            let be = b.energies(self.gravity);
            for k in 0..4 {
                e[k] += be[k];
            }
        }
        for p in self.probes.iter().flatten().filter(|p| p.enabled) {
            let x = self.bodies[p.body].term_value(&p.term(), &self.free);
            let d2: f64 = (0..3).map(|k| (x[k] - p.target[k]).powi(2)).sum();
            e[4] += 0.5 * p.stiffness * d2;
        }
        e
    }
    /// Total energy: kinetic + potential.
    pub fn energy(&self) -> f64 {
        self.energies().iter().sum()
    }

    // ---- state ---------------------------------------------------------------------------

    /// Everything that evolves.
    pub fn state(&self) -> State {
        State {
            time: self.time,
            bodies: self.bodies.iter().map(|b| (b.q().to_vec(), b.qd().to_vec())).collect(),
            free: self.free.clone(),
        }
    }
    /// Put a state back (taken from this world).
    pub fn restore(&mut self, s: &State) -> Result<()> {
        if s.bodies.len() != self.bodies.len() || s.free.len() != self.free.len() {
            return Err(Error::arg("snapshot", "was taken from a world with other bodies or constraints"));
        }
        for (c, (q, qd)) in self.bodies.iter().zip(&s.bodies) {
            if q.len() != c.len() || qd.len() != c.len() {
                return Err(Error::arg("snapshot", "was taken from a world whose bodies have other sizes"));
            }
        }
        self.time = s.time;
        for (b, (q, qd)) in self.bodies.iter_mut().zip(&s.bodies) {
            let (bq, bqd) = b.state_mut();
            bq.clone_from(q);
            bqd.clone_from(qd);
        }
        for (slot, v) in self.free.iter_mut().zip(&s.free) {
            if let (Some(a), Some(b)) = (slot.as_mut(), v) {
                *a = *b;
            }
        }
        Ok(())
    }

    // ---- dynamics ------------------------------------------------------------------------

    /// Run `n` steps. A step that produces a non-finite state is undone (the world is as
    /// it was before that step) and reported.
    pub fn step(&mut self, n: usize) -> Result<()> {
        crate::fpu::flush_denormals(|| self.step_n(n))
    }

    fn step_n(&mut self, n: usize) -> Result<()> {
        for k in 0..n {
            if !self.step_once() {
                return Err(Error::NonFinite(format!(
                    "step {} of {n} (t = {}) produced a non-finite state; the world was rolled back to before it \
                     (time step too large for the stiffness, or a degenerate constraint)",
                    k + 1,
                    self.time
                )));
            }
        }
        Ok(())
    }

    /// One step; false (and nothing changed) if it would produce a non-finite state.
    fn step_once(&mut self) -> bool {
        let h = self.h;
        // 1. Generalised forces B of every body and probe.
        let ws = &mut self.ws;
        ws.forces.resize_with(self.bodies.len(), Vec::new);
        for (b, f) in self.bodies.iter().zip(ws.forces.iter_mut()) {
            f.resize(b.len(), [0.0; 3]);
            b.forces(self.gravity, f, &mut ws.scratch);
        }
        for p in self.probes.iter().flatten().filter(|p| p.enabled && p.stiffness > 0.0) {
            let te = self.bodies[p.body].eval_term(&p.term(), &self.free);
            let f = &mut ws.forces[p.body];
            for j in 0..te.data.len {
                for a in 0..3 {
                    f[te.data.idx[j]][a] += te.data.w[j] * p.stiffness * (p.target[a] - te.value[a]);
                }
            }
        }
        // 2. Rows of the active constraints, grouped by shared free variables.
        self.update_moving_frames();
        self.assemble();
        // 3. Accelerations A, σ̈.
        let inv_tau2 = 1.0 / (self.tau() * self.tau());
        let ws = &mut self.ws;
        let use_schur = match self.linear {
            LinearSolver::Schur => true,
            LinearSolver::Kkt => false,
            LinearSolver::Auto => {
                let points = self.bodies.iter().map(Body::len).sum();
                solver::prefer_schur(ws.rows.terms.len(), points, ws.rows.nrows)
            }
        };
        if use_schur {
            solver::schur::solve(&self.bodies, &ws.forces, &ws.rows, &mut ws.sol, &mut ws.schur);
        } else {
            solver::kkt::solve(&self.bodies, &ws.forces, &ws.rows, &mut ws.sol, &mut ws.kkt);
        }
        ws.sol.sigma_acc.clear();
        ws.sol.conflicts.clear();
        for g in &ws.rows.groups {
            let lam = &ws.sol.lambda[g.row0..g.row0 + g.nrows];
            // C A per row (conflict check) and L_raw A per raw row (exact σ̈).
            let w3 = 3 * g.terms.len();
            // The group's acceleration scale (its rows share units): |E| + |C A| + |C diag(M)⁻¹ B|.
            let mut scale = f64::MIN_POSITIVE;
            for r in 0..g.nrows {
                let row = &g.c[r * w3..(r + 1) * w3];
                let ca = solver::apply_row(row, &g.terms, &ws.rows.terms, &ws.sol.acc);
                scale = scale.max(g.e[r].abs() + ca.abs() + g.accel_scale[r]);
            }
            let floor = solver::CONFLICT_RESIDUAL * inv_tau2;
            let conflict =
                (0..g.nrows).any(|r| (g.delta[r] * lam[r]).abs() > (solver::CONFLICT_REL * scale).max(floor));
            if conflict {
                ws.sol.conflicts.extend_from_slice(&g.constraints);
            }
            let la_raw: Vec<f64> = match g.recover {
                Recover::Exact { .. } => (0..g.raw)
                    .map(|r| solver::apply_row(&g.c_raw[r * w3..(r + 1) * w3], &g.terms, &ws.rows.terms, &ws.sol.acc))
                    .collect(),
                Recover::Epsilon { .. } => Vec::new(),
            };
            g.sigma_acc(lam, &la_raw, &mut ws.sol.sigma_acc);
            // A pinned (clamped) parameter is released when the force on it, Ls_jᵀ λ, points inward.
            if !g.pinned.is_empty() {
                let lam_raw = g.raw_lambda(lam);
                for (j, col) in &g.pinned {
                    let force: f64 = col.iter().zip(&lam_raw).map(|(a, b)| a * b).sum();
                    let id = g.free[*j];
                    let f = self.free[id].as_mut().expect("live free variable");
                    if (f.value >= 1.0 && force < 0.0) || (f.value <= 0.0 && force > 0.0) {
                        f.pinned = false;
                    }
                }
            }
        }
        // 4. Semi-implicit Euler into spare buffers; commit only if finite.
        ws.spare.resize_with(self.bodies.len(), Default::default);
        let mut finite = true;
        for ((b, acc), (q, qd)) in self.bodies.iter().zip(&ws.sol.acc).zip(ws.spare.iter_mut()) {
            qd.clear();
            q.clear();
            let (bq, bqd) = (b.q(), b.qd());
            for i in 0..b.len() {
                let v = [bqd[i][0] + h * acc[i][0], bqd[i][1] + h * acc[i][1], bqd[i][2] + h * acc[i][2]];
                let x = [bq[i][0] + h * v[0], bq[i][1] + h * v[1], bq[i][2] + h * v[2]];
                finite &= v.iter().chain(&x).all(|a| a.is_finite());
                qd.push(v);
                q.push(x);
            }
        }
        let mut new_free = Vec::with_capacity(ws.sol.sigma_acc.len());
        for &(id, sacc) in &ws.sol.sigma_acc {
            let f = self.free[id].expect("live free variable");
            let v = f.velocity + h * sacc;
            let x = f.value + h * v;
            finite &= v.is_finite() && x.is_finite();
            new_free.push((id, x, v));
        }
        if !finite {
            return false;
        }
        for (b, (q, qd)) in self.bodies.iter_mut().zip(ws.spare.iter_mut()) {
            let (bq, bqd) = b.state_mut();
            std::mem::swap(bq, q);
            std::mem::swap(bqd, qd);
        }
        // 5. Free variables leaving [0, 1]: release or clamp (paper §8, shoelace).
        for (id, x, v) in new_free {
            let f = self.free[id].as_mut().expect("live free variable");
            if f.pinned {
                f.velocity = 0.0;
            } else if (0.0..=1.0).contains(&x) {
                f.value = x;
                f.velocity = v;
            } else {
                f.value = x.clamp(0.0, 1.0);
                f.velocity = 0.0;
                match f.on_exit {
                    OnExit::Release => f.exited = true,
                    OnExit::Clamp => f.pinned = true,
                }
            }
        }
        self.conflicts = std::mem::take(&mut ws.sol.conflicts);
        self.time += h;
        true
    }

    /// Rows `L`, `Ls`, `E` of every active constraint (eq. 8–10), grouped by shared free
    /// variables and transformed for the solver. Buffers are reused from step to step.
    fn assemble(&mut self) {
        let inv_tau = 1.0 / self.tau();
        self.group_constraints();
        let rows = &mut self.ws.rows;
        rows.terms.clear();
        rows.nrows = 0;
        let ngroups = self.ws.members.len();
        rows.groups.resize_with(ngroups, Group::default);
        for (gi, cons) in self.ws.members.iter().enumerate() {
            let g = &mut rows.groups[gi];
            g.reset(cons, rows.nrows);
            for &id in cons {
                for t in &self.constraints[id].as_ref().expect("live").terms {
                    for p in t.param {
                        if let Param::Free(f) = p {
                            if !g.free.contains(&f) {
                                g.free.push(f);
                            }
                        }
                    }
                }
            }
            let nf = g.free.len();
            // Terms first (their count fixes the width of C), evaluated with their derivatives.
            let evals = &mut self.ws.evals;
            evals.clear();
            for &id in cons {
                for t in &self.constraints[id].as_ref().expect("live").terms {
                    let te = self.bodies[t.body].eval_term(t, &self.free);
                    rows.terms.push(te.data);
                    g.terms.push(rows.terms.len() - 1);
                    evals.push(te);
                }
            }
            let w3 = 3 * g.terms.len();
            // Then the rows of each constraint: g, ġ and the velocity-product terms of eq. 10.
            let mut local = 0;
            for &id in cons {
                let c = self.constraints[id].as_ref().expect("live");
                let mut value = [0.0; 3];
                let mut vel = [0.0; 3];
                let mut quad = [0.0; 3];
                let dsig = &mut self.ws.dsig;
                dsig.clear();
                dsig.resize(nf, [0.0; 3]);
                let first_local = local;
                for t in &c.terms {
                    let te = &evals[local];
                    for a in 0..3 {
                        value[a] += t.sign * te.value[a];
                        vel[a] += t.sign * te.vel[a];
                    }
                    // Free parameters of the term: ∂/∂σ (Ls), and eq. 10's σ̇ products.
                    for k in 0..2 {
                        let Some(f) = te.free[k] else { continue };
                        let sd = self.free[f].expect("live free variable").velocity;
                        let j = g.free.iter().position(|&x| x == f).expect("in group");
                        for a in 0..3 {
                            dsig[j][a] += t.sign * te.dv[k][a];
                            vel[a] += t.sign * te.dv[k][a] * sd;
                            quad[a] += t.sign * 2.0 * te.dvd[k][a] * sd;
                        }
                        for l in 0..2 {
                            let Some(f2) = te.free[l] else { continue };
                            let sd2 = self.free[f2].expect("live free variable").velocity;
                            for a in 0..3 {
                                quad[a] += t.sign * te.d2v[k][l][a] * sd * sd2;
                            }
                        }
                    }
                    local += 1;
                }
                for d in &c.dirs {
                    let gv = dot3(*d, [value[0] - c.target[0], value[1] - c.target[1], value[2] - c.target[2]]);
                    let gd = dot3(*d, vel);
                    // Eq. 8–10: g̈ + (2/τ) ġ + (1/τ²) g = 0.
                    g.e_raw.push(-dot3(*d, quad) - 2.0 * inv_tau * gd - inv_tau * inv_tau * gv);
                    g.ls.extend(dsig.iter().map(|v| dot3(*d, *v)));
                    let r = g.raw;
                    g.raw += 1;
                    g.c_raw.resize(g.raw * w3, 0.0);
                    let mut s_row = 0.0;
                    let mut accel = 0.0;
                    for (k, t) in c.terms.iter().enumerate() {
                        let kk = first_local + k;
                        let v = [t.sign * d[0], t.sign * d[1], t.sign * d[2]];
                        g.c_raw[r * w3 + 3 * kk..r * w3 + 3 * kk + 3].copy_from_slice(&v);
                        // (L M⁻¹ Lᵀ)_rr ≈ Σ |coef|² Σ_i w_i² / M_ii, and the unconstrained
                        // acceleration of the row, both estimated with diag M.
                        let td = &rows.terms[g.terms[kk]];
                        let body = &self.bodies[td.body];
                        let f = &self.ws.forces[td.body];
                        let mut wm = 0.0;
                        let mut acc = [0.0; 3];
                        for i in 0..td.len {
                            let m = body.mass_diag(td.idx[i]);
                            wm += td.w[i] * td.w[i] / m;
                            for x in 0..3 {
                                acc[x] += td.w[i] * f[td.idx[i]][x] / m;
                            }
                        }
                        s_row += dot3(v, v) * wm;
                        accel += dot3(v, acc);
                    }
                    g.s_rows.push(s_row);
                    g.accel_raw.push(accel);
                }
            }
            // A pinned parameter acts as a fixed one: no Ls column, no σ̈.
            for (j, &f) in g.free.iter().enumerate() {
                if self.free[f].is_some_and(|v| v.pinned) {
                    let col: Vec<f64> = (0..g.raw).map(|r| g.ls[r * nf + j]).collect();
                    for r in 0..g.raw {
                        g.ls[r * nf + j] = 0.0;
                    }
                    g.pinned.push((j, col));
                }
            }
            g.transform(self.solver, self.epsilon);
            rows.nrows += g.nrows;
        }
    }

    /// Active constraints grouped by shared free variables (union–find), into `ws.members`.
    fn group_constraints(&mut self) {
        let ids: Vec<usize> = (0..self.constraints.len()).filter(|&i| self.is_active(i).unwrap_or(false)).collect();
        let mut parent: Vec<usize> = (0..ids.len()).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut owner = vec![usize::MAX; self.free.len()];
        for (k, &id) in ids.iter().enumerate() {
            for f in self.constraints[id].as_ref().expect("live").free_vars() {
                if owner[f] == usize::MAX {
                    owner[f] = k;
                } else {
                    let (a, b) = (root(&mut parent, k), root(&mut parent, owner[f]));
                    parent[a] = b;
                }
            }
        }
        let mut slot = vec![usize::MAX; ids.len()];
        let members = &mut self.ws.members;
        members.iter_mut().for_each(Vec::clear);
        let mut count = 0;
        for k in 0..ids.len() {
            let r = root(&mut parent, k);
            if slot[r] == usize::MAX {
                slot[r] = count;
                count += 1;
                if members.len() < count {
                    members.push(Vec::new());
                }
            }
            members[slot[r]].push(ids[k]);
        }
        members.truncate(count);
    }

    /// Which kind a constraint is.
    pub fn constraint_kind(&self, id: usize) -> Result<&Kind> {
        Ok(&self.constraint(id)?.kind)
    }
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
