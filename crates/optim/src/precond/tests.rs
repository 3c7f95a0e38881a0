//! Tests of the preconditioners: Jacobi, the Cholesky factor in each precision and ordering.

use faer::sparse::{SparseColMat, Triplet};

use super::factor::SingleFactor;
use super::ordering::nested_dissection;

#[cfg(unix)]
#[test]
fn metis_leaves_the_signal_handlers_as_they_were() {
    extern "C" fn handler(_: libc::c_int, _: *mut libc::siginfo_t, _: *mut libc::c_void) {}
    // SAFETY: a zeroed sigaction with a handler and flags set is a valid action; the
    // handler does nothing, and SIGTERM is not raised.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = handler as *const () as usize;
        action.sa_flags = libc::SA_SIGINFO | libc::SA_RESTART;
        assert_eq!(
            libc::sigaction(libc::SIGTERM, &action, std::ptr::null_mut()),
            0
        );
    }
    // A 30 × 30 five-point grid.
    let m = 30;
    let mut t = Vec::new();
    for j in 0..m * m {
        t.push(Triplet::new(j, j, 4.0));
        if j % m + 1 < m {
            t.push(Triplet::new(j + 1, j, -1.0));
        }
        if j + m < m * m {
            t.push(Triplet::new(j + m, j, -1.0));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(m * m, m * m, &t).unwrap();
    assert!(nested_dissection(a.symbolic()).is_some());
    // SAFETY: reads the current action only, then puts the default back.
    let after = unsafe {
        let mut after: libc::sigaction = std::mem::zeroed();
        libc::sigaction(libc::SIGTERM, std::ptr::null(), &mut after);
        let mut default: libc::sigaction = std::mem::zeroed();
        default.sa_sigaction = libc::SIG_DFL;
        libc::sigaction(libc::SIGTERM, &default, std::ptr::null_mut());
        after
    };
    assert_eq!(after.sa_sigaction, handler as *const () as usize);
    // METIS puts handlers back with signal(), which drops SA_SIGINFO.
    assert_ne!(after.sa_flags & libc::SA_SIGINFO, 0);
}

#[test]
fn a_rounded_factor_holds_each_value_as_f32_in_half_the_slots() {
    for len in [0usize, 1, 2, 7, 1000] {
        let values: Vec<f64> = (0..len)
            .map(|i| (i as f64 * 0.37).sin() * 1e3 + 1e-9)
            .collect();
        let packed = SingleFactor::round(values.clone());
        assert_eq!(packed.words.len(), len.div_ceil(2));
        let got = packed.values();
        assert_eq!(got.len(), len);
        for (g, v) in got.iter().zip(&values) {
            assert_eq!(g.to_bits(), (*v as f32).to_bits());
        }
    }
}

/// The lower triangle of a 2-component system on an m × m five-point grid, unknowns
/// interleaved (point p's components at 2p, 2p + 1), with blocks a·L and b·L (L the grid
/// Laplacian plus the identity), a coupling of c between a point's two components, and one
/// unknown more at the end (diagonal 5, coupled to unknown 0 by −1).
fn two_component_lower(m: usize, a: f64, b: f64, c: f64) -> SparseColMat<usize, f64> {
    let mut t = Vec::new();
    for p in 0..m * m {
        for (comp, s) in [(0, a), (1, b)] {
            let k = 2 * p + comp;
            t.push(Triplet::new(k, k, 5.0 * s));
            if p % m + 1 < m {
                t.push(Triplet::new(k + 2, k, -s));
            }
            if p + m < m * m {
                t.push(Triplet::new(k + 2 * m, k, -s));
            }
        }
        if c != 0.0 {
            t.push(Triplet::new(2 * p + 1, 2 * p, c));
        }
    }
    let extra = 2 * m * m;
    t.push(Triplet::new(extra, extra, 5.0));
    t.push(Triplet::new(extra, 0, -1.0));
    SparseColMat::try_new_from_triplets(extra + 1, extra + 1, &t).unwrap()
}

/// L v on the grid of [`two_component_lower`] (L = 5 on the diagonal, −1 to each neighbour).
fn grid_laplacian(m: usize, v: &[f64]) -> Vec<f64> {
    (0..m * m)
        .map(|p| {
            let (i, j) = (p % m, p / m);
            let mut s = 5.0 * v[p];
            if i > 0 {
                s -= v[p - 1];
            }
            if i + 1 < m {
                s -= v[p + 1];
            }
            if j > 0 {
                s -= v[p - m];
            }
            if j + 1 < m {
                s -= v[p + m];
            }
            s
        })
        .collect()
}

#[test]
fn component_blocks_average_the_diagonal_blocks_and_drop_the_coupling() {
    use super::{ComponentBlockPreconditioner, FactorPrecision, FillOrdering};
    use crate::Preconditioner;
    let m = 20;
    let points = m * m;
    let blocks: Vec<Vec<usize>> = (0..2)
        .map(|c| (0..points).map(|p| 2 * p + c).collect())
        .collect();
    // Blocks 2L and 4L, coupled: M is blockdiag(3L, 3L), the extra unknown by its diagonal.
    let a = two_component_lower(m, 2.0, 4.0, 0.7);
    let pre = ComponentBlockPreconditioner::new(
        &a,
        blocks.clone(),
        None,
        super::ScalarSolve::Cholesky {
            precision: FactorPrecision::Double,
            ordering: FillOrdering::MinimumDegree,
        },
    )
    .unwrap();
    assert_eq!(pre.diagonal_unknowns(), 1);
    let n = 2 * points + 1;
    let r: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut z = vec![0.0; n];
    pre.apply(&r, &mut z);
    for b in &blocks {
        let zc: Vec<f64> = b.iter().map(|&k| z[k]).collect();
        let back = grid_laplacian(m, &zc);
        for (i, &k) in b.iter().enumerate() {
            assert!((3.0 * back[i] - r[k]).abs() < 1e-12, "point {i}");
        }
    }
    assert!((z[n - 1] - r[n - 1] / 5.0).abs() < 1e-15);
    // The scalar factor has the entries of one component's. (Minimum degree throughout: a
    // METIS call here would race the signal-handler test, which changes the process's.)
    let one_lower = SparseColMat::<usize, f64>::try_new_from_triplets(
        points,
        points,
        &(0..points)
            .flat_map(|p| {
                let mut row = vec![Triplet::new(p, p, 5.0)];
                if p % m + 1 < m {
                    row.push(Triplet::new(p + 1, p, -1.0));
                }
                if p + m < points {
                    row.push(Triplet::new(p + m, p, -1.0));
                }
                row
            })
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let one = super::SparseCholeskyPreconditioner::from_lower_ordered(
        one_lower,
        FactorPrecision::Double,
        FillOrdering::MinimumDegree,
    )
    .unwrap();
    assert_eq!(pre.factor_entries(), one.factor_entries());
}

#[test]
fn component_blocks_refuse_blocks_of_unequal_length_or_order() {
    use super::{ComponentBlockPreconditioner, FactorPrecision, FillOrdering};
    let a = two_component_lower(4, 1.0, 1.0, 0.0);
    let make = |blocks: Vec<Vec<usize>>| {
        ComponentBlockPreconditioner::new(
            &a,
            blocks,
            None,
            super::ScalarSolve::Cholesky {
                precision: FactorPrecision::Double,
                ordering: FillOrdering::MinimumDegree,
            },
        )
        .err()
        .map(|e| e.to_string())
    };
    let even: Vec<usize> = (0..16).map(|p| 2 * p).collect();
    let odd: Vec<usize> = (0..16).map(|p| 2 * p + 1).collect();
    assert!(
        make(vec![even.clone(), odd[..15].to_vec()])
            .unwrap()
            .contains("15 points")
    );
    let mut shuffled = odd.clone();
    shuffled.swap(3, 4);
    assert!(
        make(vec![even.clone(), shuffled])
            .unwrap()
            .contains("out of order")
    );
    assert!(
        make(vec![even.clone(), even.clone()])
            .unwrap()
            .contains("repeated")
    );
    assert!(make(vec![even, odd]).is_none());
}

/// The lower triangle of the five-point Laplacian on an m × m grid with Dirichlet sides.
fn poisson_lower(m: usize) -> SparseColMat<usize, f64> {
    let mut t = Vec::new();
    for j in 0..m * m {
        t.push(Triplet::new(j, j, 4.0));
        if j % m + 1 < m {
            t.push(Triplet::new(j + 1, j, -1.0));
        }
        if j + m < m * m {
            t.push(Triplet::new(j + m, j, -1.0));
        }
    }
    SparseColMat::try_new_from_triplets(m * m, m * m, &t).unwrap()
}

/// Preconditioned CG on A x = b from 0 to ‖r‖ ≤ 10⁻⁸ ‖b‖: the iterations.
fn pcg_iterations(a: &SparseColMat<usize, f64>, m: &dyn crate::Preconditioner) -> usize {
    let full = crate::SymmetricMatrix::from_lower(a);
    let n = a.nrows();
    let b: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.37).sin()).collect();
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let mut x = vec![0.0; n];
    let mut r = b.clone();
    let mut z = vec![0.0; n];
    m.apply(&r, &mut z);
    let mut d = z.clone();
    let mut rz = dot(&r, &z);
    let mut ad = vec![0.0; n];
    let target = 1e-8 * dot(&b, &b).sqrt();
    for it in 1..=500 {
        full.apply_to(&d, &mut ad);
        let alpha = rz / dot(&d, &ad);
        for i in 0..n {
            x[i] += alpha * d[i];
            r[i] -= alpha * ad[i];
        }
        if dot(&r, &r).sqrt() <= target {
            return it;
        }
        m.apply(&r, &mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..n {
            d[i] = z[i] + beta * d[i];
        }
    }
    usize::MAX
}

#[test]
fn multigrid_preconditions_cg_in_iterations_that_do_not_grow_with_the_grid() {
    use super::{Multigrid, MultigridParameters};
    let mut counts = Vec::new();
    for m in [32, 64, 128, 256] {
        let a = poisson_lower(m);
        let mg = Multigrid::new(&a, None, MultigridParameters::default()).unwrap();
        assert!(mg.level_sizes().len() >= 2, "{:?}", mg.level_sizes());
        assert!(
            mg.operator_complexity() < 2.0,
            "{}",
            mg.operator_complexity()
        );
        counts.push(pcg_iterations(&a, &mg));
    }
    // Unpreconditioned CG needs O(m) iterations (about 3m here); the V-cycle a bounded number.
    assert!(counts.iter().all(|&c| c <= 25), "{counts:?}");
    assert!(counts[3] <= counts[0] + 6, "{counts:?}");
}

#[test]
fn multigrid_is_a_symmetric_positive_definite_operator_with_the_same_bits_on_any_pool() {
    use super::{Multigrid, MultigridParameters};
    use crate::Preconditioner;
    let a = poisson_lower(90);
    let mg = Multigrid::new(&a, None, MultigridParameters::default()).unwrap();
    let n = a.nrows();
    let u: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.71).cos()).collect();
    let v: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.13).sin() + 0.2).collect();
    let (mut mu, mut mv) = (vec![0.0; n], vec![0.0; n]);
    mg.apply(&u, &mut mu);
    mg.apply(&v, &mut mv);
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let (vmu, umv) = (dot(&v, &mu), dot(&u, &mv));
    assert!(
        (vmu - umv).abs() <= 1e-12 * vmu.abs().max(umv.abs()),
        "{vmu} {umv}"
    );
    assert!(dot(&u, &mu) > 0.0 && dot(&v, &mv) > 0.0);
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut other = vec![0.0; n];
        pool.install(|| mg.apply(&u, &mut other));
        assert!(
            other
                .iter()
                .zip(&mu)
                .all(|(p, q)| p.to_bits() == q.to_bits())
        );
    }
}

#[test]
fn multigrid_with_linear_functions_in_the_near_null_space_still_preconditions_the_laplacian() {
    use super::{Multigrid, MultigridParameters};
    let m = 64;
    let a = poisson_lower(m);
    let points: Vec<[f64; 2]> = (0..m * m)
        .map(|p| [(p % m) as f64, (p / m) as f64])
        .collect();
    let parameters = MultigridParameters {
        linear_near_null: true,
        ..Default::default()
    };
    let mg = Multigrid::new(&a, Some(&points), parameters).unwrap();
    // Three coarse unknowns per aggregate (fewer where the points are collinear).
    let sizes = mg.level_sizes();
    let constants = Multigrid::new(&a, Some(&points), MultigridParameters::default()).unwrap();
    assert!(sizes[1] > 2 * constants.level_sizes()[1], "{sizes:?}");
    let iterations = pcg_iterations(&a, &mg);
    assert!(iterations <= 12, "{iterations}");
    // A wrong number of points is refused.
    assert!(Multigrid::new(&a, Some(&points[1..]), parameters).is_err());
}
