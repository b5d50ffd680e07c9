//! A probe: a spring pulling the body point `P(s)` (or `P(u, v)`) toward a target the user moves.
//! Force on the control points `k w_i (target − P)`, energy `½ k |P − target|²`.

use crate::body::{Body, BodySet};
use crate::error::{self, Result};
use crate::math::block_band::BlockBand;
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

    /// Add `scale · K` to the lower triangle of `out`, `K = −∂f/∂q = k w wᵀ ⊗ I₃` (`w_i` the
    /// weights of its point: exact and constant, positive semi-definite). Curves only (the
    /// unknowns `3i + a` of `out` are the curve's control points).
    pub fn add_hessian(&self, bodies: &BodySet, free: &FreeVars, scale: f64, out: &mut BlockBand) {
        if !self.enabled || self.stiffness <= 0.0 {
            return;
        }
        let te = bodies[self.body].eval_term(&self.term(), free);
        let d = &te.data;
        for i in 0..d.len {
            for j in 0..=i {
                // Block (idx_i, idx_j), idx_j ≤ idx_i: a curve's weights are in increasing order.
                out.add_scalar_block(d.idx[i], d.idx[j], scale * self.stiffness * d.w[i] * d.w[j]);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;
    use crate::body::{Curve, CurveParams};

    /// The force is linear in `q`: central differences are exact up to round-off, `u k/δ`
    /// ≈ 1e-16 · 50/1e-4 ≈ 1e-10 relative to `k`.
    const FD_REL: f64 = 1e-8;

    /// `K = k w wᵀ ⊗ I₃` against central differences of the force at an interior `s`.
    #[test]
    fn probe_hessian_is_minus_the_jacobian_of_its_force() {
        let n = 9;
        let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / 8.0, (i as f64).sin() * 0.1, 0.05 * i as f64]).collect();
        let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 0.0 };
        let mut bodies = BodySet::default();
        let body = bodies
            .push(Body::Curve(Box::new(Curve::new(Basis::bspline(n, 3).unwrap(), q.clone(), params, None).unwrap())));
        let free = FreeVars::default();
        let k = 50.0;
        let probe = Probe::new(&bodies, &free, body, [0.37, 0.0], Some([0.3, 0.4, -0.2]), k).unwrap();
        let mut band = BlockBand::default();
        band.reset(n, 3);
        probe.add_hessian(&bodies, &free, 1.0, &mut band);
        let force = |bodies: &BodySet| {
            let mut f = vec![vec![[0.0; 3]; n]];
            probe.add_force(bodies, &free, &mut f);
            f.remove(0)
        };
        let step = 1e-4;
        let mut nonzero = 0;
        for j in 0..3 * n {
            let mut fd = [vec![], vec![]];
            for (side, sign) in [(0, 1.0), (1, -1.0)] {
                let mut qq = q.clone();
                qq[j / 3][j % 3] += sign * step;
                let Body::Curve(c) = &mut bodies.as_mut_slice()[0] else { unreachable!() };
                c.set_state("control_points", &qq).unwrap();
                fd[side] = force(&bodies);
            }
            for i in 0..3 * n {
                let want = -(fd[0][i / 3][i % 3] - fd[1][i / 3][i % 3]) / (2.0 * step);
                let got = band.get(i, j);
                assert!((got - want).abs() < FD_REL * k, "({i}, {j}): {got} vs {want}");
                nonzero += usize::from(got != 0.0);
            }
        }
        assert!(nonzero >= 3 * 16, "a cubic point has 4 weights: at least 4 × 4 blocks × 3 axes");
    }
}
