//! Contact between curves and kinematic obstacles, with Coulomb friction (issue 10, DESIGN §5).
//!
//! **Gap.** A curve of radius `r` (its material's `radius`; 0 without a material) and an
//! obstacle of signed distance `φ` ([`shapes`]) are apart where
//! `gap(q, s) = φ(P(s)) − r ≥ 0`, with `P(s) = Σ_i b_i(s) q_i`.
//!
//! **Contact points (placement rule).** Each knot span of the curve is cut into
//! `subdivisions` equal pieces (default [`DEFAULT_SUBDIVISIONS`] = 4); each piece `[a, b]`
//! has at most one contact point per obstacle, the closest point of the piece to the obstacle,
//! `s* = argmin_{s ∈ [a, b]} φ(P(s))` (Newton on `∂gap/∂s = ∇φ·P'(s) = 0` from the last
//! step's `s*`, or from the best of three samples, with backtracking; clamped to the piece).
//! `s*` is the deepest point of its piece, so `gap(s*) ≥ 0` keeps the whole piece out of the
//! obstacle. One piece per span would do for that, but where the gap is nearly flat along
//! the curve (a rope lying on a table) the deepest point of a whole span jumps from end to end
//! as the rope sags between supports (measured: the normal forces of a resting rope then
//! fluctuated by ±30 % from step to step); four pieces per span follow the sag. Two pieces
//! whose closest points meet at their common end give one contact.
//! It is a candidate when `gap(s*) < r + 2 h max_i |q̇_i|` (the span's control points: the
//! curve cannot travel further in one step, so nothing tunnels), after a broad phase on the
//! span's control points (`φ` is 1-Lipschitz: the span is far when `φ(c) − R_c − r` exceeds
//! the margin, `c`, `R_c` the centre and radius of a ball around its control points). `s*`
//! moves continuously with the curve where the minimum is unique: a unilateral sliding
//! constraint whose parameter is re-found every step instead of being integrated — at an
//! interior closest point `∂gap/∂s = 0`, so the row has no `Ls` column and the parameter is
//! held fixed during the step (at a piece end `∂gap/∂s ≠ 0`; there the point is an ordinary
//! material point). A rope along a plane or around a drum thus gets up to `subdivisions`
//! points per span in contact. They outnumber the span's own degrees of freedom (a cubic span
//! has about one control point of its own), so the contact rows get a small compliance
//! (`1e-4 (L M⁻¹ Lᵀ)_rr` on their diagonal instead of the constraints' `1e-8`): without it
//! the active set cycled through splits of `λ` into opposite values of 10⁵ N on a drum.
//!
//! **Rows.** Each active contact is a group of its own with one term (the curve point at
//! `s*`, weights `b_i(s*)`) and the normal row `n = ∇φ(P(s*))`, velocity level for both
//! integrators, with the next gap `gap + h n·v⁺` asked to be `≥ (1 − β) min(gap, 0)`
//! (`β = min(0.2, h/τ)` explicit, `min(0.2, drift)` implicit; a positive gap may close in one step:
//! speculative contact, so the approach is not braked before touching):
//!
//! ```text
//! explicit:  n·A  ≥ −(n·Ṗ + b(gap)/h)/h        implicit:  n·v⁺ ≥ −b(gap)/h
//! b(gap) = gap if gap > 0, β·gap otherwise;    λ_n ≥ 0, complementary (restitution 0).
//! ```
//!
//! **Friction (model).** Coulomb's isotropic cone `|f_t| ≤ μ f_n` at the contact point
//! (`μ` the obstacle's `friction`; the obstacle is at rest). *Stick*: two tangential rows
//! `t_k·v⁺ = 0` (explicit: `t_k·A = −t_k·Ṗ/h`) with `f_t = λ_1 t_1 + λ_2 t_2`; when
//! `|f_t| > μ f_n` the contact *slips*: the rows are dropped and the force `μ f_n d` is applied
//! at the point, `d` opposite to the tangential velocity after the step (first: along the
//! stick force); when that velocity turns to point along `d` the contact sticks again.
//!
//! **Solve (active set).** The contact groups join the step's rows after the constraints'
//! and the whole system is solved with the step's own factorisation (explicit: the Schur or
//! sparse KKT path; implicit: its saddle-point solve), so a contact sees the exact response
//! of the constrained curve. Then: an inactive candidate whose next gap would be below its
//! target is activated; an active one with `λ_n < 0` is released; stick/slip switch as above;
//! a slipping contact's `f_n` is updated. Repeat until nothing changes (at most
//! [`MAX_ITERATIONS`] solves). Every candidate starts from its mode of the last step
//! (warm start, matched by curve, obstacle and piece), so a resting or steadily sliding rope
//! takes one solve per step.
//!
//! Not in this slice: surfaces, curve–curve contact, moving obstacles' velocity (a pose
//! change is a jump of the gap, corrected at the rate `β`). Friction and drive at sliding
//! points: `constraint::slide`.

mod detect;
pub mod shapes;
mod solve;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use crate::arena::{typed_id, Arena};
use crate::body::TermData;
use crate::error::{self, Error, Result};
use crate::term::{BodyId, ConstraintId};
pub use shapes::Shape;

typed_id!(
    /// An obstacle of the world (generational).
    ObstacleId
);

/// Pieces per knot span that get a contact point each (module docs).
pub const DEFAULT_SUBDIVISIONS: usize = 4;
/// Most pieces per span.
pub const MAX_SUBDIVISIONS: usize = 64;
/// Most solves of one step's active-set iteration.
pub const MAX_ITERATIONS: usize = 16;

/// A kinematic obstacle: a shape and its Coulomb friction coefficient.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Its shape, world frame.
    pub shape: Shape,
    /// `μ ≥ 0`.
    pub friction: f64,
}

impl Obstacle {
    /// An obstacle; `friction` must be finite and `≥ 0`.
    pub fn new(shape: Shape, friction: f64) -> Result<Self> {
        Ok(Obstacle { shape, friction: error::non_negative("friction", friction)? })
    }
}

/// State of one contact point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A candidate, not pushing.
    Off,
    /// Pushing, no friction (`μ = 0`).
    Normal,
    /// Pushing, sticking (tangential rows).
    Stick,
    /// Pushing, slipping (friction force `μ f_n` applied).
    Slip,
}

impl Mode {
    /// `"off"`, `"normal"`, `"stick"` or `"slip"`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Off => "off",
            Mode::Normal => "normal",
            Mode::Stick => "stick",
            Mode::Slip => "slip",
        }
    }
}

/// A contact point of one step.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The obstacle.
    pub obstacle: ObstacleId,
    /// The curve.
    pub body: BodyId,
    /// The piece along the curve (span · subdivisions + k).
    pub piece: usize,
    /// The closest point's parameter.
    pub s: f64,
    /// `P(s)` at the start of the step.
    pub point: [f64; 3],
    /// Outward normal of the obstacle there.
    pub normal: [f64; 3],
    /// `φ(P(s)) − r` at the start of the step (m).
    pub gap: f64,
    /// Its mode after the step's solve.
    pub mode: Mode,
    /// Normal force on the curve (N).
    pub normal_force: f64,
    /// Friction force on the curve (N).
    pub friction_force: [f64; 3],
    pub(crate) tangents: [[f64; 3]; 2],
    pub(crate) slip_dir: [f64; 3],
    /// `f_n` the slip force is computed with.
    pub(crate) slip_normal: f64,
    pub(crate) data: TermData,
    pub(crate) vel: [f64; 3],
    pub(crate) friction: f64,
    pub(crate) group: usize,
    /// Stick/slip switches in this step's iteration (anti-cycling: see `solve.rs`).
    pub(crate) flips: u8,
    /// Released in this step's iteration (then not activated again in it).
    pub(crate) released: bool,
    /// Tangential velocity after the step of a slipping contact.
    pub(crate) slip_velocity: [f64; 3],
    /// The curve's radius.
    pub(crate) radius: f64,
}

/// What a contact remembers from the last step (warm start).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Memory {
    s: f64,
    mode: Mode,
    slip_dir: [f64; 3],
    slip_normal: f64,
}

/// One contact's warm start: what the next step's active set starts from (module docs,
/// "Solve"), for saving a world and restoring it so that a continued run equals an
/// uninterrupted one ([`ContactSet::warm_start`], [`ContactSet::set_warm_start`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmStart {
    /// The curve.
    pub body: BodyId,
    /// The obstacle.
    pub obstacle: ObstacleId,
    /// The piece along the curve (span · subdivisions + k).
    pub piece: usize,
    /// The closest point's parameter (the start of the next search).
    pub s: f64,
    /// Its mode.
    pub mode: Mode,
    /// Direction of the friction force of a slipping contact.
    pub slip_dir: [f64; 3],
    /// The normal force its slip force starts from (N).
    pub slip_normal: f64,
}

impl Mode {
    /// From its [`Mode::name`].
    pub fn from_name(name: &str) -> Result<Self> {
        crate::term::parse_one_of(
            "mode",
            name,
            &["off", "normal", "stick", "slip"],
            &[Mode::Off, Mode::Normal, Mode::Stick, Mode::Slip],
        )
    }
}

/// The obstacles and the contacts of the last step.
pub struct ContactSet {
    obstacles: Arena<Obstacle>,
    /// Candidates of the step; after it, what the readout shows.
    contacts: Vec<Contact>,
    memory: HashMap<(usize, u64, usize), Memory>,
    memory_next: HashMap<(usize, u64, usize), Memory>,
    subdivisions: usize,
    /// `.force` of every active constraint after the last step (N).
    constraint_forces: Vec<(ConstraintId, [f64; 3])>,
    /// Solves of the last step's active set.
    iterations: usize,
    base_forces: Vec<Vec<[f64; 3]>>,
    /// A warm start set by [`ContactSet::set_warm_start`], read by the next step instead of
    /// the last step's contacts.
    restored: Option<HashMap<(usize, u64, usize), Memory>>,
}

impl Default for ContactSet {
    fn default() -> Self {
        ContactSet {
            obstacles: Arena::default(),
            contacts: Vec::new(),
            memory: HashMap::new(),
            memory_next: HashMap::new(),
            subdivisions: DEFAULT_SUBDIVISIONS,
            constraint_forces: Vec::new(),
            iterations: 0,
            base_forces: Vec::new(),
            restored: None,
        }
    }
}

fn unknown(id: ObstacleId) -> Error {
    Error::UnknownHandle(format!("no obstacle {id} in this world (removed, or of another world)"))
}

impl ContactSet {
    /// Add an obstacle.
    pub fn add(&mut self, obstacle: Obstacle) -> ObstacleId {
        ObstacleId(self.obstacles.insert(obstacle))
    }
    /// Remove an obstacle (its contacts go with it).
    pub fn remove(&mut self, id: ObstacleId) -> Result<()> {
        self.obstacles.remove(id.0).ok_or_else(|| unknown(id))?;
        self.contacts.retain(|c| c.obstacle != id);
        Ok(())
    }
    /// An obstacle.
    pub fn get(&self, id: ObstacleId) -> Result<&Obstacle> {
        self.obstacles.get(id.0).ok_or_else(|| unknown(id))
    }
    /// Move or reshape an obstacle (kinematic: its contacts keep their warm start).
    pub fn set_shape(&mut self, id: ObstacleId, shape: Shape) -> Result<()> {
        self.obstacles.get_mut(id.0).ok_or_else(|| unknown(id))?.shape = shape;
        Ok(())
    }
    /// Set an obstacle's friction coefficient.
    pub fn set_friction(&mut self, id: ObstacleId, mu: f64) -> Result<()> {
        let mu = error::non_negative("friction", mu)?;
        self.obstacles.get_mut(id.0).ok_or_else(|| unknown(id))?.friction = mu;
        Ok(())
    }
    /// Ids of the obstacles.
    pub fn ids(&self) -> Vec<ObstacleId> {
        self.obstacles.iter().map(|(k, _)| ObstacleId(k)).collect()
    }
    /// Whether there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }
    /// The live contacts (pushing) of the last step, of one obstacle or of all.
    pub fn contacts(&self, of: Option<ObstacleId>) -> Vec<&Contact> {
        self.contacts.iter().filter(|c| c.mode != Mode::Off && of.is_none_or(|o| c.obstacle == o)).collect()
    }
    /// Every candidate of the last step (live or `Off`), of one obstacle or of all.
    pub fn candidates(&self, of: Option<ObstacleId>) -> Vec<&Contact> {
        self.contacts.iter().filter(|c| of.is_none_or(|o| c.obstacle == o)).collect()
    }
    /// Pieces per span.
    pub fn subdivisions(&self) -> usize {
        self.subdivisions
    }
    /// Set the pieces per span (1 ..= [`MAX_SUBDIVISIONS`]).
    pub fn set_subdivisions(&mut self, m: usize) -> Result<()> {
        if m == 0 || m > MAX_SUBDIVISIONS {
            return Err(Error::arg("contact_subdivisions", format!("must be in 1..={MAX_SUBDIVISIONS}, got {m}")));
        }
        self.subdivisions = m;
        self.memory.clear();
        Ok(())
    }
    /// Solves of the last step's active-set iteration (1 when the warm start was right).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// What the next step starts from, one entry per candidate (live or `Off`) of the last
    /// step (or the warm start set since).
    pub fn warm_start(&self) -> Vec<WarmStart> {
        let entry = |(b, o, piece): (usize, u64, usize), m: &Memory| WarmStart {
            body: BodyId::new(b),
            obstacle: ObstacleId::from_raw(o),
            piece,
            s: m.s,
            mode: m.mode,
            slip_dir: m.slip_dir,
            slip_normal: m.slip_normal,
        };
        if let Some(r) = &self.restored {
            let mut out: Vec<WarmStart> = r.iter().map(|(k, m)| entry(*k, m)).collect();
            out.sort_by_key(|w| (w.body.index(), w.obstacle.to_raw(), w.piece));
            return out;
        }
        self.contacts.iter().map(|c| entry((c.body.index(), c.obstacle.to_raw(), c.piece), &c.memory())).collect()
    }
    /// Set what the next step starts from (replacing the last step's contacts as its warm
    /// start). Every obstacle must exist; `s`, `slip_dir`, `slip_normal` must be finite.
    pub fn set_warm_start(&mut self, items: &[WarmStart]) -> Result<()> {
        let mut map = HashMap::new();
        for w in items {
            self.get(w.obstacle)?;
            let finite = w.s.is_finite() && w.slip_normal.is_finite() && w.slip_dir.iter().all(|x| x.is_finite());
            if !finite {
                return Err(Error::arg("warm_start", "s, slip_dir and slip_normal must be finite"));
            }
            let m = Memory { s: w.s, mode: w.mode, slip_dir: w.slip_dir, slip_normal: w.slip_normal };
            map.insert((w.body.index(), w.obstacle.to_raw(), w.piece), m);
        }
        self.restored = Some(map);
        Ok(())
    }
    /// The force a constraint applied to its (first) body in the last step, N; zero when it
    /// was inactive or is new.
    pub fn constraint_force(&self, id: ConstraintId) -> [f64; 3] {
        self.constraint_forces.iter().find(|(c, _)| *c == id).map_or([0.0; 3], |(_, f)| *f)
    }
    /// Every constraint's force of the last step (part of the world's state: the next
    /// implicit step's geometric stiffness reads it, `integrator/implicit/geometric.rs`).
    pub fn constraint_forces(&self) -> &[(ConstraintId, [f64; 3])] {
        &self.constraint_forces
    }
    /// Put back the last step's forces of a snapshot (`World::restore`).
    pub(crate) fn set_constraint_forces(&mut self, forces: &[(ConstraintId, [f64; 3])]) {
        self.constraint_forces.clear();
        self.constraint_forces.extend_from_slice(forces);
    }
    /// Set one constraint's force of the last step (a scene file's reload).
    pub(crate) fn set_constraint_force(&mut self, id: ConstraintId, f: [f64; 3]) {
        match self.constraint_forces.iter_mut().find(|(c, _)| *c == id) {
            Some((_, g)) => *g = f,
            None => self.constraint_forces.push((id, f)),
        }
    }
}
