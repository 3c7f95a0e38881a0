//! What a solved run measures, each measure once: the name its files give it, its unit, the
//! configuration it is measured in, and what it is. A view (the ladder's quantities, a sweep's
//! columns, the sweep plot's axes) is a list of [`Measure`]s and reads their names here.

use std::fmt;
use std::str::FromStr;

use fem::Frame;
use serde::{Deserialize, Serialize};

/// One scalar measure of a solved run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    Energy,
    DensifiedArea,
    DensifiedAreaFraction,
    Tether,
    TetherWidth,
    Tethers,
    TetherWidths,
    CentreDisplacement,
    DeformedDistanceRadii,
    MaxDensityRatio,
    MinJ,
    RadialBands,
    Converged,
    Evaluations,
    Cells,
}

/// Name, unit, frame and meaning of every measure, in [`Measure::ALL`]'s order.
const TABLE: [(Measure, &str, &str, Option<Frame>, &str); 15] = [
    (
        Measure::Energy,
        "energy",
        "energy",
        None,
        "Π at the final state (bulk, springs and G_ε)",
    ),
    (
        Measure::DensifiedArea,
        "densified_area",
        "length²",
        Some(Frame::Reference),
        "area of the cells with J below the densified threshold",
    ),
    (
        Measure::DensifiedAreaFraction,
        "densified_area_fraction",
        "fraction (0–1)",
        Some(Frame::Reference),
        "densified area over the matrix area",
    ),
    (
        Measure::Tether,
        "tether",
        "bool",
        Some(Frame::Reference),
        "particles 0 and 1 joined by a tether",
    ),
    (
        Measure::TetherWidth,
        "tether_width",
        "length",
        Some(Frame::Reference),
        "narrowest width of the tether between particles 0 and 1, measured across it; none without one",
    ),
    (
        Measure::Tethers,
        "tethers",
        "pairs",
        Some(Frame::Reference),
        "every pair of particles joined by a tether, as i-j, separated by ;",
    ),
    (
        Measure::TetherWidths,
        "tether_widths",
        "length",
        Some(Frame::Reference),
        "narrowest width of every pair's tether, as i-j:width, separated by ;",
    ),
    (
        Measure::CentreDisplacement,
        "centre_displacement",
        "length",
        None,
        "|z₀ − z̄₀|: how far particle 0's centre moved",
    ),
    (
        Measure::DeformedDistanceRadii,
        "deformed_distance_radii",
        "radii",
        Some(Frame::Deformed),
        "distance between centres 0 and 1 over the mean of the radii they reach (each outline's mean distance from its centre)",
    ),
    (
        Measure::MaxDensityRatio,
        "max_density_ratio",
        "—",
        None,
        "largest per-cell ρ/ρ0 = 1/J",
    ),
    (Measure::MinJ, "min_j", "—", None, "smallest per-cell J"),
    (
        Measure::RadialBands,
        "radial_bands",
        "count",
        Some(Frame::Reference),
        "radial bands on the circle r = 1.5 R about particle 0",
    ),
    (
        Measure::Converged,
        "converged",
        "bool",
        None,
        "every load step (and adaptive cycle) converged",
    ),
    (
        Measure::Evaluations,
        "evaluations",
        "count",
        None,
        "energy-and-gradient evaluations of the run",
    ),
    (
        Measure::Cells,
        "cells",
        "count",
        None,
        "triangles of the final mesh",
    ),
];

impl Measure {
    /// Every measure, in the table's order.
    pub const ALL: [Measure; TABLE.len()] = {
        let mut all = [Measure::Energy; TABLE.len()];
        let mut k = 0;
        while k < TABLE.len() {
            all[k] = TABLE[k].0;
            k += 1;
        }
        all
    };

    fn entry(
        self,
    ) -> &'static (
        Measure,
        &'static str,
        &'static str,
        Option<Frame>,
        &'static str,
    ) {
        &TABLE[self as usize]
    }

    /// The name in every file (a CSV column, a JSON key), as serde spells it.
    pub fn name(self) -> &'static str {
        self.entry().1
    }

    pub fn unit(self) -> &'static str {
        self.entry().2
    }

    /// The configuration it is measured in; `None` for a count, a flag, an energy or a
    /// ratio of the deformation itself.
    pub fn frame(self) -> Option<Frame> {
        self.entry().3
    }

    /// What it is, in a line.
    pub fn doc(self) -> &'static str {
        self.entry().4
    }
}

impl fmt::Display for Measure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Measure {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Measure::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("no measure is called \"{s}\""))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_the_order_of_all() {
        for (k, m) in Measure::ALL.into_iter().enumerate() {
            assert_eq!(TABLE[k].0, m);
            assert_eq!(m as usize, k);
            assert_eq!(m.name().parse::<Measure>(), Ok(m));
        }
        assert!("density".parse::<Measure>().is_err());
    }
}
