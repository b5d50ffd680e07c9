//! Kinks on a material curve (issue 15, session 4): the rest shape `P₀(u)` stays a function of
//! the material parameter while the kink knot moves (`force::material::rest`).
use super::*;

/// A curved material rod on 21 points with a velocity field.
fn rod(n: usize) -> Curve {
    let q: Vec<[f64; 3]> =
        (0..n).map(|i| [i as f64 / n as f64, (1.3 * i as f64).sin() * 0.1, (0.7 * i as f64).cos() * 0.05]).collect();
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 0.0 };
    let mat = MaterialParams { density: 0.3, stretch_stiffness: 100.0, bend_stiffness: 1e-3, radius: 1e-3 };
    let mut c =
        Curve::with_material(Basis::bspline(n, 3).unwrap(), q, params, None, MassSpec::Density(0.3), mat).unwrap();
    c.qd = (0..n).map(|i| [(0.9 * i as f64).cos(), 0.3 * (i as f64).sin(), 0.2]).collect();
    c
}
/// `Σ_i m I_i q̇_i`, the momentum in the curve's own measure (ρA ∫ Ṗ ℓ₀ du).
fn momentum(c: &Curve) -> [f64; 3] {
    std::array::from_fn(|a| c.qd.iter().zip(&c.integrals).map(|(v, i)| c.params.mass * i * v[a]).sum())
}
fn total_mass(c: &Curve) -> f64 {
    c.mass.quad3(&vec![[1.0, 0.0, 0.0]; c.len()])
}
fn max_band_diff(a: &Band, b: &Band, n: usize) -> f64 {
    let mut d: f64 = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(3)..(i + 4).min(n) {
            d = d.max((a.get(i, j) - b.get(i, j)).abs());
        }
    }
    d
}

#[test]
fn a_local_move_gives_the_rebuilt_mass_energy_and_forces() {
    let n = 21;
    let mut moved = rod(n);
    assert!(moved.set_kinks(&[0.4321], None, true));
    assert!(matches!(moved.mass_llt, MassFactor::Bordered(_)));
    for k in [0.4330, 0.4402, 0.4371] {
        assert!(moved.moves_locally(&[k]), "{k} inside the window");
        assert!(moved.set_kinks(&[k], None, true));
    }
    // The same knots made from scratch (the global path) on the same control points.
    let mut fresh = rod(n);
    assert!(fresh.set_kinks(&[0.4371], None, false));
    let (a, b) = (moved.material.as_ref().unwrap(), fresh.material.as_ref().unwrap());
    assert!(max_band_diff(&moved.mass, &fresh.mass, n) < 1e-15, "{}", max_band_diff(&moved.mass, &fresh.mass, n));
    for (x, y) in moved.integrals.iter().zip(&fresh.integrals) {
        assert!((x - y).abs() < 1e-15);
    }
    let q = moved.q.clone();
    let (ea, eb) = (a.energy(&q), b.energy(&q));
    assert!((ea - eb).abs() < 1e-12 * eb.abs().max(1.0), "{ea} vs {eb}");
    let (mut fa, mut fb) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    a.add_forces(&q, &mut fa);
    b.add_forces(&q, &mut fb);
    for (x, y) in fa.iter().zip(&fb) {
        assert!((0..3).all(|d| (x[d] - y[d]).abs() < 1e-9), "{x:?} vs {y:?}");
    }
}

#[test]
fn mass_and_momentum_are_kept_when_the_kink_moves() {
    let n = 21;
    let mut c = rod(n);
    let (m0, p0) = (total_mass(&c), momentum(&c));
    let rest = c.material.as_ref().unwrap().rest_length();
    assert!((m0 - 0.3 * rest).abs() < 1e-15);
    // Rebuild, local moves, a change of window (rebuild), back to no kink.
    for k in [0.4321, 0.4330, 0.4402, 0.4371, 0.52, 0.5213] {
        assert!(c.set_kinks(&[k], None, true));
        let (m, p) = (total_mass(&c), momentum(&c));
        assert!((m - m0).abs() < 1e-15 * 21.0, "mass {m} vs {m0}");
        assert!((0..3).all(|a| (p[a] - p0[a]).abs() < 1e-14), "momentum {p:?} vs {p0:?}");
        assert!((c.material.as_ref().unwrap().rest_length() - rest).abs() < 1e-15);
    }
    assert!(c.set_kinks(&[], None, true));
    let p = momentum(&c);
    assert!((0..3).all(|a| (p[a] - p0[a]).abs() < 1e-14));
}

#[test]
fn a_straight_rest_shape_at_rest_stays_at_rest_and_unstrained() {
    // P₀(u) = (u, 0, 0) (Greville abscissae) lies in every cubic spline space: after any kink
    // the projection reproduces it, and its strain and curvature are zero.
    let n = 17;
    let g: Vec<f64> = {
        let k = Basis::bspline(n, 3).unwrap().knots().unwrap().to_vec();
        (0..n).map(|i| (k[i + 1] + k[i + 2] + k[i + 3]) / 3.0).collect()
    };
    let q: Vec<[f64; 3]> = g.iter().map(|&t| [t, 0.0, 0.0]).collect();
    let mat = MaterialParams { density: 0.1, stretch_stiffness: 100.0, bend_stiffness: 1e-7, radius: 1e-3 };
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 0.0 };
    let mut c =
        Curve::with_material(Basis::bspline(n, 3).unwrap(), q, params, None, MassSpec::Density(0.1), mat).unwrap();
    for k in [0.37, 0.3712, 0.3655, 0.61] {
        assert!(c.set_kinks(&[k], None, true));
        for j in 0..=50 {
            let s = j as f64 / 50.0;
            let p = c.eval(s, 0);
            assert!((p[0] - s).abs() < 1e-13 && p[1].abs() < 1e-13 && p[2].abs() < 1e-13, "P({s}) = {p:?}");
        }
        assert!(c.material.as_ref().unwrap().energy(&c.q) < 1e-24);
    }
}
