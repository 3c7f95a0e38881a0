//! Vector Lagrange spaces P1 and P2 on a triangle mesh: node numbering and positions, cell
//! node lists, boundary traces. Which dofs are free is the dof layer's ([`crate::dofs`]).
//!
//! Local node numbering of the quadratic triangle (`Tri6`), vertices counter-clockwise, node
//! 3 + k at the midpoint of local edge k, which joins vertices k and (k + 1) mod 3:
//!
//! ```text
//!   2
//!   |\
//!   5  4
//!   |    \
//!   0--3--1
//! ```
//!
//! Global nodes: the mesh vertices first (node v is vertex v), then for P2 one node per mesh edge
//! (node n_vertices + e). Displacement dofs are interleaved: dof 2·node + component.
//!
//! A P2 space built by [`Space::curved`] puts the midpoint node of every boundary edge on a
//! circle (a hole, or a disk's outer boundary) onto that circle. Its cells along those curves
//! are then isoparametric: the map from the reference triangle is the quadratic one through the
//! six nodes, so the discrete domain follows the circles to O(h³) instead of O(h²), which is
//! what caps the P2 energy error at second order on straight cells.

use serde::{Deserialize, Serialize};

use crate::geometry::{Geometry, Point, dist};
use crate::mesh::{BoundaryTag, Edges, Mesh, project_to_boundary};

impl std::fmt::Display for Degree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Polynomial degree of the Lagrange space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Degree {
    P1,
    P2,
}

impl Degree {
    pub const ALL: [Degree; 2] = [Degree::P1, Degree::P2];

    /// The name in scenario files, on the command line and in outputs (serde's spelling too,
    /// tested).
    pub fn name(self) -> &'static str {
        match self {
            Degree::P1 => "p1",
            Degree::P2 => "p2",
        }
    }

    pub fn nodes_per_cell(self) -> usize {
        match self {
            Degree::P1 => 3,
            Degree::P2 => 6,
        }
    }
    pub fn nodes_per_edge(self) -> usize {
        match self {
            Degree::P1 => 2,
            Degree::P2 => 3,
        }
    }
    /// Reference shape functions at (ξ, η).
    pub fn shape(self, p: [f64; 2]) -> [f64; 6] {
        let (l1, l2) = (p[0], p[1]);
        let l0 = 1.0 - l1 - l2;
        match self {
            Degree::P1 => [l0, l1, l2, 0.0, 0.0, 0.0],
            Degree::P2 => [
                l0 * (2.0 * l0 - 1.0),
                l1 * (2.0 * l1 - 1.0),
                l2 * (2.0 * l2 - 1.0),
                4.0 * l0 * l1,
                4.0 * l1 * l2,
                4.0 * l2 * l0,
            ],
        }
    }
    /// Reference gradients (∂/∂ξ, ∂/∂η) at (ξ, η).
    pub fn shape_gradients(self, p: [f64; 2]) -> [[f64; 2]; 6] {
        let (l1, l2) = (p[0], p[1]);
        let l0 = 1.0 - l1 - l2;
        // ∇L0 = (−1, −1), ∇L1 = (1, 0), ∇L2 = (0, 1).
        match self {
            Degree::P1 => [
                [-1.0, -1.0],
                [1.0, 0.0],
                [0.0, 1.0],
                [0.0; 2],
                [0.0; 2],
                [0.0; 2],
            ],
            Degree::P2 => [
                [-(4.0 * l0 - 1.0), -(4.0 * l0 - 1.0)],
                [4.0 * l1 - 1.0, 0.0],
                [0.0, 4.0 * l2 - 1.0],
                [4.0 * (l0 - l1), -4.0 * l1],
                [4.0 * l2, 4.0 * l1],
                [-4.0 * l2, 4.0 * (l0 - l2)],
            ],
        }
    }
    /// 1D trace on an edge at t ∈ [0, 1] from its first to its second vertex, nodes ordered
    /// (first vertex, second vertex, midpoint).
    pub fn edge_shape(self, t: f64) -> [f64; 3] {
        match self {
            Degree::P1 => [1.0 - t, t, 0.0],
            Degree::P2 => [
                (1.0 - t) * (1.0 - 2.0 * t),
                t * (2.0 * t - 1.0),
                4.0 * t * (1.0 - t),
            ],
        }
    }
}

/// A vector Lagrange space on a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    pub degree: Degree,
    /// Node positions in the reference configuration.
    pub nodes: Vec<Point>,
    /// `nodes_per_cell` global node numbers per triangle, in the `Tri6` order.
    pub cell_nodes: Vec<[usize; 6]>,
    pub edges: Edges,
    pub n_vertices: usize,
}

impl Space {
    pub fn new(mesh: &Mesh, degree: Degree) -> Self {
        let edges = mesh.edges();
        let nv = mesh.vertices.len();
        let mut nodes = mesh.vertices.clone();
        if degree == Degree::P2 {
            for &[a, b] in &edges.vertices {
                let (pa, pb) = (mesh.vertices[a], mesh.vertices[b]);
                nodes.push([0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])]);
            }
        }
        let cell_nodes = mesh
            .triangles
            .iter()
            .zip(&edges.of_triangle)
            .map(|(t, e)| match degree {
                Degree::P1 => [t[0], t[1], t[2], 0, 0, 0],
                Degree::P2 => [t[0], t[1], t[2], nv + e[0], nv + e[1], nv + e[2]],
            })
            .collect();
        Self {
            degree,
            nodes,
            cell_nodes,
            edges,
            n_vertices: nv,
        }
    }

    /// [`Space::new`], with the P2 midpoint nodes of boundary edges on circles of `geometry`
    /// moved onto the circles (isoparametric cells there). P1 has no such nodes: its cells stay
    /// straight.
    pub fn curved(mesh: &Mesh, degree: Degree, geometry: &Geometry) -> Self {
        let mut space = Self::new(mesh, degree);
        if degree == Degree::P2 {
            for b in 0..mesh.boundary.len() {
                let m = space.boundary_edge_nodes(mesh, b)[2];
                space.nodes[m] =
                    project_to_boundary(geometry, mesh.boundary[b].tag, space.nodes[m]);
            }
        }
        space
    }

    /// Whether any midpoint node of P2 cell `t` is off the chord of its edge, i.e. the cell's
    /// map is quadratic. Always false for P1.
    pub fn is_curved(&self, t: usize) -> bool {
        if self.degree == Degree::P1 {
            return false;
        }
        let c = &self.cell_nodes[t];
        (0..3).any(|k| {
            let (a, b) = (self.nodes[c[k]], self.nodes[c[(k + 1) % 3]]);
            let chord = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            dist(self.nodes[c[3 + k]], chord) > 1e-12 * dist(a, b)
        })
    }

    /// The physical position of reference point `p` of cell `t`: through the six nodes for P2
    /// (curved where the space curves the cell), through the corners for P1.
    pub fn position_at(&self, t: usize, p: [f64; 2]) -> Point {
        let n = self.degree.nodes_per_cell();
        let shape = self.degree.shape(p);
        let mut x = [0.0; 2];
        for a in 0..n {
            let q = self.nodes[self.cell_nodes[t][a]];
            x[0] += shape[a] * q[0];
            x[1] += shape[a] * q[1];
        }
        x
    }

    /// The reference point of cell `t` whose image is `x`, by Newton's method on the cell's
    /// map from `guess` (one step for a straight cell). Points just outside the cell, such as
    /// those of a finer mesh whose boundary follows the circle more closely, get the reference
    /// point of the map's polynomial extension.
    pub fn reference_point(&self, t: usize, x: Point, guess: [f64; 2]) -> [f64; 2] {
        let mut p = guess;
        for _ in 0..30 {
            let y = self.position_at(t, p);
            let j = self.jacobian_at(t, p);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let r = [x[0] - y[0], x[1] - y[1]];
            let step = [
                (j[1][1] * r[0] - j[0][1] * r[1]) / det,
                (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
            ];
            p = [p[0] + step[0], p[1] + step[1]];
            if step[0].abs().max(step[1].abs()) < 1e-14 {
                break;
            }
        }
        p
    }

    /// The reference-to-physical Jacobian of cell `t` at reference point `p` (column k is
    /// ∂x/∂ξ_k): through the six nodes for P2, so it varies over a curved cell.
    pub fn jacobian_at(&self, t: usize, p: [f64; 2]) -> [[f64; 2]; 2] {
        let n = self.degree.nodes_per_cell();
        let g = self.degree.shape_gradients(p);
        let mut j = [[0.0; 2]; 2];
        for a in 0..n {
            let x = self.nodes[self.cell_nodes[t][a]];
            for i in 0..2 {
                for k in 0..2 {
                    j[i][k] += x[i] * g[a][k];
                }
            }
        }
        j
    }

    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The nodes' deformed positions y = x + u, `u` two entries per node.
    pub fn deformed_nodes(&self, u: &[f64]) -> Vec<Point> {
        self.nodes
            .iter()
            .zip(u.chunks_exact(2))
            .map(|(p, d)| [p[0] + d[0], p[1] + d[1]])
            .collect()
    }

    /// Each cell's nodes (3 for P1, 6 for P2), cell after cell: the layout of a results file's
    /// `/mesh/cells`.
    pub fn cell_node_rows(&self) -> Vec<i64> {
        let npc = self.degree.nodes_per_cell();
        self.cell_nodes
            .iter()
            .flat_map(|c| c[..npc].iter().map(|&v| v as i64))
            .collect()
    }

    pub fn n_dofs(&self) -> usize {
        2 * self.nodes.len()
    }

    /// The trace nodes (first vertex, second vertex, midpoint for P2) of boundary edge `b`.
    pub fn boundary_edge_nodes(&self, mesh: &Mesh, b: usize) -> [usize; 3] {
        let e = &mesh.boundary[b];
        let [p, q] = e.vertices;
        match self.degree {
            Degree::P1 => [p, q, usize::MAX],
            Degree::P2 => {
                let key = [p.min(q), p.max(q)];
                let tri = mesh.triangles[e.triangle];
                let k = (0..3)
                    .find(|&k| [tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3])] == key)
                    .expect("a boundary edge is an edge of its triangle");
                [
                    p,
                    q,
                    self.n_vertices + self.edges.of_triangle[e.triangle][k],
                ]
            }
        }
    }

    /// All nodes on boundary edges with `tag`, sorted.
    pub fn nodes_on(&self, mesh: &Mesh, tag: BoundaryTag) -> Vec<usize> {
        let mut out = Vec::new();
        for (b, e) in mesh.boundary.iter().enumerate() {
            if e.tag == tag {
                let n = self.boundary_edge_nodes(mesh, b);
                out.extend(n.iter().copied().filter(|&v| v != usize::MAX));
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_nodal() {
        let nodes = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [0.5, 0.0],
            [0.5, 0.5],
            [0.0, 0.5],
        ];
        for d in [Degree::P1, Degree::P2] {
            let n = d.nodes_per_cell();
            for (i, p) in nodes.iter().take(n).enumerate() {
                let s = d.shape(*p);
                for j in 0..n {
                    assert!((s[j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
                }
            }
            let p = [0.23, 0.41];
            assert!((d.shape(p).iter().sum::<f64>() - 1.0).abs() < 1e-15);
            let g = d.shape_gradients(p);
            let h = 1e-7;
            for j in 0..n {
                let fx = (d.shape([p[0] + h, p[1]])[j] - d.shape([p[0] - h, p[1]])[j]) / (2.0 * h);
                let fy = (d.shape([p[0], p[1] + h])[j] - d.shape([p[0], p[1] - h])[j]) / (2.0 * h);
                assert!((fx - g[j][0]).abs() < 1e-8 && (fy - g[j][1]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn edge_trace_matches_the_cell_functions_on_edge_zero() {
        for d in [Degree::P1, Degree::P2] {
            for &t in &[0.0, 0.3, 0.5, 1.0] {
                let cell = d.shape([t, 0.0]);
                let edge = d.edge_shape(t);
                assert!((cell[0] - edge[0]).abs() < 1e-15);
                assert!((cell[1] - edge[1]).abs() < 1e-15);
                assert!((cell[3] - edge[2]).abs() < 1e-15);
            }
        }
    }
}
