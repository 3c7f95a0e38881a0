//! The bulk term ∫_Ω W(I + ∇u): the cell kernels over the packed cell data (J⁻¹, det J, the
//! cell's dofs, reference shape gradients at the quadrature points).
//!
//! Energy + gradient and the Hessian–vector product run [`LANES`] cells at once, one per SIMD
//! lane ([`energy::Lanes`]): the cells' values are gathered lane by lane, then every quadrature
//! point's arithmetic is one vector operation for all of them. Lane by lane the arithmetic is
//! the scalar kernel's, operation for operation, so the results do not depend on how cells are
//! grouped (the tests compare with the scalar kernels bit for bit). A chunk is compiled twice,
//! plain and with AVX2 (picked at run time, where the CPU has it): the same code, the same
//! bits. The cell matrix of the sparse Hessian stays one cell at a time.
//!
//! The kernels are methods reading the functional's packed arrays directly: as free functions
//! taking the arrays they measured slower (docs/perf/from-source.md).

use energy::{LANES, Lanes, Real, StrainEnergy};
use nalgebra::Matrix2;
#[cfg(test)]
use nalgebra::Vector4;

use super::EnergyFunctional;

use crate::dofs::DofRef;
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

/// [`deformation_gradient`] of LANES cells, its entries in `energy::flat` order.
#[inline(always)]
fn deformation_gradient_lanes<const N: usize>(
    u: &[Lanes; 12],
    grads: &[[f64; 2]; 6],
    ji: &[Lanes; 4],
) -> [Lanes; 4] {
    let mut g = [Lanes::splat(0.0); 4];
    for a in 0..N {
        let (ux, uy) = (u[2 * a], u[2 * a + 1]);
        let (gx, gy) = (Lanes::splat(grads[a][0]), Lanes::splat(grads[a][1]));
        g[0] += ux * gx;
        g[1] += ux * gy;
        g[2] += uy * gx;
        g[3] += uy * gy;
    }
    let one = Lanes::splat(1.0);
    [
        one + g[0] * ji[0] + g[1] * ji[2],
        g[0] * ji[1] + g[1] * ji[3],
        g[2] * ji[0] + g[3] * ji[2],
        one + g[2] * ji[1] + g[3] * ji[3],
    ]
}

/// Adds a quadrature point's w P : ∇N_a to the local vectors of LANES cells: with
/// Q = w P J⁻ᵀ, ∂/∂u_{a,i} = Σ_k Q_ik ∂̂_k N_a (P a stress, or dP for H v).
#[inline(always)]
fn add_stress_lanes<const N: usize>(
    out: &mut [Lanes; 12],
    wq: Lanes,
    p: &[Lanes; 4],
    ji: &[Lanes; 4],
    grads: &[[f64; 2]; 6],
) {
    let q00 = wq * (p[0] * ji[0] + p[1] * ji[1]);
    let q01 = wq * (p[0] * ji[2] + p[1] * ji[3]);
    let q10 = wq * (p[2] * ji[0] + p[3] * ji[1]);
    let q11 = wq * (p[2] * ji[2] + p[3] * ji[3]);
    for a in 0..N {
        let (gx, gy) = (Lanes::splat(grads[a][0]), Lanes::splat(grads[a][1]));
        out[2 * a] += q00 * gx + q01 * gy;
        out[2 * a + 1] += q10 * gx + q11 * gy;
    }
}

/// J⁻¹ and det J of LANES cells, read at each quadrature point.
struct LaneGeometry<'a> {
    jinv: [&'a [[f64; 4]]; LANES],
    det: [&'a [f64]; LANES],
    stride: [usize; LANES],
}

impl LaneGeometry<'_> {
    #[inline(always)]
    fn at(&self, q: usize) -> ([Lanes; 4], Lanes) {
        let mut ji = [Lanes::splat(0.0); 4];
        let mut det = Lanes::splat(0.0);
        for l in 0..LANES {
            let p = q * self.stride[l];
            for (k, jk) in ji.iter_mut().enumerate() {
                jk.0[l] = self.jinv[l][p][k];
            }
            det.0[l] = self.det[l][p];
        }
        (ji, det)
    }
}

/// The cells of group `g` of a chunk of `len` cells from `first`: LANES consecutive cells,
/// the last group padded by repeating its last cell (whose copies are computed and dropped).
#[inline(always)]
fn group_cells(first: usize, len: usize, g: usize) -> [usize; LANES] {
    let mut cells = [0; LANES];
    for (l, c) in cells.iter_mut().enumerate() {
        *c = first + (g * LANES + l).min(len - 1);
    }
    cells
}

/// Whether this CPU runs the AVX2 build of the chunk kernels (it also checks that the OS
/// saves the AVX registers).
#[cfg(target_arch = "x86_64")]
#[inline]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// Runs `group` over the LANES-cell groups of the `out.len() / 2N` cells from `first` (see
/// [`group_cells`]): each group's local vectors into `out`, its energies summed in cell order
/// (the padding copies dropped).
#[inline(always)]
fn over_lane_groups<const N: usize>(
    first: usize,
    out: &mut [f64],
    group: impl Fn(&[usize; LANES]) -> (Lanes, [Lanes; 12]),
) -> f64 {
    let m = 2 * N;
    let len = out.len() / m;
    let mut sum = 0.0;
    for (g, block) in out.chunks_mut(LANES * m).enumerate() {
        let (energy, local) = group(&group_cells(first, len, g));
        for (l, cell_out) in block.chunks_mut(m).enumerate() {
            sum += energy.0[l];
            for (o, lk) in cell_out.iter_mut().zip(&local) {
                *o = lk.0[l];
            }
        }
    }
    sum
}

/// [`over_lane_groups`] compiled with AVX2. A `group` closure must be `#[inline(always)]`:
/// otherwise the kernel it calls is compiled outside this build, and runs slower
/// (docs/perf/from-source.md).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn over_lane_groups_avx2<const N: usize, G: Fn(&[usize; LANES]) -> (Lanes, [Lanes; 12])>(
    first: usize,
    out: &mut [f64],
    group: G,
) -> f64 {
    over_lane_groups::<N>(first, out, group)
}

/// [`over_lane_groups`] in the AVX2 build where the CPU has it, the plain one elsewhere.
#[inline(always)]
fn over_lane_groups_dispatched<const N: usize, G: Fn(&[usize; LANES]) -> (Lanes, [Lanes; 12])>(
    first: usize,
    out: &mut [f64],
    group: G,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above), the only requirement of the
        // target-feature function; it is the same safe code as the plain build.
        return unsafe { over_lane_groups_avx2::<N, G>(first, out, group) };
    }
    over_lane_groups::<N>(first, out, group)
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
    /// +∞ as soon as a quadrature point is beyond the density's barrier. The one-cell
    /// reference the lane kernels are tested against.
    #[cfg(test)]
    fn bulk_kernel<const N: usize>(&self, x: &[f64], cell: usize, out: &mut [f64]) -> f64 {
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

    /// `value(d)` for each dof d of LANES cells: their nodal values, lane by lane.
    #[inline(always)]
    fn gather_lanes<const N: usize>(
        &self,
        cells: &[usize; LANES],
        value: impl Fn(DofRef) -> f64,
    ) -> [Lanes; 12] {
        let mut u = [Lanes::splat(0.0); 12];
        for (l, &cell) in cells.iter().enumerate() {
            for (k, &d) in self.cell_dofs.of_cell::<N>(cell).iter().enumerate() {
                u[k].0[l] = value(d);
            }
        }
        u
    }

    #[inline(always)]
    fn lane_geometry(&self, cells: &[usize; LANES]) -> LaneGeometry<'_> {
        let first = self.cells.at_points(cells[0]);
        let mut g = LaneGeometry {
            jinv: [first.0; LANES],
            det: [first.1; LANES],
            stride: [first.2; LANES],
        };
        for l in 1..LANES {
            (g.jinv[l], g.det[l], g.stride[l]) = self.cells.at_points(cells[l]);
        }
        g
    }

    /// [`Self::bulk_kernel`] of LANES cells: their energies (+∞ in a lane beyond the barrier,
    /// whose gradient is then meaningless) and local gradients.
    #[inline(always)]
    fn bulk_lanes<const N: usize>(
        &self,
        x: &[f64],
        cells: &[usize; LANES],
    ) -> (Lanes, [Lanes; 12]) {
        let u = self.gather_lanes::<N>(cells, |d| self.dofs.value(x, d));
        let geometry = self.lane_geometry(cells);
        let mut grad = [Lanes::splat(0.0); 12];
        let mut energy = Lanes::splat(0.0);
        for (q, grads) in self.quadrature.grads.iter().enumerate() {
            let (ji, det) = geometry.at(q);
            let f = deformation_gradient_lanes::<N>(&u, grads, &ji);
            // W is +∞ behind the barrier and wq > 0, so such a lane's energy stays +∞.
            let (w, p) = self.density.energy_and_stress_lanes(&f);
            let wq = Lanes::splat(self.quadrature.weights[q]) * det;
            energy += wq * w;
            add_stress_lanes::<N>(&mut grad, wq, &p, &ji, grads);
        }
        (energy, grad)
    }

    /// [`Self::bulk_hv_kernel`] of LANES cells.
    #[inline(always)]
    fn bulk_hv_lanes<const N: usize>(
        &self,
        x: &[f64],
        v: &[f64],
        cells: &[usize; LANES],
    ) -> [Lanes; 12] {
        let u = self.gather_lanes::<N>(cells, |d| self.dofs.value(x, d));
        let dv = self.gather_lanes::<N>(cells, |d| d.free().map_or(0.0, |i| v[i]));
        let geometry = self.lane_geometry(cells);
        let mut hv = [Lanes::splat(0.0); 12];
        let one = Lanes::splat(1.0);
        for (q, grads) in self.quadrature.grads.iter().enumerate() {
            let (ji, det) = geometry.at(q);
            let f = deformation_gradient_lanes::<N>(&u, grads, &ji);
            let (_, _, t) = self.density.energy_stress_tangent_lanes(&f);
            let mut df = deformation_gradient_lanes::<N>(&dv, grads, &ji);
            df[0] -= one;
            df[3] -= one;
            // dP = T dF, summed column by column as nalgebra's matrix–vector product does.
            let mut dp = [Lanes::splat(0.0); 4];
            for (r, d) in dp.iter_mut().enumerate() {
                *d = t[4 * r] * df[0];
                for c in 1..4 {
                    *d += t[4 * r + c] * df[c];
                }
            }
            let wq = Lanes::splat(self.quadrature.weights[q]) * det;
            add_stress_lanes::<N>(&mut hv, wq, &dp, &ji, grads);
        }
        hv
    }

    /// Energy + local gradient of the `out.len() / 2N` cells from `first`, plain build (the
    /// tests' reference for the dispatched one).
    #[cfg(test)]
    fn bulk_chunk_in<const N: usize>(&self, x: &[f64], first: usize, out: &mut [f64]) -> f64 {
        over_lane_groups::<N>(
            first,
            out,
            #[inline(always)]
            |cells| self.bulk_lanes::<N>(x, cells),
        )
    }

    /// H v's local vectors of the `out.len() / 2N` cells from `first`, plain build.
    #[cfg(test)]
    fn bulk_hv_chunk_in<const N: usize>(
        &self,
        x: &[f64],
        v: &[f64],
        first: usize,
        out: &mut [f64],
    ) {
        over_lane_groups::<N>(
            first,
            out,
            #[inline(always)]
            |cells| (Lanes::splat(0.0), self.bulk_hv_lanes::<N>(x, v, cells)),
        );
    }

    /// Energy + local gradient of a chunk of cells: the local gradients into `out`, the
    /// energies summed in cell order; in the AVX2 build where the CPU has it.
    pub(super) fn bulk_chunk<const N: usize>(
        &self,
        x: &[f64],
        first: usize,
        out: &mut [f64],
    ) -> f64 {
        over_lane_groups_dispatched::<N, _>(
            first,
            out,
            #[inline(always)]
            |cells| self.bulk_lanes::<N>(x, cells),
        )
    }

    /// H v's local vectors of a chunk of cells, as [`Self::bulk_chunk`].
    pub(super) fn bulk_hv_chunk<const N: usize>(
        &self,
        x: &[f64],
        v: &[f64],
        first: usize,
        out: &mut [f64],
    ) {
        over_lane_groups_dispatched::<N, _>(
            first,
            out,
            #[inline(always)]
            |cells| (Lanes::splat(0.0), self.bulk_hv_lanes::<N>(x, v, cells)),
        );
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
    /// `out` (2N entries). The one-cell reference of [`Self::bulk_hv_lanes`].
    #[cfg(test)]
    fn bulk_hv_kernel<const N: usize>(&self, x: &[f64], v: &[f64], cell: usize, out: &mut [f64]) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        BoundaryTag, DofMap, Geometry, Load, MeshSizing, ParticleModel, ParticleSet, Space,
        mesh_geometry,
    };

    /// A pair of holes in a disk, the outer boundary held: straight cells and (for curved P2)
    /// isoparametric ones in the same lane groups, prescribed and free dofs in one cell.
    fn functional(
        degree: Degree,
        curved: bool,
        h: f64,
    ) -> (EnergyFunctional<energy::FibreDensity>, Vec<f64>) {
        let g = Geometry::disk_with_pair(8.0, 3.0, [1.0, 1.2]);
        let mesh = mesh_geometry(&g, &MeshSizing::uniform(h)).unwrap();
        let space = if curved {
            Space::curved(&mesh, degree, &g)
        } else {
            Space::new(&mesh, degree)
        };
        // Moderate strain, |∇u| up to about 0.3, and the same on the held outer boundary.
        let wavy = |p: [f64; 2]| {
            [
                0.3 * (0.9 * p[0]).sin() * (0.4 * p[1]).cos(),
                -0.25 * (0.6 * p[1]).sin(),
            ]
        };
        let mut dofs = DofMap::all_free(&space);
        dofs.fix_nodes(&space, &space.nodes_on(&mesh, BoundaryTag::Outer), wavy);
        let set = ParticleSet::on_holes(&g.holes, ParticleModel::StiffParticle, 10.0, false);
        let f = EnergyFunctional::builder(&mesh, &space, energy::presets::bistable())
            .dofs(dofs)
            .quadrature_degree(3)
            .particles(set, Load::contraction(vec![0.3, 0.2]))
            .build()
            .unwrap();
        let u: Vec<f64> = space.nodes.iter().flat_map(|&p| wavy(p)).collect();
        let x = f.unknowns(&u);
        (f, x)
    }

    /// The lane kernels (grouped from cell `first`, the last group padded) against the
    /// one-cell kernels, bit for bit: energies, the chunk's sum, gradients of finite cells and
    /// Hessian–vector products. The plain build and the dispatched one (AVX2 here when the CPU
    /// has it) both.
    fn check_lanes<const N: usize>(f: &EnergyFunctional<energy::FibreDensity>, x: &[f64]) -> usize {
        let m = 2 * N;
        // A first cell inside a group and a length that leaves a padded last group.
        let first = if (f.n_cells() - 1) % LANES != 0 { 1 } else { 2 };
        let len = f.n_cells() - first;
        let v: Vec<f64> = (0..x.len()).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut sum = 0.0;
        let mut infinite = 0;
        let mut grad = vec![0.0; len * m];
        let mut hv = vec![0.0; len * m];
        for k in 0..len {
            let e = f.bulk_kernel::<N>(x, first + k, &mut grad[k * m..(k + 1) * m]);
            sum += e;
            if !e.is_finite() {
                infinite += 1;
                grad[k * m..(k + 1) * m].fill(f64::NAN);
            }
            f.bulk_hv_kernel::<N>(x, &v, first + k, &mut hv[k * m..(k + 1) * m]);
        }
        #[cfg(target_arch = "x86_64")]
        eprintln!("the dispatched build is the AVX2 one: {}", has_avx2());
        for dispatched in [false, true] {
            let mut out = vec![0.0; len * m];
            let mut hv_out = vec![0.0; len * m];
            let lane_sum = if dispatched {
                f.bulk_hv_chunk::<N>(x, &v, first, &mut hv_out);
                f.bulk_chunk::<N>(x, first, &mut out)
            } else {
                f.bulk_hv_chunk_in::<N>(x, &v, first, &mut hv_out);
                f.bulk_chunk_in::<N>(x, first, &mut out)
            };
            assert_eq!(
                lane_sum.to_bits(),
                sum.to_bits(),
                "sum, dispatched {dispatched}"
            );
            for k in 0..len * m {
                if !grad[k].is_nan() {
                    assert_eq!(out[k].to_bits(), grad[k].to_bits(), "gradient entry {k}");
                }
                // An inverted cell's H v is NaN in both; its neighbours in the group are not.
                if !hv[k].is_nan() {
                    assert_eq!(hv_out[k].to_bits(), hv[k].to_bits(), "H v entry {k}");
                } else {
                    assert!(hv_out[k].is_nan(), "H v entry {k}");
                }
            }
        }
        infinite
    }

    #[test]
    fn lane_kernels_give_the_one_cell_bits() {
        for (degree, curved) in [(Degree::P1, false), (Degree::P2, false), (Degree::P2, true)] {
            let (f, mut x) = functional(degree, curved, 0.8);
            if curved {
                assert!(f.curved_cells() > 0);
            }
            let check = |x: &[f64]| match degree {
                Degree::P1 => check_lanes::<3>(&f, x),
                Degree::P2 => check_lanes::<6>(&f, x),
            };
            assert_eq!(check(&x), 0, "the smooth state is finite");
            // Invert a few cells: their lanes are +∞, their neighbours in the group are not.
            for v in x.iter_mut().skip(7).step_by(97).take(12) {
                *v = -40.0;
            }
            assert!(check(&x) > 0, "some cells are beyond the barrier");
        }
    }

    /// The element pass and the gather over more than two chunks against the one-cell kernels
    /// summed as the driver promises: each chunk's energies in cell order, the chunks in order,
    /// and every unknown's entries in cell order. A wrong chunk offset fails it.
    #[test]
    fn the_element_pass_sums_the_one_cell_kernels_in_cell_order() {
        use crate::assembly::driver::{Parallelism, element_pass, gather_pass};
        let (f, x) = functional(Degree::P2, true, 0.35);
        let (n, stride) = (f.n_cells(), f.cell_dofs.stride);
        let chunk = 1024;
        assert!(n > 2 * chunk, "{n} cells");
        let mut local = [0.0; 12];
        let mut gradient = vec![0.0; f.dofs.n_free];
        let mut energy = 0.0;
        for first in (0..n).step_by(chunk) {
            let mut sum = 0.0;
            for cell in first..(first + chunk).min(n) {
                sum += f.bulk_kernel::<6>(&x, cell, &mut local);
                for (k, d) in f.cell_dofs.of_cell::<6>(cell).iter().enumerate() {
                    if let Some(i) = d.free() {
                        gradient[i] += local[k];
                    }
                }
            }
            energy += sum;
        }
        assert!(energy.is_finite());
        for parallelism in [Parallelism::Serial, Parallelism::Rayon] {
            let mut ws = f.workspace(parallelism);
            let e = element_pass(&mut ws, n, stride, &|c, out| f.bulk_chunk::<6>(&x, c, out));
            let mut g = vec![0.0; f.dofs.n_free];
            gather_pass(&ws, &f.cell_dofs, &mut g);
            assert_eq!(e.to_bits(), energy.to_bits(), "{parallelism:?}");
            for (a, b) in g.iter().zip(&gradient) {
                assert_eq!(a.to_bits(), b.to_bits(), "{parallelism:?}");
            }
        }
    }
}
