//! Energy wells: the local minima of W(λ1, λ2) and their compatibility with the undeformed state.

use nalgebra::{Matrix2, Vector2};
use serde::Serialize;

use crate::density::{StrainEnergy, flat};
use crate::kinematics::rotation;

/// A rank-one connection F − I = a ⊗ n between the identity and F = R·diag(λ1, λ2): the two can
/// sit on either side of a coherent phase boundary with reference normal n.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RankOneConnection {
    /// The deformation gradient F = R diag(λ1, λ2) of the well, rotated so that it is
    /// rank-one connected to I.
    pub f: [[f64; 2]; 2],
    pub a: [f64; 2],
    /// Unit reference normal of the phase boundary.
    pub n: [f64; 2],
}

/// A strict local minimum of W in principal stretches, λ1 ≤ λ2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Well {
    #[serde(rename = "l1")]
    pub lambda1: f64,
    #[serde(rename = "l2")]
    pub lambda2: f64,
    pub energy: f64,
    /// ρ/ρ0 = 1/(λ1λ2).
    pub density_ratio: f64,
    /// λ1 ≤ 1 ≤ λ2 (Supplement eq. S1): rank-one connected to the identity.
    pub compatible: bool,
    pub rank_one: Option<RankOneConnection>,
}

/// The box and resolution of a well search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WellSearch {
    pub lo: f64,
    pub hi: f64,
    /// Grid points per axis for the coarse scan before Newton refinement.
    pub grid: usize,
}

impl Default for WellSearch {
    /// 0.05 ≤ λ ≤ 2 on a 240-point grid (spacing 0.008).
    fn default() -> Self {
        Self {
            lo: 0.05,
            hi: 2.0,
            grid: 240,
        }
    }
}

/// Compatibility tolerance on λ1 ≤ 1 ≤ λ2, so that the identity well (1, 1) found to round-off
/// counts as compatible with itself.
const COMPAT_TOL: f64 = 1e-9;

/// The rank-one connection of diag(λ1, λ2) to I, when λ1 ≤ 1 ≤ λ2.
///
/// The interface direction m must be unstretched, |U m| = 1, which gives
/// cos²ψ = (λ2² − 1)/(λ2² − λ1²) for m = (cos ψ, sin ψ); R rotates U m back onto m, so
/// (RU − I) m = 0 and RU − I = a ⊗ n with n ⊥ m, a = (RU − I) n.
pub fn rank_one_connection(l1: f64, l2: f64) -> Option<RankOneConnection> {
    if !(l1 <= 1.0 + COMPAT_TOL && l2 >= 1.0 - COMPAT_TOL) {
        return None;
    }
    let u = Matrix2::new(l1, 0.0, 0.0, l2);
    let span = l2 * l2 - l1 * l1;
    let cos2 = if span.abs() < 1e-14 {
        1.0
    } else {
        ((l2 * l2 - 1.0) / span).clamp(0.0, 1.0)
    };
    let m = Vector2::new(cos2.sqrt(), (1.0 - cos2).sqrt());
    let um = u * m;
    let r = rotation(m[1].atan2(m[0]) - um[1].atan2(um[0]));
    let f = r * u;
    let n = Vector2::new(-m[1], m[0]);
    let a = (f - Matrix2::identity()) * n;
    Some(RankOneConnection {
        f: [[f[(0, 0)], f[(0, 1)]], [f[(1, 0)], f[(1, 1)]]],
        a: [a[0], a[1]],
        n: [n[0], n[1]],
    })
}

/// (W, ∇W, ∇²W) in principal stretches, read off the stress and tangent at diag(λ1, λ2).
fn principal_derivatives<S: StrainEnergy + ?Sized>(
    s: &S,
    x: &Vector2<f64>,
) -> (f64, Vector2<f64>, Matrix2<f64>) {
    let (w, p, t) = s.energy_stress_tangent(&Matrix2::new(x[0], 0.0, 0.0, x[1]));
    let (a, b) = (flat(0, 0), flat(1, 1));
    (
        w,
        Vector2::new(p[(0, 0)], p[(1, 1)]),
        Matrix2::new(t[(a, a)], t[(a, b)], t[(b, a)], t[(b, b)]),
    )
}

/// Damped Newton on W(λ1, λ2) from `x`; gradient steps where the Hessian is not positive
/// definite. Returns the point where ‖∇W‖ stops decreasing.
fn newton_refine<S: StrainEnergy + ?Sized>(s: &S, mut x: Vector2<f64>) -> Vector2<f64> {
    for _ in 0..200 {
        let (w, g, h) = principal_derivatives(s, &x);
        if g.norm() < 1e-13 * (1.0 + w.abs()) {
            break;
        }
        let dir = match h.cholesky() {
            Some(c) => -c.solve(&g),
            None => -g,
        };
        let slope = g.dot(&dir);
        let mut t = 1.0;
        let mut moved = false;
        for _ in 0..60 {
            let y = x + dir * t;
            if y.iter().all(|&v| v > 0.0) {
                let wy = crate::density::principal_energy(s, y[0], y[1]);
                if wy <= w + 1e-4 * t * slope {
                    x = y;
                    moved = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    x
}

/// Every distinct strict local minimum of W(λ1, λ2) in the box, λ1 ≤ λ2, sorted by λ1.
///
/// A grid scan finds the discrete local minima; each is refined by Newton's method and kept
/// when its gradient vanishes, its Hessian is positive definite and it lies inside the box.
pub fn find_wells<S: StrainEnergy + ?Sized>(s: &S, search: &WellSearch) -> Vec<Well> {
    let n = search.grid.max(8);
    let step = (search.hi - search.lo) / (n - 1) as f64;
    let at = |i: usize| search.lo + step * i as f64;
    let values: Vec<f64> = (0..n * n)
        .map(|k| crate::density::principal_energy(s, at(k / n), at(k % n)))
        .collect();
    let v = |i: usize, j: usize| values[i * n + j];
    let mut wells: Vec<Well> = Vec::new();
    for i in 1..n - 1 {
        for j in i..n - 1 {
            let c = v(i, j);
            // Plateau tie-break: strictly below earlier neighbours, not above later ones.
            let is_min = (-1i64..=1).all(|di| {
                (-1i64..=1).all(|dj| {
                    let (a, b) = ((i as i64 + di) as usize, (j as i64 + dj) as usize);
                    let earlier = (di, dj) < (0, 0);
                    (di == 0 && dj == 0) || if earlier { c < v(a, b) } else { c <= v(a, b) }
                })
            });
            if !is_min || !c.is_finite() {
                continue;
            }
            let x = newton_refine(s, Vector2::new(at(i), at(j)));
            let (w, g, h) = principal_derivatives(s, &x);
            let (l1, l2) = (x[0].min(x[1]), x[0].max(x[1]));
            let inside = l1 >= search.lo && l2 <= search.hi;
            let stationary = g.norm() < 1e-8 * (1.0 + w.abs());
            if !(inside && stationary && h.cholesky().is_some()) {
                continue;
            }
            if wells
                .iter()
                .any(|o| (o.lambda1 - l1).abs() + (o.lambda2 - l2).abs() < 1e-6)
            {
                continue;
            }
            let rank_one = rank_one_connection(l1, l2);
            wells.push(Well {
                lambda1: l1,
                lambda2: l2,
                energy: w,
                density_ratio: 1.0 / (l1 * l2),
                compatible: rank_one.is_some(),
                rank_one,
            });
        }
    }
    wells.sort_by(|a, b| a.lambda1.total_cmp(&b.lambda1));
    wells
}
