//! Line searches on φ(α) = f(x + α d), each trial a fused value-and-slope evaluation.
//!
//! A search returns the point it accepts; the caller keeps the gradient of its last trial, so
//! an accepted point that is the last trial (the usual case) costs no extra evaluation.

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

/// Moré–Thuente search for the strong Wolfe conditions
/// φ(α) ≤ φ(0) + c1 α φ'(0) and |φ'(α)| ≤ c2 |φ'(0)| (MINPACK-2 dcsrch/dcstep, the search the
/// authors' SciPy CG uses with c2 = 0.4). Trials at +∞ halve the step toward the best point and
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
        }
    }
}

/// Hager–Zhang search (CG_DESCENT, 2005/2006): accepts the Wolfe conditions or the approximate
/// Wolfe conditions (2δ − 1) φ'(0) ≥ φ'(α) ≥ σ φ'(0) with φ(α) ≤ φ(0) + ε|φ(0)|, which stay
/// testable near a minimiser where the Armijo test drowns in round-off. Secant² steps with
/// bisection safeguards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HagerZhang {
    pub delta: f64,
    pub sigma: f64,
    pub epsilon: f64,
    pub theta: f64,
    pub gamma: f64,
    /// Expansion factor of the bracketing phase.
    pub rho: f64,
    pub max_evaluations: usize,
}

impl Default for HagerZhang {
    fn default() -> Self {
        Self {
            delta: 0.1,
            sigma: 0.9,
            epsilon: 1e-6,
            theta: 0.5,
            gamma: 0.66,
            rho: 5.0,
            max_evaluations: 50,
        }
    }
}

/// Backtracking to the Armijo condition φ(α) ≤ φ(0) + c1 α φ'(0), each step shrunk by the
/// minimiser of the quadratic through φ(0), φ'(0), φ(α), kept within [0.1, 0.5] of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backtracking {
    pub c1: f64,
    pub max_evaluations: usize,
}

impl Default for Backtracking {
    fn default() -> Self {
        Self {
            c1: 1e-4,
            max_evaluations: 50,
        }
    }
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
                LineSearch::MoreThuente(m) => more_thuente(m, &mut counted, phi0, alpha0),
                LineSearch::HagerZhang(h) => hager_zhang(h, &mut counted, phi0, alpha0),
                LineSearch::Backtracking(b) => backtracking(b, &mut counted, phi0, alpha0),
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

struct Counted<'a> {
    phi: &'a mut dyn FnMut(f64) -> LinePoint,
    evaluations: usize,
    /// Lowest finite trial so far (starts at φ(0)).
    best: LinePoint,
}

impl Counted<'_> {
    fn eval(&mut self, alpha: f64) -> LinePoint {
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

fn backtracking(
    b: &Backtracking,
    phi: &mut Counted,
    p0: LinePoint,
    alpha0: f64,
) -> (LinePoint, bool) {
    let mut alpha = alpha0;
    for _ in 0..b.max_evaluations {
        let p = phi.eval(alpha);
        if p.value <= p0.value + b.c1 * alpha * p0.slope {
            return (p, true);
        }
        let shrink = if p.value.is_finite() {
            // Minimiser of q(t) = φ0 + φ0' t + (φ(α) − φ0 − φ0' α) t²/α².
            let curvature = p.value - p0.value - p0.slope * alpha;
            (-p0.slope * alpha / (2.0 * curvature)).clamp(0.1, 0.5)
        } else {
            0.1
        };
        alpha *= shrink;
    }
    (phi.best, false)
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
        let theta = 3.0 * (*fx - fp) / (stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * ((theta / s).powi(2) - (*dx / s) * (dp / s)).max(0.0).sqrt();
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
        let theta = 3.0 * (*fx - fp) / (stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * ((theta / s).powi(2) - (*dx / s) * (dp / s)).max(0.0).sqrt();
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
        let theta = 3.0 * (*fx - fp) / (stp - *stx) + *dx + dp;
        let s = theta.abs().max(dx.abs()).max(dp.abs());
        let mut gamma = s * ((theta / s).powi(2) - (*dx / s) * (dp / s)).max(0.0).sqrt();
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
            let theta = 3.0 * (fp - *fy) / (*sty - stp) + *dy + dp;
            let s = theta.abs().max(dy.abs()).max(dp.abs());
            let mut gamma = s * ((theta / s).powi(2) - (*dy / s) * (dp / s)).max(0.0).sqrt();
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

fn more_thuente(
    m: &MoreThuente,
    phi: &mut Counted,
    p0: LinePoint,
    alpha0: f64,
) -> (LinePoint, bool) {
    const XTRAPL: f64 = 1.1;
    const XTRAPU: f64 = 4.0;
    let (finit, ginit) = (p0.value, p0.slope);
    let gtest = m.c1 * ginit;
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
        if f <= ftest && g.abs() <= m.c2 * (-ginit) {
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

fn hager_zhang(h: &HagerZhang, phi: &mut Counted, p0: LinePoint, alpha0: f64) -> (LinePoint, bool) {
    let fmax = p0.value + h.epsilon * p0.value.abs();
    let wolfe = |p: &LinePoint| {
        p.finite()
            && p.value - p0.value <= h.delta * p.alpha * p0.slope
            && p.slope >= h.sigma * p0.slope
    };
    let approx = |p: &LinePoint| {
        p.finite()
            && (2.0 * h.delta - 1.0) * p0.slope >= p.slope
            && p.slope >= h.sigma * p0.slope
            && p.value <= fmax
    };
    let accept = |p: &LinePoint| wolfe(p) || approx(p);
    // Each helper returns Err(point) when a trial is accepted, to unwind to the caller.
    type Step<T> = Result<T, LinePoint>;
    let eval = |phi: &mut Counted, alpha: f64| -> Step<LinePoint> {
        let p = phi.eval(alpha);
        if accept(&p) { Err(p) } else { Ok(p) }
    };
    let budget = h.max_evaluations;
    // U3: [a, b] with b too high (or beyond a barrier): shrink toward a until a slope ≥ 0 is
    // found below fmax.
    let u3 = |phi: &mut Counted,
              mut a: LinePoint,
              mut b: LinePoint|
     -> Step<Option<(LinePoint, LinePoint)>> {
        while phi.evaluations < budget {
            let d = eval(phi, (1.0 - h.theta) * a.alpha + h.theta * b.alpha)?;
            if d.finite() && d.slope >= 0.0 {
                return Ok(Some((a, d)));
            }
            if d.finite() && d.value <= fmax {
                a = d;
            } else {
                b = d;
            }
        }
        Ok(None)
    };
    let update = |phi: &mut Counted,
                  a: LinePoint,
                  b: LinePoint,
                  c: f64|
     -> Step<Option<(LinePoint, LinePoint)>> {
        if !(c > a.alpha && c < b.alpha) {
            return Ok(Some((a, b)));
        }
        let p = eval(phi, c)?;
        if p.finite() && p.slope >= 0.0 {
            Ok(Some((a, p)))
        } else if p.finite() && p.value <= fmax {
            Ok(Some((p, b)))
        } else {
            u3(phi, a, p)
        }
    };
    let secant = |a: &LinePoint, b: &LinePoint| {
        (a.alpha * b.slope - b.alpha * a.slope) / (b.slope - a.slope)
    };
    let run = |phi: &mut Counted| -> Step<()> {
        // Bracketing.
        let mut a = p0;
        let mut c = eval(phi, alpha0)?;
        let (mut a, mut b) = loop {
            if phi.evaluations >= budget {
                return Ok(());
            }
            if c.finite() && c.slope >= 0.0 {
                break (a, c);
            }
            if !c.finite() || c.value > fmax {
                match u3(phi, a, c)? {
                    Some(ab) => break ab,
                    None => return Ok(()),
                }
            }
            a = c;
            c = eval(phi, h.rho * c.alpha)?;
        };
        while phi.evaluations < budget {
            let width = b.alpha - a.alpha;
            if width <= 1e-16 * b.alpha {
                return Ok(());
            }
            // secant²
            let c = secant(&a, &b);
            let Some((na, nb)) = update(phi, a, b, c)? else {
                return Ok(());
            };
            let (mut na, mut nb) = (na, nb);
            if c == nb.alpha {
                if let Some(r) = update(phi, na, nb, secant(&b, &nb))? {
                    (na, nb) = r;
                }
            } else if c == na.alpha {
                if let Some(r) = update(phi, na, nb, secant(&a, &na))? {
                    (na, nb) = r;
                }
            }
            if nb.alpha - na.alpha > h.gamma * width {
                let Some(r) = update(phi, na, nb, 0.5 * (na.alpha + nb.alpha))? else {
                    return Ok(());
                };
                (na, nb) = r;
            }
            (a, b) = (na, nb);
        }
        Ok(())
    };
    match run(phi) {
        Err(p) => (p, true),
        Ok(()) => (phi.best, false),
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
