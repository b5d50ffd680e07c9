//! Fixed control point: `g = q_k − A`. Weights `δ_ik`, no free variable.

use super::{axes_rows, Built, Kind, Param, Term};
use crate::error::{self, Error, Result};
use crate::world::World;

/// Hold control point `index` of `body` at `target` (default: where it is now) on `axes`.
pub fn build(world: &World, body: usize, index: usize, target: Option<[f64; 3]>, axes: &str) -> Result<Built> {
    let curve = world.curve(body)?;
    if index >= curve.len() {
        return Err(Error::arg(
            "index",
            format!("must be < {} (the number of control points), got {index}", curve.len()),
        ));
    }
    let dirs = axes_rows(axes)?;
    let target = match target {
        Some(t) => error::finite3("target", t)?,
        None => curve.control_points()[index],
    };
    Ok(Built {
        kind: Kind::FixedControlPoint { index },
        terms: vec![Term::curve(body, 0, Param::Control(index), 1.0)],
        dirs,
        target,
        new_free: vec![],
    })
}
