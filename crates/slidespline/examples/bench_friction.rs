//! Native per-step cost of friction at sliding points (issue 10): the shoelace-like scene of
//! `bench_step` (40 control points, 6 eyelets, one end dragged) with `friction = μ` on every
//! eyelet against the same scene without, alternated, thread CPU time.
//! `cargo run --release -p slidespline --example bench_friction [MU] [explicit|implicit]`.
//! The target: the shoelace with friction costs at most 2× the shoelace without.

use slidespline::{Axes, Basis, ConstraintId, ConstraintSpec, CurveParams, Integrator, OnExit, SpringParams, World};
use std::time::Instant;

/// The shoelace of `bench_step` (and `bench/run.py`), every eyelet with friction `mu`.
fn shoelace(mu: f64, integrator: Integrator) -> (World, ConstraintId) {
    let n = 40;
    let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).expect("valid world");
    w.settings_mut().integrator = integrator;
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
        let ring = w
            .add_constraint(&ConstraintSpec::SlidingPoint { body: c, s, target: None, on_exit: OnExit::Release })
            .expect("ring");
        if mu > 0.0 {
            w.set_friction(ring, mu).expect("friction");
        }
    }
    let end =
        w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 1.0, target: None, axes: Axes::XYZ }).expect("end");
    (w, end)
}

/// Seconds this thread has run on a CPU (Linux `/proc/thread-self/schedstat`), else `None`.
fn cpu_time() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Seconds per step of `steps` steps (10 at a time, the end dragged 0.2 mm/ms), CPU time.
fn run(mu: f64, integrator: Integrator, steps: usize) -> f64 {
    let (mut w, end) = shoelace(mu, integrator);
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
    spent / (steps / 10 * 10) as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mu: f64 = args.first().map_or(0.3, |s| s.parse().expect("MU"));
    let integrator = args.get(1).map_or(Integrator::Explicit, |s| s.parse().expect("explicit or implicit"));
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        without.push(run(0.0, integrator, 2000));
        with.push(run(mu, integrator, 2000));
    }
    with.sort_by(f64::total_cmp);
    without.sort_by(f64::total_cmp);
    let (a, b) = (with[3], without[3]);
    println!(
        "shoelace-like, {integrator:?}: without friction {:.2} µs/step, with μ = {mu} {:.2} µs/step, ratio {:.2} \
         (medians of 7 alternated runs of 2000 steps, thread CPU time)",
        b * 1e6,
        a * 1e6,
        a / b
    );
}
