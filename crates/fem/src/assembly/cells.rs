//! Per-cell geometry computed once per mesh and shared by every energy term: the inverse
//! Jacobian J⁻¹ of the map from the reference triangle and |det J| (twice the area).
//!
//! Straight cells have an affine map: one J⁻¹ and det J per cell. Curved (isoparametric P2)
//! cells have a quadratic map whose Jacobian varies, so they also keep J⁻¹ and det J at every
//! bulk quadrature point and at the centroid. The per-cell values of a curved cell are those of
//! its chord triangle; the higher-gradient term G_ε uses only those (see its module).

use crate::error::FemError;
use crate::mesh::Mesh;
use crate::space::Space;

/// Marks a straight cell in [`CellGeometry::first_point`].
const STRAIGHT: u32 = u32::MAX;

pub(crate) struct CellGeometry {
    /// J⁻¹ row-major per cell of the chord (affine) map: ξ = J⁻¹ (x − x0).
    pub jinv: Vec<[f64; 4]>,
    /// det J per cell of the chord map (> 0: counter-clockwise).
    pub det: Vec<f64>,
    /// Per cell, the index in `point_jinv`/`point_det` of its first quadrature point when it is
    /// curved; `STRAIGHT` otherwise. A curved cell has `points_per_cell` entries there: the
    /// quadrature points, then the centroid.
    first_point: Vec<u32>,
    point_jinv: Vec<[f64; 4]>,
    point_det: Vec<f64>,
    points_per_cell: usize,
}

fn invert(j: [[f64; 2]; 2], cell: usize) -> Result<([f64; 4], f64), FemError> {
    let d = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if !(d > 0.0) {
        return Err(FemError::InvertedCell { cell, det: d });
    }
    Ok(([j[1][1] / d, -j[0][1] / d, -j[1][0] / d, j[0][0] / d], d))
}

impl CellGeometry {
    /// The geometry of every cell of `mesh`; cells that `space` curves get their map at each
    /// of `points` (the bulk rule's reference points) and at the centroid.
    pub(crate) fn new(mesh: &Mesh, space: &Space, points: &[[f64; 2]]) -> Result<Self, FemError> {
        let n = mesh.triangles.len();
        let mut jinv = Vec::with_capacity(n);
        let mut det = Vec::with_capacity(n);
        let mut first_point = vec![STRAIGHT; n];
        let mut point_jinv = Vec::new();
        let mut point_det = Vec::new();
        let points_per_cell = points.len() + 1;
        let centroid = [1.0 / 3.0, 1.0 / 3.0];
        for t in 0..n {
            let j = mesh.jacobian(t);
            let d = j.determinant();
            if !(d > 0.0) {
                return Err(FemError::InvertedCell { cell: t, det: d });
            }
            let ji = j.try_inverse().expect("det > 0");
            jinv.push([ji[(0, 0)], ji[(0, 1)], ji[(1, 0)], ji[(1, 1)]]);
            det.push(d);
            if space.is_curved(t) {
                first_point[t] = point_det.len() as u32;
                for &p in points.iter().chain(std::iter::once(&centroid)) {
                    let (ji, d) = invert(space.jacobian_at(t, p), t)?;
                    point_jinv.push(ji);
                    point_det.push(d);
                }
            }
        }
        if point_det.len() >= STRAIGHT as usize {
            return Err(FemError::Meshing(
                "more curved cells than 32-bit indices address".into(),
            ));
        }
        Ok(Self {
            jinv,
            det,
            first_point,
            point_jinv,
            point_det,
            points_per_cell,
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.det.len()
    }

    /// J⁻¹ and det J of cell `t` at its quadrature points, with the stride between points:
    /// 0 for a straight cell (one value for all points), 1 for a curved one.
    #[inline]
    pub(crate) fn at_points(&self, t: usize) -> (&[[f64; 4]], &[f64], usize) {
        let first = self.first_point[t];
        if first == STRAIGHT {
            (
                std::slice::from_ref(&self.jinv[t]),
                std::slice::from_ref(&self.det[t]),
                0,
            )
        } else {
            let (a, b) = (first as usize, first as usize + self.points_per_cell);
            (&self.point_jinv[a..b], &self.point_det[a..b], 1)
        }
    }

    /// J⁻¹ of cell `t` at its centroid.
    pub(crate) fn jinv_at_centroid(&self, t: usize) -> &[f64; 4] {
        let first = self.first_point[t];
        if first == STRAIGHT {
            &self.jinv[t]
        } else {
            &self.point_jinv[first as usize + self.points_per_cell - 1]
        }
    }

    /// How many cells are curved.
    pub(crate) fn curved_cells(&self) -> usize {
        self.point_det.len() / self.points_per_cell
    }
}
