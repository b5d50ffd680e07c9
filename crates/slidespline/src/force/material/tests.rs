//! Finite-difference checks of the material model: force = −∇E, the Hessian (exact in
//! tension, projected in compression), mass = ρA × rest length.
use super::*;

/// Central differences with step 1e-6 on energies of order 1 (forces of order 10²):
/// truncation `h² E'''` ≈ 1e-10, round-off `u E/h` ≈ 1e-10; relative 1e-6 leaves a margin.
const FD_REL: f64 = 1e-6;
const FD_STEP: f64 = 1e-6;
/// The fused force-and-Hessian pass and `add_forces` evaluate the same sums in a different
/// order: round-off of a few ulps of the largest term.
const FUSED_REL: f64 = 1e-12;

fn shape(n: usize, stretch: f64, wave: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            [stretch * t, wave * (3.0 * t).sin(), 0.5 * wave * (5.0 * t).cos() + 0.2 * t * t]
        })
        .collect()
}

fn params(ea: f64, ei: f64) -> MaterialParams {
    MaterialParams { density: 0.1, stretch_stiffness: ea, bend_stiffness: ei, radius: 1e-3 }
}

fn flat(q: &[[f64; 3]]) -> Vec<f64> {
    q.iter().flatten().copied().collect()
}
fn unflat(v: &[f64]) -> Vec<[f64; 3]> {
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn force(m: &Material, q: &[[f64; 3]]) -> Vec<f64> {
    let mut f = vec![[0.0; 3]; q.len()];
    m.add_forces(q, &mut f);
    flat(&f)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// `−∇E` against central differences of `E`, for stretch and bending together.
#[test]
fn force_is_minus_the_gradient_of_the_energy() {
    let basis = Basis::bspline(9, 3).unwrap();
    let m = Material::new(&basis, &shape(9, 1.0, 0.1), params(100.0, 0.5)).unwrap();
    let q = shape(9, 1.03, 0.16);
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
    assert!(scale > 1.0, "the shape must be loaded: |f| = {scale}");
    for k in 0..x.len() {
        assert!((f[k] - fd[k]).abs() < FD_REL * scale, "dof {k}: {} vs {}", f[k], fd[k]);
    }
}

/// Dense `3n × 3n` Hessian from finite differences of the force.
fn fd_hessian(m: &Material, q: &[[f64; 3]]) -> Vec<Vec<f64>> {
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

fn band_hessian(m: &Material, q: &[[f64; 3]], dropped: bool) -> BlockBand {
    let mut b = BlockBand::default();
    b.reset(q.len(), m.support - 1);
    let mut f = vec![[0.0; 3]; q.len()];
    m.add_forces_and_hessian(q, &mut f, 1.0, &mut b);
    // The fused pass gives the same force as `add_forces`.
    let f0 = force(m, q);
    let scale = max_abs(&f0).max(1.0);
    for (a, b) in flat(&f).iter().zip(&f0) {
        assert!((a - b).abs() < FUSED_REL * scale, "fused force {a} vs {b}");
    }
    if dropped {
        m.add_dropped_stretch_term(q, &mut b);
    }
    b
}

fn compare(h: &BlockBand, fd: &[Vec<f64>]) {
    let scale = fd.iter().map(|r| max_abs(r)).fold(0.0, f64::max);
    for (i, row) in fd.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert!((h.get(i, j) - v).abs() < FD_REL * scale, "({i}, {j}): {} vs {v}", h.get(i, j));
        }
    }
}

/// In tension (`e > 0` everywhere) the stretch Hessian is exact: against finite differences.
#[test]
fn stretch_hessian_is_exact_in_tension() {
    let basis = Basis::bspline(8, 3).unwrap();
    let m = Material::new(&basis, &shape(8, 1.0, 0.05), params(100.0, 0.0)).unwrap();
    let q = shape(8, 1.1, 0.06);
    assert!(m.pts.iter().all(|pt| combine(pt.first, &pt.d1, 4, &q).iter().map(|v| v * v).sum::<f64>().sqrt() > pt.l0));
    compare(&band_hessian(&m, &q, false), &fd_hessian(&m, &q));
}

/// In compression the projected Hessian plus the documented dropped term is the exact
/// Hessian, and the projected one is positive semi-definite (its quadratic form on
/// arbitrary vectors is ≥ 0) where the exact one is not.
#[test]
fn stretch_hessian_projection_drops_exactly_the_compressive_term() {
    let basis = Basis::bspline(8, 3).unwrap();
    let m = Material::new(&basis, &shape(8, 1.0, 0.05), params(100.0, 0.0)).unwrap();
    let q = shape(8, 0.9, 0.05);
    compare(&band_hessian(&m, &q, true), &fd_hessian(&m, &q));
    let (hp, hf) = (band_hessian(&m, &q, false), band_hessian(&m, &q, true));
    let n3 = 3 * q.len();
    let mut min_full = f64::INFINITY;
    let quad = |h: &BlockBand, v: &[f64]| -> f64 {
        (0..n3).map(|i| (0..n3).map(|j| v[i] * h.get(i, j) * v[j]).sum::<f64>()).sum()
    };
    for t in 0..200 {
        let v: Vec<f64> = (0..n3).map(|k| ((k * 7 + t * 13) as f64 * 0.37).sin()).collect();
        assert!(quad(&hp, &v) >= -1e-12 * quad(&hp, &v).abs().max(1.0));
    }
    // Transverse bumps (y or z), where the compressed thread buckles.
    for axis in 1..3 {
        let v: Vec<f64> = (0..n3)
            .map(|k| if k % 3 == axis { (std::f64::consts::PI * (k / 3) as f64 / 7.0).sin() } else { 0.0 })
            .collect();
        assert!(quad(&hp, &v) >= 0.0);
        min_full = min_full.min(quad(&hf, &v));
    }
    assert!(min_full < 0.0, "the exact compressive Hessian should be indefinite on some vector");
}

/// At the rest shape (`κ = κ₀`) the Gauss–Newton bending Hessian is exact.
#[test]
fn bending_hessian_is_exact_at_the_rest_curvature() {
    let basis = Basis::bspline(8, 3).unwrap();
    let q0 = shape(8, 1.0, 0.2);
    let m = Material::new(&basis, &q0, params(0.0, 0.5)).unwrap();
    compare(&band_hessian(&m, &q0, false), &fd_hessian(&m, &q0));
    // Rigidly translated: still κ = κ₀.
    let q: Vec<[f64; 3]> = q0.iter().map(|p| [p[0] + 0.3, p[1] - 0.1, p[2]]).collect();
    compare(&band_hessian(&m, &q, false), &fd_hessian(&m, &q));
}

/// The mass is `ρA` times the rest length, whatever the control-point spacing.
#[test]
fn mass_is_density_times_rest_length() {
    let basis = Basis::bspline(10, 3).unwrap();
    // Uneven spacing of points on a straight segment of length 2.
    let q: Vec<[f64; 3]> = (0..10).map(|i| [2.0 * (i as f64 / 9.0).powf(1.5), 0.0, 0.0]).collect();
    let m = Material::new(&basis, &q, params(1.0, 0.0)).unwrap();
    assert!((m.rest_length() - 2.0).abs() < 1e-12);
    let (mb, int) = m.mass(10);
    let total: f64 = (0..10).map(|i| (0..10).map(|j| mb.get(i, j)).sum::<f64>()).sum();
    assert!((total - 0.1 * 2.0).abs() < 1e-12);
    assert!((int.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    let degenerate = vec![[0.0; 3]; 10];
    assert!(Material::new(&basis, &degenerate, params(1.0, 0.0)).is_err());
}

/// The rank-vector kernel against a dense reference of the same projected Hessian at a
/// general state: the kernel's `Σ_k z_k z_kᵀ` and this loop's `Uᵀ G U` sum the same products
/// in a different order; a few ulps of the largest entry, 1e-12 leaves a margin of ~100.
const KERNEL_REL: f64 = 1e-12;

/// Away from the rest curvature the Hessian is the projected stretch `a x̂x̂ᵀ + b I` plus the
/// Gauss–Newton bending `EI w Jᵀ J` (the dropped `Σ (κ − κ₀)·∂²κ` is not zero there, so finite
/// differences do not apply): against `Σ_points Uᵀ G U` assembled densely, entry by entry, from
/// the Jacobians of [`curvature`] (checked against finite differences by the force test), bent
/// in tension and in compression, and straight (`κ = 0`) along x and along −z: checks the
/// kernel's rank vectors, its row-pair `Z Zᵀ` and the identity part, lower triangle and the
/// implied upper one.
#[test]
fn hessian_is_projected_stretch_plus_gauss_newton_bending_anywhere() {
    let basis = Basis::bspline(9, 3).unwrap();
    let (ea, ei) = (100.0, 0.5);
    let m = Material::new(&basis, &shape(9, 1.0, 0.1), params(ea, ei)).unwrap();
    let line = |d: [f64; 3]| -> Vec<[f64; 3]> { (0..9).map(|i| d.map(|c| c * i as f64 / 8.0)).collect::<Vec<_>>() };
    let cases = [shape(9, 1.03, 0.16), shape(9, 0.95, 0.3), line([1.02, 0.0, 0.0]), line([0.0, 0.0, -1.02])];
    for q in &cases {
        let n3 = 3 * q.len();
        let mut dense = vec![vec![0.0; n3]; n3];
        for pt in &m.pts {
            let x = combine(pt.first, &pt.d1, 4, q);
            let y = combine(pt.first, &pt.d2, 4, q);
            let len = dot(x, x).sqrt();
            let strain = len / pt.l0 - 1.0;
            let c = ea * pt.w / pt.l0;
            let (a, b) = (c / len.max(pt.l0), c * strain.max(0.0) / len);
            let (_, jx, jy) = curvature(x, y);
            let cb = ei * pt.w;
            // G = [[Gxx, Gxy], [Gxyᵀ, Gyy]].
            let (mut gxx, mut gxy, mut gyy) = ([[0.0; 3]; 3], [[0.0; 3]; 3], [[0.0; 3]; 3]);
            for u in 0..3 {
                for v in 0..3 {
                    let id = if u == v { 1.0 } else { 0.0 };
                    gxx[u][v] = a * x[u] * x[v] / (len * len) + b * id;
                    for r in 0..3 {
                        gxx[u][v] += cb * jx[r][u] * jx[r][v];
                        gxy[u][v] += cb * jx[r][u] * jy[r][v];
                        gyy[u][v] += cb * jy[r][u] * jy[r][v];
                    }
                }
            }
            for i in 0..4 {
                for j in 0..4 {
                    let (d1i, d2i, d1j, d2j) = (pt.d1[i], pt.d2[i], pt.d1[j], pt.d2[j]);
                    for u in 0..3 {
                        for v in 0..3 {
                            dense[3 * (pt.first + i) + u][3 * (pt.first + j) + v] += d1i * d1j * gxx[u][v]
                                + d1i * d2j * gxy[u][v]
                                + d2i * d1j * gxy[v][u]
                                + d2i * d2j * gyy[u][v];
                        }
                    }
                }
            }
        }
        let hb = band_hessian(&m, q, false);
        let scale = dense.iter().map(|r| max_abs(r)).fold(0.0, f64::max);
        for (i, row) in dense.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!((hb.get(i, j) - v).abs() < KERNEL_REL * scale, "({i}, {j}): {} vs {v}", hb.get(i, j));
            }
        }
    }
}
