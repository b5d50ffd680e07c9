//! Curvature sliding (paper §6): `g = P''(s(t)) − C` on the free parameter of an
//! existing sliding constraint (shared variable). Weights `b_i''(s)`,
//! `∂g/∂s = P'''(s)`.

use super::{xyz, Built, Kind, Param, Term};
use crate::error::{self, Result};
use crate::world::World;

/// Constrain `P''` at the free parameter of constraint `of` to `curvature` (default: its value now).
pub fn build(world: &World, of: usize, curvature: Option<[f64; 3]>) -> Result<Built> {
    let (body, free) = world.shared_free_var(of, "sliding")?;
    let target = match curvature {
        Some(c) => error::finite3("curvature", c)?,
        None => world.curve(body)?.eval(world.free_var(free)?.value, 2),
    };
    Ok(Built {
        kind: Kind::CurvatureSliding { of },
        terms: vec![Term::curve(body, 2, Param::Free(free), 1.0)],
        dirs: xyz(),
        target,
        new_free: vec![],
    })
}
