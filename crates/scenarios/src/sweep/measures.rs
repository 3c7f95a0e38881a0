//! What a sweep records of a solved point, as a list of [`Measure`]s: one cell each in
//! `sweep.csv`, written and read back by name.

use serde::{Deserialize, Serialize};

use crate::measure::Measure;
use crate::run::Run;

/// What a sweep records of a solved point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointMeasures {
    /// Deformed distance between centres 0 and 1 over the mean of the deformed radii they
    /// reach (each outline's mean distance from its centre); `None` with fewer than two
    /// particles.
    pub deformed_distance_radii: Option<f64>,
    pub tether: bool,
    pub tether_width: Option<f64>,
    /// Every pair joined by a tether.
    pub tethers: Vec<[usize; 2]>,
    /// The narrowest width of each of their tethers.
    pub tether_widths: Vec<([usize; 2], f64)>,
    pub densified_area_fraction: f64,
    pub max_density_ratio: f64,
    pub energy: f64,
    pub converged: bool,
    pub evaluations: usize,
    pub cells: usize,
}

impl PointMeasures {
    pub fn of(run: &Run) -> Self {
        let (sol, a) = (&run.solution, &run.analysis);
        let holes = &sol.scenario.geometry.holes;
        // The radii reached, not R_i − u_i: soft clusters (k small) stay up to a fifth wider.
        let deformed_distance_radii =
            (holes.len() >= 2 && a.centres.len() >= 2 && a.shapes.len() >= 2).then(|| {
                let (z0, z1) = (a.centres[0], a.centres[1]);
                let mean = 0.5 * (a.shapes[0].mean_radius + a.shapes[1].mean_radius);
                (z1[0] - z0[0]).hypot(z1[1] - z0[1]) / mean
            });
        Self {
            deformed_distance_radii,
            tether: a.tether,
            tether_width: a.tether_width,
            tethers: a.tethers.clone(),
            tether_widths: a
                .tether_table
                .iter()
                .filter(|r| r.present)
                .filter_map(|r| r.width.map(|w| (r.pair, w)))
                .collect(),
            densified_area_fraction: a.densified_area_fraction,
            max_density_ratio: a.max_density_ratio,
            energy: a.energy.total,
            converged: run.converged(),
            evaluations: run.evaluations(),
            cells: a.cells,
        }
    }
}

impl PointMeasures {
    /// The columns of `sweep.csv` after the swept fields, in order.
    pub const COLUMNS: [Measure; 11] = [
        Measure::DeformedDistanceRadii,
        Measure::Tether,
        Measure::TetherWidth,
        Measure::Tethers,
        Measure::TetherWidths,
        Measure::DensifiedAreaFraction,
        Measure::MaxDensityRatio,
        Measure::Energy,
        Measure::Converged,
        Measure::Evaluations,
        Measure::Cells,
    ];

    /// The measures a sweep's plot may put on an axis besides the swept fields.
    pub const PLOTTED: [Measure; 5] = [
        Measure::DeformedDistanceRadii,
        Measure::TetherWidth,
        Measure::DensifiedAreaFraction,
        Measure::MaxDensityRatio,
        Measure::Energy,
    ];

    /// The value of a [`Self::PLOTTED`] measure (`None` where it has none, or for any other).
    pub fn number(&self, m: Measure) -> Option<f64> {
        match m {
            Measure::DeformedDistanceRadii => self.deformed_distance_radii,
            Measure::TetherWidth => self.tether_width,
            Measure::DensifiedAreaFraction => Some(self.densified_area_fraction),
            Measure::MaxDensityRatio => Some(self.max_density_ratio),
            Measure::Energy => Some(self.energy),
            _ => None,
        }
    }

    /// The cell of a [`Self::COLUMNS`] measure: numbers in their shortest round-trip form,
    /// empty where there is none.
    pub fn cell(&self, m: Measure) -> String {
        let opt = |x: Option<f64>| x.map(energy::number).unwrap_or_default();
        match m {
            Measure::Tether => self.tether.to_string(),
            Measure::Converged => self.converged.to_string(),
            Measure::Evaluations => self.evaluations.to_string(),
            Measure::Cells => self.cells.to_string(),
            Measure::Tethers => pairs_cell(&self.tethers),
            Measure::TetherWidths => self
                .tether_widths
                .iter()
                .map(|([i, j], w)| format!("{i}-{j}:{}", energy::number(*w)))
                .collect::<Vec<_>>()
                .join(";"),
            other => opt(self.number(other)),
        }
    }

    /// Read back from the cells [`Self::cell`] wrote, `cell(m)` giving each column's;
    /// `None` if one does not parse.
    pub fn from_cells<'c>(cell: impl Fn(Measure) -> &'c str) -> Option<Self> {
        let number = |m| cell(m).parse::<f64>().ok();
        let optional = |m| match cell(m) {
            "" => Some(None),
            s => s.parse::<f64>().ok().map(Some),
        };
        Some(Self {
            deformed_distance_radii: optional(Measure::DeformedDistanceRadii)?,
            tether: cell(Measure::Tether).parse().ok()?,
            tether_width: optional(Measure::TetherWidth)?,
            tethers: parse_pairs(cell(Measure::Tethers))?,
            tether_widths: parse_list(cell(Measure::TetherWidths), |item| {
                let (pair, width) = item.split_once(':')?;
                Some((parse_pair(pair)?, width.parse().ok()?))
            })?,
            densified_area_fraction: number(Measure::DensifiedAreaFraction)?,
            max_density_ratio: number(Measure::MaxDensityRatio)?,
            energy: number(Measure::Energy)?,
            converged: cell(Measure::Converged).parse().ok()?,
            evaluations: cell(Measure::Evaluations).parse().ok()?,
            cells: cell(Measure::Cells).parse().ok()?,
        })
    }
}

/// Pairs as `i-j`, separated by `;` (empty for none).
pub fn pairs_cell(pairs: &[[usize; 2]]) -> String {
    pairs
        .iter()
        .map(|[i, j]| format!("{i}-{j}"))
        .collect::<Vec<_>>()
        .join(";")
}

fn parse_pair(s: &str) -> Option<[usize; 2]> {
    let (i, j) = s.split_once('-')?;
    Some([i.parse().ok()?, j.parse().ok()?])
}

fn parse_pairs(s: &str) -> Option<Vec<[usize; 2]>> {
    parse_list(s, parse_pair)
}

/// The `;`-separated items of a cell, each parsed; `None` if one does not parse.
fn parse_list<T>(s: &str, item: impl Fn(&str) -> Option<T>) -> Option<Vec<T>> {
    if s.is_empty() {
        return Some(Vec::new());
    }
    s.split(';').map(item).collect()
}
