//! Fixed point (paper §3.2): `g = P(s0) − A`, on all axes or on some of them
//! (the paper's one- and two-coordinate forms). Weights `b_i(s0)`, no free variable.
//! On a surface: `g = P(u0, v0) − A`, weights `b_i(u0) b_j(v0)`.

use super::{Axes, Built, Kind, Param, Term};
use crate::body::BodySet;
use crate::error::{self, Result};
use crate::term::BodyId;

/// Hold the point `P(s)` of `body` at `target` (default: where it is now) on `axes`.
pub fn build(bodies: &BodySet, body: BodyId, s: f64, target: Option<[f64; 3]>, axes: Axes) -> Result<Built> {
    error::unit("s", s)?;
    let dirs = axes.rows();
    let curve = bodies.curve(body)?;
    let target = match target {
        Some(t) => error::finite3("target", t)?,
        None => curve.eval(s, 0),
    };
    Ok(Built {
        kind: Kind::FixedPoint { s },
        terms: vec![Term::curve(body, 0, Param::Fixed(s), 1.0)],
        dirs,
        target,
        new_free: vec![],
    })
}

/// Hold the point `P(u, v)` of surface `body` at `target` (default: where it is now) on `axes`.
pub fn build_surface(
    bodies: &BodySet,
    body: BodyId,
    uv: [f64; 2],
    target: Option<[f64; 3]>,
    axes: Axes,
) -> Result<Built> {
    error::unit("uv[0]", uv[0])?;
    error::unit("uv[1]", uv[1])?;
    let dirs = axes.rows();
    let surface = bodies.surface(body)?;
    let target = match target {
        Some(t) => error::finite3("target", t)?,
        None => surface.eval(uv[0], uv[1], 0, 0),
    };
    Ok(Built {
        kind: Kind::SurfaceFixedPoint { uv },
        terms: vec![Term::surface(body, [0, 0], [Param::Fixed(uv[0]), Param::Fixed(uv[1])], 1.0)],
        dirs,
        target,
        new_free: vec![],
    })
}
