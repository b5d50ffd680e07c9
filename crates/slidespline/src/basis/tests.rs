use super::*;

/// `Σ b_i = 1` holds exactly; the recursion's round-off on at most 10 terms is below 1e-15.
const UNITY_TOL: f64 = 1e-12;
/// `Σ b_i' = 0`: the derivatives are O(n p) ≈ 100, so their round-off sum is about 1e-13.
const DERIV_SUM_TOL: f64 = 1e-9;
/// Central-difference step: truncation `O(h²)` times the next derivative (≈ 1e-9), round-off
/// `ε_mach/h` (≈ 1e-10).
const FD_STEP: f64 = 1e-6;
/// Derivatives against [`FD_STEP`] differences, relative to `1 + |b^(k+1)|`.
const FD_TOL: f64 = 1e-5;
/// A clamped B-spline's end value is exactly 1 (one non-zero function): only the last ulp may differ.
const END_TOL: f64 = 1e-15;
/// Gauss–Legendre nodes from Newton to full precision: sums of a few O(1) terms, round-off ≈ 1e-15.
const QUADRATURE_TOL: f64 = 1e-13;

fn all_kinds() -> Vec<Basis> {
    vec![
        Basis::bspline(9, 3).unwrap(),
        Basis::bspline(7, 2).unwrap(),
        Basis::bspline(12, 5).unwrap(),
        Basis::bspline_with_knots(6, 3, &[0., 0., 0., 0., 0.2, 0.7, 1., 1., 1., 1.]).unwrap(),
        Basis::uniform_bspline(8).unwrap(),
        Basis::catmull_rom(8).unwrap(),
    ]
}

#[test]
fn partition_of_unity_and_zero_derivative_sum() {
    for b in all_kinds() {
        for k in 0..=100 {
            let e = b.eval(k as f64 / 100.0, 2);
            let s0: f64 = e.d[0][..e.len].iter().sum();
            let s1: f64 = e.d[1][..e.len].iter().sum();
            assert!((s0 - 1.0).abs() < UNITY_TOL, "{:?} sum b = {s0}", b.kind());
            assert!(s1.abs() < DERIV_SUM_TOL, "{:?} sum b' = {s1}", b.kind());
        }
    }
}

#[test]
fn derivatives_match_finite_differences() {
    let h = FD_STEP;
    for b in all_kinds() {
        for &s in &[0.13, 0.41, 0.77] {
            let e = b.eval(s, 3);
            let (ep, em) = (b.eval(s + h, 3), b.eval(s - h, 3));
            assert_eq!(ep.first, e.first);
            for k in 0..3 {
                for j in 0..e.len {
                    let fd = (ep.d[k][j] - em.d[k][j]) / (2.0 * h);
                    let scale = 1.0 + e.d[k + 1][j].abs();
                    assert!((fd - e.d[k + 1][j]).abs() < FD_TOL * scale, "{:?} k={k} j={j}", b.kind());
                }
            }
        }
    }
}

#[test]
fn clamped_bspline_interpolates_its_ends() {
    let b = Basis::bspline(6, 3).unwrap();
    assert!((b.eval(0.0, 0).d[0][0] - 1.0).abs() < END_TOL);
    let e = b.eval(1.0, 0);
    assert!((e.d[0][e.len - 1] - 1.0).abs() < END_TOL);
}

#[test]
fn gauss_legendre_integrates_polynomials_exactly() {
    for n in 1..8 {
        let (x, w) = gauss_legendre(n);
        for deg in 0..(2 * n) {
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
            let exact = if deg % 2 == 1 { 0.0 } else { 2.0 / (deg as f64 + 1.0) };
            assert!((q - exact).abs() < QUADRATURE_TOL, "n={n} deg={deg}");
        }
    }
}

#[test]
fn mass_rows_sum_to_basis_integrals() {
    for b in all_kinds() {
        let g = b.gram(0, 0);
        let ints = b.integrals();
        for (i, int) in ints.iter().enumerate() {
            let row: f64 = (0..b.len()).map(|j| g.get(i, j)).sum();
            assert!((row - int).abs() < QUADRATURE_TOL);
        }
        assert!((ints.iter().sum::<f64>() - 1.0).abs() < QUADRATURE_TOL);
    }
}

#[test]
fn bad_knots_are_named() {
    let e = Basis::bspline_with_knots(5, 3, &[0.0; 4]).unwrap_err();
    assert!(e.to_string().starts_with("knots"));
    let e = Basis::bspline_with_knots(4, 3, &[0., 0., 0., 0., 1., 1., 0.5, 1.]).unwrap_err();
    assert!(e.to_string().contains("non-decreasing"));
    assert!(Basis::bspline(5, 1).unwrap_err().to_string().starts_with("degree"));
}
