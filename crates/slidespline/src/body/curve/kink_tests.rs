//! Moving kink knots (issue 15): what the re-parameterisation keeps.
use super::*;

fn curve(n: usize) -> Curve {
    let q: Vec<[f64; 3]> =
        (0..n).map(|i| [i as f64 / n as f64, (1.3 * i as f64).sin() * 0.1, (0.7 * i as f64).cos() * 0.05]).collect();
    let params = CurveParams { mass: 0.3, stretch: 1.0, bend: 0.01, damping: 0.0 };
    let sp = SpringParams { stretch: 50.0, bend: 0.1, samples: 2 };
    let mut c = Curve::new(Basis::bspline(n, 3).unwrap(), q, params, Some(sp)).unwrap();
    c.qd = (0..n).map(|i| [(0.9 * i as f64).cos(), 0.3 * (i as f64).sin(), 0.2]).collect();
    c
}
/// `m ∫ Ṗ ds`, `m` (Gauss–Legendre on the basis' spans, exact for the polynomials).
fn momentum(c: &Curve) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (qd, int) in c.qd.iter().zip(&c.integrals) {
        for a in 0..3 {
            out[a] += c.params.mass * int * qd[a];
        }
    }
    out
}
fn total_mass(c: &Curve) -> f64 {
    let ones = vec![[1.0, 0.0, 0.0]; c.len()];
    c.mass.quad3(&ones)
}

#[test]
fn kink_knot_has_multiplicity_p_and_keeps_n() {
    let mut c = curve(21);
    assert!(c.set_kinks(&[0.4321], None, true));
    let k = c.basis.knots().unwrap();
    assert_eq!(k.len(), 21 + 3 + 1);
    assert_eq!(k.iter().filter(|&&t| t == 0.4321).count(), 3);
    assert_eq!(c.len(), 21);
    // C⁰ there: one-sided tangents differ for a generic shape, the position is shared.
    let span = c.basis.span_of(0.4321);
    let (l, r) = (c.basis.eval_in_span(span - 1, 0.4321, 1), c.basis.eval_in_span(span, 0.4321, 1));
    let (pl, pr) = (l.combine(0, &c.q), r.combine(0, &c.q));
    assert!((0..3).all(|a| (pl[a] - pr[a]).abs() < 1e-12));
    // Generic control points (not the projected ones) make a kink.
    let q: Vec<[f64; 3]> = (0..21).map(|i| [(i * i % 7) as f64, (i % 3) as f64, 0.0]).collect();
    let (tl, tr) = (l.combine(1, &q), r.combine(1, &q));
    assert!((0..3).any(|a| (tl[a] - tr[a]).abs() > 1e-3));
    // Two kinks whose knots would overlap are refused, state unchanged.
    let before = c.q.clone();
    assert!(!c.set_kinks(&[0.40, 0.41], None, true));
    assert_eq!(c.q, before);
    assert_eq!(c.kinks(), &[0.4321]);
    // Outside (0, 1) refused.
    assert!(!c.set_kinks(&[0.0], None, true));
}

/// `½ m ∫ |Ṗ − Ṗ_old|²` on the union of both bases' breaks (Gauss–Legendre, exact).
fn velocity_change(c: &Curve, old: &Basis, qd_old: &[[f64; 3]]) -> f64 {
    let mut cuts: Vec<f64> = c.basis.breaks().iter().chain(old.breaks()).copied().collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let (x, w) = crate::basis::gauss_legendre(4);
    let mut total = 0.0;
    for ab in cuts.windows(2) {
        let half = 0.5 * (ab[1] - ab[0]);
        for (xi, wi) in x.iter().zip(&w) {
            let s = ab[0] + half * (xi + 1.0);
            let (v, u) = (c.basis.eval(s, 0).combine(0, &c.qd), old.eval(s, 0).combine(0, qd_old));
            total += wi * half * (0..3).map(|a| (v[a] - u[a]).powi(2)).sum::<f64>();
        }
    }
    0.5 * c.params.mass * total
}

/// A local update leaves the same curve as a rebuild from its knots: basis, `M`, `K1`,
/// `K2`, `∫ b_i`, spring weights and the solve with `M` (round-off of the quadratures and of
/// the band solve of the well-conditioned Gram matrix, `≈ 1e-15` relative).
const REBUILD_TOL: f64 = 1e-12;

fn assert_same_as_rebuilt(c: &Curve) {
    let n = c.len();
    let b = Basis::bspline_with_knots(n, 3, c.basis.knots().unwrap()).unwrap();
    for k in 0..=400 {
        let s = k as f64 / 400.0;
        let (e, f) = (c.basis.eval(s, 2), b.eval(s, 2));
        for d in 0..3 {
            let (x, y) = (e.combine(d, &c.q), f.combine(d, &c.q));
            assert!((0..3).all(|a| (x[a] - y[a]).abs() < REBUILD_TOL * (1.0 + y[a].abs())), "d{d}P({s})");
        }
    }
    let m = Band::combine(c.params.mass, &b.gram(0, 0), 0.0, &b.gram(0, 0));
    for (mine, want) in [(&c.mass, &m), (&c.k1, &b.gram(1, 1)), (&c.k2, &b.gram(2, 2))] {
        let scale = (0..n).map(|i| want.get(i, i).abs()).fold(0.0, f64::max);
        for i in 0..n {
            for j in i.saturating_sub(3)..(i + 4).min(n) {
                assert!((mine.get(i, j) - want.get(i, j)).abs() < REBUILD_TOL * scale, "entry ({i}, {j})");
            }
        }
    }
    for (x, y) in c.integrals.iter().zip(b.integrals()) {
        assert!((x - y).abs() < REBUILD_TOL);
    }
    let sp = c.springs.as_ref().unwrap();
    for (k, &s) in sp.sample_params().iter().enumerate() {
        let (x, want) = (sp.sample(&c.q, k), b.eval(s, 0).combine(0, &c.q));
        assert!((0..3).all(|a| (x[a] - want[a]).abs() < REBUILD_TOL), "sample {k}");
    }
    let mut x: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut y = x.clone();
    c.mass_llt.solve_rows_in_place(&mut x, 3);
    crate::math::band::BandCholesky::new(&m).unwrap().solve_rows_in_place(&mut y, 3);
    let big = y.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    assert!(x.iter().zip(&y).all(|(a, b)| (a - b).abs() < REBUILD_TOL * big), "M⁻¹ b");
}

/// `T' − T = ½ m ∫ |Ṗ' − Ṗ|²` holds to the round-off of the energies (`≈ 1e-16 T`).
const KE_IDENTITY: f64 = 1e-13;

#[test]
fn moving_a_kink_keeps_mass_and_momentum() {
    let mut c = curve(25);
    let (m0, p0) = (total_mass(&c), momentum(&c));
    let (mut local, mut global) = (0, 0);
    // Walk the kink across several knot spans (window shifts included), and remove it.
    for k in 0..40 {
        let s = 0.3 + 0.004 * k as f64;
        let (ke, was_local) = (c.kinetic_energy(), c.moves_locally(&[s]));
        let (old_basis, old_qd, old_q) = (c.basis.clone(), c.qd.clone(), c.q.clone());
        assert!(c.set_kinks(&[s], None, true), "kink at {s}");
        let (m, p) = (total_mass(&c), momentum(&c));
        assert!((m - m0).abs() < 1e-12 * m0, "mass {m} vs {m0}");
        for a in 0..3 {
            assert!((p[a] - p0[a]).abs() < 1e-12, "momentum {p:?} vs {p0:?}");
        }
        let now = c.kinetic_energy();
        if was_local {
            local += 1;
            let dv = velocity_change(&c, &old_basis, &old_qd);
            assert!((now - ke - dv).abs() <= KE_IDENTITY * ke, "local move: T {ke} -> {now}, ½m‖ΔṖ‖² = {dv}");
            assert_same_as_rebuilt(&c);
            // Only the control points of the functions that hold the knot moved.
            let j = c.kink_at[0];
            for i in (0..c.len()).filter(|&i| i + 4 < j || i > j + 2) {
                assert_eq!((c.q[i], c.qd[i]), (old_q[i], old_qd[i]), "control point {i} (kink knot {j})");
            }
        } else {
            global += 1;
            // The global projection (a change of window) never raises it.
            assert!(now <= ke * (1.0 + 1e-12), "kinetic energy rose: {now} > {ke}");
        }
    }
    assert!(local > 20 && global >= 3, "{local} local moves, {global} window changes");
    assert!(c.set_kinks(&[], None, true));
    assert!(c.kinks().is_empty());
    let p = momentum(&c);
    for a in 0..3 {
        assert!((p[a] - p0[a]).abs() < 1e-12);
    }
}

#[test]
fn a_shape_in_both_spaces_is_kept_exactly() {
    // A straight line P(s) = a + b s with a uniform velocity lies in every cubic spline
    // space: the projection reproduces it (round-off), whatever the kinks.
    let n = 17;
    let mut c = curve(n);
    let g: Vec<f64> = {
        let k = c.basis.knots().unwrap().to_vec();
        (0..n).map(|i| (k[i + 1] + k[i + 2] + k[i + 3]) / 3.0).collect()
    };
    c.q = g.iter().map(|&t| [0.2 + t, -0.5 * t, 3.0 * t]).collect();
    c.qd = vec![[0.1, 0.2, -0.3]; n];
    for kinks in [vec![0.37], vec![0.21, 0.66], vec![]] {
        assert!(c.set_kinks(&kinks, None, true));
        for j in 0..=50 {
            let s = j as f64 / 50.0;
            let (p, v) = (c.eval(s, 0), c.basis.eval(s, 0).combine(0, &c.qd));
            let want = [0.2 + s, -0.5 * s, 3.0 * s];
            for a in 0..3 {
                assert!((p[a] - want[a]).abs() < 1e-12, "P({s}) = {p:?}, want {want:?}");
            }
            assert!((v[0] - 0.1).abs() < 1e-12 && (v[1] - 0.2).abs() < 1e-12 && (v[2] + 0.3).abs() < 1e-12);
        }
    }
}

#[test]
fn springs_keep_their_rest_lengths_and_material_samples() {
    let mut c = curve(21);
    let before = c.springs.clone().unwrap();
    assert!(c.set_kinks(&[0.55], None, true));
    let after = c.springs.as_ref().unwrap();
    assert_eq!(before.sample_params(), after.sample_params());
    for a in 0..before.sample_params().len() - 1 {
        assert_eq!(before.spring(a, 1), after.spring(a, 1));
    }
    // The weights are the new basis at the same parameters.
    for (k, &s) in after.sample_params().iter().enumerate() {
        let x = after.sample(&c.q, k);
        let want = c.eval(s, 0);
        assert!((0..3).all(|a| (x[a] - want[a]).abs() < 1e-12));
    }
}
