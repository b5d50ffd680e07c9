//! The symmetric `3n × 3n` matrix of the implicit step, `H = (1 + hγ) M ⊗ I₃ + h² K`, stored as
//! its lower triangle in a band of `3 × 3` blocks, and its Cholesky factor `H = L Lᵀ` in place.
//!
//! Unknown `3i + a` is axis `a` of control point `i`; blocks `(i, j)` are non-zero for
//! `|i − j| ≤ p` (`p` the block half-bandwidth: the spline degree, or more where a spring joins
//! samples of different spans). Row `r` of the lower triangle is stored from its first
//! possible non-zero column `first(r) = 3 max(0, ⌊r/3⌋ − p)` to `r`, in a row of fixed width
//! `3p + 3`, so that the factorisation and the solves run over contiguous slices (the scalar
//! band `Band` of width `3p + 2` stores both triangles and two zeros per block row more).
//!
//! The factorisation is the row-oriented (bordered) Cholesky: for each row `i` and column
//! `j ≤ i`, `L_ij = (H_ij − Σ_{k<j} L_ik L_jk) / L_jj`, `L_ii = √(H_ii − Σ_{k<i} L_ik²)`; the
//! sums run over the columns both rows share. `O(n p²)` work, no allocation after the first step.

/// Lower triangle of a symmetric block band matrix; after [`BlockBand::factor`], its Cholesky
/// factor `L` (same storage) and `1/L_ii`.
#[derive(Clone, Debug, Default)]
pub struct BlockBand {
    n: usize,
    p: usize,
    /// Row width `3p + 3`: row `r` holds columns `3 ⌊r/3⌋ − 3p ..= r` (the leading ones of the
    /// first rows unused); see [`BlockBand::idx`].
    w: usize,
    data: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl BlockBand {
    /// Make it the zero matrix of `n` points (`3n` unknowns) and block half-bandwidth `p`,
    /// reusing the allocation.
    pub fn reset(&mut self, n: usize, p: usize) {
        self.n = 3 * n;
        self.p = p;
        self.w = 3 * p + 3;
        self.data.clear();
        self.data.resize(self.n * self.w, 0.0);
        self.inv_diag.clear();
        self.inv_diag.resize(self.n, 0.0);
    }
    /// Number of unknowns `3n`.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Block half-bandwidth.
    pub fn block_bandwidth(&self) -> usize {
        self.p
    }
    /// First column of row `r` that can be non-zero.
    #[inline]
    fn first(&self, r: usize) -> usize {
        3 * (r / 3).saturating_sub(self.p)
    }
    /// Storage index of `(r, c)`, `c ≤ r`, `c ≥ 3 ⌊r/3⌋ − 3p`: row `r` ends with column `r` at
    /// position `3p + (r mod 3)`.
    #[inline]
    fn idx(&self, r: usize, c: usize) -> usize {
        debug_assert!(c <= r && 3 * (r / 3) <= c + 3 * self.p, "({r}, {c}) outside the block band");
        r * self.w + (c + 3 * self.p) - 3 * (r / 3)
    }
    /// `H_rc += v` for `c ≤ r` (the lower triangle; the upper one is implied).
    #[inline]
    pub fn add_lower(&mut self, r: usize, c: usize, v: f64) {
        let k = self.idx(r, c);
        self.data[k] += v;
    }
    /// `H_ij` of the symmetric matrix (zero outside the band); before [`BlockBand::factor`].
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        if 3 * (r / 3) > c + 3 * self.p {
            return 0.0;
        }
        self.data[self.idx(r, c)]
    }
    /// `out = H x` for 3-vector entries (`x_i` the three unknowns `3i + a`), from the lower
    /// triangle (before [`BlockBand::factor`]).
    pub fn mul3(&self, x: &[[f64; 3]], out: &mut [[f64; 3]]) {
        let flat = x.as_flattened();
        let y = out.as_flattened_mut();
        y.iter_mut().for_each(|v| *v = 0.0);
        for r in 0..self.n {
            let fr = self.first(r);
            let o = r * self.w + 3 * self.p - 3 * (r / 3);
            let row = &self.data[o + fr..o + r + 1];
            let mut acc = 0.0;
            for (c, a) in (fr..=r).zip(row) {
                acc += a * flat[c];
                if c < r {
                    y[c] += a * flat[r];
                }
            }
            y[r] += acc;
        }
    }

    /// `H += s · (A ⊗ I₃)` block `(i, j)`, `j ≤ i`, for the scalar `a = A_ij` (a mass or
    /// stiffness entry shared by the three axes).
    #[inline]
    pub fn add_scalar_block(&mut self, i: usize, j: usize, a: f64) {
        for ax in 0..3 {
            self.add_lower(3 * i + ax, 3 * j + ax, a);
        }
    }
    /// `H += B` for a full `3 × 3` block `B` at block `(i, j)`, `j ≤ i` (for `j = i` only its
    /// lower triangle is read: `B` must be symmetric then).
    #[inline]
    pub fn add_block(&mut self, i: usize, j: usize, b: &[[f64; 3]; 3]) {
        for ra in 0..3 {
            let cmax = if i == j { ra + 1 } else { 3 };
            let k = self.idx(3 * i + ra, 3 * j);
            for (d, v) in self.data[k..k + cmax].iter_mut().zip(&b[ra]) {
                *d += v;
            }
        }
    }

    /// `H[r, c0 ..= r] += v` (a run of the lower triangle ending on the diagonal).
    #[inline]
    pub fn add_lower_run(&mut self, r: usize, c0: usize, v: &[f64]) {
        let k = self.idx(r, c0);
        debug_assert_eq!(c0 + v.len(), r + 1);
        for (d, x) in self.data[k..k + v.len()].iter_mut().zip(v) {
            *d += x;
        }
    }

    /// Block `(I, J)` of the storage (`I − p ≤ J ≤ I`), row by row.
    #[inline(always)]
    fn block(&self, bi: usize, bj: usize) -> [[f64; 3]; 3] {
        let (w, o) = (self.w, 3 * bi * self.w + 3 * (bj + self.p - bi));
        let d = &self.data[o..o + 2 * w + 3];
        [[d[0], d[1], d[2]], [d[w], d[w + 1], d[w + 2]], [d[2 * w], d[2 * w + 1], d[2 * w + 2]]]
    }
    #[inline(always)]
    fn set_block(&mut self, bi: usize, bj: usize, b: &[[f64; 3]; 3]) {
        let (w, o) = (self.w, 3 * bi * self.w + 3 * (bj + self.p - bi));
        let d = &mut self.data[o..o + 2 * w + 3];
        d[..3].copy_from_slice(&b[0]);
        d[w..w + 3].copy_from_slice(&b[1]);
        d[2 * w..2 * w + 3].copy_from_slice(&b[2]);
    }

    /// Cholesky `H = L Lᵀ` in place, by `3 × 3` blocks: for block row `I` and `J < I`,
    /// `L_IJ = (H_IJ − Σ_K L_IK L_JKᵀ) L_JJ⁻ᵀ`, then `L_II = chol(H_II − Σ_K L_IK L_IKᵀ)`
    /// (`K` over the blocks both rows share). False if `H` is not numerically positive
    /// definite (then the storage holds a partial factor).
    pub fn factor(&mut self) -> bool {
        let (nb, p) = (self.n / 3, self.p);
        for bi in 0..nb {
            let lo = bi.saturating_sub(p);
            for bj in lo..=bi {
                let mut a = self.block(bi, bj);
                for bk in lo.max(bj.saturating_sub(p))..bj {
                    let (x, y) = (self.block(bi, bk), self.block(bj, bk));
                    for r in 0..3 {
                        for c in 0..3 {
                            a[r][c] -= x[r][0] * y[c][0] + x[r][1] * y[c][1] + x[r][2] * y[c][2];
                        }
                    }
                }
                if bj < bi {
                    // X L_JJᵀ = A, row by row: X_rc = (A_rc − Σ_{m<c} X_rm L_cm) / L_cc.
                    let l = self.block(bj, bj);
                    let inv = [self.inv_diag[3 * bj], self.inv_diag[3 * bj + 1], self.inv_diag[3 * bj + 2]];
                    for row in a.iter_mut() {
                        row[0] *= inv[0];
                        row[1] = (row[1] - row[0] * l[1][0]) * inv[1];
                        row[2] = (row[2] - row[0] * l[2][0] - row[1] * l[2][1]) * inv[2];
                    }
                } else {
                    // 3 × 3 Cholesky of the lower triangle of A.
                    let d0 = a[0][0];
                    if !(d0 > 0.0 && d0.is_finite()) {
                        return false;
                    }
                    let l00 = d0.sqrt();
                    let (l10, l20) = (a[1][0] / l00, a[2][0] / l00);
                    let d1 = a[1][1] - l10 * l10;
                    if !(d1 > 0.0 && d1.is_finite()) {
                        return false;
                    }
                    let l11 = d1.sqrt();
                    let l21 = (a[2][1] - l20 * l10) / l11;
                    let d2 = a[2][2] - l20 * l20 - l21 * l21;
                    if !(d2 > 0.0 && d2.is_finite()) {
                        return false;
                    }
                    let l22 = d2.sqrt();
                    a = [[l00, 0.0, 0.0], [l10, l11, 0.0], [l20, l21, l22]];
                    self.inv_diag[3 * bi..3 * bi + 3].copy_from_slice(&[1.0 / l00, 1.0 / l11, 1.0 / l22]);
                }
                self.set_block(bi, bj, &a);
            }
        }
        true
    }

    /// `Lᵀ x = y` in place for one right-hand side (backward substitution).
    pub fn backward(&self, b: &mut [f64]) {
        debug_assert_eq!(b.len(), self.n);
        for i in (0..self.n).rev() {
            let fi = self.first(i);
            let oi = i * self.w + 3 * self.p - 3 * (i / 3);
            let xi = b[i] * self.inv_diag[i];
            b[i] = xi;
            for (y, l) in b[fi..i].iter_mut().zip(&self.data[oi + fi..oi + i]) {
                *y -= l * xi;
            }
        }
    }

    /// `L Y = B` in place for `B` row-major `3n × k` (forward substitution, after
    /// [`BlockBand::factor`]).
    pub fn forward_rows(&self, b: &mut [f64], k: usize) {
        debug_assert_eq!(b.len(), self.n * k);
        match k {
            1 => self.forward_k::<1>(b),
            2 => self.forward_k::<2>(b),
            3 => self.forward_k::<3>(b),
            4 => self.forward_k::<4>(b),
            5 => self.forward_k::<5>(b),
            6 => self.forward_k::<6>(b),
            7 => self.forward_k::<7>(b),
            8 => self.forward_k::<8>(b),
            _ => self.forward_any(b, k),
        }
    }

    /// [`BlockBand::forward_rows`] when column `c` of `B` is zero above row `starts[c]`
    /// (`starts` increasing): at row `i` only the columns with `starts[c] ≤ i`, a prefix,
    /// are active (the others stay zero there).
    ///
    /// Up to 8 columns this is [`BlockBand::forward_rows`] over all of them (a fixed number of
    /// columns per row vectorises; a zero entry stays exactly zero, `0 − l·0 = 0`, so the result
    /// is the same to the bit), beyond that only the active prefix is visited.
    pub fn forward_rows_from(&self, b: &mut [f64], k: usize, starts: &[usize]) {
        debug_assert!(b.len() == self.n * k && starts.len() == k && starts.windows(2).all(|w| w[0] <= w[1]));
        if k <= 8 {
            self.forward_rows(b, k);
            return;
        }
        let mut m = 0;
        for i in 0..self.n {
            while m < k && starts[m] <= i {
                m += 1;
            }
            let fi = self.first(i);
            let oi = i * self.w + 3 * self.p - 3 * (i / 3);
            let (done, rest) = b.split_at_mut(i * k);
            let xi = &mut rest[..m];
            for (j, l) in (fi..i).zip(&self.data[oi + fi..oi + i]) {
                for (x, y) in xi.iter_mut().zip(&done[j * k..j * k + m]) {
                    *x -= l * y;
                }
            }
            let inv = self.inv_diag[i];
            xi.iter_mut().for_each(|x| *x *= inv);
        }
    }

    fn forward_k<const K: usize>(&self, b: &mut [f64]) {
        let (w, p3) = (self.w, 3 * self.p);
        for i in 0..self.n {
            let fi = self.first(i);
            let oi = i * w + p3 - 3 * (i / 3);
            let (done, rest) = b.split_at_mut(i * K);
            let mut xi = [0.0; K];
            xi.copy_from_slice(&rest[..K]);
            for (l, y) in self.data[oi + fi..oi + i].iter().zip(done[fi * K..].chunks_exact(K)) {
                for c in 0..K {
                    xi[c] -= l * y[c];
                }
            }
            let inv = self.inv_diag[i];
            for (r, x) in rest[..K].iter_mut().zip(xi) {
                *r = x * inv;
            }
        }
    }

    fn forward_any(&self, b: &mut [f64], k: usize) {
        for i in 0..self.n {
            let fi = self.first(i);
            let oi = i * self.w + 3 * self.p - 3 * (i / 3);
            let (done, rest) = b.split_at_mut(i * k);
            let xi = &mut rest[..k];
            for (j, l) in (fi..i).zip(&self.data[oi + fi..oi + i]) {
                for (x, y) in xi.iter_mut().zip(&done[j * k..(j + 1) * k]) {
                    *x -= l * y;
                }
            }
            let inv = self.inv_diag[i];
            xi.iter_mut().for_each(|x| *x *= inv);
        }
    }

    /// `Lᵀ X = Y` in place for `Y` row-major `3n × k` (backward substitution).
    pub fn backward_rows(&self, b: &mut [f64], k: usize) {
        debug_assert_eq!(b.len(), self.n * k);
        for i in (0..self.n).rev() {
            let fi = self.first(i);
            let oi = i * self.w + 3 * self.p - 3 * (i / 3);
            let (before, rest) = b.split_at_mut(i * k);
            let xi = &mut rest[..k];
            let inv = self.inv_diag[i];
            xi.iter_mut().for_each(|x| *x *= inv);
            // X_i is final: remove L_ij X_i from every earlier row j (entry (j, i) of Lᵀ).
            for (j, l) in (fi..i).zip(&self.data[oi + fi..oi + i]) {
                for (y, x) in before[j * k..(j + 1) * k].iter_mut().zip(xi.iter()) {
                    *y -= l * x;
                }
            }
        }
    }
}

impl BlockBand {
    /// Whether `(i, j)` lies in the block band (`|⌊i/3⌋ − ⌊j/3⌋| ≤ p`).
    #[inline]
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        (i / 3).abs_diff(j / 3) <= self.p
    }

    /// The entries of `H⁻¹` inside the block band (the selected inverse; Takahashi,
    /// Erisman and Tinney), into `z` (same layout; read with [`BlockBand::get`]), after
    /// [`BlockBand::factor`]. With `Z = H⁻¹ = L⁻ᵀ L⁻¹`, `Lᵀ Z = L⁻¹` is lower triangular with
    /// diagonal `1/L_ii`, so for `j ≥ i`
    ///
    /// ```text
    /// Z_ji = (δ_ij / L_ii − Σ_{k > i} L_ki Z_kj) / L_ii,
    /// ```
    ///
    /// `k` over column `i` of `L` (rows `i < k`, `⌊k/3⌋ ≤ ⌊i/3⌋ + p`). Taken for `i` from the
    /// last row up and `j` from the band's end down to `i`, every `Z_kj` it reads has `k, j > i`
    /// and lies in the band (the band is the factor's own pattern), so it is already computed:
    /// `O(n p²)`, where `diag(C H⁻¹ Cᵀ)` row by row through forward substitutions costs `O(n)`
    /// per row.
    pub fn selected_inverse(&self, z: &mut BlockBand) {
        z.reset(self.n / 3, self.p);
        let n = self.n;
        let mut col = Vec::with_capacity(3 * self.p + 3);
        for i in (0..n).rev() {
            let kmax = (3 * (i / 3 + self.p) + 2).min(n.saturating_sub(1));
            col.clear();
            col.extend((i + 1..=kmax).map(|k| self.data[self.idx(k, i)]));
            let inv = self.inv_diag[i];
            for j in (i..=kmax).rev() {
                let mut acc = if j == i { inv } else { 0.0 };
                for (m, &l) in col.iter().enumerate() {
                    let k = i + 1 + m;
                    let (r, c) = if k >= j { (k, j) } else { (j, k) };
                    acc -= l * z.data[z.idx(r, c)];
                }
                let v = acc * inv;
                let at = z.idx(j, i);
                z.data[at] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Solves of a well-conditioned SPD matrix of entries O(1): round-off ≈ 1e-14.
    const SOLVE_TOL: f64 = 1e-11;

    /// A random-looking SPD block band (diagonally dominant), its factor, and `H⁻¹ (H x) = x`
    /// through the forward and backward solves, for several bandwidths; and the scalar `Band`
    /// Cholesky of the same matrix gives the same solution.
    #[test]
    fn factor_and_solves_invert_the_matrix() {
        for (n, p) in [(1, 3), (2, 1), (7, 2), (20, 3), (12, 5)] {
            let mut h = BlockBand::default();
            h.reset(n, p);
            let m = 3 * n;
            let val = |r: usize, c: usize| ((r * 31 + c * 17) as f64 * 0.37).sin();
            for r in 0..m {
                for c in 3 * (r / 3).saturating_sub(p)..=r {
                    let v = if r == c { 4.0 * (3 * p + 3) as f64 } else { val(r, c) + val(c, r) };
                    h.add_lower(r, c, v);
                }
            }
            let dense: Vec<Vec<f64>> = (0..m).map(|i| (0..m).map(|j| h.get(i, j)).collect()).collect();
            let x: Vec<f64> = (0..2 * m).map(|i| (i as f64 * 0.7).cos()).collect();
            let mut b = vec![0.0; 2 * m];
            for i in 0..m {
                for col in 0..2 {
                    b[i * 2 + col] = (0..m).map(|j| dense[i][j] * x[j * 2 + col]).sum();
                }
            }
            assert!(h.factor());
            let mut b1: Vec<f64> = b.iter().step_by(2).copied().collect();
            h.forward_rows(&mut b, 2);
            h.backward_rows(&mut b, 2);
            for (u, v) in b.iter().zip(&x) {
                assert!((u - v).abs() < SOLVE_TOL, "n = {n}, p = {p}: {u} vs {v}");
            }
            // The same, zero above row 2 of the first column, through `forward_rows_from`.
            h.forward_rows_from(&mut b1, 1, &[0]);
            h.backward(&mut b1);
            for (u, v) in b1.iter().zip(x.iter().step_by(2)) {
                assert!((u - v).abs() < SOLVE_TOL, "n = {n}, p = {p}, one column: {u} vs {v}");
            }
        }
        let mut bad = BlockBand::default();
        bad.reset(1, 1);
        bad.add_lower(0, 0, -1.0);
        assert!(!bad.factor());
    }

    /// The selected inverse equals `H⁻¹` (columns by the solves) inside the block band.
    #[test]
    fn selected_inverse_matches_the_inverse_in_the_band() {
        for (n, p) in [(1, 3), (2, 1), (7, 2), (20, 3), (12, 5)] {
            let mut h = BlockBand::default();
            h.reset(n, p);
            let m = 3 * n;
            let val = |r: usize, c: usize| ((r * 29 + c * 13) as f64 * 0.41).sin();
            for r in 0..m {
                for c in 3 * (r / 3).saturating_sub(p)..=r {
                    let v = if r == c { 4.0 * (3 * p + 3) as f64 } else { val(r, c) + val(c, r) };
                    h.add_lower(r, c, v);
                }
            }
            assert!(h.factor());
            let mut z = BlockBand::default();
            h.selected_inverse(&mut z);
            for j in 0..m {
                let mut e = vec![0.0; m];
                e[j] = 1.0;
                h.forward_rows(&mut e, 1);
                h.backward(&mut e);
                for (i, &x) in e.iter().enumerate() {
                    if h.in_band(i, j) {
                        let zi = z.get(i, j);
                        assert!((zi - x).abs() < SOLVE_TOL, "n = {n}, p = {p}, ({i}, {j}): {zi} vs {x}");
                    }
                }
            }
        }
    }
}
