//! Limited-memory BFGS.

use crate::control::{Minimum, TerminationReason};
use crate::error::{OptimError, check};
use crate::linesearch::{LineSearch, MoreThuente};
use crate::minimizer::{Minimizer, Run};
use crate::stepper::LineStepper;
use crate::vecops::{axpy, dot, norm_inf, norm2};

/// L-BFGS with `memory` pairs, the two-loop recursion and H₀ = γ M⁻¹,
/// γ = sᵀy / yᵀM⁻¹y of the newest pair. Pairs with sᵀy ≤ 10⁻¹² ‖s‖‖y‖ (curvature the energy
/// does not have where it is nonconvex) are skipped, so H stays positive definite.
///
/// M⁻¹ is applied once per accepted step, to the new gradient: each pair keeps M⁻¹y as the
/// difference of the preconditioned gradients at its ends, so M⁻¹q of the two-loop recursion
/// is M⁻¹g − Σ αₖ M⁻¹yₖ and γ needs no solve of its own. Applying M⁻¹ to q and to y instead
/// costs two solves, which on the tether pair made an iteration dearer than two of
/// preconditioned CG's. The identity holds for M⁻¹ applied exactly; a factor applied in f32
/// leaves about 6·10⁻⁸ ‖M⁻¹g‖ of round-off in each M⁻¹y, which is large only against an M⁻¹y
/// much shorter than M⁻¹g (a direction that loses descent that way is caught by the slope
/// test, which drops the pairs). The runs measured (docs/peer) used that f32 factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lbfgs {
    pub memory: usize,
    pub line_search: LineSearch,
    /// First trial step of the first iteration; by default 1/‖g₀‖∞. Later iterations try 1.
    pub initial_step: Option<f64>,
}

impl Default for Lbfgs {
    fn default() -> Self {
        Self {
            memory: 10,
            line_search: LineSearch::MoreThuente(MoreThuente {
                c2: 0.9,
                ..Default::default()
            }),
            initial_step: None,
        }
    }
}

/// Reusable buffers of the two-loop recursion: the α of each pair and the running q.
struct TwoLoop {
    alpha: Vec<f64>,
    q: Vec<f64>,
}

struct Pairs {
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    /// M⁻¹yₖ, the difference of the preconditioned gradients; `None` when M = I (it is y).
    hy: Option<Vec<Vec<f64>>>,
    rho: Vec<f64>,
    /// Index of the newest pair; pairs are stored in a ring.
    newest: usize,
    len: usize,
}

impl Lbfgs {
    pub fn with_memory(memory: usize) -> Self {
        Self {
            memory,
            ..Default::default()
        }
    }

    fn run(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        let Run(obj, preconditioner, mut it, mut progress) = run;
        let n = it.x.len();
        let m = self.memory;
        let identity = preconditioner.is_identity();
        let mut pairs = Pairs {
            s: vec![vec![0.0; n]; m],
            y: vec![vec![0.0; n]; m],
            hy: (!identity).then(|| vec![vec![0.0; n]; m]),
            rho: vec![0.0; m],
            newest: m - 1,
            len: 0,
        };
        let mut d = vec![0.0; n];
        let mut scratch = TwoLoop {
            alpha: vec![0.0; m],
            q: vec![0.0; n],
        };
        // z = M⁻¹g at the current iterate, and at the last one.
        let mut z = vec![0.0; n];
        preconditioner.apply(&it.g, &mut z);
        progress.record_grad_dual_sq(dot(&it.g, &z));
        let mut z_old = vec![0.0; n];
        let mut x_old = vec![0.0; n];
        let mut g_old = vec![0.0; n];
        let mut stepper = LineStepper::new(obj, &self.line_search, n);
        let mut first = true;
        let mut reset = false;
        loop {
            self.direction(&pairs, &it.g, &z, &mut scratch, &mut d);
            let mut slope = dot(&it.g, &d);
            if !(slope < 0.0) {
                pairs.len = 0;
                self.direction(&pairs, &it.g, &z, &mut scratch, &mut d);
                slope = dot(&it.g, &d);
                reset = true;
            }
            let alpha0 = if first || reset && pairs.len == 0 {
                self.initial_step.unwrap_or(1.0 / norm_inf(&d))
            } else {
                1.0
            };
            x_old.copy_from_slice(&it.x);
            g_old.copy_from_slice(&it.g);
            let f_old = it.f;
            let step = stepper.step(&mut it, &d, slope, alpha0, &mut progress);
            if !step.accepted {
                if pairs.len == 0 {
                    return Ok(progress.finish(
                        it.x,
                        it.f,
                        it.g,
                        TerminationReason::LineSearchFailed,
                    ));
                }
                // Forget the curvature pairs and retry along −M⁻¹g.
                pairs.len = 0;
                reset = true;
                if let Some(r) = progress.check_budget() {
                    return Ok(progress.finish(it.x, it.f, it.g, r));
                }
                continue;
            }
            first = false;
            reset = false;
            std::mem::swap(&mut z, &mut z_old);
            preconditioner.apply(&it.g, &mut z);
            progress.record_grad_dual_sq(dot(&it.g, &z));
            // The new pair goes into the slot after the newest, which holds the oldest pair
            // once the memory is full: it is tested before it is stored, so a skipped pair
            // leaves the oldest one whole.
            let (mut sy, mut ss, mut yy) = (0.0, 0.0, 0.0);
            for i in 0..n {
                let (si, yi) = (it.x[i] - x_old[i], it.g[i] - g_old[i]);
                sy += si * yi;
                ss += si * si;
                yy += yi * yi;
            }
            if sy > 1e-12 * (ss * yy).sqrt() {
                let k = (pairs.newest + 1) % m;
                for i in 0..n {
                    pairs.s[k][i] = it.x[i] - x_old[i];
                    pairs.y[k][i] = it.g[i] - g_old[i];
                }
                if let Some(hy) = &mut pairs.hy {
                    for ((h, zi), zo) in hy[k].iter_mut().zip(&z).zip(&z_old) {
                        *h = zi - zo;
                    }
                }
                pairs.rho[k] = 1.0 / sy;
                pairs.newest = k;
                pairs.len = (pairs.len + 1).min(m);
            }
            let step_norm = step.alpha * norm2(&d);
            if let Some(r) = progress.after_iteration(f_old, it.f, &it.x, &it.g, step_norm) {
                return Ok(progress.finish(it.x, it.f, it.g, r));
            }
        }
    }

    /// d = −H g by the two-loop recursion, from z = M⁻¹g.
    fn direction(&self, pairs: &Pairs, g: &[f64], z: &[f64], scratch: &mut TwoLoop, d: &mut [f64]) {
        let TwoLoop { alpha, q } = scratch;
        let m = self.memory;
        let hy = |k: usize| pairs.hy.as_ref().map_or(&pairs.y[k], |h| &h[k]);
        q.copy_from_slice(g);
        for j in 0..pairs.len {
            let k = (pairs.newest + m - j) % m;
            alpha[k] = pairs.rho[k] * dot(&pairs.s[k], q);
            axpy(-alpha[k], &pairs.y[k], q);
        }
        // d = M⁻¹q = M⁻¹g − Σ αₖ M⁻¹yₖ (with M = I, q itself).
        if pairs.hy.is_some() {
            d.copy_from_slice(z);
            for j in 0..pairs.len {
                let k = (pairs.newest + m - j) % m;
                axpy(-alpha[k], hy(k), d);
            }
        } else {
            d.copy_from_slice(q);
        }
        if pairs.len > 0 {
            let k = pairs.newest;
            let yhy = dot(&pairs.y[k], hy(k));
            // yᵀM⁻¹y > 0 for M positive definite; a round-off sign keeps H₀ = M⁻¹.
            if yhy > 0.0 {
                let gamma = 1.0 / (pairs.rho[k] * yhy);
                for v in d.iter_mut() {
                    *v *= gamma;
                }
            }
        }
        for j in (0..pairs.len).rev() {
            let k = (pairs.newest + m - j) % m;
            let b = pairs.rho[k] * dot(&pairs.y[k], d);
            axpy(alpha[k] - b, &pairs.s[k], d);
        }
        for v in d.iter_mut() {
            *v = -*v;
        }
    }
}

impl Minimizer for Lbfgs {
    fn validate(&self) -> Result<(), OptimError> {
        check("memory", self.memory as f64, self.memory >= 1, ">= 1")?;
        self.line_search.validate()
    }

    fn iterate(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        self.run(run)
    }
}
