//! Thin wrapper over faer's sparse `LDLᵀ` factorisation (AMD ordering,
//! symbolic analysis reused while the pattern does not change).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LdltRef, SymbolicCholesky, SymmetricOrdering};
use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// A symmetric sparse matrix given by its upper triangle in compressed columns, with a fixed pattern.
#[derive(Clone, Debug)]
pub struct UpperCsc {
    /// Size.
    pub n: usize,
    /// Column pointers, length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row indices (sorted within each column), length `nnz`.
    pub row_idx: Vec<usize>,
    /// Values, length `nnz`.
    pub val: Vec<f64>,
}

impl UpperCsc {
    /// Build from `(i, j, v)` with `i ≤ j`; duplicates are summed.
    pub fn from_triplets(n: usize, entries: &[(usize, usize, f64)]) -> Self {
        let trip: Vec<Triplet<usize, usize, f64>> =
            entries.iter().map(|&(i, j, v)| Triplet::new(i.min(j), i.max(j), v)).collect();
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).expect("valid triplets");
        let sym = m.symbolic();
        UpperCsc { n, col_ptr: sym.col_ptr().to_vec(), row_idx: sym.row_idx().to_vec(), val: m.val().to_vec() }
    }
    /// Position of entry `(i, j)`, `i ≤ j`, in `val`.
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = (i.min(j), i.max(j));
        let col = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
        col.binary_search(&i).ok().map(|k| self.col_ptr[j] + k)
    }
    fn faer(&self) -> SparseColMat<usize, f64> {
        // SAFETY-free: new_checked validates the pattern.
        let sym = SymbolicSparseColMat::new_checked(self.n, self.n, self.col_ptr.clone(), None, self.row_idx.clone());
        SparseColMat::new(sym, self.val.clone())
    }
}

/// Sparse `LDLᵀ` of a symmetric quasi-definite matrix whose values change every step
/// while its pattern (and so its symbolic analysis) is reused.
pub struct SparseLdlt {
    symbolic: SymbolicCholesky<usize>,
    matrix: SparseColMat<usize, f64>,
    l_values: Vec<f64>,
    mem: MemBuffer,
}

impl SparseLdlt {
    /// Symbolic analysis (AMD ordering) of the pattern of `a`.
    pub fn analyse(a: &UpperCsc) -> Self {
        let matrix = a.faer();
        let symbolic =
            factorize_symbolic_cholesky(matrix.symbolic(), Side::Upper, SymmetricOrdering::Amd, Default::default())
                .expect("symbolic analysis of a valid pattern");
        let l_values = vec![0.0; symbolic.len_val()];
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        SparseLdlt { symbolic, matrix, l_values, mem: MemBuffer::new(req) }
    }

    /// Factor with new values (same pattern as at analysis), then solve `A x = b` in place.
    /// Returns false if the factorisation failed (a zero pivot).
    pub fn factor_solve(&mut self, values: &[f64], b: &mut [f64]) -> bool {
        self.matrix.val_mut().copy_from_slice(values);
        let n = self.symbolic.nrows();
        let ok = self
            .symbolic
            .factorize_numeric_ldlt(
                &mut self.l_values,
                self.matrix.as_ref(),
                Side::Upper,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .is_ok();
        if !ok {
            return false;
        }
        let ldlt = LdltRef::<usize, f64>::new(&self.symbolic, &self.l_values);
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        ldlt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.mem));
        true
    }
}
