//! Surfaces: the Kronecker mass solve, term derivatives, both factorisations, links.

use slidespline::body::Body;
use slidespline::constraint::link::Side;
use slidespline::constraint::{Param, Term};
use slidespline::{Axes, Basis, BodyId, ConstraintSpec, CurveParams, LinearSolver, OnExit, SurfaceParams, World};

/// Relative gap between the brute-force mass quadrature and the Kronecker form: both are exact
/// Gauss quadratures of the same polynomials, so only summation round-off (about 1e-14) differs.
const QUADRATURE_REL: f64 = 1e-12;
/// One free-fall step gives `v = h g` exactly in exact arithmetic (`M⁻¹ (m g ∫∫ b) = g`); the
/// banded solves add round-off of about 1e-16 on `|v| ≈ 1e-2`.
const FREE_FALL_TOL: f64 = 1e-12;
/// Central-difference step in `(u, v)`: truncation `O(h²) ≈ 1e-12`, round-off `ε/h ≈ 1e-10`.
const FD_STEP: f64 = 1e-6;
/// First derivatives against [`FD_STEP`] differences: four orders above their error budget.
const FD_TOL: f64 = 1e-6;
/// Second derivatives (differences of first derivatives, which are larger): one order looser.
const FD2_TOL: f64 = 1e-5;
/// Schur and KKT paths after 400 steps: the same system in different orders, round-off only.
const SAME_PATH_TOL: f64 = 1e-9;
/// Link residual after 4000 steps of Baumgarte decay: round-off level (see `tests/world.rs`).
const RESIDUAL_TOL: f64 = 1e-9;
/// The linked pair must sag visibly under gravity: its measured sag is centimetres, 1 mm is a
/// floor that a rope held straight (a broken link) would not pass.
const MIN_SAG: f64 = 1e-3;
/// The pair is mirror-symmetric about x = 0.5: the joint is there up to the residual motion of
/// the damped settling after 4 s, with a margin.
const SYMMETRY_TOL: f64 = 1e-6;

fn grid(nu: usize, nv: usize) -> Vec<[f64; 3]> {
    let mut q = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (u, v) = (i as f64 / (nu - 1) as f64, j as f64 / (nv - 1) as f64);
            q.push([u, v, 0.1 * (3.0 * u).sin() * (2.0 * v).cos()]);
        }
    }
    q
}

fn patch(world: &mut World, nu: usize, nv: usize) -> BodyId {
    let params = SurfaceParams { mass: 0.3, stretch: 1.0, bend: 0.01, damping: 5.0 };
    world
        .add_surface(Basis::bspline(nu, 3).unwrap(), Basis::bspline(nv, 2).unwrap(), grid(nu, nv), params, None)
        .unwrap()
}

/// The surface mass matrix `m ∫∫ b_i(u) b_j(v) b_k(u) b_l(v)` by brute-force quadrature.
fn dense_mass(world: &World, id: BodyId) -> Vec<Vec<f64>> {
    let s = world.surface(id).unwrap();
    let (nu, nv) = s.shape();
    let n = nu * nv;
    let (bu, bv) = s.bases();
    let (x, w) = slidespline::basis::gauss_legendre(6);
    let mut m = vec![vec![0.0; n]; n];
    for su in 0..bu.spans() {
        for sv in 0..bv.spans() {
            let (bu0, bu1) = (bu.breaks()[su], bu.breaks()[su + 1]);
            let (bv0, bv1) = (bv.breaks()[sv], bv.breaks()[sv + 1]);
            for (xa, wa) in x.iter().zip(&w) {
                for (xb, wb) in x.iter().zip(&w) {
                    let u = bu0 + 0.5 * (bu1 - bu0) * (xa + 1.0);
                    let v = bv0 + 0.5 * (bv1 - bv0) * (xb + 1.0);
                    let jac = 0.25 * (bu1 - bu0) * (bv1 - bv0) * wa * wb;
                    let mut b = vec![0.0; n];
                    for i in 0..nu {
                        for j in 0..nv {
                            let (eu, ev) = (bu.eval(u, 0), bv.eval(v, 0));
                            let wi = if i >= eu.first && i < eu.first + eu.len { eu.d[0][i - eu.first] } else { 0.0 };
                            let wj = if j >= ev.first && j < ev.first + ev.len { ev.d[0][j - ev.first] } else { 0.0 };
                            b[i * nv + j] = wi * wj;
                        }
                    }
                    for a in 0..n {
                        for c in 0..n {
                            m[a][c] += 0.3 * jac * b[a] * b[c];
                        }
                    }
                }
            }
        }
    }
    m
}

#[test]
fn kronecker_mass_solve_equals_a_dense_solve() {
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    let id = patch(&mut w, 6, 5);
    let m = dense_mass(&w, id);
    let n = m.len();
    // A velocity field x; its momentum M x by the dense matrix; the kinetic energy by the
    // engine's Kronecker product must equal ½ xᵀ M x.
    let x: Vec<[f64; 3]> = (0..n).map(|i| [(i as f64 * 0.7).sin(), (i as f64 * 0.3).cos(), 0.5]).collect();
    if let Ok(s) = w.surface_mut(id) {
        s.set_state("velocities", &x).unwrap();
    }
    let dense: f64 = (0..3)
        .map(|a| (0..n).map(|i| (0..n).map(|j| x[i][a] * m[i][j] * x[j][a]).sum::<f64>()).sum::<f64>())
        .sum::<f64>()
        * 0.5;
    let kron = w.surface(id).unwrap().kinetic_energy();
    assert!((dense - kron).abs() < QUADRATURE_REL * dense.abs().max(1.0), "{dense} vs {kron}");
    // Solve: free fall under gravity only gives A = g exactly (M⁻¹ (m g ∫∫ b) = g).
    let mut free = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    let params = SurfaceParams { mass: 0.3, stretch: 0.0, bend: 0.0, damping: 0.0 };
    let id = free
        .add_surface(Basis::bspline(6, 3).unwrap(), Basis::bspline(5, 2).unwrap(), grid(6, 5), params, None)
        .unwrap();
    free.step(1).unwrap();
    for v in free.surface(id).unwrap().velocities() {
        assert!(
            (v[2] + 9.81e-3).abs() < FREE_FALL_TOL && v[0].abs() < FREE_FALL_TOL && v[1].abs() < FREE_FALL_TOL,
            "{v:?}"
        );
    }
}

#[test]
fn surface_term_derivatives_match_finite_differences() {
    let mut w = World::new(1e-3, [0.0; 3]).unwrap();
    let id = patch(&mut w, 7, 6);
    let spec = ConstraintSpec::SurfaceSlidingPoint {
        body: id,
        uv: Some([0.37, 0.61]),
        target: None,
        on_exit: OnExit::Release,
    };
    let sp = w.add_constraint(&spec).unwrap();
    let free = w.constraint(sp).unwrap().free_vars();
    let body = w.body(id).unwrap();
    let state = w.state();
    let term = Term::surface(id, [0, 0], [Param::Free(free[0]), Param::Free(free[1])], 1.0);
    let te = body.eval_term(&term, &state.free);
    let h = FD_STEP;
    let Body::Surface(s) = body else { panic!("a surface") };
    for k in 0..2 {
        let (mut up, mut dn) = ([0.37, 0.61], [0.37, 0.61]);
        up[k] += h;
        dn[k] -= h;
        let (pu, pd) = (s.eval(up[0], up[1], 0, 0), s.eval(dn[0], dn[1], 0, 0));
        for a in 0..3 {
            let fd = (pu[a] - pd[a]) / (2.0 * h);
            assert!((fd - te.dv[k][a]).abs() < FD_TOL, "dV/dσ{k}[{a}]: {fd} vs {}", te.dv[k][a]);
        }
        for l in 0..2 {
            let (mut up2, mut dn2) = ([0.37, 0.61], [0.37, 0.61]);
            up2[l] += h;
            dn2[l] -= h;
            let d = |uv: [f64; 2]| if k == 0 { s.eval(uv[0], uv[1], 1, 0) } else { s.eval(uv[0], uv[1], 0, 1) };
            let (a1, a2) = (d(up2), d(dn2));
            for a in 0..3 {
                let fd = (a1[a] - a2[a]) / (2.0 * h);
                assert!((fd - te.d2v[k][l][a]).abs() < FD2_TOL, "d2V/dσ{k}dσ{l}: {fd} vs {}", te.d2v[k][l][a]);
            }
        }
    }
}

#[test]
fn patch_with_fixed_corners_and_a_stake_agrees_between_factorisations() {
    let run = |linear| {
        let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
        w.settings_mut().linear = linear;
        let id = patch(&mut w, 7, 7);
        for uv in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
            w.add_constraint(&ConstraintSpec::SurfaceFixedPoint { body: id, uv, target: None, axes: Axes::XYZ })
                .unwrap();
        }
        let spec = ConstraintSpec::SurfaceSlidingPoint {
            body: id,
            uv: Some([0.5, 0.5]),
            target: None,
            on_exit: OnExit::Release,
        };
        let sp = w.add_constraint(&spec).unwrap();
        w.step(400).unwrap();
        (w.surface(id).unwrap().control_points().to_vec(), w.constraint_free_vars(sp).unwrap(), w.max_residual())
    };
    let (qa, fa, ra) = run(LinearSolver::Schur);
    let (qb, fb, rb) = run(LinearSolver::Kkt);
    let diff = qa.iter().zip(&qb).flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs())).fold(0.0, f64::max);
    assert!(diff < SAME_PATH_TOL, "control points differ by {diff}");
    assert!((fa[0].value - fb[0].value).abs() < SAME_PATH_TOL && (fa[1].value - fb[1].value).abs() < SAME_PATH_TOL);
    // While the patch still sags, Baumgarte stabilisation lags by about τ² |g| (τ = 2 ms).
    let lag = (2e-3f64).powi(2) * 9.81;
    assert!(ra < lag && rb < lag, "residuals {ra} {rb} (bound {lag})");
}

#[test]
fn two_curves_linked_end_to_end_hang_together() {
    // Two ropes joined by a link (end of a to start of b), outer ends fixed, gravity: the joint
    // stays closed and the pair settles like one rope.
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    let params = CurveParams { mass: 0.1, stretch: 1.0, bend: 0.01, damping: 20.0 };
    let line = |x0: f64| (0..8).map(|i| [x0 + 0.5 * i as f64 / 7.0, 0.0, 0.0]).collect::<Vec<_>>();
    let a = w.add_curve(Basis::bspline(8, 3).unwrap(), line(0.0), params, None).unwrap();
    let b = w.add_curve(Basis::bspline(8, 3).unwrap(), line(0.5), params, None).unwrap();
    w.add_constraint(&ConstraintSpec::FixedPoint { body: a, s: 0.0, target: None, axes: Axes::XYZ }).unwrap();
    w.add_constraint(&ConstraintSpec::FixedPoint { body: b, s: 1.0, target: None, axes: Axes::XYZ }).unwrap();
    let link = w
        .add_constraint(&ConstraintSpec::Link {
            a: Side { body: a, at: [1.0, 0.0], free: false },
            b: Side { body: b, at: [0.0, 0.0], free: false },
            on_exit: OnExit::Release,
        })
        .unwrap();
    w.step(4000).unwrap();
    let joint = w.curve(a).unwrap().eval(1.0, 0);
    assert!(w.residual(link).unwrap() < RESIDUAL_TOL, "joint residual {}", w.residual(link).unwrap());
    assert!(joint[2] < -MIN_SAG, "the joint did not sag: {joint:?}");
    // Symmetric pair: the joint sits at the middle, x = 0.5.
    assert!((joint[0] - 0.5).abs() < SYMMETRY_TOL, "{joint:?}");
}
