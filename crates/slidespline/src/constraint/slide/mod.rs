//! Friction and drive at sliding points (issue 10): a [`Slide`] on any constraint whose free
//! parameters are on curves (a sliding point, a running knot, a double sliding point, a link or
//! suture with a sliding thread).
//!
//! **Forces.** The constraint force on the curve is the multiplier `Λ` of the constraint's rows
//! (`Σ_r Λ_r d_r`, the force [`crate::contact::ContactSet::constraint_force`] reports). For a
//! free parameter `σ_j` with column `c_j = ∂g/∂σ_j = D · (±P'(σ_j))` (eq. 9) write
//! `t_j = c_j / |c_j|` (the unit tangent in the rows' frame) and split
//!
//! ```text
//! f_t = Λ · t_j          (along the curve, N)        f_n = |Λ − f_t t_j|   (normal, N)
//! ```
//!
//! A frictionless ring has `f_t = 0` (system 12: `Lsᵀ Λ = 0`; eq. 13: `ε σ̈ = Lsᵀ Λ`). With
//! `friction = μ` the ring may push along the curve, `|f_t| ≤ μ f_n` (Coulomb):
//!
//! * **stick**: the free parameter follows the material point, `σ̇_j = 0` (held: the column
//!   `c_j` is dropped from the rows as for a parameter clamped at an end, so `Λ` gets a
//!   tangential part). After the solve, `|f_t| > μ f_n` breaks it loose; the slip direction is
//!   `sign f_t` (the way `σ` would go if released).
//! * **slip**: the column is back, and the ring applies the Coulomb force along the curve,
//!   `f_t = μ f_n · sign σ̇_j` (first step: the stick direction), as a known part
//!   `Λ_f = f_t t_j` of the multiplier added to the bodies' forces `B += Lᵀ Λ_f`; the solve then
//!   keeps `Lsᵀ Λ = 0` for the rest (`ε σ̈ = Lsᵀ Λ` with `epsilon`), so the total
//!   `Λ + Λ_f` has exactly the tangential part `f_t`. `f_n` is the **previous step's** (the
//!   friction force is explicit in the normal force, as for the obstacles' slipping contacts),
//!   unless the solve gives less than half of it: then the step is solved again with the new
//!   one ([`revise`]: an impulsive normal force is not carried into the next step's friction).
//!   When the solve would turn `σ̇_j` against its slip direction, the ring catches the lace
//!   instead (held at rest, the step solved again: friction never reverses the sliding, so it
//!   only takes energy out); when `σ̇_j` turns to zero or against it at the end of a step, the
//!   same: `σ̇_j = 0`, stick.
//! * **stick test** (session 4): a slipping ring also sticks when its slip **decelerates**
//!   (`|σ̇⁺_j| < |σ̇_j|`) to below [`STICK_SPEED`] (`|σ̇⁺_j| |P'|`). Decelerating means, in the
//!   step's linear model, that the force along the curve that holds the ring at rest — without
//!   the impulse that stops the rest of its slip — is within `μ f_n`: with mobility `w`
//!   (`Δσ̇⁺ = h w Δf_t`), the slip solve has `F_d − μ f_n = (σ̇⁺ − σ̇)/(h w)` for the pull `F_d`
//!   it resists. The ring is then held and the step solved again (one extra solve, in the step
//!   where it sticks only); that step's held `|f_t|` (which contains the impulse) is not tested,
//!   the next steps' are, as for any stuck ring: `|f_t| > μ f_n` breaks it loose again. Without
//!   it a slip whose pull relaxes towards `μ f_n` (a damped approach) is only caught when it
//!   reverses, which it may never do.
//!
//! `σ̇ > 0` means the material passes the ring towards `s = 0` (the ring moves towards
//! `s = 1`), so friction on the material is `+μ f_n t` then: it opposes the material's motion.
//!
//! **Drive.** `speed = v` (m/s): the parameter is held at the prescribed rate
//! `σ̇ = v / |P'(σ)|` (the material passes the ring at `v`, towards `s = 0` for `v > 0`; the
//! explicit rows' `E` carries the `σ̇` terms of eq. 10, the implicit ones' `e` gets
//! `− c_j σ̇_j`); friction has nothing to do then. `force = F` (N): the ring pushes the
//! material with `F t_j` (a known `Λ_f`, as for slip), with friction on top when `μ > 0`.
//!
//! Works the same for both integrators (the implicit step's `Λ` are impulses: `f = Λ / h`) and
//! both resolutions. With `friction = 0` and no drive nothing here runs: the step is the
//! frictionless one bit for bit.
//!
//! Split by concern: this file holds the constants, [`Slide`] and its state, the checks and
//! the set-up; `forces.rs` the known forces of a step (held parameters, force drive, sliding
//! friction); `stick.rs` the stick/slip decisions after a solve.

mod forces;
mod stick;

use super::Constraint;
use crate::body::{Body, BodySet};
use crate::error::{self, Error, Result};
use crate::solver::Group;
use crate::term::FreeVars;

pub(crate) use forces::{any_on, apply_forces, before_step};
pub(crate) use stick::{after_solve, after_step, implicit_rhs, revise};

/// `|f_t| ≤ μ f_n (1 + STICK_REL)` sticks (round-off of the solve).
pub const STICK_REL: f64 = 1e-9;
/// A slipping parameter's friction is solved again with the new `f_n` when that is below the
/// one used by more than this fraction (half: a re-solve on every 0.1 % drop cost 2.1× on the
/// shoelace, whose normal forces fluctuate from step to step; this catches impulsive ones).
pub const NORMAL_DROP_REL: f64 = 0.5;
/// At most this many extra solves of one step ([`revise`]).
pub const MAX_REVISIONS: usize = 8;
/// The stick test's speed (m/s of material through the ring, `|σ̇⁺| |P'(σ)|`): a slipping
/// ring whose slip decelerates below it is caught ([`revise`]). 0.1 mm/s: the creep that
/// `lace-on-shoe`'s top eyelets kept (0.036–0.064 mm/s at t = 2–3 s) is below it, the shoelace
/// bench's dragged eyelets (0.2 m/s hand) are three orders of magnitude above it.
pub const STICK_SPEED: f64 = 1e-4;

/// How the step's solution gives the new rate `σ̇⁺` of a free parameter from its entry `a` of
/// `sol.sigma_acc`.
#[derive(Clone, Copy, Debug)]
pub(crate) enum RateOf {
    /// Explicit: `σ̇ + h σ̈`.
    Explicit(f64),
    /// Implicit, `epsilon`: `σ̇ + a`.
    ImplicitEpsilon,
    /// Implicit, `exact`: `a`.
    ImplicitExact,
}

/// A drive of the free parameters.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Drive {
    /// None.
    #[default]
    None,
    /// The material passes the ring at this speed (m/s), towards `s = 0` when positive.
    Speed(f64),
    /// The ring pushes the material along `+P'` with this force (N).
    Force(f64),
}

/// The stick/slip state of one free parameter.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VarSlide {
    /// Held by friction (`σ̇ = 0`).
    pub stuck: bool,
    /// While slipping: the sign of `σ̇` friction opposes.
    pub dir: f64,
    /// `f_n` of the last step (N).
    pub normal: f64,
    /// `f_t` of the last step (N, along `t_j`).
    pub tangential: f64,
    /// Broke loose in this step's solve (it slips from the next step on).
    pub broke: bool,
    /// Caught by the stick test in this step ([`revise`]; cleared at the end of the step).
    pub caught: bool,
}

/// Friction and drive of one constraint's free parameters.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Slide {
    /// `μ ≥ 0`.
    pub friction: f64,
    /// The drive.
    pub drive: Drive,
    /// One per owned free variable (empty while off).
    pub vars: Vec<VarSlide>,
    /// The known part `Σ_r Λ_f,r d_r` of the constraint force applied in the last step (N).
    pub applied: [f64; 3],
}

impl Slide {
    /// Whether anything here acts.
    pub fn is_on(&self) -> bool {
        self.friction > 0.0 || self.drive != Drive::None
    }
    fn speed(&self) -> Option<f64> {
        match self.drive {
            Drive::Speed(v) => Some(v),
            _ => None,
        }
    }
    fn push(&self) -> f64 {
        match self.drive {
            Drive::Force(f) => f,
            _ => 0.0,
        }
    }
}

/// Refuse friction or a drive (`arg`) on a constraint without free parameters of its own on a
/// curve.
pub(crate) fn check_curve_free(c: &Constraint, free: &FreeVars, bodies: &BodySet, arg: &str) -> Result<()> {
    if c.owns.is_empty() {
        return Err(Error::arg(arg, format!("a {} has no free parameter of its own", c.kind.name())));
    }
    for f in &c.owns {
        let v = free.get(f.0).expect("live free variable");
        if !matches!(bodies.get(v.body), Ok(Body::Curve(_))) {
            return Err(Error::arg(arg, "only free parameters on a curve have friction or a drive (not on a surface)"));
        }
    }
    Ok(())
}

/// `μ`, checked.
pub(crate) fn check_friction(mu: f64) -> Result<f64> {
    error::non_negative("friction", mu)
}

/// A drive, checked: `speed` and `force` finite, not both.
pub fn drive_of(speed: Option<f64>, force: Option<f64>) -> Result<Drive> {
    match (speed, force) {
        (Some(_), Some(_)) => Err(Error::arg("force", "give speed or force, not both")),
        (Some(v), None) => Ok(Drive::Speed(error::finite("speed", v)?)),
        (None, Some(f)) => Ok(Drive::Force(error::finite("force", f)?)),
        (None, None) => Ok(Drive::None),
    }
}

/// Put the per-variable state in line with a new configuration: a parameter at rest starts
/// stuck, a moving one slipping; nothing is held without friction or a speed drive.
pub(crate) fn reconfigure(c: &mut Constraint, free: &mut FreeVars) {
    let on = c.slide.is_on();
    c.slide.vars.resize(if on { c.owns.len() } else { 0 }, VarSlide::default());
    for (k, f) in c.owns.iter().enumerate() {
        let v = free.get_mut(f.0).expect("live free variable");
        v.held = false;
        if let Some(s) = c.slide.vars.get_mut(k) {
            s.stuck = v.velocity == 0.0;
            s.dir = v.velocity.signum();
        }
    }
    if !on {
        c.slide.applied = [0.0; 3];
    }
}

/// The column `c_j` on rows `r0..r0 + n` of a group (from `Ls`, or the kept column of a held
/// or pinned parameter), its norm.
fn column(g: &Group, j: usize, r0: usize, n: usize, out: &mut [f64; 3]) -> f64 {
    let nf = g.free.len();
    let kept = g.pinned.iter().find(|(k, _)| *k == j).map(|(_, col)| col);
    for (r, o) in out.iter_mut().enumerate().take(n) {
        *o = match kept {
            Some(col) => col[r0 + r],
            None => g.ls[(r0 + r) * nf + j],
        };
    }
    out[..n].iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Axes, Basis, ConstraintSpec, CurveParams, OnExit, SpringParams, World};

    /// A 12-point rope under gravity through a ring at s = 0.4, its start fixed (the
    /// shoelace's discrete springs keep its length).
    fn rope() -> (World, crate::term::ConstraintId, crate::term::ConstraintId) {
        let n = 12;
        let mut w = World::new(1e-3, [0.0, 0.0, -9.81]).expect("world");
        let q: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                [x, 0.0, -0.3 * x * x]
            })
            .collect();
        let params = CurveParams { mass: 0.05, stretch: 0.0, bend: 1e-6, damping: 2.0 };
        let springs = Some(SpringParams { stretch: 200.0, bend: 2.0, samples: 2 });
        let c = w.add_curve(Basis::bspline(n, 3).expect("basis"), q, params, springs).expect("curve");
        let fixed = w
            .add_constraint(&ConstraintSpec::FixedPoint { body: c, s: 0.0, target: None, axes: Axes::XYZ })
            .expect("fixed");
        let ring = w
            .add_constraint(&ConstraintSpec::SlidingPoint {
                body: c,
                s: Some(0.4),
                target: None,
                on_exit: OnExit::Release,
            })
            .expect("ring");
        (w, fixed, ring)
    }

    #[test]
    fn drives_are_checked_and_name_their_argument() {
        assert_eq!(drive_of(None, None), Ok(Drive::None));
        assert_eq!(drive_of(Some(0.5), None), Ok(Drive::Speed(0.5)));
        assert_eq!(drive_of(None, Some(-2.0)), Ok(Drive::Force(-2.0)));
        assert!(drive_of(Some(1.0), Some(1.0)).unwrap_err().to_string().starts_with("force:"));
        assert!(drive_of(Some(f64::NAN), None).unwrap_err().to_string().starts_with("speed:"));
        assert!(drive_of(None, Some(f64::INFINITY)).unwrap_err().to_string().starts_with("force:"));
    }

    #[test]
    fn bad_friction_is_refused_and_changes_nothing() {
        let (mut w, fixed, ring) = rope();
        w.set_friction(ring, 0.2).expect("friction");
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            assert!(w.set_friction(ring, bad).unwrap_err().to_string().starts_with("friction:"));
            assert_eq!(w.constraint(ring).expect("ring").slide.friction, 0.2);
        }
        assert!(w.set_friction(fixed, 0.3).unwrap_err().to_string().starts_with("friction:"));
        assert!(w.set_drive(fixed, Drive::Speed(1.0)).unwrap_err().to_string().starts_with("speed:"));
        assert_eq!(w.constraint(fixed).expect("fixed").slide, Slide::default());
    }

    #[test]
    fn friction_set_back_to_zero_is_the_frictionless_step_bit_for_bit() {
        let (mut a, _, _) = rope();
        let (mut b, _, ring) = rope();
        b.set_friction(ring, 0.4).expect("on");
        b.set_friction(ring, 0.0).expect("off");
        a.step(200).expect("a");
        b.step(200).expect("b");
        assert_eq!(a.bodies().as_slice()[0].q(), b.bodies().as_slice()[0].q());
    }

    #[test]
    fn a_stuck_ring_holds_its_parameter_and_a_speed_drive_moves_it_at_its_rate() {
        let (mut w, _, ring) = rope();
        w.set_friction(ring, 1e3).expect("friction");
        w.step(100).expect("step");
        let s = w.constraints().free_vars_of(ring).expect("free")[0].value;
        assert_eq!(s, 0.4, "held by friction");
        w.set_drive(ring, Drive::Speed(0.05)).expect("drive");
        // The rate is set from |P'| at the start of the step, where the curve then was.
        let f0 = w.constraints().free_vars_of(ring).expect("free")[0];
        let d = w.bodies().curve(f0.body).expect("curve").eval(f0.value, 1);
        let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        w.step(1).expect("step");
        let f = w.constraints().free_vars_of(ring).expect("free")[0];
        assert!((f.velocity * norm - 0.05).abs() <= 1e-12 * 0.05, "σ̇ |P'| = speed");
        assert!((f.value - (f0.value + 1e-3 * f.velocity)).abs() <= 1e-15, "σ⁺ = σ + h σ̇");
    }
}
