//! Tests of meshing: sizes, boundaries, cuts, the cell order.

use super::cell_order::hilbert_index;
use super::*;
use crate::geometry::{Circle, Cut};

fn pair() -> Geometry {
    Geometry::disk_with_pair(15.0, 4.0, [2.0, 2.0])
}

#[test]
fn the_hilbert_order_steps_to_a_neighbour() {
    // The 8 × 8 cell centres in curve order: each step is to an edge neighbour.
    let n = 8;
    let mut cells: Vec<(u64, [usize; 2])> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let c = |v: usize| (v as f64 + 0.5) / n as f64;
            (hilbert_index(c(i), c(j)), [i, j])
        })
        .collect();
    cells.sort_unstable();
    for w in cells.windows(2) {
        assert!(w[0].0 < w[1].0, "distinct indices");
        let (a, b) = (w[0].1, w[1].1);
        assert_eq!(
            a[0].abs_diff(b[0]) + a[1].abs_diff(b[1]),
            1,
            "{a:?} to {b:?}"
        );
    }
}

#[test]
fn cells_around_a_vertex_are_near_in_the_cell_list() {
    // Before the Hilbert order, half the vertices of such a mesh had cells more than a
    // sixth of the list apart (spade's faces come in the order refinement made them).
    let m = mesh_geometry(&pair(), &MeshSizing::uniform(0.2)).unwrap();
    let n = m.vertices.len();
    let (mut lo, mut hi) = (vec![usize::MAX; n], vec![0; n]);
    for (t, tri) in m.triangles.iter().enumerate() {
        for &v in tri {
            lo[v] = lo[v].min(t);
            hi[v] = hi[v].max(t);
        }
    }
    let mut spread: Vec<usize> = (0..n).map(|v| hi[v] - lo[v]).collect();
    spread.sort_unstable();
    let cells = m.triangles.len();
    assert!(cells > 10_000, "{cells} cells");
    assert!(
        spread[n / 2] < 20,
        "median spread {} of {cells}",
        spread[n / 2]
    );
    assert!(
        spread[9 * n / 10] < cells / 50,
        "90 % spread {}",
        spread[9 * n / 10]
    );
    // Vertices are numbered as the cells first use them.
    let mut next = 0;
    for tri in &m.triangles {
        for &v in tri {
            assert!(v <= next, "vertex {v} before {next}");
            next = next.max(v + 1);
        }
    }
}

#[test]
fn reference_pair_mesh_is_valid_tagged_and_near_uniform() {
    let m = mesh_geometry(&pair(), &MeshSizing::uniform(0.5)).unwrap();
    let q = m.quality();
    assert!(q.min_angle_deg > 20.0, "{q:?}");
    assert!(q.h_max < 0.5 * 1.6, "{q:?}");
    let exact = pair().area();
    assert!(
        (q.area - exact).abs() / exact < 0.01,
        "{} vs {exact}",
        q.area
    );
    for i in 0..2 {
        let vs = m.boundary_vertices(BoundaryTag::Hole(i));
        assert!(vs.len() >= 25);
        for v in vs {
            let r = dist(m.vertices[v], pair().holes[i].centre);
            assert!((r - 2.0).abs() < 1e-9, "hole {i} vertex {v} at radius {r}");
        }
    }
    for v in m.boundary_vertices(BoundaryTag::Outer) {
        assert!((dist(m.vertices[v], [0.0, 0.0]) - 15.0).abs() < 1e-9);
    }
}

/// Regions that overlap (near the holes and between them, the tether pair's sizing) get the
/// size they ask for, and refining the sizes adds cells. Before the seeds were separated,
/// the overlap held cells a third of the asked size and scale 1.0 gave more cells than 0.9.
#[test]
fn overlapping_regions_keep_the_asked_size_and_cells_grow_as_sizes_shrink() {
    let g = Geometry::disk_with_pair(15.0, 3.0, [1.0, 1.0]);
    let sizing = |scale: f64| {
        let mut s = MeshSizing {
            h: 1.0,
            local: vec![
                LocalSize::NearHoles {
                    h: 0.07,
                    distance: 1.2,
                },
                LocalSize::BetweenHoles {
                    a: 0,
                    b: 1,
                    h: 0.07,
                    half_width: 1.6,
                },
            ],
        };
        s.scale(scale);
        s
    };
    let mut last = 0;
    for scale in [2.5, 1.5, 1.1, 1.0, 0.9, 0.7] {
        let m = mesh_geometry(&g, &sizing(scale)).unwrap();
        let h = 0.07 * scale;
        let e = m.edges();
        let mut inside: Vec<f64> = e
            .vertices
            .iter()
            .filter(|&&[a, b]| {
                let c = centroid([m.vertices[a], m.vertices[b], m.vertices[b]]);
                c[0].abs() < 1.5 && c[1].abs() < 1.0
            })
            .map(|&[a, b]| dist(m.vertices[a], m.vertices[b]))
            .collect();
        inside.sort_by(f64::total_cmp);
        let median = inside[inside.len() / 2];
        assert!(
            (median - h).abs() < 0.1 * h,
            "scale {scale}: median edge {median} in the overlap, {h} asked"
        );
        let smallest = (0..m.triangles.len())
            .map(|t| m.area(t))
            .fold(f64::INFINITY, f64::min);
        assert!(
            smallest > 0.1 * 3f64.sqrt() / 4.0 * h * h,
            "scale {scale}: a cell of area {smallest} where h = {h} is asked"
        );
        assert!(
            m.triangles.len() > last,
            "scale {scale}: {} cells, {last} at the coarser scale",
            m.triangles.len()
        );
        last = m.triangles.len();
    }
}

#[test]
fn local_sizing_refines_between_the_holes() {
    let sizing = MeshSizing {
        h: 1.0,
        local: vec![LocalSize::BetweenHoles {
            a: 0,
            b: 1,
            h: 0.2,
            half_width: 1.5,
        }],
    };
    let m = mesh_geometry(&pair(), &sizing).unwrap();
    let coarse = mesh_geometry(&pair(), &MeshSizing::uniform(1.0)).unwrap();
    assert!(
        m.triangles.len() > coarse.triangles.len() + 1000,
        "{} vs {}",
        m.triangles.len(),
        coarse.triangles.len()
    );
    // Mean edge length near the origin is close to 0.2.
    let mut near = Vec::new();
    for t in 0..m.triangles.len() {
        let p = m.corners(t);
        let c = centroid(p);
        if c[0].abs() < 1.0 && c[1].abs() < 0.5 {
            near.push(dist(p[0], p[1]));
        }
    }
    let mean = near.iter().sum::<f64>() / near.len() as f64;
    assert!((mean - 0.2).abs() < 0.06, "{mean}");
    assert!(m.quality().min_angle_deg > 20.0);
}

#[test]
fn a_cut_becomes_two_tagged_faces() {
    let mut g = pair();
    g.cuts.push(Cut {
        a: [0.0, -1.5],
        b: [0.0, 1.5],
    });
    let m = mesh_geometry(&g, &MeshSizing::uniform(0.4)).unwrap();
    let left: f64 = m
        .boundary_with(BoundaryTag::Cut { cut: 0, side: 1 })
        .map(|e| dist(m.vertices[e.vertices[0]], m.vertices[e.vertices[1]]))
        .sum();
    let right: f64 = m
        .boundary_with(BoundaryTag::Cut { cut: 0, side: -1 })
        .map(|e| dist(m.vertices[e.vertices[0]], m.vertices[e.vertices[1]]))
        .sum();
    assert!(
        (left - 3.0).abs() < 1e-9 && (right - 3.0).abs() < 1e-9,
        "{left} {right}"
    );
}

#[test]
fn rectangles_and_bad_sizes() {
    let g = Geometry {
        outer: Outer::Rectangle {
            min: [-12.0, -10.0],
            max: [12.0, 10.0],
        },
        holes: vec![Circle {
            centre: [0.0, 0.0],
            radius: 2.0,
        }],
        cuts: vec![],
    };
    let m = mesh_geometry(&g, &MeshSizing::uniform(1.0)).unwrap();
    assert!((m.quality().area - g.area()).abs() / g.area() < 0.01);
    assert!(
        mesh_geometry(&g, &MeshSizing::uniform(-1.0))
            .unwrap_err()
            .to_string()
            .contains("mesh h")
    );
    let s = MeshSizing {
        h: 1.0,
        local: vec![LocalSize::BetweenHoles {
            a: 0,
            b: 3,
            h: 0.1,
            half_width: 1.0,
        }],
    };
    assert!(mesh_geometry(&g, &s).is_err());
}
