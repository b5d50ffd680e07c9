//! Symmetric band matrices: the Gram matrices of a spline basis (bandwidth = degree).

/// A symmetric `n × n` matrix with `|i − j| ≤ p` non-zero, stored as full rows of the band.
#[derive(Clone, Debug)]
pub struct Band {
    n: usize,
    p: usize,
    /// `data[i · (2p + 1) + (j + p − i)] = A_ij`, shape `(n, 2p + 1)`.
    data: Vec<f64>,
}

impl Band {
    /// The zero matrix of size `n` and half-bandwidth `p`.
    pub fn zeros(n: usize, p: usize) -> Self {
        Band { n, p, data: vec![0.0; n * (2 * p + 1)] }
    }
    /// Set every entry to zero (keeping the shape).
    pub fn fill_zero(&mut self) {
        self.data.iter_mut().for_each(|x| *x = 0.0);
    }
    /// Size `n`.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Half-bandwidth `p`.
    pub fn bandwidth(&self) -> usize {
        self.p
    }
    #[inline]
    fn idx(&self, i: usize, j: usize) -> Option<usize> {
        (i.abs_diff(j) <= self.p).then(|| i * (2 * self.p + 1) + (j + self.p - i))
    }
    /// `A_ij` (zero outside the band).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.idx(i, j).map_or(0.0, |k| self.data[k])
    }
    /// `A_ij += v` (inside the band; the caller keeps the matrix symmetric).
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.idx(i, j).expect("entry outside the band");
        self.data[k] += v;
    }
    /// `A[i, j0 + k] += v[k]` for a run of columns inside the band (the caller keeps the
    /// matrix symmetric).
    #[inline]
    pub fn add_row(&mut self, i: usize, j0: usize, v: &[f64]) {
        assert!(i.abs_diff(j0) <= self.p && i.abs_diff(j0 + v.len() - 1) <= self.p, "run outside the band");
        let k = i * (2 * self.p + 1) + (j0 + self.p - i);
        self.data[k..k + v.len()].iter_mut().zip(v).for_each(|(a, b)| *a += b);
    }
    /// `a·A + b·B` for two matrices of the same shape.
    pub fn combine(a: f64, x: &Band, b: f64, y: &Band) -> Band {
        assert_eq!((x.n, x.p), (y.n, y.p));
        let data = x.data.iter().zip(&y.data).map(|(u, v)| a * u + b * v).collect();
        Band { n: x.n, p: x.p, data }
    }
    /// `out_i = Σ_j A_ij x_j` for 3-vector entries (the same matrix on x, y and z).
    pub fn mul3(&self, x: &[[f64; 3]], out: &mut [[f64; 3]]) {
        let (n, p) = (self.n, self.p);
        let w = 2 * p + 1;
        for (i, (o, row)) in out.iter_mut().zip(self.data.chunks_exact(w)).enumerate() {
            // Row i of the band covers columns i − p ..= i + p; clip it to 0 .. n.
            let lo = i.saturating_sub(p);
            let hi = (i + p + 1).min(n);
            let band = &row[lo + p - i..hi + p - i];
            let mut acc = [0.0; 3];
            for (a, xj) in band.iter().zip(&x[lo..hi]) {
                acc[0] += a * xj[0];
                acc[1] += a * xj[1];
                acc[2] += a * xj[2];
            }
            *o = acc;
        }
    }
    /// `Y = A X` for `X` row-major `n × k` (row `i` holds `k` values), into `y` (same shape).
    pub fn mul_rows(&self, x: &[f64], k: usize, y: &mut [f64]) {
        let (n, p) = (self.n, self.p);
        let w = 2 * p + 1;
        for (i, (yi, row)) in y.chunks_exact_mut(k).zip(self.data.chunks_exact(w)).enumerate() {
            let lo = i.saturating_sub(p);
            let hi = (i + p + 1).min(n);
            yi.iter_mut().for_each(|v| *v = 0.0);
            for (j, a) in (lo..hi).zip(&row[lo + p - i..hi + p - i]) {
                for (v, xj) in yi.iter_mut().zip(&x[j * k..(j + 1) * k]) {
                    *v += a * xj;
                }
            }
        }
    }
    /// `Σ_axes xᵀ A x`.
    pub fn quad3(&self, x: &[[f64; 3]]) -> f64 {
        let mut y = vec![[0.0; 3]; self.n];
        self.mul3(x, &mut y);
        x.iter().zip(&y).map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).sum()
    }
    /// Upper-triangle entries `(i, j, A_ij)` with `i ≤ j`.
    pub fn upper_triplets(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.n).flat_map(move |j| (j.saturating_sub(self.p)..=j).map(move |i| (i, j, self.get(i, j))))
    }
}

/// `A = L Lᵀ` of a symmetric positive definite band matrix, `L` lower with the same bandwidth.
///
/// The mass matrix of a curve is constant: it is factored once, and every step solves
/// `M X = B` for a few columns in `O(n p)` each (forward then backward substitution).
#[derive(Clone, Debug)]
pub struct BandCholesky {
    n: usize,
    p: usize,
    /// Row `i` of `L` left of the diagonal: `lower[i · p + (j + p − i)] = L_ij`, `i − p ≤ j < i`.
    lower: Vec<f64>,
    /// Column `i` of `L` below the diagonal: `upper[i · p + (j − i − 1)] = L_ji`, `i < j ≤ i + p`.
    upper: Vec<f64>,
    /// `1 / L_ii`, `(n,)`.
    inv_diag: Vec<f64>,
}

impl BandCholesky {
    /// Factor `a`; `None` if it is not numerically positive definite.
    pub fn new(a: &Band) -> Option<Self> {
        let (n, p) = (a.n, a.p);
        let w = p + 1;
        let mut l = vec![0.0; n * w];
        for i in 0..n {
            for j in i.saturating_sub(p)..=i {
                // A_ij − Σ_k L_ik L_jk over the columns both rows share.
                let mut sum = a.get(i, j);
                for k in i.saturating_sub(p).max(j.saturating_sub(p))..j {
                    sum -= l[i * w + k + p - i] * l[j * w + k + p - j];
                }
                if i == j {
                    if !(sum > 0.0 && sum.is_finite()) {
                        return None;
                    }
                    l[i * w + p] = sum.sqrt();
                } else {
                    l[i * w + j + p - i] = sum / l[j * w + p];
                }
            }
        }
        let mut lower = vec![0.0; n * p];
        let mut upper = vec![0.0; n * p];
        for i in 0..n {
            for j in i.saturating_sub(p)..i {
                lower[i * p + j + p - i] = l[i * w + j + p - i];
                upper[j * p + i - j - 1] = l[i * w + j + p - i];
            }
        }
        let inv_diag = (0..n).map(|i| 1.0 / l[i * w + p]).collect();
        Some(BandCholesky { n, p, lower, upper, inv_diag })
    }

    /// Solve `A X = B` in place for `B` row-major `n × k` (row `i` holds the `k` right-hand
    /// sides' entries `i`), so that the columns advance together, contiguous in memory.
    pub fn solve_rows_in_place(&self, b: &mut [f64], k: usize) {
        let (n, p) = (self.n, self.p);
        debug_assert_eq!(b.len(), n * k);
        // L Y = B, row by row: Y_i = (B_i − Σ_j L_ij Y_j) / L_ii.
        for i in 0..n {
            let lo = i.saturating_sub(p);
            let (done, rest) = b.split_at_mut(i * k);
            let xi = &mut rest[..k];
            for (j, l) in (lo..i).zip(&self.lower[i * p + lo + p - i..i * p + p]) {
                for (x, y) in xi.iter_mut().zip(&done[j * k..(j + 1) * k]) {
                    *x -= l * y;
                }
            }
            let inv = self.inv_diag[i];
            xi.iter_mut().for_each(|x| *x *= inv);
        }
        // Lᵀ X = Y, from the last row: X_i = (Y_i − Σ_j L_ji X_j) / L_ii.
        for i in (0..n).rev() {
            let hi = (i + p + 1).min(n);
            let (head, later) = b.split_at_mut((i + 1) * k);
            let xi = &mut head[i * k..];
            for (j, l) in (i + 1..hi).zip(&self.upper[i * p..i * p + (hi - i - 1)]) {
                let off = (j - i - 1) * k;
                for (x, y) in xi.iter_mut().zip(&later[off..off + k]) {
                    *x -= l * y;
                }
            }
            let inv = self.inv_diag[i];
            xi.iter_mut().for_each(|x| *x *= inv);
        }
    }
}

impl BandCholesky {
    /// Size `n`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The entries of `A⁻¹` inside the band of `A` (selected inversion, Takahashi et al. 1973):
    /// with `A = L Lᵀ` and `Z = A⁻¹ = L⁻ᵀ L⁻¹`, from the last row up,
    ///
    /// ```text
    /// Z_ij = −(1/L_ii) Σ_{i<k≤i+p} L_ki Z_kj        (i < j ≤ i + p),
    /// Z_ii = 1/L_ii² − (1/L_ii) Σ_{i<k≤i+p} L_ki Z_ki,
    /// ```
    ///
    /// which read only entries of `Z` inside the band (`|k − j| < p`): `O(n p²)`. The diagonal of
    /// `C A⁻¹ Cᵀ` for rows `C` that each touch `p + 1` consecutive unknowns then costs `O(p²)`
    /// per row (the implicit step's `δ` on the profile path).
    pub fn inverse_band(&self) -> Band {
        let (n, p) = (self.n, self.p);
        let mut z = Band::zeros(n, p);
        for i in (0..n).rev() {
            let hi = (i + p + 1).min(n);
            let li = &self.upper[i * p..i * p + (hi - i - 1)];
            let inv = self.inv_diag[i];
            for j in (i + 1..hi).rev() {
                let s: f64 = (i + 1..hi).zip(li).map(|(k, l)| l * z.get(k, j)).sum();
                let v = -inv * s;
                let at = z.idx(i, j).expect("in band");
                z.data[at] = v;
                let at = z.idx(j, i).expect("in band");
                z.data[at] = v;
            }
            let s: f64 = (i + 1..hi).zip(li).map(|(k, l)| l * z.get(k, i)).sum();
            let at = z.idx(i, i).expect("in band");
            z.data[at] = inv * inv - inv * s;
        }
        z
    }

    /// [`BandCholesky::solve_rows_in_place`] for a fixed number `K` of right-hand sides (the
    /// three axes of a point), `b` row-major `n × K`: the row updates are then fixed-size and
    /// unrolled.
    pub fn solve_fixed_in_place<const K: usize>(&self, b: &mut [f64]) {
        let (n, p) = (self.n, self.p);
        debug_assert_eq!(b.len(), n * K);
        let row = |b: &[f64], j: usize| -> [f64; K] { std::array::from_fn(|k| b[j * K + k]) };
        for i in 0..n {
            let lo = i.saturating_sub(p);
            let mut x = row(b, i);
            for (j, l) in (lo..i).zip(&self.lower[i * p + lo + p - i..i * p + p]) {
                let y = row(b, j);
                for k in 0..K {
                    x[k] -= l * y[k];
                }
            }
            let inv = self.inv_diag[i];
            for (k, v) in x.iter().enumerate() {
                b[i * K + k] = v * inv;
            }
        }
        for i in (0..n).rev() {
            let hi = (i + p + 1).min(n);
            let mut x = row(b, i);
            for (j, l) in (i + 1..hi).zip(&self.upper[i * p..i * p + (hi - i - 1)]) {
                let y = row(b, j);
                for k in 0..K {
                    x[k] -= l * y[k];
                }
            }
            let inv = self.inv_diag[i];
            for (k, v) in x.iter().enumerate() {
                b[i * K + k] = v * inv;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `M⁻¹ (M x) = x` for the well-conditioned cubic Gram matrix (condition below 10³):
    /// round-off about 1e-13 on `|x| ≤ 1`.
    const SOLVE_TOL: f64 = 1e-10;

    /// Selected inversion against the full inverse by solves of the unit vectors: both are
    /// round-off away from `A⁻¹` (condition below 10³ here), so they agree to `SOLVE_TOL`.
    #[test]
    fn inverse_band_matches_solves_of_unit_vectors() {
        let basis = crate::basis::Basis::bspline(25, 3).unwrap();
        let mut a = basis.gram(0, 0);
        let k = basis.gram(2, 2);
        for i in 0..25usize {
            for j in i.saturating_sub(3)..(i + 4).min(25) {
                a.add(i, j, 1e-4 * k.get(i, j));
            }
        }
        let llt = BandCholesky::new(&a).unwrap();
        let z = llt.inverse_band();
        let scale = (0..25).map(|i| z.get(i, i).abs()).fold(0.0, f64::max);
        for j in 0..25usize {
            let mut e = vec![0.0; 25];
            e[j] = 1.0;
            llt.solve_rows_in_place(&mut e, 1);
            for i in j.saturating_sub(3)..(j + 4).min(25) {
                assert!((z.get(i, j) - e[i]).abs() <= SOLVE_TOL * scale, "Z[{i},{j}] {} vs {}", z.get(i, j), e[i]);
            }
        }
    }

    #[test]
    fn band_cholesky_solves_like_the_matrix() {
        let basis = crate::basis::Basis::bspline(30, 3).unwrap();
        let m = basis.gram(0, 0);
        let f = BandCholesky::new(&m).unwrap();
        let x: Vec<[f64; 3]> = (0..30).map(|i| [(i as f64).sin(), (i as f64 * 0.3).cos(), 1.0]).collect();
        let mut b = vec![[0.0; 3]; 30];
        m.mul3(&x, &mut b);
        let mut rows: Vec<f64> = b.iter().flatten().copied().collect();
        f.solve_rows_in_place(&mut rows, 3);
        let mut fixed: Vec<f64> = b.iter().flatten().copied().collect();
        f.solve_fixed_in_place::<3>(&mut fixed);
        for i in 0..30 {
            for a in 0..3 {
                assert!((rows[i * 3 + a] - x[i][a]).abs() < SOLVE_TOL);
                assert!((fixed[i * 3 + a] - x[i][a]).abs() < SOLVE_TOL);
            }
        }
        let mut bad = Band::zeros(3, 1);
        bad.add(0, 0, -1.0);
        assert!(BandCholesky::new(&bad).is_none());
    }
}
