//! The profile (variable-band) matrix of the condensed path and its `LDLᵀ` (parent module,
//! "Why it is banded", "Why no pivoting is needed").

/// A symmetric matrix stored by rows of its lower envelope: row `k` holds columns
/// `first[k] ..= k` at `val[start[k] ..]`, the diagonal last. Factored in place into the unit
/// lower `L` (left of the diagonal) and `D` (on it).
#[derive(Default, Clone, Debug)]
pub struct Profile {
    /// First non-zero column of each row.
    pub first: Vec<usize>,
    /// Offset of each row in `val`, length `n + 1`.
    pub start: Vec<usize>,
    /// Values (the matrix, then its factor).
    pub val: Vec<f64>,
}

impl Profile {
    /// Size.
    pub fn n(&self) -> usize {
        self.first.len()
    }
    /// Position of entry `(k, j)`, `first[k] ≤ j ≤ k`.
    #[inline]
    pub fn pos(&self, k: usize, j: usize) -> usize {
        debug_assert!(j <= k && j >= self.first[k], "({k}, {j}) outside the profile");
        self.start[k] + j - self.first[k]
    }
    /// The profile of the rows' first columns (`first[k] ≤ k`), values zero.
    pub fn new(first: Vec<usize>) -> Self {
        let mut start = Vec::with_capacity(first.len() + 1);
        let mut o = 0;
        for (k, &f) in first.iter().enumerate() {
            start.push(o);
            o += k + 1 - f;
        }
        start.push(o);
        Profile { first, start, val: vec![0.0; o] }
    }
    /// Multiply–adds of [`Profile::factor`]: `Σ_k Σ_{f(k) ≤ j < k} (j − max(f(k), f(j)))`.
    pub fn flops(&self) -> usize {
        let mut total = 0;
        for k in 0..self.n() {
            let fk = self.first[k];
            for j in fk..k {
                total += j - fk.max(self.first[j]);
            }
        }
        total
    }
    /// `A = L D Lᵀ` in place (Crout, row by row), without pivoting: row `k` is first reduced
    /// to `W_kj = L_kj D_j = A_kj − Σ_{m < j} W_km L_jm` (both rows contiguous over the columns
    /// they share), then scaled, and `D_k = A_kk − Σ_j W_kj L_kj`. False on a zero or
    /// non-finite pivot.
    pub fn factor(&mut self) -> bool {
        (0..self.n()).all(|k| self.factor_row(k))
    }
    /// Row `k` of [`Profile::factor`], the rows above it already factored. False on a zero or
    /// non-finite pivot.
    ///
    /// Row `k` of the factor reads only the factored rows `first[k] .. k`, so a row whose
    /// envelope reaches (directly or through those rows) no row of another kind is a function
    /// of its own constant values: the condensed path factors such rows once per structure and
    /// only the others per step ([`Profile::dependents`]), with the same operations in the
    /// same order — the factor is bit-identical to a full [`Profile::factor`].
    #[inline]
    pub fn factor_row(&mut self, k: usize) -> bool {
        let fk = self.first[k];
        let sk = self.start[k];
        let (done, rest) = self.val.split_at_mut(sk);
        let row = &mut rest[..k + 1 - fk];
        for j in fk..k {
            let fj = self.first[j];
            let m0 = fk.max(fj);
            let lj = &done[self.start[j] + m0 - fj..self.start[j] + j - fj];
            let (wk, tail) = row.split_at_mut(j - fk);
            let wk = &wk[m0 - fk..];
            tail[0] -= dot(wk, lj);
        }
        let mut d = row[k - fk];
        for j in fk..k {
            let w = row[j - fk];
            let l = w / done[self.start[j + 1] - 1];
            d -= w * l;
            row[j - fk] = l;
        }
        if !(d != 0.0 && d.is_finite()) {
            return false;
        }
        row[k - fk] = d;
        true
    }
    /// The rows whose factor depends on the rows `seed` (increasing): `seed` itself and every
    /// row whose envelope `first[k] .. k` holds one of them, transitively (increasing).
    pub fn dependents(&self, seed: &[bool]) -> Vec<usize> {
        let mut dep = seed.to_vec();
        let mut out = Vec::new();
        for k in 0..self.n() {
            if !dep[k] {
                dep[k] = (self.first[k]..k).any(|j| dep[j]);
            }
            if dep[k] {
                out.push(k);
            }
        }
        out
    }
    /// Solve `L D Lᵀ X = B` in place for `B` row-major `n × m` (row `k` holds `m` values).
    pub fn solve_rows(&self, b: &mut [f64], m: usize) {
        let n = self.n();
        debug_assert_eq!(b.len(), n * m);
        if m == 1 {
            // One right-hand side: dot products forward, axpys backward, on contiguous rows.
            for k in 0..n {
                let (fk, row) = (self.first[k], &self.val[self.start[k]..self.start[k + 1] - 1]);
                b[k] -= dot(row, &b[fk..k]);
            }
            for k in 0..n {
                b[k] /= self.val[self.start[k + 1] - 1];
            }
            for k in (0..n).rev() {
                let (fk, row) = (self.first[k], &self.val[self.start[k]..self.start[k + 1] - 1]);
                let (head, tail) = b.split_at_mut(k);
                let xk = tail[0];
                head[fk..].iter_mut().zip(row).for_each(|(x, l)| *x -= l * xk);
            }
            return;
        }
        for k in 0..n {
            let fk = self.first[k];
            let (done, rest) = b.split_at_mut(k * m);
            let xk = &mut rest[..m];
            for (j, l) in (fk..k).zip(&self.val[self.start[k]..self.start[k + 1] - 1]) {
                if *l != 0.0 {
                    for (x, y) in xk.iter_mut().zip(&done[j * m..(j + 1) * m]) {
                        *x -= l * y;
                    }
                }
            }
        }
        for k in 0..n {
            let inv = 1.0 / self.val[self.start[k + 1] - 1];
            b[k * m..(k + 1) * m].iter_mut().for_each(|x| *x *= inv);
        }
        for k in (0..n).rev() {
            let fk = self.first[k];
            let (head, tail) = b.split_at_mut(k * m);
            let xk = &tail[..m];
            for (j, l) in (fk..k).zip(&self.val[self.start[k]..self.start[k + 1] - 1]) {
                if *l != 0.0 {
                    for (x, y) in head[j * m..(j + 1) * m].iter_mut().zip(xk) {
                        *x -= l * y;
                    }
                }
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four independent accumulators: the rows are short (≈ 3p + 3) and this is the inner loop.
    let mut acc = [0.0; 4];
    let (ca, ra) = a.split_at(a.len() / 4 * 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}
