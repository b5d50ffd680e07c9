//! Linear algebra and floating-point helpers: banded Cholesky ([`band`]), the implicit step's
//! `3 × 3` block band and its Cholesky ([`block_band`]), faer's dense `LLᵀ` of the Schur
//! blocks ([`dense`]) and sparse `LDLᵀ` ([`sparse`]), denormal flushing ([`fpu`]).

pub mod band;
pub mod block_band;
pub mod dense;
pub mod fpu;
pub mod sparse;
