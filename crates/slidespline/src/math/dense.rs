//! Dense symmetric positive definite solve (faer's LLᵀ), for the small Schur blocks of the
//! constraint rows (`solver::schur`, `solver::band`, `integrator::implicit::schur`).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::{factor, solve};
use faer::{Conj, MatMut, MatRef, Par};

/// Factor `s` (`n × n`, column-major, overwritten by its Cholesky factor) and solve
/// `s x = rhs` in place (`rhs`, length `n`), with `mem` as reused scratch. Returns `false`
/// (and leaves `rhs` untouched) if `s` is not positive definite.
pub fn spd_solve_in_place(s: &mut [f64], rhs: &mut [f64], n: usize, mem: &mut Option<MemBuffer>) -> bool {
    let req = StackReq::any_of(&[
        factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()),
        solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq),
    ]);
    let mem = mem.get_or_insert_with(|| MemBuffer::new(req));
    if mem.len() < req.size_bytes() {
        *mem = MemBuffer::new(req);
    }
    let ok = factor::cholesky_in_place(
        MatMut::from_column_major_slice_mut(s, n, n),
        Default::default(),
        Par::Seq,
        MemStack::new(mem),
        Default::default(),
    )
    .is_ok();
    if ok {
        solve::solve_in_place_with_conj(
            MatRef::from_column_major_slice(s, n, n),
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(mem),
        );
    }
    ok
}
