//! What a method's pieces cost on the tether pair's functional at a mesh scale (best of five,
//! all threads), at the first load step's starting field: an energy-and-gradient evaluation,
//! a matrix-free Hessian–vector product, the Hessian assembled on a kept pattern and a product
//! with it (both triangles stored, rows in parallel); and for each preconditioner kind
//! (`reference-stiffness`, `scalar-reference-stiffness`, `scalar-multigrid`) its set-up, an
//! apply, the entries it stores, and the iterations of preconditioned CG on the rest stiffness
//! K₀ x = b to 10⁻⁸ (how well it approximates K₀).
//!
//! ```sh
//! cargo run --release -p scenarios --example newton_costs -- 1.0
//! ```

use std::time::Instant;

use optim::{Objective, Preconditioner, SymmetricMatrix};
use scenarios::{
    FeObjective, PreconditionerName, functional, initial_guess, load_at, mesh, preconditioner,
    space,
};

fn best(mut f: impl FnMut()) -> f64 {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Preconditioned CG on A x = b from 0 until ‖r‖ ≤ 10⁻⁸ ‖b‖ (at most 2 000 iterations).
fn pcg_iterations(a: &SymmetricMatrix, m: &dyn Preconditioner, b: &[f64]) -> usize {
    let n = b.len();
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let (mut r, mut z, mut ad) = (b.to_vec(), vec![0.0; n], vec![0.0; n]);
    m.apply(&r, &mut z);
    let mut d = z.clone();
    let mut rz = dot(&r, &z);
    let target = 1e-8 * dot(b, b).sqrt();
    for it in 1..=2000 {
        a.apply_to(&d, &mut ad);
        let alpha = rz / dot(&d, &ad);
        for (ri, adi) in r.iter_mut().zip(&ad) {
            *ri -= alpha * adi;
        }
        if dot(&r, &r).sqrt() <= target {
            return it;
        }
        m.apply(&r, &mut z);
        let next = dot(&r, &z);
        for (di, zi) in d.iter_mut().zip(&z) {
            *di = zi + next / rz * *di;
        }
        rz = next;
    }
    usize::MAX
}

fn main() {
    let scale: f64 = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 1.0,
        Some(Ok(f)) if f > 0.0 => f,
        Some(_) => {
            eprintln!("the mesh scale must be a number > 0");
            std::process::exit(2)
        }
    };
    let mut s = scenarios::tether_pair_fixed();
    s.mesh.scale(scale);
    // Variants, to see which term a preconditioner copes with: no G_ε, fixed centres.
    for variant in std::env::args().skip(2) {
        match variant.as_str() {
            "no-epsilon" => s.epsilon = 0.0,
            "fixed-centres" => s.particles.free_centres = false,
            other => panic!("unknown variant {other}: no-epsilon, fixed-centres"),
        }
    }
    let mesh = mesh(&s).unwrap();
    let space = space(&s, &mesh);
    let par = fem::Parallelism::Rayon;
    let n_particles = s.particles.contraction.len();
    let at_rest = functional(&s, &mesh, &space, fem::Load::none(n_particles)).unwrap();
    let zero = at_rest.unknowns(&vec![0.0; at_rest.dofs().free_index.len()]);
    let rest_lower = at_rest.hessian_lower_matrix(&zero, par).unwrap();
    let rest = SymmetricMatrix::from_lower(&rest_lower);
    // ECM_MG_SCAN=1: the multigrid's parameters against the iterations on K₀.
    if std::env::var_os("ECM_MG_SCAN").is_some() {
        let blocks = at_rest.component_blocks(&space);
        let b: Vec<f64> = (0..rest.nrows())
            .map(|i| ((i as f64) * 0.37).sin())
            .collect();
        let mut z = vec![0.0; b.len()];
        for linear in [false, true] {
            for (strength, sweeps, prolongator_smoothing, smoother) in [
                (0.08, 2, 1, optim::Smoother::Jacobi),
                (0.0, 1, 1, optim::Smoother::SymmetricGaussSeidel),
                (0.08, 1, 1, optim::Smoother::SymmetricGaussSeidel),
                (0.08, 2, 1, optim::Smoother::SymmetricGaussSeidel),
                (0.25, 1, 1, optim::Smoother::SymmetricGaussSeidel),
            ] {
                {
                    let parameters = optim::MultigridParameters {
                        strength,
                        sweeps,
                        prolongator_smoothing,
                        smoother,
                        linear_near_null: linear,
                        ..Default::default()
                    };
                    let t = Instant::now();
                    let m = optim::ComponentBlockPreconditioner::new(
                        &rest_lower,
                        blocks.unknowns.clone(),
                        linear.then_some(&blocks.positions[..]),
                        optim::ScalarSolve::Multigrid(parameters),
                    )
                    .unwrap();
                    let setup = t.elapsed().as_secs_f64();
                    let apply = best(|| m.apply(&b, &mut z));
                    println!(
                        "linear {linear} strength {strength} sweeps {sweeps} prolongator smoothing {prolongator_smoothing} {smoother:?}: levels {:?}, set-up {setup:.2} s, apply {:.2} ms, CG on K0 {}",
                        m.multigrid_levels().unwrap(),
                        1e3 * apply,
                        pcg_iterations(&rest, &m, &b)
                    );
                }
            }
        }
        return;
    }
    let mut f = functional(&s, &mesh, &space, load_at(&s, 0.25)).unwrap();
    let n = f.dim();
    println!(
        "cells {} unknowns {n}, rest stiffness {} entries (both triangles)",
        mesh.triangles.len(),
        rest.entries()
    );
    let v: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
    let mut z = vec![0.0; n];
    for kind in [
        PreconditionerName::ReferenceStiffness,
        PreconditionerName::ScalarReferenceStiffness,
        PreconditionerName::ScalarMultigrid,
    ] {
        let mut scene = s.clone();
        scene.solver.preconditioner = kind;
        let t = Instant::now();
        let m = preconditioner(&scene, &space, &mut f, par)
            .unwrap()
            .unwrap();
        let setup = t.elapsed().as_secs_f64();
        let apply = best(|| m.apply(&v, &mut z));
        println!(
            "{kind:?}: set-up {setup:.2} s, apply {:.2} ms, {} entries stored, CG on K0: {} iterations",
            1e3 * apply,
            m.factor_entries(),
            pcg_iterations(&rest, &m, &v)
        );
    }
    let x = initial_guess(&s, &mesh, &space, &f, par, &mut |_| {})
        .unwrap()
        .x;
    let obj = FeObjective::new(&f, par);
    let mut out = vec![0.0; n];
    let evaluation = best(|| {
        obj.value_and_gradient(&x, &mut out);
    });
    let h = obj.hessian(&x).unwrap();
    let product = best(|| h.apply(&v, &mut out));
    let matrix_free = out.clone();
    let pattern = f.hessian_pattern(par).unwrap();
    let mut lower = None;
    let assembly = best(|| lower = Some(f.hessian_lower_matrix_with(&pattern, &x, par).unwrap()));
    let t = Instant::now();
    let full = SymmetricMatrix::from_lower(&lower.unwrap());
    let expand = t.elapsed().as_secs_f64();
    let mut assembled = vec![0.0; n];
    let matvec = best(|| full.apply_to(&v, &mut assembled));
    let diff = assembled
        .iter()
        .zip(&matrix_free)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / matrix_free.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!(
        "evaluation {:.2} ms\nmatrix-free Hessian product {:.2} ms\n\
         Hessian assembled on the pattern {:.2} ms (both triangles: {:.2} ms more)\n\
         assembled product {:.2} ms (relative difference {diff:.1e})",
        1e3 * evaluation,
        1e3 * product,
        1e3 * assembly,
        1e3 * expand,
        1e3 * matvec,
    );
}
