//! The bulk term ∫_Ω W(I + ∇u): the cell kernels over the packed cell data (J⁻¹, det J, the
//! cell's dofs, reference shape gradients at the quadrature points).
//!
//! The kernels are methods reading the functional's packed arrays directly: measured with
//! `cargo bench -p fem` on this machine, the same kernels as free functions taking the arrays
//! as arguments ran 4–6 % slower (the compiler inlines them differently into the element loop).

use energy::StrainEnergy;
use nalgebra::{Matrix2, Vector4};

use super::EnergyFunctional;

use crate::quadrature::triangle_rule;
use crate::space::Degree;

/// Weights, reference points and reference shape gradients of the bulk rule.
pub(crate) struct BulkQuadrature {
    pub weights: Vec<f64>,
    pub points: Vec<[f64; 2]>,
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
            points: rule.points,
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

impl<S: StrainEnergy> EnergyFunctional<S> {
    /// Nodal displacements of one cell with N nodes at x (components interleaved).
    #[inline]
    pub(super) fn cell_values<const N: usize>(&self, x: &[f64], cell: usize) -> [f64; 12] {
        let mut u = [0.0; 12];
        for (k, &d) in self.cell_dofs.of_cell::<N>(cell).iter().enumerate() {
            u[k] = self.dofs.value(x, d);
        }
        u
    }

    /// Energy of one cell with N nodes at x; its local gradient goes into `out` (2N entries).
    /// +∞ as soon as a quadrature point is beyond the density's barrier.
    #[inline]
    pub(super) fn bulk_kernel<const N: usize>(
        &self,
        x: &[f64],
        cell: usize,
        out: &mut [f64],
    ) -> f64 {
        let u = self.cell_values::<N>(x, cell);
        let (jis, dets, stride) = self.cells.at_points(cell);
        let mut grad = [0.0; 12];
        let mut energy = 0.0;
        for (q, grads) in self.quadrature.grads.iter().enumerate() {
            let (ji, det) = (&jis[q * stride], dets[q * stride]);
            let f = deformation_gradient::<N>(&u, grads, ji);
            let (w, p) = self.density.energy_and_stress(&f);
            if !w.is_finite() {
                return f64::INFINITY;
            }
            let wq = self.quadrature.weights[q] * det;
            energy += wq * w;
            // Q = w P J⁻ᵀ, then ∂/∂u_{a,i} = Σ_k Q_ik ∂̂_k N_a.
            let q00 = wq * (p[(0, 0)] * ji[0] + p[(0, 1)] * ji[1]);
            let q01 = wq * (p[(0, 0)] * ji[2] + p[(0, 1)] * ji[3]);
            let q10 = wq * (p[(1, 0)] * ji[0] + p[(1, 1)] * ji[1]);
            let q11 = wq * (p[(1, 0)] * ji[2] + p[(1, 1)] * ji[3]);
            for a in 0..N {
                let (gx, gy) = (grads[a][0], grads[a][1]);
                grad[2 * a] += q00 * gx + q01 * gy;
                grad[2 * a + 1] += q10 * gx + q11 * gy;
            }
        }
        out[..2 * N].copy_from_slice(&grad[..2 * N]);
        energy
    }

    /// The cell matrix of one cell with N nodes at x: the second derivatives of the cell's
    /// energy by its 2N nodal displacements, row-major (2N × 2N) in `out`. One tangent per
    /// quadrature point, where the Hessian–vector kernel would need one per column.
    #[inline]
    pub(super) fn bulk_matrix_kernel<const N: usize>(
        &self,
        x: &[f64],
        cell: usize,
        out: &mut [f64; 144],
    ) {
        let m = 2 * N;
        let u = self.cell_values::<N>(x, cell);
        let (jis, dets, stride) = self.cells.at_points(cell);
        out[..m * m].fill(0.0);
        for (q, grads) in self.quadrature.grads.iter().enumerate() {
            let (ji, det) = (&jis[q * stride], dets[q * stride]);
            let f = deformation_gradient::<N>(&u, grads, ji);
            let (_, _, t) = self.density.energy_stress_tangent(&f);
            let wq = self.quadrature.weights[q] * det;
            // Physical shape gradients ∇N_a = J⁻ᵀ ∇̂N_a.
            let mut d = [[0.0; 2]; 6];
            for a in 0..N {
                let (gx, gy) = (grads[a][0], grads[a][1]);
                d[a] = [gx * ji[0] + gy * ji[2], gx * ji[1] + gy * ji[3]];
            }
            // Column (b, j): dF = e_j ⊗ ∇N_b, dP = T : dF, then row (a, i) is w dP_i · ∇N_a.
            for b in 0..N {
                for j in 0..2 {
                    let col = 2 * b + j;
                    let mut dp = [0.0; 4];
                    for (r, p) in dp.iter_mut().enumerate() {
                        *p = wq * (t[(r, 2 * j)] * d[b][0] + t[(r, 2 * j + 1)] * d[b][1]);
                    }
                    for a in 0..N {
                        out[2 * a * m + col] += d[a][0] * dp[0] + d[a][1] * dp[1];
                        out[(2 * a + 1) * m + col] += d[a][0] * dp[2] + d[a][1] * dp[3];
                    }
                }
            }
        }
    }

    /// The local Hessian–vector product of one cell with N nodes at x applied to v, into
    /// `out` (2N entries).
    #[inline]
    pub(super) fn bulk_hv_kernel<const N: usize>(
        &self,
        x: &[f64],
        v: &[f64],
        cell: usize,
        out: &mut [f64],
    ) {
        let dofs = self.cell_dofs.of_cell::<N>(cell);
        let u = self.cell_values::<N>(x, cell);
        let mut dv = [0.0; 12];
        for (k, &d) in dofs.iter().enumerate() {
            dv[k] = d.free().map_or(0.0, |i| v[i]);
        }
        let (jis, dets, stride) = self.cells.at_points(cell);
        let mut hv = [0.0; 12];
        for (q, grads) in self.quadrature.grads.iter().enumerate() {
            let (ji, det) = (&jis[q * stride], dets[q * stride]);
            let f = deformation_gradient::<N>(&u, grads, ji);
            let (_, _, t) = self.density.energy_stress_tangent(&f);
            let df = deformation_gradient::<N>(&dv, grads, ji) - Matrix2::identity();
            let dp = t * Vector4::new(df[(0, 0)], df[(0, 1)], df[(1, 0)], df[(1, 1)]);
            let wq = self.quadrature.weights[q] * det;
            let q00 = wq * (dp[0] * ji[0] + dp[1] * ji[1]);
            let q01 = wq * (dp[0] * ji[2] + dp[1] * ji[3]);
            let q10 = wq * (dp[2] * ji[0] + dp[3] * ji[1]);
            let q11 = wq * (dp[2] * ji[2] + dp[3] * ji[3]);
            for a in 0..N {
                let (gx, gy) = (grads[a][0], grads[a][1]);
                hv[2 * a] += q00 * gx + q01 * gy;
                hv[2 * a + 1] += q10 * gx + q11 * gy;
            }
        }
        out[..2 * N].copy_from_slice(&hv[..2 * N]);
    }
}
