//! One scalar matrix for every displacement component: the stiffness with the couplings
//! between components dropped and the components' diagonal blocks averaged into one matrix
//! over the points (nodes), factored once (or preconditioned by multigrid) and applied to
//! each component.
//!
//! For an isotropic material at rest the diagonal blocks of a vector Laplacian-like stiffness
//! are alike, so their mean is a scalar stiffness whose factor has a quarter of the entries of
//! the whole matrix's (half the unknowns, a quarter of the coupling). Dropping the coupling
//! between components is a spectrally equivalent approximation (Korn's inequality): on the
//! tether pair's rest stiffness CG needs 15 iterations with it against 2 with the whole
//! factor, and the nonlinear CG 7 % more evaluations (docs/solver).

use std::sync::Mutex;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use super::amg::{Multigrid, MultigridParameters};
use super::cholesky::SparseCholeskyPreconditioner;
use super::factor::FactorPrecision;
use super::ordering::FillOrdering;
use crate::error::OptimError;
use crate::objective::Preconditioner;
use crate::parallelism::Parallelism;

/// How [`ComponentBlockPreconditioner`] solves with the scalar matrix S.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScalarSolve {
    /// A sparse Cholesky factor of S.
    Cholesky {
        precision: FactorPrecision,
        ordering: FillOrdering,
    },
    /// One smoothed-aggregation V-cycle ([`Multigrid`]): memory linear in the unknowns.
    Multigrid(MultigridParameters),
}

enum ScalarOperator {
    Cholesky(SparseCholeskyPreconditioner),
    Multigrid(Multigrid),
}

impl ScalarOperator {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        match self {
            Self::Cholesky(m) => m.apply(r, z),
            Self::Multigrid(m) => m.apply(r, z),
        }
    }
}

/// M = blockdiag(S, S, …) (one S per component), reordered to the unknowns, with S the mean of
/// A's diagonal blocks over the components; unknowns in no block are preconditioned by A's
/// diagonal.
pub struct ComponentBlockPreconditioner {
    /// `blocks[c][i]`: the unknown of point i's component c, ascending in i.
    blocks: Vec<Vec<usize>>,
    /// Unknowns in no block, with 1 / A_kk.
    others: Vec<(usize, f64)>,
    scalar: ScalarOperator,
    n: usize,
    scratch: Mutex<(Vec<f64>, Vec<f64>)>,
}

impl ComponentBlockPreconditioner {
    /// From A's lower triangle in compressed columns (every diagonal in its pattern, entries
    /// above it not read) and the blocks: `blocks[c][i]` is the unknown of point i's
    /// component c. Every block has the same length and is strictly ascending, and no unknown
    /// is in two blocks. `positions` (one per point, when given) let multigrid use the linear
    /// functions as near-null space besides the constants.
    pub fn new(
        lower: &SparseColMat<usize, f64>,
        blocks: Vec<Vec<usize>>,
        positions: Option<&[[f64; 2]]>,
        solve: ScalarSolve,
    ) -> Result<Self, OptimError> {
        let n = lower.nrows();
        let bad = |why: String| Err(OptimError::Factorisation(why));
        let points = blocks.first().map_or(0, Vec::len);
        if blocks.is_empty() || points == 0 {
            return bad("no component blocks given".into());
        }
        // For each unknown: (component, point) or none.
        let mut owner: Vec<Option<(u32, u32)>> = vec![None; n];
        for (c, b) in blocks.iter().enumerate() {
            if b.len() != points {
                return bad(format!(
                    "component block {c} has {} points, block 0 has {points}",
                    b.len()
                ));
            }
            for (i, &k) in b.iter().enumerate() {
                if k >= n || owner[k].is_some() || (i > 0 && b[i - 1] >= k) {
                    return bad(format!(
                        "component block {c}: unknown {k} at point {i} is out of range, repeated or out of order"
                    ));
                }
                owner[k] = Some((c as u32, i as u32));
            }
        }
        let (col_ptr, row_idx) = (lower.symbolic().col_ptr(), lower.symbolic().row_idx());
        let val = lower.val();
        let diagonal = |k: usize| -> f64 {
            (col_ptr[k]..col_ptr[k + 1])
                .find(|&e| row_idx[e] == k)
                .map_or(0.0, |e| val[e])
        };
        let weight = 1.0 / blocks.len() as f64;
        // S's lower triangle, column by column: each component's column, restricted to its
        // own component's rows (ascending, since the block is), merged.
        let mut s_ptr = Vec::with_capacity(points + 1);
        let mut s_rows: Vec<usize> = Vec::new();
        let mut s_vals: Vec<f64> = Vec::new();
        let mut column: Vec<(usize, f64)> = Vec::new();
        s_ptr.push(0);
        for i in 0..points {
            column.clear();
            for (c, b) in blocks.iter().enumerate() {
                let k = b[i];
                for e in col_ptr[k]..col_ptr[k + 1] {
                    let r = row_idx[e];
                    if r < k {
                        continue;
                    }
                    if let Some((rc, ri)) = owner[r] {
                        if rc as usize == c {
                            column.push((ri as usize, weight * val[e]));
                        }
                    }
                }
            }
            column.sort_by_key(|&(r, _)| r);
            let start = s_rows.len();
            if column.first().is_none_or(|&(r, _)| r != i) {
                s_rows.push(i);
                s_vals.push(0.0);
            }
            for &(r, v) in &column {
                if s_rows.len() > start && *s_rows.last().unwrap() == r {
                    *s_vals.last_mut().unwrap() += v;
                } else {
                    s_rows.push(r);
                    s_vals.push(v);
                }
            }
            s_ptr.push(s_rows.len());
        }
        drop(column);
        let symbolic = SymbolicSparseColMat::new_checked(points, points, s_ptr, None, s_rows);
        let s = SparseColMat::new(symbolic, s_vals);
        let scalar = match solve {
            ScalarSolve::Cholesky {
                precision,
                ordering,
            } => ScalarOperator::Cholesky(SparseCholeskyPreconditioner::from_lower_ordered(
                s, precision, ordering,
            )?),
            ScalarSolve::Multigrid(parameters) => {
                ScalarOperator::Multigrid(Multigrid::new(&s, positions, parameters)?)
            }
        };
        let others = (0..n)
            .filter(|&k| owner[k].is_none())
            .map(|k| {
                let d = diagonal(k);
                (k, if d > 0.0 { 1.0 / d } else { 1.0 })
            })
            .collect();
        let blocks_len = blocks.len();
        Ok(Self {
            blocks,
            others,
            scalar,
            n,
            // Every component's gathered right-hand side side by side (two solves at once).
            scratch: Mutex::new((
                vec![0.0; blocks_len * points],
                vec![0.0; blocks_len * points],
            )),
        })
    }

    /// The same preconditioner with its solves run as `parallelism` says.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.scalar = match self.scalar {
            ScalarOperator::Cholesky(m) => {
                ScalarOperator::Cholesky(m.with_parallelism(parallelism))
            }
            ScalarOperator::Multigrid(m) => {
                ScalarOperator::Multigrid(m.with_parallelism(parallelism))
            }
        };
        self
    }

    /// Entries the scalar solve stores: the factor's, or every multigrid level's matrices,
    /// prolongators and coarse factor.
    pub fn factor_entries(&self) -> usize {
        match &self.scalar {
            ScalarOperator::Cholesky(m) => m.factor_entries(),
            ScalarOperator::Multigrid(m) => m.stored_entries(),
        }
    }

    /// The multigrid hierarchy's unknowns per level, when S is solved by multigrid.
    pub fn multigrid_levels(&self) -> Option<Vec<usize>> {
        match &self.scalar {
            ScalarOperator::Multigrid(m) => Some(m.level_sizes()),
            ScalarOperator::Cholesky(_) => None,
        }
    }

    /// Unknowns preconditioned by their diagonal only (in no block).
    pub fn diagonal_unknowns(&self) -> usize {
        self.others.len()
    }
}

impl Preconditioner for ComponentBlockPreconditioner {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        assert_eq!(r.len(), self.n);
        assert_eq!(z.len(), self.n);
        let mut guard = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        let (rc, zc) = &mut *guard;
        if let (ScalarOperator::Cholesky(m), [b0, b1]) = (&self.scalar, &self.blocks[..]) {
            // Two components: both solves at once (docs/solver).
            let points = b0.len();
            for (v, &k) in rc.iter_mut().zip(b0.iter().chain(b1)) {
                *v = r[k];
            }
            let (r0, r1) = rc.split_at(points);
            let (z0, z1) = zc.split_at_mut(points);
            m.apply_two([r0, r1], [z0, z1]);
            for (v, &k) in zc.iter().zip(b0.iter().chain(b1)) {
                z[k] = *v;
            }
        } else {
            self.apply_each(rc, zc, r, z);
        }
        for &(k, inv) in &self.others {
            z[k] = inv * r[k];
        }
    }
}

impl ComponentBlockPreconditioner {
    /// The scalar solve on each component in turn.
    fn apply_each(&self, rc: &mut [f64], zc: &mut [f64], r: &[f64], z: &mut [f64]) {
        let points = self.blocks[0].len();
        let (rc, zc) = (&mut rc[..points], &mut zc[..points]);
        for b in &self.blocks {
            for (v, &k) in rc.iter_mut().zip(b) {
                *v = r[k];
            }
            self.scalar.apply(rc, zc);
            for (v, &k) in zc.iter().zip(b) {
                z[k] = *v;
            }
        }
    }
}
