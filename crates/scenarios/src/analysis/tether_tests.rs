//! Tests of the tether measure on constructed fields: lengths that do not depend on the mesh,
//! every pair of particles.

use super::tests::{DENSE, THRESHOLD, field, meshed, pair, pair_disk};
use super::*;
use fem::{Geometry, LocalSize, MeshSizing, mesh_geometry};

/// Particles of radius 1 at (∓2.5, 0) in a disk of radius 6, cells of `h` between them.
fn pair_at(h: f64) -> (Mesh, Vec<Circle>) {
    let local = vec![LocalSize::BetweenHoles {
        a: 0,
        b: 1,
        h,
        half_width: 1.2,
    }];
    meshed(pair_disk(), 0.8, local)
}

/// Whether the line y = `y` passes through cell t (a chain of cells joined by edges, one
/// wide).
fn on_line(mesh: &Mesh, t: usize, y: f64) -> bool {
    let [a, b, c] = mesh.corners(t);
    let (lo, hi) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
    lo <= y && y <= hi
}

fn only(table: &[PairTether]) -> &PairTether {
    assert_eq!(table.len(), 1);
    &table[0]
}

#[test]
fn a_wide_band_between_the_particles_is_a_tether_of_its_width_and_length() {
    let (mesh, holes) = pair();
    let j = field(&mesh, |p, _| if p[1].abs() < 0.3 { DENSE } else { 1.0 });
    let table = tether_table(&mesh, &holes, &j, THRESHOLD);
    let t = only(&table);
    assert!(t.present && t.pair == [0, 1]);
    // The band's edges are where the cells change, within half a cell (0.05) of y = ±0.3.
    let width = t.width.unwrap();
    assert!((width - 0.6).abs() < 0.05, "{width}");
    // It meets the particles near their facing points (±1.5, 0): a gap of 3.
    let length = t.length.unwrap();
    assert!((length - 3.0).abs() < 0.1, "{length}");
    let at = t.narrowest_at.unwrap();
    assert!(at[0].abs() < 1.5 && at[1].abs() < 0.3, "{at:?}");
    assert_eq!(tethers(&mesh, &holes, &j, THRESHOLD), vec![[0, 1]]);
    assert_eq!(tether_width(&mesh, &holes, &j, THRESHOLD), Some(width));
}

#[test]
fn a_band_of_given_width_measures_the_same_on_meshes_of_three_sizes() {
    // A diffuse band, as ε > 0 makes them: J = 1 − 0.7 exp(−(y/σ)²) crosses the threshold
    // at |y| = σ √ln(0.7 / 0.5), so the band is w = 0.4 wide, whatever the mesh.
    let w = 0.4;
    let sigma = 0.5 * w / (0.7f64 / 0.5).ln().sqrt();
    let mut widths = Vec::new();
    for h in [w / 2.0, w / 4.0, w / 8.0] {
        let (mesh, holes) = pair_at(h);
        let j = field(&mesh, |p, _| 1.0 - 0.7 * (-(p[1] / sigma).powi(2)).exp());
        let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
        assert!(t.present, "h = {h}");
        widths.push(t.width.unwrap());
    }
    for (k, width) in widths.iter().enumerate() {
        assert!((width - w).abs() < 0.04 * w, "{widths:?}, level {k}");
    }
}

#[test]
fn a_band_one_cell_thin_is_no_tether() {
    let (mesh, holes) = pair();
    // Every cell the centre line crosses: joined through edges from particle to particle, as
    // cells, but the field recovered to the vertices stays above the threshold.
    let line = field(
        &mesh,
        |_, t| if on_line(&mesh, t, 0.0) { DENSE } else { 1.0 },
    );
    assert!(line.contains(&DENSE));
    let t = only(&tether_table(&mesh, &holes, &line, THRESHOLD)).clone();
    assert!(!t.present, "{t:?}");
    assert_eq!(
        tethers(&mesh, &holes, &line, THRESHOLD),
        Vec::<[usize; 2]>::new()
    );
    assert_eq!(tether_width(&mesh, &holes, &line, THRESHOLD), None);
}

#[test]
fn bands_from_each_particle_that_do_not_meet_are_no_tether() {
    let (mesh, holes) = pair();
    let j = field(&mesh, |p, _| {
        if p[1].abs() < 0.3 && p[0].abs() > 0.2 {
            DENSE
        } else {
            1.0
        }
    });
    let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
    assert!(
        !t.present && t.width.is_none() && t.length.is_none(),
        "{t:?}"
    );
    assert_eq!(tether_width(&mesh, &holes, &j, THRESHOLD), None);
}

#[test]
fn a_tether_of_two_strands_is_as_wide_as_its_wider_strand() {
    let (mesh, holes) = pair();
    // Strands 0.4 and 0.5 wide on either side of the centre line: the widest connection is
    // the 0.5 strand, and its narrowest section is its width.
    let j = field(&mesh, |p, _| {
        let strand = (0.15..0.55).contains(&p[1]) || (-0.8..-0.3).contains(&p[1]);
        if strand { DENSE } else { 1.0 }
    });
    let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
    let width = t.width.unwrap();
    assert!(t.present && (width - 0.5).abs() < 0.05, "{t:?}");
    assert!(t.narrowest_at.unwrap()[1] < -0.3, "{t:?}");
}

#[test]
fn a_wide_band_with_a_narrow_neck_is_as_wide_as_the_neck() {
    let (mesh, holes) = pair();
    // 0.6 wide, but 0.2 wide for |x| < 0.3: the narrowest section is the neck.
    let band = |p: Point| p[1].abs() < if p[0].abs() < 0.3 { 0.1 } else { 0.3 };
    let j = field(&mesh, |p, _| if band(p) { DENSE } else { 1.0 });
    let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
    let width = t.width.unwrap();
    assert!(t.present && (width - 0.2).abs() < 0.05, "{t:?}");
    assert!(t.narrowest_at.unwrap()[0].abs() < 0.35, "{t:?}");
    // A neck one cell thin joins nothing.
    let thin = |p: Point, t: usize| {
        if p[0].abs() < 0.3 {
            on_line(&mesh, t, 0.0)
        } else {
            p[1].abs() < 0.3
        }
    };
    let j = field(&mesh, |p, t| if thin(p, t) { DENSE } else { 1.0 });
    assert_eq!(
        tethers(&mesh, &holes, &j, THRESHOLD),
        Vec::<[usize; 2]>::new()
    );
}

#[test]
fn every_pair_of_three_particles_is_measured() {
    // Particles of radius 1 at the corners of a triangle of side 6; bands 0.6 wide along
    // the sides 0–1 and 1–2, none along 0–2.
    let corners: Vec<Point> = (0..3)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 3.0 + 0.5 * std::f64::consts::PI;
            [6.0 / 3f64.sqrt() * a.cos(), 6.0 / 3f64.sqrt() * a.sin()]
        })
        .collect();
    let holes: Vec<Circle> = corners
        .iter()
        .map(|&centre| Circle {
            centre,
            radius: 1.0,
        })
        .collect();
    let g = Geometry::disk_with_holes(9.0, holes.clone());
    let sizing = MeshSizing {
        h: 0.6,
        local: vec![LocalSize::NearHoles {
            h: 0.06,
            distance: 4.0,
        }],
    };
    let mesh = mesh_geometry(&g, &sizing).unwrap();
    let along = |p: Point, a: Point, b: Point| {
        let (d, l) = ([b[0] - a[0], b[1] - a[1]], dist(a, b));
        let s = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / (l * l);
        let off = ((p[0] - a[0]) * d[1] - (p[1] - a[1]) * d[0]).abs() / l;
        (0.0..=1.0).contains(&s) && off < 0.3
    };
    let j = field(&mesh, |p, _| {
        let banded = along(p, corners[0], corners[1]) || along(p, corners[1], corners[2]);
        if banded { DENSE } else { 1.0 }
    });
    let table = tether_table(&mesh, &holes, &j, THRESHOLD);
    let pairs: Vec<([usize; 2], bool)> = table.iter().map(|r| (r.pair, r.present)).collect();
    assert_eq!(pairs, [([0, 1], true), ([0, 2], false), ([1, 2], true)]);
    for r in table.iter().filter(|r| r.present) {
        let width = r.width.unwrap();
        assert!((width - 0.6).abs() < 0.06, "{r:?}");
        // Side 6 less the two radii.
        assert!((r.length.unwrap() - 4.0).abs() < 0.15, "{r:?}");
    }
    // Through particle 1, 0 and 2 are both joined to it, but not to each other.
    assert!(table[1].width.is_none(), "{:?}", table[1]);
    assert_eq!(tethers(&mesh, &holes, &j, THRESHOLD), vec![[0, 1], [1, 2]]);
}

/// A lens-shaped tether (Fig. 5's on re-expansion) whose blunt ends barely reach the
/// particles: its narrowest section is near an end, where the nearest edge of the densified
/// set is the end itself. The width is the section across the lens there, not the lens's
/// length, which a ray from that nearest edge would measure.
#[test]
fn a_lens_whose_ends_barely_reach_the_particles_is_as_wide_as_its_section_near_them() {
    let (mesh, holes) = pair();
    // The ellipse x²/1.45² + y²/0.45² < 1: the cells within 0.25 of a particle (|x| > 1.25)
    // meet it.
    let (a, b) = (1.45, 0.45);
    let inside = |p: Point| (p[0] / a).powi(2) + (p[1] / b).powi(2) < 1.0;
    let j = field(&mesh, |p, _| if inside(p) { DENSE } else { 1.0 });
    let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
    assert!(t.present, "{t:?}");
    let at = t.narrowest_at.unwrap();
    // The section across the lens at the narrowest point's x, within a cell either way.
    let section = 2.0 * b * (1.0 - (at[0] / a).powi(2)).max(0.0).sqrt();
    let width = t.width.unwrap();
    assert!(
        width < 0.9 * 2.0 * b,
        "{width} at {at:?}: not the lens's length"
    );
    assert!(
        (width - section).abs() < 0.15,
        "{width} against {section} at {at:?}"
    );
}

/// A tether almost as wide as the particles (Fig. 5's at its peak) measures its own width:
/// the shortest chord through the narrowest point is the section across the band, and the
/// chords that end at a particle are not taken.
#[test]
fn a_tether_nearly_as_wide_as_the_particles_is_not_cut_short_by_them() {
    let (mesh, holes) = pair();
    let j = field(&mesh, |p, _| if p[1].abs() < 0.8 { DENSE } else { 1.0 });
    let t = only(&tether_table(&mesh, &holes, &j, THRESHOLD)).clone();
    let width = t.width.unwrap();
    assert!(t.present && (width - 1.6).abs() < 0.1, "{t:?}");
}
