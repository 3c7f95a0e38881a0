//! Line searches on φ(α) = f(x + α d), each trial a fused value-and-slope evaluation.
//!
//! A search returns the point it accepts; the caller keeps the gradient of its last trial, so
//! an accepted point that is the last trial (the usual case) costs no extra evaluation.

mod backtracking;
mod hager_zhang;
mod more_thuente;

pub use backtracking::Backtracking;
pub use hager_zhang::HagerZhang;
pub use more_thuente::MoreThuente;

use crate::error::{OptimError, check};

/// φ(α) and φ'(α) = ∇f(x + α d) · d. `value` is +∞ (and `slope` NaN) beyond a barrier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinePoint {
    pub alpha: f64,
    pub value: f64,
    pub slope: f64,
}

impl LinePoint {
    fn finite(&self) -> bool {
        self.value.is_finite() && self.slope.is_finite()
    }
}

/// The result of one search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearchOutcome {
    pub point: LinePoint,
    /// The search's conditions hold at `point`. When false, `point` is the lowest trial (which
    /// may still decrease f).
    pub converged: bool,
    pub evaluations: usize,
}

/// One of the line searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LineSearch {
    MoreThuente(MoreThuente),
    HagerZhang(HagerZhang),
    Backtracking(Backtracking),
}

impl LineSearch {
    pub fn validate(&self) -> Result<(), OptimError> {
        match self {
            LineSearch::MoreThuente(m) => {
                check("c1", m.c1, m.c1 > 0.0 && m.c1 < 0.5, "0 < c1 < 0.5")?;
                check("c2", m.c2, m.c2 > m.c1 && m.c2 < 1.0, "c1 < c2 < 1")
            }
            LineSearch::HagerZhang(h) => {
                check(
                    "delta",
                    h.delta,
                    h.delta > 0.0 && h.delta < 0.5,
                    "0 < delta < 0.5",
                )?;
                check(
                    "sigma",
                    h.sigma,
                    h.sigma >= h.delta && h.sigma < 1.0,
                    "delta <= sigma < 1",
                )
            }
            LineSearch::Backtracking(b) => {
                check("c1", b.c1, b.c1 > 0.0 && b.c1 < 1.0, "0 < c1 < 1")
            }
        }
    }

    /// The band, relative to |φ(0)|, within which the search may accept a point whose value
    /// is not below φ(0) (Moré–Thuente's approximate Wolfe test); 0 for the others.
    pub fn value_noise(&self) -> f64 {
        match self {
            LineSearch::MoreThuente(m) => m.value_noise,
            LineSearch::HagerZhang(_) | LineSearch::Backtracking(_) => 0.0,
        }
    }

    /// Searches from `phi0` = (0, φ(0), φ'(0)) with first trial `alpha0`. φ'(0) must be < 0.
    pub fn search(
        &self,
        phi: &mut dyn FnMut(f64) -> LinePoint,
        phi0: LinePoint,
        alpha0: f64,
    ) -> LineSearchOutcome {
        let mut counted = Counted {
            phi,
            evaluations: 0,
            best: phi0,
        };
        let (point, converged) = if !(phi0.slope < 0.0) {
            (phi0, false)
        } else {
            match self {
                LineSearch::MoreThuente(m) => {
                    more_thuente::more_thuente(m, &mut counted, phi0, alpha0)
                }
                LineSearch::HagerZhang(h) => {
                    hager_zhang::hager_zhang(h, &mut counted, phi0, alpha0)
                }
                LineSearch::Backtracking(b) => {
                    backtracking::backtracking(b, &mut counted, phi0, alpha0)
                }
            }
        };
        let point = if converged { point } else { counted.best };
        LineSearchOutcome {
            point,
            converged,
            evaluations: counted.evaluations,
        }
    }
}

/// φ with a count of its evaluations and the best finite trial so far.
pub(crate) struct Counted<'a> {
    pub(crate) phi: &'a mut dyn FnMut(f64) -> LinePoint,
    pub(crate) evaluations: usize,
    /// Lowest finite trial so far (starts at φ(0)).
    pub(crate) best: LinePoint,
}

impl Counted<'_> {
    pub(crate) fn eval(&mut self, alpha: f64) -> LinePoint {
        self.evaluations += 1;
        let mut p = (self.phi)(alpha);
        if !p.value.is_finite() || p.slope.is_nan() {
            p.value = f64::INFINITY;
            p.slope = f64::NAN;
        } else if p.value < self.best.value {
            self.best = p;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// φ for f(x) = Σ x⁴/4 + x²/2 − x along a fixed direction, counting nothing.
    fn line(alpha: f64) -> LinePoint {
        // f(α) = (α−1)⁴ + 0.1 α² − 2α; smooth, one minimiser near α ≈ 1.5.
        let v = (alpha - 1.0).powi(4) + 0.1 * alpha * alpha - 2.0 * alpha;
        let s = 4.0 * (alpha - 1.0).powi(3) + 0.2 * alpha - 2.0;
        LinePoint {
            alpha,
            value: v,
            slope: s,
        }
    }

    fn searches() -> [LineSearch; 3] {
        [
            LineSearch::MoreThuente(MoreThuente::default()),
            LineSearch::HagerZhang(HagerZhang::default()),
            LineSearch::Backtracking(Backtracking::default()),
        ]
    }

    #[test]
    fn accepted_steps_satisfy_their_conditions() {
        let p0 = line(0.0);
        for alpha0 in [1e-3, 0.1, 1.0, 10.0, 1e3] {
            for ls in searches() {
                let out = ls.search(&mut line, p0, alpha0);
                assert!(out.converged, "{ls:?} from {alpha0}");
                let p = out.point;
                assert!(
                    p.value <= p0.value + 1e-4 * p.alpha * p0.slope,
                    "Armijo {ls:?}"
                );
                match ls {
                    LineSearch::MoreThuente(m) => {
                        assert!(
                            p.slope.abs() <= m.c2 * p0.slope.abs(),
                            "strong Wolfe from {alpha0}"
                        )
                    }
                    LineSearch::HagerZhang(h) => assert!(p.slope >= h.sigma * p0.slope),
                    LineSearch::Backtracking(_) => {}
                }
                assert!(
                    out.evaluations <= 40,
                    "{ls:?}: {} evaluations",
                    out.evaluations
                );
            }
        }
    }

    proptest::proptest! {
        /// φ(α) = a α⁴ + b α² − c α (bounded below, φ'(0) = −c < 0), any first trial.
        #[test]
        fn wolfe_conditions_hold_on_random_quartics(
            a in 1e-3..10.0f64, b in 0.0..10.0f64, c in 1e-3..10.0f64, alpha0 in -6.0..6.0f64,
        ) {
            let mut phi = |alpha: f64| LinePoint {
                alpha,
                value: a * alpha.powi(4) + b * alpha * alpha - c * alpha,
                slope: 4.0 * a * alpha.powi(3) + 2.0 * b * alpha - c,
            };
            let p0 = phi(0.0);
            for ls in searches() {
                let out = ls.search(&mut phi, p0, 10f64.powf(alpha0));
                proptest::prop_assert!(out.converged, "{ls:?}");
                let p = out.point;
                match ls {
                    LineSearch::MoreThuente(m) => {
                        proptest::prop_assert!(p.value <= p0.value + m.c1 * p.alpha * p0.slope);
                        proptest::prop_assert!(p.slope.abs() <= m.c2 * p0.slope.abs());
                    }
                    LineSearch::HagerZhang(h) => {
                        let wolfe = p.value <= p0.value + h.delta * p.alpha * p0.slope;
                        let approx = (2.0 * h.delta - 1.0) * p0.slope >= p.slope
                            && p.value <= p0.value + h.epsilon * p0.value.abs();
                        proptest::prop_assert!(wolfe || approx);
                        proptest::prop_assert!(p.slope >= h.sigma * p0.slope);
                    }
                    LineSearch::Backtracking(b) => {
                        proptest::prop_assert!(p.value <= p0.value + b.c1 * p.alpha * p0.slope);
                    }
                }
            }
        }
    }

    #[test]
    fn infinite_values_shorten_the_step() {
        // A barrier at α = 0.5: φ = +∞ beyond it; the minimiser of the finite part is past it.
        let mut barrier = |alpha: f64| {
            if alpha >= 0.5 {
                LinePoint {
                    alpha,
                    value: f64::INFINITY,
                    slope: f64::NAN,
                }
            } else {
                LinePoint {
                    alpha,
                    value: -3.0 * alpha - (0.5 - alpha).ln(),
                    slope: -3.0 + 1.0 / (0.5 - alpha),
                }
            }
        };
        let p0 = barrier(0.0);
        for ls in searches() {
            let out = ls.search(&mut barrier, p0, 4.0);
            assert!(
                out.point.alpha < 0.5 && out.point.value < p0.value,
                "{ls:?}: {out:?}"
            );
            assert!(out.point.value.is_finite());
        }
    }

    #[test]
    fn an_ascent_direction_is_refused() {
        let p0 = LinePoint {
            alpha: 0.0,
            value: 1.0,
            slope: 0.5,
        };
        for ls in searches() {
            let out = ls.search(
                &mut |a| LinePoint {
                    alpha: a,
                    value: 1.0 + a,
                    slope: 1.0,
                },
                p0,
                1.0,
            );
            assert!(!out.converged && out.point.alpha == 0.0 && out.evaluations == 0);
        }
    }

    #[test]
    fn more_thuente_finds_the_exact_step_of_a_quadratic_in_two_trials() {
        // φ(α) = (α − 3)²: the cubic interpolant is exact.
        let mut q = |alpha: f64| LinePoint {
            alpha,
            value: (alpha - 3.0).powi(2),
            slope: 2.0 * (alpha - 3.0),
        };
        let p0 = q(0.0);
        let out = LineSearch::MoreThuente(MoreThuente {
            c2: 1e-6,
            ..Default::default()
        })
        .search(&mut q, p0, 1.0);
        assert!(
            out.converged && (out.point.alpha - 3.0).abs() < 1e-9,
            "{out:?}"
        );
        assert!(out.evaluations <= 3, "{}", out.evaluations);
    }
}
