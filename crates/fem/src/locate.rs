//! Which cell of a mesh holds a point.

use crate::mesh::Mesh;

/// Point location on the straight cells of a mesh by a uniform bucket grid (about four
/// cells a bucket): [`CellLocator::find`] gives the first cell, in bucket order, whose closed
/// triangle holds a point. For the curved cells of a P2 space, and the deformed frame, see
/// [`crate::Sampler`].
pub struct CellLocator<'a> {
    mesh: &'a Mesh,
    lo: [f64; 2],
    cell: f64,
    n: [usize; 2],
    buckets: Vec<Vec<usize>>,
}

impl<'a> CellLocator<'a> {
    pub fn new(mesh: &'a Mesh) -> Self {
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

    /// The cell holding `p`, or `None` outside the mesh.
    pub fn find(&self, p: [f64; 2]) -> Option<usize> {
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
}
