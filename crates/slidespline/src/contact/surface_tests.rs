//! Surfaces in contact ([`super::surface`]): the gap of a surface point and its derivatives in
//! `q`, `u`, `v` against central differences for every shape; the closest point of a piece
//! against dense sampling; the detected contacts against the gap function; a patch resting on
//! a plane with both integrators.

use super::shapes::{norm, Shape};
use super::surface::{closest_in_piece, surface_gap};
use super::*;
use crate::basis::Basis;
use crate::body::{MassSpec, Surface, SurfaceParams};
use crate::force::material::surface::SurfaceMaterialParams;
use crate::world::World;

/// Central-difference step: truncation `O(δ²)·|∂³gap|` ≈ 1e-12 on patches and shapes of size
/// ~1, round-off `1e-16/δ` ≈ 1e-10.
const FD_STEP: f64 = 1e-6;
/// Agreement of the analytic derivatives with the central differences (the two errors above,
/// times the few control points of size ~1 that enter a point).
const FD_TOL: f64 = 1e-7;

fn shapes() -> Vec<Shape> {
    let s = 0.5f64.sqrt();
    vec![
        Shape::plane([0.1, -0.2, 0.3], [0.2, 0.3, 1.0]).unwrap(),
        Shape::sphere([0.1, 0.2, -0.1], 0.7).unwrap(),
        Shape::cylinder([0.0, 0.1, 0.0], [0.3, 1.0, 0.2], 0.5, 1.2).unwrap(),
        Shape::capsule([-0.5, 0.0, 0.1], [0.6, 0.3, -0.2], 0.3).unwrap(),
        Shape::cuboid([0.1, 0.0, -0.1], [0.4, 0.6, 0.3], Some([[s, -s, 0.0], [s, s, 0.0], [0.0, 0.0, 1.0]])).unwrap(),
        Shape::torus([0.0, 0.0, 0.1], [0.1, 0.2, 1.0], 0.8, 0.25).unwrap(),
    ]
}

/// A curved bicubic × biquadratic patch over `[-1, 1]²` at height `z0` (5 × 4 control points).
fn patch(z0: f64) -> Surface {
    let (nu, nv) = (5, 4);
    let q: Vec<[f64; 3]> = (0..nu * nv)
        .map(|k| {
            let (i, j) = ((k / nv) as f64, (k % nv) as f64);
            let (x, y) = (-1.0 + 2.0 * i / 4.0, -1.0 + 2.0 * j / 3.0);
            [x, y, z0 + 0.05 * (1.3 * x + 0.7 * y).sin() + 0.05 * x * y]
        })
        .collect();
    let params = SurfaceParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 0.0 };
    Surface::new(Basis::bspline(nu, 3).unwrap(), Basis::bspline(nv, 2).unwrap(), q, params, None).unwrap()
}

/// `φ` of one point away from every crease of `φ` (box edges, cylinder rims, medial axes):
/// the one-sided differences of `φ` along each axis agree.
fn smooth_at(shape: &Shape, p: [f64; 3]) -> bool {
    let phi = shape.distance(p).0;
    (0..3).all(|a| {
        let (mut xp, mut xm) = (p, p);
        xp[a] += 1e-4;
        xm[a] -= 1e-4;
        ((shape.distance(xp).0 - phi) / 1e-4 - (phi - shape.distance(xm).0) / 1e-4).abs() < 1e-3
    })
}

#[test]
fn surface_gap_derivatives_in_q_u_v_match_finite_differences_for_every_shape() {
    let half = 0.01;
    let body = crate::term::BodyId::new(0);
    for shape in shapes() {
        let mut checked = 0;
        for z0 in [-0.4, 0.0, 0.3, 0.9] {
            let mut sf = patch(z0);
            for iu in 0..7 {
                for iv in 0..7 {
                    // Interior points of the cells, off the knots (derivatives in u, v are
                    // one-sided at a knot of the quadratic direction).
                    let (u, v) = ((iu as f64 + 0.37) / 7.0, (iv as f64 + 0.61) / 7.0);
                    let g = surface_gap(&sf, body, &shape, half, u, v);
                    if !smooth_at(&shape, g.point) {
                        continue;
                    }
                    let gap = |sf: &Surface, u: f64, v: f64| shape.distance(sf.eval(u, v, 0, 0)).0 - half;
                    assert!((g.gap - gap(&sf, u, v)).abs() < 1e-15, "{}: gap", shape.name());
                    // ∂gap/∂u, ∂gap/∂v.
                    let du = (gap(&sf, u + FD_STEP, v) - gap(&sf, u - FD_STEP, v)) / (2.0 * FD_STEP);
                    let dv = (gap(&sf, u, v + FD_STEP) - gap(&sf, u, v - FD_STEP)) / (2.0 * FD_STEP);
                    assert!(
                        (g.d_uv[0] - du).abs() < FD_TOL && (g.d_uv[1] - dv).abs() < FD_TOL,
                        "{}: ∂gap/∂(u, v) {:?} vs FD [{du}, {dv}] at ({u}, {v})",
                        shape.name(),
                        g.d_uv
                    );
                    // ∂gap/∂q_k = w_k ∇φ for the point's control points, 0 for the others.
                    for k in 0..sf.len() {
                        let w = (0..g.data.len).find(|&l| g.data.idx[l] == k).map_or(0.0, |l| g.data.w[l]);
                        for c in 0..3 {
                            let x0 = sf.q[k][c];
                            sf.q[k][c] = x0 + FD_STEP;
                            let gp = gap(&sf, u, v);
                            sf.q[k][c] = x0 - FD_STEP;
                            let gm = gap(&sf, u, v);
                            sf.q[k][c] = x0;
                            let fd = (gp - gm) / (2.0 * FD_STEP);
                            assert!(
                                (w * g.normal[c] - fd).abs() < FD_TOL,
                                "{}: ∂gap/∂q[{k}][{c}] = {} vs FD {fd}",
                                shape.name(),
                                w * g.normal[c]
                            );
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{}: only {checked} smooth points checked", shape.name());
    }
}

#[test]
fn closest_point_of_a_surface_piece_matches_dense_sampling() {
    for shape in shapes() {
        let mut checked = 0;
        for z0 in [-0.3, -0.1, 0.2, 0.5, 0.8, 1.2, 1.6] {
            let sf = patch(z0);
            let (bu, bv) = (sf.bases().0.breaks().to_vec(), sf.bases().1.breaks().to_vec());
            // The engine's default pieces: 2 × 2 per cell (a whole cell of this wavy test patch
            // can hold two local minima of φ∘P; see the module docs of `surface`).
            for (cu, cv, a, b) in (0..16).map(|k| (k / 8, (k / 4) % 2, (k / 2) % 2, k % 2)) {
                let hw = [0.5 * (bu[cu + 1] - bu[cu]), 0.5 * (bv[cv + 1] - bv[cv])];
                let lo = [bu[cu] + a as f64 * hw[0], bv[cv] + b as f64 * hw[1]];
                let hi = [lo[0] + hw[0], lo[1] + hw[1]];
                let x = closest_in_piece(&sf, &shape, [cu, cv], lo, hi, None, 0.0);
                let phi = |u: f64, v: f64| shape.distance(sf.eval(u, v, 0, 0)).0;
                let n = 100;
                let mut dense = f64::INFINITY;
                let mut arg = [0.0; 2];
                for a in 0..=n {
                    for b in 0..=n {
                        let (u, v) = (
                            lo[0] + (hi[0] - lo[0]) * a as f64 / n as f64,
                            lo[1] + (hi[1] - lo[1]) * b as f64 / n as f64,
                        );
                        if phi(u, v) < dense {
                            dense = phi(u, v);
                            arg = [u, v];
                        }
                    }
                }
                // Deep inside a shape `φ` has creases (the medial axis; inside a cylinder or a
                // box the max of two distances), where the minimum of `φ∘P` is a kink that
                // Newton steps do not reach: contact never goes there (penetrations are ≤ 1 %
                // of the thickness), so only pieces whose minimum is within 0.01 of the shape's
                // surface (or outside) are compared.
                if dense < -0.01 {
                    continue;
                }
                checked += 1;
                // Newton from the best of 3 × 3 samples finds a local minimum: on these
                // pieces (curvature of the patch below the shapes') the global one.
                assert!(
                    phi(x[0], x[1]) <= dense + 1e-9,
                    "{} z0 {z0} cell ({cu}, {cv}) piece ({a}, {b}): φ(x*) = {} > dense min {dense} at {:?}, x* {x:?}, piece {lo:?}..{hi:?}",
                    shape.name(),
                    phi(x[0], x[1]),
                    arg
                );
                // At an interior closest point the slopes vanish (no parameter columns).
                let interior = (0..2).all(|k| x[k] > lo[k] + 1e-6 && x[k] < hi[k] - 1e-6);
                if interior && smooth_at(&shape, sf.eval(x[0], x[1], 0, 0)) {
                    let g = surface_gap(&sf, crate::term::BodyId::new(0), &shape, 0.0, x[0], x[1]);
                    assert!(norm([g.d_uv[0], g.d_uv[1], 0.0]) < 1e-6, "{}: slopes {:?} at {x:?}", shape.name(), g.d_uv);
                }
            }
        }
        assert!(checked >= 20, "{}: only {checked} pieces compared", shape.name());
    }
}

const CLOTH_T: f64 = 0.002;
/// A soft cloth (N/m): the explicit step at 1 ms is stable below ~50 N/m for these 4 cm cells
/// (the guard's estimate: 5.7e-4 s at 200 N/m).
const CLOTH_Y: f64 = 20.0;

fn cloth(w: &mut World, n: usize, size: f64, z: f64) -> crate::term::BodyId {
    let q: Vec<[f64; 3]> = (0..n * n)
        .map(|k| {
            let (i, j) = ((k / n) as f64, (k % n) as f64);
            [size * (i / (n - 1) as f64 - 0.5), size * (j / (n - 1) as f64 - 0.5), z]
        })
        .collect();
    let params = SurfaceParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 2.0 };
    let mat = SurfaceMaterialParams {
        density: 0.2,
        stretch_stiffness: CLOTH_Y,
        poisson: 0.3,
        bend_stiffness: 1e-5,
        thickness: CLOTH_T,
    };
    w.add_material_surface(
        Basis::bspline(n, 3).unwrap(),
        Basis::bspline(n, 3).unwrap(),
        q,
        params,
        None,
        MassSpec::Density(0.2),
        mat,
    )
    .unwrap()
}

#[test]
fn detected_surface_contacts_carry_the_gap_function() {
    // A 5 × 5 patch domed over a sphere, touching it at the top, the rest within the margin.
    let mut bodies = crate::body::BodySet::default();
    let mut w = World::new(1e-3, [0.0; 3]).unwrap();
    let id = cloth(&mut w, 5, 0.2, 0.05);
    let mut q = w.surface(id).unwrap().control_points().to_vec();
    for p in q.iter_mut() {
        p[2] = 0.05 + 0.5 * CLOTH_T - 0.3 * (p[0] * p[0] + p[1] * p[1]);
    }
    let mut sf = patch(0.0);
    // The cloth's bases and material, the domed control points.
    let c = w.surface(id).unwrap();
    let mat = *c.material().unwrap();
    sf = Surface::with_material(
        c.bases().0.clone(),
        c.bases().1.clone(),
        q,
        sf.params(),
        None,
        MassSpec::Density(mat.density),
        mat,
    )
    .unwrap();
    let bi = bodies.push(crate::body::Body::Surface(Box::new(sf)));
    let sphere = Shape::sphere([0.0, 0.0, -0.05], 0.1).unwrap();
    let mut set = ContactSet::default();
    let ob = set.add(Obstacle::new(sphere.clone(), 0.0).unwrap());
    // A large time step: every piece within the margin 2 h |q̇| + t/2 (q̇ = 0: the margin is t/2).
    assert!(set.detect(&bodies, 1e-3));
    let crate::body::Body::Surface(sf) = &bodies[bi] else { unreachable!() };
    let cands = set.candidates(Some(ob));
    assert!(!cands.is_empty());
    let mut pieces = std::collections::HashSet::new();
    for c in &cands {
        let [u, v] = c.uv.expect("a surface contact has (u, v)");
        assert_eq!(c.s, u);
        assert!(pieces.insert(c.piece), "piece {} twice", c.piece);
        let g = surface_gap(sf, bi, &sphere, 0.5 * CLOTH_T, u, v);
        // The row is the gap function's: gap, normal = ∇φ, and weights with Σ w q = P(u, v).
        assert!((c.gap - g.gap).abs() < 1e-15, "gap {} vs {}", c.gap, g.gap);
        assert!(norm([c.normal[0] - g.normal[0], c.normal[1] - g.normal[1], c.normal[2] - g.normal[2]]) < 1e-15);
        let mut p = [0.0; 3];
        for k in 0..c.data.len {
            p = super::shapes::axpy(c.data.w[k], sf.control_points()[c.data.idx[k]], p);
        }
        assert!(norm(super::shapes::sub(p, g.point)) < 1e-15, "Σ w q = {p:?} vs P = {:?}", g.point);
        assert!(c.gap < 0.5 * CLOTH_T, "a candidate lies within the margin: gap {}", c.gap);
    }
    // The deepest candidate is the deepest point of the patch to within the centre preference
    // δ ≤ PREFER_REL_T t (dense samples, 1e-9 m: the sampling's own resolution at the smooth
    // minimum, (1/200)² × curvature).
    let top = cands.iter().map(|c| c.gap).fold(f64::INFINITY, f64::min);
    let mut dense = f64::INFINITY;
    for a in 0..=200 {
        for b in 0..=200 {
            let p = sf.eval(a as f64 / 200.0, b as f64 / 200.0, 0, 0);
            dense = dense.min(sphere.distance(p).0 - 0.5 * CLOTH_T);
        }
    }
    let delta = super::surface::PREFER_REL_T * CLOTH_T;
    assert!(top <= dense + delta && top > dense - 1e-9, "deepest candidate gap {top} vs dense {dense}");
}

#[test]
fn patch_comes_to_rest_on_a_plane_with_both_integrators() {
    for implicit in [false, true] {
        let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
        if implicit {
            w.settings_mut().integrator = crate::integrator::Integrator::Implicit;
        }
        let id = cloth(&mut w, 6, 0.2, 0.02);
        w.contacts_mut().add(Obstacle::new(Shape::plane([0.0; 3], [0.0, 0.0, 1.0]).unwrap(), 0.0).unwrap());
        w.step(1500).unwrap();
        let sf = w.surface(id).unwrap();
        let mut lowest = f64::INFINITY;
        for a in 0..=60 {
            for b in 0..=60 {
                lowest = lowest.min(sf.eval(a as f64 / 60.0, b as f64 / 60.0, 0, 0)[2]);
            }
        }
        let half = 0.5 * CLOTH_T;
        assert!(lowest - half > -0.01 * CLOTH_T, "implicit {implicit}: penetration {} of t", (half - lowest) / CLOTH_T);
        let weight = 0.2 * 0.2 * 0.2 * 9.81; // density × area × g
        let total: f64 = w.contacts().contacts(None).iter().map(|k| k.normal_force).sum();
        assert!((total - weight).abs() < 5e-3 * weight, "implicit {implicit}: forces {total} vs weight {weight}");
    }
}
