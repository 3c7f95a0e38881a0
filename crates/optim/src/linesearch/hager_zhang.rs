//! Hager–Zhang: Wolfe or approximate-Wolfe conditions by secant² steps with bisection.

use super::{Counted, LinePoint};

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

pub(super) fn hager_zhang(
    h: &HagerZhang,
    phi: &mut Counted,
    p0: LinePoint,
    alpha0: f64,
) -> (LinePoint, bool) {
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
