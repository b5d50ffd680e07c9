//! Constraints `g(q, σ) = 0`, all of one form (DESIGN §2):
//!
//! ```text
//! g = D · ( Σ_t sign_t · ∂^{k_t} P_{body_t}(param_t) / ∂s^{k_t}  −  target )
//! ```
//!
//! A constraint is a short list of *terms* (a point, tangent or curvature of a
//! body at a fixed parameter, at a free parameter `σ(t)`, or a control point),
//! projected on the rows of `D` (`1 ≤ rows ≤ 3`). Each kind is one file that
//! builds its terms; the solver never needs to know which kind it is.
//!
//! | kind                    | g                          | free     | file |
//! |-------------------------|----------------------------|----------|------|
//! | fixed point (§3.2)      | `P(s0) − A`                | —        | [`fixed_point`] |
//! | fixed control point     | `q_k − A`                  | —        | [`fixed_control_point`] |
//! | sliding point (eq. 7)   | `P(s(t)) − P0`             | s        | [`sliding_point`] |
//! | running knot (§6)       | `P(s(t)) − P(s0)`          | s        | [`running_knot`] |
//! | double sliding (§6)     | `P(s1(t)) − P(s2(t))`      | s1, s2   | [`double_sliding`] |
//! | tangent sliding (§6)    | `P'(s(t)) − T` or `P' ∥ T` | shares s | [`tangent_sliding`] |
//! | curvature sliding (§6)  | `P''(s(t)) − C`            | shares s | [`curvature_sliding`] |
//! | surface fixed point     | `P(u0, v0) − A`            | —        | [`fixed_point`] |
//! | surface sliding (§7)    | `P(u(t), v(t)) − A`        | u, v     | [`sliding_point`] |
//! | link (two bodies)       | `P_a(·) − P_b(·)`          | any side | [`link`] |
//! | suture                  | `P_curve(s(t)) − P_surf(u0, v0)` | s  | [`link`] |

pub mod curvature_sliding;
pub mod double_sliding;
pub mod fixed_control_point;
pub mod fixed_point;
pub mod link;
pub mod running_knot;
pub mod slide;
pub mod sliding_point;
pub mod tangent_sliding;

pub mod set;

use crate::body::BodySet;
use crate::error::{Error, Result};
pub use crate::term::{BodyId, ConstraintId, FreeVar, FreeVarId, OnExit, Param, Term};
pub use set::{ConstraintSet, FreeState, SharedFree};

/// The kind of a constraint, with what the user gave that is not in the terms.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// See [`fixed_point`].
    FixedPoint {
        /// The parameter held.
        s: f64,
    },
    /// See [`fixed_control_point`].
    FixedControlPoint {
        /// The control point held.
        index: usize,
    },
    /// See [`sliding_point`].
    SlidingPoint,
    /// A fixed point of a surface, see [`fixed_point`].
    SurfaceFixedPoint {
        /// The parameters held.
        uv: [f64; 2],
    },
    /// A sliding point on a surface, see [`sliding_point`].
    SurfaceSlidingPoint,
    /// See [`link`].
    Link {
        /// Which sides slide (their parameters are free).
        free: [bool; 2],
    },
    /// See [`running_knot`].
    RunningKnot {
        /// The fixed parameter `s0` the loop closes on.
        anchor: f64,
    },
    /// See [`double_sliding`].
    DoubleSliding,
    /// See [`tangent_sliding`].
    TangentSliding {
        /// The constraint whose free parameter is shared.
        of: ConstraintId,
        /// `P' ∥ T` (two rows) instead of `P' = T`.
        direction_only: bool,
        /// The tangent `T` as given.
        tangent: [f64; 3],
        /// Align with the normal of this surface at these parameters, re-read every step
        /// (a suture: the thread leaves the tissue along its normal, as the tissue moves).
        normal_of: Option<(BodyId, [f64; 2])>,
    },
    /// See [`curvature_sliding`].
    CurvatureSliding {
        /// The constraint whose free parameter is shared.
        of: ConstraintId,
    },
}

impl Kind {
    /// The class name used in Python and in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::FixedPoint { .. } => "FixedPoint",
            Kind::FixedControlPoint { .. } => "FixedControlPoint",
            Kind::SlidingPoint => "SlidingPoint",
            Kind::SurfaceFixedPoint { .. } => "FixedPoint",
            Kind::SurfaceSlidingPoint => "SlidingPoint",
            Kind::Link { .. } => "Link",
            Kind::RunningKnot { .. } => "RunningKnot",
            Kind::DoubleSliding => "DoubleSliding",
            Kind::TangentSliding { .. } => "TangentSliding",
            Kind::CurvatureSliding { .. } => "CurvatureSliding",
        }
    }
}

/// A constraint as a builder returns it, before the world gives ids to its new free variables.
#[derive(Clone, Debug)]
pub struct Built {
    /// Its kind.
    pub kind: Kind,
    /// Its terms.
    pub terms: Vec<Term>,
    /// Rows of `D`, unit vectors.
    pub dirs: Vec<[f64; 3]>,
    /// The target `A`.
    pub target: [f64; 3],
    /// Free variables this constraint creates (and owns).
    pub new_free: Vec<FreeVar>,
}

/// A constraint of the world.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// Its kind.
    pub kind: Kind,
    /// Its terms (`Param::NewFree` resolved to world ids).
    pub terms: Vec<Term>,
    /// Rows of `D`, shape `(rows, 3)`.
    pub dirs: Vec<[f64; 3]>,
    /// The target `A`, world frame.
    pub target: [f64; 3],
    /// Set by the user (`c.active = …`).
    pub enabled: bool,
    /// Free variables this constraint owns.
    pub owns: Vec<FreeVarId>,
    /// The curve may kink here: springs that straddle the point are measured through it
    /// ([`crate::force::kink`]); curve sliding and fixed points only.
    pub kink: bool,
    /// Friction and drive of its free parameters ([`slide`]).
    pub slide: slide::Slide,
}

impl Constraint {
    /// Free variables this constraint's terms read (owned or shared), without repeats.
    pub fn free_vars(&self) -> Vec<FreeVarId> {
        let mut out = Vec::new();
        for t in &self.terms {
            for p in t.param {
                if let Param::Free(id) = p {
                    if !out.contains(&id) {
                        out.push(id);
                    }
                }
            }
        }
        out
    }

    /// Move the target (direct edition, paper fig. 4).
    pub fn set_target(&mut self, target: [f64; 3]) -> Result<()> {
        crate::error::finite3("target", target)?;
        match &mut self.kind {
            Kind::TangentSliding { normal_of: Some(_), .. } => {
                return Err(Error::arg("target", "this tangent follows the surface normal; it has no target"));
            }
            Kind::TangentSliding { direction_only: true, tangent, normal_of: None, .. } => {
                self.dirs = tangent_sliding::perpendiculars(target)?.to_vec();
                *tangent = target;
            }
            Kind::TangentSliding { tangent, .. } => {
                *tangent = target;
                self.target = target;
            }
            Kind::DoubleSliding | Kind::RunningKnot { .. } | Kind::Link { .. } => {
                return Err(Error::arg("target", format!("a {} has no target", self.kind.name())));
            }
            _ => self.target = target,
        }
        Ok(())
    }

    /// The user-facing target, if the kind has one.
    pub fn user_target(&self) -> Option<[f64; 3]> {
        match &self.kind {
            Kind::TangentSliding { tangent, .. } => Some(*tangent),
            Kind::DoubleSliding | Kind::RunningKnot { .. } | Kind::Link { .. } => None,
            _ => Some(self.target),
        }
    }
}

/// A selection of world axes for the rows of `D`, such as `xyz`, `xz` or `y` (the paper's
/// one- and two-coordinate fixed points).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Axes([bool; 3]);

impl Axes {
    /// All three axes.
    pub const XYZ: Axes = Axes([true; 3]);
    /// The unit rows of the selected axes, in x, y, z order.
    pub fn rows(self) -> Vec<[f64; 3]> {
        let mut rows = Vec::new();
        for k in 0..3 {
            if self.0[k] {
                let mut d = [0.0; 3];
                d[k] = 1.0;
                rows.push(d);
            }
        }
        rows
    }
    /// The selection as a string (`"xz"`).
    pub fn name(self) -> String {
        ['x', 'y', 'z'].iter().zip(self.0).filter(|(_, on)| *on).map(|(c, _)| *c).collect()
    }
}

impl std::str::FromStr for Axes {
    type Err = Error;
    /// A non-empty combination of `x`, `y`, `z`, each at most once.
    fn from_str(axes: &str) -> Result<Self> {
        let mut on = [false; 3];
        for (k, name) in ['x', 'y', 'z'].iter().enumerate() {
            let count = axes.chars().filter(|c| c == name).count();
            if count > 1 {
                return Err(Error::arg("axes", format!("repeats {name:?} in {axes:?}")));
            }
            on[k] = count == 1;
        }
        if on == [false; 3] || axes.chars().any(|c| !"xyz".contains(c)) {
            return Err(Error::arg("axes", format!("must be a non-empty combination of x, y, z, got {axes:?}")));
        }
        Ok(Axes(on))
    }
}

/// The identity rows (all three axes).
pub fn xyz() -> Vec<[f64; 3]> {
    vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

/// What a user asks for: one variant per kind, with the kind's own arguments. This is the
/// table of kinds (rapier's `GenericJoint` idea: every kind is data turned into one generic
/// form, [`Built`]); a new kind adds a file, a variant and one line in [`ConstraintSpec::build`].
#[derive(Clone, Debug, PartialEq)]
pub enum ConstraintSpec {
    /// [`fixed_point::build`].
    FixedPoint {
        /// The curve.
        body: BodyId,
        /// The parameter held.
        s: f64,
        /// Where (default: where it is now).
        target: Option<[f64; 3]>,
        /// Which axes.
        axes: Axes,
    },
    /// [`fixed_control_point::build`].
    FixedControlPoint {
        /// The curve.
        body: BodyId,
        /// The control point.
        index: usize,
        /// Where (default: where it is now).
        target: Option<[f64; 3]>,
        /// Which axes.
        axes: Axes,
    },
    /// [`sliding_point::build`].
    SlidingPoint {
        /// The curve.
        body: BodyId,
        /// Start parameter (default: closest to the target).
        s: Option<f64>,
        /// The point the curve passes through (default: `P(s)`).
        target: Option<[f64; 3]>,
        /// Policy at the ends.
        on_exit: OnExit,
    },
    /// [`running_knot::build`].
    RunningKnot {
        /// The curve.
        body: BodyId,
        /// Start of the free parameter.
        s: f64,
        /// The fixed parameter the loop closes on.
        anchor: f64,
        /// Policy at the ends.
        on_exit: OnExit,
    },
    /// [`double_sliding::build`].
    DoubleSliding {
        /// The curve.
        body: BodyId,
        /// Start of the first free parameter.
        s1: f64,
        /// Start of the second.
        s2: f64,
        /// Policy at the ends.
        on_exit: OnExit,
    },
    /// [`tangent_sliding::build`].
    TangentSliding {
        /// The constraint whose free parameter is shared.
        of: ConstraintId,
        /// `T` (default: the tangent now).
        tangent: Option<[f64; 3]>,
        /// `P' ∥ T` instead of `P' = T`.
        direction_only: bool,
    },
    /// [`curvature_sliding::build`].
    CurvatureSliding {
        /// The constraint whose free parameter is shared.
        of: ConstraintId,
        /// `C` (default: `P''` now).
        curvature: Option<[f64; 3]>,
    },
    /// [`fixed_point::build_surface`].
    SurfaceFixedPoint {
        /// The surface.
        body: BodyId,
        /// The parameters held.
        uv: [f64; 2],
        /// Where (default: where it is now).
        target: Option<[f64; 3]>,
        /// Which axes.
        axes: Axes,
    },
    /// [`sliding_point::build_surface`].
    SurfaceSlidingPoint {
        /// The surface.
        body: BodyId,
        /// Start parameters (default: closest to the target).
        uv: Option<[f64; 2]>,
        /// The point the surface passes through (default: `P(u, v)`).
        target: Option<[f64; 3]>,
        /// Policy at the ends.
        on_exit: OnExit,
    },
    /// [`link::build`].
    Link {
        /// First side.
        a: link::Side,
        /// Second side.
        b: link::Side,
        /// Policy at the ends (free sides).
        on_exit: OnExit,
    },
    /// [`tangent_sliding::build_along_normal`].
    TangentAlongNormal {
        /// The constraint whose free parameter is shared.
        of: ConstraintId,
        /// The surface whose normal the tangent follows.
        surface: BodyId,
        /// Where on the surface.
        uv: [f64; 2],
    },
}

impl ConstraintSpec {
    /// Validate the arguments (each error names its argument) and build the terms, reading
    /// the bodies and, for kinds that share a free variable, the constraint set.
    pub fn build(&self, bodies: &BodySet, set: &ConstraintSet) -> Result<Built> {
        use ConstraintSpec as S;
        match *self {
            S::FixedPoint { body, s, target, axes } => fixed_point::build(bodies, body, s, target, axes),
            S::FixedControlPoint { body, index, target, axes } => {
                fixed_control_point::build(bodies, body, index, target, axes)
            }
            S::SlidingPoint { body, s, target, on_exit } => sliding_point::build(bodies, body, s, target, on_exit),
            S::RunningKnot { body, s, anchor, on_exit } => running_knot::build(bodies, body, s, anchor, on_exit),
            S::DoubleSliding { body, s1, s2, on_exit } => double_sliding::build(bodies, body, s1, s2, on_exit),
            S::TangentSliding { of, tangent, direction_only } => {
                tangent_sliding::build(bodies, set.shared_free_var(of, "sliding")?, tangent, direction_only)
            }
            S::CurvatureSliding { of, curvature } => {
                curvature_sliding::build(bodies, set.shared_free_var(of, "sliding")?, curvature)
            }
            S::SurfaceFixedPoint { body, uv, target, axes } => {
                fixed_point::build_surface(bodies, body, uv, target, axes)
            }
            S::SurfaceSlidingPoint { body, uv, target, on_exit } => {
                sliding_point::build_surface(bodies, body, uv, target, on_exit)
            }
            S::Link { a, b, on_exit } => link::build(bodies, a, b, on_exit),
            S::TangentAlongNormal { of, surface, uv } => {
                tangent_sliding::build_along_normal(bodies, set.shared_free_var(of, "suture")?, surface, uv)
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
