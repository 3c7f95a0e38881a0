//! Preconditioners for finite-element energies: Jacobi and a sparse Cholesky factorisation
//! (faer) of a stiffness-like matrix, shifted until it is positive definite, factored once.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{MatMut, Side};

use crate::error::{OptimError, check};
use crate::objective::Preconditioner;

/// M = diag(m_i), m_i > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagonalPreconditioner {
    inverse: Vec<f64>,
}

impl DiagonalPreconditioner {
    pub fn new(diagonal: &[f64]) -> Result<Self, OptimError> {
        if let Some(&bad) = diagonal.iter().find(|&&v| !(v > 0.0 && v.is_finite())) {
            check("diagonal[i]", bad, false, "finite and > 0")?;
        }
        Ok(Self {
            inverse: diagonal.iter().map(|v| 1.0 / v).collect(),
        })
    }
}

impl Preconditioner for DiagonalPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        for ((zi, ri), mi) in z.iter_mut().zip(r).zip(&self.inverse) {
            *zi = ri * mi;
        }
    }
}

/// M = A + σI = LLᵀ for a symmetric matrix A given by triplets (duplicates summed; only the
/// lower triangle is read). σ = 0 when A is positive definite; otherwise the smallest of
/// 10⁻⁸, 10⁻⁷, ... times max|A_ii| that makes the factorisation succeed (the Hessian "made
/// positive definite").
pub struct SparseCholeskyPreconditioner {
    n: usize,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    shift: f64,
}

impl SparseCholeskyPreconditioner {
    pub fn new(n: usize, triplets: &[(usize, usize, f64)]) -> Result<Self, OptimError> {
        // Every diagonal goes into the pattern so a shift has somewhere to go: explicit zeros
        // where one is missing, and only there, since an extra triplet changes the order in
        // which faer sums duplicates (round-off that can steer a nonconvex descent).
        let mut has_diagonal = vec![false; n];
        let mut lower: Vec<Triplet<usize, usize, f64>> = triplets
            .iter()
            .filter(|(i, j, _)| i >= j)
            .map(|&(i, j, v)| {
                if i == j && i < n {
                    has_diagonal[i] = true;
                }
                Triplet::new(i, j, v)
            })
            .collect();
        lower.extend(
            (0..n)
                .filter(|&i| !has_diagonal[i])
                .map(|i| Triplet::new(i, i, 0.0)),
        );
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &lower)
            .map_err(|e| OptimError::Factorisation(format!("{e:?}")))?;
        drop(lower);
        Self::from_lower(a)
    }

    /// [`Self::new`] from the lower triangle already compressed, with every diagonal entry in
    /// its pattern (entries above the diagonal are not read). The shift is added to the
    /// diagonal in place: no copy of the matrix is made.
    pub fn from_lower(mut a: SparseColMat<usize, f64>) -> Result<Self, OptimError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(OptimError::Factorisation(format!(
                "the matrix is {} × {}, not square",
                n,
                a.ncols()
            )));
        }
        let diagonal: Vec<usize> = {
            let (col_ptr, row_idx) = (a.symbolic().col_ptr(), a.symbolic().row_idx());
            (0..n)
                .map(|j| {
                    (col_ptr[j]..col_ptr[j + 1])
                        .find(|&k| row_idx[k] == j)
                        .ok_or_else(|| {
                            OptimError::Factorisation(format!(
                                "column {j} has no diagonal entry in its pattern"
                            ))
                        })
                })
                .collect::<Result<_, _>>()?
        };
        // Each try sets A_ii + σ from the unshifted A_ii, one rounding as when σ was a triplet
        // of its own; adding the increments instead rounds differently, and on an indefinite
        // two-phase Hessian that is enough to steer the descent to another metastable state.
        let unshifted: Vec<f64> = diagonal.iter().map(|&k| a.val()[k]).collect();
        let diag_max = unshifted.iter().map(|v| v.abs()).fold(0.0f64, f64::max);
        let diag_max = if diag_max > 0.0 { diag_max } else { 1.0 };
        let mut shift = 0.0;
        for attempt in 0..17 {
            if let Ok(llt) = a.sp_cholesky(Side::Lower) {
                return Ok(Self { n, llt, shift });
            }
            shift = diag_max * 10f64.powi(attempt - 8);
            let values = a.val_mut();
            for (&k, &v) in diagonal.iter().zip(&unshifted) {
                values[k] = v + shift;
            }
        }
        Err(OptimError::Factorisation(
            "not positive definite even with a shift of 10⁸ max|A_ii|".into(),
        ))
    }

    /// The σ that was added to the diagonal.
    pub fn shift(&self) -> f64 {
        self.shift
    }
}

impl Preconditioner for SparseCholeskyPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.copy_from_slice(r);
        self.llt
            .solve_in_place(MatMut::from_column_major_slice_mut(z, self.n, 1));
    }
}

// faer's factorisation is plain data behind an Arc.
unsafe impl Sync for SparseCholeskyPreconditioner {}
