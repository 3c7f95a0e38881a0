//! Numbers that characterise a solution (MODEL.md §7).
//!
//! Everything is measured on the reference mesh from J = det F per cell; a cell is densified
//! where J < the material's [`densified_threshold`]. The measures of structure are built to
//! survive meshes, noise and the diffuse bands of a regularised (ε > 0) run:
//!
//! * **Tethers** ([`tethers`]) are densified paths of a stated minimum width, found
//!   morphologically. Between particles i and j the width is
//!   w = max([`TETHER_MIN_WIDTH_CELLS`] · h_t, [`TETHER_MIN_WIDTH_FRACTION`] · min(R_i, R_j)),
//!   with h_t the size of cell t (the edge of the equilateral triangle of its area). The
//!   densified set is eroded by ρ_t = w / 2: a densified cell stays when no centroid of a
//!   non-densified cell lies closer than ρ_t to its centroid (domain and particle boundaries do
//!   not erode). The particles are joined when one component of the eroded set, connected
//!   through shared *edges*, has cells whose centroids lie within ρ_t + 0.25 R of both particle
//!   boundaries. Erosion removes every part narrower than about w, so a line one cell thin, or
//!   a wide band with a thin neck, joins nothing; the old count, connected through shared
//!   vertices without erosion, called a 0.06 % densified line a tether.
//! * **The tether width** ([`tether_width`]) is the length of the densified interval of the
//!   perpendicular bisector of the centres of particles 0 and 1 that contains the midpoint of
//!   the centres or, where the midpoint is not densified (a tether split into strands), of the
//!   nearest interval that holds a cell of the eroded tether; the line is intersected exactly
//!   with the cells.
//! * **Radial bands** ([`radial_bands`]) are counted on the angular profile of J on the circle
//!   r = [`BAND_CIRCLE`] R: runs below the densified threshold, joined with dips of the
//!   profile smoothed over [`PROFILE_WINDOW_DEG`] below a level between its background and its
//!   deepest point, each with hysteresis (the rule is on [`radial_bands`]). Diffuse bands that
//!   never reach the threshold count, bands one cell wide still count (the average alone
//!   washes them out), one band split by noise counts once.

use std::collections::HashMap;
use std::f64::consts::TAU;

use energy::{WellSearch, find_wells, standard_uniaxial_analysis};
use fem::io::CellFields;
use fem::{Circle, EnergyFunctional, EnergyParts, Mesh, Point, centroid};
use serde::Serialize;

use crate::solve::Solution;

/// A tether is at least this many local cell sizes wide.
pub const TETHER_MIN_WIDTH_CELLS: f64 = 2.0;
/// A tether is at least this fraction of the smaller particle radius wide.
pub const TETHER_MIN_WIDTH_FRACTION: f64 = 0.05;
/// The eroded tether must come within its erosion radius plus this fraction of R of a
/// particle boundary: the paper's tethers split into thin bands close to the particle, and
/// those bands erode away.
pub const TETHER_REACH_FRACTION: f64 = 0.25;
/// Radial bands are counted on the circle r = `BAND_CIRCLE` · R around each particle.
pub const BAND_CIRCLE: f64 = 1.5;
/// Ring coverage is measured on the circle r = `RING_CIRCLE` · R around each particle.
pub const RING_CIRCLE: f64 = 1.1;
/// Half-angle of the arc of a particle facing its partner on which [`Contact`] is measured.
pub const CONTACT_HALF_ANGLE_DEG: f64 = 45.0;

/// The densified phase on the arc of a particle that faces its partner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Contact {
    /// Fraction of the arc that is densified.
    pub coverage: f64,
    /// Separate densified runs on the arc (two samples, 1°, or longer).
    pub strands: usize,
}

/// The deformed outline of a particle, from the deformed positions of its boundary vertices
/// measured from its deformed centre z_i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ParticleShape {
    /// Mean distance of the outline from the centre (the deformed radius).
    pub mean_radius: f64,
    /// Largest over smallest distance: 1 for a circle.
    pub elongation: f64,
    /// Distance at the boundary vertex facing the nearest other particle (in the reference
    /// configuration) over the mean: above 1 where the outline is drawn out toward it
    /// (pointed), 1 for a circle; 1 for a particle alone.
    pub towards_partner: f64,
}

/// Samples on each circle.
pub const PROFILE_SAMPLES: usize = 720;
/// Width of the circular moving average of the band profile (degrees).
pub const PROFILE_WINDOW_DEG: f64 = 2.0;
/// The profile's background level is this quantile of its smoothed values.
pub const BACKGROUND_QUANTILE: f64 = 0.8;
/// Dips shallower than this (in J) below the background are not bands unless they reach the
/// densified threshold: a uniform field with round-off or mesh noise has none.
pub const BAND_MIN_DEPTH: f64 = 0.05;
/// A band ends where the profile rises above its entry level by this fraction of the distance
/// from that level to the background.
pub const BAND_HYSTERESIS: f64 = 0.4;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub energy: EnergyParts,
    pub min_j: f64,
    pub max_density_ratio: f64,
    /// Cells count as densified where J < `densified_below_j`, the middle of the uniaxial
    /// spinodal interval of the material (between its two stable branches).
    pub densified_below_j: f64,
    pub densified_area_fraction: f64,
    /// Pairs (i, j), i < j, of particles joined by a densified path at least
    /// w = max(2 h, 0.05 min(R_i, R_j)) wide ([`TETHER_MIN_WIDTH_CELLS`],
    /// [`TETHER_MIN_WIDTH_FRACTION`]; h the local cell size, the edge of the equilateral
    /// triangle of a cell's area): after eroding the densified cells by w / 2 (a densified
    /// cell stays when no non-densified centroid is closer than w / 2 to its centroid), one
    /// component of the remaining cells, connected through shared edges, comes within
    /// w / 2 + 0.25 R of both particle boundaries (centroid distances). See [`tethers`].
    pub tethers: Vec<[usize; 2]>,
    /// Whether particles 0 and 1 are joined (the pair [0, 1] is in `tethers`).
    pub tether: bool,
    /// Length, in reference coordinates, of the densified interval of the perpendicular
    /// bisector of the reference centres of particles 0 and 1 that contains their midpoint
    /// (tether or not) or, where the midpoint is not densified, of the interval nearest to it
    /// that holds a cell of the eroded tether joining 0 and 1 (the width of its nearest
    /// strand); `None` when neither exists or there are fewer than two particles. See
    /// [`tether_width`].
    pub tether_width: Option<f64>,
    pub centres: Vec<[f64; 2]>,
    pub centre_displacements: Vec<[f64; 2]>,
    /// Deformed distance between centres 0 and 1 minus the reference one (negative: closer).
    pub centre_distance_change: Option<f64>,
    /// Bands on the angular profile of J on the circle r = 1.5 R around each particle
    /// (reference configuration): runs below the densified threshold joined with dips of the
    /// 2°-smoothed profile below max(threshold, b − (b − min) / 2), b its 80th percentile,
    /// each with hysteresis; the rule is on [`radial_bands`]. A fully densified ring counts
    /// as 1.
    pub radial_bands: Vec<usize>,
    /// Fraction of a circle of radius 1.1 R around each particle that is densified: near 1 for
    /// the ring around an expanding particle, small for the bands of a contracting one.
    pub ring_coverage: Vec<f64>,
    /// How the densified phase meets particles 0 and 1 on the arcs facing each other
    /// ([`CONTACT_HALF_ANGLE_DEG`] either side of the line of centres, on the circle
    /// r = [`RING_CIRCLE`] R): a tether split into thin bands near the particle (Fig. 3a,b)
    /// meets it in several strands, a full-contact tether (Fig. 3d,e) in one wide one. Empty
    /// with fewer than two particles.
    pub tether_contact: Vec<Contact>,
    /// The deformed outline of each particle ([`ParticleShape`]): soft clusters joined by a
    /// tether turn egg-shaped, pointed toward each other (Fig. 1e).
    pub shapes: Vec<ParticleShape>,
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

fn dist(a: Point, b: Point) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The size of cell t: the edge of the equilateral triangle of its area (a sliver's longest
/// edge would overstate it).
fn cell_size(mesh: &Mesh, t: usize) -> f64 {
    (4.0 * mesh.area(t).abs() / 3f64.sqrt()).sqrt()
}

/// Point location on a mesh by a uniform bucket grid.
struct Locator<'a> {
    mesh: &'a Mesh,
    lo: [f64; 2],
    cell: f64,
    n: [usize; 2],
    buckets: Vec<Vec<usize>>,
}

impl<'a> Locator<'a> {
    fn new(mesh: &'a Mesh) -> Self {
        let v = &mesh.vertices;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in v {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let m = mesh.triangles.len().max(1);
        let cell = ((hi[0] - lo[0]) * (hi[1] - lo[1]) / m as f64).sqrt() * 2.0;
        let n = [
            ((hi[0] - lo[0]) / cell).ceil() as usize + 1,
            ((hi[1] - lo[1]) / cell).ceil() as usize + 1,
        ];
        let mut buckets = vec![Vec::new(); n[0] * n[1]];
        for (t, tri) in mesh.triangles.iter().enumerate() {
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
            mesh,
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
        let v = &self.mesh.vertices;
        self.buckets[bx as usize * self.n[1] + by as usize]
            .iter()
            .copied()
            .find(|&t| {
                let [a, b, c] = self.mesh.triangles[t].map(|i| v[i]);
                let s = |u: [f64; 2], w: [f64; 2]| {
                    (w[0] - u[0]) * (p[1] - u[1]) - (w[1] - u[1]) * (p[0] - u[0])
                };
                s(a, b) >= 0.0 && s(b, c) >= 0.0 && s(c, a) >= 0.0
            })
    }

    /// The point at angle 2π k / [`PROFILE_SAMPLES`] on the circle r = `factor` R around
    /// `hole`, and the cell holding it (`None` outside the mesh).
    fn on_circle(&self, hole: &Circle, factor: f64, k: usize) -> Option<usize> {
        let t = TAU * k as f64 / PROFILE_SAMPLES as f64;
        let r = factor * hole.radius;
        self.find([hole.centre[0] + r * t.cos(), hole.centre[1] + r * t.sin()])
    }
}

/// [`ParticleShape`] of particle `i` (hole `i`), its deformed centre `z`, from the full
/// displacement `u` (node v is vertex v).
fn shape(mesh: &Mesh, holes: &[Circle], i: usize, z: Point, u: &[f64]) -> ParticleShape {
    let vertices = mesh.boundary_vertices(fem::BoundaryTag::Hole(i));
    let c = holes[i].centre;
    let partner = (0..holes.len())
        .filter(|&j| j != i)
        .min_by(|&a, &b| dist(holes[a].centre, c).total_cmp(&dist(holes[b].centre, c)));
    let mut radii = Vec::with_capacity(vertices.len());
    let mut facing = (f64::NEG_INFINITY, 0.0);
    for &v in &vertices {
        let x = mesh.vertices[v];
        let y = [x[0] + u[2 * v], x[1] + u[2 * v + 1]];
        let r = dist(y, z);
        radii.push(r);
        if let Some(j) = partner {
            let (d, p) = ([x[0] - c[0], x[1] - c[1]], holes[j].centre);
            let toward = [p[0] - c[0], p[1] - c[1]];
            let cos = (d[0] * toward[0] + d[1] * toward[1])
                / (d[0].hypot(d[1]) * toward[0].hypot(toward[1]));
            if cos > facing.0 {
                facing = (cos, r);
            }
        }
    }
    let mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| {
        (lo.min(r), hi.max(r))
    });
    ParticleShape {
        mean_radius: mean,
        elongation: hi / lo,
        towards_partner: if partner.is_some() {
            facing.1 / mean
        } else {
            1.0
        },
    }
}

/// [`Contact`] of the densified phase with `hole` on the arc facing `towards`.
fn contact(
    locator: &Locator,
    hole: &Circle,
    towards: Point,
    det_f: &[f64],
    threshold: f64,
) -> Contact {
    let axis = (towards[1] - hole.centre[1]).atan2(towards[0] - hole.centre[0]);
    let samples_per_rad = PROFILE_SAMPLES as f64 / TAU;
    let half = (CONTACT_HALF_ANGLE_DEG.to_radians() * samples_per_rad).round() as i64;
    let centre = (axis * samples_per_rad).round() as i64;
    let n = PROFILE_SAMPLES as i64;
    let dense: Vec<bool> = (centre - half..=centre + half)
        .map(|k| {
            locator
                .on_circle(hole, RING_CIRCLE, k.rem_euclid(n) as usize)
                .is_some_and(|t| det_f[t] < threshold)
        })
        .collect();
    let mut strands = 0;
    let mut run = 0;
    for &d in dense.iter().chain([false].iter()) {
        if d {
            run += 1;
        } else {
            if run >= 2 {
                strands += 1;
            }
            run = 0;
        }
    }
    Contact {
        coverage: dense.iter().filter(|&&d| d).count() as f64 / dense.len() as f64,
        strands,
    }
}

/// Union–find with path halving.
struct Components(Vec<usize>);

impl Components {
    fn new(n: usize) -> Self {
        Self((0..n).collect())
    }

    fn root(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    fn join(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.root(a), self.root(b));
        self.0[ra] = rb;
    }
}

/// The densified cells whose centroid has no non-densified centroid closer than
/// `radius[t]`. Non-densified centroids go into a sparse bucket grid at the median radius, so
/// a query looks at a few buckets where cells are fine and the grid costs nothing where the
/// matrix is not densified.
fn eroded(centroids: &[Point], densified: &[bool], radius: &[f64]) -> Vec<bool> {
    let mut radii: Vec<f64> = (0..densified.len())
        .filter(|&t| densified[t])
        .map(|t| radius[t])
        .collect();
    if radii.is_empty() {
        return vec![false; densified.len()];
    }
    radii.sort_by(f64::total_cmp);
    if radii[radii.len() - 1] <= 0.0 {
        return densified.to_vec();
    }
    let bucket = radii[radii.len() / 2].max(radii[radii.len() - 1] * 1e-6);
    let key = |p: Point| {
        (
            (p[0] / bucket).floor() as i64,
            (p[1] / bucket).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (t, &c) in centroids.iter().enumerate() {
        if !densified[t] {
            grid.entry(key(c)).or_default().push(t);
        }
    }
    (0..densified.len())
        .map(|t| {
            if !densified[t] {
                return false;
            }
            let (c, r) = (centroids[t], radius[t]);
            let rings = (r / bucket).ceil() as i64;
            let (bx, by) = key(c);
            !(bx - rings..=bx + rings).any(|x| {
                (by - rings..=by + rings).any(|y| {
                    grid.get(&(x, y))
                        .is_some_and(|cells| cells.iter().any(|&s| dist(centroids[s], c) < r))
                })
            })
        })
        .collect()
}

/// Pairs (i, j), i < j, of the particles `holes` joined by a tether in the cell field `det_f`
/// on `mesh`: a densified (J < `threshold`) path at least
/// w = max([`TETHER_MIN_WIDTH_CELLS`] · h_t, [`TETHER_MIN_WIDTH_FRACTION`] · min(R_i, R_j))
/// wide. The densified cells are eroded by ρ_t = w / 2 (h_t the size of cell t, the edge of
/// the equilateral triangle of its area; a densified cell stays when no centroid of a
/// non-densified cell is closer than ρ_t to its centroid, in straight-line distance, also
/// across a cut; boundaries do not erode); i and j are joined when one component of the
/// remaining cells, connected through shared edges, has a cell whose centroid lies within
/// ρ_t + [`TETHER_REACH_FRACTION`] · R of each particle's boundary. The erosion is done once
/// per distinct smaller radius of a pair.
pub fn tethers(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Vec<[usize; 2]> {
    tethers_in(
        &DensifiedCells::new(mesh, det_f, threshold),
        holes,
        TETHER_MIN_WIDTH_CELLS,
        TETHER_MIN_WIDTH_FRACTION,
    )
}

/// [`tethers`] with the minimum width's constants as arguments (0 and 0: no erosion).
fn tethers_in(
    cells: &DensifiedCells,
    holes: &[Circle],
    width_cells: f64,
    width_fraction: f64,
) -> Vec<[usize; 2]> {
    if holes.len() < 2 || !cells.densified.contains(&true) {
        return Vec::new();
    }
    let mut smaller_radii: Vec<f64> = holes.iter().map(|h| h.radius).collect();
    smaller_radii.sort_by(f64::total_cmp);
    smaller_radii.dedup();
    let mut out = Vec::new();
    for &smaller in &smaller_radii {
        let pairs: Vec<[usize; 2]> = (0..holes.len())
            .flat_map(|i| (i + 1..holes.len()).map(move |j| [i, j]))
            .filter(|&[i, j]| holes[i].radius.min(holes[j].radius) == smaller)
            .collect();
        if pairs.is_empty() {
            continue;
        }
        let eroded = cells.erode(holes, smaller, width_cells, width_fraction);
        out.extend(pairs.into_iter().filter(|&[i, j]| eroded.joins(i, j)));
    }
    out.sort_unstable();
    out
}

/// The densified cells of a field on a mesh with what the tether measures need of each cell.
struct DensifiedCells<'a> {
    mesh: &'a Mesh,
    densified: Vec<bool>,
    centroids: Vec<Point>,
    sizes: Vec<f64>,
    edges: fem::Edges,
}

/// The densified cells left by an erosion, labelled by their edge-connected component (the
/// root of its union–find tree), and the components that reach each particle.
struct ErodedCells {
    component: Vec<Option<usize>>,
    /// Per particle, sorted.
    reaching: Vec<Vec<usize>>,
}

impl ErodedCells {
    fn joins(&self, i: usize, j: usize) -> bool {
        self.reaching[i]
            .iter()
            .any(|r| self.reaching[j].binary_search(r).is_ok())
    }

    /// Whether cell t is left by the erosion and lies in a component reaching i and j.
    fn in_tether(&self, t: usize, i: usize, j: usize) -> bool {
        self.component[t].is_some_and(|r| {
            self.reaching[i].binary_search(&r).is_ok() && self.reaching[j].binary_search(&r).is_ok()
        })
    }
}

impl<'a> DensifiedCells<'a> {
    fn new(mesh: &'a Mesh, det_f: &[f64], threshold: f64) -> Self {
        let n = mesh.triangles.len();
        Self {
            mesh,
            densified: det_f.iter().map(|&j| j < threshold).collect(),
            centroids: (0..n).map(|t| centroid(mesh.corners(t))).collect(),
            sizes: (0..n).map(|t| cell_size(mesh, t)).collect(),
            edges: mesh.edges(),
        }
    }

    /// The erosion for the minimum width of pairs whose smaller radius is `smaller`.
    fn erode(
        &self,
        holes: &[Circle],
        smaller: f64,
        width_cells: f64,
        width_fraction: f64,
    ) -> ErodedCells {
        let n = self.densified.len();
        let radius: Vec<f64> = self
            .sizes
            .iter()
            .map(|&h| 0.5 * (width_cells * h).max(width_fraction * smaller))
            .collect();
        let kept = eroded(&self.centroids, &self.densified, &radius);
        let mut components = Components::new(n);
        let edges = &self.edges;
        for (e, &[(a, _), (b, _)]) in edges.triangles.iter().enumerate() {
            if edges.multiplicity[e] == 2 && kept[a] && kept[b] {
                components.join(a, b);
            }
        }
        let component: Vec<Option<usize>> = (0..n)
            .map(|t| kept[t].then(|| components.root(t)))
            .collect();
        let mut reaching: Vec<Vec<usize>> = vec![Vec::new(); holes.len()];
        for (t, r) in component.iter().enumerate() {
            let Some(r) = *r else { continue };
            for (i, h) in holes.iter().enumerate() {
                let gap = dist(self.centroids[t], h.centre) - h.radius;
                if gap < radius[t] + TETHER_REACH_FRACTION * h.radius {
                    reaching[i].push(r);
                }
            }
        }
        for list in reaching.iter_mut() {
            list.sort_unstable();
            list.dedup();
        }
        ErodedCells {
            component,
            reaching,
        }
    }
}

/// The interval [s0, s1] of the line `origin` + s · `direction` (unit) inside cell t, or
/// `None` when the line misses it.
fn line_in_cell(mesh: &Mesh, t: usize, origin: Point, direction: Point) -> Option<[f64; 2]> {
    let p = mesh.corners(t);
    let normal = [-direction[1], direction[0]];
    let rel = p.map(|q| [q[0] - origin[0], q[1] - origin[1]]);
    let off = rel.map(|q| q[0] * normal[0] + q[1] * normal[1]);
    let along = rel.map(|q| q[0] * direction[0] + q[1] * direction[1]);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        if off[a] == 0.0 {
            lo = lo.min(along[a]);
            hi = hi.max(along[a]);
        }
        if (off[a] < 0.0 && off[b] > 0.0) || (off[a] > 0.0 && off[b] < 0.0) {
            let s = along[a] + off[a] / (off[a] - off[b]) * (along[b] - along[a]);
            lo = lo.min(s);
            hi = hi.max(s);
        }
    }
    (lo <= hi).then_some([lo, hi])
}

/// The length of the densified (J < `threshold`) interval of the perpendicular bisector of the
/// centres of particles 0 and 1 that contains their midpoint or, where the midpoint is not
/// densified, of the interval nearest to the midpoint that holds a cell of the tether joining
/// 0 and 1 ([`tethers`]; the paper's tethers split into strands beside the centre line). The
/// line is intersected exactly with the cells of `mesh`; intervals of densified cells that
/// touch are merged. `None` when neither interval exists or there are fewer than two
/// particles.
pub fn tether_width(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Option<f64> {
    tether_width_in(&DensifiedCells::new(mesh, det_f, threshold), holes)
}

fn tether_width_in(cells: &DensifiedCells, holes: &[Circle]) -> Option<f64> {
    let [a, b] = [holes.first()?, holes.get(1)?];
    let length = dist(a.centre, b.centre);
    let midpoint = [
        0.5 * (a.centre[0] + b.centre[0]),
        0.5 * (a.centre[1] + b.centre[1]),
    ];
    // The bisector runs along the normal of the centre segment.
    let direction = [
        -(b.centre[1] - a.centre[1]) / length,
        (b.centre[0] - a.centre[0]) / length,
    ];
    let tether = cells.erode(
        holes,
        a.radius.min(b.radius),
        TETHER_MIN_WIDTH_CELLS,
        TETHER_MIN_WIDTH_FRACTION,
    );
    let mut intervals: Vec<([f64; 2], bool)> = (0..cells.densified.len())
        .filter(|&t| cells.densified[t])
        .filter_map(|t| {
            line_in_cell(cells.mesh, t, midpoint, direction).map(|s| (s, tether.in_tether(t, 0, 1)))
        })
        .collect();
    intervals.sort_by(|p, q| p.0[0].total_cmp(&q.0[0]));
    // Neighbouring cells meet the line at the same point up to round-off.
    let tolerance = 1e-9 * length;
    let mut merged: Vec<([f64; 2], bool)> = Vec::new();
    for ([lo, hi], in_tether) in intervals {
        match merged.last_mut() {
            Some((last, joined)) if lo <= last[1] + tolerance => {
                last[1] = last[1].max(hi);
                *joined |= in_tether;
            }
            _ => merged.push(([lo, hi], in_tether)),
        }
    }
    let from_midpoint = |[lo, hi]: [f64; 2]| (lo - tolerance).max(-hi - tolerance).max(0.0);
    let at_midpoint = merged.iter().find(|(s, _)| from_midpoint(*s) == 0.0);
    let nearest_strand = || {
        merged
            .iter()
            .filter(|(_, in_tether)| *in_tether)
            .min_by(|p, q| from_midpoint(p.0).total_cmp(&from_midpoint(q.0)))
    };
    at_midpoint
        .or_else(nearest_strand)
        .map(|([lo, hi], _)| hi - lo)
}

/// Radial bands around each particle of `holes` in the cell field `det_f` on `mesh`.
///
/// The profile is J of the cell holding each of [`PROFILE_SAMPLES`] points on the circle
/// r = [`BAND_CIRCLE`] R (points outside the mesh are missing); the smoothed profile is its
/// circular moving average over [`PROFILE_WINDOW_DEG`] (missing points left out). With the
/// background b, the [`BACKGROUND_QUANTILE`] quantile of the smoothed profile, and its dip
/// Δ = b − min, a sample belongs to a band when it lies in either of two kinds of run:
///
/// * a *densified* run: the profile itself falls below `threshold` and the run lasts until it
///   rises above `threshold` + [`BAND_HYSTERESIS`] · max(b − `threshold`, 0);
/// * a *dip*: the smoothed profile falls below L = max(`threshold`, b − Δ / 2) and the run
///   lasts until it rises above E = L + [`BAND_HYSTERESIS`] · max(b − L, 0), less the samples
///   whose own J is above E; no dips when Δ < [`BAND_MIN_DEPTH`].
///
/// Missing points end every run. The count is the number of circular runs of band samples;
/// a circle that is all band is one (a ring). Densified runs keep the bands one cell wide that
/// the 2° average would wash out; dips catch diffuse bands (ε > 0) that never reach the
/// threshold, when they are at least half as deep as the deepest; the hysteresis keeps noise
/// and short shallow gaps from splitting a band, and a sample whose own J is above E splits a
/// dip even where the average bridges the gap.
pub fn radial_bands(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Vec<usize> {
    let locator = Locator::new(mesh);
    holes
        .iter()
        .map(|h| bands_on_circle(&locator, h, det_f, threshold))
        .collect()
}

/// The band count around one particle (the rule is on [`radial_bands`]).
fn bands_on_circle(locator: &Locator, hole: &Circle, det_f: &[f64], threshold: f64) -> usize {
    let profile: Vec<Option<f64>> = (0..PROFILE_SAMPLES)
        .map(|k| locator.on_circle(hole, BAND_CIRCLE, k).map(|t| det_f[t]))
        .collect();
    bands_of_profile(&profile, threshold)
}

/// The band count of a circular profile sampled at equal angles (the rule is on
/// [`radial_bands`]).
fn bands_of_profile(profile: &[Option<f64>], threshold: f64) -> usize {
    let n = profile.len();
    let half = (0.5 * PROFILE_WINDOW_DEG / 360.0 * n as f64).round() as usize;
    let smoothed: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let window = (n + k - half..=n + k + half).filter_map(|i| profile[i % n]);
            let (sum, count) = window.fold((0.0, 0usize), |(s, c), j| (s + j, c + 1));
            (count > 0).then(|| sum / count as f64)
        })
        .collect();
    let mut values: Vec<f64> = smoothed.iter().flatten().copied().collect();
    if values.is_empty() {
        return 0;
    }
    values.sort_by(f64::total_cmp);
    let background = values[(BACKGROUND_QUANTILE * (values.len() - 1) as f64) as usize];
    let dip = background - values[0];
    let exit_above = |level: f64| level + BAND_HYSTERESIS * (background - level).max(0.0);
    let mut band = runs_below(profile, threshold, exit_above(threshold));
    if dip >= BAND_MIN_DEPTH {
        let level = threshold.max(background - 0.5 * dip);
        let exit = exit_above(level);
        let dips = runs_below(&smoothed, level, exit);
        // The average bridges a gap one cell wide between two bands; the gap's own J does not.
        for ((b, d), j) in band.iter_mut().zip(dips).zip(profile) {
            *b |= d && j.is_some_and(|j| j <= exit);
        }
    }
    if band.iter().all(|&b| b) {
        return 1;
    }
    (0..n)
        .filter(|&k| band[k] && !band[(k + n - 1) % n])
        .count()
}

/// Which samples of a circular profile lie in a run that starts below `enter` and lasts until
/// the profile rises above `exit` (≥ `enter`) or a sample is missing.
fn runs_below(profile: &[Option<f64>], enter: f64, exit: f64) -> Vec<bool> {
    let n = profile.len();
    let outside = |j: Option<f64>| j.is_none_or(|j| j > exit);
    // A walk must start outside every run; without such a sample the circle is one run or none.
    let Some(start) = (0..n).find(|&k| outside(profile[k])) else {
        let any = profile.iter().flatten().any(|&j| j < enter);
        return vec![any; n];
    };
    let mut inside = vec![false; n];
    let mut state = false;
    for step in 1..=n {
        let k = (start + step) % n;
        state = match profile[k] {
            None => false,
            Some(j) if state => j <= exit,
            Some(j) => j < enter,
        };
        inside[k] = state;
    }
    inside
}

/// The wells (λ1, λ2) of `density` that phase fields refer to.
pub fn wells_of(density: &energy::FibreDensity) -> Vec<(f64, f64)> {
    find_wells(density, &WellSearch::default())
        .iter()
        .map(|w| (w.lambda1, w.lambda2))
        .collect()
}

/// Cell fields of the solution with phases against the material's wells.
pub fn cell_fields(sol: &Solution) -> (CellFields, Vec<(f64, f64)>) {
    let wells = wells_of(sol.functional.density());
    (state_fields(&sol.functional, &sol.x, &wells), wells)
}

/// Cell fields of the state `x` of `f`, phases against `wells`.
pub fn state_fields(
    f: &EnergyFunctional<energy::FibreDensity>,
    x: &[f64],
    wells: &[(f64, f64)],
) -> CellFields {
    CellFields::from_gradients(&f.cell_deformation_gradients(x), wells)
}

pub fn analyse(sol: &Solution) -> Analysis {
    let (fields, wells) = cell_fields(sol);
    analyse_fields(sol, &fields, wells)
}

/// [`analyse`] with the cell fields (and the wells their phases refer to) already computed.
pub fn analyse_fields(sol: &Solution, fields: &CellFields, wells: Vec<(f64, f64)>) -> Analysis {
    analyse_state(
        &sol.scenario.geometry.holes,
        &sol.mesh,
        &sol.functional,
        &sol.x,
        fields,
        wells,
    )
}

/// The measures of one load step, kept for every step (a cycle's path, Fig. 5g): what
/// [`Analysis`] says of the state at the end of the step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct StepMeasures {
    /// Deformed centres z_i.
    pub centres: Vec<[f64; 2]>,
    pub min_j: f64,
    pub densified_area_fraction: f64,
    /// Whether particles 0 and 1 are joined by a tether.
    pub tether: bool,
    pub tether_width: Option<f64>,
    pub radial_bands: Vec<usize>,
    pub ring_coverage: Vec<f64>,
}

impl From<&Analysis> for StepMeasures {
    fn from(a: &Analysis) -> Self {
        Self {
            centres: a.centres.clone(),
            min_j: a.min_j,
            densified_area_fraction: a.densified_area_fraction,
            tether: a.tether,
            tether_width: a.tether_width,
            radial_bands: a.radial_bands.clone(),
            ring_coverage: a.ring_coverage.clone(),
        }
    }
}

/// The analysis of the state `x` of `f` on `mesh`, its particles the circles `holes` (in
/// reference coordinates), with its cell fields (phases against `wells`) computed.
pub fn analyse_state(
    holes: &[Circle],
    mesh: &Mesh,
    f: &EnergyFunctional<energy::FibreDensity>,
    x: &[f64],
    fields: &CellFields,
    wells: Vec<(f64, f64)>,
) -> Analysis {
    let density = f.density();
    let threshold = densified_threshold(density);
    let det_f = &fields.det_f;
    let n = mesh.triangles.len();
    let area: f64 = (0..n).map(|t| mesh.area(t)).sum();
    // + 0.0: an empty sum is −0.0, which would print as a negative fraction.
    let dense_area: f64 = (0..n)
        .filter(|&t| det_f[t] < threshold)
        .map(|t| mesh.area(t))
        .sum::<f64>()
        + 0.0;
    let cells = DensifiedCells::new(mesh, det_f, threshold);
    let tethers = tethers_in(
        &cells,
        holes,
        TETHER_MIN_WIDTH_CELLS,
        TETHER_MIN_WIDTH_FRACTION,
    );
    let tether = tethers.contains(&[0, 1]);
    let locator = Locator::new(mesh);
    let radial_bands = holes
        .iter()
        .map(|h| bands_on_circle(&locator, h, det_f, threshold))
        .collect();
    let ring_coverage = holes
        .iter()
        .map(|h| {
            let densified = (0..PROFILE_SAMPLES)
                .filter(|&k| {
                    locator
                        .on_circle(h, RING_CIRCLE, k)
                        .is_some_and(|t| det_f[t] < threshold)
                })
                .count();
            densified as f64 / PROFILE_SAMPLES as f64
        })
        .collect();
    let tether_contact = if holes.len() >= 2 {
        vec![
            contact(&locator, &holes[0], holes[1].centre, det_f, threshold),
            contact(&locator, &holes[1], holes[0].centre, det_f, threshold),
        ]
    } else {
        Vec::new()
    };
    let centres = f.centres(x);
    let u = f.dofs().expand(x);
    let shapes = (0..holes.len())
        .map(|i| shape(mesh, holes, i, centres[i], &u))
        .collect();
    let reference: Vec<[f64; 2]> = holes.iter().map(|h| h.centre).collect();
    let centre_displacements: Vec<[f64; 2]> = centres
        .iter()
        .zip(&reference)
        .map(|(z, r)| [z[0] - r[0], z[1] - r[1]])
        .collect();
    let centre_distance_change =
        (holes.len() >= 2).then(|| dist(centres[0], centres[1]) - dist(reference[0], reference[1]));
    Analysis {
        energy: f.energy_parts(x),
        min_j: det_f.iter().copied().fold(f64::INFINITY, f64::min),
        max_density_ratio: fields.density_ratio.iter().copied().fold(0.0, f64::max),
        densified_below_j: threshold,
        densified_area_fraction: dense_area / area,
        tether_width: tether_width_in(&cells, holes),
        tethers,
        tether,
        centres,
        centre_displacements,
        centre_distance_change,
        radial_bands,
        ring_coverage,
        tether_contact,
        shapes,
        cells: n,
        dofs: f.dim(),
        wells,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fem::{Geometry, LocalSize, MeshSizing, mesh_geometry};
    use std::f64::consts::PI;

    const THRESHOLD: f64 = 0.5;
    const DENSE: f64 = 0.3;

    /// Particles of radius 1 at (∓2.5, 0) in a disk of radius 6; cells of 0.05 between them.
    fn pair() -> (Mesh, Vec<Circle>) {
        let g = Geometry::disk_with_pair(6.0, 2.5, [1.0, 1.0]);
        let sizing = MeshSizing {
            h: 0.8,
            local: vec![
                LocalSize::BetweenHoles {
                    a: 0,
                    b: 1,
                    h: 0.05,
                    half_width: 1.0,
                },
                LocalSize::NearHoles {
                    h: 0.08,
                    distance: 0.5,
                },
            ],
        };
        (mesh_geometry(&g, &sizing).unwrap(), g.holes)
    }

    /// One particle of radius 1 at the centre of a disk of radius 4; cells of 0.05 out to r = 2.
    fn single() -> (Mesh, Vec<Circle>) {
        let g = Geometry::disk_with_holes(
            4.0,
            vec![Circle {
                centre: [0.0, 0.0],
                radius: 1.0,
            }],
        );
        let sizing = MeshSizing {
            h: 0.5,
            local: vec![LocalSize::NearHoles {
                h: 0.05,
                distance: 1.0,
            }],
        };
        (mesh_geometry(&g, &sizing).unwrap(), g.holes)
    }

    /// J per cell from a function of the centroid and the cell.
    fn field(mesh: &Mesh, j: impl Fn(Point, usize) -> f64) -> Vec<f64> {
        (0..mesh.triangles.len())
            .map(|t| j(centroid(mesh.corners(t)), t))
            .collect()
    }

    /// Whether the x axis passes through cell t (a chain of cells joined by edges, one wide).
    fn on_axis(mesh: &Mesh, t: usize) -> bool {
        line_in_cell(mesh, t, [0.0, 0.0], [1.0, 0.0]).is_some()
    }

    /// Uniform noise in [−amplitude, amplitude] per cell (xorshift, fixed seed).
    fn noise(cells: usize, amplitude: f64) -> Vec<f64> {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        (0..cells)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                amplitude * (2.0 * (state >> 11) as f64 / (1u64 << 53) as f64 - 1.0)
            })
            .collect()
    }

    /// 1 − 0.25 cos(4θ)^20: eight narrow dips to 0.75 at θ = kπ/4, never below 0.5.
    fn diffuse_bands(p: Point) -> f64 {
        1.0 - 0.25 * (4.0 * p[1].atan2(p[0])).cos().powi(20)
    }

    #[test]
    fn a_wide_band_between_the_particles_is_a_tether_of_its_width() {
        let (mesh, holes) = pair();
        let j = field(&mesh, |p, _| if p[1].abs() < 0.3 { DENSE } else { 1.0 });
        assert_eq!(tethers(&mesh, &holes, &j, THRESHOLD), vec![[0, 1]]);
        let width = tether_width(&mesh, &holes, &j, THRESHOLD).unwrap();
        assert!((width - 0.6).abs() < 0.15 * 0.6, "{width}");
    }

    #[test]
    fn a_band_one_cell_thin_is_no_tether() {
        let (mesh, holes) = pair();
        // Every cell the centre line crosses: joined through edges from particle to particle,
        // a tether without the minimum width.
        let line = field(&mesh, |_, t| if on_axis(&mesh, t) { DENSE } else { 1.0 });
        assert_eq!(
            tethers_in(
                &DensifiedCells::new(&mesh, &line, THRESHOLD),
                &holes,
                0.0,
                0.0
            ),
            vec![[0, 1]]
        );
        assert_eq!(
            tethers(&mesh, &holes, &line, THRESHOLD),
            Vec::<[usize; 2]>::new()
        );
        // The cells whose centroid lies within 0.3 h of the centre line.
        let near = field(&mesh, |p, t| {
            if p[1].abs() < 0.3 * cell_size(&mesh, t) {
                DENSE
            } else {
                1.0
            }
        });
        assert!(near.contains(&DENSE));
        assert_eq!(
            tethers(&mesh, &holes, &near, THRESHOLD),
            Vec::<[usize; 2]>::new()
        );
    }

    #[test]
    fn bands_from_each_particle_that_do_not_meet_are_no_tether() {
        let (mesh, holes) = pair();
        let j = field(&mesh, |p, _| {
            if p[1].abs() < 0.3 && p[0].abs() > 0.2 {
                DENSE
            } else {
                1.0
            }
        });
        assert_eq!(
            tethers(&mesh, &holes, &j, THRESHOLD),
            Vec::<[usize; 2]>::new()
        );
        assert_eq!(tether_width(&mesh, &holes, &j, THRESHOLD), None);
    }

    #[test]
    fn a_tether_split_beside_the_midpoint_is_as_wide_as_its_nearest_strand() {
        let (mesh, holes) = pair();
        // Strands 0.4 and 0.5 wide on either side of the centre line, and a line one cell thin
        // nearer to the midpoint than either, too thin to be part of the tether.
        let j = field(&mesh, |p, t| {
            let strand = (0.15..0.55).contains(&p[1]) || (-0.8..-0.3).contains(&p[1]);
            let thin = line_in_cell(&mesh, t, [0.0, -0.1], [1.0, 0.0]).is_some();
            if strand || thin { DENSE } else { 1.0 }
        });
        assert_eq!(tethers(&mesh, &holes, &j, THRESHOLD), vec![[0, 1]]);
        let width = tether_width(&mesh, &holes, &j, THRESHOLD).unwrap();
        assert!((width - 0.4).abs() < 0.15 * 0.4, "{width}");
    }

    #[test]
    fn a_wide_band_with_a_neck_one_cell_thin_is_no_tether() {
        let (mesh, holes) = pair();
        let j = field(&mesh, |p, t| {
            let wide = p[1].abs() < 0.3 && p[0].abs() > 0.3;
            if wide || (p[0].abs() <= 0.3 && on_axis(&mesh, t)) {
                DENSE
            } else {
                1.0
            }
        });
        assert_eq!(
            tethers_in(&DensifiedCells::new(&mesh, &j, THRESHOLD), &holes, 0.0, 0.0),
            vec![[0, 1]]
        );
        assert_eq!(
            tethers(&mesh, &holes, &j, THRESHOLD),
            Vec::<[usize; 2]>::new()
        );
        // The bisector crosses the neck: one cell's worth of densified line.
        let width = tether_width(&mesh, &holes, &j, THRESHOLD).unwrap();
        assert!(width > 0.0 && width < 0.15, "{width}");
    }

    #[test]
    fn diffuse_bands_that_never_reach_the_threshold_count() {
        let (mesh, holes) = single();
        let j = field(&mesh, |p, _| diffuse_bands(p));
        // No cell is densified: a count of densified runs would give 0.
        assert!(j.iter().all(|&j| j > THRESHOLD));
        assert_eq!(radial_bands(&mesh, &holes, &j, THRESHOLD), vec![8]);
    }

    #[test]
    fn noise_neither_splits_nor_makes_bands() {
        let (mesh, holes) = single();
        let noise = noise(mesh.triangles.len(), 0.01);
        let banded = field(&mesh, |p, t| diffuse_bands(p) + noise[t]);
        assert_eq!(radial_bands(&mesh, &holes, &banded, THRESHOLD), vec![8]);
        let uniform = field(&mesh, |_, t| 1.0 + noise[t]);
        assert_eq!(radial_bands(&mesh, &holes, &uniform, THRESHOLD), vec![0]);
    }

    #[test]
    fn a_band_with_a_gap_just_above_the_threshold_counts_once() {
        let (mesh, holes) = single();
        // Eight bands 8° wide whose middle 3° is at 0.75: above the threshold and the entry level
        // (0.65), below the exit level (0.79).
        let j = field(&mesh, |p, _| {
            let sector = p[1].atan2(p[0]).rem_euclid(PI / 4.0);
            let off = sector.min(PI / 4.0 - sector).to_degrees();
            match off {
                o if o < 1.5 => 0.75,
                o if o < 4.0 => DENSE,
                _ => 1.0,
            }
        });
        assert_eq!(radial_bands(&mesh, &holes, &j, THRESHOLD), vec![8]);
    }

    #[test]
    fn bands_narrower_than_the_smoothing_window_count() {
        // One band 6° wide and seven one sample (0.5°) wide, as where the circle clips the
        // corner of a fine cell (the tether pair at its default mesh): the wide band sets the
        // dip level at 0.64, and the 2° average lifts the narrow ones to 0.88.
        let profile: Vec<Option<f64>> = (0..PROFILE_SAMPLES)
            .map(|k| {
                Some(if k < 12 || (k > 90 && k % 90 == 45) {
                    0.22
                } else {
                    1.05
                })
            })
            .collect();
        assert_eq!(bands_of_profile(&profile, THRESHOLD), 8);
    }

    #[test]
    fn a_gap_one_cell_wide_at_the_background_splits_two_bands() {
        // Two bands 5° wide, 1.5° apart, at the background in between (the single particle at
        // its default mesh): the 2° average of the gap, 0.75, lies below the dip's exit level.
        let profile: Vec<Option<f64>> = (0..PROFILE_SAMPLES)
            .map(|k| {
                Some(if k < 10 || (13..23).contains(&k) {
                    0.23
                } else {
                    1.07
                })
            })
            .collect();
        assert_eq!(bands_of_profile(&profile, THRESHOLD), 2);
    }

    #[test]
    fn sharp_bands_a_ring_and_a_uniform_field() {
        let (mesh, holes) = single();
        let sharp = field(&mesh, |p, _| {
            let sector = p[1].atan2(p[0]).rem_euclid(PI / 4.0);
            if sector.min(PI / 4.0 - sector) < 2f64.to_radians() {
                DENSE
            } else {
                1.0
            }
        });
        assert_eq!(radial_bands(&mesh, &holes, &sharp, THRESHOLD), vec![8]);
        let ring = field(&mesh, |p, _| {
            let r = p[0].hypot(p[1]);
            if r > 1.2 && r < 1.8 { DENSE } else { 1.0 }
        });
        assert_eq!(radial_bands(&mesh, &holes, &ring, THRESHOLD), vec![1]);
        let uniform = vec![1.0; mesh.triangles.len()];
        assert_eq!(radial_bands(&mesh, &holes, &uniform, THRESHOLD), vec![0]);
    }
}
