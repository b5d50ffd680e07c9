//! The structure of the condensed path (parent module, "Condensation", "Caching"): the ordering
//! by parameter, the runs and their factors, the reduced profile and its constant part, and the
//! pattern key that decides when to rebuild them.

use super::profile::Profile;
use super::{mass_reach, DECOUPLED};
use crate::body::Body;
use crate::math::band::{Band, BandCholesky};
use crate::solver::Rows;

/// A maximal run of control points that no local row touches, condensed out of the profile
/// (module docs, "Condensation").
pub(super) struct Run {
    pub(super) body: usize,
    /// Body point indices `start .. end`.
    pub(super) start: usize,
    pub(super) end: usize,
    /// `M_RR = L Lᵀ` (the run's block of the mass matrix, the same on x, y, z).
    pub(super) llt: BandCholesky,
    /// The active points within the mass reach outside the run (body indices, increasing).
    pub(super) bnd: Vec<usize>,
    /// `M_∂R M_RR⁻¹ M_R∂`, `|bnd| × |bnd|` row-major.
    pub(super) schur: Vec<f64>,
    /// `Y = M_RR⁻¹ M_R∂`, `(end − start) × |bnd|` row-major: the back-substitution
    /// `x_R = z_R − Y x_∂` without a second solve.
    pub(super) y: Vec<f64>,
    /// The block of `M_∂R M_RR⁻¹ M_R∂` between the two ends is below [`DECOUPLED`] (a long run):
    /// it is zero in the reduced matrix, and the two sides do not couple.
    pub(super) split: bool,
}

/// What depends only on the pattern: ordering, runs and their factors, the reduced profile.
#[derive(Default)]
pub(super) struct Structure {
    /// Per body: its mass matrix (a copy: constant while the key is unchanged).
    pub(super) mass: Vec<Band>,
    pub(super) reach: Vec<usize>,
    /// Per body: offset of its points in the global point numbering.
    pub(super) offsets: Vec<usize>,
    pub(super) npts: usize,
    /// Per global point: position of its x unknown in the reduced profile (y, z follow), or
    /// `usize::MAX` inside a run.
    pub(super) red_pos: Vec<usize>,
    /// Per row of (*): its position in the reduced profile, `usize::MAX` for a far row.
    pub(super) row_pos: Vec<usize>,
    /// Groups solved by the Schur complement on top of the profile.
    pub(super) far: Vec<usize>,
    pub(super) runs: Vec<Run>,
    pub(super) profile: Profile,
    /// The reduced matrix without the rows (see [`Structure::fill_base`]), already factored in
    /// the profile rows that do not depend on the constraint rows.
    pub(super) base: Vec<f64>,
    /// The profile rows whose factor depends on the constraint rows (increasing): the only
    /// ones refilled and refactored per step ([`super::Profile::dependents`]).
    pub(super) dep: Vec<usize>,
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
pub(super) fn group_span(rows: &Rows, g: usize) -> Option<(usize, usize, usize)> {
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

/// Length of the bodies' part of [`pattern_key`].
pub(super) fn body_key_len(bodies: &[Body]) -> usize {
    1 + bodies.iter().map(|b| if let Body::Curve(c) = b { 3 + c.kinks().len() } else { 1 }).sum::<usize>()
}

/// The pattern: bodies' sizes (and a curve's kinks, which rebuild its mass), then per group its
/// row count and each term's body, first control point and length.
/// Written into `key` (its buffer reused from step to step); `extra` (what the system's matrix
/// depends on besides the bodies) follows the bodies' part.
pub(super) fn pattern_key(bodies: &[Body], extra: &[usize], rows: &Rows, key: &mut Vec<usize>) {
    key.clear();
    key.push(bodies.len());
    for b in bodies {
        key.push(b.len());
        if let Body::Curve(c) = b {
            key.push(c.kinks().len());
            key.extend(c.kinks().iter().map(|k| k.to_bits() as usize));
            key.push(c.mass.get(0, 0).to_bits() as usize);
        }
    }
    key.extend_from_slice(extra);
    for g in &rows.groups {
        key.push(usize::MAX);
        key.push(g.nrows);
        for &t in &g.terms {
            let td = &rows.terms[t];
            key.extend([td.body.index(), td.idx[0], td.len]);
        }
    }
}

impl Structure {
    /// The ordering, the runs and their factors, and the reduced profile for `rows`.
    /// `old` is the previous structure: its mass copies (if `same_bodies`) and the runs that did
    /// not move are reused, so a parameter crossing a span costs `O(n)` bookkeeping plus the
    /// factors of the runs next to it.
    /// `matrix`: each body's block of the system's matrix (`None`: its mass matrix, the explicit
    /// system (*); the implicit step passes its `H`), read only when the bodies changed.
    pub(super) fn analyse(
        bodies: &[Body],
        rows: &Rows,
        old: Structure,
        same_bodies: bool,
        matrix: Option<&dyn Fn(usize) -> Band>,
    ) -> Option<Self> {
        let (mass, reach, mut old_runs) = if same_bodies && old.mass.len() == bodies.len() {
            (old.mass, old.reach, old.runs)
        } else if let Some(m) = matrix {
            let mass: Vec<Band> = (0..bodies.len()).map(m).collect();
            let reach = mass.iter().map(Band::bandwidth).collect();
            (mass, reach, Vec::new())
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
        st.fill_base()?;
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
    /// minus the runs' Schur complements (constant while the key is unchanged), factored in the
    /// rows that no constraint row reaches (`self.dep` lists the others): a cluster's control
    /// points precede its rows, so per step only the rows and what follows them in their
    /// cluster are factored again. `None` on a zero pivot.
    fn fill_base(&mut self) -> Option<()> {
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
        let mut seed = vec![false; pr.n()];
        for &k in &self.row_pos {
            if k != usize::MAX {
                seed[k] = true;
            }
        }
        self.dep = pr.dependents(&seed);
        let mut next = self.dep.iter().peekable();
        for k in 0..pr.n() {
            if next.peek() == Some(&&k) {
                next.next();
            } else if !pr.factor_row(k) {
                return None;
            }
        }
        self.base.clone_from(&self.profile.val);
        Some(())
    }
}
