//! The ladders' and adaptive runs' text: their CSV rows, the reference an adaptive run is
//! measured against, the labels and the report of observed orders.

use fem::Degree;
use scenarios::adaptive::{AdaptiveRun, Marker};
use scenarios::convergence::{Ladder, Level, LevelStart};
use scenarios::{MethodName, QUANTITIES, Quantities};

use crate::files;

/// The values an adaptive run is measured against: per quantity, the uniform ladder's stable
/// Richardson value where there is one, else its finest level.
pub struct Reference {
    pub values: [f64; QUANTITIES],
    pub basis: [&'static str; QUANTITIES],
    /// The cells of the uniform ladder's finest level: the adaptive run's budget.
    pub max_cells: usize,
    pub start: LevelStart,
}

impl Reference {
    /// From the first ladder of `degree` and `method` (the cold one when both ran).
    pub(super) fn of(ladders: &[Ladder], degree: Degree, method: MethodName) -> Option<Self> {
        let ladder = ladders
            .iter()
            .find(|l| l.spec_degree == degree && l.spec_method == method)?;
        let finest = ladder.levels.last()?;
        let mut values = finest.quantities.values();
        let mut basis = ["finest uniform level"; QUANTITIES];
        for (k, name) in Quantities::MEASURES.map(|m| m.name()).iter().enumerate() {
            if let Some(e) = ladder
                .extrapolations
                .iter()
                .find(|e| e.quantity == *name && e.stable)
            {
                values[k] = e.value;
                basis[k] = "richardson";
            }
        }
        Some(Self {
            values,
            basis,
            max_cells: finest.cells,
            start: ladder.spec_start,
        })
    }
}

/// One row per cycle of every adaptive run, with each quantity, its reference and its error.
pub(super) fn adaptive_csv(
    runs: &[(AdaptiveRun, Reference)],
    fraction: f64,
    tolerance: f64,
) -> String {
    let mut header: Vec<String> = [
        "marker",
        "marking_fraction",
        "cycle",
        "cells",
        "curved_cells",
        "dofs",
        "h_min",
        "h_max",
        "min_angle_deg",
        "degree",
        "method",
        "tolerance",
        "wall_time_s",
        "cumulative_time_s",
        "evaluations",
        "converged",
        "jump_estimate",
        "marked",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    for q in Quantities::MEASURES.map(|m| m.name()) {
        header.push(q.to_string());
        header.push(format!("{q}_reference"));
        header.push(format!("{q}_error"));
    }
    let mut text = header.join(",") + "\n";
    for (run, reference) in runs {
        for c in &run.cycles {
            let mut r = vec![
                run.marker.name().to_string(),
                match run.marker {
                    Marker::GradientJump { .. } => fmt(fraction),
                    Marker::PhaseInterface | Marker::Bands { .. } => String::new(),
                },
                c.cycle.to_string(),
                c.cells.to_string(),
                c.curved_cells.to_string(),
                c.dofs.to_string(),
                fmt(c.h_min),
                fmt(c.h_max),
                format!("{:.2}", c.min_angle_deg),
                Degree::name(run.degree).into(),
                MethodName::name(run.method).into(),
                fmt(tolerance),
                format!("{:.3}", c.wall_time_s),
                format!("{:.3}", c.cumulative_time_s),
                c.evaluations.to_string(),
                c.converged.to_string(),
                fmt(c.jump_estimate),
                c.marked.to_string(),
            ];
            let values = c.quantities.values();
            let errors = c.error_to_reference.unwrap_or([f64::NAN; QUANTITIES]);
            for k in 0..QUANTITIES {
                r.push(fmt(values[k]));
                r.push(fmt(reference.values[k]));
                r.push(fmt(errors[k]));
            }
            text += &r.join(",");
            text += "\n";
        }
    }
    text
}

pub fn label(degree: Degree, method: MethodName, start: LevelStart) -> String {
    format!(
        "{} {} {}",
        Degree::name(degree),
        MethodName::name(method),
        start.name()
    )
}

/// The table of the levels finished so far, rewritten after each level and removed once
/// `convergence.csv` is written.
pub(super) const PARTIAL_CSV: &str = files::LEVELS_SO_FAR_CSV;

/// The leading columns of [`csv_text`] and each quantity's value, without errors.
pub(super) fn partial_text(levels: &[Level]) -> String {
    let mut text = csv_header()[..15].join(",");
    for q in Quantities::MEASURES.map(|m| m.name()) {
        text += &format!(",{q}");
    }
    text += "\n";
    for l in levels {
        let mut r = row(l)[..15].to_vec();
        r.extend(l.quantities.values().iter().map(|&v| fmt(v)));
        text += &r.join(",");
        text += "\n";
    }
    text
}

fn fmt(v: f64) -> String {
    format!("{v:.12e}")
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), fmt)
}

/// One row per level of every ladder; empty cells where a value does not exist (differences
/// on the finest level, extrapolated errors where the extrapolation is not stable).
pub(super) fn csv_text(ladders: &[Ladder]) -> String {
    let mut text = csv_header().join(",") + "\n";
    for ladder in ladders {
        for l in &ladder.levels {
            text += &row(l).join(",");
            text += "\n";
        }
    }
    text
}

fn csv_header() -> Vec<String> {
    let mut header = vec![
        "level",
        "h",
        "h_finest",
        "cells",
        "curved_cells",
        "dofs",
        "degree",
        "quadrature_degree",
        "geometry_order",
        "method",
        "start",
        "tolerance",
        "wall_time_s",
        "evaluations",
        "converged",
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    for q in Quantities::MEASURES.map(|m| m.name()) {
        header.push(q.to_string());
        header.push(format!("{q}_error"));
        header.push(format!("{q}_difference"));
        header.push(format!("{q}_error_extrapolated"));
    }
    for n in ["l2", "h1"] {
        header.push(format!("{n}_error"));
        header.push(format!("{n}_difference"));
    }
    header
}

fn row(l: &Level) -> Vec<String> {
    let mut r = vec![
        l.level.to_string(),
        fmt(l.h),
        fmt(l.h_finest),
        l.cells.to_string(),
        l.curved_cells.to_string(),
        l.dofs.to_string(),
        Degree::name(l.degree).into(),
        l.quadrature_degree.to_string(),
        l.geometry_order.to_string(),
        MethodName::name(l.method).into(),
        l.start.name().into(),
        fmt(l.tolerance),
        format!("{:.3}", l.wall_time_s),
        l.evaluations.to_string(),
        l.converged.to_string(),
    ];
    let values = l.quantities.values();
    for k in 0..QUANTITIES {
        r.push(fmt(values[k]));
        r.push(fmt(l.error_to_finest[k]));
        r.push(opt(l.difference_to_next.map(|d| d[k])));
        r.push(opt(l.error_to_extrapolation[k]));
    }
    r.push(fmt(l.l2_to_finest));
    r.push(opt(l.l2_to_next));
    r.push(fmt(l.h1_to_finest));
    r.push(opt(l.h1_to_next));
    r
}

/// The observed orders of one ladder, as printed at the end.
pub(super) fn orders_report(l: &Ladder) -> String {
    let mut text = format!(
        "{}: observed orders between consecutive levels (log2 of successive differences)",
        label(l.spec_degree, l.spec_method, l.spec_start)
    );
    for o in &l.orders {
        let list: Vec<String> = o
            .orders
            .iter()
            .map(|v| v.map_or("-".into(), |v| format!("{v:.2}")))
            .collect();
        text += &format!("\n  {:20} {}", o.quantity, list.join(" "));
    }
    for e in &l.extrapolations {
        text += &format!(
            "\n  Richardson {:20} order {:.2}{}: {:.10e}, finest level off by {:.2e}",
            e.quantity,
            e.order,
            if e.stable {
                ""
            } else {
                " (not stable: unused)"
            },
            e.value,
            e.finest_error
        );
    }
    text
}

/// What an adaptive run prints when it ends: its cycles and relative energy errors, and a
/// warning when cycles go below a reference that is only the finest uniform level.
pub(super) fn adaptive_report(label: &str, run: &AdaptiveRun, reference: &Reference) -> String {
    let mut text = format!(
        "{label}: {} cycles, stopped by {}; relative energy error {}\n",
        run.cycles.len(),
        run.stopped_by,
        run.cycles
            .iter()
            .map(|c| format!(
                "{:.2e}",
                c.error_to_reference.unwrap()[0] / reference.values[0].abs()
            ))
            .collect::<Vec<_>>()
            .join(" ")
    );
    // A minimiser on a finer space reaches a lower energy: an adaptive energy below a
    // reference that is only the finest uniform level says that level is not converged.
    let below: Vec<String> = run
        .cycles
        .iter()
        .filter(|c| c.quantities.energy < reference.values[0])
        .map(|c| c.cycle.to_string())
        .collect();
    if !below.is_empty() && reference.basis[0] != "richardson" {
        text.push_str(&format!(
            "{label}: cycles {} reach a lower energy than the reference (the finest uniform level, {:.10e}): the reference is not converged, and their energy errors are distances to it\n",
            below.join(", "),
            reference.values[0]
        ));
    }
    text
}

/// `adaptive.json`: per run, the run and what it was measured against.
pub(super) fn adaptive_json(runs: &[(AdaptiveRun, Reference)]) -> Vec<serde_json::Value> {
    runs.iter()
        .map(|(run, r)| {
            serde_json::json!({
                "run": run,
                "reference": r.values,
                "reference_basis": r.basis,
                "reference_ladder": label(run.degree, run.method, r.start),
            })
        })
        .collect()
}
