//! PNG plots of refinement ladders: error against h with fitted slopes, and error against wall
//! time (the work–precision plot), one curve per ladder (degree, method, start); and uniform
//! against adaptive refinement, error against unknowns and against time.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use plotters::prelude::*;
use scenarios::adaptive::AdaptiveRun;
use scenarios::convergence::{Ladder, LevelStart};

use fem::Degree;
use scenarios::MethodName;

use super::report::{Reference, label};
use crate::files;
use crate::output::write_atomically;

const FONT: &str = "sans-serif";

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

/// One measured error series: (x, error) points of the levels below the finest.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
    /// Prolonged starts draw thin lines and open markers, so a cold ladder they repeat stays
    /// visible beneath them.
    prolonged: bool,
    /// Adaptive runs draw crosses.
    adaptive: bool,
}

/// Least-squares slope of log e against log x.
fn slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, e)| *x > 0.0 && *e > 0.0)
        .map(|(x, e)| (x.ln(), e.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The errors each panel shows: (title, error of a level), relative where the quantity has a
/// natural scale.
type Measure = (&'static str, fn(&Ladder, usize) -> f64);

const MEASURES: [Measure; 4] = [
    ("energy, relative error", |l, i| {
        let finest = l.levels.last().unwrap().quantities.energy.abs();
        l.levels[i].error_to_finest[0] / finest.max(f64::MIN_POSITIVE)
    }),
    ("displacement, L2 error", |l, i| l.levels[i].l2_to_finest),
    ("displacement, H1 error", |l, i| l.levels[i].h1_to_finest),
    ("densified area, absolute error", |l, i| {
        l.levels[i].error_to_finest[1]
    }),
];

fn series(ladders: &[Ladder], m: &Measure, x: fn(&Ladder, usize) -> f64) -> Vec<Series> {
    ladders
        .iter()
        .map(|l| {
            let n = l.levels.len();
            Series {
                label: label(l.spec_degree, l.spec_method, l.spec_start),
                points: (0..n - 1).map(|i| (x(l, i), (m.1)(l, i))).collect(),
                prolonged: l.spec_start == LevelStart::Prolonged,
                adaptive: false,
            }
        })
        .collect()
}

fn range(all: &[Series], pick: fn(&(f64, f64)) -> f64) -> Option<(f64, f64)> {
    let v: Vec<f64> = all
        .iter()
        .flat_map(|s| s.points.iter().map(pick))
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    if v.is_empty() {
        return None;
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    Some((lo / 1.5, hi * 1.5))
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    all: &[Series],
    with_slopes: bool,
) -> anyhow::Result<()> {
    // Errors fall with h towards the lower left, and with time or unknowns towards the lower
    // right: the legend goes in the other lower corner.
    let falling: usize = all
        .iter()
        .filter(|s| slope(&s.points).is_some_and(|p| p < 0.0))
        .count();
    let legend_at = if 2 * falling > all.len() {
        SeriesLabelPosition::LowerLeft
    } else {
        SeriesLabelPosition::LowerRight
    };
    let (Some(xr), Some(yr)) = (range(all, |p| p.0), range(all, |p| p.1)) else {
        area.titled(&format!("{title}: no nonzero error"), (FONT, 18))
            .map_err(err)?;
        return Ok(());
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| {
            if xr.1 > 1e3 {
                format!("{v:.0e}")
            } else {
                format!("{v:.2}")
            }
        })
        .label_style((FONT, 14))
        .draw()
        .map_err(err)?;
    for (k, s) in all.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, e)| *x > 0.0 && *e > 0.0)
            .collect();
        let name = match (with_slopes, slope(&pts)) {
            (true, Some(p)) => format!("{}: slope {p:.2}", s.label),
            _ => s.label.clone(),
        };
        let (width, marker) = if s.prolonged {
            (1, color.stroke_width(2))
        } else {
            (3, color.filled())
        };
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(width)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        if s.adaptive {
            chart
                .draw_series(pts.iter().map(|&p| Cross::new(p, 6, color.stroke_width(2))))
                .map_err(err)?;
        } else {
            let radius = if s.prolonged { 7 } else { 4 };
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, radius, marker)))
                .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(legend_at)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn sheet(
    path: &Path,
    ladders: &[Ladder],
    x_desc: &str,
    x: fn(&Ladder, usize) -> f64,
    with_slopes: bool,
) -> anyhow::Result<()> {
    write_atomically(path, |tmp| {
        let root = BitMapBackend::new(tmp, (1400, 1100)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((2, 2));
        for (area, m) in panels.iter().zip(MEASURES.iter()) {
            panel(
                area,
                m.0,
                x_desc,
                "error against the finest level",
                &series(ladders, m, x),
                with_slopes,
            )?;
        }
        root.present().map_err(err)
    })
}

/// Writes `error_vs_h.png` and `work_precision.png` into `dir`.
pub fn write_plots(dir: &Path, ladders: &[Ladder]) -> anyhow::Result<Vec<PathBuf>> {
    let h = dir.join(files::ERROR_VS_H_PNG);
    sheet(
        &h,
        ladders,
        "h (global mesh size)",
        |l, i| l.levels[i].h,
        true,
    )?;
    let w = dir.join(files::WORK_PRECISION_PNG);
    sheet(
        &w,
        ladders,
        "wall time of the level's solve (s)",
        |l, i| l.levels[i].wall_time_s,
        false,
    )?;
    Ok(vec![h, w])
}

/// Writes `adaptive.png` into `dir`: the relative energy error and the densified area's error
/// of every uniform ladder and adaptive run, against unknowns and against time, all measured
/// against the reference each adaptive run used (that of its degree and method). The time of
/// a cold uniform level is its own solve; that of a prolonged level or an adaptive cycle is
/// cumulative, since its start needs every coarser solve.
pub fn write_adaptive_plot(
    dir: &Path,
    ladders: &[Ladder],
    runs: &[(AdaptiveRun, Reference)],
) -> anyhow::Result<PathBuf> {
    type Pick = fn(f64, f64) -> f64;
    // (title, quantity index, error scaled by the reference)
    let measures: [(&str, usize, Pick); 2] = [
        ("energy, relative error", 0, |e, r| {
            e / r.abs().max(f64::MIN_POSITIVE)
        }),
        ("densified area, absolute error", 1, |e, _| e),
    ];
    let build = |k: usize, pick: Pick, by_time: bool| -> Vec<Series> {
        let mut out = Vec::new();
        for l in ladders {
            let Some((_, r)) = runs
                .iter()
                .find(|(a, _)| a.degree == l.spec_degree && a.method == l.spec_method)
            else {
                continue;
            };
            let prolonged = l.spec_start == LevelStart::Prolonged;
            let mut elapsed = 0.0;
            let points = l
                .levels
                .iter()
                .map(|v| {
                    elapsed += v.wall_time_s;
                    let x = if !by_time {
                        v.dofs as f64
                    } else if prolonged {
                        elapsed
                    } else {
                        v.wall_time_s
                    };
                    let e = (v.quantities.values()[k] - r.values[k]).abs();
                    (x, pick(e, r.values[k]))
                })
                .collect();
            out.push(Series {
                label: format!(
                    "{} uniform",
                    label(l.spec_degree, l.spec_method, l.spec_start)
                ),
                points,
                prolonged,
                adaptive: false,
            });
        }
        for (a, r) in runs {
            out.push(Series {
                label: format!(
                    "{} {} adaptive ({})",
                    Degree::name(a.degree),
                    MethodName::name(a.method),
                    a.marker.name()
                ),
                points: a
                    .cycles
                    .iter()
                    .map(|c| {
                        let x = if by_time {
                            c.cumulative_time_s
                        } else {
                            c.dofs as f64
                        };
                        let e = c.error_to_reference.map_or(f64::NAN, |e| e[k]);
                        (x, pick(e, r.values[k]))
                    })
                    .collect(),
                prolonged: false,
                adaptive: true,
            });
        }
        out
    };
    let path = dir.join(files::ADAPTIVE_PNG);
    let y_desc = "error against the reference";
    write_atomically(&path, |tmp| {
        let root = BitMapBackend::new(tmp, (1400, 1100)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((2, 2));
        for (row, &(title, k, pick)) in measures.iter().enumerate() {
            panel(
                &panels[2 * row],
                title,
                "unknowns",
                y_desc,
                &build(k, pick, false),
                true,
            )?;
            panel(
                &panels[2 * row + 1],
                title,
                "wall time (s; cumulative for prolonged and adaptive)",
                y_desc,
                &build(k, pick, true),
                false,
            )?;
        }
        root.present().map_err(err)
    })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::slope;

    #[test]
    fn the_slope_of_a_power_law_is_its_exponent() {
        let pts: Vec<(f64, f64)> = [1.0, 0.5, 0.25, 0.125]
            .iter()
            .map(|&h: &f64| (h, 3.0 * h.powf(2.5)))
            .collect();
        assert!((slope(&pts).unwrap() - 2.5).abs() < 1e-12);
        assert_eq!(slope(&pts[..1]), None);
    }
}
