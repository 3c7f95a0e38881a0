//! A scenario is data: geometry, mesh, discretisation, material, particles, boundary, loading
//! and solver, read from TOML and validated field by field.

mod validate;

use energy::{FibreParameters, Preset};
use fem::{Degree, Geometry, MeshSizing, ParticleModel};
use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub geometry: Geometry,
    pub mesh: MeshSizing,
    #[serde(default)]
    pub discretisation: Discretisation,
    pub material: Material,
    pub particles: Particles,
    #[serde(default)]
    pub outer_boundary: OuterBoundary,
    /// Higher-gradient length ε (MODEL.md §3); ε > 0 needs P2.
    #[serde(default)]
    pub epsilon: f64,
    /// Interior-penalty parameter α of the ε-term (the authors' default 24).
    #[serde(default = "default_dg_alpha")]
    pub dg_alpha: f64,
    #[serde(default)]
    pub loading: Loading,
    #[serde(default)]
    pub solver: Solver,
    /// Profiles along lines and states at points, written after the run (Fig. 6).
    #[serde(default, skip_serializing_if = "Probes::is_default")]
    pub probes: Probes,
}

/// Where a run samples its final state besides the whole-field outputs: each line as a
/// profile (`profile_N.csv` and `.png`: stretches, J and ρ/ρ0 against the distance along
/// it, Fig. 6a,b), the points as a table with the fibre orientation density g(φ) of each
/// (`points.csv`, `orientation.png`, Fig. 6e,g).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probes {
    /// The configuration the coordinates are given in: `"reference"` (material points, the
    /// default) or `"deformed"` (where the pictures show them).
    #[serde(default)]
    pub frame: fem::Frame,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lines: Vec<ProbeLine>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<[f64; 2]>,
}

impl Probes {
    /// Nothing to sample.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty() && self.points.is_empty()
    }

    /// As a scenario without a `[probes]` table reads (the table is then not written).
    pub fn is_default(&self) -> bool {
        *self == Probes::default()
    }
}

/// A straight line sampled at `samples` evenly spaced points, ends included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeLine {
    pub from: [f64; 2],
    pub to: [f64; 2],
    #[serde(default = "default_samples")]
    pub samples: usize,
}

fn default_samples() -> usize {
    201
}

/// Most lines and points a scenario may probe, and samples per line.
pub const MAX_PROBE_LINES: usize = 20;
pub const MAX_PROBE_POINTS: usize = 100;
pub const MAX_LINE_SAMPLES: usize = 100_000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Discretisation {
    pub degree: Degree,
    /// Triangle quadrature degree for P2 (P1 needs one point: F is constant per cell).
    pub quadrature_degree: usize,
    /// Polynomial order of the cell maps along circles: 2 (default) makes P2 cells there
    /// isoparametric, their boundary edges arcs through a midpoint node on the circle; 1 keeps
    /// every cell straight. P1 cells are always straight (they have no node to curve with).
    #[serde(default = "default_geometry_order")]
    pub geometry_order: usize,
    /// Cycles of adaptive refinement after the load steps (0: none, at most 30): each marks
    /// the cells carrying `marking_fraction` of the gradient-jump indicator, bisects them and
    /// minimises again under the final load ([`crate::adaptive`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub adaptive_cycles: usize,
    /// Dörfler's bulk fraction for `adaptive_cycles`, in (0, 1].
    #[serde(
        default = "default_marking_fraction",
        skip_serializing_if = "is_default_marking_fraction"
    )]
    pub marking_fraction: f64,
    /// No adaptive mesh above this many cells (the cycle that would exceed it is not run);
    /// 100 to 50 000 000.
    #[serde(
        default = "default_adaptive_max_cells",
        skip_serializing_if = "is_default_adaptive_max_cells"
    )]
    pub adaptive_max_cells: usize,
    /// With `adaptive_cycles`: > 0 replaces the gradient-jump marker by the band-following one,
    /// which bisects every cell larger than this (the edge of the equilateral triangle of its
    /// area) within `band_buffer` of the densified or nearly densified matrix, so interfaces
    /// get cells of this size and bands never stop at coarse cells, together with Dörfler's set
    /// at `marking_fraction`; the cycles end on the error estimated from them, or when nothing
    /// is marked ([`crate::adaptive::Marker::Bands`]). 0 (default): Dörfler marking alone.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub band_cell_size: f64,
    /// How far ahead of the (nearly) densified matrix `band_cell_size` is reached; 0
    /// (default): a quarter of the smallest particle radius.
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub band_buffer: f64,
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

fn default_adaptive_max_cells() -> usize {
    200_000
}

fn is_default_adaptive_max_cells(n: &usize) -> bool {
    *n == default_adaptive_max_cells()
}

fn default_geometry_order() -> usize {
    2
}

fn default_marking_fraction() -> f64 {
    0.5
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_default_marking_fraction(f: &f64) -> bool {
    *f == default_marking_fraction()
}

/// The most adaptive cycles a scenario may ask for.
pub const MAX_ADAPTIVE_CYCLES: usize = 30;

impl Default for Discretisation {
    fn default() -> Self {
        Self {
            degree: Degree::P1,
            quadrature_degree: 2,
            geometry_order: default_geometry_order(),
            adaptive_cycles: 0,
            marking_fraction: default_marking_fraction(),
            adaptive_max_cells: default_adaptive_max_cells(),
            band_cell_size: 0.0,
            band_buffer: 0.0,
        }
    }
}

/// Table S1 preset, with optional overrides of its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub preset: Preset,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub penalty_a: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub penalty_b: Option<f64>,
}

impl Material {
    /// A preset without overrides.
    pub fn of(preset: Preset) -> Self {
        Self {
            preset,
            a: None,
            penalty_a: None,
            penalty_b: None,
        }
    }

    pub fn parameters(&self) -> FibreParameters {
        let p = self.preset.parameters();
        FibreParameters {
            a: self.a.unwrap_or(p.a),
            penalty_a: self.penalty_a.unwrap_or(p.penalty_a),
            penalty_b: self.penalty_b.unwrap_or(p.penalty_b),
        }
    }
}

/// The particles are the holes of the geometry, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    pub model: ParticleModel,
    #[serde(default = "default_k")]
    pub k: f64,
    #[serde(default)]
    pub free_centres: bool,
    /// Radius contraction u0 of each particle at the end of loading (> 0 contracts), in the
    /// geometry's units (a length); one per hole.
    #[serde(default)]
    pub contraction: Vec<f64>,
    /// The contraction as a percentage of each particle's radius, the command line's unit:
    /// in a file instead of `contraction`, never beside it. Read, turned into `contraction`
    /// when the file is parsed, and not written back.
    #[serde(default, skip_serializing)]
    pub contraction_percent: Option<Vec<f64>>,
}

fn default_dg_alpha() -> f64 {
    24.0
}

fn default_k() -> f64 {
    10.0
}

/// The condition on the outer boundary: `"fixed"` (y = x) or `"free"` (traction free) as a
/// whole, or, for a rectangle, one condition per side, written as a table
/// `{ left = "fixed", right = "fixed", bottom = "free", top = "free" }` (the authors' ε
/// example). A corner takes the constraints of both its sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OuterBoundary {
    #[default]
    Fixed,
    Free,
    Sides(RectangleSides),
}

/// One condition per side of a rectangular outer boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RectangleSides {
    pub left: SideCondition,
    pub right: SideCondition,
    pub bottom: SideCondition,
    pub top: SideCondition,
}

/// What a side of a rectangle holds: both displacement components, one of them (the side
/// slides along the other axis), or neither.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SideCondition {
    /// u = 0.
    Fixed,
    /// Traction free.
    Free,
    /// u_x = 0, u_y free (a roller on a vertical side).
    FixedX,
    /// u_y = 0, u_x free.
    FixedY,
}

impl SideCondition {
    /// Whether the condition prescribes displacement component `c` (0 = x, 1 = y).
    pub fn fixes(self, c: usize) -> bool {
        match self {
            SideCondition::Fixed => true,
            SideCondition::Free => false,
            SideCondition::FixedX => c == 0,
            SideCondition::FixedY => c == 1,
        }
    }
}

impl Serialize for OuterBoundary {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        match self {
            OuterBoundary::Fixed => ser.serialize_str("fixed"),
            OuterBoundary::Free => ser.serialize_str("free"),
            OuterBoundary::Sides(sides) => sides.serialize(ser),
        }
    }
}

// By hand rather than `untagged`, so that a wrong name or a wrong side says what is allowed
// instead of "did not match any variant".
impl<'de> Deserialize<'de> for OuterBoundary {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = OuterBoundary;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "\"fixed\", \"free\" or, for a rectangle, a table { left, right, bottom, top } of \"fixed\", \"free\", \"fixed-x\" or \"fixed-y\"",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<OuterBoundary, E> {
                match v {
                    "fixed" => Ok(OuterBoundary::Fixed),
                    "free" => Ok(OuterBoundary::Free),
                    other => Err(E::invalid_value(serde::de::Unexpected::Str(other), &self)),
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<OuterBoundary, A::Error> {
                RectangleSides::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(OuterBoundary::Sides)
            }
        }
        de.deserialize_any(Visitor)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loading {
    /// Quasi-static steps from zero to the full contraction.
    pub steps: usize,
    /// After full contraction, as many steps back (a contraction–expansion cycle), to zero
    /// contraction or to `reverse_to`.
    #[serde(default)]
    pub reverse: bool,
    /// Where the reverse leg ends: the contraction of each particle (one per hole, each between
    /// 0 and its `particles.contraction`), for a partial re-expansion (Fig. 5: 38.5 → 19 →
    /// 36.9 µm); absent, the leg returns to zero contraction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reverse_to: Option<Vec<f64>>,
    /// Steps of the reverse leg, when not as many as the way up (`steps`): a slower or faster
    /// re-expansion from the same contracted state (Fig. 5; the contraction leg, and so the
    /// state it reaches, does not change).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reverse_steps: Option<usize>,
    /// Keep every load step's displacement, so that the fields of each step are written
    /// (`steps/NNN/fields.xdmf`), not only the last.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub save_steps: bool,
}

impl Default for Loading {
    fn default() -> Self {
        Self {
            steps: 1,
            reverse: false,
            reverse_to: None,
            reverse_steps: None,
            save_steps: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodName {
    /// Polak–Ribière+ nonlinear CG (the authors' method).
    PrCg,
    HzCg,
    Lbfgs,
    TrustRegion,
}

impl MethodName {
    pub const ALL: [MethodName; 4] = [Self::PrCg, Self::HzCg, Self::Lbfgs, Self::TrustRegion];

    /// The name in scenario files, on the command line and in outputs (serde's spelling too,
    /// tested).
    pub fn name(self) -> &'static str {
        match self {
            Self::PrCg => "pr-cg",
            Self::HzCg => "hz-cg",
            Self::Lbfgs => "lbfgs",
            Self::TrustRegion => "trust-region",
        }
    }
}

impl std::fmt::Display for MethodName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreconditionerName {
    None,
    /// Sparse Cholesky of the Hessian at the undeformed state, shifted to be positive definite.
    ReferenceStiffness,
    /// The reference stiffness with the coupling between displacement components dropped and
    /// the components' blocks averaged: one scalar factor, a quarter of the entries, applied
    /// to each component ([`optim::ComponentBlockPreconditioner`]).
    ScalarReferenceStiffness,
    /// The same scalar stiffness preconditioned by one smoothed-aggregation multigrid V-cycle
    /// per component ([`optim::Multigrid`]) instead of factored: memory linear in the unknowns.
    ScalarMultigrid,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    pub method: MethodName,
    pub preconditioner: PreconditionerName,
    /// Stop when max |∂Π/∂x_i| < this (the authors use 10⁻⁵).
    pub gradient_tolerance: f64,
    /// Iterations allowed in each load step. 0 minimises nothing: a one-step run writes the
    /// state its load step starts from (the peer benchmark starts every minimiser there).
    pub max_iterations: usize,
    /// Start the first load step from the polyconvex solve of MODEL.md §5.
    pub polyconvex_initial_guess: bool,
    /// The plateau check ([`optim::Stopping::confirm_iterations`]): once the gradient test
    /// passes, this many more iterations, and the minimisation stops only if the energy fell
    /// by at most 10⁻⁹ relative meanwhile; 0 stops at once, as the authors' scripts do. Without
    /// it the tether pair at twice its sizes stopped at max|∇Π| < 10⁻⁶ on a slow stretch 0.4 %
    /// above the minimum, or not, depending on round-off. 0 to 100 000.
    #[serde(
        default = "default_confirm_iterations",
        skip_serializing_if = "is_default_confirm_iterations"
    )]
    pub confirm_iterations: usize,
    /// The floating-point type the reference-stiffness factor is kept and applied in. Single
    /// (the default) halves the time of each apply, which is most of a P2 run's time, and
    /// reaches the same states (docs/perf/from-source.md). Single-throughout also factors in f32, for the largest meshes, whose
    /// peak memory is the factorisation's. Double is the f64 factor.
    #[serde(default, skip_serializing_if = "FactorPrecisionName::is_default")]
    pub factor_precision: FactorPrecisionName,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FactorPrecisionName {
    /// f32: factored in f64, rounded, applied in f32.
    #[default]
    Single,
    /// f32 throughout: the rest stiffness rounded to f32, factored and applied in f32 (less
    /// peak memory, more evaluations: docs/perf/from-source.md).
    SingleThroughout,
    /// f64.
    Double,
}

impl FactorPrecisionName {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    pub fn precision(self) -> optim::FactorPrecision {
        match self {
            Self::Single => optim::FactorPrecision::Single,
            Self::SingleThroughout => optim::FactorPrecision::SingleThroughout,
            Self::Double => optim::FactorPrecision::Double,
        }
    }
}

fn default_confirm_iterations() -> usize {
    20
}

fn is_default_confirm_iterations(n: &usize) -> bool {
    *n == default_confirm_iterations()
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            method: MethodName::PrCg,
            preconditioner: PreconditionerName::ReferenceStiffness,
            gradient_tolerance: 1e-5,
            max_iterations: 200_000,
            polyconvex_initial_guess: true,
            confirm_iterations: default_confirm_iterations(),
            factor_precision: FactorPrecisionName::default(),
        }
    }
}

impl Scenario {
    /// This scenario solved with `degree` and `method`, as a ladder or an adaptive run asks;
    /// P1 with ε > 0 is refused (the higher-gradient term needs P2). The caller validates the
    /// result.
    pub(crate) fn with_discretisation(
        &self,
        degree: Degree,
        method: MethodName,
    ) -> Result<Scenario, ScenarioError> {
        if degree == Degree::P1 && self.epsilon > 0.0 {
            return Err(ScenarioError::Invalid(
                "degree p1 with epsilon > 0: the higher-gradient term needs P2".into(),
            ));
        }
        let mut s = self.clone();
        s.discretisation.degree = degree;
        s.solver.method = method;
        Ok(s)
    }

    /// Parses and validates a TOML scenario.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let s = Self::parse_toml(text)?;
        s.validate()?;
        Ok(s)
    }

    /// Parses a TOML scenario without validating it (for callers that change it first and
    /// validate after).
    pub fn parse_toml(text: &str) -> Result<Self, ScenarioError> {
        let mut s: Self = toml::from_str(text).map_err(ScenarioError::Parse)?;
        s.resolve_contraction_percent()?;
        Ok(s)
    }

    /// `particles.contraction_percent` as `particles.contraction`, u0_i = p_i R_i / 100.
    pub(crate) fn resolve_contraction_percent(&mut self) -> Result<(), ScenarioError> {
        let Some(percent) = self.particles.contraction_percent.take() else {
            return Ok(());
        };
        if !self.particles.contraction.is_empty() {
            return Err(ScenarioError::Invalid(
                "particles: give contraction (u0, a length) or contraction_percent (% of each radius), not both".into(),
            ));
        }
        let holes = &self.geometry.holes;
        if percent.len() != holes.len() {
            return Err(ScenarioError::Invalid(format!(
                "particles.contraction_percent has {} values for {} holes: give one per hole",
                percent.len(),
                holes.len()
            )));
        }
        for (i, &p) in percent.iter().enumerate() {
            if !(p.is_finite() && p > -100.0 && p < 100.0) {
                return Err(ScenarioError::OutOfRange {
                    field: format!("particles.contraction_percent[{i}]"),
                    value: p,
                    allowed: "-100 < p < 100 (percent of the particle radius)",
                });
            }
        }
        self.particles.contraction = percent
            .iter()
            .zip(holes)
            .map(|(p, h)| p / 100.0 * h.radius)
            .collect();
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario serialises")
    }

    /// Sets every particle's contraction to `percent` of its radius.
    pub fn set_contraction_percent(&mut self, percent: f64) {
        self.particles.contraction = self
            .geometry
            .holes
            .iter()
            .map(|h| percent / 100.0 * h.radius)
            .collect();
    }

    /// Mean contraction in percent of the radius.
    pub fn contraction_percent(&self) -> f64 {
        self.percent_of(&self.particles.contraction)
    }

    /// The mean of the contractions `c` (one per hole) in percent of the radii.
    pub fn percent_of(&self, c: &[f64]) -> f64 {
        let n = self.geometry.holes.len() as f64;
        c.iter()
            .zip(&self.geometry.holes)
            .map(|(u, h)| 100.0 * u / h.radius)
            .sum::<f64>()
            / n
    }
}
