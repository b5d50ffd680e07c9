//! The hint of the divergence guard: the largest stable step `2/ω_max` of a body
//! ([`stable_timestep`]), `ω_max²` by power iteration on `M⁻¹K` ([`omega_max_sq`]).

use super::{extent, EXPLICIT_LIMIT, POWER_ITERATIONS, POWER_WORK};
use crate::body::{Body, Scratch};
use crate::integrator::Integrator;

/// The forces whose stiffness bounds the step of `integrator`: all of `B` for the explicit one;
/// for the implicit one, those it keeps explicit: none of a curve (its energies, springs and
/// material are linearised, `integrator::implicit`), everything of a surface but its material
/// (conservative: its cloth stays explicit; its material is linearised). Gravity is left out (it has no stiffness).
fn stiff_forces(body: &Body, integrator: Integrator, f: &mut [[f64; 3]], scratch: &mut Scratch) {
    match (body, integrator) {
        (Body::Curve(_), Integrator::Implicit) => f.iter_mut().for_each(|x| *x = [0.0; 3]),
        // A surface's material is linearised; the rest as before.
        (Body::Surface(s), Integrator::Implicit) => s.explicit_forces_of_implicit_step(f, &mut scratch.flat),
        _ => body.forces([0.0; 3], f, scratch),
    }
}

/// `ω_max²` of `M⁻¹K` for `body` at its current state, `K = −∂B/∂q` of the forces that
/// bound `integrator`'s step (central differences, displacement `1e-7 ×` the body's size), by
/// power iteration. The body's state is restored exactly.
pub fn omega_max_sq(body: &mut Body, integrator: Integrator) -> f64 {
    let n = body.len();
    if n == 0 {
        return 0.0;
    }
    let q0 = body.q().to_vec();
    let size = extent(&q0).max(q0.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()))).max(1e-3);
    let mut scratch = Scratch::default();
    // The highest mode of chains and grids alternates in sign; a slightly irregular
    // alternating start is close to it and never orthogonal to it.
    let mut x: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let s = if i % 2 == 0 { 1.0 } else { -1.0 };
            let t = i as f64;
            [s * (1.0 + 0.3 * (0.7 * t).sin()), s * (1.0 + 0.3 * (1.3 * t).cos()), s * (0.8 + 0.2 * (0.37 * t).sin())]
        })
        .collect();
    let (mut fp, mut fm, mut mx) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    let mut lambda = 0.0f64;
    // Bounded work on very large bodies (each iteration is two force evaluations).
    let iterations = POWER_ITERATIONS.min((POWER_WORK / n).max(8));
    for _ in 0..iterations {
        let norm = x.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        if !(norm > 0.0 && norm.is_finite()) {
            break;
        }
        x.iter_mut().flatten().for_each(|v| *v /= norm);
        let eps = 1e-7 * size;
        for (sign, out) in [(1.0, &mut fp), (-1.0, &mut fm)] {
            {
                let (q, _) = body.state_mut();
                for ((qi, q0i), xi) in q.iter_mut().zip(&q0).zip(&x) {
                    for a in 0..3 {
                        qi[a] = q0i[a] + sign * eps * xi[a];
                    }
                }
            }
            stiff_forces(body, integrator, out, &mut scratch);
        }
        // K x = −(B(q + εx) − B(q − εx)) / 2ε.
        let kx: Vec<[f64; 3]> =
            fp.iter().zip(&fm).map(|(a, b)| std::array::from_fn(|k| -(a[k] - b[k]) / (2.0 * eps))).collect();
        body.mass_mul3(&x, &mut mx, &mut scratch);
        let xkx: f64 = x.iter().zip(&kx).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum();
        let xmx: f64 = x.iter().zip(&mx).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum();
        lambda = lambda.max(xkx / xmx);
        let mut flat: Vec<f64> = kx.iter().flatten().copied().collect();
        body.mass_solve_rows(&mut flat, 3);
        for (xi, c) in x.iter_mut().zip(flat.chunks_exact(3)) {
            *xi = [c[0], c[1], c[2]];
        }
    }
    body.state_mut().0.clone_from(&q0);
    if lambda.is_finite() {
        lambda.max(0.0)
    } else {
        f64::INFINITY
    }
}

/// The largest stable step of `integrator` for `body` (`EXPLICIT_LIMIT / ω_max`), infinite
/// when no force bounds it.
pub fn stable_timestep(body: &mut Body, integrator: Integrator) -> f64 {
    let w2 = omega_max_sq(body, integrator);
    if w2 > 0.0 {
        EXPLICIT_LIMIT / w2.sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;
    use crate::body::{Curve, CurveParams};

    fn rope(stretch: f64, mass: f64) -> Body {
        let n = 12;
        let q: Vec<[f64; 3]> = (0..n).map(|i| [i as f64 / (n - 1) as f64, 0.0, 0.0]).collect();
        let params = CurveParams { mass, stretch, bend: 0.0, damping: 0.0 };
        Body::Curve(Box::new(Curve::new(Basis::bspline(n, 3).expect("basis"), q, params, None).expect("curve")))
    }

    #[test]
    fn the_stable_step_scales_as_sqrt_m_over_k() {
        let h = stable_timestep(&mut rope(10.0, 0.1), Integrator::Explicit);
        let h4k = stable_timestep(&mut rope(40.0, 0.1), Integrator::Explicit);
        let h4m = stable_timestep(&mut rope(10.0, 0.4), Integrator::Explicit);
        // Linear forces (α K1), the same start vector: the ratios are exact to round-off of
        // the central differences (relative 1e-7 displacement: ~1e-9).
        assert!((h4k / h - 0.5).abs() < 1e-6, "{h4k} / {h}");
        assert!((h4m / h - 2.0).abs() < 1e-6, "{h4m} / {h}");
        // The implicit step takes α K1 implicitly: no bound from it.
        assert_eq!(stable_timestep(&mut rope(10.0, 0.1), Integrator::Implicit), f64::INFINITY);
    }

    #[test]
    fn the_shadow_energy_of_semi_implicit_euler_is_invariant_for_linear_forces() {
        // v⁺ = v − h ω² x, x⁺ = x + h v⁺: E + (h/2) v·B(x) is constant, stable (hω = 1.9) or not
        // (hω = 2.1: the true energy grows, which is why the guard also watches it).
        for (hw, grows) in [(1.9, false), (2.1, true)] {
            let (w, h) = (1.0, hw);
            let (mut x, mut v) = (1.0f64, 0.0f64);
            let shadow = |x: f64, v: f64| 0.5 * v * v + 0.5 * w * w * x * x + 0.5 * h * v * (-w * w * x);
            let s0 = {
                v -= h * w * w * x;
                x += h * v;
                shadow(x, v)
            };
            let mut e_max = 0.0f64;
            for _ in 0..40 {
                v -= h * w * w * x;
                x += h * v;
                let s = shadow(x, v);
                assert!((s - s0).abs() <= 1e-9 * s0.abs().max(1.0) * (1.0 + x.abs() * v.abs()), "{s} vs {s0}");
                e_max = e_max.max(0.5 * v * v + 0.5 * w * w * x * x);
            }
            assert_eq!(e_max > 1e3, grows, "hω = {hw}: largest energy {e_max}");
        }
    }
}
