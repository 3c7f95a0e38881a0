//! Particles (cells, clusters, active beads): the holes Γ_i of the geometry and how they load
//! the matrix (MODEL.md §4). The one home of a particle's boundary target, used by the
//! prescribed dofs, the starting field and the spring energy alike.

use serde::{Deserialize, Serialize};

use crate::error::{FemError, positive};
use crate::geometry::{Circle, Point};

/// How a particle boundary Γ_i is loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleModel {
    /// Stiff active particle (eq. 5.5, PNIPAAm beads, k = 10 in the paper):
    /// (k/2)|y − z_i − (1 − u0/R_i)(x − z̄_i)|² = (k/2)|u − u*|², u* the boundary displacement.
    StiffParticle,
    /// Soft cluster (eq. 2.5, cell clusters and acini, k = 1): (k/2)(|y − z_i| − (R_i − u0))².
    SoftCluster,
    /// The displacement (z_i − z̄_i) − u0 (x − z̄_i)/R_i imposed on Γ_i as a Dirichlet condition,
    /// z_i the centre where the load holds it (the reference centre unless moved).
    Prescribed,
}

impl ParticleModel {
    /// Whether Γ_i carries a spring energy (rather than prescribed dofs).
    pub fn has_springs(self) -> bool {
        self != ParticleModel::Prescribed
    }
}

/// One particle: hole `hole` of the geometry, its reference centre z̄ and radius R.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    pub hole: usize,
    pub centre: Point,
    pub radius: f64,
}

/// The particles of a scene and their common model.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSet {
    pub model: ParticleModel,
    /// Spring stiffness k (unused when prescribed).
    pub k: f64,
    /// Centres z_i are unknowns (appended to x, two per particle) when true; otherwise they
    /// are held where the load puts them.
    pub free_centres: bool,
    pub particles: Vec<Particle>,
}

impl ParticleSet {
    /// One particle on each hole, in order (particle i on hole i).
    pub fn on_holes(holes: &[Circle], model: ParticleModel, k: f64, free_centres: bool) -> Self {
        Self {
            model,
            k,
            free_centres,
            particles: holes
                .iter()
                .enumerate()
                .map(|(hole, h)| Particle {
                    hole,
                    centre: h.centre,
                    radius: h.radius,
                })
                .collect(),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), FemError> {
        if self.model.has_springs() {
            positive("spring stiffness k", self.k)?;
        }
        if self.free_centres && !self.model.has_springs() {
            return Err(FemError::PrescribedCentresFree);
        }
        for (i, p) in self.particles.iter().enumerate() {
            positive(&format!("particle {i} radius"), p.radius)?;
        }
        Ok(())
    }

    /// Centre unknowns in x: two per particle when centres are free.
    pub fn n_centre_unknowns(&self) -> usize {
        if self.free_centres {
            2 * self.particles.len()
        } else {
            0
        }
    }

    /// The reference centres, flattened (the start of the centre unknowns).
    pub fn reference_centres(&self) -> Vec<f64> {
        self.particles.iter().flat_map(|p| p.centre).collect()
    }
}

/// What changes between load steps: each particle's radius contraction u0 (> 0 contracts) and,
/// when centres are not unknowns, where they are held (held centres with free centres are an
/// error: the unknowns decide where free centres are).
#[derive(Debug, Clone, PartialEq)]
pub struct Load {
    pub contraction: Vec<f64>,
    /// Held centres z_i; `None` holds them at the reference centres.
    pub centres: Option<Vec<Point>>,
}

impl Load {
    /// Contraction `contraction[i]` of particle i, centres at rest.
    pub fn contraction(contraction: Vec<f64>) -> Self {
        Self {
            contraction,
            centres: None,
        }
    }

    /// No contraction, centres at rest.
    pub fn none(particles: usize) -> Self {
        Self::contraction(vec![0.0; particles])
    }

    pub(crate) fn validate(&self, set: &ParticleSet) -> Result<(), FemError> {
        let n = set.particles.len();
        if self.contraction.len() != n {
            return Err(FemError::LoadLength {
                what: "contraction",
                got: self.contraction.len(),
                particles: n,
            });
        }
        if let Some(c) = &self.centres {
            if set.free_centres {
                return Err(FemError::HeldCentresButFree);
            }
            if c.len() != n {
                return Err(FemError::LoadLength {
                    what: "centres",
                    got: c.len(),
                    particles: n,
                });
            }
        }
        for (i, (&u0, p)) in self.contraction.iter().zip(&set.particles).enumerate() {
            if !(u0.abs() < p.radius) {
                return Err(FemError::OutOfRange {
                    field: format!("particle {i} contraction"),
                    value: u0,
                    allowed: "-R < u0 < R (R the particle radius)",
                });
            }
        }
        Ok(())
    }

    /// The held centre of particle i.
    pub fn centre(&self, set: &ParticleSet, i: usize) -> Point {
        match &self.centres {
            Some(c) => c[i],
            None => set.particles[i].centre,
        }
    }
}

impl Particle {
    /// The displacement the particle imposes at a point x of Γ_i when it has contracted by u0
    /// and its centre is at z: the motion of the centre and the radial contraction,
    /// u*(x) = (z − z̄) − (u0/R)(x − z̄). The one formula of a particle's boundary target: the
    /// prescribed dofs are u*, the stiff-particle spring (eq. 5.5) is (k/2)|u − u*|², and the
    /// starting field spreads u* into the matrix.
    pub fn boundary_displacement(&self, u0: f64, z: Point, x: Point) -> [f64; 2] {
        let s = u0 / self.radius;
        let (c, d) = (self.centre, [x[0] - self.centre[0], x[1] - self.centre[1]]);
        [z[0] - c[0] - s * d[0], z[1] - c[1] - s * d[1]]
    }
}

/// The starting displacement at x: each particle's boundary displacement spread into the
/// matrix as a decaying field, u*_i(x) R_i²/|x − z̄_i|² (|x − z̄_i| clamped to ≥ R_i), blended by
/// inverse distance to the particle boundaries so that it is exactly u*_i on each Γ_i. A start
/// with no inverted cell, even where P2 cells between close particles are small.
pub fn starting_displacement(set: &ParticleSet, load: &Load, x: Point) -> [f64; 2] {
    let fields: Vec<([f64; 2], f64)> = set
        .particles
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let d = [x[0] - p.centre[0], x[1] - p.centre[1]];
            let r2 = (d[0] * d[0] + d[1] * d[1]).max(p.radius * p.radius);
            let gap = (r2.sqrt() - p.radius).max(0.0);
            let decay = p.radius * p.radius / r2;
            let u = p.boundary_displacement(load.contraction[i], load.centre(set, i), x);
            ([decay * u[0], decay * u[1]], gap)
        })
        .collect();
    if let Some(&(f, _)) = fields.iter().find(|(_, g)| *g <= 1e-12) {
        return f;
    }
    let total: f64 = fields.iter().map(|(_, g)| 1.0 / g).sum();
    let mut u = [0.0; 2];
    for (f, g) in &fields {
        u[0] += f[0] / g / total;
        u[1] += f[1] / g / total;
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> ParticleSet {
        let holes = crate::Geometry::disk_with_pair(10.0, 3.0, [1.0, 1.5]).holes;
        ParticleSet::on_holes(&holes, ParticleModel::StiffParticle, 10.0, false)
    }

    #[test]
    fn the_boundary_displacement_moves_the_centre_and_contracts_radially() {
        let p = pair().particles[1];
        let (u0, z) = (0.3, [3.2, -0.1]);
        for k in 0..8 {
            let t = k as f64 * std::f64::consts::FRAC_PI_4;
            let n = [t.cos(), t.sin()];
            let x = [p.centre[0] + p.radius * n[0], p.centre[1] + p.radius * n[1]];
            let u = p.boundary_displacement(u0, z, x);
            // y = x + u lies on the circle of radius R − u0 about z.
            let y = [x[0] + u[0] - z[0], x[1] + u[1] - z[1]];
            assert!((y[0].hypot(y[1]) - (p.radius - u0)).abs() < 1e-14);
            assert!((y[0] * n[1] - y[1] * n[0]).abs() < 1e-14, "radial");
        }
    }

    #[test]
    fn the_starting_field_is_the_boundary_displacement_on_each_boundary_and_decays() {
        let set = pair();
        let load = Load {
            contraction: vec![0.2, -0.4],
            centres: Some(vec![[-3.1, 0.0], [3.0, 0.1]]),
        };
        for (i, p) in set.particles.iter().enumerate() {
            let x = [p.centre[0], p.centre[1] + p.radius];
            let expected = p.boundary_displacement(load.contraction[i], load.centre(&set, i), x);
            assert_eq!(starting_displacement(&set, &load, x), expected);
        }
        // Far away each field is at most |u0| R/r + |z − z̄| R²/r², and the blend a mean.
        let x = [0.0, 40.0];
        let bound = set
            .particles
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let r = (x[0] - p.centre[0]).hypot(x[1] - p.centre[1]);
                let z = load.centre(&set, i);
                let shift = (z[0] - p.centre[0]).hypot(z[1] - p.centre[1]);
                load.contraction[i].abs() * p.radius / r + shift * p.radius * p.radius / (r * r)
            })
            .fold(0.0, f64::max);
        let far = starting_displacement(&set, &load, x);
        assert!(far[0].hypot(far[1]) <= bound, "{far:?} vs {bound}");
        assert!(bound < 0.02);
    }
}
