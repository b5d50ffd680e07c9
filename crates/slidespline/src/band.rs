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
    /// `a·A + b·B` for two matrices of the same shape.
    pub fn combine(a: f64, x: &Band, b: f64, y: &Band) -> Band {
        assert_eq!((x.n, x.p), (y.n, y.p));
        let data = x.data.iter().zip(&y.data).map(|(u, v)| a * u + b * v).collect();
        Band { n: x.n, p: x.p, data }
    }
    /// `out_i = Σ_j A_ij x_j` for 3-vector entries (the same matrix on x, y and z).
    pub fn mul3(&self, x: &[[f64; 3]], out: &mut [[f64; 3]]) {
        let w = 2 * self.p + 1;
        for (i, o) in out.iter_mut().enumerate() {
            let lo = i.saturating_sub(self.p);
            let hi = (i + self.p).min(self.n - 1);
            let row = &self.data[i * w..(i + 1) * w];
            let mut acc = [0.0; 3];
            for j in lo..=hi {
                let a = row[j + self.p - i];
                acc[0] += a * x[j][0];
                acc[1] += a * x[j][1];
                acc[2] += a * x[j][2];
            }
            *o = acc;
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
