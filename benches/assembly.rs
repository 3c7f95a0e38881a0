//! Fused energy + gradient and Hessian–vector product of the bulk term, P1 and P2, on meshes of
//! about 10⁴ and 10⁵ cells (10⁶ with ASSEMBLY_BENCH_LARGE=1), one thread and all threads.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fem::{Degree, EnergyFunctional, Geometry, MeshSizing, Parallelism, Space, mesh_geometry};

fn functional(h: f64, degree: Degree) -> (EnergyFunctional<energy::FibreDensity>, Vec<f64>) {
    let g = Geometry::rectangle([0.0, 0.0], [10.0, 10.0]);
    let mesh = mesh_geometry(&g, &MeshSizing::uniform(h)).unwrap();
    let space = Space::new(&mesh, degree);
    let f = EnergyFunctional::builder(&mesh, &space, energy::presets::bistable())
        .build()
        .unwrap();
    let x: Vec<f64> = (0..f.dim())
        .map(|i| 0.01 * (i as f64 * 0.1).sin())
        .collect();
    (f, x)
}

fn bench(c: &mut Criterion) {
    let mut sizes = vec![0.14, 0.045];
    if std::env::var_os("ASSEMBLY_BENCH_LARGE").is_some() {
        sizes.push(0.014);
    }
    let mut group = c.benchmark_group("bulk assembly");
    group.sample_size(10);
    for &h in &sizes {
        for degree in [Degree::P1, Degree::P2] {
            let (f, x) = functional(h, degree);
            let cells = f.n_cells();
            group.throughput(Throughput::Elements(cells as u64));
            let mut g = vec![0.0; f.dim()];
            let mut hv = vec![0.0; f.dim()];
            for parallelism in [Parallelism::Serial, Parallelism::Rayon] {
                let parallel = parallelism == Parallelism::Rayon;
                let mut ws = f.workspace(parallelism);
                let threads = if parallel {
                    rayon::current_num_threads()
                } else {
                    1
                };
                let id = format!("{degree:?} {cells} cells {threads} thread(s)");
                group.bench_function(BenchmarkId::new("energy+gradient", &id), |b| {
                    b.iter(|| f.value_and_gradient(&x, &mut g, &mut ws))
                });
                group.bench_function(BenchmarkId::new("hessian-vector", &id), |b| {
                    b.iter(|| f.hessian_vector(&x, &x, &mut hv, &mut ws))
                });
                if !parallel && cells < 500_000 {
                    // Serial by construction (cell matrices by unit Hv columns, then faer).
                    group.bench_function(BenchmarkId::new("sparse hessian", &id), |b| {
                        b.iter(|| f.hessian_matrix(&x).unwrap())
                    });
                }
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
