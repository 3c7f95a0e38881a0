//! Refinement ladders: a scenario solved on a nested sequence of meshes, level 0 its
//! own mesh and level l + 1 the uniform refinement of level l (every cell split in four, new
//! boundary vertices on the true circles), with the quantities of each level and their errors.
//!
//! Errors are measured three ways, each stated in the output:
//! - against the finest level (the reference the issue asks for): |Q_l − Q_L|, and the L2 norm
//!   and H1 seminorm of u_L − P u_l with P the exact prolongation of nested spaces
//!   ([`fem::transfer`]);
//! - between consecutive levels, |Q_l − Q_{l+1}| and ‖u_{l+1} − P u_l‖, whose ratios give the
//!   observed orders without the bias a fixed reference puts on the last levels;
//! - against a Richardson extrapolation from the last three levels, where the last two observed
//!   orders agree within [`STABLE_ORDER`].
//!
//! The mesh size of level l is h_l = h_0 2⁻ˡ (uniform refinement halves the cells' size in the
//! mean: the cell count grows by exactly 4).

use std::time::Instant;

use fem::{Degree, Mesh, Parallelism, Space};
use serde::Serialize;

use crate::error::ScenarioError;
use crate::record::{Event, QUANTITIES, Quantities};
use crate::scenario::{MethodName, Scenario};
use crate::solve::{StartState, analyse, mesh, solve_on_mesh, space};

/// How close two consecutive observed orders must be for the Richardson estimate to be used.
pub const STABLE_ORDER: f64 = 0.3;

/// Where each level's minimisation starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LevelStart {
    /// The scenario's own start (initial guess, then every load step), as a single run would.
    Cold,
    /// The coarser level's solution prolonged, minimised under the final load in one step. The
    /// nonconvex energy may then settle in another local minimiser than the load path reaches.
    Prolonged,
}

impl LevelStart {
    pub fn name(self) -> &'static str {
        match self {
            LevelStart::Cold => "cold",
            LevelStart::Prolonged => "prolonged",
        }
    }
}

/// One ladder: a degree, a method and a start, over `levels` levels.
#[derive(Debug, Clone, PartialEq)]
pub struct LadderSpec {
    pub levels: usize,
    pub degree: Degree,
    pub method: MethodName,
    pub start: LevelStart,
}

/// What one level gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Level {
    pub level: usize,
    /// The scenario's global mesh size h times 2⁻ˡ.
    pub h: f64,
    /// The finest size the scenario asks for (its smallest local h) times 2⁻ˡ.
    pub h_finest: f64,
    pub cells: usize,
    pub curved_cells: usize,
    pub dofs: usize,
    pub degree: Degree,
    pub quadrature_degree: usize,
    pub geometry_order: usize,
    pub method: MethodName,
    pub start: LevelStart,
    pub tolerance: f64,
    /// Seconds of the solve (meshes and refinement excluded).
    pub wall_time_s: f64,
    pub evaluations: usize,
    pub converged: bool,
    pub quantities: Quantities,
    /// Errors against the finest level (zero on the finest).
    pub error_to_finest: [f64; QUANTITIES],
    pub l2_to_finest: f64,
    pub h1_to_finest: f64,
    /// Differences to the next finer level (`None` on the finest).
    pub difference_to_next: Option<[f64; QUANTITIES]>,
    pub l2_to_next: Option<f64>,
    pub h1_to_next: Option<f64>,
    /// Error against the Richardson extrapolation, per quantity, where that is stable.
    pub error_to_extrapolation: [Option<f64>; QUANTITIES],
}

/// A Richardson extrapolation of one quantity from the last three levels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Extrapolation {
    pub quantity: &'static str,
    /// Observed order from the last three levels.
    pub order: f64,
    /// The same from the three before (when there are four levels or more).
    pub previous_order: Option<f64>,
    pub stable: bool,
    pub value: f64,
    /// |extrapolated − finest|: the estimated error of the finest level.
    pub finest_error: f64,
}

/// The observed order between consecutive levels of each measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Orders {
    pub quantity: &'static str,
    /// log2(d_l / d_{l+1}) for consecutive differences d; `None` where a difference is 0.
    pub orders: Vec<Option<f64>>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ladder {
    pub spec_degree: Degree,
    pub spec_method: MethodName,
    pub spec_start: LevelStart,
    pub levels: Vec<Level>,
    pub orders: Vec<Orders>,
    pub extrapolations: Vec<Extrapolation>,
}

/// What a ladder reports while it works.
pub enum LadderEvent<'a> {
    LevelStarted {
        level: usize,
        levels: usize,
        cells: usize,
    },
    Solve(Event),
    LevelFinished(&'a Level),
}

fn order(coarse: f64, fine: f64) -> Option<f64> {
    (coarse > 0.0 && fine > 0.0).then(|| (coarse / fine).log2())
}

/// Runs one ladder of `s` as `spec` says. Every level's solution is kept (as a displacement on
/// its mesh) until the errors against the finest are computed.
pub fn run_ladder(
    s: &Scenario,
    spec: &LadderSpec,
    parallelism: Parallelism,
    progress: &mut dyn FnMut(LadderEvent),
) -> Result<Ladder, ScenarioError> {
    if spec.levels < 2 {
        return Err(ScenarioError::Invalid(format!(
            "levels = {} is out of range: a ladder needs at least 2",
            spec.levels
        )));
    }
    let s = s.with_discretisation(spec.degree, spec.method)?;
    if spec.start == LevelStart::Prolonged && s.loading.reverse {
        return Err(ScenarioError::Invalid(
            "start = prolonged needs a loading without reverse: the prolonged state is the final one"
                .into(),
        ));
    }
    s.validate()?;
    // A prolonged level is minimised under the final load in one step.
    let mut one_step = s.clone();
    one_step.loading.steps = 1;
    let h0 = s.mesh.h;
    let h0_finest = s.mesh.local.iter().map(|l| l.h()).fold(h0, f64::min);
    let area = s.geometry.area();
    // Each level's mesh and space as its solve built them, kept for the transfers.
    let mut meshes: Vec<Mesh> = Vec::new();
    let mut spaces: Vec<Space> = Vec::new();
    let mut displacements: Vec<Vec<f64>> = Vec::new();
    let mut centres: Vec<Vec<[f64; 2]>> = Vec::new();
    let mut levels: Vec<Level> = Vec::new();
    for level in 0..spec.levels {
        let current = if level == 0 {
            mesh(&s)?
        } else {
            meshes[level - 1].refine_uniformly(Some(&s.geometry))
        };
        progress(LadderEvent::LevelStarted {
            level,
            levels: spec.levels,
            cells: current.triangles.len(),
        });
        let started = Instant::now();
        let (scenario, start) = match (spec.start, level) {
            (LevelStart::Prolonged, l) if l > 0 => {
                let fs = space(&s, &current);
                let u = fem::transfer::prolong(
                    &meshes[l - 1],
                    &spaces[l - 1],
                    &current,
                    &fs,
                    &displacements[l - 1],
                )
                .map_err(ScenarioError::Discretisation)?;
                let state = StartState {
                    u,
                    centres: centres[l - 1].clone(),
                };
                (&one_step, Some(state))
            }
            _ => (&s, None),
        };
        let cells = current.triangles.len();
        let sol = solve_on_mesh(scenario, current, start, parallelism, &mut |e| {
            progress(LadderEvent::Solve(e))
        })?;
        let wall_time_s = started.elapsed().as_secs_f64();
        let analysis = analyse(&sol);
        let scale = 0.5f64.powi(level as i32);
        levels.push(Level {
            level,
            h: h0 * scale,
            h_finest: h0_finest * scale,
            cells,
            curved_cells: sol.functional.curved_cells(),
            dofs: sol.functional.dim(),
            degree: spec.degree,
            quadrature_degree: s.discretisation.quadrature_degree,
            geometry_order: if spec.degree == Degree::P2 {
                s.discretisation.geometry_order
            } else {
                1
            },
            method: spec.method,
            start: spec.start,
            tolerance: s.solver.gradient_tolerance,
            wall_time_s,
            evaluations: sol.evaluations(),
            converged: sol.steps.iter().all(|r| r.converged),
            quantities: Quantities::of(&analysis, area),
            error_to_finest: [0.0; QUANTITIES],
            l2_to_finest: 0.0,
            h1_to_finest: 0.0,
            difference_to_next: None,
            l2_to_next: None,
            h1_to_next: None,
            error_to_extrapolation: [None; QUANTITIES],
        });
        centres.push(sol.centres);
        displacements.push(sol.u);
        meshes.push(sol.mesh);
        spaces.push(sol.space);
        progress(LadderEvent::LevelFinished(levels.last().unwrap()));
    }
    fill_errors(&s, &spaces, &displacements, &mut levels)?;
    let orders = observed_orders(&levels);
    let extrapolations = extrapolate(&mut levels);
    Ok(Ladder {
        spec_degree: spec.degree,
        spec_method: spec.method,
        spec_start: spec.start,
        levels,
        orders,
        extrapolations,
    })
}

/// Errors against the finest level and differences to the next, in place.
fn fill_errors(
    s: &Scenario,
    spaces: &[Space],
    displacements: &[Vec<f64>],
    levels: &mut [Level],
) -> Result<(), ScenarioError> {
    let n = levels.len();
    let finest = levels[n - 1].quantities.values();
    let q = 2 * s.discretisation.degree.nodes_per_edge();
    let distance = |coarse: usize, fine: usize| {
        fem::transfer::distance(
            &spaces[coarse],
            &displacements[coarse],
            &spaces[fine],
            &displacements[fine],
            (fine - coarse) as u32,
            q,
        )
        .map_err(ScenarioError::Discretisation)
    };
    for l in 0..n {
        let values = levels[l].quantities.values();
        levels[l].error_to_finest = std::array::from_fn(|k| (values[k] - finest[k]).abs());
        if l + 1 < n {
            let next = levels[l + 1].quantities.values();
            levels[l].difference_to_next =
                Some(std::array::from_fn(|k| (values[k] - next[k]).abs()));
            let (l2, h1) = distance(l, l + 1)?;
            levels[l].l2_to_next = Some(l2);
            levels[l].h1_to_next = Some(h1);
            let (l2, h1) = if l + 1 == n - 1 {
                (l2, h1)
            } else {
                distance(l, n - 1)?
            };
            levels[l].l2_to_finest = l2;
            levels[l].h1_to_finest = h1;
        }
    }
    Ok(())
}

/// Observed orders from consecutive differences, for every quantity and the L2 and H1 norms.
fn observed_orders(levels: &[Level]) -> Vec<Orders> {
    let diffs: Vec<&Level> = levels
        .iter()
        .filter(|l| l.difference_to_next.is_some())
        .collect();
    let series = |get: &dyn Fn(&Level) -> f64| -> Vec<Option<f64>> {
        diffs
            .windows(2)
            .map(|w| order(get(w[0]), get(w[1])))
            .collect()
    };
    let mut out: Vec<Orders> = Quantities::MEASURES
        .iter()
        .enumerate()
        .map(|(k, m)| Orders {
            quantity: m.name(),
            orders: series(&|l| l.difference_to_next.unwrap()[k]),
        })
        .collect();
    out.push(Orders {
        quantity: "l2",
        orders: series(&|l| l.l2_to_next.unwrap()),
    });
    out.push(Orders {
        quantity: "h1",
        orders: series(&|l| l.h1_to_next.unwrap()),
    });
    out
}

/// Richardson extrapolation of each quantity from the last three levels (h ratio 2), marked
/// stable where the order from the three before agrees within [`STABLE_ORDER`]; the errors
/// against a stable extrapolation go into the levels.
fn extrapolate(levels: &mut [Level]) -> Vec<Extrapolation> {
    let n = levels.len();
    if n < 3 {
        return Vec::new();
    }
    let values: Vec<[f64; QUANTITIES]> = levels.iter().map(|l| l.quantities.values()).collect();
    let order_at = |k: usize, end: usize| -> Option<f64> {
        let (a, b, c) = (values[end - 2][k], values[end - 1][k], values[end][k]);
        let ratio = (a - b) / (b - c);
        (ratio.is_finite() && ratio > 1.0).then(|| ratio.log2())
    };
    let mut out = Vec::new();
    for (k, name) in Quantities::MEASURES
        .map(|m| m.name())
        .into_iter()
        .enumerate()
    {
        let Some(p) = order_at(k, n - 1) else {
            continue;
        };
        let previous = (n >= 4).then(|| order_at(k, n - 2)).flatten();
        let stable = previous.is_some_and(|q| (q - p).abs() <= STABLE_ORDER);
        let (b, c) = (values[n - 2][k], values[n - 1][k]);
        let value = c + (c - b) / (2f64.powf(p) - 1.0);
        if stable {
            for l in levels.iter_mut() {
                l.error_to_extrapolation[k] = Some((l.quantities.values()[k] - value).abs());
            }
        }
        out.push(Extrapolation {
            quantity: name,
            order: p,
            previous_order: previous,
            stable,
            value,
            finest_error: (value - c).abs(),
        });
    }
    out
}
