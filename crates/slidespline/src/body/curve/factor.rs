//! The factorisation of a curve's mass matrix that a moving kink updates in `O(p³)` (issue 15).
//!
//! A kink knot of multiplicity `p` at `u_j = … = u_{j+p−1} = κ` enters the basis functions
//! `N_i`, `i ∈ B = [j − p − 1, j + p − 1]` (`2p + 1` of them) and no other: when `κ` moves inside
//! its knot window only the rows and columns `B` of `M` change. With the unknowns split into the
//! blocks `B_k` of the kinks and the segments `T` between them,
//!
//! ```text
//! M = [A_TT  A_TB]      S = A_BB − Σ_T A_BT A_TT⁻¹ A_TB,
//!     [A_BT  A_BB]      M x = b  ⇔  y = A_TT⁻¹ b_T,  S x_B = b_B − A_BT y,  x_T = y − A_TT⁻¹ A_TB x_B
//! ```
//!
//! (block elimination, the Schur complement `S` on the kinks' unknowns). `A_TT` is
//! block-diagonal (one band per segment) and does not change while the kinks move: each segment
//! is factored once, with `Z_T = A_TT⁻¹ E_T`, its inverse on the `p` rows at each of its ends
//! `E_T` (the only rows `A_TB` reaches). A move re-reads `A_BB` and `A_BT` from `M` and
//! refactors `S` (a band of `Σ|B_k|` rows, half-bandwidth `2p − 1`): `O(c p³)` for `c` kinks,
//! independent of `n`. A solve costs one band solve of the segments plus `O(c p² k)`: the columns
//! of `Z_T` decay geometrically away from the ends (the B-spline Gram matrix is diagonally
//! dominant in the mean, its inverse entries fall by about `0.27` per index for `p = 3`), and
//! are stored only down to `10⁻²⁰` of their largest entry.

use crate::math::band::{Band, BandCholesky};

/// One segment `T = [lo, hi)` of unknowns between kinks.
#[derive(Clone, Debug)]
struct Segment {
    lo: usize,
    hi: usize,
    chol: BandCholesky,
    /// The end rows `E_T` (global indices).
    ends: Vec<usize>,
    /// `Z_T` column of each end row: first local row kept and its values.
    z: Vec<(usize, Vec<f64>)>,
}

/// The bordered factorisation of `M` for the kink blocks `B_k`.
#[derive(Clone, Debug)]
pub(crate) struct Bordered {
    n: usize,
    p: usize,
    segments: Vec<Segment>,
    /// The kink blocks `[lo, hi)`, increasing, at least `2p` rows apart.
    blocks: Vec<(usize, usize)>,
    /// Position of each block's first row among the unknowns of `S`.
    offset: Vec<usize>,
    /// Couplings `A_{b, e}`: (row of `S`, segment, end index in the segment, value), in the
    /// order of the segments; those of segment `t` are `couple[by_segment[t]..by_segment[t + 1]]`.
    couple: Vec<(usize, usize, usize, f64)>,
    by_segment: Vec<usize>,
    schur: BandCholesky,
}

/// A curve's mass matrix, factored.
#[derive(Clone, Debug)]
pub(crate) enum MassFactor {
    /// `M = L Lᵀ` (no kinks).
    Band(BandCholesky),
    /// With kinks: the segments factored once, the Schur complement on the kinks' unknowns.
    Bordered(Box<Bordered>),
}

impl MassFactor {
    /// `M = L Lᵀ`; `None` if `m` is not positive definite.
    pub(crate) fn band(m: &Band) -> Option<Self> {
        BandCholesky::new(m).map(MassFactor::Band)
    }

    /// Solve `M X = B` in place, `B` row-major `n × k` (as [`BandCholesky::solve_rows_in_place`]).
    pub(crate) fn solve_rows_in_place(&self, b: &mut [f64], k: usize) {
        match self {
            MassFactor::Band(c) => c.solve_rows_in_place(b, k),
            MassFactor::Bordered(f) => f.solve_rows_in_place(b, k),
        }
    }
}

thread_local! {
    /// Scratch of the bordered solve (`x_B`, `A_EB x_B`): no allocation per solve.
    static SCRATCH: std::cell::RefCell<(Vec<f64>, Vec<f64>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Columns of `Z` smaller than this fraction of their largest entry are dropped: far below the
/// round-off of the band solve (`≈ 1e-16` relative).
const Z_TRIM: f64 = 1e-20;

impl Bordered {
    /// Factor `m` with the kink blocks `blocks` (`[lo, hi)` ranges, increasing, possibly
    /// overlapping: blocks closer than `2p` rows are merged). `None` if a segment or the Schur
    /// complement is not positive definite.
    pub(crate) fn new(m: &Band, blocks: &[(usize, usize)]) -> Option<Self> {
        let (n, p) = (m.n(), m.bandwidth());
        let mut merged: Vec<(usize, usize)> = Vec::with_capacity(blocks.len());
        for &(lo, hi) in blocks {
            let (lo, hi) = (lo.min(n), hi.min(n));
            if lo >= hi {
                continue;
            }
            match merged.last_mut() {
                Some(last) if lo < last.1 + 2 * p => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        // A segment at either end shorter than p is absorbed in its block.
        if let Some(first) = merged.first_mut() {
            if first.0 < p {
                first.0 = 0;
            }
        }
        if let Some(last) = merged.last_mut() {
            if last.1 + p > n {
                last.1 = n;
            }
        }
        let mut gaps = Vec::with_capacity(merged.len() + 1);
        let mut at = 0;
        for b in &merged {
            gaps.push((at, b.0));
            at = b.1;
        }
        gaps.push((at, n));
        let mut segments = Vec::with_capacity(gaps.len());
        for (lo, hi) in gaps {
            if lo >= hi {
                let chol = BandCholesky::new(&Band::zeros(0, p))?;
                segments.push(Segment { lo, hi: lo, chol, ends: vec![], z: vec![] });
                continue;
            }
            let len = hi - lo;
            let mut a = Band::zeros(len, p);
            for i in 0..len {
                for j in i.saturating_sub(p)..(i + p + 1).min(len) {
                    a.add(i, j, m.get(lo + i, lo + j));
                }
            }
            let chol = BandCholesky::new(&a)?;
            let mut ends: Vec<usize> = Vec::new();
            if lo > 0 {
                ends.extend(lo..(lo + p).min(hi));
            }
            if hi < n {
                ends.extend(hi.saturating_sub(p).max(lo)..hi);
            }
            ends.sort_unstable();
            ends.dedup();
            let mut z = Vec::with_capacity(ends.len());
            for &e in &ends {
                let mut col = vec![0.0; len];
                col[e - lo] = 1.0;
                chol.solve_rows_in_place(&mut col, 1);
                let big = col.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
                let first = col.iter().position(|v| v.abs() > Z_TRIM * big).unwrap_or(0);
                let last = col.iter().rposition(|v| v.abs() > Z_TRIM * big).map_or(0, |i| i + 1);
                z.push((first, col[first..last.max(first)].to_vec()));
            }
            segments.push(Segment { lo, hi, chol, ends, z });
        }
        let mut offset = Vec::with_capacity(merged.len());
        let mut total = 0;
        for b in &merged {
            offset.push(total);
            total += b.1 - b.0;
        }
        let mut f = Bordered {
            n,
            p,
            segments,
            blocks: merged,
            offset,
            couple: Vec::new(),
            by_segment: Vec::new(),
            schur: BandCholesky::new(&Band::zeros(0, p))?,
        };
        f.update(m)?;
        Some(f)
    }

    /// Row of `S` of global row `i` (in a block).
    fn s_row(&self, i: usize) -> Option<usize> {
        let k = self.blocks.partition_point(|b| b.1 <= i);
        let b = self.blocks.get(k)?;
        (i >= b.0).then(|| self.offset[k] + i - b.0)
    }

    /// Re-read `A_BB`, `A_BT` from `m` (whose rows outside the blocks must not have changed
    /// among themselves) and refactor `S`: `O(c p³)`. `None` (and `self` unusable) if `S` is
    /// not positive definite.
    pub(crate) fn update(&mut self, m: &Band) -> Option<()> {
        let p = self.p;
        let total: usize = self.blocks.iter().map(|b| b.1 - b.0).sum();
        let bw = p.max(2 * p - 1).max(1);
        let mut s = Band::zeros(total, bw);
        for (k, b) in self.blocks.iter().enumerate() {
            for i in b.0..b.1 {
                for j in i.saturating_sub(p).max(b.0)..(i + p + 1).min(b.1) {
                    s.add(self.offset[k] + i - b.0, self.offset[k] + j - b.0, m.get(i, j));
                }
            }
        }
        self.couple.clear();
        self.by_segment.clear();
        for (t, seg) in self.segments.iter().enumerate() {
            self.by_segment.push(self.couple.len());
            for (e, &r) in seg.ends.iter().enumerate() {
                for i in r.saturating_sub(p)..(r + p + 1).min(self.n) {
                    if let Some(si) = self.s_row(i) {
                        self.couple.push((si, t, e, m.get(i, r)));
                    }
                }
            }
        }
        self.by_segment.push(self.couple.len());
        // S −= A_BE Z_E A_EB, segment by segment (Z_E: the rows E_T of Z_T).
        for (t, seg) in self.segments.iter().enumerate() {
            let cs = &self.couple[self.by_segment[t]..self.by_segment[t + 1]];
            for a in cs {
                for b in cs {
                    if b.0 < a.0 {
                        continue;
                    }
                    let (first, col) = &seg.z[b.2];
                    let row = seg.ends[a.2] - seg.lo;
                    let zab = if row >= *first && row < first + col.len() { col[row - first] } else { 0.0 };
                    let v = a.3 * zab * b.3;
                    s.add(a.0, b.0, -v);
                    if a.0 != b.0 {
                        s.add(b.0, a.0, -v);
                    }
                }
            }
        }
        self.schur = BandCholesky::new(&s)?;
        Some(())
    }

    fn solve_rows_in_place(&self, b: &mut [f64], k: usize) {
        // y = A_TT⁻¹ b_T, segment by segment, in place.
        for seg in &self.segments {
            if seg.hi > seg.lo {
                seg.chol.solve_rows_in_place(&mut b[seg.lo * k..seg.hi * k], k);
            }
        }
        // S x_B = b_B − A_BT y.
        let total: usize = self.blocks.iter().map(|b| b.1 - b.0).sum();
        SCRATCH.with_borrow_mut(|(xb, w)| self.solve_with(b, k, total, xb, w));
    }

    fn solve_with(&self, b: &mut [f64], k: usize, total: usize, xb: &mut Vec<f64>, w: &mut Vec<f64>) {
        xb.clear();
        xb.resize(total * k, 0.0);
        for (kb, blk) in self.blocks.iter().enumerate() {
            let o = self.offset[kb];
            xb[o * k..(o + blk.1 - blk.0) * k].copy_from_slice(&b[blk.0 * k..blk.1 * k]);
        }
        for &(si, t, e, v) in &self.couple {
            let r = self.segments[t].ends[e];
            for c in 0..k {
                xb[si * k + c] -= v * b[r * k + c];
            }
        }
        self.schur.solve_rows_in_place(xb, k);
        // x_T = y − Z_T (A_EB x_B).
        for (t, seg) in self.segments.iter().enumerate() {
            if seg.ends.is_empty() {
                continue;
            }
            w.clear();
            w.resize(seg.ends.len() * k, 0.0);
            for &(si, _, e, v) in &self.couple[self.by_segment[t]..self.by_segment[t + 1]] {
                for c in 0..k {
                    w[e * k + c] += v * xb[si * k + c];
                }
            }
            for (e, (first, col)) in seg.z.iter().enumerate() {
                let we = &w[e * k..(e + 1) * k];
                for (r, zr) in col.iter().enumerate() {
                    let row = seg.lo + first + r;
                    for c in 0..k {
                        b[row * k + c] -= zr * we[c];
                    }
                }
            }
        }
        for (kb, blk) in self.blocks.iter().enumerate() {
            let o = self.offset[kb];
            b[blk.0 * k..blk.1 * k].copy_from_slice(&xb[o * k..(o + blk.1 - blk.0) * k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;

    /// The bordered solve is the same algebra as the band solve: round-off of the cubic Gram
    /// matrix's solve (condition below 10³, `|x| ≤ 1`), about 1e-13.
    const SOLVE_TOL: f64 = 1e-11;

    fn rhs(n: usize, k: usize) -> Vec<f64> {
        (0..n * k).map(|i| ((i * 37 % 11) as f64 - 5.0) / 7.0 + 0.01 * i as f64).collect()
    }

    #[test]
    fn bordered_solve_equals_band_solve_for_any_blocks() {
        for (n, blocks) in [
            (40usize, vec![(10usize, 17usize)]),
            (40, vec![(0, 7)]),
            (40, vec![(33, 40)]),
            (60, vec![(5, 12), (14, 21), (40, 47)]),
            (30, vec![(2, 9), (20, 29)]),
        ] {
            let basis = Basis::bspline(n, 3).unwrap();
            let m = Band::combine(0.7, &basis.gram(0, 0), 0.0, &basis.gram(0, 0));
            let f = Bordered::new(&m, &blocks).unwrap();
            let plain = BandCholesky::new(&m).unwrap();
            let k = 4;
            let mut a = rhs(n, k);
            let mut b = a.clone();
            plain.solve_rows_in_place(&mut a, k);
            f.solve_rows_in_place(&mut b, k);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < SOLVE_TOL, "n = {n}, blocks {blocks:?}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn update_follows_a_change_inside_the_blocks() {
        let n = 50;
        let basis = Basis::bspline(n, 3).unwrap();
        let mut m = basis.gram(0, 0);
        let mut f = Bordered::new(&m, &[(20, 27)]).unwrap();
        // Change rows and columns 20..27 only (inside the band), keep it SPD.
        for i in 20..27usize {
            for j in i.saturating_sub(3)..(i + 4).min(n) {
                m.add(i, j, if i == j { 0.05 } else { 0.002 });
                if !(20..27).contains(&j) {
                    m.add(j, i, 0.002);
                }
            }
        }
        f.update(&m).unwrap();
        let plain = BandCholesky::new(&m).unwrap();
        let mut a = rhs(n, 3);
        let mut b = a.clone();
        plain.solve_rows_in_place(&mut a, 3);
        f.solve_rows_in_place(&mut b, 3);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < SOLVE_TOL, "{x} vs {y}");
        }
    }
}
