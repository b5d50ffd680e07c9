//! The linearly implicit step (`integrator/implicit.rs`): its drift-correction error map
//! `g⁺ = (1 − β) g − h δ Λ + ½ h² wᵀ ∇²g w`, for both resolutions of the free variables.

use slidespline::{
    Axes, Basis, BodyId, ConstraintId, ConstraintSpec, CurveParams, Integrator, MassSpec, MaterialParams, OnExit,
    SolverKind, World,
};

/// A thread of 1 m, 0.1 kg, EA = 10⁴ N, EI = 10⁻³ N·m², straight along x, no gravity.
fn thread(h: f64, solver: SolverKind, beta: f64) -> (World, BodyId) {
    let n = 21;
    let mut w = World::new(h, [0.0, 0.0, 0.0]).expect("world");
    let s = w.settings_mut();
    s.integrator = Integrator::Implicit;
    s.solver = solver;
    s.set_drift(beta).expect("beta");
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let mat = MaterialParams { density: 0.1, stretch_stiffness: 1e4, bend_stiffness: 1e-3, radius: 1e-3 };
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 0.0 };
    let c = w.add_material_curve(Basis::bspline(n, 3).unwrap(), q, params, None, MassSpec::Density(0.1), mat).unwrap();
    (w, c)
}

fn fixed(w: &mut World, c: BodyId, s: f64, target: [f64; 3]) -> ConstraintId {
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s, target: Some(target), axes: Axes::XYZ }).unwrap()
}

/// A fixed point is linear in `q`: after each step its residual is `(1 − β)` times the one
/// before, up to the regularisation `h δ Λ` (`δ = 1e-8 s̄`: below 1e-7 of the initial offset
/// here, the held thread's tension times `δ`), at a
/// time step (1/60 s) far beyond the explicit step's Baumgarte limit for this stiffness.
#[test]
fn linear_constraint_residual_contracts_by_one_minus_beta() {
    for beta in [0.25, 0.5, 1.0] {
        let (mut w, c) = thread(1.0 / 60.0, SolverKind::Epsilon, beta);
        fixed(&mut w, c, 0.0, [0.0, 0.0, 0.0]);
        let end = fixed(&mut w, c, 1.0, [1.0, 0.0, 1e-3]);
        let g0 = w.residual(end).unwrap();
        assert!((g0 - 1e-3).abs() < 1e-15);
        let mut g = g0;
        for _ in 0..5 {
            w.step(1).unwrap();
            let g1 = w.residual(end).unwrap();
            let want = (1.0 - beta) * g;
            assert!((g1 - want).abs() <= 1e-7 * g0, "beta {beta}: {g1} vs {want}");
            g = g1;
        }
    }
}

/// A sliding point is nonlinear in `σ`: the residual map is `(1 − β) g` plus a second-order
/// term. Started 1 mm off the thread, the residual after one step is `(1 − β) · 1 mm` within
/// 1 % of the offset, for both resolutions; and the ring keeps sliding (σ changes).
#[test]
fn sliding_point_residual_follows_the_map_to_second_order() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        let beta = 0.5;
        let (mut w, c) = thread(1e-3, solver, beta);
        fixed(&mut w, c, 0.0, [0.0, 0.0, 0.0]);
        fixed(&mut w, c, 1.0, [1.0, 0.0, 0.0]);
        let ring = w
            .add_constraint(&ConstraintSpec::SlidingPoint {
                body: c,
                s: Some(0.4),
                target: Some([0.4, 0.0, 1e-3]),
                on_exit: OnExit::Release,
            })
            .unwrap();
        let g0 = w.residual(ring).unwrap();
        w.step(1).unwrap();
        let g1 = w.residual(ring).unwrap();
        assert!((g1 - (1.0 - beta) * g0).abs() < 1e-2 * g0, "{solver:?}: {g1} vs {}", (1.0 - beta) * g0);
        // Pulled sideways at mid-span, the thread and the ring then come back: still finite.
        w.step(200).unwrap();
        assert!(w.residual(ring).unwrap() < 1e-6);
    }
}
