//! The bulk term ∫_Ω W(I + ∇u): cell kernels as free functions over the packed cell data
//! (J⁻¹, |det J|, reference shape gradients at the quadrature points).

use energy::StrainEnergy;
use nalgebra::{Matrix2, Vector4};

use crate::quadrature::triangle_rule;
use crate::space::Degree;

/// Weights and reference shape gradients at the quadrature points of the bulk rule.
pub(crate) struct BulkQuadrature {
    pub weights: Vec<f64>,
    pub grads: Vec<[[f64; 2]; 6]>,
}

impl BulkQuadrature {
    /// P1 has constant F and uses one point; P2 the rule of degree `quadrature_degree`.
    pub(crate) fn new(degree: Degree, quadrature_degree: usize) -> Self {
        let rule = match degree {
            Degree::P1 => triangle_rule(1),
            Degree::P2 => triangle_rule(quadrature_degree.max(1)),
        };
        let grads = rule
            .points
            .iter()
            .map(|&p| degree.shape_gradients(p))
            .collect();
        Self {
            weights: rule.weights,
            grads,
        }
    }
}

/// The deformation gradient F = I + G J⁻¹ with G = Σ_a u_a ⊗ ∇̂N_a over the first N nodes.
#[inline]
pub(crate) fn deformation_gradient<const N: usize>(
    u: &[f64; 12],
    grads: &[[f64; 2]; 6],
    ji: &[f64; 4],
) -> Matrix2<f64> {
    let mut g = [0.0; 4];
    for a in 0..N {
        let (ux, uy) = (u[2 * a], u[2 * a + 1]);
        let (gx, gy) = (grads[a][0], grads[a][1]);
        g[0] += ux * gx;
        g[1] += ux * gy;
        g[2] += uy * gx;
        g[3] += uy * gy;
    }
    Matrix2::new(
        1.0 + g[0] * ji[0] + g[1] * ji[2],
        g[0] * ji[1] + g[1] * ji[3],
        g[2] * ji[0] + g[3] * ji[2],
        1.0 + g[2] * ji[1] + g[3] * ji[3],
    )
}

/// Adds Σ_k Q_ik ∂̂_k N_a, Q = w P J⁻ᵀ, to the local vector: the pull-back of a stress-like P.
#[inline]
fn add_weighted_divergence<const N: usize>(
    p: [f64; 4],
    wq: f64,
    ji: &[f64; 4],
    grads: &[[f64; 2]; 6],
    out: &mut [f64; 12],
) {
    let q00 = wq * (p[0] * ji[0] + p[1] * ji[1]);
    let q01 = wq * (p[0] * ji[2] + p[1] * ji[3]);
    let q10 = wq * (p[2] * ji[0] + p[3] * ji[1]);
    let q11 = wq * (p[2] * ji[2] + p[3] * ji[3]);
    for a in 0..N {
        let (gx, gy) = (grads[a][0], grads[a][1]);
        out[2 * a] += q00 * gx + q01 * gy;
        out[2 * a + 1] += q10 * gx + q11 * gy;
    }
}

/// Energy of one cell with nodal displacements `u`; its local gradient goes into `out`
/// (2N entries). +∞ as soon as a quadrature point is beyond the density's barrier.
#[inline]
pub(crate) fn cell_energy_gradient<S: StrainEnergy, const N: usize>(
    density: &S,
    q: &BulkQuadrature,
    ji: &[f64; 4],
    det: f64,
    u: &[f64; 12],
    out: &mut [f64],
) -> f64 {
    let mut grad = [0.0; 12];
    let mut energy = 0.0;
    for (k, grads) in q.grads.iter().enumerate() {
        let f = deformation_gradient::<N>(u, grads, ji);
        let (w, p) = density.energy_and_stress(&f);
        if !w.is_finite() {
            return f64::INFINITY;
        }
        let wq = q.weights[k] * det;
        energy += wq * w;
        add_weighted_divergence::<N>(
            [p[(0, 0)], p[(0, 1)], p[(1, 0)], p[(1, 1)]],
            wq,
            ji,
            grads,
            &mut grad,
        );
    }
    out[..2 * N].copy_from_slice(&grad[..2 * N]);
    energy
}

/// The local Hessian–vector product of one cell at nodal displacements `u` applied to the
/// nodal direction `dv`, into `out` (2N entries).
#[inline]
pub(crate) fn cell_hessian_vector<S: StrainEnergy, const N: usize>(
    density: &S,
    q: &BulkQuadrature,
    ji: &[f64; 4],
    det: f64,
    u: &[f64; 12],
    dv: &[f64; 12],
    out: &mut [f64],
) {
    let mut hv = [0.0; 12];
    for (k, grads) in q.grads.iter().enumerate() {
        let f = deformation_gradient::<N>(u, grads, ji);
        let (_, _, t) = density.energy_stress_tangent(&f);
        let df = deformation_gradient::<N>(dv, grads, ji) - Matrix2::identity();
        let dp = t * Vector4::new(df[(0, 0)], df[(0, 1)], df[(1, 0)], df[(1, 1)]);
        let wq = q.weights[k] * det;
        add_weighted_divergence::<N>([dp[0], dp[1], dp[2], dp[3]], wq, ji, grads, &mut hv);
    }
    out[..2 * N].copy_from_slice(&hv[..2 * N]);
}
