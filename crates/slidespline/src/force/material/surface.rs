//! A physical material for a surface (issue 14, "the same for surfaces"): a thin shell whose
//! rest shape is its initial shape `P₀(u, v)`, with a membrane stiffness `Y = E t` (N/m) and
//! Poisson ratio `ν`, a bending stiffness `D` (N·m) and an areal density `ρ` (kg/m²).
//!
//! **Rest metric.** At every quadrature point the rest tangents `a₀ = P₀_u`, `b₀ = P₀_v` give the
//! first fundamental form `g₀ = [[a₀·a₀, a₀·b₀], [a₀·b₀, b₀·b₀]]`, its inverse `G = g₀⁻¹`
//! (contravariant) and the rest area element `dA₀ = √det g₀ du dv`.
//!
//! ```text
//! Green strain   e_ab = ½ (P_a·P_b − g₀_ab)         (a, b ∈ {u, v}; covariant; Ê = G e mixed)
//! membrane       E_m = ∫ Y/(2(1 − ν²)) [(1 − ν) tr Ê² + ν (tr Ê)²] dA₀        St Venant–Kirchhoff,
//!                                                                              plane stress
//! bending        E_b = ½ D ∫ G^ac G^bd (P_ab − P₀_ab)·(P_cd − P₀_cd) dA₀       (see below)
//! mass           M_ij = ρ ∫ b_i b_j dA₀,   gravity f_i = ρ g ∫ b_i dA₀        (b_i = b_k(u) b_l(v))
//! ```
//!
//! The membrane energy is exact SVK (no small-strain approximation): in uniaxial stress
//! `S = Y e` along the load and `e_⊥ = −ν e` across it. In the 3-vector `ε = (e_uu, e_vv, e_uv)`
//! it is `½ εᵀ C ε` per unit rest area, `C` (3 × 3, SPD for `0 ≤ ν < 1`) obtained from the
//! quadratic form by polarisation at the rest point.
//!
//! **Bending: a documented approximation.** The brief's `½ D ∫ |II − II₀|² dA₀` with
//! `|K|² = tr (G K)²` (Koiter's bending with the `ν (tr K)²` term dropped: exact for cylindrical
//! bending, e.g. a strip or a drape along one direction; in doubly curved bending of a `ν ≠ 0`
//! plate it is low by the factor `1/(1 + ν)` (dome) to `1/(1 − ν)` (saddle)) is replaced by the
//! same form on the full second derivatives `P_ab − P₀_ab` (3-vectors), which is quadratic in
//! `q`: its Hessian is constant, exact and positive semi-definite. `P_ab = Γ^c_ab P_c + II_ab n`,
//! so the two agree exactly when the Christoffel terms vanish and the rest shape is flat: for an
//! isometric bending (no stretching) of a flat rest sheet whose rest parametrisation is affine
//! (control points at the Greville abscissae of a plane). Elsewhere the difference is (i) a
//! penalty on in-plane strain gradients, of relative size `D/(Y ℓ²) = t²/(12(1−ν²) ℓ²)` against
//! the membrane energy (`ℓ` the length over which the strain varies; negligible for a thin
//! sheet) and (ii) for a curved rest shape, a rigid rotation `R` costs `½ D ∫ |(R − I) P₀_ab|²`,
//! so it is valid only for rotations small against 1 rad where the rest shape is curved (the
//! same caveat as the curve material's world-frame `κ − κ₀`). A rotation-invariant form needs
//! the normal `n` (`II_ab = n·P_ab`) and a non-constant Hessian: not done.
//!
//! **Quadrature.** A tensor Gauss–Legendre rule of `(p_u + 1) × (p_v + 1)` points per knot span
//! (exact for the mass when `dA₀/du dv` is constant, i.e. an affine rest parametrisation; for a
//! curved rest shape `√det g₀` is not a polynomial and the rule is a quadrature of the exact
//! integral). Energy, force and Hessian use the same points, so they are consistent to
//! round-off.
//!
//! **Hessian and its projection** (the implicit step needs `K` symmetric positive
//! semi-definite): per point, with `x = (P_u, P_v)` and `J = ∂ε/∂x`,
//! `∂²E_m/∂x² = w (Jᵀ C J + S ⊗ I₃)`, `S = [[σ_uu, ½σ_uv], [½σ_uv, σ_vv]]`, `σ = C ε` (the second
//! Piola–Kirchhoff stress in the covariant basis). `Jᵀ C J` is PSD; `S` is indefinite under
//! compression, so it is replaced by its positive part `S₊` (its eigenvalues clamped at 0, the
//! 2 × 2 closed form): exact in biaxial tension, PSD always (the surface analogue of the
//! curve's clamped transverse stretch term, Baraff–Witkin 1998, Choi–Ko 2002). The bending
//! Hessian is constant and exact.

use crate::basis::{gauss_legendre, Basis, MAX_SUPPORT};
use crate::error::{self, Error, Result};
use crate::math::band::Band;
use crate::math::block_band::BlockBand;

/// Most control points one quadrature point touches (bi-quintic: 6 × 6).
const MAX_SUPPORT2: usize = MAX_SUPPORT * MAX_SUPPORT;

/// Physical parameters of a material surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMaterialParams {
    /// Areal density `ρ` (kg/m² of rest area).
    pub density: f64,
    /// Membrane stiffness `Y = E t` (N/m): Young's modulus times thickness.
    pub stretch_stiffness: f64,
    /// Poisson ratio `ν`, in `[0, 0.5]`.
    pub poisson: f64,
    /// Bending stiffness `D` (N·m); for a homogeneous plate `E t³ / (12 (1 − ν²))`.
    pub bend_stiffness: f64,
    /// Thickness `t` (m): drawing, and contact (`gap = φ − t/2`, `contact::surface`).
    pub thickness: f64,
}

impl SurfaceMaterialParams {
    /// Validate every field, naming the one at fault.
    pub fn validate(&self) -> Result<()> {
        error::positive("density", self.density)?;
        error::non_negative("stretch_stiffness", self.stretch_stiffness)?;
        if !(self.poisson.is_finite() && (0.0..=0.5).contains(&self.poisson)) {
            return Err(Error::arg("poisson", format!("must be a finite number in [0, 0.5], got {}", self.poisson)));
        }
        error::non_negative("bend_stiffness", self.bend_stiffness)?;
        error::non_negative("thickness", self.thickness)?;
        Ok(())
    }
}

/// One quadrature point: basis values and first derivatives per direction, weight, `C`.
#[derive(Clone, Copy, Debug)]
struct QPoint {
    fu: usize,
    fv: usize,
    /// `[d0, d1]` along u and along v.
    bu: [[f64; MAX_SUPPORT]; 2],
    bv: [[f64; MAX_SUPPORT]; 2],
    /// Gauss weights × half spans × `√det g₀`: the rest area element.
    w: f64,
    /// Rest metric `g₀ = (g_uu, g_vv, g_uv)`.
    g0: [f64; 3],
    /// Membrane elasticity in `ε = (e_uu, e_vv, e_uv)`, per unit rest area.
    c: [[f64; 3]; 3],
}

/// The material of one surface: rest quantities at the quadrature points and the constant
/// bending matrix.
#[derive(Clone, Debug)]
pub struct SurfaceMaterial {
    /// The parameters.
    pub params: SurfaceMaterialParams,
    su: usize,
    sv: usize,
    nv: usize,
    pts: Vec<QPoint>,
    rest_area: f64,
    q0: Vec<[f64; 3]>,
    /// `K_b` (scalar, the same on x, y, z), half-bandwidth [`SurfaceMaterial::reach`].
    bend: Band,
    reach: usize,
}

type M3 = [[f64; 3]; 3];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `ψ(ε)/(Y/(2(1−ν²)))` for `ε = (e_uu, e_vv, e_uv)` and the contravariant rest metric `G`.
fn svk_form(g: [[f64; 2]; 2], nu: f64, e: [f64; 3]) -> f64 {
    let em = [[e[0], e[2]], [e[2], e[1]]];
    let mut tr = 0.0;
    let mut tr2 = 0.0;
    for a in 0..2 {
        for b in 0..2 {
            tr += g[a][b] * em[a][b];
            for c in 0..2 {
                for d in 0..2 {
                    tr2 += g[a][c] * g[b][d] * em[a][b] * em[c][d];
                }
            }
        }
    }
    (1.0 - nu) * tr2 + nu * tr * tr
}

/// The positive part of the symmetric `[[a, b], [b, d]]` (eigenvalues clamped at 0).
fn positive_part(a: f64, b: f64, d: f64) -> [f64; 3] {
    let m = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (lp, lm) = (m + r, m - r);
    if lm >= 0.0 {
        return [a, b, d];
    }
    if lp <= 0.0 {
        return [0.0; 3];
    }
    // Eigenvector of λ₊: (b, λ₊ − a) or (λ₊ − d, b), the better conditioned.
    let (v1, v2) = ([b, lp - a], [lp - d, b]);
    let v = if v1[0] * v1[0] + v1[1] * v1[1] >= v2[0] * v2[0] + v2[1] * v2[1] { v1 } else { v2 };
    let n2 = v[0] * v[0] + v[1] * v[1];
    if n2 == 0.0 {
        return [lp, 0.0, lp];
    }
    let s = lp / n2;
    [s * v[0] * v[0], s * v[0] * v[1], s * v[1] * v[1]]
}

impl SurfaceMaterial {
    /// Rest quantities of the grid `q0` (row by row, `nu · nv`) on `bu × bv`. Errors if the
    /// rest shape is degenerate (`det g₀ = 0`: a fold, a collapsed edge, repeated control
    /// points): its strain is undefined there.
    pub fn new(bu: &Basis, bv: &Basis, q0: &[[f64; 3]], params: SurfaceMaterialParams) -> Result<Self> {
        params.validate()?;
        let (pu, pv) = (bu.degree(), bv.degree());
        let (su, sv) = (pu + 1, pv + 1);
        let nv = bv.len();
        let n = bu.len() * nv;
        let reach = pu * nv + pv;
        let (nu_g, wu_g) = gauss_legendre(su);
        let (nv_g, wv_g) = gauss_legendre(sv);
        let (bru, brv) = (bu.breaks(), bv.breaks());
        let y = params.stretch_stiffness;
        let nu = params.poisson;
        let ky = y / (2.0 * (1.0 - nu * nu));
        let mut pts = Vec::with_capacity(bu.spans() * bv.spans() * su * sv);
        let mut bend = Band::zeros(n, reach);
        let mut rest_area = 0.0;
        for spu in 0..bu.spans() {
            let hu = 0.5 * (bru[spu + 1] - bru[spu]);
            for (xu, wu) in nu_g.iter().zip(&wu_g) {
                let u = bru[spu] + hu * (xu + 1.0);
                let eu = bu.eval_in_span(spu, u, 2);
                for spv in 0..bv.spans() {
                    let hv = 0.5 * (brv[spv + 1] - brv[spv]);
                    for (xv, wv) in nv_g.iter().zip(&wv_g) {
                        let v = brv[spv] + hv * (xv + 1.0);
                        let ev = bv.eval_in_span(spv, v, 2);
                        let d = |ku: usize, kv: usize| {
                            let mut out = [0.0; 3];
                            for i in 0..su {
                                for j in 0..sv {
                                    let b = eu.d[ku][i] * ev.d[kv][j];
                                    let p = q0[(eu.first + i) * nv + ev.first + j];
                                    for a in 0..3 {
                                        out[a] += b * p[a];
                                    }
                                }
                            }
                            out
                        };
                        let (a0, b0) = (d(1, 0), d(0, 1));
                        let g0 = [dot(a0, a0), dot(b0, b0), dot(a0, b0)];
                        let det = g0[0] * g0[1] - g0[2] * g0[2];
                        let scale = g0[0].max(g0[1]);
                        if !(det > 1e-14 * scale * scale && det.is_finite()) {
                            return Err(Error::arg(
                                "grid",
                                format!(
                                    "the rest shape is degenerate at (u, v) = ({u:.6}, {v:.6}) (det of the first \
                                     fundamental form {det:e}; repeated control points or a fold?): a physical \
                                     material needs a regular rest surface"
                                ),
                            ));
                        }
                        let inv = 1.0 / det;
                        let gm = [[g0[1] * inv, -g0[2] * inv], [-g0[2] * inv, g0[0] * inv]];
                        let w = wu * wv * hu * hv * det.sqrt();
                        rest_area += w;
                        // C by polarisation of the quadratic form ψ = ½ εᵀ C ε.
                        let unit = |k: usize| {
                            let mut e = [0.0; 3];
                            e[k] = 1.0;
                            e
                        };
                        let mut c = [[0.0; 3]; 3];
                        for k in 0..3 {
                            c[k][k] = 2.0 * ky * svk_form(gm, nu, unit(k));
                            for l in 0..k {
                                let mut e = unit(k);
                                e[l] = 1.0;
                                let v =
                                    ky * (svk_form(gm, nu, e) - svk_form(gm, nu, unit(k)) - svk_form(gm, nu, unit(l)));
                                c[k][l] = v;
                                c[l][k] = v;
                            }
                        }
                        // Bending: K_b,ij += D w tr(G C_i G C_j), C_i = [[b_uu, b_uv], [b_uv, b_vv]]_i.
                        if params.bend_stiffness > 0.0 {
                            let mut gc = [[[0.0; 2]; 2]; MAX_SUPPORT2];
                            for i in 0..su {
                                for j in 0..sv {
                                    let ci = [
                                        [eu.d[2][i] * ev.d[0][j], eu.d[1][i] * ev.d[1][j]],
                                        [eu.d[1][i] * ev.d[1][j], eu.d[0][i] * ev.d[2][j]],
                                    ];
                                    let k = i * sv + j;
                                    for a in 0..2 {
                                        for b in 0..2 {
                                            gc[k][a][b] = gm[a][0] * ci[0][b] + gm[a][1] * ci[1][b];
                                        }
                                    }
                                }
                            }
                            let cw = params.bend_stiffness * w;
                            for k in 0..su * sv {
                                let gk = (eu.first + k / sv) * nv + ev.first + k % sv;
                                for l in 0..su * sv {
                                    let gl = (eu.first + l / sv) * nv + ev.first + l % sv;
                                    let mut t = 0.0;
                                    for a in 0..2 {
                                        for b in 0..2 {
                                            t += gc[k][a][b] * gc[l][b][a];
                                        }
                                    }
                                    bend.add(gk, gl, cw * t);
                                }
                            }
                        }
                        let mut bu_ = [[0.0; MAX_SUPPORT]; 2];
                        let mut bv_ = [[0.0; MAX_SUPPORT]; 2];
                        bu_[0][..su].copy_from_slice(&eu.d[0][..su]);
                        bu_[1][..su].copy_from_slice(&eu.d[1][..su]);
                        bv_[0][..sv].copy_from_slice(&ev.d[0][..sv]);
                        bv_[1][..sv].copy_from_slice(&ev.d[1][..sv]);
                        pts.push(QPoint { fu: eu.first, fv: ev.first, bu: bu_, bv: bv_, w, g0, c });
                    }
                }
            }
        }
        // Points of one span pair together (the Hessian is accumulated span by span).
        pts.sort_by_key(|p| (p.fu, p.fv));
        Ok(SurfaceMaterial { params, su, sv, nv, pts, rest_area, q0: q0.to_vec(), bend, reach })
    }

    /// Rest area `∫ dA₀` (m²).
    pub fn rest_area(&self) -> f64 {
        self.rest_area
    }

    /// How far (in control points, row by row) the material couples: `p_u n_v + p_v`.
    pub fn reach(&self) -> usize {
        self.reach
    }

    /// The constant bending matrix `K_b` (scalar, the same on x, y and z).
    pub fn bend_matrix(&self) -> &Band {
        &self.bend
    }

    /// Mass matrix `ρ ∫ b_i b_j dA₀` (`n × n` band of half-bandwidth [`Self::reach`]) and
    /// `∫ b_i dA₀`.
    pub fn mass(&self, n: usize) -> (Band, Vec<f64>) {
        let rho = self.params.density;
        let mut m = Band::zeros(n, self.reach);
        let mut int = vec![0.0; n];
        let s = self.su * self.sv;
        for pt in &self.pts {
            let (idx, b0) = self.support(pt);
            for k in 0..s {
                int[idx[k]] += pt.w * b0[k];
                for l in 0..s {
                    m.add(idx[k], idx[l], rho * pt.w * b0[k] * b0[l]);
                }
            }
        }
        (m, int)
    }

    /// Global indices and `b_i` values of the support of one point.
    #[inline]
    fn support(&self, pt: &QPoint) -> ([usize; MAX_SUPPORT2], [f64; MAX_SUPPORT2]) {
        let mut idx = [0; MAX_SUPPORT2];
        let mut b0 = [0.0; MAX_SUPPORT2];
        for i in 0..self.su {
            for j in 0..self.sv {
                let k = i * self.sv + j;
                idx[k] = (pt.fu + i) * self.nv + pt.fv + j;
                b0[k] = pt.bu[0][i] * pt.bv[0][j];
            }
        }
        (idx, b0)
    }

    /// `(P_u, P_v)` at a point, and into `du`, `dv` the weights `∂P_u/∂q_k`, `∂P_v/∂q_k` of
    /// its support (buffers reused across points: no copies of the arrays).
    #[inline(always)]
    fn tangents(
        &self,
        pt: &QPoint,
        q: &[[f64; 3]],
        du: &mut [f64; MAX_SUPPORT2],
        dv: &mut [f64; MAX_SUPPORT2],
    ) -> ([f64; 3], [f64; 3]) {
        let (mut xu, mut xv) = ([0.0; 3], [0.0; 3]);
        for i in 0..self.su {
            let row = &q[(pt.fu + i) * self.nv + pt.fv..][..self.sv];
            let (a1, a0) = (pt.bu[1][i], pt.bu[0][i]);
            for (j, p) in row.iter().enumerate() {
                let k = i * self.sv + j;
                du[k] = a1 * pt.bv[0][j];
                dv[k] = a0 * pt.bv[1][j];
                for a in 0..3 {
                    xu[a] += du[k] * p[a];
                    xv[a] += dv[k] * p[a];
                }
            }
        }
        (xu, xv)
    }

    /// `f_k −= ∂P_u/∂q_k g_u + ∂P_v/∂q_k g_v` over the support of a point (grid row by row).
    #[inline(always)]
    fn scatter(
        &self,
        pt: &QPoint,
        du: &[f64; MAX_SUPPORT2],
        dv: &[f64; MAX_SUPPORT2],
        gu: [f64; 3],
        gv: [f64; 3],
        f: &mut [[f64; 3]],
    ) {
        for i in 0..self.su {
            let row = &mut f[(pt.fu + i) * self.nv + pt.fv..][..self.sv];
            let (du, dv) = (&du[i * self.sv..][..self.sv], &dv[i * self.sv..][..self.sv]);
            for ((fi, a), b) in row.iter_mut().zip(du).zip(dv) {
                for x in 0..3 {
                    fi[x] -= a * gu[x] + b * gv[x];
                }
            }
        }
    }

    /// Strain `ε = (e_uu, e_vv, e_uv)` and stress `σ = C ε` at a point.
    #[inline(always)]
    fn strain_stress(pt: &QPoint, xu: [f64; 3], xv: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let e = [0.5 * (dot(xu, xu) - pt.g0[0]), 0.5 * (dot(xv, xv) - pt.g0[1]), 0.5 * (dot(xu, xv) - pt.g0[2])];
        let mut s = [0.0; 3];
        for k in 0..3 {
            s[k] = pt.c[k][0] * e[0] + pt.c[k][1] * e[1] + pt.c[k][2] * e[2];
        }
        (e, s)
    }

    /// Membrane energy `E_m` of the shape `q`.
    pub fn membrane_energy(&self, q: &[[f64; 3]]) -> f64 {
        let mut out = 0.0;
        let (mut du, mut dv) = ([0.0; MAX_SUPPORT2], [0.0; MAX_SUPPORT2]);
        for pt in &self.pts {
            let (xu, xv) = self.tangents(pt, q, &mut du, &mut dv);
            let (e, s) = Self::strain_stress(pt, xu, xv);
            out += 0.5 * pt.w * (e[0] * s[0] + e[1] * s[1] + e[2] * s[2]);
        }
        out
    }

    /// Bending energy `E_b = ½ (q − q₀)ᵀ K_b (q − q₀)` (per axis).
    pub fn bending_energy(&self, q: &[[f64; 3]]) -> f64 {
        if self.params.bend_stiffness == 0.0 {
            return 0.0;
        }
        let d: Vec<[f64; 3]> = q.iter().zip(&self.q0).map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]]).collect();
        0.5 * self.bend.quad3(&d)
    }

    /// Elastic energy `E_m + E_b`.
    pub fn energy(&self, q: &[[f64; 3]]) -> f64 {
        self.membrane_energy(q) + self.bending_energy(q)
    }

    /// Add the bending force `−K_b (q − q₀)` to `f`.
    fn add_bending_forces(&self, q: &[[f64; 3]], f: &mut [[f64; 3]]) {
        if self.params.bend_stiffness == 0.0 {
            return;
        }
        let d: Vec<[f64; 3]> = q.iter().zip(&self.q0).map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]]).collect();
        let mut kd = vec![[0.0; 3]; d.len()];
        self.bend.mul3(&d, &mut kd);
        for (fi, k) in f.iter_mut().zip(&kd) {
            for a in 0..3 {
                fi[a] -= k[a];
            }
        }
    }

    /// Add the elastic force `−∂(E_m + E_b)/∂q` to `f` `(n, 3)`.
    pub fn add_forces(&self, q: &[[f64; 3]], f: &mut [[f64; 3]]) {
        let (mut du, mut dv) = ([0.0; MAX_SUPPORT2], [0.0; MAX_SUPPORT2]);
        for pt in &self.pts {
            let (xu, xv) = self.tangents(pt, q, &mut du, &mut dv);
            let (_, s) = Self::strain_stress(pt, xu, xv);
            // ∂E/∂P_u = w (σ_uu P_u + ½ σ_uv P_v), ∂E/∂P_v = w (σ_vv P_v + ½ σ_uv P_u).
            let mut gu = [0.0; 3];
            let mut gv = [0.0; 3];
            for a in 0..3 {
                gu[a] = pt.w * (s[0] * xu[a] + 0.5 * s[2] * xv[a]);
                gv[a] = pt.w * (s[1] * xv[a] + 0.5 * s[2] * xu[a]);
            }
            self.scatter(pt, &du, &dv, gu, gv, f);
        }
        self.add_bending_forces(q, f);
    }

    /// Add the elastic force to `f` and `scale · K` to the lower triangle of `out` (`K` the
    /// projected Hessian of the module docs: membrane `w Bᵀ (Jᵀ C J + S₊ ⊗ I₃) B` per point,
    /// plus the constant `K_b ⊗ I₃` when `with_bending`), in one pass over the points. `out` must
    /// have block half-bandwidth at least [`Self::reach`].
    pub fn add_forces_and_hessian(
        &self,
        q: &[[f64; 3]],
        f: &mut [[f64; 3]],
        scale: f64,
        out: &mut BlockBand,
        with_bending: bool,
    ) {
        self.membrane_pass(q, Some(f), scale, out, false);
        self.add_bending_forces(q, f);
        if with_bending {
            self.add_bending_hessian(scale, out);
        }
    }

    /// `scale · K_b ⊗ I₃` into the lower triangle of `out`.
    pub fn add_bending_hessian(&self, scale: f64, out: &mut BlockBand) {
        if self.params.bend_stiffness == 0.0 {
            return;
        }
        let n = self.bend.n();
        for i in 0..n {
            for j in i.saturating_sub(self.reach)..=i {
                let v = self.bend.get(i, j);
                if v != 0.0 {
                    out.add_scalar_block(i, j, scale * v);
                }
            }
        }
    }

    /// The term dropped by the projection, `w Bᵀ (S₋ ⊗ I₃) B` (`S₋ = S − S₊`), added to `out`
    /// (for the tests: full membrane Hessian = projected + this).
    pub fn add_dropped_term(&self, q: &[[f64; 3]], out: &mut BlockBand) {
        self.membrane_pass(q, None, 1.0, out, true);
    }

    /// The membrane's force (into `f` if given) and `scale ×` its projected Hessian, or (with
    /// `dropped`) only the dropped part `S₋ ⊗ I₃` of the geometric term. Points come span by
    /// span; each span's `3s × 3s` lower block is accumulated locally and written once.
    fn membrane_pass(
        &self,
        q: &[[f64; 3]],
        mut f: Option<&mut [[f64; 3]]>,
        scale: f64,
        out: &mut BlockBand,
        dropped: bool,
    ) {
        let s2 = self.su * self.sv;
        // Lower blocks (k ≥ l) of the current span, block (k, l) at [k][l].
        let mut local = vec![[[0.0f64; 3]; 3]; s2 * s2];
        let mut key = (usize::MAX, usize::MAX);
        let (mut du, mut dv) = ([0.0; MAX_SUPPORT2], [0.0; MAX_SUPPORT2]);
        let flush = |key: (usize, usize), local: &mut [M3], out: &mut BlockBand| {
            if key.0 == usize::MAX {
                return;
            }
            for k in 0..s2 {
                let gk = (key.0 + k / self.sv) * self.nv + key.1 + k % self.sv;
                for l in 0..=k {
                    let gl = (key.0 + l / self.sv) * self.nv + key.1 + l % self.sv;
                    out.add_block(gk, gl, &local[k * s2 + l]);
                    local[k * s2 + l] = [[0.0; 3]; 3];
                }
            }
        };
        for pt in &self.pts {
            if (pt.fu, pt.fv) != key {
                flush(key, &mut local, out);
                key = (pt.fu, pt.fv);
            }
            let (xu, xv) = self.tangents(pt, q, &mut du, &mut dv);
            let (_, s) = Self::strain_stress(pt, xu, xv);
            if let Some(f) = f.as_deref_mut() {
                let mut gu = [0.0; 3];
                let mut gv = [0.0; 3];
                for a in 0..3 {
                    gu[a] = pt.w * (s[0] * xu[a] + 0.5 * s[2] * xv[a]);
                    gv[a] = pt.w * (s[1] * xv[a] + 0.5 * s[2] * xu[a]);
                }
                self.scatter(pt, &du, &dv, gu, gv, f);
            }
            // hm[a][c] (a, c ∈ {u, v}): the 3 × 3 blocks of Jᵀ C J + S₊ ⊗ I₃ (or S₋ ⊗ I₃).
            let sp = positive_part(s[0], 0.5 * s[2], s[1]);
            let sg = if dropped { [s[0] - sp[0], 0.5 * s[2] - sp[1], s[1] - sp[2]] } else { sp };
            let jv = [
                [xu, [0.0; 3]],
                [[0.0; 3], xv],
                [[0.5 * xv[0], 0.5 * xv[1], 0.5 * xv[2]], [0.5 * xu[0], 0.5 * xu[1], 0.5 * xu[2]]],
            ];
            let mut hm = [[[[0.0; 3]; 3]; 2]; 2];
            for a in 0..2 {
                for c in 0..2 {
                    let geo = match (a, c) {
                        (0, 0) => sg[0],
                        (1, 1) => sg[2],
                        _ => sg[1],
                    };
                    for r in 0..3 {
                        for t in 0..3 {
                            let mut v = if r == t { geo } else { 0.0 };
                            if !dropped {
                                for k in 0..3 {
                                    for l in 0..3 {
                                        v += pt.c[k][l] * jv[k][a][r] * jv[l][c][t];
                                    }
                                }
                            }
                            hm[a][c][r][t] = scale * pt.w * v;
                        }
                    }
                }
            }
            // Block (k, l) = Σ_ac B_a,k B_c,l hm[a][c], B_u = du, B_v = dv: first
            // L_k,c = Σ_a B_a,k hm[a][c], then Σ_c L_k,c B_c,l.
            for k in 0..s2 {
                let mut lk = [[[0.0; 3]; 3]; 2];
                for c in 0..2 {
                    for r in 0..3 {
                        for t in 0..3 {
                            lk[c][r][t] = du[k] * hm[0][c][r][t] + dv[k] * hm[1][c][r][t];
                        }
                    }
                }
                for l in 0..=k {
                    let blk = &mut local[k * s2 + l];
                    for r in 0..3 {
                        for t in 0..3 {
                            blk[r][t] += lk[0][r][t] * du[l] + lk[1][r][t] * dv[l];
                        }
                    }
                }
            }
        }
        flush(key, &mut local, out);
    }
}

#[cfg(test)]
#[path = "surface_tests.rs"]
mod tests;
