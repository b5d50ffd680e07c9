//! Stage "constraint rows" (eq. 8–10): for every active constraint, grouped by shared free
//! variables, the rows `C_raw = D·L` (per term), `Ls = D·∂g/∂σ`, and
//!
//! ```text
//! E = −(2 Σ_i q̇_i ∂w_i/∂σ · σ̇ + σ̇ᵀ (Σ_i q_i ∂²w_i/∂σ²) σ̇) − (2/τ) ġ − (1/τ²) g      (eq. 10)
//! ```
//!
//! from the Baumgarte-stabilised `g̈ + (2/τ) ġ + (1/τ²) g = 0` (eq. 8). Each row also gets
//! `(L M⁻¹ Lᵀ)_rr` and its unconstrained acceleration, both estimated with `diag M`: the
//! scales that make `ε` dimensionless and that the conflict test compares against.

use super::Recover;
use crate::body::{BodySet, TermData, TermEval};
use crate::constraint::ConstraintSet;
use crate::term::{ConstraintId, FreeVarId};

/// A group of constraint rows that share free variables, after the solver's transform.
#[derive(Clone, Debug, Default)]
pub struct Group {
    /// Constraints of the group.
    pub constraints: Vec<ConstraintId>,
    /// Terms of the group: indices into [`Rows::terms`].
    pub terms: Vec<usize>,
    /// Free variables of the group.
    pub free: Vec<FreeVarId>,
    /// Offset of the group's rows in `λ`.
    pub row0: usize,
    /// Number of rows of (*) (after the transform).
    pub nrows: usize,
    /// `C`, `nrows × 3T` row-major: row `r`, term `t`, axis `a` at `r · 3T + 3t + a`.
    pub c: Vec<f64>,
    /// `E`, `(nrows,)`.
    pub e: Vec<f64>,
    /// `D`, `nrows × nrows` row-major (includes `δ` on the diagonal).
    pub d: Vec<f64>,
    /// `δ_r`, `(nrows,)`.
    pub delta: Vec<f64>,
    /// `|C diag(M)⁻¹ B|` per row: the scale of the unconstrained acceleration, for the conflict test.
    pub accel_scale: Vec<f64>,
    /// The same per raw row.
    pub accel_raw: Vec<f64>,
    /// Estimate of `(L M⁻¹ Lᵀ)_rr` per raw row (with `diag M`).
    pub s_rows: Vec<f64>,
    /// Raw rows: count, `C_raw` (`raw × 3T`), `E_raw`, `Ls` (`raw × nfree` row-major).
    pub raw: usize,
    /// See above.
    pub c_raw: Vec<f64>,
    /// See above.
    pub e_raw: Vec<f64>,
    /// See above.
    pub ls: Vec<f64>,
    /// `g` per raw row (the implicit step's drift correction).
    pub g_raw: Vec<f64>,
    /// How `σ̈` comes back.
    pub recover: Recover,
    /// Pinned free variables (clamped at an end): position in `free` and their true `∂g/∂σ`
    /// column (raw rows), kept to see when the constraint force pulls them back inside.
    pub pinned: Vec<(usize, Vec<f64>)>,
}

/// Every active row of one step.
#[derive(Default, Clone, Debug)]
pub struct Rows {
    /// Terms with their weights.
    pub terms: Vec<TermData>,
    /// Groups.
    pub groups: Vec<Group>,
    /// Total rows of (*).
    pub nrows: usize,
}

impl Group {
    /// Empty the group for new rows (keeping its buffers), with `constraints` starting at row `row0`.
    pub fn reset(&mut self, constraints: &[ConstraintId], row0: usize) {
        self.constraints.clear();
        self.constraints.extend_from_slice(constraints);
        self.row0 = row0;
        self.raw = 0;
        self.nrows = 0;
        for v in
            [&mut self.c_raw, &mut self.e_raw, &mut self.ls, &mut self.accel_raw, &mut self.s_rows, &mut self.g_raw]
        {
            v.clear();
        }
        self.terms.clear();
        self.free.clear();
        self.pinned.clear();
    }
}

/// Scratch of [`assemble`].
#[derive(Default)]
pub struct AssembleWs {
    /// Constraint ids of each group.
    pub members: Vec<Vec<ConstraintId>>,
    /// Owner of each free-variable slot (grouping scratch).
    owner: Vec<usize>,
    /// Basis at each term's free parameter.
    evals: Vec<TermEval>,
    /// `∂(Σ sign V)/∂σ_j` of one constraint.
    dsig: Vec<[f64; 3]>,
    /// Per term (in the order of evaluation): its curve span at the last step, the guess of
    /// [`crate::body::Body::eval_term_near`].
    spans: Vec<usize>,
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The raw rows of every active constraint into `rows` (buffers reused from step to step).
/// `forces` is `B` per body; `inv_tau = 1/τ`. The solver's transform comes after
/// ([`super::transform::apply`]).
pub fn assemble(
    bodies: &BodySet,
    set: &ConstraintSet,
    forces: &[Vec<[f64; 3]>],
    inv_tau: f64,
    rows: &mut Rows,
    ws: &mut AssembleWs,
) {
    set.group_active(&mut ws.members, &mut ws.owner);
    let free = set.free();
    rows.terms.clear();
    rows.nrows = 0;
    rows.groups.resize_with(ws.members.len(), Group::default);
    let mut nterm = 0;
    for (g, cons) in rows.groups.iter_mut().zip(&ws.members) {
        g.reset(cons, 0);
        for &id in cons {
            for t in &set.get(id).expect("live").terms {
                for p in t.param {
                    if let crate::term::Param::Free(f) = p {
                        if !g.free.contains(&f) {
                            g.free.push(f);
                        }
                    }
                }
            }
        }
        let nf = g.free.len();
        // Terms first (their count fixes the width of C), evaluated with their derivatives.
        let evals = &mut ws.evals;
        evals.clear();
        for &id in cons {
            for t in &set.get(id).expect("live").terms {
                if nterm == ws.spans.len() {
                    ws.spans.push(0);
                }
                let te = bodies[t.body].eval_term_near(t, free, &mut ws.spans[nterm]);
                nterm += 1;
                rows.terms.push(te.data);
                g.terms.push(rows.terms.len() - 1);
                evals.push(te);
            }
        }
        let w3 = 3 * g.terms.len();
        // Then the rows of each constraint: g, ġ and the velocity-product terms of eq. 10.
        let mut local = 0;
        for &id in cons {
            let c = set.get(id).expect("live");
            let mut value = [0.0; 3];
            let mut vel = [0.0; 3];
            let mut quad = [0.0; 3];
            let dsig = &mut ws.dsig;
            dsig.clear();
            dsig.resize(nf, [0.0; 3]);
            let first_local = local;
            for t in &c.terms {
                let te = &evals[local];
                for a in 0..3 {
                    value[a] += t.sign * te.value[a];
                    vel[a] += t.sign * te.vel[a];
                }
                // Free parameters of the term: ∂/∂σ (Ls), and eq. 10's σ̇ products.
                for k in 0..2 {
                    let Some(f) = te.free[k] else { continue };
                    let sd = free.get(f.0).expect("live free variable").velocity;
                    let j = g.free.iter().position(|&x| x == f).expect("in group");
                    for a in 0..3 {
                        dsig[j][a] += t.sign * te.dv[k][a];
                        vel[a] += t.sign * te.dv[k][a] * sd;
                        quad[a] += t.sign * 2.0 * te.dvd[k][a] * sd;
                    }
                    for l in 0..2 {
                        let Some(f2) = te.free[l] else { continue };
                        let sd2 = free.get(f2.0).expect("live free variable").velocity;
                        for a in 0..3 {
                            quad[a] += t.sign * te.d2v[k][l][a] * sd * sd2;
                        }
                    }
                }
                local += 1;
            }
            for d in &c.dirs {
                let gv = dot3(*d, [value[0] - c.target[0], value[1] - c.target[1], value[2] - c.target[2]]);
                let gd = dot3(*d, vel);
                // Eq. 8–10: g̈ + (2/τ) ġ + (1/τ²) g = 0.
                g.e_raw.push(-dot3(*d, quad) - 2.0 * inv_tau * gd - inv_tau * inv_tau * gv);
                g.g_raw.push(gv);
                g.ls.extend(dsig.iter().map(|v| dot3(*d, *v)));
                let r = g.raw;
                g.raw += 1;
                g.c_raw.resize(g.raw * w3, 0.0);
                let mut s_row = 0.0;
                let mut accel = 0.0;
                for (k, t) in c.terms.iter().enumerate() {
                    let kk = first_local + k;
                    let v = [t.sign * d[0], t.sign * d[1], t.sign * d[2]];
                    g.c_raw[r * w3 + 3 * kk..r * w3 + 3 * kk + 3].copy_from_slice(&v);
                    // (L M⁻¹ Lᵀ)_rr ≈ Σ |coef|² Σ_i w_i² / M_ii, and the unconstrained
                    // acceleration of the row, both estimated with diag M.
                    let td = &rows.terms[g.terms[kk]];
                    let body = &bodies[td.body];
                    let f = &forces[td.body.index()];
                    let mut wm = 0.0;
                    let mut acc = [0.0; 3];
                    for i in 0..td.len {
                        let m = body.mass_diag(td.idx[i]);
                        wm += td.w[i] * td.w[i] / m;
                        for x in 0..3 {
                            acc[x] += td.w[i] * f[td.idx[i]][x] / m;
                        }
                    }
                    s_row += dot3(v, v) * wm;
                    accel += dot3(v, acc);
                }
                g.s_rows.push(s_row);
                g.accel_raw.push(accel);
            }
        }
        // A pinned parameter acts as a fixed one: no Ls column, no σ̈ (so does one held by
        // friction or driven at a prescribed rate, `crate::constraint::slide`).
        for (j, &f) in g.free.iter().enumerate() {
            if free.get(f.0).is_some_and(|v| v.pinned || v.held) {
                let col: Vec<f64> = (0..g.raw).map(|r| g.ls[r * nf + j]).collect();
                for r in 0..g.raw {
                    g.ls[r * nf + j] = 0.0;
                }
                g.pinned.push((j, col));
            }
        }
    }
}
