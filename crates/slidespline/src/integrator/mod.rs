//! Time integration of `q`, `q̇`, `σ`, `σ̇` from the accelerations of the solve, and the
//! domain exit of the free variables (paper §8).
//!
//! [`explicit`] is the semi-implicit (symplectic) Euler step of DESIGN §2. [`implicit`] is the
//! linearly implicit step of DESIGN §5: it solves for `v⁺`, `σ̇⁺` and impulses in one
//! saddle-point system, so it replaces the transform–solve–integrate stages of
//! [`crate::pipeline`] with its own, and keeps [`exit`].

pub mod explicit;
pub mod implicit;

use crate::term::{parse_one_of, FreeVarId, FreeVars, OnExit};

/// The time integrator of a world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Semi-implicit Euler with Baumgarte stabilisation (DESIGN §2, the paper's results).
    Explicit,
    /// One Newton step of backward Euler with the constraints ([`implicit`], DESIGN §5).
    Implicit,
}

impl std::str::FromStr for Integrator {
    type Err = crate::error::Error;
    /// `"explicit"` or `"implicit"`.
    fn from_str(s: &str) -> crate::error::Result<Self> {
        parse_one_of("integrator", s, &["explicit", "implicit"], &[Integrator::Explicit, Integrator::Implicit])
    }
}

impl Integrator {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Explicit => "explicit",
            Integrator::Implicit => "implicit",
        }
    }
}

/// Free variables after the step: commit `σ`, `σ̇`; those that left `[0, 1]` release or
/// clamp their constraints (paper §8, shoelace). A pinned one stays where it is, at rest.
pub fn exit(free: &mut FreeVars, updates: &[(FreeVarId, f64, f64)]) {
    for &(id, x, v) in updates {
        let f = free.get_mut(id.0).expect("live free variable");
        if f.pinned {
            f.velocity = 0.0;
        } else if (0.0..=1.0).contains(&x) {
            f.value = x;
            f.velocity = v;
        } else {
            f.value = x.clamp(0.0, 1.0);
            f.velocity = 0.0;
            match f.on_exit {
                OnExit::Release => f.exited = true,
                OnExit::Clamp => f.pinned = true,
            }
        }
    }
}
