//! How the densified phase meets a particle, and the deformed outline of a particle.

use std::f64::consts::TAU;

use fem::{CellLocator, Circle, Mesh, Point};
use serde::Serialize;

use super::{CONTACT_HALF_ANGLE_DEG, PROFILE_SAMPLES, RING_CIRCLE, dist, on_circle};

/// The densified phase on the arc of a particle that faces its partner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Contact {
    /// Fraction of the arc that is densified.
    pub coverage: f64,
    /// Separate densified runs on the arc (two samples, 1°, or longer).
    pub strands: usize,
}

/// The deformed outline of a particle, from the deformed positions of its boundary vertices
/// measured from its deformed centre z_i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ParticleShape {
    /// Mean distance of the outline from the centre (the deformed radius).
    pub mean_radius: f64,
    /// Largest over smallest distance: 1 for a circle.
    pub elongation: f64,
    /// Distance at the boundary vertex facing the nearest other particle (in the reference
    /// configuration) over the mean: above 1 where the outline is drawn out toward it
    /// (pointed), 1 for a circle; 1 for a particle alone.
    pub towards_partner: f64,
}

/// [`ParticleShape`] of particle `i` (hole `i`), its deformed centre `z`, from the full
/// displacement `u` (node v is vertex v).
pub(super) fn shape(mesh: &Mesh, holes: &[Circle], i: usize, z: Point, u: &[f64]) -> ParticleShape {
    let vertices = mesh.boundary_vertices(fem::BoundaryTag::Hole(i));
    let c = holes[i].centre;
    let partner = (0..holes.len())
        .filter(|&j| j != i)
        .min_by(|&a, &b| dist(holes[a].centre, c).total_cmp(&dist(holes[b].centre, c)));
    let mut radii = Vec::with_capacity(vertices.len());
    let mut facing = (f64::NEG_INFINITY, 0.0);
    for &v in &vertices {
        let x = mesh.vertices[v];
        let y = [x[0] + u[2 * v], x[1] + u[2 * v + 1]];
        let r = dist(y, z);
        radii.push(r);
        if let Some(j) = partner {
            let (d, p) = ([x[0] - c[0], x[1] - c[1]], holes[j].centre);
            let toward = [p[0] - c[0], p[1] - c[1]];
            let cos = (d[0] * toward[0] + d[1] * toward[1])
                / (d[0].hypot(d[1]) * toward[0].hypot(toward[1]));
            if cos > facing.0 {
                facing = (cos, r);
            }
        }
    }
    let mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let (lo, hi) = radii.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| {
        (lo.min(r), hi.max(r))
    });
    ParticleShape {
        mean_radius: mean,
        elongation: hi / lo,
        towards_partner: if partner.is_some() {
            facing.1 / mean
        } else {
            1.0
        },
    }
}

/// [`Contact`] of the densified phase with `hole` on the arc facing `towards`.
pub(super) fn contact(
    locator: &CellLocator,
    hole: &Circle,
    towards: Point,
    det_f: &[f64],
    threshold: f64,
) -> Contact {
    let axis = (towards[1] - hole.centre[1]).atan2(towards[0] - hole.centre[0]);
    let samples_per_rad = PROFILE_SAMPLES as f64 / TAU;
    let half = (CONTACT_HALF_ANGLE_DEG.to_radians() * samples_per_rad).round() as i64;
    let centre = (axis * samples_per_rad).round() as i64;
    let n = PROFILE_SAMPLES as i64;
    let dense: Vec<bool> = (centre - half..=centre + half)
        .map(|k| {
            on_circle(locator, hole, RING_CIRCLE, k.rem_euclid(n) as usize)
                .is_some_and(|t| det_f[t] < threshold)
        })
        .collect();
    let mut strands = 0;
    let mut run = 0;
    for &d in dense.iter().chain([false].iter()) {
        if d {
            run += 1;
        } else {
            if run >= 2 {
                strands += 1;
            }
            run = 0;
        }
    }
    Contact {
        coverage: dense.iter().filter(|&&d| d).count() as f64 / dense.len() as f64,
        strands,
    }
}
