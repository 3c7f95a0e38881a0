//! The discrete energy against what it must be: patch tests, derivatives against finite
//! differences, serial against parallel.

use energy::{StrainEnergy, presets};
use fem::{
    BoundaryTag, Circle, Degree, DofMap, EnergyFunctional, Geometry, MeshSizing, Outer, Particle,
    Space, SpringModel, Springs, mesh_geometry,
};
use nalgebra::Matrix2;

fn pair_geometry() -> Geometry {
    Geometry::disk_with_holes(
        8.0,
        vec![
            Circle {
                centre: [-3.0, 0.0],
                radius: 1.0,
            },
            Circle {
                centre: [3.0, 0.0],
                radius: 1.2,
            },
        ],
    )
}

fn springs(model: SpringModel, free: bool) -> Springs {
    Springs {
        model,
        k: 10.0,
        particles: vec![
            Particle {
                hole: 0,
                centre: [-3.0, 0.0],
                radius: 1.0,
                contraction: 0.3,
            },
            Particle {
                hole: 1,
                centre: [3.0, 0.0],
                radius: 1.2,
                contraction: 0.2,
            },
        ],
        free_centres: free,
    }
}

/// A smooth, moderate displacement (det F stays well above 0).
fn wavy(p: [f64; 2]) -> [f64; 2] {
    [
        0.05 * (0.7 * p[0]).sin() * (0.4 * p[1]).cos(),
        0.04 * (0.5 * p[0] + 0.3 * p[1]).cos(),
    ]
}

fn setup(
    degree: Degree,
    model: SpringModel,
    free: bool,
) -> (EnergyFunctional<energy::FibreDensity>, Vec<f64>) {
    let g = pair_geometry();
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(1.0)).unwrap();
    let space = Space::new(&mesh, degree);
    let mut dofs = DofMap::all_free(&space);
    dofs.fix_nodes(&space, &space.nodes_on(&mesh, BoundaryTag::Outer), |_| {
        [0.0, 0.0]
    });
    let f = EnergyFunctional::new(
        &mesh,
        &space,
        &dofs,
        presets::bistable(),
        3,
        Some(springs(model, free)),
    )
    .unwrap();
    let mut u = vec![0.0; space.n_dofs()];
    for (n, p) in space.nodes.iter().enumerate() {
        let w = wavy(*p);
        u[2 * n] = w[0];
        u[2 * n + 1] = w[1];
    }
    let mut x = dofs.restrict(&u);
    if free {
        x.extend_from_slice(&[-2.9, 0.05, 3.1, -0.02]);
    }
    (f, x)
}

fn direction(n: usize, seed: f64) -> Vec<f64> {
    (0..n)
        .map(|i| 0.01 * ((i as f64 * 0.37 + seed).sin() + 0.3 * (i as f64 * 1.7).cos()))
        .collect()
}

#[test]
fn gradient_matches_a_directional_difference_of_the_energy() {
    for degree in [Degree::P1, Degree::P2] {
        for model in [SpringModel::StiffParticle, SpringModel::SoftCluster] {
            for free in [false, true] {
                let (f, x) = setup(degree, model, free);
                let n = f.dim();
                let mut g = vec![0.0; n];
                f.value_and_gradient(&x, &mut g);
                let d = direction(n, 0.3);
                let slope: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
                let h = 1e-6;
                let at = |t: f64| {
                    let y: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                    f.value_and_gradient(&y, &mut vec![0.0; n])
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (fd - slope).abs() < 1e-6 * (1.0 + slope.abs()),
                    "{degree:?} {model:?} free={free}: {fd} vs {slope}"
                );
            }
        }
    }
}

#[test]
fn hessian_products_match_differences_of_the_gradient_and_the_sparse_hessian() {
    for degree in [Degree::P1, Degree::P2] {
        for model in [SpringModel::StiffParticle, SpringModel::SoftCluster] {
            let (f, x) = setup(degree, model, true);
            let n = f.dim();
            let v = direction(n, 1.1);
            let mut hv = vec![0.0; n];
            f.hessian_vector(&x, &v, &mut hv);
            let h = 1e-6;
            let grad_at = |t: f64| {
                let y: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + t * b).collect();
                let mut g = vec![0.0; n];
                f.value_and_gradient(&y, &mut g);
                g
            };
            let (gp, gm) = (grad_at(h), grad_at(-h));
            let scale = hv.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            for k in 0..n {
                let fd = (gp[k] - gm[k]) / (2.0 * h);
                assert!(
                    (fd - hv[k]).abs() < 1e-5 * (1.0 + scale),
                    "{degree:?} {model:?} dof {k}: {fd} vs {}",
                    hv[k]
                );
            }
            let mut hv2 = vec![0.0; n];
            for (i, j, a) in f.hessian_triplets(&x) {
                hv2[i] += a * v[j];
            }
            // The faer matrix holds the same operator.
            let h = f.hessian_matrix(&x).unwrap();
            let mut hv3 = vec![0.0; n];
            for (j, col) in (0..n).map(|j| (j, h.as_ref().col_range(j))) {
                for (k, &i) in h.as_ref().row_idx()[col.clone()].iter().enumerate() {
                    hv3[i] += h.as_ref().val()[col.start + k] * v[j];
                }
            }
            for k in 0..n {
                assert!(
                    (hv3[k] - hv[k]).abs() < 1e-12 * (1.0 + scale),
                    "faer matrix, dof {k}"
                );
            }
            for k in 0..n {
                assert!(
                    (hv2[k] - hv[k]).abs() < 1e-12 * (1.0 + scale),
                    "triplets, dof {k}"
                );
            }
        }
    }
}

#[test]
fn serial_and_parallel_assembly_agree_bitwise() {
    for degree in [Degree::P1, Degree::P2] {
        let (mut f, x) = setup(degree, SpringModel::StiffParticle, true);
        let n = f.dim();
        let (mut gp, mut gs) = (vec![0.0; n], vec![0.0; n]);
        let ep = f.value_and_gradient(&x, &mut gp);
        f.set_parallel(false);
        let es = f.value_and_gradient(&x, &mut gs);
        assert_eq!(ep.to_bits(), es.to_bits());
        assert!(gp.iter().zip(&gs).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn affine_displacements_pass_the_patch_test() {
    // On a rectangle with every boundary node on the affine map, u = (A − I) x gives F = A in
    // every cell: Π = W(A)·area exactly and a vanishing gradient at the interior nodes.
    let g = Geometry {
        outer: Outer::Rectangle {
            min: [0.0, 0.0],
            max: [3.0, 2.0],
        },
        holes: vec![],
        cuts: vec![],
    };
    let a = Matrix2::new(1.1, 0.2, -0.05, 0.9);
    let affine = |p: [f64; 2]| {
        [
            (a[(0, 0)] - 1.0) * p[0] + a[(0, 1)] * p[1],
            a[(1, 0)] * p[0] + (a[(1, 1)] - 1.0) * p[1],
        ]
    };
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(0.4)).unwrap();
    for degree in [Degree::P1, Degree::P2] {
        let space = Space::new(&mesh, degree);
        let mut dofs = DofMap::all_free(&space);
        dofs.fix_nodes(&space, &space.nodes_on(&mesh, BoundaryTag::Outer), affine);
        let density = presets::bistable();
        let expected = density.energy(&a) * 6.0;
        let f = EnergyFunctional::new(&mesh, &space, &dofs, density, 4, None).unwrap();
        let mut u = vec![0.0; space.n_dofs()];
        for (n, p) in space.nodes.iter().enumerate() {
            let v = affine(*p);
            u[2 * n] = v[0];
            u[2 * n + 1] = v[1];
        }
        let x = dofs.restrict(&u);
        let mut grad = vec![0.0; f.dim()];
        let e = f.value_and_gradient(&x, &mut grad);
        assert!(
            (e - expected).abs() < 1e-12 * expected.abs().max(1.0),
            "{degree:?}: {e} vs {expected}"
        );
        let gmax = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(gmax < 1e-12, "{degree:?}: interior gradient {gmax}");
    }
}

#[test]
fn an_inverted_state_has_infinite_energy() {
    let (f, mut x) = setup(Degree::P2, SpringModel::StiffParticle, false);
    for v in x.iter_mut().take(40) {
        *v = -50.0;
    }
    assert_eq!(
        f.value_and_gradient(&x, &mut vec![0.0; f.dim()]),
        f64::INFINITY
    );
}
