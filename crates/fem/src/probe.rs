//! Sampling a displacement at arbitrary points: the cell that holds a point, in the reference
//! or the deformed configuration, and the displacement and its gradient there, through the
//! cell's map (curved where the space curves it), so that P2 fields are evaluated as the
//! solver sees them rather than as the centroid values the output files hold per cell.

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use crate::error::FemError;
use crate::geometry::Point;
use crate::space::Space;
use crate::transfer::value_and_gradient;

/// The configuration query points are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Frame {
    /// Material points x of the undeformed matrix.
    #[default]
    Reference,
    /// Spatial points y = x + u(x), as in the pictures of the deformed configuration.
    Deformed,
}

impl Frame {
    pub const ALL: [Frame; 2] = [Frame::Reference, Frame::Deformed];

    /// The name in files and on the command line, as serde spells it.
    pub fn name(self) -> &'static str {
        match self {
            Frame::Reference => "reference",
            Frame::Deformed => "deformed",
        }
    }
}

/// The state at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub cell: usize,
    /// Coordinates of the point on the reference triangle of its cell.
    pub local: [f64; 2],
    pub reference: Point,
    pub deformed: Point,
    pub displacement: [f64; 2],
    /// F = I + ∇u (rows: components).
    pub gradient: Matrix2<f64>,
}

/// A displacement on a space, with the cells bucketed on a uniform grid for point location.
pub struct Sampler<'a> {
    space: &'a Space,
    u: &'a [f64],
    /// For [`Frame::Deformed`], the space with the deformed node positions, whose cell maps
    /// are then the ones inverted; `None` in the reference frame (`space` itself).
    deformed: Option<Space>,
    grid: Grid,
}

struct Grid {
    origin: Point,
    size: f64,
    columns: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
}

/// How far outside its cell a point may lie on the reference triangle and still be taken as
/// inside (points on a shared edge or on the boundary, to round-off).
const INSIDE_TOLERANCE: f64 = 1e-9;

impl<'a> Sampler<'a> {
    /// A sampler of `u` (two entries per node of `space`) for points given in `frame`.
    pub fn new(space: &'a Space, u: &'a [f64], frame: Frame) -> Result<Self, FemError> {
        if u.len() != space.n_dofs() {
            return Err(FemError::Meshing(format!(
                "the displacement has {} entries, its space {} dofs",
                u.len(),
                space.n_dofs()
            )));
        }
        let deformed = (frame == Frame::Deformed).then(|| Space {
            nodes: space.deformed_nodes(u),
            ..space.clone()
        });
        let grid = Grid::new(deformed.as_ref().unwrap_or(space));
        Ok(Self {
            space,
            u,
            deformed,
            grid,
        })
    }

    /// The space whose cell maps take reference-triangle points to the sampler's frame.
    fn located(&self) -> &Space {
        self.deformed.as_ref().unwrap_or(self.space)
    }

    /// The state at `x` (in the sampler's frame), or `None` where no cell holds it (inside a
    /// particle or outside the domain; in the deformed frame also in an opened cut).
    pub fn sample(&self, x: Point) -> Option<Sample> {
        let (t, local) = self.locate(x)?;
        let (v, g) = value_and_gradient(self.space, self.u, t, local);
        let reference = self.space.position_at(t, local);
        Some(Sample {
            cell: t,
            local,
            reference,
            deformed: [reference[0] + v[0], reference[1] + v[1]],
            displacement: v,
            gradient: Matrix2::new(1.0 + g[0][0], g[0][1], g[1][0], 1.0 + g[1][1]),
        })
    }

    fn locate(&self, x: Point) -> Option<(usize, [f64; 2])> {
        if !(x[0].is_finite() && x[1].is_finite()) {
            return None;
        }
        let scale = 1.0 + x[0].abs().max(x[1].abs());
        let located = self.located();
        for &t in self.grid.candidates(x) {
            let t = t as usize;
            // Newton from the centroid, then from near each corner: on a strongly distorted
            // (deformed) P2 cell the centroid's iteration may not reach the preimage.
            for guess in [[1.0 / 3.0; 2], [0.1, 0.1], [0.8, 0.1], [0.1, 0.8]] {
                let p = located.reference_point(t, x, guess);
                let inside = p[0] >= -INSIDE_TOLERANCE
                    && p[1] >= -INSIDE_TOLERANCE
                    && p[0] + p[1] <= 1.0 + INSIDE_TOLERANCE;
                if !inside {
                    continue;
                }
                // The iterate is the preimage only if it maps back onto x, and only a cell
                // whose map keeps its orientation there can hold x (where a deformed cell
                // folds, J ≤ 0, the fold's other side is some other cell's).
                let y = located.position_at(t, p);
                let j = located.jacobian_at(t, p);
                let orientation = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                if (y[0] - x[0]).abs().max((y[1] - x[1]).abs()) <= 1e-10 * scale
                    && orientation > 0.0
                {
                    return Some((t, p));
                }
            }
        }
        None
    }
}

impl Grid {
    /// Buckets of about one cell each, every cell in the buckets its node box (padded, as a
    /// curved edge may bow past its nodes) touches.
    fn new(space: &Space) -> Self {
        let n = space.degree.nodes_per_cell();
        let boxes: Vec<(Point, Point)> = space
            .cell_nodes
            .iter()
            .map(|c| {
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for &node in &c[..n] {
                    let p = space.nodes[node];
                    for k in 0..2 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                let pad = 0.25 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
                ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
            })
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (a, b) in &boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(f64::MIN_POSITIVE);
        let size = (area / boxes.len().max(1) as f64).sqrt().max(1e-12);
        let columns = (((hi[0] - lo[0]) / size).ceil() as usize).max(1);
        let rows = (((hi[1] - lo[1]) / size).ceil() as usize).max(1);
        let mut grid = Grid {
            origin: lo,
            size,
            columns,
            rows,
            cells: vec![Vec::new(); columns * rows],
        };
        for (t, (a, b)) in boxes.iter().enumerate() {
            let (c0, r0) = grid.bucket(*a);
            let (c1, r1) = grid.bucket(*b);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    grid.cells[r * columns + c].push(t as u32);
                }
            }
        }
        grid
    }

    fn bucket(&self, p: Point) -> (usize, usize) {
        let c = ((p[0] - self.origin[0]) / self.size).floor().max(0.0) as usize;
        let r = ((p[1] - self.origin[1]) / self.size).floor().max(0.0) as usize;
        (c.min(self.columns - 1), r.min(self.rows - 1))
    }

    fn candidates(&self, p: Point) -> &[u32] {
        let outside = p[0] < self.origin[0]
            || p[1] < self.origin[1]
            || p[0] > self.origin[0] + self.size * self.columns as f64
            || p[1] > self.origin[1] + self.size * self.rows as f64;
        if outside {
            return &[];
        }
        let (c, r) = self.bucket(p);
        &self.cells[r * self.columns + c]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Circle, Geometry};
    use crate::meshing::mesh_geometry;
    use crate::sizing::MeshSizing;
    use crate::space::Degree;

    fn field(p: [f64; 2]) -> [f64; 2] {
        [
            0.03 * p[0] * p[0] - 0.02 * p[0] * p[1] + 0.1 * p[1],
            0.01 * p[1] * p[1] - 0.05 * p[0],
        ]
    }

    fn gradient(p: [f64; 2]) -> [[f64; 2]; 2] {
        [
            [0.06 * p[0] - 0.02 * p[1], -0.02 * p[0] + 0.1],
            [-0.05, 0.02 * p[1]],
        ]
    }

    /// A disk of radius 3 with a hole of radius 1, P2 on cells curved along both circles, and
    /// the quadratic `field` interpolated at the nodes.
    fn holed_disk() -> (Space, Vec<f64>) {
        let g = Geometry::disk_with_holes(
            3.0,
            vec![Circle {
                centre: [0.0, 0.0],
                radius: 1.0,
            }],
        );
        let mesh = mesh_geometry(&g, &MeshSizing::uniform(0.4)).unwrap();
        let space = Space::curved(&mesh, Degree::P2, &g);
        let u = space.nodes.iter().flat_map(|&p| field(p)).collect();
        (space, u)
    }

    /// On straight cells a quadratic field is reproduced exactly at any point; on the cells
    /// curved along the circles it is reproduced to the interpolation error of the curved map.
    #[test]
    fn a_quadratic_field_is_sampled_as_it_is_in_the_reference_frame() {
        let (space, u) = holed_disk();
        let sampler = Sampler::new(&space, &u, Frame::Reference).unwrap();
        let mut checked = 0;
        for i in 0..40 {
            for j in 0..40 {
                let x = [
                    -3.0 + 6.0 * (i as f64 + 0.37) / 40.0,
                    -3.0 + 6.0 * (j as f64 + 0.61) / 40.0,
                ];
                let r = x[0].hypot(x[1]);
                let s = sampler.sample(x);
                if !(0.98..=3.0).contains(&r) {
                    assert!(s.is_none(), "{x:?} (r = {r}) is not in the matrix: {s:?}");
                    continue;
                }
                if !(1.02..=2.95).contains(&r) {
                    continue; // within a cell of the circles: on or off the curved cells
                }
                let s = s.unwrap_or_else(|| panic!("{x:?} (r = {r}) not located"));
                assert!(
                    (s.reference[0] - x[0]).abs() < 1e-12 && (s.reference[1] - x[1]).abs() < 1e-12
                );
                let (v, g) = (field(x), gradient(x));
                let curved = space.is_curved(s.cell);
                let tol = if curved { 1e-4 } else { 1e-12 };
                assert!((s.displacement[0] - v[0]).abs() < tol, "{x:?}: {s:?}");
                assert!((s.displacement[1] - v[1]).abs() < tol, "{x:?}: {s:?}");
                for a in 0..2 {
                    for b in 0..2 {
                        let f = s.gradient[(a, b)] - if a == b { 1.0 } else { 0.0 };
                        assert!((f - g[a][b]).abs() < 1e2 * tol, "{x:?}: {s:?}");
                    }
                }
                assert_eq!(
                    s.deformed,
                    [
                        s.reference[0] + s.displacement[0],
                        s.reference[1] + s.displacement[1]
                    ]
                );
                checked += 1;
            }
        }
        assert!(checked > 800, "{checked} points checked");
    }

    /// A point located in the deformed frame is the image of the material point sampled in the
    /// reference frame, with the same state.
    #[test]
    fn the_deformed_frame_inverts_the_deformation() {
        let (space, u) = holed_disk();
        let reference = Sampler::new(&space, &u, Frame::Reference).unwrap();
        let deformed = Sampler::new(&space, &u, Frame::Deformed).unwrap();
        for k in 0..50 {
            let a = 0.37 * k as f64;
            let r = 1.3 + 1.5 * (k as f64 / 50.0);
            let s = reference.sample([r * a.cos(), r * a.sin()]).unwrap();
            let back = deformed.sample(s.deformed).unwrap();
            for c in 0..2 {
                assert!(
                    (back.reference[c] - s.reference[c]).abs() < 1e-10,
                    "{s:?} {back:?}"
                );
            }
            // Generic points, never on an edge: the same cell, the same state.
            assert_eq!(back.cell, s.cell, "{s:?} {back:?}");
            assert!((back.gradient - s.gradient).norm() < 1e-8, "{s:?} {back:?}");
        }
        // The hole's deformed image holds no matrix.
        assert!(deformed.sample([0.0, 0.0]).is_none());
    }

    #[test]
    fn a_displacement_of_the_wrong_length_is_refused() {
        let (space, u) = holed_disk();
        assert!(Sampler::new(&space, &u[1..], Frame::Reference).is_err());
    }
}
