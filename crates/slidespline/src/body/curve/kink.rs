//! Kinks: a knot of multiplicity `p` that follows a sliding point's free parameter (issue 15),
//! so the curve is C⁰ there and C² elsewhere. Moving it is a re-parameterisation of the
//! discretisation, not of the material (the material coordinate is `s`: the density is uniform
//! in `s`, the springs' samples stay at their `s_k`).
//!
//! A move inside the kink's knot window (every step the ring slides) is local, `O(p³)`, in
//! [`super::kink_move`]. A change of window (the ring crossed about a knot span)
//! or of the number of kinks rebuilds the curve with the global `L²` projection
//! ([`Curve::set_kinks`]), `O(n)`, which never raises the kinetic energy.

use super::factor::Bordered;
use super::*;
use crate::math::band::BandCholesky;

impl Curve {
    /// The knot vector with a knot of multiplicity `p` at each of `kinks` (increasing), each
    /// replacing the `p` interior knots of the base vector nearest to it, so that the number of
    /// control points stays `n`; `None` if it cannot be made (not a B-spline, a kink outside
    /// `(0, 1)`, two kinks sharing knots).
    fn kinked_knots(&self, kinks: &[f64]) -> Option<(Vec<f64>, Vec<usize>)> {
        let base = self.base_knots.as_ref()?;
        let p = self.basis.degree();
        let n = self.q.len();
        // Interior knots base[p+1 .. n), the domain ends base[p] = 0 and base[n] = 1.
        let interior = &base[p + 1..n];
        let mut removed = vec![false; interior.len()];
        let mut windows = Vec::with_capacity(kinks.len());
        for &k in kinks {
            if !(k > 0.0 && k < 1.0) || interior.len() < p {
                return None;
            }
            // The p consecutive interior knots whose middle is nearest to k; the window of
            // the same kink before is kept while k is within one knot spacing of its middle
            // (hysteresis: a ring resting half-way between two windows would otherwise switch
            // back and forth, each switch a projection that need not lower the potential energy).
            let middle = |a: usize| 0.5 * (interior[a] + interior[a + p - 1]);
            let nearest = (0..=interior.len() - p)
                .min_by(|&a, &b| (middle(a) - k).abs().total_cmp(&(middle(b) - k).abs()))
                .expect("non-empty");
            let i = windows.len();
            let start = match self.windows.get(i) {
                Some(&w) if self.windows.len() == kinks.len() && w + p <= interior.len() => {
                    let spacing = interior[(w + p).min(interior.len() - 1)] - interior[w.saturating_sub(1)];
                    if (middle(w) - k).abs() <= spacing / (p as f64 + 1.0) {
                        w
                    } else {
                        nearest
                    }
                }
                _ => nearest,
            };
            let lo = if start == 0 { 0.0 } else { interior[start - 1] };
            let hi = if start + p == interior.len() { 1.0 } else { interior[start + p] };
            if !(k > lo && k < hi) || removed[start..start + p].iter().any(|&r| r) {
                return None;
            }
            removed[start..start + p].iter_mut().for_each(|r| *r = true);
            windows.push(start);
        }
        let mut inner: Vec<f64> = interior.iter().zip(&removed).filter(|(_, &r)| !r).map(|(&t, _)| t).collect();
        inner.extend(kinks.iter().flat_map(|&k| std::iter::repeat_n(k, p)));
        inner.sort_by(f64::total_cmp);
        // A kink equal to a kept knot would raise its multiplicity above p.
        if inner.windows(p + 1).any(|w| w[0] == w[p]) {
            return None;
        }
        let mut out = base[..=p].to_vec();
        out.extend(inner);
        out.extend_from_slice(&base[n..]);
        Some((out, windows))
    }

    /// Move the curve's kink knots to `kinks` (issue 15). The basis, mass, stiffness, gravity
    /// integrals and spring weights are rebuilt for the new knots; with `project`, the state is
    /// carried over by the `L²` projection of `P(s)` and `Ṗ(s)` on the new basis,
    ///
    /// ```text
    /// M' q' = m ∫ b'_i(s) P(s) ds,        M' q̇' = m ∫ b'_i(s) Ṗ(s) ds        (Gauss–Legendre on
    /// the union of the old and new breaks: exact, the integrands are piecewise polynomial)
    /// ```
    ///
    /// which keeps the total mass `m` (ρ is uniform in `s`) and the linear momentum
    /// `m ∫ Ṗ ds` exactly (the constants are in the new space), moves no material (the
    /// springs' samples stay at their parameters, with their rest lengths), and does not raise
    /// the kinetic energy (a projection in the `M` norm). The positions' projection is
    /// constrained to pass through `through[j]` at the new kinks (the rings' targets; `P(κ_j)`
    /// when not given), `P'(κ_j) = through[j]`, so that the rings' constraints hold exactly after
    /// the move (shapes in both spaces are still kept exactly). Returns false (nothing changed) if the
    /// knots cannot be made ([`Curve::kinked_knots`]).
    pub(crate) fn set_kinks(&mut self, kinks: &[f64], through: Option<&[[f64; 3]]>, project: bool) -> bool {
        if kinks == self.kinks.as_slice() {
            return true;
        }
        if self.move_kinks_locally(kinks, through, project) {
            return true;
        }
        let (knots, windows) = if kinks.is_empty() {
            match &self.base_knots {
                Some(k) => (k.clone(), Vec::new()),
                None => return false,
            }
        } else {
            match self.kinked_knots(kinks) {
                Some(k) => k,
                None => return false,
            }
        };
        let n = self.q.len();
        let p = self.basis.degree();
        let Ok(basis) = Basis::bspline_with_knots(n, p, &knots) else { return false };
        // A material keeps its rest shape P₀(u) and takes the new basis' quadrature
        // (`force::material::rest`): M = ρA ∫ b_i b_j ℓ₀ and ∫ b_i ℓ₀ from its points.
        let mut material = self.material.clone();
        let (mass, mat_integrals) = match &mut material {
            Some(mat) => {
                mat.rebuild_points(&basis);
                let (mb, int) = mat.mass(n);
                let length = mat.rest_length();
                (mb, Some(int.iter().map(|v| v / length).collect::<Vec<f64>>()))
            }
            None => {
                let g = basis.gram(0, 0);
                (Band::combine(self.params.mass, &g, 0.0, &g), None)
            }
        };
        let Some(mass_llt) = BandCholesky::new(&mass) else { return false };
        if project {
            // Right-hand sides ∫ b'_i P and ∫ b'_i Ṗ, row-major (n × 6), times m.
            let mut rhs = vec![0.0; 6 * n];
            let mut cuts: Vec<f64> = self.basis.breaks().iter().chain(basis.breaks()).copied().collect();
            if let Some(mat) = &material {
                cuts.extend_from_slice(mat.rest_breaks());
            }
            cuts.sort_by(f64::total_cmp);
            cuts.dedup();
            let (x, w) = crate::basis::gauss_legendre(p + 1);
            let m = self.params.mass;
            // The mass measure: m ds, or ρA ℓ₀ ds for a material.
            let measure = |s: f64| material.as_ref().map_or(m, |mat| mat.params.density * mat.rest_weight(s));
            for c in cuts.windows(2) {
                let half = 0.5 * (c[1] - c[0]);
                if half <= 0.0 {
                    continue;
                }
                for (xi, wi) in x.iter().zip(&w) {
                    let s = c[0] + half * (xi + 1.0);
                    let old = self.basis.eval(s, 0);
                    let (pos, vel) = (old.combine(0, &self.q), old.combine(0, &self.qd));
                    let new = basis.eval(s, 0);
                    let ms = measure(s);
                    for j in 0..new.len {
                        let f = ms * wi * half * new.d[0][j];
                        let r = &mut rhs[6 * (new.first + j)..6 * (new.first + j) + 6];
                        for a in 0..3 {
                            r[a] += f * pos[a];
                            r[3 + a] += f * vel[a];
                        }
                    }
                }
            }
            let (mut pos, mut vel): (Vec<f64>, Vec<f64>) = (
                rhs.chunks_exact(6).flat_map(|r| [r[0], r[1], r[2]]).collect(),
                rhs.chunks_exact(6).flat_map(|r| [r[3], r[4], r[5]]).collect(),
            );
            mass_llt.solve_rows_in_place(&mut vel, 3);
            if let Some(int) = &mat_integrals {
                // A material's projection keeps the momentum m Σ I_i q̇_i up to the quadrature
                // error of ∫ ℓ₀ (the rules differ): restored exactly by a uniform velocity
                // (Σ_i b_i = 1, so it is in the space; Σ_i I_i = 1).
                for x in 0..3 {
                    let before: f64 = self.integrals.iter().zip(&self.qd).map(|(i, v)| i * v[x]).sum();
                    let after: f64 = int.iter().enumerate().map(|(i, v)| v * vel[3 * i + x]).sum();
                    let dv = (before - after) / int.iter().sum::<f64>();
                    (0..n).for_each(|i| vel[3 * i + x] += dv);
                }
            }
            // Positions: the same projection with the curve kept through its old points at the
            // kinks, P'(κ_j) = P(κ_j) (there P' is the one control point c_j of weight 1, so the
            // rings' constraints keep their residuals): rows and columns c_j of M' replaced by
            // the identity, their couplings moved to the right-hand side.
            let mut fixed: Vec<(usize, [f64; 3])> = Vec::with_capacity(kinks.len());
            for (i, &k) in kinks.iter().enumerate() {
                let e = basis.eval(k, 0);
                let j = (0..e.len).max_by(|&a, &b| e.d[0][a].total_cmp(&e.d[0][b])).expect("non-empty");
                let x = through.and_then(|t| t.get(i).copied()).unwrap_or_else(|| self.eval(k, 0));
                fixed.push((e.first + j, x));
            }
            let mut a = mass.clone();
            for &(c, x) in &fixed {
                for i in c.saturating_sub(p)..(c + p + 1).min(n) {
                    if fixed.iter().all(|&(f, _)| f != i) {
                        let v = a.get(i, c);
                        for d in 0..3 {
                            pos[3 * i + d] -= v * x[d];
                        }
                    }
                }
            }
            for &(c, x) in &fixed {
                for i in c.saturating_sub(p)..(c + p + 1).min(n) {
                    let v = a.get(i, c);
                    a.add(i, c, -v);
                    if i != c {
                        a.add(c, i, -v);
                    }
                }
                a.add(c, c, 1.0);
                pos[3 * c..3 * c + 3].copy_from_slice(&x);
            }
            let Some(a_llt) = BandCholesky::new(&a) else { return false };
            a_llt.solve_rows_in_place(&mut pos, 3);
            for i in 0..n {
                self.q[i] = [pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]];
                self.qd[i] = [vel[3 * i], vel[3 * i + 1], vel[3 * i + 2]];
            }
        }
        if self.params.stretch > 0.0 || self.params.bend > 0.0 {
            self.k1 = basis.gram(1, 1);
            self.k2 = basis.gram(2, 2);
            self.stiffness = Band::combine(self.params.stretch, &self.k1, self.params.bend, &self.k2);
            self.k_stale = false;
        } else {
            // Not used while α = β = 0 (forces() skips them); rebuilt by set_params.
            self.k_stale = true;
        }
        self.integrals = mat_integrals.unwrap_or_else(|| basis.integrals());
        if material.is_some() {
            self.material = material;
        }
        if let Some(sp) = &mut self.springs {
            sp.reweight(&basis);
        }
        // The first copy of each kink in the knot vector, and the blocks C of the
        // factorisation that later moves update ([`super::factor`]).
        self.kink_at = kinks.iter().map(|&k| knots.partition_point(|&t| t < k)).collect();
        let blocks: Vec<(usize, usize)> =
            self.kink_at.iter().map(|&j| (j.saturating_sub(p + 1), (j + p).min(n))).collect();
        self.mass_llt = match (kinks.is_empty(), Bordered::new(&mass, &blocks)) {
            (false, Some(f)) => MassFactor::Bordered(Box::new(f)),
            _ => MassFactor::Band(mass_llt),
        };
        self.mass = mass;
        self.basis = basis;
        self.kinks.clear();
        self.kinks.extend_from_slice(kinks);
        self.windows = windows;
        true
    }

    /// Whether kink knots at `kinks` can be made.
    pub(crate) fn kinked_knots_ok(&self, kinks: &[f64]) -> bool {
        kinks.is_empty() || self.kinked_knots(kinks).is_some()
    }

    /// The kink knots now (issue 15).
    pub fn kinks(&self) -> &[f64] {
        &self.kinks
    }

    /// Put kink knots at `kinks` (increasing, in `(0, 1)`) without moving the state: the
    /// control points and velocities are then read on the kinked basis (a saved kinked state,
    /// issue 15). `[]` gives the base knots back. A clear error naming `kinks`, state unchanged,
    /// when the knots cannot be made (not a B-spline, outside `(0, 1)`, not increasing, two
    /// kinks sharing knots).
    pub fn set_kink_knots(&mut self, kinks: &[f64]) -> crate::error::Result<()> {
        if let Some(i) = kinks.iter().position(|k| !(*k > 0.0 && *k < 1.0)) {
            return Err(Error::arg("kinks", format!("must lie in (0, 1), kinks[{i}] = {}", kinks[i])));
        }
        if kinks.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::arg("kinks", format!("must be increasing, got {kinks:?}")));
        }
        if !kinks.is_empty() && !self.kinked_knots_ok(kinks) {
            return Err(Error::arg(
                "kinks",
                format!("no knot vector with kinks at {kinks:?} (too close together, or not a B-spline curve)"),
            ));
        }
        if !self.set_kinks(kinks, None, false) {
            return Err(Error::arg("kinks", "this curve cannot kink (not a B-spline)"));
        }
        Ok(())
    }

    /// If `s` is at a kink knot (within [`KINK_SNAP`]), the span on the other side of the kink
    /// from [`Basis::span_of`]`(s)` (their one-sided derivatives differ there).
    pub(crate) fn kink_other_span(&self, s: f64) -> Option<usize> {
        let &k = self.kinks.iter().find(|&&k| (s - k).abs() <= KINK_SNAP)?;
        let right = self.basis.span_of(k);
        if right == 0 {
            return None;
        }
        Some(if self.basis.span_of(s) == right { right - 1 } else { right })
    }
}

/// A ring whose parameter moved by at most this since its knot was placed keeps the knot
/// (it is at the kink: [`Curve::kink_other_span`]): zero, the knot follows every move.
/// Measured (41 points, `bench/kink.py` scene): the "1e-11 per step" the ring moved at the
/// bench's rest criterion (kinetic energy 1e-14 J) is the ring still settling (the smooth
/// thread creeps 4e-12 per step there too); settled, the kinked ring jitters by 2e-15 per step
/// (2e-14 with the former global projection, the smooth ring 1e-16: each move re-projects the
/// curve, whose round-off the stiff springs answer). A dead band of 1e-13 makes it worse,
/// 1.7e-13 per step with 1e4 times the kinetic energy: a ring off its knot sees a one-sided tangent and drifts to the band's edge, where
/// the knot jumps. Every move costs the same `O(p³)` update, so there is nothing to save.
pub(crate) const KINK_SNAP: f64 = 0.0;
