//! Every constraint kind against finite differences of its own `g`: the rows `L = ∂g/∂q`
//! and `Ls = ∂g/∂σ` that [`crate::solver::rows::assemble`] builds, and the velocity terms of
//! `E` (eq. 10), which are `−d²g/dt²` along a motion with `q̈ = 0`, `σ̈ = 0`.

use super::link::Side;
use super::{Axes, ConstraintSet, ConstraintSpec as S, FreeState};
use crate::basis::Basis;
use crate::body::{Body, BodySet, Curve, CurveParams, Surface, SurfaceParams};
use crate::solver::rows::{assemble, AssembleWs, Rows};
use crate::term::{BodyId, ConstraintId, FreeVarId, OnExit};

/// Step of the central differences of `g` in `q` and `σ`: truncation `O(h²) ≈ 1e-12` and
/// round-off `ε_mach/h ≈ 2e-10` for `g = O(1)`, far below [`FD_TOL`].
const FD_STEP: f64 = 1e-6;
/// `|analytic − finite difference|` allowed for `L` and `Ls`, relative to `max(1, |value|)`:
/// a thousand times the error budget of [`FD_STEP`].
const FD_TOL: f64 = 1e-6;
/// Step in time of the second difference of `g(q + t q̇, σ + t σ̇)`: round-off `ε_mach/t² ≈ 2e-8`,
/// truncation `O(t²) ≈ 1e-8`.
const FD_STEP_T: f64 = 1e-4;
/// `|E_analytic − E_fd|` allowed, relative to `max(1, |E|)`: several hundred times the error
/// budget of [`FD_STEP_T`] (the test takes `τ = 1`, so no `1/τ²` amplifies it).
const FD_TOL_T: f64 = 1e-5;

/// A curve with wavy control points and velocities (so that every derivative term of eq. 10
/// is non-zero) and a surface beside it.
pub(crate) fn fixture() -> (BodySet, BodyId, BodyId) {
    let mut bodies = BodySet::default();
    let n = 9;
    let q: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let x = i as f64 / (n - 1) as f64;
            [x, 0.2 * (3.0 * x).sin(), 0.1 * (5.0 * x).cos()]
        })
        .collect();
    let params = CurveParams { mass: 0.3, stretch: 1.0, bend: 0.01, damping: 0.0 };
    let mut curve = Curve::new(Basis::bspline(n, 3).expect("basis"), q, params, None).expect("curve");
    let qd: Vec<[f64; 3]> = (0..n).map(|i| [0.3 * (i as f64).cos(), 0.2, -0.1 * i as f64]).collect();
    curve.set_state("velocities", &qd).expect("velocities");
    let c = bodies.push(Body::Curve(Box::new(curve)));
    let (nu, nv) = (5, 4);
    let grid: Vec<[f64; 3]> = (0..nu * nv)
        .map(|k| {
            let (u, v) = ((k / nv) as f64 / (nu - 1) as f64, (k % nv) as f64 / (nv - 1) as f64);
            [u, v, 0.1 * (2.0 * u).sin() * (3.0 * v).cos()]
        })
        .collect();
    let sp = SurfaceParams { mass: 0.2, stretch: 1.0, bend: 0.0, damping: 0.0 };
    let mut surface =
        Surface::new(Basis::bspline(nu, 3).expect("u"), Basis::bspline(nv, 2).expect("v"), grid, sp, None)
            .expect("surface");
    let sd: Vec<[f64; 3]> = (0..nu * nv).map(|k| [0.05 * k as f64, -0.1, 0.2 * (k as f64).sin()]).collect();
    surface.set_state("velocities", &sd).expect("velocities");
    let s = bodies.push(Body::Surface(Box::new(surface)));
    (bodies, c, s)
}

/// Every kind once, with free variables given velocities.
pub(crate) fn every_kind(bodies: &BodySet, c: BodyId, s: BodyId) -> ConstraintSet {
    let mut set = ConstraintSet::default();
    let add = |set: &mut ConstraintSet, spec: S| -> ConstraintId {
        let built = spec.build(bodies, set).unwrap_or_else(|e| panic!("{spec:?}: {e}"));
        set.insert(built)
    };
    let release = OnExit::Release;
    let xz: Axes = "xz".parse().expect("axes");
    add(&mut set, S::FixedPoint { body: c, s: 0.1, target: Some([0.0, 0.1, 0.2]), axes: xz });
    add(&mut set, S::FixedControlPoint { body: c, index: 8, target: None, axes: Axes::XYZ });
    let ring =
        add(&mut set, S::SlidingPoint { body: c, s: Some(0.45), target: Some([0.4, 0.1, 0.0]), on_exit: release });
    add(&mut set, S::TangentSliding { of: ring, tangent: Some([1.0, 0.2, 0.0]), direction_only: false });
    add(&mut set, S::CurvatureSliding { of: ring, curvature: Some([0.0, 0.3, 0.0]) });
    let knot = add(&mut set, S::RunningKnot { body: c, s: 0.7, anchor: 0.9, on_exit: release });
    add(&mut set, S::TangentSliding { of: knot, tangent: Some([0.0, 1.0, 1.0]), direction_only: true });
    add(&mut set, S::DoubleSliding { body: c, s1: 0.25, s2: 0.35, on_exit: release });
    add(&mut set, S::SurfaceFixedPoint { body: s, uv: [0.0, 0.0], target: None, axes: Axes::XYZ });
    add(&mut set, S::SurfaceSlidingPoint { body: s, uv: Some([0.4, 0.6]), target: None, on_exit: release });
    let suture = add(
        &mut set,
        S::Link {
            a: Side { body: c, at: [0.6, 0.0], free: true },
            b: Side { body: s, at: [0.7, 0.3], free: false },
            on_exit: release,
        },
    );
    add(&mut set, S::TangentAlongNormal { of: suture, surface: s, uv: [0.7, 0.3] });
    for (k, (_, f)) in set.free_mut().iter_mut().enumerate() {
        f.velocity = 0.3 - 0.1 * k as f64;
    }
    set
}

/// All rows of `g` in assembly order (groups, then their constraints, then `D`'s rows).
fn g_all(bodies: &BodySet, set: &ConstraintSet, order: &[ConstraintId]) -> Vec<f64> {
    order.iter().flat_map(|&id| set.residual_rows(bodies, id).expect("live")).collect()
}

fn shift_q(bodies: &mut BodySet, b: BodyId, i: usize, a: usize, d: f64) {
    let mut q = bodies[b].q().to_vec();
    q[i][a] += d;
    match bodies.get(b).expect("body") {
        Body::Curve(_) => bodies.curve_mut(b).expect("curve").set_state("control_points", &q),
        Body::Surface(_) => bodies.surface_mut(b).expect("surface").set_state("control_points", &q),
    }
    .expect("finite");
}

fn shift_sigma(set: &mut ConstraintSet, f: FreeVarId, d: f64) {
    set.free_mut().get_mut(f.0).expect("live").value += d;
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn every_kind_has_l_and_ls_equal_to_finite_differences_of_g() {
    let (mut bodies, c, s) = fixture();
    let mut set = every_kind(&bodies, c, s);
    let forces: Vec<Vec<[f64; 3]>> = bodies.as_slice().iter().map(|b| vec![[0.0; 3]; b.len()]).collect();
    let (mut rows, mut ws) = (Rows::default(), AssembleWs::default());
    assemble(&bodies, &set, &forces, 1.0, &mut rows, &mut ws);
    let order: Vec<ConstraintId> = rows.groups.iter().flat_map(|g| g.constraints.clone()).collect();
    assert_eq!(order.len(), set.len(), "every constraint is active");
    // Analytic L per global row: Σ_t C_raw[r, 3t + a] · w_t,i on (body_t, idx_t,i, a).
    let mut l = Vec::new();
    let mut ls = Vec::new();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.raw {
            let mut row = std::collections::HashMap::new();
            for (k, &ti) in g.terms.iter().enumerate() {
                let td = &rows.terms[ti];
                for j in 0..td.len {
                    for a in 0..3 {
                        *row.entry((td.body, td.idx[j], a)).or_insert(0.0) += g.c_raw[r * w3 + 3 * k + a] * td.w[j];
                    }
                }
            }
            l.push(row);
            let nf = g.free.len();
            ls.push((0..nf).map(|j| (g.free[j], g.ls[r * nf + j])).collect::<Vec<_>>());
        }
    }
    let nrows = l.len();
    assert_eq!(nrows, g_all(&bodies, &set, &order).len());
    for b in [c, s] {
        for i in 0..bodies[b].len() {
            for a in 0..3 {
                shift_q(&mut bodies, b, i, a, FD_STEP);
                let up = g_all(&bodies, &set, &order);
                shift_q(&mut bodies, b, i, a, -2.0 * FD_STEP);
                let dn = g_all(&bodies, &set, &order);
                shift_q(&mut bodies, b, i, a, FD_STEP);
                for r in 0..nrows {
                    let fd = (up[r] - dn[r]) / (2.0 * FD_STEP);
                    let an = l[r].get(&(b, i, a)).copied().unwrap_or(0.0);
                    assert!(close(an, fd, FD_TOL), "row {r} ({:?}), dg/dq[{b}][{i}][{a}]: {an} vs {fd}", order);
                }
            }
        }
    }
    let free_ids: Vec<FreeVarId> = set.free().iter().map(|(k, _)| FreeVarId(k)).collect();
    for f in free_ids {
        shift_sigma(&mut set, f, FD_STEP);
        let up = g_all(&bodies, &set, &order);
        shift_sigma(&mut set, f, -2.0 * FD_STEP);
        let dn = g_all(&bodies, &set, &order);
        shift_sigma(&mut set, f, FD_STEP);
        for r in 0..nrows {
            let fd = (up[r] - dn[r]) / (2.0 * FD_STEP);
            let an = ls[r].iter().find(|(id, _)| *id == f).map_or(0.0, |x| x.1);
            assert!(close(an, fd, FD_TOL), "row {r}, dg/dσ {f}: {an} vs {fd}");
        }
    }
}

#[test]
fn every_kind_has_e_equal_to_minus_g_double_dot_and_baumgarte() {
    // Along q(t) = q + t q̇, σ(t) = σ + t σ̇ (no acceleration), g̈ is exactly the velocity-product
    // part of eq. 10; with τ = 1, E = −g̈ − 2 ġ − g.
    let (bodies0, c, s) = fixture();
    let set0 = every_kind(&bodies0, c, s);
    let forces: Vec<Vec<[f64; 3]>> = bodies0.as_slice().iter().map(|b| vec![[0.0; 3]; b.len()]).collect();
    let (mut rows, mut ws) = (Rows::default(), AssembleWs::default());
    assemble(&bodies0, &set0, &forces, 1.0, &mut rows, &mut ws);
    let order: Vec<ConstraintId> = rows.groups.iter().flat_map(|g| g.constraints.clone()).collect();
    let e: Vec<f64> = rows.groups.iter().flat_map(|g| g.e_raw.clone()).collect();
    let at = |t: f64| {
        let (mut bodies, _, _) = fixture();
        let mut set = set0.clone();
        for b in [c, s] {
            let (q, qd) = (bodies[b].q().to_vec(), bodies[b].qd().to_vec());
            let moved: Vec<[f64; 3]> =
                q.iter().zip(&qd).map(|(x, v)| [x[0] + t * v[0], x[1] + t * v[1], x[2] + t * v[2]]).collect();
            match bodies.get(b).expect("body") {
                Body::Curve(_) => bodies.curve_mut(b).expect("curve").set_state("control_points", &moved),
                Body::Surface(_) => bodies.surface_mut(b).expect("surface").set_state("control_points", &moved),
            }
            .expect("finite");
        }
        for (_, f) in set.free_mut().iter_mut() {
            f.value += t * f.velocity;
        }
        g_all(&bodies, &set, &order)
    };
    let (gm, g0, gp) = (at(-FD_STEP_T), at(0.0), at(FD_STEP_T));
    for r in 0..e.len() {
        let gdd = (gp[r] - 2.0 * g0[r] + gm[r]) / (FD_STEP_T * FD_STEP_T);
        let gd = (gp[r] - gm[r]) / (2.0 * FD_STEP_T);
        let fd = -gdd - 2.0 * gd - g0[r];
        assert!(close(e[r], fd, FD_TOL_T), "row {r}: E = {} vs {fd}", e[r]);
    }
}

#[test]
fn axes_parse_like_the_bindings_always_did() {
    assert_eq!("zx".parse::<Axes>().map(Axes::name), Ok("xz".to_string()));
    assert_eq!("y".parse::<Axes>().map(Axes::rows), Ok(vec![[0.0, 1.0, 0.0]]));
    assert_eq!(Axes::XYZ.rows().len(), 3);
    let msg = |s: &str| s.parse::<Axes>().unwrap_err().to_string();
    assert_eq!(msg("xx"), "axes: repeats 'x' in \"xx\"");
    assert_eq!(msg(""), "axes: must be a non-empty combination of x, y, z, got \"\"");
    assert_eq!(msg("xw"), "axes: must be a non-empty combination of x, y, z, got \"xw\"");
}

#[test]
fn a_shared_free_variable_must_belong_to_a_one_parameter_constraint() {
    let (bodies, c, _) = fixture();
    let mut set = ConstraintSet::default();
    let two = S::DoubleSliding { body: c, s1: 0.2, s2: 0.4, on_exit: OnExit::Release };
    let two = set.insert(two.build(&bodies, &set).expect("double sliding"));
    let e = set.shared_free_var(two, "sliding").unwrap_err().to_string();
    assert!(e.starts_with("sliding: must be a constraint with one free parameter"), "{e}");
    set.remove(two).expect("remove");
    let e = set.shared_free_var(two, "sliding").unwrap_err().to_string();
    assert_eq!(e, format!("sliding: constraint {two} is not in this world"));
}

#[test]
fn a_shared_free_variable_keeps_its_owner_until_the_sharer_is_removed() {
    let (bodies, c, _) = fixture();
    let mut set = ConstraintSet::default();
    let ring = S::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Release };
    let ring = set.insert(ring.build(&bodies, &set).expect("ring"));
    let tangent = S::TangentSliding { of: ring, tangent: None, direction_only: false };
    let tangent = set.insert(tangent.build(&bodies, &set).expect("tangent"));
    let e = set.remove(ring).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("constraint: constraint {tangent} (TangentSliding) uses its free parameter: remove that one first")
    );
    assert_eq!((set.len(), set.free_count()), (2, 1), "a refused remove changes nothing");
    set.remove(tangent).expect("the sharer first");
    set.remove(ring).expect("then the owner");
    assert_eq!((set.len(), set.free_count()), (0, 0));
    // The next constraint takes the vacant slots, under new generations.
    let again = S::SlidingPoint { body: c, s: Some(0.3), target: None, on_exit: OnExit::Release };
    let again = set.insert(again.build(&bodies, &set).expect("ring"));
    assert_eq!(set.slot_counts(), (2, 1));
    assert!(set.get(ring).is_err() && set.get(tangent).is_err());
    assert_eq!(set.free_vars_of(again).expect("live")[0].value, 0.3);
}

#[test]
fn an_exited_free_variable_takes_its_constraint_out_of_the_groups() {
    let (bodies, c, _) = fixture();
    let mut set = ConstraintSet::default();
    let fixed = S::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ };
    let fixed = set.insert(fixed.build(&bodies, &set).expect("fixed"));
    let ring = S::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Release };
    let ring = set.insert(ring.build(&bodies, &set).expect("ring"));
    let (mut members, mut owner) = (Vec::new(), Vec::new());
    set.group_active(&mut members, &mut owner);
    assert_eq!(members, vec![vec![fixed], vec![ring]]);
    for (_, f) in set.free_mut().iter_mut() {
        f.exited = true;
    }
    assert_eq!(set.is_active(ring), Ok(false));
    set.group_active(&mut members, &mut owner);
    assert_eq!(members, vec![vec![fixed]]);
    set.set_active(ring, true).expect("re-enable");
    assert_eq!(set.is_active(ring), Ok(true), "enabling clears the exit");
}

#[test]
fn a_free_state_is_set_whole_or_not_at_all() {
    let (bodies, c, _) = fixture();
    let mut set = ConstraintSet::default();
    let ring = S::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Clamp };
    let ring = set.insert(ring.build(&bodies, &set).expect("ring"));
    let moving = FreeState { value: 0.25, velocity: -1.5, pinned: false, exited: false };
    set.set_free_state(ring, 0, moving).expect("a moving parameter");
    let f = set.free_vars_of(ring).expect("live")[0];
    assert_eq!((f.value, f.velocity, f.pinned, f.exited), (0.25, -1.5, false, false));
    // Refused, and nothing changes: held away from an end, exited under clamp, a bad rate.
    let bad = [
        FreeState { value: 0.5, velocity: 0.0, pinned: true, exited: false },
        FreeState { value: 1.0, velocity: 0.0, pinned: false, exited: true },
        FreeState { value: 0.5, velocity: f64::NAN, pinned: false, exited: false },
        FreeState { value: 1.5, velocity: 0.0, pinned: false, exited: false },
    ];
    for state in bad {
        assert!(set.set_free_state(ring, 0, state).is_err(), "{state:?} must be refused");
        assert_eq!(set.free_vars_of(ring).expect("live")[0], f, "{state:?} changed the state");
    }
    let held = FreeState { value: 1.0, velocity: 0.0, pinned: true, exited: false };
    set.set_free_state(ring, 0, held).expect("held at the end");
    assert!(set.free_vars_of(ring).expect("live")[0].pinned);
}
