//! The name of every file the commands write, in one place: a run's directory, a sweep's, a
//! ladder's and the energy plots. What each holds is in docs/guide/outputs.md.

/// The fields of a state, as `FIELDS.h5` and `FIELDS.xdmf` (`fem::io::write_fields` takes the
/// stem).
pub const FIELDS: &str = "fields";
pub const FIELDS_H5: &str = "fields.h5";
pub const FIELDS_XDMF: &str = "fields.xdmf";
pub const DENSITY_PNG: &str = "density.png";
pub const HISTORY_CSV: &str = "history.csv";
pub const SCENARIO_TOML: &str = "scenario.toml";
pub const SUMMARY_JSON: &str = "summary.json";
pub const STEPS_CSV: &str = "steps.csv";
pub const CENTRES_CSV: &str = "centres.csv";
/// Every pair of particles' tether at every load step (two or more particles).
pub const TETHERS_CSV: &str = "tethers.csv";
/// Every radial band about every particle at every load step: where it starts, its length.
pub const RADIAL_BANDS_CSV: &str = "radial_bands.csv";
pub const CENTRES_PNG: &str = "centres.png";
/// The directory of every step's fields (`loading.save_steps`): `steps/NNN/fields.{h5,xdmf}`.
pub const RUN_STEPS_DIR: &str = "steps";
/// The directory of every adaptive cycle's fields but the last's (`loading.save_steps` with
/// `discretisation.adaptive_cycles`): `cycles/NNN/fields.{h5,xdmf}`, each on its own mesh.
pub const RUN_CYCLES_DIR: &str = "cycles";
/// The scenario's probe points and their fibre orientation densities.
pub const POINTS_CSV: &str = "points.csv";
pub const ORIENTATION_PNG: &str = "orientation.png";

/// The profile along the scenario's probe line `index`: `profile_N.csv`, and `.png`.
pub fn profile_file(index: usize, extension: &str) -> String {
    format!("profile_{index}.{extension}")
}

/// The mark of a run's directory: only a directory that holds it (and only a run's files) is
/// ever replaced, so a directory of the user's that happens to hold a `summary.json` is not.
pub const RUN_MARKER: &str = ".ecm-remodel-run";
/// A running run's lock, with its process id, in its staging directory.
pub const RUN_LOCK: &str = "run.lock";
pub const CHECKPOINT_JSON: &str = "checkpoint.json";

/// The files a run writes besides the probes' ([`is_probe_file`]) and the steps' directory; a
/// directory holding anything else is not a run's and is never replaced.
pub const RUN_FILES: [&str; 12] = [
    RUN_MARKER,
    FIELDS_H5,
    FIELDS_XDMF,
    DENSITY_PNG,
    HISTORY_CSV,
    SCENARIO_TOML,
    SUMMARY_JSON,
    STEPS_CSV,
    CENTRES_CSV,
    CENTRES_PNG,
    TETHERS_CSV,
    RADIAL_BANDS_CSV,
];

/// Whether `name` is one of the files the scenario's probes write: [`POINTS_CSV`],
/// [`ORIENTATION_PNG`] or a [`profile_file`].
pub fn is_probe_file(name: &str) -> bool {
    if name == POINTS_CSV || name == ORIENTATION_PNG {
        return true;
    }
    let Some(rest) = name.strip_prefix("profile_") else {
        return false;
    };
    let Some((index, ext)) = rest.split_once('.') else {
        return false;
    };
    !index.is_empty() && index.chars().all(|c| c.is_ascii_digit()) && (ext == "csv" || ext == "png")
}

/// A sweep's directory.
pub const SWEEP_CSV: &str = "sweep.csv";
pub const SWEEP_TOML: &str = "sweep.toml";
pub const SWEEP_BASE_TOML: &str = "base.toml";
pub const SWEEP_LOCK: &str = "sweep.lock";
pub const SEPARATRIX_CSV: &str = "separatrix.csv";
pub const MAP_PNG: &str = "map.png";

/// A refinement ladder's directory.
pub const CONVERGENCE_CSV: &str = "convergence.csv";
pub const CONVERGENCE_JSON: &str = "convergence.json";
pub const LEVELS_SO_FAR_CSV: &str = "levels_so_far.csv";
pub const ADAPTIVE_CSV: &str = "adaptive.csv";
pub const ADAPTIVE_JSON: &str = "adaptive.json";
pub const ADAPTIVE_PNG: &str = "adaptive.png";
pub const ERROR_VS_H_PNG: &str = "error_vs_h.png";
pub const WORK_PRECISION_PNG: &str = "work_precision.png";

/// The energy landscape's plots (`energy --plot DIR`).
pub const UNIAXIAL_STRESS_PNG: &str = "uniaxial_stress.png";
pub const UNIAXIAL_ENERGY_PNG: &str = "uniaxial_energy.png";
pub const LEVEL_SETS_PNG: &str = "level_sets.png";
pub const ELLIPTICITY_PNG: &str = "ellipticity.png";
pub const GIBBS_LEVEL_SETS_PNG: &str = "gibbs_level_sets.png";
