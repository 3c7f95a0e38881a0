//! The mesh size asked of a geometry: a global size and local regions that ask for a finer
//! one ([`MeshSizing`], [`LocalSize`]), the size at a point, and the boxes of the regions.
//! Meshing and its preflight both read it.

use serde::{Deserialize, Serialize};

use crate::error::{FemError, positive};
use crate::geometry::{Geometry, Outer, Point, dist, segment_distance};

/// A region that asks for a finer mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LocalSize {
    /// Within `distance` of any hole boundary.
    NearHoles { h: f64, distance: f64 },
    /// A band of half-width `half_width` along the segment joining the centres of holes a and b.
    BetweenHoles {
        a: usize,
        b: usize,
        h: f64,
        half_width: f64,
    },
    /// Within `distance` of a cut tip.
    NearCutTips { h: f64, distance: f64 },
    /// An axis-aligned box.
    Box { min: Point, max: Point, h: f64 },
}

impl LocalSize {
    /// The edge length the region asks for.
    pub fn h(&self) -> f64 {
        match *self {
            LocalSize::NearHoles { h, .. }
            | LocalSize::NearCutTips { h, .. }
            | LocalSize::BetweenHoles { h, .. }
            | LocalSize::Box { h, .. } => h,
        }
    }

    /// The narrowest extent of the region (its distance, half-width or box side).
    pub fn thickness(&self) -> f64 {
        match *self {
            LocalSize::NearHoles { distance, .. } | LocalSize::NearCutTips { distance, .. } => {
                distance
            }
            LocalSize::BetweenHoles { half_width, .. } => half_width,
            LocalSize::Box { min, max, .. } => (max[0] - min[0]).min(max[1] - min[1]),
        }
    }

    fn h_mut(&mut self) -> &mut f64 {
        match self {
            LocalSize::NearHoles { h, .. }
            | LocalSize::NearCutTips { h, .. }
            | LocalSize::BetweenHoles { h, .. }
            | LocalSize::Box { h, .. } => h,
        }
    }
}

/// Target edge length `h` everywhere, finer where a [`LocalSize`] asks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSizing {
    pub h: f64,
    #[serde(default)]
    pub local: Vec<LocalSize>,
}

impl MeshSizing {
    pub fn uniform(h: f64) -> Self {
        Self {
            h,
            local: Vec::new(),
        }
    }

    /// Multiplies the global and every local size by `factor` (< 1 is finer).
    pub fn scale(&mut self, factor: f64) {
        self.h *= factor;
        for l in self.local.iter_mut() {
            *l.h_mut() *= factor;
        }
    }

    /// Checks every size is finite and positive and every region names what exists in `g`.
    pub fn validate(&self, g: &Geometry) -> Result<(), FemError> {
        positive("mesh h", self.h)?;
        for (k, l) in self.local.iter().enumerate() {
            match *l {
                LocalSize::NearHoles { h, distance } | LocalSize::NearCutTips { h, distance } => {
                    positive(&format!("local[{k}].h"), h)?;
                    positive(&format!("local[{k}].distance"), distance)?;
                }
                LocalSize::BetweenHoles {
                    a,
                    b,
                    h,
                    half_width,
                } => {
                    positive(&format!("local[{k}].h"), h)?;
                    positive(&format!("local[{k}].half_width"), half_width)?;
                    if a >= g.holes.len() || b >= g.holes.len() || a == b {
                        return Err(FemError::Geometry(format!(
                            "local[{k}]: holes {a} and {b} must be two distinct holes of the {} given",
                            g.holes.len()
                        )));
                    }
                }
                LocalSize::Box { min, max, h } => {
                    positive(&format!("local[{k}].h"), h)?;
                    positive(&format!("local[{k}] box width"), max[0] - min[0])?;
                    positive(&format!("local[{k}] box height"), max[1] - min[1])?;
                }
            }
        }
        Ok(())
    }

    /// The target size at p.
    pub fn size_at(&self, g: &Geometry, p: Point) -> f64 {
        let mut h = self.h;
        for l in &self.local {
            if let Some(hl) = local_size(l, g, p) {
                h = h.min(hl);
            }
        }
        h
    }
}

pub(crate) fn local_size(l: &LocalSize, g: &Geometry, p: Point) -> Option<f64> {
    match *l {
        LocalSize::NearHoles { h, distance } => g
            .holes
            .iter()
            .any(|c| (dist(p, c.centre) - c.radius).abs() <= distance)
            .then_some(h),
        LocalSize::BetweenHoles {
            a,
            b,
            h,
            half_width,
        } => (segment_distance(p, g.holes[a].centre, g.holes[b].centre) <= half_width).then_some(h),
        LocalSize::NearCutTips { h, distance } => g
            .cuts
            .iter()
            .any(|c| dist(p, c.a) <= distance || dist(p, c.b) <= distance)
            .then_some(h),
        LocalSize::Box { min, max, h } => {
            (p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1]).then_some(h)
        }
    }
}

/// Bounding box of the outer boundary.
pub(crate) fn bounding_box(g: &Geometry) -> (Point, Point) {
    match g.outer {
        Outer::Disk { centre, radius } => (
            [centre[0] - radius, centre[1] - radius],
            [centre[0] + radius, centre[1] + radius],
        ),
        Outer::Rectangle { min, max } => (min, max),
    }
}

pub(crate) fn region_box(l: &LocalSize, g: &Geometry) -> (Point, Point) {
    let (lo, hi) = bounding_box(g);
    match *l {
        LocalSize::Box { min, max, .. } => (min, max),
        LocalSize::BetweenHoles {
            a, b, half_width, ..
        } => {
            let (p, q) = (g.holes[a].centre, g.holes[b].centre);
            (
                [p[0].min(q[0]) - half_width, p[1].min(q[1]) - half_width],
                [p[0].max(q[0]) + half_width, p[1].max(q[1]) + half_width],
            )
        }
        _ => (lo, hi),
    }
}

/// Boxes covering every point where the region asks for its size, clipped to the domain's
/// bounding box (empty when the region lies outside it).
pub(crate) fn region_parts(l: &LocalSize, g: &Geometry) -> Vec<(Point, Point)> {
    let (lo, hi) = bounding_box(g);
    let around = |c: Point, r: f64| ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]);
    let boxes: Vec<(Point, Point)> = match *l {
        LocalSize::NearHoles { distance, .. } => g
            .holes
            .iter()
            .map(|h| around(h.centre, h.radius + distance))
            .collect(),
        LocalSize::NearCutTips { distance, .. } => g
            .cuts
            .iter()
            .flat_map(|c| [around(c.a, distance), around(c.b, distance)])
            .collect(),
        _ => vec![region_box(l, g)],
    };
    boxes
        .into_iter()
        .map(|(a, b)| {
            (
                [a[0].max(lo[0]), a[1].max(lo[1])],
                [b[0].min(hi[0]), b[1].min(hi[1])],
            )
        })
        .filter(|(a, b)| a[0] <= b[0] && a[1] <= b[1])
        .collect()
}
