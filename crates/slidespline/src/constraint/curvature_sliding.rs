//! Curvature sliding (paper §6): `g = P''(s(t)) − C` on the free parameter of an
//! existing sliding constraint (shared variable). Weights `b_i''(s)`,
//! `∂g/∂s = P'''(s)`.

use super::{xyz, Built, Kind, Param, SharedFree, Term};
use crate::body::BodySet;
use crate::error::{self, Result};

/// Constrain `P''` at the shared free parameter to `curvature` (default: its value now).
pub fn build(bodies: &BodySet, shared: SharedFree, curvature: Option<[f64; 3]>) -> Result<Built> {
    let SharedFree { of, body, free, value } = shared;
    let target = match curvature {
        Some(c) => error::finite3("curvature", c)?,
        None => bodies.curve(body)?.eval(value, 2),
    };
    Ok(Built {
        kind: Kind::CurvatureSliding { of },
        terms: vec![Term::curve(body, 2, Param::Free(free), 1.0)],
        dirs: xyz(),
        target,
        new_free: vec![],
    })
}
