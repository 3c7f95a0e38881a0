//! Smoothed-aggregation algebraic multigrid for a scalar stiffness (Vaněk, Mandel & Brezina
//! 1996): memory and work per apply grow linearly with the unknowns, where a Cholesky
//! factor's grow as n log n (2D) or n^{4/3} (3D).
//!
//! - **Aggregates** of strongly coupled nodes (the largest |a_ij| between two nodes' unknowns
//!   ≥ θ √(d_I d_J)), in three passes over the nodes in index order: whole neighbourhoods
//!   first, then the leftovers join an adjacent aggregate, then what remains forms aggregates
//!   of its own. At the finest level a node is an unknown; below, an aggregate.
//! - **Prolongator** P = (I − ω D⁻¹A)ᵏ T, T the near-null space (the constants, optionally
//!   also the linear functions) restricted to each aggregate and orthonormalised, ω = 4 /
//!   (3 λ_max(D⁻¹A)), k = 1 by default.
//! - **Coarse operator** Pᵀ A P, recursively, down to 500 unknowns, factored by Cholesky.
//! - **The V-cycle** with damped Jacobi (or Gauss–Seidel, forward before and backward
//!   after): a symmetric, positive definite operator, so it can precondition CG and
//!   nonlinear CG.
//!
//! It does well on second-order stiffnesses and poorly on the tether pair's G_ε term (a
//! fourth-order interior penalty): docs/solver.
//!
//! Every sum has a fixed order (rows in parallel, each row serial; the set-up serial), so an
//! apply has the same bits on any thread count (Gauss–Seidel is serial).

use faer::sparse::SparseColMat;
use std::sync::Mutex;

use super::cholesky::SparseCholeskyPreconditioner;
use super::csr::Csr;
use super::factor::FactorPrecision;
use super::ordering::FillOrdering;
use crate::error::OptimError;
use crate::objective::Preconditioner;
use crate::parallelism::Parallelism;

/// One level of the hierarchy: its matrix, the inverse diagonal scaled by the smoother's
/// damping, and the prolongator to it from the next coarser level.
struct Level {
    a: Csr,
    /// ω_J / a_ii.
    damped_inverse_diagonal: Vec<f64>,
    p: Csr,
    pt: Csr,
}

/// The parameters of [`Multigrid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultigridParameters {
    /// Strength threshold θ.
    pub strength: f64,
    /// Jacobi sweeps before and after the coarse correction.
    pub sweeps: usize,
    /// Levels stop coarsening at this many unknowns or fewer.
    pub coarsest: usize,
    /// Damped-Jacobi smoothings of the tentative prolongator: 1 for a second-order
    /// operator; a fourth-order part (G_ε) asks for 2.
    pub prolongator_smoothing: usize,
    pub smoother: Smoother,
    /// Whether the linear functions join the constants in the near-null space (when the
    /// unknowns' positions are given): fewer iterations, dearer cycles (docs/solver: with
    /// ε = 0, 19 CG iterations on K₀ at 9.6 ms an apply against 28 at 3.9 ms).
    pub linear_near_null: bool,
}

/// The V-cycle's smoother. Either way the sweeps after the coarse correction are the adjoint
/// of those before, so the cycle is symmetric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoother {
    /// Damped Jacobi, ω = 4 / (3 λ_max(D⁻¹A)): parallel.
    Jacobi,
    /// Gauss–Seidel, forward before and backward after: serial, and stronger on operators
    /// whose λ_max(D⁻¹A) is large (a second-gradient term).
    SymmetricGaussSeidel,
}

impl Default for MultigridParameters {
    fn default() -> Self {
        Self {
            strength: 0.08,
            sweeps: 2,
            coarsest: 500,
            prolongator_smoothing: 1,
            smoother: Smoother::Jacobi,
            linear_near_null: false,
        }
    }
}

/// A smoothed-aggregation V-cycle for a symmetric positive definite (scalar) matrix.
pub struct Multigrid {
    levels: Vec<Level>,
    coarse: SparseCholeskyPreconditioner,
    parameters: MultigridParameters,
    parallelism: Parallelism,
    scratch: Mutex<Vec<Scratch>>,
}

struct Scratch {
    x: Vec<f64>,
    r: Vec<f64>,
    t: Vec<f64>,
}

impl Multigrid {
    /// The hierarchy of the matrix whose lower triangle is `lower` (compressed columns,
    /// entries above the diagonal not read; positive diagonal). With `points` (each
    /// unknown's position) and [`MultigridParameters::linear_near_null`], the near-null
    /// space is the constants and the linear functions; otherwise the constants only.
    pub fn new(
        lower: &SparseColMat<usize, f64>,
        points: Option<&[[f64; 2]]>,
        parameters: MultigridParameters,
    ) -> Result<Self, OptimError> {
        let mut a = Csr::from_lower(lower);
        let n = a.nrows();
        if points.is_some_and(|p| p.len() != n) {
            return Err(OptimError::Factorisation(format!(
                "multigrid: {} points for {n} unknowns",
                points.map_or(0, <[_]>::len)
            )));
        }
        let mut near_null = near_null_space(n, points.filter(|_| parameters.linear_near_null));
        let mut node_of = (0..n as u32).collect::<Vec<u32>>();
        let mut levels = Vec::new();
        while a.nrows() > parameters.coarsest && levels.len() < 20 {
            let diag = a.diagonal();
            if let Some(i) = diag.iter().position(|&d| !(d > 0.0)) {
                return Err(OptimError::Factorisation(format!(
                    "multigrid: diagonal entry {i} at level {} is {} (must be > 0)",
                    levels.len(),
                    diag[i]
                )));
            }
            let aggregate = aggregates(&a, &diag, &node_of, parameters.strength);
            let tentative = tentative_prolongator(&aggregate, &node_of, &near_null);
            if tentative.p.ncols * 10 > a.nrows() * 9 {
                break; // no longer coarsening
            }
            let lambda = largest_eigenvalue(&a, &diag);
            let omega = 4.0 / (3.0 * lambda);
            let mut p = tentative.p;
            for _ in 0..parameters.prolongator_smoothing {
                p = smooth(&a, &diag, &p, omega);
            }
            let pt = p.transpose();
            near_null = tentative.near_null;
            node_of = tentative.node_of;
            let coarse = pt.times(&a.times(&p));
            levels.push(Level {
                damped_inverse_diagonal: diag.iter().map(|d| omega / d).collect(),
                a,
                p,
                pt,
            });
            a = coarse;
        }
        let coarse = SparseCholeskyPreconditioner::from_lower_ordered(
            a.lower(),
            FactorPrecision::Double,
            FillOrdering::MinimumDegree,
        )?;
        let scratch = levels
            .iter()
            .map(|l| Scratch {
                x: vec![0.0; l.a.nrows()],
                r: vec![0.0; l.a.nrows()],
                t: vec![0.0; l.a.nrows()],
            })
            .chain(std::iter::once(Scratch {
                x: vec![0.0; a.nrows()],
                r: vec![0.0; a.nrows()],
                t: Vec::new(),
            }))
            .collect();
        Ok(Self {
            levels,
            coarse: coarse.with_parallelism(Parallelism::Serial),
            parameters,
            parallelism: Parallelism::default(),
            scratch: Mutex::new(scratch),
        })
    }

    /// The same hierarchy with its products run as `parallelism` says (the bits do not
    /// depend on it).
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Unknowns per level, finest first, the coarsest (factored) last.
    pub fn level_sizes(&self) -> Vec<usize> {
        self.levels
            .iter()
            .map(|l| l.a.nrows())
            .chain(std::iter::once(self.coarse_size()))
            .collect()
    }

    fn coarse_size(&self) -> usize {
        self.levels.last().map_or(0, |l| l.p.ncols)
    }

    /// Stored entries of every level's matrix and prolongators (both directions), plus the
    /// coarse factor's: what the hierarchy holds.
    pub fn stored_entries(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.a.val.len() + l.p.val.len() + l.pt.val.len())
            .sum::<usize>()
            + self.coarse.factor_entries()
    }

    /// The operator complexity: entries of every level's matrix over the finest's.
    pub fn operator_complexity(&self) -> f64 {
        let fine = self.levels.first().map_or(1, |l| l.a.val.len()) as f64;
        self.levels.iter().map(|l| l.a.val.len()).sum::<usize>() as f64 / fine
    }

    /// The V-cycle from `level` down, on that level's scratch and those below it
    /// (`scratch[0]` is `level`'s): x = M r.
    fn cycle(&self, level: usize, scratch: &mut [Scratch]) {
        let par = self.parallelism;
        let (here, below) = scratch.split_at_mut(1);
        let s = &mut here[0];
        if level == self.levels.len() {
            self.coarse.apply(&s.r, &mut s.x);
            return;
        }
        let l = &self.levels[level];
        let gauss_seidel = self.parameters.smoother == Smoother::SymmetricGaussSeidel;
        if gauss_seidel {
            s.x.fill(0.0);
            for _ in 0..self.parameters.sweeps {
                gauss_seidel_sweep(l, s, false);
            }
        } else {
            // Pre-smoothing from x = 0: the first sweep is x = ω D⁻¹ r.
            for ((x, r), d) in s.x.iter_mut().zip(&s.r).zip(&l.damped_inverse_diagonal) {
                *x = d * r;
            }
            for _ in 1..self.parameters.sweeps {
                jacobi_sweep(l, s, par);
            }
        }
        // Residual, restricted: r_c = Pᵀ (r − A x).
        l.a.apply(&s.x, &mut s.t, par);
        for (t, r) in s.t.iter_mut().zip(&s.r) {
            *t = r - *t;
        }
        l.pt.apply(&s.t, &mut below[0].r, par);
        self.cycle(level + 1, below);
        l.p.apply(&below[0].x, &mut s.t, par);
        for (x, t) in s.x.iter_mut().zip(&s.t) {
            *x += t;
        }
        for _ in 0..self.parameters.sweeps {
            if gauss_seidel {
                gauss_seidel_sweep(l, s, true);
            } else {
                jacobi_sweep(l, s, par);
            }
        }
    }
}

/// One Gauss–Seidel sweep on A x = r, in index order or (`backward`) the reverse.
fn gauss_seidel_sweep(l: &Level, s: &mut Scratch, backward: bool) {
    let n = l.a.nrows();
    let mut relax = |i: usize| {
        let (c, v) = l.a.row(i);
        let mut sum = s.r[i];
        let mut diagonal = 0.0;
        for (&j, &a) in c.iter().zip(v) {
            if j as usize == i {
                diagonal = a;
            } else {
                sum -= a * s.x[j as usize];
            }
        }
        s.x[i] = sum / diagonal;
    };
    if backward {
        (0..n).rev().for_each(&mut relax);
    } else {
        (0..n).for_each(&mut relax);
    }
}

/// x ← x + ω D⁻¹ (r − A x).
fn jacobi_sweep(l: &Level, s: &mut Scratch, par: Parallelism) {
    l.a.apply(&s.x, &mut s.t, par);
    for (((x, t), r), d) in
        s.x.iter_mut()
            .zip(&s.t)
            .zip(&s.r)
            .zip(&l.damped_inverse_diagonal)
    {
        *x += d * (r - t);
    }
}

impl Preconditioner for Multigrid {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        let mut scratch = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
        if self.levels.is_empty() {
            self.coarse.apply(r, z);
            return;
        }
        scratch[0].r.copy_from_slice(r);
        self.cycle(0, &mut scratch);
        z.copy_from_slice(&scratch[0].x);
    }
}

/// Each node's aggregate (0-based, dense), from the strong couplings between nodes: the
/// largest |a_ij| between their unknowns against θ √(d_I d_J), d the largest diagonal of a
/// node's unknowns. `node_of[i]` is unknown i's node (ascending, dense).
fn aggregates(a: &Csr, diag: &[f64], node_of: &[u32], theta: f64) -> Vec<u32> {
    const NONE: u32 = u32::MAX;
    let nodes = node_of.last().map_or(0, |&v| v as usize + 1);
    let mut node_diag = vec![0.0f64; nodes];
    let mut first = vec![usize::MAX; nodes + 1];
    for (i, &node) in node_of.iter().enumerate() {
        node_diag[node as usize] = node_diag[node as usize].max(diag[i]);
        first[node as usize] = first[node as usize].min(i);
    }
    first[nodes] = node_of.len();
    // The node graph's strong neighbours, in ascending order.
    let mut strength = vec![0.0f64; nodes];
    let mut touched: Vec<u32> = Vec::new();
    let mut strong_ptr = vec![0usize];
    let mut strong: Vec<u32> = Vec::new();
    let mut all_ptr = vec![0usize];
    let mut all: Vec<(u32, f64)> = Vec::new();
    for node in 0..nodes {
        for i in first[node]..first[node + 1] {
            let (c, v) = a.row(i);
            for (&j, &x) in c.iter().zip(v) {
                let other = node_of[j as usize];
                if other as usize == node {
                    continue;
                }
                if strength[other as usize] == 0.0 {
                    touched.push(other);
                }
                strength[other as usize] =
                    strength[other as usize].max(x.abs().max(f64::MIN_POSITIVE));
            }
        }
        touched.sort_unstable();
        for &other in &touched {
            let w = strength[other as usize];
            let scale = (node_diag[node] * node_diag[other as usize]).sqrt();
            if w >= theta * scale {
                strong.push(other);
            }
            all.push((other, w / node_diag[other as usize].sqrt()));
            strength[other as usize] = 0.0;
        }
        touched.clear();
        strong_ptr.push(strong.len());
        all_ptr.push(all.len());
    }
    let strong_of = |n: usize| &strong[strong_ptr[n]..strong_ptr[n + 1]];
    let mut agg = vec![NONE; nodes];
    let mut count = 0u32;
    // 1: every node whose strong neighbours are all free seeds an aggregate of them.
    for n in 0..nodes {
        if agg[n] == NONE && strong_of(n).iter().all(|&j| agg[j as usize] == NONE) {
            agg[n] = count;
            for &j in strong_of(n) {
                agg[j as usize] = count;
            }
            count += 1;
        }
    }
    // 2: the rest join the aggregate of their strongest neighbour aggregated in pass 1.
    let after_first = agg.clone();
    for n in 0..nodes {
        if agg[n] != NONE {
            continue;
        }
        let best = all[all_ptr[n]..all_ptr[n + 1]]
            .iter()
            .filter(|&&(j, _)| after_first[j as usize] != NONE)
            .fold(None, |b: Option<(f64, u32)>, &(j, w)| match b {
                Some((bw, _)) if bw >= w => b,
                _ => Some((w, j)),
            });
        if let Some((_, j)) = best {
            agg[n] = after_first[j as usize];
        }
    }
    // 3: what remains forms aggregates with its free neighbours.
    for n in 0..nodes {
        if agg[n] == NONE {
            agg[n] = count;
            for &(j, _) in &all[all_ptr[n]..all_ptr[n + 1]] {
                if agg[j as usize] == NONE {
                    agg[j as usize] = count;
                }
            }
            count += 1;
        }
    }
    agg
}

/// The near-null space at the finest level, column by column: the constants, and with
/// points x − x̄ and y − ȳ scaled to the points' extent.
fn near_null_space(n: usize, points: Option<&[[f64; 2]]>) -> Vec<Vec<f64>> {
    let mut columns = vec![vec![1.0; n]];
    if let Some(p) = points {
        for axis in 0..2 {
            let mean = p.iter().map(|q| q[axis]).sum::<f64>() / n.max(1) as f64;
            let extent = p.iter().map(|q| (q[axis] - mean).abs()).fold(0.0, f64::max);
            let scale = if extent > 0.0 { 1.0 / extent } else { 1.0 };
            columns.push(p.iter().map(|q| (q[axis] - mean) * scale).collect());
        }
    }
    columns
}

/// The tentative prolongator T (orthonormal columns, the near-null space restricted to each
/// aggregate and orthonormalised), and the next level's near-null space (the R factors) and
/// nodes (one per aggregate, its unknowns the aggregate's independent columns).
struct Tentative {
    p: Csr,
    near_null: Vec<Vec<f64>>,
    node_of: Vec<u32>,
}

fn tentative_prolongator(aggregate: &[u32], node_of: &[u32], near_null: &[Vec<f64>]) -> Tentative {
    let n = node_of.len();
    let k = near_null.len();
    let aggregates = aggregate.iter().map(|&g| g as usize + 1).max().unwrap_or(0);
    // The unknowns of each aggregate, ascending.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); aggregates];
    for i in 0..n {
        members[aggregate[node_of[i] as usize] as usize].push(i);
    }
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut coarse_null: Vec<Vec<f64>> = vec![Vec::new(); k];
    let mut coarse_node = Vec::new();
    let mut next = 0u32;
    for (g, m) in members.iter().enumerate() {
        // Modified Gram–Schmidt on the aggregate's block of the near-null space; a column
        // that is (numerically) dependent on the earlier ones is dropped.
        let mut q: Vec<Vec<f64>> = Vec::new();
        let mut r: Vec<Vec<f64>> = Vec::new(); // r[j][c]: row j of R
        for c in 0..k {
            let mut v: Vec<f64> = m.iter().map(|&i| near_null[c][i]).collect();
            let original = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut coefficients = vec![0.0; q.len()];
            for (j, qj) in q.iter().enumerate() {
                let d: f64 = qj.iter().zip(&v).map(|(a, b)| a * b).sum();
                coefficients[j] = d;
                for (vi, qi) in v.iter_mut().zip(qj) {
                    *vi -= d * qi;
                }
            }
            for (j, d) in coefficients.into_iter().enumerate() {
                r[j][c] = d;
            }
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 1e-8 * original.max(f64::MIN_POSITIVE) && norm > 0.0 {
                v.iter_mut().for_each(|x| *x /= norm);
                q.push(v);
                let mut row = vec![0.0; k];
                row[c] = norm;
                r.push(row);
            }
        }
        for (j, qj) in q.iter().enumerate() {
            for (&i, &x) in m.iter().zip(qj) {
                rows[i].push((next + j as u32, x));
            }
            for (c, column) in coarse_null.iter_mut().enumerate() {
                column.push(r[j][c]);
            }
            coarse_node.push(g as u32);
        }
        next += q.len() as u32;
    }
    Tentative {
        p: Csr::from_rows(next as usize, rows),
        near_null: coarse_null,
        node_of: coarse_node,
    }
}

/// λ_max of D⁻¹A by 15 power iterations from a fixed start, times 1.1 (an upper estimate is
/// what the smoother's damping needs).
fn largest_eigenvalue(a: &Csr, diag: &[f64]) -> f64 {
    let n = a.nrows();
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i * 7919) % 13) as f64 / 13.0)
        .collect();
    let mut w = vec![0.0; n];
    let mut lambda = 1.0;
    for _ in 0..15 {
        a.apply(&v, &mut w, Parallelism::Serial);
        for (wi, d) in w.iter_mut().zip(diag) {
            *wi /= d;
        }
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let vnorm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        lambda = norm / vnorm;
        for (vi, wi) in v.iter_mut().zip(&w) {
            *vi = wi / norm;
        }
    }
    1.1 * lambda
}

/// P = (I − ω D⁻¹A) T.
fn smooth(a: &Csr, diag: &[f64], t: &Csr, omega: f64) -> Csr {
    let at = a.times(t);
    let rows: Vec<Vec<(u32, f64)>> = (0..a.nrows())
        .map(|i| {
            let scale = omega / diag[i];
            let (c, v) = at.row(i);
            let (ct, vt) = t.row(i);
            ct.iter()
                .zip(vt)
                .map(|(&j, &x)| (j, x))
                .chain(c.iter().zip(v).map(|(&j, &x)| (j, -scale * x)))
                .collect()
        })
        .collect();
    Csr::from_rows(t.ncols, rows)
}
