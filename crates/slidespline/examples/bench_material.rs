//! The material kernel alone (issue 14): `Material::add_forces_and_hessian` of the 161-point
//! thread of `bench_ring` (EA = 10⁴ N, EI = 10⁻⁵ N·m², cubic) on a bent, stretched shape, and
//! the block-band Cholesky of the resulting `H`, `reps` times each, for profiling:
//! `cargo run --release -p slidespline --example bench_material [reps] [kernel|factor|both]`
//! (time it with `perf stat -e task-clock`: the machine is shared).

use slidespline::force::material::{Material, MaterialParams};
use slidespline::math::block_band::BlockBand;
use slidespline::Basis;
use std::time::Instant;

fn main() {
    let reps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20000);
    let mode = std::env::args().nth(2).unwrap_or_else(|| "both".into());
    let (rk, rf) = match mode.as_str() {
        "kernel" => (reps, 1),
        "factor" => (1, reps),
        _ => (reps, reps),
    };
    let n = 161;
    let basis = Basis::bspline(n, 3).expect("basis");
    let q0: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
    let mat = MaterialParams { density: 0.1, stretch_stiffness: 1e4, bend_stiffness: 1e-5, radius: 0.0 };
    let m = Material::new(&basis, &q0, mat).expect("material");
    let q: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            [1.001 * t, 0.05 * (7.0 * t).sin(), -0.1 * t * t + 0.02 * (11.0 * t).cos()]
        })
        .collect();
    let (mass, _) = m.mass(n);
    let mut band = BlockBand::default();
    let mut f = vec![[0.0; 3]; n];
    let t = Instant::now();
    for _ in 0..rk {
        band.reset(n, 3);
        m.add_forces_and_hessian(&q, &mut f, 1e-6, &mut band);
    }
    let t1 = t.elapsed().as_secs_f64() / rk as f64;
    for i in 0..n {
        for j in i.saturating_sub(3)..=i {
            band.add_scalar_block(i, j, mass.get(i, j));
        }
    }
    let h = band.clone();
    let t = Instant::now();
    let mut ok = true;
    for _ in 0..rf {
        band.clone_from(&h);
        ok &= band.factor();
    }
    let t2 = t.elapsed().as_secs_f64() / rf as f64;
    let s: f64 = f.iter().flatten().sum();
    println!("kernel {:.2} µs, factor {:.2} µs (wall), ok {ok}, checksum {s:.6e}", t1 * 1e6, t2 * 1e6);
}
