//! Link between two bodies: `g = P_a(·) − P_b(·)`. Each side is a curve point (`s`)
//! or a surface point (`u, v`), at fixed parameters or at free ones that slide. One
//! mechanism covers two curves joined end to end, a curve end on a surface, two
//! patches sharing an edge (a row of links), and the **suture**: a thread sliding
//! through a material point of a deformable surface, `P_curve(s(t)) = P_surf(u0, v0)`
//! — the hole moves with the tissue and the thread slides through it.
//! Weights `w_a − w_b` on the two bodies' control points.

use super::{xyz, Built, FreeVar, Kind, OnExit, Param, Term};
use crate::body::{Body, BodySet};
use crate::error::{self, Error, Result};
use crate::term::BodyId;

/// One side of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Side {
    /// The body.
    pub body: BodyId,
    /// `[s, 0]` on a curve, `[u, v]` on a surface (the start values if `free`).
    pub at: [f64; 2],
    /// Whether the parameters slide.
    pub free: bool,
}

/// Hold `P_a` on `P_b`.
pub fn build(bodies: &BodySet, a: Side, b: Side, on_exit: OnExit) -> Result<Built> {
    let mut terms = Vec::new();
    let mut new_free = Vec::new();
    for (name, side, sign) in [("a", a, 1.0), ("b", b, -1.0)] {
        let body = bodies.get(side.body)?;
        error::unit(&format!("at_{name}[0]"), side.at[0])?;
        let surface = matches!(body, Body::Surface(_));
        if surface {
            error::unit(&format!("at_{name}[1]"), side.at[1])?;
        }
        let mut param = [Param::Fixed(side.at[0]), Param::Fixed(side.at[1])];
        if side.free {
            for k in 0..(if surface { 2 } else { 1 }) {
                param[k] = Param::NewFree(new_free.len());
                new_free.push(FreeVar::new(side.body, side.at[k], on_exit));
            }
        }
        terms.push(if surface {
            Term::surface(side.body, [0, 0], param, sign)
        } else {
            Term::curve(side.body, 0, param[0], sign)
        });
    }
    if a.body == b.body && a.at == b.at && !a.free && !b.free {
        return Err(Error::arg("at_b", "links a point to itself"));
    }
    Ok(Built { kind: Kind::Link { free: [a.free, b.free] }, terms, dirs: xyz(), target: [0.0; 3], new_free })
}
