//! The reference-stiffness factor kept in f32: what it costs in accuracy, and that a
//! minimiser preconditioned with it still converges as with the exact factor.

use faer::sparse::{SparseColMat, Triplet};
use optim::{
    FactorPrecision, FillOrdering, Minimizer, NonlinearCg, Objective, Preconditioner,
    SparseCholeskyPreconditioner, Stopping,
};

/// ½ xᵀAx − bᵀx with A the 5-point Laplacian of an m × m grid plus 10⁻³ I (condition about
/// 1.6·10³ for m = 40) and b = 1.
struct Laplacian {
    m: usize,
}

impl Laplacian {
    fn lower(&self) -> SparseColMat<usize, f64> {
        let m = self.m;
        let mut t = Vec::new();
        for j in 0..m * m {
            t.push(Triplet::new(j, j, 4.0 + 1e-3));
            if j % m + 1 < m {
                t.push(Triplet::new(j + 1, j, -1.0));
            }
            if j + m < m * m {
                t.push(Triplet::new(j + m, j, -1.0));
            }
        }
        SparseColMat::try_new_from_triplets(m * m, m * m, &t).unwrap()
    }

    fn product(&self, x: &[f64], y: &mut [f64]) {
        let m = self.m;
        for j in 0..m * m {
            let mut v = (4.0 + 1e-3) * x[j];
            if j % m > 0 {
                v -= x[j - 1];
            }
            if j % m + 1 < m {
                v -= x[j + 1];
            }
            if j >= m {
                v -= x[j - m];
            }
            if j + m < m * m {
                v -= x[j + m];
            }
            y[j] = v;
        }
    }
}

impl Objective for Laplacian {
    fn dim(&self) -> usize {
        self.m * self.m
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        self.product(x, g);
        let mut f = 0.0;
        for (gi, xi) in g.iter_mut().zip(x) {
            f += 0.5 * xi * *gi - xi;
            *gi -= 1.0;
        }
        f
    }
}

/// In faer's minimum degree ordering, on which the bounds below were measured. In METIS's
/// nested dissection (the default) the f32-factored (`SingleThroughout`) preconditioner is a
/// little further from A on this 40 × 40 grid: CG reached 3·10⁻¹⁰ in 8 iterations rather than
/// 10⁻¹⁰ in 6, and then the line search met round-off (measured once, when the default
/// changed; `nested_dissection_gives_a_sparser_factor_that_preconditions_as_well` tests the
/// nested dissection factor on a larger grid).
fn factor(q: &Laplacian, precision: FactorPrecision) -> SparseCholeskyPreconditioner {
    SparseCholeskyPreconditioner::from_lower_ordered(
        q.lower(),
        precision,
        FillOrdering::MinimumDegree,
    )
    .unwrap()
}

#[test]
fn a_single_precision_factor_solves_to_f32_accuracy_times_the_condition() {
    let q = Laplacian { m: 40 };
    let double = factor(&q, FactorPrecision::Double);
    for precision in [FactorPrecision::Single, FactorPrecision::SingleThroughout] {
        let single = factor(&q, precision);
        assert_eq!(double.factor_entries(), single.factor_entries());
        compare(&q, &double, &single, precision);
    }
}

fn compare(
    q: &Laplacian,
    double: &SparseCholeskyPreconditioner,
    single: &SparseCholeskyPreconditioner,
    precision: FactorPrecision,
) {
    let n = q.dim();
    let r: Vec<f64> = (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
        .collect();
    let (mut z64, mut z32) = (vec![0.0; n], vec![0.0; n]);
    double.apply(&r, &mut z64);
    single.apply(&r, &mut z32);
    // The exact factor solves A z = r to round-off.
    let mut az = vec![0.0; n];
    q.product(&z64, &mut az);
    let residual = az
        .iter()
        .zip(&r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(residual < 1e-12, "f64 residual {residual:e}");
    // f32 (unit round-off 6·10⁻⁸) on a matrix of condition ~1.6·10³: measured 3.5·10⁻⁷, and
    // never above 10⁻⁴ in theory; 10⁻⁵ is 30 times what was measured.
    let scale = z64.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let error = z64
        .iter()
        .zip(&z32)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        error / scale < 1e-5,
        "{precision:?}: relative difference {:e}",
        error / scale
    );
    assert!(
        error / scale > 1e-12,
        "the single factor is not single: {:e}",
        error / scale
    );
}

#[test]
fn cg_with_a_single_precision_factor_converges_in_a_few_iterations() {
    let q = Laplacian { m: 40 };
    let stop = Stopping {
        gradient_tolerance: 1e-10,
        ..Default::default()
    };
    let mut cg = NonlinearCg::polak_ribiere_plus();
    cg.initial_step = Some(1.0);
    let double = factor(&q, FactorPrecision::Double);
    let exact = cg
        .minimize(&q, vec![0.0; q.dim()], &stop, Some(&double), &mut [])
        .unwrap();
    let plain = cg
        .minimize(&q, vec![0.0; q.dim()], &stop, None, &mut [])
        .unwrap();
    assert!(exact.grad_inf_norm < 1e-10);
    assert!(
        exact.iterations <= 2,
        "exact factor: {} iterations",
        exact.iterations
    );
    for precision in [FactorPrecision::Single, FactorPrecision::SingleThroughout] {
        let single = factor(&q, precision);
        let rounded = cg
            .minimize(&q, vec![0.0; q.dim()], &stop, Some(&single), &mut [])
            .unwrap();
        assert!(rounded.grad_inf_norm < 1e-10, "{precision:?}");
        // Each f32 apply removes the error to ~10⁻⁴ of itself: 10⁻¹⁰ from 1 in a handful.
        assert!(
            rounded.iterations <= 6,
            "{precision:?}: {} iterations",
            rounded.iterations
        );
        assert!(
            plain.iterations > 10 * rounded.iterations,
            "unpreconditioned {} against {}",
            plain.iterations,
            rounded.iterations
        );
        assert!((rounded.value - exact.value).abs() <= 1e-12 * exact.value.abs());
    }
}

#[test]
fn nested_dissection_gives_a_sparser_factor_that_preconditions_as_well() {
    // A grid large enough for dissection to pay (at 80 × 80 minimum degree still wins:
    // 120 766 entries against 124 459).
    let q = Laplacian { m: 200 };
    let by = |ordering| {
        SparseCholeskyPreconditioner::from_lower_ordered(
            q.lower(),
            FactorPrecision::Single,
            ordering,
        )
        .unwrap()
    };
    let (amd, nd) = (
        by(FillOrdering::MinimumDegree),
        by(FillOrdering::NestedDissection),
    );
    assert!(
        nd.factor_entries() < amd.factor_entries(),
        "nested dissection {} entries, minimum degree {}",
        nd.factor_entries(),
        amd.factor_entries()
    );
    // The same factorisation, reordered: as good a preconditioner.
    let stop = Stopping {
        gradient_tolerance: 1e-9,
        ..Default::default()
    };
    let mut cg = NonlinearCg::polak_ribiere_plus();
    cg.initial_step = Some(1.0);
    for (name, m) in [("minimum degree", &amd), ("nested dissection", &nd)] {
        let run = cg
            .minimize(&q, vec![0.0; q.dim()], &stop, Some(m), &mut [])
            .unwrap();
        assert!(run.grad_inf_norm < 1e-9, "{name}: {:?}", run.termination);
        assert!(run.iterations <= 6, "{name}: {} iterations", run.iterations);
    }
    // One call at a time into METIS: the same ordering from threads at once.
    let sizes: Vec<usize> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|_| scope.spawn(|| by(FillOrdering::NestedDissection).factor_entries()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(sizes.iter().all(|&e| e == nd.factor_entries()), "{sizes:?}");
}
