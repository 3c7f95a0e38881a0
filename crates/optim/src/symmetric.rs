//! A symmetric sparse matrix given by its lower triangle, stored with both triangles so that a
//! product is a gather per row: rows run in parallel and each row's sum is in a fixed order,
//! so the product has the same bits on any thread count.

use faer::sparse::SparseColMat;

use crate::objective::LinearOperator;
use crate::parallelism::Parallelism;
use crate::precond::csr::Csr;

/// A = L + Lᵀ − diag(L) from the lower triangle L, in compressed rows.
pub struct SymmetricMatrix {
    a: Csr,
    parallelism: Parallelism,
}

impl SymmetricMatrix {
    /// From a square matrix's lower triangle in compressed columns (entries above the
    /// diagonal are not read). Within each row the columns come in ascending order.
    ///
    /// # Panics
    /// If the matrix is not square or has 2³² rows or more.
    pub fn from_lower(lower: &SparseColMat<usize, f64>) -> Self {
        let n = lower.nrows();
        assert_eq!(lower.ncols(), n, "a symmetric matrix is square");
        assert!(
            n < u32::MAX as usize,
            "too many rows for 32-bit column indices"
        );
        Self {
            a: Csr::from_lower(lower),
            parallelism: Parallelism::default(),
        }
    }

    /// The same matrix with its products run as `parallelism` says (the bits do not depend
    /// on it).
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    pub fn nrows(&self) -> usize {
        self.a.nrows()
    }

    /// Stored entries (both triangles).
    pub fn entries(&self) -> usize {
        self.a.val.len()
    }

    /// out = A v.
    pub fn apply_to(&self, v: &[f64], out: &mut [f64]) {
        self.a.apply(v, out, self.parallelism);
    }
}

impl LinearOperator for SymmetricMatrix {
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        self.apply_to(v, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn products_match_the_dense_symmetric_matrix_on_any_thread_count() {
        let n = 9000;
        // A banded lower triangle with irregular values; entries above the diagonal are
        // given too and must be ignored.
        let mut t = Vec::new();
        for j in 0..n {
            for d in [0usize, 1, 7, 300] {
                if j + d < n {
                    t.push(Triplet::new(j + d, j, ((j * 31 + d * 7) % 13) as f64 - 6.0));
                }
            }
            if j + 2 < n {
                t.push(Triplet::new(j, j + 2, 1e6));
            }
        }
        let lower = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let a = SymmetricMatrix::from_lower(&lower);
        let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut expected = vec![0.0; n];
        for tr in &t {
            let (i, j, x) = (tr.row, tr.col, tr.val);
            if i > j {
                expected[i] += x * v[j];
                expected[j] += x * v[i];
            } else if i == j {
                expected[i] += x * v[i];
            }
        }
        let mut out = vec![0.0; n];
        a.apply_to(&v, &mut out);
        let err = out
            .iter()
            .zip(&expected)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "{err}");
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut other = vec![0.0; n];
            pool.install(|| a.apply_to(&v, &mut other));
            assert!(
                other
                    .iter()
                    .zip(&out)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
        let serial = SymmetricMatrix::from_lower(&lower).with_parallelism(Parallelism::Serial);
        let mut other = vec![0.0; n];
        serial.apply_to(&v, &mut other);
        assert_eq!(other, out);
    }
}
