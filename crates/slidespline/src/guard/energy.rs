//! The energy accounting of the divergence guard: the work of the constraints' moving targets
//! ([`target_work`]), the stabilisation energy ([`stabilisation_energy`]), the power `v · B(q)`
//! for the shadow energy, and the round-off floor of the check.

use super::ROUND_OFF_SPEED;
use crate::body::{BodySet, Scratch};
use crate::constraint::ConstraintSet;
use crate::solver::rows::{Group, Rows};
use crate::solver::transform::Recover;
use crate::term::ConstraintId;

/// The previous step's target of each constraint slot: `(id, step, target)`.
pub type Targets = Vec<Option<(ConstraintId, u64, [f64; 3])>>;

/// The work done on the bodies and free variables by the constraints' moving targets over the
/// step whose rows and multipliers are `rows`, `lambda`: a constraint
/// `g = D (Σ_t sign_t P_t − A)` held at `g = 0` while its target `A` moves applies the force
/// `R = Σ_r λ_r d_r` (`d_r` the rows of `D`: the force on the bodies is `C_rawᵀ λ`) at points
/// whose signed sum moves with `A`, so its power is `R · Ȧ` and over the step
/// `w = Σ_r λ_r d_r · ΔA` (`ΔA` the target's change since the previous step). A fixed target
/// does no work (ideal, frictionless constraints); links between bodies have no target and
/// only move energy between bodies. `lambda_scale` is 1 for forces (explicit step) and `1/h`
/// for impulses (implicit step). The residual a move opens or closes changes the
/// stabilisation energy ([`stabilisation_energy`], rate `inv_tau2`) by
/// `½ (g_new² − g_old²)/(τ² (L M⁻¹ Lᵀ)_rr)`: that is the target's doing too, and is counted
/// with its work. `prev` keeps the targets for the next step; `step` numbers
/// the steps (a target last seen before the previous step counts as not moved).
pub fn target_work(
    set: &ConstraintSet,
    rows: &Rows,
    lambda: &[f64],
    lambda_scale: f64,
    inv_tau2: f64,
    prev: &mut Targets,
    step: u64,
) -> f64 {
    let mut w = 0.0;
    for g in &rows.groups {
        let lam = &lambda[g.row0..g.row0 + g.nrows];
        let raw_owned;
        let lam_raw: &[f64] = match g.recover {
            Recover::Epsilon { .. } => lam,
            Recover::Exact { .. } => {
                raw_owned = g.raw_lambda(lam);
                &raw_owned
            }
        };
        let mut r = 0;
        let mut moved = false;
        let mut g_old = Vec::new();
        for &id in &g.constraints {
            let Ok(c) = set.get(id) else { continue };
            let slot = id.0.slot();
            if prev.len() <= slot {
                prev.resize(slot + 1, None);
            }
            let dx = match prev[slot] {
                Some((pid, ps, a)) if pid == id && ps + 1 == step => {
                    [c.target[0] - a[0], c.target[1] - a[1], c.target[2] - a[2]]
                }
                _ => [0.0; 3],
            };
            prev[slot] = Some((id, step, c.target));
            for d in &c.dirs {
                let ddx = d[0] * dx[0] + d[1] * dx[1] + d[2] * dx[2];
                if let (Some(l), Some(gr)) = (lam_raw.get(r), g.g_raw.get(r)) {
                    w += lambda_scale * l * ddx;
                    // The residual before the move: g_old = g_new + d·ΔA.
                    g_old.push(gr + ddx);
                    moved |= ddx != 0.0;
                }
                r += 1;
            }
        }
        if moved && g_old.len() == g.g_raw.len() {
            w += inv_tau2 * (group_energy(g, &g.g_raw) - group_energy(g, &g_old));
        }
    }
    w
}

/// `½ xᵀ S⁻¹ x` for the raw-row vector `x` of group `g`, `S` the inverse effective mass of
/// its rows in (*): the bodies' part `L M⁻¹ Lᵀ` (estimated by its diagonal with `diag M`,
/// `Group::s_rows`) plus the free variables' `Σ_j Ls_j Ls_jᵀ / ε_j` (eq. 13: their inertia
/// `ε_j`; `Group::d`, with `δ I`). A residual along `Ls` is closed by a free variable of
/// little inertia and stores little. With the exact solver (`ε → 0`) only the rows `Nᵀ`
/// orthogonal to `Ls` carry inertia (`D = δ I` there): `½ Σ_k (N_kᵀ x)² / (N_kᵀ diag(s) N_k)`.
fn group_energy(g: &Group, x: &[f64]) -> f64 {
    let raw = g.raw.min(x.len()).min(g.s_rows.len());
    match &g.recover {
        Recover::Epsilon { .. } if g.d.len() == raw * raw && raw <= MAX_DENSE_ROWS => {
            // S = diag(s) + D, Cholesky in place (raw is small: the rows of one group).
            let mut a = g.d.clone();
            for r in 0..raw {
                a[r * raw + r] += g.s_rows[r];
            }
            for c in 0..raw {
                for k in 0..c {
                    let l = a[c * raw + k];
                    for r in c..raw {
                        a[r * raw + c] -= a[r * raw + k] * l;
                    }
                }
                let p = a[c * raw + c];
                if p.is_nan() || p <= 0.0 {
                    return 0.0;
                }
                let sp = p.sqrt();
                for r in c..raw {
                    a[r * raw + c] /= sp;
                }
            }
            // ½ |L⁻¹ x|².
            let mut y = x[..raw].to_vec();
            for r in 0..raw {
                for k in 0..r {
                    y[r] -= a[r * raw + k] * y[k];
                }
                y[r] /= a[r * raw + r];
            }
            0.5 * y.iter().map(|v| v * v).sum::<f64>()
        }
        Recover::Epsilon { .. } => {
            (0..raw).filter(|&r| g.s_rows[r] > 0.0).map(|r| 0.5 * x[r] * x[r] / (g.s_rows[r] + g.d[r * raw + r])).sum()
        }
        Recover::Exact { n, .. } => {
            let mut u = 0.0;
            for k in 0..g.nrows {
                let col = &n[k * raw..(k + 1) * raw];
                let nx: f64 = col.iter().zip(x).map(|(a, b)| a * b).sum();
                let ns: f64 = col.iter().zip(&g.s_rows).map(|(a, b)| a * a * b).sum();
                if ns > 0.0 {
                    u += 0.5 * nx * nx / ns;
                }
            }
            u
        }
    }
}

/// Largest group (raw rows) whose stabilisation energy uses the full `S`; beyond it, its
/// diagonal (a group is the rows of constraints sharing free variables: a few in practice).
pub const MAX_DENSE_ROWS: usize = 48;

/// The energy of the constraint stabilisation: Baumgarte's `g̈ + (2/τ) ġ + (1/τ²) g = 0`
/// (eq. 8) is a spring–damper on the rows `g`, of effective mass `S⁻¹` (see
/// [`group_energy`]: bodies and free variables) and stiffness `S⁻¹/τ²`; a residual `g`
/// stores `½ gᵀ S⁻¹ g / τ²`, which the constraint force turns into motion when it closes it
/// (a scene that starts off its constraints gains that energy), and a residual that grows
/// costs it. `inv_tau2` is `1/τ²` (explicit step) or `(β/h)²` (implicit step: it closes the
/// fraction `β` of `g` in one step). Called after the transform (the free variables' `ε_j`).
pub fn stabilisation_energy(rows: &Rows, inv_tau2: f64) -> f64 {
    rows.groups.iter().map(|g| inv_tau2 * group_energy(g, &g.g_raw)).sum()
}

/// `Σ v · B(q)` of every body (for the shadow energy).
pub fn power(bodies: &BodySet, forces: &[Vec<[f64; 3]>]) -> f64 {
    let mut p = 0.0;
    for (b, f) in bodies.as_slice().iter().zip(forces) {
        for (v, fi) in b.qd().iter().zip(f) {
            p += v[0] * fi[0] + v[1] * fi[1] + v[2] * fi[2];
        }
    }
    p
}

/// Round-off floor of the energy check: `½ Σ_b m_b (ROUND_OFF_SPEED · L_b)²`, `m_b = 1ᵀM1`
/// the body's mass and `L_b` the diagonal of its control points' bounding box.
pub fn floor(bodies: &BodySet) -> f64 {
    let mut scratch = Scratch::default();
    let mut total = 0.0;
    for b in bodies.as_slice() {
        let ones = vec![[1.0, 0.0, 0.0]; b.len()];
        let mut m1 = vec![[0.0; 3]; b.len()];
        b.mass_mul3(&ones, &mut m1, &mut scratch);
        let mass: f64 = m1.iter().map(|x| x[0]).sum();
        let l = extent(b.q());
        total += 0.5 * mass * (ROUND_OFF_SPEED * l).powi(2);
    }
    total
}

/// Diagonal of the bounding box of `q`.
pub fn extent(q: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in q {
        for x in 0..3 {
            lo[x] = lo[x].min(p[x]);
            hi[x] = hi[x].max(p[x]);
        }
    }
    (0..3).map(|x| (hi[x] - lo[x]).powi(2)).sum::<f64>().sqrt()
}
