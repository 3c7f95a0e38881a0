//! Numbers that characterise a solution (MODEL.md §7).
//!
//! Everything is measured on the reference mesh from J = det F per cell; a cell is densified
//! where J < the material's [`densified_threshold`]. The measures of structure are built to
//! survive meshes, noise and the diffuse bands of a regularised (ε > 0) run:
//!
//! * **Tethers** ([`tether_table`]) between every pair of particles are measured as lengths,
//!   not in cells: J is recovered to a continuous field J_h, the densified set is
//!   {J_h < threshold}, and of the densified connections between two particles the widest
//!   (the one whose narrowest section is widest) gives the tether's `width` there, measured
//!   across the section, where it is (`narrowest_at`), and its `length` between the particles.
//!   A tether is `present` when that width is at least [`TETHER_MIN_WIDTH_FRACTION`] of the
//!   smaller radius; within [`TETHER_REACH_FRACTION`] R of a particle (the paper's tethers
//!   split there into thin strands) the width does not count. A line of single cells, or a
//!   band with a neck one cell thin, joins nothing. The rule is in the `tethers` module.
//! * **Radial bands** ([`radial_bands`]) are counted on the angular profile of J on the circle
//!   r = [`BAND_CIRCLE`] R: runs below the densified threshold, joined with dips of the
//!   profile smoothed over [`PROFILE_WINDOW_DEG`] below a level between its background and its
//!   deepest point, each with hysteresis (the rule is on [`radial_bands`]). Diffuse bands that
//!   never reach the threshold count, bands one cell wide still count (the average alone
//!   washes them out), one band split by noise counts once. Each band is then followed
//!   inward and outward ([`radial_band_table`]): where it starts, its length, and the
//!   particle it joins, if any.

use std::f64::consts::TAU;

use energy::{WellSearch, find_wells, standard_uniaxial_analysis};
use fem::io::CellFields;
use fem::{CellLocator, Circle, EnergyFunctional, EnergyParts, Mesh, Point};
use serde::Serialize;

use crate::record::{Quantities, StepMeasures};

#[cfg(test)]
mod band_path_tests;
mod band_paths;
mod bands;
mod contact;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tether_tests;
mod tethers;

use band_paths::counted_and_followed;
pub use band_paths::{BAND_STEP_FRACTION, RadialBand, SHORT_BAND_CIRCLE, radial_band_table};
pub use bands::radial_bands;
pub use contact::{Contact, ParticleShape};
use contact::{contact, shape};
pub use tethers::{
    PairTether, first_pair_width, present_pairs, tether_table, tether_width, tethers,
};

/// A tether is at least this fraction of the smaller particle radius wide.
pub const TETHER_MIN_WIDTH_FRACTION: f64 = 0.05;
/// Cells within this fraction of R of a particle's boundary meet it, and their width does not
/// count toward a tether's narrowest section: the paper's tethers split into thin strands close
/// to the particle (capped at a quarter of the gap to the nearest other particle).
pub const TETHER_REACH_FRACTION: f64 = 0.25;
/// Radial bands are counted on the circle r = `BAND_CIRCLE` · R around each particle.
pub const BAND_CIRCLE: f64 = 1.5;
/// Ring coverage is measured on the circle r = `RING_CIRCLE` · R around each particle.
pub const RING_CIRCLE: f64 = 1.1;
/// Half-angle of the arc of a particle facing its partner on which [`Contact`] is measured.
pub const CONTACT_HALF_ANGLE_DEG: f64 = 45.0;

/// Samples on each circle.
pub const PROFILE_SAMPLES: usize = 720;
/// Width of the circular moving average of the band profile (degrees).
pub const PROFILE_WINDOW_DEG: f64 = 2.0;
/// The profile's background level is this quantile of its smoothed values.
pub const BACKGROUND_QUANTILE: f64 = 0.8;
/// Dips shallower than this (in J) below the background are not bands unless they reach the
/// densified threshold: a uniform field with round-off or mesh noise has none.
pub const BAND_MIN_DEPTH: f64 = 0.05;
/// A band ends where the profile rises above its entry level by this fraction of the distance
/// from that level to the background.
pub const BAND_HYSTERESIS: f64 = 0.4;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub energy: EnergyParts,
    pub min_j: f64,
    pub max_density_ratio: f64,
    /// Cells count as densified where J < `densified_below_j`, the middle of the uniaxial
    /// spinodal interval of the material (between its two stable branches).
    pub densified_below_j: f64,
    pub densified_area_fraction: f64,
    /// Every pair of particles (i, j), i < j: whether a tether joins them, its narrowest
    /// width and where, and its length ([`tether_table`]).
    pub tether_table: Vec<PairTether>,
    /// The pairs of `tether_table` joined by a tether.
    pub tethers: Vec<[usize; 2]>,
    /// Whether particles 0 and 1 are joined (the pair [0, 1] is in `tethers`).
    pub tether: bool,
    /// The narrowest width of the tether joining particles 0 and 1 (reference
    /// configuration); `None` when they are not joined by one.
    pub tether_width: Option<f64>,
    pub centres: Vec<[f64; 2]>,
    pub centre_displacements: Vec<[f64; 2]>,
    /// Deformed distance between centres 0 and 1 minus the reference one (negative: closer).
    pub centre_distance_change: Option<f64>,
    /// Bands on the angular profile of J on the circle r = 1.5 R around each particle
    /// (reference configuration): runs below the densified threshold joined with dips of the
    /// 2°-smoothed profile below max(threshold, b − (b − min) / 2), b its 80th percentile,
    /// each with hysteresis; the rule is on [`radial_bands`]. A fully densified ring counts
    /// as 1.
    pub radial_bands: Vec<usize>,
    /// Each of those bands followed inward and outward from the circle: its particle, angle,
    /// where it starts, its length (reference configuration) and the particle it joins, if
    /// any ([`radial_band_table`]). Empty for a ring.
    pub radial_band_table: Vec<RadialBand>,
    /// Fraction of a circle of radius 1.1 R around each particle that is densified: near 1 for
    /// the ring around an expanding particle, small for the bands of a contracting one.
    pub ring_coverage: Vec<f64>,
    /// How the densified phase meets particles 0 and 1 on the arcs facing each other
    /// ([`CONTACT_HALF_ANGLE_DEG`] either side of the line of centres, on the circle
    /// r = [`RING_CIRCLE`] R): a tether split into thin bands near the particle (Fig. 3a,b)
    /// meets it in several strands, a full-contact tether (Fig. 3d,e) in one wide one. Empty
    /// with fewer than two particles.
    pub tether_contact: Vec<Contact>,
    /// The deformed outline of each particle ([`ParticleShape`]): soft clusters joined by a
    /// tether turn egg-shaped, pointed toward each other (Fig. 1e).
    pub shapes: Vec<ParticleShape>,
    pub cells: usize,
    pub dofs: usize,
    /// Wells (λ1, λ2) the phase field refers to.
    pub wells: Vec<(f64, f64)>,
}

/// The middle of the uniaxial unstable interval, or 0.5 when the density has none.
pub fn densified_threshold(preset_density: &energy::FibreDensity) -> f64 {
    let u = standard_uniaxial_analysis(preset_density);
    u.unstable.first().map_or(0.5, |[a, b]| 0.5 * (a + b))
}

fn dist(a: Point, b: Point) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The point at angle 2π k / [`PROFILE_SAMPLES`] on the circle r = `factor` R around
/// `hole`, and the cell of `locator` holding it (`None` outside the mesh).
fn on_circle(locator: &CellLocator, hole: &Circle, factor: f64, k: usize) -> Option<usize> {
    let t = TAU * k as f64 / PROFILE_SAMPLES as f64;
    let r = factor * hole.radius;
    locator.find([hole.centre[0] + r * t.cos(), hole.centre[1] + r * t.sin()])
}

/// The wells (λ1, λ2) of `density` that phase fields refer to.
pub fn wells_of(density: &energy::FibreDensity) -> Vec<(f64, f64)> {
    find_wells(density, &WellSearch::default())
        .iter()
        .map(|w| (w.lambda1, w.lambda2))
        .collect()
}

/// Cell fields of the state `x` of `f`, phases against `wells`.
pub fn state_fields(
    f: &EnergyFunctional<energy::FibreDensity>,
    x: &[f64],
    wells: &[(f64, f64)],
) -> CellFields {
    CellFields::from_gradients(&f.cell_deformation_gradients(x), wells)
}

/// The analysis of the state `x` of `f` on `mesh`, its particles the circles `holes` (in
/// reference coordinates), with its cell fields (phases against `wells`) computed.
pub fn analyse_state(
    holes: &[Circle],
    mesh: &Mesh,
    f: &EnergyFunctional<energy::FibreDensity>,
    x: &[f64],
    fields: &CellFields,
    wells: Vec<(f64, f64)>,
) -> Analysis {
    let density = f.density();
    let threshold = densified_threshold(density);
    let det_f = &fields.det_f;
    let n = mesh.triangles.len();
    let area: f64 = (0..n).map(|t| mesh.area(t)).sum();
    // + 0.0: an empty sum is −0.0, which would print as a negative fraction.
    let dense_area: f64 = (0..n)
        .filter(|&t| det_f[t] < threshold)
        .map(|t| mesh.area(t))
        .sum::<f64>()
        + 0.0;
    let tether_table = tether_table(mesh, holes, det_f, threshold);
    let tethers = present_pairs(&tether_table);
    let tether = tethers.contains(&[0, 1]);
    let locator = CellLocator::new(mesh);
    let (radial_bands, radial_band_table) = counted_and_followed(&locator, holes, det_f, threshold);
    let ring_coverage = holes
        .iter()
        .map(|h| {
            let densified = (0..PROFILE_SAMPLES)
                .filter(|&k| {
                    on_circle(&locator, h, RING_CIRCLE, k).is_some_and(|t| det_f[t] < threshold)
                })
                .count();
            densified as f64 / PROFILE_SAMPLES as f64
        })
        .collect();
    let tether_contact = if holes.len() >= 2 {
        vec![
            contact(&locator, &holes[0], holes[1].centre, det_f, threshold),
            contact(&locator, &holes[1], holes[0].centre, det_f, threshold),
        ]
    } else {
        Vec::new()
    };
    let centres = f.centres(x);
    let u = f.dofs().expand(x);
    let shapes = (0..holes.len())
        .map(|i| shape(mesh, holes, i, centres[i], &u))
        .collect();
    let reference: Vec<[f64; 2]> = holes.iter().map(|h| h.centre).collect();
    let centre_displacements: Vec<[f64; 2]> = centres
        .iter()
        .zip(&reference)
        .map(|(z, r)| [z[0] - r[0], z[1] - r[1]])
        .collect();
    let centre_distance_change =
        (holes.len() >= 2).then(|| dist(centres[0], centres[1]) - dist(reference[0], reference[1]));
    Analysis {
        energy: f.energy_parts(x),
        min_j: det_f.iter().copied().fold(f64::INFINITY, f64::min),
        max_density_ratio: fields.density_ratio.iter().copied().fold(0.0, f64::max),
        densified_below_j: threshold,
        densified_area_fraction: dense_area / area,
        tether_width: first_pair_width(&tether_table),
        tether_table,
        tethers,
        tether,
        centres,
        centre_displacements,
        centre_distance_change,
        radial_bands,
        radial_band_table,
        ring_coverage,
        tether_contact,
        shapes,
        cells: n,
        dofs: f.dim(),
        wells,
    }
}

impl From<&Analysis> for StepMeasures {
    fn from(a: &Analysis) -> Self {
        Self {
            centres: a.centres.clone(),
            min_j: a.min_j,
            densified_area_fraction: a.densified_area_fraction,
            tether: a.tether,
            tether_width: a.tether_width,
            radial_bands: a.radial_bands.clone(),
            radial_band_table: a.radial_band_table.clone(),
            ring_coverage: a.ring_coverage.clone(),
            tethers: a.tether_table.clone(),
        }
    }
}

impl Quantities {
    pub(crate) fn of(a: &Analysis, area: f64) -> Self {
        let d = a
            .centre_displacements
            .first()
            .copied()
            .unwrap_or([0.0, 0.0]);
        Self {
            energy: a.energy.total,
            densified_area: a.densified_area_fraction * area,
            tether_width: a.tether_width.unwrap_or(0.0),
            centre_displacement: d[0].hypot(d[1]),
            max_density_ratio: a.max_density_ratio,
            radial_bands: a.radial_bands.first().copied().unwrap_or(0) as f64,
        }
    }
}
