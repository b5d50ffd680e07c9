//! A tensor-product spline surface (paper §7): `P(u, v) = Σ_ij q_ij b_i(u) b_j(v)`.
//!
//! Control points are stored row by row, `q[i · nv + j]`, shape `(nu · nv, 3)`. Every
//! matrix of the surface is a sum of Kronecker products of 1-D Gram matrices, so
//! nothing `n² × n²` is ever formed (DESIGN §3):
//!
//! ```text
//! M  = m (G_u ⊗ G_v)                                                mass (§7)
//! K  = α (K1_u ⊗ G_v + G_u ⊗ K1_v)                                  ½ α ∫∫ |P_u|² + |P_v|²
//!    + β (K2_u ⊗ G_v + 2 K1_u ⊗ K1_v + G_u ⊗ K2_v)                  ½ β ∫∫ |P_uu|² + 2|P_uv|² + |P_vv|²
//! ```
//!
//! with `G = ∫ b b`, `K1 = ∫ b' b'`, `K2 = ∫ b'' b''` per direction. `(A ⊗ B) x` is
//! `A X Bᵀ` on the `nu × nv` grid: banded products along `v` inside each row of the
//! grid, then along `u` across rows. `M⁻¹` is the same with the two 1-D Cholesky
//! factors: `O(nu nv p)` per solve.
//!
//! A surface may also carry a physical material ([`Surface::with_material`],
//! `force::material::surface`: SVK membrane on the rest metric, bending, areal density); its
//! mass is then `ρ ∫ b_i b_j dA₀`, a band with its own factor (`dynamics`).
//!
//! Files: this one (construction, state, evaluation, closest point), `dynamics.rs` (mass,
//! forces, energies, the implicit step's matrices), `tests.rs`.

use crate::basis::{Basis, BasisEval};
use crate::body::MassSpec;
use crate::error::{self, Error, Result};
use crate::force::cloth::Cloth;
pub use crate::force::cloth::ClothParams;
use crate::force::material::surface::{SurfaceMaterial, SurfaceMaterialParams};
use crate::math::band::{Band, BandCholesky};

mod dynamics;

/// Largest degree per direction of a surface (a term then has at most 36 weights).
pub const MAX_SURFACE_DEGREE: usize = 5;

/// Physical parameters of a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Total mass (kg), spread over `(u, v)`.
    pub mass: f64,
    /// Membrane weight `α`.
    pub stretch: f64,
    /// Thin-plate weight `β`.
    pub bend: f64,
    /// Viscous damping `γ` (1/s).
    pub damping: f64,
}

/// A spline surface body.
pub struct Surface {
    pub(crate) bu: Basis,
    pub(crate) bv: Basis,
    pub(crate) params: SurfaceParams,
    pub(crate) q: Vec<[f64; 3]>,
    pub(crate) qd: Vec<[f64; 3]>,
    g: [Band; 2],
    k1: [Band; 2],
    k2: [Band; 2],
    chol: [BandCholesky; 2],
    /// `∫ b_i(u) du · ∫ b_j(v) dv`, `(nu · nv,)`.
    pub(crate) integrals: Vec<f64>,
    cloth: Option<Cloth>,
    /// A physical material (rest shape = initial shape), if any.
    pub(crate) material: Option<SurfaceMaterial>,
    /// With a material: `M = ρ ∫ b_i b_j dA₀` and its Cholesky factor.
    mass_band: Option<(Band, BandCholesky)>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

impl Surface {
    /// A surface on bases `bu × bv` through the control grid `q` (`nu · nv` points, row by row).
    pub fn new(
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
    ) -> Result<Self> {
        error::positive("mass", params.mass)?;
        error::non_negative("stretch", params.stretch)?;
        error::non_negative("bend", params.bend)?;
        error::non_negative("damping", params.damping)?;
        for (name, b) in [("degree[0]", &bu), ("degree[1]", &bv)] {
            if b.degree() > MAX_SURFACE_DEGREE {
                return Err(Error::arg(
                    name,
                    format!("surface degree must be <= {MAX_SURFACE_DEGREE}, got {}", b.degree()),
                ));
            }
        }
        let (nu, nv) = (bu.len(), bv.len());
        if q.len() != nu * nv {
            return Err(Error::arg("grid", format!("expected {nu} × {nv} control points, got {}", q.len())));
        }
        if let Some(i) = q.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::arg("grid", format!("must be finite, grid[{}, {}] = {:?}", i / nv, i % nv, q[i])));
        }
        if let Some(c) = &cloth {
            error::non_negative("cloth.stretch", c.stretch)?;
            error::non_negative("cloth.shear", c.shear)?;
            error::non_negative("cloth.bend", c.bend)?;
            if c.samples == 0 || c.samples > 16 {
                return Err(Error::arg("cloth.samples", format!("must be in 1..=16, got {}", c.samples)));
            }
        }
        let g = [bu.gram(0, 0), bv.gram(0, 0)];
        let chol = [
            BandCholesky::new(&g[0]).ok_or_else(|| Error::arg("grid", "singular mass matrix along u"))?,
            BandCholesky::new(&g[1]).ok_or_else(|| Error::arg("grid", "singular mass matrix along v"))?,
        ];
        let (iu, iv) = (bu.integrals(), bv.integrals());
        let integrals = iu.iter().flat_map(|a| iv.iter().map(move |b| a * b)).collect();
        let mut s = Surface {
            k1: [bu.gram(1, 1), bv.gram(1, 1)],
            k2: [bu.gram(2, 2), bv.gram(2, 2)],
            g,
            chol,
            integrals,
            qd: vec![[0.0; 3]; q.len()],
            q,
            bu,
            bv,
            params,
            cloth: None,
            material: None,
            mass_band: None,
        };
        s.cloth = cloth.map(|c| Cloth::new(&s.bu, &s.bv, &s.q, c));
        Ok(s)
    }

    /// A surface with a physical material (issue 14, `force::material::surface`): the rest
    /// shape is `q`; the mass comes from `mass` over the rest area (the `mass` field of
    /// `params` is replaced by the total `ρ A₀`); the paper's `stretch`, `bend` and `cloth` of
    /// `params` act in addition.
    pub fn with_material(
        bu: Basis,
        bv: Basis,
        q: Vec<[f64; 3]>,
        params: SurfaceParams,
        cloth: Option<ClothParams>,
        mass: MassSpec,
        material: SurfaceMaterialParams,
    ) -> Result<Self> {
        let mut s = Surface::new(bu, bv, q, SurfaceParams { mass: 1.0, ..params }, cloth)?;
        let probe = SurfaceMaterial::new(&s.bu, &s.bv, &s.q, SurfaceMaterialParams { density: 1.0, ..material })?;
        let area = probe.rest_area();
        let density = match mass {
            MassSpec::Density(d) => error::positive("density", d)?,
            MassSpec::Total(m) => error::positive("mass", m)? / area,
        };
        let mat = SurfaceMaterial::new(&s.bu, &s.bv, &s.q, SurfaceMaterialParams { density, ..material })?;
        let (mband, int) = mat.mass(s.len());
        let llt = BandCholesky::new(&mband).ok_or_else(|| Error::arg("grid", "the mass matrix is singular"))?;
        s.mass_band = Some((mband, llt));
        // Gravity acts as `m g ∫ b_i`: with m = ρ A₀, `∫ b_i` becomes `∫ b_i dA₀ / A₀`.
        s.integrals = int.iter().map(|v| v / area).collect();
        s.params.mass = density * area;
        s.material = Some(mat);
        Ok(s)
    }

    /// The material's parameters, if the surface has one.
    pub fn material(&self) -> Option<&SurfaceMaterialParams> {
        self.material.as_ref().map(|m| &m.params)
    }

    /// Rest area `∫ dA₀` (m²) of a material surface.
    pub fn rest_area(&self) -> Option<f64> {
        self.material.as_ref().map(SurfaceMaterial::rest_area)
    }

    /// `(nu, nv)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.bu.len(), self.bv.len())
    }
    /// Number of control points `nu · nv`.
    pub fn len(&self) -> usize {
        self.q.len()
    }
    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
    /// The bases along `u` and `v`.
    pub fn bases(&self) -> (&Basis, &Basis) {
        (&self.bu, &self.bv)
    }
    /// Physical parameters.
    pub fn params(&self) -> SurfaceParams {
        self.params
    }
    /// Cloth spring parameters, if any.
    pub fn cloth_params(&self) -> Option<ClothParams> {
        self.cloth.as_ref().map(|c| c.params)
    }
    /// Control points, `(nu · nv, 3)` row by row.
    pub fn control_points(&self) -> &[[f64; 3]] {
        &self.q
    }
    /// Velocities, `(nu · nv, 3)`.
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.qd
    }
    /// Change stretch, bend and damping.
    pub fn set_params(&mut self, stretch: f64, bend: f64, damping: f64) -> Result<()> {
        error::non_negative("stretch", stretch)?;
        error::non_negative("bend", bend)?;
        error::non_negative("damping", damping)?;
        self.params = SurfaceParams { stretch, bend, damping, ..self.params };
        Ok(())
    }
    /// Replace control points or velocities (`which`); all-or-nothing.
    pub fn set_state(&mut self, which: &str, x: &[[f64; 3]]) -> Result<()> {
        if x.len() != self.q.len() {
            let (nu, nv) = self.shape();
            return Err(Error::arg(which, format!("expected shape ({nu}, {nv}, 3), got {} points", x.len())));
        }
        if x.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::arg(which, "must be finite"));
        }
        match which {
            "velocities" => self.qd.copy_from_slice(x),
            _ => self.q.copy_from_slice(x),
        }
        Ok(())
    }

    /// `∂^{ku+kv} P / ∂u^{ku} ∂v^{kv}` at `(u, v)`.
    pub fn eval(&self, u: f64, v: f64, ku: usize, kv: usize) -> [f64; 3] {
        let (eu, ev) = (self.bu.eval(u, ku), self.bv.eval(v, kv));
        self.combine(&eu, ku, &ev, kv, &self.q)
    }

    /// `Σ_ij eu.d[ku][i] ev.d[kv][j] x_(first_u + i, first_v + j)`.
    pub fn combine(&self, eu: &BasisEval, ku: usize, ev: &BasisEval, kv: usize, x: &[[f64; 3]]) -> [f64; 3] {
        let nv = self.bv.len();
        let mut out = [0.0; 3];
        for i in 0..eu.len {
            let row = &x[(eu.first + i) * nv..];
            let mut acc = [0.0; 3];
            for j in 0..ev.len {
                let b = ev.d[kv][j];
                let p = &row[ev.first + j];
                acc[0] += b * p[0];
                acc[1] += b * p[1];
                acc[2] += b * p[2];
            }
            let a = eu.d[ku][i];
            out[0] += a * acc[0];
            out[1] += a * acc[1];
            out[2] += a * acc[2];
        }
        out
    }

    /// The unit normal `P_u × P_v / |P_u × P_v|` at `(u, v)` (`None` where it degenerates).
    pub fn normal(&self, u: f64, v: f64) -> Option<[f64; 3]> {
        let (a, b) = (self.eval(u, v, 1, 0), self.eval(u, v, 0, 1));
        let n = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let l = norm(n);
        (l > 0.0 && l.is_finite()).then(|| [n[0] / l, n[1] / l, n[2] / l])
    }

    /// The parameters `(u, v)` of the surface point closest to `target` (grid search, then Newton).
    pub fn closest_parameter(&self, target: [f64; 3]) -> [f64; 2] {
        let d2 = |u: f64, v: f64| {
            let p = self.eval(u, v, 0, 0);
            (0..3).map(|k| (p[k] - target[k]).powi(2)).sum::<f64>()
        };
        let (mu, mv) = (16 * self.bu.spans(), 16 * self.bv.spans());
        let mut best = ([0.0, 0.0], f64::INFINITY);
        for a in 0..=mu {
            for b in 0..=mv {
                let (u, v) = (a as f64 / mu as f64, b as f64 / mv as f64);
                let d = d2(u, v);
                if d < best.1 {
                    best = ([u, v], d);
                }
            }
        }
        // Gauss–Newton on P(u, v) ≈ target.
        let [mut u, mut v] = best.0;
        for _ in 0..20 {
            let r = sub(self.eval(u, v, 0, 0), target);
            let (pu, pv) = (self.eval(u, v, 1, 0), self.eval(u, v, 0, 1));
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let (a, b, c) = (dot(pu, pu), dot(pu, pv), dot(pv, pv));
            let det = a * c - b * b;
            if det.abs() < 1e-300 {
                break;
            }
            let (gu, gv) = (dot(pu, r), dot(pv, r));
            let du = (c * gu - b * gv) / det;
            let dv = (a * gv - b * gu) / det;
            let (nu_, nv_) = ((u - du).clamp(0.0, 1.0), (v - dv).clamp(0.0, 1.0));
            if (nu_ - u).abs() + (nv_ - v).abs() < 1e-15 {
                break;
            }
            u = nu_;
            v = nv_;
        }
        if d2(u, v) <= best.1 {
            [u, v]
        } else {
            best.0
        }
    }
}

#[cfg(test)]
mod tests;
