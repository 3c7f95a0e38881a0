//! Tests of the radial band paths on constructed fields: lengths and starts that do not depend
//! on the mesh, bands that lean, and a tether seen as a band that joins the other particle.

use super::tests::{self, DENSE, THRESHOLD, field, meshed, pair_disk};
use super::*;
use fem::LocalSize;
use std::f64::consts::PI;

/// One particle of radius 1 at the centre of a disk of radius 4; cells of `h` out to r = 2.8.
fn single_at(h: f64) -> (Mesh, Vec<Circle>) {
    tests::single_at(h, 1.8)
}

/// Whether `p` lies in the straight band of width 0.1 from `from` along the unit `direction`,
/// `length` long.
fn in_strip(p: Point, from: Point, direction: Point, length: f64) -> bool {
    let (dx, dy) = (p[0] - from[0], p[1] - from[1]);
    let along = dx * direction[0] + dy * direction[1];
    let across = dx * direction[1] - dy * direction[0];
    (0.0..=length).contains(&along) && across.abs() < 0.05
}

fn bands_of(mesh: &Mesh, holes: &[Circle], j: &[f64]) -> Vec<RadialBand> {
    let table = radial_band_table(&CellLocator::new(mesh), holes, j, THRESHOLD);
    // The table has a row for every band the count finds.
    assert_eq!(
        table.len(),
        radial_bands(mesh, holes, j, THRESHOLD)[0],
        "{table:?}"
    );
    table
}

#[test]
fn radial_bands_measure_the_same_start_and_length_on_meshes_of_three_sizes() {
    // Four bands from the particle out to r = 2.2 (1.2 long) and four from r = 1.3 to 2.5
    // (starting 0.3 from it, 1.2 long), alternating, 0.1 wide.
    let j_of = |p: Point| {
        let hit = (0..8).any(|k| {
            let t = k as f64 * PI / 4.0;
            let (r0, r1) = if k % 2 == 0 { (1.0, 2.2) } else { (1.3, 2.5) };
            in_strip(p, [r0 * t.cos(), r0 * t.sin()], [t.cos(), t.sin()], r1 - r0)
        });
        if hit { DENSE } else { 1.0 }
    };
    for h in [0.04, 0.02, 0.01] {
        let (mesh, holes) = single_at(h);
        let j = field(&mesh, |p, _| j_of(p));
        let table = bands_of(&mesh, &holes, &j);
        assert_eq!(table.len(), 8, "h = {h}");
        for band in &table {
            let k = (band.angle_deg / 45.0).round() as usize % 8;
            assert!((band.angle_deg - 45.0 * k as f64).abs() < 2.0, "{band:?}");
            let start = if k % 2 == 0 { 0.0 } else { 0.3 };
            // The band's ends are where the cells' centroids leave it: within a cell of them.
            assert!((band.start - start).abs() < 1.5 * h, "h = {h}: {band:?}");
            assert!((band.length - 1.2).abs() < 2.0 * h, "h = {h}: {band:?}");
            assert_eq!(band.joins, None);
        }
    }
}

#[test]
fn a_band_that_leans_is_measured_along_itself() {
    // From the particle's boundary at angle 0, leaning 30° off the radial direction, 1.0 long:
    // its far end is at r = 1.93, so a radial measure would give 0.93.
    let (mesh, holes) = single_at(0.02);
    let lean = 30f64.to_radians();
    let j = field(&mesh, |p, _| {
        if in_strip(p, [0.98, 0.0], [lean.cos(), lean.sin()], 1.02) {
            DENSE
        } else {
            1.0
        }
    });
    let table = bands_of(&mesh, &holes, &j);
    assert_eq!(table.len(), 1, "{table:?}");
    let band = &table[0];
    assert!(band.start < 0.03, "{band:?}");
    assert!((band.length - 1.0).abs() < 0.05, "{band:?}");
}

/// Particles of radius 1 at (∓2.5, 0) in a disk of radius 6; cells of 0.05 out to 1.2 from
/// them and between them.
fn pair() -> (Mesh, Vec<Circle>) {
    let local = vec![LocalSize::NearHoles {
        h: 0.05,
        distance: 1.2,
    }];
    meshed(pair_disk(), 0.8, local)
}

#[test]
fn a_tether_is_a_band_that_joins_the_other_particle() {
    let (mesh, holes) = pair();
    // The tether |y| < 0.3 between the particles, and one radial band from particle 0 along
    // the negative y axis, 0.1 wide, out to r = 2.
    let j = field(&mesh, |p, _| {
        let band = in_strip(p, [-2.5, -1.0], [0.0, -1.0], 1.0);
        if (p[1].abs() < 0.3 && p[0].abs() < 2.0) || band {
            DENSE
        } else {
            1.0
        }
    });
    let table = radial_band_table(&CellLocator::new(&mesh), &holes, &j, THRESHOLD);
    let of = |i: usize| table.iter().filter(move |b| b.particle == i);
    let tether: Vec<_> = of(0).filter(|b| b.joins == Some(1)).collect();
    assert_eq!(tether.len(), 1, "{table:?}");
    assert!(
        tether[0].angle_deg < 5.0 || tether[0].angle_deg > 355.0,
        "{table:?}"
    );
    assert_eq!(of(1).filter(|b| b.joins == Some(0)).count(), 1, "{table:?}");
    let radial: Vec<_> = of(0).filter(|b| b.joins.is_none()).collect();
    assert_eq!(radial.len(), 1, "{table:?}");
    assert!((radial[0].angle_deg - 270.0).abs() < 2.0, "{table:?}");
    assert!(
        radial[0].start < 0.05 && (radial[0].length - 1.0).abs() < 0.12,
        "{table:?}"
    );
}

#[test]
fn bands_too_short_to_reach_the_counting_circle_are_found_closer_in() {
    // Four bands from the particle out to r = 1.4 (0.4 long; the count on r = 1.5 misses
    // them) between four out to r = 2.2.
    let (mesh, holes) = single_at(0.02);
    let j = field(&mesh, |p, _| {
        let hit = (0..8).any(|k| {
            let t = k as f64 * PI / 4.0;
            let r1 = if k % 2 == 0 { 2.2 } else { 1.4 };
            in_strip(p, [t.cos(), t.sin()], [t.cos(), t.sin()], r1 - 1.0)
        });
        if hit { DENSE } else { 1.0 }
    });
    assert_eq!(radial_bands(&mesh, &holes, &j, THRESHOLD), vec![4]);
    let table = radial_band_table(&CellLocator::new(&mesh), &holes, &j, THRESHOLD);
    assert_eq!(table.len(), 8, "{table:?}");
    for band in &table {
        let k = (band.angle_deg / 45.0).round() as usize % 8;
        let length = if k % 2 == 0 { 1.2 } else { 0.4 };
        assert!(band.start < 0.03, "{band:?}");
        assert!((band.length - length).abs() < 0.04, "{band:?}");
    }
}
