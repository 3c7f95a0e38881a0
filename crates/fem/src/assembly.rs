//! The discrete energy Π(x) = ∫_Ω W(I + ∇u) + Σ_i C_i(u, z_i) over the free unknowns x, with a
//! fused value-and-gradient pass, Hessian–vector products and a sparse Hessian.
//!
//! Element loops run over fixed chunks of cells (in parallel with rayon, or serially); each
//! chunk writes its cells' local gradients into a per-cell buffer and its energy into a
//! per-chunk partial, and a second pass sums every free dof's contributions in a fixed order.
//! Results are therefore bitwise identical whatever the thread count. Nothing is allocated
//! inside the loops; everything a cell needs (J⁻¹, |det J|, dof indices) is precomputed.

use std::sync::Mutex;

use energy::StrainEnergy;
use nalgebra::{Matrix2, Vector4};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{FemError, positive};
use crate::geometry::Point;
use crate::mesh::{BoundaryTag, Mesh};
use crate::quadrature::{line_rule, triangle_rule};
use crate::space::{Degree, DofMap, Space};

/// Cells per chunk of the element loop.
const CHUNK: usize = 1024;

/// How the particle boundary Γ_i is loaded (MODEL.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringModel {
    /// Soft cluster (eq. 2.5): (k/2)(|y − z_i| − (R_i − u0))².
    SoftCluster,
    /// Stiff active particle (eq. 5.5): (k/2)|y − z_i − (1 − u0/R_i)(x − z̄_i)|².
    StiffParticle,
}

/// One particle: hole `hole` of the geometry, its reference centre z̄, radius R and contraction
/// u0 (> 0 contracts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    pub hole: usize,
    pub centre: Point,
    pub radius: f64,
    pub contraction: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Springs {
    pub model: SpringModel,
    pub k: f64,
    pub particles: Vec<Particle>,
    /// Centres z_i are unknowns (appended to x, two per particle) when true, z_i = z̄_i when false.
    pub free_centres: bool,
}

/// Energy parts at a state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyParts {
    pub bulk: f64,
    pub springs: f64,
    /// G_ε (0 when ε = 0).
    pub higher_gradient: f64,
    pub total: f64,
}

/// Sentinel of a fixed dof in a cell's dof list: the dof number is stored as −1 − dof.
#[inline]
fn encode(free: Option<usize>, dof: usize) -> i64 {
    match free {
        Some(k) => k as i64,
        None => -1 - dof as i64,
    }
}

/// G_ε as ½ ε² Σ_i u_iᵀ K u_i with K in CSR over space nodes (see [`crate::dg`]).
struct HigherGradient {
    epsilon2: f64,
    row_start: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
    /// Encoded dofs (free index or fixed) of each node's two components.
    node_dofs: Vec<[i64; 2]>,
}

struct SpringPoint {
    wl: f64,
    n: [f64; 3],
    x: Point,
    y: Point,
}

struct SpringEdge {
    particle: usize,
    /// Encoded dofs of the trace nodes (2 per node, up to 3 nodes).
    dofs: [i64; 6],
    nodes: usize,
    a: Point,
    b: Point,
}

/// The assembled discrete energy over a fixed mesh, space and boundary conditions.
pub struct EnergyFunctional<S> {
    density: S,
    degree: Degree,
    n_cells: usize,
    /// 2·nodes_per_cell encoded dofs per cell.
    cell_dofs: Vec<i64>,
    /// J⁻¹ row-major per cell.
    jinv: Vec<[f64; 4]>,
    /// |det J| per cell (twice the area).
    det: Vec<f64>,
    qp_weights: Vec<f64>,
    /// Reference shape gradients per quadrature point.
    qp_grads: Vec<[[f64; 2]; 6]>,
    fixed_values: Vec<f64>,
    n_free: usize,
    /// For free dof k, its contributions in the cell buffer: gather[gather_start[k]..gather_start[k+1]].
    gather_start: Vec<usize>,
    gather: Vec<u32>,
    springs: Option<(Springs, Vec<SpringEdge>)>,
    higher_gradient: Option<HigherGradient>,
    edge_rule: (Vec<f64>, Vec<f64>),
    parallel: bool,
    scratch: Mutex<Vec<f64>>,
}

impl<S: StrainEnergy> EnergyFunctional<S> {
    /// `quadrature_degree` is the degree of the triangle rule for P2 (P1 has constant F and uses
    /// one point).
    pub fn new(
        mesh: &Mesh,
        space: &Space,
        dofs: &DofMap,
        density: S,
        quadrature_degree: usize,
        springs: Option<Springs>,
    ) -> Result<Self, FemError> {
        dofs.check(space)?;
        let degree = space.degree;
        let npc = degree.nodes_per_cell();
        let stride = 2 * npc;
        let n_cells = mesh.triangles.len();
        let mut cell_dofs = Vec::with_capacity(n_cells * stride);
        for nodes in &space.cell_nodes {
            for &n in nodes.iter().take(npc) {
                for c in 0..2 {
                    let d = 2 * n + c;
                    cell_dofs.push(encode(dofs.free_index[d], d));
                }
            }
        }
        let mut jinv = Vec::with_capacity(n_cells);
        let mut det = Vec::with_capacity(n_cells);
        for t in 0..n_cells {
            let p = mesh.corners(t);
            let j = Matrix2::new(
                p[1][0] - p[0][0],
                p[2][0] - p[0][0],
                p[1][1] - p[0][1],
                p[2][1] - p[0][1],
            );
            let d = j.determinant();
            if !(d > 0.0) {
                return Err(FemError::Space(format!(
                    "cell {t} is degenerate or clockwise (det J = {d})"
                )));
            }
            let ji = j.try_inverse().expect("det > 0");
            jinv.push([ji[(0, 0)], ji[(0, 1)], ji[(1, 0)], ji[(1, 1)]]);
            det.push(d);
        }
        let rule = match degree {
            Degree::P1 => triangle_rule(1),
            Degree::P2 => triangle_rule(quadrature_degree.max(1)),
        };
        let qp_grads = rule
            .points
            .iter()
            .map(|&p| degree.shape_gradients(p))
            .collect();
        // Gather lists in cell order: deterministic sums.
        let mut counts = vec![0usize; dofs.n_free + 1];
        for &d in &cell_dofs {
            if d >= 0 {
                counts[d as usize + 1] += 1;
            }
        }
        for k in 0..dofs.n_free {
            counts[k + 1] += counts[k];
        }
        let gather_start = counts.clone();
        let mut fill = counts;
        let mut gather = vec![0u32; *gather_start.last().unwrap()];
        for (pos, &d) in cell_dofs.iter().enumerate() {
            if d >= 0 {
                let k = d as usize;
                gather[fill[k]] = pos as u32;
                fill[k] += 1;
            }
        }
        let springs = match springs {
            None => None,
            Some(s) => {
                positive("spring stiffness k", s.k)?;
                let mut edges = Vec::new();
                for (pi, part) in s.particles.iter().enumerate() {
                    positive(&format!("particle {pi} radius"), part.radius)?;
                    for (b, e) in mesh.boundary.iter().enumerate() {
                        if e.tag != BoundaryTag::Hole(part.hole) {
                            continue;
                        }
                        let nodes = space.boundary_edge_nodes(mesh, b);
                        let nn = degree.nodes_per_edge();
                        let mut d = [0i64; 6];
                        for a in 0..nn {
                            for c in 0..2 {
                                let g = 2 * nodes[a] + c;
                                d[2 * a + c] = encode(dofs.free_index[g], g);
                            }
                        }
                        edges.push(SpringEdge {
                            particle: pi,
                            dofs: d,
                            nodes: nn,
                            a: mesh.vertices[e.vertices[0]],
                            b: mesh.vertices[e.vertices[1]],
                        });
                    }
                    if !edges.iter().any(|e| e.particle == pi) {
                        return Err(FemError::Space(format!(
                            "particle {pi}: no boundary edge is tagged hole {}",
                            part.hole
                        )));
                    }
                }
                Some((s, edges))
            }
        };
        let lr = line_rule(3);
        Ok(Self {
            density,
            degree,
            n_cells,
            cell_dofs,
            jinv,
            det,
            qp_weights: rule.weights,
            qp_grads,
            fixed_values: dofs.fixed_values.clone(),
            n_free: dofs.n_free,
            gather_start,
            gather,
            springs,
            higher_gradient: None,
            edge_rule: (lr.points.iter().map(|p| p[0]).collect(), lr.weights),
            parallel: true,
            scratch: Mutex::new(Vec::new()),
        })
    }

    /// Adds the higher-gradient term G_ε with interior-penalty parameter `alpha` (MODEL.md §3).
    /// ε = 0 builds nothing; ε > 0 needs P2 (P1 has no element Hessians).
    pub fn with_higher_gradient(
        mut self,
        mesh: &Mesh,
        space: &Space,
        dofs: &DofMap,
        epsilon: f64,
        alpha: f64,
    ) -> Result<Self, FemError> {
        if !(epsilon >= 0.0 && epsilon.is_finite()) {
            return Err(FemError::OutOfRange {
                field: "epsilon".into(),
                value: epsilon,
                allowed: ">= 0",
            });
        }
        if epsilon == 0.0 {
            return Ok(self);
        }
        if space.degree != Degree::P2 {
            return Err(FemError::Space(
                "epsilon > 0 needs P2: the element Hessians of P1 vanish, so P1 cannot carry the higher-gradient term".into(),
            ));
        }
        positive("DG penalty alpha", alpha)?;
        let t = crate::dg::assemble_dg(mesh, space, alpha);
        let n = space.n_nodes();
        let mut row_start = vec![0usize; n + 1];
        for &(r, _, _) in &t {
            row_start[r as usize + 1] += 1;
        }
        for k in 0..n {
            row_start[k + 1] += row_start[k];
        }
        let node_dofs = (0..n)
            .map(|v| {
                [
                    encode(dofs.free_index[2 * v], 2 * v),
                    encode(dofs.free_index[2 * v + 1], 2 * v + 1),
                ]
            })
            .collect();
        self.higher_gradient = Some(HigherGradient {
            epsilon2: epsilon * epsilon,
            row_start,
            cols: t.iter().map(|e| e.1).collect(),
            vals: t.iter().map(|e| e.2).collect(),
            node_dofs,
        });
        Ok(self)
    }

    /// G_ε(x), adding ε² K u to `gradient` (free dofs) when given.
    fn higher_gradient_energy(&self, x: &[f64], mut gradient: Option<&mut [f64]>) -> f64 {
        let Some(hg) = &self.higher_gradient else {
            return 0.0;
        };
        let mut energy = 0.0;
        for r in 0..hg.node_dofs.len() {
            // One pass over row r serves both components: K acts on each alike.
            let mut ku = [0.0; 2];
            for k in hg.row_start[r]..hg.row_start[r + 1] {
                let col = hg.node_dofs[hg.cols[k] as usize];
                ku[0] += hg.vals[k] * self.dof_value(x, col[0]);
                ku[1] += hg.vals[k] * self.dof_value(x, col[1]);
            }
            for c in 0..2 {
                let d = hg.node_dofs[r][c];
                energy += 0.5 * hg.epsilon2 * self.dof_value(x, d) * ku[c];
                if let Some(g) = gradient.as_deref_mut() {
                    if d >= 0 {
                        g[d as usize] += hg.epsilon2 * ku[c];
                    }
                }
            }
        }
        energy
    }

    /// Calls `push(i, j, ε² K_ij)` for every free pair of the higher-gradient term.
    fn higher_gradient_hessian(&self, push: &mut dyn FnMut(usize, usize, f64)) {
        let Some(hg) = &self.higher_gradient else {
            return;
        };
        for r in 0..hg.node_dofs.len() {
            for k in hg.row_start[r]..hg.row_start[r + 1] {
                let col = hg.cols[k] as usize;
                for c in 0..2 {
                    let (di, dj) = (hg.node_dofs[r][c], hg.node_dofs[col][c]);
                    if di >= 0 && dj >= 0 {
                        push(di as usize, dj as usize, hg.epsilon2 * hg.vals[k]);
                    }
                }
            }
        }
    }

    /// Run element loops on the rayon pool (default) or on the calling thread only.
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    pub fn density(&self) -> &S {
        &self.density
    }

    /// Unknowns: free displacement dofs, then two per particle when centres are free.
    pub fn dim(&self) -> usize {
        self.n_free + self.n_centre_unknowns()
    }

    pub fn n_free_displacements(&self) -> usize {
        self.n_free
    }

    fn n_centre_unknowns(&self) -> usize {
        match &self.springs {
            Some((s, _)) if s.free_centres => 2 * s.particles.len(),
            _ => 0,
        }
    }

    pub fn n_cells(&self) -> usize {
        self.n_cells
    }

    fn stride(&self) -> usize {
        2 * self.degree.nodes_per_cell()
    }

    #[inline]
    fn dof_value(&self, x: &[f64], d: i64) -> f64 {
        if d >= 0 {
            x[d as usize]
        } else {
            self.fixed_values[(-1 - d) as usize]
        }
    }

    /// The deformation gradient F = I + G J⁻¹ with G = Σ_a u_a ⊗ ∇̂N_a.
    #[inline]
    fn deformation_gradient<const N: usize>(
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

    /// Energy of one cell and its local gradient (written into `out`, 2N entries).
    #[inline]
    fn cell_kernel<const N: usize>(&self, x: &[f64], cell: usize, out: &mut [f64]) -> f64 {
        let dofs = &self.cell_dofs[cell * 2 * N..(cell + 1) * 2 * N];
        let mut u = [0.0; 12];
        for (k, &d) in dofs.iter().enumerate() {
            u[k] = self.dof_value(x, d);
        }
        let ji = &self.jinv[cell];
        let det = self.det[cell];
        let mut grad = [0.0; 12];
        let mut energy = 0.0;
        for (q, grads) in self.qp_grads.iter().enumerate() {
            let f = Self::deformation_gradient::<N>(&u, grads, ji);
            let (w, p) = self.density.energy_and_stress(&f);
            if !w.is_finite() {
                return f64::INFINITY;
            }
            let wq = self.qp_weights[q] * det;
            energy += wq * w;
            // Q = P J⁻ᵀ, then ∂/∂u_{a,i} = Σ_k Q_ik ∂̂_k N_a.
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

    /// Local Hessian–vector product of one cell at x applied to v.
    #[inline]
    fn cell_hv_kernel<const N: usize>(&self, x: &[f64], v: &[f64], cell: usize, out: &mut [f64]) {
        let dofs = &self.cell_dofs[cell * 2 * N..(cell + 1) * 2 * N];
        let mut u = [0.0; 12];
        let mut dv = [0.0; 12];
        for (k, &d) in dofs.iter().enumerate() {
            u[k] = self.dof_value(x, d);
            dv[k] = if d >= 0 { v[d as usize] } else { 0.0 };
        }
        let ji = &self.jinv[cell];
        let det = self.det[cell];
        let mut hv = [0.0; 12];
        for (q, grads) in self.qp_grads.iter().enumerate() {
            let f = Self::deformation_gradient::<N>(&u, grads, ji);
            let (_, _, t) = self.density.energy_stress_tangent(&f);
            let df = Self::deformation_gradient::<N>(&dv, grads, ji) - Matrix2::identity();
            let dp = t * Vector4::new(df[(0, 0)], df[(0, 1)], df[(1, 0)], df[(1, 1)]);
            let wq = self.qp_weights[q] * det;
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

    /// Runs `kernel` over every cell into the cell buffer; returns the chunk-ordered sum of the
    /// values it returns.
    fn element_pass(
        &self,
        buffer: &mut Vec<f64>,
        kernel: &(dyn Fn(usize, &mut [f64]) -> f64 + Sync),
    ) -> f64 {
        let stride = self.stride();
        buffer.resize(self.n_cells * stride, 0.0);
        let chunk_len = CHUNK * stride;
        let run = |(c, chunk): (usize, &mut [f64])| -> f64 {
            let first = c * CHUNK;
            let mut sum = 0.0;
            for (k, out) in chunk.chunks_mut(stride).enumerate() {
                sum += kernel(first + k, out);
            }
            sum
        };
        let partials: Vec<f64> = if self.parallel {
            buffer
                .par_chunks_mut(chunk_len)
                .enumerate()
                .map(run)
                .collect()
        } else {
            buffer.chunks_mut(chunk_len).enumerate().map(run).collect()
        };
        partials.iter().sum()
    }

    /// out[k] = Σ of free dof k's entries in the cell buffer, for k < n_free.
    fn gather_pass(&self, buffer: &[f64], out: &mut [f64]) {
        let fill = |(k, o): (usize, &mut f64)| {
            let mut s = 0.0;
            for &pos in &self.gather[self.gather_start[k]..self.gather_start[k + 1]] {
                s += buffer[pos as usize];
            }
            *o = s;
        };
        if self.parallel {
            out[..self.n_free]
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(fill);
        } else {
            out[..self.n_free].iter_mut().enumerate().for_each(fill);
        }
    }

    /// Π(x), writing ∇Π(x) into `gradient`. +∞ when some quadrature point has det F ≤ 0 (or
    /// beyond the density's barrier); the gradient is then unspecified.
    pub fn value_and_gradient(&self, x: &[f64], gradient: &mut [f64]) -> f64 {
        let mut buffer = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        let bulk = match self.degree {
            Degree::P1 => {
                self.element_pass(&mut buffer, &|c, out| self.cell_kernel::<3>(x, c, out))
            }
            Degree::P2 => {
                self.element_pass(&mut buffer, &|c, out| self.cell_kernel::<6>(x, c, out))
            }
        };
        if !bulk.is_finite() {
            return f64::INFINITY;
        }
        self.gather_pass(&buffer, gradient);
        gradient[self.n_free..].fill(0.0);
        let springs = self.spring_energy(x, Some(gradient));
        bulk + springs + self.higher_gradient_energy(x, Some(gradient))
    }

    /// F at the centroid of every cell.
    pub fn cell_deformation_gradients(&self, x: &[f64]) -> Vec<Matrix2<f64>> {
        let npc = self.degree.nodes_per_cell();
        let grads = self.degree.shape_gradients([1.0 / 3.0, 1.0 / 3.0]);
        (0..self.n_cells)
            .map(|cell| {
                let mut u = [0.0; 12];
                for (k, &d) in self.cell_dofs[cell * 2 * npc..(cell + 1) * 2 * npc]
                    .iter()
                    .enumerate()
                {
                    u[k] = self.dof_value(x, d);
                }
                match self.degree {
                    Degree::P1 => Self::deformation_gradient::<3>(&u, &grads, &self.jinv[cell]),
                    Degree::P2 => Self::deformation_gradient::<6>(&u, &grads, &self.jinv[cell]),
                }
            })
            .collect()
    }

    /// The bulk, spring and higher-gradient parts of Π(x).
    pub fn energy_parts(&self, x: &[f64]) -> EnergyParts {
        let mut g = vec![0.0; self.dim()];
        let total = self.value_and_gradient(x, &mut g);
        let springs = self.spring_energy(x, None);
        let higher_gradient = self.higher_gradient_energy(x, None);
        EnergyParts {
            bulk: total - springs - higher_gradient,
            springs,
            higher_gradient,
            total,
        }
    }

    /// Writes H(x) v into `out`.
    pub fn hessian_vector(&self, x: &[f64], v: &[f64], out: &mut [f64]) {
        let mut buffer = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        match self.degree {
            Degree::P1 => self.element_pass(&mut buffer, &|c, o| {
                self.cell_hv_kernel::<3>(x, v, c, o);
                0.0
            }),
            Degree::P2 => self.element_pass(&mut buffer, &|c, o| {
                self.cell_hv_kernel::<6>(x, v, c, o);
                0.0
            }),
        };
        self.gather_pass(&buffer, out);
        out[self.n_free..].fill(0.0);
        self.spring_hessian(x, &mut |i, j, h| out[i] += h * v[j]);
        self.higher_gradient_hessian(&mut |i, j, h| out[i] += h * v[j]);
    }

    /// The Hessian at x as (row, column, value) triplets over the unknowns (duplicates to be
    /// summed), both triangles.
    pub fn hessian_triplets(&self, x: &[f64]) -> Vec<(usize, usize, f64)> {
        let npc = self.degree.nodes_per_cell();
        let n = 2 * npc;
        let mut t = Vec::with_capacity(self.n_cells * n * n);
        let mut e = vec![0.0; self.dim()];
        let mut col = vec![0.0; 12];
        for cell in 0..self.n_cells {
            let dofs = &self.cell_dofs[cell * n..(cell + 1) * n];
            // Column b of the cell matrix is the cell Hv with the unit vector of local dof b.
            for &db in dofs {
                if db < 0 {
                    continue;
                }
                e[db as usize] = 1.0;
                match self.degree {
                    Degree::P1 => self.cell_hv_kernel::<3>(x, &e, cell, &mut col),
                    Degree::P2 => self.cell_hv_kernel::<6>(x, &e, cell, &mut col),
                }
                e[db as usize] = 0.0;
                for (a, &da) in dofs.iter().enumerate() {
                    if da >= 0 && col[a] != 0.0 {
                        t.push((da as usize, db as usize, col[a]));
                    }
                }
            }
        }
        self.spring_hessian(x, &mut |i, j, h| t.push((i, j, h)));
        self.higher_gradient_hessian(&mut |i, j, h| t.push((i, j, h)));
        t
    }

    /// The Hessian at x as a faer sparse matrix (column-compressed, duplicates summed).
    pub fn hessian_matrix(
        &self,
        x: &[f64],
    ) -> Result<faer::sparse::SparseColMat<usize, f64>, FemError> {
        let t: Vec<faer::sparse::Triplet<usize, usize, f64>> = self
            .hessian_triplets(x)
            .into_iter()
            .map(|(i, j, v)| faer::sparse::Triplet::new(i, j, v))
            .collect();
        faer::sparse::SparseColMat::try_new_from_triplets(self.dim(), self.dim(), &t)
            .map_err(|e| FemError::Space(format!("sparse Hessian: {e:?}")))
    }

    /// Spring energy, adding its gradient when asked.
    fn spring_energy(&self, x: &[f64], mut gradient: Option<&mut [f64]>) -> f64 {
        let Some((s, edges)) = &self.springs else {
            return 0.0;
        };
        let mut energy = 0.0;
        for e in edges {
            let part = &s.particles[e.particle];
            let z = self.centre(x, s, e.particle);
            for SpringPoint { wl, n, x: xq, y } in self.spring_points(x, e) {
                let (value, dy) = spring_point(s, part, xq, y, z);
                energy += wl * value;
                if let Some(g) = gradient.as_deref_mut() {
                    for a in 0..e.nodes {
                        for c in 0..2 {
                            let d = e.dofs[2 * a + c];
                            if d >= 0 {
                                g[d as usize] += wl * n[a] * dy[c];
                            }
                        }
                    }
                    if s.free_centres {
                        let k = self.n_free + 2 * e.particle;
                        g[k] -= wl * dy[0];
                        g[k + 1] -= wl * dy[1];
                    }
                }
            }
        }
        energy
    }

    /// The quadrature points of a spring edge: weight × length, trace shape values, reference
    /// and deformed positions.
    fn spring_points<'e>(
        &'e self,
        x: &'e [f64],
        e: &'e SpringEdge,
    ) -> impl Iterator<Item = SpringPoint> + 'e {
        let (tq, wq) = &self.edge_rule;
        let len = (e.b[0] - e.a[0]).hypot(e.b[1] - e.a[1]);
        tq.iter().zip(wq).map(move |(&t, &w)| {
            let n = self.degree.edge_shape(t);
            let xq = [
                e.a[0] + t * (e.b[0] - e.a[0]),
                e.a[1] + t * (e.b[1] - e.a[1]),
            ];
            let mut y = xq;
            for a in 0..e.nodes {
                y[0] += n[a] * self.dof_value(x, e.dofs[2 * a]);
                y[1] += n[a] * self.dof_value(x, e.dofs[2 * a + 1]);
            }
            SpringPoint {
                wl: w * len,
                n,
                x: xq,
                y,
            }
        })
    }

    fn centre(&self, x: &[f64], s: &Springs, i: usize) -> Point {
        if s.free_centres {
            let k = self.n_free + 2 * i;
            [x[k], x[k + 1]]
        } else {
            s.particles[i].centre
        }
    }

    /// Spring Hessian entries (i, j, value) over the unknowns.
    fn spring_hessian(&self, x: &[f64], push: &mut dyn FnMut(usize, usize, f64)) {
        let Some((s, edges)) = &self.springs else {
            return;
        };
        for e in edges {
            let part = &s.particles[e.particle];
            let z = self.centre(x, s, e.particle);
            for SpringPoint { wl, n, y, .. } in self.spring_points(x, e) {
                let h = spring_point_hessian(s, part, y, z);
                // Unknowns touching this point: (index, shape weight) with the centre at −1.
                let mut idx: [(i64, f64, usize); 8] = [(-1, 0.0, 0); 8];
                let mut m = 0;
                for a in 0..e.nodes {
                    for c in 0..2 {
                        idx[m] = (e.dofs[2 * a + c], n[a], c);
                        m += 1;
                    }
                }
                if s.free_centres {
                    let k = (self.n_free + 2 * e.particle) as i64;
                    idx[m] = (k, -1.0, 0);
                    idx[m + 1] = (k + 1, -1.0, 1);
                    m += 2;
                }
                for &(di, ni, ci) in &idx[..m] {
                    for &(dj, nj, cj) in &idx[..m] {
                        if di >= 0 && dj >= 0 {
                            let v = wl * ni * nj * h[(ci, cj)];
                            if v != 0.0 {
                                push(di as usize, dj as usize, v);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// (c, ∂c/∂y) of the spring density at one boundary point x with deformed position y.
fn spring_point(s: &Springs, p: &Particle, x: Point, y: Point, z: Point) -> (f64, [f64; 2]) {
    match s.model {
        SpringModel::StiffParticle => {
            let scale = 1.0 - p.contraction / p.radius;
            let r = [
                y[0] - z[0] - scale * (x[0] - p.centre[0]),
                y[1] - z[1] - scale * (x[1] - p.centre[1]),
            ];
            (
                0.5 * s.k * (r[0] * r[0] + r[1] * r[1]),
                [s.k * r[0], s.k * r[1]],
            )
        }
        SpringModel::SoftCluster => {
            let d = [y[0] - z[0], y[1] - z[1]];
            let l = d[0].hypot(d[1]);
            let e = l - (p.radius - p.contraction);
            let f = if l > 0.0 { s.k * e / l } else { 0.0 };
            (0.5 * s.k * e * e, [f * d[0], f * d[1]])
        }
    }
}

/// ∂²c/∂y² (= ∂²c/∂z², = −∂²c/∂y∂z).
fn spring_point_hessian(s: &Springs, p: &Particle, y: Point, z: Point) -> Matrix2<f64> {
    match s.model {
        SpringModel::StiffParticle => Matrix2::identity() * s.k,
        SpringModel::SoftCluster => {
            let d = nalgebra::Vector2::new(y[0] - z[0], y[1] - z[1]);
            let l = d.norm();
            if l == 0.0 {
                return Matrix2::zeros();
            }
            let e = l - (p.radius - p.contraction);
            let dd = d * d.transpose() / (l * l);
            (dd + (Matrix2::identity() - dd) * (e / l)) * s.k
        }
    }
}
