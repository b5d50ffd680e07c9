//! The implicit step on the condensed profile path (`crate::solver::band`, issue 14): the
//! saddle-point system `[H Cᵀ; C −D] [v⁺; −Λ] = [M v + h f; e]` has the structure of the
//! explicit system (*) with `M → H`, so when every body's `H` is the same `n × n` band on x, y
//! and z (curves without a material: `H = (1 + hγ) M + h² (α K1 + β K2)`, with the springs'
//! constant separable bound; parent module, "Springs") the same ordering by parameter, the same
//! condensed runs and the same profile `LDLᵀ` solve it in `O(n + c)` instead of one banded solve
//! per term.
//!
//! **The rows' `δ`.** The Schur path scales each group's regularisation by the mean of
//! `diag(C H⁻¹ Cᵀ)` over its rows (`schur::regularise_rows`), which it reads off the dense
//! Schur matrix. Here it comes from the entries of `H⁻¹` inside the band of `H` (selected
//! inversion, [`crate::math::band::BandCholesky::inverse_band`], `O(n p²)` once per factor):
//!
//! ```text
//! (C H⁻¹ Cᵀ)_rr = Σ_{t,u on one body} (c_rt · c_ru) Σ_{i,j} w_ti w_uj (H⁻¹)_{idx_ti, idx_uj},
//! ```
//!
//! `O(p²)` per row whose terms lie within the band of each other (every local row); a pair of
//! terms farther apart (a running knot's two sides) takes one banded solve, `O(n)`, as on the
//! Schur path. So `δ` is the Schur path's to round-off, and so is the solution.
//!
//! **What a material needs.** A material curve's `H` couples the axes: a `3n × 3n` block band
//! (`3 × 3` blocks, block half-bandwidth `p`) that changes every step. The profile path would
//! need its structure's per-body matrix as that block band (the reduced profile's entries
//! between two points become `3 × 3` blocks instead of `I₃`-multiples), each run factored as a
//! block band *every step* (`O(27 |R| p²)`, ≈ 9× the separable run's work per point, plus `Y`
//! with `3 × 2r` columns instead of `2r`), and the `δ` scale from the block band's selected
//! inverse. Not done: such worlds stay on the Schur or sparse path (`linear_solver="band"` is
//! refused for them, `crate::world`).

use super::schur::regularise_rows;
use super::{Factor, ImplicitWs};
use crate::body::Body;
use crate::math::band::Band;
use crate::solver::{band, Rows, Solution};

/// `H⁻¹` inside the band of `H`, with the key `(h, γ, α, β)` and the kinks of the factor it
/// was computed from.
pub(super) type Inverse = ([f64; 4], Vec<f64>, Band);

/// Whether the profile path can take this step: every body a curve whose `H` is separable
/// (factored as [`Factor::Separable`]).
pub(super) fn usable(bodies: &[Body], factors: &[Factor]) -> bool {
    bodies.iter().zip(factors).all(|(b, f)| matches!((b, f), (Body::Curve(_), Factor::Separable { .. })))
}

/// Solve the saddle-point system for `v⁺` (into `sol.acc`) and `Λ` (into `sol.lambda`) on the
/// condensed profile path (module docs), after setting each group's `δ` from `diag(C H⁻¹ Cᵀ)`.
/// Only when [`usable`].
pub(super) fn solve(
    bodies: &[Body],
    forces: &[Vec<[f64; 3]>],
    rows: &mut Rows,
    h: f64,
    sol: &mut Solution,
    ws: &mut ImplicitWs,
) {
    let nb = bodies.len();
    // H⁻¹ inside the band, once per factor.
    ws.band_inv.resize_with(nb, || None);
    for (f, inv) in ws.factors.iter().zip(ws.band_inv.iter_mut()) {
        if let Factor::Separable { key, kinks, llt } = f {
            if !matches!(inv, Some((k0, kk, _)) if k0 == key && kk == kinks) {
                *inv = Some((*key, kinks.clone(), llt.inverse_band()));
            }
        }
    }
    // δ from diag(C H⁻¹ Cᵀ).
    ws.band_diag.clear();
    ws.band_diag.resize(rows.nrows, 0.0);
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let mut s = 0.0;
            for (kt, &t) in g.terms.iter().enumerate() {
                for (ku, &u) in g.terms.iter().enumerate() {
                    let (tt, tu) = (&rows.terms[t], &rows.terms[u]);
                    if tt.body != tu.body {
                        continue;
                    }
                    let (ct, cu) =
                        (&g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3], &g.c[r * w3 + 3 * ku..r * w3 + 3 * ku + 3]);
                    let cc = ct[0] * cu[0] + ct[1] * cu[1] + ct[2] * cu[2];
                    if cc == 0.0 {
                        continue;
                    }
                    let b = tt.body.index();
                    let z = &ws.band_inv[b].as_ref().expect("separable factor").2;
                    let near = (0..tt.len).all(|i| (0..tu.len).all(|j| tt.idx[i].abs_diff(tu.idx[j]) <= z.bandwidth()));
                    let gram = if near {
                        let mut acc = 0.0;
                        for i in 0..tt.len {
                            for j in 0..tu.len {
                                acc += tt.w[i] * tu.w[j] * z.get(tt.idx[i], tu.idx[j]);
                            }
                        }
                        acc
                    } else {
                        let Factor::Separable { llt, .. } = &ws.factors[b] else { unreachable!("usable") };
                        let col = &mut ws.band_col;
                        col.clear();
                        col.resize(llt.n(), 0.0);
                        for j in 0..tu.len {
                            col[tu.idx[j]] += tu.w[j];
                        }
                        llt.solve_rows_in_place(col, 1);
                        (0..tt.len).map(|i| tt.w[i] * col[tt.idx[i]]).sum()
                    };
                    s += cc * gram;
                }
            }
            ws.band_diag[g.row0 + r] = s;
        }
    }
    let diag = std::mem::take(&mut ws.band_diag);
    regularise_rows(rows, |r| diag[r]);
    ws.band_diag = diag;
    // Right-hand side M v + h f.
    ws.band_rhs.resize_with(nb, Vec::new);
    for (b, body) in bodies.iter().enumerate() {
        ws.mv.resize(body.len(), [0.0; 3]);
        body.mass_mul3(body.qd(), &mut ws.mv, &mut ws.scratch);
        let out = &mut ws.band_rhs[b];
        out.clear();
        out.extend(ws.mv.iter().zip(&forces[b]).map(|(m, f)| [m[0] + h * f[0], m[1] + h * f[1], m[2] + h * f[2]]));
    }
    // What H depends on besides the bodies: (h, γ, α, β) per body.
    ws.band_key.clear();
    for f in &ws.factors {
        if let Factor::Separable { key, .. } = f {
            ws.band_key.extend(key.iter().map(|x| x.to_bits() as usize));
        }
    }
    let hband = |b: usize| -> Band {
        match &bodies[b] {
            Body::Curve(c) => c.implicit_separable_band(h),
            Body::Surface(_) => unreachable!("usable: curves only"),
        }
    };
    let matrix = band::Matrix { band: &hband, key: &ws.band_key };
    band::solve_system(bodies, Some(matrix), &ws.band_rhs, rows, sol, &mut ws.band);
}

#[cfg(test)]
mod tests {
    use super::super::{forces, prepare, solve as saddle_solve, ImplicitWs};
    use crate::arena::Arena;
    use crate::basis::Basis;
    use crate::body::{Body, BodySet, Curve, CurveParams};
    use crate::constraint::{Axes, ConstraintSet, ConstraintSpec as S};
    use crate::solver::rows::{assemble, AssembleWs, Rows};
    use crate::solver::{transform, LinearSolver, Solution, SolverKind};
    use crate::term::OnExit;

    /// `|x_band − x_schur| / max |x_schur|` allowed for `v⁺`, `Λ` and each group's `δ`: the
    /// two paths solve the same regularised system, by a dense Cholesky of `S` or the condensed
    /// profile, and take `diag(C H⁻¹ Cᵀ)` from banded solves or from the selected inverse of
    /// `H`, so only round-off separates them. Measured: `δ` within 2e-15; `v⁺`, `Λ` within
    /// 1e-13 at 60 points and 6e-11 at 400, where `h² α K1` (`α/Δs² ≈ 1.6e5`) outweighs `M`
    /// by about 1e4 and the round-off of `S = C H⁻¹ Cᵀ + D` grows with that condition. A wrong
    /// entry, sign or condensation is O(1); a `δ` from the wrong scale shows in `δ` itself.
    const BAND_MATCH: f64 = 1e-9;

    /// A damped `n`-point curve with the paper's stretch and bend (`K ≠ 0` in `H`), rows at a
    /// few places (condensed runs between them), a group of two (a tangent on a sliding point's
    /// free parameter) and a running knot whose two parameters are far apart (a far group, and
    /// a far pair of terms for `δ`).
    fn long_world(n: usize) -> (BodySet, ConstraintSet) {
        let mut bodies = BodySet::default();
        let q: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                [x, 0.2 * (3.0 * x).sin(), 0.1 * (5.0 * x).cos()]
            })
            .collect();
        let params = CurveParams { mass: 0.3, stretch: 1.0, bend: 0.01, damping: 1.5 };
        let mut curve = Curve::new(Basis::bspline(n, 3).expect("basis"), q, params, None).expect("curve");
        let qd: Vec<[f64; 3]> = (0..n).map(|i| [0.3 * (i as f64).cos(), 0.2, -0.01 * i as f64]).collect();
        curve.set_state("velocities", &qd).expect("velocities");
        let c = bodies.push(Body::Curve(Box::new(curve)));
        let mut set = ConstraintSet::default();
        let r = OnExit::Release;
        let specs = [
            S::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ },
            S::SlidingPoint { body: c, s: Some(0.3), target: Some([0.3, 0.1, 0.0]), on_exit: r },
            S::SlidingPoint { body: c, s: Some(0.52), target: None, on_exit: r },
            S::RunningKnot { body: c, s: 0.1, anchor: 0.75, on_exit: r },
            S::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ },
        ];
        let ids: Vec<_> = specs.iter().map(|spec| set.insert(spec.build(&bodies, &set).expect("valid"))).collect();
        let tangent = S::TangentSliding { of: ids[2], tangent: None, direction_only: true };
        let built = tangent.build(&bodies, &set).expect("tangent on the sliding point");
        set.insert(built);
        for (k, (_, f)) in set.free_mut().iter_mut().enumerate() {
            f.velocity = 0.2 * (k as f64 + 1.0);
        }
        (bodies, set)
    }

    /// One implicit saddle solve with `linear`: the solution, the groups' `δ`, and how many
    /// structures the profile path built.
    fn solve_once(
        bodies: &BodySet,
        set: &ConstraintSet,
        solver: SolverKind,
        linear: LinearSolver,
    ) -> (Solution, Vec<f64>, usize) {
        let (h, beta) = (1e-2, 1.0);
        let mut ws = ImplicitWs { linear, ..Default::default() };
        let mut f = Vec::new();
        forces(bodies, &Arena::default(), set.free(), [0.0, 0.0, -9.81], h, &mut f, &mut ws);
        let (mut rows, mut aws) = (Rows::default(), AssembleWs::default());
        assemble(bodies, set, &f, 1.0 / 0.02, &mut rows, &mut aws);
        prepare(&mut rows, set.free(), solver, h, beta);
        transform::apply(&mut rows, solver, 0.05);
        let mut sol = Solution::default();
        saddle_solve(bodies, &f, &mut rows, h, &mut sol, &mut ws);
        let delta = rows.groups.iter().flat_map(|g| g.delta.clone()).collect();
        (sol, delta, ws.band.analyses)
    }

    fn gap(x: &[f64], y: &[f64]) -> f64 {
        assert_eq!(x.len(), y.len());
        let scale = y.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs())) / scale
    }

    #[test]
    fn implicit_band_path_matches_the_schur_complement_with_the_same_delta() {
        for (n, solver) in
            [(60, SolverKind::Epsilon), (60, SolverKind::Exact), (400, SolverKind::Epsilon), (400, SolverKind::Exact)]
        {
            let (bodies, set) = long_world(n);
            let (band, db, analyses) = solve_once(&bodies, &set, solver, LinearSolver::Band);
            let (schur, ds, none) = solve_once(&bodies, &set, solver, LinearSolver::Schur);
            assert!(analyses == 1 && none == 0, "{n} {solver:?}: the band path ran ({analyses}), Schur did not");
            let acc = |s: &Solution| s.acc.iter().flatten().flatten().copied().collect::<Vec<f64>>();
            let (gv, gl, gd) = (gap(&acc(&band), &acc(&schur)), gap(&band.lambda, &schur.lambda), gap(&db, &ds));
            assert!(
                gv <= BAND_MATCH && gl <= BAND_MATCH && gd <= BAND_MATCH,
                "{n} {solver:?}: v {gv:e}, Λ {gl:e}, δ {gd:e}"
            );
            assert!(db.iter().all(|&d| d > 0.0 && d.is_finite()));
        }
    }
}
