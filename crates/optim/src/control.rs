//! Stopping rules, results, observers: what every method shares.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use crate::error::{OptimError, check};
use crate::vecops::{max_abs, norm_inf, norm2};

/// A step shorter than this fraction of |x| (in the 2-norm) is round-off, not a step.
const NULL_STEP: f64 = 1e-12;

/// An iteration whose line search failed and that lowered f by at most this fraction of |f|
/// is futile; this many in a row end the run as a failed line search. Past about 10⁵ cells
/// the energy's round-off hides the last decreases a max-norm tolerance asks for (a 10⁶-cell
/// example: docs/perf/from-source.md). Slow stretches of real descent lower f by 10⁻⁸ or more
/// per iteration.
const FUTILE_DECREASE: f64 = 1e-10;
const FUTILE_ITERATIONS: usize = 3;

/// When to stop. A run stops at the first rule that fires.
#[derive(Debug, Clone, PartialEq)]
pub struct Stopping {
    /// Stop when max_i |∇f_i| / w_i < this (w = 1 unless `gradient_weights` is set). The authors
    /// use 10⁻⁵ unweighted.
    pub gradient_tolerance: f64,
    /// Per-component weights w_i > 0, for example nodal areas, so that a tolerance means the same
    /// on every mesh: a finite-element gradient component scales with the area it integrates.
    pub gradient_weights: Option<Vec<f64>>,
    /// Stop when f_{k−1} − f_k ≤ this · max(|f_k|, |f_{k−1}|, 1); 0 disables.
    pub relative_decrease: f64,
    /// The plateau check: once the gradient test passes, go on for this many iterations and
    /// stop (at the next iterate that passes the gradient test) only if f fell by at most
    /// `confirm_decrease` · max(|f|, 1) meanwhile. A larger fall means the gradient was small
    /// on a slow stretch of descent, not at a minimum: the run goes on and checks again. On a
    /// two-phase landscape such stretches pass max|∇f| < 10⁻⁶. 0 disables.
    pub confirm_iterations: usize,
    /// See `confirm_iterations`.
    pub confirm_decrease: f64,
    pub max_iterations: usize,
    pub max_evaluations: usize,
    pub wall_time: Option<Duration>,
}

impl Default for Stopping {
    fn default() -> Self {
        Self {
            gradient_tolerance: 1e-5,
            gradient_weights: None,
            relative_decrease: 0.0,
            confirm_iterations: 0,
            confirm_decrease: 1e-9,
            max_iterations: usize::MAX,
            max_evaluations: usize::MAX,
            wall_time: None,
        }
    }
}

impl Stopping {
    pub(crate) fn validate(&self, dim: usize) -> Result<(), OptimError> {
        check(
            "gradient_tolerance",
            self.gradient_tolerance,
            self.gradient_tolerance >= 0.0,
            ">= 0",
        )?;
        check(
            "relative_decrease",
            self.relative_decrease,
            self.relative_decrease >= 0.0,
            ">= 0",
        )?;
        check(
            "confirm_decrease",
            self.confirm_decrease,
            self.confirm_decrease >= 0.0,
            ">= 0",
        )?;
        if let Some(w) = &self.gradient_weights {
            if w.len() != dim {
                return Err(OptimError::DimensionMismatch {
                    expected: dim,
                    got: w.len(),
                });
            }
            if let Some(&bad) = w.iter().find(|&&v| !(v > 0.0 && v.is_finite())) {
                check("gradient_weights[i]", bad, false, "finite and > 0")?;
            }
        }
        Ok(())
    }

    /// The gradient measure the tolerance applies to.
    pub fn gradient_measure(&self, g: &[f64]) -> f64 {
        match &self.gradient_weights {
            None => norm_inf(g),
            Some(w) => max_abs(g.iter().zip(w).map(|(gi, wi)| gi / wi)),
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TerminationReason {
    /// The (weighted) max-norm of the gradient fell below the tolerance: converged.
    GradientTolerance,
    /// The relative energy decrease of one iteration fell below its tolerance.
    EnergyDecrease,
    MaxIterations,
    MaxEvaluations,
    WallTime,
    /// No step along the search direction (and then along steepest descent) decreased f.
    LineSearchFailed,
    /// The trust region shrank below round-off of x without an accepted step.
    TrustRegionCollapsed,
    StoppedByObserver,
}

impl TerminationReason {
    pub const ALL: [TerminationReason; 8] = [
        Self::GradientTolerance,
        Self::EnergyDecrease,
        Self::MaxIterations,
        Self::MaxEvaluations,
        Self::WallTime,
        Self::LineSearchFailed,
        Self::TrustRegionCollapsed,
        Self::StoppedByObserver,
    ];

    /// The reason whose [`TerminationReason::name`] is `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.name() == name)
    }

    pub fn converged(self) -> bool {
        matches!(self, Self::GradientTolerance | Self::EnergyDecrease)
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::GradientTolerance => "gradient tolerance",
            Self::EnergyDecrease => "energy decrease",
            Self::MaxIterations => "max iterations",
            Self::MaxEvaluations => "max evaluations",
            Self::WallTime => "wall time",
            Self::LineSearchFailed => "line search failed",
            Self::TrustRegionCollapsed => "trust region collapsed",
            Self::StoppedByObserver => "stopped by observer",
        }
    }
}

impl std::fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TerminationReason {
    type Err = String;
    fn from_str(name: &str) -> Result<Self, String> {
        Self::from_name(name).ok_or_else(|| format!("unknown termination '{name}'"))
    }
}

/// The outcome of a run: the final point with its value and gradient (never recomputed), the
/// reason, and the counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    pub x: Vec<f64>,
    pub value: f64,
    pub gradient: Vec<f64>,
    pub termination: TerminationReason,
    pub iterations: usize,
    /// Calls of `value_and_gradient`.
    pub evaluations: usize,
    /// Hessian operator applications.
    pub hessian_products: usize,
    /// Line searches that ended without meeting their conditions.
    pub line_search_failures: usize,
    /// Times the gradient test passed on a slow stretch of descent and the plateau check
    /// (`Stopping::confirm_iterations`) sent the run on.
    pub plateaus: usize,
    /// max_i |∇f_i| at x.
    pub grad_inf_norm: f64,
    /// The measure the gradient tolerance was applied to (weighted if weights were given).
    pub grad_measure: f64,
    /// See [`IterationState::grad_dual_norm`].
    pub grad_dual_norm: Option<f64>,
    pub elapsed: Duration,
}

/// What an observer sees after an iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationState {
    pub iteration: usize,
    pub evaluations: usize,
    pub value: f64,
    pub grad_inf_norm: f64,
    /// (∇f · M⁻¹∇f)^½, the gradient in the preconditioner's dual norm, where the method applies
    /// its preconditioner M to the gradient anyway (nonlinear CG, L-BFGS); `None` for the trust
    /// region and for a run that ends at its start. Half its square is f − f* on a quadratic
    /// whose Hessian is M. For M the rest stiffness it is an energy-error estimate that does not
    /// change with the mesh, but only where the Hessian is close to M: on a two-phase energy's
    /// slow stretches of descent it is too small by up to 6·10⁶ (docs/convergence).
    pub grad_dual_norm: Option<f64>,
    /// Length of the last step.
    pub step_norm: f64,
    pub elapsed: Duration,
}

/// Called every `every()` iterations (and once at the end); `Break` stops the run.
pub trait Observer {
    fn every(&self) -> usize {
        1
    }
    fn observe(&mut self, state: &IterationState) -> ControlFlow<()>;

    /// [`Observer::observe`] with the iterate x the state describes, for observers that save
    /// it (checkpoints). Not called for the final state, which the caller gets as the result.
    fn observe_at(&mut self, state: &IterationState, _x: &[f64]) -> ControlFlow<()> {
        self.observe(state)
    }
}

/// Records every observed state: the energy/gradient history a run writes out.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub every: usize,
    pub states: Vec<IterationState>,
}

impl History {
    pub fn every(n: usize) -> Self {
        Self {
            every: n.max(1),
            states: Vec::new(),
        }
    }
}

impl Observer for History {
    fn every(&self) -> usize {
        self.every.max(1)
    }
    fn observe(&mut self, state: &IterationState) -> ControlFlow<()> {
        self.states.push(*state);
        ControlFlow::Continue(())
    }
}

/// Counters and the checks every method runs after each iteration.
pub(crate) struct Progress<'a, 'o> {
    pub stopping: &'a Stopping,
    pub observers: &'a mut [&'o mut dyn Observer],
    pub start: Instant,
    pub iterations: usize,
    pub evaluations: usize,
    pub hessian_products: usize,
    pub line_search_failures: usize,
    /// (iteration, f) where the gradient test passed and the plateau check began.
    confirming: Option<(usize, f64)>,
    plateaus: usize,
    /// ∇f · M⁻¹∇f at the current iterate, where the method has it.
    grad_dual_sq: Option<f64>,
    /// Failed line searches counted at the end of the last iteration, and the futile
    /// iterations in a row ([`FUTILE_DECREASE`]).
    failures_before: usize,
    futile: usize,
}

impl<'a, 'o> Progress<'a, 'o> {
    pub fn new(stopping: &'a Stopping, observers: &'a mut [&'o mut dyn Observer]) -> Self {
        Self {
            stopping,
            observers,
            start: Instant::now(),
            iterations: 0,
            evaluations: 0,
            hessian_products: 0,
            line_search_failures: 0,
            confirming: None,
            plateaus: 0,
            grad_dual_sq: None,
            failures_before: 0,
            futile: 0,
        }
    }

    /// Records ∇f · M⁻¹∇f at the iterate the next `after_iteration` or `finish` reports.
    pub fn record_grad_dual_sq(&mut self, value: f64) {
        self.grad_dual_sq = Some(value);
    }

    fn grad_dual_norm(&self) -> Option<f64> {
        self.grad_dual_sq.map(|v| v.max(0.0).sqrt())
    }

    /// The checks at the start point (value f, gradient g): the gradient test, which opens
    /// the plateau check rather than ending the run when one is asked for (a start can be a
    /// state saved mid-check, or one prolonged from a coarser mesh), then budgets and time.
    pub fn check_start(&mut self, f: f64, g: &[f64]) -> Option<TerminationReason> {
        let measure = self.stopping.gradient_measure(g);
        if measure < self.stopping.gradient_tolerance && self.confirmed(f, measure) {
            return Some(TerminationReason::GradientTolerance);
        }
        self.check_budget()
    }

    pub fn check_budget(&self) -> Option<TerminationReason> {
        if self.iterations >= self.stopping.max_iterations {
            return Some(TerminationReason::MaxIterations);
        }
        if self.evaluations >= self.stopping.max_evaluations {
            return Some(TerminationReason::MaxEvaluations);
        }
        if let Some(t) = self.stopping.wall_time {
            if self.start.elapsed() >= t {
                return Some(TerminationReason::WallTime);
            }
        }
        None
    }

    /// After an accepted step from `f_old` to `f_new` (now at x with gradient g): observers,
    /// then every stopping rule.
    pub fn after_iteration(
        &mut self,
        f_old: f64,
        f_new: f64,
        x: &[f64],
        g: &[f64],
        step_norm: f64,
    ) -> Option<TerminationReason> {
        self.iterations += 1;
        let state = IterationState {
            iteration: self.iterations,
            evaluations: self.evaluations,
            value: f_new,
            grad_inf_norm: norm_inf(g),
            grad_dual_norm: self.grad_dual_norm(),
            step_norm,
            elapsed: self.start.elapsed(),
        };
        let mut stop = false;
        for o in self.observers.iter_mut() {
            if self.iterations % o.every().max(1) == 0 {
                stop |= o.observe_at(&state, x).is_break();
            }
        }
        let measure = self.stopping.gradient_measure(g);
        if measure < self.stopping.gradient_tolerance {
            // During the plateau check, a step that lowers nothing (a point inside the line
            // search's round-off band) or moves x by less than 10⁻¹² of its length is a line
            // search that met round-off: the energy's descent can no longer be seen. That is
            // what the check waits for.
            let null_step = || !(f_new < f_old) || step_norm <= NULL_STEP * norm2(x);
            if (self.confirming.is_some() && null_step()) || self.confirmed(f_new, measure) {
                return Some(TerminationReason::GradientTolerance);
            }
        }
        if let Some(r) = self.check_budget() {
            return Some(r);
        }
        let scale = f_new.abs().max(f_old.abs()).max(1.0);
        let failed = self.line_search_failures > self.failures_before;
        self.failures_before = self.line_search_failures;
        self.futile = if failed && f_old - f_new <= FUTILE_DECREASE * scale {
            self.futile + 1
        } else {
            0
        };
        if self.futile >= FUTILE_ITERATIONS {
            return Some(TerminationReason::LineSearchFailed);
        }
        let rd = self.stopping.relative_decrease;
        if rd > 0.0 && f_old - f_new <= rd * scale {
            return Some(TerminationReason::EnergyDecrease);
        }
        stop.then_some(TerminationReason::StoppedByObserver)
    }

    /// Whether the gradient test, passed now at value f, ends the run: at once without the
    /// plateau check, else once `confirm_iterations` have gone by since it first passed with
    /// f fallen by no more than `confirm_decrease` relative (a larger fall restarts the check).
    /// A gradient measure a hundredth of the tolerance ends it at once: the slow stretches the
    /// check is for have gradients near the tolerance, and below that the line searches only
    /// chase round-off (200 evaluations for 6 iterations on the tether pair's first step).
    fn confirmed(&mut self, f: f64, measure: f64) -> bool {
        let window = self.stopping.confirm_iterations;
        if window == 0 || measure < 1e-2 * self.stopping.gradient_tolerance {
            return true;
        }
        match self.confirming {
            None => {
                self.confirming = Some((self.iterations, f));
                false
            }
            Some((k, f0)) if self.iterations >= k + window => {
                if f0 - f <= self.stopping.confirm_decrease * f0.abs().max(f.abs()).max(1.0) {
                    true
                } else {
                    self.plateaus += 1;
                    self.confirming = Some((self.iterations, f));
                    false
                }
            }
            Some(_) => false,
        }
    }

    pub fn finish(
        self,
        x: Vec<f64>,
        value: f64,
        gradient: Vec<f64>,
        termination: TerminationReason,
    ) -> Minimum {
        let elapsed = self.start.elapsed();
        let grad_inf_norm = norm_inf(&gradient);
        let grad_measure = self.stopping.gradient_measure(&gradient);
        // A run that meets the gradient test and then finds no descent left (a failed line
        // search, a collapsed trust region) during its plateau check ends converged: the test
        // holds at x and there is no slope left to slide down. A budget that runs out during
        // the check keeps its reason: the check did not finish.
        let termination = match termination {
            TerminationReason::LineSearchFailed | TerminationReason::TrustRegionCollapsed
                if self.confirming.is_some() && grad_measure < self.stopping.gradient_tolerance =>
            {
                TerminationReason::GradientTolerance
            }
            t => t,
        };
        // The last state for observers that sample every n iterations.
        let state = IterationState {
            iteration: self.iterations,
            evaluations: self.evaluations,
            value,
            grad_inf_norm,
            grad_dual_norm: self.grad_dual_norm(),
            step_norm: 0.0,
            elapsed,
        };
        for o in self.observers.iter_mut() {
            if self.iterations % o.every().max(1) != 0 || self.iterations == 0 {
                let _ = o.observe(&state);
            }
        }
        Minimum {
            x,
            value,
            gradient,
            termination,
            iterations: self.iterations,
            evaluations: self.evaluations,
            hessian_products: self.hessian_products,
            line_search_failures: self.line_search_failures,
            plateaus: self.plateaus,
            grad_inf_norm,
            grad_measure,
            grad_dual_norm: self.grad_dual_norm(),
            elapsed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three iterations in a row whose line searches failed and that lowered f by at most
    /// 10⁻¹⁰ |f| end the run as a failed line search; a real decrease, or a search that did
    /// not fail, resets the count.
    #[test]
    fn futile_iterations_end_the_run() {
        let stopping = Stopping {
            gradient_tolerance: 1e-9,
            ..Default::default()
        };
        let x = [1.0, 2.0];
        let g = [1e-6, 0.0];
        let run = |steps: &[(f64, bool)]| {
            let mut observers: [&mut dyn Observer; 0] = [];
            let mut p = Progress::new(&stopping, &mut observers);
            let mut f = 1.0;
            for (k, &(decrease, failed)) in steps.iter().enumerate() {
                if failed {
                    p.line_search_failures += 1;
                }
                if let Some(r) = p.after_iteration(f, f - decrease, &x, &g, 1e-3) {
                    return Some((k, r));
                }
                f -= decrease;
            }
            None
        };
        let futile = (1e-12, true);
        assert_eq!(
            run(&[futile, futile, futile, futile]),
            Some((2, TerminationReason::LineSearchFailed))
        );
        // A decrease above the threshold, or a search that succeeded, starts the count again.
        assert_eq!(run(&[futile, futile, (1e-9, true), futile, futile]), None);
        assert_eq!(run(&[futile, futile, (1e-12, false), futile, futile]), None);
        // Tiny decreases from searches that met their conditions are not futile.
        assert_eq!(run(&[(1e-12, false); 6]), None);
    }

    /// While the plateau check waits, a step that lowers nothing or moves x by round-off ends
    /// it; a real step that lowers f by less than the check's threshold does not, and neither
    /// does a null step before the check has opened.
    #[test]
    fn a_null_step_during_the_plateau_check_ends_it() {
        let stopping = Stopping {
            gradient_tolerance: 1e-6,
            confirm_iterations: 20,
            ..Default::default()
        };
        let x = [1.0, 2.0];
        let g = [5e-7, 0.0];
        // Before the gradient test has passed, a null step ends nothing.
        let mut observers: [&mut dyn Observer; 0] = [];
        let mut p = Progress::new(&stopping, &mut observers);
        assert_eq!(p.after_iteration(1.0, 1.0, &x, &[2e-6, 0.0], 0.0), None);
        for (f_new, step, ends) in [
            (1.0, 1e-3, true),
            (1.0 + 1e-15, 1e-3, true),
            (1.0 - 1e-15, 1e-13, true),
            (1.0 - 1e-15, 1e-3, false),
        ] {
            let mut observers: [&mut dyn Observer; 0] = [];
            let mut p = Progress::new(&stopping, &mut observers);
            // The first pass of the gradient test opens the check.
            assert_eq!(p.after_iteration(1.1, 1.0, &x, &g, 1e-3), None);
            let r = p.after_iteration(1.0, f_new, &x, &g, step);
            assert_eq!(
                r,
                ends.then_some(TerminationReason::GradientTolerance),
                "f_new {f_new}, step {step}"
            );
        }
    }
}
