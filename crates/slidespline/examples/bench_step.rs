//! Native per-step timing of the shoelace-like scene, without Python in the loop:
//! `cargo run --release -p slidespline --example bench_step [auto|schur|kkt|band]`. The Python
//! benchmark (`bench/run.py`) is the reference table; this one isolates the engine.
//!
//! `bench_step rope N SLIDING [auto|schur|kkt|band] [epsilon|exact]`: the rope of `bench/run.py`'s
//! sweeps (`line_world`: N control points, SLIDING rings, one end dragged), median µs per step.
//! `bench_step rope N SLIDING LINEAR SOLVER implicit`: the same rope with the linearly implicit
//! integrator (`H = (1 + hγ) M`: the rope has no stretch or bend energy).
//! `bench_step implicit [linear]`: the shoelace with the linearly implicit integrator.

use slidespline::{
    Axes, Basis, ConstraintId, ConstraintSpec, CurveParams, Integrator, LinearSolver, OnExit, SolverKind, SpringParams,
    World,
};
use std::time::Instant;

/// 40 control points, 6 sliding points, one end dragged by a moving fixed point.
fn shoelace(linear: LinearSolver) -> (World, ConstraintId) {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).expect("valid world");
    w.settings_mut().linear = linear;
    let q: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let x = i as f64 / (n - 1) as f64;
            [x, 0.02 * (2.0 * std::f64::consts::PI * 3.0 * x).sin(), 0.0]
        })
        .collect();
    let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
    let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
    let c = w.add_curve(Basis::bspline(n, 3).expect("basis"), q, params, springs).expect("curve");
    for k in 0..6 {
        let s = Some(0.2 + 0.6 * k as f64 / 5.0);
        w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release })
            .expect("ring");
    }
    let end =
        w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).expect("end");
    (w, end)
}

/// `bench/run.py`'s `line_world`: a straight rope of `n` points, no gravity, one end fixed, the
/// other dragged, `sliding` rings spread along it (clamped at the ends).
fn rope(n: usize, sliding: usize, linear: LinearSolver, solver: SolverKind) -> (World, ConstraintId) {
    let mut w = World::new(1e-3, [0.0, 0.0, 0.0]).expect("valid world");
    w.settings_mut().linear = linear;
    w.settings_mut().solver = solver;
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 1.0 };
    let c = w.add_curve(Basis::bspline(n, 3).expect("basis"), q, params, None).expect("curve");
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ }).expect("start");
    let end =
        w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).expect("end");
    for k in 0..sliding {
        let s = Some((k as f64 + 0.5) / sliding as f64 * 0.98 + 0.01);
        w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Clamp })
            .expect("ring");
    }
    (w, end)
}

/// Seconds this thread has run on a CPU (Linux `/proc/thread-self/schedstat`, first field, ns):
/// unlike the wall clock it does not count the time other jobs hold the cores. `None` elsewhere.
fn cpu_time() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Median and fastest seconds per step over `reps` runs of `steps` steps (10 at a time, the end
/// dragged): thread CPU time where the system gives it (a loaded shared machine), else wall time.
fn time(make: impl Fn() -> (World, ConstraintId), steps: usize, reps: usize) -> (f64, f64) {
    let mut runs = Vec::new();
    for _ in 0..reps {
        let (mut w, end) = make();
        w.step(10).expect("warm-up");
        let mut x = 1.0;
        let (t, c) = (Instant::now(), cpu_time());
        for _ in 0..steps / 10 {
            x += 2e-4 * 10.0;
            w.set_target(end, [x, 0.0, 0.0]).expect("target");
            w.step(10).expect("step");
        }
        let spent = match (c, cpu_time()) {
            (Some(a), Some(b)) => b - a,
            _ => t.elapsed().as_secs_f64(),
        };
        runs.push(spent / (steps / 10 * 10) as f64);
    }
    runs.sort_by(f64::total_cmp);
    (runs[runs.len() / 2], runs[0])
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parse_linear = |s: Option<&String>| s.map_or(LinearSolver::Auto, |s| s.parse().expect("linear solver"));
    if args.first().map(String::as_str) == Some("rope") {
        let n: usize = args[1].parse().expect("N");
        let sliding: usize = args[2].parse().expect("SLIDING");
        let linear = parse_linear(args.get(3));
        let solver = args.get(4).map_or(SolverKind::Epsilon, |s| s.parse().expect("epsilon or exact"));
        let integrator = args.get(5).map_or(Integrator::Explicit, |s| s.parse().expect("explicit or implicit"));
        let steps = (2_000_000 / n).clamp(20, 2000);
        let make = || {
            let (mut w, end) = rope(n, sliding, linear, solver);
            w.settings_mut().integrator = integrator;
            (w, end)
        };
        let (t, fast) = time(make, steps, 7);
        println!(
            "rope n = {n}, {sliding} sliding, {linear:?}, {solver:?}, {integrator:?}: median {:.2} µs/step (fastest {:.2})",
            t * 1e6,
            fast * 1e6
        );
        return;
    }
    if args.first().map(String::as_str) == Some("implicit") {
        let linear = parse_linear(args.get(1));
        let (t, fast) = time(
            || {
                let (mut w, end) = shoelace(linear);
                w.settings_mut().integrator = Integrator::Implicit;
                (w, end)
            },
            2000,
            7,
        );
        println!("shoelace-like, implicit, {linear:?}: median {:.2} µs/step (fastest {:.2})", t * 1e6, fast * 1e6);
        return;
    }
    let only = args.first().cloned();
    for linear in [LinearSolver::Auto, LinearSolver::Schur, LinearSolver::Kkt, LinearSolver::Band] {
        if only.as_deref().is_some_and(|o| !format!("{linear:?}").eq_ignore_ascii_case(o)) {
            continue;
        }
        let (t, fast) = time(|| shoelace(linear), 2000, 7);
        println!("shoelace-like, {linear:?}: median {:.2} µs/step (fastest {:.2})", t * 1e6, fast * 1e6);
    }
}
