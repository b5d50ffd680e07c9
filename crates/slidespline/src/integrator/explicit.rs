//! Semi-implicit Euler (DESIGN §2): `q̇⁺ = q̇ + h A`, `q⁺ = q + h q̇⁺`, `σ̇⁺ = σ̇ + h σ̈`,
//! `σ⁺ = σ + h σ̇⁺`. Its Baumgarte map is stable for `h/τ < 0.83` (see
//! [`crate::settings::DEFAULT_TAU_STEPS`]).

use crate::body::BodySet;
use crate::solver::Solution;
use crate::term::{FreeVarId, FreeVars};

/// Control points and velocities of one body, each `(n, 3)`.
pub type BodyState = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// The new state into `spare` (per body) and `free_out` (`(id, σ⁺, σ̇⁺)`); false if any of
/// it is not finite. Nothing of the world is changed: see [`commit`].
pub fn advance(
    bodies: &BodySet,
    free: &FreeVars,
    sol: &Solution,
    h: f64,
    spare: &mut Vec<BodyState>,
    free_out: &mut Vec<(FreeVarId, f64, f64)>,
) -> bool {
    spare.resize_with(bodies.len(), Default::default);
    let mut finite = true;
    for ((b, acc), (q, qd)) in bodies.as_slice().iter().zip(&sol.acc).zip(spare.iter_mut()) {
        qd.clear();
        q.clear();
        let (bq, bqd) = (b.q(), b.qd());
        for i in 0..b.len() {
            let v = [bqd[i][0] + h * acc[i][0], bqd[i][1] + h * acc[i][1], bqd[i][2] + h * acc[i][2]];
            let x = [bq[i][0] + h * v[0], bq[i][1] + h * v[1], bq[i][2] + h * v[2]];
            finite &= v.iter().chain(&x).all(|a| a.is_finite());
            qd.push(v);
            q.push(x);
        }
    }
    free_out.clear();
    for &(id, sacc) in &sol.sigma_acc {
        let f = free.get(id.0).expect("live free variable");
        let v = f.velocity + h * sacc;
        let x = f.value + h * v;
        finite &= v.is_finite() && x.is_finite();
        free_out.push((id, x, v));
    }
    finite
}

/// Swap the new body states in (the old ones stay in `spare` as buffers).
pub fn commit(bodies: &mut BodySet, spare: &mut [BodyState]) {
    for (b, (q, qd)) in bodies.as_mut_slice().iter_mut().zip(spare.iter_mut()) {
        let (bq, bqd) = b.state_mut();
        std::mem::swap(bq, q);
        std::mem::swap(bqd, qd);
    }
}
