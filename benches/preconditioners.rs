//! The preconditioners' set-up and apply on the fixed-mesh tether pair (P2 on curved cells,
//! ε = 0.01 R, 87 504 unknowns), in unknowns per second: the rest-stiffness factor (the
//! default), the scalar factor, and the scalar multigrid (docs/solver).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use optim::Preconditioner;
use scenarios::{PreconditionerName, functional, load_at, mesh, preconditioner, space};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("preconditioner");
    group.sample_size(10);
    let s = scenarios::tether_pair_fixed();
    let mesh = mesh(&s).unwrap();
    let space = space(&s, &mesh);
    let mut f = functional(&s, &mesh, &space, load_at(&s, 0.25)).unwrap();
    let n = f.dim();
    group.throughput(Throughput::Elements(n as u64));
    let r: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
    let mut z = vec![0.0; n];
    for kind in [
        PreconditionerName::ReferenceStiffness,
        PreconditionerName::ScalarReferenceStiffness,
        PreconditionerName::ScalarMultigrid,
    ] {
        let mut scene = s.clone();
        scene.solver.preconditioner = kind;
        let par = fem::Parallelism::Rayon;
        group.bench_function(format!("set-up, {kind:?}"), |b| {
            b.iter(|| preconditioner(&scene, &space, &mut f, par).unwrap())
        });
        let m = preconditioner(&scene, &space, &mut f, par)
            .unwrap()
            .unwrap();
        group.bench_function(format!("apply, {kind:?}"), |b| {
            b.iter(|| m.apply(&r, &mut z))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
