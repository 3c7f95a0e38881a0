//! Strong ellipticity: the Knowles–Sternberg conditions in principal stretches and a direct
//! check of the acoustic tensor over all directions.

use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

use crate::density::{StrainEnergy, Tangent, flat};

/// The principal-axis moduli of an isotropic density at F = diag(λ1, λ2) and the
/// Knowles–Sternberg (1976) conditions built from them.
///
/// With W_i = ∂W/∂λi and W_ij = ∂²W/∂λi∂λj, the tangent in principal axes has
/// A_1111 = W_11, A_2222 = W_22, A_1122 = W_12,
/// α = A_1212 = (λ1W_1 − λ2W_2)/(λ1² − λ2²) and β = A_1221 = (λ2W_1 − λ1W_2)/(λ1² − λ2²),
/// so that α + β = (W_1 − W_2)/(λ1 − λ2) and α − β = (W_1 + W_2)/(λ1 + λ2). W is strongly
/// elliptic at (λ1, λ2) if and only if
/// 1. W_11 > 0, 2. W_22 > 0, 3. α > 0,
/// 4. √(W_11 W_22) + W_12 + (W_1 − W_2)/(λ1 − λ2) > 0,
/// 5. √(W_11 W_22) − W_12 + (W_1 + W_2)/(λ1 + λ2) > 0.
///
/// α and β are read from the tangent, which has no 0/0 at λ1 = λ2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnowlesSternberg {
    pub w11: f64,
    pub w22: f64,
    pub w12: f64,
    pub alpha: f64,
    pub beta: f64,
    /// The left-hand sides of conditions 1–5.
    pub margins: [f64; 5],
}

impl KnowlesSternberg {
    pub fn is_elliptic(&self) -> bool {
        self.margins.iter().all(|&m| m > 0.0)
    }
    /// The smallest margin (negative where ellipticity fails).
    pub fn min_margin(&self) -> f64 {
        self.margins.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Knowles–Sternberg conditions at principal stretches (λ1, λ2). `None` where the energy is +∞.
pub fn knowles_sternberg<S: StrainEnergy + ?Sized>(
    s: &S,
    l1: f64,
    l2: f64,
) -> Option<KnowlesSternberg> {
    let (w, _, t) = s.energy_stress_tangent(&Matrix2::new(l1, 0.0, 0.0, l2));
    w.is_finite().then(|| knowles_sternberg_of(&t))
}

/// Knowles–Sternberg conditions from the tangent `t` at F = diag(λ1, λ2).
pub(crate) fn knowles_sternberg_of(t: &Tangent) -> KnowlesSternberg {
    let w11 = t[(flat(0, 0), flat(0, 0))];
    let w22 = t[(flat(1, 1), flat(1, 1))];
    let w12 = t[(flat(0, 0), flat(1, 1))];
    let alpha = t[(flat(0, 1), flat(0, 1))];
    let beta = t[(flat(0, 1), flat(1, 0))];
    let root = (w11.max(0.0) * w22.max(0.0)).sqrt();
    KnowlesSternberg {
        w11,
        w22,
        w12,
        alpha,
        beta,
        margins: [
            w11,
            w22,
            alpha,
            root + w12 + alpha + beta,
            root - w12 + alpha - beta,
        ],
    }
}

/// The acoustic tensor Q(n)_ik = A_ijkl n_j n_l of a tangent.
pub fn acoustic_tensor(t: &Tangent, n: &Vector2<f64>) -> Matrix2<f64> {
    let mut q = Matrix2::zeros();
    for i in 0..2 {
        for k in 0..2 {
            for j in 0..2 {
                for l in 0..2 {
                    q[(i, k)] += t[(flat(i, j), flat(k, l))] * n[j] * n[l];
                }
            }
        }
    }
    q
}

fn min_eigenvalue(q: &Matrix2<f64>) -> f64 {
    let m = 0.5 * (q[(0, 0)] + q[(1, 1)]);
    let d = 0.5 * (q[(0, 0)] - q[(1, 1)]);
    let off = 0.5 * (q[(0, 1)] + q[(1, 0)]);
    m - d.hypot(off)
}

/// min over unit n of the smallest eigenvalue of Q(n) at F, and the angle of the minimising n.
///
/// Q(n(t)) is π-periodic in the angle t; it is scanned at `samples` angles and the best one
/// refined by golden-section search in the neighbouring interval. Strong ellipticity holds at F
/// exactly when the minimum is positive. `None` where the energy is +∞.
pub fn min_acoustic_eigenvalue<S: StrainEnergy + ?Sized>(
    s: &S,
    f: &Matrix2<f64>,
    samples: usize,
) -> Option<(f64, f64)> {
    let (w, _, t) = s.energy_stress_tangent(f);
    if !w.is_finite() {
        return None;
    }
    let g = |a: f64| min_eigenvalue(&acoustic_tensor(&t, &Vector2::new(a.cos(), a.sin())));
    let samples = samples.max(8);
    let h = std::f64::consts::PI / samples as f64;
    let (mut best_a, mut best) = (0.0, f64::INFINITY);
    for k in 0..samples {
        let a = h * k as f64;
        let v = g(a);
        if v < best {
            (best_a, best) = (a, v);
        }
    }
    let (mut lo, mut hi) = (best_a - h, best_a + h);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
    let (mut g1, mut g2) = (g(x1), g(x2));
    for _ in 0..60 {
        if g1 < g2 {
            hi = x2;
            (x2, g2) = (x1, g1);
            x1 = hi - phi * (hi - lo);
            g1 = g(x1);
        } else {
            lo = x1;
            (x1, g1) = (x2, g2);
            x2 = lo + phi * (hi - lo);
            g2 = g(x2);
        }
    }
    let (a, v) = if g1 < g2 { (x1, g1) } else { (x2, g2) };
    let (a, v) = if v < best { (a, v) } else { (best_a, best) };
    Some((v, a.rem_euclid(std::f64::consts::PI)))
}
