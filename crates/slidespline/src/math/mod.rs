//! Linear algebra and floating-point helpers: banded Cholesky ([`band`]), faer's sparse
//! `LDLᵀ` ([`sparse`]), denormal flushing ([`fpu`]).

pub mod band;
pub mod fpu;
pub mod sparse;
