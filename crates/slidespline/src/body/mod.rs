//! A body of the world: a curve or a surface. The solver sees only what is common to
//! both: control points, forces, the mass matrix (solve, diagonal, entries) and the
//! weights of a constraint term.

pub mod curve;
pub mod surface;

use crate::basis::MAX_DERIV;
use crate::error::{Error, Result};
use crate::term::{param_value, BodyId, FreeVarId, FreeVars, Param, Term};
pub(crate) use curve::KINK_SNAP;
pub use curve::{Curve, CurveParams, MassSpec};
pub use surface::{ClothParams, Surface, SurfaceParams};

/// Most weights one term can have: a bi-quintic surface point (6 × 6).
pub const MAX_TERM: usize = 36;

/// The weights `w_i` of one term on control points `idx[..len]` of `body`.
#[derive(Clone, Copy, Debug)]
pub struct TermData {
    /// The body.
    pub body: BodyId,
    /// Number of weights.
    pub len: usize,
    /// Control point indices.
    pub idx: [usize; MAX_TERM],
    /// Weights.
    pub w: [f64; MAX_TERM],
}

/// A term evaluated at the current state, with what eq. 10 needs of its free parameters.
#[derive(Clone, Copy, Debug)]
pub struct TermEval {
    /// Weights of `V = Σ w_i q_i`.
    pub data: TermData,
    /// `V` and `Σ w_i q̇_i`.
    pub value: [f64; 3],
    /// See above.
    pub vel: [f64; 3],
    /// Free variable of each parameter slot (`s`, or `u` and `v`).
    pub free: [Option<FreeVarId>; 2],
    /// `∂V/∂σ_k`.
    pub dv: [[f64; 3]; 2],
    /// `Σ_i q̇_i ∂w_i/∂σ_k`.
    pub dvd: [[f64; 3]; 2],
    /// `∂²V/∂σ_k∂σ_l`.
    pub d2v: [[[f64; 3]; 2]; 2],
}

/// Scratch buffers of the force computations.
#[derive(Default)]
pub struct Scratch {
    pub(crate) points: [Vec<[f64; 3]>; 2],
    pub(crate) flat: Vec<f64>,
}

/// A curve or a surface.
pub enum Body {
    /// See [`Curve`].
    Curve(Box<Curve>),
    /// See [`Surface`] .
    Surface(Box<Surface>),
}

impl Body {
    /// Number of control points.
    pub fn len(&self) -> usize {
        match self {
            Body::Curve(c) => c.len(),
            Body::Surface(s) => s.len(),
        }
    }
    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `"curve"` or `"surface"`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Body::Curve(_) => "curve",
            Body::Surface(_) => "surface",
        }
    }
    /// Control points `(n, 3)`.
    pub fn q(&self) -> &[[f64; 3]] {
        match self {
            Body::Curve(c) => &c.q,
            Body::Surface(s) => &s.q,
        }
    }
    /// Velocities `(n, 3)`.
    pub fn qd(&self) -> &[[f64; 3]] {
        match self {
            Body::Curve(c) => &c.qd,
            Body::Surface(s) => &s.qd,
        }
    }
    pub(crate) fn state_mut(&mut self) -> (&mut Vec<[f64; 3]>, &mut Vec<[f64; 3]>) {
        match self {
            Body::Curve(c) => (&mut c.q, &mut c.qd),
            Body::Surface(s) => (&mut s.q, &mut s.qd),
        }
    }
    /// Damping `γ`.
    pub fn damping(&self) -> f64 {
        match self {
            Body::Curve(c) => c.params.damping,
            Body::Surface(s) => s.params.damping,
        }
    }
    pub(crate) fn forces(&self, gravity: [f64; 3], f: &mut [[f64; 3]], scratch: &mut Scratch) {
        match self {
            Body::Curve(c) => c.forces(gravity, f, &mut scratch.points),
            Body::Surface(s) => s.forces(gravity, f, &mut scratch.flat),
        }
    }
    pub(crate) fn add_damping_force(&self, f: &mut [[f64; 3]], scratch: &mut Scratch) {
        match self {
            Body::Curve(c) => c.add_damping_force(f, &mut scratch.points[0]),
            Body::Surface(s) => s.add_damping_force(f, &mut scratch.flat),
        }
    }
    pub(crate) fn mass_solve_rows(&self, b: &mut [f64], k: usize) {
        match self {
            Body::Curve(c) => c.mass_llt.solve_rows_in_place(b, k),
            Body::Surface(s) => s.mass_solve_rows(b, k),
        }
    }
    /// `out = M x` (the same mass matrix on x, y and z).
    pub(crate) fn mass_mul3(&self, x: &[[f64; 3]], out: &mut [[f64; 3]], scratch: &mut Scratch) {
        match self {
            Body::Curve(c) => c.mass.mul3(x, out),
            Body::Surface(s) => s.mass_mul(x, out, &mut scratch.flat),
        }
    }
    /// `B` as [`Body::forces`] and the matrix of the linearly implicit step
    /// `(1 + hγ) M ⊗ I₃ + h² K` into `out` (see [`Curve::forces_and_implicit_matrix`]): for
    /// curves and material surfaces (a surface without material has a separable `H`, factored
    /// by its mass matrix's Kronecker factors; it only gets its forces here).
    pub(crate) fn forces_and_implicit_matrix(
        &self,
        gravity: [f64; 3],
        f: &mut [[f64; 3]],
        scratch: &mut Scratch,
        h: f64,
        out: &mut crate::math::block_band::BlockBand,
    ) {
        match self {
            Body::Curve(c) => c.forces_and_implicit_matrix(gravity, f, &mut scratch.points, h, out),
            Body::Surface(s) => s.forces_and_implicit_matrix(gravity, f, &mut scratch.flat, h, out),
        }
    }
    /// `out = K x` for the paper's constant stiffness (`α K1 + β K2` of a curve, the membrane
    /// and thin plate of a surface), the same on x, y and z.
    pub(crate) fn stiffness_mul3(&self, x: &[[f64; 3]], out: &mut [[f64; 3]], scratch: &mut Scratch) {
        match self {
            Body::Curve(c) => c.stiffness.mul3(x, out),
            Body::Surface(s) => s.stiffness_mul(x, out, &mut scratch.flat),
        }
    }
    pub(crate) fn mass_diag(&self, i: usize) -> f64 {
        match self {
            Body::Curve(c) => c.mass.get(i, i),
            Body::Surface(s) => s.mass_diag(i),
        }
    }
    pub(crate) fn mass_upper_triplets(&self) -> Vec<(usize, usize, f64)> {
        match self {
            Body::Curve(c) => c.mass.upper_triplets().collect(),
            Body::Surface(s) => s.mass_upper_triplets(),
        }
    }
    /// `(kinetic, gravity, elastic, springs)` energies.
    pub fn energies(&self, g: [f64; 3]) -> [f64; 4] {
        match self {
            Body::Curve(c) => [c.kinetic_energy(), c.gravity_energy(g), c.elastic_energy(), c.spring_energy()],
            Body::Surface(s) => [s.kinetic_energy(), s.gravity_energy(g), s.elastic_energy(), s.spring_energy()],
        }
    }

    /// The value `∂^order P` of a term at the current state (for residuals).
    pub fn term_value(&self, t: &Term, free: &FreeVars) -> [f64; 3] {
        if let Param::Control(i) = t.param[0] {
            return self.q()[i];
        }
        let (a, _) = param_value(t.param[0], free);
        match self {
            Body::Curve(c) => c.eval(a, t.order[0]),
            Body::Surface(s) => s.eval(a, param_value(t.param[1], free).0, t.order[0], t.order[1]),
        }
    }

    /// Evaluate a term: weights, value and the derivatives along its free parameters (eq. 10).
    pub fn eval_term(&self, t: &Term, free: &FreeVars) -> TermEval {
        self.eval_term_near(t, free, &mut 0)
    }

    /// [`Body::eval_term`] with a curve's span guessed from `span` (last step's, updated:
    /// [`crate::basis::Basis::span_near`]), the same result.
    pub fn eval_term_near(&self, t: &Term, free: &FreeVars, span: &mut usize) -> TermEval {
        let mut out = TermEval {
            data: TermData { body: t.body, len: 0, idx: [0; MAX_TERM], w: [0.0; MAX_TERM] },
            value: [0.0; 3],
            vel: [0.0; 3],
            free: [None, None],
            dv: [[0.0; 3]; 2],
            dvd: [[0.0; 3]; 2],
            d2v: [[[0.0; 3]; 2]; 2],
        };
        if let Param::Control(i) = t.param[0] {
            out.data.len = 1;
            out.data.idx[0] = i;
            out.data.w[0] = 1.0;
            out.value = self.q()[i];
            out.vel = self.qd()[i];
            return out;
        }
        match self {
            Body::Curve(c) => {
                let (s, f) = param_value(t.param[0], free);
                let k = t.order[0];
                let sc = s.clamp(0.0, 1.0);
                *span = c.basis.span_near(sc, *span);
                let e = c.basis.eval_in_span(*span, sc, (k + 2).min(MAX_DERIV));
                out.data.len = e.len;
                for j in 0..e.len {
                    out.data.idx[j] = e.first + j;
                    out.data.w[j] = e.d[k][j];
                }
                out.value = e.combine(k, &c.q);
                out.vel = e.combine(k, &c.qd);
                if f.is_some() {
                    out.free[0] = f;
                    out.dv[0] = e.combine(k + 1, &c.q);
                    out.dvd[0] = e.combine(k + 1, &c.qd);
                    out.d2v[0][0] = e.combine(k + 2, &c.q);
                    // At a kink knot (issue 15) the one-sided derivatives differ: the free
                    // parameter moves along their mean, so that a frictionless ring is at rest
                    // when the tensions on its two sides are equal, R·(t⁻ + t⁺) = 0.
                    if let Some(other) = c.kink_other_span(s) {
                        let l = c.basis.eval_in_span(other, s, (k + 2).min(MAX_DERIV));
                        let mean =
                            |a: [f64; 3], b: [f64; 3]| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])];
                        out.dv[0] = mean(out.dv[0], l.combine(k + 1, &c.q));
                        out.dvd[0] = mean(out.dvd[0], l.combine(k + 1, &c.qd));
                        out.d2v[0][0] = mean(out.d2v[0][0], l.combine(k + 2, &c.q));
                    }
                }
            }
            Body::Surface(s) => {
                let ((u, fu), (v, fv)) = (param_value(t.param[0], free), param_value(t.param[1], free));
                let (ku, kv) = (t.order[0], t.order[1]);
                let (eu, ev) = (s.bu.eval(u, (ku + 2).min(MAX_DERIV)), s.bv.eval(v, (kv + 2).min(MAX_DERIV)));
                let nv = s.bv.len();
                out.data.len = eu.len * ev.len;
                for i in 0..eu.len {
                    for j in 0..ev.len {
                        out.data.idx[i * ev.len + j] = (eu.first + i) * nv + ev.first + j;
                        out.data.w[i * ev.len + j] = eu.d[ku][i] * ev.d[kv][j];
                    }
                }
                let at = |a: usize, b: usize, x: &[[f64; 3]]| s.combine(&eu, a, &ev, b, x);
                out.value = at(ku, kv, &s.q);
                out.vel = at(ku, kv, &s.qd);
                out.free = [fu, fv];
                out.dv = [at(ku + 1, kv, &s.q), at(ku, kv + 1, &s.q)];
                out.dvd = [at(ku + 1, kv, &s.qd), at(ku, kv + 1, &s.qd)];
                let uv = at(ku + 1, kv + 1, &s.q);
                out.d2v = [[at(ku + 2, kv, &s.q), uv], [uv, at(ku, kv + 2, &s.q)]];
            }
        }
        out
    }
}

/// The bodies of a world, addressed by [`BodyId`].
#[derive(Default)]
pub struct BodySet {
    bodies: Vec<Body>,
}

impl BodySet {
    /// Add a body; returns its id.
    pub fn push(&mut self, body: Body) -> BodyId {
        self.bodies.push(body);
        BodyId::new(self.bodies.len() - 1)
    }
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }
    /// Whether there is no body.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }
    /// Every body, in id order.
    pub fn as_slice(&self) -> &[Body] {
        &self.bodies
    }
    pub(crate) fn as_mut_slice(&mut self) -> &mut [Body] {
        &mut self.bodies
    }
    /// Total number of control points.
    pub fn point_count(&self) -> usize {
        self.bodies.iter().map(Body::len).sum()
    }
    /// A body by id.
    pub fn get(&self, id: BodyId) -> Result<&Body> {
        self.bodies.get(id.index()).ok_or_else(|| unknown(id))
    }
    /// A curve by id.
    pub fn curve(&self, id: BodyId) -> Result<&Curve> {
        match self.get(id)? {
            Body::Curve(c) => Ok(c.as_ref()),
            Body::Surface(_) => Err(Error::arg("curve", format!("body {id} is a surface, not a curve"))),
        }
    }
    /// A curve by id, mutable.
    pub fn curve_mut(&mut self, id: BodyId) -> Result<&mut Curve> {
        match self.bodies.get_mut(id.index()) {
            Some(Body::Curve(c)) => Ok(c.as_mut()),
            Some(Body::Surface(_)) => Err(Error::arg("curve", format!("body {id} is a surface, not a curve"))),
            None => Err(unknown(id)),
        }
    }
    /// A surface by id.
    pub fn surface(&self, id: BodyId) -> Result<&Surface> {
        match self.get(id)? {
            Body::Surface(s) => Ok(s.as_ref()),
            Body::Curve(_) => Err(Error::arg("surface", format!("body {id} is a curve, not a surface"))),
        }
    }
    /// A surface by id, mutable.
    pub fn surface_mut(&mut self, id: BodyId) -> Result<&mut Surface> {
        match self.bodies.get_mut(id.index()) {
            Some(Body::Surface(s)) => Ok(s.as_mut()),
            Some(Body::Curve(_)) => Err(Error::arg("surface", format!("body {id} is a curve, not a surface"))),
            None => Err(unknown(id)),
        }
    }
}

fn unknown(id: BodyId) -> Error {
    Error::UnknownHandle(format!("no body {id} in this world"))
}

impl std::ops::Index<BodyId> for BodySet {
    type Output = Body;
    fn index(&self, id: BodyId) -> &Body {
        &self.bodies[id.index()]
    }
}
