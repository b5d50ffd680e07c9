//! Everything that goes into the right-hand side `B` of eq. 2 (and, for the implicit
//! integrator to come, into its Jacobian `K = −∂B/∂q`).
//!
//! Per body (in [`crate::body`]): gravity `m g ∫ b_i`, the variational energy
//! `−(α K1 + β K2) q`, the discrete springs ([`springs`]) of a curve or the cloth springs of a
//! surface. Damping `−γ M q̇` is added by the solver (see [`crate::body::Body::forces`]).
//! Across bodies: probes ([`probe`]). A new force goes here: a file with its force (and
//! energy), one call in [`accumulate`].

pub mod cloth;
pub mod kink;
pub mod material;
pub mod probe;
pub mod springs;

use crate::arena::Arena;
use crate::body::{BodySet, Scratch};
use crate::term::FreeVars;
use probe::Probe;

/// `B` of every body into `forces` (one `(n_b, 3)` buffer per body, resized here).
pub fn accumulate(
    bodies: &BodySet,
    probes: &Arena<Probe>,
    free: &FreeVars,
    gravity: [f64; 3],
    forces: &mut Vec<Vec<[f64; 3]>>,
    scratch: &mut Scratch,
) {
    forces.resize_with(bodies.len(), Vec::new);
    for (b, f) in bodies.as_slice().iter().zip(forces.iter_mut()) {
        f.resize(b.len(), [0.0; 3]);
        b.forces(gravity, f, scratch);
    }
    for p in probes.values() {
        p.add_force(bodies, free, forces);
    }
}

/// `(kinetic, gravity, elastic, springs, probes)` energies.
pub fn energies(bodies: &BodySet, probes: &Arena<Probe>, free: &FreeVars, gravity: [f64; 3]) -> [f64; 5] {
    let mut e = [0.0; 5];
    for b in bodies.as_slice() {
        let be = b.energies(gravity);
        for k in 0..4 {
            e[k] += be[k];
        }
    }
    e[4] = probes.values().map(|p| p.energy(bodies, free)).sum();
    e
}
