//! Native per-step timing of the thread through a ring (bench/kink.py's scene), kink off / on:
//! `cargo run --release -p slidespline --example bench_kink [n ...]`.

use slidespline::{Axes, Basis, ConstraintSpec, CurveParams, OnExit, SpringParams, World};

/// CPU time of this thread (s), from the kernel's scheduler statistics: robust to the load of
/// a shared machine, unlike the wall clock.
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    s.split_whitespace().next().and_then(|x| x.parse::<f64>().ok()).expect("ns") * 1e-9
}

fn thread(n: usize, kink: bool) -> World {
    let (mass, ea): (f64, f64) = (0.1, 100.0);
    let spans = n - 3;
    let ls = 1.0 / (2.0 * spans as f64);
    let h = 0.3 * ls / (ea / mass).sqrt();
    let mut w = World::new(h, [0.0, 0.0, -9.81]).expect("world");
    let knots: Vec<f64> = (0..n + 4).map(|i| ((i as f64 - 3.0) / spans as f64).clamp(0.0, 1.0)).collect();
    let q: Vec<[f64; 3]> = (0..n).map(|i| [(knots[i + 1] + knots[i + 2] + knots[i + 3]) / 3.0, 0.0, 0.0]).collect();
    let springs = Some(SpringParams { stretch: ea / ls, bend: 1e-7 / ls.powi(3), samples: 2 });
    let params = CurveParams { mass, stretch: 0.0, bend: 0.0, damping: 6.0 };
    let c = w.add_curve(Basis::bspline(n, 3).expect("basis"), q, params, springs).expect("curve");
    w.add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ }).expect("fixed");
    let r = w
        .add_constraint(&ConstraintSpec::SlidingPoint {
            body: c,
            s: Some(0.5),
            target: Some([0.5, 0.0, 0.0]),
            on_exit: OnExit::Release,
        })
        .expect("ring");
    w.set_kink(r, kink).expect("kink");
    w
}

fn main() {
    let ns: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    for n in if ns.is_empty() { vec![41, 81, 161] } else { ns } {
        let mut row = Vec::new();
        let only = std::env::var("KINK").ok();
        for kink in [false, true] {
            if only.as_deref().is_some_and(|o| (o == "1") != kink) {
                row.push(f64::NAN);
                continue;
            }
            let mut best = f64::INFINITY;
            let mut w = thread(n, kink);
            w.step(2000).expect("warm-up");
            for _ in 0..5 {
                let t = cpu();
                w.step(2000).expect("step");
                best = best.min((cpu() - t) / 2000.0);
            }
            row.push(best);
        }
        println!(
            "n = {n}: {:.2} µs/step (CPU) smooth, {:.2} with kink ({:.2}×)",
            row[0] * 1e6,
            row[1] * 1e6,
            row[1] / row[0]
        );
    }
}
