//! A scenario is data: geometry, mesh, discretisation, material, particles, boundary, loading
//! and solver, read from TOML and validated field by field.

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
    /// geometry's units; one per hole.
    pub contraction: Vec<f64>,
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
    /// (the default) halves the time of each apply, which is most of a P2 run's time: the
    /// tether pair reaches the same state (energies within 3·10⁻¹⁰, the same densified area)
    /// 1.6–1.8× sooner. Single-throughout also factors in f32, for the largest meshes, whose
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
    /// f32 throughout: the rest stiffness rounded to f32, factored and applied in f32 (a
    /// third less peak memory on the tether pair, 10–25 % more evaluations).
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

fn range(field: &str, value: f64, ok: bool, allowed: &'static str) -> Result<(), ScenarioError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value,
            allowed,
        })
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
        toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a scenario serialises")
    }

    /// Checks every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(ScenarioError::Invalid("name must not be empty".into()));
        }
        // The name is the default output directory, out/<name>: a plain file name only.
        let plain = self.name.len() <= 100
            && !self.name.starts_with('.')
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
        if !plain {
            return Err(ScenarioError::Invalid(format!(
                "name = {:?} is not allowed: it names the output directory out/<name>, so use up to 100 letters, digits, '-', '_' and '.', not starting with '.'",
                self.name.chars().take(100).collect::<String>()
            )));
        }
        self.geometry.validate().map_err(ScenarioError::Geometry)?;
        self.validate_mesh_sizes()?;
        let q = self.discretisation.quadrature_degree as f64;
        range(
            "discretisation.quadrature_degree",
            q,
            (1.0..=10.0).contains(&q),
            "1 to 10",
        )?;
        let o = self.discretisation.geometry_order as f64;
        range(
            "discretisation.geometry_order",
            o,
            o == 1.0 || o == 2.0,
            "1 (straight cells) or 2 (curved P2 cells along circles)",
        )?;
        let c = self.discretisation.adaptive_cycles as f64;
        range(
            "discretisation.adaptive_cycles",
            c,
            c <= MAX_ADAPTIVE_CYCLES as f64,
            "0 to 30",
        )?;
        let f = self.discretisation.marking_fraction;
        range(
            "discretisation.marking_fraction",
            f,
            f > 0.0 && f <= 1.0,
            "(0, 1]",
        )?;
        let m = self.discretisation.adaptive_max_cells as f64;
        range(
            "discretisation.adaptive_max_cells",
            m,
            (100.0..=5e7).contains(&m),
            "100 to 50000000",
        )?;
        if self.discretisation.adaptive_cycles > 0 && self.loading.reverse {
            return Err(ScenarioError::Invalid(
                "discretisation.adaptive_cycles > 0 needs loading.reverse = false: the cycles refine the final state"
                    .into(),
            ));
        }
        let p = self.material.parameters();
        energy::presets::fibre_density(&p).map_err(ScenarioError::Material)?;
        let n = self.geometry.holes.len();
        if n == 0 {
            return Err(ScenarioError::Invalid(
                "geometry.holes: at least one particle is needed".into(),
            ));
        }
        if self.particles.contraction.len() != n {
            return Err(ScenarioError::Invalid(format!(
                "particles.contraction has {} values for {n} holes: give one per hole",
                self.particles.contraction.len()
            )));
        }
        for (i, (&u0, h)) in self
            .particles
            .contraction
            .iter()
            .zip(&self.geometry.holes)
            .enumerate()
        {
            range(
                &format!("particles.contraction[{i}]"),
                u0,
                u0 < h.radius && u0 > -h.radius,
                "-R < u0 < R (R the particle radius)",
            )?;
        }
        self.check_expansion_clearances()?;
        // The paper uses k = 1 to 100; far stiffer springs only make the Hessian singular
        // to round-off (the preconditioner's factorisation fails).
        range(
            "particles.k",
            self.particles.k,
            self.particles.k > 0.0 && self.particles.k <= 1e6,
            "0 < k <= 1e6",
        )?;
        if self.particles.model == ParticleModel::Prescribed && self.particles.free_centres {
            return Err(ScenarioError::Invalid(
                "particles.free_centres: a prescribed displacement fixes the centres; set it to false".into(),
            ));
        }
        if let OuterBoundary::Sides(_) = self.outer_boundary {
            if !matches!(self.geometry.outer, fem::Outer::Rectangle { .. }) {
                return Err(ScenarioError::Invalid(
                    "outer_boundary: a condition per side needs geometry.outer of kind \"rectangle\"; a disk takes \"fixed\" or \"free\"".into(),
                ));
            }
        }
        range("epsilon", self.epsilon, self.epsilon >= 0.0, ">= 0")?;
        range("dg_alpha", self.dg_alpha, self.dg_alpha > 0.0, "> 0")?;
        if fem::check_higher_gradient(self.discretisation.degree, self.epsilon).is_err() {
            return Err(ScenarioError::Invalid(
                "epsilon > 0 needs discretisation.degree = \"p2\": P1 cannot carry the higher-gradient term".into(),
            ));
        }
        let steps = self.loading.steps as f64;
        range(
            "loading.steps",
            steps,
            (1.0..=1000.0).contains(&steps),
            "1 to 1000",
        )?;
        if let Some(r) = &self.loading.reverse_to {
            if !self.loading.reverse {
                return Err(ScenarioError::Invalid(
                    "loading.reverse_to needs loading.reverse = true: it is where the reverse leg ends".into(),
                ));
            }
            if r.len() != n {
                return Err(ScenarioError::Invalid(format!(
                    "loading.reverse_to has {} values for {n} holes: give one per hole",
                    r.len()
                )));
            }
            for (i, (&v, &u0)) in r.iter().zip(&self.particles.contraction).enumerate() {
                if !(v.is_finite() && v >= u0.min(0.0) && v <= u0.max(0.0)) {
                    return Err(ScenarioError::Invalid(format!(
                        "loading.reverse_to[{i}] = {} is out of range: allowed between 0 and particles.contraction[{i}] = {} (a partial return)",
                        energy::number(v),
                        energy::number(u0)
                    )));
                }
            }
        }
        self.validate_probes()?;
        let t = self.solver.gradient_tolerance;
        // Below 1e-14 a max-norm of a gradient sits in round-off: the line search fails.
        range("solver.gradient_tolerance", t, t >= 1e-14, ">= 1e-14")?;
        let c = self.solver.confirm_iterations as f64;
        range(
            "solver.confirm_iterations",
            c,
            c <= 100_000.0,
            "0 to 100000",
        )?;
        Ok(())
    }

    fn validate_probes(&self) -> Result<(), ScenarioError> {
        let p = &self.probes;
        if p.lines.len() > MAX_PROBE_LINES || p.points.len() > MAX_PROBE_POINTS {
            return Err(ScenarioError::Invalid(format!(
                "probes: {} lines and {} points; allowed at most {MAX_PROBE_LINES} lines and {MAX_PROBE_POINTS} points",
                p.lines.len(),
                p.points.len()
            )));
        }
        let finite = |field: String, x: [f64; 2]| {
            if x[0].is_finite() && x[1].is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::Invalid(format!(
                    "{field} = [{}, {}] is out of range: allowed finite coordinates",
                    energy::number(x[0]),
                    energy::number(x[1])
                )))
            }
        };
        for (i, l) in p.lines.iter().enumerate() {
            finite(format!("probes.lines[{i}].from"), l.from)?;
            finite(format!("probes.lines[{i}].to"), l.to)?;
            if l.from == l.to {
                return Err(ScenarioError::Invalid(format!(
                    "probes.lines[{i}]: from and to are the same point; a line needs two"
                )));
            }
            let n = l.samples as f64;
            range(
                &format!("probes.lines[{i}].samples"),
                n,
                (2.0..=MAX_LINE_SAMPLES as f64).contains(&n),
                "2 to 100000",
            )?;
        }
        for (i, &x) in p.points.iter().enumerate() {
            finite(format!("probes.points[{i}]"), x)?;
        }
        Ok(())
    }

    /// Expanding particles (u0 < 0) grow towards each other, the cuts and the outer boundary: at
    /// full expansion each gap must still hold one mesh size (half of one to a cut), or the
    /// starting field inverts cells.
    fn check_expansion_clearances(&self) -> Result<(), ScenarioError> {
        let holes = &self.geometry.holes;
        let growth = |i: usize| (-self.particles.contraction[i]).max(0.0);
        let too_close = |what: String, gap: f64, grown: f64, h: f64| {
            Err(ScenarioError::Invalid(format!(
                "{what} {gap:.4} apart, and expand by {grown:.4} in all at full load: less than {} would remain; expand less, move them apart or refine the mesh there",
                energy::number(h)
            )))
        };
        for i in 0..holes.len() {
            for j in 0..i {
                let grown = growth(i) + growth(j);
                if grown == 0.0 {
                    continue;
                }
                let (a, b) = (holes[j], holes[i]);
                let d = (a.centre[0] - b.centre[0]).hypot(a.centre[1] - b.centre[1]);
                let gap = d - a.radius - b.radius;
                let mid = [
                    0.5 * (a.centre[0] + b.centre[0]),
                    0.5 * (a.centre[1] + b.centre[1]),
                ];
                let h = self.mesh.size_at(&self.geometry, mid);
                if gap - grown < h {
                    return too_close(format!("particles {j} and {i} are"), gap, grown, h);
                }
            }
            let grown = growth(i);
            for (k, cut) in self.geometry.cuts.iter().enumerate() {
                if grown == 0.0 {
                    break;
                }
                let gap = fem::segment_distance(holes[i].centre, cut.a, cut.b) - holes[i].radius;
                let h = self
                    .mesh
                    .size_at(&self.geometry, cut.a)
                    .min(self.mesh.size_at(&self.geometry, cut.b));
                if gap - grown < 0.5 * h {
                    return too_close(format!("particle {i} and cut {k} are"), gap, grown, 0.5 * h);
                }
            }
            if grown > 0.0 {
                let gap = self.geometry.outer.clearance(holes[i].centre) - holes[i].radius;
                let h = self
                    .mesh
                    .size_at(&self.geometry, holes[i].centre)
                    .min(self.mesh.h);
                if gap - grown < h {
                    return too_close(
                        format!("particle {i} and the outer boundary are"),
                        gap,
                        grown,
                        h,
                    );
                }
            }
        }
        Ok(())
    }

    /// Checks the mesh sizes alone (callers that scale them check the sizes as written first).
    pub fn validate_mesh_sizes(&self) -> Result<(), ScenarioError> {
        range("mesh.h", self.mesh.h, self.mesh.h > 0.0, "> 0")?;
        self.mesh
            .validate(&self.geometry)
            .map_err(ScenarioError::Geometry)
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
