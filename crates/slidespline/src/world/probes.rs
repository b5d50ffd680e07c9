//! The world's probes: add, edit and remove them; their energy, which the divergence guard
//! counts as work done from outside when a probe is edited.

use super::World;
use crate::error::{Error, Result};
use crate::force::probe::Probe;
use crate::term::{BodyId, ProbeId};

impl World {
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
    pub(super) fn probe_energy(&self) -> f64 {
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
}

fn unknown_probe(id: ProbeId) -> Error {
    Error::UnknownHandle(format!("no probe {id} in this world"))
}
