//! The constraint set: constraints and free variables in generational arenas
//! ([`crate::arena`]), which constraint owns which free variable, activity, targets,
//! residuals and the grouping of active constraints by shared free variables.

use super::{tangent_sliding, Built, Constraint, Kind};
use crate::arena::Arena;
use crate::body::{Body, BodySet};
use crate::error::{self, Error, Result};
use crate::term::{BodyId, ConstraintId, FreeVar, FreeVarId, FreeVars, OnExit, Param};

/// The free variable of a constraint with exactly one (a sliding point, a running knot), as
/// a tangent or curvature constraint that shares it needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SharedFree {
    /// The constraint that owns it.
    pub of: ConstraintId,
    /// Its body.
    pub body: BodyId,
    /// The variable.
    pub free: FreeVarId,
    /// Its value now.
    pub value: f64,
}

/// The state of one free variable that [`ConstraintSet::set_free_state`] sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeState {
    /// `σ ∈ [0, 1]`.
    pub value: f64,
    /// `σ̇`.
    pub velocity: f64,
    /// Held at an end under `on_exit = clamp`.
    pub pinned: bool,
    /// Left `[0, 1]` under `on_exit = release` (the constraint is then inactive).
    pub exited: bool,
}

/// Constraints and their free variables.
#[derive(Default, Clone)]
pub struct ConstraintSet {
    constraints: Arena<Constraint>,
    free: FreeVars,
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl ConstraintSet {
    /// Insert a built constraint: its new free variables get ids, its terms point at them.
    pub fn insert(&mut self, built: Built) -> ConstraintId {
        let ids: Vec<FreeVarId> = built.new_free.iter().map(|fv| FreeVarId(self.free.insert(*fv))).collect();
        let terms = built
            .terms
            .iter()
            .map(|t| {
                let mut t = *t;
                for p in t.param.iter_mut() {
                    if let Param::NewFree(k) = *p {
                        *p = Param::Free(ids[k]);
                    }
                }
                t
            })
            .collect();
        ConstraintId(self.constraints.insert(Constraint {
            kind: built.kind,
            terms,
            dirs: built.dirs,
            target: built.target,
            enabled: true,
            owns: ids,
            kink: false,
            slide: Default::default(),
        }))
    }

    /// Number of live constraints.
    pub fn len(&self) -> usize {
        self.constraints.len()
    }
    /// Whether there is no constraint.
    pub fn is_empty(&self) -> bool {
        self.constraints.is_empty()
    }
    /// Slots of the constraint and free-variable stores (live or vacant): what a step walks.
    pub fn slot_counts(&self) -> (usize, usize) {
        (self.constraints.slot_count(), self.free.slot_count())
    }
    /// Number of live free variables.
    pub fn free_count(&self) -> usize {
        self.free.len()
    }

    /// A constraint by id.
    pub fn get(&self, id: ConstraintId) -> Result<&Constraint> {
        self.constraints.get(id.0).ok_or_else(|| unknown(id))
    }
    fn get_mut(&mut self, id: ConstraintId) -> Result<&mut Constraint> {
        self.constraints.get_mut(id.0).ok_or_else(|| unknown(id))
    }
    /// Live constraints with their ids.
    pub fn iter(&self) -> impl Iterator<Item = (ConstraintId, &Constraint)> + '_ {
        self.constraints.iter().map(|(k, c)| (ConstraintId(k), c))
    }
    /// Ids of the live constraints.
    pub fn ids(&self) -> Vec<ConstraintId> {
        self.iter().map(|(id, _)| id).collect()
    }

    /// The free variables.
    pub fn free(&self) -> &FreeVars {
        &self.free
    }
    pub(crate) fn free_mut(&mut self) -> &mut FreeVars {
        &mut self.free
    }
    /// A free variable by id.
    pub fn free_var(&self, id: FreeVarId) -> Result<&FreeVar> {
        self.free.get(id.0).ok_or_else(|| Error::UnknownHandle(format!("no free variable {id}")))
    }
    /// Free variables of constraint `id` (owned or shared), with their values.
    pub fn free_vars_of(&self, id: ConstraintId) -> Result<Vec<FreeVar>> {
        self.get(id)?.free_vars().iter().map(|&f| self.free_var(f).copied()).collect()
    }
    /// The single free variable of constraint `of`, for a constraint that shares it (`arg`
    /// names the argument in errors).
    pub fn shared_free_var(&self, of: ConstraintId, arg: &str) -> Result<SharedFree> {
        let c = self.get(of).map_err(|_| Error::arg(arg, format!("constraint {of} is not in this world")))?;
        match c.owns.as_slice() {
            [id] => {
                let f = self.free_var(*id)?;
                Ok(SharedFree { of, body: f.body, free: *id, value: f.value })
            }
            _ => Err(Error::arg(
                arg,
                format!(
                    "must be a constraint with one free parameter (SlidingPoint or RunningKnot), got a {}",
                    c.kind.name()
                ),
            )),
        }
    }

    /// Remove a constraint and the free variables it owns; their slots are reused. Refused
    /// while another constraint shares one of them.
    pub fn remove(&mut self, id: ConstraintId) -> Result<()> {
        let owns = self.get(id)?.owns.clone();
        for (k, c) in self.iter() {
            if k != id && c.free_vars().iter().any(|f| owns.contains(f)) {
                return Err(Error::arg(
                    "constraint",
                    format!("constraint {k} ({}) uses its free parameter: remove that one first", c.kind.name()),
                ));
            }
        }
        for f in owns {
            self.free.remove(f.0);
        }
        self.constraints.remove(id.0);
        Ok(())
    }

    /// Whether `c` takes part in the solve: enabled, and none of its free variables left `[0, 1]`.
    fn takes_part(&self, c: &Constraint) -> bool {
        c.enabled
            && c.terms.iter().flat_map(|t| t.param).all(|p| match p {
                Param::Free(f) => self.free.get(f.0).is_some_and(|v| !v.exited),
                _ => true,
            })
    }
    /// Whether constraint `id` takes part in the solve.
    pub fn is_active(&self, id: ConstraintId) -> Result<bool> {
        Ok(self.takes_part(self.get(id)?))
    }
    /// Enable or disable a constraint; enabling clears the "exited" state of its free variables.
    pub fn set_active(&mut self, id: ConstraintId, active: bool) -> Result<()> {
        let free = self.get(id)?.free_vars();
        self.get_mut(id)?.enabled = active;
        if active {
            for f in free {
                if let Some(v) = self.free.get_mut(f.0) {
                    v.exited = false;
                    v.pinned = false;
                }
            }
        }
        Ok(())
    }
    /// Let the curve kink at a sliding or fixed point of a curve (issue 15, [`crate::force::kink`]).
    pub fn set_kink(&mut self, id: ConstraintId, on: bool) -> Result<()> {
        let c = self.get_mut(id)?;
        if !matches!(c.kind, Kind::SlidingPoint | Kind::FixedPoint { .. }) {
            return Err(Error::arg(
                "kink",
                format!("only a SlidingPoint or a FixedPoint on a curve can kink, not a {}", c.kind.name()),
            ));
        }
        if c.dirs.len() != 3 {
            return Err(Error::arg("kink", "a point that kinks must hold all three axes (axes = \"xyz\")"));
        }
        c.kink = on;
        Ok(())
    }
    /// The constraints and the free variables, both mutable ([`super::slide`]).
    pub(crate) fn parts_mut(&mut self) -> (&mut Arena<Constraint>, &mut FreeVars) {
        (&mut self.constraints, &mut self.free)
    }
    /// Friction `μ` at the free parameters of a constraint (issue 10, [`super::slide`]).
    pub fn set_friction(&mut self, id: ConstraintId, bodies: &BodySet, mu: f64) -> Result<()> {
        let mu = super::slide::check_friction(mu)?;
        super::slide::check_curve_free(self.get(id)?, &self.free, bodies, "friction")?;
        let c = self.constraints.get_mut(id.0).expect("live");
        c.slide.friction = mu;
        super::slide::reconfigure(c, &mut self.free);
        Ok(())
    }
    /// The drive of the free parameters of a constraint ([`super::slide`]).
    pub fn set_drive(&mut self, id: ConstraintId, bodies: &BodySet, drive: super::slide::Drive) -> Result<()> {
        let arg = match drive {
            super::slide::Drive::Force(_) => "force",
            _ => "speed",
        };
        super::slide::check_curve_free(self.get(id)?, &self.free, bodies, arg)?;
        let c = self.constraints.get_mut(id.0).expect("live");
        c.slide.drive = drive;
        super::slide::reconfigure(c, &mut self.free);
        Ok(())
    }
    /// The rings of the active constraints with `kink` on: curve, parameter, target (O(c)).
    pub(crate) fn kink_wraps(&self, out: &mut Vec<crate::force::kink::Wrap>) {
        out.clear();
        for (_, c) in self.iter() {
            if c.kink && self.takes_part(c) {
                let t = &c.terms[0];
                let (s, _) = crate::term::param_value(t.param[0], &self.free);
                out.push(crate::force::kink::Wrap { body: t.body, s, point: c.target });
            }
        }
    }
    /// Move a constraint's target.
    pub fn set_target(&mut self, id: ConstraintId, target: [f64; 3]) -> Result<()> {
        self.get_mut(id)?.set_target(target)
    }
    /// Set the value of one of a constraint's free variables (`which` = 0 or 1), at rest.
    pub fn set_free_value(&mut self, id: ConstraintId, which: usize, value: f64) -> Result<()> {
        error::unit("s", value)?;
        let f = *self
            .get(id)?
            .free_vars()
            .get(which)
            .ok_or_else(|| Error::arg("s", "this constraint has no free parameter to set"))?;
        let v = self.free.get_mut(f.0).expect("live free variable");
        v.value = value;
        v.velocity = 0.0;
        Ok(())
    }
    /// Set the whole state of one of a constraint's free variables (`which` = 0 or 1): value,
    /// rate and the end-of-domain flags, as a saved world had them (a parameter with friction
    /// starts stuck at rest, slipping when moving). `pinned` (held at an end)
    /// needs `on_exit = clamp` and a value of 0 or 1; `exited` needs `on_exit = release`.
    /// Nothing changes on error.
    pub fn set_free_state(&mut self, id: ConstraintId, which: usize, state: FreeState) -> Result<()> {
        error::unit("s", state.value)?;
        error::finite("s_velocity", state.velocity)?;
        let f = *self
            .get(id)?
            .free_vars()
            .get(which)
            .ok_or_else(|| Error::arg("s", "this constraint has no free parameter to set"))?;
        let v = self.free.get_mut(f.0).expect("live free variable");
        if state.pinned && (v.on_exit != OnExit::Clamp || !(state.value == 0.0 || state.value == 1.0)) {
            return Err(Error::arg("pinned", "only a clamped parameter (on_exit=\"clamp\") at 0 or 1 can be held"));
        }
        if state.exited && v.on_exit != OnExit::Release {
            return Err(Error::arg("exited", "only a released parameter (on_exit=\"release\") can have exited"));
        }
        v.value = state.value;
        v.velocity = state.velocity;
        v.pinned = state.pinned;
        v.exited = state.exited;
        // Friction (issue 10): the parameter's stick/slip state follows its new rate, as
        // setting the friction starts it (at rest: stuck; moving: slipping along `sign σ̇`);
        // a saved friction state is set after this ([`Self::set_slide_state`]).
        let c = self.constraints.get_mut(id.0).expect("live");
        if let Some(k) = c.owns.iter().position(|x| *x == f) {
            if let Some(sl) = c.slide.vars.get_mut(k) {
                sl.stuck = state.velocity == 0.0;
                sl.dir = state.velocity.signum();
            }
        }
        Ok(())
    }
    /// Put back free-variable values from a copy of this set's store; false if the store's
    /// slots changed since (constraints added or removed).
    pub(crate) fn restore_free(&mut self, saved: &FreeVars) -> bool {
        self.free.copy_values_from(saved)
    }
    /// Set the stick/slip state of a constraint's free parameters (a reload): one entry per
    /// state it has (friction or a drive on), finite values.
    pub(crate) fn set_slide_vars(&mut self, id: ConstraintId, vars: &[super::slide::VarSlide]) -> Result<()> {
        let c = self.get(id)?;
        if vars.len() != c.slide.vars.len() {
            return Err(Error::arg(
                "slide_state",
                format!(
                    "this constraint has {} stick/slip states (friction or a drive on), got {}",
                    c.slide.vars.len(),
                    vars.len()
                ),
            ));
        }
        for v in vars {
            error::finite("slide_state.tangential", v.tangential)?;
            error::non_negative("slide_state.normal", v.normal)?;
            if !(v.dir == -1.0 || v.dir == 0.0 || v.dir == 1.0) {
                return Err(Error::arg("slide_state.dir", format!("must be -1, 0 or 1, got {}", v.dir)));
            }
        }
        self.get_mut(id)?.slide.vars.copy_from_slice(vars);
        Ok(())
    }
    /// Put back the stick/slip state and known force of the constraints with friction or a
    /// drive (`World::restore`). A constraint whose friction or drive was switched on or off
    /// since (other number of states) keeps its own.
    pub(crate) fn restore_slides(&mut self, saved: &[(ConstraintId, Vec<super::slide::VarSlide>, [f64; 3])]) {
        for (id, vars, applied) in saved {
            let Ok(c) = self.get_mut(*id) else { continue };
            if c.slide.vars.len() == vars.len() {
                c.slide.vars.clone_from(vars);
                c.slide.applied = *applied;
            }
        }
    }
    /// `g` of a constraint now (per row).
    pub fn residual_rows(&self, bodies: &BodySet, id: ConstraintId) -> Result<Vec<f64>> {
        let c = self.get(id)?;
        let mut v = [0.0; 3];
        for t in &c.terms {
            let p = bodies[t.body].term_value(t, &self.free);
            for x in 0..3 {
                v[x] += t.sign * p[x];
            }
        }
        let d = [v[0] - c.target[0], v[1] - c.target[1], v[2] - c.target[2]];
        Ok(c.dirs.iter().map(|r| dot3(*r, d)).collect())
    }
    /// `|g|` of a constraint now.
    pub fn residual(&self, bodies: &BodySet, id: ConstraintId) -> Result<f64> {
        Ok(self.residual_rows(bodies, id)?.iter().map(|x| x * x).sum::<f64>().sqrt())
    }
    /// Largest `|g|` over the active constraints.
    pub fn max_residual(&self, bodies: &BodySet) -> f64 {
        self.iter()
            .filter(|(_, c)| self.takes_part(c))
            .map(|(id, _)| self.residual(bodies, id).unwrap_or(0.0))
            .fold(0.0, f64::max)
    }

    /// Re-orient the rows of constraints that follow a moving frame (a tangent held along a
    /// surface normal): `D` is taken constant within a step.
    pub(crate) fn update_moving_frames(&mut self, bodies: &BodySet) {
        for (_, c) in self.constraints.iter_mut() {
            if let Kind::TangentSliding { normal_of: Some((sb, uv)), tangent, .. } = &mut c.kind {
                if let Ok(Body::Surface(s)) = bodies.get(*sb) {
                    if let Some(n) = s.normal(uv[0], uv[1]) {
                        if let Ok(rows) = tangent_sliding::perpendiculars(n) {
                            c.dirs = rows.to_vec();
                            *tangent = n;
                        }
                    }
                }
            }
        }
    }

    /// Active constraints grouped by shared free variables (union–find), into `members`
    /// (buffers reused); `owner` is scratch.
    pub(crate) fn group_active(&self, members: &mut Vec<Vec<ConstraintId>>, owner: &mut Vec<usize>) {
        let ids: Vec<ConstraintId> = self.iter().filter(|(_, c)| self.takes_part(c)).map(|(id, _)| id).collect();
        let mut parent: Vec<usize> = (0..ids.len()).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        owner.clear();
        owner.resize(self.free.slot_count(), usize::MAX);
        for (k, &id) in ids.iter().enumerate() {
            for f in self.get(id).expect("live").free_vars() {
                let o = &mut owner[f.slot()];
                if *o == usize::MAX {
                    *o = k;
                } else {
                    let (a, b) = (root(&mut parent, k), root(&mut parent, *o));
                    parent[a] = b;
                }
            }
        }
        let mut slot = vec![usize::MAX; ids.len()];
        members.iter_mut().for_each(Vec::clear);
        let mut count = 0;
        for k in 0..ids.len() {
            let r = root(&mut parent, k);
            if slot[r] == usize::MAX {
                slot[r] = count;
                count += 1;
                if members.len() < count {
                    members.push(Vec::new());
                }
            }
            members[slot[r]].push(ids[k]);
        }
        members.truncate(count);
    }
}

fn unknown(id: ConstraintId) -> Error {
    Error::UnknownHandle(format!("no constraint {id} in this world (removed, or of another world)"))
}
