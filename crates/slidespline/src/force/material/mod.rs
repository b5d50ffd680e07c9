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

use crate::basis::{Basis, MAX_SUPPORT};
use crate::error::{self, Result};
use crate::math::band::Band;
use crate::math::block_band::BlockBand;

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
    /// The rest curve `P₀(u)` and the quadrature layout per rest span (issue 15, [`rest`]).
    rest: rest::Rest,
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
#[inline(always)]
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
        let rest = rest::Rest::new(basis, q0)?;
        let mut m = Material { params, support: basis.degree() + 1, pts: Vec::new(), rest_length: 0.0, rest };
        m.rebuild_points(basis);
        m.rest_length = m.rest.length();
        Ok(m)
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

    /// Add the elastic force `−∂E/∂q` to `f` and `scale · K` to the lower triangle of `out`
    /// (`K` the projected Hessian of the module docs; unknown `3i + a` = axis `a` of point
    /// `i`), in one pass over the quadrature points: `x`, `y`, `κ` and its Jacobians are
    /// computed once for both.
    ///
    /// Per point the projected `G = ∂²E/∂(x, y)²` is a sum of outer products: the stretch
    /// block is `a x̂x̂ᵀ + b I` with `a = (EA w/ℓ₀)/max(|x|, ℓ₀) > 0`,
    /// `b = (EA w/ℓ₀) max(e, 0)/|x|`, and Gauss–Newton bending is `EI w Jᵀ J = EI w Σ_r J_rᵀ J_r`
    /// over the three rows of `J = [J_x, J_y]`. With `U_i = [b'_i I, b''_i I]ᵀ`,
    /// `K_ij = U_iᵀ G U_j = Σ_r z_{r,i} z_{r,j}ᵀ + b b'_i b'_j I`, `z_{0,i} = √a b'_i x̂`,
    /// `z_{r,i} = √(EI w) (b'_i J_x + b''_i J_y)ᵀ e_r`: a rank-4 (rank-1 without bending)
    /// update of the span's `3(p + 1)` block, upper blocks `i ≤ j` only, in fixed-size arrays
    /// (the support `p + 1` is a const parameter), written once per span into the band.
    pub fn add_forces_and_hessian(&self, q: &[[f64; 3]], f: &mut [[f64; 3]], scale: f64, out: &mut BlockBand) {
        // (support P, rows R = 3P, rank vectors per span L = P × (4 with bending, else 1)).
        macro_rules! dispatch {
            ($($p:literal, $r:literal => $l1:literal, $l4:literal);*) => {
                match (self.support, self.params.bend_stiffness > 0.0) {
                    $(($p, false) => self.kernel::<$p, $r, $l1>(q, f, scale, out),
                      ($p, true) => self.kernel::<$p, $r, $l4>(q, f, scale, out),)*
                    _ => unreachable!("support between 3 and {MAX_SUPPORT}"),
                }
            };
        }
        dispatch!(3, 9 => 3, 12; 4, 12 => 4, 16; 5, 15 => 5, 20; 6, 18 => 6, 24; 7, 21 => 7, 28;
                  8, 24 => 8, 32; 9, 27 => 9, 36; 10, 30 => 10, 40)
    }

    /// [`Material::add_forces_and_hessian`] for support `P`, `R = 3P` unknowns per span and
    /// `L = P · ranks` rank vectors per span (`P` quadrature points × 1 stretch + 3 bending).
    fn kernel<const P: usize, const R: usize, const L: usize>(
        &self,
        q: &[[f64; 3]],
        f: &mut [[f64; 3]],
        scale: f64,
        out: &mut BlockBand,
    ) {
        debug_assert!(P == self.support && R == 3 * P);
        let (ea, ei) = (self.params.stretch_stiffness, self.params.bend_stiffness);
        let bend = L == 4 * P;
        // Per span: zt[3i + a][k], row (i, a) of the span's rank vectors z_k, and the stretch's
        // identity part iso_ij = Σ b b'_i b'_j.
        let mut zt = [[0.0f64; L]; R];
        let mut iso = [[0.0f64; P]; P];
        let mut first = usize::MAX;
        let mut slot = 0;
        let flush = |first: usize, zt: &mut [[f64; L]; R], iso: &mut [[f64; P]; P], out: &mut BlockBand| {
            if first == usize::MAX {
                return;
            }
            // K_rc = Σ_k z_k[r] z_k[c] (+ iso on the same axis), lower triangle c ≤ r.
            let r0 = 3 * first;
            let mut run = [0.0; R];
            for r in 0..R {
                for c in 0..=r {
                    let mut v = 0.0;
                    for k in 0..L {
                        v += zt[r][k] * zt[c][k];
                    }
                    run[c] = v;
                }
                for c in (r % 3..=r).step_by(3) {
                    run[c] += iso[r / 3][c / 3];
                }
                out.add_lower_run(r0 + r, r0, &run[..=r]);
            }
            *zt = [[0.0; L]; R];
            *iso = [[0.0; P]; P];
        };
        for pt in &self.pts {
            if pt.first != first || slot == P {
                flush(first, &mut zt, &mut iso, out);
                first = pt.first;
                slot = 0;
            }
            let qs = &q[pt.first..pt.first + P];
            let (mut x, mut y) = ([0.0; 3], [0.0; 3]);
            for j in 0..P {
                for a in 0..3 {
                    x[a] += pt.d1[j] * qs[j][a];
                    y[a] += pt.d2[j] * qs[j][a];
                }
            }
            let xx = dot(x, x);
            if xx == 0.0 {
                continue;
            }
            let len = xx.sqrt();
            let il = 1.0 / len;
            let strain = len / pt.l0 - 1.0;
            // Stretch: ∂E/∂x = (EA w/ℓ₀) e x̂; K: a x̂x̂ᵀ + b I (see above).
            let cs = ea * pt.w * strain / (pt.l0 * len);
            let mut gx = [cs * x[0], cs * x[1], cs * x[2]];
            let mut gy = [0.0; 3];
            let c = scale * ea * pt.w / pt.l0;
            let sa = (c / len.max(pt.l0)).sqrt() * il;
            let bi = c * strain.max(0.0) * il;
            let k0 = if bend { 4 * slot } else { slot };
            for j in 0..P {
                for a in 0..3 {
                    zt[3 * j + a][k0] = pt.d1[j] * sa * x[a];
                }
                for i in 0..P {
                    iso[i][j] += bi * pt.d1[i] * pt.d1[j];
                }
            }
            if bend {
                let (k, jx, jy) = curvature(x, y);
                let r = [k[0] - pt.kappa0[0], k[1] - pt.kappa0[1], k[2] - pt.kappa0[2]];
                let cb = ei * pt.w;
                for b in 0..3 {
                    for a in 0..3 {
                        gx[b] += cb * jx[a][b] * r[a];
                        gy[b] += cb * jy[a][b] * r[a];
                    }
                }
                let sb = (scale * cb).sqrt();
                for rr in 0..3 {
                    let (jxr, jyr) = (jx[rr], jy[rr]);
                    for j in 0..P {
                        let (d1, d2) = (sb * pt.d1[j], sb * pt.d2[j]);
                        for a in 0..3 {
                            zt[3 * j + a][k0 + 1 + rr] = d1 * jxr[a] + d2 * jyr[a];
                        }
                    }
                }
            }
            for j in 0..P {
                let fj = &mut f[pt.first + j];
                for a in 0..3 {
                    fj[a] -= pt.d1[j] * gx[a] + pt.d2[j] * gy[a];
                }
            }
            slot += 1;
        }
        flush(first, &mut zt, &mut iso, out);
    }

    /// The term dropped by the stretch projection, `Σ (EA w/ℓ₀)(min(e, 0)/|x|)(I − x̂x̂ᵀ) ⊗ b'b'ᵀ`,
    /// added to `out` (for the tests: full Hessian = projected + this, with `EI = 0`).
    pub fn add_dropped_stretch_term(&self, q: &[[f64; 3]], out: &mut BlockBand) {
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
                            let (r, c) = (3 * (pt.first + i) + a, 3 * (pt.first + j) + b);
                            if c <= r {
                                out.add_lower(r, c, v);
                            }
                        }
                    }
                }
            }
        }
    }
}

mod rest;
#[cfg(test)]
mod tests;

pub mod surface;
