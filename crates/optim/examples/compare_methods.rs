//! Compares every method on 12 two-well chains (4 mean stretches in the spinodal region × 3
//! starting wiggles, 1000 elements, |∇f|∞ < 1e-7) and prints a Markdown table: evaluations,
//! time, and how often each reaches an energy no higher than PR+ CG (the authors' method).
//!
//! cargo run --release -p optim --example compare_methods

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::{TwoWellChain, compared_methods, reference_stiffness};
use optim::{Minimizer, Preconditioner, Stopping};

fn main() {
    let methods = compared_methods();
    let stopping = Stopping {
        gradient_tolerance: 1e-7,
        max_evaluations: 1_000_000,
        ..Default::default()
    };
    let instances: Vec<(f64, usize)> = [0.45, 0.55, 0.65, 0.75]
        .iter()
        .flat_map(|&l| (0..3).map(move |s| (l, s)))
        .collect();
    // rows[method] = (evaluations, hessian products, seconds, energies, converged count)
    let mut rows = vec![(0usize, 0usize, 0.0f64, Vec::new(), 0usize); methods.len()];
    for &(stretch, seed) in &instances {
        let chain = TwoWellChain::new(1000, stretch);
        let m_ref = reference_stiffness(&chain);
        for (k, (_, method, pre)) in methods.iter().enumerate() {
            let p: Option<&dyn Preconditioner> = if *pre { Some(&m_ref) } else { None };
            let t = Instant::now();
            let r = method
                .minimize(&chain, chain.start_with(seed), &stopping, p, &mut [])
                .unwrap();
            let row = &mut rows[k];
            row.0 += r.evaluations;
            row.1 += r.hessian_products;
            row.2 += t.elapsed().as_secs_f64();
            row.3.push(r.value);
            row.4 += r.termination.converged() as usize;
        }
    }
    let reference = rows[0].3.clone();
    println!(
        "| method | evaluations | Hessian products | time (s) | converged | E ≤ E(PR+) | mean (E − E(PR+))/E(PR+) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for ((name, _, _), (evals, hv, secs, energies, conv)) in methods.iter().zip(&rows) {
        let wins = energies
            .iter()
            .zip(&reference)
            .filter(|(e, r)| **e <= **r * (1.0 + 1e-9))
            .count();
        let mean_rel: f64 = energies
            .iter()
            .zip(&reference)
            .map(|(e, r)| (e - r) / r)
            .sum::<f64>()
            / energies.len() as f64;
        println!(
            "| {name} | {evals} | {hv} | {secs:.3} | {conv}/{n} | {wins}/{n} | {mean_rel:+.3} |",
            n = instances.len()
        );
    }
}
