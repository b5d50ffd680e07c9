//! A probe: a spring pulling the curve point `P(s)` toward a target the user moves.

/// A spring of stiffness `k` between `P_body(s)` and `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Body id.
    pub body: usize,
    /// Curve parameter held by the probe.
    pub s: f64,
    /// Where it pulls to.
    pub target: [f64; 3],
    /// Spring stiffness (N/m).
    pub stiffness: f64,
    /// Whether it pulls.
    pub enabled: bool,
}
