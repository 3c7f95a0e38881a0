//! Checks of a geometry against its mesh sizes that run before meshing, in milliseconds: the
//! clearances the mesher needs, and how many cells the mesh will have.

use crate::error::FemError;
use crate::geometry::{Geometry, Outer, Point};
use crate::sizing::{MeshSizing, bounding_box};

/// What meshing a geometry at its sizes will produce, estimated before meshing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshEstimate {
    /// Triangles, from the size field integrated over the domain (within about ±30 % of the
    /// mesher's count on the presets; measured in the tests).
    pub cells: usize,
}

/// A gap within this relative round-off of its limit passes: a geometry placed exactly at the
/// limit is not refused for the last bit of a distance.
const LIMIT_SLACK: f64 = 1e-9;

/// Triangle area per h² of the Delaunay refinement with a 25° angle bound at a uniform size h,
/// measured (docs/perf/from-source.md).
const CELL_AREA_PER_H2: f64 = 0.28;

/// Triangle area per h² inside a region seeded with a lattice at its size: the equilateral
/// lattice's √3/4: the global value overestimates seeded regions (docs/perf/from-source.md).
const SEEDED_CELL_AREA_PER_H2: f64 = 0.433;

/// Checks that every hole and every cut end keeps at least one local mesh size from the outer
/// boundary, and every hole half of one from every other hole and cut (the mesher failed below
/// about 0.8 h, 0.15–0.3 h and 0.1 h, measured on disks, rectangles, unequal radii and radial
/// cuts), then estimates the cell count. The geometry and sizes must have passed their own validation.
pub fn preflight(geometry: &Geometry, sizing: &MeshSizing) -> Result<MeshEstimate, FemError> {
    check_clearances(geometry, sizing)?;
    Ok(MeshEstimate {
        cells: estimate_cells(geometry, sizing).round() as usize,
    })
}

/// How far a feature must move, rounded up to 0.001 so that moving by the printed amount is
/// enough.
fn shortfall(missing: f64) -> f64 {
    (missing * 1000.0).ceil() / 1000.0
}

fn check_clearances(g: &Geometry, s: &MeshSizing) -> Result<(), FemError> {
    for (i, hole) in g.holes.iter().enumerate() {
        // The point of the hole's circle nearest the outer boundary.
        let nearest = (0..256)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 256.0;
                let p = [
                    hole.centre[0] + hole.radius * t.cos(),
                    hole.centre[1] + hole.radius * t.sin(),
                ];
                (g.outer.clearance(p), p)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, p)| p)
            .unwrap_or(hole.centre);
        let gap = g.outer.clearance(hole.centre) - hole.radius;
        let h = s.size_at(g, nearest);
        if gap < h * (1.0 - LIMIT_SLACK) {
            let boundary = match g.outer {
                Outer::Disk { .. } => "outer circle",
                Outer::Rectangle { .. } => "outer rectangle",
            };
            return Err(FemError::Geometry(format!(
                "hole {i} (centre [{}, {}], radius {}) is {gap:.4} from the {boundary}, less than the mesh size {} there: move it inward by at least {:.3} or ask for a finer size near it",
                energy::number(hole.centre[0]),
                energy::number(hole.centre[1]),
                energy::number(hole.radius),
                energy::number(h),
                shortfall(h - gap),
            )));
        }
        for (j, other) in g.holes.iter().enumerate().take(i) {
            let d = crate::geometry::dist(hole.centre, other.centre);
            let gap = d - hole.radius - other.radius;
            // The point midway across the gap.
            let t = (other.radius + 0.5 * gap) / d;
            let mid = [
                other.centre[0] + t * (hole.centre[0] - other.centre[0]),
                other.centre[1] + t * (hole.centre[1] - other.centre[1]),
            ];
            let h = s.size_at(g, mid);
            if gap < 0.5 * h * (1.0 - LIMIT_SLACK) {
                return Err(FemError::Geometry(format!(
                    "holes {j} and {i} are {gap:.4} apart, less than half the mesh size {} there: move them apart by at least {:.3} or ask for a finer size between them",
                    energy::number(h),
                    shortfall(0.5 * h - gap),
                )));
            }
        }
    }
    for (k, cut) in g.cuts.iter().enumerate() {
        for (name, p) in [("a", cut.a), ("b", cut.b)] {
            let gap = g.outer.clearance(p);
            let h = s.size_at(g, p);
            if gap < h * (1.0 - LIMIT_SLACK) {
                return Err(FemError::Geometry(format!(
                    "cut {k}: end {name} [{}, {}] is {gap:.4} from the outer boundary, less than the mesh size {} there: shorten the cut or ask for a finer size near it",
                    energy::number(p[0]),
                    energy::number(p[1]),
                    energy::number(h)
                )));
            }
        }
        for (i, hole) in g.holes.iter().enumerate() {
            let gap = crate::geometry::segment_distance(hole.centre, cut.a, cut.b) - hole.radius;
            let h = s.size_at(g, cut.a).min(s.size_at(g, cut.b));
            if gap < 0.5 * h * (1.0 - LIMIT_SLACK) {
                return Err(FemError::Geometry(format!(
                    "cut {k} comes within {gap:.4} of hole {i}, less than half the mesh size {} there: move it away or ask for a finer size near it",
                    energy::number(h)
                )));
            }
        }
    }
    Ok(())
}

/// ∫ dA / (c h(x)²) over the domain, on a lattice fine enough to see the thinnest local region
/// (at most 4·10⁶ samples).
fn estimate_cells(g: &Geometry, s: &MeshSizing) -> f64 {
    let (lo, hi) = bounding_box(g);
    let (w, ht) = (hi[0] - lo[0], hi[1] - lo[1]);
    let finest_feature = s
        .local
        .iter()
        .map(|l| l.thickness().min(l.h()))
        .fold(s.h, f64::min);
    let spacing = (0.5 * finest_feature).max((w * ht / 4e6).sqrt());
    let (nx, ny) = (
        (w / spacing).ceil() as usize,
        (ht / spacing).ceil() as usize,
    );
    let (dx, dy) = (w / nx as f64, ht / ny as f64);
    let mut cells = 0.0;
    for r in 0..ny {
        for c in 0..nx {
            let p: Point = [lo[0] + (c as f64 + 0.5) * dx, lo[1] + (r as f64 + 0.5) * dy];
            if g.contains(p) {
                let h = s.size_at(g, p);
                let c = if h < s.h {
                    SEEDED_CELL_AREA_PER_H2
                } else {
                    CELL_AREA_PER_H2
                };
                cells += dx * dy / (c * h * h);
            }
        }
    }
    cells
}
