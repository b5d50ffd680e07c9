//! # slidespline
//!
//! Dynamic spline curves under fixed and *sliding* constraints, after Lenoir,
//! Grisoni, Meseure, Rémion and Chaillou, *Smooth constraints for spline
//! variational modeling* (GRAPHITE 2004). A sliding constraint makes the curve
//! pass through a point at a parameter `s(t)` that is itself a dynamic variable.
//!
//! The pieces, from the leaves up: [`term`] (ids, terms, free variables) → [`basis`]
//! (eq. 3) → [`body`] (eq. 4–6) and [`force`] → [`constraint`] (eq. 7, §6) → [`solver`]
//! (eq. 8–13) → [`integrator`] → [`pipeline`] (the step's stages) → [`world`] (the facade).
//! `docs/architecture.md` is the map.

pub mod arena;
pub mod basis;
pub mod batch;
pub mod body;
pub mod constraint;
pub mod contact;
pub mod error;
pub mod force;
pub mod guard;
pub mod integrator;
pub mod math;
pub mod pipeline;
pub mod settings;
pub mod solver;
pub mod term;
pub mod world;

pub use basis::{Basis, CurveKind};
pub use body::{ClothParams, CurveParams, MassSpec, SurfaceParams};
pub use constraint::{Axes, ConstraintSpec, FreeState};
pub use error::{Error, Result};
pub use force::material::surface::SurfaceMaterialParams;
pub use force::material::MaterialParams;
pub use force::springs::SpringParams;
pub use integrator::Integrator;
pub use settings::Settings;
pub use solver::{LinearSolver, SolverKind};
pub use term::{BodyId, ConstraintId, FreeVarId, OnExit, ProbeId};
pub use world::World;
