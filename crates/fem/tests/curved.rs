//! Isoparametric P2 cells along the circles: the discrete domain, and so every integral over
//! it, converges at fourth order where straight cells stop at second.

use energy::{StrainEnergy, presets};
use fem::{EnergyFunctional, Geometry, MeshSizing, Parallelism, Space, mesh_geometry};
use nalgebra::Matrix2;

/// The energy of the uniform stretch u = 0.01 x on every level of a nested ladder, divided by
/// the density there: the area of the discrete domain. P2 (curved or not) represents u exactly,
/// so the bulk kernel integrates W(1.01 I) over the cells' images and nothing else.
fn area_errors(curved: bool) -> Vec<(f64, f64)> {
    let g = Geometry::disk_with_pair(3.0, 1.0, [0.5, 0.6]);
    let exact = g.area();
    let density = presets::bistable();
    let w = density.energy(&Matrix2::new(1.01, 0.0, 0.0, 1.01));
    let mut mesh = mesh_geometry(&g, &MeshSizing::uniform(0.8)).unwrap();
    let mut out = Vec::new();
    // Uniform refinement halves every edge: h relative to the coarsest level is 2^-level (the
    // coarse mesh's own h_max is not, its longest edges are outliers).
    for level in 0..4 {
        let space = if curved {
            Space::curved(&mesh, fem::Degree::P2, &g)
        } else {
            Space::new(&mesh, fem::Degree::P2)
        };
        let f = EnergyFunctional::builder(&mesh, &space, presets::bistable())
            .quadrature_degree(2)
            .build()
            .unwrap();
        let x: Vec<f64> = space
            .nodes
            .iter()
            .flat_map(|p| [0.01 * p[0], 0.01 * p[1]])
            .collect();
        let mut grad = vec![0.0; f.dim()];
        let e = f.value_and_gradient(&x, &mut grad, &mut f.workspace(Parallelism::Serial));
        let h = 0.5f64.powi(level);
        out.push((h, (e / w - exact).abs() / exact));
        mesh = mesh.refine_uniformly(Some(&g));
    }
    out
}

fn rates(errors: &[(f64, f64)]) -> Vec<f64> {
    errors
        .windows(2)
        .map(|w| (w[0].1 / w[1].1).ln() / (w[0].0 / w[1].0).ln())
        .collect()
}

#[test]
fn curved_cells_give_the_domain_to_fourth_order_and_straight_ones_to_second() {
    let straight = area_errors(false);
    let curved = area_errors(true);
    let (rs, rc) = (rates(&straight), rates(&curved));
    eprintln!("straight {straight:?} rates {rs:?}\ncurved {curved:?} rates {rc:?}");
    for r in &rs {
        assert!((r - 2.0).abs() < 0.3, "straight-cell area rates {rs:?}");
    }
    for r in &rc {
        assert!(*r > 3.6, "curved-cell area rates {rc:?}");
    }
    assert!(curved.last().unwrap().1 < 1e-2 * straight.last().unwrap().1);
}
