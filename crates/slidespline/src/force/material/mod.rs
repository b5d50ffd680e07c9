//! A physical material for a curve (issue 14, DESIGN §5): a rod whose rest shape is its initial
//! shape `P₀`, with an axial stiffness `EA` (N), a bending stiffness `EI` (N·m²) and a linear
//! density `ρA` (kg/m) along the rest arc length. Control-point spacing then no longer matters.
//!
//! With `x = P'(s)`, `y = P''(s)`, `ℓ₀ = |P₀'(s)|` (rest speed) and `ds₀ = ℓ₀ ds` (rest arc length):
//!
//! ```text
//! stretch   E_s = ½ EA ∫ (|x|/ℓ₀ − 1)² ℓ₀ ds                       (strain e = |x|/ℓ₀ − 1)
//! bending   E_b = ½ EI ∫ |κ − κ₀|² ℓ₀ ds,   κ(x, y) = (y − (y·x̂) x̂)/|x|²   (exact curvature vector)
//! mass      M_ij = ρA ∫ b_i b_j ℓ₀ ds,       gravity  f_i = ρA g ∫ b_i ℓ₀ ds
//! ```
//!
//! `κ` is the exact curvature vector of the current curve (not a small-strain approximation):
//! `|κ| = |x × y|/|x|³`. Caveat: `κ − κ₀` compares vectors in the world frame, so for a curved
//! rest shape a rigid rotation costs bending energy; a rotation-invariant rest curvature needs
//! material frames (a Kirchhoff rod). For a straight rest shape (`κ₀ = 0`) the energy is exact
//! and invariant.
//!
//! Every integral is a Gauss–Legendre rule with `p + 1` points per span (exact for the mass,
//! a polynomial of degree `2p` times a constant `ℓ₀`; the energies are smooth and the same
//! rule is used for energy, force and Hessian, so they are consistent to round-off).
//!
//! **Hessian and its projection** (the implicit step needs `K = ∂²E/∂q²` symmetric positive
//! semi-definite):
//! * stretch: `∂²E_s/∂x² = (EA w/ℓ₀) [x̂x̂ᵀ/ℓ₀ + (e/|x|)(I − x̂x̂ᵀ)]`, indefinite under
//!   compression (`e < 0`); the transverse term is clamped to `max(e, 0)` (Baraff–Witkin 1998,
//!   Choi–Ko 2002): exact in tension, PSD always.
//! * bending: Gauss–Newton `EI w Jᵀ J`, `J = ∂κ/∂(x, y)`, dropping `EI w Σ (κ − κ₀)·∂²κ`
//!   (zero at the rest shape, indefinite elsewhere): exact where `κ = κ₀`, PSD always.
//!
//! `w` is the quadrature weight times `ℓ₀`. Unit tests check energy, force and Hessian
//! against finite differences (`tests` below).

use crate::basis::{gauss_legendre, Basis, MAX_SUPPORT};
use crate::error::{self, Error, Result};
use crate::math::band::Band;

/// Physical parameters of a material curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialParams {
    /// Linear density `ρA` (kg/m of rest arc length).
    pub density: f64,
    /// Axial stiffness `EA` (N).
    pub stretch_stiffness: f64,
    /// Bending stiffness `EI` (N·m²).
    pub bend_stiffness: f64,
    /// Radius (m): drawing now, contact later.
    pub radius: f64,
}

impl MaterialParams {
    /// Validate every field, naming the one at fault.
    pub fn validate(&self) -> Result<()> {
        error::positive("density", self.density)?;
        error::non_negative("stretch_stiffness", self.stretch_stiffness)?;
        error::non_negative("bend_stiffness", self.bend_stiffness)?;
        error::non_negative("radius", self.radius)?;
        Ok(())
    }
}

/// One quadrature point: basis derivatives, weight, rest speed and rest curvature.
#[derive(Clone, Copy, Debug)]
struct QPoint {
    first: usize,
    d0: [f64; MAX_SUPPORT],
    d1: [f64; MAX_SUPPORT],
    d2: [f64; MAX_SUPPORT],
    /// Gauss weight × half span × `ℓ₀`: the rest arc length element.
    w: f64,
    l0: f64,
    kappa0: [f64; 3],
}

/// The material of one curve: its rest quantities at the quadrature points.
#[derive(Clone, Debug)]
pub struct Material {
    /// The parameters.
    pub params: MaterialParams,
    support: usize,
    pts: Vec<QPoint>,
    rest_length: f64,
}

type M3 = [[f64; 3]; 3];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn combine(first: usize, d: &[f64], len: usize, q: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for j in 0..len {
        for a in 0..3 {
            out[a] += d[j] * q[first + j][a];
        }
    }
    out
}

/// `κ(x, y) = y/|x|² − (x·y) x/|x|⁴` and its Jacobians `∂κ/∂x`, `∂κ/∂y` (row `a`, column `b`:
/// `∂κ_a/∂x_b`).
fn curvature(x: [f64; 3], y: [f64; 3]) -> ([f64; 3], M3, M3) {
    let ia = 1.0 / dot(x, x);
    let xy = dot(x, y);
    let (ia2, ia3) = (ia * ia, ia * ia * ia);
    let mut k = [0.0; 3];
    let mut jx = [[0.0; 3]; 3];
    let mut jy = [[0.0; 3]; 3];
    for i in 0..3 {
        k[i] = y[i] * ia - xy * x[i] * ia2;
        let (yi, xi) = (y[i] * ia2, x[i] * ia2);
        let xi4 = 4.0 * xy * x[i] * ia3;
        for j in 0..3 {
            let id = if i == j { 1.0 } else { 0.0 };
            jy[i][j] = id * ia - x[i] * x[j] * ia2;
            jx[i][j] = -2.0 * yi * x[j] - xi * y[j] - xy * id * ia2 + xi4 * x[j];
        }
    }
    (k, jx, jy)
}

impl Material {
    /// Rest quantities of the shape `q0` on `basis`. Errors if the rest shape has a point of
    /// zero speed `|P₀'| = 0` (repeated control points): its strain is undefined there.
    pub fn new(basis: &Basis, q0: &[[f64; 3]], params: MaterialParams) -> Result<Self> {
        params.validate()?;
        let p = basis.degree();
        let (nodes, weights) = gauss_legendre(p + 1);
        let b = basis.breaks();
        let mut pts = Vec::with_capacity(basis.spans() * nodes.len());
        let mut rest_length = 0.0;
        for span in 0..basis.spans() {
            let half = 0.5 * (b[span + 1] - b[span]);
            for (xi, wi) in nodes.iter().zip(&weights) {
                let s = b[span] + half * (xi + 1.0);
                let e = basis.eval_in_span(span, s, 2);
                let x = e.combine(1, q0);
                let y = e.combine(2, q0);
                let l0 = dot(x, x).sqrt();
                if !(l0 > 0.0 && l0.is_finite()) {
                    return Err(Error::arg(
                        "points",
                        format!(
                            "the rest shape has zero speed |P'| at s = {s:.6} (repeated control points?): \
                             a physical material needs a regular rest shape"
                        ),
                    ));
                }
                let (kappa0, _, _) = curvature(x, y);
                let w = wi * half * l0;
                rest_length += w;
                pts.push(QPoint { first: e.first, d0: e.d[0], d1: e.d[1], d2: e.d[2], w, l0, kappa0 });
            }
        }
        Ok(Material { params, support: p + 1, pts, rest_length })
    }

    /// Rest arc length `∫ ℓ₀ ds` (m).
    pub fn rest_length(&self) -> f64 {
        self.rest_length
    }

    /// Mass matrix `ρA ∫ b_i b_j ℓ₀ ds` (`n × n` band of width `p`) and `∫ b_i ℓ₀ ds`.
    pub fn mass(&self, n: usize) -> (Band, Vec<f64>) {
        let rho = self.params.density;
        let mut m = Band::zeros(n, self.support - 1);
        let mut int = vec![0.0; n];
        for pt in &self.pts {
            for i in 0..self.support {
                int[pt.first + i] += pt.w * pt.d0[i];
                for j in 0..self.support {
                    m.add(pt.first + i, pt.first + j, rho * pt.w * pt.d0[i] * pt.d0[j]);
                }
            }
        }
        (m, int)
    }

    /// Elastic energy `E_s + E_b` of the shape `q`.
    pub fn energy(&self, q: &[[f64; 3]]) -> f64 {
        let (ea, ei) = (self.params.stretch_stiffness, self.params.bend_stiffness);
        let mut e = 0.0;
        for pt in &self.pts {
            let x = combine(pt.first, &pt.d1, self.support, q);
            let strain = dot(x, x).sqrt() / pt.l0 - 1.0;
            e += 0.5 * ea * pt.w * strain * strain;
            if ei > 0.0 {
                let y = combine(pt.first, &pt.d2, self.support, q);
                let (k, _, _) = curvature(x, y);
                let r = [k[0] - pt.kappa0[0], k[1] - pt.kappa0[1], k[2] - pt.kappa0[2]];
                e += 0.5 * ei * pt.w * dot(r, r);
            }
        }
        e
    }

    /// Add the elastic force `−∂E/∂q` to `f` `(n, 3)`.
    pub fn add_forces(&self, q: &[[f64; 3]], f: &mut [[f64; 3]]) {
        let (ea, ei) = (self.params.stretch_stiffness, self.params.bend_stiffness);
        for pt in &self.pts {
            let x = combine(pt.first, &pt.d1, self.support, q);
            let len = dot(x, x).sqrt();
            let strain = len / pt.l0 - 1.0;
            // ∂E_s/∂x = (EA w/ℓ₀) e x̂.
            let cs = if len > 0.0 { ea * pt.w * strain / (pt.l0 * len) } else { 0.0 };
            let gx = [cs * x[0], cs * x[1], cs * x[2]];
            let mut gxb = [0.0; 3];
            let mut gy = [0.0; 3];
            if ei > 0.0 && len > 0.0 {
                let y = combine(pt.first, &pt.d2, self.support, q);
                let (k, jx, jy) = curvature(x, y);
                let r = [k[0] - pt.kappa0[0], k[1] - pt.kappa0[1], k[2] - pt.kappa0[2]];
                // ∂E_b/∂x = EI w J_xᵀ r, ∂E_b/∂y = EI w J_yᵀ r.
                for b in 0..3 {
                    for a in 0..3 {
                        gxb[b] += ei * pt.w * jx[a][b] * r[a];
                        gy[b] += ei * pt.w * jy[a][b] * r[a];
                    }
                }
            }
            for i in 0..self.support {
                let fi = &mut f[pt.first + i];
                for a in 0..3 {
                    fi[a] -= pt.d1[i] * (gx[a] + gxb[a]) + pt.d2[i] * gy[a];
                }
            }
        }
    }

    /// Add `scale · K` to the `3n × 3n` band `out` (half-bandwidth ≥ `3p + 2`; unknown `3i + a`
    /// is axis `a` of control point `i`), `K` the projected Hessian of the module docs.
    ///
    /// Per point, `G = ∂²E/∂(x, y)²` (6 × 6: the stretch block on `xx`, Gauss–Newton bending on
    /// all four), then `K_ij += [d1_i I, d2_i I] G [d1_j I, d2_j I]ᵀ`, accumulated per span in a
    /// dense `3(p+1)` block before it goes into the band.
    pub fn add_hessian(&self, q: &[[f64; 3]], scale: f64, out: &mut Band) {
        let (ea, ei) = (self.params.stretch_stiffness, self.params.bend_stiffness);
        let p1 = self.support;
        let m = 3 * p1;
        let mut local = vec![0.0; m * m];
        let mut first = usize::MAX;
        let flush = |first: usize, local: &mut [f64], out: &mut Band| {
            if first == usize::MAX {
                return;
            }
            // Mirror the upper blocks (j > i) into the lower ones.
            for i in 0..p1 {
                for j in i + 1..p1 {
                    for a in 0..3 {
                        for b in 0..3 {
                            local[(3 * j + b) * m + 3 * i + a] = local[(3 * i + a) * m + 3 * j + b];
                        }
                    }
                }
            }
            for r in 0..m {
                out.add_row(3 * first + r, 3 * first, &local[r * m..(r + 1) * m]);
            }
            local.iter_mut().for_each(|x| *x = 0.0);
        };
        for pt in &self.pts {
            if pt.first != first {
                flush(first, &mut local, out);
                first = pt.first;
            }
            let x = combine(pt.first, &pt.d1, p1, q);
            let len = dot(x, x).sqrt();
            if len == 0.0 {
                continue;
            }
            let strain = len / pt.l0 - 1.0;
            // G = [[gxx, gxy], [gxyᵀ, gyy]].
            let mut gxx = [[0.0; 3]; 3];
            let mut gxy = [[0.0; 3]; 3];
            let mut gyy = [[0.0; 3]; 3];
            // Stretch: (EA w/ℓ₀) [x̂x̂ᵀ/ℓ₀ + (max(e, 0)/|x|)(I − x̂x̂ᵀ)].
            let c = scale * ea * pt.w / pt.l0;
            let xh = [x[0] / len, x[1] / len, x[2] / len];
            let tr = strain.max(0.0) / len;
            for a in 0..3 {
                for b in 0..3 {
                    let id = if a == b { 1.0 } else { 0.0 };
                    gxx[a][b] = c * (xh[a] * xh[b] / pt.l0 + tr * (id - xh[a] * xh[b]));
                }
            }
            let bend = ei > 0.0;
            if bend {
                // Gauss–Newton: EI w Jᵀ J with J = [J_x, J_y].
                let y = combine(pt.first, &pt.d2, p1, q);
                let (_, jx, jy) = curvature(x, y);
                let cb = scale * ei * pt.w;
                for a in 0..3 {
                    for b in 0..3 {
                        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
                        for r in 0..3 {
                            xx += jx[r][a] * jx[r][b];
                            xy += jx[r][a] * jy[r][b];
                            yy += jy[r][a] * jy[r][b];
                        }
                        gxx[a][b] += cb * xx;
                        gxy[a][b] = cb * xy;
                        gyy[a][b] = cb * yy;
                    }
                }
            }
            // Upper blocks j ≥ i only; the lower ones are mirrored when the span is flushed.
            for i in 0..p1 {
                let (d1i, d2i) = (pt.d1[i], pt.d2[i]);
                for j in i..p1 {
                    let (d1j, d2j) = (pt.d1[j], pt.d2[j]);
                    let (cxx, cxy, cyx, cyy) = (d1i * d1j, d1i * d2j, d2i * d1j, d2i * d2j);
                    for a in 0..3 {
                        let row = &mut local[(3 * i + a) * m + 3 * j..(3 * i + a) * m + 3 * j + 3];
                        if bend {
                            for b in 0..3 {
                                row[b] += cxx * gxx[a][b] + cxy * gxy[a][b] + cyx * gxy[b][a] + cyy * gyy[a][b];
                            }
                        } else {
                            for b in 0..3 {
                                row[b] += cxx * gxx[a][b];
                            }
                        }
                    }
                }
            }
        }
        flush(first, &mut local, out);
    }

    /// The term dropped by the stretch projection, `Σ (EA w/ℓ₀)(min(e, 0)/|x|)(I − x̂x̂ᵀ) ⊗ b'b'ᵀ`,
    /// added to `out` (for the tests: full Hessian = projected + this, with `EI = 0`).
    pub fn add_dropped_stretch_term(&self, q: &[[f64; 3]], out: &mut Band) {
        let p1 = self.support;
        for pt in &self.pts {
            let x = combine(pt.first, &pt.d1, p1, q);
            let len = dot(x, x).sqrt();
            let strain = len / pt.l0 - 1.0;
            let c = self.params.stretch_stiffness * pt.w / pt.l0 * strain.min(0.0) / len;
            for i in 0..p1 {
                for j in 0..p1 {
                    for a in 0..3 {
                        for b in 0..3 {
                            let id = if a == b { 1.0 } else { 0.0 };
                            let v = c * pt.d1[i] * pt.d1[j] * (id - x[a] * x[b] / (len * len));
                            out.add(3 * (pt.first + i) + a, 3 * (pt.first + j) + b, v);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
