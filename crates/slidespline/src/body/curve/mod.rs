//! A spline curve body: control points, velocities, mass and stiffness (paper §3.2).

use crate::basis::Basis;
use crate::error::{self, Error, Result};
use crate::force::material::{Material, MaterialParams};
use crate::force::springs::{SpringParams, Springs};
use crate::math::band::Band;
use crate::math::block_band::BlockBand;
use factor::MassFactor;

/// Physical parameters of a curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveParams {
    /// Total mass `m` (kg), spread along `s` (eq. 4–6).
    pub mass: f64,
    /// Weight `α` of `½ α ∫ |P'|² ds`.
    pub stretch: f64,
    /// Weight `β` of `½ β ∫ |P''|² ds`.
    pub bend: f64,
    /// Viscous damping `γ` of the force `−γ M q̇` (1/s).
    pub damping: f64,
}

impl CurveParams {
    /// Validate every field, naming the one at fault.
    pub fn validate(&self) -> Result<()> {
        error::positive("mass", self.mass)?;
        error::non_negative("stretch", self.stretch)?;
        error::non_negative("bend", self.bend)?;
        error::non_negative("damping", self.damping)?;
        Ok(())
    }
}

/// A curve `P(s) = Σ q_i b_i(s)` with its constant mass and stiffness matrices.
pub struct Curve {
    pub(crate) basis: Basis,
    pub(crate) params: CurveParams,
    /// Control points `q`, shape `(n, 3)`.
    pub(crate) q: Vec<[f64; 3]>,
    /// Velocities `q̇`, shape `(n, 3)`.
    pub(crate) qd: Vec<[f64; 3]>,
    /// Mass matrix `M_ij = m ∫ b_i b_j ds` (eq. 6), `(n, n)` band.
    pub(crate) mass: Band,
    /// `∫ b_i' b_j'` and `∫ b_i'' b_j''`, `(n, n)` bands.
    k1: Band,
    k2: Band,
    /// `α K1 + β K2`.
    pub(crate) stiffness: Band,
    /// `M` factored: once without kinks, updated in `O(c p³)` when kinks move ([`factor`]).
    pub(crate) mass_llt: MassFactor,
    /// `∫ b_i ds`, `(n,)`: gravity acts as `m g ∫ b_i ds`.
    pub(crate) integrals: Vec<f64>,
    pub(crate) springs: Option<Springs>,
    /// A physical material (rest shape = initial shape), if the curve has one.
    pub(crate) material: Option<Material>,
    /// Knot vector given at creation (B-splines), rescaled to `[0, 1]`: the basis without kinks.
    base_knots: Option<Vec<f64>>,
    /// Parameters of the knots of multiplicity `p` that follow the rings (issue 15), increasing.
    pub(crate) kinks: Vec<f64>,
    /// `k1`, `k2`, `stiffness` belong to an older basis (kinks moved while α = β = 0).
    k_stale: bool,
    /// First replaced interior knot of each kink (for the hysteresis of [`Curve::kinked_knots`]).
    windows: Vec<usize>,
    /// Index in the knot vector of the first of the `p` copies of each kink.
    kink_at: Vec<usize>,
}

/// How the mass of a material curve is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MassSpec {
    /// Linear density `ρA` (kg/m of rest arc length).
    Density(f64),
    /// Total mass (kg), spread with a uniform density along the rest arc length.
    Total(f64),
}

impl Curve {
    /// A curve on `basis` through control points `q` at rest.
    pub fn new(basis: Basis, q: Vec<[f64; 3]>, params: CurveParams, springs: Option<SpringParams>) -> Result<Self> {
        params.validate()?;
        if q.len() != basis.len() {
            return Err(Error::arg("points", format!("expected {} control points, got {}", basis.len(), q.len())));
        }
        if let Some(i) = q.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(Error::arg("points", format!("must be finite, points[{i}] = {:?}", q[i])));
        }
        if let Some(sp) = &springs {
            error::non_negative("springs.stretch", sp.stretch)?;
            error::non_negative("springs.bend", sp.bend)?;
            if sp.samples == 0 || sp.samples > 64 {
                return Err(Error::arg("springs.samples", format!("must be in 1..=64, got {}", sp.samples)));
            }
        }
        let g = basis.gram(0, 0);
        let mass = Band::combine(params.mass, &g, 0.0, &g);
        let k1 = basis.gram(1, 1);
        let k2 = basis.gram(2, 2);
        let stiffness = Band::combine(params.stretch, &k1, params.bend, &k2);
        let mass_llt = MassFactor::band(&mass).ok_or_else(|| Error::arg("points", "the mass matrix is singular"))?;
        let springs = springs.map(|sp| Springs::new(&basis, &q, sp));
        let n = q.len();
        Ok(Curve {
            base_knots: basis.knots().map(|k| k.to_vec()),
            kinks: Vec::new(),
            windows: Vec::new(),
            kink_at: Vec::new(),
            k_stale: false,
            integrals: basis.integrals(),
            basis,
            params,
            qd: vec![[0.0; 3]; n],
            q,
            mass,
            k1,
            k2,
            stiffness,
            mass_llt,
            springs,
            material: None,
        })
    }

    /// A curve with a physical material (issue 14, [`crate::force::material`]): the rest shape
    /// is `q`; the mass comes from `mass` along the rest arc length (the `mass` field of
    /// `params` is replaced by the total); the paper's `stretch`, `bend` and `springs` of
    /// `params` act in addition.
    pub fn with_material(
        basis: Basis,
        q: Vec<[f64; 3]>,
        params: CurveParams,
        springs: Option<SpringParams>,
        mass: MassSpec,
        material: MaterialParams,
    ) -> Result<Self> {
        let probe = MaterialParams { density: 1.0, ..material };
        let mut c = Curve::new(basis, q, CurveParams { mass: 1.0, ..params }, springs)?;
        let rest = Material::new(&c.basis, &c.q, probe)?;
        let length = rest.rest_length();
        let density = match mass {
            MassSpec::Density(d) => error::positive("density", d)?,
            MassSpec::Total(m) => error::positive("mass", m)? / length,
        };
        let mat = Material::new(&c.basis, &c.q, MaterialParams { density, ..material })?;
        let (mband, int) = mat.mass(c.len());
        c.mass_llt = MassFactor::band(&mband).ok_or_else(|| Error::arg("points", "the mass matrix is singular"))?;
        c.mass = mband;
        // Gravity acts as `m g ∫ b_i`: with m the total mass, `∫ b_i` becomes `∫ b_i ℓ₀ ds / L₀`.
        c.integrals = int.iter().map(|v| v / length).collect();
        c.params.mass = density * length;
        c.material = Some(mat);
        Ok(c)
    }

    /// The material, if the curve has one.
    pub fn material(&self) -> Option<&MaterialParams> {
        self.material.as_ref().map(|m| &m.params)
    }

    /// The spline basis.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }
    /// Number of control points.
    pub fn len(&self) -> usize {
        self.q.len()
    }
    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
    /// Physical parameters.
    pub fn params(&self) -> CurveParams {
        self.params
    }
    /// Spring parameters, if the curve has springs.
    pub fn spring_params(&self) -> Option<SpringParams> {
        self.springs.as_ref().map(|s| s.params)
    }
    /// Control points `(n, 3)`.
    pub fn control_points(&self) -> &[[f64; 3]] {
        &self.q
    }
    /// Velocities `(n, 3)`.
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.qd
    }

    /// Change stretch, bend and damping (the mass is fixed at creation).
    pub fn set_params(&mut self, stretch: f64, bend: f64, damping: f64) -> Result<()> {
        let p = CurveParams { stretch, bend, damping, ..self.params };
        p.validate()?;
        self.params = p;
        if self.k_stale {
            self.k1 = self.basis.gram(1, 1);
            self.k2 = self.basis.gram(2, 2);
            self.k_stale = false;
        }
        self.stiffness = Band::combine(stretch, &self.k1, bend, &self.k2);
        Ok(())
    }

    /// Replace control points (`which` = "control_points") or velocities; all-or-nothing.
    pub fn set_state(&mut self, which: &str, x: &[[f64; 3]]) -> Result<()> {
        if x.len() != self.q.len() {
            return Err(Error::arg(which, format!("expected shape ({}, 3), got ({}, 3)", self.q.len(), x.len())));
        }
        if let Some(i) = x.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::arg(which, format!("must be finite, row {i} = {:?}", x[i])));
        }
        match which {
            "velocities" => self.qd.copy_from_slice(x),
            _ => self.q.copy_from_slice(x),
        }
        Ok(())
    }

    /// `d^k P / ds^k` at `s`.
    pub fn eval(&self, s: f64, k: usize) -> [f64; 3] {
        self.basis.eval(s, k).combine(k, &self.q)
    }

    /// Generalised forces `B` (right-hand side of eq. 2) without constraints and without
    /// damping, into `f` `(n, 3)`: gravity `m g ∫ b_i`, elastic `−(α K1 + β K2) q`, springs.
    ///
    /// Damping `−γ M q̇` is left to the solver: its acceleration is exactly `−γ q̇`, which the
    /// Schur path adds without a product by `M`; the KKT path adds `−γ M q̇` to its right-hand side.
    pub(crate) fn forces(&self, gravity: [f64; 3], f: &mut [[f64; 3]], scratch: &mut [Vec<[f64; 3]>; 2]) {
        self.forces_with(gravity, f, scratch, None);
    }

    /// `B` as [`Curve::forces`] and, in the same pass over the material's quadrature points,
    /// the matrix of the linearly implicit step `H = (1 + hγ) M ⊗ I₃ + h² K` into `out`
    /// (its lower triangle, `3 × 3` blocks), with `K = (α K1 + β K2) ⊗ I₃` plus the
    /// material's and the discrete springs' projected Hessians (`force::material`,
    /// `force::springs`). Block half-bandwidth: the degree, or the springs' reach.
    pub(crate) fn forces_and_implicit_matrix(
        &self,
        gravity: [f64; 3],
        f: &mut [[f64; 3]],
        scratch: &mut [Vec<[f64; 3]>; 2],
        h: f64,
        out: &mut BlockBand,
    ) {
        let (n, p) = (self.len(), self.basis.degree());
        out.reset(n, self.springs.as_ref().map_or(p, |sp| sp.reach().max(p)));
        let cm = 1.0 + h * self.params.damping;
        let h2 = h * h;
        for i in 0..n {
            for j in i.saturating_sub(p)..=i {
                out.add_scalar_block(i, j, cm * self.mass.get(i, j) + h2 * self.stiffness.get(i, j));
            }
        }
        if let Some(sp) = &self.springs {
            sp.add_hessian(&self.q, h2, out);
        }
        self.forces_with(gravity, f, scratch, Some((h2, out)));
    }

    /// Whether the implicit step needs a `3n × 3n` `H` for this curve: a material, or springs
    /// linearised with their projected Hessian (`exact_springs`: Newton iterations; both couple
    /// the axes). The linearly implicit step takes the springs' separable bound instead
    /// ([`Curve::implicit_separable_band`]).
    pub(crate) fn couples_axes(&self, exact_springs: bool) -> bool {
        self.material.is_some()
            || (exact_springs
                && self.springs.as_ref().is_some_and(|sp| sp.params.stretch > 0.0 || sp.params.bend > 0.0))
    }

    /// `ω̃₁² = vᵀ K̄ v / vᵀ M v` on the half-sine `v_i = sin(π i/(n − 1))`: the springs'
    /// separable bound's stiffness over the mass on (an upper estimate of) the slowest
    /// transverse mode (`None` without springs). The bound adds the damping `h (K̄ − K)` to the
    /// linearly implicit step, at most `h ω̃₁²` (1/s) on that mode (`integrator::implicit`).
    pub(crate) fn spring_bound_rate(&self) -> Option<f64> {
        let sp = self.springs.as_ref().filter(|sp| sp.params.stretch > 0.0 || sp.params.bend > 0.0)?;
        let n = self.len();
        let v: Vec<f64> = (0..n).map(|i| (std::f64::consts::PI * i as f64 / (n.max(2) - 1) as f64).sin()).collect();
        let p = self.basis.degree();
        let mut vmv = 0.0;
        for i in 0..n {
            for j in i.saturating_sub(p)..(i + p + 1).min(n) {
                vmv += v[i] * self.mass.get(i, j) * v[j];
            }
        }
        Some(sp.bound_quadratic(&v) / vmv)
    }

    /// `H = (1 + hγ) M + h² (α K1 + β K2 + K̄)`, the `n × n` matrix of the linearly implicit
    /// step of a curve without material (the same on x, y and z), with `K̄` the springs'
    /// constant separable bound ([`Springs::add_bound`]; none without springs). Constant while
    /// `(h, γ, α, β)` and the basis (kinks) do not change: factored once and reused.
    pub(crate) fn implicit_separable_band(&self, h: f64) -> Band {
        let cm = 1.0 + h * self.params.damping;
        match &self.springs {
            Some(sp) if sp.params.stretch > 0.0 || sp.params.bend > 0.0 => {
                let (n, p) = (self.len(), self.basis.degree());
                let mut hb = Band::zeros(n, sp.reach().max(p));
                for i in 0..n {
                    for j in i.saturating_sub(p)..(i + p + 1).min(n) {
                        hb.add(i, j, cm * self.mass.get(i, j) + h * h * self.stiffness.get(i, j));
                    }
                }
                sp.add_bound(h * h, &mut hb);
                hb
            }
            _ => Band::combine(cm, &self.mass, h * h, &self.stiffness),
        }
    }

    fn forces_with(
        &self,
        gravity: [f64; 3],
        f: &mut [[f64; 3]],
        scratch: &mut [Vec<[f64; 3]>; 2],
        hessian: Option<(f64, &mut BlockBand)>,
    ) {
        let [pts, fk] = scratch;
        if self.params.stretch > 0.0 || self.params.bend > 0.0 {
            self.stiffness.mul3(&self.q, f);
        } else {
            f.iter_mut().for_each(|x| *x = [0.0; 3]);
        }
        let m = self.params.mass;
        for (fi, int) in f.iter_mut().zip(&self.integrals) {
            for x in 0..3 {
                fi[x] = m * int * gravity[x] - fi[x];
            }
        }
        if let Some(sp) = &self.springs {
            sp.add_forces(&self.q, f, pts, fk);
        }
        if let Some(mat) = &self.material {
            match hessian {
                Some((scale, out)) => mat.add_forces_and_hessian(&self.q, f, scale, out),
                None => mat.add_forces(&self.q, f),
            }
        }
    }

    /// Add the damping force `−γ M q̇` to `f`, using `tmp` `(n, 3)` as scratch.
    pub(crate) fn add_damping_force(&self, f: &mut [[f64; 3]], tmp: &mut Vec<[f64; 3]>) {
        let g = self.params.damping;
        if g == 0.0 {
            return;
        }
        tmp.resize(self.len(), [0.0; 3]);
        self.mass.mul3(&self.qd, tmp);
        for (fi, t) in f.iter_mut().zip(tmp.iter()) {
            for x in 0..3 {
                fi[x] -= g * t[x];
            }
        }
    }

    /// Kinetic energy `½ Σ q̇ᵀ M q̇`.
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass.quad3(&self.qd)
    }
    /// Gravity potential `−m g · ∫ P ds`.
    pub fn gravity_energy(&self, gravity: [f64; 3]) -> f64 {
        let m = self.params.mass;
        -self
            .q
            .iter()
            .zip(&self.integrals)
            .map(|(p, int)| m * int * (p[0] * gravity[0] + p[1] * gravity[1] + p[2] * gravity[2]))
            .sum::<f64>()
    }
    /// Variational energy `½ α ∫|P'|² + ½ β ∫|P''|²`, plus the material's stretch and bending.
    pub fn elastic_energy(&self) -> f64 {
        0.5 * self.stiffness.quad3(&self.q) + self.material.as_ref().map_or(0.0, |m| m.energy(&self.q))
    }
    /// Energy of the discrete springs.
    pub fn spring_energy(&self) -> f64 {
        self.springs.as_ref().map_or(0.0, |s| s.energy(&self.q))
    }

    /// Arc length `∫ |P'| ds` (Gauss–Legendre, 8 points per span).
    pub fn length(&self) -> f64 {
        let (x, w) = crate::basis::gauss_legendre(8);
        let b = self.basis.breaks();
        let mut total = 0.0;
        for span in 0..self.basis.spans() {
            let half = 0.5 * (b[span + 1] - b[span]);
            for (xi, wi) in x.iter().zip(&w) {
                let s = b[span] + half * (xi + 1.0);
                let d = self.basis.eval_in_span(span, s, 1).combine(1, &self.q);
                total += wi * half * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            }
        }
        total
    }

    /// The parameter of the curve point closest to `target` (dense sampling, then Newton).
    pub fn closest_parameter(&self, target: [f64; 3]) -> f64 {
        let dist2 = |s: f64| {
            let p = self.eval(s, 0);
            (0..3).map(|x| (p[x] - target[x]).powi(2)).sum::<f64>()
        };
        let samples = 32 * self.basis.spans();
        let mut best = 0.0;
        let mut best_d = f64::INFINITY;
        for k in 0..=samples {
            let s = k as f64 / samples as f64;
            let d = dist2(s);
            if d < best_d {
                best = s;
                best_d = d;
            }
        }
        // Newton on f(s) = (P(s) − target)·P'(s) = 0, kept inside [0, 1].
        let mut s = best;
        for _ in 0..20 {
            let e = self.basis.eval(s, 2);
            let (p, d1, d2) = (e.combine(0, &self.q), e.combine(1, &self.q), e.combine(2, &self.q));
            let r = [p[0] - target[0], p[1] - target[1], p[2] - target[2]];
            let f = r[0] * d1[0] + r[1] * d1[1] + r[2] * d1[2];
            let df = d1.iter().map(|v| v * v).sum::<f64>() + r[0] * d2[0] + r[1] * d2[1] + r[2] * d2[2];
            if df <= 0.0 {
                break;
            }
            let next = (s - f / df).clamp(0.0, 1.0);
            if (next - s).abs() < 1e-15 {
                break;
            }
            s = next;
        }
        if dist2(s) <= best_d {
            s
        } else {
            best
        }
    }
}

mod factor;
mod kink;
#[cfg(test)]
mod kink_material_tests;
mod kink_move;
#[cfg(test)]
mod kink_tests;
pub(crate) use kink::KINK_SNAP;
