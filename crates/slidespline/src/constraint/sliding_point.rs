//! Sliding point (paper eq. 7): `g = P(s(t)) − P0`. The curve passes through
//! `P0` at a parameter `s(t)` that is a free variable of the dynamics
//! (eq. 9–13). Weights `b_i(s)`, `∂g/∂s = P'(s)`.
//!
//! On a surface (paper §7): `g = P(u(t), v(t)) − A`, two free variables, weights
//! `b_i(u) b_j(v)`, `∂g/∂u = P_u`, `∂g/∂v = P_v` — a tissue sliding on a stake.

use super::{xyz, Built, FreeVar, Kind, OnExit, Param, Term};
use crate::body::BodySet;
use crate::error::{self, Result};
use crate::term::BodyId;

/// Make `body` pass through `target` at a free parameter starting at `s`.
///
/// `s = None` starts at the curve point closest to `target`; `target = None` uses `P(s)`.
pub fn build(
    bodies: &BodySet,
    body: BodyId,
    s: Option<f64>,
    target: Option<[f64; 3]>,
    on_exit: OnExit,
) -> Result<Built> {
    let curve = bodies.curve(body)?;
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
        terms: vec![Term::curve(body, 0, Param::NewFree(0), 1.0)],
        dirs: xyz(),
        target,
        new_free: vec![FreeVar::new(body, s, on_exit)],
    })
}

/// Make surface `body` pass through `target` at free parameters starting at `uv`
/// (default: the closest surface point to `target`).
pub fn build_surface(
    bodies: &BodySet,
    body: BodyId,
    uv: Option<[f64; 2]>,
    target: Option<[f64; 3]>,
    on_exit: OnExit,
) -> Result<Built> {
    let surface = bodies.surface(body)?;
    let target = target.map(|t| error::finite3("target", t)).transpose()?;
    let uv = match (uv, target) {
        (Some(uv), _) => [error::unit("uv[0]", uv[0])?, error::unit("uv[1]", uv[1])?],
        (None, Some(t)) => surface.closest_parameter(t),
        (None, None) => return Err(crate::error::Error::arg("target", "a SlidingPoint needs a target or a uv")),
    };
    let target = target.unwrap_or_else(|| surface.eval(uv[0], uv[1], 0, 0));
    Ok(Built {
        kind: Kind::SurfaceSlidingPoint,
        terms: vec![Term::surface(body, [0, 0], [Param::NewFree(0), Param::NewFree(1)], 1.0)],
        dirs: xyz(),
        target,
        new_free: vec![FreeVar::new(body, uv[0], on_exit), FreeVar::new(body, uv[1], on_exit)],
    })
}
