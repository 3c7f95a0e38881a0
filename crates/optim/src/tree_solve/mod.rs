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

#[cfg(test)]
mod tests;

use std::ops::Range;

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use rayon::prelude::*;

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

    /// x ← (LLᵀ)⁻¹ x for the factor `l` (faer's supernodal values) of the permuted matrix:
    /// x is in the factor's (permuted) order.
    pub(crate) fn solve<T: Scalar>(&self, l: &[T], x: &mut [T]) {
        assert_eq!(x.len(), self.top_slot.len());
        assert_eq!(l.len(), *self.value_ptr.last().unwrap_or(&0));
        let n_top = self.top_columns.len();
        let shared = SharedSlice::new(x);

        // Forward, below the top: each task's own unknowns are disjoint from every other
        // task's, and its updates of the top go to its own buffer.
        let buffers: Vec<Vec<T>> = self
            .tasks
            .par_iter()
            .map(|task| {
                let mut buffer = vec![T::default(); n_top];
                with_avx2(
                    #[inline(always)]
                    || self.task_forward(task, l, &shared, &mut buffer),
                );
                buffer
            })
            .collect();
        let x = shared.into_inner();
        for buffer in &buffers {
            for (&c, &b) in self.top_columns.iter().zip(buffer) {
                x[c] = x[c] - b;
            }
        }
        drop(buffers);
        // The top, one supernode after another, each split by rows (forward) or columns
        // (backward) over the pool.
        let mut y = Vec::new();
        for &s in &self.top {
            self.top_forward(s, l, x, &mut y);
        }
        for &s in self.top.iter().rev() {
            self.top_backward(s, l, x, &mut y);
        }
        // Backward below the top: the tasks read top unknowns and write only their own.
        let shared = SharedSlice::new(x);
        self.tasks.par_iter().for_each(|task| {
            with_avx2(
                #[inline(always)]
                || self.task_backward(task, l, &shared),
            );
        });
    }

    #[inline(always)]
    fn task_forward<T: Scalar>(
        &self,
        task: &[(Range<usize>, usize)],
        l: &[T],
        x: &SharedSlice<T>,
        buffer: &mut [T],
    ) {
        let mut scratch = vec![T::default(); self.max_rows];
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
    ) {
        let mut scratch = vec![T::default(); self.max_rows];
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
    fn top_forward<T: Scalar>(&self, s: usize, l: &[T], x: &mut [T], y: &mut Vec<T>) {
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
            let row_block = block_len(tail.len(), 64);
            tail.par_chunks_mut(row_block)
                .enumerate()
                .for_each(|(b, part)| {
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
                                    *p = (((*p - a[0][i] * x[0]) - a[1][i] * x[1])
                                        - a[2][i] * x[2])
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
    fn top_backward<T: Scalar>(&self, s: usize, l: &[T], x: &mut [T], y: &mut Vec<T>) {
        let (c0, w, rows, ld, values) = self.supernode(s, l);
        y.clear();
        y.extend_from_slice(&x[c0..c0 + w]);
        y.extend(rows.iter().map(|&r| x[r as usize]));
        for j0 in (0..w).step_by(PANEL).rev() {
            let j1 = (j0 + PANEL).min(w);
            let (head, tail) = y.split_at_mut(j1);
            let tail = &*tail;
            let column_block = block_len(j1 - j0, 4);
            head[j0..j1]
                .par_chunks_mut(column_block)
                .enumerate()
                .for_each(|(b, part)| {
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
/// `len` items in one block per thread of the pool, each at least `min` long: the longest
/// contiguous runs (the blocks do not change any sum, so the bits do not depend on them).
fn block_len(len: usize, min: usize) -> usize {
    len.div_ceil(rayon::current_num_threads()).max(min)
}

/// The diagonal block's columns `cols` of L y = b, in place on y (y indexed like the block's
/// rows); the block's rows below `cols` are updated within `y`.
#[inline(always)]
fn lower_solve<T: Scalar>(values: &[T], ld: usize, cols: Range<usize>, y: &mut [T]) {
    let end = cols.end;
    for j in cols {
        let column = &values[j * ld..j * ld + end];
        let yj = y[j] / column[j];
        y[j] = yj;
        axpy_neg(&mut y[j + 1..end], &column[j + 1..end], yj);
    }
}

/// The diagonal block's columns `cols` of Lᵀ x = y, in place, from the last; y's entries
/// after `cols` (up to its end) are final.
#[inline(always)]
fn upper_solve<T: Scalar>(values: &[T], ld: usize, cols: Range<usize>, y: &mut [T]) {
    let end = cols.end;
    for j in cols.rev() {
        let column = &values[j * ld..j * ld + end];
        y[j] = (y[j] - dot(&column[j + 1..end], &y[j + 1..end])) / column[j];
    }
}

/// tmp ← tmp + L_below x_s (L_below: rows w.. of the w columns), four columns per pass over
/// tmp; each entry sums its terms in column order, as one column per pass would.
#[inline(always)]
fn product_below<T: Scalar>(values: &[T], ld: usize, w: usize, xs: &[T], tmp: &mut [T]) {
    let m = tmp.len();
    let below = |j: usize| &values[j * ld + w..j * ld + w + m];
    let mut j = 0;
    while j + 4 <= w {
        let (a0, a1, a2, a3) = (below(j), below(j + 1), below(j + 2), below(j + 3));
        let (x0, x1, x2, x3) = (xs[j], xs[j + 1], xs[j + 2], xs[j + 3]);
        for i in 0..m {
            tmp[i] = (((tmp[i] + a0[i] * x0) + a1[i] * x1) + a2[i] * x2) + a3[i] * x3;
        }
        j += 4;
    }
    for (j, &xj) in xs.iter().enumerate().skip(j) {
        for (t, &ai) in tmp.iter_mut().zip(below(j)) {
            *t = *t + ai * xj;
        }
    }
}

/// x_s ← x_s − L_belowᵀ tmp.
#[inline(always)]
fn transposed_product_below<T: Scalar>(values: &[T], ld: usize, w: usize, tmp: &[T], xs: &mut [T]) {
    let m = tmp.len();
    let below = |j: usize| &values[j * ld + w..j * ld + w + m];
    for (j, xj) in xs.iter_mut().enumerate().take(w) {
        *xj = *xj - dot(below(j), tmp);
    }
}

/// y ← y − a x.
#[inline(always)]
fn axpy_neg<T: Scalar>(y: &mut [T], a: &[T], x: T) {
    for (yi, &ai) in y.iter_mut().zip(a) {
        *yi = *yi - ai * x;
    }
}

/// Runs f in a build for AVX2 where the processor has it (f must be `#[inline(always)]` to
/// be compiled into it). The two builds do the same operations in the same order: the same
/// bits.
#[inline(always)]
fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2.
            return unsafe { avx2(f) };
        }
    }
    f()
}

/// Σ a_i b_i in eight interleaved partial sums (a fixed order, and one the compiler can keep
/// in vector registers).
#[inline(always)]
fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
    const L: usize = 8;
    let mut acc = [T::default(); L];
    let (a8, a_rest) = a.split_at(a.len() / L * L);
    let (b8, b_rest) = b.split_at(a8.len());
    for (a, b) in a8.chunks_exact(L).zip(b8.chunks_exact(L)) {
        for k in 0..L {
            acc[k] = acc[k] + a[k] * b[k];
        }
    }
    let mut sum = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (&a, &b) in a_rest.iter().zip(b_rest) {
        sum = sum + a * b;
    }
    sum
}

/// The two types a factor is applied in.
pub(crate) trait Scalar:
    Copy
    + Default
    + Send
    + Sync
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
}
impl Scalar for f32 {}
impl Scalar for f64 {}

/// x shared between the tasks of one solve, each touching only its own entries (the callers'
/// safety arguments say which).
struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: access goes through the unsafe methods below, whose callers guarantee that no
// entry is written by one thread while another reads or writes it.
unsafe impl<T: Send> Sync for SharedSlice<'_, T> {}

impl<'a, T: Copy> SharedSlice<'a, T> {
    fn new(x: &'a mut [T]) -> Self {
        Self {
            ptr: x.as_mut_ptr(),
            len: x.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    fn into_inner(self) -> &'a mut [T] {
        // SAFETY: built from a &'a mut [T] of this length, and self is consumed.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }

    /// # Safety
    /// No other thread writes entry i meanwhile.
    unsafe fn get(&self, i: usize) -> T {
        assert!(i < self.len);
        // SAFETY: in bounds; no concurrent write (the caller).
        unsafe { *self.ptr.add(i) }
    }

    /// x_i ← x_i − v.
    ///
    /// # Safety
    /// No other thread reads or writes entry i meanwhile.
    unsafe fn sub(&self, i: usize, v: T)
    where
        T: std::ops::Sub<Output = T>,
    {
        assert!(i < self.len);
        // SAFETY: in bounds; exclusive (the caller).
        unsafe { *self.ptr.add(i) = *self.ptr.add(i) - v };
    }

    /// # Safety
    /// No other thread reads or writes entries start..start + len meanwhile, and the caller
    /// does not hold another reference to them.
    #[allow(clippy::mut_from_ref)]
    unsafe fn range_mut(&self, start: usize, len: usize) -> &mut [T] {
        assert!(start + len <= self.len);
        // SAFETY: in bounds; exclusive (the caller).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
    }
}
