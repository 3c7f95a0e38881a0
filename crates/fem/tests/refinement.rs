//! Uniform and marked refinement keep meshes conforming, tagged and well shaped; every paper
//! geometry meshes with its boundaries tagged.

use fem::{
    BoundaryTag, Circle, Cut, Geometry, LocalSize, MeshSizing, Outer, centroid, mesh_geometry,
};

fn pair() -> Geometry {
    Geometry::disk_with_pair(10.0, 3.0, [1.5, 1.5])
}

#[test]
fn uniform_refinement_quadruples_and_stays_on_the_circles() {
    let g = pair();
    let m = mesh_geometry(&g, &MeshSizing::uniform(1.0)).unwrap();
    let r = m.refine_uniformly(Some(&g));
    r.check().unwrap();
    assert_eq!(r.triangles.len(), 4 * m.triangles.len());
    assert_eq!(r.boundary.len(), 2 * m.boundary.len());
    for i in 0..2 {
        for v in r.boundary_vertices(BoundaryTag::Hole(i)) {
            let p = r.vertices[v];
            let d = (p[0] - g.holes[i].centre[0]).hypot(p[1] - g.holes[i].centre[1]);
            assert!((d - 1.5).abs() < 1e-12);
        }
    }
    // The polygon approaches the true area.
    let (a0, a1) = (m.quality().area, r.quality().area);
    assert!((g.area() - a1).abs() < (g.area() - a0).abs());
    assert!(r.quality().min_angle_deg > 0.6 * m.quality().min_angle_deg);
}

#[test]
fn marked_refinement_is_conforming_local_and_keeps_angles_bounded() {
    let g = Geometry::rectangle([0.0, 0.0], [4.0, 3.0]);
    let mut m = mesh_geometry(&g, &MeshSizing::uniform(0.5)).unwrap();
    let min0 = m.quality().min_angle_deg;
    for _ in 0..4 {
        let marked: Vec<bool> = (0..m.triangles.len())
            .map(|t| {
                let p = m.corners(t);
                let c = centroid(p);
                (c[0] - 1.0).hypot(c[1] - 1.0) < 0.5
            })
            .collect();
        let before = m.triangles.len();
        m = m.refine(&marked, Some(&g));
        m.check().unwrap();
        assert!(m.triangles.len() > before);
    }
    let q = m.quality();
    assert!((q.area - 12.0).abs() < 1e-12);
    assert!(
        q.min_angle_deg >= 0.5 * min0,
        "{} vs {min0}",
        q.min_angle_deg
    );
    assert!(q.h_min < 0.5 * 0.5 / 2.0, "refined near (1, 1): {q:?}");
    // Far from the marked spot the mesh is untouched: some edge still has the original size.
    assert!(q.h_max > 0.4);
}

#[test]
fn every_paper_geometry_meshes_with_tagged_boundaries() {
    let epsilon_box = Geometry {
        outer: Outer::Rectangle {
            min: [-12.0, -10.0],
            max: [12.0, 10.0],
        },
        holes: vec![
            Circle {
                centre: [-4.0, 0.0],
                radius: 2.0,
            },
            Circle {
                centre: [4.0, 0.0],
                radius: 2.0,
            },
        ],
        cuts: vec![],
    };
    let mut crack = pair();
    crack.cuts.push(Cut {
        a: [0.0, -2.0],
        b: [0.0, 2.0],
    });
    let acini = Geometry::disk_with_holes(
        15.0,
        (0..5)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 5.0;
                Circle {
                    centre: [6.0 * t.cos(), 6.0 * t.sin()],
                    radius: 1.2,
                }
            })
            .collect(),
    );
    let single = Geometry::disk_with_holes(
        15.0,
        vec![Circle {
            centre: [0.0, 0.0],
            radius: 2.0,
        }],
    );
    for (name, g) in [
        ("pair", pair()),
        ("epsilon box", epsilon_box),
        ("crack", crack),
        ("acini", acini),
        ("single", single),
    ] {
        let sizing = MeshSizing {
            h: 1.0,
            local: vec![LocalSize::NearHoles {
                h: 0.3,
                distance: 1.0,
            }],
        };
        let m = mesh_geometry(&g, &sizing).unwrap();
        m.check().unwrap();
        assert!(m.quality().min_angle_deg > 20.0, "{name}");
        for i in 0..g.holes.len() {
            let len: f64 = m
                .boundary_with(BoundaryTag::Hole(i))
                .map(|e| {
                    let (a, b) = (m.vertices[e.vertices[0]], m.vertices[e.vertices[1]]);
                    (a[0] - b[0]).hypot(a[1] - b[1])
                })
                .sum();
            let exact = std::f64::consts::TAU * g.holes[i].radius;
            assert!(
                (len - exact).abs() / exact < 0.01,
                "{name} hole {i}: {len} vs {exact}"
            );
        }
        assert!(m.boundary_with(BoundaryTag::Outer).count() > 0, "{name}");
        for c in 0..g.cuts.len() {
            for side in [-1, 1] {
                assert!(
                    m.boundary_with(BoundaryTag::Cut { cut: c, side }).count() > 0,
                    "{name}"
                );
            }
        }
        let tagged = m.boundary.len();
        let all = m.boundary_with(BoundaryTag::Outer).count()
            + (0..g.holes.len())
                .map(|i| m.boundary_with(BoundaryTag::Hole(i)).count())
                .sum::<usize>()
            + (0..g.cuts.len())
                .map(|c| {
                    [-1, 1]
                        .iter()
                        .map(|&s| {
                            m.boundary_with(BoundaryTag::Cut { cut: c, side: s })
                                .count()
                        })
                        .sum::<usize>()
                })
                .sum::<usize>();
        assert_eq!(
            tagged, all,
            "{name}: every boundary edge carries one of the geometry's tags"
        );
    }
}

/// Every cell of a marked refinement lies in the cell its parent map names: its centroid is
/// inside the parent, the children of a parent tile it (areas sum), and unmarked cells far from
/// the marked ones are their own single child.
#[test]
fn marked_refinement_names_each_cells_parent() {
    let g = Geometry::rectangle([0.0, 0.0], [4.0, 3.0]);
    let m = mesh_geometry(&g, &MeshSizing::uniform(0.5)).unwrap();
    let marked: Vec<bool> = (0..m.triangles.len()).map(|t| t % 5 == 0).collect();
    let (fine, parents) = m.refine_with_parents(&marked, Some(&g));
    assert_eq!(parents.len(), fine.triangles.len());
    let mut area = vec![0.0; m.triangles.len()];
    let mut children = vec![0usize; m.triangles.len()];
    for (t, &p) in parents.iter().enumerate() {
        area[p] += fine.area(t);
        children[p] += 1;
        let c = centroid(fine.corners(t));
        let q = m.corners(p);
        // Barycentric coordinates of c in the parent are all non-negative.
        let d =
            (q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (q[1][1] - q[0][1]);
        let l1 =
            ((c[0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[2][0] - q[0][0]) * (c[1] - q[0][1])) / d;
        let l2 =
            ((q[1][0] - q[0][0]) * (c[1] - q[0][1]) - (c[0] - q[0][0]) * (q[1][1] - q[0][1])) / d;
        assert!(
            l1 > -1e-12 && l2 > -1e-12 && 1.0 - l1 - l2 > -1e-12,
            "cell {t} outside parent {p}"
        );
    }
    for p in 0..m.triangles.len() {
        assert!(
            (area[p] - m.area(p)).abs() < 1e-12 * m.area(p).max(1.0),
            "parent {p}"
        );
        if marked[p] {
            assert!(children[p] >= 2, "marked cell {p} was split");
        }
    }
    assert!(children.contains(&1), "some cells stay whole");
}
