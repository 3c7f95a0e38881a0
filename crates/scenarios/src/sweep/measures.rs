//! What a sweep records of a solved point, as a list of [`Measure`]s: one cell each in
//! `sweep.csv`, written and read back by name.

use serde::{Deserialize, Serialize};

use crate::measure::Measure;
use crate::run::Run;

/// What a sweep records of a solved point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointMeasures {
    /// Deformed distance between centres 0 and 1 over their mean deformed radius (R − u0);
    /// `None` with fewer than two particles.
    pub deformed_distance_radii: Option<f64>,
    pub tether: bool,
    pub tether_width: Option<f64>,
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
        // Each particle's contraction at the last load step (a reverse leg ends below the
        // full one): its deformed radius is R_i − u_i.
        let path = crate::solve::load_path(&sol.scenario);
        let last = path.last().cloned().unwrap_or_default();
        let deformed_distance_radii = (holes.len() >= 2 && a.centres.len() >= 2 && last.len() >= 2)
            .then(|| {
                let (z0, z1) = (a.centres[0], a.centres[1]);
                let radius = |i: usize| holes[i].radius - last[i];
                (z1[0] - z0[0]).hypot(z1[1] - z0[1]) / (0.5 * (radius(0) + radius(1)))
            });
        Self {
            deformed_distance_radii,
            tether: a.tether,
            tether_width: a.tether_width,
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
    pub const COLUMNS: [Measure; 9] = [
        Measure::DeformedDistanceRadii,
        Measure::Tether,
        Measure::TetherWidth,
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
            densified_area_fraction: number(Measure::DensifiedAreaFraction)?,
            max_density_ratio: number(Measure::MaxDensityRatio)?,
            energy: number(Measure::Energy)?,
            converged: cell(Measure::Converged).parse().ok()?,
            evaluations: cell(Measure::Evaluations).parse().ok()?,
            cells: cell(Measure::Cells).parse().ok()?,
        })
    }
}
