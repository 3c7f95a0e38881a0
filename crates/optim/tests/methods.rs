//! Every method on problems with known minimisers.

mod common;

use std::ops::ControlFlow;

use common::{Barrier, Fault, FaultyBarrier, Quadratic, Rosenbrock, TwoWellChain};
use optim::{
    BetaRule, History, IterationState, Lbfgs, LineSearch, Method, Minimizer, MoreThuente,
    NonlinearCg, Objective, Observer, OptimError, SparseCholeskyPreconditioner, Stopping,
    TerminationReason, TrustRegionNewtonCg,
};

fn methods() -> Vec<(&'static str, Method)> {
    let mut v = common::standard_methods();
    for beta in [
        BetaRule::FletcherReeves,
        BetaRule::HestenesStiefel,
        BetaRule::DaiYuan,
    ] {
        let mut m = NonlinearCg::polak_ribiere_plus();
        m.beta = beta;
        m.line_search = LineSearch::MoreThuente(MoreThuente {
            c2: 0.1,
            ..Default::default()
        });
        m.restart_every = Some(50);
        v.push(("other beta", Method::NonlinearCg(m)));
    }
    v
}

fn tol(t: f64) -> Stopping {
    Stopping {
        gradient_tolerance: t,
        max_evaluations: 200_000,
        ..Default::default()
    }
}

#[test]
fn every_method_minimises_rosenbrock_in_2_and_1000_dimensions() {
    for n in [2, 1000] {
        let p = Rosenbrock { n };
        for (name, m) in methods() {
            let r = m
                .minimize(&p, p.start(), &tol(1e-7), None, &mut [])
                .unwrap();
            assert_eq!(
                r.termination,
                TerminationReason::GradientTolerance,
                "{name} n={n}: {} iterations, |g| = {}",
                r.iterations,
                r.grad_inf_norm
            );
            let err = r.x.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
            assert!(err < 1e-5, "{name} n={n}: |x − 1|∞ = {err}");
            assert!(r.value < 1e-10);
            assert!(r.grad_inf_norm < 1e-7);
        }
    }
}

#[test]
fn cg_with_exact_line_searches_terminates_in_as_many_steps_as_distinct_eigenvalues() {
    // 5 distinct eigenvalues spanning a condition number of 10⁴.
    let q = Quadratic::new(100, 5, 1e4);
    for beta in [
        BetaRule::PolakRibierePlus,
        BetaRule::FletcherReeves,
        BetaRule::HagerZhang,
    ] {
        let mut m = NonlinearCg::polak_ribiere_plus();
        m.beta = beta;
        // A tight c2 makes the Moré–Thuente search exact on a quadratic (cubic interpolation).
        m.line_search = LineSearch::MoreThuente(MoreThuente {
            c1: 1e-12,
            c2: 1e-8,
            ..Default::default()
        });
        // |∇f₀|∞ = 1; below ~10⁻⁷ the energy differences of a step drown in round-off of f ≈ −2.
        let r = m
            .minimize(&q, vec![0.0; 100], &tol(1e-6), None, &mut [])
            .unwrap();
        assert_eq!(
            r.termination,
            TerminationReason::GradientTolerance,
            "{beta:?}: {} iterations, |g| = {}",
            r.iterations,
            r.grad_inf_norm
        );
        assert!(r.iterations <= 6, "{beta:?}: {} iterations", r.iterations);
        let err =
            r.x.iter()
                .zip(q.minimiser())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(err < 1e-6, "{beta:?}: {err}");
    }
    // Newton: one outer step; its inner CG needs a few products more than the 5 of exact
    // arithmetic, as orthogonality decays at condition 10⁴.
    let tr = TrustRegionNewtonCg {
        initial_radius: 1e3,
        ..Default::default()
    };
    let r = tr
        .minimize(&q, vec![0.0; 100], &tol(1e-9), None, &mut [])
        .unwrap();
    assert!(
        r.iterations <= 2 && r.hessian_products <= 20,
        "{} iterations, {} products",
        r.iterations,
        r.hessian_products
    );
}

#[test]
fn exact_preconditioner_solves_a_quadratic_in_one_step() {
    let q = Quadratic::new(50, 7, 1e6);
    let m = SparseCholeskyPreconditioner::new(50, &q.triplets()).unwrap();
    assert_eq!(m.shift(), 0.0);
    let mut cg = NonlinearCg::polak_ribiere_plus();
    cg.initial_step = Some(1.0);
    let r = cg
        .minimize(&q, vec![0.0; 50], &tol(1e-10), Some(&m), &mut [])
        .unwrap();
    assert!(r.iterations <= 1, "{r:?}");
    let r = Lbfgs::default()
        .minimize(&q, vec![0.0; 50], &tol(1e-10), Some(&m), &mut [])
        .unwrap();
    assert!(r.iterations <= 2, "{r:?}");
}

#[test]
fn indefinite_matrix_is_shifted_before_factorisation() {
    let t = vec![(0, 0, 2.0), (1, 1, -1.0), (1, 0, 0.5), (0, 1, 0.5)];
    let m = SparseCholeskyPreconditioner::new(2, &t).unwrap();
    assert!(m.shift() > 1.0, "needs σ > 1 to lift the −1: {}", m.shift());
}

/// Maxwell data of the bistable uniaxial density.
fn maxwell() -> energy::Maxwell {
    energy::standard_uniaxial_analysis(&energy::presets::bistable())
        .maxwell
        .unwrap()
}

#[test]
fn two_well_chain_splits_into_phases_on_the_stable_branches() {
    let chain = TwoWellChain::new(100, 0.6);
    let mx = maxwell();
    let s = energy::presets::bistable();
    // Lower bound by the convex hull of W (common tangent): Σ h W(λ_e) ≥ W**(λ̄).
    let w_d = energy::uniaxial_point(&s, mx.lambda_d).energy;
    let bound = w_d + mx.stress * (chain.mean_stretch - mx.lambda_d);
    let homogeneous = chain.w(chain.mean_stretch).0;
    for (name, m) in methods().into_iter().take(4) {
        let r = m
            .minimize(&chain, chain.start(), &tol(1e-7), None, &mut [])
            .unwrap();
        assert!(
            r.termination.converged(),
            "{name}: {:?} at |g| = {}",
            r.termination,
            r.grad_inf_norm
        );
        assert!(
            r.value >= bound - 1e-12,
            "{name}: {} below the hull bound {bound}",
            r.value
        );
        assert!(
            r.value < homogeneous - 1e-3,
            "{name}: {} vs homogeneous {homogeneous}",
            r.value
        );
        let stretches = chain.stretches(&r.x);
        let slopes: Vec<f64> = stretches.iter().map(|&l| chain.w(l).2).collect();
        assert!(
            slopes.iter().all(|&k| k > 0.0),
            "{name}: an element stayed in the spinodal region"
        );
        let densified = stretches.iter().filter(|&&l| l < 0.4).count();
        assert!(
            densified > 0 && densified < chain.elements,
            "{name}: not a mixture"
        );
        // Equilibrium: one stress along the bar (g_i is a difference of neighbouring stresses, so
        // the spread is at most elements × tolerance).
        let stress: Vec<f64> = stretches.iter().map(|&l| chain.w(l).1).collect();
        let spread = stress
            .iter()
            .fold(0.0f64, |m, &v| m.max((v - stress[0]).abs()));
        assert!(
            spread < chain.elements as f64 * 1e-7,
            "{name}: stress spread {spread}"
        );
    }
}

/// `m` for the barrier problems: the trust region starts with a radius that reaches the barrier.
fn barrier_method(m: Method) -> Method {
    match m {
        Method::TrustRegion(t) => Method::TrustRegion(TrustRegionNewtonCg {
            initial_radius: 10.0,
            ..t
        }),
        other => other,
    }
}

#[test]
fn infinite_energy_shortens_the_step_for_every_method() {
    let p = Barrier { n: 8 };
    for (name, m) in methods() {
        let r = barrier_method(m)
            .minimize(&p, vec![0.0; 8], &tol(1e-9), None, &mut [])
            .unwrap();
        assert_eq!(
            r.termination,
            TerminationReason::GradientTolerance,
            "{name}: |g| = {}",
            r.grad_inf_norm
        );
        assert!(r.x.iter().all(|&v| (v - 0.5).abs() < 1e-8), "{name}");
    }
}

#[test]
fn nan_values_and_gradients_are_never_accepted_by_any_method() {
    for fault in [Fault::NanValue, Fault::NanGradient] {
        let p = FaultyBarrier { n: 8, fault };
        for (name, m) in methods() {
            let r = barrier_method(m)
                .minimize(&p, vec![0.0; 8], &tol(1e-9), None, &mut [])
                .unwrap();
            assert!(
                r.value.is_finite() && r.x.iter().all(|v| v.is_finite() && *v < 1.0),
                "{name} {fault:?}: {r:?}"
            );
            assert_eq!(
                r.termination,
                TerminationReason::GradientTolerance,
                "{name} {fault:?}"
            );
        }
    }
}

/// Evaluations to reach ‖∇f‖∞ < 1e-7 on 2D Rosenbrock from (−1.2, 1), as measured when the
/// methods were written; a change that needs 20 % more fails here.
#[test]
fn evaluation_counts_do_not_regress() {
    let recorded = [
        ("PR+ CG", RECORDED_PRP),
        ("HZ CG", RECORDED_HZ),
        ("L-BFGS m=10", RECORDED_LBFGS),
        ("TR Newton-CG", RECORDED_TR),
    ];
    let p = Rosenbrock { n: 2 };
    for ((name, m), (rname, limit)) in methods().into_iter().zip(recorded) {
        assert_eq!(name, rname);
        let r = m
            .minimize(&p, p.start(), &tol(1e-7), None, &mut [])
            .unwrap();
        println!(
            "{name}: {} evaluations, {} iterations",
            r.evaluations, r.iterations
        );
        assert!(
            r.evaluations as f64 <= 1.2 * limit as f64,
            "{name}: {} > {limit}",
            r.evaluations
        );
    }
}
const RECORDED_PRP: usize = 64;
const RECORDED_HZ: usize = 132;
const RECORDED_LBFGS: usize = 45;
const RECORDED_TR: usize = 31;

#[test]
fn history_samples_every_n_iterations_and_an_observer_can_stop_the_run() {
    let p = Rosenbrock { n: 2 };
    let mut h = History::every(5);
    let r = Lbfgs::default()
        .minimize(&p, p.start(), &tol(1e-7), None, &mut [&mut h])
        .unwrap();
    assert!(h.states.len() >= r.iterations / 5);
    assert!(h.states.windows(2).all(|w| w[1].iteration > w[0].iteration));
    assert_eq!(h.states.last().unwrap().value, r.value);

    struct StopAt(usize);
    impl Observer for StopAt {
        fn observe(&mut self, s: &IterationState) -> ControlFlow<()> {
            if s.iteration >= self.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let r = Lbfgs::default()
        .minimize(&p, p.start(), &tol(1e-12), None, &mut [&mut StopAt(3)])
        .unwrap();
    assert_eq!(
        (r.termination, r.iterations),
        (TerminationReason::StoppedByObserver, 3)
    );
}

#[test]
fn stopping_rules_fire() {
    let p = Rosenbrock { n: 2 };
    let m = Method::NonlinearCg(NonlinearCg::polak_ribiere_plus());
    let limit = |s: Stopping| m.minimize(&p, p.start(), &s, None, &mut []).unwrap();
    let r = limit(Stopping {
        max_iterations: 4,
        ..tol(1e-12)
    });
    assert_eq!(
        (r.termination, r.iterations),
        (TerminationReason::MaxIterations, 4)
    );
    let r = limit(Stopping {
        max_evaluations: 10,
        ..tol(1e-12)
    });
    assert_eq!(r.termination, TerminationReason::MaxEvaluations);
    let r = limit(Stopping {
        relative_decrease: 1e-3,
        ..tol(1e-12)
    });
    assert_eq!(r.termination, TerminationReason::EnergyDecrease);
    let r = limit(Stopping {
        wall_time: Some(std::time::Duration::ZERO),
        ..tol(1e-12)
    });
    assert_eq!(r.termination, TerminationReason::WallTime);
    // Weights: a tolerance on |g_i|/w_i. Weights of 10⁻³ make it 1000 times stricter.
    let strict = limit(Stopping {
        gradient_weights: Some(vec![1e-3; 2]),
        ..tol(1e-4)
    });
    assert!(strict.grad_inf_norm < 1e-7 && strict.grad_measure < 1e-4);
}

#[test]
fn bad_starts_and_parameters_are_errors() {
    let p = Barrier { n: 2 };
    let m = Lbfgs::default();
    assert!(matches!(
        m.minimize(&p, vec![2.0, 0.0], &tol(1e-6), None, &mut []),
        Err(OptimError::NonFiniteStart { .. })
    ));
    assert!(matches!(
        m.minimize(&p, vec![0.0], &tol(1e-6), None, &mut []),
        Err(OptimError::DimensionMismatch {
            expected: 2,
            got: 1
        })
    ));
    let bad = Stopping {
        gradient_weights: Some(vec![1.0, 0.0]),
        ..tol(1e-6)
    };
    assert!(matches!(
        m.minimize(&p, vec![0.0; 2], &bad, None, &mut []),
        Err(OptimError::InvalidParameter { .. })
    ));
    assert!(
        Lbfgs::with_memory(0)
            .minimize(&p, vec![0.0; 2], &tol(1e-6), None, &mut [])
            .is_err()
    );

    struct NoHessian;
    impl Objective for NoHessian {
        fn dim(&self) -> usize {
            1
        }
        fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
            g[0] = 2.0 * x[0];
            x[0] * x[0]
        }
    }
    let r =
        TrustRegionNewtonCg::default().minimize(&NoHessian, vec![1.0], &tol(1e-6), None, &mut []);
    assert_eq!(r.unwrap_err(), OptimError::HessianUnavailable);
}

/// f(x) = e^(−x) + 10⁻⁹ (x − 100)²: a steep start, then from x ≈ 14 on a stretch whose slope is
/// below 10⁻⁶ all the way to the minimum at x ≈ 100, 7·10⁻⁶ lower.
struct SlowStretch;

impl Objective for SlowStretch {
    fn dim(&self) -> usize {
        1
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let (e, d) = ((-x[0]).exp(), x[0] - 100.0);
        g[0] = -e + 2e-9 * d;
        e + 1e-9 * d * d
    }
}

#[test]
fn the_plateau_check_goes_past_a_slow_stretch_the_gradient_test_stops_on() {
    let f_min = {
        // The minimiser solves e^(−x) = 2·10⁻⁹ (x − 100): x = 100 − e^(−100)/2e-9 to round-off.
        let mut g = [0.0];
        SlowStretch.value_and_gradient(&[100.0], &mut g)
    };
    // The trust region needs a Hessian, which this objective does not give.
    for (name, m) in common::standard_methods()
        .into_iter()
        .filter(|(_, m)| !matches!(m, Method::TrustRegion(_)))
    {
        let plain = m
            .minimize(&SlowStretch, vec![0.0], &tol(1e-6), None, &mut [])
            .unwrap();
        assert_eq!(plain.termination, TerminationReason::GradientTolerance);
        assert!(
            plain.value - f_min > 1e-6,
            "{name}: without the check the run stops on the stretch, at x = {}",
            plain.x[0]
        );
        let checked = Stopping {
            confirm_iterations: 20,
            ..tol(1e-6)
        };
        let r = m
            .minimize(&SlowStretch, vec![0.0], &checked, None, &mut [])
            .unwrap();
        assert!(r.termination.converged(), "{name}: {:?}", r.termination);
        // The check resolves 10⁻⁹ per window, and a gradient below 10⁻⁸ ends it at once (L-BFGS
        // stops at x = 98.7, 1.8·10⁻⁹ above the minimum): within 10⁻⁸, against 7·10⁻⁶ without.
        assert!(
            r.value - f_min < 1e-8,
            "{name}: stopped at x = {}, f − f_min = {:.2e} after {} iterations",
            r.x[0],
            r.value - f_min,
            r.iterations
        );
        assert!(r.iterations > plain.iterations);
        // A start already on the stretch (a state saved mid-check, a prolonged start) opens
        // the check instead of ending the run.
        let on_stretch = m
            .minimize(&SlowStretch, vec![20.0], &tol(1e-6), None, &mut [])
            .unwrap();
        assert_eq!(on_stretch.iterations, 0, "{name}");
        let r = m
            .minimize(&SlowStretch, vec![20.0], &checked, None, &mut [])
            .unwrap();
        assert!(r.termination.converged(), "{name}: {:?}", r.termination);
        assert!(
            r.value - f_min < 1e-8,
            "{name}: from x = 20 stopped at {}",
            r.x[0]
        );
    }
}

/// f(x) = 1 + x²/2 + a deterministic noise of up to 10⁻¹³, the gradient exact: like a large
/// finite-element sum near its minimum, whose value is accurate only to round-off while its
/// gradient is accurate. From x = 5·10⁻⁸ the gradient passes a tolerance of 10⁻⁷ but not a
/// hundredth of it, so the plateau check opens; from 5·10⁻⁷ it does not pass. Either way the
/// decrease left (10⁻¹⁵ and 10⁻¹³) is within the noise.
struct RoundOffFloor;

impl Objective for RoundOffFloor {
    fn dim(&self) -> usize {
        1
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        g[0] = x[0];
        let hash = ((x[0] * 1e12).sin() * 43_758.545_3).fract();
        1.0 + 0.5 * x[0] * x[0] + 1e-13 * hash
    }
}

/// Where the value's round-off hides its decrease, Moré–Thuente's approximate Wolfe test takes
/// the step the slope asks for, and the run ends in one iteration. With the exact test PR+ CG
/// spent 41 evaluations from 5·10⁻⁸ without taking a step (a failed line search, which the
/// plateau check then counted as converged).
#[test]
fn steps_are_taken_where_round_off_hides_the_decrease() {
    let checked = Stopping {
        confirm_iterations: 20,
        ..tol(1e-7)
    };
    // The methods whose line search is Moré–Thuente's (HZ CG's own search keeps its band).
    let more_thuente = |m: &Method| match m {
        Method::NonlinearCg(c) => matches!(c.line_search, LineSearch::MoreThuente(_)),
        Method::Lbfgs(l) => matches!(l.line_search, LineSearch::MoreThuente(_)),
        Method::TrustRegion(_) => false,
    };
    let methods: Vec<_> = common::standard_methods()
        .into_iter()
        .filter(|(_, m)| more_thuente(m))
        .collect();
    assert_eq!(methods.len(), 2, "PR+ CG and L-BFGS");
    for (name, m, x0) in methods
        .into_iter()
        .flat_map(|(name, m)| [(name, m, 5e-8), (name, m, 5e-7)])
    {
        let r = m
            .minimize(&RoundOffFloor, vec![x0], &checked, None, &mut [])
            .unwrap();
        assert_eq!(
            r.termination,
            TerminationReason::GradientTolerance,
            "{name}"
        );
        assert!(
            r.iterations == 1 && r.line_search_failures == 0 && r.evaluations <= 5,
            "{name} from {x0}: {} evaluations, {} iterations, {} failed line searches",
            r.evaluations,
            r.iterations,
            r.line_search_failures
        );
    }
}

/// Nonlinear CG and L-BFGS report the gradient in the preconditioner's dual norm,
/// (∇f · M⁻¹∇f)^½, at every observed iterate and at the end. On a quadratic with Hessian A and
/// A ≤ M ≤ 3A, half its square lies between (f − f*)/3 and f − f*. The trust region, which
/// never applies M to the gradient, reports nothing.
#[test]
fn cg_and_lbfgs_report_the_gradient_in_the_preconditioners_dual_norm() {
    struct DualCheck<'a> {
        p: &'a Quadratic,
        m: &'a [f64],
        f_star: f64,
        checked: usize,
    }
    impl Observer for DualCheck<'_> {
        fn observe(&mut self, _: &IterationState) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn observe_at(&mut self, s: &IterationState, x: &[f64]) -> ControlFlow<()> {
            let mut g = vec![0.0; x.len()];
            let f = self.p.value_and_gradient(x, &mut g);
            let expected = g.iter().zip(self.m).map(|(g, m)| g * g / m).sum::<f64>();
            let got = s.grad_dual_norm.expect("the method applies M to g").powi(2);
            assert!(
                (got - expected).abs() <= 1e-12 * expected,
                "iteration {}: {got} against {expected}",
                s.iteration
            );
            let gap = f - self.f_star;
            if gap > 1e-12 {
                let estimate = 0.5 * got;
                assert!(
                    estimate <= gap * (1.0 + 1e-9) && estimate >= gap / 3.0 * (1.0 - 1e-9),
                    "iteration {}: ½|g|² {estimate} against f − f* {gap}",
                    s.iteration
                );
            }
            self.checked += 1;
            ControlFlow::Continue(())
        }
    }
    let p = Quadratic::new(200, 20, 1e3);
    let mut g = vec![0.0; 200];
    let f_star = p.value_and_gradient(&p.minimiser(), &mut g);
    // Not the Hessian (every tenth entry 3x too large), so each method takes several iterations.
    let m: Vec<f64> = p
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| if i % 10 == 0 { 3.0 * l } else { *l })
        .collect();
    let pre = optim::DiagonalPreconditioner::new(&m).unwrap();
    for method in [
        Method::NonlinearCg(NonlinearCg::polak_ribiere_plus()),
        Method::Lbfgs(Lbfgs::default()),
    ] {
        let mut check = DualCheck {
            p: &p,
            m: &m,
            f_star,
            checked: 0,
        };
        let r = method
            .minimize(
                &p,
                vec![0.0; 200],
                &tol(1e-9),
                Some(&pre),
                &mut [&mut check],
            )
            .unwrap();
        assert!(
            check.checked >= 2,
            "{method:?}: {} iterates checked",
            check.checked
        );
        let expected = r
            .gradient
            .iter()
            .zip(&m)
            .map(|(g, m)| g * g / m)
            .sum::<f64>();
        let got = r.grad_dual_norm.unwrap().powi(2);
        assert!((got - expected).abs() <= 1e-12 * expected.max(1e-300));
    }
    let trust = Method::TrustRegion(TrustRegionNewtonCg::default());
    let r = trust
        .minimize(&p, vec![0.0; 200], &tol(1e-9), Some(&pre), &mut [])
        .unwrap();
    assert_eq!(r.grad_dual_norm, None);
}

/// L-BFGS applies its preconditioner once per iteration (and once at the start): M⁻¹y comes
/// from the preconditioned gradients, not from a solve of its own.
#[test]
fn lbfgs_applies_its_preconditioner_once_per_iteration() {
    struct Counting<'a>(
        &'a dyn optim::Preconditioner,
        std::sync::atomic::AtomicUsize,
    );
    impl optim::Preconditioner for Counting<'_> {
        fn apply(&self, r: &[f64], z: &mut [f64]) {
            self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.0.apply(r, z);
        }
    }
    let p = Quadratic::new(300, 30, 1e4);
    let m: Vec<f64> = p
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| l * (1.0 + (i % 7) as f64))
        .collect();
    let diagonal = optim::DiagonalPreconditioner::new(&m).unwrap();
    let counting = Counting(&diagonal, 0.into());
    let r = Method::Lbfgs(Lbfgs::default())
        .minimize(&p, vec![0.0; 300], &tol(1e-8), Some(&counting), &mut [])
        .unwrap();
    assert_eq!(r.termination, TerminationReason::GradientTolerance);
    assert!(r.iterations > 5, "{} iterations", r.iterations);
    assert_eq!(counting.1.into_inner(), r.iterations + 1);
}

/// Preconditioned L-BFGS with a diagonal M on f(x) takes the steps of unpreconditioned L-BFGS on
/// u ↦ f(M^{-1/2} u): sᵀy is the same in both variables, and y_uᵀy_u = yᵀM⁻¹y. So M⁻¹y taken
/// from the wrong pair, or left out, breaks it.
#[test]
fn preconditioned_lbfgs_is_lbfgs_in_the_preconditioned_variables() {
    struct Scaled<'a> {
        p: &'a Quadratic,
        /// M^{-1/2}, entry by entry.
        r: Vec<f64>,
    }
    impl Objective for Scaled<'_> {
        fn dim(&self) -> usize {
            self.r.len()
        }
        fn value_and_gradient(&self, u: &[f64], g: &mut [f64]) -> f64 {
            let x: Vec<f64> = u.iter().zip(&self.r).map(|(u, r)| u * r).collect();
            let f = self.p.value_and_gradient(&x, g);
            for (gi, r) in g.iter_mut().zip(&self.r) {
                *gi *= r;
            }
            f
        }
    }
    let p = Quadratic::new(120, 60, 1e3);
    let m: Vec<f64> = p
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| l.sqrt() * (1.0 + (i % 7) as f64))
        .collect();
    let scaled = Scaled {
        p: &p,
        r: m.iter().map(|v| 1.0 / v.sqrt()).collect(),
    };
    let diagonal = optim::DiagonalPreconditioner::new(&m).unwrap();
    // The first trial step 1/‖d‖∞ is not invariant: fix it.
    let lbfgs = Method::Lbfgs(Lbfgs {
        initial_step: Some(1.0),
        ..Lbfgs::with_memory(5)
    });
    let fixed = Stopping {
        gradient_tolerance: 0.0,
        max_iterations: 25,
        ..Default::default()
    };
    let x0 = vec![0.0; 120];
    let pre = lbfgs
        .minimize(&p, x0.clone(), &fixed, Some(&diagonal), &mut [])
        .unwrap();
    let plain = lbfgs.minimize(&scaled, x0, &fixed, None, &mut []).unwrap();
    assert_eq!((pre.iterations, plain.iterations), (25, 25));
    let x_plain: Vec<f64> = plain.x.iter().zip(&scaled.r).map(|(u, r)| u * r).collect();
    let scale = pre.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = pre
        .x
        .iter()
        .zip(&x_plain)
        .fold(0.0f64, |a, (a1, b1)| a.max((a1 - b1).abs()));
    assert!(
        diff <= 1e-9 * scale,
        "|x_pre − x_plain|∞ = {diff} of {scale}"
    );
    // Far from converged, so the steps mattered.
    assert!(pre.grad_inf_norm > 1e-6, "{}", pre.grad_inf_norm);
}
