//! The trust-region Newton–CG method on the three situations it exists for: a quadratic
//! (one Newton step), a saddle (it leaves along the negative curvature that a Newton step
//! ignores and a gradient step barely sees), and an infinite trial value (an inverted cell:
//! the region shrinks and the trial is never accepted).

mod common;

use std::ops::ControlFlow;
use std::sync::Mutex;

use common::SparseRows;
use optim::{
    IterationState, LinearOperator, Minimizer, Objective, Observer, SparseCholeskyPreconditioner,
    Stopping, TerminationReason, TrustRegionNewtonCg,
};

fn tol(t: f64) -> Stopping {
    Stopping {
        gradient_tolerance: t,
        max_iterations: 200,
        ..Default::default()
    }
}

/// Every accepted iterate, with its value.
#[derive(Default)]
struct Accepted(Vec<(f64, Vec<f64>)>);

impl Observer for Accepted {
    fn observe(&mut self, _: &IterationState) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn observe_at(&mut self, s: &IterationState, x: &[f64]) -> ControlFlow<()> {
        self.0.push((s.value, x.to_vec()));
        ControlFlow::Continue(())
    }
}

/// f(x) = ½ xᵀAx − bᵀx with A tridiagonal (4 on the diagonal, −1 beside it, and a spread of
/// scales), b = 1.
struct Quadratic {
    rows: Vec<Vec<(usize, f64)>>,
}

impl Quadratic {
    fn new(n: usize) -> Self {
        let scale = |i: usize| 1.0 + 99.0 * i as f64 / n as f64;
        let rows = (0..n)
            .map(|i| {
                let mut r = vec![(i, 4.0 * scale(i))];
                if i > 0 {
                    r.push((i - 1, -(scale(i) * scale(i - 1)).sqrt()));
                }
                if i + 1 < n {
                    r.push((i + 1, -(scale(i) * scale(i + 1)).sqrt()));
                }
                r
            })
            .collect();
        Self { rows }
    }
    fn triplets(&self) -> Vec<(usize, usize, f64)> {
        self.rows
            .iter()
            .enumerate()
            .flat_map(|(i, r)| r.iter().map(move |&(j, a)| (i, j, a)))
            .collect()
    }
}

impl Objective for Quadratic {
    fn dim(&self) -> usize {
        self.rows.len()
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        SparseRows(self.rows.clone()).apply(x, g);
        let f =
            0.5 * x.iter().zip(g.iter()).map(|(a, b)| a * b).sum::<f64>() - x.iter().sum::<f64>();
        g.iter_mut().for_each(|v| *v -= 1.0);
        f
    }
    fn hessian(&self, _: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(SparseRows(self.rows.clone())))
    }
}

#[test]
fn on_a_quadratic_the_first_step_is_the_newton_step() {
    let q = Quadratic::new(40);
    // With the exact Hessian as preconditioner the inner CG converges in one product, so the
    // first step must land on the minimiser A⁻¹b (to the factor's round-off).
    let m = SparseCholeskyPreconditioner::new(40, &q.triplets()).unwrap();
    let tr = TrustRegionNewtonCg {
        initial_radius: 1e3,
        ..Default::default()
    };
    let mut seen = Accepted::default();
    let r = tr
        .minimize(&q, vec![0.0; 40], &tol(1e-10), Some(&m), &mut [&mut seen])
        .unwrap();
    assert_eq!(r.termination, TerminationReason::GradientTolerance);
    let mut newton = vec![0.0; 40];
    optim::Preconditioner::apply(&m, &vec![1.0; 40], &mut newton);
    let first = &seen.0.first().expect("one accepted step").1;
    let err = first
        .iter()
        .zip(&newton)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-12, "first step off the Newton point by {err}");
    assert!(r.iterations == 1, "{} iterations", r.iterations);
    assert!(r.hessian_products <= 2, "{} products", r.hessian_products);
}

/// f(x, y) = ½x² − ½y² + ¼y⁴: a saddle at the origin, minima at (0, ±1) with f = −¼.
struct Saddle;

impl Objective for Saddle {
    fn dim(&self) -> usize {
        2
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let (a, b) = (x[0], x[1]);
        g[0] = a;
        g[1] = -b + b * b * b;
        0.5 * a * a - 0.5 * b * b + 0.25 * b.powi(4)
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        let b = x[1];
        Some(Box::new(SparseRows(vec![
            vec![(0, 1.0)],
            vec![(1, -1.0 + 3.0 * b * b)],
        ])))
    }
}

#[test]
fn at_a_saddle_it_leaves_along_the_negative_curvature() {
    // Start beside the saddle's valley with a gradient of 10⁻⁹ across it: a Newton step lands
    // on the saddle (0, 0), and a gradient step moves 10⁻⁹ across, growing only geometrically.
    let tr = TrustRegionNewtonCg {
        initial_radius: 0.5,
        ..Default::default()
    };
    let mut seen = Accepted::default();
    let r = tr
        .minimize(
            &Saddle,
            vec![1.0, 1e-9],
            &tol(1e-10),
            None,
            &mut [&mut seen],
        )
        .unwrap();
    assert_eq!(r.termination, TerminationReason::GradientTolerance);
    assert!(
        (r.x[1].abs() - 1.0).abs() < 1e-8 && r.x[0].abs() < 1e-8,
        "ended at {:?}",
        r.x
    );
    assert!((r.value + 0.25).abs() < 1e-12, "f = {}", r.value);
    // It does not creep away from y = 0: the first accepted step that moves y at all jumps
    // by a good part of the region, along the negative curvature.
    let leaving = seen
        .0
        .iter()
        .map(|(_, x)| x[1].abs())
        .find(|&y| y > 1e-6)
        .expect("an iterate off the saddle's line");
    assert!(leaving > 0.1, "left by {leaving}");
    assert!(r.iterations <= 12, "{} iterations", r.iterations);
}

/// f(x) = −ln(1 − x) − 3x for x < 1 and +∞ beyond (an inverted cell), minimum at x = ⅔. Its
/// quadratic model at 0 puts the Newton step at x = 2. Every point evaluated is recorded.
struct Barrier {
    trials: Mutex<Vec<(f64, f64)>>,
}

impl Objective for Barrier {
    fn dim(&self) -> usize {
        1
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let v = x[0];
        let f = if v < 1.0 {
            g[0] = 1.0 / (1.0 - v) - 3.0;
            -(1.0 - v).ln() - 3.0 * v
        } else {
            g[0] = f64::NAN;
            f64::INFINITY
        };
        self.trials.lock().unwrap().push((v, f));
        f
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        let h = (1.0 - x[0]).powi(-2);
        Some(Box::new(SparseRows(vec![vec![(0, h)]])))
    }
}

#[test]
fn an_infinite_trial_shrinks_the_region_and_is_never_accepted() {
    let p = Barrier {
        trials: Mutex::new(Vec::new()),
    };
    let tr = TrustRegionNewtonCg {
        initial_radius: 10.0,
        ..Default::default()
    };
    let mut seen = Accepted::default();
    let r = tr
        .minimize(&p, vec![0.0], &tol(1e-10), None, &mut [&mut seen])
        .unwrap();
    assert_eq!(r.termination, TerminationReason::GradientTolerance);
    assert!((r.x[0] - 2.0 / 3.0).abs() < 1e-9, "x = {}", r.x[0]);
    let trials = p.trials.lock().unwrap();
    // trials[0] is the start; the first trial is the Newton point, past the barrier.
    assert_eq!(trials[1], (2.0, f64::INFINITY));
    // The region shrank to a quarter of that step, and the next trial lies inside it.
    assert!(
        trials[2].0.abs() <= 0.5 + 1e-12 && trials[2].1.is_finite(),
        "second trial {:?}",
        trials[2]
    );
    assert!(
        seen.0.iter().all(|(f, x)| f.is_finite() && x[0] < 1.0),
        "an accepted iterate is infinite: {:?}",
        seen.0
    );
    assert!(r.value.is_finite() && r.x[0] < 1.0);
}
