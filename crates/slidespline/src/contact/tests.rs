//! Every shape's `φ` and `∇φ` against central differences of `φ`, in every region of the
//! shape (outside, inside, near edges); the closest point of a piece against dense sampling;
//! a rope resting on a plane with both integrators.

use super::shapes::{dot, norm, Shape};
use super::*;
use crate::basis::Basis;
use crate::body::{CurveParams, MassSpec};
use crate::force::material::MaterialParams;
use crate::world::World;

/// Central-difference step (m): truncation `O(d²) ≈ 1e-12` on shapes of size ~1, round-off
/// `1e-16/d ≈ 1e-10`.
const FD_STEP: f64 = 1e-6;
/// Agreement of `∇φ` with the central differences: truncation plus round-off above.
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

/// A deterministic cloud of points in `[-1.5, 1.5]³` (a linear congruential generator).
fn cloud(n: usize) -> Vec<[f64; 3]> {
    let mut x: u64 = 12345;
    let mut next = || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 3.0 - 1.5
    };
    (0..n).map(|_| [next(), next(), next()]).collect()
}

#[test]
fn gradients_match_finite_differences_of_the_distance() {
    for shape in shapes() {
        let mut checked = [0usize; 2];
        for p in cloud(4000) {
            let (phi, g) = shape.distance(p);
            let mut fd = [0.0; 3];
            for a in 0..3 {
                let (mut xp, mut xm) = (p, p);
                xp[a] += FD_STEP;
                xm[a] -= FD_STEP;
                fd[a] = (shape.distance(xp).0 - shape.distance(xm).0) / (2.0 * FD_STEP);
            }
            // Skip the points within 1e-4 of a crease of φ (box edges, cylinder rims, the
            // medial axis inside), where φ is not differentiable: there the one-sided
            // differences disagree with each other.
            let mut smooth = true;
            for a in 0..3 {
                let mut xp = p;
                xp[a] += 1e-4;
                let mut xm = p;
                xm[a] -= 1e-4;
                let dp = (shape.distance(xp).0 - phi) / 1e-4;
                let dm = (phi - shape.distance(xm).0) / 1e-4;
                smooth &= (dp - dm).abs() < 1e-3;
            }
            if !smooth {
                continue;
            }
            let err = norm([g[0] - fd[0], g[1] - fd[1], g[2] - fd[2]]);
            assert!(err < FD_TOL, "{}: ∇φ {g:?} vs FD {fd:?} at {p:?} (φ = {phi})", shape.name());
            assert!((norm(g) - 1.0).abs() < 1e-12, "{}: |∇φ| = {} at {p:?}", shape.name(), norm(g));
            checked[usize::from(phi > 0.0)] += 1;
        }
        assert!(checked[0] > 50 && checked[1] > 50, "{}: inside/outside points checked {checked:?}", shape.name());
    }
}

#[test]
fn distances_are_exact_where_known() {
    // Closed forms at chosen points.
    let plane = Shape::plane([0.0, 0.0, 1.0], [0.0, 0.0, 2.0]).unwrap();
    assert_eq!(plane.distance([3.0, 4.0, 1.5]).0, 0.5);
    let sphere = Shape::sphere([1.0, 0.0, 0.0], 0.5).unwrap();
    assert!((sphere.distance([1.0, 2.0, 0.0]).0 - 1.5).abs() < 1e-15);
    let cyl = Shape::cylinder([0.0; 3], [0.0, 1.0, 0.0], 0.05, 0.2).unwrap();
    assert!((cyl.distance([0.0, 0.0, 0.3]).0 - 0.25).abs() < 1e-15);
    assert!((cyl.distance([0.0, 0.4, 0.0]).0 - 0.3).abs() < 1e-15);
    assert!((cyl.distance([0.0, 0.13, 0.09]).0 - 0.05).abs() < 1e-15, "rim: √(0.03² + 0.04²)");
    let cap = Shape::capsule([0.0; 3], [1.0, 0.0, 0.0], 0.1).unwrap();
    assert!((cap.distance([0.5, 0.3, 0.0]).0 - 0.2).abs() < 1e-15);
    assert!((cap.distance([-0.3, 0.4, 0.0]).0 - 0.4).abs() < 1e-15);
    let bx = Shape::cuboid([0.0; 3], [1.0, 2.0, 3.0], None).unwrap();
    assert!((bx.distance([2.0, 3.0, 0.0]).0 - 2f64.sqrt()).abs() < 1e-15);
    assert!((bx.distance([0.5, 0.0, 0.0]).0 + 0.5).abs() < 1e-15);
    let tor = Shape::torus([0.0; 3], [0.0, 0.0, 1.0], 1.0, 0.2).unwrap();
    assert!((tor.distance([1.0, 0.0, 0.5]).0 - 0.3).abs() < 1e-15);
    assert!((tor.distance([0.0, 0.0, 0.0]).0 - 0.8).abs() < 1e-15);
}

#[test]
fn bad_shapes_are_refused_naming_the_argument() {
    let e = |r: crate::error::Result<Shape>| r.unwrap_err().to_string();
    assert!(e(Shape::plane([0.0; 3], [0.0; 3])).starts_with("normal"));
    assert!(e(Shape::sphere([0.0; 3], -1.0)).starts_with("radius"));
    assert!(e(Shape::cylinder([0.0; 3], [0.0, 0.0, 1.0], 1.0, 0.0)).starts_with("length"));
    assert!(e(Shape::capsule([f64::NAN, 0.0, 0.0], [0.0; 3], 1.0)).starts_with("a"));
    assert!(e(Shape::cuboid([0.0; 3], [1.0, 1.0, 1.0], Some([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])))
        .starts_with("rotation"));
    assert!(e(Shape::cuboid([0.0; 3], [1.0, 1.0, 1.0], Some([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])))
        .contains("reflection"));
    assert!(e(Shape::torus([0.0; 3], [0.0, 0.0, 1.0], 0.2, 0.3)).starts_with("tube_radius"));
    assert!(Obstacle::new(Shape::sphere([0.0; 3], 1.0).unwrap(), -0.1)
        .unwrap_err()
        .to_string()
        .starts_with("friction"));
}

fn rope(world: &mut World, n: usize, z: f64, radius: f64) -> crate::term::BodyId {
    let q: Vec<[f64; 3]> = (0..n).map(|i| [-0.5 + i as f64 / (n - 1) as f64, 0.0, z]).collect();
    let basis = Basis::bspline(n, 3).unwrap();
    let params = CurveParams { mass: 1.0, stretch: 0.0, bend: 0.0, damping: 2.0 };
    let mat = MaterialParams { density: 1.0, stretch_stiffness: 50.0, bend_stiffness: 1e-4, radius };
    world.add_material_curve(basis, q, params, None, MassSpec::Density(0.1), mat).unwrap()
}

#[test]
fn closest_point_of_a_piece_matches_dense_sampling() {
    let mut w = World::new(1e-3, [0.0; 3]).unwrap();
    let id = rope(&mut w, 8, 0.3, 0.0);
    // Bend it: a parabola.
    let c = w.curve_mut(id).unwrap();
    for p in c.q.iter_mut() {
        p[2] = 0.3 + 0.8 * p[0] * p[0];
    }
    let c = w.curve(id).unwrap();
    for shape in shapes() {
        for (a, b) in [(0.0, 0.2), (0.3, 0.45), (0.45, 0.7), (0.8, 1.0)] {
            let s = detect::closest_in_piece(c, &shape, a, b, None);
            let phi = |s: f64| shape.distance(c.eval(s, 0)).0;
            let dense = (0..=2000).map(|k| phi(a + (b - a) * k as f64 / 2000.0)).fold(f64::INFINITY, f64::min);
            assert!(phi(s) <= dense + 1e-9, "{} on [{a}, {b}]: φ(s*) = {} > dense min {dense}", shape.name(), phi(s));
            // Interior closest point: ∂gap/∂s = ∇φ·P' vanishes there (module docs).
            if s > a + 1e-6 && s < b - 1e-6 {
                let (_, g) = shape.distance(c.eval(s, 0));
                let slope = dot(g, c.eval(s, 1));
                assert!(slope.abs() < 1e-6, "{}: ∂gap/∂s = {slope} at interior s* = {s}", shape.name());
            }
        }
    }
}

#[test]
fn rope_comes_to_rest_on_a_plane_with_both_integrators() {
    for implicit in [false, true] {
        let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).unwrap();
        if implicit {
            w.settings_mut().integrator = crate::integrator::Integrator::Implicit;
        }
        let r = 0.01;
        let id = rope(&mut w, 12, 0.05, r);
        w.contacts_mut().add(Obstacle::new(Shape::plane([0.0; 3], [0.0, 0.0, 1.0]).unwrap(), 0.0).unwrap());
        w.step(1500).unwrap();
        let c = w.curve(id).unwrap();
        let lowest = (0..=400).map(|k| c.eval(k as f64 / 400.0, 0)[2]).fold(f64::INFINITY, f64::min);
        assert!(lowest - r > -0.01 * r, "implicit {implicit}: penetration {} of r", (r - lowest) / r);
        let weight = 0.1 * 1.0 * 9.81; // density × rest length × g
        let total: f64 = w.contacts().contacts(None).iter().map(|k| k.normal_force).sum();
        assert!((total - weight).abs() < 5e-3 * weight, "implicit {implicit}: forces {total} vs weight {weight}");
    }
}
