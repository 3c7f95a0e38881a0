//! The dense kernels of the tree solve (triangles, products with the rows below, in fixed
//! orders of sums, in an AVX2 build where the processor has one) and the x its tasks share.

use std::ops::Range;

/// The diagonal block's columns `cols` of L y = b, in place on y (y indexed like the block's
/// rows); the block's rows below `cols` are updated within `y`.
#[inline(always)]
pub(super) fn lower_solve<T: Scalar>(values: &[T], ld: usize, cols: Range<usize>, y: &mut [T]) {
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
pub(super) fn upper_solve<T: Scalar>(values: &[T], ld: usize, cols: Range<usize>, y: &mut [T]) {
    let end = cols.end;
    for j in cols.rev() {
        let column = &values[j * ld..j * ld + end];
        y[j] = (y[j] - dot(&column[j + 1..end], &y[j + 1..end])) / column[j];
    }
}

/// tmp ← tmp + L_below x_s (L_below: rows w.. of the w columns), four columns per pass over
/// tmp; each entry sums its terms in column order, as one column per pass would.
#[inline(always)]
pub(super) fn product_below<T: Scalar>(values: &[T], ld: usize, w: usize, xs: &[T], tmp: &mut [T]) {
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
pub(super) fn transposed_product_below<T: Scalar>(
    values: &[T],
    ld: usize,
    w: usize,
    tmp: &[T],
    xs: &mut [T],
) {
    let m = tmp.len();
    let below = |j: usize| &values[j * ld + w..j * ld + w + m];
    for (j, xj) in xs.iter_mut().enumerate().take(w) {
        *xj = *xj - dot(below(j), tmp);
    }
}

/// y ← y − a x.
#[inline(always)]
pub(super) fn axpy_neg<T: Scalar>(y: &mut [T], a: &[T], x: T) {
    for (yi, &ai) in y.iter_mut().zip(a) {
        *yi = *yi - ai * x;
    }
}

/// Runs f in a build for AVX2 where the processor has it (f must be `#[inline(always)]` to
/// be compiled into it). The two builds do the same operations in the same order: the same
/// bits.
#[inline(always)]
pub(super) fn with_avx2<R>(f: impl FnOnce() -> R) -> R {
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
pub(super) fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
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
pub(super) struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: access goes through the unsafe methods below, whose callers guarantee that no
// entry is written by one thread while another reads or writes it.
unsafe impl<T: Send> Sync for SharedSlice<'_, T> {}

impl<'a, T: Copy> SharedSlice<'a, T> {
    pub(super) fn new(x: &'a mut [T]) -> Self {
        Self {
            ptr: x.as_mut_ptr(),
            len: x.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    pub(super) fn into_inner(self) -> &'a mut [T] {
        // SAFETY: built from a &'a mut [T] of this length, and self is consumed.
        unsafe { std::slice::from_raw_parts_mut(self.ptr, self.len) }
    }

    /// # Safety
    /// No other thread writes entry i meanwhile.
    pub(super) unsafe fn get(&self, i: usize) -> T {
        assert!(i < self.len);
        // SAFETY: in bounds; no concurrent write (the caller).
        unsafe { *self.ptr.add(i) }
    }

    /// x_i ← x_i − v.
    ///
    /// # Safety
    /// No other thread reads or writes entry i meanwhile.
    pub(super) unsafe fn sub(&self, i: usize, v: T)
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
    pub(super) unsafe fn range_mut(&self, start: usize, len: usize) -> &mut [T] {
        assert!(start + len <= self.len);
        // SAFETY: in bounds; exclusive (the caller).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
    }
}
