//! End-to-end invariants of the engine (no Python).

use slidespline::{
    Axes, Basis, BodyId, ConstraintId, ConstraintSpec, CurveParams, LinearSolver, OnExit, SolverKind, World,
};

/// Residual left after 3000 steps of Baumgarte decay at `τ = 2h` (a quarter of the error
/// removed per step, DESIGN §2): what remains is round-off, about 1e-12 m; 1e-9 m is three
/// orders above it and six below the rope's sag.
const RESIDUAL_TOL: f64 = 1e-9;
/// Schur and KKT solve the same system (*) in different orders: after 500 steps their
/// round-off differences stay near 1e-12; 1e-9 (m, or parameter units) leaves a margin of 10³.
const SAME_PATH_TOL: f64 = 1e-9;

fn line(n: usize) -> Vec<[f64; 3]> {
    (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect()
}

fn rope(solver: SolverKind, linear: LinearSolver) -> (World, BodyId, ConstraintId) {
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.settings_mut().solver = solver;
    w.settings_mut().linear = linear;
    let params = CurveParams { mass: 0.1, stretch: 1.0, bend: 0.01, damping: 20.0 };
    let c = w.add_curve(Basis::bspline(12, 3).unwrap(), line(12), params, None).unwrap();
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ }).unwrap();
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: Some([1.0, 0.0, 0.0]), axes: Axes::XYZ })
        .unwrap();
    let ring = w
        .add_constraint(&ConstraintSpec::SlidingPoint {
            body: c,
            s: Some(0.4),
            target: Some([0.4, 0.0, 0.0]),
            on_exit: OnExit::Release,
        })
        .unwrap();
    (w, c, ring)
}

#[test]
fn residuals_decay_for_both_solvers_and_both_factorisations() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        for linear in [LinearSolver::Schur, LinearSolver::Kkt] {
            let (mut w, _, ring) = rope(solver, linear);
            w.step(2000).unwrap();
            w.set_target(ring, [0.35, 0.0, -0.1]).unwrap();
            w.step(3000).unwrap();
            assert!(w.max_residual() < RESIDUAL_TOL, "{solver:?} {linear:?}: {}", w.max_residual());
            assert!(w.is_active(ring).unwrap());
        }
    }
}

#[test]
fn schur_and_kkt_give_the_same_trajectory() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        let (mut a, ca, ra) = rope(solver, LinearSolver::Schur);
        let (mut b, cb, rb) = rope(solver, LinearSolver::Kkt);
        a.set_target(ra, [0.3, 0.1, -0.2]).unwrap();
        b.set_target(rb, [0.3, 0.1, -0.2]).unwrap();
        a.step(500).unwrap();
        b.step(500).unwrap();
        let (qa, qb) = (a.curve(ca).unwrap().control_points(), b.curve(cb).unwrap().control_points());
        let diff = qa.iter().zip(qb).flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs())).fold(0.0, f64::max);
        assert!(diff < SAME_PATH_TOL, "{solver:?}: {diff}");
        let (sa, sb) = (a.constraint_free_vars(ra).unwrap()[0].value, b.constraint_free_vars(rb).unwrap()[0].value);
        assert!((sa - sb).abs() < SAME_PATH_TOL);
    }
}
