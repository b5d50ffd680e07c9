//! Fixed control point: `g = q_k − A`. Weights `δ_ik`, no free variable.

use super::{Axes, Built, Kind, Param, Term};
use crate::body::BodySet;
use crate::error::{self, Error, Result};
use crate::term::BodyId;

/// Hold control point `index` of `body` at `target` (default: where it is now) on `axes`.
pub fn build(bodies: &BodySet, body: BodyId, index: usize, target: Option<[f64; 3]>, axes: Axes) -> Result<Built> {
    let curve = bodies.curve(body)?;
    if index >= curve.len() {
        return Err(Error::arg(
            "index",
            format!("must be < {} (the number of control points), got {index}", curve.len()),
        ));
    }
    let dirs = axes.rows();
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
