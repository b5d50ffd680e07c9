//! Running knot / slipknot (paper §6, fig. 3): `g = P(s(t)) − P(s0)`. The point
//! at the free parameter `s(t)` stays on the point at the fixed parameter `s0`:
//! the curve between them is a loop that tightens or widens as `s` slides.
//! Weights `b_i(s) − b_i(s0)`.

use super::{xyz, Built, FreeVar, Kind, OnExit, Param, Term};
use crate::body::BodySet;
use crate::error::{self, Error, Result};
use crate::term::BodyId;

/// A knot where the point at free `s` is held on the point at `anchor`.
pub fn build(bodies: &BodySet, body: BodyId, s: f64, anchor: f64, on_exit: OnExit) -> Result<Built> {
    bodies.curve(body)?;
    error::unit("s", s)?;
    error::unit("anchor", anchor)?;
    if s == anchor {
        return Err(Error::arg("s", format!("must differ from anchor ({anchor}): the knot needs a loop")));
    }
    Ok(Built {
        kind: Kind::RunningKnot { anchor },
        terms: vec![Term::curve(body, 0, Param::NewFree(0), 1.0), Term::curve(body, 0, Param::Fixed(anchor), -1.0)],
        dirs: xyz(),
        target: [0.0; 3],
        new_free: vec![FreeVar::new(body, s, on_exit)],
    })
}
