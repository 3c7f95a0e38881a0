//! The sparse Cholesky preconditioner: M = A + σI = LLᵀ, factored once, applied by the
//! tree solve (or faer's, for a simplicial factor) without allocating.

use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use std::sync::{Mutex, TryLockError};

use faer::Side;
use faer::dyn_stack::MemBuffer;
use faer::sparse::{SparseColMat, Triplet};

use super::factor::{
    Factor, FactorPrecision, Real, SingleFactor, factor_numeric, factorisation, solve,
    solve_scratch,
};
use super::ordering::{FillOrdering, nested_dissection};
use crate::error::OptimError;
use crate::objective::Preconditioner;
use crate::parallelism::Parallelism;
use crate::tree_solve::{SolveSplit, TreeScratch, TreeSolve};

/// M = A + σI = LLᵀ for a symmetric matrix A given by triplets (duplicates summed; only the
/// lower triangle is read). σ = 0 when A is positive definite; otherwise the smallest of
/// 10⁻⁸, 10⁻⁷, ... times max|A_ii| that makes the factorisation succeed (the Hessian "made
/// positive definite"). [`FactorPrecision`] says whether the factor is kept and applied in f64
/// or f32.
///
/// An apply allocates nothing: it works in scratch made with the factor. Two applies of one
/// preconditioner at the same moment (from two threads) are correct, the second in scratch of
/// its own, which it allocates.
pub struct SparseCholeskyPreconditioner {
    symbolic: SymbolicCholesky<usize>,
    factor: Factor,
    shift: f64,
    /// The parallel solve over the elimination tree, for a supernodal factor.
    tree: Option<TreeSolve>,
    parallelism: Parallelism,
    scratch: Mutex<Scratch>,
    /// The second solve's scratch of [`Self::apply_two`], made on its first call.
    second_scratch: Mutex<Option<Scratch>>,
}

/// What an apply writes, in the factor's type.
enum Scratch {
    Double(ApplyScratch<f64>),
    Single(ApplyScratch<f32>),
}

impl Scratch {
    /// Scratch for one apply of `factor`, in its type, for the tree solve or faer's.
    fn new(symbolic: &SymbolicCholesky<usize>, factor: &Factor, tree: Option<&TreeSolve>) -> Self {
        match factor {
            Factor::Double(_) => Scratch::Double(ApplyScratch::new(symbolic, tree)),
            Factor::Rounded(_) | Factor::Single(_) => {
                Scratch::Single(ApplyScratch::new(symbolic, tree))
            }
        }
    }
}

impl<T: Real> ApplyScratch<T> {
    fn new(symbolic: &SymbolicCholesky<usize>, tree: Option<&TreeSolve>) -> Self {
        Self {
            x: vec![T::from_f64(0.0); symbolic.nrows()],
            tree: tree.map(TreeSolve::scratch),
            faer: tree.is_none().then(|| solve_scratch::<T>(symbolic)),
        }
    }
}

/// The right-hand side in the factor's type and order, and the solve's buffers: the tree
/// solve's, or faer's stack where there is no tree.
struct ApplyScratch<T> {
    x: Vec<T>,
    tree: Option<TreeScratch<T>>,
    faer: Option<MemBuffer>,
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
        let scratch = Mutex::new(Scratch::new(&symbolic, &factor, tree.as_ref()));
        Ok(Self {
            symbolic,
            factor,
            shift,
            tree,
            parallelism: Parallelism::default(),
            scratch,
            second_scratch: Mutex::new(None),
        })
    }

    /// The same preconditioner with its applies run as `parallelism` says (default: on the
    /// rayon pool); the bits of z do not depend on it.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Scratch for one apply of this factor.
    fn new_scratch(&self) -> Scratch {
        Scratch::new(&self.symbolic, &self.factor, self.tree.as_ref())
    }

    /// How the parallel solve shares the factor's work between its serial top and its
    /// concurrent tasks; `None` where faer's serial solve is used (a simplicial factor).
    pub fn solve_split(&self) -> Option<SolveSplit> {
        self.tree.as_ref().map(TreeSolve::split)
    }

    /// z = M⁻¹ r by faer's serial solve, for comparison with [`Preconditioner::apply`] (it
    /// allocates faer's scratch on each call).
    pub fn apply_serial_faer(&self, r: &[f64], z: &mut [f64]) {
        if let Factor::Double(l) = &self.factor {
            let mut stack = solve_scratch::<f64>(&self.symbolic);
            z.copy_from_slice(r);
            solve(&self.symbolic, l, z, &mut stack);
            return;
        }
        let mut stack = solve_scratch::<f32>(&self.symbolic);
        let mut r32: Vec<f32> = r.iter().map(|&v| v as f32).collect();
        solve(&self.symbolic, self.single_values(), &mut r32, &mut stack);
        for (zi, v) in z.iter_mut().zip(&r32) {
            *zi = f64::from(*v);
        }
    }

    /// The f32 factor's values (empty for an f64 factor).
    fn single_values(&self) -> &[f32] {
        match &self.factor {
            Factor::Double(_) => &[],
            Factor::Rounded(l) => l.values(),
            Factor::Single(l) => l,
        }
    }

    /// Two solves at once, z_k = M⁻¹ r_k: on the pool, each serial on a thread of its own,
    /// both reading the factor at the same time (which pays where it fits the cache: one
    /// scalar factor applied to two displacement components). The bits are those of two
    /// [`Preconditioner::apply`]s, the tree solve's being the same on any thread count.
    pub fn apply_two(&self, r: [&[f64]; 2], z: [&mut [f64]; 2]) {
        let [r0, r1] = r;
        let [z0, z1] = z;
        if self.parallelism == Parallelism::Serial {
            self.apply(r0, z0);
            self.apply(r1, z1);
            return;
        }
        let mut first = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        let mut second = self
            .second_scratch
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        let second = second.get_or_insert_with(|| self.new_scratch());
        let first: &mut Scratch = &mut first;
        rayon::join(
            || self.apply_with_on(first, r0, z0, Parallelism::Serial),
            || self.apply_with_on(second, r1, z1, Parallelism::Serial),
        );
    }

    /// z = M⁻¹ r in `scratch`, made for this factor.
    fn apply_with(&self, scratch: &mut Scratch, r: &[f64], z: &mut [f64]) {
        self.apply_with_on(scratch, r, z, self.parallelism);
    }

    /// [`Self::apply_with`] with the tree solve run as `parallelism` says.
    fn apply_with_on(
        &self,
        scratch: &mut Scratch,
        r: &[f64],
        z: &mut [f64],
        parallelism: Parallelism,
    ) {
        match (&self.factor, scratch) {
            (Factor::Double(l), Scratch::Double(s)) => self.apply_in(l, s, r, z, parallelism),
            (Factor::Rounded(_) | Factor::Single(_), Scratch::Single(s)) => {
                self.apply_in(self.single_values(), s, r, z, parallelism)
            }
            _ => unreachable!("a preconditioner's scratch is made in its factor's type"),
        }
    }

    /// z = M⁻¹ r in the factor's type T: by the tree solve in the factor's order, or by
    /// faer's solve (which permutes itself).
    fn apply_in<T: Real>(
        &self,
        l: &[T],
        scratch: &mut ApplyScratch<T>,
        r: &[f64],
        z: &mut [f64],
        parallelism: Parallelism,
    ) {
        let x = &mut scratch.x;
        let (Some(tree), Some(work)) = (&self.tree, &mut scratch.tree) else {
            for (xi, &v) in x.iter_mut().zip(r) {
                *xi = T::from_f64(v);
            }
            let stack = scratch
                .faer
                .as_mut()
                .expect("faer's scratch where there is no tree");
            solve(&self.symbolic, l, x, stack);
            for (zi, &v) in z.iter_mut().zip(x.iter()) {
                *zi = v.to_f64();
            }
            return;
        };
        match self.symbolic.perm() {
            Some(perm) => {
                for (xi, &i) in x.iter_mut().zip(perm.arrays().0) {
                    *xi = T::from_f64(r[i]);
                }
            }
            None => {
                for (xi, &v) in x.iter_mut().zip(r) {
                    *xi = T::from_f64(v);
                }
            }
        }
        tree.solve(l, x, work, parallelism);
        match self.symbolic.perm() {
            Some(perm) => {
                for (zi, &k) in z.iter_mut().zip(perm.arrays().1) {
                    *zi = x[k].to_f64();
                }
            }
            None => {
                for (zi, &v) in z.iter_mut().zip(x.iter()) {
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
        assert_eq!(r.len(), self.symbolic.nrows());
        assert_eq!(z.len(), r.len());
        match self.scratch.try_lock() {
            Ok(mut scratch) => self.apply_with(&mut scratch, r, z),
            // An apply that panicked left nothing that the next one reads before writing.
            Err(TryLockError::Poisoned(p)) => self.apply_with(&mut p.into_inner(), r, z),
            Err(TryLockError::WouldBlock) => self.apply_with(&mut self.new_scratch(), r, z),
        }
    }
}
