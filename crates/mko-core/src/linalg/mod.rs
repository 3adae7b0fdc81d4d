//! Linear algebra the solvers share (crate-internal): small dense Cholesky on row-major
//! slices, and the Cholesky factorisation on a model's tree sparsity pattern.

pub(crate) mod dense;
pub(crate) mod sparse_chol;

pub(crate) use dense::{cholesky_in_place, cholesky_solve, dot};
pub(crate) use sparse_chol::{Reach, SparseCholesky};

#[cfg(test)]
mod tests;
