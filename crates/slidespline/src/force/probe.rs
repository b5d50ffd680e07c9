//! A probe: a spring pulling the body point `P(s)` (or `P(u, v)`) toward a target the user moves.
//! Force on the control points `k w_i (target − P)`, energy `½ k |P − target|²`.

use crate::body::BodySet;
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
