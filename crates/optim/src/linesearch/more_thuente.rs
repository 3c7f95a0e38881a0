//! Moré–Thuente: the strong Wolfe conditions by MINPACK-2's dcsrch/dcstep safeguarded steps.

use super::{Counted, LinePoint};

/// Moré–Thuente search for the strong Wolfe conditions
/// φ(α) ≤ φ(0) + c1 α φ'(0) and |φ'(α)| ≤ c2 |φ'(0)| (MINPACK-2 dcsrch/dcstep, the search the
/// authors' SciPy CG uses with c2 = 0.4), the first relaxed where φ's change is round-off
/// (`value_noise`). Trials at +∞ halve the step toward the best point and
/// cap later steps below them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoreThuente {
    pub c1: f64,
    pub c2: f64,
    /// Relative width of the bracket below which the search gives up.
    pub xtol: f64,
    pub alpha_min: f64,
    pub alpha_max: f64,
    pub max_evaluations: usize,
    /// The relative round-off of φ: a trial within `value_noise` · |φ(0)| of φ(0), above or
    /// below, meets the sufficient-decrease test when it meets the curvature test (approximate
    /// Wolfe). 0 gives the exact strong Wolfe search.
    pub value_noise: f64,
}

impl Default for MoreThuente {
    fn default() -> Self {
        Self {
            c1: 1e-4,
            c2: 0.4,
            xtol: 1e-14,
            alpha_min: 1e-20,
            alpha_max: 1e20,
            max_evaluations: 40,
            value_noise: 1e-12,
        }
    }
}

/// θ and |γ| of the cubic through the trials at a and b with values fa, fb and slopes d1, d2
/// (dcstep's θ = 3 (fa − fb)/(b − a) + d1 + d2, γ = √(θ² − d1 d2) scaled by s to avoid
/// overflow); each caller gives γ the sign of its side.
fn cubic(fa: f64, fb: f64, a: f64, b: f64, d1: f64, d2: f64) -> (f64, f64) {
    let theta = 3.0 * (fa - fb) / (b - a) + d1 + d2;
    let s = theta.abs().max(d1.abs()).max(d2.abs());
    let gamma = s * ((theta / s).powi(2) - (d1 / s) * (d2 / s)).max(0.0).sqrt();
    (theta, gamma)
}

/// One safeguarded step of MINPACK-2's dcstep: updates the interval of uncertainty
/// [stx, sty] and returns the next trial.
#[allow(clippy::too_many_arguments)]
fn dcstep(
    stx: &mut f64,
    fx: &mut f64,
    dx: &mut f64,
    sty: &mut f64,
    fy: &mut f64,
    dy: &mut f64,
    stp: f64,
    fp: f64,
    dp: f64,
    brackt: &mut bool,
    stpmin: f64,
    stpmax: f64,
) -> f64 {
    let sgnd = dp * (*dx / dx.abs());
    let stpf;
    if fp > *fx {
        // Higher value: the minimum is bracketed. Cubic or quadratic step.
        let (theta, mut gamma) = cubic(*fx, fp, *stx, stp, *dx, dp);
        if stp < *stx {
            gamma = -gamma;
        }
        let p = (gamma - *dx) + theta;
        let q = ((gamma - *dx) + gamma) + dp;
        let r = p / q;
        let stpc = *stx + r * (stp - *stx);
        let stpq = *stx + ((*dx / ((*fx - fp) / (stp - *stx) + *dx)) / 2.0) * (stp - *stx);
        stpf = if (stpc - *stx).abs() < (stpq - *stx).abs() {
            stpc
        } else {
            stpc + (stpq - stpc) / 2.0
        };
        *brackt = true;
    } else if sgnd < 0.0 {
        // Lower value, slopes of opposite sign: bracketed. Cubic or secant step.
        let (theta, mut gamma) = cubic(*fx, fp, *stx, stp, *dx, dp);
        if stp > *stx {
            gamma = -gamma;
        }
        let p = (gamma - dp) + theta;
        let q = ((gamma - dp) + gamma) + *dx;
        let r = p / q;
        let stpc = stp + r * (*stx - stp);
        let stpq = stp + (dp / (dp - *dx)) * (*stx - stp);
        stpf = if (stpc - stp).abs() > (stpq - stp).abs() {
            stpc
        } else {
            stpq
        };
        *brackt = true;
    } else if dp.abs() < dx.abs() {
        // Lower value, same slope sign, slope magnitude decreases.
        let (theta, mut gamma) = cubic(*fx, fp, *stx, stp, *dx, dp);
        if stp > *stx {
            gamma = -gamma;
        }
        let p = (gamma - dp) + theta;
        let q = (gamma + (*dx - dp)) + gamma;
        let r = p / q;
        let stpc = if r < 0.0 && gamma != 0.0 {
            stp + r * (*stx - stp)
        } else if stp > *stx {
            stpmax
        } else {
            stpmin
        };
        let stpq = stp + (dp / (dp - *dx)) * (*stx - stp);
        if *brackt {
            let mut f = if (stpc - stp).abs() < (stpq - stp).abs() {
                stpc
            } else {
                stpq
            };
            f = if stp > *stx {
                f.min(stp + 0.66 * (*sty - stp))
            } else {
                f.max(stp + 0.66 * (*sty - stp))
            };
            stpf = f;
        } else {
            let f = if (stpc - stp).abs() > (stpq - stp).abs() {
                stpc
            } else {
                stpq
            };
            stpf = f.min(stpmax).max(stpmin);
        }
    } else {
        // Lower value, same slope sign, slope magnitude does not decrease.
        stpf = if *brackt {
            let (theta, mut gamma) = cubic(fp, *fy, stp, *sty, *dy, dp);
            if stp > *sty {
                gamma = -gamma;
            }
            let p = (gamma - dp) + theta;
            let q = ((gamma - dp) + gamma) + *dy;
            let r = p / q;
            stp + r * (*sty - stp)
        } else if stp > *stx {
            stpmax
        } else {
            stpmin
        };
    }
    if fp > *fx {
        *sty = stp;
        *fy = fp;
        *dy = dp;
    } else {
        if sgnd < 0.0 {
            *sty = *stx;
            *fy = *fx;
            *dy = *dx;
        }
        *stx = stp;
        *fx = fp;
        *dx = dp;
    }
    stpf
}

pub(super) fn more_thuente(
    m: &MoreThuente,
    phi: &mut Counted,
    p0: LinePoint,
    alpha0: f64,
) -> (LinePoint, bool) {
    const XTRAPL: f64 = 1.1;
    const XTRAPU: f64 = 4.0;
    let (finit, ginit) = (p0.value, p0.slope);
    let gtest = m.c1 * ginit;
    // Hager and Zhang's approximate Wolfe conditions (SIAM J. Optim. 16, 2005): where φ has
    // changed by no more than its round-off, its own decrease cannot be seen, and the
    // sufficient decrease is judged by the slope, which stays accurate. With the curvature
    // condition |φ'(α)| ≤ c2 |φ'(0)| it holds: for a quadratic φ the change is
    // α (φ'(0) + φ'(α)) / 2, a decrease of at least (1 − c2) α |φ'(0)| / 2. Near the minimum
    // of a large finite-element sum, whose value is a sum of 10⁶ terms, the exact test can fail
    // at every trial. The band is relative to |φ(0)|, so it is empty where φ(0) = 0.
    let noise = m.value_noise * finit.abs();
    let mut stpmax = m.alpha_max;
    let stpmin = m.alpha_min;
    let mut stp = alpha0.clamp(stpmin, stpmax);
    let mut brackt = false;
    let mut stage = 1;
    let mut width = stpmax - stpmin;
    let mut width1 = 2.0 * width;
    let (mut stx, mut fx, mut gx) = (0.0, finit, ginit);
    let (mut sty, mut fy, mut gy) = (0.0, finit, ginit);
    let mut stmin = 0.0;
    let mut stmax = stp + XTRAPU * stp;
    for _ in 0..m.max_evaluations {
        let p = phi.eval(stp);
        if !p.finite() {
            // Past a barrier: never try this far again; retreat halfway to the best point.
            stpmax = stp;
            if brackt && sty > stp {
                sty = stp;
            }
            stmax = stmax.min(stp);
            stp = stx + 0.5 * (stp - stx);
            continue;
        }
        let (f, g) = (p.value, p.slope);
        let ftest = finit + stp * gtest;
        if stage == 1 && f <= ftest && g >= 0.0 {
            stage = 2;
        }
        if g.abs() <= m.c2 * (-ginit) && (f <= ftest || (f - finit).abs() <= noise) {
            return (p, true);
        }
        let rounding = brackt && (stp <= stmin || stp >= stmax);
        let narrow = brackt && stmax - stmin <= m.xtol * stmax;
        let at_max = stp == stpmax && f <= ftest && g <= gtest;
        let at_min = stp == stpmin && (f > ftest || g >= gtest);
        if rounding || narrow || at_max || at_min {
            return (p, false);
        }
        if stage == 1 && f <= fx && f > ftest {
            // The modified function ψ(α) = φ(α) − φ(0) − c1 α φ'(0) until a step gives ψ ≤ 0
            // and φ' ≥ 0.
            let (mut fxm, mut fym) = (fx - stx * gtest, fy - sty * gtest);
            let (mut gxm, mut gym) = (gx - gtest, gy - gtest);
            stp = dcstep(
                &mut stx,
                &mut fxm,
                &mut gxm,
                &mut sty,
                &mut fym,
                &mut gym,
                stp,
                f - stp * gtest,
                g - gtest,
                &mut brackt,
                stmin,
                stmax,
            );
            fx = fxm + stx * gtest;
            fy = fym + sty * gtest;
            gx = gxm + gtest;
            gy = gym + gtest;
        } else {
            stp = dcstep(
                &mut stx,
                &mut fx,
                &mut gx,
                &mut sty,
                &mut fy,
                &mut gy,
                stp,
                f,
                g,
                &mut brackt,
                stmin,
                stmax,
            );
        }
        if brackt {
            if (sty - stx).abs() >= 0.66 * width1 {
                stp = stx + 0.5 * (sty - stx);
            }
            width1 = width;
            width = (sty - stx).abs();
            stmin = stx.min(sty);
            stmax = stx.max(sty);
        } else {
            stmin = stp + XTRAPL * (stp - stx);
            stmax = stp + XTRAPU * (stp - stx);
        }
        stp = stp.max(stpmin).min(stpmax);
        if brackt && (stp <= stmin || stp >= stmax || stmax - stmin <= m.xtol * stmax) {
            stp = stx;
        }
        if stp >= stpmax && stpmax < m.alpha_max {
            // Capped by a barrier: stay strictly inside.
            stp = stx + 0.5 * (stpmax - stx);
        }
    }
    (phi.best, false)
}
