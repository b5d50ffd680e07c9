//! The world's dynamics: [`World::step`] runs the step pipeline ([`crate::pipeline`]) under
//! the divergence guard ([`crate::guard`]), rolling back to the last good state on a blow-up.

use super::{check_band_bodies, check_linear_solver, World};
use crate::error::{Error, Result};
use crate::guard;
use crate::integrator::Integrator;
use crate::pipeline;
use crate::solver::LinearSolver;

impl World {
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
        if self.settings.integrator == Integrator::Implicit && self.settings.linear == LinearSolver::Band {
            check_band_bodies(&self.bodies)?;
        }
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
