//! Test problems with known minimisers.
#![allow(dead_code)]

use energy::{StrainEnergy, presets};
use nalgebra::Matrix2;
use optim::{
    Lbfgs, LinearOperator, Method, NonlinearCg, Objective, SparseCholeskyPreconditioner,
    TrustRegionNewtonCg,
};

/// A symmetric tridiagonal or block operator stored densely by rows of (index, value) lists.
pub struct SparseRows(pub Vec<Vec<(usize, f64)>>);

impl LinearOperator for SparseRows {
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&self.0) {
            *o = row.iter().map(|&(j, a)| a * v[j]).sum();
        }
    }
}

/// Extended Rosenbrock: Σ over pairs 100 (x_{2i+1} − x_{2i}²)² + (1 − x_{2i})², minimum 0 at 1.
pub struct Rosenbrock {
    pub n: usize,
}

impl Rosenbrock {
    pub fn start(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| if i % 2 == 0 { -1.2 } else { 1.0 })
            .collect()
    }
}

impl Objective for Rosenbrock {
    fn dim(&self) -> usize {
        self.n
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let mut f = 0.0;
        for i in (0..self.n).step_by(2) {
            let (a, b) = (x[i], x[i + 1]);
            let t = b - a * a;
            f += 100.0 * t * t + (1.0 - a) * (1.0 - a);
            g[i] = -400.0 * a * t - 2.0 * (1.0 - a);
            g[i + 1] = 200.0 * t;
        }
        f
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        let mut rows = vec![Vec::new(); self.n];
        for i in (0..self.n).step_by(2) {
            let (a, b) = (x[i], x[i + 1]);
            rows[i] = vec![(i, 1200.0 * a * a - 400.0 * b + 2.0), (i + 1, -400.0 * a)];
            rows[i + 1] = vec![(i, -400.0 * a), (i + 1, 200.0)];
        }
        Some(Box::new(SparseRows(rows)))
    }
}

/// f = ½ Σ λ_i x_i² − Σ x_i with `distinct` eigenvalues spread log-uniformly over
/// [1, condition]: linear CG (and nonlinear CG with exact line searches) terminates in
/// `distinct` iterations.
pub struct Quadratic {
    pub eigenvalues: Vec<f64>,
}

impl Quadratic {
    pub fn new(n: usize, distinct: usize, condition: f64) -> Self {
        let levels: Vec<f64> = (0..distinct)
            .map(|k| condition.powf(k as f64 / (distinct - 1) as f64))
            .collect();
        Self {
            eigenvalues: (0..n).map(|i| levels[i % distinct]).collect(),
        }
    }
    pub fn minimiser(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|l| 1.0 / l).collect()
    }
    pub fn triplets(&self) -> Vec<(usize, usize, f64)> {
        self.eigenvalues
            .iter()
            .enumerate()
            .map(|(i, &l)| (i, i, l))
            .collect()
    }
}

impl Objective for Quadratic {
    fn dim(&self) -> usize {
        self.eigenvalues.len()
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let mut f = 0.0;
        for ((gi, xi), l) in g.iter_mut().zip(x).zip(&self.eigenvalues) {
            f += 0.5 * l * xi * xi - xi;
            *gi = l * xi - 1.0;
        }
        f
    }
    fn hessian(&self, _x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(SparseRows(
            self.eigenvalues
                .iter()
                .enumerate()
                .map(|(i, &l)| vec![(i, l)])
                .collect(),
        )))
    }
}

/// A bar of `elements` elements of length h = 1/elements, ends fixed at 0 and `mean_stretch`,
/// energy Σ h W(λ_e) with W(λ) = W*(diag(λ, 1)) the bistable density: a two-well chain that
/// loses convexity like the FE problem. Unknowns are the interior node positions.
pub struct TwoWellChain {
    pub elements: usize,
    pub mean_stretch: f64,
    pub density: energy::FibreDensity,
}

impl TwoWellChain {
    pub fn new(elements: usize, mean_stretch: f64) -> Self {
        Self {
            elements,
            mean_stretch,
            density: presets::bistable(),
        }
    }
    pub fn h(&self) -> f64 {
        1.0 / self.elements as f64
    }
    /// The homogeneous state, perturbed by a small deterministic wiggle so that it is not the
    /// (unstable) equilibrium itself.
    pub fn start(&self) -> Vec<f64> {
        self.start_with(0)
    }
    /// Another deterministic wiggle for each `seed`.
    pub fn start_with(&self, seed: usize) -> Vec<f64> {
        let h = self.h();
        let (a, b) = (2.3 + 0.37 * seed as f64, 7.1 + 1.13 * seed as f64);
        (1..self.elements)
            .map(|i| {
                let wiggle = 0.05 * h * ((i as f64 * a).sin() + 0.5 * (i as f64 * b).cos());
                i as f64 * h * self.mean_stretch + wiggle
            })
            .collect()
    }
    pub fn node(&self, x: &[f64], i: usize) -> f64 {
        if i == 0 {
            0.0
        } else if i == self.elements {
            self.mean_stretch
        } else {
            x[i - 1]
        }
    }
    pub fn stretches(&self, x: &[f64]) -> Vec<f64> {
        (0..self.elements)
            .map(|e| (self.node(x, e + 1) - self.node(x, e)) / self.h())
            .collect()
    }
    /// (W, W', W'') of the uniaxial density.
    pub fn w(&self, l: f64) -> (f64, f64, f64) {
        let (w, p, t) = self
            .density
            .energy_stress_tangent(&Matrix2::new(l, 0.0, 0.0, 1.0));
        (w, p[(0, 0)], t[(0, 0)])
    }
}

impl Objective for TwoWellChain {
    fn dim(&self) -> usize {
        self.elements - 1
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let h = self.h();
        g.fill(0.0);
        let mut f = 0.0;
        for e in 0..self.elements {
            let l = (self.node(x, e + 1) - self.node(x, e)) / h;
            let (w, s, _) = self.w(l);
            if !w.is_finite() {
                return f64::INFINITY;
            }
            f += h * w;
            // dλ/du_{e+1} = 1/h, dλ/du_e = −1/h.
            if e + 1 < self.elements {
                g[e] += s;
            }
            if e >= 1 {
                g[e - 1] -= s;
            }
        }
        f
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        let h = self.h();
        let n = self.dim();
        let k: Vec<f64> = self.stretches(x).iter().map(|&l| self.w(l).2 / h).collect();
        let rows = (0..n)
            .map(|i| {
                // Node i+1 touches elements i and i+1.
                let mut r = vec![(i, k[i] + k[i + 1])];
                if i > 0 {
                    r.push((i - 1, -k[i]));
                }
                if i + 1 < n {
                    r.push((i + 1, -k[i + 1]));
                }
                r
            })
            .collect();
        Some(Box::new(SparseRows(rows)))
    }
}

/// Sparse Cholesky of the stiffness of the undeformed bar, W''(1)/h on the tridiagonal: the
/// reference-stiffness preconditioner of the chain.
pub fn reference_stiffness(chain: &TwoWellChain) -> SparseCholeskyPreconditioner {
    let n = chain.dim();
    let k = chain.w(1.0).2 / chain.h();
    let mut t = Vec::new();
    for i in 0..n {
        t.push((i, i, 2.0 * k));
        if i > 0 {
            t.push((i, i - 1, -k));
        }
    }
    SparseCholeskyPreconditioner::new(n, &t).unwrap()
}

/// The four methods with their default settings, by name.
pub fn standard_methods() -> Vec<(&'static str, Method)> {
    vec![
        (
            "PR+ CG",
            Method::NonlinearCg(NonlinearCg::polak_ribiere_plus()),
        ),
        ("HZ CG", Method::NonlinearCg(NonlinearCg::hager_zhang())),
        ("L-BFGS m=10", Method::Lbfgs(Lbfgs::default())),
        (
            "TR Newton-CG",
            Method::TrustRegion(TrustRegionNewtonCg::default()),
        ),
    ]
}

/// The methods the comparison and the bench run: (name, method, with the reference-stiffness
/// preconditioner).
pub fn compared_methods() -> Vec<(&'static str, Method, bool)> {
    let base = standard_methods();
    let names = [
        "PR+ CG + Cholesky",
        "HZ CG + Cholesky",
        "L-BFGS m=10 + Cholesky",
        "TR Newton-CG + Cholesky",
    ];
    base.iter()
        .map(|&(n, m)| (n, m, false))
        .chain(base.iter().zip(names).map(|(&(_, m), n)| (n, m, true)))
        .collect()
}

/// f = Σ (−2 x_i − ln(1 − x_i)) for x_i < 1 and +∞ beyond: minimum at x_i = 1/2, behind a
/// barrier a unit step from the origin crosses.
/// The Hessian of the barrier term Σ −2x − ln(1 − x): diag 1/(1 − x)².
fn barrier_hessian(x: &[f64]) -> SparseRows {
    SparseRows(
        x.iter()
            .enumerate()
            .map(|(i, &xi)| vec![(i, 1.0 / ((1.0 - xi) * (1.0 - xi)))])
            .collect(),
    )
}

pub struct Barrier {
    pub n: usize,
}

impl Objective for Barrier {
    fn dim(&self) -> usize {
        self.n
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let mut f = 0.0;
        for (gi, &xi) in g.iter_mut().zip(x) {
            if xi >= 1.0 {
                return f64::INFINITY;
            }
            f += -2.0 * xi - (1.0 - xi).ln();
            *gi = -2.0 + 1.0 / (1.0 - xi);
        }
        f
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(barrier_hessian(x)))
    }
}

/// How [`FaultyBarrier`] fails beyond its barrier.
#[derive(Debug, Clone, Copy)]
pub enum Fault {
    /// NaN value and gradient.
    NanValue,
    /// A finite value lower than any inside (a trap) with a NaN gradient.
    NanGradient,
}

/// [`Barrier`] whose evaluations beyond the barrier are faults instead of +∞.
pub struct FaultyBarrier {
    pub n: usize,
    pub fault: Fault,
}

impl Objective for FaultyBarrier {
    fn dim(&self) -> usize {
        self.n
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        if x.iter().any(|&xi| xi >= 1.0) {
            g.fill(f64::NAN);
            return match self.fault {
                Fault::NanValue => f64::NAN,
                Fault::NanGradient => -1e10,
            };
        }
        Barrier { n: self.n }.value_and_gradient(x, g)
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(barrier_hessian(x)))
    }
}
