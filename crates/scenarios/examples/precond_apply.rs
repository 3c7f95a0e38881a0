//! The default tether pair's preconditioner (the reference stiffness, f32 factor) in both
//! fill-reducing orderings: factor entries, the time to factor, and an apply by faer's serial
//! solve and by the tree-parallel solve on pools of one and two threads, called from a thread
//! of the pool and from one outside it (the best of four alternating rounds), with the largest
//! difference between them.
//!
//! ```sh
//! cargo run --release -p scenarios --example precond_apply -- 1.0   # the default mesh
//! ```

use optim::{FactorPrecision, FillOrdering, Preconditioner, SparseCholeskyPreconditioner};
use scenarios::{functional, mesh, space, tether_pair_fixed};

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
    let f = functional(&s, &mesh, &space, fem::Load::none(n_particles)).unwrap();
    let rest = f.unknowns(&vec![0.0; f.dofs().free_index.len()]);
    let a = f
        .hessian_lower_matrix(&rest, fem::Parallelism::Rayon)
        .unwrap();
    let n = f.dim();
    println!("cells {} unknowns {n}", mesh.triangles.len());
    for ordering in [FillOrdering::MinimumDegree, FillOrdering::NestedDissection] {
        let t = std::time::Instant::now();
        let m = SparseCholeskyPreconditioner::from_lower_ordered(
            a.clone(),
            FactorPrecision::Single,
            ordering,
        )
        .unwrap();
        println!(
            "{ordering:?}: factor entries {}, ordering and factorisation {:.2} s, split {:?}",
            m.factor_entries(),
            t.elapsed().as_secs_f64(),
            m.solve_split()
        );
        applies(&m, n);
    }
}

fn applies(m: &SparseCholeskyPreconditioner, n: usize) {
    let r: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
    let mut z_faer = vec![0.0; n];
    let mut z_tree = vec![0.0; n];
    let mut z_one = vec![0.0; n];
    let mut z_outside = vec![0.0; n];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let reps = 10;
    let mut best = [f64::INFINITY; 4];
    for _ in 0..4 {
        let t = std::time::Instant::now();
        for _ in 0..reps {
            m.apply_serial_faer(&r, &mut z_faer);
        }
        best[0] = best[0].min(t.elapsed().as_secs_f64() / reps as f64);
        let t = std::time::Instant::now();
        one.install(|| {
            for _ in 0..reps {
                m.apply(&r, &mut z_one);
            }
        });
        best[1] = best[1].min(t.elapsed().as_secs_f64() / reps as f64);
        let t = std::time::Instant::now();
        two.install(|| {
            for _ in 0..reps {
                m.apply(&r, &mut z_tree);
            }
        });
        best[2] = best[2].min(t.elapsed().as_secs_f64() / reps as f64);
        // From this thread, outside the pool: every parallel loop is sent to the pool and
        // waited for.
        let t = std::time::Instant::now();
        for _ in 0..reps {
            m.apply(&r, &mut z_outside);
        }
        best[3] = best[3].min(t.elapsed().as_secs_f64() / reps as f64);
    }
    let scale_z = z_faer.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = z_faer
        .iter()
        .zip(&z_tree)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    let same_bits = z_one
        .iter()
        .zip(&z_tree)
        .chain(z_one.iter().zip(&z_outside))
        .all(|(a, b)| a.to_bits() == b.to_bits());
    println!(
        "  apply ms: faer serial {:.2}, tree 1 thread {:.2}, tree 2 threads {:.2} (from outside the global pool of {}: {:.2}); faer/tree2 {:.2}x; max|z_faer - z_tree| / max|z| = {:.2e}; 1 and 2 threads same bits: {same_bits}",
        best[0] * 1e3,
        best[1] * 1e3,
        best[2] * 1e3,
        rayon::current_num_threads(),
        best[3] * 1e3,
        best[0] / best[2],
        diff / scale_z
    );
}
