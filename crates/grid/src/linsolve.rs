//! Linear solvers for the nodal systems `Y x = b`, factorized once and reused every step.
//!
//! - **Dense** (`n <= DENSE_MAX_NODES`, or on request): `Y` is factorized by faer's
//!   partial-pivoting LU and its inverse `Y⁻¹` is stored column-major; a solve is one
//!   mat-vec `x = Y⁻¹ b` (`n²` multiply-adds).
//! - **Sparse**: faer's sparse LU. The symbolic analysis (COLAMD ordering, elimination
//!   structure) depends only on the sparsity pattern, which load changes do not alter, so it is
//!   computed once and shared ([`Arc`]) by every numeric refactorization. A solve works in place
//!   with a preallocated workspace: no allocation.
//!
//! The nodal matrices are symmetric positive definite, but LU with partial pivoting is used
//! (as in faer's dense path) so that the code stays correct if non-symmetric elements (e.g.
//! linearized constant-power loads, controlled sources) are ever stamped.

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::DenseSolveCore;
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, Par};

use crate::error::{Analysis, GridError};

/// Largest system solved through a precomputed dense inverse under [`SolverChoice::Auto`].
///
/// Measured with `cargo bench -p sdmg-grid --bench step -- crossover` (meshed networks, one
/// whole step): the dense mat-vec and the sparse LU solve cost about the same between 32 and
/// 48 buses (≈ 0.4–0.6 µs); below, the dense path wins (10 buses: 89 ns vs 167 ns), above, the
/// sparse one (200 buses: 2.7 µs vs 9.1 µs).
pub const DENSE_MAX_NODES: usize = 32;

/// Which linear solver a system uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverChoice {
    /// Dense inverse for `n <= DENSE_MAX_NODES` nodes, sparse LU above.
    #[default]
    Auto,
    /// Always the precomputed dense inverse (`n²` memory and work per solve).
    Dense,
    /// Always the sparse LU.
    Sparse,
}

/// The sparsity pattern of a structurally symmetric `n × n` nodal matrix, in compressed sparse
/// column form, row indices sorted, every diagonal entry present.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Pattern {
    /// The pattern with the diagonal and `(i, j)`, `(j, i)` for every edge (duplicates merged).
    pub(crate) fn new(n: usize, edges: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for (i, j) in edges {
            cols[j].push(i);
            cols[i].push(j);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(&c);
            col_ptr.push(row_idx.len());
        }
        Self {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Number of rows and columns.
    pub(crate) fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub(crate) fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry `(row, col)` in the value array.
    ///
    /// # Panics
    /// If the entry is not in the pattern: an internal invariant (every stamp is in the pattern
    /// by construction).
    pub(crate) fn position(&self, row: usize, col: usize) -> usize {
        let range = self.col_ptr[col]..self.col_ptr[col + 1];
        let offset = self.row_idx[range.clone()]
            .binary_search(&row)
            .expect("internal invariant: every stamped entry is in the nodal pattern");
        range.start + offset
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }
}

/// A matrix being assembled on a [`Pattern`].
#[derive(Debug, Clone)]
pub(crate) struct Assembly<'p> {
    pub(crate) pattern: &'p Pattern,
    pub(crate) values: Vec<f64>,
}

impl<'p> Assembly<'p> {
    pub(crate) fn new(pattern: &'p Pattern) -> Self {
        Self {
            pattern,
            values: vec![0.0; pattern.nnz()],
        }
    }

    /// `Y[i][j] += value`.
    pub(crate) fn add(&mut self, i: usize, j: usize, value: f64) {
        let p = self.pattern.position(i, j);
        self.values[p] += value;
    }

    /// Stamps a conductance `g` \[S\] between nodes `i` and `j`.
    pub(crate) fn conductance(&mut self, i: usize, j: usize, g: f64) {
        self.add(i, i, g);
        self.add(j, j, g);
        self.add(i, j, -g);
        self.add(j, i, -g);
    }

    fn to_dense(&self) -> Mat<f64> {
        let p = self.pattern;
        let mut m = Mat::<f64>::zeros(p.n, p.n);
        for j in 0..p.n {
            for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                m[(p.row_idx[k], j)] += self.values[k];
            }
        }
        m
    }

    /// `y = Y x`.
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        let p = self.pattern;
        y.fill(0.0);
        for (j, &xj) in x.iter().enumerate() {
            for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                y[p.row_idx[k]] += self.values[k] * xj;
            }
        }
    }
}

/// A factorized nodal matrix, ready for repeated allocation-free solves.
#[derive(Debug)]
pub(crate) enum LinearSolver {
    Dense(DenseInverse),
    Sparse(Box<SparseLu>),
}

/// `Y⁻¹`, column-major.
#[derive(Debug)]
pub(crate) struct DenseInverse {
    n: usize,
    inverse: Vec<f64>,
}

impl DenseInverse {
    /// The single entry of a `1 × 1` inverse, `1/Y₀₀`.
    pub(crate) fn scalar(&self) -> Option<f64> {
        (self.n == 1).then(|| self.inverse[0])
    }

    /// `x = Y⁻¹ b` as a sum of columns `x += Y⁻¹[:, j] b_j`: the lanes are independent and
    /// vectorize (a row-wise dot product is one latency-bound chain of dependent additions:
    /// measured 1.7× slower at n = 16). Offsets instead of `chunks_exact(n)`, which would
    /// cost an integer division per call.
    #[inline]
    fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        let n = self.n;
        let x = &mut x[..n];
        x.fill(0.0);
        let mut offset = 0;
        for &bj in &b[..n] {
            let col = &self.inverse[offset..offset + n];
            offset += n;
            for (xi, aij) in x.iter_mut().zip(col) {
                *xi += aij * bj;
            }
        }
    }
}

pub(crate) struct SparseLu {
    n: usize,
    symbolic: Arc<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    solve_mem: MemBuffer,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("n", &self.n)
            .field("symbolic", &self.symbolic)
            .finish_non_exhaustive()
    }
}

impl LinearSolver {
    /// Factorizes the assembled matrix.
    pub(crate) fn new(
        a: &Assembly<'_>,
        choice: SolverChoice,
        analysis: Analysis,
    ) -> Result<Self, GridError> {
        let n = a.pattern.n();
        let dense = match choice {
            SolverChoice::Auto => n <= DENSE_MAX_NODES,
            SolverChoice::Dense => true,
            SolverChoice::Sparse => false,
        };
        let solver = if dense {
            Self::dense(a, analysis)?
        } else {
            let symbolic = factorize_symbolic_lu(a.pattern.symbolic(), Default::default())
                .map_err(|_| GridError::NumericallySingular { analysis })?;
            Self::sparse(a, Arc::new(symbolic), analysis)?
        };
        let mut solver = solver;
        solver.check(a, analysis)?;
        Ok(solver)
    }

    /// Factorizes new values on the same pattern, reusing the symbolic analysis of `self`.
    /// `self` is left untouched; the caller swaps the result in on success.
    pub(crate) fn refactorized(
        &self,
        a: &Assembly<'_>,
        analysis: Analysis,
    ) -> Result<Self, GridError> {
        let solver = match self {
            LinearSolver::Dense(_) => Self::dense(a, analysis)?,
            LinearSolver::Sparse(s) => Self::sparse(a, Arc::clone(&s.symbolic), analysis)?,
        };
        let mut solver = solver;
        solver.check(a, analysis)?;
        Ok(solver)
    }

    fn dense(a: &Assembly<'_>, analysis: Analysis) -> Result<Self, GridError> {
        let n = a.pattern.n;
        let inv = a.to_dense().partial_piv_lu().inverse();
        let mut inverse = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                inverse.push(inv[(i, j)]);
            }
        }
        if !inverse.iter().all(|x| x.is_finite()) {
            return Err(GridError::NumericallySingular { analysis });
        }
        Ok(LinearSolver::Dense(DenseInverse { n, inverse }))
    }

    fn sparse(
        a: &Assembly<'_>,
        symbolic: Arc<SymbolicLu<usize>>,
        analysis: Analysis,
    ) -> Result<Self, GridError> {
        let p = a.pattern;
        let mut numeric = NumericLu::new();
        let mut factor_mem = MemBuffer::try_new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        )
        .map_err(|_| GridError::NumericallySingular { analysis })?;
        let mat = SparseColMatRef::new(p.symbolic(), &a.values);
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                mat,
                Par::Seq,
                MemStack::new(&mut factor_mem),
                Default::default(),
            )
            .map_err(|_| GridError::NumericallySingular { analysis })?;
        let solve_mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|_| GridError::NumericallySingular { analysis })?;
        Ok(LinearSolver::Sparse(Box::new(SparseLu {
            n: p.n,
            symbolic,
            numeric,
            solve_mem,
        })))
    }

    /// Numerical sanity check of a factorization: solves `Y x = Y·1`; `x` must be finite and
    /// close to the all-ones vector.
    fn check(&mut self, a: &Assembly<'_>, analysis: Analysis) -> Result<(), GridError> {
        let n = a.pattern.n;
        let ones = vec![1.0; n];
        let mut b = vec![0.0; n];
        a.mul(&ones, &mut b);
        let mut x = vec![0.0; n];
        self.solve(&b, &mut x);
        // A well-posed nodal matrix reproduces the all-ones vector to near machine precision;
        // 1e-6 leaves room for condition numbers up to ~1e9.
        if x.iter().all(|xi| xi.is_finite() && (xi - 1.0).abs() < 1e-6) {
            Ok(())
        } else {
            Err(GridError::NumericallySingular { analysis })
        }
    }

    /// Solves `Y x = b`. Allocates nothing.
    #[inline]
    pub(crate) fn solve(&mut self, b: &[f64], x: &mut [f64]) {
        match self {
            LinearSolver::Dense(d) => d.solve(b, x),
            LinearSolver::Sparse(s) => {
                let s = &mut **s;
                x.copy_from_slice(b);
                let lu = LuRef::new_unchecked(&s.symbolic, &s.numeric);
                lu.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(x, s.n, 1),
                    Par::Seq,
                    MemStack::new(&mut s.solve_mem),
                );
            }
        }
    }

    /// `true` for the dense-inverse variant.
    pub(crate) fn is_dense(&self) -> bool {
        matches!(self, LinearSolver::Dense(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn laplacian_plus_diag(n: usize) -> (Pattern, Vec<(usize, usize, f64)>) {
        let edges: Vec<(usize, usize)> =
            (0..n - 1).map(|i| (i, i + 1)).chain([(0, n - 1)]).collect();
        let p = Pattern::new(n, edges.iter().copied());
        let mut stamps = Vec::new();
        for (k, &(i, j)) in edges.iter().enumerate() {
            stamps.push((i, j, 1.0 + k as f64));
        }
        (p, stamps)
    }

    fn assemble<'p>(p: &'p Pattern, stamps: &[(usize, usize, f64)], diag: f64) -> Assembly<'p> {
        let mut a = Assembly::new(p);
        for &(i, j, g) in stamps {
            a.conductance(i, j, g);
        }
        for i in 0..p.n() {
            a.add(i, i, diag * (1.0 + i as f64));
        }
        a
    }

    #[test]
    fn dense_and_sparse_agree_and_solve() {
        for n in [1usize, 2, 5, 40] {
            let (p, stamps) = if n == 1 {
                (Pattern::new(1, []), vec![])
            } else {
                laplacian_plus_diag(n)
            };
            let a = assemble(&p, &stamps, 0.5);
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 2.0).collect();
            let mut xd = vec![0.0; n];
            let mut xs = vec![0.0; n];
            let mut d = LinearSolver::new(&a, SolverChoice::Dense, Analysis::Dc).unwrap();
            let mut s = LinearSolver::new(&a, SolverChoice::Sparse, Analysis::Dc).unwrap();
            assert!(d.is_dense() && !s.is_dense());
            d.solve(&b, &mut xd);
            s.solve(&b, &mut xs);
            let mut r = vec![0.0; n];
            a.mul(&xs, &mut r);
            for i in 0..n {
                assert!(
                    (r[i] - b[i]).abs() < 1e-12 * b[i].abs().max(1.0),
                    "residual {i}"
                );
                assert!((xd[i] - xs[i]).abs() < 1e-12 * xs[i].abs().max(1.0));
            }
            // Refactorization with new values on the same pattern.
            let a2 = assemble(&p, &stamps, 3.0);
            let mut s2 = s.refactorized(&a2, Analysis::Dc).unwrap();
            s2.solve(&b, &mut xs);
            a2.mul(&xs, &mut r);
            for i in 0..n {
                assert!((r[i] - b[i]).abs() < 1e-12 * b[i].abs().max(1.0));
            }
        }
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let (p, stamps) = laplacian_plus_diag(4);
        let a = assemble(&p, &stamps, 0.0); // a pure Laplacian: singular
        for choice in [SolverChoice::Dense, SolverChoice::Sparse] {
            assert!(matches!(
                LinearSolver::new(&a, choice, Analysis::Transient),
                Err(GridError::NumericallySingular { .. })
            ));
        }
    }
}
