//! `density.png`: the density ratio ρ/ρ0 = 1/J on the deformed configuration, with a colour bar
//! and the particles drawn, like the paper's figures.

use std::path::Path;

use anyhow::anyhow;
use fem::BoundaryTag;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
use scenarios::Solution;

use crate::plot::PlaneChart;

/// The colours of ρ/ρ0: viridis from 1 (undeformed) up to `hi`, and below 1, where the matrix
/// is dilated, a ramp from viridis's dark end at 1 to light blue at 0.8 (20 % dilation) or at
/// `lo` if lower, so that ρ < 1 shows without a small dilation looking like a large one. By default `lo` and `hi` are the picture's smallest and largest values (1 included);
/// `--colour-range` fixes them, and the bar says which.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    lo: f64,
    hi: f64,
    fixed: bool,
}

impl ColourScale {
    /// `range` as given (`--colour-range`), or the range of `density_ratio` with 1 in it.
    pub fn new(range: Option<(f64, f64)>, density_ratio: &[f64]) -> Self {
        if let Some((lo, hi)) = range {
            return Self {
                lo,
                hi,
                fixed: true,
            };
        }
        let finite = density_ratio.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((1.0f64, 1.0f64), |(a, b), v| (a.min(v), b.max(v)));
        // A picture of ρ = 1 throughout still needs a range to draw.
        let hi = if hi - lo < 1e-3 { lo + 1e-3 } else { hi };
        Self {
            lo,
            hi,
            fixed: false,
        }
    }

    fn colour(&self, rho: f64) -> RGBColor {
        if rho >= 1.0 || self.lo >= 1.0 {
            let (lo, hi) = (self.lo.max(1.0), self.hi);
            let t = if hi > lo { (rho - lo) / (hi - lo) } else { 0.0 };
            return ViridisRGB.get_color(t.clamp(0.0, 1.0) as f32);
        }
        let dark = ViridisRGB.get_color(0.0);
        let t = ((1.0 - rho) / (1.0 - self.lo.min(0.8))).clamp(0.0, 1.0);
        let light = (170.0, 205.0, 255.0);
        let mix = |a: u8, b: f64| (f64::from(a) + (b - f64::from(a)) * t).round() as u8;
        RGBColor(
            mix(dark.0, light.0),
            mix(dark.1, light.1),
            mix(dark.2, light.2),
        )
    }

    fn label(&self) -> String {
        let how = if self.fixed { "fixed" } else { "auto" };
        format!("ρ/ρ0 ({how}: {:.2} to {:.2})", self.lo, self.hi)
    }
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

/// The view: the particles' deformed bounding box with a margin of 1.6 radii, as a square;
/// where the outer boundary may move (free, or free on some side), the whole domain, so that
/// its motion shows.
fn view(sol: &Solution) -> ((f64, f64), (f64, f64)) {
    if sol.scenario.outer_boundary != scenarios::OuterBoundary::Fixed {
        let (lo, hi) = match sol.scenario.geometry.outer {
            fem::Outer::Disk { centre, radius } => (
                [centre[0] - radius, centre[1] - radius],
                [centre[0] + radius, centre[1] + radius],
            ),
            fem::Outer::Rectangle { min, max } => (min, max),
        };
        let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half = 0.52 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        return ((c[0] - half, c[0] + half), (c[1] - half, c[1] + half));
    }
    let holes = &sol.scenario.geometry.holes;
    let r = holes.iter().map(|h| h.radius).fold(0.0, f64::max);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (h, z) in holes.iter().zip(&sol.centres) {
        for k in 0..2 {
            lo[k] = lo[k].min(z[k] - h.radius);
            hi[k] = hi[k].max(z[k] + h.radius);
        }
    }
    let m = 1.6 * r;
    let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let half = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]) + m;
    ((c[0] - half, c[0] + half), (c[1] - half, c[1] + half))
}

/// Draws the density ratio per cell; with `edges`, also every cell's outline (to show where a
/// mesh is refined).
pub fn write_density_png(
    path: &Path,
    sol: &Solution,
    density_ratio: &[f64],
    edges: bool,
    range: Option<(f64, f64)>,
) -> anyhow::Result<()> {
    let scale = ColourScale::new(range, density_ratio);
    let root = BitMapBackend::new(path, (1000, 860)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(880);
    let ((x0, x1), (y0, y1)) = view(sol);
    let mut chart = ChartBuilder::on(&main)
        .caption(
            format!(
                "{}: density ratio ρ/ρ0 on the deformed configuration ({:.0} % contraction)",
                sol.scenario.name,
                sol.steps.last().map_or(0.0, |s| s.contraction_percent)
            ),
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let nodes = &sol.space.nodes;
    let u = &sol.u;
    let deformed = |v: usize| (nodes[v][0] + u[2 * v], nodes[v][1] + u[2 * v + 1]);
    let overlaps = |p: &[(f64, f64); 3]| {
        let (xa, xb) = (
            p.iter().map(|q| q.0).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max),
        );
        let (ya, yb) = (
            p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min),
            p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max),
        );
        xb >= x0 && xa <= x1 && yb >= y0 && ya <= y1
    };
    chart
        .draw_series(
            sol.mesh
                .triangles
                .iter()
                .enumerate()
                .filter_map(|(t, tri)| {
                    let p = tri.map(deformed);
                    overlaps(&p)
                        .then(|| Polygon::new(p.to_vec(), scale.colour(density_ratio[t]).filled()))
                }),
        )
        .map_err(err)?;
    if edges {
        // Outlines of cells at least 6 pixels across: finer cells would paint the picture
        // white, so where the mesh is refined the density shows through instead.
        let line = WHITE.mix(0.35).stroke_width(1);
        let min_size = 6.0 * (x1 - x0) / 880.0;
        chart
            .draw_series(sol.mesh.triangles.iter().filter_map(|tri| {
                let p = tri.map(deformed);
                let size = (0..3)
                    .map(|k| {
                        let (a, b) = (p[k], p[(k + 1) % 3]);
                        (a.0 - b.0).hypot(a.1 - b.1)
                    })
                    .fold(0.0, f64::max);
                (size >= min_size && overlaps(&p))
                    .then(|| PathElement::new(vec![p[0], p[1], p[2], p[0]], line))
            }))
            .map_err(err)?;
    }
    if sol.scenario.particles.free_centres {
        // Fig. 7b: the reference outlines and centres under the deformed ones, to show how far
        // the particles moved.
        draw_reference_outlines(&mut chart, &sol.scenario.geometry.holes)?;
    }
    for (i, _) in sol.scenario.geometry.holes.iter().enumerate() {
        chart
            .draw_series(sol.mesh.boundary_with(BoundaryTag::Hole(i)).map(|e| {
                PathElement::new(
                    vec![deformed(e.vertices[0]), deformed(e.vertices[1])],
                    BLACK.stroke_width(2),
                )
            }))
            .map_err(err)?;
    }
    chart
        .draw_series(
            sol.centres
                .iter()
                .map(|z| Cross::new((z[0], z[1]), 5, RED.stroke_width(2))),
        )
        .map_err(err)?;
    draw_colour_bar(&bar, &scale)?;
    root.present().map_err(err)
}

/// The particles' reference outlines and centres, in grey.
fn draw_reference_outlines(chart: &mut PlaneChart, holes: &[fem::Circle]) -> anyhow::Result<()> {
    let grey = RGBColor(200, 200, 200);
    for h in holes {
        let outline: Vec<(f64, f64)> = (0..=96)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 96.0;
                (
                    h.centre[0] + h.radius * t.cos(),
                    h.centre[1] + h.radius * t.sin(),
                )
            })
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline,
                grey.stroke_width(2),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (h.centre[0], h.centre[1]),
                3,
                grey.filled(),
            )))
            .map_err(err)?;
    }
    Ok(())
}

/// The colour bar of ρ/ρ0 over the scale's range, labelled with how it was chosen.
fn draw_colour_bar(
    bar: &DrawingArea<BitMapBackend, Shift>,
    scale: &ColourScale,
) -> anyhow::Result<()> {
    let (lo, hi) = (scale.lo, scale.hi);
    let mut cb = ChartBuilder::on(bar)
        .margin_top(40)
        .margin_bottom(45)
        .margin_right(10)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(scale.label())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let n = 200;
    cb.draw_series((0..n).map(|k| {
        let a = lo + (hi - lo) * k as f64 / n as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], scale.colour(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_covers_the_values_and_shows_dilation() {
        let auto = ColourScale::new(None, &[0.8, 1.0, 5.26, f64::NAN]);
        assert_eq!((auto.lo, auto.hi, auto.fixed), (0.8, 5.26, false));
        // The top of the range is the top of viridis, not clipped below it.
        assert_eq!(auto.colour(5.26), ViridisRGB.get_color(1.0));
        assert_eq!(auto.colour(1.0), ViridisRGB.get_color(0.0));
        // Below 1 the colour moves away from viridis's dark end.
        assert_ne!(auto.colour(0.8), auto.colour(1.0));
        assert_ne!(auto.colour(0.9), auto.colour(0.8));
        let fixed = ColourScale::new(Some((1.0, 5.0)), &[0.8, 6.0]);
        assert_eq!(fixed.colour(6.0), ViridisRGB.get_color(1.0));
        assert_eq!(fixed.colour(0.8), ViridisRGB.get_color(0.0));
        assert!(fixed.label().contains("fixed: 1.00 to 5.00"));
        assert!(ColourScale::new(None, &[1.0; 3]).hi > 1.0);
    }
}
