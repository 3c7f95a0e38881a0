//! Tethers: densified paths of a stated minimum width between particles, found by erosion,
//! and the tether's width on the bisector of two centres.

use std::collections::HashMap;

use fem::{Circle, Mesh, Point, centroid};

use super::{
    TETHER_MIN_WIDTH_CELLS, TETHER_MIN_WIDTH_FRACTION, TETHER_REACH_FRACTION, cell_size, dist,
};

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
pub(super) fn tethers_in(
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
pub(super) struct DensifiedCells<'a> {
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
    pub(super) fn new(mesh: &'a Mesh, det_f: &[f64], threshold: f64) -> Self {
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
pub(super) fn line_in_cell(
    mesh: &Mesh,
    t: usize,
    origin: Point,
    direction: Point,
) -> Option<[f64; 2]> {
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

pub(super) fn tether_width_in(cells: &DensifiedCells, holes: &[Circle]) -> Option<f64> {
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
