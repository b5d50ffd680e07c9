//! The transform and both factorisations against a direct dense solve of the paper's systems
//! on a tiny world: eq. 13 (`ε σ̈ = Lsᵀ λ`) for `epsilon`, system 12 (`Lsᵀ λ = 0`) for `exact`.
//!
//! ```text
//! [ M    0    −Lᵀ  ] [ A  ]   [ B ]
//! [ 0    ε_j  −Lsᵀ ] [ σ̈  ] = [ 0 ]        (ε_j = 0 for exact)
//! [ L    Ls    0   ] [ λ  ]   [ E ]
//! ```
//!
//! `L`, `Ls`, `E` are the raw rows (checked against finite differences of `g` in
//! `constraint::tests`); `ε_j = ε |Ls_j|² / s̄` with `s̄` the group's mean row scale.

use super::rows::{assemble, AssembleWs, Rows};
use super::{solve, transform, LinearSolver, Solution, SolverKind, SolverWs, DELTA_REL};
use crate::arena::Arena;
use crate::basis::Basis;
use crate::body::{Body, BodySet, Curve, CurveParams, Scratch};
use crate::constraint::link::Side;
use crate::constraint::tests::fixture;
use crate::constraint::{ConstraintSet, ConstraintSpec as S};
use crate::force;
use crate::term::{BodyId, FreeVarId, OnExit};

/// `|A − A_dense|` allowed, relative to `max |A_dense|`. The dense system carries the same
/// regularisation `δ = DELTA_REL · s̄` as the engine, so only round-off separates them (about
/// 1e-14 here); an elimination order that pivots on a bare `−δ` loses about 1e-8, which this
/// bound catches.
const DENSE_TOL: f64 = 1e-10;
/// `ε` of the test: large enough that the `ε` and exact solutions differ visibly.
const EPSILON: f64 = 0.05;

fn constraints(bodies: &BodySet, c: BodyId, s: BodyId) -> ConstraintSet {
    let mut set = ConstraintSet::default();
    let r = OnExit::Release;
    let specs = [
        S::FixedPoint { body: c, s: 0.0, target: None, axes: crate::constraint::Axes::XYZ },
        S::SlidingPoint { body: c, s: Some(0.45), target: Some([0.4, 0.1, 0.0]), on_exit: r },
        S::DoubleSliding { body: c, s1: 0.7, s2: 0.9, on_exit: r },
        // A loop held at four points with a knot at its crossing: rows far apart along the curve.
        S::FixedPoint { body: c, s: 0.3, target: None, axes: crate::constraint::Axes::XYZ },
        S::FixedPoint { body: c, s: 0.6, target: None, axes: crate::constraint::Axes::XYZ },
        S::RunningKnot { body: c, s: 0.15, anchor: 0.5, on_exit: r },
        S::SurfaceSlidingPoint { body: s, uv: Some([0.4, 0.6]), target: None, on_exit: r },
        S::Link {
            a: Side { body: c, at: [1.0, 0.0], free: false },
            b: Side { body: s, at: [0.0, 1.0], free: false },
            on_exit: r,
        },
    ];
    let ids: Vec<_> = specs.iter().map(|spec| set.insert(spec.build(bodies, &set).expect("valid"))).collect();
    // A direction-only tangent on the sliding point's free parameter (a group of two).
    let tangent = S::TangentSliding { of: ids[1], tangent: None, direction_only: true };
    let built = tangent.build(bodies, &set).expect("tangent on the sliding point");
    set.insert(built);
    for (k, (_, f)) in set.free_mut().iter_mut().enumerate() {
        f.velocity = 0.2 * (k as f64 + 1.0);
    }
    set
}

/// Gaussian elimination with partial pivoting (the test's independent dense solve).
fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs())).expect("rows");
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        x[k] = (b[k] - (k + 1..n).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    x
}

fn check(solver: SolverKind, linear: LinearSolver) {
    let (bodies, c, s) = fixture();
    let mut set = constraints(&bodies, c, s);
    let (mut forces, mut scratch) = (Vec::new(), Scratch::default());
    force::accumulate(&bodies, &Arena::default(), set.free(), [0.0, 0.0, -9.81], &mut forces, &mut scratch);
    let (mut rows, mut ws) = (Rows::default(), AssembleWs::default());
    assemble(&bodies, &set, &forces, 1.0 / 0.02, &mut rows, &mut ws);
    // The dense system from the raw rows.
    let offsets: Vec<usize> = [0, bodies[c].len()].to_vec();
    let nq = 3 * bodies.point_count();
    let free: Vec<FreeVarId> = rows.groups.iter().flat_map(|g| g.free.clone()).collect();
    let (nf, m) = (free.len(), rows.groups.iter().map(|g| g.raw).sum::<usize>());
    let n = nq + nf + m;
    let mut a = vec![vec![0.0; n]; n];
    let mut rhs = vec![0.0; n];
    for (b, body) in bodies.as_slice().iter().enumerate() {
        for (i, j, v) in body.mass_upper_triplets() {
            for x in 0..3 {
                let (p, q) = (3 * (offsets[b] + i) + x, 3 * (offsets[b] + j) + x);
                a[p][q] = v;
                a[q][p] = v;
            }
        }
        for (i, f) in forces[b].iter().enumerate() {
            for x in 0..3 {
                rhs[3 * (offsets[b] + i) + x] = f[x];
            }
        }
    }
    let mut row = nq + nf;
    for g in &rows.groups {
        let (w3, gnf) = (3 * g.terms.len(), g.free.len());
        let s_bar = g.s_rows.iter().sum::<f64>() / g.raw as f64;
        for r in 0..g.raw {
            for (k, &ti) in g.terms.iter().enumerate() {
                let td = &rows.terms[ti];
                for j in 0..td.len {
                    for x in 0..3 {
                        let col = 3 * (offsets[td.body.index()] + td.idx[j]) + x;
                        let v = g.c_raw[r * w3 + 3 * k + x] * td.w[j];
                        a[row][col] += v;
                        a[col][row] -= v;
                    }
                }
            }
            for j in 0..gnf {
                let col = nq + free.iter().position(|f| *f == g.free[j]).expect("free");
                a[row][col] = g.ls[r * gnf + j];
                a[col][row] = -g.ls[r * gnf + j];
            }
            rhs[row] = g.e_raw[r];
            a[row][row] = DELTA_REL * s_bar;
            row += 1;
        }
        if solver == SolverKind::Epsilon {
            for j in 0..gnf {
                let l2: f64 = (0..g.raw).map(|r| g.ls[r * gnf + j].powi(2)).sum();
                let col = nq + free.iter().position(|f| *f == g.free[j]).expect("free");
                a[col][col] = EPSILON * l2 / s_bar;
            }
        }
    }
    let x = dense_solve(a, rhs);
    // The engine's transform and solve.
    transform::apply(&mut rows, solver, EPSILON);
    let (mut sol, mut sws) = (Solution::default(), SolverWs::default());
    solve(&bodies, &forces, &rows, linear, &mut sol, &mut sws);
    transform::recover(&rows, &mut sol, set.free_mut(), 1.0 / (0.02 * 0.02));
    let scale = x[..nq].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (b, acc) in sol.acc.iter().enumerate() {
        for (i, v) in acc.iter().enumerate() {
            for k in 0..3 {
                let d = x[3 * (offsets[b] + i) + k];
                assert!(
                    (v[k] - d).abs() <= DENSE_TOL * scale,
                    "{solver:?} {linear:?}: A[{b}][{i}][{k}] {} vs {d}",
                    v[k]
                );
            }
        }
    }
    assert_eq!(sol.sigma_acc.len(), nf);
    let sscale = x[nq..nq + nf].iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (id, v) in &sol.sigma_acc {
        let d = x[nq + free.iter().position(|f| f == id).expect("free")];
        assert!((v - d).abs() <= DENSE_TOL * sscale, "{solver:?} {linear:?}: σ̈ {id} {v} vs {d}");
    }
}

#[test]
fn epsilon_transform_matches_a_dense_solve_of_eq_13() {
    check(SolverKind::Epsilon, LinearSolver::Schur);
    check(SolverKind::Epsilon, LinearSolver::Kkt);
    check(SolverKind::Epsilon, LinearSolver::Band);
}

#[test]
fn exact_transform_matches_a_dense_solve_of_system_12() {
    check(SolverKind::Exact, LinearSolver::Schur);
    check(SolverKind::Exact, LinearSolver::Kkt);
    check(SolverKind::Exact, LinearSolver::Band);
}

/// `|x_band − x_schur|` allowed, relative to `max |x_schur|`, for `A` and `λ`: both paths solve
/// the same system (*) with no regularisation of their own, so only round-off separates them
/// (measured below 1e-14 on these worlds; a wrong entry, sign or condensation is O(1)).
const BAND_MATCH: f64 = 1e-12;

/// A damped `n`-point curve with rows at a few places: condensed runs between them, a group of
/// two (a tangent on a sliding point's free parameter) and a running knot whose two parameters
/// are far apart (a far group, solved on top of the profile).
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
        S::FixedPoint { body: c, s: 0.0, target: None, axes: crate::constraint::Axes::XYZ },
        S::SlidingPoint { body: c, s: Some(0.3), target: Some([0.3, 0.1, 0.0]), on_exit: r },
        S::SlidingPoint { body: c, s: Some(0.52), target: None, on_exit: r },
        S::RunningKnot { body: c, s: 0.1, anchor: 0.75, on_exit: r },
        S::FixedPoint { body: c, s: 1.0, target: None, axes: crate::constraint::Axes::XYZ },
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

/// One solve of (*) for `bodies`, `set` with `linear`, reusing `ws`.
fn solve_once(
    bodies: &BodySet,
    set: &ConstraintSet,
    solver: SolverKind,
    linear: LinearSolver,
    ws: &mut SolverWs,
) -> Solution {
    let (mut forces, mut scratch) = (Vec::new(), Scratch::default());
    force::accumulate(bodies, &Arena::default(), set.free(), [0.0, 0.0, -9.81], &mut forces, &mut scratch);
    let (mut rows, mut aws) = (Rows::default(), AssembleWs::default());
    assemble(bodies, set, &forces, 1.0 / 0.02, &mut rows, &mut aws);
    transform::apply(&mut rows, solver, EPSILON);
    let mut sol = Solution::default();
    solve(bodies, &forces, &rows, linear, &mut sol, ws);
    sol
}

/// `max |a − b| / max |b|` over `A` and over `λ` (the larger of the two).
fn relative_gap(a: &Solution, b: &Solution) -> f64 {
    let acc = |s: &Solution| s.acc.iter().flatten().flatten().copied().collect::<Vec<f64>>();
    let gap = |x: &[f64], y: &[f64]| {
        assert_eq!(x.len(), y.len());
        let scale = y.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs())) / scale
    };
    gap(&acc(a), &acc(b)).max(gap(&a.lambda, &b.lambda))
}

#[test]
fn band_matches_schur_on_a_long_curve_with_runs_and_a_far_group() {
    // 60 points: every run couples its two ends; 400 points: the long runs (over 74 points,
    // `band::DECOUPLED`) are split, their two sides factored independently.
    for (n, solver) in
        [(60, SolverKind::Epsilon), (60, SolverKind::Exact), (400, SolverKind::Epsilon), (400, SolverKind::Exact)]
    {
        let (bodies, set) = long_world(n);
        let mut ws = SolverWs::default();
        let band = solve_once(&bodies, &set, solver, LinearSolver::Band, &mut ws);
        let (runs, split, far) = ws.band().runs_and_far();
        assert!(runs >= 3 && far == 1, "{solver:?}: {runs} runs, {far} far groups");
        assert_eq!(split > 0, n == 400, "{n} points: {split} of {runs} runs split");
        let schur = solve_once(&bodies, &set, solver, LinearSolver::Schur, &mut SolverWs::default());
        let kkt = solve_once(&bodies, &set, solver, LinearSolver::Kkt, &mut SolverWs::default());
        let (gs, gk) = (relative_gap(&band, &schur), relative_gap(&band, &kkt));
        assert!(gs <= BAND_MATCH && gk <= BAND_MATCH, "{solver:?}: band vs schur {gs:e}, vs kkt {gk:e}");
    }
}

#[test]
fn band_structure_is_rebuilt_when_a_free_parameter_crosses_a_span() {
    let (bodies, mut set) = long_world(60);
    let mut ws = SolverWs::default();
    let solver = SolverKind::Epsilon;
    solve_once(&bodies, &set, solver, LinearSolver::Band, &mut ws);
    solve_once(&bodies, &set, solver, LinearSolver::Band, &mut ws);
    assert_eq!(ws.band_analyses(), 1, "same pattern, one analysis");
    // Move every free parameter by a span and a half (57 spans on [0, 1]).
    for (_, f) in set.free_mut().iter_mut() {
        f.value += 1.5 / 57.0;
    }
    let band = solve_once(&bodies, &set, solver, LinearSolver::Band, &mut ws);
    assert_eq!(ws.band_analyses(), 2, "the crossing rebuilt the structure");
    let schur = solve_once(&bodies, &set, solver, LinearSolver::Schur, &mut SolverWs::default());
    let gap = relative_gap(&band, &schur);
    assert!(gap <= BAND_MATCH, "after the crossing: band vs schur {gap:e}");
    // A move within the spans keeps the structure.
    for (_, f) in set.free_mut().iter_mut() {
        f.value += 0.1 / 57.0;
    }
    let band = solve_once(&bodies, &set, solver, LinearSolver::Band, &mut ws);
    let schur = solve_once(&bodies, &set, solver, LinearSolver::Schur, &mut SolverWs::default());
    assert!(relative_gap(&band, &schur) <= BAND_MATCH);
    assert_eq!(ws.band_analyses(), 2, "no crossing, no rebuild");
}

#[test]
fn band_matches_schur_on_the_fixture_with_a_surface_and_a_link() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        let (bodies, c, s) = fixture();
        let set = constraints(&bodies, c, s);
        let band = solve_once(&bodies, &set, solver, LinearSolver::Band, &mut SolverWs::default());
        let schur = solve_once(&bodies, &set, solver, LinearSolver::Schur, &mut SolverWs::default());
        let gap = relative_gap(&band, &schur);
        assert!(gap <= BAND_MATCH, "{solver:?}: band vs schur {gap:e}");
    }
}

#[test]
fn solver_names_parse_with_the_bindings_messages() {
    assert_eq!("exact".parse::<SolverKind>(), Ok(SolverKind::Exact));
    assert_eq!("kkt".parse::<LinearSolver>().map(LinearSolver::name), Ok("kkt"));
    let e = "lagrange".parse::<SolverKind>().unwrap_err().to_string();
    assert_eq!(e, "solver: must be \"epsilon\" or \"exact\", got \"lagrange\"");
    assert_eq!("band".parse::<LinearSolver>().map(LinearSolver::name), Ok("band"));
    let e = "lu".parse::<LinearSolver>().unwrap_err().to_string();
    assert_eq!(e, "linear_solver: must be \"auto\", \"schur\", \"kkt\" or \"band\", got \"lu\"");
}
