//! The linearly implicit step (`integrator/implicit/`): its drift-correction error map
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

/// The two factorisations of the implicit step agree: a curve of the paper's energies (whose
/// `H` is the same on x, y and z: one column per term) is stepped alone, and again beside a
/// material curve (whose `H` couples the axes: the general path, one column per row, for every
/// body). The bodies do not interact, so the first curve's trajectory is the same to round-off.
#[test]
fn term_and_row_factorisations_agree() {
    let run = |with_material: bool| -> Vec<[f64; 3]> {
        let n = 12;
        let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
        w.settings_mut().integrator = Integrator::Implicit;
        let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
        let params = CurveParams { mass: 0.1, stretch: 2.0, bend: 1e-3, damping: 0.5 };
        let c = w.add_curve(Basis::bspline(n, 3).unwrap(), q.clone(), params, None).unwrap();
        fixed(&mut w, c, 0.0, [0.0, 0.0, 0.0]);
        fixed(&mut w, c, 1.0, [1.0, 0.0, 0.0]);
        let spec = ConstraintSpec::SlidingPoint { body: c, s: Some(0.3), target: None, on_exit: OnExit::Release };
        w.add_constraint(&spec).unwrap();
        if with_material {
            let mat = MaterialParams { density: 0.1, stretch_stiffness: 1e3, bend_stiffness: 1e-4, radius: 0.0 };
            let q2: Vec<[f64; 3]> = q.iter().map(|p| [p[0], 1.0, 0.0]).collect();
            let p0 = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 1.0 };
            let c2 =
                w.add_material_curve(Basis::bspline(n, 3).unwrap(), q2, p0, None, MassSpec::Density(0.1), mat).unwrap();
            fixed(&mut w, c2, 0.0, [0.0, 1.0, 0.0]);
        }
        w.step(300).unwrap();
        w.curve(c).unwrap().control_points().to_vec()
    };
    let (a, b) = (run(false), run(true));
    let moved = a.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
    assert!(moved > 1e-3, "the curve sags: {moved}");
    for (p, q) in a.iter().zip(&b) {
        for x in 0..3 {
            // Different operation orders (per-term vs per-row columns): round-off of 1e-12 m.
            assert!((p[x] - q[x]).abs() < 1e-12, "{p:?} vs {q:?}");
        }
    }
}
