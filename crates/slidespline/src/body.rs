//! A body of the world: a curve or a surface. The solver sees only what is common to
//! both: control points, forces, the mass matrix (solve, diagonal, entries) and the
//! weights of a constraint term.

use crate::basis::MAX_DERIV;
use crate::constraint::{FreeVar, Param, Term};
use crate::curve::Curve;
use crate::surface::Surface;

/// Most weights one term can have: a bi-quintic surface point (6 × 6).
pub const MAX_TERM: usize = 36;

/// The weights `w_i` of one term on control points `idx[..len]` of `body`.
#[derive(Clone, Copy, Debug)]
pub struct TermData {
    /// Body id.
    pub body: usize,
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
    pub free: [Option<usize>; 2],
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

fn param_value(p: Param, free: &[Option<FreeVar>]) -> (f64, Option<usize>) {
    match p {
        Param::Fixed(s) => (s, None),
        Param::Free(f) => (free[f].expect("live free variable").value, Some(f)),
        Param::Control(_) | Param::NewFree(_) => (0.0, None),
    }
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
    pub fn term_value(&self, t: &Term, free: &[Option<FreeVar>]) -> [f64; 3] {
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
    pub fn eval_term(&self, t: &Term, free: &[Option<FreeVar>]) -> TermEval {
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
                let e = c.basis.eval(s, (k + 2).min(MAX_DERIV));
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
