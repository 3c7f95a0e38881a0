//! Particles (cells, clusters, active beads): the holes Γ_i of the geometry and how they load
//! the matrix (MODEL.md §4). The one home of a particle's boundary target, used by the
//! prescribed dofs, the starting field and the spring energy alike.

use serde::{Deserialize, Serialize};

use crate::error::{FemError, positive};
use crate::geometry::Point;

/// How a particle boundary Γ_i is loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleModel {
    /// Stiff active particle (eq. 5.5, PNIPAAm beads, k = 10 in the paper):
    /// (k/2)|y − z_i − (1 − u0/R_i)(x − z̄_i)|².
    StiffParticle,
    /// Soft cluster (eq. 2.5, cell clusters and acini, k = 1): (k/2)(|y − z_i| − (R_i − u0))².
    SoftCluster,
    /// The radial displacement −u0 (x − z̄_i)/R_i imposed on Γ_i as a Dirichlet condition;
    /// centres do not move.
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
/// when centres are not unknowns, where they are held.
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
    /// The prescribed displacement u = −u0 (x − z̄)/R at a point x of Γ_i.
    pub fn prescribed_displacement(&self, u0: f64, x: Point) -> [f64; 2] {
        let (c, r) = (self.centre, self.radius);
        [-u0 * (x[0] - c[0]) / r, -u0 * (x[1] - c[1]) / r]
    }

    /// The decaying radial field −u0 R (x − z̄)/|x − z̄|² (|x − z̄| clamped to ≥ R), which is
    /// the prescribed displacement on Γ_i, and the distance of x from Γ_i.
    pub(crate) fn radial_field(&self, u0: f64, x: Point) -> ([f64; 2], f64) {
        let d = [x[0] - self.centre[0], x[1] - self.centre[1]];
        let r2 = (d[0] * d[0] + d[1] * d[1]).max(self.radius * self.radius);
        let gap = (r2.sqrt() - self.radius).max(0.0);
        (
            [-u0 * self.radius * d[0] / r2, -u0 * self.radius * d[1] / r2],
            gap,
        )
    }
}

/// The starting displacement at x: each particle's contraction spread into the matrix as its
/// decaying radial field, blended by inverse distance to the particle boundaries so that it is
/// exactly the prescribed displacement on each Γ_i. A start with no inverted cell, even where
/// P2 cells between close particles are small.
pub fn starting_displacement(set: &ParticleSet, load: &Load, x: Point) -> [f64; 2] {
    let fields: Vec<([f64; 2], f64)> = set
        .particles
        .iter()
        .zip(&load.contraction)
        .map(|(p, &u0)| p.radial_field(u0, x))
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
