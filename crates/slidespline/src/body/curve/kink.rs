//! Kinks: a knot of multiplicity `p` that follows a sliding point's free parameter (issue 15),
//! so the curve is C⁰ there and C² elsewhere. Moving it is a re-parameterisation of the
//! discretisation, not of the material (the material coordinate is `s`: the density is uniform
//! in `s`, the springs' samples stay at their `s_k`).
//!
//! A move inside the kink's knot window ([`Curve::move_kinks_locally`], every step the ring
//! slides) changes the `2p + 1` basis functions `N_i`, `i ∈ C = [j − p − 1, j + p − 1]`, that
//! contain the knot: only their control points, the rows `C` of `M`, `K1`, `K2`, their gravity
//! integrals, the spring samples on their spans and the Schur complement of the mass
//! factorisation ([`super::factor`]) are recomputed, `O(p³)` per kink, independent of `n`.
//! What it keeps:
//! - the total mass `m` (exactly: `Σ_ij M_ij = m ∫ (Σ b_i)² = m`, any basis);
//! - the linear momentum `m ∫ Ṗ ds` (exactly: a constraint of the velocities' projection);
//! - the material each control point outside `C` carries (its basis function, mass row, control
//!   point and velocity are unchanged, bit for bit);
//! - the ring's point `P(κ) = through` (exactly: the control point of weight 1 at a knot of
//!   multiplicity `p`);
//! - any shape and velocity field that both bases represent (reproduced to round-off).
//!
//! - the kinetic energy up to the square of the projection's error: the velocities' projection
//!   is also constrained by `∫ (Ṗ' − Ṗ) · Ṗ = 0`, so that `T' − T = ½ m ∫ |Ṗ' − Ṗ|² ≥ 0`,
//!   second order in the move (without that constraint the change is first order, of either
//!   sign: a ring sliding a distance `D` in moves of `δ` would change `T` by `O(D)`, with it by
//!   `O(D δ)`).
//!
//! A change of window (the ring crossed about a knot span)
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
        // A material's quadrature and rest shape belong to its basis: not moved (yet).
        if self.material.is_some() {
            return false;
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

    /// Whether the kink `i`, now in knot window `windows[i]`, may move to `k` without changing
    /// its window (the hysteresis of [`Curve::kinked_knots`]) nor its order among the knots.
    fn keeps_window(&self, i: usize, k: f64, kinks: &[f64]) -> bool {
        let (Some(base), Some(u)) = (self.base_knots.as_ref(), self.basis.knots()) else { return false };
        let (p, n) = (self.basis.degree(), self.q.len());
        let interior = &base[p + 1..n];
        let (Some(&w), Some(&j)) = (self.windows.get(i), self.kink_at.get(i)) else { return false };
        if !(k > 0.0 && k < 1.0) || w + p > interior.len() || j < p + 1 || j + p > n {
            return false;
        }
        let middle = 0.5 * (interior[w] + interior[w + p - 1]);
        let spacing = interior[(w + p).min(interior.len() - 1)] - interior[w.saturating_sub(1)];
        if (middle - k).abs() > spacing / (p as f64 + 1.0) {
            return false;
        }
        // Its neighbours in the knot vector: a base knot, or the next kink's copies (which
        // move too: kinks are increasing).
        let below = if i > 0 && self.kink_at[i - 1] + p == j { kinks[i - 1] } else { u[j - 1] };
        let above = if i + 1 < kinks.len() && self.kink_at[i + 1] == j + p { kinks[i + 1] } else { u[j + p] };
        k > below && k < above
    }

    /// Whether [`Curve::move_kinks_locally`] can move the kinks to `kinks`.
    pub(crate) fn moves_locally(&self, kinks: &[f64]) -> bool {
        !kinks.is_empty()
            && kinks.len() == self.kinks.len()
            && matches!(self.mass_llt, MassFactor::Bordered(_))
            && (0..kinks.len()).all(|i| self.keeps_window(i, kinks[i], kinks))
    }

    /// Move the kinks to `kinks` inside their knot windows (module docs): `O(c p³)`, the
    /// state carried by the local projection of [`Curve::move_kink`]. Returns false, nothing
    /// changed, when a kink would leave its window or the number of kinks changes.
    pub(crate) fn move_kinks_locally(&mut self, kinks: &[f64], through: Option<&[[f64; 3]]>, project: bool) -> bool {
        if !self.moves_locally(kinks) {
            return false;
        }
        for (i, &k) in kinks.iter().enumerate() {
            if k != self.kinks[i] {
                let x = through.and_then(|t| t.get(i).copied());
                self.move_kink(i, k, x, project);
            }
        }
        let mass = &self.mass;
        let ok = match &mut self.mass_llt {
            MassFactor::Bordered(f) => f.update(mass).is_some(),
            MassFactor::Band(_) => false,
        };
        if !ok {
            // Not expected (M stays positive definite): factor it again from scratch.
            let p = self.basis.degree();
            let blocks: Vec<(usize, usize)> =
                self.kink_at.iter().map(|&j| (j.saturating_sub(p + 1), (j + p).min(self.q.len()))).collect();
            self.mass_llt = match Bordered::new(&self.mass, &blocks) {
                Some(f) => MassFactor::Bordered(Box::new(f)),
                None => MassFactor::band(&self.mass).expect("the mass matrix is positive definite"),
            };
        }
        true
    }

    /// Move kink `i` (first copy at knot `j`) to `k`, inside its window. With `project`, the
    /// control points and velocities of the changed functions `C = [j − p − 1, j + p − 1]` are
    /// the local `L²` projection of the old curve on the new functions, the others kept:
    ///
    /// ```text
    /// min ∫ |Σ_{a∈C} c_a b'_a − u_C|² ds,      u_C = Σ_{a∈C} q_a b_a   (old functions),
    /// positions:  c_{j−1} = through          (P'(κ') = c_{j−1}: the ring stays on the curve)
    /// velocities: Σ_a c_a ∫ b'_a = ∫ u_C     (the linear momentum m ∫ Ṗ is kept),
    ///             ∫ (Σ_a c_a b'_a − u_C) · Ṗ = 0   (T' − T = ½ m ∫ |Ṗ' − Ṗ|²)
    /// ```
    ///
    /// (Gauss–Legendre, `p + 1` points on each interval of the old and new breaks: exact, the
    /// integrands are piecewise polynomials of degree `2p`). Then the rows `C` of `M`, `K1`,
    /// `K2`, `∫ b_a` and the spring samples on the spans of `C` are recomputed.
    fn move_kink(&mut self, i: usize, k: f64, through: Option<[f64; 3]>, project: bool) {
        let (p, n) = (self.basis.degree(), self.q.len());
        let j = self.kink_at[i];
        let (c0, c1) = (j.saturating_sub(p + 1), (j + p).min(n));
        let nc = c1 - c0;
        let inc = |g: usize| g >= c0 && g < c1;
        let u = self.basis.knots().expect("a kinked curve is a B-spline");
        let (r0, r1) = (u[c0], u[(c1 + p).min(n + p)]);
        let (gx, gw) = crate::basis::gauss_legendre_cached(p + 1);
        // The intervals of the old and new breaks on the support of C, and their
        // quadrature points (s, weight).
        let mut cuts: Vec<f64> = Vec::with_capacity(4 * p + 4);
        let br = self.basis.breaks();
        cuts.extend(br[br.partition_point(|&b| b < r0)..br.partition_point(|&b| b <= r1)].iter().copied());
        cuts.push(k);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        // Old u_C, u̇_C and u̇ at the points (positions and velocities of the old curve).
        let mut old: Vec<([f64; 3], [f64; 3], [f64; 3])> = Vec::with_capacity(cuts.len() * (p + 1));
        let mut old_at = |s_mid: f64, s: f64| {
            let e = self.basis.eval_in_span(self.basis.span_of(s_mid), s, 0);
            let (mut pos, mut vel) = ([0.0; 3], [0.0; 3]);
            for a in 0..e.len {
                let g = e.first + a;
                if inc(g) {
                    for x in 0..3 {
                        pos[x] += e.d[0][a] * self.q[g][x];
                        vel[x] += e.d[0][a] * self.qd[g][x];
                    }
                }
            }
            old.push((pos, vel, e.combine(0, &self.qd)));
        };
        if project {
            for c in cuts.windows(2) {
                let (mid, half) = (0.5 * (c[0] + c[1]), 0.5 * (c[1] - c[0]));
                for xi in gx {
                    old_at(mid, c[0] + half * (xi + 1.0));
                }
            }
        }
        let x_ring = through.unwrap_or_else(|| self.eval(k, 0));
        let moved = self.basis.move_knots(j, &[k; crate::basis::MAX_DEGREE][..p]);
        debug_assert!(moved.is_some(), "checked by keeps_window");
        self.kinks[i] = k;
        // Rows C of M, K1, K2 and ∫ b_a (the entries between two functions outside C are
        // unchanged), on the same points, with the projection's right-hand sides:
        // ∫ b'_a u_C, ∫ b'_a u̇_C, ∫ b'_a u̇ (the kinetic energy's constraint), ∫ u̇_C, ∫ u̇_C · u̇.
        let with_k = !self.k_stale && (self.params.stretch > 0.0 || self.params.bend > 0.0);
        self.k_stale |= !with_k;
        let nd = if with_k { 2 } else { 0 };
        let m = self.params.mass;
        // Dense local Gram blocks (M/m, K1, K2) on the functions [f0, f0 + w) that reach the
        // region, accumulated on the points, then copied into the bands for the pairs in C.
        let f0 = c0.saturating_sub(p);
        let w = (c1 + p).min(n) - f0;
        let mut loc = vec![0.0; 3 * w * w];
        let mut ints = vec![0.0; nc];
        let mut rhs = vec![0.0; nc * 9];
        let (mut mom, mut e_c) = ([0.0; 3], 0.0);
        let mut q_at = 0;
        for c in cuts.windows(2) {
            let (mid, half) = (0.5 * (c[0] + c[1]), 0.5 * (c[1] - c[0]));
            let span = self.basis.span_of(mid);
            for (xi, wi) in gx.iter().zip(gw) {
                let e = self.basis.eval_in_span(span, c[0] + half * (xi + 1.0), nd);
                let wt = wi * half;
                let l0 = e.first - f0;
                for a in 0..e.len {
                    let row = (l0 + a) * w + l0;
                    let wa = wt * e.d[0][a];
                    for b in 0..e.len {
                        loc[row + b] += wa * e.d[0][b];
                    }
                    if with_k {
                        let (w1, w2) = (wt * e.d[1][a], wt * e.d[2][a]);
                        for b in 0..e.len {
                            loc[w * w + row + b] += w1 * e.d[1][b];
                            loc[2 * w * w + row + b] += w2 * e.d[2][b];
                        }
                    }
                    let ga = e.first + a;
                    if inc(ga) {
                        ints[ga - c0] += wa;
                        if project {
                            let (pos, vel, full) = old[q_at];
                            let r = &mut rhs[(ga - c0) * 9..(ga - c0) * 9 + 9];
                            for x in 0..3 {
                                r[x] += wa * pos[x];
                                r[3 + x] += wa * vel[x];
                                r[6 + x] += wa * full[x];
                            }
                        }
                    }
                }
                if project {
                    let (_, vel, full) = old[q_at];
                    for x in 0..3 {
                        mom[x] += wt * vel[x];
                        e_c += wt * vel[x] * full[x];
                    }
                    q_at += 1;
                }
            }
        }
        let set = |band: &mut Band, i: usize, j: usize, v: f64| {
            let d = v - band.get(i, j);
            band.add(i, j, d);
            if i != j {
                band.add(j, i, d);
            }
        };
        let (alpha, beta) = (self.params.stretch, self.params.bend);
        for ga in c0..c1 {
            self.integrals[ga] = ints[ga - c0];
            for gb in ga.saturating_sub(p)..(ga + p + 1).min(n) {
                if gb < ga && inc(gb) {
                    continue;
                }
                let at = (ga - f0) * w + gb - f0;
                set(&mut self.mass, ga, gb, m * loc[at]);
                if with_k {
                    let (k1, k2) = (loc[w * w + at], loc[2 * w * w + at]);
                    set(&mut self.k1, ga, gb, k1);
                    set(&mut self.k2, ga, gb, k2);
                    set(&mut self.stiffness, ga, gb, alpha * k1 + beta * k2);
                }
            }
        }
        if let Some(sp) = &mut self.springs {
            sp.reweight_range(&self.basis, r0, if r1 >= 1.0 { f64::INFINITY } else { r1 });
        }
        if !project {
            return;
        }
        // The normal equations on the new functions C: G c = r, G = M_CC / m (dense, nc ≤ 2p + 1).
        let mut g = vec![0.0; nc * nc];
        for a in 0..nc {
            for b in 0..nc {
                g[a * nc + b] = self.mass.get(c0 + a, c0 + b) / m;
            }
        }
        let h: Vec<f64> = (0..nc).flat_map(|a| [rhs[a * 9 + 6], rhs[a * 9 + 7], rhs[a * 9 + 8]]).collect();
        // Velocities: w₀ = G⁻¹ r, then the constraints A w = a (momentum on each axis,
        // ∫ (w − u̇_C) · u̇ = 0 for the kinetic energy) by their multipliers μ:
        // w = w₀ − G⁻¹ Aᵀ μ, (A G⁻¹ Aᵀ) μ = A w₀ − a.
        let mut vel: Vec<f64> = (0..nc).flat_map(|a| [rhs[a * 9 + 3], rhs[a * 9 + 4], rhs[a * 9 + 5]]).collect();
        let (mut gi, mut hi) = (ints.clone(), h.clone());
        let chol = dense_cholesky(&g, nc);
        dense_solve(&chol, nc, &mut vel, 3);
        dense_solve(&chol, nc, &mut gi, 1);
        dense_solve(&chol, nc, &mut hi, 3);
        let dot = |a: &[f64], sa: usize, oa: usize, b: &[f64], sb: usize, ob: usize| -> f64 {
            (0..nc).map(|r| a[r * sa + oa] * b[r * sb + ob]).sum()
        };
        let ggi = dot(&ints, 1, 0, &gi, 1, 0);
        let ge: [f64; 3] = std::array::from_fn(|x| dot(&ints, 1, 0, &hi, 3, x));
        let ee: f64 = (0..3).map(|x| dot(&h, 3, x, &hi, 3, x)).sum();
        let res_m: [f64; 3] = std::array::from_fn(|x| dot(&ints, 1, 0, &vel, 3, x) - mom[x]);
        let res_e: f64 = (0..3).map(|x| dot(&h, 3, x, &vel, 3, x)).sum::<f64>() - e_c;
        // Eliminate the momentum rows: the energy row's pivot; none (the constraint is
        // implied by the momentum one, e.g. a uniform velocity) when it vanishes.
        let pivot = ee - ge.iter().map(|v| v * v).sum::<f64>() / ggi;
        let mu_e = if pivot > 1e-12 * ee.abs() {
            (res_e - ge.iter().zip(&res_m).map(|(a, b)| a * b).sum::<f64>() / ggi) / pivot
        } else {
            0.0
        };
        for x in 0..3 {
            let mu_m = (res_m[x] - ge[x] * mu_e) / ggi;
            for a in 0..nc {
                vel[a * 3 + x] -= mu_m * gi[a] + mu_e * hi[a * 3 + x];
            }
        }
        // Positions: c_{j−1} fixed at the ring, the others from the reduced system.
        let fixed = j - 1 - c0;
        let mut gr = g.clone();
        let mut pos: Vec<f64> = (0..nc).flat_map(|a| [rhs[a * 9], rhs[a * 9 + 1], rhs[a * 9 + 2]]).collect();
        for a in 0..nc {
            if a != fixed {
                for x in 0..3 {
                    pos[a * 3 + x] -= g[a * nc + fixed] * x_ring[x];
                }
            }
            gr[a * nc + fixed] = 0.0;
            gr[fixed * nc + a] = 0.0;
        }
        gr[fixed * nc + fixed] = 1.0;
        pos[fixed * 3..fixed * 3 + 3].copy_from_slice(&x_ring);
        let chol = dense_cholesky(&gr, nc);
        dense_solve(&chol, nc, &mut pos, 3);
        for a in 0..nc {
            self.q[c0 + a] = [pos[a * 3], pos[a * 3 + 1], pos[a * 3 + 2]];
            self.qd[c0 + a] = [vel[a * 3], vel[a * 3 + 1], vel[a * 3 + 2]];
        }
    }

    /// Whether kink knots at `kinks` can be made.
    pub(crate) fn kinked_knots_ok(&self, kinks: &[f64]) -> bool {
        kinks.is_empty() || self.kinked_knots(kinks).is_some()
    }

    /// The kink knots now (issue 15).
    pub fn kinks(&self) -> &[f64] {
        &self.kinks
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

/// `G = L Lᵀ` of a small dense SPD matrix (row-major `n × n`), `L` row-major.
fn dense_cholesky(g: &[f64], n: usize) -> Vec<f64> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut sum = g[i * n + j];
            for k in 0..j {
                sum -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = if i == j { sum.max(f64::MIN_POSITIVE).sqrt() } else { sum / l[j * n + j] };
        }
    }
    l
}

/// Solve `L Lᵀ X = B` in place, `B` row-major `n × k`.
fn dense_solve(l: &[f64], n: usize, b: &mut [f64], k: usize) {
    for i in 0..n {
        for j in 0..i {
            for c in 0..k {
                b[i * k + c] -= l[i * n + j] * b[j * k + c];
            }
        }
        for c in 0..k {
            b[i * k + c] /= l[i * n + i];
        }
    }
    for i in (0..n).rev() {
        for j in i + 1..n {
            for c in 0..k {
                b[i * k + c] -= l[j * n + i] * b[j * k + c];
            }
        }
        for c in 0..k {
            b[i * k + c] /= l[i * n + i];
        }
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

    /// `½ m ∫ |Ṗ − Ṗ_old|²` on the union of both bases' breaks (Gauss–Legendre, exact).
    fn velocity_change(c: &Curve, old: &Basis, qd_old: &[[f64; 3]]) -> f64 {
        let mut cuts: Vec<f64> = c.basis.breaks().iter().chain(old.breaks()).copied().collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let (x, w) = crate::basis::gauss_legendre(4);
        let mut total = 0.0;
        for ab in cuts.windows(2) {
            let half = 0.5 * (ab[1] - ab[0]);
            for (xi, wi) in x.iter().zip(&w) {
                let s = ab[0] + half * (xi + 1.0);
                let (v, u) = (c.basis.eval(s, 0).combine(0, &c.qd), old.eval(s, 0).combine(0, qd_old));
                total += wi * half * (0..3).map(|a| (v[a] - u[a]).powi(2)).sum::<f64>();
            }
        }
        0.5 * c.params.mass * total
    }

    /// A local update leaves the same curve as a rebuild from its knots: basis, `M`, `K1`,
    /// `K2`, `∫ b_i`, spring weights and the solve with `M` (round-off of the quadratures and of
    /// the band solve of the well-conditioned Gram matrix, `≈ 1e-15` relative).
    const REBUILD_TOL: f64 = 1e-12;

    fn assert_same_as_rebuilt(c: &Curve) {
        let n = c.len();
        let b = Basis::bspline_with_knots(n, 3, c.basis.knots().unwrap()).unwrap();
        for k in 0..=400 {
            let s = k as f64 / 400.0;
            let (e, f) = (c.basis.eval(s, 2), b.eval(s, 2));
            for d in 0..3 {
                let (x, y) = (e.combine(d, &c.q), f.combine(d, &c.q));
                assert!((0..3).all(|a| (x[a] - y[a]).abs() < REBUILD_TOL * (1.0 + y[a].abs())), "d{d}P({s})");
            }
        }
        let m = Band::combine(c.params.mass, &b.gram(0, 0), 0.0, &b.gram(0, 0));
        for (mine, want) in [(&c.mass, &m), (&c.k1, &b.gram(1, 1)), (&c.k2, &b.gram(2, 2))] {
            let scale = (0..n).map(|i| want.get(i, i).abs()).fold(0.0, f64::max);
            for i in 0..n {
                for j in i.saturating_sub(3)..(i + 4).min(n) {
                    assert!((mine.get(i, j) - want.get(i, j)).abs() < REBUILD_TOL * scale, "entry ({i}, {j})");
                }
            }
        }
        for (x, y) in c.integrals.iter().zip(b.integrals()) {
            assert!((x - y).abs() < REBUILD_TOL);
        }
        let sp = c.springs.as_ref().unwrap();
        for (k, &s) in sp.sample_params().iter().enumerate() {
            let (x, want) = (sp.sample(&c.q, k), b.eval(s, 0).combine(0, &c.q));
            assert!((0..3).all(|a| (x[a] - want[a]).abs() < REBUILD_TOL), "sample {k}");
        }
        let mut x: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut y = x.clone();
        c.mass_llt.solve_rows_in_place(&mut x, 3);
        crate::math::band::BandCholesky::new(&m).unwrap().solve_rows_in_place(&mut y, 3);
        let big = y.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        assert!(x.iter().zip(&y).all(|(a, b)| (a - b).abs() < REBUILD_TOL * big), "M⁻¹ b");
    }

    /// `T' − T = ½ m ∫ |Ṗ' − Ṗ|²` holds to the round-off of the energies (`≈ 1e-16 T`).
    const KE_IDENTITY: f64 = 1e-13;

    #[test]
    fn moving_a_kink_keeps_mass_and_momentum() {
        let mut c = curve(25);
        let (m0, p0) = (total_mass(&c), momentum(&c));
        let (mut local, mut global) = (0, 0);
        // Walk the kink across several knot spans (window shifts included), and remove it.
        for k in 0..40 {
            let s = 0.3 + 0.004 * k as f64;
            let (ke, was_local) = (c.kinetic_energy(), c.moves_locally(&[s]));
            let (old_basis, old_qd, old_q) = (c.basis.clone(), c.qd.clone(), c.q.clone());
            assert!(c.set_kinks(&[s], None, true), "kink at {s}");
            let (m, p) = (total_mass(&c), momentum(&c));
            assert!((m - m0).abs() < 1e-12 * m0, "mass {m} vs {m0}");
            for a in 0..3 {
                assert!((p[a] - p0[a]).abs() < 1e-12, "momentum {p:?} vs {p0:?}");
            }
            let now = c.kinetic_energy();
            if was_local {
                local += 1;
                let dv = velocity_change(&c, &old_basis, &old_qd);
                assert!((now - ke - dv).abs() <= KE_IDENTITY * ke, "local move: T {ke} -> {now}, ½m‖ΔṖ‖² = {dv}");
                assert_same_as_rebuilt(&c);
                // Only the control points of the functions that hold the knot moved.
                let j = c.kink_at[0];
                for i in (0..c.len()).filter(|&i| i + 4 < j || i > j + 2) {
                    assert_eq!((c.q[i], c.qd[i]), (old_q[i], old_qd[i]), "control point {i} (kink knot {j})");
                }
            } else {
                global += 1;
                // The global projection (a change of window) never raises it.
                assert!(now <= ke * (1.0 + 1e-12), "kinetic energy rose: {now} > {ke}");
            }
        }
        assert!(local > 20 && global >= 3, "{local} local moves, {global} window changes");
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
