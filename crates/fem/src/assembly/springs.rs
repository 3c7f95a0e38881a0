//! The particle term Σ_i ∫_{Γ_i} c(y, z_i): springs between the matrix boundary Γ_i and its
//! particle (stiff particle, eq. 5.5, or soft cluster, eq. 2.5), with the centres z_i as
//! unknowns or held by the load. Edge integrals by a 3-point Gauss rule on the boundary trace.

use nalgebra::Matrix2;

use crate::dofs::{DofMap, DofRef};
use crate::error::FemError;
use crate::geometry::Point;
use crate::mesh::{BoundaryTag, Mesh};
use crate::particles::{Load, Particle, ParticleModel, ParticleSet};
use crate::quadrature::line_rule;
use crate::space::{Degree, Space};

/// A boundary edge of Γ_i with the dofs of its trace nodes (2 per node, up to 3 nodes).
struct SpringEdge {
    particle: usize,
    dofs: [DofRef; 6],
    nodes: usize,
    a: Point,
    b: Point,
    /// The P2 midpoint node when it is off the chord (a curved, isoparametric edge): the trace
    /// is then the parabola through a, mid, b.
    mid: Option<Point>,
}

/// One quadrature point of a spring edge: weight × length, trace shape values, reference
/// position, displacement and deformed position.
struct SpringPoint {
    wl: f64,
    n: [f64; 3],
    x: Point,
    u: [f64; 2],
    y: Point,
}

/// The spring edges of every particle, found once per mesh.
pub(crate) struct Springs {
    degree: Degree,
    edges: Vec<SpringEdge>,
    rule: (Vec<f64>, Vec<f64>),
}

/// Where the centre of particle i is: unknowns after the displacements, or held by the load.
pub(crate) struct Centres<'a> {
    pub set: &'a ParticleSet,
    pub load: &'a Load,
    /// Index of the first centre unknown (= number of free displacements).
    pub first: usize,
}

impl Centres<'_> {
    #[inline]
    fn of(&self, x: &[f64], i: usize) -> Point {
        if self.set.free_centres {
            let k = self.first + 2 * i;
            [x[k], x[k + 1]]
        } else {
            self.load.centre(self.set, i)
        }
    }
}

impl Springs {
    pub(crate) fn new(
        mesh: &Mesh,
        space: &Space,
        dofs: &DofMap,
        set: &ParticleSet,
    ) -> Result<Self, FemError> {
        let degree = space.degree;
        let mut edges = Vec::new();
        for (pi, part) in set.particles.iter().enumerate() {
            let before = edges.len();
            for (b, e) in mesh.boundary.iter().enumerate() {
                if e.tag != BoundaryTag::Hole(part.hole) {
                    continue;
                }
                let nodes = space.boundary_edge_nodes(mesh, b);
                let nn = degree.nodes_per_edge();
                let mut d = [DofRef::default(); 6];
                for a in 0..nn {
                    for c in 0..2 {
                        d[2 * a + c] = dofs.dof_ref(2 * nodes[a] + c);
                    }
                }
                let (a, b) = (mesh.vertices[e.vertices[0]], mesh.vertices[e.vertices[1]]);
                let mid = (degree == Degree::P2)
                    .then(|| space.nodes[nodes[2]])
                    .filter(|m| {
                        let chord = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                        (m[0] - chord[0]).hypot(m[1] - chord[1])
                            > 1e-12 * (b[0] - a[0]).hypot(b[1] - a[1])
                    });
                edges.push(SpringEdge {
                    particle: pi,
                    dofs: d,
                    nodes: nn,
                    a,
                    b,
                    mid,
                });
            }
            if edges.len() == before {
                return Err(FemError::NoParticleEdges {
                    particle: pi,
                    hole: part.hole,
                });
            }
        }
        let lr = line_rule(3);
        Ok(Self {
            degree,
            edges,
            rule: (lr.points.iter().map(|p| p[0]).collect(), lr.weights),
        })
    }

    fn points<'e>(
        &'e self,
        x: &'e [f64],
        dofs: &'e DofMap,
        e: &'e SpringEdge,
    ) -> impl Iterator<Item = SpringPoint> + 'e {
        let (tq, wq) = &self.rule;
        let chord = (e.b[0] - e.a[0]).hypot(e.b[1] - e.a[1]);
        tq.iter().zip(wq).map(move |(&t, &w)| {
            let n = self.degree.edge_shape(t);
            let (xq, len) = match e.mid {
                None => (
                    [
                        e.a[0] + t * (e.b[0] - e.a[0]),
                        e.a[1] + t * (e.b[1] - e.a[1]),
                    ],
                    chord,
                ),
                Some(m) => {
                    // x(t) = a N0 + b N1 + m N2 with the P2 trace functions, |x'(t)| its
                    // length element.
                    let (d0, d1, d2) = (4.0 * t - 3.0, 4.0 * t - 1.0, 4.0 - 8.0 * t);
                    let x = [0, 1].map(|i| e.a[i] * n[0] + e.b[i] * n[1] + m[i] * n[2]);
                    let dx = [0, 1].map(|i| e.a[i] * d0 + e.b[i] * d1 + m[i] * d2);
                    (x, dx[0].hypot(dx[1]))
                }
            };
            let mut u = [0.0; 2];
            for a in 0..e.nodes {
                u[0] += n[a] * dofs.value(x, e.dofs[2 * a]);
                u[1] += n[a] * dofs.value(x, e.dofs[2 * a + 1]);
            }
            SpringPoint {
                wl: w * len,
                n,
                x: xq,
                u,
                y: [xq[0] + u[0], xq[1] + u[1]],
            }
        })
    }

    /// The spring energy at x, adding its gradient when asked.
    pub(crate) fn energy(
        &self,
        x: &[f64],
        dofs: &DofMap,
        centres: &Centres,
        mut gradient: Option<&mut [f64]>,
    ) -> f64 {
        let set = centres.set;
        let mut energy = 0.0;
        for e in &self.edges {
            let part = &set.particles[e.particle];
            let u0 = centres.load.contraction[e.particle];
            let z = centres.of(x, e.particle);
            for q in self.points(x, dofs, e) {
                let (wl, n) = (q.wl, q.n);
                let (value, dy) = spring_point(set, part, u0, &q, z);
                energy += wl * value;
                if let Some(g) = gradient.as_deref_mut() {
                    for a in 0..e.nodes {
                        for c in 0..2 {
                            if let Some(k) = e.dofs[2 * a + c].free() {
                                g[k] += wl * n[a] * dy[c];
                            }
                        }
                    }
                    if set.free_centres {
                        let k = centres.first + 2 * e.particle;
                        g[k] -= wl * dy[0];
                        g[k + 1] -= wl * dy[1];
                    }
                }
            }
        }
        energy
    }

    /// Calls `push(i, j, value)` for the spring Hessian entries over the unknowns: every pair
    /// of each point's unknowns, zeros included (the sparse Hessian's pattern takes the pairs
    /// from here whatever the state).
    pub(crate) fn hessian(
        &self,
        x: &[f64],
        dofs: &DofMap,
        centres: &Centres,
        push: &mut dyn FnMut(usize, usize, f64),
    ) {
        let set = centres.set;
        for e in &self.edges {
            let part = &set.particles[e.particle];
            let u0 = centres.load.contraction[e.particle];
            let z = centres.of(x, e.particle);
            for SpringPoint { wl, n, y, .. } in self.points(x, dofs, e) {
                let h = spring_point_hessian(set, part, u0, y, z);
                // Unknowns touching this point: (unknown, shape weight, component); a centre
                // enters with weight −1.
                let mut idx: [(Option<usize>, f64, usize); 8] = [(None, 0.0, 0); 8];
                let mut m = 0;
                for a in 0..e.nodes {
                    for c in 0..2 {
                        idx[m] = (e.dofs[2 * a + c].free(), n[a], c);
                        m += 1;
                    }
                }
                if set.free_centres {
                    let k = centres.first + 2 * e.particle;
                    idx[m] = (Some(k), -1.0, 0);
                    idx[m + 1] = (Some(k + 1), -1.0, 1);
                    m += 2;
                }
                for &(di, ni, ci) in &idx[..m] {
                    for &(dj, nj, cj) in &idx[..m] {
                        if let (Some(i), Some(j)) = (di, dj) {
                            // Zeros too: the Hessian's pattern takes these pairs whatever
                            // the state.
                            push(i, j, wl * ni * nj * h[(ci, cj)]);
                        }
                    }
                }
            }
        }
    }
}

/// (c, ∂c/∂y) of the spring density at one boundary quadrature point, centre at z.
fn spring_point(
    set: &ParticleSet,
    p: &Particle,
    u0: f64,
    q: &SpringPoint,
    z: Point,
) -> (f64, [f64; 2]) {
    let k = set.k;
    match set.model {
        ParticleModel::StiffParticle => {
            let target = p.boundary_displacement(u0, z, q.x);
            let r = [q.u[0] - target[0], q.u[1] - target[1]];
            (0.5 * k * (r[0] * r[0] + r[1] * r[1]), [k * r[0], k * r[1]])
        }
        ParticleModel::SoftCluster => {
            let y = q.y;
            let d = [y[0] - z[0], y[1] - z[1]];
            let l = d[0].hypot(d[1]);
            let e = l - (p.radius - u0);
            let f = if l > 0.0 { k * e / l } else { 0.0 };
            (0.5 * k * e * e, [f * d[0], f * d[1]])
        }
        ParticleModel::Prescribed => unreachable!("prescribed particles carry no springs"),
    }
}

/// ∂²c/∂y² (= ∂²c/∂z², = −∂²c/∂y∂z).
fn spring_point_hessian(
    set: &ParticleSet,
    p: &Particle,
    u0: f64,
    y: Point,
    z: Point,
) -> Matrix2<f64> {
    match set.model {
        ParticleModel::StiffParticle => Matrix2::identity() * set.k,
        ParticleModel::SoftCluster => {
            let d = nalgebra::Vector2::new(y[0] - z[0], y[1] - z[1]);
            let l = d.norm();
            if l == 0.0 {
                return Matrix2::zeros();
            }
            let e = l - (p.radius - u0);
            let dd = d * d.transpose() / (l * l);
            (dd + (Matrix2::identity() - dd) * (e / l)) * set.k
        }
        ParticleModel::Prescribed => unreachable!("prescribed particles carry no springs"),
    }
}
