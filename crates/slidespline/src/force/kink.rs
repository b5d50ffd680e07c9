//! Frictionless rings on the discrete spring model (issue 15): a spring that straddles a ring
//! is measured along the path through the ring.
//!
//! The paper's springs (§3.2) join samples `x_k = P(s_k)` at fixed material parameters. When a
//! ring (a sliding point, or a fixed point, with `kink` on) sits at a parameter `s` with
//! `s_a ≤ s < s_b` for the spring from sample `a` to `b = a + gap`, the thread between those
//! two samples runs *through the ring*, but the spring measures the chord `|x_b − x_a|`, which
//! cuts the corner the thread makes there: the energy then depends on where the ring sits
//! between the samples, a ripple of `E*(s)` one sample long that traps the ring (an artificial
//! static friction). Here such a spring is measured along the polyline through the rings'
//! points `w_1 … w_m` (their targets, in order of `s`):
//!
//! ```text
//! L = |w_1 − x_a| + Σ_j |w_{j+1} − w_j| + |x_b − w_m|,     E = ½ k (L − l₀)²,
//! F_a = k (L − l₀) (w_1 − x_a)/|w_1 − x_a|,                F_b = −k (L − l₀) (x_b − w_m)/|x_b − w_m|
//! ```
//!
//! (a spring over a frictionless pulley: the same tension on both sides of the ring). The
//! forces reach the control points through `b_i(s_a)`, `b_i(s_b)` as every spring force does;
//! the reaction at `w_j` is taken by the ring. On the constraint (`P(s) = w`), `L` is
//! continuous in `s`: when `s` crosses a sample `s_k`, `x_k = P(s_k) = w` and the wrapped
//! and the plain measure agree. Bending springs (`gap = 2`) that straddle a ring are wrapped
//! the same way, so the ring is a hinge (the curve is free to kink there, as a thread in an
//! eyelet). Cost: `O(c log c)` for `c` rings plus a constant per ring; the other springs are
//! untouched ([`apply`] adds the difference "wrapped − chord" to what `springs.rs` computed).

use crate::body::{Body, BodySet};
use crate::term::BodyId;

/// A ring on a curve: the curve passes through `point` at parameter `s`.
#[derive(Clone, Copy, Debug)]
pub struct Wrap {
    /// The curve.
    pub body: BodyId,
    /// The ring's parameter (the free variable of a sliding point, the `s` of a fixed point).
    pub s: f64,
    /// The ring's position (the constraint's target).
    pub point: [f64; 3],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = norm(a);
    if l > 0.0 {
        [a[0] / l, a[1] / l, a[2] / l]
    } else {
        [0.0; 3]
    }
}
fn scale(c: f64, a: [f64; 3]) -> [f64; 3] {
    [c * a[0], c * a[1], c * a[2]]
}

/// Replace, for every spring that straddles a ring of `wraps`, its chord force and energy by
/// the wrapped ones: the difference is added to `forces` (one `(n_b, 3)` buffer per body) when
/// given. Returns the energy difference (wrapped − chord), summed over the bodies. `wraps` is
/// sorted here (by body, then `s`).
pub fn apply(bodies: &BodySet, wraps: &mut [Wrap], mut forces: Option<&mut [Vec<[f64; 3]>]>) -> f64 {
    if wraps.is_empty() {
        return 0.0;
    }
    wraps.sort_by(|a, b| a.body.index().cmp(&b.body.index()).then(a.s.total_cmp(&b.s)));
    let mut energy = 0.0;
    let mut start = 0;
    let mut springs_of = Vec::new();
    while start < wraps.len() {
        let body = wraps[start].body;
        let end = start + wraps[start..].iter().take_while(|w| w.body == body).count();
        let group = &wraps[start..end];
        start = end;
        let Body::Curve(curve) = &bodies[body] else { continue };
        let Some(sp) = &curve.springs else { continue };
        let q = curve.control_points();
        let sk = sp.sample_params();
        let nk = sk.len();
        for gap in [1usize, 2] {
            if nk <= gap {
                continue;
            }
            let (_, k) = sp.spring(0, gap);
            if k == 0.0 {
                continue;
            }
            // Springs `a → a + gap` with a ring in [s_a, s_{a+gap}): for a ring in sample
            // interval j (s_j ≤ s < s_{j+1}), a = j + 1 − gap ..= j.
            springs_of.clear();
            for w in group {
                let j = sk.partition_point(|&x| x <= w.s).saturating_sub(1).min(nk - 2);
                for a in (j + 1).saturating_sub(gap)..=j {
                    if a + gap < nk {
                        springs_of.push(a);
                    }
                }
            }
            springs_of.sort_unstable();
            springs_of.dedup();
            for &a in &springs_of {
                let b = a + gap;
                let lo = group.partition_point(|w| w.s < sk[a]);
                let hi = group.partition_point(|w| w.s < sk[b]);
                if lo >= hi {
                    continue;
                }
                let (l0, k) = sp.spring(a, gap);
                let (xa, xb) = (sp.sample(q, a), sp.sample(q, b));
                // Chord (what springs.rs counted) and path through the rings.
                let d = sub(xb, xa);
                let l = norm(d);
                let mut path = norm(sub(group[lo].point, xa)) + norm(sub(xb, group[hi - 1].point));
                for j in lo + 1..hi {
                    path += norm(sub(group[j].point, group[j - 1].point));
                }
                energy += 0.5 * k * ((path - l0) * (path - l0) - (l - l0) * (l - l0));
                let Some(f) = forces.as_deref_mut() else { continue };
                let f = &mut f[body.index()];
                // Wrapped forces minus the chord's: F_a = k (L − l₀) u_first − k (l − l₀) d/l.
                let chord = if l > 0.0 { scale(k * (l - l0) / l, d) } else { [0.0; 3] };
                let t = k * (path - l0);
                let ua = unit(sub(group[lo].point, xa));
                let ub = unit(sub(xb, group[hi - 1].point));
                sp.spread(a, sub(scale(t, ua), chord), f);
                sp.spread(b, sub(chord, scale(t, ub)), f);
            }
        }
    }
    energy
}

/// Stage 0 of a step: move every curve's kink knots to its rings (`wraps`, sorted here), with
/// the `L²` projection of the state ([`crate::body::Curve::set_kinks`]); a curve without a ring
/// gets its base knots back. Rings at an end of `[0, 1]`, or so close to another that their
/// knots would overlap, get no knot (they still wrap the springs). `O(n + c)` per curve whose
/// rings moved (`O(c · n)` when some must be dropped); nothing is done for a curve whose rings
/// did not move.
pub fn follow(bodies: &mut BodySet, wraps: &mut [Wrap]) {
    wraps.sort_by(|a, b| a.body.index().cmp(&b.body.index()).then(a.s.total_cmp(&b.s)));
    let mut at = 0;
    let mut kinks = Vec::new();
    let mut points = Vec::new();
    for (index, body) in bodies.as_mut_slice().iter_mut().enumerate() {
        kinks.clear();
        points.clear();
        while at < wraps.len() && wraps[at].body.index() == index {
            let s = wraps[at].s;
            if s > 0.0 && s < 1.0 && kinks.last() != Some(&s) {
                kinks.push(s);
                points.push(wraps[at].point);
            }
            at += 1;
        }
        let Body::Curve(curve) = body else { continue };
        // The knot is moved every step the ring moved (a lag would hold the ring: with its
        // knot left behind the curve has to turn between the two, which costs energy).
        if curve.kinks.len() == kinks.len()
            && curve.kinks.iter().zip(&kinks).all(|(a, b)| (a - b).abs() <= crate::body::KINK_SNAP)
        {
            continue;
        }
        if curve.set_kinks(&kinks, Some(&points), true) {
            continue;
        }
        // Some cannot have their knot: keep those that can, in order.
        let mut kept: Vec<f64> = Vec::with_capacity(kinks.len());
        for &k in &kinks {
            kept.push(k);
            if curve.kinked_knots_ok(&kept) {
                continue;
            }
            kept.pop();
        }
        curve.set_kinks(&kept, None, true);
    }
}
