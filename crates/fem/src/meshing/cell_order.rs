//! Cells in a Hilbert-curve order and vertices numbered as the cells first use them, so
//! neighbours are near in memory.

use crate::geometry::{Point, centroid};

/// Distance along the Hilbert curve of order 16 of a point of the unit square: points close
/// on the curve are close in the plane.
pub(super) fn hilbert_index(x: f64, y: f64) -> u64 {
    const SIDE: u64 = 1 << 16;
    let cell = |v: f64| ((v * SIDE as f64) as u64).min(SIDE - 1);
    let (mut x, mut y) = (cell(x), cell(y));
    let mut d = 0;
    let mut s = SIDE / 2;
    while s > 0 {
        let rx = u64::from(x & s > 0);
        let ry = u64::from(y & s > 0);
        d += s * s * ((3 * rx) ^ ry);
        // Rotate the quadrant so the curve inside it runs the standard way.
        if ry == 0 {
            if rx == 1 {
                x = SIDE - 1 - x;
                y = SIDE - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// The triangles sorted along a Hilbert curve through their centroids and the vertices
/// numbered in the order the sorted triangles first use them. Spade lists faces in the order
/// its refinement made them, so the cells around a vertex were spread over the whole list (at
/// 1.8·10⁵ cells half the vertices had cells more than 3·10⁴ apart): every element loop then
/// reads and writes memory at random. In this order neighbours are near in memory.
pub(super) fn locality_order(
    vertices: Vec<Point>,
    triangles: Vec<[usize; 3]>,
) -> (Vec<Point>, Vec<[usize; 3]>) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &vertices {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
    let mut keyed: Vec<(u64, usize)> = triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let c = centroid(tri.map(|v| vertices[v]));
            (
                hilbert_index((c[0] - lo[0]) / side, (c[1] - lo[1]) / side),
                t,
            )
        })
        .collect();
    keyed.sort_unstable();
    let mut new_index = vec![usize::MAX; vertices.len()];
    let mut ordered_vertices = Vec::with_capacity(vertices.len());
    let ordered_triangles = keyed
        .iter()
        .map(|&(_, t)| {
            triangles[t].map(|v| {
                if new_index[v] == usize::MAX {
                    new_index[v] = ordered_vertices.len();
                    ordered_vertices.push(vertices[v]);
                }
                new_index[v]
            })
        })
        .collect();
    // A vertex no triangle uses keeps a place at the end, in its old order.
    for (v, &p) in vertices.iter().enumerate() {
        if new_index[v] == usize::MAX {
            new_index[v] = ordered_vertices.len();
            ordered_vertices.push(p);
        }
    }
    (ordered_vertices, ordered_triangles)
}
