//! Thin wrapper over faer's sparse `LDLᵀ` factorisation (AMD ordering constrained so that
//! every constraint row follows the control points it touches; symbolic analysis reused while
//! the pattern does not change).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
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
    /// Symbolic analysis of the pattern of `a`, whose first `n_primal` unknowns are the
    /// control points' (positive block) and the rest constraint rows (negative block).
    ///
    /// The ordering is AMD's, except that a constraint row is never eliminated before every
    /// control-point unknown it touches: its pivot is then `−(δ + (L M⁻¹ Lᵀ)_rr)`-like, not the
    /// bare `−δ` (`δ = 1e-8 s̄`) that an early elimination leaves, which costs about 1e-8
    /// relative accuracy in the solution (measured on loops held at four points and on the
    /// shoelace; `tests/test_dynamics_reference.py`).
    pub fn analyse(a: &UpperCsc, n_primal: usize) -> Self {
        let matrix = a.faer();
        let (fwd, inv) = constrained_amd(a, n_primal);
        let perm = PermRef::new_checked(&fwd, &inv, a.n);
        let symbolic = factorize_symbolic_cholesky(
            matrix.symbolic(),
            Side::Upper,
            SymmetricOrdering::Custom(perm),
            Default::default(),
        )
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

/// AMD's order of `a`, with each unknown `≥ n_primal` moved right after the last unknown
/// `< n_primal` it is coupled to (if AMD put it earlier). Returns `(forward, inverse)`.
fn constrained_amd(a: &UpperCsc, n_primal: usize) -> (Vec<usize>, Vec<usize>) {
    let n = a.n;
    let mut fwd = vec![0usize; n];
    let mut inv = vec![0usize; n];
    let sym = SymbolicSparseColMat::new_checked(n, n, a.col_ptr.clone(), None, a.row_idx.clone());
    let nnz = a.row_idx.len();
    let mut mem = MemBuffer::new(amd::order_maybe_unsorted_scratch::<usize>(n, nnz));
    let ok = amd::order_maybe_unsorted(&mut fwd, &mut inv, sym.as_ref(), Default::default(), MemStack::new(&mut mem));
    if ok.is_err() {
        fwd.iter_mut().enumerate().for_each(|(k, x)| *x = k);
    }
    // Constraint unknowns coupled to each primal unknown, and how many primal unknowns each waits for.
    let mut waits = vec![0usize; n];
    let mut coupled: Vec<Vec<usize>> = vec![Vec::new(); n_primal];
    for j in n_primal..n {
        for &i in &a.row_idx[a.col_ptr[j]..a.col_ptr[j + 1]] {
            if i < n_primal {
                waits[j] += 1;
                coupled[i].push(j);
            }
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut deferred = vec![false; n];
    for &v in &fwd {
        if v < n_primal {
            order.push(v);
            for &c in &coupled[v] {
                waits[c] -= 1;
                if waits[c] == 0 && deferred[c] {
                    order.push(c);
                }
            }
        } else if waits[v] == 0 {
            order.push(v);
        } else {
            deferred[v] = true;
        }
    }
    debug_assert_eq!(order.len(), n);
    for (k, &v) in order.iter().enumerate() {
        inv[v] = k;
    }
    (order, inv)
}
