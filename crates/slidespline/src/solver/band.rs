//! System (*) ordered *by parameter* and factored by a profile (variable-band) `LDLᵀ`, after
//! condensing the stretches of curve that no row touches: `O(n + c)` per step (issue 14).
//!
//! **Why it is banded.** A control point `q_i` of a degree-`p` curve couples through `M ⊗ I₃`
//! to `q_{i−p} … q_{i+p}` only, and a constraint row evaluated at a parameter `s` touches the
//! `p + 1` control points whose basis functions are non-zero at `s` (one span). Order the
//! unknowns along the curve — the three axes of `q_0`, of `q_1`, … — and insert each *group* of
//! rows (the rows that share free variables, coupled by their `D` block) right after the last
//! control point it touches. Every entry of (*) is then close to the diagonal: a point's row
//! reaches back `3p + 2` unknowns plus the rows inserted among its `p` predecessors, a row back
//! to its first control point. The envelope ("profile") of a symmetric matrix — the first
//! non-zero column `f(k)` of each row `k` — contains its `LDLᵀ` factor (fill never reaches left
//! of `f(k)`; George & Liu 1981, §4.2), so a profile factorisation costs
//! `Σ_k (k − f(k))² / 2` multiply–adds ([`Profile::flops`]): `O((3n + c) w̄²)` for a mean
//! row width `w̄ ≈ 3p + 3` plus the rows per `p` spans. The Schur path instead solves `M X = Cᵀ`
//! for every term, `O(T n)`: that made the step `O(n c)`.
//!
//! **Condensation.** Most of a long curve carries no row. Call *active* the control points a
//! local row touches and *runs* the maximal stretches `R` of other points longer than `2r`
//! (`r` = the mass matrix's reach, `p` for a curve), kept `r` apart so that no two runs couple.
//! A run couples only to the active points `∂` within `r` of its ends, axis by axis through the
//! same `M`, so with `x = (x_R, x_A)` (the rest `A` ordered as above) block elimination gives
//!
//! ```text
//! (K_AA − M_∂R M_RR⁻¹ M_R∂ ⊗ I₃) x_A = b_A − M_∂R z_R,   z_R = M_RR⁻¹ b_R,
//! x_R = z_R − Y x_∂,                                     Y = M_RR⁻¹ M_R∂,
//! ```
//!
//! where `M_RR` (banded, SPD) is factored and `Y` (`|R| × 2r`) and the `2r × 2r` block
//! `M_∂R Y` are formed once per structure (they depend on the mass matrix only). The reduced
//! matrix is the profile above restricted to the active points and the rows, plus the runs'
//! blocks, which couple the last `r` points before a run to the first `r` after it — still a
//! profile of width `≈ 3(2r + p + 1) +` rows; across a long run that block is below round-off
//! and dropped ([`DECOUPLED`]), and the clusters factor independently. Per step: one three-column banded solve and one
//! `2r`-column product per run point (`O(n p)`, the cost of `M⁻¹ B` alone), and a profile
//! factorisation of `O(c)` unknowns of bounded width (`O(c)`). A cluster of `m` rows at one
//! place costs `m²` there, the cost of their own coupling.
//!
//! **Why no pivoting is needed.** (*) is quasi-definite (`M ≻ 0`, `D ⪰ δ I ≻ 0`), so `LDLᵀ`
//! exists for *every* symmetric ordering, with `3n` positive and `c` negative pivots
//! (Vanderbei 1995); the reduced matrix is its Schur complement, quasi-definite too. A row
//! eliminated before the control points it touches would pivot on a bare `−δ` and lose about
//! `δ/s̄ = 1e-8` relative accuracy (measured on the sparse KKT path, `math/sparse.rs`); here
//! every row follows its control points, and the solution agrees with the Schur path to
//! round-off (`solver/tests.rs`, 1e-12).
//!
//! **Damping.** As on the Schur path, the damping force `−γ M q̇` is not formed: (*) with the
//! right-hand side `[B; E + C γ q̇]` has the solution `[A + γ q̇; λ]`.
//!
//! **Rows that are not local.** A group whose terms lie on two bodies (a link, a suture) or far
//! apart on one body (a running knot, a double sliding point: spread above `2r`) would widen the
//! profile to the distance between its terms. Such *far* groups stay out of the profile and are
//! solved by a Schur complement on top of it: with `K_b` the matrix of the mass and the local
//! rows and `F = [C_fᵀ; 0]`,
//!
//! ```text
//! (D_f + Fᵀ K_b⁻¹ F) λ_f = E_f − Fᵀ x_0,   x_0 = K_b⁻¹ [B; E_b],   x = x_0 + K_b⁻¹ F λ_f,
//! ```
//!
//! where `Fᵀ K_b⁻¹ F = C_f P C_fᵀ`, `P = M⁻¹ − M⁻¹ C_bᵀ S_b⁻¹ C_b M⁻¹ ⪰ 0`, so the `c_f × c_f`
//! matrix is positive definite (dense Cholesky); one condensed solve per far row.
//!
//! **Caching.** The ordering, the runs, their factors and the profile depend only on the bodies
//! (sizes; a curve's kinks, whose moves rebuild its mass) and, per group, on its row count and
//! the first control point and length of each term. That key changes when a free parameter
//! crosses a span (its terms move to the next `p + 1` control points) or rows appear, disappear
//! or change rank (the exact resolution's `Nᵀ L` keeps the group's terms, so its rows stay
//! where the group's raw rows were). The structure is rebuilt then, `O(n p²)`
//! ([`BandWs::analyses`] counts the rebuilds); otherwise only the reduced values are refilled.
//!
//! Both resolutions (`epsilon`: `C = L`, `D = Ls ε⁻¹ Lsᵀ + δ I`; `exact`: `C = Nᵀ L`, `D = δ I`)
//! give the same group-local structure. Surfaces fit too, but their mass reaches `p n_v + p`
//! points, so their profile is wide: [`super::LinearSolver::Auto`] keeps worlds with a surface
//! off this path.

use super::{Rows, Solution};
use crate::body::Body;
use crate::math::band::{Band, BandCholesky};
use faer::dyn_stack::MemBuffer;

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
        let n = self.n();
        for k in 0..n {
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
        }
        true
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

/// A maximal run of control points that no local row touches, condensed out of the profile
/// (module docs, "Condensation").
struct Run {
    body: usize,
    /// Body point indices `start .. end`.
    start: usize,
    end: usize,
    /// `M_RR = L Lᵀ` (the run's block of the mass matrix, the same on x, y, z).
    llt: BandCholesky,
    /// The active points within the mass reach outside the run (body indices, increasing).
    bnd: Vec<usize>,
    /// `M_∂R M_RR⁻¹ M_R∂`, `|bnd| × |bnd|` row-major.
    schur: Vec<f64>,
    /// `Y = M_RR⁻¹ M_R∂`, `(end − start) × |bnd|` row-major: the back-substitution
    /// `x_R = z_R − Y x_∂` without a second solve.
    y: Vec<f64>,
    /// The block of `M_∂R M_RR⁻¹ M_R∂` between the two ends is below [`DECOUPLED`] (a long run):
    /// it is zero in the reduced matrix, and the two sides do not couple.
    split: bool,
}

/// `M⁻¹` of a spline mass matrix decays geometrically away from the diagonal — by
/// `ρ = 0.535` per control point for a uniform cubic B-spline (the root inside the unit circle
/// nearest to it of the Gram matrix's symbol `z³ (1 + 120 z + 1191 z² + 2416 z³ + …)`), so
/// across a run of `ℓ` points the block of `M_∂R M_RR⁻¹ M_R∂` between the run's two ends is
/// about `ρ^ℓ` times the mass entries. Below this fraction of the largest mass entry (`ℓ ≳ 74`
/// for a cubic) it is dropped: a perturbation of the reduced matrix 1e-4 times its own round-off
/// (`u ≈ 1e-16` times entries of the size of `M`), so that even a condition number of
/// `1/DELTA_REL = 1e8` leaves the solution within 1e-12 relative. The clusters of rows on the
/// two sides then factor independently (their profile no longer reaches across the run).
pub const DECOUPLED: f64 = 1e-20;

/// What depends only on the pattern: ordering, runs and their factors, the reduced profile.
#[derive(Default)]
struct Structure {
    /// Per body: its mass matrix (a copy: constant while the key is unchanged).
    mass: Vec<Band>,
    reach: Vec<usize>,
    /// Per body: offset of its points in the global point numbering.
    offsets: Vec<usize>,
    npts: usize,
    /// Per global point: position of its x unknown in the reduced profile (y, z follow), or
    /// `usize::MAX` inside a run.
    red_pos: Vec<usize>,
    /// Per row of (*): its position in the reduced profile, `usize::MAX` for a far row.
    row_pos: Vec<usize>,
    /// Groups solved by the Schur complement on top of the profile.
    far: Vec<usize>,
    runs: Vec<Run>,
    profile: Profile,
    /// The reduced matrix without the rows (see [`Structure::fill_base`]).
    base: Vec<f64>,
}

/// Reused structure and buffers of the profile path.
#[derive(Default)]
pub struct BandWs {
    key: Vec<usize>,
    st: Structure,
    /// The right-hand side, then the solution: `3 n_pts` primal unknowns (global point order),
    /// then the rows of (*).
    x: Vec<f64>,
    /// The far rows' columns, same layout, `c_f` per unknown.
    cols: Vec<f64>,
    red: Vec<f64>,
    s: Vec<f64>,
    rhs: Vec<f64>,
    /// `E + C γ q̇` per row.
    e: Vec<f64>,
    mem: Option<MemBuffer>,
    /// Number of structure (re)builds so far.
    pub analyses: usize,
    /// Multiply–adds of one factorisation of the reduced profile.
    pub flops: usize,
}

impl BandWs {
    /// Condensed runs, of which decoupled ([`DECOUPLED`]), and far groups of the current
    /// structure (for tests and diagnostics).
    pub fn runs_and_far(&self) -> (usize, usize, usize) {
        (self.st.runs.len(), self.st.runs.iter().filter(|r| r.split).count(), self.st.far.len())
    }
}

/// How far (in control points) a body's mass matrix couples: `p` for a curve, `p n_v + p` for
/// a surface.
pub fn mass_reach(body: &Body) -> usize {
    match body {
        Body::Curve(c) => c.mass.bandwidth(),
        Body::Surface(_) => body.mass_upper_triplets().iter().map(|&(i, j, _)| i.abs_diff(j)).max().unwrap_or(0),
    }
}

fn mass_band(body: &Body) -> Band {
    match body {
        Body::Curve(c) => c.mass.clone(),
        Body::Surface(_) => {
            let trip = body.mass_upper_triplets();
            let reach = trip.iter().map(|&(i, j, _)| i.abs_diff(j)).max().unwrap_or(0);
            let mut m = Band::zeros(body.len(), reach);
            for (i, j, v) in trip {
                m.add(i, j, v);
                if i != j {
                    m.add(j, i, v);
                }
            }
            m
        }
    }
}

/// The point range `(body, min, max)` a group touches, or `None` if it spans two bodies.
fn group_span(rows: &Rows, g: usize) -> Option<(usize, usize, usize)> {
    let group = &rows.groups[g];
    let mut body = None;
    let (mut lo, mut hi) = (usize::MAX, 0);
    for &t in &group.terms {
        let td = &rows.terms[t];
        let b = td.body.index();
        if *body.get_or_insert(b) != b {
            return None;
        }
        for &i in &td.idx[..td.len] {
            lo = lo.min(i);
            hi = hi.max(i);
        }
    }
    body.map(|b| (b, lo, hi))
}

/// Rows of the groups that are not local (two bodies, or spread beyond twice the mass reach),
/// which the profile path solves by a Schur complement on top of its profile.
pub fn far_rows_count(bodies: &[Body], rows: &Rows) -> usize {
    (0..rows.groups.len())
        .filter(|&g| match group_span(rows, g) {
            Some((b, lo, hi)) => hi - lo > 2 * mass_reach(&bodies[b]).max(1),
            None => true,
        })
        .map(|g| rows.groups[g].nrows)
        .sum()
}

/// Length of the bodies' part of [`pattern_key`].
fn body_key_len(bodies: &[Body]) -> usize {
    1 + bodies.iter().map(|b| if let Body::Curve(c) = b { 3 + c.kinks().len() } else { 1 }).sum::<usize>()
}

/// The pattern: bodies' sizes (and a curve's kinks, which rebuild its mass), then per group its
/// row count and each term's body, first control point and length.
fn pattern_key(bodies: &[Body], rows: &Rows) -> Vec<usize> {
    let mut key = vec![bodies.len()];
    for b in bodies {
        key.push(b.len());
        if let Body::Curve(c) = b {
            key.push(c.kinks().len());
            key.extend(c.kinks().iter().map(|k| k.to_bits() as usize));
            key.push(c.mass.get(0, 0).to_bits() as usize);
        }
    }
    for g in &rows.groups {
        key.push(usize::MAX);
        key.push(g.nrows);
        for &t in &g.terms {
            let td = &rows.terms[t];
            key.extend([td.body.index(), td.idx[0], td.len]);
        }
    }
    key
}

impl Structure {
    /// The ordering, the runs and their factors, and the reduced profile for `rows`.
    /// `old` is the previous structure: its mass copies (if `same_bodies`) and the runs that did
    /// not move are reused, so a parameter crossing a span costs `O(n)` bookkeeping plus the
    /// factors of the runs next to it.
    fn analyse(bodies: &[Body], rows: &Rows, old: Structure, same_bodies: bool) -> Option<Self> {
        let (mass, reach, mut old_runs) = if same_bodies && old.mass.len() == bodies.len() {
            (old.mass, old.reach, old.runs)
        } else {
            (bodies.iter().map(mass_band).collect(), bodies.iter().map(mass_reach).collect(), Vec::new())
        };
        // Old runs by (body, start, end), in order: a merge with the new ones below.
        old_runs.reverse();
        let mut st = Structure { mass, reach, ..Default::default() };
        for b in bodies {
            st.offsets.push(st.npts);
            st.npts += b.len();
        }
        // Local groups by the global index of the last point they touch; the others are far.
        let mut local: Vec<(usize, usize, usize)> = Vec::new(); // (last point, first point, group)
        let mut active = vec![false; st.npts];
        for (gi, g) in rows.groups.iter().enumerate() {
            if g.nrows == 0 {
                continue;
            }
            match group_span(rows, gi) {
                Some((b, lo, hi)) if hi - lo <= 2 * st.reach[b].max(1) => {
                    let o = st.offsets[b];
                    local.push((o + hi, o + lo, gi));
                    active[o + lo..=o + hi].iter_mut().for_each(|a| *a = true);
                }
                _ => st.far.push(gi),
            }
        }
        local.sort_unstable();
        // Runs: free stretches longer than twice the reach, at least the reach apart.
        let mut cond_first: Vec<usize> = (0..st.npts).collect();
        for (b, body) in bodies.iter().enumerate() {
            let (o, n, r) = (st.offsets[b], body.len(), st.reach[b].max(1));
            let mut i = 0;
            let mut last_end: Option<usize> = None;
            while i < n {
                if active[o + i] {
                    i += 1;
                    continue;
                }
                let mut e = i;
                while e < n && !active[o + e] {
                    e += 1;
                }
                let start = last_end.map_or(i, |le| i.max(le + r));
                if e > start && e - start > 2 * r {
                    active[o + i..o + start].iter_mut().for_each(|a| *a = true);
                    let bnd: Vec<usize> = (start.saturating_sub(r)..start).chain(e..(e + r).min(n)).collect();
                    while old_runs.last().is_some_and(|o| (o.body, o.start) < (b, start)) {
                        old_runs.pop();
                    }
                    let run = match old_runs.last() {
                        Some(o) if (o.body, o.start, o.end) == (b, start, e) => old_runs.pop().expect("last"),
                        _ => Self::condense(&st.mass[b], b, start, e, bnd)?,
                    };
                    for &u in &run.bnd {
                        let f = if run.split && u >= run.end { run.end } else { run.bnd[0] };
                        cond_first[o + u] = cond_first[o + u].min(o + f);
                    }
                    st.runs.push(run);
                    last_end = Some(e);
                } else {
                    active[o + i..o + e].iter_mut().for_each(|a| *a = true);
                }
                i = e;
            }
        }
        // Reduced positions: the active points in order, each local group after its last point.
        st.red_pos = vec![usize::MAX; st.npts];
        st.row_pos = vec![usize::MAX; rows.nrows];
        let mut first = Vec::new();
        let mut next = 0;
        for (b, body) in bodies.iter().enumerate() {
            let (o, r) = (st.offsets[b], st.reach[b]);
            for i in 0..body.len() {
                let p = o + i;
                if !active[p] {
                    continue;
                }
                let pos = first.len();
                st.red_pos[p] = pos;
                let back = (o + i.saturating_sub(r)..=p).find(|&v| active[v]).expect("p is active");
                let f = st.red_pos[back.min(cond_first[p])];
                first.extend([f, f + 1, f + 2]);
                while next < local.len() && local[next].0 == p {
                    let (_, lo, gi) = local[next];
                    let g = &rows.groups[gi];
                    let f = st.red_pos[lo];
                    for k in 0..g.nrows {
                        st.row_pos[g.row0 + k] = first.len();
                        first.push(f);
                    }
                    next += 1;
                }
            }
        }
        debug_assert_eq!(next, local.len());
        st.profile = Profile::new(first);
        st.fill_base();
        Some(st)
    }

    /// Factor the run `start .. end` of body `b` and its Schur complement on `bnd`.
    fn condense(m: &Band, b: usize, start: usize, end: usize, bnd: Vec<usize>) -> Option<Run> {
        let (l, r) = (end - start, m.bandwidth());
        let mut mrr = Band::zeros(l, r);
        for i in 0..l {
            for j in i.saturating_sub(r)..(i + r + 1).min(l) {
                mrr.add(i, j, m.get(start + i, start + j));
            }
        }
        let llt = BandCholesky::new(&mrr)?;
        let nb = bnd.len();
        // Y = M_RR⁻¹ M_R∂ (only the run's first and last `r` points have entries in M_R∂).
        let mut y = vec![0.0; l * nb];
        for (k, &u) in bnd.iter().enumerate() {
            for i in u.saturating_sub(r).max(start)..(u + r + 1).min(end) {
                y[(i - start) * nb + k] = m.get(i, u);
            }
        }
        if nb > 0 {
            llt.solve_rows_in_place(&mut y, nb);
        }
        let mut schur = vec![0.0; nb * nb];
        for (k1, &u) in bnd.iter().enumerate() {
            for i in u.saturating_sub(r).max(start)..(u + r + 1).min(end) {
                let mu = m.get(u, i);
                for k2 in 0..nb {
                    schur[k1 * nb + k2] += mu * y[(i - start) * nb + k2];
                }
            }
        }
        // Symmetric up to round-off: keep the mean.
        for k1 in 0..nb {
            for k2 in 0..k1 {
                let v = 0.5 * (schur[k1 * nb + k2] + schur[k2 * nb + k1]);
                schur[k1 * nb + k2] = v;
                schur[k2 * nb + k1] = v;
            }
        }
        // The ends' mutual block, against the mass scale.
        let scale = (start..end).map(|i| m.get(i, i).abs()).fold(0.0, f64::max);
        let left = bnd.iter().filter(|&&u| u < start).count();
        let cross = (left..nb).flat_map(|k1| (0..left).map(move |k2| (k1, k2)));
        let split =
            left > 0 && left < nb && cross.clone().all(|(k1, k2)| schur[k1 * nb + k2].abs() <= DECOUPLED * scale);
        if split {
            for (k1, k2) in cross {
                schur[k1 * nb + k2] = 0.0;
                schur[k2 * nb + k1] = 0.0;
            }
        }
        Some(Run { body: b, start, end, llt, bnd, schur, y, split })
    }

    /// The constant part of the reduced matrix into `self.base`: the mass between active points
    /// minus the runs' Schur complements (constant while the key is unchanged).
    fn fill_base(&mut self) {
        let pr = &mut self.profile;
        pr.val.iter_mut().for_each(|v| *v = 0.0);
        for (b, m) in self.mass.iter().enumerate() {
            let (o, r) = (self.offsets[b], m.bandwidth());
            for i in 0..m.n() {
                let pu = self.red_pos[o + i];
                if pu == usize::MAX {
                    continue;
                }
                for j in i.saturating_sub(r)..=i {
                    let pv = self.red_pos[o + j];
                    if pv != usize::MAX {
                        let v = m.get(i, j);
                        for a in 0..3 {
                            let k = pr.pos(pu + a, pv + a);
                            pr.val[k] += v;
                        }
                    }
                }
            }
        }
        for run in &self.runs {
            let (o, nb) = (self.offsets[run.body], run.bnd.len());
            for k1 in 0..nb {
                let pu = self.red_pos[o + run.bnd[k1]];
                for k2 in 0..=k1 {
                    let v = run.schur[k1 * nb + k2];
                    if v == 0.0 {
                        continue;
                    }
                    let pv = self.red_pos[o + run.bnd[k2]];
                    for a in 0..3 {
                        let k = pr.pos(pu + a, pv + a);
                        pr.val[k] -= v;
                    }
                }
            }
        }
        self.base.clone_from(&self.profile.val);
    }

    /// The reduced profile's values for `rows` (the constant base, then `C` and `−D` of the
    /// local rows), factored. False on a zero pivot.
    fn factor(&mut self, rows: &Rows) -> bool {
        let pr = &mut self.profile;
        pr.val.copy_from_slice(&self.base);
        for g in &rows.groups {
            if g.nrows == 0 || self.row_pos[g.row0] == usize::MAX {
                continue;
            }
            let w3 = 3 * g.terms.len();
            for r in 0..g.nrows {
                let k = self.row_pos[g.row0 + r];
                for (kt, &t) in g.terms.iter().enumerate() {
                    let td = &rows.terms[t];
                    let o = self.offsets[td.body.index()];
                    let coef = &g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3];
                    for i in 0..td.len {
                        let base = self.red_pos[o + td.idx[i]];
                        for (a, ca) in coef.iter().enumerate() {
                            let at = pr.pos(k, base + a);
                            pr.val[at] += ca * td.w[i];
                        }
                    }
                }
                for r2 in 0..=r {
                    let at = pr.pos(k, self.row_pos[g.row0 + r2]);
                    pr.val[at] -= g.d[r * g.nrows + r2];
                }
            }
        }
        pr.factor()
    }

    /// Solve `K_b X = B` in place (`K_b`: mass and local rows; module docs) for `B` with `m`
    /// columns, row-major, `3 n_pts` primal unknowns then the rows of (*) (far rows untouched):
    /// runs solved with their own factors, their boundaries condensed, the reduced profile
    /// solved, then the runs back-substituted with `Y`.
    fn solve(&self, b: &mut [f64], m: usize, red: &mut Vec<f64>) {
        let w = 3 * m;
        // z_R = M_RR⁻¹ b_R, and b_∂ −= M_∂R z_R.
        for run in &self.runs {
            let o = self.offsets[run.body];
            let (mass, r) = (&self.mass[run.body], self.reach[run.body]);
            let (head, rest) = b.split_at_mut((o + run.start) * w);
            let (zr, tail) = rest.split_at_mut((run.end - run.start) * w);
            if m == 1 {
                run.llt.solve_fixed_in_place::<3>(zr);
            } else {
                run.llt.solve_rows_in_place(zr, w);
            }
            for &u in &run.bnd {
                let bu = if u < run.start {
                    &mut head[(o + u) * w..(o + u + 1) * w]
                } else {
                    &mut tail[(u - run.end) * w..(u - run.end + 1) * w]
                };
                for i in u.saturating_sub(r).max(run.start)..(u + r + 1).min(run.end) {
                    let c = mass.get(u, i);
                    let zi = &zr[(i - run.start) * w..(i - run.start + 1) * w];
                    bu.iter_mut().zip(zi).for_each(|(x, z)| *x -= c * z);
                }
            }
        }
        // The reduced system.
        let nred = self.profile.n();
        red.clear();
        red.resize(nred * m, 0.0);
        for (p, &k) in self.red_pos.iter().enumerate() {
            if k != usize::MAX {
                red[k * m..(k + 3) * m].copy_from_slice(&b[p * w..(p + 1) * w]);
            }
        }
        let o = self.npts * w;
        for (r, &k) in self.row_pos.iter().enumerate() {
            if k != usize::MAX {
                red[k * m..(k + 1) * m].copy_from_slice(&b[o + r * m..o + (r + 1) * m]);
            }
        }
        self.profile.solve_rows(red, m);
        for (p, &k) in self.red_pos.iter().enumerate() {
            if k != usize::MAX {
                b[p * w..(p + 1) * w].copy_from_slice(&red[k * m..(k + 3) * m]);
            }
        }
        for (r, &k) in self.row_pos.iter().enumerate() {
            if k != usize::MAX {
                b[o + r * m..o + (r + 1) * m].copy_from_slice(&red[k * m..(k + 1) * m]);
            }
        }
        // x_R = z_R − Y x_∂ (x_∂ gathered first: one short dense product per point).
        let mut xb = Vec::new();
        for run in &self.runs {
            let o = self.offsets[run.body];
            let nb = run.bnd.len();
            if nb == 0 {
                continue; // a body no row touches: x_R = z_R
            }
            xb.clear();
            for &u in &run.bnd {
                xb.extend_from_slice(&b[(o + u) * w..(o + u + 1) * w]);
            }
            let zr = &mut b[(o + run.start) * w..(o + run.end) * w];
            if m == 1 {
                for (zi, yi) in zr.chunks_exact_mut(3).zip(run.y.chunks_exact(nb)) {
                    let mut acc = [0.0; 3];
                    for (c, x) in yi.iter().zip(xb.chunks_exact(3)) {
                        acc[0] += c * x[0];
                        acc[1] += c * x[1];
                        acc[2] += c * x[2];
                    }
                    zi[0] -= acc[0];
                    zi[1] -= acc[1];
                    zi[2] -= acc[2];
                }
            } else {
                for (zi, yi) in zr.chunks_exact_mut(w).zip(run.y.chunks_exact(nb)) {
                    for (c, x) in yi.iter().zip(xb.chunks_exact(w)) {
                        zi.iter_mut().zip(x).for_each(|(z, x)| *z -= c * x);
                    }
                }
            }
        }
    }
}

/// Solve (*) for `A` (into `sol.acc`) and `λ` (into `sol.lambda`) by the condensed profile
/// `LDLᵀ` (module docs).
pub fn solve(bodies: &[Body], forces: &[Vec<[f64; 3]>], rows: &Rows, sol: &mut Solution, ws: &mut BandWs) {
    let c = rows.nrows;
    sol.lambda.clear();
    sol.lambda.resize(c, 0.0);
    sol.acc.resize_with(bodies.len(), Vec::new);
    let key = pattern_key(bodies, rows);
    let mut ok = true;
    if ws.key != key {
        let nb = body_key_len(bodies);
        let same_bodies = ws.key.len() >= nb && ws.key[..nb] == key[..nb];
        match Structure::analyse(bodies, rows, std::mem::take(&mut ws.st), same_bodies) {
            Some(st) => {
                ws.st = st;
                ws.flops = ws.st.profile.flops();
                ws.analyses += 1;
                ws.key = key;
            }
            None => {
                ws.key.clear();
                ok = false;
            }
        }
    }
    ok = ok && ws.st.factor(rows);
    if !ok {
        for (b, body) in bodies.iter().enumerate() {
            sol.acc[b].clear();
            sol.acc[b].resize(body.len(), [f64::NAN; 3]);
        }
        sol.lambda.iter_mut().for_each(|l| *l = f64::NAN);
        return;
    }
    // Right-hand side [B; E + C γ q̇; 0]: the damping force −γ M q̇ accelerates by exactly
    // −γ q̇, so (*) with [B − γ M q̇; E] has the solution [A' − γ q̇; λ] (as on the Schur path).
    let st = &ws.st;
    ws.x.clear();
    ws.x.resize(3 * st.npts + c, 0.0);
    for (b, _) in bodies.iter().enumerate() {
        let o = 3 * st.offsets[b];
        for (i, f) in forces[b].iter().enumerate() {
            ws.x[o + 3 * i..o + 3 * i + 3].copy_from_slice(f);
        }
    }
    ws.e.clear();
    for g in &rows.groups {
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let mut v = g.e[r];
            for (kt, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                let body = &bodies[td.body.index()];
                let (gamma, qd) = (body.damping(), body.qd());
                if gamma == 0.0 {
                    continue;
                }
                let coef = &g.c[r * w3 + 3 * kt..r * w3 + 3 * kt + 3];
                for i in 0..td.len {
                    let u = qd[td.idx[i]];
                    v += gamma * td.w[i] * (coef[0] * u[0] + coef[1] * u[1] + coef[2] * u[2]);
                }
            }
            if st.row_pos[g.row0 + r] != usize::MAX {
                ws.x[3 * st.npts + g.row0 + r] = v;
            }
            ws.e.push(v);
        }
    }
    st.solve(&mut ws.x, 1, &mut ws.red);
    if !st.far.is_empty() {
        far_rows(rows, ws);
    }
    let st = &ws.st;
    for (b, body) in bodies.iter().enumerate() {
        let o = 3 * st.offsets[b];
        let g = body.damping();
        sol.acc[b].clear();
        sol.acc[b].extend(body.qd().iter().enumerate().map(|(i, v)| {
            let x = &ws.x[o + 3 * i..o + 3 * i + 3];
            [x[0] - g * v[0], x[1] - g * v[1], x[2] - g * v[2]]
        }));
    }
    for (r, l) in sol.lambda.iter_mut().enumerate() {
        *l = if st.row_pos[r] != usize::MAX { -ws.x[3 * st.npts + r] } else { 0.0 };
    }
    let mut row = 0;
    for &gi in &st.far {
        let g = &rows.groups[gi];
        sol.lambda[g.row0..g.row0 + g.nrows].copy_from_slice(&ws.rhs[row..row + g.nrows]);
        row += g.nrows;
    }
}

/// The far rows' Schur complement: columns `K_b⁻¹ [C_fᵀ; 0]`, `S = D_f + C_f P C_fᵀ`, its
/// Cholesky, `λ_f` into `ws.rhs`, and `x ← x + K_b⁻¹ [C_fᵀ; 0] λ_f`.
fn far_rows(rows: &Rows, ws: &mut BandWs) {
    let st = &ws.st;
    let n = 3 * st.npts + rows.nrows;
    let cf: usize = st.far.iter().map(|&g| rows.groups[g].nrows).sum();
    // Each far row as a sparse list of (primal unknown, value).
    let mut entries: Vec<Vec<(usize, f64)>> = Vec::with_capacity(cf);
    for &gi in &st.far {
        let g = &rows.groups[gi];
        let w3 = 3 * g.terms.len();
        for r in 0..g.nrows {
            let mut e = Vec::new();
            for (kt, &t) in g.terms.iter().enumerate() {
                let td = &rows.terms[t];
                let o = st.offsets[td.body.index()];
                for i in 0..td.len {
                    for a in 0..3 {
                        e.push((3 * (o + td.idx[i]) + a, g.c[r * w3 + 3 * kt + a] * td.w[i]));
                    }
                }
            }
            entries.push(e);
        }
    }
    ws.cols.clear();
    ws.cols.resize(n * cf, 0.0);
    for (r, e) in entries.iter().enumerate() {
        for &(p, v) in e {
            ws.cols[p * cf + r] += v;
        }
    }
    st.solve(&mut ws.cols, cf, &mut ws.red);
    // S = D_f + C_f P C_fᵀ (column-major), rhs = E_f − C_f x_0.
    ws.s.clear();
    ws.s.resize(cf * cf, 0.0);
    ws.rhs.clear();
    for (r, e) in entries.iter().enumerate() {
        let mut v = 0.0;
        for &(p, c) in e {
            v += c * ws.x[p];
            for r2 in 0..cf {
                ws.s[r2 * cf + r] += c * ws.cols[p * cf + r2];
            }
        }
        ws.rhs.push(-v);
    }
    let mut row = 0;
    for &gi in &ws.st.far {
        let g = &rows.groups[gi];
        for r in 0..g.nrows {
            ws.rhs[row + r] += ws.e[g.row0 + r];
            for r2 in 0..g.nrows {
                ws.s[(row + r2) * cf + row + r] += g.d[r * g.nrows + r2];
            }
        }
        row += g.nrows;
    }
    // Symmetrise (round-off) and factor.
    for i in 0..cf {
        for j in 0..i {
            let m = 0.5 * (ws.s[j * cf + i] + ws.s[i * cf + j]);
            ws.s[j * cf + i] = m;
            ws.s[i * cf + j] = m;
        }
    }
    if !crate::math::dense::spd_solve_in_place(&mut ws.s, &mut ws.rhs, cf, &mut ws.mem) {
        ws.rhs.iter_mut().for_each(|x| *x = f64::NAN);
        ws.x.iter_mut().for_each(|x| *x = f64::NAN);
        return;
    }
    // x ← x + K_b⁻¹ [C_fᵀ; 0] λ_f (the primal part is P C_fᵀ λ_f; the local rows' part is the
    // change of their −λ).
    for k in 0..n {
        let col = &ws.cols[k * cf..(k + 1) * cf];
        ws.x[k] += col.iter().zip(&ws.rhs).map(|(a, b)| a * b).sum::<f64>();
    }
}
