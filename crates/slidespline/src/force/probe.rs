//! A probe: a spring pulling the body point `P(s)` (or `P(u, v)`) toward a target the user moves.
//! Force on the control points `k w_i (target − P)`, energy `½ k |P − target|²`.

use crate::body::{Body, BodySet};
use crate::error::{self, Result};
use crate::term::{BodyId, FreeVars, Param, Term};

/// A spring of stiffness `k` between `P_body(s)` and `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// The body.
    pub body: BodyId,
    /// Parameter held by the probe: `s` on a curve (`at[1]` unused), `(u, v)` on a surface.
    pub at: [f64; 2],
    /// Where it pulls to.
    pub target: [f64; 3],
    /// Spring stiffness (N/m).
    pub stiffness: f64,
    /// Whether it pulls.
    pub enabled: bool,
}

impl Probe {
    /// A probe on `body` at `at` (`[s, 0]` on a curve, `[u, v]` on a surface) pulling toward
    /// `target` (default: where the point is now); every argument checked, named in errors.
    pub fn new(
        bodies: &BodySet,
        free: &FreeVars,
        body: BodyId,
        at: [f64; 2],
        target: Option<[f64; 3]>,
        stiffness: f64,
    ) -> Result<Self> {
        let b = bodies.get(body)?;
        if matches!(b, Body::Surface(_)) {
            error::unit("uv[0]", at[0])?;
            error::unit("uv[1]", at[1])?;
        } else {
            error::unit("s", at[0])?;
        }
        error::non_negative("stiffness", stiffness)?;
        let probe = Probe { body, at, target: [0.0; 3], stiffness, enabled: true };
        let target = match target {
            Some(t) => error::finite3("target", t)?,
            None => b.term_value(&probe.term(), free),
        };
        Ok(Probe { target, ..probe })
    }

    /// The point the probe holds, as a constraint term.
    pub fn term(&self) -> Term {
        Term::surface(self.body, [0, 0], [Param::Fixed(self.at[0]), Param::Fixed(self.at[1])], 1.0)
    }

    /// Add `k w_i (target − P)` to the forces of its body (`forces[body]`).
    pub fn add_force(&self, bodies: &BodySet, free: &FreeVars, forces: &mut [Vec<[f64; 3]>]) {
        if !self.enabled || self.stiffness <= 0.0 {
            return;
        }
        let te = bodies[self.body].eval_term(&self.term(), free);
        let f = &mut forces[self.body.index()];
        for j in 0..te.data.len {
            for a in 0..3 {
                f[te.data.idx[j]][a] += te.data.w[j] * self.stiffness * (self.target[a] - te.value[a]);
            }
        }
    }

    /// `½ k |P − target|²` (0 when disabled).
    pub fn energy(&self, bodies: &BodySet, free: &FreeVars) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let x = bodies[self.body].term_value(&self.term(), free);
        let d2: f64 = (0..3).map(|k| (x[k] - self.target[k]).powi(2)).sum();
        0.5 * self.stiffness * d2
    }
}
