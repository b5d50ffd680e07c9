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
pub mod sliding_point;
pub mod tangent_sliding;

use crate::error::{Error, Result};

/// Where a term is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// A fixed curve parameter `s0 ∈ [0, 1]`.
    Fixed(f64),
    /// A free variable `σ(t)` of the world (its id).
    Free(usize),
    /// A free variable created by the constraint being built (index into `Built::new_free`).
    NewFree(usize),
    /// A control point (weights `δ_ik`).
    Control(usize),
}

/// One term `sign · ∂^order P_body(param)`: a curve at `s = param[0]`, or a surface at
/// `(u, v) = (param[0], param[1])` with derivative orders `(order[0], order[1])`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Term {
    /// Body id.
    pub body: usize,
    /// Derivative orders: 0 point, 1 tangent, 2 curvature (per direction for surfaces).
    pub order: [usize; 2],
    /// Where it is evaluated (`param[1]` is unused on curves).
    pub param: [Param; 2],
    /// `+1` or `−1`.
    pub sign: f64,
}

impl Term {
    /// A term on a curve.
    pub fn curve(body: usize, order: usize, param: Param, sign: f64) -> Self {
        Term { body, order: [order, 0], param: [param, Param::Fixed(0.0)], sign }
    }
    /// A term on a surface.
    pub fn surface(body: usize, order: [usize; 2], param: [Param; 2], sign: f64) -> Self {
        Term { body, order, param, sign }
    }
}

/// What happens when a free parameter reaches an end of `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnExit {
    /// The constraint deactivates (the lace's end has passed through the eyelet).
    Release,
    /// The parameter stays at the end and the constraint stays active.
    Clamp,
}

impl OnExit {
    /// Parse `"release"` or `"clamp"`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "release" => Ok(OnExit::Release),
            "clamp" => Ok(OnExit::Clamp),
            _ => Err(Error::arg("on_exit", format!("must be \"release\" or \"clamp\", got {s:?}"))),
        }
    }
    /// The name of the policy.
    pub fn name(self) -> &'static str {
        match self {
            OnExit::Release => "release",
            OnExit::Clamp => "clamp",
        }
    }
}

/// A free variable `σ(t)`: a curve parameter that moves with the dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeVar {
    /// The body whose parameter it is.
    pub body: usize,
    /// `σ`.
    pub value: f64,
    /// `σ̇`.
    pub velocity: f64,
    /// Policy at the ends of `[0, 1]`.
    pub on_exit: OnExit,
    /// True once it left `[0, 1]` under [`OnExit::Release`].
    pub exited: bool,
    /// True while it is held at an end under [`OnExit::Clamp`]: it then acts as a fixed
    /// parameter, until the constraint force on it points back into `[0, 1]`.
    pub pinned: bool,
}

impl FreeVar {
    /// A free variable at rest at `value` on `body`.
    pub fn new(body: usize, value: f64, on_exit: OnExit) -> Self {
        FreeVar { body, value, velocity: 0.0, on_exit, exited: false, pinned: false }
    }
}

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
        of: usize,
        /// `P' ∥ T` (two rows) instead of `P' = T`.
        direction_only: bool,
        /// The tangent `T` as given.
        tangent: [f64; 3],
        /// Align with the normal of this surface at these parameters, re-read every step
        /// (a suture: the thread leaves the tissue along its normal, as the tissue moves).
        normal_of: Option<(usize, [f64; 2])>,
    },
    /// See [`curvature_sliding`].
    CurvatureSliding {
        /// The constraint whose free parameter is shared.
        of: usize,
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
    pub owns: Vec<usize>,
}

impl Constraint {
    /// Free variables this constraint's terms read (owned or shared), without repeats.
    pub fn free_vars(&self) -> Vec<usize> {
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

/// Parse an axes selection such as `"xyz"`, `"xz"` or `"y"` into unit rows.
pub fn axes_rows(axes: &str) -> Result<Vec<[f64; 3]>> {
    let mut rows = Vec::new();
    for (k, name) in ['x', 'y', 'z'].iter().enumerate() {
        let count = axes.chars().filter(|c| c == name).count();
        if count > 1 {
            return Err(Error::arg("axes", format!("repeats {name:?} in {axes:?}")));
        }
        if count == 1 {
            let mut d = [0.0; 3];
            d[k] = 1.0;
            rows.push(d);
        }
    }
    if rows.is_empty() || axes.chars().any(|c| !"xyz".contains(c)) {
        return Err(Error::arg("axes", format!("must be a non-empty combination of x, y, z, got {axes:?}")));
    }
    Ok(rows)
}

/// The identity rows (all three axes).
pub fn xyz() -> Vec<[f64; 3]> {
    vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}
