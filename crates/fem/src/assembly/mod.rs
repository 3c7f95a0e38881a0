//! The discrete energy Π(x) = ∫_Ω W(I + ∇u) + Σ_i ∫_{Γ_i} c(y, z_i) + G_ε(u) over the free
//! unknowns x, as one functional composed of separate terms over one element driver:
//!
//! | module | owns |
//! |---|---|
//! | `cells` | J⁻¹ and det J per cell, computed once per mesh and shared by every term |
//! | `driver` | the chunked, deterministic element loop, the gather pass, [`Workspace`] |
//! | `bulk` | the cell kernels of ∫ W(F): energy + gradient, Hessian–vector product, cell matrix |
//! | `springs` | the particle springs on Γ_i, with free or held centres |
//! | `higher_gradient` | G_ε by symmetric interior penalty on P2 (a fixed sparse form) |
//! | `hessian` | Hessian–vector products, triplets, the sparse Hessian's pattern and its lower triangle |
//!
//! Only the terms a scene needs exist: no spring edges without springs, no centre unknowns
//! when centres are held, no G_ε matrix when ε = 0. The load (contractions, held centres,
//! prescribed particle values) is a parameter: [`EnergyFunctional::set_load`] changes it
//! without rebuilding anything that depends on the mesh.

mod bulk;
mod cells;
mod driver;
mod hessian;
mod higher_gradient;
mod springs;

use energy::StrainEnergy;
use nalgebra::Matrix2;
use serde::Serialize;

use crate::dofs::{CellDofs, DofMap};
use crate::error::FemError;
use crate::geometry::Point;
use crate::mesh::{BoundaryTag, Mesh};
use crate::particles::{Load, ParticleModel, ParticleSet};
use crate::space::{Degree, Space};

use bulk::{BulkQuadrature, deformation_gradient};
use cells::CellGeometry;
pub use driver::{Parallelism, Workspace};
use driver::{element_pass, gather_pass};
pub use hessian::HessianPattern;
use higher_gradient::HigherGradient;
pub use higher_gradient::check_higher_gradient;
use springs::{Centres, Springs};

/// Energy parts at a state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyParts {
    pub bulk: f64,
    pub springs: f64,
    /// G_ε (0 when ε = 0).
    pub higher_gradient: f64,
    pub total: f64,
}

/// The particles of a functional with their current load.
struct Loaded {
    set: ParticleSet,
    load: Load,
    /// The nodes (index, reference position) of each prescribed particle's boundary (empty
    /// unless prescribed).
    prescribed_nodes: Vec<Vec<(usize, Point)>>,
}

impl Loaded {
    /// Writes the boundary displacement of the current load into the prescribed dofs.
    fn write_prescribed_values(&self, dofs: &mut DofMap) {
        for (i, nodes) in self.prescribed_nodes.iter().enumerate() {
            let part = &self.set.particles[i];
            let (u0, z) = (self.load.contraction[i], self.load.centre(&self.set, i));
            for &(n, x) in nodes {
                let v = part.boundary_displacement(u0, z, x);
                dofs.fixed_values[2 * n] = v[0];
                dofs.fixed_values[2 * n + 1] = v[1];
            }
        }
    }
}

/// The unknowns grouped by displacement component ([`EnergyFunctional::component_blocks`]).
pub struct ComponentBlocks {
    /// `unknowns[c][i]`: point i's component c.
    pub unknowns: Vec<Vec<usize>>,
    /// Each point's reference position.
    pub positions: Vec<Point>,
}

/// The assembled discrete energy over a fixed mesh, space and free set.
pub struct EnergyFunctional<S> {
    density: S,
    degree: Degree,
    cells: CellGeometry,
    quadrature: BulkQuadrature,
    dofs: DofMap,
    cell_dofs: CellDofs,
    particles: Option<Loaded>,
    springs: Option<Springs>,
    higher_gradient: Option<HigherGradient>,
}

/// Builds an [`EnergyFunctional`]: the bulk density on a mesh and space, then whatever else
/// the scene has.
pub struct FunctionalBuilder<'m, S> {
    mesh: &'m Mesh,
    space: &'m Space,
    density: S,
    dofs: Option<DofMap>,
    quadrature_degree: usize,
    particles: Option<(ParticleSet, Load)>,
    higher_gradient: Option<(f64, f64)>,
}

impl<'m, S: StrainEnergy> FunctionalBuilder<'m, S> {
    /// Prescribed dofs other than the particles' (for example the outer boundary); default:
    /// every dof free.
    pub fn dofs(mut self, dofs: DofMap) -> Self {
        self.dofs = Some(dofs);
        self
    }

    /// Degree of the triangle rule for P2 (default 2; P1 has constant F and uses one point).
    pub fn quadrature_degree(mut self, degree: usize) -> Self {
        self.quadrature_degree = degree;
        self
    }

    /// The particles on the holes, under `load`: springs for stiff particles and soft
    /// clusters, fixed boundary dofs for prescribed ones.
    pub fn particles(mut self, set: ParticleSet, load: Load) -> Self {
        self.particles = Some((set, load));
        self
    }

    /// The higher-gradient term G_ε with interior-penalty parameter `alpha`; ε = 0 builds
    /// nothing.
    pub fn higher_gradient(mut self, epsilon: f64, alpha: f64) -> Self {
        self.higher_gradient = Some((epsilon, alpha));
        self
    }

    pub fn build(self) -> Result<EnergyFunctional<S>, FemError> {
        let FunctionalBuilder {
            mesh,
            space,
            density,
            dofs,
            quadrature_degree,
            particles,
            higher_gradient,
        } = self;
        let mut dofs = dofs.unwrap_or_else(|| DofMap::all_free(space));
        dofs.check(space)?;
        let particles = match particles {
            None => None,
            Some((set, load)) => {
                set.validate()?;
                load.validate(&set)?;
                let mut prescribed_nodes = vec![Vec::new(); set.particles.len()];
                if set.model == ParticleModel::Prescribed {
                    for (i, p) in set.particles.iter().enumerate() {
                        let nodes = space.nodes_on(mesh, BoundaryTag::Hole(p.hole));
                        if nodes.is_empty() {
                            return Err(FemError::NoParticleEdges {
                                particle: i,
                                hole: p.hole,
                            });
                        }
                        // Fixed here; their values are the load's, written below.
                        dofs.fix_nodes(space, &nodes, |_| [0.0, 0.0]);
                        prescribed_nodes[i] = nodes.iter().map(|&n| (n, space.nodes[n])).collect();
                    }
                }
                let loaded = Loaded {
                    set,
                    load,
                    prescribed_nodes,
                };
                loaded.write_prescribed_values(&mut dofs);
                Some(loaded)
            }
        };
        let quadrature = BulkQuadrature::new(space.degree, quadrature_degree);
        let cells = CellGeometry::new(mesh, space, &quadrature.points)?;
        let springs = match &particles {
            Some(p) if p.set.model.has_springs() => Some(Springs::new(mesh, space, &dofs, &p.set)?),
            _ => None,
        };
        let higher_gradient = match higher_gradient {
            Some((epsilon, alpha)) => {
                check_higher_gradient(space.degree, epsilon)?;
                if epsilon > 0.0 {
                    Some(HigherGradient::new(
                        mesh, space, &cells, &dofs, epsilon, alpha,
                    )?)
                } else {
                    None
                }
            }
            None => None,
        };
        Ok(EnergyFunctional {
            density,
            degree: space.degree,
            quadrature,
            cell_dofs: CellDofs::new(space, &dofs),
            cells,
            dofs,
            particles,
            springs,
            higher_gradient,
        })
    }
}

impl<S: StrainEnergy> EnergyFunctional<S> {
    /// Starts a functional with the bulk density on `mesh` and `space`.
    pub fn builder<'m>(mesh: &'m Mesh, space: &'m Space, density: S) -> FunctionalBuilder<'m, S> {
        FunctionalBuilder {
            mesh,
            space,
            density,
            dofs: None,
            quadrature_degree: 2,
            particles: None,
            higher_gradient: None,
        }
    }

    /// Changes the load: contractions, held centres and the prescribed values of prescribed
    /// particles. The free set, and so every unknown's index, stays as it is.
    pub fn set_load(&mut self, load: &Load) -> Result<(), FemError> {
        let Some(p) = &mut self.particles else {
            // Nothing to load: an empty load is a no-op, anything else a mistake.
            if load.contraction.is_empty() && load.centres.is_none() {
                return Ok(());
            }
            return Err(FemError::NoParticles {
                contractions: load.contraction.len(),
            });
        };
        load.validate(&p.set)?;
        p.load = load.clone();
        p.write_prescribed_values(&mut self.dofs);
        Ok(())
    }

    /// The current load, when the functional has particles.
    pub fn load(&self) -> Option<&Load> {
        self.particles.as_ref().map(|p| &p.load)
    }

    /// The particles, when the functional has any.
    pub fn particles(&self) -> Option<&ParticleSet> {
        self.particles.as_ref().map(|p| &p.set)
    }

    /// Scratch space for evaluations, sized for this functional.
    pub fn workspace(&self, parallelism: Parallelism) -> Workspace {
        Workspace::with_len(parallelism, self.cells.len() * self.cell_dofs.stride)
    }

    pub fn density(&self) -> &S {
        &self.density
    }

    /// The dof map with the prescribed values of the current load.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// Unknowns: free displacement dofs, then two per particle when centres are free.
    pub fn dim(&self) -> usize {
        self.dofs.n_free + self.n_centre_unknowns()
    }

    /// The unknowns by displacement component: `unknowns[c][i]` is point i's component c,
    /// the points being the nodes with every component free (in node order), then the free
    /// centres, with their reference positions. Unknowns of a node with some components
    /// prescribed are in no block. What [`optim::ComponentBlockPreconditioner`] takes.
    pub fn component_blocks(&self, space: &Space) -> ComponentBlocks {
        const COMPONENTS: usize = 2;
        let mut unknowns = vec![Vec::new(); COMPONENTS];
        let mut positions = Vec::new();
        for (node, dofs) in self.dofs.free_index.chunks(COMPONENTS).enumerate() {
            if let Some(free) = dofs.iter().copied().collect::<Option<Vec<usize>>>() {
                for (b, k) in unknowns.iter_mut().zip(free) {
                    b.push(k);
                }
                positions.push(space.nodes[node]);
            }
        }
        if let Some(p) = self.particles.as_ref().filter(|p| p.set.free_centres) {
            for (centre, particle) in p.set.particles.iter().enumerate() {
                for (c, b) in unknowns.iter_mut().enumerate() {
                    b.push(self.dofs.n_free + COMPONENTS * centre + c);
                }
                positions.push(particle.centre);
            }
        }
        ComponentBlocks {
            unknowns,
            positions,
        }
    }

    fn n_centre_unknowns(&self) -> usize {
        self.particles
            .as_ref()
            .map_or(0, |p| p.set.n_centre_unknowns())
    }

    /// How many cells have a curved (isoparametric) map.
    pub fn curved_cells(&self) -> usize {
        self.cells.curved_cells()
    }

    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The unknowns for a full displacement `u` (two entries per node): its free values, then
    /// the reference centres when centres are unknowns. The inverse of [`Self::centres`] and
    /// [`DofMap::expand`].
    pub fn unknowns(&self, u: &[f64]) -> Vec<f64> {
        let mut x = self.dofs.restrict(u);
        if let Some(p) = &self.particles {
            if p.set.free_centres {
                x.extend(p.set.reference_centres());
            }
        }
        x
    }

    /// The centres z_i at x: the centre unknowns, or where the load holds them.
    pub fn centres(&self, x: &[f64]) -> Vec<Point> {
        let Some(p) = &self.particles else {
            return Vec::new();
        };
        if p.set.free_centres {
            x[self.dofs.n_free..]
                .chunks(2)
                .map(|c| [c[0], c[1]])
                .collect()
        } else {
            (0..p.set.particles.len())
                .map(|i| p.load.centre(&p.set, i))
                .collect()
        }
    }

    fn centre_view(&self) -> Option<(&Springs, Centres<'_>)> {
        let springs = self.springs.as_ref()?;
        let p = self.particles.as_ref()?;
        Some((
            springs,
            Centres {
                set: &p.set,
                load: &p.load,
                first: self.dofs.n_free,
            },
        ))
    }

    /// Π(x), writing ∇Π(x) into `gradient`. +∞ when some quadrature point has det F ≤ 0 (or
    /// beyond the density's barrier); the gradient is then unspecified.
    pub fn value_and_gradient(&self, x: &[f64], gradient: &mut [f64], ws: &mut Workspace) -> f64 {
        let (n, stride) = (self.cells.len(), self.cell_dofs.stride);
        let bulk = match self.degree {
            Degree::P1 => element_pass(ws, n, stride, &|c, out| self.bulk_chunk::<3>(x, c, out)),
            Degree::P2 => element_pass(ws, n, stride, &|c, out| self.bulk_chunk::<6>(x, c, out)),
        };
        if !bulk.is_finite() {
            return f64::INFINITY;
        }
        let n_free = self.dofs.n_free;
        gather_pass(ws, &self.cell_dofs, &mut gradient[..n_free]);
        gradient[n_free..].fill(0.0);
        let springs = self.spring_energy(x, Some(gradient));
        bulk + springs + self.higher_gradient_energy(x, Some(gradient), ws)
    }

    fn spring_energy(&self, x: &[f64], gradient: Option<&mut [f64]>) -> f64 {
        self.centre_view()
            .map_or(0.0, |(s, c)| s.energy(x, &self.dofs, &c, gradient))
    }

    fn higher_gradient_energy(
        &self,
        x: &[f64],
        gradient: Option<&mut [f64]>,
        ws: &mut Workspace,
    ) -> f64 {
        self.higher_gradient
            .as_ref()
            .map_or(0.0, |h| h.energy(x, &self.dofs, gradient, ws))
    }

    /// The bulk, spring and higher-gradient parts of Π(x). For reports: it makes its own
    /// workspace and runs on the calling thread.
    pub fn energy_parts(&self, x: &[f64]) -> EnergyParts {
        let mut g = vec![0.0; self.dim()];
        let mut ws = self.workspace(Parallelism::Serial);
        let total = self.value_and_gradient(x, &mut g, &mut ws);
        let springs = self.spring_energy(x, None);
        let higher_gradient = self.higher_gradient_energy(x, None, &mut ws);
        EnergyParts {
            bulk: total - springs - higher_gradient,
            springs,
            higher_gradient,
            total,
        }
    }

    /// F at the centroid of every cell.
    pub fn cell_deformation_gradients(&self, x: &[f64]) -> Vec<Matrix2<f64>> {
        let grads = self.degree.shape_gradients([1.0 / 3.0, 1.0 / 3.0]);
        (0..self.cells.len())
            .map(|cell| {
                let ji = self.cells.jinv_at_centroid(cell);
                match self.degree {
                    Degree::P1 => {
                        deformation_gradient::<3>(&self.cell_values::<3>(x, cell), &grads, ji)
                    }
                    Degree::P2 => {
                        deformation_gradient::<6>(&self.cell_values::<6>(x, cell), &grads, ji)
                    }
                }
            })
            .collect()
    }
}
