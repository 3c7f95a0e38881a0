//! Functions between the levels of a nested ladder ([`Mesh::refine_uniformly`]): prolongation
//! of a coarse displacement onto the refined mesh, and the L2 and H1 distances between
//! displacements of two levels; and prolongation onto a marked (adaptive) refinement
//! ([`Mesh::refine_with_parents`]) through its parent map.
//!
//! Uniform refinement keeps the coarse vertices first, appends one vertex per coarse edge (in
//! the coarse [`Mesh::edges`] order) and writes the four children of coarse cell t as fine
//! cells 4t .. 4t + 3, so the ancestor g levels up of fine cell t is t / 4^g. Both operations
//! evaluate the coarse function at physical points, located in the ancestor cell by inverting
//! its map ([`Space::reference_point`]): on curved cells the fine nodes are not the images of
//! the children's reference nodes under the coarse map (they differ by O(h²) next to a circle),
//! and a transfer through reference coordinates would put an O(h^1.5) error into the H1
//! distance, hiding P2's second order. The few fine points just outside their ancestor (the
//! finer boundary follows the circle more closely) see the coarse polynomial's extension.

use crate::error::FemError;
use crate::mesh::Mesh;
use crate::quadrature::triangle_rule;
use crate::space::Space;

/// Reference coordinates of the corners of the reference triangle.
const CORNERS: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];

/// Checks that `fine` is `generations` uniform refinements of `coarse` (by cell count).
fn check_nested(coarse: &Space, fine: &Space, generations: u32) -> Result<(), FemError> {
    let (nc, nf) = (coarse.cell_nodes.len(), fine.cell_nodes.len());
    if nf != nc << (2 * generations) {
        return Err(FemError::Meshing(format!(
            "the fine mesh ({nf} cells) is not {generations} uniform refinements of the coarse ({nc} cells)"
        )));
    }
    Ok(())
}

/// The coarse displacement `u` (two entries per node of `coarse_space`) as a displacement on
/// `fine_space`, where `fine` is `coarse.refine_uniformly(..)`: the coarse function's value at
/// every fine node.
pub fn prolong(
    coarse: &Mesh,
    coarse_space: &Space,
    fine: &Mesh,
    fine_space: &Space,
    u: &[f64],
) -> Result<Vec<f64>, FemError> {
    let nv = coarse.vertices.len();
    let edges = &coarse_space.edges;
    check_nested(coarse_space, fine_space, 1)?;
    if fine.vertices.len() != nv + edges.vertices.len() {
        return Err(FemError::Meshing(format!(
            "the fine mesh has {} vertices, one refinement of the coarse has {}",
            fine.vertices.len(),
            nv + edges.vertices.len()
        )));
    }
    if u.len() != coarse_space.n_dofs() {
        return Err(FemError::Meshing(format!(
            "the coarse displacement has {} entries, its space {}",
            u.len(),
            coarse_space.n_dofs()
        )));
    }
    let degree = coarse_space.degree;
    let n_coarse = degree.nodes_per_cell();
    let n_fine = fine_space.degree.nodes_per_cell();
    let mut out = vec![0.0; fine_space.n_dofs()];
    for tf in 0..fine.triangles.len() {
        let parent = tf / 4;
        let ptri = coarse.triangles[parent];
        // Where the fine vertices sit in the parent's reference triangle, as Newton's start.
        let corner_of = |v: usize| -> Option<[f64; 2]> {
            if v < nv {
                (0..3).find(|&k| ptri[k] == v).map(|k| CORNERS[k])
            } else {
                let [a, b] = edges.vertices[v - nv];
                let ka = (0..3).find(|&k| ptri[k] == a)?;
                let kb = (0..3).find(|&k| ptri[k] == b)?;
                Some(mid(CORNERS[ka], CORNERS[kb]))
            }
        };
        let ftri = fine.triangles[tf];
        let mut refs = [[0.0; 2]; 3];
        for k in 0..3 {
            refs[k] = corner_of(ftri[k]).ok_or_else(|| {
                FemError::Meshing(format!(
                    "fine cell {tf} is not inside coarse cell {parent}: not a uniform refinement"
                ))
            })?;
        }
        for a in 0..n_fine {
            let guess = if a < 3 {
                refs[a]
            } else {
                mid(refs[a - 3], refs[(a - 2) % 3])
            };
            let node = fine_space.cell_nodes[tf][a];
            let p = coarse_space.reference_point(parent, fine_space.nodes[node], guess);
            let shape = degree.shape(p);
            let mut value = [0.0; 2];
            for (b, &s) in shape.iter().enumerate().take(n_coarse) {
                let c = coarse_space.cell_nodes[parent][b];
                value[0] += s * u[2 * c];
                value[1] += s * u[2 * c + 1];
            }
            out[2 * node] = value[0];
            out[2 * node + 1] = value[1];
        }
    }
    Ok(out)
}

/// The coarse displacement `u` as a displacement on `fine_space`, where the fine mesh came from
/// [`Mesh::refine_with_parents`] (marked refinement) and `parents[t]` is the coarse cell that
/// fine cell t lies in: the coarse function's value at every fine node, located in the parent
/// by inverting its map. Nodes shared by several fine cells are written once per cell with the
/// same value (up to the parents' agreement on their common edge, exact for a conforming space).
pub fn prolong_to_children(
    coarse_space: &Space,
    fine_space: &Space,
    parents: &[usize],
    u: &[f64],
) -> Result<Vec<f64>, FemError> {
    if parents.len() != fine_space.cell_nodes.len() {
        return Err(FemError::Meshing(format!(
            "{} parents for {} fine cells",
            parents.len(),
            fine_space.cell_nodes.len()
        )));
    }
    if u.len() != coarse_space.n_dofs() {
        return Err(FemError::Meshing(format!(
            "the coarse displacement has {} entries, its space {}",
            u.len(),
            coarse_space.n_dofs()
        )));
    }
    if let Some(&p) = parents
        .iter()
        .find(|&&p| p >= coarse_space.cell_nodes.len())
    {
        return Err(FemError::Meshing(format!(
            "parent cell {p} is not a cell of the coarse mesh ({} cells)",
            coarse_space.cell_nodes.len()
        )));
    }
    let degree = coarse_space.degree;
    let n_coarse = degree.nodes_per_cell();
    let mut out = vec![0.0; fine_space.n_dofs()];
    let mut done = vec![false; fine_space.n_nodes()];
    for (tf, &parent) in parents.iter().enumerate() {
        for &node in &fine_space.cell_nodes[tf][..fine_space.degree.nodes_per_cell()] {
            if done[node] {
                continue;
            }
            done[node] = true;
            let p = coarse_space.reference_point(parent, fine_space.nodes[node], [1.0 / 3.0; 2]);
            let shape = degree.shape(p);
            let (mut vx, mut vy) = (0.0, 0.0);
            for (b, &s) in shape.iter().enumerate().take(n_coarse) {
                let c = coarse_space.cell_nodes[parent][b];
                vx += s * u[2 * c];
                vy += s * u[2 * c + 1];
            }
            out[2 * node] = vx;
            out[2 * node + 1] = vy;
        }
    }
    Ok(out)
}

fn mid(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
}

/// Value and gradient of displacement `u` in cell `t` of `space` at reference point `p`
/// (gradient rows: components).
pub(crate) fn value_and_gradient(
    space: &Space,
    u: &[f64],
    t: usize,
    p: [f64; 2],
) -> ([f64; 2], [[f64; 2]; 2]) {
    let degree = space.degree;
    let shape = degree.shape(p);
    let grads = degree.shape_gradients(p);
    let j = space.jacobian_at(t, p);
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    // ∇_x N = J⁻ᵀ ∇_ξ N.
    let ji = [
        [j[1][1] / det, -j[0][1] / det],
        [-j[1][0] / det, j[0][0] / det],
    ];
    let (mut v, mut g) = ([0.0; 2], [[0.0; 2]; 2]);
    for a in 0..degree.nodes_per_cell() {
        let node = space.cell_nodes[t][a];
        let (ux, uy) = (u[2 * node], u[2 * node + 1]);
        v[0] += shape[a] * ux;
        v[1] += shape[a] * uy;
        let gr = grads[a];
        for k in 0..2 {
            let gx = gr[0] * ji[0][k] + gr[1] * ji[1][k];
            g[0][k] += ux * gx;
            g[1][k] += uy * gx;
        }
    }
    (v, g)
}

/// ‖u_fine − u_coarse‖ in L2 and the H1 seminorm over the fine mesh, where the fine mesh is
/// `generations` uniform refinements of the coarse one (0: the same mesh), by the triangle
/// rule of `quadrature_degree` on the fine cells (through their maps, curved where the space
/// curves them).
pub fn distance(
    coarse_space: &Space,
    u_coarse: &[f64],
    fine_space: &Space,
    u_fine: &[f64],
    generations: u32,
    quadrature_degree: usize,
) -> Result<(f64, f64), FemError> {
    check_nested(coarse_space, fine_space, generations)?;
    let rule = triangle_rule(quadrature_degree);
    let (mut l2, mut h1) = (0.0, 0.0);
    let mut guess = [1.0 / 3.0; 2];
    for t in 0..fine_space.cell_nodes.len() {
        let ancestor = t >> (2 * generations);
        for (q, &p) in rule.points.iter().enumerate() {
            let j = fine_space.jacobian_at(t, p);
            let w = rule.weights[q] * (j[0][0] * j[1][1] - j[0][1] * j[1][0]).abs();
            let x = fine_space.position_at(t, p);
            let (vf, gf) = value_and_gradient(fine_space, u_fine, t, p);
            let pc = coarse_space.reference_point(ancestor, x, guess);
            guess = pc;
            let (vc, gc) = value_and_gradient(coarse_space, u_coarse, ancestor, pc);
            l2 += w * ((vf[0] - vc[0]).powi(2) + (vf[1] - vc[1]).powi(2));
            h1 += w
                * ((gf[0][0] - gc[0][0]).powi(2)
                    + (gf[0][1] - gc[0][1]).powi(2)
                    + (gf[1][0] - gc[1][0]).powi(2)
                    + (gf[1][1] - gc[1][1]).powi(2));
        }
    }
    Ok((l2.sqrt(), h1.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use crate::meshing::mesh_geometry;
    use crate::sizing::MeshSizing;
    use crate::space::Degree;

    fn field(p: [f64; 2]) -> [f64; 2] {
        [
            0.3 * p[0] * p[0] - 0.2 * p[0] * p[1],
            0.1 * p[1] * p[1] + 0.4 * p[0],
        ]
    }

    /// A quadratic field interpolated on the coarse P2 space prolongs to its interpolant on the
    /// fine one at every node (straight cells: the coarse polynomial extends exactly past the
    /// chords); a linear one does so for P1.
    #[test]
    fn prolongation_reproduces_the_coarse_polynomials() {
        let g = Geometry::disk_with_pair(4.0, 1.2, [0.5, 0.6]);
        let coarse = mesh_geometry(&g, &MeshSizing::uniform(0.9)).unwrap();
        let fine = coarse.refine_uniformly(Some(&g));
        for degree in [Degree::P1, Degree::P2] {
            let f = |p: [f64; 2]| match degree {
                Degree::P1 => [0.4 * p[0] - 0.1 * p[1] + 0.2, 0.3 * p[1]],
                Degree::P2 => field(p),
            };
            let (cs, fs) = (Space::new(&coarse, degree), Space::new(&fine, degree));
            let u: Vec<f64> = cs.nodes.iter().flat_map(|&p| f(p)).collect();
            let v = prolong(&coarse, &cs, &fine, &fs, &u).unwrap();
            let mut checked = 0;
            for (n, &p) in fs.nodes.iter().enumerate() {
                let e = f(p);
                assert!(
                    (v[2 * n] - e[0]).abs() < 1e-12 && (v[2 * n + 1] - e[1]).abs() < 1e-12,
                    "{degree:?} node {n} at {p:?}: {:?} vs {e:?}",
                    [v[2 * n], v[2 * n + 1]]
                );
                checked += 1;
            }
            assert_eq!(checked, fs.n_nodes());
        }
    }

    #[test]
    fn distances_of_a_linear_field_on_a_rectangle() {
        let g = Geometry::rectangle([0.0, 0.0], [1.0, 2.0]);
        let m = mesh_geometry(&g, &MeshSizing::uniform(0.3)).unwrap();
        let fine = m.refine_uniformly(Some(&g));
        let (s, fs) = (Space::new(&m, Degree::P2), Space::new(&fine, Degree::P2));
        // u = (x, 0) against 0: ‖u‖² = ∫ x² = 2/3, |u|²_1 = area = 2; against itself: 0.
        let u: Vec<f64> = s.nodes.iter().flat_map(|p| [p[0], 0.0]).collect();
        let uf: Vec<f64> = fs.nodes.iter().flat_map(|p| [p[0], 0.0]).collect();
        let (l2, h1) = distance(&s, &vec![0.0; u.len()], &s, &u, 0, 4).unwrap();
        assert!((l2 - (2.0f64 / 3.0).sqrt()).abs() < 1e-12, "{l2}");
        assert!((h1 - 2f64.sqrt()).abs() < 1e-12, "{h1}");
        let (l2, h1) = distance(&s, &u, &fs, &uf, 1, 4).unwrap();
        assert!(l2 < 1e-13 && h1 < 1e-12, "{l2} {h1}");
    }

    /// On curved P2 cells, a smooth field interpolated on two levels is at an H1 distance of
    /// second order (the interpolation error), not the O(h^1.5) of a transfer through
    /// reference coordinates.
    #[test]
    fn curved_interpolants_are_second_order_apart_in_h1() {
        let g = Geometry::disk_with_pair(4.0, 1.2, [0.5, 0.6]);
        let f = |p: [f64; 2]| {
            [
                (0.7 * p[0]).sin() * (0.5 * p[1]).cos(),
                (0.4 * p[0] * p[1]).cos(),
            ]
        };
        let mut m = mesh_geometry(&g, &MeshSizing::uniform(0.4)).unwrap();
        let mut h1s = Vec::new();
        for _ in 0..4 {
            let fine = m.refine_uniformly(Some(&g));
            let (s, fs) = (
                Space::curved(&m, Degree::P2, &g),
                Space::curved(&fine, Degree::P2, &g),
            );
            let u: Vec<f64> = s.nodes.iter().flat_map(|&p| f(p)).collect();
            let uf: Vec<f64> = fs.nodes.iter().flat_map(|&p| f(p)).collect();
            h1s.push(distance(&s, &u, &fs, &uf, 1, 4).unwrap().1);
            m = fine;
        }
        let rates: Vec<f64> = h1s.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        // The first generation, from the Delaunay mesh, is pre-asymptotic (1.6).
        assert!(
            rates[1..].iter().all(|r| (r - 2.0).abs() < 0.15),
            "{h1s:?} {rates:?}"
        );
    }

    /// Marked refinement: the coarse polynomial is reproduced at every fine node, on straight
    /// P1 and P2 and (for a field the coarse curved space interpolates exactly, a linear one)
    /// on curved P2.
    #[test]
    fn prolongation_to_marked_children_reproduces_the_coarse_polynomials() {
        let g = Geometry::disk_with_pair(4.0, 1.2, [0.5, 0.6]);
        let coarse = mesh_geometry(&g, &MeshSizing::uniform(0.9)).unwrap();
        let marked: Vec<bool> = (0..coarse.triangles.len()).map(|t| t % 3 == 0).collect();
        let (fine, parents) = coarse.refine_with_parents(&marked, Some(&g));
        assert!(fine.triangles.len() > coarse.triangles.len());
        let linear = |p: [f64; 2]| [0.4 * p[0] - 0.1 * p[1] + 0.2, 0.3 * p[1]];
        type Field<'a> = &'a dyn Fn([f64; 2]) -> [f64; 2];
        let cases: [(Degree, bool, Field); 3] = [
            (Degree::P1, false, &linear),
            (Degree::P2, false, &field),
            (Degree::P2, true, &linear),
        ];
        for (degree, curved, f) in cases {
            let space = |m: &Mesh| {
                if curved {
                    Space::curved(m, degree, &g)
                } else {
                    Space::new(m, degree)
                }
            };
            let (cs, fs) = (space(&coarse), space(&fine));
            let u: Vec<f64> = cs.nodes.iter().flat_map(|&p| f(p)).collect();
            let v = prolong_to_children(&cs, &fs, &parents, &u).unwrap();
            for (n, &p) in fs.nodes.iter().enumerate() {
                let e = f(p);
                assert!(
                    (v[2 * n] - e[0]).abs() < 1e-12 && (v[2 * n + 1] - e[1]).abs() < 1e-12,
                    "{degree:?} curved {curved} node {n} at {p:?}"
                );
            }
        }
        let cs = Space::new(&coarse, Degree::P1);
        let fs = Space::new(&fine, Degree::P1);
        let u = vec![0.0; cs.n_dofs()];
        assert!(prolong_to_children(&cs, &fs, &parents[1..], &u).is_err());
    }

    #[test]
    fn a_mesh_that_is_not_a_refinement_is_refused() {
        let g = Geometry::disk_with_pair(4.0, 1.2, [0.5, 0.6]);
        let coarse = mesh_geometry(&g, &MeshSizing::uniform(0.9)).unwrap();
        let other = mesh_geometry(&g, &MeshSizing::uniform(0.5)).unwrap();
        let (cs, os) = (
            Space::new(&coarse, Degree::P1),
            Space::new(&other, Degree::P1),
        );
        let u = vec![0.0; cs.n_dofs()];
        assert!(prolong(&coarse, &cs, &other, &os, &u).is_err());
    }
}
