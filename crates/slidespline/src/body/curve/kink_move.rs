//! Local moves of the kink knots (issue 15).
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

use super::factor::Bordered;
use super::*;

impl Curve {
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
        // A material's rest shape is smooth only inside its rest spans: split there too.
        if let Some(mat) = &self.material {
            let rb = mat.rest_breaks();
            cuts.extend(rb[rb.partition_point(|&b| b < r0)..rb.partition_point(|&b| b <= r1)].iter().copied());
        }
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
        // Material curves: the momentum `Σ_a m I_a q̇_a` of the functions C before the move
        // (the others keep their `I_a` and `q̇_a`: the rebuilt rest spans meet only C).
        let mom_mat: [f64; 3] = std::array::from_fn(|x| (c0..c1).map(|a| self.integrals[a] * self.qd[a][x]).sum());
        let moved = self.basis.move_knots(j, &[k; crate::basis::MAX_DEGREE][..p]);
        debug_assert!(moved.is_some(), "checked by keeps_window");
        self.kinks[i] = k;
        // The material's quadrature on the support of C (its functions changed; the rest spans
        // that held the kink or hold it now are split differently), and the rows C of M and
        // ∫ b_a ℓ₀ by the difference of their points' contributions.
        let has_mat = self.material.is_some();
        if let Some(mat) = &mut self.material {
            let scale = 1.0 / mat.rest_length();
            mat.rediscretise(&self.basis, r0, r1, c0..c1, Some((&mut self.mass, &mut self.integrals, scale)));
        }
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
                let sq = c[0] + half * (xi + 1.0);
                let e = self.basis.eval_in_span(span, sq, nd);
                let wt = wi * half;
                // The mass measure: ds, or the rest arc length ℓ₀ ds of a material.
                let wm = self.material.as_ref().map_or(wt, |mat| wt * mat.rest_weight(sq));
                let l0 = e.first - f0;
                for a in 0..e.len {
                    let row = (l0 + a) * w + l0;
                    let wa = wm * e.d[0][a];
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
                        mom[x] += wm * vel[x];
                        e_c += wm * vel[x] * full[x];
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
            if !has_mat {
                self.integrals[ga] = ints[ga - c0];
            }
            for gb in ga.saturating_sub(p)..(ga + p + 1).min(n) {
                if gb < ga && inc(gb) {
                    continue;
                }
                let at = (ga - f0) * w + gb - f0;
                if !has_mat {
                    set(&mut self.mass, ga, gb, m * loc[at]);
                }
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
        // (A material: G on the projection's own points, in the measure ℓ₀ ds, and the
        // momentum Σ_a m I_a c_a with the mass matrix's I_a, equal to the one before the move.)
        let mut g = vec![0.0; nc * nc];
        for a in 0..nc {
            for b in 0..nc {
                g[a * nc + b] =
                    if has_mat { loc[(c0 + a - f0) * w + c0 + b - f0] } else { self.mass.get(c0 + a, c0 + b) / m };
            }
        }
        if has_mat {
            ints.copy_from_slice(&self.integrals[c0..c1]);
            mom = mom_mat;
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
}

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
