//! The domains of the paper as data: an outer disk or rectangle, circular holes (particles,
//! clusters, acini) and straight cuts (slits with two free faces, Fig. 7c,d).

use serde::{Deserialize, Serialize};

use crate::error::{FemError, positive};

pub type Point = [f64; 2];

/// The outer boundary of the matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Outer {
    Disk { centre: Point, radius: f64 },
    Rectangle { min: Point, max: Point },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    pub centre: Point,
    pub radius: f64,
}

/// A straight slit from `a` to `b`: the matrix is cut along it, both faces traction free.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cut {
    pub a: Point,
    pub b: Point,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    pub outer: Outer,
    #[serde(default)]
    pub holes: Vec<Circle>,
    #[serde(default)]
    pub cuts: Vec<Cut>,
}

/// The centroid of a triangle.
pub fn centroid(p: [Point; 3]) -> Point {
    [
        (p[0][0] + p[1][0] + p[2][0]) / 3.0,
        (p[0][1] + p[1][1] + p[2][1]) / 3.0,
    ]
}

pub(crate) fn dist(a: Point, b: Point) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Distance from p to the segment [a, b].
pub fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [a[0] + t * dx, a[1] + t * dy])
}

fn segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool {
    let orient = |p: Point, q: Point, r: Point| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    o1 * o2 <= 0.0 && o3 * o4 <= 0.0
}

/// The largest coordinate a geometry may use.
const MAX_COORDINATE: f64 = 1e6;
/// The smallest hole radius or cut length, relative to the domain's size.
const MIN_RELATIVE_FEATURE: f64 = 1e-6;

impl Outer {
    /// Signed clearance of p from the outer boundary: positive inside.
    pub fn clearance(&self, p: Point) -> f64 {
        match *self {
            Outer::Disk { centre, radius } => radius - dist(p, centre),
            Outer::Rectangle { min, max } => (p[0] - min[0])
                .min(max[0] - p[0])
                .min(p[1] - min[1])
                .min(max[1] - p[1]),
        }
    }

    pub fn area(&self) -> f64 {
        match *self {
            Outer::Disk { radius, .. } => std::f64::consts::PI * radius * radius,
            Outer::Rectangle { min, max } => (max[0] - min[0]) * (max[1] - min[1]),
        }
    }
}

impl Geometry {
    /// A disk of `radius` with holes.
    pub fn disk_with_holes(radius: f64, holes: Vec<Circle>) -> Self {
        Self {
            outer: Outer::Disk {
                centre: [0.0, 0.0],
                radius,
            },
            holes,
            cuts: Vec::new(),
        }
    }

    /// The rectangle [min, max] with no holes or cuts.
    pub fn rectangle(min: Point, max: Point) -> Self {
        Self {
            outer: Outer::Rectangle { min, max },
            holes: Vec::new(),
            cuts: Vec::new(),
        }
    }

    /// A disk of `radius` with two holes on the x axis, centred at (∓`half_distance`, 0), of
    /// radii `radii[0]` (left) and `radii[1]` (right): the geometry of every particle pair.
    pub fn disk_with_pair(radius: f64, half_distance: f64, radii: [f64; 2]) -> Self {
        Self::disk_with_holes(
            radius,
            vec![
                Circle {
                    centre: [-half_distance, 0.0],
                    radius: radii[0],
                },
                Circle {
                    centre: [half_distance, 0.0],
                    radius: radii[1],
                },
            ],
        )
    }

    /// Checks sizes, that holes lie strictly inside the outer boundary and apart from each
    /// other, and that cuts lie inside the matrix, away from holes and from each other.
    pub fn validate(&self) -> Result<(), FemError> {
        let bad = |m: String| Err(FemError::Geometry(m));
        match self.outer {
            Outer::Disk { centre, radius } => {
                positive("outer.radius", radius)?;
                if !centre.iter().all(|c| c.is_finite()) {
                    return bad("outer.centre must be finite".into());
                }
            }
            Outer::Rectangle { min, max } => {
                positive("outer width (max[0] - min[0])", max[0] - min[0])?;
                positive("outer height (max[1] - min[1])", max[1] - min[1])?;
            }
        }
        // Coordinates the mesher's exact predicates handle, and features it can resolve.
        let size = match self.outer {
            Outer::Disk { radius, .. } => 2.0 * radius,
            Outer::Rectangle { min, max } => (max[0] - min[0]).max(max[1] - min[1]),
        };
        let mut points: Vec<(String, Point)> = vec![];
        match self.outer {
            Outer::Disk { centre, .. } => points.push(("outer.centre".into(), centre)),
            Outer::Rectangle { min, max } => {
                points.push(("outer.min".into(), min));
                points.push(("outer.max".into(), max));
            }
        }
        for (i, h) in self.holes.iter().enumerate() {
            points.push((format!("holes[{i}].centre"), h.centre));
        }
        for (k, c) in self.cuts.iter().enumerate() {
            points.push((format!("cuts[{k}].a"), c.a));
            points.push((format!("cuts[{k}].b"), c.b));
        }
        for (name, p) in &points {
            if !p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE) {
                return bad(format!(
                    "{name} = [{}, {}] is out of range: allowed coordinates from -1e6 to 1e6",
                    energy::number(p[0]),
                    energy::number(p[1])
                ));
            }
        }
        if !(size <= 2.0 * MAX_COORDINATE) {
            return bad(format!(
                "the outer boundary is {} across: allowed up to 2e6",
                energy::number(size)
            ));
        }
        for (i, h) in self.holes.iter().enumerate() {
            positive(&format!("holes[{i}].radius"), h.radius)?;
            if h.radius < MIN_RELATIVE_FEATURE * size {
                return bad(format!(
                    "holes[{i}].radius = {} is out of range: allowed at least 1e-6 of the domain's size {}",
                    energy::number(h.radius),
                    energy::number(size)
                ));
            }
            let c = self.outer.clearance(h.centre) - h.radius;
            if !(c > 0.0) {
                return bad(format!(
                    "hole {i} (centre {:?}, radius {}) is not strictly inside the outer boundary",
                    h.centre, h.radius
                ));
            }
            for (j, o) in self.holes.iter().enumerate().take(i) {
                if dist(h.centre, o.centre) <= h.radius + o.radius {
                    return bad(format!("holes {j} and {i} overlap or touch"));
                }
            }
        }
        for (k, c) in self.cuts.iter().enumerate() {
            positive(&format!("cuts[{k}] length"), dist(c.a, c.b))?;
            if dist(c.a, c.b) < MIN_RELATIVE_FEATURE * size {
                return bad(format!(
                    "cuts[{k}] length = {} is out of range: allowed at least 1e-6 of the domain's size {}",
                    energy::number(dist(c.a, c.b)),
                    energy::number(size)
                ));
            }
            for (name, p) in [("a", c.a), ("b", c.b)] {
                if !(self.outer.clearance(p) > 0.0) {
                    return bad(format!(
                        "cut {k}: end {name} {p:?} is not inside the outer boundary"
                    ));
                }
            }
            for (i, h) in self.holes.iter().enumerate() {
                if segment_distance(h.centre, c.a, c.b) <= h.radius {
                    return bad(format!("cut {k} crosses or touches hole {i}"));
                }
            }
            for (j, o) in self.cuts.iter().enumerate().take(k) {
                if segments_cross(c.a, c.b, o.a, o.b) {
                    return bad(format!("cuts {j} and {k} cross"));
                }
            }
        }
        Ok(())
    }

    /// Whether p lies in the open matrix domain (inside the outer boundary, outside every hole).
    pub fn contains(&self, p: Point) -> bool {
        self.outer.clearance(p) > 0.0 && self.holes.iter().all(|h| dist(p, h.centre) > h.radius)
    }

    /// Area of the matrix domain.
    pub fn area(&self) -> f64 {
        self.outer.area()
            - self
                .holes
                .iter()
                .map(|h| std::f64::consts::PI * h.radius * h.radius)
                .sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> Geometry {
        Geometry::disk_with_pair(15.0, 4.0, [2.0, 2.0])
    }

    #[test]
    fn valid_geometries_pass_and_invalid_ones_say_why() {
        pair().validate().unwrap();
        let mut g = pair();
        g.holes[1].centre = [-1.0, 0.0];
        assert!(
            g.validate()
                .unwrap_err()
                .to_string()
                .contains("holes 0 and 1 overlap")
        );
        let mut g = pair();
        g.holes[0].centre = [-14.0, 0.0];
        assert!(
            g.validate()
                .unwrap_err()
                .to_string()
                .contains("not strictly inside")
        );
        let mut g = pair();
        g.holes[0].radius = -1.0;
        assert!(
            g.validate()
                .unwrap_err()
                .to_string()
                .contains("holes[0].radius")
        );
        let mut g = pair();
        g.cuts.push(Cut {
            a: [-4.0, -5.0],
            b: [-4.0, 5.0],
        });
        assert!(
            g.validate()
                .unwrap_err()
                .to_string()
                .contains("cut 0 crosses or touches hole 0")
        );
        let mut g = pair();
        g.cuts.push(Cut {
            a: [0.0, -1.0],
            b: [0.0, 1.0],
        });
        g.validate().unwrap();
        g.cuts.push(Cut {
            a: [-1.0, 0.0],
            b: [1.0, 0.0],
        });
        assert!(g.validate().unwrap_err().to_string().contains("cross"));
        let g = Geometry::rectangle([0.0, 0.0], [0.0, 1.0]);
        assert!(g.validate().unwrap_err().to_string().contains("width"));
    }
}
