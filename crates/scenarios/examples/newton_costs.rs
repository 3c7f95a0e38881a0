//! What a second-order method's pieces cost on the tether pair's functional at a mesh scale,
//! at the first load step's starting field (best of five, all threads): an energy-and-gradient
//! evaluation, a matrix-free Hessian–vector product, the Hessian assembled on a kept pattern,
//! a product with that assembled matrix (both triangles stored, rows in parallel), and an
//! apply of the rest-stiffness preconditioner (f32 factor, tree solve).
//!
//! ```sh
//! cargo run --release -p scenarios --example newton_costs -- 1.0
//! ```

use std::time::Instant;

use optim::{Objective, Preconditioner};
use scenarios::{FeObjective, functional, initial_guess, load_at, mesh, preconditioner, space};

fn best(mut f: impl FnMut()) -> f64 {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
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
    let mesh = mesh(&s).unwrap();
    let space = space(&s, &mesh);
    let par = fem::Parallelism::Rayon;
    let mut f = functional(&s, &mesh, &space, load_at(&s, 0.25)).unwrap();
    let t = Instant::now();
    let m = preconditioner(&s, &mut f, par).unwrap().unwrap();
    let setup = t.elapsed().as_secs_f64();
    let mut scalar_scene = s.clone();
    scalar_scene.solver.preconditioner = scenarios::PreconditionerName::ScalarReferenceStiffness;
    let t = Instant::now();
    let scalar = preconditioner(&scalar_scene, &mut f, par).unwrap().unwrap();
    let scalar_setup = t.elapsed().as_secs_f64();
    let x = initial_guess(&s, &mesh, &space, &f, par, &mut |_| {})
        .unwrap()
        .x;
    let n = f.dim();
    let obj = FeObjective::new(&f, par);
    let v: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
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
    let lower = lower.unwrap();
    let t = Instant::now();
    let full = optim::SymmetricMatrix::from_lower(&lower);
    let expand = t.elapsed().as_secs_f64();
    let mut assembled = vec![0.0; n];
    let matvec = best(|| full.apply_to(&v, &mut assembled));
    let diff = assembled
        .iter()
        .zip(&matrix_free)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / matrix_free.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let mut z = vec![0.0; n];
    let apply = best(|| m.apply(&v, &mut z));
    let scalar_apply = best(|| scalar.apply(&v, &mut z));
    println!(
        "cells {} unknowns {n} lower entries {}\n\
         evaluation {:.2} ms\nmatrix-free Hessian product {:.2} ms\n\
         Hessian assembled on the pattern {:.2} ms (both triangles: {:.2} ms more)\n\
         assembled product {:.2} ms (relative difference {diff:.1e})\n\
         rest-stiffness apply {:.2} ms ({} factor entries, set-up {:.2} s)\n\
         scalar rest-stiffness apply {:.2} ms ({} factor entries, set-up {:.2} s)",
        mesh.triangles.len(),
        lower.val().len(),
        1e3 * evaluation,
        1e3 * product,
        1e3 * assembly,
        1e3 * expand,
        1e3 * matvec,
        1e3 * apply,
        m.factor_entries(),
        setup,
        1e3 * scalar_apply,
        scalar.factor_entries(),
        scalar_setup,
    );
}
