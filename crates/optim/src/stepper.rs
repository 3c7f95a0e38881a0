//! Runs a line search against the objective, keeping the gradient of the last trial so the
//! accepted point is not evaluated twice.

use crate::control::Progress;
use crate::linesearch::{LinePoint, LineSearch};
use crate::objective::Objective;
use crate::vecops::{dot, offset};

/// A line search bound to its objective, with the buffers of its trials.
pub(crate) struct LineStepper<'a> {
    obj: &'a dyn Objective,
    search: &'a LineSearch,
    trial_x: Vec<f64>,
    trial_g: Vec<f64>,
}

/// The state an iterative method carries: x, f(x), ∇f(x).
pub(crate) struct Iterate {
    pub x: Vec<f64>,
    pub f: f64,
    pub g: Vec<f64>,
}

pub(crate) struct Step {
    /// The iterate moved to a point with lower f, or with f within the search's round-off band.
    pub accepted: bool,
    pub alpha: f64,
}

impl<'a> LineStepper<'a> {
    pub fn new(obj: &'a dyn Objective, search: &'a LineSearch, n: usize) -> Self {
        Self {
            obj,
            search,
            trial_x: vec![0.0; n],
            trial_g: vec![0.0; n],
        }
    }

    /// Searches along `d` (slope0 = ∇f·d < 0) from `alpha0` and moves `it` to the accepted point.
    pub fn step(
        &mut self,
        it: &mut Iterate,
        d: &[f64],
        slope0: f64,
        alpha0: f64,
        progress: &mut Progress,
    ) -> Step {
        let (obj, ls) = (self.obj, self.search);
        let mut last_alpha = f64::NAN;
        let (trial_x, trial_g) = (&mut self.trial_x, &mut self.trial_g);
        let x = &it.x;
        let mut phi = |alpha: f64| {
            offset(x, alpha, d, trial_x);
            let value = obj.value_and_gradient(trial_x, trial_g);
            last_alpha = alpha;
            let slope = if value.is_finite() {
                dot(trial_g, d)
            } else {
                f64::NAN
            };
            LinePoint {
                alpha,
                value,
                slope,
            }
        };
        let p0 = LinePoint {
            alpha: 0.0,
            value: it.f,
            slope: slope0,
        };
        let out = ls.search(&mut phi, p0, alpha0);
        progress.evaluations += out.evaluations;
        if !out.converged {
            progress.line_search_failures += 1;
        }
        let p = out.point;
        // A step lowers f, or met its search's conditions within the search's round-off band
        // above f (Moré–Thuente's approximate Wolfe test; Hager–Zhang's own, wider band of
        // 10⁻⁶ |f| is not taken as a step, as before).
        let within_round_off =
            out.converged && p.value.is_finite() && p.value - it.f <= ls.value_noise() * it.f.abs();
        if !(p.alpha > 0.0 && (p.value < it.f || within_round_off)) {
            return Step {
                accepted: false,
                alpha: 0.0,
            };
        }
        if p.alpha != last_alpha {
            // The search settled on an earlier trial: its gradient is gone, recompute it.
            offset(&it.x, p.alpha, d, &mut self.trial_x);
            obj.value_and_gradient(&self.trial_x, &mut self.trial_g);
            progress.evaluations += 1;
        }
        std::mem::swap(&mut it.x, &mut self.trial_x);
        std::mem::swap(&mut it.g, &mut self.trial_g);
        it.f = p.value;
        Step {
            accepted: true,
            alpha: p.alpha,
        }
    }
}

/// Evaluates the starting point, or says why it cannot be used.
pub(crate) fn start(
    obj: &dyn Objective,
    x0: Vec<f64>,
    progress: &mut Progress,
) -> Result<Iterate, crate::OptimError> {
    let n = obj.dim();
    if x0.len() != n {
        return Err(crate::OptimError::DimensionMismatch {
            expected: n,
            got: x0.len(),
        });
    }
    progress.stopping.validate(n)?;
    let mut g = vec![0.0; n];
    let f = obj.value_and_gradient(&x0, &mut g);
    progress.evaluations += 1;
    if !f.is_finite() || g.iter().any(|v| !v.is_finite()) {
        return Err(crate::OptimError::NonFiniteStart { value: f });
    }
    Ok(Iterate { x: x0, f, g })
}
