//! Contact between surfaces (tensor B-spline patches) and obstacles (issue 10, session 4).
//!
//! **Gap.** A surface of thickness `t` (its material's `thickness`; 0 without a material) is
//! the slab of half-thickness `t/2` around `P(u, v) = Σ_ij b_i(u) b_j(v) q_ij`; it is apart
//! from an obstacle of signed distance `φ` ([`super::shapes`]) where
//!
//! ```text
//! gap(q, u, v) = φ(P(u, v)) − t/2 ≥ 0,
//! ∂gap/∂q_ij = b_i(u) b_j(v) ∇φ,   ∂gap/∂u = ∇φ·P_u,   ∂gap/∂v = ∇φ·P_v
//! ```
//!
//! (the surface point is a term of the paper's eq. 10 with two free parameters; [`surface_gap`],
//! checked against finite differences for every shape in `contact/tests.rs`).
//!
//! **Contact points (placement rule).** Each knot cell `[u_a, u_{a+1}] × [v_b, v_{b+1}]` is cut
//! into `n × n` equal pieces, `n = max(⌈m/2⌉, ⌈4 R_c / ρ⌉)` capped at [`MAX_PIECES`], with `m`
//! the world's `contact_subdivisions` (default 4: 2 × 2 pieces per cell), `R_c` the radius of
//! the ball around the cell's control points and `ρ` the obstacle's smallest radius of
//! curvature (sphere, capsule and cylinder radius, torus tube; ∞ for planes and boxes): a
//! cell large against a curved obstacle gets pieces no wider than about `ρ/2`. Each piece has
//! at most one contact point per obstacle, the closest point of the piece,
//! `(u*, v*) = argmin φ(P(u, v))` over the piece, by projected Newton steps in `(u, v)`
//! ([`closest_in_piece`]: from the last step's `(u*, v*)` or the best of 3 × 3 samples; the
//! Hessian of `φ∘P` by central differences of its gradient; a coordinate at a bound whose
//! gradient points out of the piece is held; a gradient step where the Hessian is not positive
//! definite or its step does not descend; backtracking; clamped to the piece). `(u*, v*)` is
//! the deepest point of its piece, so `gap(u*, v*) ≥ 0` keeps the whole piece out of the
//! obstacle — where the piece holds one basin of `φ∘P`: a piece wavy enough to hold two (a
//! fold narrower than the piece) may keep the shallower one (measured on a test patch waving
//! by 0.15 over a 0.5 piece above a box: 4e-4 too shallow); the descent runs from the last
//! step's point and from the best two of 3 × 3 samples, so a deeper basin is taken up when a
//! sample finds it. Pieces whose closest points coincide (on a common edge or corner) give one
//! contact.
//!
//! **Centre preference.** Where the patch lies flat on the obstacle (a cloth on a table) the
//! deepest point of a piece is set by ripples of 1e-8 m and jumps across the piece from step to
//! step; measured: the cloth was then kicked to 0.1 m/s every few hundred steps. The search
//! therefore minimises `φ(P(u, v)) + δ |2 (x − c)/w|² / 2` (`c`, `w` the piece's centre and
//! widths): `δ = PREFER_REL` (1e-4) of the piece's size, at most `PREFER_REL_T` (2e-3) of the
//! thickness. The point found is within `δ` of the deepest (0.2 % of `t`, against the 1 %
//! rest-penetration target) and stays near the centre unless the gap varies across the piece
//! by more than `δ`. There `∂gap/∂(u, v)` is the preference's small slope, not 0: the point
//! is still held during the step.
//!
//! Candidates, broad phase and margin are the curve's (a cell is skipped when
//! `φ(c) − R_c − t/2` exceeds `t/2 + 2 h max |q̇|` over its control points). At an interior
//! closest point `∂gap/∂u = ∂gap/∂v = 0`: the row has no parameter columns, the parameters are
//! held during the step and re-found at the next one — a unilateral sliding constraint whose
//! two parameters follow the surface (at a piece edge the point is an ordinary material
//! point, as for curves). The rows, the compliance, the velocity-level targets, Coulomb
//! friction (isotropic cone, stick rows / slip force `μ f_n`) and the active-set solve are the
//! curve's, unchanged ([`super`], `solve.rs`): a contact is one term, the surface point with
//! its `(p_u + 1)(p_v + 1)` weights.

use super::shapes::{axpy, cross, dot, norm, perpendicular, sub, Shape};
use super::{Contact, ContactSet, Memory, Mode, ObstacleId};
use crate::basis::BasisEval;
use crate::body::{Surface, TermData, MAX_TERM};
use crate::term::BodyId;
use std::collections::HashMap;

/// Most pieces per cell and direction.
pub const MAX_PIECES: usize = 8;
/// Newton iterations of the closest-point search.
const NEWTON_STEPS: usize = 16;
/// Relative step (of the piece's width) of the central differences giving the Hessian.
const FD_REL: f64 = 1e-4;
/// Two closest points closer than this in `(u, v)` (the unit square) are one contact: the
/// same piece edge reached from both sides (equal to round-off of the bounds, ~1e-16, or
/// of the Newton iteration along the edge, ≤ 1e-12 measured).
const SAME_POINT: f64 = 1e-9;
/// The centre preference `δ` of a piece, relative to the piece's size in space (module docs).
pub const PREFER_REL: f64 = 1e-4;
/// ... and at most this fraction of the thickness (a fifth of the 1 % rest-penetration target).
/// Measured on a 0.2 m cloth (t = 2 mm, 6 × 6 control points) resting on a plane: with
/// `δ = 1e-3 t` the contact points still jumped within their pieces and the cloth was kicked
/// to 0.1 m/s every few hundred steps (3 % of t deep); with `2e-3 t` it rests.
pub const PREFER_REL_T: f64 = 2e-3;

/// The gap of a surface point and its derivatives (module docs).
#[derive(Clone, Copy, Debug)]
pub struct SurfaceGap {
    /// `φ(P(u, v)) − t/2` (m).
    pub gap: f64,
    /// `∇φ(P(u, v))`, the obstacle's outward normal.
    pub normal: [f64; 3],
    /// `P(u, v)`.
    pub point: [f64; 3],
    /// The weights `b_i(u) b_j(v)` on the control points: `∂gap/∂q_ij = w_ij ∇φ`.
    pub data: TermData,
    /// `(∂gap/∂u, ∂gap/∂v) = (∇φ·P_u, ∇φ·P_v)`.
    pub d_uv: [f64; 2],
}

/// The cell of each direction that `(u, v)` is evaluated in (its last cell at the end).
fn cell_of(breaks: &[f64], s: f64) -> usize {
    let n = breaks.len() - 1;
    match breaks.binary_search_by(|b| b.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less)) {
        Ok(i) => i.min(n - 1),
        Err(i) => i.saturating_sub(1).min(n - 1),
    }
}

fn evals(sf: &Surface, cell: [usize; 2], u: f64, v: f64) -> (BasisEval, BasisEval) {
    (sf.bu.eval_in_span(cell[0], u, 1), sf.bv.eval_in_span(cell[1], v, 1))
}

/// `(φ(P), ∇φ·P_u, ∇φ·P_v)` at `(u, v)` in `cell`.
fn value_and_slopes(sf: &Surface, shape: &Shape, cell: [usize; 2], u: f64, v: f64) -> (f64, [f64; 2]) {
    let (eu, ev) = evals(sf, cell, u, v);
    let p = sf.combine(&eu, 0, &ev, 0, &sf.q);
    let (phi, g) = shape.distance(p);
    let pu = sf.combine(&eu, 1, &ev, 0, &sf.q);
    let pv = sf.combine(&eu, 0, &ev, 1, &sf.q);
    (phi, [dot(g, pu), dot(g, pv)])
}

/// The gap of the point `(u, v)` of `sf` (body `body`, half-thickness `half`) to `shape`,
/// with its derivatives in `q`, `u` and `v` (module docs).
pub fn surface_gap(sf: &Surface, body: BodyId, shape: &Shape, half: f64, u: f64, v: f64) -> SurfaceGap {
    let cell = [cell_of(sf.bu.breaks(), u), cell_of(sf.bv.breaks(), v)];
    gap_in_cell(sf, body, shape, half, cell, u, v)
}

fn gap_in_cell(sf: &Surface, body: BodyId, shape: &Shape, half: f64, cell: [usize; 2], u: f64, v: f64) -> SurfaceGap {
    let (eu, ev) = evals(sf, cell, u, v);
    let p = sf.combine(&eu, 0, &ev, 0, &sf.q);
    let (phi, n) = shape.distance(p);
    let pu = sf.combine(&eu, 1, &ev, 0, &sf.q);
    let pv = sf.combine(&eu, 0, &ev, 1, &sf.q);
    let nv = sf.bv.len();
    let mut data = TermData { body, len: eu.len * ev.len, idx: [0; MAX_TERM], w: [0.0; MAX_TERM] };
    for i in 0..eu.len {
        for j in 0..ev.len {
            data.idx[i * ev.len + j] = (eu.first + i) * nv + ev.first + j;
            data.w[i * ev.len + j] = eu.d[0][i] * ev.d[0][j];
        }
    }
    SurfaceGap { gap: phi - half, normal: n, point: p, data, d_uv: [dot(n, pu), dot(n, pv)] }
}

/// The centre preference `δ |2 (x − c)/w|² / 2` of a piece (module docs; at most `δ`, at its
/// corners) and its gradient.
pub(crate) fn preference(x: [f64; 2], lo: [f64; 2], hi: [f64; 2], delta: f64) -> (f64, [f64; 2]) {
    let mut val = 0.0;
    let mut g = [0.0; 2];
    for k in 0..2 {
        let (c, hw) = (0.5 * (lo[k] + hi[k]), 0.5 * (hi[k] - lo[k]));
        let r = (x[k] - c) / hw;
        val += 0.5 * delta * r * r;
        g[k] = delta * r / hw;
    }
    (val, g)
}

/// `argmin φ(P(u, v)) + δ |2 (x − c)/w|² / 2` over the piece `[lo[0], hi[0]] × [lo[1], hi[1]]` of
/// `cell` by projected Newton steps (module docs), from `start` when it lies in the piece; `δ`
/// (m) is the preference for the piece's centre `c` (`w` its widths).
pub(crate) fn closest_in_piece(
    sf: &Surface,
    shape: &Shape,
    cell: [usize; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    start: Option<[f64; 2]>,
    delta: f64,
) -> [f64; 2] {
    let w = [hi[0] - lo[0], hi[1] - lo[1]];
    let f = |x: [f64; 2]| {
        let (phi, g) = value_and_slopes(sf, shape, cell, x[0], x[1]);
        let (pv, pg) = preference(x, lo, hi, delta);
        (phi + pv, [g[0] + pg[0], g[1] + pg[1]])
    };
    let inside = |x: [f64; 2]| (lo[0]..=hi[0]).contains(&x[0]) && (lo[1]..=hi[1]).contains(&x[1]);
    // The best two of 3 × 3 samples, always: a deeper basin than the last step's point is
    // found when the patch moves, and of two basins in one piece the deeper.
    let mut best = [(f64::INFINITY, lo); 2];
    for a in 0..3 {
        for b in 0..3 {
            let c = [lo[0] + 0.5 * w[0] * a as f64, lo[1] + 0.5 * w[1] * b as f64];
            let (phi, _) = f(c);
            if phi < best[0].0 {
                best = [(phi, c), best[0]];
            } else if phi < best[1].0 {
                best[1] = (phi, c);
            }
        }
    }
    let mut out = match start {
        Some(s) if inside(s) => descend(&f, lo, hi, s),
        _ => (lo, f64::INFINITY),
    };
    for (fs, c) in best {
        if fs < out.1 {
            let y = descend(&f, lo, hi, c);
            if y.1 < out.1 {
                out = y;
            }
        }
    }
    out.0
}

/// Projected Newton descent of `f` (value, gradient) on the box `[lo, hi]` from `x` (module
/// docs); returns the point and its value.
fn descend(f: &dyn Fn([f64; 2]) -> (f64, [f64; 2]), lo: [f64; 2], hi: [f64; 2], mut x: [f64; 2]) -> ([f64; 2], f64) {
    let w = [hi[0] - lo[0], hi[1] - lo[1]];
    let (mut phi, mut g) = f(x);
    for _ in 0..NEWTON_STEPS {
        // Hessian of φ∘P by central differences of its gradient (clamped to the piece).
        let mut hess = [[0.0; 2]; 2];
        for k in 0..2 {
            let d = FD_REL * w[k];
            let (mut xp, mut xm) = (x, x);
            xp[k] = (x[k] + d).min(hi[k]);
            xm[k] = (x[k] - d).max(lo[k]);
            let (_, gp) = f(xp);
            let (_, gm) = f(xm);
            for l in 0..2 {
                hess[l][k] = (gp[l] - gm[l]) / (xp[k] - xm[k]);
            }
        }
        let off = 0.5 * (hess[0][1] + hess[1][0]);
        hess[0][1] = off;
        hess[1][0] = off;
        // Held coordinates: at a bound with the gradient pointing out of the piece.
        let held = [0, 1].map(|k| (x[k] <= lo[k] && g[k] > 0.0) || (x[k] >= hi[k] && g[k] < 0.0));
        let mut step = [0.0; 2];
        match held {
            [true, true] => break,
            [false, false] => {
                let det = hess[0][0] * hess[1][1] - off * off;
                if hess[0][0] > 0.0 && det > 0.0 {
                    step = [(-hess[1][1] * g[0] + off * g[1]) / det, (off * g[0] - hess[0][0] * g[1]) / det];
                } else {
                    step = [0, 1].map(|k| -0.25 * w[k] * g[k].signum());
                }
            }
            _ => {
                let k = if held[0] { 1 } else { 0 };
                step[k] = if hess[k][k] > 0.0 { -g[k] / hess[k][k] } else { -0.25 * w[k] * g[k].signum() };
            }
        }
        for k in 0..2 {
            step[k] = step[k].clamp(-0.5 * w[k], 0.5 * w[k]);
        }
        // Backtracking on f; when the Newton direction does not descend (the Hessian jumps
        // where φ is only C¹: the edge and corner regions of a box, a cylinder's rim), a
        // gradient step along the free coordinates, backtracked the same way.
        let grad_step = [0, 1].map(|k| if held[k] { 0.0 } else { -0.25 * w[k] * g[k].signum() });
        let mut moved = false;
        for attempt in [step, grad_step] {
            let mut st = attempt;
            for _ in 0..10 {
                let t = [(x[0] + st[0]).clamp(lo[0], hi[0]), (x[1] + st[1]).clamp(lo[1], hi[1])];
                if t == x {
                    break;
                }
                let (p2, g2) = f(t);
                if p2 < phi {
                    (x, phi, g) = (t, p2, g2);
                    moved = true;
                    break;
                }
                st = [0.5 * st[0], 0.5 * st[1]];
            }
            if moved {
                step = st;
                break;
            }
        }
        if !moved || (step[0].abs() < 1e-12 * w[0] && step[1].abs() < 1e-12 * w[1]) {
            break;
        }
    }
    (x, phi)
}

/// The smallest radius of curvature of a shape's surface (∞ where it is flat).
fn curvature_radius(shape: &Shape) -> f64 {
    match *shape {
        Shape::Plane { .. } | Shape::Box { .. } => f64::INFINITY,
        Shape::Sphere { radius, .. } | Shape::Capsule { radius, .. } | Shape::Cylinder { radius, .. } => radius,
        Shape::Torus { tube, .. } => tube,
    }
}

/// The piece key of piece `(a, b)` of cell `(cu, cv)` (unique per surface).
fn piece_key(cu: usize, cv: usize, spans_v: usize, a: usize, b: usize) -> usize {
    ((cu * spans_v + cv) * MAX_PIECES + a) * MAX_PIECES + b
}

impl ContactSet {
    /// This step's candidates of surface `sf` (body index `bi`) into `self.contacts` (module
    /// docs); `h` is the time step.
    pub(crate) fn detect_surface(&mut self, bi: usize, sf: &Surface, h: f64) {
        let half = 0.5 * sf.material().map_or(0.0, |m| m.thickness);
        let base = self.subdivisions.div_ceil(2);
        let (bu, bv) = (sf.bu.breaks().to_vec(), sf.bv.breaks().to_vec());
        let (su, sv) = (sf.bu.spans(), sf.bv.spans());
        let nvv = sf.bv.len();
        // Closest points found so far per obstacle, hashed on their (u, v) (deduplication).
        let mut seen: HashMap<(u64, i64, i64), Vec<[f64; 2]>> = HashMap::new();
        let cellsz = 1e-6;
        for cu in 0..su {
            for cv in 0..sv {
                let (u0, u1, v0, v1) = (bu[cu], bu[cu + 1], bv[cv], bv[cv + 1]);
                let (eu, ev) = evals(sf, [cu, cv], 0.5 * (u0 + u1), 0.5 * (v0 + v1));
                let mut c = [0.0; 3];
                let count = (eu.len * ev.len) as f64;
                for i in 0..eu.len {
                    for j in 0..ev.len {
                        c = axpy(1.0 / count, sf.q[(eu.first + i) * nvv + ev.first + j], c);
                    }
                }
                let (mut rc, mut vmax) = (0.0f64, 0.0f64);
                for i in 0..eu.len {
                    for j in 0..ev.len {
                        let k = (eu.first + i) * nvv + ev.first + j;
                        rc = rc.max(norm(sub(sf.q[k], c)));
                        vmax = vmax.max(norm(sf.qd[k]));
                    }
                }
                let margin = half + 2.0 * h * vmax;
                for (oid, ob) in self.obstacles.iter() {
                    let (phi_c, _) = ob.shape.distance(c);
                    if phi_c - rc - half > margin {
                        continue;
                    }
                    let rho = curvature_radius(&ob.shape);
                    let n = if rho.is_finite() { base.max((4.0 * rc / rho).ceil() as usize) } else { base };
                    let n = n.clamp(1, MAX_PIECES);
                    // The preference for the piece's centre (module docs): `PREFER_REL` of the
                    // piece's size, at most `PREFER_REL_T` of the thickness.
                    let mut prefer = PREFER_REL * 2.0 * rc / n as f64;
                    if half > 0.0 {
                        prefer = prefer.min(PREFER_REL_T * 2.0 * half);
                    }
                    for a in 0..n {
                        for b in 0..n {
                            let lo = [u0 + (u1 - u0) * a as f64 / n as f64, v0 + (v1 - v0) * b as f64 / n as f64];
                            let hi = [
                                u0 + (u1 - u0) * (a + 1) as f64 / n as f64,
                                v0 + (v1 - v0) * (b + 1) as f64 / n as f64,
                            ];
                            let piece = piece_key(cu, cv, sv, a, b);
                            let key = (bi, oid.to_raw(), piece);
                            let mem = self.memory.get(&key).copied();
                            let start = mem.map(|m| [m.s, m.v]);
                            let x = closest_in_piece(sf, &ob.shape, [cu, cv], lo, hi, start, prefer);
                            let sg = gap_in_cell(sf, BodyId::new(bi), &ob.shape, half, [cu, cv], x[0], x[1]);
                            if sg.gap >= margin {
                                continue;
                            }
                            let hk = ((x[0] / cellsz).floor() as i64, (x[1] / cellsz).floor() as i64);
                            let dup = (-1..=1).any(|da| {
                                (-1..=1).any(|db| {
                                    seen.get(&(oid.to_raw(), hk.0 + da, hk.1 + db)).is_some_and(|l| {
                                        l.iter().any(|y| {
                                            (y[0] - x[0]).abs() <= SAME_POINT && (y[1] - x[1]).abs() <= SAME_POINT
                                        })
                                    })
                                })
                            });
                            if dup {
                                continue;
                            }
                            seen.entry((oid.to_raw(), hk.0, hk.1)).or_default().push(x);
                            let nrm = sg.normal;
                            let t1 = perpendicular(nrm);
                            let t2 = cross(nrm, t1);
                            let mem = mem.unwrap_or(Memory {
                                s: x[0],
                                v: x[1],
                                mode: Mode::Off,
                                slip_dir: [0.0; 3],
                                slip_normal: 0.0,
                            });
                            let mut mode = mem.mode;
                            if ob.friction == 0.0 && matches!(mode, Mode::Stick | Mode::Slip) {
                                mode = Mode::Normal;
                            } else if ob.friction > 0.0 && mode == Mode::Normal {
                                mode = Mode::Stick;
                            }
                            let (eu, ev) = evals(sf, [cu, cv], x[0], x[1]);
                            self.contacts.push(Contact {
                                obstacle: ObstacleId(oid),
                                body: BodyId::new(bi),
                                piece,
                                s: x[0],
                                uv: Some(x),
                                point: sg.point,
                                normal: nrm,
                                gap: sg.gap,
                                mode,
                                normal_force: 0.0,
                                friction_force: [0.0; 3],
                                tangents: [t1, t2],
                                slip_dir: mem.slip_dir,
                                slip_normal: mem.slip_normal,
                                data: sg.data,
                                vel: sf.combine(&eu, 0, &ev, 0, &sf.qd),
                                friction: ob.friction,
                                group: usize::MAX,
                                flips: 0,
                                released: false,
                                slip_velocity: [0.0; 3],
                                radius: half,
                            });
                        }
                    }
                }
            }
        }
    }
}
