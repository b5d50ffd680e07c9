//! The active-set solve of the contact rows with the step's system (module docs of
//! [`super`]): contact groups appended to the constraints' rows, slip forces to `B`, the
//! step's own solve, then the complementarity and friction checks.

use super::shapes::{axpy, dot, norm};
use super::{Contact, ContactSet, Mode, MAX_ITERATIONS};
use crate::body::BodySet;
use crate::constraint::ConstraintSet;
use crate::settings::Settings;
use crate::solver::{Group, Rows, Solution};

/// A next gap below its target by more than this fraction of the curve's radius, plus
/// [`GAP_TOL`], activates a candidate (the allowed slop; the rest-penetration target is 1 %).
const SLOP_REL: f64 = 1e-4;
/// ... plus this (m): round-off of the solve on positions of order 1 m.
const GAP_TOL: f64 = 1e-10;
/// Largest fraction of a penetration removed per step. A full correction (`β = 1`) turns the
/// penetration into an outward velocity `gap/h` that outlives the step: the curve bounces off
/// (measured: a rope on a drum kept vibrating at 0.1–0.9 m/s); 0.2 is the usual "ERP".
const CONTACT_DRIFT: f64 = 0.2;
/// Regularisation of the contact rows relative to their `(L M⁻¹ Lᵀ)_rr` (the constraints'
/// is 1e-8): a compliance that makes the contact block strictly positive definite, so that
/// overlapping contact rows share `λ` instead of splitting it into large opposite values. At
/// rest it leaves a penetration `h² · CONTACT_COMPLIANCE · (L M⁻¹ Lᵀ)_rr · λ / β`
/// (explicit; `h · … · Λ/β` implicit), 1e-6 m for a 2 mm rope of 0.05 kg/m at 1 kHz.
const CONTACT_COMPLIANCE: f64 = 1e-4;
/// Most slip-to-stick switches of one contact in one step (anti-cycling: after them it may
/// still go from stick to slip, never back, so the force stays in the cone). A released
/// contact is not activated again in the same step.
const MAX_FLIPS: u8 = 3;
/// A tangential speed (m/s) below this has no direction: a slipping contact keeps its
/// friction direction, and does not stick again on it.
const SLIP_SPEED_TOL: f64 = 1e-9;
/// A slipping contact is settled when its normal force changes by less than this fraction
/// of itself between two solves.
const SLIP_REL: f64 = 1e-4;
/// `|f_t| ≤ μ f_n (1 + STICK_REL)` sticks (round-off of the solve).
const STICK_REL: f64 = 1e-9;

/// How the step's integrator reads the solution.
#[derive(Clone, Copy)]
pub(crate) struct StepKind {
    /// Implicit: `sol.acc` holds `v⁺` and `λ` holds impulses `h λ`.
    pub implicit: bool,
    /// Time step.
    pub h: f64,
    /// Drift correction rate `β` of a penetration.
    pub beta: f64,
}

impl StepKind {
    /// From the settings.
    pub(crate) fn of(settings: &Settings) -> Self {
        let h = settings.timestep();
        let implicit = settings.integrator == crate::integrator::Integrator::Implicit;
        let beta = CONTACT_DRIFT.min(if implicit { settings.drift() } else { h / settings.tau() });
        StepKind { implicit, h, beta }
    }
}

fn velocity_after(c: &Contact, sol: &Solution, kind: StepKind) -> [f64; 3] {
    let x = &sol.acc[c.data.body.index()];
    let mut v = if kind.implicit { [0.0; 3] } else { c.vel };
    let f = if kind.implicit { 1.0 } else { kind.h };
    for i in 0..c.data.len {
        v = axpy(f * c.data.w[i], x[c.data.idx[i]], v);
    }
    v
}

impl ContactSet {
    /// Stages 3–4 with contact: find the candidates, then repeat `solve(rows, forces, sol)`
    /// (the step's transform and solve) with the active contacts' groups appended to `rows`
    /// and their slip forces added to `forces`, until the active set settles. Without
    /// obstacles this is one call of `solve`. Afterwards the constraints' forces are read.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with<T, F>(
        &mut self,
        bodies: &BodySet,
        set: &ConstraintSet,
        settings: &Settings,
        rows: &mut Rows,
        forces: &mut [Vec<[f64; 3]>],
        sol: &mut Solution,
        mut transform: T,
        mut solve: F,
    ) where
        T: FnMut(&mut Rows),
        F: FnMut(&mut Rows, &[Vec<[f64; 3]>], &mut Solution),
    {
        let kind = StepKind::of(settings);
        self.iterations = 1;
        if !self.detect(bodies, kind.h) {
            transform(rows);
            solve(rows, forces, sol);
            self.read_constraint_forces(set, rows, sol, kind);
            return;
        }
        let base_groups = rows.groups.len();
        let base_terms = rows.terms.len();
        self.base_forces.resize_with(forces.len(), Vec::new);
        for (b, f) in self.base_forces.iter_mut().zip(forces.iter()) {
            b.clone_from(f);
        }
        for it in 1..=MAX_ITERATIONS {
            self.iterations = it;
            rows.groups.truncate(base_groups);
            rows.terms.truncate(base_terms);
            for (f, b) in forces.iter_mut().zip(&self.base_forces) {
                f.clone_from(b);
            }
            self.append(bodies, rows, forces, kind);
            transform(rows);
            // The contact rows' compliance (module docs), on the diagonal of their D.
            for g in &mut rows.groups[base_groups..] {
                let nr = g.nrows;
                for r in 0..nr {
                    g.d[r * nr + r] += CONTACT_COMPLIANCE * g.s_rows[r];
                }
            }
            solve(rows, forces, sol);
            let done = self.update(rows, sol, kind);
            if done || it == MAX_ITERATIONS {
                break;
            }
        }
        self.read_constraint_forces(set, rows, sol, kind);
        // Keep the candidates (warm start) and the readout; forces of the released ones are 0.
        for c in &mut self.contacts {
            if c.mode == Mode::Off {
                c.normal_force = 0.0;
                c.friction_force = [0.0; 3];
            }
        }
    }

    /// The active contacts' groups into `rows` (after the constraints'), the slip forces
    /// into `forces`.
    fn append(&mut self, bodies: &BodySet, rows: &mut Rows, forces: &mut [Vec<[f64; 3]>], kind: StepKind) {
        let h = kind.h;
        for c in &mut self.contacts {
            c.group = usize::MAX;
            if c.mode == Mode::Off {
                continue;
            }
            let body = &bodies[c.data.body];
            if c.mode == Mode::Slip {
                // Keep the direction in the tangent plane of this step.
                let d = axpy(-dot(c.slip_dir, c.normal), c.normal, c.slip_dir);
                let l = norm(d);
                if l > 0.0 {
                    let f = c.friction * c.slip_normal / l;
                    let fb = &mut forces[c.data.body.index()];
                    for i in 0..c.data.len {
                        fb[c.data.idx[i]] = axpy(f * c.data.w[i], d, fb[c.data.idx[i]]);
                    }
                }
            }
            let nrows = if c.mode == Mode::Stick { 3 } else { 1 };
            rows.terms.push(c.data);
            c.group = rows.groups.len();
            let mut g = Group::default();
            g.reset(&[], 0);
            g.terms.push(rows.terms.len() - 1);
            g.raw = nrows;
            let fb = &forces[c.data.body.index()];
            let (mut s_row, mut acc) = (0.0, [0.0; 3]);
            for i in 0..c.data.len {
                let m = body.mass_diag(c.data.idx[i]);
                s_row += c.data.w[i] * c.data.w[i] / m;
                acc = axpy(c.data.w[i] / m, fb[c.data.idx[i]], acc);
            }
            let b = if c.gap > 0.0 { c.gap } else { kind.beta * c.gap };
            let dirs = [c.normal, c.tangents[0], c.tangents[1]];
            for (r, d) in dirs.iter().take(nrows).enumerate() {
                g.c_raw.extend_from_slice(d);
                let vd = dot(*d, c.vel);
                let e = match (kind.implicit, r) {
                    (true, 0) => -b / h,
                    (true, _) => 0.0,
                    (false, 0) => -(vd + b / h) / h,
                    (false, _) => -vd / h,
                };
                g.e_raw.push(e);
                g.g_raw.push(if r == 0 { c.gap } else { 0.0 });
                g.s_rows.push(s_row);
                let a = dot(*d, acc);
                g.accel_raw.push(if kind.implicit { a * h } else { a });
            }
            rows.groups.push(g);
        }
    }

    /// Complementarity and friction checks after a solve; true when nothing changed.
    fn update(&mut self, rows: &Rows, sol: &Solution, kind: StepKind) -> bool {
        let scale = if kind.implicit { 1.0 / kind.h } else { 1.0 };
        let mut settled = true;
        for c in &mut self.contacts {
            let v = velocity_after(c, sol, kind);
            let vn = dot(v, c.normal);
            if c.mode == Mode::Off {
                let target = (1.0 - kind.beta) * c.gap.min(0.0);
                if !c.released && c.gap + kind.h * vn < target - SLOP_REL * c.radius - GAP_TOL {
                    c.mode = if c.friction > 0.0 { Mode::Stick } else { Mode::Normal };
                    settled = false;
                }
                continue;
            }
            let g = &rows.groups[c.group];
            let lam = &sol.lambda[g.row0..g.row0 + g.nrows];
            let lam_raw = g.raw_lambda(lam);
            let fnorm = lam_raw[0] * scale;
            if fnorm < 0.0 {
                c.mode = Mode::Off;
                c.released = true;
                c.normal_force = 0.0;
                c.friction_force = [0.0; 3];
                settled = false;
                continue;
            }
            c.normal_force = fnorm;
            match c.mode {
                Mode::Stick => {
                    let ft = axpy(lam_raw[1] * scale, c.tangents[0], [0.0; 3]);
                    let ft = axpy(lam_raw[2] * scale, c.tangents[1], ft);
                    let l = norm(ft);
                    if l > c.friction * fnorm * (1.0 + STICK_REL) {
                        c.mode = Mode::Slip;
                        c.slip_dir = [ft[0] / l, ft[1] / l, ft[2] / l];
                        c.slip_normal = fnorm;
                        c.friction_force = axpy(c.friction * fnorm, c.slip_dir, [0.0; 3]);
                        settled = false;
                    } else {
                        c.friction_force = ft;
                    }
                }
                Mode::Slip => {
                    // The friction force applied in this solve: μ f_n along the step's
                    // direction (fixed within the step; the next step starts from the
                    // direction opposite to this step's slip velocity).
                    c.friction_force = axpy(c.friction * c.slip_normal, c.slip_dir, [0.0; 3]);
                    let vt = axpy(-vn, c.normal, v);
                    c.slip_velocity = vt;
                    if c.flips < MAX_FLIPS && dot(vt, c.slip_dir) > SLIP_SPEED_TOL {
                        // The friction force would reverse the slip within the step: it sticks.
                        c.mode = Mode::Stick;
                        c.flips += 1;
                        settled = false;
                        continue;
                    }
                    if (fnorm - c.slip_normal).abs() > SLIP_REL * fnorm.max(c.slip_normal) {
                        settled = false;
                    }
                    c.slip_normal = fnorm;
                }
                Mode::Normal | Mode::Off => c.friction_force = [0.0; 3],
            }
        }
        settled
    }

    /// Positive work (J) the contact forces of the last step did on the curves over it,
    /// `Σ_c max(0, (f_n n + f_t) · (P⁺(s_c) − P(s_c)))` with the step's constant contact forces
    /// and the contact points' displacement (`P⁺` from the committed control points). The
    /// normal force's is positive only where it pushes a penetration out (the drift correction
    /// `β`) or through the contacts' compliance. The divergence guard counts it with the
    /// targets' work ([`crate::guard`]): a rope dropped onto a table is not a blow-up (it was
    /// flagged: 5.9e-12 J over a tolerance of 5.1e-12 J). Only the positive part: the guard
    /// lets the energy fall anyway, and friction's negative work, computed from the
    /// iteration's forces, exceeded the energy the step actually lost by round-off (a sliding
    /// rope on an incline was then flagged by 3.6e-11 J over 5e-14 J).
    pub fn work(&self, bodies: &BodySet) -> f64 {
        let mut w = 0.0;
        for c in &self.contacts {
            if c.mode == Mode::Off {
                continue;
            }
            let q = bodies[c.data.body].q();
            let mut p = [0.0; 3];
            for i in 0..c.data.len {
                p = axpy(c.data.w[i], q[c.data.idx[i]], p);
            }
            let f = axpy(c.normal_force, c.normal, c.friction_force);
            let d = [p[0] - c.point[0], p[1] - c.point[1], p[2] - c.point[2]];
            w += dot(f, d).max(0.0);
        }
        w
    }

    /// `.force` of every active constraint: `sign₀ Σ_r λ_r d_r` on its first term's body (N).
    fn read_constraint_forces(&mut self, set: &ConstraintSet, rows: &Rows, sol: &Solution, kind: StepKind) {
        let scale = if kind.implicit { 1.0 / kind.h } else { 1.0 };
        self.constraint_forces.clear();
        for g in &rows.groups {
            if g.constraints.is_empty() {
                continue;
            }
            let lam = &sol.lambda[g.row0..g.row0 + g.nrows];
            // `λ` on the raw rows: itself (epsilon) or `N μ` (exact; allocates).
            let exact;
            let lam_raw: &[f64] = match g.recover {
                crate::solver::Recover::Epsilon { .. } => lam,
                crate::solver::Recover::Exact { .. } => {
                    exact = g.raw_lambda(lam);
                    &exact
                }
            };
            let mut r0 = 0;
            for &id in &g.constraints {
                let Ok(c) = set.get(id) else { continue };
                let sign = c.terms.first().map_or(1.0, |t| t.sign);
                let mut f = [0.0; 3];
                for (k, d) in c.dirs.iter().enumerate() {
                    f = axpy(sign * scale * lam_raw.get(r0 + k).copied().unwrap_or(0.0), *d, f);
                }
                r0 += c.dirs.len();
                self.constraint_forces.push((id, f));
            }
        }
    }
}
