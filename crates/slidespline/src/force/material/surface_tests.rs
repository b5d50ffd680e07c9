//! Finite-difference checks of the surface material: force = −∇E, the Hessian (exact in
//! biaxial tension, projected in compression; bending exact), zero force at rest, mass = ρ × area.
use super::*;

/// Central differences with step 1e-6 on energies of order 1 (forces of order 10):
/// truncation `h² E'''` ≈ 1e-11, round-off `u E/h` ≈ 1e-10; relative 1e-6 leaves a margin.
const FD_REL: f64 = 1e-6;
const FD_STEP: f64 = 1e-6;
/// The fused force-and-Hessian pass and `add_forces` evaluate the same sums in a different
/// order: round-off of a few ulps of the largest term.
const FUSED_REL: f64 = 1e-12;
/// Sums of `O(n)` terms of order 1 in double precision.
const ROUND: f64 = 1e-12;

#[allow(clippy::too_many_arguments)]
/// A `nu × nv` grid over `[0, a] × [0, b]` at the Greville abscissae (an affine
/// parametrisation), with an optional bump `wave` in z and a shear `tilt`.
fn grid(nu: usize, nv: usize, pu: usize, pv: usize, a: f64, b: f64, wave: f64, tilt: f64) -> Vec<[f64; 3]> {
    let (gu, gv) = (greville(&Basis::bspline(nu, pu).unwrap()), greville(&Basis::bspline(nv, pv).unwrap()));
    let mut q = Vec::new();
    for &u in &gu {
        for &v in &gv {
            q.push([a * u + tilt * v, b * v, wave * (2.0 * u + 1.0).sin() * (1.5 * v + 0.3).cos()]);
        }
    }
    q
}

/// Greville abscissae `(t_{i+1} + … + t_{i+p})/p`: control points there make a linear
/// function's parametrisation affine.
fn greville(b: &Basis) -> Vec<f64> {
    let (k, p) = (b.knots().unwrap(), b.degree());
    (0..b.len()).map(|i| k[i + 1..=i + p].iter().sum::<f64>() / p as f64).collect()
}

fn params(y: f64, nu: f64, d: f64) -> SurfaceMaterialParams {
    SurfaceMaterialParams { density: 0.2, stretch_stiffness: y, poisson: nu, bend_stiffness: d, thickness: 1e-3 }
}

fn bases(nu: usize, nv: usize, pu: usize, pv: usize) -> (Basis, Basis) {
    (Basis::bspline(nu, pu).unwrap(), Basis::bspline(nv, pv).unwrap())
}

fn flat(q: &[[f64; 3]]) -> Vec<f64> {
    q.iter().flatten().copied().collect()
}
fn unflat(v: &[f64]) -> Vec<[f64; 3]> {
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}
fn force(m: &SurfaceMaterial, q: &[[f64; 3]]) -> Vec<f64> {
    let mut f = vec![[0.0; 3]; q.len()];
    m.add_forces(q, &mut f);
    flat(&f)
}
fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// `−∇E` against central differences of `E`, membrane and bending together, on a curved
/// rest shape with different degrees in u and v, deformed non-affinely.
#[test]
fn force_is_minus_the_gradient_of_the_energy() {
    let (bu, bv) = bases(5, 4, 3, 2);
    let q0 = grid(5, 4, 3, 2, 1.0, 0.8, 0.1, 0.1);
    let m = SurfaceMaterial::new(&bu, &bv, &q0, params(50.0, 0.3, 0.2)).unwrap();
    let q = grid(5, 4, 3, 2, 1.05, 0.75, 0.16, 0.2);
    let f = force(&m, &q);
    let x = flat(&q);
    let mut fd = vec![0.0; x.len()];
    for k in 0..x.len() {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[k] += FD_STEP;
        xm[k] -= FD_STEP;
        fd[k] = -(m.energy(&unflat(&xp)) - m.energy(&unflat(&xm))) / (2.0 * FD_STEP);
    }
    let scale = max_abs(&fd);
    assert!(scale > 0.1, "the shape must be loaded: |f| = {scale}");
    for k in 0..x.len() {
        assert!((f[k] - fd[k]).abs() < FD_REL * scale, "dof {k}: {} vs {}", f[k], fd[k]);
    }
}

fn fd_hessian(m: &SurfaceMaterial, q: &[[f64; 3]]) -> Vec<Vec<f64>> {
    let x = flat(q);
    (0..x.len())
        .map(|k| {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += FD_STEP;
            xm[k] -= FD_STEP;
            let (fp, fm) = (force(m, &unflat(&xp)), force(m, &unflat(&xm)));
            fp.iter().zip(&fm).map(|(a, b)| -(a - b) / (2.0 * FD_STEP)).collect()
        })
        .collect()
}

fn band_hessian(m: &SurfaceMaterial, q: &[[f64; 3]], dropped: bool) -> BlockBand {
    let mut b = BlockBand::default();
    b.reset(q.len(), m.reach());
    let mut f = vec![[0.0; 3]; q.len()];
    m.add_forces_and_hessian(q, &mut f, 1.0, &mut b, true);
    let f0 = force(m, q);
    let scale = max_abs(&f0).max(1.0);
    for (a, b) in flat(&f).iter().zip(&f0) {
        assert!((a - b).abs() < FUSED_REL * scale, "fused force {a} vs {b}");
    }
    if dropped {
        m.add_dropped_term(q, &mut b);
    }
    b
}

fn compare(h: &BlockBand, fd: &[Vec<f64>]) {
    let scale = fd.iter().map(|r| max_abs(r)).fold(0.0, f64::max);
    assert!(scale > 0.0);
    for (i, row) in fd.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert!((h.get(i, j) - v).abs() < FD_REL * scale, "({i}, {j}): {} vs {v}", h.get(i, j));
        }
    }
}

/// Stretched in both directions (every `S` positive definite): the projected Hessian is the
/// exact one.
#[test]
fn hessian_is_exact_in_biaxial_tension() {
    let (bu, bv) = bases(4, 5, 2, 3);
    let q0 = grid(4, 5, 2, 3, 1.0, 1.0, 0.05, 0.0);
    let m = SurfaceMaterial::new(&bu, &bv, &q0, params(30.0, 0.25, 0.1)).unwrap();
    let q: Vec<[f64; 3]> = q0.iter().map(|p| [1.1 * p[0], 1.08 * p[1], 1.2 * p[2]]).collect();
    // Every point in tension: S = [[σ_uu, ½σ_uv], [½σ_uv, σ_vv]] has positive eigenvalues.
    for pt in &m.pts {
        let (mut du, mut dv) = ([0.0; MAX_SUPPORT2], [0.0; MAX_SUPPORT2]);
        let (xu, xv) = m.tangents(pt, &q, &mut du, &mut dv);
        let (_, s) = SurfaceMaterial::strain_stress(pt, xu, xv);
        assert_eq!(positive_part(s[0], 0.5 * s[2], s[1]), [s[0], 0.5 * s[2], s[1]]);
    }
    compare(&band_hessian(&m, &q, false), &fd_hessian(&m, &q));
}

/// Compressed: projected + the documented dropped term is the exact Hessian; the projected one
/// is positive semi-definite, the exact one is not.
#[test]
fn projection_drops_exactly_the_compressive_geometric_term() {
    let (bu, bv) = bases(4, 4, 3, 3);
    let q0 = grid(4, 4, 3, 3, 1.0, 1.0, 0.0, 0.0);
    let m = SurfaceMaterial::new(&bu, &bv, &q0, params(30.0, 0.3, 0.0)).unwrap();
    let q: Vec<[f64; 3]> = q0.iter().map(|p| [0.9 * p[0], 0.95 * p[1], 0.02 * (p[0] * 3.0).sin()]).collect();
    compare(&band_hessian(&m, &q, true), &fd_hessian(&m, &q));
    let (hp, hf) = (band_hessian(&m, &q, false), band_hessian(&m, &q, true));
    let n3 = 3 * q.len();
    let quad = |h: &BlockBand, v: &[f64]| -> f64 {
        (0..n3).map(|i| (0..n3).map(|j| v[i] * h.get(i, j) * v[j]).sum::<f64>()).sum()
    };
    let mut min_full = f64::INFINITY;
    for t in 0..200 {
        let v: Vec<f64> = (0..n3).map(|k| ((k * 7 + t * 13) as f64 * 0.37).sin()).collect();
        let qp = quad(&hp, &v);
        assert!(qp >= -ROUND * qp.abs().max(1.0), "projected vᵀHv = {qp}");
    }
    // Out-of-plane bumps, where the compressed sheet buckles.
    for t in 0..4 {
        let v: Vec<f64> =
            (0..n3).map(|k| if k % 3 == 2 { ((k / 3) as f64 * (0.9 + 0.4 * t as f64)).sin() } else { 0.0 }).collect();
        assert!(quad(&hp, &v) >= 0.0);
        min_full = min_full.min(quad(&hf, &v));
    }
    assert!(min_full < 0.0, "the exact compressive Hessian should be indefinite on some vector");
}

/// The rest shape carries no force, and neither does a rigid motion of a flat rest shape
/// (membrane exactly; bending because `P_ab` of a flat affine rest sheet is zero).
#[test]
fn rest_shape_and_rigid_motion_of_a_flat_sheet_are_force_free() {
    let (bu, bv) = bases(6, 5, 3, 3);
    let curved = grid(6, 5, 3, 3, 1.0, 0.7, 0.2, 0.1);
    let m = SurfaceMaterial::new(&bu, &bv, &curved, params(100.0, 0.4, 1.0)).unwrap();
    assert!(max_abs(&force(&m, &curved)) < ROUND * 100.0);
    assert!(m.energy(&curved).abs() < ROUND);
    let flat0 = grid(6, 5, 3, 3, 1.0, 0.7, 0.0, 0.0);
    let m = SurfaceMaterial::new(&bu, &bv, &flat0, params(100.0, 0.4, 1.0)).unwrap();
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let moved: Vec<[f64; 3]> =
        flat0.iter().map(|p| [c * p[0] - s * p[2] + 0.3, p[1] - 0.2, s * p[0] + c * p[2]]).collect();
    assert!(max_abs(&force(&m, &moved)) < ROUND * 100.0, "|f| = {}", max_abs(&force(&m, &moved)));
}

/// The mass is `ρ` times the rest area, whatever the control-point spacing; `∫ b_i dA₀` sums to
/// the area; a degenerate rest grid and bad parameters are refused by name.
#[test]
fn mass_is_density_times_rest_area_and_bad_input_is_named() {
    let (bu, bv) = bases(6, 5, 3, 2);
    // Uneven spacing on the rectangle [0, 2] × [0, 0.5] (a non-affine parametrisation).
    let mut q = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            q.push([2.0 * (i as f64 / 5.0).powf(1.5), 0.5 * (j as f64 / 4.0).powf(1.2), 0.0]);
        }
    }
    let m = SurfaceMaterial::new(&bu, &bv, &q, params(1.0, 0.3, 0.0)).unwrap();
    assert!((m.rest_area() - 1.0).abs() < 1e-9, "area {}", m.rest_area());
    let (mb, int) = m.mass(30);
    let total: f64 = (0..30).map(|i| (0..30).map(|j| mb.get(i, j)).sum::<f64>()).sum();
    assert!((total - 0.2 * m.rest_area()).abs() < ROUND);
    assert!((int.iter().sum::<f64>() - m.rest_area()).abs() < ROUND);
    let degenerate = vec![[0.0; 3]; 30];
    let e = SurfaceMaterial::new(&bu, &bv, &degenerate, params(1.0, 0.3, 0.0)).unwrap_err();
    assert!(e.to_string().contains("grid"), "{e}");
    for (bad, name) in [
        (SurfaceMaterialParams { density: 0.0, ..params(1.0, 0.3, 0.0) }, "density"),
        (SurfaceMaterialParams { poisson: 0.6, ..params(1.0, 0.3, 0.0) }, "poisson"),
        (SurfaceMaterialParams { stretch_stiffness: -1.0, ..params(1.0, 0.3, 0.0) }, "stretch_stiffness"),
        (SurfaceMaterialParams { bend_stiffness: f64::NAN, ..params(1.0, 0.3, 0.0) }, "bend_stiffness"),
        (SurfaceMaterialParams { thickness: -1.0, ..params(1.0, 0.3, 0.0) }, "thickness"),
    ] {
        let e = SurfaceMaterial::new(&bu, &bv, &q, bad).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
}

/// Uniaxial SVK on one point of a flat sheet: the stress along is `Y e`, zero across when the
/// transverse strain is `−ν e` (the plane-stress constitutive law the docs state).
#[test]
fn plane_stress_law_at_a_point() {
    let (bu, bv) = bases(4, 4, 3, 3);
    let q0 = grid(4, 4, 3, 3, 1.0, 1.0, 0.0, 0.0);
    let (y, nu) = (40.0, 0.35);
    let m = SurfaceMaterial::new(&bu, &bv, &q0, params(y, nu, 0.0)).unwrap();
    let pt = &m.pts[0];
    // g₀ = I for the unit square with an affine parametrisation.
    assert!((pt.g0[0] - 1.0).abs() < ROUND && (pt.g0[1] - 1.0).abs() < ROUND && pt.g0[2].abs() < ROUND);
    let e: f64 = 1e-2;
    let (eu, ev) = ((1.0 + 2.0 * e).sqrt(), (1.0 - 2.0 * nu * e).sqrt());
    let (_, s) = SurfaceMaterial::strain_stress(pt, [eu, 0.0, 0.0], [0.0, ev, 0.0]);
    assert!((s[0] - y * e).abs() < ROUND * y, "σ_uu = {} vs {}", s[0], y * e);
    assert!(s[1].abs() < ROUND * y && s[2].abs() < ROUND * y, "σ = {s:?}");
}
