//! Nonlinear conjugate gradients, optionally preconditioned.

use crate::control::{Minimum, TerminationReason};
use crate::error::OptimError;
use crate::linesearch::{HagerZhang, LineSearch, MoreThuente};
use crate::minimizer::{Minimizer, Run};
use crate::stepper::LineStepper;
use crate::vecops::{dot, norm_inf, norm2};

/// The β of d_{k+1} = −z_{k+1} + β_k d_k, with z = M⁻¹ g and y = g_{k+1} − g_k.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BetaRule {
    /// Polak–Ribière+: β = max(0, z₊·y / z·g) (the authors' method).
    PolakRibierePlus,
    /// Hager–Zhang: β = z₊·y/(d·y) − 2 (y·(z₊ − z))(d·g₊)/(d·y)², bounded below by
    /// −1/(‖d‖ min(0.01, ‖g‖)).
    HagerZhang,
    /// Fletcher–Reeves: β = z₊·g₊ / z·g.
    FletcherReeves,
    /// Hestenes–Stiefel: β = z₊·y / d·y.
    HestenesStiefel,
    /// Dai–Yuan: β = z₊·g₊ / d·y.
    DaiYuan,
}

/// Nonlinear CG with a β rule, a line search and restarts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonlinearCg {
    pub beta: BetaRule,
    pub line_search: LineSearch,
    /// Restart with steepest descent every this many iterations (None: only when d is not a
    /// descent direction or β's denominator vanishes).
    pub restart_every: Option<usize>,
    /// First trial step; by default 1/‖d₀‖∞ (a unit move of the largest component).
    pub initial_step: Option<f64>,
}

impl NonlinearCg {
    /// The authors' method: PR+ with a Moré–Thuente search, c2 = 0.4.
    pub fn polak_ribiere_plus() -> Self {
        Self {
            beta: BetaRule::PolakRibierePlus,
            line_search: LineSearch::MoreThuente(MoreThuente::default()),
            restart_every: None,
            initial_step: None,
        }
    }

    /// CG_DESCENT: Hager–Zhang β with the Hager–Zhang approximate-Wolfe search.
    pub fn hager_zhang() -> Self {
        Self {
            beta: BetaRule::HagerZhang,
            line_search: LineSearch::HagerZhang(HagerZhang::default()),
            restart_every: None,
            initial_step: None,
        }
    }

    fn run(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        let Run(obj, m, mut it, mut progress) = run;
        let n = it.x.len();
        let mut z = vec![0.0; n];
        m.apply(&it.g, &mut z);
        progress.record_grad_dual_sq(dot(&it.g, &z));
        let mut d: Vec<f64> = z.iter().map(|v| -v).collect();
        let mut g_old = vec![0.0; n];
        let mut z_old = vec![0.0; n];
        let mut y = vec![0.0; n];
        let mut stepper = LineStepper::new(obj, &self.line_search, n);
        let mut previous: Option<(f64, f64)> = None; // (α, slope) of the last step
        let mut since_restart = 0usize;
        let mut restarted = true;
        loop {
            let mut slope = dot(&it.g, &d);
            if !(slope < 0.0) {
                // Not a descent direction: restart.
                for (di, zi) in d.iter_mut().zip(&z) {
                    *di = -zi;
                }
                slope = -dot(&it.g, &z);
                restarted = true;
                since_restart = 0;
            }
            let alpha0 = match previous {
                // Nocedal–Wright: expect the same first-order decrease as the last step.
                Some((a, s)) => (a * s / slope).clamp(1e-20, 1e20),
                None => self.initial_step.unwrap_or(1.0 / norm_inf(&d)),
            };
            g_old.copy_from_slice(&it.g);
            z_old.copy_from_slice(&z);
            let f_old = it.f;
            let step = stepper.step(&mut it, &d, slope, alpha0, &mut progress);
            if !step.accepted {
                if restarted {
                    return Ok(progress.finish(
                        it.x,
                        it.f,
                        it.g,
                        TerminationReason::LineSearchFailed,
                    ));
                }
                // Retry once along steepest descent.
                for (di, zi) in d.iter_mut().zip(&z) {
                    *di = -zi;
                }
                restarted = true;
                since_restart = 0;
                previous = None;
                if let Some(r) = progress.check_budget() {
                    return Ok(progress.finish(it.x, it.f, it.g, r));
                }
                continue;
            }
            let step_norm = step.alpha * norm2(&d);
            previous = Some((step.alpha, slope));
            m.apply(&it.g, &mut z);
            progress.record_grad_dual_sq(dot(&it.g, &z));
            for ((yi, gi), goi) in y.iter_mut().zip(&it.g).zip(&g_old) {
                *yi = gi - goi;
            }
            since_restart += 1;
            let periodic = self.restart_every.is_some_and(|k| since_restart >= k);
            let beta = if periodic {
                since_restart = 0;
                0.0
            } else {
                self.beta_value(&it.g, &z, &g_old, &z_old, &y, &d)
            };
            restarted = beta == 0.0;
            for (di, zi) in d.iter_mut().zip(&z) {
                *di = beta * *di - zi;
            }
            if let Some(r) = progress.after_iteration(f_old, it.f, &it.x, &it.g, step_norm) {
                return Ok(progress.finish(it.x, it.f, it.g, r));
            }
        }
    }

    fn beta_value(
        &self,
        g: &[f64],
        z: &[f64],
        g_old: &[f64],
        z_old: &[f64],
        y: &[f64],
        d: &[f64],
    ) -> f64 {
        let gz_old = dot(g_old, z_old);
        let dy = dot(d, y);
        let safe = |num: f64, den: f64| {
            if den.abs() > 1e-300 && (num / den).is_finite() {
                num / den
            } else {
                0.0
            }
        };
        match self.beta {
            BetaRule::PolakRibierePlus => safe(dot(z, y), gz_old).max(0.0),
            BetaRule::FletcherReeves => safe(dot(z, g), gz_old),
            BetaRule::HestenesStiefel => safe(dot(z, y), dy),
            BetaRule::DaiYuan => safe(dot(z, g), dy),
            BetaRule::HagerZhang => {
                if !(dy > 0.0) {
                    return 0.0;
                }
                // y·(z₊ − z) = y·M⁻¹y.
                let ymy: f64 = y
                    .iter()
                    .zip(z.iter().zip(z_old))
                    .map(|(yi, (a, b))| yi * (a - b))
                    .sum();
                let beta = dot(z, y) / dy - 2.0 * ymy * dot(d, g) / (dy * dy);
                let eta = -1.0 / (norm2(d) * 0.01f64.min(norm2(g_old)));
                beta.max(eta)
            }
        }
    }
}

impl Minimizer for NonlinearCg {
    fn validate(&self) -> Result<(), OptimError> {
        self.line_search.validate()
    }

    fn iterate(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        self.run(run)
    }
}
