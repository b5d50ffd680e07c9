//! Native per-step timing of the shoelace-like scene, without Python in the loop:
//! `cargo run --release -p slidespline --example bench_step`. The Python benchmark
//! (`bench/run.py`) is the reference table; this one isolates the engine.

use slidespline::{Axes, Basis, ConstraintId, ConstraintSpec, CurveParams, LinearSolver, OnExit, SpringParams, World};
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

fn main() {
    let only = std::env::args().nth(1);
    if only.as_deref() == Some("implicit") {
        let mut runs = Vec::new();
        for _ in 0..5 {
            let (mut w, end) = shoelace(LinearSolver::Auto);
            w.settings_mut().integrator = slidespline::Integrator::Implicit;
            w.step(10).expect("warm-up");
            let t = Instant::now();
            let mut x = 1.0;
            for _ in 0..200 {
                x += 2e-4 * 10.0;
                w.set_target(end, [x, 0.0, 0.0]).expect("target");
                w.step(10).expect("step");
            }
            runs.push(t.elapsed().as_secs_f64() / 2000.0);
        }
        runs.sort_by(f64::total_cmp);
        println!("shoelace-like, implicit: median {:.2} µs/step", runs[2] * 1e6);
        return;
    }
    for linear in [LinearSolver::Auto, LinearSolver::Schur, LinearSolver::Kkt] {
        if only.as_deref().is_some_and(|o| !format!("{linear:?}").eq_ignore_ascii_case(o)) {
            continue;
        }
        let mut runs = Vec::new();
        for _ in 0..7 {
            let (mut w, end) = shoelace(linear);
            w.step(10).expect("warm-up");
            let steps = 2000;
            let t = Instant::now();
            let mut x = 1.0;
            for _ in 0..steps / 10 {
                x += 2e-4 * 10.0;
                w.set_target(end, [x, 0.0, 0.0]).expect("target");
                w.step(10).expect("step");
            }
            runs.push(t.elapsed().as_secs_f64() / steps as f64);
        }
        runs.sort_by(f64::total_cmp);
        println!("shoelace-like, {linear:?}: median {:.2} µs/step", runs[3] * 1e6);
    }
}
