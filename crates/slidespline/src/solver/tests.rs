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
use crate::body::{BodySet, Scratch};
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
}

#[test]
fn exact_transform_matches_a_dense_solve_of_system_12() {
    check(SolverKind::Exact, LinearSolver::Schur);
    check(SolverKind::Exact, LinearSolver::Kkt);
}

#[test]
fn solver_names_parse_with_the_bindings_messages() {
    assert_eq!("exact".parse::<SolverKind>(), Ok(SolverKind::Exact));
    assert_eq!("kkt".parse::<LinearSolver>().map(LinearSolver::name), Ok("kkt"));
    let e = "lagrange".parse::<SolverKind>().unwrap_err().to_string();
    assert_eq!(e, "solver: must be \"epsilon\" or \"exact\", got \"lagrange\"");
    let e = "lu".parse::<LinearSolver>().unwrap_err().to_string();
    assert_eq!(e, "linear_solver: must be \"auto\", \"schur\" or \"kkt\", got \"lu\"");
}
