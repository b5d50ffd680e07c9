//! One step as a list of stages (as MuJoCo's `mj_forward`), over a body set, a constraint set
//! and the probes, with a [`Workspace`] of scratch buffers only (droppable at any time, as
//! rapier's `PhysicsPipeline`):
//!
//! 1. forces: `B` of every body and probe ([`crate::force`]);
//! 2. constraint rows `g`, `L`, `Ls`, `E` (eq. 8–10, [`crate::solver::rows`]);
//! 3. transform for `epsilon` (eq. 13) or `exact` (system 12, [`crate::solver::transform`]);
//! 4. solve (*) for `A`, `λ` ([`crate::solver::schur`] or [`crate::solver::kkt`]), then `σ̈`;
//! 5. integrate: semi-implicit Euler ([`crate::integrator::explicit`]), kept only if finite;
//!    the work of the moving targets over the step is kept for the divergence guard
//!    ([`crate::guard`], which `World::step` runs around this function);
//! 6. domain exit: free variables leaving `[0, 1]` release or clamp ([`crate::integrator::exit`]).
//!
//! Contact ([`crate::contact`]) wraps stages 3–4 of either integrator: its unilateral rows
//! join the same system, solved again until the active set settles; the implicit integrator replaces 3–5 by one saddle-point solve of its own (DESIGN §5).

use crate::arena::Arena;
use crate::body::{BodySet, Scratch};
use crate::constraint::{slide, ConstraintSet};
use crate::contact::ContactSet;
use crate::force::{self, probe::Probe};
use crate::guard;
use crate::integrator::{self, explicit, implicit, Integrator};
use crate::settings::Settings;
use crate::solver::rows::{self, AssembleWs, Rows};
use crate::solver::{self, transform, Solution, SolverKind, SolverWs};
use crate::term::{ConstraintId, FreeVarId};

/// Scratch buffers of one step; nothing in here outlives a step's meaning.
#[derive(Default)]
pub struct Workspace {
    forces: Vec<Vec<[f64; 3]>>,
    scratch: Scratch,
    asm: AssembleWs,
    rows: Rows,
    sol: Solution,
    solver: SolverWs,
    spare: Vec<explicit::BodyState>,
    free_out: Vec<(FreeVarId, f64, f64)>,
    implicit: implicit::ImplicitWs,
    /// The sliding parameters' geometric stiffness (`integrator/implicit/geometric.rs`).
    geometric: implicit::geometric::Geometric,
    wraps: Vec<force::kink::Wrap>,
    /// `B` before the rings' known forces (friction and drive), to solve a step again.
    slide_base: Vec<Vec<[f64; 3]>>,
    /// `v · B(q)` at the state the last step started from (the divergence guard's shadow
    /// energy, [`crate::guard`]).
    pub(crate) vdotb: f64,
    /// The stabilisation energy at that state ([`crate::guard::stabilisation_energy`]).
    pub(crate) stab: f64,
    /// Whether this step starts at a state the guard checks (then `stab` is computed).
    pub(crate) want_stab: bool,
    /// Work of the moving targets over the last step ([`crate::guard::target_work`]).
    pub(crate) work: f64,
    targets: guard::Targets,
    steps: u64,
}

impl Workspace {
    /// Symbolic analyses done by the sparse KKT path so far.
    pub fn kkt_analyses(&self) -> usize {
        self.solver.kkt_analyses()
    }
    /// The Newton step norms of the last implicit step (empty for the linearly implicit one).
    pub fn newton_history(&self) -> &[f64] {
        &self.implicit.newton.history
    }
}

/// One step. On success, the constraints whose rows conflicted; `None` (and the bodies and
/// free variables unchanged, but for clamped parameters released by stage 4) if the new
/// state would not be finite.
pub fn step(
    bodies: &mut BodySet,
    set: &mut ConstraintSet,
    probes: &Arena<Probe>,
    contacts: &mut ContactSet,
    settings: &Settings,
    ws: &mut Workspace,
) -> Option<Vec<ConstraintId>> {
    let inv_tau = 1.0 / settings.tau();
    // 0. Friction and drive at sliding points (issue 10): stuck and speed-driven parameters
    // are held at their rates.
    slide::before_step(set, bodies);
    // Kink knots follow the rings (issue 15).
    set.kink_wraps(&mut ws.wraps);
    if !ws.wraps.is_empty()
        || bodies.as_slice().iter().any(|b| matches!(b, crate::body::Body::Curve(c) if !c.kinks().is_empty()))
    {
        force::kink::follow(bodies, &mut ws.wraps);
    }
    // 1. Forces B (and, for the implicit step, its matrix H in the same pass).
    if settings.integrator == Integrator::Implicit {
        let (g, h) = (settings.gravity(), settings.timestep());
        ws.implicit.exact_springs = settings.newton_iterations() > 1;
        implicit::forces(bodies, probes, set.free(), g, h, &mut ws.forces, &mut ws.implicit);
    } else {
        force::accumulate(bodies, probes, set.free(), settings.gravity(), &mut ws.forces, &mut ws.scratch);
    }
    // Springs that straddle a ring with `kink` on are measured through it (issue 15).
    set.kink_wraps(&mut ws.wraps);
    force::kink::apply(bodies, &mut ws.wraps, Some(&mut ws.forces));
    ws.vdotb = guard::power(bodies, &ws.forces);
    // 2. Constraint rows (eq. 8–10); frames that follow a surface are re-read first.
    set.update_moving_frames(bodies);
    let slides = slide::any_on(set);
    if slides {
        ws.slide_base.clone_from(&ws.forces);
    }
    rows::assemble(bodies, set, &ws.forces, inv_tau, &mut ws.rows, &mut ws.asm);
    // The rings' known tangential forces (force drive, sliding friction) join B.
    slide::apply_forces(set, &ws.rows, &mut ws.forces);
    if settings.integrator == Integrator::Implicit {
        return implicit_stages(bodies, set, probes, contacts, settings, ws);
    }
    let inv_tau2 = 1.0 / (settings.tau() * settings.tau());
    let h = settings.timestep();
    for pass in 0.. {
        // 3. Transform for the free variables' resolution (eq. 12/13).
        // 4. Solve (*) for A and λ, then σ̈, conflicts and released pins.
        // Contact (`crate::contact`): 3–4 repeated with the active contact rows until they settle.
        // The guard's stabilisation energy is read right after the transform (`crate::guard`).
        let solver_ws = &mut ws.solver;
        let (want_stab, stab) = (ws.want_stab, &mut ws.stab);
        contacts.solve_with(
            bodies,
            set,
            settings,
            &mut ws.rows,
            &mut ws.forces,
            &mut ws.sol,
            |rows| {
                transform::apply(rows, settings.solver, settings.epsilon());
                if want_stab {
                    *stab = guard::stabilisation_energy(rows, inv_tau * inv_tau);
                }
            },
            |rows, forces, sol| solver::solve(bodies, forces, rows, settings.linear, sol, solver_ws),
        );
        transform::recover(&ws.rows, &mut ws.sol, set.free_mut(), inv_tau2);
        // A slipping ring whose friction was not admissible is solved again (`slide::revise`).
        if !slides
            || pass == slide::MAX_REVISIONS
            || !slide::revise(set, bodies, &ws.rows, &ws.sol, 1.0, slide::RateOf::Explicit(h))
        {
            break;
        }
        ws.forces.clone_from(&ws.slide_base);
        rows::assemble(bodies, set, &ws.forces, inv_tau, &mut ws.rows, &mut ws.asm);
        slide::apply_forces(set, &ws.rows, &mut ws.forces);
    }
    slide::after_solve(set, &ws.rows, &ws.sol, 1.0);
    // 5. Integrate into spare buffers; commit only if finite.
    if !explicit::advance(bodies, set.free(), &ws.sol, h, &mut ws.spare, &mut ws.free_out) {
        return None;
    }
    explicit::commit(bodies, &mut ws.spare);
    ws.steps += 1;
    ws.work = guard::target_work(set, &ws.rows, &ws.sol.lambda, 1.0, inv_tau * inv_tau, &mut ws.targets, ws.steps);
    ws.work += contacts.work(bodies);
    // 6. Domain exit (paper §8); a slipping ring whose lace stopped catches it.
    integrator::exit(set.free_mut(), &ws.free_out);
    slide::after_step(set);
    Some(std::mem::take(&mut ws.sol.conflicts))
}

/// Stages 3–5 of the linearly implicit step (`integrator/implicit/`), then stage 6: the rows'
/// right-hand side becomes the position-level `−β g/h (− Ls σ̇)`, the same transform (eq. 12/13)
/// is applied, the saddle-point system with `H = (1 + hγ) M + h² K` is solved for `v⁺` and the
/// impulses, `σ̇⁺` is recovered, and `q⁺ = q + h v⁺`, `σ⁺ = σ + h σ̇⁺`.
fn implicit_stages(
    bodies: &mut BodySet,
    set: &mut ConstraintSet,
    probes: &Arena<Probe>,
    contacts: &mut ContactSet,
    settings: &Settings,
    ws: &mut Workspace,
) -> Option<Vec<ConstraintId>> {
    let (h, beta) = (settings.timestep(), settings.drift());
    let iterations = settings.newton_iterations();
    let slides = slide::any_on(set);
    let rate = match settings.solver {
        crate::solver::SolverKind::Epsilon => slide::RateOf::ImplicitEpsilon,
        crate::solver::SolverKind::Exact => slide::RateOf::ImplicitExact,
    };
    // The sliding points' `λ · P''(s)` in the `s`-block (implicit/geometric.rs), linearised
    // about the last step's force, which the world's state holds (`World::state`): one solve.
    // A sliding point without a last force (first step, just added, an old file's state):
    // `λ` from one predictor solve of this step without the term (not with obstacles: it would
    // move the contacts' active set).
    let mut predict = false;
    if geometric_on(settings) {
        predict = ws.geometric.measure(bodies, set, contacts) && contacts.is_empty();
    } else {
        ws.geometric.clear();
    }
    for pass in 0.. {
        if pass > 0 {
            // A slipping ring whose friction was not admissible: solved again (`slide::revise`).
            ws.forces.clone_from(&ws.slide_base);
            set.update_moving_frames(bodies);
            rows::assemble(bodies, set, &ws.forces, 1.0 / settings.tau(), &mut ws.rows, &mut ws.asm);
            slide::apply_forces(set, &ws.rows, &mut ws.forces);
        }
        if iterations == 1 {
            ws.implicit.newton.history.clear();
            implicit::prepare(&mut ws.rows, set.free(), settings.solver, h, beta);
            slide::implicit_rhs(&mut ws.rows, set.free());
            if pass == 0 && predict {
                ws.geometric.clear();
                implicit_solve(bodies, set, contacts, settings, ws);
                ws.geometric.measure(bodies, set, contacts);
            }
            implicit_solve(bodies, set, contacts, settings, ws);
        } else {
            // Newton on backward Euler (integrator/implicit/newton.rs): iteration 0 is the
            // linearly implicit step; later ones re-linearise at the iterate q + h v^k.
            ws.implicit.newton.begin(bodies, set.free());
            for k in 0..iterations {
                if k > 0 {
                    ws.implicit.newton.set_iterate(bodies, set.free_mut(), h);
                    let (g, fv) = (settings.gravity(), set.free());
                    implicit::forces(bodies, probes, fv, g, h, &mut ws.forces, &mut ws.implicit);
                    set.kink_wraps(&mut ws.wraps);
                    force::kink::apply(bodies, &mut ws.wraps, Some(&mut ws.forces));
                    let mut newton = std::mem::take(&mut ws.implicit.newton);
                    newton.add_jacobian_term(bodies, &mut ws.implicit, h, &mut ws.forces);
                    ws.implicit.newton = newton;
                    set.update_moving_frames(bodies);
                    rows::assemble(bodies, set, &ws.forces, 1.0 / settings.tau(), &mut ws.rows, &mut ws.asm);
                    slide::apply_forces(set, &ws.rows, &mut ws.forces);
                }
                ws.implicit.newton.prepare(&mut ws.rows, set.free(), settings.solver, h, beta, k == 0);
                if k == 0 {
                    slide::implicit_rhs(&mut ws.rows, set.free());
                }
                implicit_solve(bodies, set, contacts, settings, ws);
                let norm = ws.implicit.newton.record(&ws.sol, set.free(), settings.solver, h);
                if !norm.is_finite() || norm < settings.newton_tolerance() {
                    break;
                }
            }
            ws.implicit.newton.end(bodies, set.free_mut());
        }
        if !slides || pass == slide::MAX_REVISIONS || !slide::revise(set, bodies, &ws.rows, &ws.sol, 1.0 / h, rate) {
            break;
        }
    }
    slide::after_solve(set, &ws.rows, &ws.sol, 1.0 / h);
    if !implicit::advance(bodies, set.free(), &ws.sol, settings.solver, h, &mut ws.spare, &mut ws.free_out) {
        return None;
    }
    explicit::commit(bodies, &mut ws.spare);
    ws.steps += 1;
    ws.work = guard::target_work(set, &ws.rows, &ws.sol.lambda, 1.0 / h, (beta / h).powi(2), &mut ws.targets, ws.steps);
    ws.work += contacts.work(bodies);
    integrator::exit(set.free_mut(), &ws.free_out);
    slide::after_step(set);
    Some(std::mem::take(&mut ws.sol.conflicts))
}

/// Whether the sliding points' geometric stiffness applies
/// (`integrator/implicit/geometric.rs`): the linearly implicit step with `epsilon`. With
/// obstacles too: its `λ` is the last step's (state), so the contacts' active-set solves see
/// one fixed `s`-block (session 3's predictor solves, which would have moved the active set,
/// kept it off there).
fn geometric_on(settings: &Settings) -> bool {
    settings.solver == SolverKind::Epsilon && settings.newton_iterations() == 1
}

/// The transform (eq. 12/13), the saddle-point solve with `H` and the recovery of `σ̇⁺` of one
/// (linearised) implicit system whose rows' right-hand side is set.
fn implicit_solve(
    bodies: &BodySet,
    set: &mut ConstraintSet,
    contacts: &mut ContactSet,
    settings: &Settings,
    ws: &mut Workspace,
) {
    let (h, beta) = (settings.timestep(), settings.drift());
    // Contact (`crate::contact`): repeated with the active contact rows until they settle.
    let geometric = geometric_on(settings);
    let geo = &mut ws.geometric;
    let implicit_ws = &mut ws.implicit;
    implicit_ws.linear = settings.linear;
    let (want_stab, stab) = (ws.want_stab, &mut ws.stab);
    contacts.solve_with(
        bodies,
        set,
        settings,
        &mut ws.rows,
        &mut ws.forces,
        &mut ws.sol,
        |rows| {
            transform::apply(rows, settings.solver, settings.epsilon());
            if geometric {
                geo.apply(rows, h);
            }
            if want_stab {
                *stab = guard::stabilisation_energy(rows, (beta / h).powi(2));
            }
        },
        |rows, forces, sol| implicit::solve(bodies, forces, rows, h, sol, implicit_ws),
    );
    // The conflict floor: a regularisation impulse δΛ sustains a residual h δΛ / β.
    transform::recover(&ws.rows, &mut ws.sol, set.free_mut(), beta / h);
    if geometric {
        ws.geometric.recover(&mut ws.sol);
    }
}
