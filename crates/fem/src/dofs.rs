//! The dof layer: which displacement dofs are free unknowns and which are prescribed
//! ([`DofMap`]), and the packed per-cell dof table every energy term reads ([`CellDofs`]).
//!
//! Displacement dofs are interleaved, dof = 2·node + component. A dof of a cell is stored as a
//! [`DofRef`]: the index of a free unknown, or a reference to a prescribed value, so kernels
//! read either with one branch and no lookup table.

use crate::error::FemError;
use crate::geometry::Point;
use crate::space::Space;

/// Where each displacement dof goes: a free unknown or a prescribed value.
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    /// For each dof: `Some(k)` = free unknown k, `None` = fixed.
    pub free_index: Vec<Option<usize>>,
    /// Prescribed values of every dof (read only where fixed).
    pub fixed_values: Vec<f64>,
    pub n_free: usize,
}

impl DofMap {
    /// Every dof free.
    pub fn all_free(space: &Space) -> Self {
        let n = space.n_dofs();
        Self {
            free_index: (0..n).map(Some).collect(),
            fixed_values: vec![0.0; n],
            n_free: n,
        }
    }

    /// Fixes both components of every node in `nodes` to `value(node position)`.
    pub fn fix_nodes(&mut self, space: &Space, nodes: &[usize], value: impl Fn(Point) -> [f64; 2]) {
        for &n in nodes {
            self.fix_node(n, value(space.nodes[n]));
        }
        self.renumber();
    }

    /// Holds both components of every node in `nodes` at its displacement in `u` (two entries
    /// per node): a region frozen in a computed state while the rest relaxes.
    pub fn hold_nodes(&mut self, nodes: &[usize], u: &[f64]) {
        for &n in nodes {
            self.fix_node(n, [u[2 * n], u[2 * n + 1]]);
        }
        self.renumber();
    }

    /// Both components of node `n` prescribed at `v` (the numbering is renewed by the caller).
    fn fix_node(&mut self, n: usize, v: [f64; 2]) {
        for c in 0..2 {
            self.free_index[2 * n + c] = None;
            self.fixed_values[2 * n + c] = v[c];
        }
    }

    /// Fixes displacement component `component` (0 = x, 1 = y) of every node in `nodes` to
    /// `value(node position)`, leaving the other component as it was (a roller).
    pub fn fix_component(
        &mut self,
        space: &Space,
        nodes: &[usize],
        component: usize,
        value: impl Fn(Point) -> f64,
    ) {
        assert!(component < 2, "a displacement has components 0 and 1");
        for &n in nodes {
            let d = 2 * n + component;
            self.free_index[d] = None;
            self.fixed_values[d] = value(space.nodes[n]);
        }
        self.renumber();
    }

    fn renumber(&mut self) {
        let mut k = 0;
        for slot in self.free_index.iter_mut() {
            if slot.is_some() {
                *slot = Some(k);
                k += 1;
            }
        }
        self.n_free = k;
    }

    /// The full displacement vector for free values `x` (length ≥ n_free; extra entries ignored).
    pub fn expand(&self, x: &[f64]) -> Vec<f64> {
        self.free_index
            .iter()
            .zip(&self.fixed_values)
            .map(|(f, &v)| f.map_or(v, |k| x[k]))
            .collect()
    }

    /// The free values of a full displacement vector.
    pub fn restrict(&self, u: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.n_free];
        for (d, f) in self.free_index.iter().enumerate() {
            if let Some(k) = f {
                x[*k] = u[d];
            }
        }
        x
    }

    pub fn check(&self, space: &Space) -> Result<(), FemError> {
        if self.free_index.len() != space.n_dofs() {
            return Err(FemError::DofCount {
                dof_map: self.free_index.len(),
                space: space.n_dofs(),
            });
        }
        Ok(())
    }

    /// The reference of dof `dof`.
    #[inline]
    pub(crate) fn dof_ref(&self, dof: usize) -> DofRef {
        match self.free_index[dof] {
            Some(k) => DofRef(k as i64),
            None => DofRef(-1 - dof as i64),
        }
    }

    /// The value of a dof reference: x[k] for a free unknown, the prescribed value otherwise.
    #[inline]
    pub(crate) fn value(&self, x: &[f64], d: DofRef) -> f64 {
        if d.0 >= 0 {
            x[d.0 as usize]
        } else {
            self.fixed_values[(-1 - d.0) as usize]
        }
    }
}

/// A dof as a kernel sees it: free unknown k (stored as k ≥ 0) or prescribed dof d (stored as
/// −1 − d). Two free dofs order as their unknowns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub(crate) struct DofRef(i64);

impl DofRef {
    /// The stored value, for hashing a dof table.
    #[inline]
    pub(crate) fn key(self) -> u64 {
        self.0 as u64
    }

    /// The index of the free unknown, if it is one.
    #[inline]
    pub(crate) fn free(self) -> Option<usize> {
        (self.0 >= 0).then_some(self.0 as usize)
    }
}

/// The dofs of every cell, packed (2 × nodes per cell, in the `Tri6` node order, components
/// interleaved), and for each free unknown the positions in that table where it occurs, in cell
/// order: the gather lists that make sums over cells deterministic.
pub(crate) struct CellDofs {
    pub stride: usize,
    pub refs: Vec<DofRef>,
    gather_start: Vec<usize>,
    gather: Vec<u32>,
}

impl CellDofs {
    pub(crate) fn new(space: &Space, dofs: &DofMap) -> Self {
        let npc = space.degree.nodes_per_cell();
        let stride = 2 * npc;
        let mut refs = Vec::with_capacity(space.cell_nodes.len() * stride);
        for nodes in &space.cell_nodes {
            for &n in nodes.iter().take(npc) {
                for c in 0..2 {
                    refs.push(dofs.dof_ref(2 * n + c));
                }
            }
        }
        let mut counts = vec![0usize; dofs.n_free + 1];
        for d in &refs {
            if let Some(k) = d.free() {
                counts[k + 1] += 1;
            }
        }
        for k in 0..dofs.n_free {
            counts[k + 1] += counts[k];
        }
        let gather_start = counts.clone();
        let mut fill = counts;
        let mut gather = vec![0u32; *gather_start.last().unwrap()];
        for (pos, d) in refs.iter().enumerate() {
            if let Some(k) = d.free() {
                gather[fill[k]] = pos as u32;
                fill[k] += 1;
            }
        }
        Self {
            stride,
            refs,
            gather_start,
            gather,
        }
    }

    /// The dof references of cell `cell`.
    #[inline]
    pub(crate) fn of(&self, cell: usize) -> &[DofRef] {
        &self.refs[cell * self.stride..(cell + 1) * self.stride]
    }

    /// The dof references of cell `cell` of a space with N nodes per cell (= stride / 2): the
    /// length is a constant, so kernels' loops over it unroll and need no bounds checks.
    #[inline]
    pub(crate) fn of_cell<const N: usize>(&self, cell: usize) -> &[DofRef] {
        &self.refs[cell * 2 * N..(cell + 1) * 2 * N]
    }

    /// The positions in a per-cell buffer where free unknown k occurs.
    #[inline]
    pub(crate) fn occurrences(&self, k: usize) -> &[u32] {
        &self.gather[self.gather_start[k]..self.gather_start[k + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Degree, Geometry, MeshSizing, mesh_geometry};

    /// Held nodes keep the values they were held at for any unknowns, the other dofs stay
    /// free and keep their order, and a prescribed boundary stays prescribed.
    #[test]
    fn held_nodes_keep_their_displacement_and_the_rest_stay_free() {
        let mesh = mesh_geometry(
            &Geometry::rectangle([0.0, 0.0], [1.0, 1.0]),
            &MeshSizing::uniform(0.25),
        )
        .unwrap();
        let space = Space::new(&mesh, Degree::P2);
        let n = space.n_dofs();
        let u: Vec<f64> = (0..n).map(|d| 0.01 * d as f64 + 0.5).collect();
        let mut dofs = DofMap::all_free(&space);
        dofs.fix_nodes(&space, &[0], |_| [0.0, 0.0]);
        let held = [3, 7, 8];
        dofs.hold_nodes(&held, &u);
        assert_eq!(dofs.n_free, n - 2 * (1 + held.len()));
        let x: Vec<f64> = (0..dofs.n_free).map(|k| -(k as f64)).collect();
        let full = dofs.expand(&x);
        for &h in &held {
            assert_eq!(full[2 * h..2 * h + 2], u[2 * h..2 * h + 2]);
        }
        assert_eq!(full[..2], [0.0, 0.0]);
        // The free dofs in their order: expand then restrict gives x back.
        assert_eq!(dofs.restrict(&full), x);
        let free: Vec<usize> = dofs.free_index.iter().flatten().copied().collect();
        assert_eq!(free, (0..dofs.n_free).collect::<Vec<_>>());
    }
}
