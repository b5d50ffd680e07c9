//! The sparse `LDLᵀ` path of the implicit saddle solve (`sparse.rs`) against the dense Schur
//! complement (`saddle.rs`, `schur.rs`): same trajectories to round-off on a shoelace-like
//! thread (separable `H`, springs, sliding points, a dragged end) and on a material rope lying
//! on a plane (coupled `H`, contact rows), with both resolutions of the free variables.

use crate::basis::Basis;
use crate::body::{CurveParams, MassSpec};
use crate::constraint::{Axes, ConstraintSpec};
use crate::contact::{Obstacle, Shape};
use crate::force::material::MaterialParams;
use crate::force::springs::SpringParams;
use crate::integrator::Integrator;
use crate::solver::{LinearSolver, SolverKind};
use crate::term::OnExit;
use crate::world::World;

/// Agreement of the two paths, relative to the largest control-point coordinate: both solve
/// the same regularised system (same `δ`), by a dense Cholesky of `S` or a sparse `LDLᵀ` of
/// the whole system, whose round-off (`~1e-16 · cond`, `cond ≲ 1e4` for these well-scaled
/// systems) is carried through a few hundred steps of a dissipative map.
const PATHS_REL: f64 = 1e-9;

fn max_rel_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// `bench_step`'s shoelace-like scene: 40 points, springs, 6 sliding rings, the end dragged.
fn shoelace(linear: LinearSolver, solver: SolverKind) -> (Vec<[f64; 3]>, Vec<f64>) {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.settings_mut().linear = linear;
    w.settings_mut().solver = solver;
    w.settings_mut().integrator = Integrator::Implicit;
    let q: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let x = i as f64 / (n - 1) as f64;
            [x, 0.02 * (2.0 * std::f64::consts::PI * 3.0 * x).sin(), 0.0]
        })
        .collect();
    let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
    let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(n, 3).unwrap(), q, params, springs).unwrap();
    let mut rings = Vec::new();
    for k in 0..6 {
        let s = Some(0.2 + 0.6 * k as f64 / 5.0);
        rings.push(
            w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release })
                .unwrap(),
        );
    }
    let end = w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).unwrap();
    let mut x = 1.0;
    for _ in 0..30 {
        x += 2e-3;
        w.set_target(end, [x, 0.0, 0.0]).unwrap();
        w.step(10).unwrap();
    }
    let s = rings.iter().flat_map(|&r| w.constraint_free_vars(r).unwrap()).map(|f| f.value).collect();
    (w.curve(c).unwrap().control_points().to_vec(), s)
}

#[test]
fn sparse_and_dense_saddle_solves_agree_on_the_shoelace() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        let (qd, sd) = shoelace(LinearSolver::Schur, solver);
        let (qs, ss) = shoelace(LinearSolver::Kkt, solver);
        let moved = qd.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
        assert!(moved > 1e-3, "{solver:?}: the thread sags ({moved} m)");
        let d = max_rel_diff(&qd, &qs);
        assert!(d < PATHS_REL, "{solver:?}: control points differ by {d:e} (relative)");
        for (a, b) in sd.iter().zip(&ss) {
            assert!(a.is_finite() && (a - b).abs() < PATHS_REL, "{solver:?}: s {a} vs {b}");
        }
    }
}

/// A material rope (coupled `H`) of 30 points dropped onto a plane (friction 0.5: stick rows of
/// three and slip rows of one) and left to settle (by the
/// dense path), with a sliding ring so free variables enter the rows; then the same steps
/// from that state by both paths. (The fall itself is not compared: round-off decides when
/// each contact switches on during the impact, and a switch is not continuous.)
fn rope_on_plane(solver: SolverKind) -> (World, crate::term::BodyId) {
    let n = 30;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.settings_mut().linear = LinearSolver::Schur;
    w.settings_mut().solver = solver;
    w.settings_mut().integrator = Integrator::Implicit;
    let q: Vec<[f64; 3]> = (0..n).map(|i| [-0.5 + i as f64 / (n - 1) as f64, 0.0, 0.012]).collect();
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 2.0 };
    let mat = MaterialParams { density: 1.0, stretch_stiffness: 50.0, bend_stiffness: 1e-4, radius: 0.01 };
    let c = w.add_material_curve(Basis::bspline(n, 3).unwrap(), q, params, None, MassSpec::Density(0.1), mat).unwrap();
    w.contacts_mut().add(Obstacle::new(Shape::plane([0.0; 3], [0.0, 0.0, 1.0]).unwrap(), 0.5).unwrap());
    w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s: Some(0.1), target: None, on_exit: OnExit::Clamp })
        .unwrap();
    w.step(400).unwrap();
    (w, c)
}

#[test]
fn sparse_and_dense_saddle_solves_agree_on_a_rope_on_a_plane() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        // Two copies of the same settled state (same history, so bit-identical), stepped on.
        let run = |linear| {
            let (mut w, c) = rope_on_plane(solver);
            w.settings_mut().linear = linear;
            w.step(20).unwrap();
            let live = w.contacts().contacts(None).len();
            let total: f64 = w.contacts().contacts(None).iter().map(|k| k.normal_force).sum();
            (w.curve(c).unwrap().control_points().to_vec(), live, total)
        };
        let (qd, nd, fd) = run(LinearSolver::Schur);
        let (qs, ns, fs) = run(LinearSolver::Kkt);
        assert!(nd >= 10, "{solver:?}: the rope touches the plane at {nd} contacts");
        assert_eq!(nd, ns, "{solver:?}: same live contacts");
        let d = max_rel_diff(&qd, &qs);
        assert!(d < PATHS_REL, "{solver:?}: control points differ by {d:e} (relative)");
        // The rope's weight, 0.1 kg/m × 1 m × g, carried by the contacts (and the ring).
        assert!(fd > 0.5 && (fd - fs).abs() < PATHS_REL * fd, "{solver:?}: normal forces {fd} vs {fs}");
    }
}

/// `auto` takes the sparse path when the cost model says the dense Schur complement is the
/// larger cost (many rows), the dense one for the shoelace's 21 rows.
#[test]
fn auto_chooses_by_the_number_of_rows() {
    assert!(!super::prefer_sparse(8, 40, 21));
    assert!(super::prefer_sparse(1200, 300, 1200));
}

/// The shoelace-like thread of [`shoelace`] dragged for `steps` steps of 1 ms from its state
/// now (its end's target moved by 2 mm every 10 steps, continuing from `x`): its control
/// points and free parameters after each step.
fn drag(w: &mut World, end: crate::term::ConstraintId, x: &mut f64, steps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 0..steps {
        if k % 10 == 0 {
            *x += 2e-3;
            w.set_target(end, [*x, 0.0, 0.0]).unwrap();
        }
        w.step(1).unwrap();
        for b in w.state().bodies {
            out.extend(b.0.iter().flatten());
        }
        out.extend(w.state().free.iter().map(|(_, f)| f.value));
    }
    out
}

/// Regression (session 4): the sliding points' geometric stiffness reads the last step's
/// constraint forces, which `World::state` did not hold, so a restored state did not continue
/// as the original run. Now `State::forces` holds them: identical trajectories, bit for bit;
/// and the same state without them (what a file saved before they were kept gives) does not
/// continue identically, so the forces are what the step depends on.
#[test]
fn a_restored_state_continues_bit_for_bit_with_the_geometric_stiffness() {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.settings_mut().integrator = Integrator::Implicit;
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
    let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(n, 3).unwrap(), q, params, springs).unwrap();
    for k in 0..6 {
        let s = Some(0.2 + 0.6 * k as f64 / 5.0);
        w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release }).unwrap();
    }
    let end = w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).unwrap();
    let mut x = 1.0;
    drag(&mut w, end, &mut x, 150);
    let saved = w.state();
    assert!(
        saved.forces.iter().any(|(_, f)| f.iter().any(|v| v.abs() > 1e-3)),
        "the rings push on the sagging thread: {:?}",
        saved.forces
    );
    let x0 = x;
    let first = drag(&mut w, end, &mut x, 150);
    w.restore(&saved).unwrap();
    let mut x = x0;
    let again = drag(&mut w, end, &mut x, 150);
    assert_eq!(first, again, "a restored state continues bit for bit");
    let mut bare = saved.clone();
    bare.forces.clear();
    w.restore(&bare).unwrap();
    let mut x = x0;
    let without = drag(&mut w, end, &mut x, 150);
    assert_ne!(first, without, "without the last step's forces the step differs (they are state)");
    // A snapshot with a force that is not finite is refused, the world unchanged.
    let before = w.state();
    let mut bad = saved;
    bad.forces[0].1[0] = f64::NAN;
    assert!(w.restore(&bad).is_err());
    assert_eq!(w.state(), before);
}

/// Regression (state completeness, session 4): `World::restore` with contacts did not
/// reproduce a run — the contacts' warm start (where the next active-set solve starts: each
/// candidate's parameter, stick/slip mode and slip direction) was not part of `State`. The
/// material rope settled on a plane with friction, then 20 steps twice from the same state.
#[test]
fn restore_with_contacts_reproduces_the_run() {
    for solver in [SolverKind::Epsilon, SolverKind::Exact] {
        let (mut w, c) = rope_on_plane(solver);
        let saved = w.state();
        assert!(!saved.contacts.is_empty(), "{solver:?}: the rope lies on the plane");
        let run = |w: &mut World| -> Vec<[f64; 3]> {
            let mut out = Vec::new();
            for _ in 0..20 {
                w.step(1).unwrap();
                out.extend_from_slice(w.curve(c).unwrap().control_points());
            }
            out
        };
        let first = run(&mut w);
        w.restore(&saved).unwrap();
        let again = run(&mut w);
        assert_eq!(first, again, "{solver:?}: a restored state continues bit for bit");
    }
}

/// Regression (state completeness, session 4): the divergence guard's rollback
/// (`World::restore` of its last good state) did not put back the friction stick/slip state of
/// the sliding points, which lives in the constraints, not in `State`. The shoelace-like thread
/// with friction 0.3 at its rings, dragged: rings stick and slip in turn; a state restored
/// continues bit for bit.
#[test]
fn restore_puts_back_the_friction_stick_slip_state() {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
    w.settings_mut().integrator = Integrator::Implicit;
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
    let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(n, 3).unwrap(), q, params, springs).unwrap();
    let mut rings = Vec::new();
    for k in 0..6 {
        let s = Some(0.2 + 0.6 * k as f64 / 5.0);
        let r = w
            .add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release })
            .unwrap();
        w.set_friction(r, 0.3).unwrap();
        rings.push(r);
    }
    let end = w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).unwrap();
    let mut x = 1.0;
    drag(&mut w, end, &mut x, 100);
    let stuck = |w: &World| -> Vec<bool> {
        rings.iter().flat_map(|&r| w.constraints().get(r).unwrap().slide.vars.iter().map(|v| v.stuck)).collect()
    };
    let saved = w.state();
    let stuck0 = stuck(&w);
    let x0 = x;
    let first = drag(&mut w, end, &mut x, 100);
    assert_ne!(stuck(&w), stuck0, "a ring changed between stick and slip: {stuck0:?}");
    w.restore(&saved).unwrap();
    assert_eq!(stuck(&w), stuck0, "the stick/slip state is put back");
    let mut x = x0;
    let again = drag(&mut w, end, &mut x, 100);
    assert_eq!(first, again, "a restored state continues bit for bit");
}
