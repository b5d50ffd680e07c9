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
//! Contact will add a stage between 2 and 4 (its unilateral rows join the same system);
//! the implicit integrator replaces 3–5 by one saddle-point solve of its own (DESIGN §5).

use crate::arena::Arena;
use crate::body::{BodySet, Scratch};
use crate::constraint::ConstraintSet;
use crate::force::{self, probe::Probe};
use crate::guard;
use crate::integrator::{self, explicit, implicit, Integrator};
use crate::settings::Settings;
use crate::solver::rows::{self, AssembleWs, Rows};
use crate::solver::{self, transform, Solution, SolverWs};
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
    wraps: Vec<force::kink::Wrap>,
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
}

/// One step. On success, the constraints whose rows conflicted; `None` (and the bodies and
/// free variables unchanged, but for clamped parameters released by stage 4) if the new
/// state would not be finite.
pub fn step(
    bodies: &mut BodySet,
    set: &mut ConstraintSet,
    probes: &Arena<Probe>,
    settings: &Settings,
    ws: &mut Workspace,
) -> Option<Vec<ConstraintId>> {
    let inv_tau = 1.0 / settings.tau();
    // 0. Kink knots follow the rings (issue 15).
    set.kink_wraps(&mut ws.wraps);
    if !ws.wraps.is_empty()
        || bodies.as_slice().iter().any(|b| matches!(b, crate::body::Body::Curve(c) if !c.kinks().is_empty()))
    {
        force::kink::follow(bodies, &mut ws.wraps);
    }
    // 1. Forces B.
    force::accumulate(bodies, probes, set.free(), settings.gravity(), &mut ws.forces, &mut ws.scratch);
    // Springs that straddle a ring with `kink` on are measured through it (issue 15).
    set.kink_wraps(&mut ws.wraps);
    force::kink::apply(bodies, &mut ws.wraps, Some(&mut ws.forces));
    ws.vdotb = guard::power(bodies, &ws.forces);
    // 2. Constraint rows (eq. 8–10); frames that follow a surface are re-read first.
    set.update_moving_frames(bodies);
    rows::assemble(bodies, set, &ws.forces, inv_tau, &mut ws.rows, &mut ws.asm);
    if settings.integrator == Integrator::Implicit {
        return implicit_stages(bodies, set, settings, ws);
    }
    // 3. Transform for the free variables' resolution (eq. 12/13).
    transform::apply(&mut ws.rows, settings.solver, settings.epsilon());
    if ws.want_stab {
        ws.stab = guard::stabilisation_energy(&ws.rows, inv_tau * inv_tau);
    }
    // 4. Solve (*) for A and λ, then σ̈, conflicts and released pins.
    solver::solve(bodies, &ws.forces, &ws.rows, settings.linear, &mut ws.sol, &mut ws.solver);
    let inv_tau2 = 1.0 / (settings.tau() * settings.tau());
    transform::recover(&ws.rows, &mut ws.sol, set.free_mut(), inv_tau2);
    // 5. Integrate into spare buffers; commit only if finite.
    let h = settings.timestep();
    if !explicit::advance(bodies, set.free(), &ws.sol, h, &mut ws.spare, &mut ws.free_out) {
        return None;
    }
    explicit::commit(bodies, &mut ws.spare);
    ws.steps += 1;
    ws.work = guard::target_work(set, &ws.rows, &ws.sol.lambda, 1.0, inv_tau * inv_tau, &mut ws.targets, ws.steps);
    // 6. Domain exit (paper §8).
    integrator::exit(set.free_mut(), &ws.free_out);
    Some(std::mem::take(&mut ws.sol.conflicts))
}

/// Stages 3–5 of the linearly implicit step (`integrator/implicit/`), then stage 6: the rows'
/// right-hand side becomes the position-level `−β g/h (− Ls σ̇)`, the same transform (eq. 12/13)
/// is applied, the saddle-point system with `H = (1 + hγ) M + h² K` is solved for `v⁺` and the
/// impulses, `σ̇⁺` is recovered, and `q⁺ = q + h v⁺`, `σ⁺ = σ + h σ̇⁺`.
fn implicit_stages(
    bodies: &mut BodySet,
    set: &mut ConstraintSet,
    settings: &Settings,
    ws: &mut Workspace,
) -> Option<Vec<ConstraintId>> {
    let (h, beta) = (settings.timestep(), settings.drift());
    implicit::prepare(&mut ws.rows, set.free(), settings.solver, h, beta);
    transform::apply(&mut ws.rows, settings.solver, settings.epsilon());
    if ws.want_stab {
        ws.stab = guard::stabilisation_energy(&ws.rows, (beta / h).powi(2));
    }
    implicit::solve(bodies, &ws.forces, &mut ws.rows, h, &mut ws.sol, &mut ws.implicit);
    // The conflict floor: a regularisation impulse δΛ sustains a residual h δΛ / β.
    transform::recover(&ws.rows, &mut ws.sol, set.free_mut(), beta / h);
    if !implicit::advance(bodies, set.free(), &ws.sol, settings.solver, h, &mut ws.spare, &mut ws.free_out) {
        return None;
    }
    explicit::commit(bodies, &mut ws.spare);
    ws.steps += 1;
    ws.work = guard::target_work(set, &ws.rows, &ws.sol.lambda, 1.0 / h, (beta / h).powi(2), &mut ws.targets, ws.steps);
    integrator::exit(set.free_mut(), &ws.free_out);
    Some(std::mem::take(&mut ws.sol.conflicts))
}
