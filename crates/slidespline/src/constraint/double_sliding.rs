//! Double sliding point (paper §6): `g = P(s1(t)) − P(s2(t))`, two free
//! variables: a knot that may slide on both of its strands.
//! Weights `b_i(s1) − b_i(s2)`.

use super::{xyz, Built, FreeVar, Kind, OnExit, Param, Term};
use crate::body::BodySet;
use crate::error::{self, Error, Result};
use crate::term::BodyId;

/// Hold the points at free `s1` and free `s2` of `body` together.
pub fn build(bodies: &BodySet, body: BodyId, s1: f64, s2: f64, on_exit: OnExit) -> Result<Built> {
    bodies.curve(body)?;
    error::unit("s1", s1)?;
    error::unit("s2", s2)?;
    if s1 == s2 {
        return Err(Error::arg("s2", format!("must differ from s1 ({s1})")));
    }
    Ok(Built {
        kind: Kind::DoubleSliding,
        terms: vec![Term::curve(body, 0, Param::NewFree(0), 1.0), Term::curve(body, 0, Param::NewFree(1), -1.0)],
        dirs: xyz(),
        target: [0.0; 3],
        new_free: vec![FreeVar::new(body, s1, on_exit), FreeVar::new(body, s2, on_exit)],
    })
}
