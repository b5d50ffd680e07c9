//! Stage 1 of the implicit step (parent module): the forces `B` and, in the same pass, `H` of
//! every body whose `H` couples the axes; which curves take the springs' separable bound.

use super::{Factor, ImplicitWs};
use crate::arena::Arena;
use crate::body::{Body, BodySet, Curve};
use crate::force::probe::Probe;
use crate::math::block_band::BlockBand;
use crate::term::FreeVars;

/// Whether the linearly implicit step takes the springs' constant separable bound for curve
/// `c` (module docs, "Springs"): the damping the bound adds to the slowest transverse mode,
/// at most `h ω̃₁²` ([`Curve::spring_bound_rate`]), does not exceed the curve's own damping
/// rate `γ`. Cached per `(h, γ, α, β)` and basis (kinks).
fn spring_bound_ok(cache: &mut Option<BoundKey>, c: &Curve, h: f64) -> bool {
    let p = c.params;
    let key = [h, p.damping, p.stretch, p.bend];
    match cache {
        Some((k0, kinks, ok)) if *k0 == key && kinks[..] == *c.kinks() => *ok,
        _ => {
            let ok = c.spring_bound_rate().is_none_or(|w2| h * w2 <= p.damping);
            *cache = Some((key, c.kinks().to_vec(), ok));
            ok
        }
    }
}

/// `(h, γ, α, β)`, the kinks and the decision of [`spring_bound_ok`].
pub(super) type BoundKey = ([f64; 4], Vec<f64>, bool);

/// Stage 1 of the implicit step: `B` of every body and probe as [`crate::force::accumulate`]
/// and, in the same pass, `H = (1 + hγ) M ⊗ I₃ + h² K` of every coupled body (its lower
/// triangle; factored by [`super::solve`]). A curve is coupled when a material or an enabled
/// probe acts on it, or springs whose separable bound is not taken (`spring_bound_ok`, and
/// always with Newton iterations: `ws.exact_springs`): a probe `½ k |P(s) − target|²` adds
/// `h² k w wᵀ ⊗ I₃` (`w_i = b_i(s)`, its exact, constant Hessian). A surface is coupled when
/// it has a material (its probes are then linearised the same way); probes on other surfaces
/// stay explicit.
pub fn forces(
    bodies: &BodySet,
    probes: &Arena<Probe>,
    free: &FreeVars,
    gravity: [f64; 3],
    h: f64,
    forces: &mut Vec<Vec<[f64; 3]>>,
    ws: &mut ImplicitWs,
) {
    let exact_springs = ws.exact_springs;
    let nb = bodies.len();
    forces.resize_with(nb, Vec::new);
    ws.hbands.resize_with(nb, || None);
    ws.factors.resize_with(nb, || Factor::None);
    ws.coupled.clear();
    ws.bound_ok.resize_with(nb, || None);
    for (body, cache) in bodies.as_slice().iter().zip(ws.bound_ok.iter_mut()) {
        let coupled = match body {
            Body::Curve(c) => c.couples_axes(exact_springs || !spring_bound_ok(cache, c, h)),
            Body::Surface(s) => s.couples_axes(),
        };
        ws.coupled.push(coupled);
    }
    for p in probes.values() {
        if p.enabled && p.stiffness > 0.0 && matches!(bodies[p.body], Body::Curve(_)) {
            ws.coupled[p.body.index()] = true;
        }
    }
    for (b, (body, f)) in bodies.as_slice().iter().zip(forces.iter_mut()).enumerate() {
        f.resize(body.len(), [0.0; 3]);
        // Take back the storage of last step's factor.
        if ws.factors[b].coupled() {
            if let Factor::Coupled(band) = std::mem::replace(&mut ws.factors[b], Factor::None) {
                ws.hbands[b] = Some(band);
            }
        }
        if ws.coupled[b] {
            let band = ws.hbands[b].get_or_insert_with(BlockBand::default);
            body.forces_and_implicit_matrix(gravity, f, &mut ws.scratch, h, band);
        } else {
            body.forces(gravity, f, &mut ws.scratch);
        }
    }
    for p in probes.values() {
        p.add_force(bodies, free, forces);
        let b = p.body.index();
        if let (true, Some(band)) = (ws.coupled[b], ws.hbands[b].as_mut()) {
            p.add_hessian(bodies, free, h * h, band);
        }
    }
}
