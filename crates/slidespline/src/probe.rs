//! A probe: a spring pulling the body point `P(s)` (or `P(u, v)`) toward a target the user moves.

use crate::constraint::{Param, Term};

/// A spring of stiffness `k` between `P_body(s)` and `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Body id.
    pub body: usize,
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
}
