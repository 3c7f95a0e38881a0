//! Tests of the measures on constructed fields.

use super::bands::bands_of_profile;
use super::*;
use fem::centroid;
use fem::{Geometry, LocalSize, MeshSizing, mesh_geometry};
use std::f64::consts::PI;

pub(super) const THRESHOLD: f64 = 0.5;
pub(super) const DENSE: f64 = 0.3;

/// The mesh of `g` at size `h` with the `local` sizes, and its holes.
pub(super) fn meshed(g: Geometry, h: f64, local: Vec<LocalSize>) -> (Mesh, Vec<Circle>) {
    (
        mesh_geometry(&g, &MeshSizing { h, local }).unwrap(),
        g.holes,
    )
}

/// Particles of radius 1 at (∓2.5, 0) in a disk of radius 6.
pub(super) fn pair_disk() -> Geometry {
    Geometry::disk_with_pair(6.0, 2.5, [1.0, 1.0])
}

/// Particles of radius 1 at (∓2.5, 0) in a disk of radius 6; cells of 0.05 between them.
pub(super) fn pair() -> (Mesh, Vec<Circle>) {
    let local = vec![
        LocalSize::BetweenHoles {
            a: 0,
            b: 1,
            h: 0.05,
            half_width: 1.0,
        },
        LocalSize::NearHoles {
            h: 0.08,
            distance: 0.5,
        },
    ];
    meshed(pair_disk(), 0.8, local)
}

/// One particle of radius 1 at the centre of a disk of radius 4; cells of `h` out to
/// r = 1 + `distance`.
pub(super) fn single_at(h: f64, distance: f64) -> (Mesh, Vec<Circle>) {
    let g = Geometry::disk_with_holes(
        4.0,
        vec![Circle {
            centre: [0.0, 0.0],
            radius: 1.0,
        }],
    );
    meshed(g, 0.5, vec![LocalSize::NearHoles { h, distance }])
}

/// One particle of radius 1 at the centre of a disk of radius 4; cells of 0.05 out to r = 2.
fn single() -> (Mesh, Vec<Circle>) {
    single_at(0.05, 1.0)
}

/// J per cell from a function of the centroid and the cell.
pub(super) fn field(mesh: &Mesh, j: impl Fn(Point, usize) -> f64) -> Vec<f64> {
    (0..mesh.triangles.len())
        .map(|t| j(centroid(mesh.corners(t)), t))
        .collect()
}

/// Uniform noise in [−amplitude, amplitude] per cell (xorshift, fixed seed).
fn noise(cells: usize, amplitude: f64) -> Vec<f64> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    (0..cells)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            amplitude * (2.0 * (state >> 11) as f64 / (1u64 << 53) as f64 - 1.0)
        })
        .collect()
}

/// 1 − 0.25 cos(4θ)^20: eight narrow dips to 0.75 at θ = kπ/4, never below 0.5.
fn diffuse_bands(p: Point) -> f64 {
    1.0 - 0.25 * (4.0 * p[1].atan2(p[0])).cos().powi(20)
}

#[test]
fn diffuse_bands_that_never_reach_the_threshold_count() {
    let (mesh, holes) = single();
    let j = field(&mesh, |p, _| diffuse_bands(p));
    // No cell is densified: a count of densified runs would give 0.
    assert!(j.iter().all(|&j| j > THRESHOLD));
    assert_eq!(radial_bands(&mesh, &holes, &j, THRESHOLD), vec![8]);
}

#[test]
fn noise_neither_splits_nor_makes_bands() {
    let (mesh, holes) = single();
    let noise = noise(mesh.triangles.len(), 0.01);
    let banded = field(&mesh, |p, t| diffuse_bands(p) + noise[t]);
    assert_eq!(radial_bands(&mesh, &holes, &banded, THRESHOLD), vec![8]);
    let uniform = field(&mesh, |_, t| 1.0 + noise[t]);
    assert_eq!(radial_bands(&mesh, &holes, &uniform, THRESHOLD), vec![0]);
}

#[test]
fn a_band_with_a_gap_just_above_the_threshold_counts_once() {
    let (mesh, holes) = single();
    // Eight bands 8° wide whose middle 3° is at 0.75: above the threshold and the entry level
    // (0.65), below the exit level (0.79).
    let j = field(&mesh, |p, _| {
        let sector = p[1].atan2(p[0]).rem_euclid(PI / 4.0);
        let off = sector.min(PI / 4.0 - sector).to_degrees();
        match off {
            o if o < 1.5 => 0.75,
            o if o < 4.0 => DENSE,
            _ => 1.0,
        }
    });
    assert_eq!(radial_bands(&mesh, &holes, &j, THRESHOLD), vec![8]);
}

#[test]
fn bands_narrower_than_the_smoothing_window_count() {
    // One band 6° wide and seven one sample (0.5°) wide, as where the circle clips the
    // corner of a fine cell (the tether pair at its default mesh): the wide band sets the
    // dip level at 0.64, and the 2° average lifts the narrow ones to 0.88.
    let profile: Vec<Option<f64>> = (0..PROFILE_SAMPLES)
        .map(|k| {
            Some(if k < 12 || (k > 90 && k % 90 == 45) {
                0.22
            } else {
                1.05
            })
        })
        .collect();
    assert_eq!(bands_of_profile(&profile, THRESHOLD), 8);
}

#[test]
fn a_gap_one_cell_wide_at_the_background_splits_two_bands() {
    // Two bands 5° wide, 1.5° apart, at the background in between (the single particle at
    // its default mesh): the 2° average of the gap, 0.75, lies below the dip's exit level.
    let profile: Vec<Option<f64>> = (0..PROFILE_SAMPLES)
        .map(|k| {
            Some(if k < 10 || (13..23).contains(&k) {
                0.23
            } else {
                1.07
            })
        })
        .collect();
    assert_eq!(bands_of_profile(&profile, THRESHOLD), 2);
}

#[test]
fn sharp_bands_a_ring_and_a_uniform_field() {
    let (mesh, holes) = single();
    let sharp = field(&mesh, |p, _| {
        let sector = p[1].atan2(p[0]).rem_euclid(PI / 4.0);
        if sector.min(PI / 4.0 - sector) < 2f64.to_radians() {
            DENSE
        } else {
            1.0
        }
    });
    assert_eq!(radial_bands(&mesh, &holes, &sharp, THRESHOLD), vec![8]);
    let ring = field(&mesh, |p, _| {
        let r = p[0].hypot(p[1]);
        if r > 1.2 && r < 1.8 { DENSE } else { 1.0 }
    });
    assert_eq!(radial_bands(&mesh, &holes, &ring, THRESHOLD), vec![1]);
    let uniform = vec![1.0; mesh.triangles.len()];
    assert_eq!(radial_bands(&mesh, &holes, &uniform, THRESHOLD), vec![0]);
}
