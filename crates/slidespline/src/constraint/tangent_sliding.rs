//! Tangent sliding (paper §6): `g = P'(s(t)) − T` on the free parameter of an
//! existing sliding constraint (the variable is shared, so both constraints are
//! solved together). The direction-only form `P'(s) ∥ T` keeps the two rows
//! perpendicular to `T`: `n_k · P'(s) = 0`, which is what a suture needs (the
//! thread leaves the tissue along the normal, whatever its speed of parameterisation).
//! Weights `b_i'(s)`, `∂g/∂s = P''(s)`.

use super::{xyz, Built, Kind, Param, SharedFree, Term};
use crate::body::BodySet;
use crate::error::{self, Error, Result};
use crate::term::BodyId;

/// Two unit vectors perpendicular to `t` and to each other.
pub fn perpendiculars(t: [f64; 3]) -> Result<[[f64; 3]; 2]> {
    let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return Err(Error::arg("tangent", format!("must be a non-zero finite vector, got {t:?}")));
    }
    let u = [t[0] / len, t[1] / len, t[2] / len];
    // Cross with the axis least aligned with u.
    let k = (0..3).min_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs())).unwrap_or(0);
    let mut e = [0.0; 3];
    e[k] = 1.0;
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let n1 = cross(u, e);
    let l1 = (n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]).sqrt();
    let n1 = [n1[0] / l1, n1[1] / l1, n1[2] / l1];
    Ok([n1, cross(u, n1)])
}

/// Constrain the tangent at the shared free parameter.
pub fn build(bodies: &BodySet, shared: SharedFree, tangent: Option<[f64; 3]>, direction_only: bool) -> Result<Built> {
    let SharedFree { of, body, free, value } = shared;
    let tangent = match tangent {
        Some(t) => error::finite3("tangent", t)?,
        None => bodies.curve(body)?.eval(value, 1),
    };
    let (dirs, target) = if direction_only { (perpendiculars(tangent)?.to_vec(), [0.0; 3]) } else { (xyz(), tangent) };
    Ok(Built {
        kind: Kind::TangentSliding { of, direction_only, tangent, normal_of: None },
        terms: vec![Term::curve(body, 1, Param::Free(free), 1.0)],
        dirs,
        target,
        new_free: vec![],
    })
}

/// Hold the tangent at the free parameter of `of` along the normal of `surface` at `uv`
/// (direction only; the two rows follow the surface as it moves).
pub fn build_along_normal(bodies: &BodySet, shared: SharedFree, surface: BodyId, uv: [f64; 2]) -> Result<Built> {
    let SharedFree { of, body, free, .. } = shared;
    error::unit("uv[0]", uv[0])?;
    error::unit("uv[1]", uv[1])?;
    let n = bodies
        .surface(surface)?
        .normal(uv[0], uv[1])
        .ok_or_else(|| Error::arg("uv", format!("the surface normal is degenerate at {uv:?}")))?;
    Ok(Built {
        kind: Kind::TangentSliding { of, direction_only: true, tangent: n, normal_of: Some((surface, uv)) },
        terms: vec![Term::curve(body, 1, Param::Free(free), 1.0)],
        dirs: perpendiculars(n)?.to_vec(),
        target: [0.0; 3],
        new_free: vec![],
    })
}
