//! The world's evolving state: [`State`], the energies, and snapshot / restore.

use super::World;
#[cfg(doc)]
use crate::contact::ContactSet;
use crate::error::{Error, Result};
use crate::force;
use crate::term::{ConstraintId, FreeVars};

use crate::integrator::explicit::BodyState;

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

impl World {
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
}
