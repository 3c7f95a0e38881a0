//! PNG plots of an energy landscape (paper Fig. 2b,c,f; Supplementary Figs S2, S3).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use energy::{
    Landscape, StrainEnergy, UNIAXIAL_RANGE, UniaxialPoint, knowles_sternberg, principal_energy,
    uniaxial_point,
};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};

use crate::files;
use crate::output::write_atomically;

const SIZE: (u32, u32) = (900, 700);
const FONT: &str = "sans-serif";
/// Principal-stretch window of the 2D plots, as the well search.
const PLANE: (f64, f64) = (0.05, 2.0);

fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

/// Writes every landscape plot into `dir` and returns their paths.
pub fn landscape_plots(
    dir: &Path,
    s: &dyn StrainEnergy,
    l: &Landscape,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create plot directory {}", dir.display()))?;
    type Job<'a> = Box<dyn Fn(&Path) -> anyhow::Result<()> + 'a>;
    let mut jobs: Vec<(&str, Job)> = vec![
        (
            files::UNIAXIAL_STRESS_PNG,
            Box::new(|p| uniaxial_stress(p, s, l)),
        ),
        (
            files::UNIAXIAL_ENERGY_PNG,
            Box::new(|p| uniaxial_energy(p, s, l)),
        ),
        (files::LEVEL_SETS_PNG, Box::new(|p| level_sets(p, s, l))),
        (files::ELLIPTICITY_PNG, Box::new(|p| ellipticity(p, s, l))),
    ];
    // Supplementary Fig. S2c, where a Maxwell stress exists (the monostable density).
    if let Some(m) = l.uniaxial.maxwell {
        jobs.push((
            files::GIBBS_LEVEL_SETS_PNG,
            Box::new(move |p| gibbs_level_sets(p, s, m.stress)),
        ));
    }
    let mut written = Vec::new();
    for (name, job) in jobs {
        let path = dir.join(name);
        write_atomically(&path, |tmp| job(tmp))?;
        written.push(path);
    }
    Ok(written)
}

fn samples(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
}

/// A y-range that shows the interesting part of a curve: its extent over `window`, padded.
fn y_range(points: &[(f64, f64, bool)], window: (f64, f64)) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y, _) in points {
        if x >= window.0 && x <= window.1 && y.is_finite() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    let pad = 0.15 * (hi - lo).max(1e-12);
    (lo - pad, hi + pad)
}

/// The λ1 window holding the features of the uniaxial curve: from the leftmost stress-free,
/// coexisting or unstable stretch (less `margin`) to 1.2.
fn focus_window(l: &Landscape, margin: f64) -> (f64, f64) {
    let left = l
        .uniaxial
        .zero_stress
        .iter()
        .copied()
        .chain(l.uniaxial.maxwell.map(|m| m.lambda_d))
        .chain(l.uniaxial.unstable.iter().map(|u| u[0]))
        .fold(1.0, f64::min);
    ((left - margin).max(UNIAXIAL_RANGE.0), 1.2)
}

/// Splits a curve into runs that stay inside [lo, hi] and share a flag.
fn runs(points: &[(f64, f64, bool)], lo: f64, hi: f64) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    let mut prev: Option<(f64, f64, bool)> = None;
    for &(x, y, flag) in points {
        let inside = y >= lo && y <= hi;
        if !inside {
            prev = None;
            continue;
        }
        match (out.last_mut(), prev) {
            (Some(run), Some(p)) if p.2 == flag => run.1.push((x, y)),
            _ => {
                let mut v = Vec::new();
                if let Some(p) = prev {
                    v.push((p.0, p.1));
                }
                v.push((x, y));
                out.push((flag, v));
            }
        }
        prev = Some((x, y, flag));
    }
    out
}

/// (λ1, value, unstable) along the uniaxial scan.
fn uniaxial_curve(s: &dyn StrainEnergy, value: fn(&UniaxialPoint) -> f64) -> Vec<(f64, f64, bool)> {
    let (lo, hi) = UNIAXIAL_RANGE;
    samples(lo, hi, 1500)
        .map(|x| {
            let p = uniaxial_point(s, x);
            (x, value(&p), p.slope < 0.0)
        })
        .collect()
}

pub(crate) type PlaneChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend of every chart: a framed box over a light background, at `position` (plotters'
/// default when `None`).
fn legend<'a, 'b: 'a>(
    chart: &mut PlaneChart<'a, 'b>,
    position: Option<SeriesLabelPosition>,
) -> anyhow::Result<()> {
    let mut labels = chart.configure_series_labels();
    labels
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK);
    if let Some(p) = position {
        labels.position(p);
    }
    labels.draw().map_err(plot_err)
}

/// A λ1-axis chart over the uniaxial range.
fn curve_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    y_label_area: u32,
    (ylo, yhi): (f64, f64),
) -> anyhow::Result<PlaneChart<'a, 'b>> {
    let (lo, hi) = UNIAXIAL_RANGE;
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT, 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(lo..hi, ylo..yhi)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("λ1")
        .y_desc(y_desc)
        .label_style((FONT, 16))
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

fn uniaxial_stress(path: &Path, s: &dyn StrainEnergy, l: &Landscape) -> anyhow::Result<()> {
    let (lo, hi) = UNIAXIAL_RANGE;
    let pts = uniaxial_curve(s, |p| p.stress);
    let (ylo, yhi) = y_range(&pts, focus_window(l, 0.0));
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = curve_chart(
        &root,
        "Uniaxial stress S1(λ1) = ∂W(λ1, 1)/∂λ1",
        "S1",
        70,
        (ylo, yhi),
    )?;
    chart
        .draw_series(LineSeries::new([(lo, 0.0), (hi, 0.0)], BLACK.mix(0.4)))
        .map_err(plot_err)?;
    let (mut stable_labelled, mut unstable_labelled) = (false, false);
    for (unstable, run) in runs(&pts, ylo, yhi) {
        let colour = if unstable { RED } else { BLUE };
        let series = chart
            .draw_series(LineSeries::new(run, colour.stroke_width(3)))
            .map_err(plot_err)?;
        let label = if unstable {
            &mut unstable_labelled
        } else {
            &mut stable_labelled
        };
        if !*label {
            *label = true;
            series
                .label(if unstable {
                    "unstable branch, dS1/dλ1 < 0"
                } else {
                    "stable"
                })
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3))
                });
        }
    }
    if let Some(m) = &l.uniaxial.maxwell {
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, m.stress), (hi, m.stress)],
                8,
                5,
                GREEN.stroke_width(2),
            ))
            .map_err(plot_err)?
            .label(format!("Maxwell stress S0 = {:.4}", m.stress))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], GREEN.stroke_width(2)));
        chart
            .draw_series(
                [m.lambda_d, m.lambda_u].map(|x| Circle::new((x, m.stress), 6, GREEN.filled())),
            )
            .map_err(plot_err)?;
    }
    chart
        .draw_series(l.uniaxial.zero_stress.iter().map(|&z| {
            let c = if uniaxial_point(s, z).slope > 0.0 {
                RED
            } else {
                BLUE
            };
            Circle::new((z, 0.0), 6, c.filled())
        }))
        .map_err(plot_err)?;
    legend(&mut chart, Some(SeriesLabelPosition::UpperLeft))?;
    root.present().map_err(plot_err)
}

fn uniaxial_energy(path: &Path, s: &dyn StrainEnergy, l: &Landscape) -> anyhow::Result<()> {
    let (lo, hi) = UNIAXIAL_RANGE;
    let pts = uniaxial_curve(s, |p| p.energy);
    let (ylo, yhi) = y_range(&pts, focus_window(l, 0.03));
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = curve_chart(&root, "Uniaxial energy W(λ1, 1)", "W", 80, (ylo, yhi))?;
    for (unstable, run) in runs(&pts, ylo, yhi) {
        let colour = if unstable { RED } else { BLUE };
        chart
            .draw_series(LineSeries::new(run, colour.stroke_width(3)))
            .map_err(plot_err)?;
    }
    if let Some(m) = &l.uniaxial.maxwell {
        // The common tangent of slope S0 through both coexisting phases.
        let wd = uniaxial_point(s, m.lambda_d).energy;
        let line = [lo, hi].map(|x| (x, wd + m.stress * (x - m.lambda_d)));
        chart
            .draw_series(DashedLineSeries::new(line, 8, 5, GREEN.stroke_width(2)))
            .map_err(plot_err)?
            .label("common tangent (Maxwell)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], GREEN.stroke_width(2)));
        chart
            .draw_series(
                [m.lambda_d, m.lambda_u]
                    .map(|x| Circle::new((x, uniaxial_point(s, x).energy), 6, GREEN.filled())),
            )
            .map_err(plot_err)?;
        legend(&mut chart, None)?;
    }
    root.present().map_err(plot_err)
}

/// Line segments of the level set {v = c} of a grid function by marching squares.
fn contour_segments(
    values: &[f64],
    n: usize,
    at: &dyn Fn(usize) -> f64,
    c: f64,
) -> Vec<[(f64, f64); 2]> {
    let v = |i: usize, j: usize| values[i * n + j];
    let mut segs = Vec::new();
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            let corners = [
                (at(i), at(j), v(i, j)),
                (at(i + 1), at(j), v(i + 1, j)),
                (at(i + 1), at(j + 1), v(i + 1, j + 1)),
                (at(i), at(j + 1), v(i, j + 1)),
            ];
            let mut cross = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (corners[k], corners[(k + 1) % 4]);
                if (a.2 < c) != (b.2 < c) && a.2.is_finite() && b.2.is_finite() {
                    let t = (c - a.2) / (b.2 - a.2);
                    cross.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
            if cross.len() == 2 {
                segs.push([cross[0], cross[1]]);
            } else if cross.len() == 4 {
                segs.push([cross[0], cross[1]]);
                segs.push([cross[2], cross[3]]);
            }
        }
    }
    segs
}

fn plane_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: &str,
) -> anyhow::Result<PlaneChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(PLANE.0..PLANE.1, PLANE.0..PLANE.1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("λ1")
        .y_desc("λ2")
        .label_style((FONT, 16))
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

fn level_sets(path: &Path, s: &dyn StrainEnergy, l: &Landscape) -> anyhow::Result<()> {
    let wells: Vec<(f64, f64)> = l
        .wells
        .iter()
        .flat_map(|w| [(w.lambda1, w.lambda2), (w.lambda2, w.lambda1)])
        .collect();
    plane_level_sets(
        path,
        "Level sets of W(λ1, λ2) (colour: log10(W − min W + 1e-5)); wells in red",
        &|l1, l2| principal_energy(s, l1, l2),
        &wells,
    )
}

/// Supplementary Fig. S2c: the Gibbs free energy G = W(λ1, λ2) − S0 λ1 under the uniaxial
/// Maxwell stress S0 (`Landscape::uniaxial`), a compressive stress along direction 1 at which
/// W(λ, 1) − S0 λ has two minima of equal depth. Its local minima on the plotting grid are
/// marked; with the monostable density there are two, a densified and an undensified one.
fn gibbs_level_sets(path: &Path, s: &dyn StrainEnergy, stress: f64) -> anyhow::Result<()> {
    let gibbs = |l1: f64, l2: f64| principal_energy(s, l1, l2) - stress * l1;
    let minima = grid_minima(&gibbs);
    plane_level_sets(
        path,
        &format!("Gibbs energy W − S0 λ1, S0 = {stress:.4} (Maxwell stress); local minima in red"),
        &gibbs,
        &minima,
    )
}

/// Points of the `n` × `n` plotting grid below all eight neighbours: the local minima of `f`
/// to the grid's resolution.
fn grid_minima(f: &dyn Fn(f64, f64) -> f64) -> Vec<(f64, f64)> {
    let n = 300;
    let step = (PLANE.1 - PLANE.0) / (n - 1) as f64;
    let at = |i: usize| PLANE.0 + step * i as f64;
    let v: Vec<f64> = (0..n * n).map(|k| f(at(k / n), at(k % n))).collect();
    let mut minima = Vec::new();
    for i in 1..n - 1 {
        for j in 1..n - 1 {
            let c = v[i * n + j];
            let lower = (0..9)
                .filter(|&k| k != 4)
                .all(|k| c < v[(i + k / 3 - 1) * n + (j + k % 3 - 1)]);
            if c.is_finite() && lower {
                minima.push((at(i), at(j)));
            }
        }
    }
    minima
}

/// Colour map and 15 contours of `f` on the principal-stretch plane (log scale above its
/// minimum, so that shallow wells and the steep penalty both show), with `marks` in red.
fn plane_level_sets(
    path: &Path,
    title: &str,
    f: &dyn Fn(f64, f64) -> f64,
    marks: &[(f64, f64)],
) -> anyhow::Result<()> {
    let n = 300;
    let step = (PLANE.1 - PLANE.0) / (n - 1) as f64;
    let at = |i: usize| PLANE.0 + step * i as f64;
    let w: Vec<f64> = (0..n * n).map(|k| f(at(k / n), at(k % n))).collect();
    let w_min = w
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    let shift = 1e-5;
    let g: Vec<f64> = w.iter().map(|&v| (v - w_min + shift).log10()).collect();
    let (g_lo, g_hi) = g
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let g_hi = g_hi.min(g_lo + 8.0);
    let root = BitMapBackend::new(path, (820, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = plane_chart(&root, title)?;
    chart
        .draw_series((0..n - 1).flat_map(|i| {
            let g = &g;
            (0..n - 1).map(move |j| {
                let t = ((g[i * n + j] - g_lo) / (g_hi - g_lo)).clamp(0.0, 1.0);
                let c = ViridisRGB.get_color(t as f32);
                Rectangle::new([(at(i), at(j)), (at(i + 1), at(j + 1))], c.filled())
            })
        }))
        .map_err(plot_err)?;
    for k in 1..16 {
        let c = g_lo + (g_hi - g_lo) * k as f64 / 16.0;
        let segs = contour_segments(&g, n, &at, c);
        chart
            .draw_series(
                segs.into_iter()
                    .map(|s| PathElement::new(s, BLACK.mix(0.7))),
            )
            .map_err(plot_err)?;
    }
    chart
        .draw_series(marks.iter().map(|&p| Circle::new(p, 6, RED.filled())))
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

fn ellipticity(path: &Path, s: &dyn StrainEnergy, _l: &Landscape) -> anyhow::Result<()> {
    let n = 220;
    let step = (PLANE.1 - PLANE.0) / n as f64;
    let root = BitMapBackend::new(path, (820, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = plane_chart(
        &root,
        "Strong ellipticity (Knowles–Sternberg): holds in blue, fails in white",
    )?;
    let light_blue = RGBColor(150, 200, 240);
    chart
        .draw_series((0..n).flat_map(|i| {
            (0..n).filter_map(move |j| {
                let (x, y) = (PLANE.0 + step * i as f64, PLANE.0 + step * j as f64);
                let ok = knowles_sternberg(s, x + 0.5 * step, y + 0.5 * step)
                    .is_some_and(|k| k.is_elliptic());
                ok.then(|| Rectangle::new([(x, y), (x + step, y + step)], light_blue.filled()))
            })
        }))
        .map_err(plot_err)?;
    chart
        .draw_series(std::iter::once(Circle::new((1.0, 1.0), 5, BLACK.filled())))
        .map_err(plot_err)?
        .label("undeformed state")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
    legend(&mut chart, None)?;
    root.present().map_err(plot_err)
}

#[cfg(test)]
mod gibbs_tests {
    use super::*;
    use energy::{DensitySpec, FibreLawKind, Preset, landscape};

    fn density(preset: Preset) -> energy::Density {
        DensitySpec {
            preset,
            fibre_law: FibreLawKind::Paper,
            a: None,
            penalty_a: None,
            penalty_b: None,
            no_penalty: false,
            average_points: 256,
        }
        .build()
        .unwrap()
    }

    /// Supplementary Fig. S2b,c: the monostable W has one minimum, the undeformed state; under
    /// its Maxwell stress the Gibbs energy W − S0 λ1 has two, one densified and one not.
    #[test]
    fn the_monostable_gibbs_energy_at_the_maxwell_stress_is_a_double_well() {
        let d = density(Preset::Monostable);
        let s = d.energy.as_ref();
        let w = grid_minima(&|l1, l2| principal_energy(s, l1, l2));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!((w[0].0 - 1.0).abs() < 0.01 && (w[0].1 - 1.0).abs() < 0.01);
        let stress = landscape(&d, None)
            .unwrap()
            .uniaxial
            .maxwell
            .unwrap()
            .stress;
        assert!(stress < 0.0, "compressive: {stress}");
        let mut g = grid_minima(&|l1, l2| principal_energy(s, l1, l2) - stress * l1);
        g.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(g.len(), 2, "{g:?}");
        assert!(g[0].0 < 0.4 && g[1].0 > 0.7, "{g:?}");
        let depth = |p: (f64, f64)| principal_energy(s, p.0, p.1) - stress * p.0;
        // Equal depth in 1D along λ2 = 1; in the plane the lateral stretch relaxes too.
        let (a, b) = (depth(g[0]), depth(g[1]));
        eprintln!("S0 = {stress}: minima {g:?}, depths {a:.5} and {b:.5}");
        assert!((a - b).abs() < 0.2 * a.abs().max(b.abs()), "{a} {b}");
    }
}
