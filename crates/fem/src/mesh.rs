//! Triangular meshes: vertices, counter-clockwise triangles, tagged boundary edges, edge lists,
//! a quality report, and uniform and marked (longest-edge) refinement.

use std::collections::HashMap;

use serde::Serialize;

use crate::geometry::{Geometry, Outer, Point, dist};

/// Which part of the boundary an edge lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum BoundaryTag {
    Outer,
    /// Hole (particle, cluster) number i of the geometry.
    Hole(usize),
    /// Face `side` (+1 left of a → b, −1 right) of cut number `cut`.
    Cut {
        cut: usize,
        side: i8,
    },
    /// A Gmsh physical group.
    Physical(i32),
}

/// A boundary edge with its one adjacent triangle; `vertices` run counter-clockwise around
/// that triangle (so the domain is on the left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryEdge {
    pub vertices: [usize; 2],
    pub triangle: usize,
    pub tag: BoundaryTag,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Point>,
    /// Counter-clockwise vertex triples.
    pub triangles: Vec<[usize; 3]>,
    pub boundary: Vec<BoundaryEdge>,
}

/// The unique edges of a mesh and, per triangle, its edges in local order
/// (edge k joins local vertices k and (k+1) % 3).
#[derive(Debug, Clone, PartialEq)]
pub struct Edges {
    /// Vertex pairs, smaller index first.
    pub vertices: Vec<[usize; 2]>,
    pub of_triangle: Vec<[usize; 3]>,
    /// The one or two triangles on each edge, with the local edge number in each.
    pub triangles: Vec<[(usize, usize); 2]>,
    /// Number of triangles on each edge (1 on the boundary, 2 inside).
    pub multiplicity: Vec<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QualityReport {
    pub triangles: usize,
    pub vertices: usize,
    pub boundary_edges: usize,
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    pub h_min: f64,
    pub h_max: f64,
    pub area: f64,
}

fn angles(p: [Point; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for k in 0..3 {
        let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
        let u = [b[0] - a[0], b[1] - a[1]];
        let v = [c[0] - a[0], c[1] - a[1]];
        let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
        out[k] = cos.clamp(-1.0, 1.0).acos().to_degrees();
    }
    out
}

pub(crate) fn signed_area(p: [Point; 3]) -> f64 {
    0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
}

impl Mesh {
    pub fn corners(&self, t: usize) -> [Point; 3] {
        self.triangles[t].map(|v| self.vertices[v])
    }

    /// J = [p1 − p0, p2 − p0] of triangle t: the affine map from the reference triangle.
    pub fn jacobian(&self, t: usize) -> nalgebra::Matrix2<f64> {
        let p = self.corners(t);
        nalgebra::Matrix2::new(
            p[1][0] - p[0][0],
            p[2][0] - p[0][0],
            p[1][1] - p[0][1],
            p[2][1] - p[0][1],
        )
    }

    pub fn area(&self, t: usize) -> f64 {
        signed_area(self.corners(t))
    }

    pub fn edges(&self) -> Edges {
        let mut index: HashMap<[usize; 2], usize> =
            HashMap::with_capacity(self.triangles.len() * 2);
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        let mut multiplicity = Vec::new();
        let mut of_triangle = Vec::with_capacity(self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            let mut local = [0; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = [a.min(b), a.max(b)];
                let e = *index.entry(key).or_insert_with(|| {
                    vertices.push(key);
                    triangles.push([(t, k), (usize::MAX, 0)]);
                    multiplicity.push(0u8);
                    vertices.len() - 1
                });
                if multiplicity[e] == 1 {
                    triangles[e][1] = (t, k);
                }
                multiplicity[e] += 1;
                local[k] = e;
            }
            of_triangle.push(local);
        }
        Edges {
            vertices,
            of_triangle,
            triangles,
            multiplicity,
        }
    }

    pub fn quality(&self) -> QualityReport {
        let (mut amin, mut amax) = (f64::INFINITY, 0.0f64);
        let (mut hmin, mut hmax) = (f64::INFINITY, 0.0f64);
        let mut area = 0.0;
        for t in 0..self.triangles.len() {
            let p = self.corners(t);
            for a in angles(p) {
                amin = amin.min(a);
                amax = amax.max(a);
            }
            for k in 0..3 {
                let l = dist(p[k], p[(k + 1) % 3]);
                hmin = hmin.min(l);
                hmax = hmax.max(l);
            }
            area += signed_area(p);
        }
        QualityReport {
            triangles: self.triangles.len(),
            vertices: self.vertices.len(),
            boundary_edges: self.boundary.len(),
            min_angle_deg: amin,
            max_angle_deg: amax,
            h_min: hmin,
            h_max: hmax,
            area,
        }
    }

    /// Boundary edges with a given tag.
    pub fn boundary_with(&self, tag: BoundaryTag) -> impl Iterator<Item = &BoundaryEdge> {
        self.boundary.iter().filter(move |e| e.tag == tag)
    }

    /// Vertices on boundary edges with a given tag, sorted.
    pub fn boundary_vertices(&self, tag: BoundaryTag) -> Vec<usize> {
        let mut v: Vec<usize> = self.boundary_with(tag).flat_map(|e| e.vertices).collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Checks orientation (every area > 0) and that boundary edges are exactly the edges with one
    /// triangle.
    pub fn check(&self) -> Result<(), String> {
        for t in 0..self.triangles.len() {
            let a = self.area(t);
            if !(a > 0.0) {
                return Err(format!("triangle {t} has area {a}: not counter-clockwise"));
            }
        }
        let edges = self.edges();
        let open = edges.multiplicity.iter().filter(|&&m| m == 1).count();
        if open != self.boundary.len() {
            return Err(format!(
                "{open} edges have one triangle, {} boundary edges are tagged",
                self.boundary.len()
            ));
        }
        if let Some(e) = edges.multiplicity.iter().position(|&m| m > 2) {
            return Err(format!(
                "edge {:?} has more than two triangles",
                edges.vertices[e]
            ));
        }
        Ok(())
    }

    /// Splits every triangle into four by its edge midpoints. New vertices on a boundary edge of a
    /// disk or hole are moved onto the circle when `geometry` is given.
    pub fn refine_uniformly(&self, geometry: Option<&Geometry>) -> Mesh {
        let all = vec![true; self.triangles.len()];
        self.refine_marked(&all, geometry, true).0
    }

    /// Refines the marked triangles by longest-edge bisection with conformity closure: every
    /// marked triangle, and every triangle whose edge gets split, splits its longest edge; the
    /// closure repeats until no triangle has a split edge other than (also) its longest. Angles
    /// stay bounded below by half the smallest angle of the input.
    pub fn refine(&self, marked: &[bool], geometry: Option<&Geometry>) -> Mesh {
        self.refine_marked(marked, geometry, false).0
    }

    /// The size of cell t: the edge of the equilateral triangle of its area (a sliver's longest
    /// edge would overstate it).
    pub fn cell_size(&self, t: usize) -> f64 {
        (4.0 * self.area(t).abs() / 3f64.sqrt()).sqrt()
    }

    /// [`Mesh::refine`], and for each cell of the refined mesh the cell of `self` it lies in
    /// (what [`crate::transfer::prolong_to_children`] needs to move a solution onto it).
    pub fn refine_with_parents(
        &self,
        marked: &[bool],
        geometry: Option<&Geometry>,
    ) -> (Mesh, Vec<usize>) {
        self.refine_marked(marked, geometry, false)
    }

    /// Which edges a refinement splits: every edge with `all_edges`, else the longest edge of
    /// each marked cell, then of each neighbour across a split edge, until every cell with a
    /// split edge splits its longest (so the bisection is conforming).
    fn edges_to_split(
        &self,
        edges: &Edges,
        longest: &[usize],
        marked: &[bool],
        all_edges: bool,
    ) -> Vec<bool> {
        let mut split = vec![all_edges; edges.vertices.len()];
        if !all_edges {
            let mut queue: Vec<usize> = (0..self.triangles.len()).filter(|&t| marked[t]).collect();
            while let Some(t) = queue.pop() {
                let e = edges.of_triangle[t][longest[t]];
                if split[e] {
                    continue;
                }
                split[e] = true;
                // The neighbour across e must split its longest edge too.
                for &(n, _) in &edges.triangles[e] {
                    if n != usize::MAX && n != t {
                        queue.push(n);
                    }
                }
            }
            // Closure: a triangle with any split edge splits its longest edge.
            loop {
                let mut changed = false;
                for t in 0..self.triangles.len() {
                    let es = edges.of_triangle[t];
                    let l = es[longest[t]];
                    if !split[l] && es.iter().any(|&e| split[e]) {
                        split[l] = true;
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
        }
        split
    }

    fn refine_marked(
        &self,
        marked: &[bool],
        geometry: Option<&Geometry>,
        all_edges: bool,
    ) -> (Mesh, Vec<usize>) {
        let edges = self.edges();
        let longest: Vec<usize> = (0..self.triangles.len())
            .map(|t| {
                let p = self.corners(t);
                let len = |k: usize| dist(p[k], p[(k + 1) % 3]);
                (0..3)
                    .max_by(|&a, &b| len(a).total_cmp(&len(b)).then(b.cmp(&a)))
                    .unwrap()
            })
            .collect();
        let split = self.edges_to_split(&edges, &longest, marked, all_edges);
        let mut vertices = self.vertices.clone();
        let boundary_tag: HashMap<[usize; 2], BoundaryTag> = self
            .boundary
            .iter()
            .map(|b| {
                (
                    [
                        b.vertices[0].min(b.vertices[1]),
                        b.vertices[0].max(b.vertices[1]),
                    ],
                    b.tag,
                )
            })
            .collect();
        let mut midpoint = vec![usize::MAX; edges.vertices.len()];
        for (e, &[a, b]) in edges.vertices.iter().enumerate() {
            if split[e] {
                let (pa, pb) = (self.vertices[a], self.vertices[b]);
                let mut m = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
                if let (Some(g), Some(tag)) = (geometry, boundary_tag.get(&[a, b])) {
                    m = project_to_boundary(g, *tag, m);
                }
                midpoint[e] = vertices.len();
                vertices.push(m);
            }
        }
        let mut triangles = Vec::with_capacity(self.triangles.len() * 2);
        let mut parents = Vec::with_capacity(self.triangles.len() * 2);
        for (t, tri) in self.triangles.iter().enumerate() {
            let before = triangles.len();
            let es = edges.of_triangle[t];
            let l = longest[t];
            // Rotate so that local edge 0 is the longest: vertices (a, b, c), edge a–b longest.
            let (a, b, c) = (tri[l], tri[(l + 1) % 3], tri[(l + 2) % 3]);
            let (e_ab, e_bc, e_ca) = (es[l], es[(l + 1) % 3], es[(l + 2) % 3]);
            if !split[e_ab] {
                triangles.push(*tri);
                parents.push(t);
                continue;
            }
            let m = midpoint[e_ab];
            // Bisect a–b at m into (a, m, c) and (m, b, c), then split those halves' other edges.
            let halves = [([a, m, c], e_ca, 2), ([m, b, c], e_bc, 1)];
            for (half, other, k) in halves {
                if split[other] {
                    // The split edge of the half is its edge k (c–a or b–c); join its midpoint to m.
                    let q = midpoint[other];
                    match k {
                        2 => {
                            // half (a, m, c), edge c–a split at q
                            triangles.push([a, m, q]);
                            triangles.push([m, c, q]);
                        }
                        _ => {
                            // half (m, b, c), edge b–c split at q
                            triangles.push([m, b, q]);
                            triangles.push([m, q, c]);
                        }
                    }
                } else {
                    triangles.push(half);
                }
            }
            parents.resize(parents.len() + triangles.len() - before, t);
        }
        let boundary = rebuild_boundary(&triangles, &self.boundary, &edges, &midpoint);
        let mesh = Mesh {
            vertices,
            triangles,
            boundary,
        };
        (mesh, parents)
    }
}

/// Boundary edges of the refined mesh: each old boundary edge, or its two halves, keep its tag.
fn rebuild_boundary(
    triangles: &[[usize; 3]],
    old: &[BoundaryEdge],
    edges: &Edges,
    midpoint: &[usize],
) -> Vec<BoundaryEdge> {
    let index: HashMap<[usize; 2], usize> = edges
        .vertices
        .iter()
        .enumerate()
        .map(|(e, &k)| (k, e))
        .collect();
    let mut pieces: HashMap<(usize, usize), BoundaryTag> = HashMap::new();
    for b in old {
        let [p, q] = b.vertices;
        let e = index[&[p.min(q), p.max(q)]];
        let m = midpoint[e];
        if m == usize::MAX {
            pieces.insert((p, q), b.tag);
        } else {
            pieces.insert((p, m), b.tag);
            pieces.insert((m, q), b.tag);
        }
    }
    let mut out = Vec::with_capacity(pieces.len());
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if let Some(&tag) = pieces.get(&(a, b)) {
                out.push(BoundaryEdge {
                    vertices: [a, b],
                    triangle: t,
                    tag,
                });
            }
        }
    }
    out
}

/// Moves a point of a boundary edge onto the exact curve it approximates.
pub(crate) fn project_to_boundary(g: &Geometry, tag: BoundaryTag, p: Point) -> Point {
    let onto = |c: Point, r: f64| {
        let d = dist(p, c);
        if d > 0.0 {
            [c[0] + (p[0] - c[0]) * r / d, c[1] + (p[1] - c[1]) * r / d]
        } else {
            p
        }
    };
    match (tag, &g.outer) {
        (BoundaryTag::Outer, Outer::Disk { centre, radius }) => onto(*centre, *radius),
        (BoundaryTag::Hole(i), _) if i < g.holes.len() => {
            onto(g.holes[i].centre, g.holes[i].radius)
        }
        _ => p,
    }
}
