//! # slidespline
//!
//! Dynamic spline curves under fixed and *sliding* constraints, after Lenoir,
//! Grisoni, Meseure, Rémion and Chaillou, *Smooth constraints for spline
//! variational modeling* (GRAPHITE 2004). A sliding constraint makes the curve
//! pass through a point at a parameter `s(t)` that is itself a dynamic variable.
//!
//! The pieces, in the order a step uses them:
//! [`basis`] (eq. 3) → [`curve`] (eq. 4–6, forces) → [`constraint`] (eq. 7,
//! §6) → [`solver`] (eq. 8–13) → [`world`] (integrator, domain exit).

pub mod band;
pub mod basis;
pub mod body;
pub mod constraint;
pub mod curve;
pub mod error;
pub mod fpu;
pub mod linalg;
pub mod probe;
pub mod solver;
pub mod springs;
pub mod surface;
pub mod world;

pub use basis::{Basis, CurveKind};
pub use constraint::OnExit;
pub use curve::CurveParams;
pub use error::{Error, Result};
pub use solver::{LinearSolver, SolverKind};
pub use springs::SpringParams;
pub use surface::{ClothParams, SurfaceParams};
pub use world::World;
