//! The leaf vocabulary shared by bodies, forces and constraints: typed ids, where a term is
//! evaluated ([`Param`]), a term ([`Term`]), a free variable ([`FreeVar`]) and its policy at
//! the ends of `[0, 1]` ([`OnExit`]). Nothing here depends on a body or a constraint.

use crate::arena::{typed_id, Arena};
use crate::error::{Error, Result};

/// A body of the world (bodies are never removed: a plain index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BodyId(usize);

impl BodyId {
    /// The body at position `index` of the body set.
    pub fn new(index: usize) -> Self {
        BodyId(index)
    }
    /// Its position in the body set.
    pub fn index(self) -> usize {
        self.0
    }
}

impl std::fmt::Display for BodyId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.0)
    }
}

typed_id!(
    /// A constraint of the world (generational: stale after a removal).
    ConstraintId
);
typed_id!(
    /// A free variable `σ` (generational).
    FreeVarId
);
typed_id!(
    /// A probe (generational).
    ProbeId
);

/// The store of free variables.
pub type FreeVars = Arena<FreeVar>;

/// Where a term is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// A fixed curve parameter `s0 ∈ [0, 1]`.
    Fixed(f64),
    /// A free variable `σ(t)` of the world.
    Free(FreeVarId),
    /// A free variable created by the constraint being built (index into `Built::new_free`).
    NewFree(usize),
    /// A control point (weights `δ_ik`).
    Control(usize),
}

/// One term `sign · ∂^order P_body(param)`: a curve at `s = param[0]`, or a surface at
/// `(u, v) = (param[0], param[1])` with derivative orders `(order[0], order[1])`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Term {
    /// The body.
    pub body: BodyId,
    /// Derivative orders: 0 point, 1 tangent, 2 curvature (per direction for surfaces).
    pub order: [usize; 2],
    /// Where it is evaluated (`param[1]` is unused on curves).
    pub param: [Param; 2],
    /// `+1` or `−1`.
    pub sign: f64,
}

impl Term {
    /// A term on a curve.
    pub fn curve(body: BodyId, order: usize, param: Param, sign: f64) -> Self {
        Term { body, order: [order, 0], param: [param, Param::Fixed(0.0)], sign }
    }
    /// A term on a surface.
    pub fn surface(body: BodyId, order: [usize; 2], param: [Param; 2], sign: f64) -> Self {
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

impl std::str::FromStr for OnExit {
    type Err = Error;
    /// `"release"` or `"clamp"`.
    fn from_str(s: &str) -> Result<Self> {
        parse_one_of("on_exit", s, &["release", "clamp"], &[OnExit::Release, OnExit::Clamp])
    }
}

impl OnExit {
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
    pub body: BodyId,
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
    /// True while friction holds it (stuck: `σ̇ = 0`) or a speed drive prescribes `σ̇`
    /// ([`crate::constraint::slide`]): like a pinned one it has no `Ls` column, but it moves
    /// at its rate `σ̇`.
    pub held: bool,
}

impl FreeVar {
    /// A free variable at rest at `value` on `body`.
    pub fn new(body: BodyId, value: f64, on_exit: OnExit) -> Self {
        FreeVar { body, value, velocity: 0.0, on_exit, exited: false, pinned: false, held: false }
    }
}

/// The value of a parameter now, and the free variable it reads (if any).
pub fn param_value(p: Param, free: &FreeVars) -> (f64, Option<FreeVarId>) {
    match p {
        Param::Fixed(s) => (s, None),
        Param::Free(f) => (free.get(f.0).expect("live free variable").value, Some(f)),
        Param::Control(_) | Param::NewFree(_) => (0.0, None),
    }
}

/// Parse one of `names` (in the order of `values`) for argument `arg`, with the message the
/// bindings have always given: `must be "a", "b" or "c", got "x"`.
pub(crate) fn parse_one_of<T: Copy>(arg: &str, s: &str, names: &[&str], values: &[T]) -> Result<T> {
    if let Some(k) = names.iter().position(|n| *n == s) {
        return Ok(values[k]);
    }
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    let list = match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.join(""),
    };
    Err(Error::arg(arg, format!("must be {list}, got {s:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_exit_parses_its_names_and_names_the_argument_otherwise() {
        assert_eq!("clamp".parse::<OnExit>(), Ok(OnExit::Clamp));
        assert_eq!("release".parse::<OnExit>().map(OnExit::name), Ok("release"));
        let e = "stay".parse::<OnExit>().unwrap_err().to_string();
        assert_eq!(e, "on_exit: must be \"release\" or \"clamp\", got \"stay\"");
    }

    #[test]
    fn one_of_lists_three_names_like_the_bindings() {
        let e = parse_one_of("linear_solver", "lu", &["auto", "schur", "kkt"], &[0, 1, 2]).unwrap_err();
        assert_eq!(e.to_string(), "linear_solver: must be \"auto\", \"schur\" or \"kkt\", got \"lu\"");
    }
}
