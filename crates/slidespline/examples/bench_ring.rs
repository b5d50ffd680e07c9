//! Native per-step timing of issue 14's thread through a ring (161 points, EA = 10⁴ N,
//! EI = 10⁻⁵ N·m², 0.1 kg, damping 5/s, one end fixed, a ring at mid-span), without Python:
//! `cargo run --release -p slidespline --example bench_ring [implicit|explicit] [h] [steps]`.
//! The Python benchmark (`bench/run.py`) is the reference table; this one is for profiling.

use slidespline::{Axes, Basis, ConstraintSpec, CurveParams, Integrator, MassSpec, MaterialParams, OnExit, World};
use std::time::Instant;

fn ring(integrator: Integrator, h: f64, n: usize) -> World {
    let mut w = World::new(h, [0.0, 0.0, -9.81]).expect("valid world");
    w.settings_mut().integrator = integrator;
    let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 5.0 };
    let mat = MaterialParams { density: 1.0, stretch_stiffness: 1e4, bend_stiffness: 1e-5, radius: 0.0 };
    let c = w
        .add_material_curve(Basis::bspline(n, 3).expect("basis"), q, params, None, MassSpec::Total(0.1), mat)
        .expect("curve");
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: Some([0.0; 3]), axes: Axes::XYZ })
        .expect("end");
    w.add_constraint(&ConstraintSpec::SlidingPoint { body: c, s: Some(0.5), target: None, on_exit: OnExit::Release })
        .expect("ring");
    w
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let integrator =
        if args.get(1).map(String::as_str) == Some("explicit") { Integrator::Explicit } else { Integrator::Implicit };
    let h: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let mut runs = Vec::new();
    for _ in 0..5 {
        let mut w = ring(integrator, h, 161);
        w.step(50).expect("warm-up");
        let t = Instant::now();
        w.step(steps).expect("step");
        runs.push(t.elapsed().as_secs_f64() / steps as f64);
    }
    runs.sort_by(f64::total_cmp);
    println!("ring 161, {integrator:?}, h = {h}: median {:.2} µs/step", runs[2] * 1e6);
}
