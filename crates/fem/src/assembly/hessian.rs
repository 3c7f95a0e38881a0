//! Second derivatives of the whole functional: Hessian–vector products (matrix-free, on the
//! element driver), Hessian triplets and the sparse Hessian (serial, from cell-matrix
//! columns; meant for once-per-run preconditioners).

use energy::StrainEnergy;

use super::EnergyFunctional;
use super::driver::{Workspace, element_pass, gather_pass};
use crate::error::FemError;
use crate::space::Degree;

impl<S: StrainEnergy> EnergyFunctional<S> {
    fn bulk_hv(&self, x: &[f64], v: &[f64], cell: usize, out: &mut [f64]) {
        match self.degree {
            Degree::P1 => self.bulk_hv_kernel::<3>(x, v, cell, out),
            Degree::P2 => self.bulk_hv_kernel::<6>(x, v, cell, out),
        }
    }

    /// Calls `push(i, j, value)` for the entries of the spring and higher-gradient terms.
    fn boundary_and_gradient_terms(&self, x: &[f64], push: &mut dyn FnMut(usize, usize, f64)) {
        if let Some((springs, centres)) = self.centre_view() {
            springs.hessian(x, &self.dofs, &centres, push);
        }
        if let Some(h) = &self.higher_gradient {
            h.hessian(push);
        }
    }

    /// Writes H(x) v into `out`.
    pub fn hessian_vector(&self, x: &[f64], v: &[f64], out: &mut [f64], ws: &mut Workspace) {
        let (n, stride) = (self.cells.len(), self.cell_dofs.stride);
        element_pass(ws, n, stride, &|c, o| {
            self.bulk_hv(x, v, c, o);
            0.0
        });
        let n_free = self.dofs.n_free;
        gather_pass(ws, &self.cell_dofs, &mut out[..n_free]);
        out[n_free..].fill(0.0);
        self.boundary_and_gradient_terms(x, &mut |i, j, h| out[i] += h * v[j]);
    }

    /// The Hessian at x as (row, column, value) triplets over the unknowns (duplicates to be
    /// summed), both triangles.
    pub fn hessian_triplets(&self, x: &[f64]) -> Vec<(usize, usize, f64)> {
        let mut t = Vec::with_capacity(self.hessian_entries(false));
        self.push_hessian(x, false, &mut |i, j, v| t.push((i, j, v)));
        t
    }

    /// About how many entries [`Self::push_hessian`] pushes (an upper bound but for the few of
    /// the springs), so the triplet vectors are allocated once and not doubled as they grow.
    fn hessian_entries(&self, lower: bool) -> usize {
        let s = self.cell_dofs.stride;
        let k = self.higher_gradient.as_ref().map_or(0, |h| h.entries());
        let springs = 64 * self.particles().map_or(0, |p| p.particles.len()) * s;
        if lower {
            self.cells.len() * s * (s + 1) / 2 + k + self.dim() + springs
        } else {
            self.cells.len() * s * s + 2 * k + springs
        }
    }

    /// The lower triangle (row ≥ column) of the Hessian at x, duplicates summed, with every
    /// diagonal entry in the pattern (explicit zeros where the Hessian has none), as a faer
    /// column-compressed matrix: what a Cholesky factorisation reads. Only the lower triplets
    /// are ever held, and they are dropped once compressed: the memory peak of the
    /// preconditioner's set-up.
    pub fn hessian_lower_matrix(
        &self,
        x: &[f64],
    ) -> Result<faer::sparse::SparseColMat<usize, f64>, FemError> {
        use faer::sparse::Triplet;
        let n = self.dim();
        let mut t: Vec<Triplet<usize, usize, f64>> =
            Vec::with_capacity(n + self.hessian_entries(true));
        let mut has_diagonal = vec![false; n];
        self.push_hessian(x, true, &mut |i, j, v| {
            has_diagonal[i] |= i == j;
            t.push(Triplet::new(i, j, v))
        });
        // Explicit zeros only where a diagonal is missing: any extra triplet changes the order
        // in which faer sums the duplicates, and that round-off in the preconditioner was
        // enough to send the P1, ε = 0 tether pair to a metastable state without a tether.
        t.extend(
            (0..n)
                .filter(|&i| !has_diagonal[i])
                .map(|i| Triplet::new(i, i, 0.0)),
        );
        faer::sparse::SparseColMat::try_new_from_triplets(n, n, &t)
            .map_err(|e| FemError::SparseMatrix(format!("{e:?}")))
    }

    /// Calls `push(i, j, H_ij)` for the Hessian's entries (duplicates to be summed), only those
    /// with i ≥ j when `lower`.
    fn push_hessian(&self, x: &[f64], lower: bool, push: &mut dyn FnMut(usize, usize, f64)) {
        let mut e = vec![0.0; self.dim()];
        let mut col = vec![0.0; 12];
        for cell in 0..self.cells.len() {
            let dofs = self.cell_dofs.of(cell);
            // Column b of the cell matrix is the cell Hv with the unit vector of local dof b.
            for &db in dofs {
                let Some(b) = db.free() else { continue };
                e[b] = 1.0;
                self.bulk_hv(x, &e, cell, &mut col);
                e[b] = 0.0;
                for (a, &da) in dofs.iter().enumerate() {
                    if let Some(i) = da.free() {
                        if col[a] != 0.0 && (!lower || i >= b) {
                            push(i, b, col[a]);
                        }
                    }
                }
            }
        }
        self.boundary_and_gradient_terms(x, &mut |i, j, h| {
            if !lower || i >= j {
                push(i, j, h)
            }
        });
    }

    /// The Hessian at x as a faer sparse matrix (column-compressed, duplicates summed).
    pub fn hessian_matrix(
        &self,
        x: &[f64],
    ) -> Result<faer::sparse::SparseColMat<usize, f64>, FemError> {
        let t: Vec<faer::sparse::Triplet<usize, usize, f64>> = self
            .hessian_triplets(x)
            .into_iter()
            .map(|(i, j, v)| faer::sparse::Triplet::new(i, j, v))
            .collect();
        faer::sparse::SparseColMat::try_new_from_triplets(self.dim(), self.dim(), &t)
            .map_err(|e| FemError::SparseMatrix(format!("{e:?}")))
    }
}
