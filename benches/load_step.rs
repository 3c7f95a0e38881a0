//! What changing the load between two quasi-static steps costs: `set_load` on the functional
//! against building the functional again (dof map, J⁻¹, dof tables and gather lists, spring
//! edges, the G_ε matrix), which is what every load step paid before the load became a
//! parameter. The tether pair at its default mesh, P1 with ε = 0 and P2 with ε = 0.05.

use criterion::{Criterion, criterion_group, criterion_main};
use fem::{Degree, Space};
use scenarios::{functional, load_at, mesh, tether_pair_fixed};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("load step");
    group.sample_size(10);
    for (degree, epsilon) in [(Degree::P1, 0.0), (Degree::P2, 0.05)] {
        let mut s = tether_pair_fixed();
        s.discretisation.degree = degree;
        s.epsilon = epsilon;
        let mesh = mesh(&s).unwrap();
        let space = Space::new(&mesh, degree);
        let mut f = functional(&s, &mesh, &space, load_at(&s, 0.25)).unwrap();
        let id = format!("{degree:?} eps={epsilon} {} cells", mesh.triangles.len());
        group.bench_function(format!("rebuild functional, {id}"), |b| {
            b.iter(|| functional(&s, &mesh, &space, load_at(&s, 0.5)).unwrap())
        });
        let loads = [load_at(&s, 0.5), load_at(&s, 0.75)];
        let mut k = 0;
        group.bench_function(format!("set_load, {id}"), |b| {
            b.iter(|| {
                k += 1;
                f.set_load(&loads[k % 2]).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
