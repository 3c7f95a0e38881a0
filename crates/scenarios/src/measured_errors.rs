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
        // Level 1 of the cold ladder in docs/convergence/tether-pair (the preset's sizes) against
        // the best state measured, the last cycle of the adaptive run in
        // docs/convergence/adaptive-tether-pair (78 641 cells): energy 0.810902 against
        // 0.805600, densified area 4.04 against 6.42, tether width 0.485 against 0.511. That
        // run was still changing (energy -8.7e-5 and area +0.8 % in its last cycle), so these
        // are lower bounds.
        "tether-pair" => Some(ErrorEstimate {
            energy_relative: 6.6e-3,
            densified_area_relative: 0.37,
            tether_width: 0.026,
            converged: false,
            basis: "refinement studies (docs/convergence/README.md): distance of the preset's sizes to the best-resolved state measured, an adaptive mesh of 78 641 cells; that state was still changing, so a lower bound",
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
        _ => None,
    }
}
