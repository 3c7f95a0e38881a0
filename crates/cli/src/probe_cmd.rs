//! Sampling results at points and along lines: `ecm-remodel probe` on a finished run's `fields.h5`
//! (or a saved step's), and the scenario's own `probes`, written with the run's outputs:
//! `profile_N.csv`/`.png` per line (Fig. 6a,b: λ1 jumps across a tether's edge, λ2 does not)
//! and `points.csv` with `orientation.png`, the polar plots of the fibre orientation density
//! g(φ) at each point (Fig. 6e,g).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use fem::{Frame, Point};
use plotters::prelude::*;

use crate::input::numbers;
use crate::named::named;
use scenarios::{PointState, ProbeLine, Solution, line_points, probe, probe_with};

use crate::files;
use crate::input::InputError;
use crate::output::write_atomically;
use crate::run_dir::RunDir;

const FONT: &str = "sans-serif";

/// One sample of a profile: distance along the line, the query point, the state there.
type Row = (f64, Point, Option<PointState>);

/// Draws a probe's picture into the given path.
type Draw = Box<dyn Fn(&Path) -> anyhow::Result<()>>;

/// Polar plots drawn at most (every point is in the CSV).
const MAX_POLAR_PANELS: usize = 12;

#[derive(Debug, clap::Args)]
pub struct ProbeArgs {
    /// A run's output directory (its fields.h5 is read) or a fields.h5 file (for example a
    /// saved step's, steps/NNN/fields.h5).
    pub results: PathBuf,
    /// A point X,Y to sample (repeat for more).
    #[arg(long = "at", value_name = "X,Y", allow_hyphen_values = true, value_parser = parse_point, required_unless_present = "line", conflicts_with = "line")]
    pub at: Vec<Point>,
    /// A line from (X0, Y0) to (X1, Y1) to sample at --samples points.
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true, value_parser = parse_line)]
    pub line: Option<[Point; 2]>,
    /// Points along --line, ends included: 2 to 100000.
    #[arg(long, default_value_t = 201)]
    pub samples: usize,
    /// The configuration the coordinates are given in.
    #[arg(long, value_parser = named::<Frame>(), default_value = "reference")]
    pub frame: Frame,
    /// Write the CSV here instead of to standard output.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Also draw it (PNG): the profile along --line, or g(φ) at each --at point.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn parse_point(text: &str) -> Result<Point, String> {
    let v = numbers(text, 2, "a point X,Y of two finite numbers")?;
    Ok([v[0], v[1]])
}

fn parse_line(text: &str) -> Result<[Point; 2], String> {
    let v = numbers(text, 4, "a line X0,Y0,X1,Y1 of four finite numbers")?;
    if v[0] == v[2] && v[1] == v[3] {
        return Err(format!("`{text}`: the line's ends are the same point"));
    }
    Ok([[v[0], v[1]], [v[2], v[3]]])
}

pub fn run(a: &ProbeArgs) -> anyhow::Result<()> {
    if !(2..=scenarios::MAX_LINE_SAMPLES).contains(&a.samples) {
        return Err(InputError(format!(
            "--samples = {} is out of range: 2 to {}",
            a.samples,
            scenarios::MAX_LINE_SAMPLES
        ))
        .into());
    }
    if a.at.len() > 10_000 {
        return Err(InputError(format!("{} --at points: at most 10000", a.at.len())).into());
    }
    for path in a.plot.iter() {
        if path.extension().and_then(|e| e.to_str()) != Some("png") {
            return Err(InputError(format!(
                "--plot {} must end in .png: the plot is a PNG",
                path.display()
            ))
            .into());
        }
    }
    let h5 = if a.results.is_dir() {
        a.results.join(files::FIELDS_H5)
    } else {
        a.results.clone()
    };
    if !h5.is_file() {
        return Err(InputError(format!(
            "{}: no such results file; give a run's output directory or its fields.h5",
            h5.display()
        ))
        .into());
    }
    let stored = fem::io::read_fields(&h5)
        .map_err(|e| InputError(format!("{}: not a results file: {e}", h5.display())))?;
    let (space, u) = stored
        .space()
        .map_err(|e| InputError(format!("{}: {e}", h5.display())))?;
    let frame = a.frame;
    let (csv, draw): (String, Draw) = match a.line {
        Some([from, to]) => {
            let line = ProbeLine {
                from,
                to,
                samples: a.samples,
            };
            let sampler = fem::Sampler::new(&space, &u, frame)?;
            let rows = profile_rows(&sampler, &line);
            let title = line_title(&line, frame);
            (
                profile_csv(&rows),
                Box::new(move |p: &Path| profile_png(p, &title, &rows)),
            )
        }
        None => {
            let states = probe(&space, &u, frame, &a.at)?;
            let points = a.at.clone();
            (
                points_csv(&points, &states),
                Box::new(move |p: &Path| orientation_png(p, frame, &points, &states)),
            )
        }
    };
    match &a.out {
        Some(path) => write_atomically(path, |p| {
            std::fs::write(p, &csv).with_context(|| format!("cannot write {}", p.display()))
        })?,
        None => print!("{csv}"),
    }
    if let Some(path) = &a.plot {
        write_atomically(path, |p| draw(p))?;
    }
    Ok(())
}

/// What of the scenario's probes lies outside the matrix: lines wholly, and points.
#[derive(Debug, Default)]
pub struct ProbesOutside {
    pub lines: usize,
    pub points: usize,
}

/// The scenario's probes of the final state, written into the run's directory; what of them
/// fell outside the matrix, for a warning.
pub fn write_scenario_probes(dir: &RunDir, sol: &Solution) -> anyhow::Result<ProbesOutside> {
    let probes = &sol.scenario.probes;
    let mut outside = ProbesOutside::default();
    if probes.is_empty() {
        return Ok(outside);
    }
    let sampler = fem::Sampler::new(&sol.space, &sol.u, probes.frame)?;
    for (i, line) in probes.lines.iter().enumerate() {
        let rows = profile_rows(&sampler, line);
        if rows.iter().all(|r| r.2.is_none()) {
            outside.lines += 1;
        }
        write_atomically(&dir.file(&files::profile_file(i, "csv")), |p| {
            std::fs::write(p, profile_csv(&rows)).map_err(Into::into)
        })?;
        let title = line_title(line, probes.frame);
        write_atomically(&dir.file(&files::profile_file(i, "png")), |p| {
            profile_png(p, &title, &rows)
        })?;
    }
    if !probes.points.is_empty() {
        let states = probe_with(&sampler, &probes.points);
        outside.points = states.iter().filter(|s| s.is_none()).count();
        write_atomically(&dir.file(files::POINTS_CSV), |p| {
            std::fs::write(p, points_csv(&probes.points, &states)).map_err(Into::into)
        })?;
        write_atomically(&dir.file(files::ORIENTATION_PNG), |p| {
            orientation_png(p, probes.frame, &probes.points, &states)
        })?;
    }
    Ok(outside)
}

/// The samples of `line`: distance along it, the point, the state there.
fn profile_rows(sampler: &fem::Sampler, line: &ProbeLine) -> Vec<Row> {
    let points = line_points(line);
    let xs: Vec<Point> = points.iter().map(|p| p.1).collect();
    points
        .iter()
        .zip(probe_with(sampler, &xs))
        .map(|(&(s, x), st)| (s, x, st))
        .collect()
}

fn frame_name(frame: Frame) -> &'static str {
    match frame {
        Frame::Reference => "reference",
        Frame::Deformed => "deformed",
    }
}

/// A coordinate for a caption: three decimals, trailing zeros dropped.
fn short(x: f64) -> String {
    let t = format!("{x:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.into() }
}

fn line_title(line: &ProbeLine, frame: Frame) -> String {
    format!(
        "from ({}, {}) to ({}, {}), {} configuration",
        short(line.from[0]),
        short(line.from[1]),
        short(line.to[0]),
        short(line.to[1]),
        frame_name(frame)
    )
}

const STATE_COLUMNS: &str = "inside,ref_x,ref_y,def_x,def_y,u_x,u_y,det_F,density_ratio,lambda1,lambda2,lambda2_dir_x,lambda2_dir_y";

/// The state columns of one row: empty values (and inside = 0) where no cell holds the point.
fn state_fields(s: &Option<PointState>) -> String {
    match s {
        None => format!("0{}", ",".repeat(12)),
        Some(s) => format!(
            "1,{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}",
            s.reference[0],
            s.reference[1],
            s.deformed[0],
            s.deformed[1],
            s.displacement[0],
            s.displacement[1],
            s.det_f,
            s.density_ratio,
            s.lambda1,
            s.lambda2,
            s.lambda2_direction[0],
            s.lambda2_direction[1]
        ),
    }
}

fn profile_csv(rows: &[Row]) -> String {
    let mut t = format!("distance,x,y,{STATE_COLUMNS}\n");
    for (s, x, st) in rows {
        let _ = writeln!(
            t,
            "{s:.12e},{:.12e},{:.12e},{}",
            x[0],
            x[1],
            state_fields(st)
        );
    }
    t
}

fn points_csv(points: &[Point], states: &[Option<PointState>]) -> String {
    let mut t = format!("point,x,y,{STATE_COLUMNS}\n");
    for (i, (x, st)) in points.iter().zip(states).enumerate() {
        let _ = writeln!(t, "{i},{:.12e},{:.12e},{}", x[0], x[1], state_fields(st));
    }
    t
}

fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plotting failed: {e}")
}

/// Runs of consecutive samples inside the matrix, so that a profile crossing a particle
/// shows a gap instead of a line through it.
fn runs<T: Copy>(rows: &[Row], value: impl Fn(&PointState) -> T) -> Vec<Vec<(f64, T)>> {
    let mut out: Vec<Vec<(f64, T)>> = vec![Vec::new()];
    for (s, _, st) in rows {
        match st {
            Some(st) => out.last_mut().expect("never empty").push((*s, value(st))),
            None => {
                if !out.last().expect("never empty").is_empty() {
                    out.push(Vec::new());
                }
            }
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// Fig. 6a,b: the principal stretches (top) and the density ratio (bottom) along a line.
fn profile_png(path: &Path, title: &str, rows: &[Row]) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, (900, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(&format!("Profile {title}"), (FONT, 20))
        .map_err(plot_err)?;
    let (top, bottom) = root.split_vertically(430);
    let length = rows.last().map_or(1.0, |r| r.0).max(1e-12);
    let inside: Vec<&PointState> = rows.iter().filter_map(|r| r.2.as_ref()).collect();
    let lmax = inside
        .iter()
        .map(|s| s.lambda2)
        .fold(1.1f64, f64::max)
        .min(5.0);
    let rmax = inside
        .iter()
        .map(|s| s.density_ratio)
        .fold(1.5f64, f64::max)
        .min(20.0);
    let mut chart = ChartBuilder::on(&top)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..length, 0.0..1.05 * lmax)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("distance along the line")
        .y_desc("principal stretch")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for (which, colour, label) in [(0, RED, "λ1 (smallest)"), (1, BLUE, "λ2 (largest)")] {
        let mut first = true;
        for run in runs(rows, |s| if which == 0 { s.lambda1 } else { s.lambda2 }) {
            let series = chart
                .draw_series(LineSeries::new(run, colour.stroke_width(2)))
                .map_err(plot_err)?;
            if first {
                series.label(label).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(3))
                });
                first = false;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    let mut chart = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..length, 0.0..1.05 * rmax)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("distance along the line")
        .y_desc("density ratio ρ/ρ0")
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_err)?;
    for run in runs(rows, |s| s.density_ratio) {
        chart
            .draw_series(LineSeries::new(run, BLACK.stroke_width(2)))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Fig. 6e,g: g(φ) at each point as a polar curve in the deformed configuration's axes (a
/// circle where the fibres stay uniform, the dashed reference 1/2π), up to
/// [`MAX_POLAR_PANELS`] points.
fn orientation_png(
    path: &Path,
    frame: Frame,
    points: &[Point],
    states: &[Option<PointState>],
) -> anyhow::Result<()> {
    let n = points.len().clamp(1, MAX_POLAR_PANELS);
    let columns = n.min(3);
    let rows = n.div_ceil(columns);
    let panel = 380u32;
    let root = BitMapBackend::new(path, (columns as u32 * panel, rows as u32 * panel + 40))
        .into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .titled(
            &format!(
                "Fibre orientation density g(φ), points in the {} configuration",
                frame_name(frame)
            ),
            (FONT, 18),
        )
        .map_err(plot_err)?;
    let uniform = 1.0 / (2.0 * std::f64::consts::PI);
    for (k, area) in root.split_evenly((rows, columns)).iter().enumerate() {
        let (Some(x), Some(state)) = (points.get(k), states.get(k)) else {
            continue;
        };
        let caption = format!("point {k} ({}, {})", short(x[0]), short(x[1]));
        let Some(s) = state else {
            area.draw(&Text::new(
                format!("{caption}: outside the matrix"),
                (20, 40),
                (FONT, 15),
            ))
            .map_err(plot_err)?;
            continue;
        };
        let curve: Vec<(f64, f64)> = (0..=360)
            .map(|d| {
                let a = (d as f64).to_radians();
                let g = s.orientation_density(a);
                (g * a.cos(), g * a.sin())
            })
            .collect();
        let r = curve.iter().map(|p| p.0.hypot(p.1)).fold(uniform, f64::max) * 1.1;
        // A square panel, so that a circle stays one: the caption (about 20 px) and the
        // x labels take as much height as the y labels take width.
        let (w, h) = area.dim_in_pixel();
        let side = w.min(h);
        let area = area
            .clone()
            .shrink(((w - side) / 2, (h - side) / 2), (side, side));
        let mut chart = ChartBuilder::on(&area)
            .caption(
                format!("{caption}: λ1 {:.3}, λ2 {:.3}", s.lambda1, s.lambda2),
                (FONT, 14),
            )
            .margin(10)
            .x_label_area_size(25)
            .y_label_area_size(45)
            .build_cartesian_2d(-r..r, -r..r)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style((FONT, 11))
            .draw()
            .map_err(plot_err)?;
        let circle: Vec<(f64, f64)> = (0..=72)
            .map(|d| {
                let a = (5.0 * d as f64).to_radians();
                (uniform * a.cos(), uniform * a.sin())
            })
            .collect();
        chart
            .draw_series(DashedLineSeries::new(circle, 4, 4, BLACK.mix(0.5).into()))
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(curve, BLUE.stroke_width(2)))
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
