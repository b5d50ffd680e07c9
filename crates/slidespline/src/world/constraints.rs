//! The world's constraints (add, remove, activate; friction, drive, slide state, kink, the
//! last step's forces, targets, free variables, residuals) and its obstacles and contacts.

#[cfg(doc)]
use super::State;
use super::World;
use crate::constraint::{Constraint, ConstraintSet, ConstraintSpec, FreeState, Kind};
use crate::contact::ContactSet;
use crate::error::{Error, Result};
use crate::term::{ConstraintId, FreeVar};

impl World {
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
    /// On a curve with a physical material the kink knot re-discretises the material: its
    /// rest shape stays a function of the material parameter (`force::material::rest`).
    pub fn set_kink(&mut self, id: ConstraintId, on: bool) -> Result<()> {
        self.constraints.set_kink(id, on)?;
        self.guard.reset();
        Ok(())
    }
    /// Friction `μ` at the free parameters of a constraint ([`crate::constraint::slide`]).
    pub fn set_friction(&mut self, id: ConstraintId, mu: f64) -> Result<()> {
        self.guard.reset();
        self.constraints.set_friction(id, &self.bodies, mu)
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
    /// The stick/slip state of a constraint's free parameters (empty without friction or a
    /// drive): part of the state ([`State::slides`]).
    pub fn slide_state(&self, id: ConstraintId) -> Result<Vec<crate::constraint::slide::VarSlide>> {
        Ok(self.constraints.get(id)?.slide.vars.clone())
    }
    /// Set it, as a saved world had it (refused, world unchanged, for another number of entries
    /// or values that are not finite).
    pub fn set_slide_state(&mut self, id: ConstraintId, vars: &[crate::constraint::slide::VarSlide]) -> Result<()> {
        self.constraints.set_slide_vars(id, vars)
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
}
