//! The reference-stiffness Hessian of the default tether pair (P2 on curved cells, G_ε, springs
//! with free centres), the matrix the preconditioner factors, at a mesh scale: the best of three
//! builds on all threads.
//!
//! ```sh
//! cargo run --release -p scenarios --example hessian_setup -- 0.35   # about 1.7·10⁵ cells
//! ```

use scenarios::{functional, mesh, preconditioner, space, tether_pair_fixed};

fn main() {
    let scale: f64 = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 1.0,
        Some(Ok(f)) if f > 0.0 => f,
        Some(_) => {
            eprintln!("the mesh scale must be a number > 0");
            std::process::exit(2)
        }
    };
    let mut s = tether_pair_fixed();
    s.mesh.scale(scale);
    let mesh = mesh(&s).unwrap();
    let space = space(&s, &mesh);
    // As the run's preconditioner: no load, every displacement zero, centres at rest.
    let n_particles = s.particles.contraction.len();
    let mut f = functional(&s, &mesh, &space, fem::Load::none(n_particles)).unwrap();
    let rest = f.unknowns(&vec![0.0; f.dofs().free_index.len()]);
    let mut best = f64::INFINITY;
    let mut entries = 0;
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let a = f
            .hessian_lower_matrix(&rest, fem::Parallelism::Rayon)
            .unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        entries = a.val().len();
    }
    // And what the run does with it: the run's own preconditioner set-up, Hessian and factor.
    let t = std::time::Instant::now();
    let m = preconditioner(&s, &space, &mut f, fem::Parallelism::Rayon)
        .unwrap()
        .expect("the preset uses the reference stiffness");
    println!(
        "cells {} unknowns {} entries {entries} lower Hessian {best:.3} s; Hessian + factor {:.3} s, factor entries {}",
        mesh.triangles.len(),
        f.dim(),
        t.elapsed().as_secs_f64(),
        m.factor_entries()
    );
}
