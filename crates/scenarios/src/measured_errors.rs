//! What refinement studies measured of the presets' discretisation errors, for a preset run
//! as it is (docs/convergence/README.md).

use crate::presets::preset;
use crate::scenario::Scenario;

/// The discretisation error of a preset, as a refinement ladder measured it at exactly the
/// preset's own discretisation (docs/convergence/README.md).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorEstimate {
    /// Relative error of the total energy.
    pub energy_relative: f64,
    /// Relative error of the densified area.
    pub densified_area_relative: f64,
    /// Absolute error of the tether width (reference lengths).
    pub tether_width: f64,
    /// Whether the ladder's differences were shrinking (the numbers estimate the error) or not
    /// (they are the distance to the finest level: a lower bound).
    pub converged: bool,
    /// How the numbers were obtained.
    pub basis: &'static str,
}

/// The measured error of `s` when it is a preset unchanged (any edit, a mesh scale included,
/// voids the measurement: `None`).
pub fn error_estimate(s: &Scenario) -> Option<ErrorEstimate> {
    if preset(&s.name).ok().as_ref() != Some(s) {
        return None;
    }
    match s.name.as_str() {
        // Cycle 0 of the converged tether-pair (docs/convergence/band-following-tether-pair,
        // its cycles.csv: the preset's own mesh, 21 757 cells, energy 0.810847, densified area
        // 3.928, tether width 0.4279) against its last cycle (115 515 cells: 0.805453, 6.551,
        // 0.4369), which its cycles estimate to be within 2.3e-4, 3.8 % and 3e-6.
        "tether-pair-fixed" => Some(ErrorEstimate {
            energy_relative: 6.7e-3,
            densified_area_relative: 0.40,
            tether_width: 0.009,
            converged: true,
            basis: "the converged tether-pair (docs/convergence/band-following-tether-pair): this mesh is its cycle 0; the numbers are its distance to the last cycle, which the cycles estimate within 2.3e-4 in energy, 3.8 % in densified area and 3e-6 in tether width",
        }),
        // Its last cycle (22 270 cells: energy 0.806794, densified area 5.881, tether width
        // 0.520) against the last of the adaptive run in docs/convergence/adaptive-tether-pair
        // (cycle 21, 78 641 cells: 0.805600, 6.423, 0.511); lower bounds too.
        "tether-pair-adaptive" => Some(ErrorEstimate {
            energy_relative: 1.5e-3,
            densified_area_relative: 0.085,
            tether_width: 0.009,
            converged: false,
            basis: "refinement studies (docs/convergence/README.md): distance of the preset's last cycle to the best-resolved state measured, the same adaptive refinement eight cycles further (78 641 cells); that state was still changing, so a lower bound",
        }),
        // Level 1 of the cold ladder in docs/convergence/tether-pair-0.02R (the preset's
        // sizes; 22 604 cells: energy 0.8217941, densified area 0.9808 reference units²,
        // tether width 0.9959) against its Richardson energy (0.8217353, order 2.2) and its
        // finest level (361 664 cells: 0.9847, 1.0039), plus the finest level's own last
        // difference (0.0037 in area, 0.002 in width), since area and width have no stable
        // order to extrapolate with.
        "tether-pair-0.02R" => Some(ErrorEstimate {
            energy_relative: 7.2e-5,
            densified_area_relative: 0.008,
            tether_width: 0.010,
            converged: true,
            basis: "refinement ladder (docs/convergence/README.md, tether-pair-0.02R): the preset's sizes against the Richardson extrapolation of the energy and the finest of four levels (361 664 cells) for area and width, the latter widened by that level's last difference; every difference shrank on the last three levels",
        }),
        // The load steps of each band-following run of docs/convergence/fig1d-epsilon-study
        // (the preset's own mesh and solver, before its first cycle) against its last cycle,
        // which the cycles estimate within 3e-5, 1.5e-5 and 4e-5 in energy: energy 4.2523182
        // against 4.2520432 (0.01 R), 4.3194647 against 4.3190967 (0.05 R), 4.5013013 against
        // 4.5001175 (0.1 R); densified area 10.040 against 10.162, 7.467 against 7.465, 6.511
        // against 6.509; tether width 2.0178 against 1.9801, 1.7984 against 1.7697, 1.5159
        // against 1.5131.
        "epsilon-pair-0.01R" => Some(band_following(6.5e-5, 0.012, 0.038, FIG1D)),
        "epsilon-pair-0.05R" => Some(band_following(8.5e-5, 0.0002, 0.029, FIG1D)),
        "epsilon-pair-0.1R" => Some(band_following(2.6e-4, 0.0003, 0.0028, FIG1D)),
        // The load steps of each band-following run of docs/convergence/gallery-errors (the
        // preset's own mesh and solver) against its last cycle (cycle 5, 6 and 6; 178 617,
        // 182 044 and 145 238 cells), which the cycles estimate within 7.8e-4, 7.3e-4 and
        // 2e-5 in energy and 4.1 %, 1.8 % and 0.05 % in densified area: energy 2.1079582
        // against 2.0975915, 1.0268477 against 1.0170930, 3.9837468 against 3.9825440;
        // densified area 20.18 against 23.50, 12.20 against 15.22, 6.447 against 6.587; tether
        // width 2.651 against 1.740, none (crack-pair's tether is split by the cut), 3.559
        // against 1.339. Those widths of the preset meshes were rays along the band near its
        // blunt end (the rule before the shortest-chord fix); measured across: 1.369 for
        // full-contact-pair against the same 1.740 (its converged run, rerun by the new rule,
        // is the same to the bit: its narrowest section was measured across already), and
        // 0.430 for epsilon-rectangle against 0.397 for the same case rerun until converged
        // by the new rule (102 905 cells, energy 3.9826584,
        // gallery-errors/epsilon-rectangle-rerun.summary.json).
        "full-contact-pair" => Some(band_following(4.9e-3, 0.14, 0.37, GALLERY)),
        "crack-pair" => Some(band_following(9.6e-3, 0.20, 0.0, GALLERY)),
        "epsilon-rectangle" => Some(band_following(3.0e-4, 0.021, 0.033, GALLERY)),
        _ => None,
    }
}

/// How the Fig. 1d presets' errors were measured.
const FIG1D: &str = "the ε-study (docs/convergence/fig1d-epsilon-study): this mesh is where the preset refined ahead of its bands starts; the numbers are its distance to the last cycle, which the cycles estimate within 5e-5 in energy, 0.3 % in densified area and 2 % in tether width";
/// How the other figure presets' errors were measured.
const GALLERY: &str = "docs/convergence/gallery-errors: this mesh is where the preset refined ahead of its bands starts; the numbers are its distance to the last cycle, which the cycles estimate within 8e-4 in energy and 4 % in densified area";

/// A preset's error as its band-following run measured it: the preset's own mesh (where that
/// run starts) against its last cycle, which converged by its estimate.
fn band_following(energy: f64, area: f64, width: f64, basis: &'static str) -> ErrorEstimate {
    ErrorEstimate {
        energy_relative: energy,
        densified_area_relative: area,
        tether_width: width,
        converged: true,
        basis,
    }
}
