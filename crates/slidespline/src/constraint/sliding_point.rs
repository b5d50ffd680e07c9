//! Sliding point (paper eq. 7): `g = P(s(t)) − P0`. The curve passes through
//! `P0` at a parameter `s(t)` that is a free variable of the dynamics
//! (eq. 9–13). Weights `b_i(s)`, `∂g/∂s = P'(s)`.

use super::{xyz, Built, FreeVar, Kind, OnExit, Param, Term};
use crate::error::{self, Result};
use crate::world::World;

/// Make `body` pass through `target` at a free parameter starting at `s`.
///
/// `s = None` starts at the curve point closest to `target`; `target = None` uses `P(s)`.
pub fn build(world: &World, body: usize, s: Option<f64>, target: Option<[f64; 3]>, on_exit: OnExit) -> Result<Built> {
    let curve = world.curve(body)?;
    let target = target.map(|t| error::finite3("target", t)).transpose()?;
    let s = match (s, target) {
        (Some(s), _) => error::unit("s", s)?,
        (None, Some(t)) => curve.closest_parameter(t),
        (None, None) => {
            return Err(crate::error::Error::arg("target", "a SlidingPoint needs a target or an s"));
        }
    };
    let target = target.unwrap_or_else(|| curve.eval(s, 0));
    Ok(Built {
        kind: Kind::SlidingPoint,
        terms: vec![Term { body, order: 0, param: Param::NewFree(0), sign: 1.0 }],
        dirs: xyz(),
        target,
        new_free: vec![FreeVar::new(body, s, on_exit)],
    })
}
