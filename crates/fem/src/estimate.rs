//! Where to refine: per-cell error indicators of a displacement and the markings built on them
//! (used by adaptive refinement, `scenarios::convergence`).
//!
//! * [`gradient_jumps`]: the Kelly-type indicator η_T² = Σ_{e ⊂ ∂T interior} ½ · h_e/2 ·
//!   ∫_e |[∇u]|² ds, half of each interior edge's term going to each of its two cells. It is the
//!   jump term of G_ε's penalty without ε, and it is large where the discrete strain jumps:
//!   across a phase interface the mesh does not resolve, and where a smooth solution is
//!   under-resolved.
//! * [`interface_cells`]: cells in a different phase from some neighbour (the paper's "local mesh
//!   refinement close to the areas of phase transition"), grown by a number of layers.
//! * [`dorfler_marking`]: the smallest set of cells carrying a fraction θ of Σ η_T².
//! * [`coarse_cells_near`]: the cells larger than a size within a distance of a set of cells
//!   (refining ahead of a phase interface, so that it never meets a coarse cell).

use crate::mesh::Mesh;
use crate::quadrature::line_rule;
use crate::space::Space;
use crate::transfer::value_and_gradient;

/// Reference coordinates of the corners of the reference triangle.
const CORNERS: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];

fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
}

/// η_T² per cell of `mesh` for displacement `u` (two entries per node of `space`), see the
/// module doc. Interior edges are straight (only boundary midpoints are moved by
/// [`Space::curved`]), so each edge point has the same image from both cells; the rule on an
/// edge is exact for the squared jump of a P2 gradient.
pub fn gradient_jumps(mesh: &Mesh, space: &Space, u: &[f64]) -> Vec<f64> {
    let edges = &space.edges;
    let rule = line_rule(3);
    let mut eta2 = vec![0.0; mesh.triangles.len()];
    for (e, &[va, vb]) in edges.vertices.iter().enumerate() {
        if edges.multiplicity[e] != 2 {
            continue;
        }
        let [(t1, k1), (t2, k2)] = edges.triangles[e];
        let (pa, pb) = (mesh.vertices[va], mesh.vertices[vb]);
        let length = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
        // Where the edge runs from va to vb in each cell's reference triangle.
        let ends = |t: usize, k: usize| {
            let (a, b) = (CORNERS[k], CORNERS[(k + 1) % 3]);
            if mesh.triangles[t][k] == va {
                (a, b)
            } else {
                (b, a)
            }
        };
        let (e1, e2) = (ends(t1, k1), ends(t2, k2));
        let mut integral = 0.0;
        for (&[s], &w) in rule.points.iter().zip(&rule.weights) {
            let (_, g1) = value_and_gradient(space, u, t1, lerp(e1.0, e1.1, s));
            let (_, g2) = value_and_gradient(space, u, t2, lerp(e2.0, e2.1, s));
            let mut jump2 = 0.0;
            for i in 0..2 {
                for k in 0..2 {
                    jump2 += (g1[i][k] - g2[i][k]).powi(2);
                }
            }
            integral += w * length * jump2;
        }
        let share = 0.25 * length * integral;
        eta2[t1] += share;
        eta2[t2] += share;
    }
    eta2
}

/// Cells whose phase differs from a neighbour's across an edge, grown by `layers` more rings of
/// neighbours.
pub fn interface_cells(space: &Space, phase: &[bool], layers: usize) -> Vec<bool> {
    let edges = &space.edges;
    let mut marked = vec![false; phase.len()];
    let interior = |e: usize| edges.multiplicity[e] == 2;
    for e in (0..edges.vertices.len()).filter(|&e| interior(e)) {
        let [(t1, _), (t2, _)] = edges.triangles[e];
        if phase[t1] != phase[t2] {
            marked[t1] = true;
            marked[t2] = true;
        }
    }
    for _ in 0..layers {
        let mut grown = marked.clone();
        for e in (0..edges.vertices.len()).filter(|&e| interior(e)) {
            let [(t1, _), (t2, _)] = edges.triangles[e];
            if marked[t1] || marked[t2] {
                grown[t1] = true;
                grown[t2] = true;
            }
        }
        marked = grown;
    }
    marked
}

/// The cells of `mesh` larger than `size` (the edge of the equilateral triangle of their area)
/// whose centroid lies within `distance` of the centroid of a cell of `source`, or which are
/// in `source`. The source centroids go into a bucket grid at `distance`, so each query looks
/// at nine buckets.
pub fn coarse_cells_near(mesh: &Mesh, source: &[bool], distance: f64, size: f64) -> Vec<bool> {
    use std::collections::HashMap;
    let n = mesh.triangles.len();
    let centroid = |t: usize| crate::centroid(mesh.corners(t));
    let bucket = distance.max(f64::MIN_POSITIVE);
    let key = |p: [f64; 2]| {
        (
            (p[0] / bucket).floor() as i64,
            (p[1] / bucket).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64), Vec<[f64; 2]>> = HashMap::new();
    for t in (0..n).filter(|&t| source[t]) {
        let c = centroid(t);
        grid.entry(key(c)).or_default().push(c);
    }
    (0..n)
        .map(|t| {
            if mesh.cell_size(t) <= size {
                return false;
            }
            if source[t] {
                return true;
            }
            let c = centroid(t);
            let (bx, by) = key(c);
            (bx - 1..=bx + 1).any(|x| {
                (by - 1..=by + 1).any(|y| {
                    grid.get(&(x, y)).is_some_and(|ps| {
                        ps.iter()
                            .any(|p| (p[0] - c[0]).hypot(p[1] - c[1]) < distance)
                    })
                })
            })
        })
        .collect()
}

/// The fewest cells, largest indicator first, whose η² sum to at least `theta` (in (0, 1]) of
/// the total (Dörfler's bulk criterion). All false when the total is zero.
pub fn dorfler_marking(eta2: &[f64], theta: f64) -> Vec<bool> {
    let total: f64 = eta2.iter().sum();
    let mut marked = vec![false; eta2.len()];
    if !(total > 0.0) {
        return marked;
    }
    let mut order: Vec<usize> = (0..eta2.len()).collect();
    order.sort_by(|&a, &b| eta2[b].total_cmp(&eta2[a]));
    let mut sum = 0.0;
    for t in order {
        if sum >= theta * total {
            break;
        }
        marked[t] = true;
        sum += eta2[t];
    }
    marked
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;
    use crate::meshing::mesh_geometry;
    use crate::sizing::MeshSizing;
    use crate::space::Degree;

    fn interpolate(space: &Space, f: impl Fn([f64; 2]) -> [f64; 2]) -> Vec<f64> {
        space.nodes.iter().flat_map(|&p| f(p)).collect()
    }

    /// A displacement every cell represents exactly has no jumps: linear on P1 and on curved
    /// P2 (the isoparametric cells reproduce linear fields).
    #[test]
    fn a_linear_field_has_no_jumps() {
        let g = Geometry::disk_with_pair(4.0, 1.2, [0.5, 0.6]);
        let m = mesh_geometry(&g, &MeshSizing::uniform(0.6)).unwrap();
        let f = |p: [f64; 2]| [0.3 * p[0] - 0.2 * p[1] + 1.0, 0.1 * p[0] + 0.4 * p[1]];
        for space in [
            Space::new(&m, Degree::P1),
            Space::curved(&m, Degree::P2, &g),
        ] {
            let eta2 = gradient_jumps(&m, &space, &interpolate(&space, f));
            assert!(eta2.iter().all(|&e| e < 1e-24), "{:?}", space.degree);
        }
    }

    /// Cells larger than the size are marked within the distance of the source and nowhere
    /// else; refining them until none is marked leaves every cell near the source that fine.
    #[test]
    fn coarse_cells_near_a_band_are_marked_until_they_are_fine() {
        let g = Geometry::disk_with_pair(4.0, 1.5, [0.5, 0.5]);
        let mut m = mesh_geometry(&g, &MeshSizing::uniform(0.4)).unwrap();
        let centre = |m: &Mesh, t: usize| {
            let [a, b, c] = m.corners(t);
            [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0]
        };
        let size = |m: &Mesh, t: usize| (4.0 * m.area(t).abs() / 3f64.sqrt()).sqrt();
        // The source: the cells whose centroid is in the band |y| < 0.2, x > 0.
        let band = |p: [f64; 2]| p[1].abs() < 0.2 && p[0] > 0.0;
        let (distance, target) = (0.5, 0.1);
        for _ in 0..12 {
            let source: Vec<bool> = (0..m.triangles.len())
                .map(|t| band(centre(&m, t)))
                .collect();
            let marked = coarse_cells_near(&m, &source, distance, target);
            for t in (0..m.triangles.len()).filter(|&t| marked[t]) {
                let c = centre(&m, t);
                assert!(size(&m, t) > target);
                assert!(
                    c[0] > -distance - 0.4 && c[1].abs() < 0.2 + distance + 0.4,
                    "{c:?}"
                );
            }
            if !marked.contains(&true) {
                break;
            }
            m = m.refine_with_parents(&marked, Some(&g)).0;
        }
        let source: Vec<bool> = (0..m.triangles.len())
            .map(|t| band(centre(&m, t)))
            .collect();
        assert!(!coarse_cells_near(&m, &source, distance, target).contains(&true));
        for t in 0..m.triangles.len() {
            let c = centre(&m, t);
            if c[1].abs() < 0.2 + 0.5 * distance && c[0] > 0.3 - 0.5 * distance {
                assert!(size(&m, t) <= target, "{c:?}");
            }
            if c[0] < -1.5 {
                assert!(
                    size(&m, t) > 2.0 * target,
                    "{c:?} refined far from the band"
                );
            }
        }
    }

    /// A kink along x = 0.5 (u = |x − 0.5| e_x) puts all of the indicator in the cells that
    /// straddle it and their neighbours, and Dörfler marking picks cells there.
    #[test]
    fn a_kink_is_found_where_it_is() {
        let g = Geometry::rectangle([0.0, 0.0], [1.0, 1.0]);
        let m = mesh_geometry(&g, &MeshSizing::uniform(0.1)).unwrap();
        let space = Space::new(&m, Degree::P1);
        let u = interpolate(&space, |p| [(p[0] - 0.5).abs(), 0.0]);
        let eta2 = gradient_jumps(&m, &space, &u);
        let mut far = 0.0;
        let mut near = 0.0;
        for t in 0..m.triangles.len() {
            let c = m.corners(t);
            let (lo, hi) = c.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                (lo.min(p[0]), hi.max(p[0]))
            });
            // Cells with a vertex on either side of (or on) the kink, and their neighbours.
            if hi < 0.5 - 0.25 || lo > 0.5 + 0.25 {
                far += eta2[t];
            } else {
                near += eta2[t];
            }
        }
        assert!(near > 0.0);
        assert!(far < 1e-24, "far {far}");
        // Dörfler with θ = 0.5 picks cells near the kink only.
        let marked = dorfler_marking(&eta2, 0.5);
        assert!(marked.iter().any(|&b| b));
        for t in (0..m.triangles.len()).filter(|&t| marked[t]) {
            let c = geometry_centroid(m.corners(t));
            assert!((c[0] - 0.5).abs() < 0.2, "cell {t} at {c:?}");
        }
    }

    fn geometry_centroid(p: [[f64; 2]; 3]) -> [f64; 2] {
        crate::geometry::centroid(p)
    }

    #[test]
    fn dorfler_takes_the_largest_first_and_just_enough() {
        let eta2 = [1.0, 5.0, 0.5, 3.0, 0.5];
        // Total 10: 5 (0.5) reaches θ = 0.5; 0.6 needs 5 + 3.
        assert_eq!(
            dorfler_marking(&eta2, 0.5),
            [false, true, false, false, false]
        );
        assert_eq!(
            dorfler_marking(&eta2, 0.6),
            [false, true, false, true, false]
        );
        assert_eq!(dorfler_marking(&eta2, 1.0), [true; 5]);
        assert_eq!(dorfler_marking(&[0.0, 0.0], 0.5), [false, false]);
    }

    #[test]
    fn interfaces_are_the_cells_on_both_sides_and_layers_grow_them() {
        let g = Geometry::rectangle([0.0, 0.0], [1.0, 1.0]);
        let m = mesh_geometry(&g, &MeshSizing::uniform(0.1)).unwrap();
        let space = Space::new(&m, Degree::P1);
        let phase: Vec<bool> = (0..m.triangles.len())
            .map(|t| crate::geometry::centroid(m.corners(t))[0] < 0.5)
            .collect();
        let one = interface_cells(&space, &phase, 0);
        let two = interface_cells(&space, &phase, 1);
        let count = |v: &[bool]| v.iter().filter(|&&b| b).count();
        assert!(count(&one) > 0 && count(&two) > count(&one));
        for t in (0..m.triangles.len()).filter(|&t| one[t]) {
            let c = crate::geometry::centroid(m.corners(t));
            assert!((c[0] - 0.5).abs() < 0.15, "cell {t} at {c:?}");
            // Every marked cell has a neighbour in the other phase.
            let es = space.edges.of_triangle[t];
            assert!(es.iter().any(|&e| {
                let [(a, _), (b, _)] = space.edges.triangles[e];
                space.edges.multiplicity[e] == 2 && phase[a] != phase[b]
            }));
        }
        assert!(!interface_cells(&space, &vec![true; phase.len()], 3).contains(&true));
    }
}
