//! Kinks: a knot of multiplicity `p` that follows a sliding point's free parameter (issue 15),
//! so the curve is C⁰ there and C² elsewhere. Moving it is a re-parameterisation: the state is
//! carried to the new basis by an L² projection that keeps the total mass and the linear
//! momentum exactly, never raises the kinetic energy, and keeps the curve through each ring.

use super::*;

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
        // A material's quadrature and rest shape belong to its basis: not moved (yet).
        if self.material.is_some() {
            return false;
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
        let g = basis.gram(0, 0);
        let mass = Band::combine(self.params.mass, &g, 0.0, &g);
        let Some(mass_llt) = BandCholesky::new(&mass) else { return false };
        if project {
            // Right-hand sides ∫ b'_i P and ∫ b'_i Ṗ, row-major (n × 6), times m.
            let mut rhs = vec![0.0; 6 * n];
            let mut cuts: Vec<f64> = self.basis.breaks().iter().chain(basis.breaks()).copied().collect();
            cuts.sort_by(f64::total_cmp);
            cuts.dedup();
            let (x, w) = crate::basis::gauss_legendre(p + 1);
            let m = self.params.mass;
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
                    for j in 0..new.len {
                        let f = m * wi * half * new.d[0][j];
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
        self.integrals = basis.integrals();
        if let Some(sp) = &mut self.springs {
            sp.reweight(&basis);
        }
        self.mass = mass;
        self.mass_llt = mass_llt;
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

    /// Whether `s` is one of the kink knots (its one-sided derivatives differ).
    pub(crate) fn is_kink(&self, s: f64) -> bool {
        self.kinks.contains(&s)
    }
}

#[cfg(test)]
mod tests {
    //! Moving kink knots (issue 15): what the re-parameterisation keeps.
    use super::super::*;

    fn curve(n: usize) -> Curve {
        let q: Vec<[f64; 3]> = (0..n)
            .map(|i| [i as f64 / n as f64, (1.3 * i as f64).sin() * 0.1, (0.7 * i as f64).cos() * 0.05])
            .collect();
        let params = CurveParams { mass: 0.3, stretch: 1.0, bend: 0.01, damping: 0.0 };
        let sp = SpringParams { stretch: 50.0, bend: 0.1, samples: 2 };
        let mut c = Curve::new(Basis::bspline(n, 3).unwrap(), q, params, Some(sp)).unwrap();
        c.qd = (0..n).map(|i| [(0.9 * i as f64).cos(), 0.3 * (i as f64).sin(), 0.2]).collect();
        c
    }
    /// `m ∫ Ṗ ds`, `m` (Gauss–Legendre on the basis' spans, exact for the polynomials).
    fn momentum(c: &Curve) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (qd, int) in c.qd.iter().zip(&c.integrals) {
            for a in 0..3 {
                out[a] += c.params.mass * int * qd[a];
            }
        }
        out
    }
    fn total_mass(c: &Curve) -> f64 {
        let ones = vec![[1.0, 0.0, 0.0]; c.len()];
        c.mass.quad3(&ones)
    }

    #[test]
    fn kink_knot_has_multiplicity_p_and_keeps_n() {
        let mut c = curve(21);
        assert!(c.set_kinks(&[0.4321], None, true));
        let k = c.basis.knots().unwrap();
        assert_eq!(k.len(), 21 + 3 + 1);
        assert_eq!(k.iter().filter(|&&t| t == 0.4321).count(), 3);
        assert_eq!(c.len(), 21);
        // C⁰ there: one-sided tangents differ for a generic shape, the position is shared.
        let span = c.basis.span_of(0.4321);
        let (l, r) = (c.basis.eval_in_span(span - 1, 0.4321, 1), c.basis.eval_in_span(span, 0.4321, 1));
        let (pl, pr) = (l.combine(0, &c.q), r.combine(0, &c.q));
        assert!((0..3).all(|a| (pl[a] - pr[a]).abs() < 1e-12));
        // Generic control points (not the projected ones) make a kink.
        let q: Vec<[f64; 3]> = (0..21).map(|i| [(i * i % 7) as f64, (i % 3) as f64, 0.0]).collect();
        let (tl, tr) = (l.combine(1, &q), r.combine(1, &q));
        assert!((0..3).any(|a| (tl[a] - tr[a]).abs() > 1e-3));
        // Two kinks whose knots would overlap are refused, state unchanged.
        let before = c.q.clone();
        assert!(!c.set_kinks(&[0.40, 0.41], None, true));
        assert_eq!(c.q, before);
        assert_eq!(c.kinks(), &[0.4321]);
        // Outside (0, 1) refused.
        assert!(!c.set_kinks(&[0.0], None, true));
    }

    #[test]
    fn moving_a_kink_keeps_mass_and_momentum_and_does_not_raise_kinetic_energy() {
        let mut c = curve(25);
        let (m0, p0, ke0) = (total_mass(&c), momentum(&c), c.kinetic_energy());
        let mut ke = ke0;
        // Walk the kink across several knot spans (window shifts included), and remove it.
        for k in 0..40 {
            let s = 0.3 + 0.004 * k as f64;
            assert!(c.set_kinks(&[s], None, true), "kink at {s}");
            let (m, p) = (total_mass(&c), momentum(&c));
            assert!((m - m0).abs() < 1e-12 * m0, "mass {m} vs {m0}");
            for a in 0..3 {
                assert!((p[a] - p0[a]).abs() < 1e-12, "momentum {p:?} vs {p0:?}");
            }
            let now = c.kinetic_energy();
            assert!(now <= ke * (1.0 + 1e-12), "kinetic energy rose: {now} > {ke}");
            ke = now;
        }
        assert!(c.set_kinks(&[], None, true));
        assert!(c.kinks().is_empty());
        let p = momentum(&c);
        for a in 0..3 {
            assert!((p[a] - p0[a]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_shape_in_both_spaces_is_kept_exactly() {
        // A straight line P(s) = a + b s with a uniform velocity lies in every cubic spline
        // space: the projection reproduces it (round-off), whatever the kinks.
        let n = 17;
        let mut c = curve(n);
        let g: Vec<f64> = {
            let k = c.basis.knots().unwrap().to_vec();
            (0..n).map(|i| (k[i + 1] + k[i + 2] + k[i + 3]) / 3.0).collect()
        };
        c.q = g.iter().map(|&t| [0.2 + t, -0.5 * t, 3.0 * t]).collect();
        c.qd = vec![[0.1, 0.2, -0.3]; n];
        for kinks in [vec![0.37], vec![0.21, 0.66], vec![]] {
            assert!(c.set_kinks(&kinks, None, true));
            for j in 0..=50 {
                let s = j as f64 / 50.0;
                let (p, v) = (c.eval(s, 0), c.basis.eval(s, 0).combine(0, &c.qd));
                let want = [0.2 + s, -0.5 * s, 3.0 * s];
                for a in 0..3 {
                    assert!((p[a] - want[a]).abs() < 1e-12, "P({s}) = {p:?}, want {want:?}");
                }
                assert!((v[0] - 0.1).abs() < 1e-12 && (v[1] - 0.2).abs() < 1e-12 && (v[2] + 0.3).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn springs_keep_their_rest_lengths_and_material_samples() {
        let mut c = curve(21);
        let before = c.springs.clone().unwrap();
        assert!(c.set_kinks(&[0.55], None, true));
        let after = c.springs.as_ref().unwrap();
        assert_eq!(before.sample_params(), after.sample_params());
        for a in 0..before.sample_params().len() - 1 {
            assert_eq!(before.spring(a, 1), after.spring(a, 1));
        }
        // The weights are the new basis at the same parameters.
        for (k, &s) in after.sample_params().iter().enumerate() {
            let x = after.sample(&c.q, k);
            let want = c.eval(s, 0);
            assert!((0..3).all(|a| (x[a] - want[a]).abs() < 1e-12));
        }
    }
}
