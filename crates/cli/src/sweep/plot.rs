//! The end of a sweep: the separatrix (each flag change along a line of the refinement axis,
//! `separatrix.csv`), the flags that change between series (for example between two mesh
//! scales: the points that flip under refinement), `summary.json`, and the map plot `map.png`:
//! points coloured tether / no tether, the separatrix drawn through the brackets' midpoints,
//! one panel per series.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::anyhow;
use plotters::prelude::*;
use scenarios::sweep::{Point, Transition, transitions};
use serde::Serialize;

use crate::plot::PlaneChart;

use super::context::Context;
use super::row::Row;
use super::store::Store;
use crate::files;
use crate::output::write_atomically;

const FONT: &str = "sans-serif";
/// The colour of the map's tether points and of its separatrix.
const BLUE_SERIES: RGBColor = RGBColor(31, 90, 200);

/// What the map's axes show and how its points split into panels.
struct Layout {
    x: String,
    y: String,
    /// Fields that pick a panel (neither an axis of the plot nor the line's own).
    series: Vec<usize>,
}

fn layout(ctx: &Context) -> Option<Layout> {
    let f = &ctx.spec.fields;
    let (x, y) = match &ctx.spec.plot {
        Some(p) => (p.x.clone(), p.y.clone()),
        None => {
            let y = match &ctx.spec.refine {
                Some(r) => r.axis.clone(),
                None if f.iter().any(|n| n == "contraction") => "contraction".to_string(),
                None => f.first()?.clone(),
            };
            let x = if y != "centre_distance" && f.iter().any(|n| n == "centre_distance") {
                "deformed_distance_radii".to_string()
            } else {
                f.iter().find(|n| **n != y)?.clone()
            };
            (x, y)
        }
    };
    let series = (0..f.len())
        .filter(|&i| {
            let n = &f[i];
            *n != x
                && *n != y
                && !(x == "deformed_distance_radii" && n == "centre_distance")
                && !(y == "deformed_distance_radii" && n == "centre_distance")
        })
        .collect();
    Some(Layout { x, y, series })
}

/// A plotted coordinate of a row: an axis's value or a measured column.
fn coordinate(ctx: &Context, row: &Row, name: &str) -> Option<f64> {
    if let Some(i) = ctx.spec.fields.iter().position(|f| f == name) {
        return row.key[i].parse().ok();
    }
    let m = row.measures.as_ref()?;
    m.number(name.parse().ok()?)
}

#[derive(Serialize)]
struct SeparatrixPoint {
    /// The line: values of the fields other than the refinement axis.
    line: BTreeMap<String, String>,
    below: f64,
    above: f64,
    /// The bracket's midpoint on the refinement axis.
    onset: f64,
    /// The flag on the side of `above` (true: a tether above the separatrix).
    tether_above: bool,
    /// The plot's x at the onset: the mean of the two points'.
    x: Option<f64>,
}

#[derive(Serialize)]
struct Flips {
    field: String,
    from: String,
    to: String,
    compared: usize,
    flipped: usize,
    /// The points (other fields) whose flag differs.
    points: Vec<BTreeMap<String, String>>,
}

#[derive(Serialize)]
struct SweepSummary<'a> {
    name: &'a str,
    points: usize,
    failed: usize,
    tethers: usize,
    separatrix: Vec<SeparatrixPoint>,
    /// Lines with more than one flag change (not monotone along the refinement axis).
    lines_with_several_changes: usize,
    flips: Vec<Flips>,
}

/// `rows`: the sweep's rows in order, as [`Store::finish`] wrote them.
pub fn finish(ctx: &Context, rows: &[&Row], store: &Store, quiet: bool) -> anyhow::Result<()> {
    let fields = &ctx.spec.fields;
    let solved = store.solved();
    let solved_rows: Vec<&Row> = solved.iter().map(|(p, _)| &store.rows[&p.key()]).collect();
    let layout = layout(ctx);
    let ts = transitions(&ctx.spec, &solved);
    let k = ctx.spec.refine_index();
    let line_map = |t: &Transition| -> BTreeMap<String, String> {
        let others = (0..fields.len()).filter(|&i| Some(i) != k);
        others
            .zip(&t.line)
            .map(|(i, v)| (fields[i].clone(), v.clone()))
            .collect()
    };
    let separatrix: Vec<SeparatrixPoint> = ts
        .iter()
        .map(|t| {
            let x = layout.as_ref().and_then(|l| {
                let a = coordinate(ctx, solved_rows[t.points[0]], &l.x)?;
                let b = coordinate(ctx, solved_rows[t.points[1]], &l.x)?;
                Some(0.5 * (a + b))
            });
            SeparatrixPoint {
                line: line_map(t),
                below: t.below,
                above: t.above,
                onset: 0.5 * (t.below + t.above),
                tether_above: !t.flag_below,
                x,
            }
        })
        .collect();
    let mut per_line: BTreeMap<Vec<String>, usize> = BTreeMap::new();
    for t in &ts {
        *per_line.entry(t.line.clone()).or_default() += 1;
    }
    let several = per_line.values().filter(|&&n| n > 1).count();
    let flips = layout
        .as_ref()
        .map_or_else(Vec::new, |l| flips(ctx, l, &solved));
    let summary = SweepSummary {
        name: &ctx.spec.name,
        points: rows.len(),
        failed: rows.iter().filter(|r| r.measures.is_none()).count(),
        tethers: solved.iter().filter(|(_, t)| *t).count(),
        separatrix,
        lines_with_several_changes: several,
        flips,
    };
    write_atomically(&ctx.out.join(files::SUMMARY_JSON), |p| {
        std::fs::write(p, serde_json::to_string_pretty(&summary)? + "\n").map_err(Into::into)
    })?;
    if k.is_some() {
        let mut text = String::new();
        let others: Vec<&String> = (0..fields.len())
            .filter(|&i| Some(i) != k)
            .map(|i| &fields[i])
            .collect();
        for f in &others {
            text.push_str(f);
            text.push(',');
        }
        text.push_str("below,above,onset,tether_above,x\n");
        for s in &summary.separatrix {
            for f in &others {
                text.push_str(&s.line[*f]);
                text.push(',');
            }
            text.push_str(&format!(
                "{},{},{},{},{}\n",
                energy::number(s.below),
                energy::number(s.above),
                energy::number(s.onset),
                s.tether_above,
                s.x.map(energy::number).unwrap_or_default()
            ));
        }
        write_atomically(&ctx.out.join(files::SEPARATRIX_CSV), |p| {
            std::fs::write(p, &text).map_err(Into::into)
        })?;
    }
    if let Some(l) = &layout {
        write_atomically(&ctx.out.join(files::MAP_PNG), |p| {
            map_png(p, ctx, l, &solved, &solved_rows, &summary.separatrix)
        })?;
    }
    if !quiet {
        if k.is_some() {
            eprintln!(
                "separatrix: {} flag changes on {} lines ({} lines change more than once); separatrix.csv",
                summary.separatrix.len(),
                per_line.len(),
                several
            );
        }
        for f in &summary.flips {
            eprintln!(
                "{} {} -> {}: {} of {} common points change their tether flag",
                f.field, f.from, f.to, f.flipped, f.compared
            );
        }
    }
    Ok(())
}

/// For each series field, between consecutive values: the points equal in every other field
/// whose flags differ.
fn flips(ctx: &Context, l: &Layout, solved: &[(Point, bool)]) -> Vec<Flips> {
    let fields = &ctx.spec.fields;
    let mut out = Vec::new();
    for &s in &l.series {
        let mut values: Vec<String> = Vec::new();
        for (p, _) in solved {
            let v = p.key()[s].clone();
            if !values.contains(&v) {
                values.push(v);
            }
        }
        for pair in values.windows(2) {
            let rest = |p: &Point| {
                let mut k = p.key();
                k.remove(s);
                k
            };
            let at = |v: &str| -> BTreeMap<Vec<String>, bool> {
                solved
                    .iter()
                    .filter(|(p, _)| p.key()[s] == v)
                    .map(|(p, t)| (rest(p), *t))
                    .collect()
            };
            let (a, b) = (at(&pair[0]), at(&pair[1]));
            let mut compared = 0;
            let mut points = Vec::new();
            for (key, ta) in &a {
                if let Some(tb) = b.get(key) {
                    compared += 1;
                    if ta != tb {
                        let names = (0..fields.len())
                            .filter(|&i| i != s)
                            .map(|i| fields[i].clone());
                        points.push(names.zip(key.iter().cloned()).collect());
                    }
                }
            }
            out.push(Flips {
                field: fields[s].clone(),
                from: pair[0].clone(),
                to: pair[1].clone(),
                compared,
                flipped: points.len(),
                points,
            });
        }
    }
    out
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

fn axis_label(name: &str) -> String {
    match name {
        "deformed_distance_radii" => "deformed centre distance (deformed radii)".into(),
        "contraction" => "contraction (% decrease of the particle radius)".into(),
        "centre_distance" => "reference centre distance".into(),
        other => other.to_string(),
    }
}

fn map_png(
    path: &Path,
    ctx: &Context,
    l: &Layout,
    solved: &[(Point, bool)],
    rows: &[&Row],
    separatrix: &[SeparatrixPoint],
) -> anyhow::Result<()> {
    let fields = &ctx.spec.fields;
    let series_of =
        |p: &Point| -> Vec<String> { l.series.iter().map(|&i| p.key()[i].clone()).collect() };
    let mut panels: Vec<Vec<String>> = Vec::new();
    for (p, _) in solved {
        let s = series_of(p);
        if !panels.contains(&s) {
            panels.push(s);
        }
    }
    panels.truncate(6);
    if panels.is_empty() {
        panels.push(Vec::new());
    }
    let pts: Vec<(f64, f64, bool, Vec<String>)> = solved
        .iter()
        .zip(rows)
        .filter_map(|((p, t), r)| {
            Some((
                coordinate(ctx, r, &l.x)?,
                coordinate(ctx, r, &l.y)?,
                *t,
                series_of(p),
            ))
        })
        .collect();
    let span = |v: Vec<f64>| -> (f64, f64) {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let pad = 0.05 * (hi - lo).max(1e-9 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let (x0, x1) = span(pts.iter().map(|p| p.0).collect());
    let (y0, y1) = span(pts.iter().map(|p| p.1).collect());
    let n = panels.len() as u32;
    let root = BitMapBackend::new(path, (640 * n, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((1, n as usize));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let title = if l.series.is_empty() {
            format!("{}: tether (blue) or none (red)", ctx.spec.name)
        } else {
            let names: Vec<String> = l
                .series
                .iter()
                .zip(panel)
                .map(|(&i, v)| format!("{} = {v}", fields[i]))
                .collect();
            format!("{}: {}", ctx.spec.name, names.join(", "))
        };
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FONT, 18))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(axis_label(&l.x))
            .y_desc(axis_label(&l.y))
            .label_style((FONT, 13))
            .draw()
            .map_err(err)?;
        let blue = BLUE_SERIES;
        let red = RGBColor(210, 50, 40);
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.3 == *panel && p.2)
                    .map(|p| Circle::new((p.0, p.1), 5, blue.filled())),
            )
            .map_err(err)?
            .label("tether")
            .legend(move |(x, y)| Circle::new((x, y), 5, blue.filled()));
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.3 == *panel && !p.2)
                    .map(|p| Cross::new((p.0, p.1), 5, red.stroke_width(2))),
            )
            .map_err(err)?
            .label("no tether")
            .legend(move |(x, y)| Cross::new((x, y), 5, red.stroke_width(2)));
        draw_separatrix(&mut chart, ctx, l, panel, separatrix)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The separatrix of one panel of the map (the series values `panel`): the brackets'
/// midpoints, in order along x, where the map's y axis is the refined one.
fn draw_separatrix(
    chart: &mut PlaneChart,
    ctx: &Context,
    l: &Layout,
    panel: &[String],
    separatrix: &[SeparatrixPoint],
) -> anyhow::Result<()> {
    let fields = &ctx.spec.fields;
    let blue = BLUE_SERIES;
    let mut curve: Vec<(f64, f64)> = separatrix
        .iter()
        .filter(|s| {
            l.series
                .iter()
                .zip(panel)
                .all(|(&i, v)| s.line.get(&fields[i]) == Some(v))
        })
        .filter_map(|s| s.x.map(|x| (x, s.onset)))
        .collect();
    if l.y
        == ctx
            .spec
            .refine
            .as_ref()
            .map_or(String::new(), |r| r.axis.clone())
        && !curve.is_empty()
    {
        curve.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(curve.clone(), blue.stroke_width(2)))
            .map_err(err)?
            .label("separatrix (bracket midpoints)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x - 10, y), (x + 10, y)], blue.stroke_width(2))
            });
        chart
            .draw_series(
                curve
                    .iter()
                    .map(|&(x, y)| Circle::new((x, y), 3, BLACK.filled())),
            )
            .map_err(err)?;
    }
    Ok(())
}
