//! Contact candidates: per piece of every knot span, the closest point of the piece to each
//! obstacle (placement rule in the module docs of [`super`]).

use super::shapes::{axpy, cross, dot, norm, perpendicular, sub, Shape};
use super::{Contact, ContactSet, Memory, Mode};
use crate::body::{Body, BodySet, Curve, TermData, MAX_TERM};
use crate::term::BodyId;

/// Newton iterations of the closest-point search.
const NEWTON_STEPS: usize = 8;
/// Relative step of the central difference that gives `∂²gap/∂s²` (of the piece's width).
const FD_REL: f64 = 1e-4;

/// `(φ(P(s)), ∂φ(P(s))/∂s)` with `P`, `P'` from the basis.
fn gap_and_slope(curve: &Curve, shape: &Shape, s: f64) -> (f64, f64) {
    let e = curve.basis.eval(s, 1);
    let p = e.combine(0, &curve.q);
    let d = e.combine(1, &curve.q);
    let (phi, grad) = shape.distance(p);
    (phi, dot(grad, d))
}

/// `argmin_{s ∈ [a, b]} φ(P(s))`: Newton on the slope from `start` (or the best of three
/// samples), a gradient step where the curvature is not positive, backtracking on `φ`.
pub(crate) fn closest_in_piece(curve: &Curve, shape: &Shape, a: f64, b: f64, start: Option<f64>) -> f64 {
    let w = b - a;
    let mut s = match start {
        Some(s) if (a..=b).contains(&s) => s,
        _ => {
            let cands = [a, 0.5 * (a + b), b];
            let mut best = (f64::INFINITY, a);
            for c in cands {
                let (phi, _) = gap_and_slope(curve, shape, c);
                if phi < best.0 {
                    best = (phi, c);
                }
            }
            best.1
        }
    };
    let (mut phi, mut slope) = gap_and_slope(curve, shape, s);
    for _ in 0..NEWTON_STEPS {
        let hfd = FD_REL * w;
        let (_, sp) = gap_and_slope(curve, shape, (s + hfd).min(b));
        let (_, sm) = gap_and_slope(curve, shape, (s - hfd).max(a));
        let span = (s + hfd).min(b) - (s - hfd).max(a);
        let curv = (sp - sm) / span;
        let mut step = if curv > 0.0 { -slope / curv } else { -0.25 * w * slope.signum() };
        step = step.clamp(-0.5 * w, 0.5 * w);
        let mut moved = false;
        for _ in 0..6 {
            let t = (s + step).clamp(a, b);
            if t == s {
                break;
            }
            let (p2, sl2) = gap_and_slope(curve, shape, t);
            if p2 <= phi {
                (s, phi, slope) = (t, p2, sl2);
                moved = true;
                break;
            }
            step *= 0.5;
        }
        if !moved || step.abs() < 1e-12 * w {
            break;
        }
    }
    s
}

impl Contact {
    /// What the next step remembers of it: a slipping contact's friction opposes its last
    /// slip velocity.
    pub(crate) fn memory(&self) -> Memory {
        let speed = norm(self.slip_velocity);
        let slip_dir = if self.mode == Mode::Slip && speed > 0.0 {
            [-self.slip_velocity[0] / speed, -self.slip_velocity[1] / speed, -self.slip_velocity[2] / speed]
        } else {
            self.slip_dir
        };
        let v = self.uv.map_or(0.0, |x| x[1]);
        Memory { s: self.s, v, mode: self.mode, slip_dir, slip_normal: self.slip_normal }
    }
}

impl ContactSet {
    /// Find this step's candidates (into `self.contacts`), warm-started from the last step's
    /// contacts; `h` is the time step. Returns whether there is any.
    pub(crate) fn detect(&mut self, bodies: &BodySet, h: f64) -> bool {
        std::mem::swap(&mut self.memory, &mut self.memory_next);
        self.memory.clear();
        if let Some(restored) = self.restored.take() {
            self.memory = restored;
        } else {
            for c in &self.contacts {
                self.memory.insert((c.body.index(), c.obstacle.to_raw(), c.piece), c.memory());
            }
        }
        self.memory_next.clear();
        self.contacts.clear();
        if self.obstacles.is_empty() {
            return false;
        }
        let m = self.subdivisions;
        for (bi, body) in bodies.as_slice().iter().enumerate() {
            let curve = match body {
                Body::Curve(c) => c,
                Body::Surface(sf) => {
                    self.detect_surface(bi, sf, h);
                    continue;
                }
            };
            let r = curve.material().map_or(0.0, |mat| mat.radius);
            let breaks = curve.basis.breaks().to_vec();
            for span in 0..curve.basis.spans() {
                let (s0, s1) = (breaks[span], breaks[span + 1]);
                let e = curve.basis.eval_in_span(span, 0.5 * (s0 + s1), 0);
                let pts = &curve.q[e.first..e.first + e.len];
                let vels = &curve.qd[e.first..e.first + e.len];
                let mut c = [0.0; 3];
                for p in pts {
                    c = axpy(1.0 / e.len as f64, *p, c);
                }
                let rc = pts.iter().map(|p| norm(sub(*p, c))).fold(0.0, f64::max);
                let vmax = vels.iter().map(|v| norm(*v)).fold(0.0, f64::max);
                let margin = r + 2.0 * h * vmax;
                for (oid, ob) in self.obstacles.iter() {
                    let (phi_c, _) = ob.shape.distance(c);
                    if phi_c - rc - r > margin {
                        continue;
                    }
                    for k in 0..m {
                        let a = s0 + (s1 - s0) * k as f64 / m as f64;
                        let b = s0 + (s1 - s0) * (k + 1) as f64 / m as f64;
                        let piece = span * m + k;
                        let key = (bi, oid.to_raw(), piece);
                        let mem = self.memory.get(&key).copied();
                        let s = closest_in_piece(curve, &ob.shape, a, b, mem.map(|x| x.s));
                        let ev = curve.basis.eval(s, 0);
                        let p = ev.combine(0, &curve.q);
                        let (phi, n) = ob.shape.distance(p);
                        let gap = phi - r;
                        if gap >= margin {
                            continue;
                        }
                        // Two pieces whose closest points meet at their common end give one
                        // contact, not two equal rows.
                        if k > 0 || span > 0 {
                            if let Some(last) = self.contacts.last() {
                                let same = last.body.index() == bi && last.obstacle.0 == oid && last.piece + 1 == piece;
                                if same && (last.s - s).abs() <= 1e-9 * (b - a) {
                                    continue;
                                }
                            }
                        }
                        let mut data =
                            TermData { body: BodyId::new(bi), len: ev.len, idx: [0; MAX_TERM], w: [0.0; MAX_TERM] };
                        for j in 0..ev.len {
                            data.idx[j] = ev.first + j;
                            data.w[j] = ev.d[0][j];
                        }
                        let t1 = perpendicular(n);
                        let t2 = cross(n, t1);
                        let mem =
                            mem.unwrap_or(Memory { s, v: 0.0, mode: Mode::Off, slip_dir: [0.0; 3], slip_normal: 0.0 });
                        let mut mode = mem.mode;
                        // A contact keeps its mode only while its friction allows it.
                        if ob.friction == 0.0 && matches!(mode, Mode::Stick | Mode::Slip) {
                            mode = Mode::Normal;
                        } else if ob.friction > 0.0 && mode == Mode::Normal {
                            mode = Mode::Stick;
                        }
                        self.contacts.push(Contact {
                            obstacle: super::ObstacleId(oid),
                            body: BodyId::new(bi),
                            piece,
                            s,
                            uv: None,
                            point: p,
                            normal: n,
                            gap,
                            mode,
                            normal_force: 0.0,
                            friction_force: [0.0; 3],
                            tangents: [t1, t2],
                            slip_dir: mem.slip_dir,
                            slip_normal: mem.slip_normal,
                            data,
                            vel: ev.combine(0, &curve.qd),
                            friction: ob.friction,
                            group: usize::MAX,
                            flips: 0,
                            released: false,
                            slip_velocity: [0.0; 3],
                            radius: r,
                        });
                    }
                }
            }
        }
        !self.contacts.is_empty()
    }
}
