//! The discrete energy against what it must be: patch tests, derivatives against finite
//! differences, serial against parallel.

use energy::{StrainEnergy, presets};
use fem::{
    BoundaryTag, Degree, DofMap, EnergyFunctional, Geometry, Load, MeshSizing, Parallelism,
    ParticleModel, ParticleSet, Space, mesh_geometry,
};
use nalgebra::Matrix2;

mod common;
use common::symmetric_product;

fn pair_geometry() -> Geometry {
    Geometry::disk_with_pair(8.0, 3.0, [1.0, 1.2])
}

fn particles(model: ParticleModel, free: bool) -> ParticleSet {
    ParticleSet::on_holes(&pair_geometry().holes, model, 10.0, free)
}

fn load() -> Load {
    Load::contraction(vec![0.3, 0.2])
}

/// The spaces the derivative tests cover: P1, straight P2 and isoparametric P2 (curved along
/// the circles).
const SPACES: [(Degree, bool); 3] = [(Degree::P1, false), (Degree::P2, false), (Degree::P2, true)];

const SPRING_MODELS: [ParticleModel; 2] =
    [ParticleModel::StiffParticle, ParticleModel::SoftCluster];

/// A smooth, moderate displacement (det F stays well above 0).
fn wavy(p: [f64; 2]) -> [f64; 2] {
    [
        0.05 * (0.7 * p[0]).sin() * (0.4 * p[1]).cos(),
        0.04 * (0.5 * p[0] + 0.3 * p[1]).cos(),
    ]
}

fn setup(
    degree: Degree,
    model: ParticleModel,
    free: bool,
) -> (EnergyFunctional<energy::FibreDensity>, Vec<f64>) {
    setup_with(degree, false, model, free, &load())
}

fn setup_with(
    degree: Degree,
    curved: bool,
    model: ParticleModel,
    free: bool,
    load: &Load,
) -> (EnergyFunctional<energy::FibreDensity>, Vec<f64>) {
    let g = pair_geometry();
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(1.0)).unwrap();
    let space = if curved {
        Space::curved(&mesh, degree, &g)
    } else {
        Space::new(&mesh, degree)
    };
    let mut dofs = DofMap::all_free(&space);
    dofs.fix_nodes(&space, &space.nodes_on(&mesh, BoundaryTag::Outer), |_| {
        [0.0, 0.0]
    });
    let f = EnergyFunctional::builder(&mesh, &space, presets::bistable())
        .dofs(dofs)
        .quadrature_degree(3)
        .particles(particles(model, free), load.clone())
        .build()
        .unwrap();
    let dofs = f.dofs();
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
    for (degree, curved) in SPACES {
        for model in SPRING_MODELS {
            for free in [false, true] {
                let (f, x) = setup_with(degree, curved, model, free, &load());
                assert_eq!(f.curved_cells() > 0, curved);
                let mut ws = f.workspace(Parallelism::Rayon);
                let n = f.dim();
                let mut g = vec![0.0; n];
                f.value_and_gradient(&x, &mut g, &mut ws);
                let d = direction(n, 0.3);
                let slope: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
                let h = 1e-6;
                let mut at = |t: f64| {
                    let y: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                    f.value_and_gradient(&y, &mut vec![0.0; n], &mut ws)
                };
                let fd = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (fd - slope).abs() < 1e-6 * (1.0 + slope.abs()),
                    "{degree:?} curved={curved} {model:?} free={free}: {fd} vs {slope}"
                );
            }
        }
    }
}

#[test]
fn hessian_products_match_differences_of_the_gradient_and_the_sparse_hessian() {
    for (degree, curved) in SPACES {
        for (model, free) in SPRING_MODELS
            .into_iter()
            .flat_map(|m| [(m, true), (m, false)])
        {
            let (f, x) = setup_with(degree, curved, model, free, &load());
            let mut ws = f.workspace(Parallelism::Rayon);
            let n = f.dim();
            let v = direction(n, 1.1);
            let mut hv = vec![0.0; n];
            f.hessian_vector(&x, &v, &mut hv, &mut ws);
            let h = 1e-6;
            let mut grad_at = |t: f64| {
                let y: Vec<f64> = x.iter().zip(&v).map(|(a, b)| a + t * b).collect();
                let mut g = vec![0.0; n];
                f.value_and_gradient(&y, &mut g, &mut ws);
                g
            };
            let (gp, gm) = (grad_at(h), grad_at(-h));
            let scale = hv.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            for k in 0..n {
                let fd = (gp[k] - gm[k]) / (2.0 * h);
                assert!(
                    (fd - hv[k]).abs() < 1e-5 * (1.0 + scale),
                    "{degree:?} curved={curved} {model:?} dof {k}: {fd} vs {}",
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
            // The lower triangle on its pattern, applied as the symmetric matrix it stands for.
            let lower = f.hessian_lower_matrix(&x, Parallelism::Rayon).unwrap();
            let hv4 = symmetric_product(&lower, &v);
            for k in 0..n {
                assert!(
                    (hv4[k] - hv[k]).abs() < 1e-12 * (1.0 + scale),
                    "{degree:?} curved={curved} {model:?} free={free}: lower matrix, dof {k}: {} vs {}",
                    hv4[k],
                    hv[k]
                );
            }
        }
    }
}

/// A mesh of several of the assembly's blocks of cells (8 192 each), so that blocks and the
/// parallel chunks within them are both exercised.
#[test]
fn the_lower_hessian_is_bitwise_the_same_on_any_thread_count_and_reuses_its_pattern() {
    let mesh = mesh_geometry(
        &Geometry::rectangle([0.0, 0.0], [10.0, 10.0]),
        &MeshSizing::uniform(0.07),
    )
    .unwrap();
    assert!(
        mesh.triangles.len() > 2 * 8192,
        "{} cells",
        mesh.triangles.len()
    );
    // With G_ε too: its pairs join neighbouring cells and go into the pattern by columns.
    for (degree, epsilon) in [(Degree::P1, 0.0), (Degree::P2, 0.0), (Degree::P2, 0.05)] {
        let space = Space::new(&mesh, degree);
        let mut dofs = DofMap::all_free(&space);
        let left: Vec<usize> = (0..space.nodes.len())
            .filter(|&k| space.nodes[k][0] < 1e-9)
            .collect();
        dofs.fix_nodes(&space, &left, |_| [0.0, 0.0]);
        let mut builder = EnergyFunctional::builder(&mesh, &space, presets::bistable()).dofs(dofs);
        if epsilon > 0.0 {
            builder = builder.higher_gradient(epsilon, 60.0);
        }
        let f = builder.build().unwrap();
        let degree = format!("{degree:?} eps={epsilon}");
        let n = f.dim();
        let at = |phase: f64| -> Vec<f64> {
            (0..n)
                .map(|i| 0.001 * (i as f64 * 0.1 + phase).sin())
                .collect()
        };
        let (x, y) = (at(0.0), at(1.0));
        let mut ws = f.workspace(Parallelism::Rayon);
        for z in [&x, &y] {
            let e = f.value_and_gradient(z, &mut vec![0.0; n], &mut ws);
            assert!(
                e.is_finite(),
                "{degree:?}: a state beyond the barrier ({e})"
            );
        }
        let parallel = f.hessian_lower_matrix(&x, Parallelism::Rayon).unwrap();
        let serial = f.hessian_lower_matrix(&x, Parallelism::Serial).unwrap();
        let bits = |m: &faer::sparse::SparseColMat<usize, f64>| -> Vec<u64> {
            m.as_ref().val().iter().map(|v| v.to_bits()).collect()
        };
        assert_eq!(parallel.as_ref().row_idx(), serial.as_ref().row_idx());
        assert_eq!(
            bits(&parallel),
            bits(&serial),
            "{degree:?}: serial against parallel"
        );
        // Pools of other sizes split the column ranges and the scatter differently.
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let m = pool.install(|| f.hessian_lower_matrix(&x, Parallelism::Rayon).unwrap());
            assert_eq!(m.as_ref().row_idx(), serial.as_ref().row_idx());
            assert_eq!(bits(&m), bits(&serial), "{degree:?}: {threads} threads");
        }
        // The pattern is the lower half of the triplets' pairs, every diagonal included.
        let mut expected: Vec<(usize, usize)> = f
            .hessian_triplets(&x)
            .into_iter()
            .filter(|&(i, j, _)| i >= j)
            .map(|(i, j, _)| (j, i))
            .chain((0..n).map(|j| (j, j)))
            .collect();
        expected.sort_unstable();
        expected.dedup();
        let l = parallel.as_ref();
        let stored: Vec<(usize, usize)> = (0..n)
            .flat_map(|j| l.row_idx()[l.col_range(j)].iter().map(move |&i| (j, i)))
            .collect();
        assert_eq!(stored, expected, "{degree:?}: the pattern");
        let pattern = f.hessian_pattern(Parallelism::Rayon).unwrap();
        assert_eq!(pattern.nnz(), parallel.as_ref().row_idx().len());
        for j in 0..n {
            assert_eq!(
                parallel.as_ref().row_idx_of_col_raw(j)[0],
                j,
                "diagonal {j}"
            );
        }
        let reused = f
            .hessian_lower_matrix_with(&pattern, &y, Parallelism::Rayon)
            .unwrap();
        let fresh = f.hessian_lower_matrix(&y, Parallelism::Rayon).unwrap();
        assert_eq!(bits(&reused), bits(&fresh), "{degree:?}: a reused pattern");
        // And the same operator as the Hessian–vector product at y.
        let v = at(2.0);
        let mut hv = vec![0.0; n];
        f.hessian_vector(&y, &v, &mut hv, &mut ws);
        let lv = symmetric_product(&reused, &v);
        let scale = hv.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        for k in 0..n {
            assert!(
                (lv[k] - hv[k]).abs() < 1e-12 * (1.0 + scale),
                "{degree:?}: dof {k}: {} vs {} (scale {scale})",
                lv[k],
                hv[k]
            );
        }
    }
}

#[test]
fn serial_and_parallel_assembly_agree_bitwise() {
    for degree in [Degree::P1, Degree::P2] {
        let (f, x) = setup(degree, ParticleModel::StiffParticle, true);
        let n = f.dim();
        let (mut gp, mut gs) = (vec![0.0; n], vec![0.0; n]);
        let ep = f.value_and_gradient(&x, &mut gp, &mut f.workspace(Parallelism::Rayon));
        let es = f.value_and_gradient(&x, &mut gs, &mut f.workspace(Parallelism::Serial));
        assert_eq!(ep.to_bits(), es.to_bits());
        assert!(gp.iter().zip(&gs).all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}

#[test]
fn affine_displacements_pass_the_patch_test() {
    // On a rectangle with every boundary node on the affine map, u = (A − I) x gives F = A in
    // every cell: Π = W(A)·area exactly and a vanishing gradient at the interior nodes.
    let g = Geometry::rectangle([0.0, 0.0], [3.0, 2.0]);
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
        let f = EnergyFunctional::builder(&mesh, &space, density)
            .dofs(dofs.clone())
            .quadrature_degree(4)
            .build()
            .unwrap();
        let mut u = vec![0.0; space.n_dofs()];
        for (n, p) in space.nodes.iter().enumerate() {
            let v = affine(*p);
            u[2 * n] = v[0];
            u[2 * n + 1] = v[1];
        }
        let x = dofs.restrict(&u);
        let mut grad = vec![0.0; f.dim()];
        let e = f.value_and_gradient(&x, &mut grad, &mut f.workspace(Parallelism::Rayon));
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
    let (f, mut x) = setup(Degree::P2, ParticleModel::StiffParticle, false);
    for v in x.iter_mut().take(40) {
        *v = -50.0;
    }
    assert_eq!(
        f.value_and_gradient(
            &x,
            &mut vec![0.0; f.dim()],
            &mut f.workspace(Parallelism::Rayon)
        ),
        f64::INFINITY
    );
}

/// Energy and gradient at x, bit patterns.
fn evaluate_bits(f: &EnergyFunctional<energy::FibreDensity>, x: &[f64]) -> Vec<u64> {
    let mut g = vec![0.0; f.dim()];
    let e = f.value_and_gradient(x, &mut g, &mut f.workspace(Parallelism::Serial));
    std::iter::once(e).chain(g).map(f64::to_bits).collect()
}

#[test]
fn a_new_load_gives_the_functional_built_with_that_load() {
    let held = vec![[-3.02, 0.01], [2.99, -0.01]];
    for degree in [Degree::P1, Degree::P2] {
        for (model, free) in [
            (ParticleModel::StiffParticle, true),
            (ParticleModel::StiffParticle, false),
            (ParticleModel::SoftCluster, true),
            (ParticleModel::SoftCluster, false),
            (ParticleModel::Prescribed, false),
        ] {
            // Held centres (and so moved prescribed boundaries) where centres are not unknowns.
            let later = Load {
                contraction: vec![0.12, -0.08],
                centres: (!free).then(|| held.clone()),
            };
            let (mut f, _) = setup(degree, model, free);
            let (fresh, x) = setup_with(degree, false, model, free, &later);
            f.set_load(&later).unwrap();
            let case = format!("{degree:?} {model:?} free = {free}");
            // A state inside the domain of the energy, so every comparison below is of numbers.
            let e = f64::from_bits(evaluate_bits(&fresh, &x)[0]);
            assert!(e.is_finite(), "{case}: energy {e}");
            assert_eq!(f.dofs(), fresh.dofs(), "{case}: prescribed values");
            assert_eq!(f.centres(&x), fresh.centres(&x), "{case}: centres");
            assert_eq!(
                evaluate_bits(&f, &x),
                evaluate_bits(&fresh, &x),
                "{case}: energy and gradient"
            );
            assert_eq!(
                f.hessian_triplets(&x),
                fresh.hessian_triplets(&x),
                "{case}: Hessian"
            );
        }
    }
}

#[test]
fn held_centres_act_as_the_centre_unknowns_at_those_values() {
    let held = [[-2.9, 0.05], [3.1, -0.02]];
    for model in SPRING_MODELS {
        let (free, x_free) = setup(Degree::P2, model, true);
        let (mut fixed, x) = setup(Degree::P2, model, false);
        fixed
            .set_load(&Load {
                contraction: load().contraction,
                centres: Some(held.to_vec()),
            })
            .unwrap();
        assert_eq!(fixed.centres(&x), held.to_vec());
        let mut ws = free.workspace(Parallelism::Serial);
        let (mut g_free, mut g_fixed) = (vec![0.0; free.dim()], vec![0.0; fixed.dim()]);
        let e_free = free.value_and_gradient(&x_free, &mut g_free, &mut ws);
        let e_fixed = fixed.value_and_gradient(&x, &mut g_fixed, &mut ws);
        assert_eq!(e_free.to_bits(), e_fixed.to_bits(), "{model:?}");
        assert_eq!(g_free[..fixed.dim()], g_fixed[..], "{model:?}");
    }
}

#[test]
fn a_load_of_the_wrong_length_or_range_is_refused() {
    let (mut f, _) = setup(Degree::P1, ParticleModel::StiffParticle, true);
    let e = f.set_load(&Load::contraction(vec![0.1])).unwrap_err();
    assert!(
        e.to_string().contains("1 contraction for 2 particles"),
        "{e}"
    );
    let e = f.set_load(&Load::contraction(vec![0.1, 1.5])).unwrap_err();
    assert!(e.to_string().contains("particle 1 contraction"), "{e}");
    // Free centres are unknowns: the load cannot hold them too.
    let e = f
        .set_load(&Load {
            contraction: vec![0.1, 0.1],
            centres: Some(vec![[-3.0, 0.0], [3.0, 0.0]]),
        })
        .unwrap_err();
    assert!(
        e.to_string().contains("holds centres that are unknowns"),
        "{e}"
    );
}

#[test]
fn a_pattern_of_another_functional_is_refused() {
    let mesh = mesh_geometry(
        &Geometry::rectangle([0.0, 0.0], [4.0, 4.0]),
        &MeshSizing::uniform(0.5),
    )
    .unwrap();
    let space = Space::new(&mesh, Degree::P1);
    let left: Vec<usize> = (0..space.nodes.len())
        .filter(|&k| space.nodes[k][0] < 1e-9)
        .collect();
    // The same mesh and the same number of unknowns, other ones free.
    let holding = |component: usize| {
        let mut dofs = DofMap::all_free(&space);
        dofs.fix_component(&space, &left, component, |_| 0.0);
        EnergyFunctional::builder(&mesh, &space, presets::bistable())
            .dofs(dofs)
            .build()
            .unwrap()
    };
    let (a, b) = (holding(0), holding(1));
    assert_eq!(a.dim(), b.dim());
    let pattern = a.hessian_pattern(Parallelism::Rayon).unwrap();
    let x = vec![0.0; b.dim()];
    let err = b
        .hessian_lower_matrix_with(&pattern, &x, Parallelism::Rayon)
        .unwrap_err()
        .to_string();
    assert!(err.contains("another functional's"), "{err}");
    assert!(
        a.hessian_lower_matrix_with(&pattern, &x, Parallelism::Rayon)
            .is_ok()
    );
}
