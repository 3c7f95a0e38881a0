//! Manufactured-solution convergence study: a smooth, elliptic hyperelastic problem on the unit
//! square (the polyconvex density with a body force that makes u* the exact solution), solved
//! on three uniformly refined meshes; L2 and H1 errors must fall at the rates of P1 (2, 1) and
//! P2 (3, 2).

#![allow(clippy::needless_range_loop)] // quadrature loops index shape values and components in lockstep

use std::sync::Mutex;

use energy::{InvariantDensity, PolyconvexGuess, StrainEnergy};
use fem::quadrature::triangle_rule;
use fem::{
    BoundaryTag, Degree, DofMap, EnergyFunctional, Geometry, Mesh, MeshSizing, Parallelism, Space,
    Workspace, mesh_geometry,
};
use nalgebra::Matrix2;
use optim::{
    LinearOperator, Minimizer, Objective, Stopping, TerminationReason, TrustRegionNewtonCg,
};

fn exact(p: [f64; 2]) -> [f64; 2] {
    [
        0.05 * (2.0 * p[0] + p[1]).sin(),
        0.05 * p[0] * (p[0] - p[1]).cos(),
    ]
}

fn exact_gradient(p: [f64; 2]) -> Matrix2<f64> {
    let (x, y) = (p[0], p[1]);
    let c = (2.0 * x + y).cos();
    Matrix2::new(
        0.1 * c,
        0.05 * c,
        0.05 * ((x - y).cos() - x * (x - y).sin()),
        0.05 * x * (x - y).sin(),
    )
}

/// b = −div P(I + ∇u*), by central differences of P in x and y.
fn body_force(p: [f64; 2]) -> [f64; 2] {
    let s = InvariantDensity(PolyconvexGuess);
    let stress = |q: [f64; 2]| {
        s.energy_and_stress(&(Matrix2::identity() + exact_gradient(q)))
            .1
    };
    let h = 1e-5;
    let dx = (stress([p[0] + h, p[1]]) - stress([p[0] - h, p[1]])) / (2.0 * h);
    let dy = (stress([p[0], p[1] + h]) - stress([p[0], p[1] - h])) / (2.0 * h);
    [-(dx[(0, 0)] + dy[(0, 1)]), -(dx[(1, 0)] + dy[(1, 1)])]
}

struct Loaded<'a> {
    f: &'a EnergyFunctional<InvariantDensity<PolyconvexGuess>>,
    load: Vec<f64>,
    ws: Mutex<Workspace>,
}

struct Hess<'a>(&'a Loaded<'a>, Vec<f64>);

impl LinearOperator for Hess<'_> {
    fn apply(&self, v: &[f64], out: &mut [f64]) {
        let mut ws = self.0.ws.lock().unwrap();
        self.0.f.hessian_vector(&self.1, v, out, &mut ws);
    }
}

impl Objective for Loaded<'_> {
    fn dim(&self) -> usize {
        self.f.dim()
    }
    fn value_and_gradient(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let e = self
            .f
            .value_and_gradient(x, g, &mut self.ws.lock().unwrap());
        for (gi, li) in g.iter_mut().zip(&self.load) {
            *gi -= li;
        }
        e - x.iter().zip(&self.load).map(|(a, b)| a * b).sum::<f64>()
    }
    fn hessian(&self, x: &[f64]) -> Option<Box<dyn LinearOperator + '_>> {
        Some(Box::new(Hess(self, x.to_vec())))
    }
}

/// (L2 error, H1 seminorm error) of the discrete solution on `mesh`.
fn solve_and_measure(mesh: &Mesh, degree: Degree, quadrature: usize) -> (f64, f64) {
    let space = Space::new(mesh, degree);
    let mut dofs = DofMap::all_free(&space);
    dofs.fix_nodes(&space, &space.nodes_on(mesh, BoundaryTag::Outer), exact);
    let f = EnergyFunctional::builder(mesh, &space, InvariantDensity(PolyconvexGuess))
        .dofs(dofs.clone())
        .quadrature_degree(quadrature)
        .build()
        .unwrap();
    let npc = degree.nodes_per_cell();
    let rule = triangle_rule(8);
    // Load vector ∫ b·φ over the free dofs.
    let mut load = vec![0.0; dofs.n_free];
    for (t, nodes) in space.cell_nodes.iter().enumerate() {
        let p = mesh.corners(t);
        let det = ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
            - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
            .abs();
        for (q, w) in rule.points.iter().zip(&rule.weights) {
            let x = [
                p[0][0] + q[0] * (p[1][0] - p[0][0]) + q[1] * (p[2][0] - p[0][0]),
                p[0][1] + q[0] * (p[1][1] - p[0][1]) + q[1] * (p[2][1] - p[0][1]),
            ];
            let b = body_force(x);
            let n = degree.shape(*q);
            for a in 0..npc {
                for c in 0..2 {
                    if let Some(k) = dofs.free_index[2 * nodes[a] + c] {
                        load[k] += w * det * n[a] * b[c];
                    }
                }
            }
        }
    }
    let obj = Loaded {
        f: &f,
        load,
        ws: Mutex::new(f.workspace(Parallelism::Rayon)),
    };
    let stop = Stopping {
        gradient_tolerance: 1e-12,
        max_iterations: 100,
        ..Default::default()
    };
    let tr = TrustRegionNewtonCg {
        initial_radius: 10.0,
        ..Default::default()
    };
    // Start from the interpolant of u*: from zero, fine P2 cells next to the boundary invert.
    let mut interpolant = vec![0.0; space.n_dofs()];
    for (n, p) in space.nodes.iter().enumerate() {
        let v = exact(*p);
        interpolant[2 * n] = v[0];
        interpolant[2 * n + 1] = v[1];
    }
    let r = tr
        .minimize(&obj, dofs.restrict(&interpolant), &stop, None, &mut [])
        .unwrap();
    assert_eq!(
        r.termination,
        TerminationReason::GradientTolerance,
        "|g| = {}",
        r.grad_inf_norm
    );
    let u = dofs.expand(&r.x);
    let (mut l2, mut h1) = (0.0, 0.0);
    for (t, nodes) in space.cell_nodes.iter().enumerate() {
        let p = mesh.corners(t);
        let j = mesh.jacobian(t);
        let ji = j.try_inverse().unwrap();
        let det = j.determinant().abs();
        for (q, w) in rule.points.iter().zip(&rule.weights) {
            let x = [
                p[0][0] + q[0] * (p[1][0] - p[0][0]) + q[1] * (p[2][0] - p[0][0]),
                p[0][1] + q[0] * (p[1][1] - p[0][1]) + q[1] * (p[2][1] - p[0][1]),
            ];
            let n = degree.shape(*q);
            let gr = degree.shape_gradients(*q);
            let mut uh = [0.0; 2];
            let mut g = Matrix2::zeros();
            for a in 0..npc {
                let grad = ji.transpose() * nalgebra::Vector2::new(gr[a][0], gr[a][1]);
                for c in 0..2 {
                    let v = u[2 * nodes[a] + c];
                    uh[c] += n[a] * v;
                    g[(c, 0)] += v * grad[0];
                    g[(c, 1)] += v * grad[1];
                }
            }
            let ue = exact(x);
            l2 += w * det * ((uh[0] - ue[0]).powi(2) + (uh[1] - ue[1]).powi(2));
            h1 += w * det * (g - exact_gradient(x)).norm_squared();
        }
    }
    (l2.sqrt(), h1.sqrt())
}

fn rates(degree: Degree, quadrature: usize) -> (Vec<(f64, f64)>, f64, f64) {
    let g = Geometry::rectangle([0.0, 0.0], [1.0, 1.0]);
    let mut mesh = mesh_geometry(&g, &MeshSizing::uniform(0.25)).unwrap();
    let mut errors = Vec::new();
    for _ in 0..3 {
        mesh = mesh.refine_uniformly(Some(&g));
        errors.push(solve_and_measure(&mesh, degree, quadrature));
    }
    let rate = |a: f64, b: f64| (a / b).log2();
    let n = errors.len();
    let l2 = rate(errors[n - 2].0, errors[n - 1].0);
    let h1 = rate(errors[n - 2].1, errors[n - 1].1);
    println!(
        "{degree:?}, quadrature degree {quadrature}: errors (L2, H1) {errors:?}, rates L2 {l2:.2}, H1 {h1:.2}"
    );
    (errors, l2, h1)
}

#[test]
fn p1_converges_at_rates_two_in_l2_and_one_in_h1() {
    let (_, l2, h1) = rates(Degree::P1, 1);
    assert!(l2 > 1.8 && h1 > 0.9, "L2 {l2}, H1 {h1}");
}

#[test]
fn p2_converges_at_rates_three_in_l2_and_two_in_h1() {
    let (_, l2, h1) = rates(Degree::P2, 4);
    assert!(l2 > 2.8 && h1 > 1.8, "L2 {l2}, H1 {h1}");
}

/// The default 3-point rule (degree 2) for P2 keeps both rates (degree 2p − 2 = 2 suffices) and
/// costs less than 1 % of L2 error against the degree-4 rule on the finest mesh.
#[test]
fn p2_with_the_default_three_point_rule() {
    let (e2, l2, h1) = rates(Degree::P2, 2);
    let (e4, _, _) = rates(Degree::P2, 4);
    assert!(h1 > 1.8, "H1 {h1}");
    assert!(l2 > 2.8, "L2 {l2}");
    assert!((e2[2].0 - e4[2].0).abs() < 0.01 * e4[2].0);
    println!(
        "finest-mesh L2 error: degree 2 rule {:.3e}, degree 4 rule {:.3e}",
        e2[2].0, e4[2].0
    );
}
