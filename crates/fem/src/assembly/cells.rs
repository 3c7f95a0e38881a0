//! Per-cell geometry computed once per mesh and shared by every energy term: the inverse
//! Jacobian J⁻¹ of the affine map from the reference triangle and |det J| (twice the area).

use crate::error::FemError;
use crate::mesh::Mesh;

pub(crate) struct CellGeometry {
    /// J⁻¹ row-major per cell: ξ = J⁻¹ (x − x0).
    pub jinv: Vec<[f64; 4]>,
    /// det J per cell (> 0: counter-clockwise).
    pub det: Vec<f64>,
}

impl CellGeometry {
    pub(crate) fn new(mesh: &Mesh) -> Result<Self, FemError> {
        let n = mesh.triangles.len();
        let mut jinv = Vec::with_capacity(n);
        let mut det = Vec::with_capacity(n);
        for t in 0..n {
            let j = mesh.jacobian(t);
            let d = j.determinant();
            if !(d > 0.0) {
                return Err(FemError::InvertedCell { cell: t, det: d });
            }
            let ji = j.try_inverse().expect("det > 0");
            jinv.push([ji[(0, 0)], ji[(0, 1)], ji[(1, 0)], ji[(1, 1)]]);
            det.push(d);
        }
        Ok(Self { jinv, det })
    }

    pub(crate) fn len(&self) -> usize {
        self.det.len()
    }
}
