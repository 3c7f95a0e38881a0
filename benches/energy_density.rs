//! Cost per quadrature point of the strain-energy densities: (W, P) as the fused energy+gradient
//! assembly needs it, and (W, P, ∂P/∂F) for Hessian products.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use energy::{CubicLaw, NumericalAverage, StrainEnergy, presets, rotation};
use nalgebra::Matrix2;

/// Deformation gradients spread over the range a simulation visits (0.15 ≤ λ ≤ 1.6).
fn points(n: usize) -> Vec<Matrix2<f64>> {
    (0..n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let l1 = 0.15 + 1.2 * ((7.0 * t).sin() * 0.5 + 0.5);
            let l2 = 0.5 + 1.1 * ((11.0 * t).cos() * 0.5 + 0.5);
            rotation(13.0 * t) * Matrix2::new(l1, 0.0, 0.0, l2) * rotation(-5.0 * t)
        })
        .collect()
}

fn bench_density(c: &mut Criterion, name: &str, s: &dyn StrainEnergy, n: usize) {
    let fs = points(n);
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("energy", |b| {
        b.iter(|| fs.iter().map(|f| s.energy(black_box(f))).sum::<f64>())
    });
    g.bench_function("energy+stress", |b| {
        b.iter(|| {
            fs.iter()
                .map(|f| {
                    let (w, p) = s.energy_and_stress(black_box(f));
                    w + p[(0, 1)]
                })
                .sum::<f64>()
        })
    });
    g.bench_function("energy+stress+tangent", |b| {
        b.iter(|| {
            fs.iter()
                .map(|f| {
                    let (w, p, t) = s.energy_stress_tangent(black_box(f));
                    w + p[(0, 1)] + t[(1, 2)]
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

fn densities(c: &mut Criterion) {
    bench_density(c, "bistable closed form", &presets::bistable(), 4096);
    bench_density(c, "monostable closed form", &presets::monostable(), 4096);
    let cubic = NumericalAverage::new(CubicLaw::new(1.0).unwrap(), 64, None).unwrap();
    bench_density(c, "cubic law, 64-point average", &cubic, 256);
}

criterion_group!(benches, densities);
criterion_main!(benches);
