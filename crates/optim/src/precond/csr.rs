//! Compressed sparse rows for the multigrid hierarchy and `SymmetricMatrix`: built from a lower triangle or from
//! rows, transposed, multiplied (Gustavson), applied by rows in parallel.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

use crate::parallelism::Parallelism;

/// Compressed sparse rows.
#[derive(Clone)]
pub(crate) struct Csr {
    pub(crate) ncols: usize,
    ptr: Vec<usize>,
    col: Vec<u32>,
    pub(crate) val: Vec<f64>,
}

impl Csr {
    pub(crate) fn nrows(&self) -> usize {
        self.ptr.len() - 1
    }

    pub(crate) fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.ptr[i], self.ptr[i + 1]);
        (&self.col[a..b], &self.val[a..b])
    }

    /// The symmetric matrix whose lower triangle is `lower` (compressed columns), both
    /// triangles stored, columns ascending in each row.
    pub(crate) fn from_lower(lower: &SparseColMat<usize, f64>) -> Self {
        let n = lower.nrows();
        let (cp, ri) = (lower.symbolic().col_ptr(), lower.symbolic().row_idx());
        let v = lower.val();
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for j in 0..n {
            for k in cp[j]..cp[j + 1] {
                let i = ri[k];
                if i >= j {
                    rows[i].push((j as u32, v[k]));
                    if i > j {
                        rows[j].push((i as u32, v[k]));
                    }
                }
            }
        }
        Self::from_rows(n, rows)
    }

    /// From unsorted rows; duplicates are summed in the order given.
    pub(crate) fn from_rows(ncols: usize, mut rows: Vec<Vec<(u32, f64)>>) -> Self {
        let mut ptr = Vec::with_capacity(rows.len() + 1);
        ptr.push(0);
        let mut col = Vec::new();
        let mut val = Vec::new();
        for r in &mut rows {
            r.sort_by_key(|&(c, _)| c);
            let start = col.len();
            for &(c, x) in r.iter() {
                if col.len() > start && *col.last().unwrap() == c {
                    *val.last_mut().unwrap() += x;
                } else {
                    col.push(c);
                    val.push(x);
                }
            }
            ptr.push(col.len());
        }
        Self {
            ncols,
            ptr,
            col,
            val,
        }
    }

    pub(crate) fn transpose(&self) -> Self {
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); self.ncols];
        for i in 0..self.nrows() {
            let (c, v) = self.row(i);
            for (&j, &x) in c.iter().zip(v) {
                rows[j as usize].push((i as u32, x));
            }
        }
        Self::from_rows(self.nrows(), rows)
    }

    /// self · b (Gustavson's row-by-row product with a dense accumulator).
    pub(crate) fn times(&self, b: &Csr) -> Self {
        let mut acc = vec![0.0; b.ncols];
        let mut seen = vec![false; b.ncols];
        let mut ptr = vec![0];
        let (mut col, mut val) = (Vec::new(), Vec::new());
        let mut touched: Vec<u32> = Vec::new();
        for i in 0..self.nrows() {
            let (ca, va) = self.row(i);
            for (&k, &x) in ca.iter().zip(va) {
                let (cb, vb) = b.row(k as usize);
                for (&j, &y) in cb.iter().zip(vb) {
                    if !seen[j as usize] {
                        seen[j as usize] = true;
                        touched.push(j);
                    }
                    acc[j as usize] += x * y;
                }
            }
            touched.sort_unstable();
            for &j in &touched {
                col.push(j);
                val.push(acc[j as usize]);
                acc[j as usize] = 0.0;
                seen[j as usize] = false;
            }
            touched.clear();
            ptr.push(col.len());
        }
        Self {
            ncols: b.ncols,
            ptr,
            col,
            val,
        }
    }

    /// out = self · v, rows in parallel.
    pub(crate) fn apply(&self, v: &[f64], out: &mut [f64], par: Parallelism) {
        let row = |(i, o): (usize, &mut f64)| {
            let (c, x) = self.row(i);
            *o = c.iter().zip(x).map(|(&j, &a)| a * v[j as usize]).sum();
        };
        match par {
            Parallelism::Rayon => out
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(row),
            Parallelism::Serial => out.iter_mut().enumerate().for_each(row),
        }
    }

    pub(crate) fn diagonal(&self) -> Vec<f64> {
        (0..self.nrows())
            .map(|i| {
                let (c, v) = self.row(i);
                c.iter()
                    .position(|&j| j as usize == i)
                    .map_or(0.0, |k| v[k])
            })
            .collect()
    }

    /// The lower triangle in compressed columns (of a symmetric matrix: row i's entries at
    /// columns ≤ i are column entries of the lower triangle, read as its transpose).
    pub(crate) fn lower(&self) -> SparseColMat<usize, f64> {
        // The upper triangle by rows is the lower triangle by columns.
        let n = self.nrows();
        let mut ptr = vec![0usize];
        let (mut idx, mut val) = (Vec::new(), Vec::new());
        for i in 0..n {
            let (c, v) = self.row(i);
            for (&j, &x) in c.iter().zip(v) {
                if j as usize >= i {
                    idx.push(j as usize);
                    val.push(x);
                }
            }
            ptr.push(idx.len());
        }
        SparseColMat::new(SymbolicSparseColMat::new_checked(n, n, ptr, None, idx), val)
    }
}
