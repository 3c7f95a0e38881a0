//! x ← (LLᵀ)⁻¹ x on faer's supernodal Cholesky factor, with disjoint subtrees of the
//! elimination tree solved in parallel.
//!
//! Why: a run of the P2 tether pair spends most of its time in this solve
//! (docs/perf/from-source.md), and faer's solve is serial. Supernodes in different subtrees
//! of the elimination tree touch different unknowns, except where they update common
//! ancestors. So the supernodes are split once, from the factor's structure alone, into
//! - **tasks**: groups of whole subtrees, each small enough to balance, solved concurrently;
//! - **the top**: the supernodes above them (the largest separators), solved serially.
//!
//! In the forward solve a task writes its updates of top unknowns into a buffer of its own; the
//! buffers are subtracted in task order before the top is solved. The split does not depend on
//! the number of threads and every sum has a fixed order, so the result has the same bits on
//! any pool. In the backward solve the top goes first and the tasks only read it.
//!
//! Every buffer a solve writes is in a [`TreeScratch`] made once per factor, so a solve
//! allocates nothing; with [`Parallelism::Serial`] it runs on the calling thread alone.

mod kernels;
#[cfg(test)]
mod tests;

use std::ops::Range;

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use rayon::prelude::*;

use crate::parallelism::Parallelism;
pub(crate) use kernels::Scalar;
use kernels::{
    SharedSlice, axpy_neg, dot, lower_solve, product_below, transposed_product_below, upper_solve,
    with_avx2,
};

/// A subtree is cut into the top when its work exceeds this fraction of the whole factor's.
const SPLIT_FRACTION: f64 = 1.0 / 32.0;
/// The subtrees below the top are packed into this many tasks of about equal work.
const TASKS: usize = 16;

/// The factor's structure as the solve reads it (row indices as u32: half faer's bytes, and
/// they are read on every apply), and the split into tasks and top.
pub(crate) struct TreeSolve {
    /// First column of each supernode, and the end of the last.
    begin: Vec<usize>,
    /// Supernode s's rows below its diagonal block are `rows[row_ptr[s]..row_ptr[s + 1]]`.
    row_ptr: Vec<usize>,
    rows: Vec<u32>,
    /// Supernode s's values start at `value_ptr[s]`: column-major, (width + rows) × width.
    value_ptr: Vec<usize>,
    /// Each task: ranges of supernodes, each range whole subtrees in postorder, with the
    /// column that ends it (rows from there on belong to the top).
    tasks: Vec<Vec<(Range<usize>, usize)>>,
    /// Supernodes in no task, in factor order.
    top: Vec<usize>,
    /// The top columns, and each column's place among them (`u32::MAX` if not top).
    top_columns: Vec<usize>,
    top_slot: Vec<u32>,
    /// The longest row list of a supernode: the scratch each task needs.
    max_rows: usize,
    split: SolveSplit,
}

/// What a split gives: shares of the factor's work in the top and in the largest task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveSplit {
    pub tasks: usize,
    pub top_share: f64,
    pub largest_task_share: f64,
}

impl TreeSolve {
    /// The split of `symbolic`'s supernodes; `None` if the supernodes are not in a postorder
    /// of the elimination tree (faer orders them so) or the indices do not fit in u32.
    pub(crate) fn new(symbolic: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let n = symbolic.nrows();
        let ns = symbolic.n_supernodes();
        if n >= u32::MAX as usize {
            return None;
        }
        let mut begin: Vec<usize> = symbolic.supernode_begin().to_vec();
        begin.push(n);
        let mut row_ptr = Vec::with_capacity(ns + 1);
        let mut rows = Vec::new();
        row_ptr.push(0);
        for s in 0..ns {
            rows.extend(symbolic.supernode(s).pattern().iter().map(|&r| r as u32));
            row_ptr.push(rows.len());
        }
        // What the tasks' disjointness rests on: each supernode's rows below it increase and
        // lie after its own columns (faer builds them so; checked, not assumed).
        let rows_ordered = (0..ns).all(|s| {
            let below = &rows[row_ptr[s]..row_ptr[s + 1]];
            below.windows(2).all(|p| p[0] < p[1])
                && below.first().is_none_or(|&r| r as usize >= begin[s + 1])
        });
        if !rows_ordered {
            return None;
        }
        let value_ptr: Vec<usize> = symbolic.col_ptr_for_val().to_vec();
        let mut supernode_of = vec![0usize; n];
        for s in 0..ns {
            supernode_of[begin[s]..begin[s + 1]].fill(s);
        }

        // The elimination tree over supernodes: the parent holds the first row below.
        let parent: Vec<Option<usize>> = (0..ns)
            .map(|s| {
                rows[row_ptr[s]..row_ptr[s + 1]]
                    .first()
                    .map(|&r| supernode_of[r as usize])
            })
            .collect();
        let work: Vec<f64> = (0..ns)
            .map(|s| (value_ptr[s + 1] - value_ptr[s] + row_ptr[s + 1] - row_ptr[s]) as f64)
            .collect();
        let mut subtree_work = work.clone();
        let mut first = (0..ns).collect::<Vec<_>>();
        let mut size = vec![1usize; ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                if p <= s {
                    return None;
                }
                subtree_work[p] += subtree_work[s];
                first[p] = first[p].min(first[s]);
                size[p] += size[s];
            }
        }
        if (0..ns).any(|s| first[s] + size[s] != s + 1) {
            return None;
        }

        let total: f64 = work.iter().sum();
        let limit = total * SPLIT_FRACTION;
        let is_top: Vec<bool> = subtree_work.iter().map(|&w| w > limit).collect();
        let top: Vec<usize> = (0..ns).filter(|&s| is_top[s]).collect();
        // The largest subtrees below the top, in factor order.
        let mut roots: Vec<usize> = (0..ns)
            .filter(|&s| !is_top[s] && parent[s].is_none_or(|p| is_top[p]))
            .collect();
        roots.sort_by_key(|&s| first[s]);
        let below: f64 = roots.iter().map(|&s| subtree_work[s]).sum();
        let target = below / TASKS as f64;
        let mut tasks: Vec<Vec<(Range<usize>, usize)>> = Vec::new();
        let mut largest_task: f64 = 0.0;
        let mut current = Vec::new();
        let mut current_work = 0.0;
        for &s in &roots {
            current.push((first[s]..s + 1, begin[s + 1]));
            current_work += subtree_work[s];
            if current_work >= target {
                tasks.push(std::mem::take(&mut current));
                largest_task = largest_task.max(current_work);
                current_work = 0.0;
            }
        }
        if !current.is_empty() {
            tasks.push(current);
            largest_task = largest_task.max(current_work);
        }
        let split = SolveSplit {
            tasks: tasks.len(),
            top_share: top.iter().map(|&s| work[s]).sum::<f64>() / total,
            largest_task_share: largest_task / total,
        };

        let top_columns: Vec<usize> = top.iter().flat_map(|&s| begin[s]..begin[s + 1]).collect();
        let mut top_slot = vec![u32::MAX; n];
        for (k, &c) in top_columns.iter().enumerate() {
            top_slot[c] = k as u32;
        }
        let max_rows = (0..ns)
            .map(|s| row_ptr[s + 1] - row_ptr[s])
            .max()
            .unwrap_or(0);
        Some(Self {
            begin,
            row_ptr,
            rows,
            value_ptr,
            tasks,
            top,
            top_columns,
            top_slot,
            max_rows,
            split,
        })
    }

    /// How the work is shared between the top and the tasks.
    pub(crate) fn split(&self) -> SolveSplit {
        self.split
    }

    /// The buffers a solve of this factor writes, in type T.
    pub(crate) fn scratch<T: Scalar>(&self) -> TreeScratch<T> {
        let max_top_ld = self
            .top
            .iter()
            .map(|&s| self.begin[s + 1] - self.begin[s] + self.row_ptr[s + 1] - self.row_ptr[s])
            .max()
            .unwrap_or(0);
        let (top_stride, rows_stride) = self.strides();
        TreeScratch {
            buffers: vec![T::default(); self.tasks.len() * top_stride],
            task_rows: vec![T::default(); self.tasks.len() * rows_stride],
            y: Vec::with_capacity(max_top_ld),
        }
    }

    /// Each task's share of [`TreeScratch::buffers`] and of [`TreeScratch::task_rows`] (at
    /// least 1, as chunks must be).
    fn strides(&self) -> (usize, usize) {
        (self.top_columns.len().max(1), self.max_rows.max(1))
    }

    /// x ← (LLᵀ)⁻¹ x for the factor `l` (faer's supernodal values) of the permuted matrix:
    /// x is in the factor's (permuted) order. `scratch` is this factor's
    /// ([`Self::scratch`]); on [`Parallelism::Serial`] the tasks and the top's blocks run on
    /// the calling thread, in the same order of sums (the same bits).
    pub(crate) fn solve<T: Scalar>(
        &self,
        l: &[T],
        x: &mut [T],
        scratch: &mut TreeScratch<T>,
        parallelism: Parallelism,
    ) {
        assert_eq!(x.len(), self.top_slot.len());
        assert_eq!(l.len(), *self.value_ptr.last().unwrap_or(&0));
        let (top_stride, rows_stride) = self.strides();
        assert_eq!(scratch.buffers.len(), self.tasks.len() * top_stride);
        assert_eq!(scratch.task_rows.len(), self.tasks.len() * rows_stride);
        let TreeScratch {
            buffers,
            task_rows,
            y,
        } = scratch;
        let shared = SharedSlice::new(x);

        // Forward, below the top: each task's own unknowns are disjoint from every other
        // task's, and its updates of the top go to its own buffer.
        let forward = |((task, buffer), rows): ((&Vec<_>, &mut [T]), &mut [T])| {
            buffer.fill(T::default());
            with_avx2(
                #[inline(always)]
                || self.task_forward(task, l, &shared, buffer, rows),
            );
        };
        match parallelism {
            Parallelism::Rayon => self
                .tasks
                .par_iter()
                .zip(buffers.par_chunks_mut(top_stride))
                .zip(task_rows.par_chunks_mut(rows_stride))
                .for_each(forward),
            Parallelism::Serial => self
                .tasks
                .iter()
                .zip(buffers.chunks_mut(top_stride))
                .zip(task_rows.chunks_mut(rows_stride))
                .for_each(forward),
        }
        let x = shared.into_inner();
        for buffer in buffers.chunks(top_stride) {
            for (&c, &b) in self.top_columns.iter().zip(buffer) {
                x[c] = x[c] - b;
            }
        }
        // The top, one supernode after another, each split by rows (forward) or columns
        // (backward) over the pool.
        for &s in &self.top {
            self.top_forward(s, l, x, y, parallelism);
        }
        for &s in self.top.iter().rev() {
            self.top_backward(s, l, x, y, parallelism);
        }
        // Backward below the top: the tasks read top unknowns and write only their own.
        let shared = SharedSlice::new(x);
        let backward = |(task, rows): (&Vec<_>, &mut [T])| {
            with_avx2(
                #[inline(always)]
                || self.task_backward(task, l, &shared, rows),
            );
        };
        match parallelism {
            Parallelism::Rayon => self
                .tasks
                .par_iter()
                .zip(task_rows.par_chunks_mut(rows_stride))
                .for_each(backward),
            Parallelism::Serial => self
                .tasks
                .iter()
                .zip(task_rows.chunks_mut(rows_stride))
                .for_each(backward),
        }
    }

    #[inline(always)]
    fn task_forward<T: Scalar>(
        &self,
        task: &[(Range<usize>, usize)],
        l: &[T],
        x: &SharedSlice<T>,
        buffer: &mut [T],
        scratch: &mut [T],
    ) {
        for (range, end_column) in task {
            for s in range.clone() {
                let (c0, w, rows, ld, values) = self.supernode(s, l);
                // SAFETY: s belongs to this task, so its columns, and the rows below it
                // that are < end_column, are this task's unknowns, which no other task
                // reads or writes; rows ≥ end_column are the top's, written to `buffer`.
                let xs = unsafe { x.range_mut(c0, w) };
                lower_solve(values, ld, 0..w, xs);
                let tmp = &mut scratch[..rows.len()];
                tmp.fill(T::default());
                product_below(values, ld, w, xs, tmp);
                let own = rows.partition_point(|&r| (r as usize) < *end_column);
                for (&r, &t) in rows[..own].iter().zip(&tmp[..own]) {
                    // SAFETY: as above.
                    unsafe { x.sub(r as usize, t) };
                }
                for (&r, &t) in rows[own..].iter().zip(&tmp[own..]) {
                    let k = self.top_slot[r as usize] as usize;
                    buffer[k] = buffer[k] + t;
                }
            }
        }
    }

    #[inline(always)]
    fn task_backward<T: Scalar>(
        &self,
        task: &[(Range<usize>, usize)],
        l: &[T],
        x: &SharedSlice<T>,
        scratch: &mut [T],
    ) {
        for (range, _) in task.iter().rev() {
            for s in range.clone().rev() {
                let (c0, w, rows, ld, values) = self.supernode(s, l);
                let tmp = &mut scratch[..rows.len()];
                for (t, &r) in tmp.iter_mut().zip(rows) {
                    // SAFETY: the rows below s are this task's, written earlier in this loop,
                    // or the top's, which no task writes.
                    *t = unsafe { x.get(r as usize) };
                }
                // SAFETY: s's columns are this task's alone.
                let xs = unsafe { x.range_mut(c0, w) };
                transposed_product_below(values, ld, w, tmp, xs);
                upper_solve(values, ld, 0..w, xs);
            }
        }
    }

    /// Supernode s of L y = b for a top supernode, by panels of columns: each panel's
    /// triangle serially, then its product with the rows below it on the pool, in row blocks.
    /// `y` is the supernode's columns then, negated, its updates of the rows below.
    fn top_forward<T: Scalar>(
        &self,
        s: usize,
        l: &[T],
        x: &mut [T],
        y: &mut Vec<T>,
        parallelism: Parallelism,
    ) {
        let (c0, w, rows, ld, values) = self.supernode(s, l);
        y.clear();
        y.extend_from_slice(&x[c0..c0 + w]);
        y.resize(ld, T::default());
        for j0 in (0..w).step_by(PANEL) {
            let j1 = (j0 + PANEL).min(w);
            with_avx2(
                #[inline(always)]
                || lower_solve(values, ld, j0..j1, &mut y[..j1]),
            );
            let (head, tail) = y.split_at_mut(j1);
            let panel = &head[j0..j1];
            let row_block = block_len(tail.len(), 64, parallelism);
            for_each_block(parallelism, tail, row_block, |b, part| {
                let r0 = j1 + b * row_block;
                with_avx2(
                    #[inline(always)]
                    || {
                        let len = part.len();
                        let column = |k: usize| {
                            let start = (j0 + k) * ld + r0;
                            &values[start..start + len]
                        };
                        let mut k = 0;
                        while k + 4 <= panel.len() {
                            let a = [column(k), column(k + 1), column(k + 2), column(k + 3)];
                            let x = [panel[k], panel[k + 1], panel[k + 2], panel[k + 3]];
                            for (i, p) in part.iter_mut().enumerate() {
                                *p = (((*p - a[0][i] * x[0]) - a[1][i] * x[1]) - a[2][i] * x[2])
                                    - a[3][i] * x[3];
                            }
                            k += 4;
                        }
                        for (k, &yj) in panel.iter().enumerate().skip(k) {
                            axpy_neg(part, column(k), yj);
                        }
                    },
                );
            });
        }
        x[c0..c0 + w].copy_from_slice(&y[..w]);
        for (&r, &v) in rows.iter().zip(&y[w..]) {
            x[r as usize] = x[r as usize] + v;
        }
    }

    /// Supernode s of Lᵀ x = y for a top supernode, by panels of columns from the last: the
    /// panel's products with the rows below it on the pool, in column blocks, then its
    /// triangle serially.
    fn top_backward<T: Scalar>(
        &self,
        s: usize,
        l: &[T],
        x: &mut [T],
        y: &mut Vec<T>,
        parallelism: Parallelism,
    ) {
        let (c0, w, rows, ld, values) = self.supernode(s, l);
        y.clear();
        y.extend_from_slice(&x[c0..c0 + w]);
        y.extend(rows.iter().map(|&r| x[r as usize]));
        for j0 in (0..w).step_by(PANEL).rev() {
            let j1 = (j0 + PANEL).min(w);
            let (head, tail) = y.split_at_mut(j1);
            let tail = &*tail;
            let column_block = block_len(j1 - j0, 4, parallelism);
            for_each_block(parallelism, &mut head[j0..j1], column_block, |b, part| {
                with_avx2(
                    #[inline(always)]
                    || {
                        for (k, yj) in part.iter_mut().enumerate() {
                            let j = j0 + b * column_block + k;
                            *yj = *yj - dot(&values[j * ld + j1..(j + 1) * ld], tail);
                        }
                    },
                );
            });
            with_avx2(
                #[inline(always)]
                || upper_solve(values, ld, j0..j1, &mut y[..j1]),
            );
        }
        x[c0..c0 + w].copy_from_slice(&y[..w]);
    }

    /// Supernode s: its first column, width, rows below its diagonal block, leading
    /// dimension and values.
    #[inline(always)]
    fn supernode<'l, T>(&self, s: usize, l: &'l [T]) -> (usize, usize, &[u32], usize, &'l [T]) {
        let (c0, c1) = (self.begin[s], self.begin[s + 1]);
        let rows = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
        let w = c1 - c0;
        (
            c0,
            w,
            rows,
            w + rows.len(),
            &l[self.value_ptr[s]..self.value_ptr[s + 1]],
        )
    }
}

/// Columns per panel of a top supernode: each panel's triangle is solved serially.
const PANEL: usize = 128;
/// `len` items in one block per thread of the pool (one block when serial), each at least
/// `min` long: the longest contiguous runs (the blocks do not change any sum, so the bits do
/// not depend on them).
fn block_len(len: usize, min: usize, parallelism: Parallelism) -> usize {
    let threads = match parallelism {
        Parallelism::Rayon => rayon::current_num_threads(),
        Parallelism::Serial => 1,
    };
    len.div_ceil(threads).max(min)
}

/// f(index, block) over the blocks of `block` items of `data`, on the pool or in order on
/// the calling thread.
fn for_each_block<T: Send>(
    parallelism: Parallelism,
    data: &mut [T],
    block: usize,
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    match parallelism {
        Parallelism::Rayon => data
            .par_chunks_mut(block)
            .enumerate()
            .for_each(|(b, part)| f(b, part)),
        Parallelism::Serial => data
            .chunks_mut(block)
            .enumerate()
            .for_each(|(b, part)| f(b, part)),
    }
}

/// What a solve writes besides x: each task's updates of the top and its rows below a
/// supernode (one stretch per task), and a top supernode's values.
pub(crate) struct TreeScratch<T> {
    buffers: Vec<T>,
    task_rows: Vec<T>,
    y: Vec<T>,
}
