//! Uniaxial analysis of λ1 ↦ W(λ1, 1): the stress S1 = ∂W/∂λ1, where its slope is negative
//! (unstable, non-elliptic), its zeros, and the Maxwell (equal-area) construction.

use nalgebra::Matrix2;
use serde::Serialize;

use crate::density::{StrainEnergy, flat};

/// W, S1 = ∂W/∂λ1 and dS1/dλ1 at F = diag(λ1, 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UniaxialPoint {
    pub stretch: f64,
    pub energy: f64,
    pub stress: f64,
    pub slope: f64,
}

pub fn uniaxial_point<S: StrainEnergy + ?Sized>(s: &S, stretch: f64) -> UniaxialPoint {
    let (energy, p, t) = s.energy_stress_tangent(&Matrix2::new(stretch, 0.0, 0.0, 1.0));
    UniaxialPoint {
        stretch,
        energy,
        stress: p[(0, 0)],
        slope: t[(flat(0, 0), flat(0, 0))],
    }
}

/// Two phases coexisting at the Maxwell stress S0: S1(λd) = S1(λu) = S0 and
/// ∫_{λd}^{λu} (S1 − S0) dλ = W(λu, 1) − W(λd, 1) − S0 (λu − λd) = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Maxwell {
    pub stress: f64,
    /// The densified stretch λd.
    pub lambda_d: f64,
    /// The undensified stretch λu > λd.
    pub lambda_u: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UniaxialAnalysis {
    /// Maximal intervals [lo, hi] where dS1/dλ1 < 0.
    pub unstable: Vec<[f64; 2]>,
    /// Stretches where S1 = 0.
    pub zero_stress: Vec<f64>,
    /// The equal-area construction across the unstable interval, when there is exactly one with
    /// stable branches on both sides.
    pub maxwell: Option<Maxwell>,
}

/// Bisection for a sign change of `g` in [a, b] (g(a), g(b) of opposite sign or zero).
fn bisect(g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut ga = g(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let gm = g(m);
        if gm == 0.0 {
            return m;
        }
        if (gm < 0.0) == (ga < 0.0) {
            (a, ga) = (m, gm);
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Sign changes of `g` sampled on `samples` points of [lo, hi], each refined by bisection.
fn roots(g: &dyn Fn(f64) -> f64, lo: f64, hi: f64, samples: usize) -> Vec<f64> {
    let xs: Vec<f64> = (0..samples)
        .map(|k| lo + (hi - lo) * k as f64 / (samples - 1) as f64)
        .collect();
    let gs: Vec<f64> = xs.iter().map(|&x| g(x)).collect();
    let mut out = Vec::new();
    for k in 0..samples - 1 {
        if gs[k] == 0.0 {
            out.push(xs[k]);
        } else if gs[k + 1] != 0.0 && (gs[k] < 0.0) != (gs[k + 1] < 0.0) {
            out.push(bisect(g, xs[k], xs[k + 1]));
        }
    }
    if gs[samples - 1] == 0.0 {
        out.push(hi);
    }
    out
}

/// The uniaxial scan range of the reports and analyses: λ1 in (0.05, 1.5].
pub const UNIAXIAL_RANGE: (f64, f64) = (0.05, 1.5);
/// Scan points over [`UNIAXIAL_RANGE`].
pub const UNIAXIAL_SAMPLES: usize = 2000;

/// [`analyse_uniaxial`] over [`UNIAXIAL_RANGE`] with [`UNIAXIAL_SAMPLES`] points.
pub fn standard_uniaxial_analysis<S: StrainEnergy + ?Sized>(s: &S) -> UniaxialAnalysis {
    analyse_uniaxial(s, UNIAXIAL_RANGE.0, UNIAXIAL_RANGE.1, UNIAXIAL_SAMPLES)
}

/// Analyses S1 on lo < λ1 ≤ hi with `samples` scan points.
pub fn analyse_uniaxial<S: StrainEnergy + ?Sized>(
    s: &S,
    lo: f64,
    hi: f64,
    samples: usize,
) -> UniaxialAnalysis {
    let samples = samples.max(16);
    let slope = |l: f64| uniaxial_point(s, l).slope;
    let stress = |l: f64| uniaxial_point(s, l).stress;
    let slope_roots = roots(&slope, lo, hi, samples);
    // Walk the sub-intervals between slope roots and keep those where the slope is negative.
    let mut edges = vec![lo];
    edges.extend(slope_roots.iter().copied());
    edges.push(hi);
    let mut unstable: Vec<[f64; 2]> = Vec::new();
    for w in edges.windows(2) {
        if w[1] - w[0] > 1e-12 && slope(0.5 * (w[0] + w[1])) < 0.0 {
            match unstable.last_mut() {
                Some(last) if (last[1] - w[0]).abs() < 1e-12 => last[1] = w[1],
                _ => unstable.push([w[0], w[1]]),
            }
        }
    }
    let zero_stress = roots(&stress, lo, hi, samples);
    let maxwell = match unstable.as_slice() {
        [[a, b]] if *a > lo && *b < hi => maxwell(s, lo, *a, *b, hi),
        _ => None,
    };
    UniaxialAnalysis {
        unstable,
        zero_stress,
        maxwell,
    }
}

/// Equal-area construction between the spinodal points `top` (local maximum of S1) and
/// `bottom` (local minimum): for S0 in (S1(bottom), S1(top)), λd(S0) lies on the left stable
/// branch in [lo, top], λu(S0) on the right one in [bottom, hi]; the area
/// g(S0) = ∫_{λd}^{λu} (S1 − S0) decreases from positive to negative and is bisected to zero.
fn maxwell<S: StrainEnergy + ?Sized>(
    s: &S,
    lo: f64,
    top: f64,
    bottom: f64,
    hi: f64,
) -> Option<Maxwell> {
    let p = |l: f64| uniaxial_point(s, l);
    let (s_top, s_bottom) = (p(top).stress, p(bottom).stress);
    if s_bottom >= s_top || s_bottom.is_nan() || p(lo).stress > s_bottom || p(hi).stress < s_top {
        return None;
    }
    let branches = |s0: f64| {
        let d = bisect(&|l| p(l).stress - s0, lo, top);
        let u = bisect(&|l| p(l).stress - s0, bottom, hi);
        (d, u)
    };
    let area = |s0: f64| {
        let (d, u) = branches(s0);
        p(u).energy - p(d).energy - s0 * (u - d)
    };
    let stress = bisect(&area, s_bottom, s_top);
    let (lambda_d, lambda_u) = branches(stress);
    Some(Maxwell {
        stress,
        lambda_d,
        lambda_u,
    })
}
