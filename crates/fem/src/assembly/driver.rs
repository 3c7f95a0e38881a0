//! The element loop every cell term runs on: fixed chunks of cells (in parallel with rayon,
//! or serially) write their local vectors into a per-cell buffer and their energies into
//! per-chunk partials; a second pass sums every free unknown's entries in cell order. Results
//! are therefore bitwise identical whatever the thread count. The buffer is the caller's
//! [`Workspace`], so nothing is allocated per evaluation and no lock is hidden inside.

use rayon::prelude::*;

use crate::dofs::CellDofs;

/// Cells per chunk of the element loop.
const CHUNK: usize = 1024;

/// Whether element loops run on the rayon pool or on the calling thread only (for example
/// inside a parallel sweep, where the points are the parallel work): optim's setting, which
/// the preconditioner's solves read too.
pub use optim::Parallelism;

/// Scratch space of evaluations: one local vector per cell, one energy per chunk, and two
/// values per node for the higher-gradient term. Made by
/// [`super::EnergyFunctional::workspace`] at the size the functional needs; one evaluation at
/// a time uses it.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub parallelism: Parallelism,
    cells: Vec<f64>,
    /// One energy per chunk, summed in chunk order.
    partials: Vec<f64>,
    /// Two values per node, and a product with them (the higher-gradient term's u and K u).
    nodal: Vec<f64>,
    nodal_product: Vec<f64>,
}

impl Workspace {
    pub(crate) fn with_len(parallelism: Parallelism, len: usize) -> Self {
        Self {
            parallelism,
            cells: vec![0.0; len],
            ..Default::default()
        }
    }

    /// The two nodal buffers at length `len`.
    pub(crate) fn nodal_buffers(&mut self, len: usize) -> (&mut [f64], &mut [f64]) {
        self.nodal.resize(len, 0.0);
        self.nodal_product.resize(len, 0.0);
        (&mut self.nodal, &mut self.nodal_product)
    }
}

/// Runs `kernel(first, locals)` over every chunk of cells into the workspace, `locals` being
/// the `stride` entries of each of the chunk's cells from cell `first`; returns the
/// chunk-ordered sum of the values it returns (each the chunk's sum in cell order).
pub(crate) fn element_pass(
    ws: &mut Workspace,
    n_cells: usize,
    stride: usize,
    kernel: &(dyn Fn(usize, &mut [f64]) -> f64 + Sync),
) -> f64 {
    ws.cells.resize(n_cells * stride, 0.0);
    let chunk_len = CHUNK * stride;
    let run = |(c, chunk): (usize, &mut [f64])| -> f64 { kernel(c * CHUNK, chunk) };
    let partials = &mut ws.partials;
    match ws.parallelism {
        Parallelism::Rayon => ws
            .cells
            .par_chunks_mut(chunk_len)
            .enumerate()
            .map(run)
            .collect_into_vec(partials),
        Parallelism::Serial => {
            partials.clear();
            partials.extend(ws.cells.chunks_mut(chunk_len).enumerate().map(run));
        }
    }
    partials.iter().sum()
}

/// Runs `f(index, chunk)` over the chunks of `len` items of `data`, on the rayon pool or on
/// the calling thread.
pub(crate) fn for_each_chunk<T: Send>(
    parallelism: Parallelism,
    data: &mut [T],
    len: usize,
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    match parallelism {
        Parallelism::Rayon => data
            .par_chunks_mut(len)
            .enumerate()
            .for_each(|(k, c)| f(k, c)),
        Parallelism::Serial => data.chunks_mut(len).enumerate().for_each(|(k, c)| f(k, c)),
    }
}

/// out[k] = Σ of free unknown k's entries in the workspace, for every k < out.len().
pub(crate) fn gather_pass(ws: &Workspace, dofs: &CellDofs, out: &mut [f64]) {
    let buffer = &ws.cells;
    let fill = |(k, o): (usize, &mut f64)| {
        let mut s = 0.0;
        for &pos in dofs.occurrences(k) {
            s += buffer[pos as usize];
        }
        *o = s;
    };
    match ws.parallelism {
        Parallelism::Rayon => out
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(fill),
        Parallelism::Serial => out.iter_mut().enumerate().for_each(fill),
    }
}
