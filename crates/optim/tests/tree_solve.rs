//! The sparse Cholesky preconditioner's parallel solve over the elimination tree: it solves
//! A z = r as faer's serial solve does, to round-off, and gives the same bits on any pool.

use faer::sparse::{SparseColMat, Triplet};
use optim::{FactorPrecision, Parallelism, Preconditioner, SparseCholeskyPreconditioner};

/// A 2-dof-per-node 9-point stencil on an m × m grid (the shape of a P1 elasticity
/// stiffness: both dofs of a node coupled to each other and to all eight neighbours), SPD by
/// diagonal dominance. m = 70 gives a root separator wider than one panel of the top solve.
fn grid_lower(m: usize) -> SparseColMat<usize, f64> {
    let node = |i: usize, j: usize| i * m + j;
    let mut t = Vec::new();
    for i in 0..m {
        for j in 0..m {
            let a = node(i, j);
            for d in 0..2 {
                t.push(Triplet::new(2 * a + d, 2 * a + d, 20.0 + d as f64));
            }
            t.push(Triplet::new(2 * a + 1, 2 * a, 0.3));
            for (di, dj) in [(0usize, 1usize), (1, 0), (1, 1)] {
                let (ii, jj) = (i + di, j + dj);
                if ii < m && jj < m {
                    let b = node(ii, jj);
                    for d in 0..2 {
                        for e in 0..2 {
                            let v = if d == e { -1.0 } else { -0.2 };
                            t.push(Triplet::new(2 * b + d, 2 * a + e, v));
                        }
                    }
                }
                if di == 1 && dj == 1 && i + 1 < m && j >= 1 {
                    let b = node(i + 1, j - 1);
                    for d in 0..2 {
                        t.push(Triplet::new(2 * b + d, 2 * a + d, -0.7));
                    }
                }
            }
        }
    }
    let n = 2 * m * m;
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

/// y = A x from the lower triangle.
fn product(a: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..a.ncols() {
        for k in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[k];
            y[i] += val[k] * x[j];
            if i != j {
                y[j] += val[k] * x[i];
            }
        }
    }
    y
}

fn rhs(n: usize) -> Vec<f64> {
    (0..n).map(|i| ((i as f64) * 0.37).sin() + 0.1).collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn on_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn the_tree_solve_splits_the_factor_into_tasks_and_a_top() {
    let m = SparseCholeskyPreconditioner::from_lower(grid_lower(70)).unwrap();
    let split = m.solve_split().expect("a supernodal factor");
    assert!(split.tasks >= 2, "{split:?}");
    assert!(split.top_share > 0.0 && split.top_share < 1.0, "{split:?}");
    assert!(split.largest_task_share < 0.5, "{split:?}");
}

#[test]
fn the_tree_solve_solves_the_system_as_faer_does() {
    let a = grid_lower(70);
    let m = SparseCholeskyPreconditioner::from_lower(a.clone()).unwrap();
    let r = rhs(a.nrows());
    let (mut z, mut z_faer) = (vec![0.0; r.len()], vec![0.0; r.len()]);
    on_pool(2, || m.apply(&r, &mut z));
    m.apply_serial_faer(&r, &mut z_faer);
    let residual: Vec<f64> = product(&a, &z).iter().zip(&r).map(|(x, y)| x - y).collect();
    assert!(
        max_abs(&residual) < 1e-12 * max_abs(&r),
        "residual {:e}",
        max_abs(&residual)
    );
    let difference: Vec<f64> = z.iter().zip(&z_faer).map(|(x, y)| x - y).collect();
    assert!(max_abs(&difference) < 1e-13 * max_abs(&z));
    // Not faer's solve under another name: the sums are ordered differently.
    assert!(
        z.iter()
            .zip(&z_faer)
            .any(|(x, y)| x.to_bits() != y.to_bits())
    );
}

#[test]
fn the_tree_solve_gives_the_same_bits_on_any_pool() {
    let a = grid_lower(70);
    let r = rhs(a.nrows());
    for precision in [
        FactorPrecision::Double,
        FactorPrecision::Single,
        FactorPrecision::SingleThroughout,
    ] {
        let m = SparseCholeskyPreconditioner::from_lower_with(a.clone(), precision).unwrap();
        let solve = |m: &SparseCholeskyPreconditioner, threads| {
            let mut z = vec![0.0; r.len()];
            on_pool(threads, || m.apply(&r, &mut z));
            z
        };
        let one = solve(&m, 1);
        for threads in [2, 3, 5] {
            let z = solve(&m, threads);
            assert!(
                one.iter().zip(&z).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{precision:?}: {threads} threads differ from one"
            );
        }
        // Serial on a pool of three: the same bits, and again from the same scratch.
        let m = m.with_parallelism(Parallelism::Serial);
        for _ in 0..2 {
            let z = solve(&m, 3);
            assert!(
                one.iter().zip(&z).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{precision:?}: serial differs from one thread"
            );
        }
        if precision != FactorPrecision::Double {
            // The f32 factor applied by the tree solve, against the same factor by faer.
            let mut z_faer = vec![0.0; r.len()];
            m.apply_serial_faer(&r, &mut z_faer);
            let difference: Vec<f64> = one.iter().zip(&z_faer).map(|(x, y)| x - y).collect();
            assert!(max_abs(&difference) < 1e-5 * max_abs(&one), "{precision:?}");
        }
    }
}

#[test]
fn a_small_factor_is_solved_by_faer_alone() {
    // Two unknowns: faer's simplicial factor, which the tree solve does not handle.
    let t = [
        Triplet::new(0, 0, 2.0),
        Triplet::new(1, 0, 1.0),
        Triplet::new(1, 1, 2.0),
    ];
    let a = SparseColMat::try_new_from_triplets(2, 2, &t).unwrap();
    let m = SparseCholeskyPreconditioner::from_lower(a).unwrap();
    assert!(m.solve_split().is_none());
    let mut z = [0.0; 2];
    m.apply(&[3.0, 3.0], &mut z);
    assert!((z[0] - 1.0).abs() < 1e-15 && (z[1] - 1.0).abs() < 1e-15);
}

#[test]
fn a_forest_of_components_and_lone_unknowns_is_split_and_solved() {
    // Two grids side by side and three unknowns coupled to nothing: an elimination forest.
    let grid = grid_lower(60);
    let g = grid.nrows();
    let n = 2 * g + 3;
    let mut t = Vec::new();
    let (col_ptr, row_idx, val) = (
        grid.symbolic().col_ptr(),
        grid.symbolic().row_idx(),
        grid.val(),
    );
    for offset in [0, g] {
        for j in 0..g {
            for k in col_ptr[j]..col_ptr[j + 1] {
                t.push(Triplet::new(row_idx[k] + offset, j + offset, val[k]));
            }
        }
    }
    for i in 2 * g..n {
        t.push(Triplet::new(i, i, 3.0));
    }
    let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
    let m = SparseCholeskyPreconditioner::from_lower(a.clone()).unwrap();
    let split = m.solve_split();
    assert!(split.is_some_and(|s| s.tasks >= 2), "{split:?}");
    let r = rhs(n);
    let (mut z, mut z_faer) = (vec![0.0; n], vec![0.0; n]);
    on_pool(2, || m.apply(&r, &mut z));
    m.apply_serial_faer(&r, &mut z_faer);
    let residual: Vec<f64> = product(&a, &z).iter().zip(&r).map(|(x, y)| x - y).collect();
    assert!(max_abs(&residual) < 1e-12 * max_abs(&r));
    let difference: Vec<f64> = z.iter().zip(&z_faer).map(|(x, y)| x - y).collect();
    assert!(max_abs(&difference) < 1e-13 * max_abs(&z));
}

#[test]
fn applies_from_two_threads_at_once_give_the_bits_of_one_at_a_time() {
    // The second of two simultaneous applies works in scratch of its own.
    let a = grid_lower(50);
    let m = SparseCholeskyPreconditioner::from_lower(a.clone()).unwrap();
    let r = rhs(a.nrows());
    let mut alone = vec![0.0; r.len()];
    m.apply(&r, &mut alone);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                let mut z = vec![0.0; r.len()];
                for _ in 0..20 {
                    m.apply(&r, &mut z);
                    assert!(
                        alone
                            .iter()
                            .zip(&z)
                            .all(|(x, y)| x.to_bits() == y.to_bits())
                    );
                }
            });
        }
    });
}

/// `apply_two` (both solves at once, each serial on a thread of its own) gives the bits of
/// two applies, in either precision and on any pool.
#[test]
fn two_solves_at_once_have_the_bits_of_two_applies() {
    let a = grid_lower(70);
    let n = a.nrows();
    for precision in [FactorPrecision::Double, FactorPrecision::Single] {
        let m = SparseCholeskyPreconditioner::from_lower_with(a.clone(), precision).unwrap();
        assert!(m.solve_split().is_some(), "a supernodal factor");
        let r0: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
        let r1: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.11).cos()).collect();
        let (mut a0, mut a1) = (vec![0.0; n], vec![0.0; n]);
        m.apply(&r0, &mut a0);
        m.apply(&r1, &mut a1);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (mut b0, mut b1) = (vec![0.0; n], vec![0.0; n]);
            pool.install(|| m.apply_two([&r0, &r1], [&mut b0, &mut b1]));
            assert_eq!(a0, b0, "{precision:?}, {threads} threads");
            assert_eq!(a1, b1, "{precision:?}, {threads} threads");
        }
    }
}
