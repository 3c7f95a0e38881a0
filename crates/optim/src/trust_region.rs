//! Trust-region Newton with a truncated (Steihaug–Toint) conjugate-gradient inner solve.

use crate::control::{Minimum, TerminationReason};
use crate::error::{OptimError, check};
use crate::minimizer::{Minimizer, Run};
use crate::objective::{LinearOperator, Preconditioner};
use crate::vecops::{axpy, dot, norm_inf, norm2, offset};

/// Trust-region Newton–CG. The model m(p) = g·p + ½ p·Hp is minimised over ‖p‖_M ≤ Δ by
/// preconditioned CG that stops at the boundary, at negative curvature (following the
/// direction to the boundary: how an indefinite Hessian is used rather than feared), or at the
/// forcing tolerance ‖r‖ ≤ min(0.5, √‖g‖∞) ‖g‖. Steps with actual/predicted decrease ρ > η
/// are accepted (once the predicted decrease is below 10⁻¹² |f|, where ρ is round-off, a step
/// is accepted when it lowers ‖∇f‖∞); Δ shrinks to ‖p‖/4 when ρ < 1/4 and doubles when ρ > 3/4 at the boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrustRegionNewtonCg {
    /// Initial radius in the M-norm.
    pub initial_radius: f64,
    pub max_radius: f64,
    /// Acceptance threshold η on ρ.
    pub eta: f64,
    /// Cap on inner CG iterations per outer step (None: the dimension).
    pub max_cg_iterations: Option<usize>,
}

impl Default for TrustRegionNewtonCg {
    fn default() -> Self {
        Self {
            initial_radius: 1.0,
            max_radius: 1e10,
            eta: 1e-4,
            max_cg_iterations: None,
        }
    }
}

/// The inner solve's result.
struct ModelStep {
    /// m(p).
    predicted: f64,
    /// ‖p‖_M.
    norm: f64,
    on_boundary: bool,
    products: usize,
}

impl TrustRegionNewtonCg {
    fn run(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        let Run(obj, m, mut it, mut progress) = run;
        let n = it.x.len();
        let mut radius = self.initial_radius;
        let mut p = vec![0.0; n];
        let mut trial_x = vec![0.0; n];
        let mut trial_g = vec![0.0; n];
        let mut work = CgWork::new(n);
        let mut hessian = obj.hessian(&it.x).ok_or(OptimError::HessianUnavailable)?;
        loop {
            let model = self.steihaug(hessian.as_ref(), m, &it.g, radius, &mut p, &mut work);
            progress.hessian_products += model.products;
            offset(&it.x, 1.0, &p, &mut trial_x);
            let f_new = obj.value_and_gradient(&trial_x, &mut trial_g);
            progress.evaluations += 1;
            let actual = it.f - f_new;
            // Near a minimiser the predicted decrease falls below round-off of f and ρ is noise:
            // judge the step by the gradient instead (accept it if ‖∇f‖∞ decreases).
            let in_noise = -model.predicted <= 1e-12 * it.f.abs().max(1.0);
            let admissible = f_new.is_finite() && trial_g.iter().all(|v| v.is_finite());
            let rho = if !admissible || !(model.predicted < 0.0) {
                f64::NEG_INFINITY
            } else if in_noise {
                if norm_inf(&trial_g) < norm_inf(&it.g) {
                    1.0
                } else {
                    f64::NEG_INFINITY
                }
            } else {
                actual / -model.predicted
            };
            if rho < 0.25 {
                radius = 0.25 * model.norm.min(radius);
            } else if rho > 0.75 && model.on_boundary {
                radius = (2.0 * radius).min(self.max_radius);
            }
            if rho > self.eta && (actual > 0.0 || in_noise) {
                let f_old = it.f;
                std::mem::swap(&mut it.x, &mut trial_x);
                std::mem::swap(&mut it.g, &mut trial_g);
                it.f = f_new;
                if let Some(r) = progress.after_iteration(f_old, it.f, &it.x, &it.g, norm2(&p)) {
                    return Ok(progress.finish(it.x, it.f, it.g, r));
                }
                hessian = obj.hessian(&it.x).ok_or(OptimError::HessianUnavailable)?;
            } else {
                if radius <= 1e-15 * (1.0 + norm_inf(&it.x)) {
                    return Ok(progress.finish(
                        it.x,
                        it.f,
                        it.g,
                        TerminationReason::TrustRegionCollapsed,
                    ));
                }
                if let Some(r) = progress.check_budget() {
                    return Ok(progress.finish(it.x, it.f, it.g, r));
                }
            }
        }
    }

    /// Steihaug–Toint CG on the model, in the M-norm, writing the step into `p`.
    fn steihaug(
        &self,
        h: &dyn LinearOperator,
        m: &dyn Preconditioner,
        g: &[f64],
        radius: f64,
        p: &mut [f64],
        w: &mut CgWork,
    ) -> ModelStep {
        let n = g.len();
        p.fill(0.0);
        w.r.copy_from_slice(g);
        m.apply(&w.r, &mut w.z);
        for (di, zi) in w.d.iter_mut().zip(&w.z) {
            *di = -zi;
        }
        let mut rz = dot(&w.r, &w.z);
        let tol = 0.5f64.min(norm_inf(g).sqrt()) * norm2(g);
        // ‖p‖²_M, pᵀMd, dᵀMd by the recurrences of Conn, Gould & Toint (Alg. 7.5.1).
        let (mut pp, mut pd, mut dd) = (0.0, 0.0, rz);
        let mut model = 0.0;
        let max_it = self.max_cg_iterations.unwrap_or(n).max(1);
        let mut products = 0;
        let to_boundary = |pp: f64, pd: f64, dd: f64| {
            // τ ≥ 0 with ‖p + τd‖_M = Δ.
            (-pd + (pd * pd + dd * (radius * radius - pp)).max(0.0).sqrt()) / dd
        };
        for _ in 0..max_it {
            h.apply(&w.d, &mut w.hd);
            products += 1;
            let kappa = dot(&w.d, &w.hd);
            let dr = dot(&w.d, &w.r);
            let alpha = rz / kappa;
            let pp_next = pp + 2.0 * alpha * pd + alpha * alpha * dd;
            if !(kappa > 0.0) || pp_next >= radius * radius {
                // Negative (or zero) curvature, or a CG step past the boundary: stop on the
                // boundary along d.
                let tau = to_boundary(pp, pd, dd);
                axpy(tau, &w.d, p);
                model += tau * dr + 0.5 * tau * tau * kappa;
                return ModelStep {
                    predicted: model,
                    norm: radius,
                    on_boundary: true,
                    products,
                };
            }
            axpy(alpha, &w.d, p);
            model += alpha * dr + 0.5 * alpha * alpha * kappa;
            pp = pp_next;
            axpy(alpha, &w.hd, &mut w.r);
            if norm2(&w.r) <= tol {
                break;
            }
            m.apply(&w.r, &mut w.z);
            let rz_next = dot(&w.r, &w.z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (di, zi) in w.d.iter_mut().zip(&w.z) {
                *di = beta * *di - zi;
            }
            pd = beta * (pd + alpha * dd);
            dd = rz + beta * beta * dd;
        }
        ModelStep {
            predicted: model,
            norm: pp.sqrt(),
            on_boundary: false,
            products,
        }
    }
}

struct CgWork {
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    hd: Vec<f64>,
}

impl CgWork {
    fn new(n: usize) -> Self {
        Self {
            r: vec![0.0; n],
            z: vec![0.0; n],
            d: vec![0.0; n],
            hd: vec![0.0; n],
        }
    }
}

impl Minimizer for TrustRegionNewtonCg {
    fn validate(&self) -> Result<(), OptimError> {
        check(
            "initial_radius",
            self.initial_radius,
            self.initial_radius > 0.0 && self.initial_radius <= self.max_radius,
            "0 < initial_radius <= max_radius",
        )?;
        check(
            "eta",
            self.eta,
            self.eta >= 0.0 && self.eta < 0.25,
            "0 <= eta < 0.25",
        )
    }

    fn uses_hessian(&self) -> bool {
        true
    }

    fn iterate(&self, run: Run<'_, '_, '_>) -> Result<Minimum, OptimError> {
        self.run(run)
    }
}
