//! Boundary-conforming triangulation of a [`Geometry`] with a global size and local sizing,
//! by constrained Delaunay refinement (the `spade` crate: Ruppert-style refinement with an
//! angle bound and holes excluded by winding number).
//!
//! Local sizing works through the boundary spacing and seed lattices: curves are split at the
//! local size, and every region asking for a finer size is seeded with a triangular lattice at
//! that spacing; Delaunay refinement with a 25° angle bound then grades the mesh between them.

use std::collections::{HashMap, HashSet};

use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

use crate::error::FemError;
use crate::geometry::{Geometry, Outer, Point, centroid, dist, segment_distance};
use crate::mesh::{BoundaryEdge, BoundaryTag, Mesh, signed_area};
mod cell_order;
#[cfg(test)]
mod tests;

use crate::sizing::{LocalSize, MeshSizing, local_size, region_box, region_parts};
use cell_order::locality_order;

/// Points of a closed circle at the local size (at least 12).
fn circle_points(g: &Geometry, s: &MeshSizing, centre: Point, r: f64) -> Vec<Point> {
    let probe = 256;
    let h = (0..probe)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / probe as f64;
            s.size_at(g, [centre[0] + r * t.cos(), centre[1] + r * t.sin()])
        })
        .fold(f64::INFINITY, f64::min);
    let n = ((std::f64::consts::TAU * r / h).ceil() as usize).max(12);
    (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            [centre[0] + r * t.cos(), centre[1] + r * t.sin()]
        })
        .collect()
}

/// Points from a to b (both included) at the smallest local size along the segment.
fn segment_points(g: &Geometry, s: &MeshSizing, a: Point, b: Point) -> Vec<Point> {
    let probe = 128;
    let h = (0..=probe)
        .map(|k| {
            let t = k as f64 / probe as f64;
            s.size_at(g, [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        })
        .fold(f64::INFINITY, f64::min);
    let n = ((dist(a, b) / h).ceil() as usize).max(1);
    (0..=n)
        .map(|k| {
            let t = k as f64 / n as f64;
            [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
        })
        .collect()
}

/// Distance from p to the nearest boundary curve or cut.
fn boundary_clearance(g: &Geometry, p: Point) -> f64 {
    let mut c = g.outer.clearance(p);
    for h in &g.holes {
        c = c.min(dist(p, h.centre) - h.radius);
    }
    for cut in &g.cuts {
        c = c.min(segment_distance(p, cut.a, cut.b));
    }
    c
}

/// The closest two seeds of different lattices may come, as a fraction of the coarser one's
/// spacing: above the lattice's own covering radius (1/√3 ≈ 0.577), so a coarser lattice
/// places nothing inside a finer region, and below 1, so seams between regions keep their
/// spacing.
const SEED_SEPARATION: f64 = 0.75;

/// Seeds placed so far, bucketed on a square grid for neighbour queries.
struct SeedGrid {
    cell: f64,
    buckets: HashMap<(i64, i64), Vec<Point>>,
}

impl SeedGrid {
    fn new(cell: f64) -> Self {
        Self {
            cell,
            buckets: HashMap::new(),
        }
    }

    fn key(&self, p: Point) -> (i64, i64) {
        (
            (p[0] / self.cell).floor() as i64,
            (p[1] / self.cell).floor() as i64,
        )
    }

    fn push(&mut self, p: Point) {
        let k = self.key(p);
        self.buckets.entry(k).or_default().push(p);
    }

    fn any_within(&self, p: Point, r: f64) -> bool {
        let (i, j) = self.key(p);
        let reach = (r / self.cell).ceil() as i64;
        (i - reach..=i + reach).any(|a| {
            (j - reach..=j + reach).any(|b| {
                self.buckets
                    .get(&(a, b))
                    .is_some_and(|v| v.iter().any(|&q| dist(p, q) < r))
            })
        })
    }
}

/// Adds a boundary or cut segment; spade panics on a segment that crosses one already there,
/// so that is checked first and returned as an error (the preflight clearances should make it
/// unreachable).
fn add_constraint(
    cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
    a: spade::handles::FixedVertexHandle,
    b: spade::handles::FixedVertexHandle,
) -> Result<(), FemError> {
    if !cdt.can_add_constraint(a, b) {
        let (p, q) = (cdt.vertex(a).position(), cdt.vertex(b).position());
        return Err(FemError::Meshing(format!(
            "the boundary segment ({}, {})–({}, {}) crosses another boundary or cut at this mesh size",
            p.x, p.y, q.x, q.y
        )));
    }
    cdt.add_constraint(a, b);
    Ok(())
}

/// Meshes `geometry` at `sizing`.
pub fn mesh_geometry(geometry: &Geometry, sizing: &MeshSizing) -> Result<Mesh, FemError> {
    geometry.validate()?;
    sizing.validate(geometry)?;
    let g = geometry;
    let h_min = sizing
        .local
        .iter()
        .map(LocalSize::h)
        .fold(sizing.h, f64::min);
    // The clearances the mesher needs, and the size it will reach.
    let estimate = crate::preflight::preflight(geometry, sizing)?.cells as f64;
    if estimate > 5e7 {
        return Err(FemError::Meshing(format!(
            "about {estimate:.1e} triangles requested: more than 5·10⁷"
        )));
    }
    let mut cdt = Cdt::new();
    insert_boundaries(&mut cdt, g, sizing)?;
    seed_regions(&mut cdt, g, sizing, h_min)?;
    let max_area = 3f64.sqrt() / 4.0 * sizing.h * sizing.h;
    let params = RefinementParameters::<f64>::new()
        // Spade finds outer faces (holes) by parity of crossed constraint edges, which an open cut
        // breaks: with cuts, refine everywhere and drop the faces inside holes afterwards.
        .exclude_outer_faces(g.cuts.is_empty())
        .with_angle_limit(AngleLimit::from_deg(25.0))
        .with_max_allowed_area(max_area)
        .with_min_required_area(0.02 * 3f64.sqrt() / 4.0 * h_min * h_min)
        .with_max_additional_vertices((4.0 * estimate) as usize + 10_000);
    let result = cdt.refine(params);
    if !result.refinement_complete {
        return Err(FemError::Meshing(
            "Delaunay refinement did not complete".into(),
        ));
    }
    let (vertices, triangles) = inner_triangles(&cdt, g);
    let (vertices, triangles) = split_along_cuts(g, vertices, triangles);
    let (vertices, triangles) = locality_order(vertices, triangles);
    let boundary = tag_boundary(g, &vertices, &triangles);
    // Refinement splits boundary chords at their midpoints: move those points onto the curves.
    let mut vertices = vertices;
    for b in &boundary {
        for &v in &b.vertices {
            vertices[v] = crate::mesh::project_to_boundary(g, b.tag, vertices[v]);
        }
    }
    let mesh = Mesh {
        vertices,
        triangles,
        boundary,
    };
    mesh.check().map_err(|m| {
        FemError::Meshing(format!(
            "the mesh came out invalid ({m}): two boundaries (holes, cuts, the outer boundary) are probably too close for the mesh size between them; move them apart or ask for a finer local size there"
        ))
    })?;
    Ok(mesh)
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

fn insert(cdt: &mut Cdt, p: Point) -> Result<spade::handles::FixedVertexHandle, FemError> {
    cdt.insert(Point2::new(p[0], p[1]))
        .map_err(|e| FemError::Meshing(format!("cannot insert {p:?}: {e:?}")))
}

/// The boundary curves (outer, holes) as closed constrained loops and the cuts as open
/// constrained polylines, each split at the local size.
fn insert_boundaries(cdt: &mut Cdt, g: &Geometry, sizing: &MeshSizing) -> Result<(), FemError> {
    let mut closed_loops: Vec<Vec<Point>> = Vec::new();
    match g.outer {
        Outer::Disk { centre, radius } => {
            closed_loops.push(circle_points(g, sizing, centre, radius))
        }
        Outer::Rectangle { min, max } => {
            let corners = [min, [max[0], min[1]], max, [min[0], max[1]]];
            let mut pts = Vec::new();
            for k in 0..4 {
                let seg = segment_points(g, sizing, corners[k], corners[(k + 1) % 4]);
                pts.extend_from_slice(&seg[..seg.len() - 1]);
            }
            closed_loops.push(pts);
        }
    }
    for h in &g.holes {
        closed_loops.push(circle_points(g, sizing, h.centre, h.radius));
    }
    for lp in &closed_loops {
        let handles: Vec<_> = lp
            .iter()
            .map(|&p| insert(cdt, p))
            .collect::<Result<_, _>>()?;
        for k in 0..handles.len() {
            add_constraint(cdt, handles[k], handles[(k + 1) % handles.len()])?;
        }
    }
    for cut in &g.cuts {
        let pts = segment_points(g, sizing, cut.a, cut.b);
        let handles: Vec<_> = pts
            .iter()
            .map(|&p| insert(cdt, p))
            .collect::<Result<_, _>>()?;
        for w in handles.windows(2) {
            add_constraint(cdt, w[0], w[1])?;
        }
    }
    Ok(())
}

/// Seed lattices for the regions that ask for a finer size, finest first.
fn seed_regions(
    cdt: &mut Cdt,
    g: &Geometry,
    sizing: &MeshSizing,
    h_min: f64,
) -> Result<(), FemError> {
    // Regions overlap
    // (near the holes and between them, with lattices of different origins); a seed closer
    // than `SEED_SEPARATION`·h to one already placed is skipped, since near-coincident seeds
    // make the angle-bounded refinement fill the overlap with cells far below the asked size.
    let mut order: Vec<&LocalSize> = sizing.local.iter().filter(|l| l.h() < sizing.h).collect();
    order.sort_by(|a, b| a.h().total_cmp(&b.h()));
    let mut seeds = SeedGrid::new(h_min);
    for l in order {
        let hl = l.h();
        // The lattice spans the region's box from its corner; only the parts of it near the
        // region's features (and inside the domain) are visited, so a small region costs
        // its own size, not the domain's.
        let (lo, hi) = region_box(l, g);
        let dy = hl * 3f64.sqrt() / 2.0;
        let rows = ((hi[1] - lo[1]) / dy).ceil() as usize + 1;
        let cols = ((hi[0] - lo[0]) / hl).ceil() as usize + 2;
        let parts = region_parts(l, g);
        let index = |v: f64, origin: f64, step: f64, n: usize| {
            (((v - origin) / step).floor().max(0.0) as usize).min(n)
        };
        let mut visit: Vec<(usize, usize)> = Vec::with_capacity(parts.len());
        for r in 0..rows {
            let y = lo[1] + r as f64 * dy;
            let shift = if r % 2 == 0 { 0.0 } else { 0.5 * hl };
            visit.clear();
            visit.extend(
                parts
                    .iter()
                    .filter(|(a, b)| y >= a[1] - dy && y <= b[1] + dy)
                    .map(|(a, b)| {
                        (
                            index(a[0] - shift - hl, lo[0], hl, cols),
                            (index(b[0] - shift + hl, lo[0], hl, cols) + 1).min(cols),
                        )
                    }),
            );
            visit.sort_unstable();
            let mut next = 0;
            let columns = visit.iter().flat_map(|&(a, b)| {
                let from = a.max(next);
                next = next.max(b);
                from..b
            });
            for c in columns {
                let p = [lo[0] + shift + c as f64 * hl, y];
                if local_size(l, g, p).is_some()
                    && g.contains(p)
                    && boundary_clearance(g, p) > 0.6 * hl
                    && !seeds.any_within(p, SEED_SEPARATION * hl)
                {
                    seeds.push(p);
                    insert(cdt, p)?;
                }
            }
        }
    }
    Ok(())
}

/// The triangles of the refined triangulation inside the domain, counter-clockwise, with
/// their vertices numbered as the triangles first use them.
fn inner_triangles(cdt: &Cdt, g: &Geometry) -> (Vec<Point>, Vec<[usize; 3]>) {
    let mut index: HashMap<usize, usize> = HashMap::new();
    let mut vertices: Vec<Point> = Vec::new();
    let mut triangles: Vec<[usize; 3]> = Vec::new();
    for face in cdt.inner_faces() {
        let vs = face.vertices();
        let p: [Point; 3] = vs.map(|v| [v.position().x, v.position().y]);
        let mid = centroid(p);
        if !g.contains(mid) {
            continue;
        }
        let mut tri = [0usize; 3];
        for (k, v) in vs.iter().enumerate() {
            let key = v.fix().index();
            tri[k] = *index.entry(key).or_insert_with(|| {
                vertices.push(p[k]);
                vertices.len() - 1
            });
        }
        if signed_area(p) < 0.0 {
            tri.swap(1, 2);
        }
        triangles.push(tri);
    }
    (vertices, triangles)
}

fn cross(a: Point, b: Point, p: Point) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Duplicates the vertices strictly inside each cut for the triangles on its right side, so the
/// two faces of the slit are separate boundaries.
fn split_along_cuts(
    g: &Geometry,
    mut vertices: Vec<Point>,
    mut triangles: Vec<[usize; 3]>,
) -> (Vec<Point>, Vec<[usize; 3]>) {
    for cut in &g.cuts {
        let len = dist(cut.a, cut.b);
        let on_cut: HashSet<usize> = (0..vertices.len())
            .filter(|&v| {
                let p = vertices[v];
                segment_distance(p, cut.a, cut.b) < 1e-9 * len
                    && dist(p, cut.a) > 1e-9 * len
                    && dist(p, cut.b) > 1e-9 * len
            })
            .collect();
        let mut twin: HashMap<usize, usize> = HashMap::new();
        for tri in triangles.iter_mut() {
            if !tri.iter().any(|v| on_cut.contains(v)) {
                continue;
            }
            let p = tri.map(|v| vertices[v]);
            let mid = centroid(p);
            if cross(cut.a, cut.b, mid) < 0.0 {
                for v in tri.iter_mut() {
                    if on_cut.contains(v) {
                        *v = *twin.entry(*v).or_insert_with(|| {
                            vertices.push(vertices[*v]);
                            vertices.len() - 1
                        });
                    }
                }
            }
        }
    }
    (vertices, triangles)
}

/// Tags every edge with one triangle: hole i, cut face, or outer boundary.
fn tag_boundary(g: &Geometry, vertices: &[Point], triangles: &[[usize; 3]]) -> Vec<BoundaryEdge> {
    let mut count: HashMap<[usize; 2], u8> = HashMap::new();
    for tri in triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            *count.entry([a.min(b), a.max(b)]).or_default() += 1;
        }
    }
    let mut out = Vec::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if count[&[a.min(b), a.max(b)]] != 1 {
                continue;
            }
            let (pa, pb) = (vertices[a], vertices[b]);
            let m = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
            let p = tri.map(|v| vertices[v]);
            let mid = centroid(p);
            let hole = g
                .holes
                .iter()
                .enumerate()
                .map(|(i, h)| (i, (dist(m, h.centre) - h.radius).abs() / h.radius))
                .min_by(|x, y| x.1.total_cmp(&y.1));
            let cut = g
                .cuts
                .iter()
                .enumerate()
                .find(|(_, c)| segment_distance(m, c.a, c.b) < 1e-9 * dist(c.a, c.b));
            let tag = if let Some((c, cutg)) = cut {
                let side = if cross(cutg.a, cutg.b, mid) > 0.0 {
                    1
                } else {
                    -1
                };
                BoundaryTag::Cut { cut: c, side }
            } else if let Some((i, rel)) = hole.filter(|&(_, rel)| rel < 0.1) {
                let _ = rel;
                BoundaryTag::Hole(i)
            } else {
                BoundaryTag::Outer
            };
            out.push(BoundaryEdge {
                vertices: [a, b],
                triangle: t,
                tag,
            });
        }
    }
    out
}
