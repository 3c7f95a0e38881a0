//! Time and evaluations to the same tolerance on the two-well chain, for every method.
//! The counts are printed once per method before its timing.

#[path = "../crates/optim/tests/common/mod.rs"]
mod common;

use common::{TwoWellChain, compared_methods, reference_stiffness};
use criterion::{Criterion, criterion_group, criterion_main};
use optim::{Minimizer, Preconditioner, Stopping};

const ELEMENTS: usize = 1000;

fn stopping() -> Stopping {
    Stopping {
        gradient_tolerance: 1e-7,
        max_evaluations: 1_000_000,
        ..Default::default()
    }
}

fn chain_benches(c: &mut Criterion) {
    let chain = TwoWellChain::new(ELEMENTS, 0.6);
    let m_ref = reference_stiffness(&chain);
    let mut g = c.benchmark_group("two-well chain, 1000 elements, |g| < 1e-7");
    g.sample_size(10);
    for (name, method, pre) in compared_methods() {
        let p: Option<&dyn Preconditioner> = if pre { Some(&m_ref) } else { None };
        let r = method
            .minimize(&chain, chain.start(), &stopping(), p, &mut [])
            .unwrap();
        eprintln!(
            "| {name} | {} | {} | {} | {:.10e} | {:.1e} | {} |",
            r.evaluations,
            r.iterations,
            r.hessian_products,
            r.value,
            r.grad_inf_norm,
            r.termination.name()
        );
        g.bench_function(name, |b| {
            b.iter(|| {
                method
                    .minimize(&chain, chain.start(), &stopping(), p, &mut [])
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, chain_benches);
criterion_main!(benches);
