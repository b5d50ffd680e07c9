//! Fixed point (paper §3.2): `g = P(s0) − A`, on all axes or on some of them
//! (the paper's one- and two-coordinate forms). Weights `b_i(s0)`, no free variable.

use super::{axes_rows, Built, Kind, Param, Term};
use crate::error::{self, Result};
use crate::world::World;

/// Hold the point `P(s)` of `body` at `target` (default: where it is now) on `axes`.
pub fn build(world: &World, body: usize, s: f64, target: Option<[f64; 3]>, axes: &str) -> Result<Built> {
    error::unit("s", s)?;
    let dirs = axes_rows(axes)?;
    let curve = world.curve(body)?;
    let target = match target {
        Some(t) => error::finite3("target", t)?,
        None => curve.eval(s, 0),
    };
    Ok(Built {
        kind: Kind::FixedPoint { s },
        terms: vec![Term { body, order: 0, param: Param::Fixed(s), sign: 1.0 }],
        dirs,
        target,
        new_free: vec![],
    })
}
