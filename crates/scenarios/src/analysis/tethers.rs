//! Tethers between every pair of particles, measured as lengths from a continuous field so that
//! the answer does not depend on the mesh.
//!
//! The cell values of J are recovered to the vertices (the area-weighted mean of the cells
//! around each vertex) and interpolated linearly in each cell: J_h is continuous, and its
//! level set J_h = threshold is a set of segments, one per cell it crosses. The densified set is
//! D = {J_h < threshold}; the distance to its edge, d(x), is the distance to those segments
//! (particle and domain boundaries are not edges: they do not thin a tether).
//!
//! Particles i and j are joined through the cells whose centroid lies in D, connected through
//! shared edges, from the cells near particle i (centroid within `reach_i` of its boundary) to
//! those near particle j. Of all such paths the one whose smallest d is largest (the widest
//! path) fixes the tether's narrowest section: its cell v of smallest d. The width there is
//! measured along the line from the nearest point of the edge of D through v's centroid, to
//! where that line leaves D (J_h back above the threshold, found by bisection): for a band, the
//! section across it, about twice v's depth. Where that line is longer than four depths it
//! runs along the band (near a blunt end the nearest edge is the end itself), and the width is
//! the shortest chord of D through v's centroid instead. The tether is present when that width is at least
//! [`TETHER_MIN_WIDTH_FRACTION`] of the smaller radius. With three or more particles a path
//! from i to j may pass through the cells near a third particle k (a densified ring around k
//! joins the bands that meet it): i and j are then reported joined, through k, and `length`
//! is still the distance between where the path meets i and j. A line of single densified cells has
//! J_h above the threshold almost everywhere (each vertex also sees the cells beside it), so it
//! joins nothing.

use std::collections::HashMap;

use fem::{CellLocator, Circle, Mesh, Point, centroid};
use serde::{Deserialize, Serialize};

use super::{TETHER_MIN_WIDTH_FRACTION, TETHER_REACH_FRACTION, dist};

/// The tether between one pair of particles (reference configuration, lengths in the
/// scenario's units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairTether {
    /// Particles (i, j), i < j.
    pub pair: [usize; 2],
    /// Joined by a densified connection at least [`TETHER_MIN_WIDTH_FRACTION`] · min(R_i, R_j)
    /// wide at its narrowest section.
    pub present: bool,
    /// The width of the widest connection at its narrowest section; `None` where the particles
    /// are not joined by densified cells at all.
    pub width: Option<f64>,
    /// Where that section is (the centroid of its cell).
    pub narrowest_at: Option<Point>,
    /// The distance between the points where the connection meets the two particles.
    pub length: Option<f64>,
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
}

/// J recovered to the vertices: the area-weighted mean of the cells around each vertex.
fn recovered(mesh: &Mesh, det_f: &[f64]) -> Vec<f64> {
    let mut sum = vec![0.0; mesh.vertices.len()];
    let mut weight = vec![0.0; mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let a = mesh.area(t).abs();
        for &v in tri {
            sum[v] += a * det_f[t];
            weight[v] += a;
        }
    }
    sum.iter()
        .zip(&weight)
        .map(|(s, w)| if *w > 0.0 { s / w } else { f64::NAN })
        .collect()
}

/// The segments of the level set J_h = `threshold`, in a bucket grid for nearest-point
/// queries.
struct Edge {
    segments: Vec<[Point; 2]>,
    bucket: f64,
    grid: HashMap<(i64, i64), Vec<usize>>,
    /// The bucket keys' bounds: no segment lies outside them.
    lo: (i64, i64),
    hi: (i64, i64),
}

impl Edge {
    fn new(mesh: &Mesh, nodal: &[f64], threshold: f64) -> Self {
        let mut segments = Vec::new();
        let mut sizes = Vec::new();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let p = tri.map(|v| mesh.vertices[v]);
            let f = tri.map(|v| nodal[v] - threshold);
            let mut crossing = Vec::with_capacity(2);
            for k in 0..3 {
                let (a, b) = (k, (k + 1) % 3);
                if (f[a] < 0.0) != (f[b] < 0.0) {
                    let s = f[a] / (f[a] - f[b]);
                    crossing.push([
                        p[a][0] + s * (p[b][0] - p[a][0]),
                        p[a][1] + s * (p[b][1] - p[a][1]),
                    ]);
                }
            }
            if let [a, b] = crossing[..] {
                segments.push([a, b]);
                sizes.push(mesh.cell_size(t));
            }
        }
        sizes.sort_by(f64::total_cmp);
        let bucket = sizes
            .get(sizes.len() / 2)
            .copied()
            .unwrap_or(1.0)
            .max(1e-12);
        let key = |p: Point| {
            (
                (p[0] / bucket).floor() as i64,
                (p[1] / bucket).floor() as i64,
            )
        };
        let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        let (mut lo, mut hi) = ((i64::MAX, i64::MAX), (i64::MIN, i64::MIN));
        for (s, [a, b]) in segments.iter().enumerate() {
            let (ka, kb) = (key(*a), key(*b));
            for x in ka.0.min(kb.0)..=ka.0.max(kb.0) {
                for y in ka.1.min(kb.1)..=ka.1.max(kb.1) {
                    grid.entry((x, y)).or_default().push(s);
                    lo = (lo.0.min(x), lo.1.min(y));
                    hi = (hi.0.max(x), hi.1.max(y));
                }
            }
        }
        Self {
            segments,
            bucket,
            grid,
            lo,
            hi,
        }
    }

    /// The distance from `p` to the nearest segment and the nearest point on it; `None`
    /// without segments.
    fn nearest(&self, p: Point) -> Option<(f64, Point)> {
        if self.segments.is_empty() {
            return None;
        }
        let (bx, by) = (
            (p[0] / self.bucket).floor() as i64,
            (p[1] / self.bucket).floor() as i64,
        );
        // Rings of buckets around p's: a segment in ring k + 1 or beyond is at least k
        // buckets away.
        let rings = (bx - self.lo.0)
            .abs()
            .max((self.hi.0 - bx).abs())
            .max((by - self.lo.1).abs())
            .max((self.hi.1 - by).abs());
        let mut best: Option<(f64, Point)> = None;
        for k in 0..=rings {
            // The ring's buckets only: its top and bottom rows, then its sides between them.
            let rows: &[i64] = if k == 0 { &[by] } else { &[by - k, by + k] };
            let top_and_bottom = (bx - k..=bx + k).flat_map(|x| rows.iter().map(move |&y| (x, y)));
            let sides = (by - k + 1..by + k).flat_map(|y| [(bx - k, y), (bx + k, y)]);
            for key in top_and_bottom.chain(sides) {
                for &s in self.grid.get(&key).into_iter().flatten() {
                    let (d, q) = to_segment(p, self.segments[s]);
                    if best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, q));
                    }
                }
            }
            if best.is_some_and(|(d, _)| d <= k as f64 * self.bucket) {
                break;
            }
        }
        best
    }
}

/// The distance from `p` to the segment and its nearest point.
fn to_segment(p: Point, [a, b]: [Point; 2]) -> (f64, Point) {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + s * ab[0], a[1] + s * ab[1]];
    (dist(p, q), q)
}

/// J_h, the recovered field, where the densified set is J_h < `threshold`.
struct Recovered<'a> {
    mesh: &'a Mesh,
    locator: CellLocator<'a>,
    nodal: &'a [f64],
    threshold: f64,
}

impl Recovered<'_> {
    /// Whether `p` is in the densified set: J_h there, the vertex values interpolated
    /// linearly in the cell holding it, below the threshold; `None` outside the mesh.
    fn inside(&self, p: Point) -> Option<bool> {
        let t = self.locator.find(p)?;
        let [a, b, c] = self.mesh.triangles[t].map(|v| self.mesh.vertices[v]);
        let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        let l1 = ((p[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (p[1] - a[1])) / det;
        let l2 = ((b[0] - a[0]) * (p[1] - a[1]) - (p[0] - a[0]) * (b[1] - a[1])) / det;
        let [va, vb, vc] = self.mesh.triangles[t].map(|v| self.nodal[v]);
        Some((1.0 - l1 - l2) * va + l1 * vb + l2 * vc < self.threshold)
    }

    /// The length of the densified set along the ray from `from` (on its edge) in the unit
    /// direction `n`, walked in steps of `step` up to `limit`: where J_h rises back to the
    /// threshold (bisected), or where the ray leaves the mesh.
    fn across(&self, from: Point, n: Point, step: f64, limit: f64) -> f64 {
        self.ray(from, n, step, limit).0
    }

    /// [`Self::across`], with whether the ray ended where J_h rose back to the threshold
    /// (not at a particle, the domain's boundary or the limit).
    fn ray(&self, from: Point, n: Point, step: f64, limit: f64) -> (f64, bool) {
        let inside = |s: f64| self.inside([from[0] + s * n[0], from[1] + s * n[1]]);
        let mut s_in = 0.0;
        let mut s = 0.25 * step;
        let mut at_edge = false;
        while s < limit {
            match inside(s) {
                Some(true) => s_in = s,
                Some(false) => {
                    at_edge = true;
                    break;
                }
                None => break,
            }
            s += step;
        }
        let mut s_out = s.min(limit);
        for _ in 0..40 {
            let mid = 0.5 * (s_in + s_out);
            if inside(mid) == Some(true) {
                s_in = mid;
            } else {
                s_out = mid;
            }
        }
        (0.5 * (s_in + s_out), at_edge)
    }

    /// The shortest chord of the densified set through `p`, over 36 directions 5° apart, of
    /// those that end on the edge of the set both ways (a chord cut by a particle is not a
    /// section): the section across a band at `p` whatever its direction; `None` where J_h at
    /// `p` is not below the threshold or no chord ends on the edge.
    fn shortest_chord(&self, p: Point, step: f64, limit: f64) -> Option<f64> {
        if self.inside(p) != Some(true) {
            return None;
        }
        (0..36)
            .filter_map(|k| {
                let a = (k as f64 * 5.0).to_radians();
                let n = [a.cos(), a.sin()];
                let (ahead, a_edge) = self.ray(p, n, step, limit);
                let (behind, b_edge) = self.ray(p, [-n[0], -n[1]], step, limit);
                (a_edge && b_edge).then_some(ahead + behind)
            })
            .reduce(f64::min)
    }
}

/// A section from the edge longer than this many depths of its point runs along the band, not
/// across it: a band's section through its deepest point is two depths.
const ALONG_BAND_DEPTHS: f64 = 4.0;

/// How far from particle i's boundary a cell still meets it: a quarter of R_i (the paper's
/// tethers split into thin strands near the particle), but never more than a quarter of the
/// gap to the nearest other particle, so the zones of two particles never touch.
pub(super) fn reaches(holes: &[Circle]) -> Vec<f64> {
    (0..holes.len())
        .map(|i| {
            let gap = (0..holes.len())
                .filter(|&j| j != i)
                .map(|j| dist(holes[i].centre, holes[j].centre) - holes[i].radius - holes[j].radius)
                .fold(f64::INFINITY, f64::min);
            (TETHER_REACH_FRACTION * holes[i].radius).min(0.25 * gap.max(0.0))
        })
        .collect()
}

/// The tether of every pair (i, j), i < j, of the particles `holes` in the cell field `det_f`
/// on `mesh`, densified where J < `threshold` (the rule is in the module's doc). Up to 128
/// particles are measured; pairs with a particle beyond are reported absent.
pub fn tether_table(
    mesh: &Mesh,
    holes: &[Circle],
    det_f: &[f64],
    threshold: f64,
) -> Vec<PairTether> {
    let pairs: Vec<[usize; 2]> = (0..holes.len())
        .flat_map(|i| (i + 1..holes.len()).map(move |j| [i, j]))
        .collect();
    let mut table: Vec<PairTether> = pairs
        .iter()
        .map(|&pair| PairTether {
            pair,
            present: false,
            width: None,
            narrowest_at: None,
            length: None,
        })
        .collect();
    if holes.len() < 2 || !det_f.iter().any(|&j| j < threshold) {
        return table;
    }
    let nodal = recovered(mesh, det_f);
    let n = mesh.triangles.len();
    let centroids: Vec<Point> = (0..n).map(|t| centroid(mesh.corners(t))).collect();
    let in_d: Vec<bool> = (0..n)
        .map(|t| mesh.triangles[t].iter().map(|&v| nodal[v]).sum::<f64>() / 3.0 < threshold)
        .collect();
    let edge = Edge::new(mesh, &nodal, threshold);
    let reach = reaches(holes);
    let measured = holes.len().min(128);
    // The particle each cell of D meets, if any (the zones do not overlap).
    let meets: Vec<Option<usize>> = (0..n)
        .map(|t| {
            (in_d[t])
                .then(|| {
                    (0..measured)
                        .find(|&i| dist(centroids[t], holes[i].centre) - holes[i].radius < reach[i])
                })
                .flatten()
        })
        .collect();
    let depth: Vec<f64> = (0..n)
        .map(|t| match (in_d[t], meets[t]) {
            (false, _) => f64::NEG_INFINITY,
            (true, Some(_)) => f64::INFINITY,
            (true, None) => edge.nearest(centroids[t]).map_or(f64::INFINITY, |(d, _)| d),
        })
        .collect();
    let edges = mesh.edges();
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (e, &[(a, _), (b, _)]) in edges.triangles.iter().enumerate() {
        if edges.multiplicity[e] == 2 && in_d[a] && in_d[b] {
            neighbours[a].push(b);
            neighbours[b].push(a);
        }
    }
    let bottleneck = bottlenecks(&in_d, &depth, &meets, &neighbours);
    let field = Recovered {
        mesh,
        locator: CellLocator::new(mesh),
        nodal: &nodal,
        threshold,
    };
    for row in &mut table {
        let Some(&v) = bottleneck.get(&row.pair) else {
            continue;
        };
        let [i, j] = row.pair;
        let c = centroids[v];
        // No edge at all: D is everything (the width is unbounded).
        let width = edge.nearest(c).map(|(d, foot)| {
            if d == 0.0 {
                return 0.0;
            }
            let normal = [(c[0] - foot[0]) / d, (c[1] - foot[1]) / d];
            let h = mesh.cell_size(v);
            let limit = 20.0 * d + 10.0 * h;
            let from_edge = field.across(foot, normal, 0.25 * h, limit);
            // Across a band the ray from the nearest edge through v's centroid is about 2d
            // long. Near a blunt end the nearest edge is the end itself and the ray runs along
            // the band (Fig. 5's re-expanding tether: 5.3 at d = 0.25): then the section is
            // the shortest chord through the narrowest point.
            if from_edge > ALONG_BAND_DEPTHS * d {
                field
                    .shortest_chord(c, 0.25 * h, limit)
                    .map_or(from_edge, |chord| chord.min(from_edge))
            } else {
                from_edge
            }
        });
        let smaller = holes[i].radius.min(holes[j].radius);
        row.present = width.is_none_or(|w| w >= TETHER_MIN_WIDTH_FRACTION * smaller);
        row.width = width;
        row.narrowest_at = Some(c);
        let level = depth[v];
        let contact = |p: usize| {
            nearest_meeting(&neighbours, &depth, &meets, level, v, p).map(|t| {
                let (o, r) = (holes[p].centre, holes[p].radius);
                let d = dist(centroids[t], o);
                [
                    o[0] + r * (centroids[t][0] - o[0]) / d,
                    o[1] + r * (centroids[t][1] - o[1]) / d,
                ]
            })
        };
        row.length = contact(i).zip(contact(j)).map(|(a, b)| dist(a, b));
    }
    table
}

/// The widest paths: the cells of D from the deepest down, each joined to its neighbours
/// already in; a pair (i, j) is joined first by the cell whose depth is its bottleneck, which
/// this returns per joined pair.
fn bottlenecks(
    in_d: &[bool],
    depth: &[f64],
    meets: &[Option<usize>],
    neighbours: &[Vec<usize>],
) -> HashMap<[usize; 2], usize> {
    let n = in_d.len();
    let mut order: Vec<usize> = (0..n).filter(|&t| in_d[t]).collect();
    order.sort_by(|&a, &b| depth[b].total_cmp(&depth[a]).then(a.cmp(&b)));
    let mut components = Components::new(n);
    let mut mask = vec![0u128; n];
    let mut added = vec![false; n];
    let mut bottleneck: HashMap<[usize; 2], usize> = HashMap::new();
    for &v in &order {
        added[v] = true;
        mask[v] = meets[v].map_or(0, |i| 1u128 << i);
        for &w in &neighbours[v] {
            if !added[w] {
                continue;
            }
            let (rv, rw) = (components.root(v), components.root(w));
            if rv == rw {
                continue;
            }
            let (mv, mw) = (mask[rv], mask[rw]);
            for i in bits(mv) {
                for j in bits(mw) {
                    if i != j {
                        bottleneck.entry([i.min(j), i.max(j)]).or_insert(v);
                    }
                }
            }
            components.0[rv] = rw;
            mask[rw] = mv | mw;
        }
    }
    bottleneck
}

/// The set bits of `m`.
fn bits(m: u128) -> impl Iterator<Item = usize> {
    (0..128).filter(move |&i| m & (1u128 << i) != 0)
}

/// The cell meeting particle `p` nearest (in steps through shared edges) to `from`, through
/// cells at least `level` deep.
fn nearest_meeting(
    neighbours: &[Vec<usize>],
    depth: &[f64],
    meets: &[Option<usize>],
    level: f64,
    from: usize,
    p: usize,
) -> Option<usize> {
    let mut seen = std::collections::HashSet::from([from]);
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(t) = queue.pop_front() {
        if meets[t] == Some(p) {
            return Some(t);
        }
        for &w in &neighbours[t] {
            if depth[w] >= level && seen.insert(w) {
                queue.push_back(w);
            }
        }
    }
    None
}

/// The pairs of `table` joined by a tether (`present`).
pub fn present_pairs(table: &[PairTether]) -> Vec<[usize; 2]> {
    table.iter().filter(|r| r.present).map(|r| r.pair).collect()
}

/// The narrowest width of the tether joining particles 0 and 1 in `table`; `None` when they
/// are not joined by one.
pub fn first_pair_width(table: &[PairTether]) -> Option<f64> {
    table
        .first()
        .filter(|r| r.present && r.pair == [0, 1])
        .and_then(|r| r.width)
}

/// The pairs (i, j), i < j, joined by a tether ([`tether_table`]'s `present`).
pub fn tethers(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Vec<[usize; 2]> {
    present_pairs(&tether_table(mesh, holes, det_f, threshold))
}

/// The narrowest width of the tether joining particles 0 and 1 ([`tether_table`]); `None` when
/// they are not joined by one.
pub fn tether_width(mesh: &Mesh, holes: &[Circle], det_f: &[f64], threshold: f64) -> Option<f64> {
    first_pair_width(&tether_table(mesh, holes, det_f, threshold))
}
