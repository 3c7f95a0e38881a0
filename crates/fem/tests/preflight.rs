//! The preflight's estimates and clearance checks against what meshing produces.

use fem::{Circle, Geometry, LocalSize, MeshSizing, mesh_geometry, preflight};

fn pair(half_distance: f64) -> Geometry {
    Geometry::disk_with_pair(15.0, half_distance, [2.0, 2.0])
}

#[test]
fn the_cell_estimate_is_within_30_percent_of_the_mesh() {
    let mut graded = MeshSizing::uniform(0.6);
    graded.local.push(LocalSize::NearHoles {
        h: 0.1,
        distance: 1.0,
    });
    // The tether pair's sizing: two seeded regions that overlap.
    let mut overlapping = graded.clone();
    overlapping.local.push(LocalSize::BetweenHoles {
        a: 0,
        b: 1,
        h: 0.1,
        half_width: 1.0,
    });
    for sizing in [
        MeshSizing::uniform(0.6),
        MeshSizing::uniform(0.3),
        graded,
        overlapping,
    ] {
        let e = preflight(&pair(4.0), &sizing).unwrap().cells as f64;
        let m = mesh_geometry(&pair(4.0), &sizing).unwrap().triangles.len() as f64;
        assert!((e / m - 1.0).abs() < 0.3, "estimate {e}, mesh {m}");
    }
}

#[test]
fn holes_too_close_to_the_boundary_or_each_other_are_named() {
    let s = MeshSizing::uniform(0.3);
    let mut g = pair(4.0);
    g.holes[1] = Circle {
        centre: [12.85, 0.0],
        radius: 2.0,
    };
    let e = preflight(&g, &s).unwrap_err().to_string();
    assert!(
        e.contains("hole 1") && e.contains("0.1500 from the outer circle"),
        "{e}"
    );
    let e = preflight(&pair(2.05), &s).unwrap_err().to_string();
    assert!(e.contains("holes 0 and 1 are 0.1000 apart"), "{e}");
    // Enough room at the sizes asked: accepted.
    assert!(preflight(&pair(2.2), &s).is_ok());
    // A finer size between the holes makes the same gap acceptable.
    let mut fine = s.clone();
    fine.local.push(LocalSize::Box {
        min: [-1.0, -1.0],
        max: [1.0, 1.0],
        h: 0.1,
    });
    assert!(preflight(&pair(2.05), &fine).is_ok());
}
