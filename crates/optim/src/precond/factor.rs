//! The numeric factor: faer's factorisation with the shift search, the f32 factor packed
//! in the f64 one's buffer, and faer's serial solve.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky};
use faer::{Conj, MatMut, Par, Side, get_global_parallelism};

use crate::error::OptimError;
use crate::tree_solve::Scalar;

/// The floating-point type a [`super::SparseCholeskyPreconditioner`] keeps its factor in. Every
/// apply reads the whole factor, and on meshes past the caches that read is the apply's cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorPrecision {
    /// Factored and applied in f64.
    #[default]
    Double,
    /// Factored in f64, then rounded to f32 (in the f64 factor's own buffer) and applied in
    /// f32: about half the time of an apply, half the memory after the factorisation, the
    /// same peak during it. M = L̃L̃ᵀ stays symmetric positive definite.
    Single,
    /// Factored and applied in f32 (A rounded to f32 first): half the factor's memory at its
    /// peak too, for a preconditioner further from A (the f32 factorisation's round-off is
    /// amplified by κ(A)): more evaluations than [`Self::Single`] (docs/perf/from-source.md).
    SingleThroughout,
}

/// The factor's values, as faer's supernodal or simplicial layout holds them.
pub(super) enum Factor {
    Double(Vec<f64>),
    Rounded(SingleFactor),
    Single(Vec<f32>),
}

/// An f32 factor kept two values to an f64 slot, in the buffer the f64 factor was computed
/// in: rounding it takes no second allocation (at 10⁵–10⁶ cells the factor is most of a run's
/// memory, and a copy beside it would raise the peak by half), and the buffer is then shrunk
/// to half its size.
pub(super) struct SingleFactor {
    pub(super) words: Vec<f64>,
    pub(super) len: usize,
}

impl SingleFactor {
    pub(super) fn round(mut factor: Vec<f64>) -> Self {
        let len = factor.len();
        for k in 0..len.div_ceil(2) {
            // Slot k takes values 2k and 2k + 1, both at or after k: not yet overwritten.
            let lo = factor[2 * k] as f32;
            let hi = factor.get(2 * k + 1).map_or(0.0, |&v| v as f32);
            let mut bytes = [0u8; 8];
            bytes[..4].copy_from_slice(&lo.to_ne_bytes());
            bytes[4..].copy_from_slice(&hi.to_ne_bytes());
            factor[k] = f64::from_ne_bytes(bytes);
        }
        factor.truncate(len.div_ceil(2));
        factor.shrink_to_fit();
        Self { words: factor, len }
    }

    pub(super) fn values(&self) -> &[f32] {
        // SAFETY: the buffer holds `words.len()` initialised f64 (8 bytes each, aligned to 8,
        // which f32's alignment of 4 divides); `len` f32 take 4 · len ≤ 8 · words.len() bytes
        // of it; every bit pattern is a valid f32; the slice borrows `self`, so the buffer
        // outlives it and is not written meanwhile. Each slot's bytes were written as two
        // f32 in memory order, so value i is the i-th f32 of the buffer on any endianness.
        unsafe { std::slice::from_raw_parts(self.words.as_ptr().cast::<f32>(), self.len) }
    }
}

/// A faer error while factoring, as ours.
pub(super) fn factorisation(e: &dyn std::fmt::Debug) -> OptimError {
    OptimError::Factorisation(format!("{e:?}"))
}

/// The two types a factor is computed in (by faer) and applied in (by the tree solve).
pub(super) trait Real: faer::traits::ComplexField + Scalar {
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

/// The numeric factor of A (`values` on `pattern`, lower triangle) in T, with σ = 0 or the
/// smallest of 10⁻⁸, 10⁻⁷, ... times max|A_ii| for which it exists; `values` is left shifted.
pub(super) fn factor_numeric<T: Real>(
    symbolic: &SymbolicCholesky<usize>,
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
    values: &mut [T],
    diagonal: &[usize],
) -> Result<(Vec<T>, f64), OptimError> {
    let mut factor: Vec<T> = Vec::new();
    factor
        .try_reserve_exact(symbolic.len_val())
        .map_err(|e| factorisation(&e))?;
    factor.resize(symbolic.len_val(), T::from_f64(0.0));
    let par = get_global_parallelism();
    let mut scratch =
        MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<T>(par, Default::default()))
            .map_err(|e| factorisation(&e))?;
    // Each try sets A_ii + σ from the unshifted A_ii, one rounding as when σ was a triplet of
    // its own; adding the increments instead rounds differently, and on an indefinite
    // two-phase Hessian that is enough to steer the descent to another metastable state.
    let unshifted: Vec<T> = diagonal.iter().map(|&k| values[k]).collect();
    let diag_max = unshifted
        .iter()
        .map(|&v| v.to_f64().abs())
        .fold(0.0f64, f64::max);
    let diag_max = if diag_max > 0.0 { diag_max } else { 1.0 };
    let mut shift = 0.0;
    for attempt in 0..17 {
        let factored = symbolic
            .factorize_numeric_llt::<T>(
                &mut factor,
                faer::sparse::SparseColMatRef::new(pattern, values),
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .is_ok();
        if factored {
            return Ok((factor, shift));
        }
        shift = diag_max * 10f64.powi(attempt - 8);
        for (&k, &v) in diagonal.iter().zip(&unshifted) {
            values[k] = T::from_f64(v.to_f64() + shift);
        }
    }
    Err(OptimError::Factorisation(
        "not positive definite even with a shift of 10⁸ max|A_ii|".into(),
    ))
}

/// The scratch [`solve`] needs for one right-hand side in T (faer is built without its
/// rayon feature, so its solve is sequential).
pub(super) fn solve_scratch<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
) -> MemBuffer {
    MemBuffer::new(symbolic.solve_in_place_scratch::<T>(1, Par::Seq))
}

/// x ← (LLᵀ)⁻¹ x by faer's solve, in `scratch` (from [`solve_scratch`] for T).
pub(super) fn solve<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
    l: &[T],
    x: &mut [T],
    scratch: &mut MemBuffer,
) {
    let n = x.len();
    LltRef::<'_, usize, T>::new(symbolic, l).solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(x, n, 1),
        Par::Seq,
        MemStack::new(scratch),
    );
}
