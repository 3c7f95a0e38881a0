//! Radial bands followed from the circle where they are counted, inward to the particle and
//! outward to where they fade: where each starts, how long it is, and whether it ends at
//! another particle.
//!
//! The bands are those of [`super::radial_bands`] on the circle r = [`BAND_CIRCLE`] R, and
//! those found the same way on the circle r = [`SHORT_BAND_CIRCLE`] R whose path ends before
//! it reaches the first (short bands: at converged resolution the diffuse bands of a
//! regularised run may end at about 1.37 R, unseen at 1.5 R). From the middle of a band's run of
//! samples on its circle, the path steps by
//! [`BAND_STEP_FRACTION`] R in radius, outward and inward. At each radius it looks at the
//! points within two steps' length either side of the path's last angle (a band may lean up to
//! 63° off the radial direction) whose cell J is below the band's level (the densified
//! threshold, or the dip level for a diffuse band; [`super::radial_bands`]), and moves to the
//! middle of the run of them nearest its course; the path goes on while there is one. Where it stops, the end is bisected in radius. The
//! path stops at the particle's own boundary, at the mesh's edge, and where it enters the zone
//! of another particle (within its tether reach), which it then `joins`: a tether seen from one
//! end. The length is the path's, so it is a length in the reference configuration and does
//! not count cells; its error is of the order of the cells where the band ends.

use std::f64::consts::TAU;

use fem::{CellLocator, Circle, Point};
use serde::{Deserialize, Serialize};

use super::bands::{ProfileBands, band_runs, profile_around};
use super::tethers::reaches;
use super::{BAND_CIRCLE, PROFILE_SAMPLES, dist};

/// Bands too short to reach the counting circle ([`BAND_CIRCLE`]) are found on the circle
/// r = `SHORT_BAND_CIRCLE` R.
pub const SHORT_BAND_CIRCLE: f64 = 1.2;
/// A band's path advances by this fraction of the particle's radius per step.
pub const BAND_STEP_FRACTION: f64 = 0.01;
/// Bisection steps for the radius where a band ends.
const END_BISECTIONS: usize = 20;
/// Candidate angles either side of the path at each step.
const SIDE_SAMPLES: i32 = 8;
/// The candidates reach this many steps' lengths either side: a band may lean up to 63° off
/// the radial direction.
const STEER: f64 = 2.0;
/// A path stops after this many steps (r up to about 40 R).
const MAX_STEPS: usize = 4000;

/// One radial band about a particle, followed from the counting circle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadialBand {
    /// The particle it grows from.
    pub particle: usize,
    /// The angle of the middle of its run on the circle where it was found, r = 1.5 R (or
    /// 1.2 R for a band too short to reach 1.5 R), in degrees from the x axis about the
    /// particle's reference centre, 0 to 360.
    pub angle_deg: f64,
    /// How far from the particle's boundary it starts (0 when it reaches the particle;
    /// reference configuration).
    pub start: f64,
    /// The length of its path from where it starts to where it ends (reference configuration).
    pub length: f64,
    /// The other particle whose zone it reaches, if any: a tether (or a band joining one).
    pub joins: Option<usize>,
}

/// Every radial band about each particle of `holes` (none for a ring, a circle that is all
/// band), in the cell field `det_f` located by `locator`; the rule is in the module's doc.
pub fn radial_band_table(
    locator: &CellLocator,
    holes: &[Circle],
    det_f: &[f64],
    threshold: f64,
) -> Vec<RadialBand> {
    counted_and_followed(locator, holes, det_f, threshold).1
}

/// The band count of each particle on the counting circle ([`super::radial_bands`]) and every
/// band followed ([`radial_band_table`]), from one profile per circle.
pub(super) fn counted_and_followed(
    locator: &CellLocator,
    holes: &[Circle],
    det_f: &[f64],
    threshold: f64,
) -> (Vec<usize>, Vec<RadialBand>) {
    let reach = reaches(holes);
    let mut counts = vec![0; holes.len()];
    let mut table = Vec::new();
    for (i, hole) in holes.iter().enumerate() {
        let others: Vec<(usize, &Circle, f64)> = (0..holes.len())
            .filter(|&j| j != i)
            .map(|j| (j, &holes[j], reach[j]))
            .collect();
        for circle in [BAND_CIRCLE, SHORT_BAND_CIRCLE] {
            let profile = profile_around(locator, hole, det_f, circle);
            let runs = match band_runs(&profile, threshold) {
                ProfileBands::Ring => {
                    if circle == BAND_CIRCLE {
                        counts[i] = 1;
                    }
                    continue;
                }
                ProfileBands::Runs(runs) => runs,
            };
            if circle == BAND_CIRCLE {
                counts[i] = runs.len();
            }
            for (samples, level) in runs {
                // The run's middle: a band's deepest sample may be any of a flat bottom's.
                let middle = samples[samples.len() / 2];
                let path = Path {
                    locator,
                    det_f,
                    hole,
                    level,
                    from: circle * hole.radius,
                };
                let angle = TAU * middle as f64 / PROFILE_SAMPLES as f64;
                let out = path.follow(angle, 1.0, &others);
                let short = out.joins.is_none()
                    && out.end_radius < (BAND_CIRCLE - BAND_STEP_FRACTION) * hole.radius;
                if circle == SHORT_BAND_CIRCLE && !short {
                    // It reaches the counting circle: found there already.
                    continue;
                }
                let inward = path.follow(angle, -1.0, &[]);
                table.push(RadialBand {
                    particle: i,
                    angle_deg: angle.to_degrees(),
                    start: (inward.end_radius - hole.radius).max(0.0),
                    length: out.length + inward.length,
                    joins: out.joins,
                });
            }
        }
    }
    (counts, table)
}

/// The cell field and the band being followed.
struct Path<'a> {
    locator: &'a CellLocator<'a>,
    det_f: &'a [f64],
    hole: &'a Circle,
    level: f64,
    /// The radius the path starts from.
    from: f64,
}

/// Where one direction of a path ended.
struct Followed {
    length: f64,
    end_radius: f64,
    joins: Option<usize>,
}

impl Path<'_> {
    fn point(&self, r: f64, angle: f64) -> Point {
        let c = self.hole.centre;
        [c[0] + r * angle.cos(), c[1] + r * angle.sin()]
    }

    /// Where the band is at radius `r` near `angle`: of the points within `window` radians
    /// either side, the run of those with cell J below the level that is nearest to `angle`,
    /// and its middle's angle (the path keeps to the band's middle, not its jagged edge);
    /// `None` when no point is in the band.
    fn band_at(&self, r: f64, angle: f64, window: f64) -> Option<f64> {
        let at = |k: i32| angle + window * f64::from(k) / f64::from(SIDE_SAMPLES);
        let inside: Vec<bool> = (-SIDE_SAMPLES..=SIDE_SAMPLES)
            .map(|k| {
                self.locator
                    .find(self.point(r, at(k)))
                    .is_some_and(|t| self.det_f[t] < self.level)
            })
            .collect();
        let offset = |i: usize| i as i32 - SIDE_SAMPLES;
        let nearest = (0..inside.len())
            .filter(|&i| inside[i])
            .min_by_key(|&i| offset(i).abs())?;
        let (mut lo, mut hi) = (nearest, nearest);
        while lo > 0 && inside[lo - 1] {
            lo -= 1;
        }
        while hi + 1 < inside.len() && inside[hi + 1] {
            hi += 1;
        }
        Some(0.5 * (at(offset(lo)) + at(offset(hi))))
    }

    /// The path from the counting circle in the direction `sign` (+1 outward, −1 inward),
    /// stopping where the band fades, at the mesh's edge, at the particle's own boundary, or
    /// in the zone of one of `others` (each particle's index, circle and reach).
    fn follow(&self, angle: f64, sign: f64, others: &[(usize, &Circle, f64)]) -> Followed {
        let radius = self.hole.radius;
        let dr = BAND_STEP_FRACTION * radius;
        let (mut r, mut a) = (self.from, angle);
        let mut length = 0.0;
        let mut joins = None;
        for _ in 0..MAX_STEPS {
            let next = r + sign * dr;
            if next <= radius {
                length += dist(self.point(r, a), self.point(radius, a));
                r = radius;
                break;
            }
            let Some(b) = self.band_at(next, a, STEER * dr / next) else {
                let end = self.bisect_end(r, next, a);
                length += dist(self.point(r, a), self.point(end, a));
                r = end;
                break;
            };
            length += dist(self.point(r, a), self.point(next, b));
            (r, a) = (next, b);
            let p = self.point(r, a);
            if let Some(&(k, _, _)) = others
                .iter()
                .find(|(_, c, reach)| dist(p, c.centre) < c.radius + reach)
            {
                joins = Some(k);
                break;
            }
        }
        Followed {
            length,
            end_radius: r,
            joins,
        }
    }

    /// The radius between `inside` (in the band) and `outside` (not, or off the mesh) where the
    /// band ends, searched about `angle`.
    fn bisect_end(&self, inside: f64, outside: f64, angle: f64) -> f64 {
        let (mut r_in, mut r_out) = (inside, outside);
        for _ in 0..END_BISECTIONS {
            let mid = 0.5 * (r_in + r_out);
            let window = STEER * (mid - inside).abs() / mid;
            if self.band_at(mid, angle, window).is_some() {
                r_in = mid;
            } else {
                r_out = mid;
            }
        }
        0.5 * (r_in + r_out)
    }
}
