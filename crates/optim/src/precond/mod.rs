//! Preconditioners for finite-element energies: Jacobi and a sparse Cholesky factorisation
//! (faer) of a stiffness-like matrix, shifted until it is positive definite, factored once,
//! in f64 or f32.
//!
//! f32 is offered because every apply reads the whole factor and is memory bound, and on a P2
//! run the apply is most of the time (measurements: docs/perf/from-source.md).

#[cfg(test)]
mod tests;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Side, get_global_parallelism};

use crate::error::{OptimError, check};
use crate::objective::Preconditioner;
pub use crate::tree_solve::SolveSplit;
use crate::tree_solve::{Scalar, TreeSolve};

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
/// positive definite"). [`FactorPrecision`] says whether the factor is kept and applied in f64
/// or f32.
pub struct SparseCholeskyPreconditioner {
    symbolic: SymbolicCholesky<usize>,
    factor: Factor,
    shift: f64,
    /// The parallel solve over the elimination tree, for a supernodal factor.
    tree: Option<TreeSolve>,
}

/// The floating-point type a [`SparseCholeskyPreconditioner`] keeps its factor in. Every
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

enum Factor {
    Double(Vec<f64>),
    Rounded(SingleFactor),
    Single(Vec<f32>),
}

/// An f32 factor kept two values to an f64 slot, in the buffer the f64 factor was computed
/// in: rounding it takes no second allocation (at 10⁵–10⁶ cells the factor is most of a run's
/// memory, and a copy beside it would raise the peak by half), and the buffer is then shrunk
/// to half its size.
struct SingleFactor {
    words: Vec<f64>,
    len: usize,
}

impl SingleFactor {
    fn round(mut factor: Vec<f64>) -> Self {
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

    fn values(&self) -> &[f32] {
        // SAFETY: the buffer holds `words.len()` initialised f64 (8 bytes each, aligned to 8,
        // which f32's alignment of 4 divides); `len` f32 take 4 · len ≤ 8 · words.len() bytes
        // of it; every bit pattern is a valid f32; the slice borrows `self`, so the buffer
        // outlives it and is not written meanwhile. Each slot's bytes were written as two
        // f32 in memory order, so value i is the i-th f32 of the buffer on any endianness.
        unsafe { std::slice::from_raw_parts(self.words.as_ptr().cast::<f32>(), self.len) }
    }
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
    pub fn from_lower(a: SparseColMat<usize, f64>) -> Result<Self, OptimError> {
        Self::from_lower_with(a, FactorPrecision::default())
    }

    /// [`Self::from_lower`] with the factor computed and kept in `precision`, in the default
    /// [`FillOrdering`].
    pub fn from_lower_with(
        a: SparseColMat<usize, f64>,
        precision: FactorPrecision,
    ) -> Result<Self, OptimError> {
        Self::from_lower_ordered(a, precision, FillOrdering::default())
    }

    /// [`Self::from_lower_with`] in a given fill-reducing ordering. The symbolic
    /// factorisation is made once; only the numeric one is repeated while a shift is sought.
    pub fn from_lower_ordered(
        mut a: SparseColMat<usize, f64>,
        precision: FactorPrecision,
        ordering: FillOrdering,
    ) -> Result<Self, OptimError> {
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
        let dissection = match ordering {
            FillOrdering::NestedDissection => nested_dissection(a.symbolic()),
            FillOrdering::MinimumDegree => None,
        };
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            match &dissection {
                Some((forward, inverse)) => {
                    SymmetricOrdering::Custom(PermRef::new_checked(forward, inverse, n))
                }
                None => SymmetricOrdering::Amd,
            },
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| factorisation(&e))?;
        drop(dissection);
        let (factor, shift) = match precision {
            FactorPrecision::Double => {
                let (pattern, values) = a.parts_mut();
                let (l, shift) = factor_numeric(&symbolic, pattern, values, &diagonal)?;
                (Factor::Double(l), shift)
            }
            FactorPrecision::Single => {
                let (pattern, values) = a.parts_mut();
                let (l, shift) = factor_numeric(&symbolic, pattern, values, &diagonal)?;
                (Factor::Rounded(SingleFactor::round(l)), shift)
            }
            FactorPrecision::SingleThroughout => {
                // The f32 copy of A is a small fraction of the factor's size; A itself is
                // only read.
                let mut values: Vec<f32> = a.val().iter().map(|&v| v as f32).collect();
                let (l, shift) = factor_numeric(&symbolic, a.symbolic(), &mut values, &diagonal)?;
                (Factor::Single(l), shift)
            }
        };
        let tree = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(supernodal) => TreeSolve::new(supernodal),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        Ok(Self {
            symbolic,
            factor,
            shift,
            tree,
        })
    }

    /// How the parallel solve shares the factor's work between its serial top and its
    /// concurrent tasks; `None` where faer's serial solve is used (a simplicial factor).
    pub fn solve_split(&self) -> Option<SolveSplit> {
        self.tree.as_ref().map(TreeSolve::split)
    }

    /// z = M⁻¹ r by faer's serial solve, for comparison with [`Preconditioner::apply`].
    pub fn apply_serial_faer(&self, r: &[f64], z: &mut [f64]) {
        let par = get_global_parallelism();
        let l = match &self.factor {
            Factor::Double(l) => {
                z.copy_from_slice(r);
                solve(&self.symbolic, l, z, par);
                return;
            }
            Factor::Rounded(l) => l.values(),
            Factor::Single(l) => l.as_slice(),
        };
        let mut r32: Vec<f32> = r.iter().map(|&v| v as f32).collect();
        solve(&self.symbolic, l, &mut r32, par);
        for (zi, v) in z.iter_mut().zip(&r32) {
            *zi = f64::from(*v);
        }
    }

    /// z = M⁻¹ r by the tree solve, in the factor's type T and order.
    fn apply_tree<T: Real>(&self, tree: &TreeSolve, l: &[T], r: &[f64], z: &mut [f64]) {
        let mut x: Vec<T> = match self.symbolic.perm() {
            Some(perm) => perm.arrays().0.iter().map(|&i| T::from_f64(r[i])).collect(),
            None => r.iter().map(|&v| T::from_f64(v)).collect(),
        };
        tree.solve(l, &mut x);
        match self.symbolic.perm() {
            Some(perm) => {
                for (zi, &k) in z.iter_mut().zip(perm.arrays().1) {
                    *zi = x[k].to_f64();
                }
            }
            None => {
                for (zi, &v) in z.iter_mut().zip(&x) {
                    *zi = v.to_f64();
                }
            }
        }
    }

    /// Entries of the Cholesky factor: eight bytes each in f64, four in f32.
    pub fn factor_entries(&self) -> usize {
        match &self.factor {
            Factor::Double(l) => l.len(),
            Factor::Rounded(l) => l.len,
            Factor::Single(l) => l.len(),
        }
    }

    /// The σ that was added to the diagonal.
    pub fn shift(&self) -> f64 {
        self.shift
    }
}

impl Preconditioner for SparseCholeskyPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        if let Some(tree) = &self.tree {
            match &self.factor {
                Factor::Double(l) => self.apply_tree(tree, l, r, z),
                Factor::Rounded(l) => self.apply_tree(tree, l.values(), r, z),
                Factor::Single(l) => self.apply_tree(tree, l, r, z),
            }
            return;
        }
        self.apply_serial_faer(r, z);
    }
}

/// The order of the unknowns a factorisation is made in, chosen to keep the factor sparse.
/// Every apply reads the whole factor, so its size is an apply's cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillOrdering {
    /// METIS's nested dissection (`METIS_NodeND`, default options), renumbered in a
    /// postorder: a smaller factor than [`Self::MinimumDegree`]'s on the project's meshes
    /// (docs/perf/from-source.md). Falls back to
    /// [`Self::MinimumDegree`] where METIS cannot be used (no off-diagonal entries, more than
    /// 2³⁰ of them, or a METIS error).
    ///
    /// While METIS runs (seconds on large meshes) it has its own
    /// handlers on SIGTERM and SIGABRT (GKlib's `gk_sigtrap`); the process's own are put back
    /// exactly afterwards. A SIGTERM inside that window is not seen by them.
    #[default]
    NestedDissection,
    /// faer's approximate minimum degree.
    MinimumDegree,
}

/// METIS's nested dissection of the graph of a symmetric matrix given by its lower triangle:
/// (forward, inverse), forward[new] = old. `None` where METIS cannot be used.
fn nested_dissection(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
) -> Option<(Vec<usize>, Vec<usize>)> {
    let n = pattern.nrows();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    // The adjacency METIS reads: both triangles, no diagonal, in i32.
    let mut degree = vec![0usize; n];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i > j {
                degree[i] += 1;
                degree[j] += 1;
            }
        }
    }
    let edges: usize = degree.iter().sum();
    if edges == 0 || edges > i32::MAX as usize || n > i32::MAX as usize {
        return None;
    }
    let mut xadj = Vec::with_capacity(n + 1);
    xadj.push(0i32);
    for &d in &degree {
        xadj.push(xadj.last().copied().unwrap_or(0) + d as i32);
    }
    let mut next: Vec<usize> = xadj[..n].iter().map(|&p| p as usize).collect();
    let mut adjncy = vec![0i32; edges];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i > j {
                adjncy[next[i]] = j as i32;
                next[i] += 1;
                adjncy[next[j]] = i as i32;
                next[j] += 1;
            }
        }
    }
    drop(next);
    let mut options = [0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    let mut nvtxs = n as metis_sys::idx_t;
    let mut perm = vec![0 as metis_sys::idx_t; n];
    let mut iperm = vec![0 as metis_sys::idx_t; n];
    let status = {
        // METIS draws from the C library's global random number generator, seeded at each
        // call: two calls at once would interleave their draws and give orderings that
        // depend on timing. One call at a time keeps the ordering a function of the matrix.
        static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let _one_at_a_time = METIS
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let handlers = SavedHandlers::save();
        // SAFETY: `options` has METIS_NOPTIONS entries; xadj has n + 1 entries,
        // nondecreasing from 0 to adjncy.len(); adjncy holds vertices in 0..n; perm and iperm
        // have n entries; no vertex weights (null, which METIS accepts). METIS only reads
        // xadj, adjncy and options and writes perm and iperm, all of which outlive the calls.
        let status = unsafe {
            metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
            metis_sys::METIS_NodeND(
                &mut nvtxs,
                xadj.as_mut_ptr(),
                adjncy.as_mut_ptr(),
                std::ptr::null_mut(),
                options.as_mut_ptr(),
                perm.as_mut_ptr(),
                iperm.as_mut_ptr(),
            )
        };
        handlers.restore();
        status
    };
    drop((xadj, adjncy));
    if status != metis_sys::rstatus_et_METIS_OK {
        return None;
    }
    let forward: Vec<usize> = perm.iter().map(|&v| v as usize).collect();
    let inverse: Vec<usize> = iperm.iter().map(|&v| v as usize).collect();
    // A permutation, as faer requires (checked rather than trusted across the FFI).
    if !forward
        .iter()
        .enumerate()
        .all(|(new, &old)| old < n && inverse[old] == new)
    {
        return None;
    }
    Some(postordered(pattern, &forward, &inverse))
}

/// The process's actions for the two signals METIS's GKlib takes over during a call
/// (`gk_sigtrap`: SIGABRT and SIGTERM, through `signal`, which also drops the flags, such as
/// SA_SIGINFO, of the handlers it puts back).
struct SavedHandlers {
    #[cfg(unix)]
    actions: Vec<(libc::c_int, libc::sigaction)>,
}

impl SavedHandlers {
    fn save() -> Self {
        #[cfg(unix)]
        {
            let actions = [libc::SIGABRT, libc::SIGTERM]
                .into_iter()
                .filter_map(|signal| {
                    // SAFETY: a zeroed sigaction is a valid out-parameter; a null new action
                    // only reads the current one.
                    let mut action: libc::sigaction = unsafe { std::mem::zeroed() };
                    let ok = unsafe { libc::sigaction(signal, std::ptr::null(), &mut action) } == 0;
                    ok.then_some((signal, action))
                })
                .collect();
            Self { actions }
        }
        #[cfg(not(unix))]
        Self {}
    }

    fn restore(self) {
        #[cfg(unix)]
        for (signal, action) in &self.actions {
            // SAFETY: the action was read by sigaction for this signal, so it is valid for it.
            unsafe { libc::sigaction(*signal, action, std::ptr::null_mut()) };
        }
    }
}

/// The ordering (forward, inverse) renumbered in a postorder of its elimination tree: the
/// same fill, and every subtree's columns contiguous, as the tree solve needs (faer postorders
/// its own AMD ordering but takes a given one as it is).
fn postordered(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
    forward: &[usize],
    inverse: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    const NONE: usize = usize::MAX;
    let n = forward.len();
    let (col_ptr, row_idx) = (pattern.col_ptr(), pattern.row_idx());
    // Row k of the permuted lower triangle: the columns j < k it holds.
    let mut count = vec![0usize; n + 1];
    for j in 0..n {
        for &i in row_idx[col_ptr[j]..col_ptr[j + 1]]
            .iter()
            .filter(|&&i| i > j)
        {
            let (a, b) = (inverse[i], inverse[j]);
            count[a.max(b) + 1] += 1;
        }
    }
    for k in 0..n {
        count[k + 1] += count[k];
    }
    let mut next = count.clone();
    let mut columns = vec![0usize; count[n]];
    for j in 0..n {
        for &i in row_idx[col_ptr[j]..col_ptr[j + 1]]
            .iter()
            .filter(|&&i| i > j)
        {
            let (a, b) = (inverse[i], inverse[j]);
            columns[next[a.max(b)]] = a.min(b);
            next[a.max(b)] += 1;
        }
    }
    drop(next);
    // Liu's elimination tree, with path compression through `ancestor`.
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &j in &columns[count[k]..count[k + 1]] {
            let mut r = j;
            while ancestor[r] != NONE && ancestor[r] != k {
                let up = ancestor[r];
                ancestor[r] = k;
                r = up;
            }
            if ancestor[r] == NONE {
                ancestor[r] = k;
                parent[r] = k;
            }
        }
    }
    drop(columns);
    drop(ancestor);
    // Children in increasing order, then a depth-first postorder from the roots.
    let mut first_child = vec![NONE; n];
    let mut next_sibling = vec![NONE; n];
    for k in (0..n).rev() {
        if parent[k] != NONE {
            next_sibling[k] = first_child[parent[k]];
            first_child[parent[k]] = k;
        }
    }
    let mut post_forward = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push(root);
        while let Some(&k) = stack.last() {
            let child = first_child[k];
            if child == NONE {
                stack.pop();
                post_forward.push(forward[k]);
            } else {
                // Visit the child next; the node is popped once it has no children left.
                first_child[k] = next_sibling[child];
                stack.push(child);
            }
        }
    }
    let mut post_inverse = vec![0usize; n];
    for (new, &old) in post_forward.iter().enumerate() {
        post_inverse[old] = new;
    }
    (post_forward, post_inverse)
}

/// A faer error while factoring, as ours.
fn factorisation(e: &dyn std::fmt::Debug) -> OptimError {
    OptimError::Factorisation(format!("{e:?}"))
}

/// The two types a factor is computed in (by faer) and applied in (by the tree solve).
trait Real: faer::traits::ComplexField + Scalar {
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
fn factor_numeric<T: Real>(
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

/// x ← (LLᵀ)⁻¹ x.
fn solve<T: faer::traits::ComplexField>(
    symbolic: &SymbolicCholesky<usize>,
    l: &[T],
    x: &mut [T],
    par: faer::Par,
) {
    let n = x.len();
    let mut scratch = MemBuffer::new(symbolic.solve_in_place_scratch::<T>(1, par));
    LltRef::<'_, usize, T>::new(symbolic, l).solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(x, n, 1),
        par,
        MemStack::new(&mut scratch),
    );
}
