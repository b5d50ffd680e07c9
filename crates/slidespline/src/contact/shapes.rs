//! Obstacle shapes and their signed distance `φ(x)` with its gradient `∇φ(x)` (the outward
//! unit normal where `φ` is differentiable). A curve of radius `r` touches an obstacle where
//! `gap = φ(P(s)) − r = 0` (DESIGN §5). Every shape is checked against finite differences
//! of `φ` in `contact/tests.rs`.
//!
//! | shape | `φ(x)` |
//! |---|---|
//! | plane `(p, n)` | `n·(x − p)` (a half-space: everything below the plane is inside) |
//! | sphere `(c, R)` | `|x − c| − R` |
//! | capsule `(a, b, R)` | `|x − proj_[a,b](x)| − R` |
//! | cylinder `(c, a, R, L)` | `d = (|x_⊥| − R, |x_∥| − L/2)`: `min(max(d₀, d₁), 0) + |max(d, 0)|` (flat caps) |
//! | box `(c, h, R)` | `q = |Rᵀ(x − c)| − h`: `|max(q, 0)| + min(max_k q_k, 0)` |
//! | torus `(c, a, R, r)` | `|(|x_⊥| − R, x_∥)| − r` |
//!
//! The distance is exact (Euclidean) outside every shape, and inside all but the box corner
//! regions and the cylinder edge, where it is the usual bound (Quilez's formulas); the
//! gradient is the exact gradient of the function used.

use crate::error::{self, Error, Result};

/// One obstacle shape, world frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A half-space below the plane through `point` with outward `normal` (unit).
    Plane {
        /// A point of the plane.
        point: [f64; 3],
        /// Outward unit normal.
        normal: [f64; 3],
    },
    /// A ball.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A finite cylinder with flat caps, centred at `center`, along the unit `axis`.
    Cylinder {
        /// Centre.
        center: [f64; 3],
        /// Unit axis.
        axis: [f64; 3],
        /// Radius.
        radius: f64,
        /// Length along the axis.
        length: f64,
    },
    /// The points within `radius` of the segment `[a, b]`.
    Capsule {
        /// One end.
        a: [f64; 3],
        /// The other end.
        b: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A box: `rotation` (orthonormal, columns = the box's axes in the world) times
    /// `[-h, h]³` plus `center`.
    Box {
        /// Centre.
        center: [f64; 3],
        /// Half extents along the box's axes.
        half: [f64; 3],
        /// Row-major rotation, columns the box's axes.
        rotation: [[f64; 3]; 3],
    },
    /// A torus around the unit `axis` through `center`.
    Torus {
        /// Centre.
        center: [f64; 3],
        /// Unit axis.
        axis: [f64; 3],
        /// Radius of the centre circle.
        radius: f64,
        /// Radius of the tube.
        tube: f64,
    },
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn axpy(a: f64, x: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    [a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2]]
}
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// A unit vector perpendicular to unit `n`.
pub(crate) fn perpendicular(n: [f64; 3]) -> [f64; 3] {
    let k = if n[0].abs() < 0.6 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let t = axpy(-dot(k, n), n, k);
    let l = norm(t);
    [t[0] / l, t[1] / l, t[2] / l]
}

/// `n × t`.
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `v/|v|`, or `fallback` when `|v|` is zero.
fn unit_or(v: [f64; 3], fallback: [f64; 3]) -> [f64; 3] {
    let l = norm(v);
    if l > 0.0 {
        [v[0] / l, v[1] / l, v[2] / l]
    } else {
        fallback
    }
}

fn unit_arg(arg: &str, v: [f64; 3]) -> Result<[f64; 3]> {
    let v = error::finite3(arg, v)?;
    let l = norm(v);
    if l <= 0.0 {
        return Err(Error::arg(arg, "must not be the zero vector"));
    }
    Ok([v[0] / l, v[1] / l, v[2] / l])
}

/// Tolerance on `RᵀR = I` and `det R = 1` for a box's rotation (round-off of a matrix typed
/// with 8 digits).
const ROTATION_TOL: f64 = 1e-6;

impl Shape {
    /// A plane; `normal` is normalised.
    pub fn plane(point: [f64; 3], normal: [f64; 3]) -> Result<Self> {
        Ok(Shape::Plane { point: error::finite3("point", point)?, normal: unit_arg("normal", normal)? })
    }
    /// A sphere.
    pub fn sphere(center: [f64; 3], radius: f64) -> Result<Self> {
        Ok(Shape::Sphere { center: error::finite3("center", center)?, radius: error::positive("radius", radius)? })
    }
    /// A cylinder; `axis` is normalised.
    pub fn cylinder(center: [f64; 3], axis: [f64; 3], radius: f64, length: f64) -> Result<Self> {
        Ok(Shape::Cylinder {
            center: error::finite3("center", center)?,
            axis: unit_arg("axis", axis)?,
            radius: error::positive("radius", radius)?,
            length: error::positive("length", length)?,
        })
    }
    /// A capsule (`a = b` is a sphere).
    pub fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Result<Self> {
        Ok(Shape::Capsule {
            a: error::finite3("a", a)?,
            b: error::finite3("b", b)?,
            radius: error::positive("radius", radius)?,
        })
    }
    /// A box; `rotation` (row-major, columns the box's axes) must be a rotation.
    pub fn cuboid(center: [f64; 3], half: [f64; 3], rotation: Option<[[f64; 3]; 3]>) -> Result<Self> {
        let center = error::finite3("center", center)?;
        for (k, h) in half.iter().enumerate() {
            error::positive(&format!("half_extents[{k}]"), *h)?;
        }
        let r = rotation.unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        for row in &r {
            error::finite3("rotation", *row)?;
        }
        let col = |j: usize| [r[0][j], r[1][j], r[2][j]];
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                if (dot(col(i), col(j)) - want).abs() > ROTATION_TOL {
                    return Err(Error::arg("rotation", "must be an orthonormal 3×3 matrix (RᵀR = I)"));
                }
            }
        }
        if (dot(cross(col(0), col(1)), col(2)) - 1.0).abs() > ROTATION_TOL {
            return Err(Error::arg("rotation", "must be a rotation (det = +1), not a reflection"));
        }
        Ok(Shape::Box { center, half, rotation: r })
    }
    /// A torus; `axis` is normalised.
    pub fn torus(center: [f64; 3], axis: [f64; 3], radius: f64, tube: f64) -> Result<Self> {
        let radius = error::positive("radius", radius)?;
        let tube = error::positive("tube_radius", tube)?;
        if tube >= radius {
            return Err(Error::arg("tube_radius", format!("must be < radius ({radius}), got {tube}")));
        }
        Ok(Shape::Torus { center: error::finite3("center", center)?, axis: unit_arg("axis", axis)?, radius, tube })
    }

    /// The class name used in Python.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Plane { .. } => "Plane",
            Shape::Sphere { .. } => "Sphere",
            Shape::Cylinder { .. } => "Cylinder",
            Shape::Capsule { .. } => "Capsule",
            Shape::Box { .. } => "Box",
            Shape::Torus { .. } => "Torus",
        }
    }

    /// The signed distance `φ(x)` and its gradient `∇φ(x)` (module docs).
    pub fn distance(&self, x: [f64; 3]) -> (f64, [f64; 3]) {
        match *self {
            Shape::Plane { point, normal } => (dot(normal, sub(x, point)), normal),
            Shape::Sphere { center, radius } => {
                let d = sub(x, center);
                (norm(d) - radius, unit_or(d, [0.0, 0.0, 1.0]))
            }
            Shape::Capsule { a, b, radius } => {
                let ab = sub(b, a);
                let l2 = dot(ab, ab);
                let t = if l2 > 0.0 { (dot(sub(x, a), ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
                let d = sub(x, axpy(t, ab, a));
                let fallback = if l2 > 0.0 { perpendicular(unit_or(ab, [0.0, 0.0, 1.0])) } else { [0.0, 0.0, 1.0] };
                (norm(d) - radius, unit_or(d, fallback))
            }
            Shape::Cylinder { center, axis, radius, length } => {
                let y = sub(x, center);
                let h = dot(y, axis);
                let rho = axpy(-h, axis, y);
                let er = unit_or(rho, perpendicular(axis));
                let ea = if h >= 0.0 { axis } else { [-axis[0], -axis[1], -axis[2]] };
                let d0 = norm(rho) - radius;
                let d1 = h.abs() - 0.5 * length;
                if d0 > 0.0 && d1 > 0.0 {
                    let l = (d0 * d0 + d1 * d1).sqrt();
                    (l, [(d0 * er[0] + d1 * ea[0]) / l, (d0 * er[1] + d1 * ea[1]) / l, (d0 * er[2] + d1 * ea[2]) / l])
                } else if d0 >= d1 {
                    (d0, er)
                } else {
                    (d1, ea)
                }
            }
            Shape::Box { center, half, rotation: r } => {
                let y = sub(x, center);
                // Local coordinates: Rᵀ y.
                let l = [
                    r[0][0] * y[0] + r[1][0] * y[1] + r[2][0] * y[2],
                    r[0][1] * y[0] + r[1][1] * y[1] + r[2][1] * y[2],
                    r[0][2] * y[0] + r[1][2] * y[1] + r[2][2] * y[2],
                ];
                let sg = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
                let q = [l[0].abs() - half[0], l[1].abs() - half[1], l[2].abs() - half[2]];
                let qp = [q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)];
                let out = norm(qp);
                let gl = if out > 0.0 {
                    [sg(l[0]) * qp[0] / out, sg(l[1]) * qp[1] / out, sg(l[2]) * qp[2] / out]
                } else {
                    let k = if q[0] >= q[1] && q[0] >= q[2] {
                        0
                    } else if q[1] >= q[2] {
                        1
                    } else {
                        2
                    };
                    let mut g = [0.0; 3];
                    g[k] = sg(l[k]);
                    g
                };
                let phi = out + q[0].max(q[1]).max(q[2]).min(0.0);
                // World gradient: R · g_local.
                let g = [
                    r[0][0] * gl[0] + r[0][1] * gl[1] + r[0][2] * gl[2],
                    r[1][0] * gl[0] + r[1][1] * gl[1] + r[1][2] * gl[2],
                    r[2][0] * gl[0] + r[2][1] * gl[1] + r[2][2] * gl[2],
                ];
                (phi, g)
            }
            Shape::Torus { center, axis, radius, tube } => {
                let y = sub(x, center);
                let h = dot(y, axis);
                let rho = axpy(-h, axis, y);
                let er = unit_or(rho, perpendicular(axis));
                let d0 = norm(rho) - radius;
                let q = (d0 * d0 + h * h).sqrt();
                let g = if q > 0.0 {
                    [(d0 * er[0] + h * axis[0]) / q, (d0 * er[1] + h * axis[1]) / q, (d0 * er[2] + h * axis[2]) / q]
                } else {
                    er
                };
                (q - tube, g)
            }
        }
    }
}
