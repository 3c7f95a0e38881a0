//! Numbers that characterise a solution (MODEL.md §7).

use energy::{WellSearch, find_wells, standard_uniaxial_analysis};
use fem::io::CellFields;
use fem::{EnergyParts, centroid};
use serde::Serialize;

use crate::solve::Solution;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub energy: EnergyParts,
    pub min_j: f64,
    pub max_density_ratio: f64,
    /// Cells count as densified where J < `densified_below_j`, the middle of the uniaxial
    /// spinodal interval of the material (between its two stable branches).
    pub densified_below_j: f64,
    pub densified_area_fraction: f64,
    /// Pairs (i, j) of particles joined by one connected densified region (cells connected
    /// through shared vertices, reaching within 0.25 R of both particle boundaries).
    pub tethers: Vec<[usize; 2]>,
    /// Whether particles 0 and 1 are joined.
    pub tether: bool,
    pub centres: Vec<[f64; 2]>,
    pub centre_displacements: Vec<[f64; 2]>,
    /// Deformed distance between centres 0 and 1 minus the reference one (negative: closer).
    pub centre_distance_change: Option<f64>,
    /// Densified runs on a circle of radius 1.5 R around each particle (reference configuration).
    pub radial_bands: Vec<usize>,
    /// Fraction of a circle of radius 1.1 R around each particle that is densified: near 1 for
    /// the ring around an expanding particle, small for the bands of a contracting one.
    pub ring_coverage: Vec<f64>,
    pub cells: usize,
    pub dofs: usize,
    /// Wells (λ1, λ2) the phase field refers to.
    pub wells: Vec<(f64, f64)>,
}

/// The middle of the uniaxial unstable interval, or 0.5 when the density has none.
pub fn densified_threshold(preset_density: &energy::FibreDensity) -> f64 {
    let u = standard_uniaxial_analysis(preset_density);
    u.unstable.first().map_or(0.5, |[a, b]| 0.5 * (a + b))
}

/// Point location on the reference mesh by a uniform bucket grid.
struct Locator<'a> {
    sol: &'a Solution,
    lo: [f64; 2],
    cell: f64,
    n: [usize; 2],
    buckets: Vec<Vec<usize>>,
}

impl<'a> Locator<'a> {
    fn new(sol: &'a Solution) -> Self {
        let v = &sol.mesh.vertices;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in v {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let m = sol.mesh.triangles.len().max(1);
        let cell = ((hi[0] - lo[0]) * (hi[1] - lo[1]) / m as f64).sqrt() * 2.0;
        let n = [
            ((hi[0] - lo[0]) / cell).ceil() as usize + 1,
            ((hi[1] - lo[1]) / cell).ceil() as usize + 1,
        ];
        let mut buckets = vec![Vec::new(); n[0] * n[1]];
        for (t, tri) in sol.mesh.triangles.iter().enumerate() {
            let p = tri.map(|i| v[i]);
            let bx0 =
                ((p.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min) - lo[0]) / cell) as usize;
            let bx1 = ((p.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max) - lo[0]) / cell)
                as usize;
            let by0 =
                ((p.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min) - lo[1]) / cell) as usize;
            let by1 = ((p.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max) - lo[1]) / cell)
                as usize;
            for bx in bx0..=bx1.min(n[0] - 1) {
                for by in by0..=by1.min(n[1] - 1) {
                    buckets[bx * n[1] + by].push(t);
                }
            }
        }
        Self {
            sol,
            lo,
            cell,
            n,
            buckets,
        }
    }

    fn find(&self, p: [f64; 2]) -> Option<usize> {
        let bx = ((p[0] - self.lo[0]) / self.cell).floor();
        let by = ((p[1] - self.lo[1]) / self.cell).floor();
        if bx < 0.0 || by < 0.0 || bx as usize >= self.n[0] || by as usize >= self.n[1] {
            return None;
        }
        let v = &self.sol.mesh.vertices;
        self.buckets[bx as usize * self.n[1] + by as usize]
            .iter()
            .copied()
            .find(|&t| {
                let [a, b, c] = self.sol.mesh.triangles[t].map(|i| v[i]);
                let s = |u: [f64; 2], w: [f64; 2]| {
                    (w[0] - u[0]) * (p[1] - u[1]) - (w[1] - u[1]) * (p[0] - u[0])
                };
                s(a, b) >= 0.0 && s(b, c) >= 0.0 && s(c, a) >= 0.0
            })
    }
}

/// Cell fields of the solution with phases against the material's wells.
pub fn cell_fields(sol: &Solution) -> (CellFields, Vec<(f64, f64)>) {
    let density = sol.functional.density();
    let wells: Vec<(f64, f64)> = find_wells(density, &WellSearch::default())
        .iter()
        .map(|w| (w.lambda1, w.lambda2))
        .collect();
    let f = sol.functional.cell_deformation_gradients(&sol.x);
    (CellFields::from_gradients(&f, &wells), wells)
}

pub fn analyse(sol: &Solution) -> Analysis {
    let (fields, wells) = cell_fields(sol);
    analyse_fields(sol, &fields, wells)
}

/// [`analyse`] with the cell fields (and the wells their phases refer to) already computed.
pub fn analyse_fields(sol: &Solution, fields: &CellFields, wells: Vec<(f64, f64)>) -> Analysis {
    let density = sol.functional.density();
    let threshold = densified_threshold(density);
    let mesh = &sol.mesh;
    let n = mesh.triangles.len();
    let densified: Vec<bool> = fields.det_f.iter().map(|&j| j < threshold).collect();
    let area: f64 = (0..n).map(|t| mesh.area(t)).sum();
    let dense_area: f64 = (0..n)
        .filter(|&t| densified[t])
        .map(|t| mesh.area(t))
        .sum::<f64>()
        + 0.0;
    // Connected densified regions: cells sharing a vertex (thin bands one cell wide still connect).
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut first_at_vertex = vec![usize::MAX; mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if !densified[t] {
            continue;
        }
        for &v in tri {
            if first_at_vertex[v] == usize::MAX {
                first_at_vertex[v] = t;
            } else {
                let (ra, rb) = (root(&mut parent, first_at_vertex[v]), root(&mut parent, t));
                parent[ra] = rb;
            }
        }
    }
    // A region touches particle i when one of its cells lies within 0.25 R_i of Γ_i: the paper's
    // split tethers meet the particle in thin bands that need not reach the boundary cells.
    let holes_g = &sol.scenario.geometry.holes;
    let holes = holes_g.len();
    let mut touching: Vec<Vec<usize>> = vec![Vec::new(); holes];
    for (t, _) in densified.iter().enumerate().filter(|(_, d)| **d) {
        let p = mesh.corners(t);
        let c = centroid(p);
        for (i, h) in holes_g.iter().enumerate() {
            if (c[0] - h.centre[0]).hypot(c[1] - h.centre[1]) - h.radius < 0.25 * h.radius {
                let r = root(&mut parent, t);
                touching[i].push(r);
            }
        }
    }
    for list in touching.iter_mut() {
        list.sort_unstable();
        list.dedup();
    }
    let mut tethers = Vec::new();
    for i in 0..holes {
        for j in i + 1..holes {
            if touching[i]
                .iter()
                .any(|r| touching[j].binary_search(r).is_ok())
            {
                tethers.push([i, j]);
            }
        }
    }
    let tether = tethers.contains(&[0, 1]);
    // Densified flags on circles around each particle, in the reference configuration.
    let locator = Locator::new(sol);
    let samples = 720;
    let circle = |h: &fem::Circle, factor: f64| -> Vec<bool> {
        (0..samples)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / samples as f64;
                let r = factor * h.radius;
                let p = [h.centre[0] + r * t.cos(), h.centre[1] + r * t.sin()];
                locator.find(p).is_some_and(|c| densified[c])
            })
            .collect()
    };
    let radial_bands = holes_g
        .iter()
        .map(|h| {
            let flags = circle(h, 1.5);
            if flags.iter().all(|&f| f) {
                return 1;
            }
            (0..samples)
                .filter(|&k| flags[k] && !flags[(k + samples - 1) % samples])
                .count()
        })
        .collect();
    let ring_coverage = holes_g
        .iter()
        .map(|h| circle(h, 1.1).iter().filter(|&&f| f).count() as f64 / samples as f64)
        .collect();
    let reference: Vec<[f64; 2]> = sol
        .scenario
        .geometry
        .holes
        .iter()
        .map(|h| h.centre)
        .collect();
    let centre_displacements: Vec<[f64; 2]> = sol
        .centres
        .iter()
        .zip(&reference)
        .map(|(z, r)| [z[0] - r[0], z[1] - r[1]])
        .collect();
    let centre_distance_change = (holes >= 2).then(|| {
        let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        d(sol.centres[0], sol.centres[1]) - d(reference[0], reference[1])
    });
    Analysis {
        energy: sol.functional.energy_parts(&sol.x),
        min_j: fields.det_f.iter().copied().fold(f64::INFINITY, f64::min),
        max_density_ratio: fields.density_ratio.iter().copied().fold(0.0, f64::max),
        densified_below_j: threshold,
        densified_area_fraction: dense_area / area,
        tethers,
        tether,
        centres: sol.centres.clone(),
        centre_displacements,
        centre_distance_change,
        radial_bands,
        ring_coverage,
        cells: n,
        dofs: sol.functional.dim(),
        wells,
    }
}
