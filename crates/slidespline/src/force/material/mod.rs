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
    /// update of the span's `3(p + 1)` block, lower triangle only, in fixed-size arrays
    /// (the support `p + 1` is a const parameter), written once per span into the band.
    ///
    /// Cost (issue 14, the ring's implicit step): per span `½ R(R + 1) · 4P` products
    /// (`R = 3P`; 1 248 for the cubic), the floor for exact per-point Gauss–Newton terms; they
    /// are accumulated row pair by row pair across contiguous columns ([`flush_span`]), and
    /// the kernel runs under `pulp`'s run-time dispatch (AVX2 where the CPU has it). No
    /// fused multiply–add and no re-association: the result is the same to the bit on every
    /// machine and as the scalar code before.
    pub fn add_forces_and_hessian(&self, q: &[[f64; 3]], f: &mut [[f64; 3]], scale: f64, out: &mut BlockBand) {
        // (support P, rows R = 3P, rank vectors per span L = P × (4 with bending, else 1)).
        macro_rules! dispatch {
            ($($p:literal, $r:literal => $l1:literal, $l4:literal);*) => {{
                // Run-time dispatch to the widest vector unit (AVX2 where present): the same
                // operations in the same order, so the same result on every machine.
                let arch = pulp::Arch::new();
                match (self.support, self.params.bend_stiffness > 0.0) {
                    $(($p, false) => arch.dispatch(KernelOp::<$p, $r, $l1> { m: self, q, f, scale, out }),
                      ($p, true) => arch.dispatch(KernelOp::<$p, $r, $l4> { m: self, q, f, scale, out }),)*
                    _ => unreachable!("support between 3 and {MAX_SUPPORT}"),
                }
            }};
        }
        dispatch!(3, 9 => 3, 12; 4, 12 => 4, 16; 5, 15 => 5, 20; 6, 18 => 6, 24; 7, 21 => 7, 28;
                  8, 24 => 8, 32; 9, 27 => 9, 36; 10, 30 => 10, 40)
    }

    /// [`Material::add_forces_and_hessian`] for support `P`, `R = 3P` unknowns per span and
    /// `L = P · ranks` rank vectors per span (`P` quadrature points × 1 stretch + 3 bending):
    /// per point [`point_terms`] (force and rank vectors), per span [`flush_span`] (`Z Zᵀ`).
    #[inline(always)]
    fn kernel<const P: usize, const R: usize, const L: usize>(
        &self,
        q: &[[f64; 3]],
        f: &mut [[f64; 3]],
        scale: f64,
        out: &mut BlockBand,
    ) {
        debug_assert!(P == self.support && R == 3 * P && (L == P || L == 4 * P));
        let ks = Stiffness { ea: self.params.stretch_stiffness, ei: self.params.bend_stiffness, scale };
        let ranks = L / P;
        // Per span: z[k], the span's rank vectors (k < slot · ranks are live), and the
        // stretch's identity part iso[i][j] = Σ b b'_i b'_j (j ≤ i).
        let mut z = [[0.0f64; R]; L];
        let mut iso = [[0.0f64; P]; P];
        let mut first = usize::MAX;
        let mut slot = 0;
        for pt in &self.pts {
            if pt.first != first || slot == P {
                if first != usize::MAX {
                    flush_span::<P, R, L>(3 * first, &z, slot * ranks, &iso, out);
                }
                iso = [[0.0; P]; P];
                first = pt.first;
                slot = 0;
            }
            let qs: &[[f64; 3]; P] = q[pt.first..pt.first + P].try_into().expect("support P");
            let k0 = slot * ranks;
            let (zs, _) = z[k0..].split_at_mut(ranks);
            if let Some((gx, gy)) = point_terms::<P, R>(pt, qs, &ks, zs, &mut iso) {
                for j in 0..P {
                    let fj = &mut f[pt.first + j];
                    for a in 0..3 {
                        fj[a] -= pt.d1[j] * gx[a] + pt.d2[j] * gy[a];
                    }
                }
                slot += 1;
            }
        }
        if first != usize::MAX {
            flush_span::<P, R, L>(3 * first, &z, slot * ranks, &iso, out);
        }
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
/// [`Material::kernel`] as a `pulp` operation: `with_simd` is inlined into pulp's function
/// compiled for the detected instruction set, and the kernel into it.
struct KernelOp<'a, const P: usize, const R: usize, const L: usize> {
    m: &'a Material,
    q: &'a [[f64; 3]],
    f: &'a mut [[f64; 3]],
    scale: f64,
    out: &'a mut BlockBand,
}

impl<const P: usize, const R: usize, const L: usize> pulp::WithSimd for KernelOp<'_, P, R, L> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.m.kernel::<P, R, L>(self.q, self.f, self.scale, self.out);
    }
}

/// `EA`, `EI` and the factor `scale` of the Hessian (`h²` in the implicit step).
struct Stiffness {
    ea: f64,
    ei: f64,
    scale: f64,
}

/// One quadrature point of [`Material::add_forces_and_hessian`]: its gradient
/// `(∂E/∂x, ∂E/∂y)` (`None` where `|x| = 0`, then nothing is written), into `z`
/// (`z.len()` = 1 without bending, 4 with) the point's rank vectors of `scale · K` (module
/// docs and `add_forces_and_hessian`: `z₀_j = √a b'_j x̂`, `z_{1+r, j} = √(scale EI w)
/// (b'_j J_x + b''_j J_y)ᵀ e_r`, `J = ∂κ/∂(x, y)` from [`curvature`]), and into `iso` the
/// stretch's identity part `b b'_i b'_j` (`j ≤ i`). A function of the point's basis rows and
/// rest data only; the same operations in the same order as the per-point part of the fused
/// pass before it was split (so the same numbers to the bit).
#[inline(always)]
fn point_terms<const P: usize, const R: usize>(
    pt: &QPoint,
    qs: &[[f64; 3]; P],
    ks: &Stiffness,
    z: &mut [[f64; R]],
    iso: &mut [[f64; P]; P],
) -> Option<([f64; 3], [f64; 3])> {
    let (mut x, mut y) = ([0.0; 3], [0.0; 3]);
    for j in 0..P {
        for a in 0..3 {
            x[a] += pt.d1[j] * qs[j][a];
            y[a] += pt.d2[j] * qs[j][a];
        }
    }
    let xx = dot(x, x);
    if xx == 0.0 {
        return None;
    }
    let len = xx.sqrt();
    let il = 1.0 / len;
    let strain = len / pt.l0 - 1.0;
    // Stretch: ∂E/∂x = (EA w/ℓ₀) e x̂; K: a x̂x̂ᵀ + b I (see `add_forces_and_hessian`).
    let cs = ks.ea * pt.w * strain / (pt.l0 * len);
    let mut gx = [cs * x[0], cs * x[1], cs * x[2]];
    let mut gy = [0.0; 3];
    let c = ks.scale * ks.ea * pt.w / pt.l0;
    let sa = (c / len.max(pt.l0)).sqrt() * il;
    let bi = c * strain.max(0.0) * il;
    for i in 0..P {
        let bd = bi * pt.d1[i];
        for j in 0..=i {
            iso[i][j] += bd * pt.d1[j];
        }
    }
    for j in 0..P {
        let d = pt.d1[j] * sa;
        for a in 0..3 {
            z[0][3 * j + a] = d * x[a];
        }
    }
    if z.len() == 4 {
        let (k, jx, jy) = curvature(x, y);
        let r = [k[0] - pt.kappa0[0], k[1] - pt.kappa0[1], k[2] - pt.kappa0[2]];
        let cb = ks.ei * pt.w;
        for b in 0..3 {
            for a in 0..3 {
                gx[b] += cb * jx[a][b] * r[a];
                gy[b] += cb * jy[a][b] * r[a];
            }
        }
        let sb = (ks.scale * cb).sqrt();
        for rr in 0..3 {
            let (jxr, jyr) = (jx[rr], jy[rr]);
            for j in 0..P {
                let (d1, d2) = (sb * pt.d1[j], sb * pt.d2[j]);
                for a in 0..3 {
                    z[1 + rr][3 * j + a] = d1 * jxr[a] + d2 * jyr[a];
                }
            }
        }
    }
    Some((gx, gy))
}

/// Add one span's `K = Σ_{k < kn} z_k z_kᵀ + iso ⊗ I₃` (lower triangle) to `out` at unknown
/// `r0`: rows two at a time, each a run of columns `0 ..= r` accumulated over the rank
/// vectors in increasing `k` (contiguous columns: the compiler vectorises across them). For
/// the cubic (`R = 12`) the run widths are constants ([`row_pair`]), so the accumulators stay
/// in registers.
#[inline(always)]
fn flush_span<const P: usize, const R: usize, const L: usize>(
    r0: usize,
    z: &[[f64; R]; L],
    kn: usize,
    iso: &[[f64; P]; P],
    out: &mut BlockBand,
) {
    let z = &z[..kn];
    if R == 12 {
        row_pair::<P, R, 2>(r0, 0, z, iso, out);
        row_pair::<P, R, 4>(r0, 2, z, iso, out);
        row_pair::<P, R, 6>(r0, 4, z, iso, out);
        row_pair::<P, R, 8>(r0, 6, z, iso, out);
        row_pair::<P, R, 10>(r0, 8, z, iso, out);
        row_pair::<P, R, 12>(r0, 10, z, iso, out);
        return;
    }
    let mut r = 0;
    while r < R {
        let two = r + 1 < R;
        let w = if two { r + 2 } else { r + 1 };
        let (mut a0, mut a1) = ([0.0; R], [0.0; R]);
        for zk in z {
            let (s0, s1) = (zk[r], if two { zk[r + 1] } else { 0.0 });
            for ((u0, u1), v) in a0[..w].iter_mut().zip(&mut a1[..w]).zip(&zk[..w]) {
                *u0 += s0 * v;
                *u1 += s1 * v;
            }
        }
        add_iso_row::<P>(r, &mut a0, iso);
        out.add_lower_run(r0 + r, r0, &a0[..=r]);
        if two {
            add_iso_row::<P>(r + 1, &mut a1, iso);
            out.add_lower_run(r0 + r + 1, r0, &a1[..w]);
        }
        r += 2;
    }
}

/// Rows `r`, `r + 1` (`W = r + 2` columns) of [`flush_span`].
#[inline(always)]
fn row_pair<const P: usize, const R: usize, const W: usize>(
    r0: usize,
    r: usize,
    z: &[[f64; R]],
    iso: &[[f64; P]; P],
    out: &mut BlockBand,
) {
    let (mut a0, mut a1) = ([0.0; W], [0.0; W]);
    for zk in z {
        let (s0, s1) = (zk[r], zk[r + 1]);
        let v: &[f64; W] = zk[..W].try_into().expect("W ≤ R");
        for c in 0..W {
            a0[c] += s0 * v[c];
            a1[c] += s1 * v[c];
        }
    }
    add_iso_row::<P>(r, &mut a0, iso);
    add_iso_row::<P>(r + 1, &mut a1, iso);
    out.add_lower_run(r0 + r, r0, &a0[..=r]);
    out.add_lower_run(r0 + r + 1, r0, &a1);
}

/// `acc[3j + a] += iso[i][j]` for row `r = 3i + a` (`j ≤ i`).
#[inline(always)]
fn add_iso_row<const P: usize>(r: usize, acc: &mut [f64], iso: &[[f64; P]; P]) {
    let (i, ax) = (r / 3, r % 3);
    for j in 0..=i {
        acc[3 * j + ax] += iso[i][j];
    }
}

#[cfg(test)]
mod tests;

pub mod surface;
