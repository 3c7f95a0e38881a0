//! What the commands that solve share: the run flags (`RunArgs`) and the overrides they
//! make, loading a scenario, the cell and memory budget, the progress display, and errors as
//! the CLI reports them.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use energy::Preset;
use fem::Degree;
use scenarios::{Event, MethodName, RunEstimate, Scenario, ScenarioError, preset};

use crate::input::input_error;
use crate::named::named;

/// Overrides of the common knobs of a scenario.
#[derive(Debug, Args, Clone, Default)]
pub struct RunArgs {
    /// Output directory (default: out/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Multiply every mesh size by this factor (< 1 is finer), 0.05 to 20.
    #[arg(long, value_name = "FACTOR", allow_negative_numbers = true)]
    pub mesh_scale: Option<f64>,
    #[arg(long, value_parser = named::<Degree>())]
    pub degree: Option<Degree>,
    /// Material preset (Table S1).
    #[arg(long, value_parser = named::<Preset>())]
    pub energy: Option<Preset>,
    /// Contraction of every particle in percent of its radius, −99 to 99 (negative expands).
    #[arg(long, value_name = "PERCENT", allow_hyphen_values = true)]
    pub contraction: Option<f64>,
    /// Quasi-static load steps, 1 to 1000.
    #[arg(long, allow_negative_numbers = true)]
    pub steps: Option<usize>,
    #[arg(long, value_parser = named::<MethodName>())]
    pub method: Option<MethodName>,
    /// Stop each step when max |∂Π/∂x| is below this (> 0).
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Adaptive refinement cycles after the load steps, at most (0: none, the scenario's own
    /// mesh only; `discretisation.adaptive_cycles`).
    #[arg(long, value_name = "CYCLES", allow_negative_numbers = true)]
    pub adaptive_cycles: Option<usize>,
    /// Worker threads for assembly (default: all cores), 1 to 256.
    #[arg(long, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Refuse a run whose mesh is estimated above this many cells (default: what 80 % of the
    /// available memory holds).
    #[arg(long, value_name = "CELLS", allow_negative_numbers = true)]
    pub max_cells: Option<usize>,
    /// Save a checkpoint every this many iterations (default: by time only).
    #[arg(long, value_name = "ITERATIONS", allow_negative_numbers = true)]
    pub checkpoint_every: Option<usize>,
    /// Save a checkpoint when this many seconds have passed since the last, 1 to 86400
    /// (default 60); checkpoints are also saved at every load step and on SIGINT/SIGTERM.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub checkpoint_seconds: Option<f64>,
    /// No progress display on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// The colour range of ρ/ρ0 in density.png, two numbers 0 < MIN < MAX (default: the
    /// picture's own range, 1 included).
    #[arg(long, value_name = "MIN,MAX", value_parser = colour_range)]
    pub colour_range: Option<(f64, f64)>,
}

pub fn apply_overrides(s: &mut Scenario, a: &RunArgs) -> anyhow::Result<()> {
    // The sizes as written, before a scale factor changes the numbers the user would see.
    s.validate_mesh_sizes().map_err(scenario_error)?;
    if let Some(f) = a.mesh_scale {
        if !(f.is_finite() && (0.05..=20.0).contains(&f)) {
            return Err(input_error(format!(
                "--mesh-scale = {} is out of range: allowed 0.05 to 20",
                energy::number(f)
            )));
        }
        s.mesh.scale(f);
    }
    if let Some(d) = a.degree {
        s.discretisation.degree = d;
    }
    if let Some(e) = a.energy {
        s.material = scenarios::Material::of(e);
    }
    if let Some(p) = a.contraction {
        if !(p.is_finite() && (-99.0..=99.0).contains(&p)) {
            return Err(input_error(format!(
                "--contraction = {} is out of range: allowed -99 to 99 (percent)",
                energy::number(p)
            )));
        }
        s.set_contraction_percent(p);
    }
    if let Some(n) = a.steps {
        s.loading.steps = n;
    }
    if let Some(m) = a.method {
        s.solver.method = m;
    }
    if let Some(t) = a.tolerance {
        s.solver.gradient_tolerance = t;
    }
    if let Some(c) = a.adaptive_cycles {
        s.discretisation.adaptive_cycles = c;
    }
    if let Some(t) = a.threads {
        if t == 0 || t > 256 {
            return Err(input_error(format!(
                "--threads = {t} is out of range: allowed 1 to 256"
            )));
        }
    }
    s.validate().map_err(scenario_error)?;
    Ok(())
}

pub fn scenario_error(e: ScenarioError) -> anyhow::Error {
    if e.is_input() {
        input_error(e.chain())
    } else {
        anyhow::Error::from(e)
    }
}

/// Loads a preset name or a TOML file.
pub fn load(name_or_file: &str) -> anyhow::Result<Scenario> {
    let path = Path::new(name_or_file);
    if name_or_file.ends_with(".toml") || path.exists() {
        let text =
            crate::input::read_limited(path, crate::input::MAX_SCENARIO_BYTES).map_err(|e| {
                input_error(format!("cannot read scenario file {}: {e}", path.display()))
            })?;
        Scenario::parse_toml(&text)
            .map_err(|e| input_error(format!("{}: {}", path.display(), e.chain())))
    } else {
        preset(name_or_file).map_err(scenario_error)
    }
}

pub(crate) fn progress_printer(quiet: bool) -> impl FnMut(Event) {
    let start = Instant::now();
    move |e: Event| {
        if quiet {
            return;
        }
        let t = start.elapsed().as_secs_f64();
        let mut err = std::io::stderr().lock();
        let _ = match e {
            Event::Meshed {
                cells,
                vertices,
                unknowns,
                min_angle_deg,
            } => writeln!(
                err,
                "[{t:7.1}s] mesh: {cells} triangles, {vertices} vertices, min angle {min_angle_deg:.1}°; {unknowns} unknowns"
            ),
            Event::InitialGuess {
                iterations,
                evaluations,
            } => writeln!(
                err,
                "[{t:7.1}s] initial guess (polyconvex, contraction imposed): {iterations} iterations, {evaluations} evaluations"
            ),
            Event::StepStarted {
                step,
                steps,
                contraction_percent,
            } => {
                writeln!(
                    err,
                    "[{t:7.1}s] load step {step}/{steps}: contraction {contraction_percent:.1} %"
                )
            }
            Event::Iteration { step, state } if state.iteration % 100 == 0 => writeln!(
                err,
                "[{t:7.1}s]   step {step} iteration {:6}  evaluations {:6}  energy {:.10e}  max|grad| {:.2e}",
                state.iteration, state.evaluations, state.value, state.grad_inf_norm
            ),
            Event::Iteration { .. } => Ok(()),
            Event::Refined {
                cycle,
                cycles,
                cells,
            } => writeln!(
                err,
                "[{t:7.1}s] adaptive refinement {cycle}/{cycles}: {cells} triangles (the marked cells bisected)"
            ),
            Event::StepFinished { step, record } => writeln!(
                err,
                "[{t:7.1}s] step {step} done: energy {:.10e}, {} iterations, {} evaluations, max|grad| {:.2e} ({})",
                record.energy,
                record.iterations,
                record.evaluations,
                record.grad_inf_norm,
                record.termination
            ),
        };
    }
}

/// Available memory in bytes (Linux `/proc/meminfo`).
fn available_memory() -> Option<f64> {
    std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map(|kb| kb * 1024.0)
    })
}

/// The most cells the machine can hold: 80 % of the available memory over the run's bytes
/// per cell (2·10⁶ cells where the memory cannot be read).
fn default_max_cells(estimate: &RunEstimate, available: Option<f64>) -> usize {
    match available {
        Some(bytes) if estimate.cells > 0 => {
            let per_cell = estimate.memory_bytes as f64 / estimate.cells as f64;
            (0.8 * bytes / per_cell) as usize
        }
        _ => 2_000_000,
    }
}

pub(crate) fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// The size of a run the budget allowed.
pub(crate) struct Budget {
    pub estimate: RunEstimate,
    /// Over 10⁶ cells or a quarter of the available memory: worth a warning.
    pub large: bool,
}

/// Refuses a run above the cell limit, before meshing.
pub(crate) fn check_budget(s: &Scenario, a: &RunArgs) -> anyhow::Result<Budget> {
    let e = scenarios::estimate(s).map_err(scenario_error)?;
    let available = available_memory();
    let (limit, from) = cell_limit(&e, a, available);
    if e.cells > limit {
        return Err(input_error(format!(
            "the mesh would have about {} cells ({} unknowns, about {:.1} GiB): more than {limit} ({from}); coarsen it (--mesh-scale > 1, larger mesh sizes) or raise --max-cells",
            e.cells,
            e.unknowns,
            gib(e.memory_bytes)
        )));
    }
    let adaptive = s.discretisation.adaptive_max_cells;
    if s.discretisation.adaptive_cycles > 0 && adaptive > limit {
        return Err(input_error(format!(
            "discretisation.adaptive_max_cells = {adaptive} is more than {limit} ({from}): the adaptive meshes may grow to it; lower it or raise --max-cells"
        )));
    }
    Ok(Budget {
        estimate: e,
        large: e.cells > 1_000_000 || available.is_some_and(|m| e.memory_bytes as f64 > 0.25 * m),
    })
}

/// The most cells a run of `s` may have, and where that limit comes from: `--max-cells`, or what
/// 80 % of the available memory holds at the estimate's memory per cell.
pub(crate) fn cell_limit(
    e: &scenarios::RunEstimate,
    a: &RunArgs,
    available: Option<f64>,
) -> (usize, &'static str) {
    match a.max_cells {
        Some(n) => (n, "--max-cells"),
        None => (
            default_max_cells(e, available),
            "the default from 80 % of the available memory",
        ),
    }
}

/// The cell limit of [`cell_limit`] for a mesh of `s`'s kind (degree, ε).
pub(crate) fn cell_limit_for(s: &Scenario, a: &RunArgs) -> anyhow::Result<(usize, &'static str)> {
    let e = scenarios::estimate(s).map_err(scenario_error)?;
    Ok(cell_limit(&e, a, available_memory()))
}

/// `--colour-range MIN,MAX`: two finite numbers, 0 < MIN < MAX.
fn colour_range(text: &str) -> Result<(f64, f64), String> {
    match crate::input::numbers(text, 2, "two finite numbers MIN,MAX")?[..] {
        [lo, hi] if 0.0 < lo && lo < hi => Ok((lo, hi)),
        _ => Err(format!("{text}: allowed 0 < MIN < MAX, both finite")),
    }
}
