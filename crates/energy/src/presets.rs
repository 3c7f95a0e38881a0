//! The paper's parameter sets (Supplementary Table S1) and the initial-guess density.

use serde::{Deserialize, Serialize};

use crate::density::{InvariantDensity, StrainEnergy, flat};
use crate::error::EnergyError;
use crate::fibre::PaperLaw;
use crate::invariant::{ClosedFormAverage, Penalised, PolyconvexGuess, VolumePenalty};

/// W*(F) = Ŵ(F) + Φ(det F) with Ŵ the exact closed-form average of the paper's fibre law
/// (W*(I) = Φ(1), about 10⁻²⁸ for both presets).
pub type FibreDensity = InvariantDensity<Penalised<ClosedFormAverage>>;

/// The constitutive parameters of Table S1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FibreParameters {
    /// a_m of the fibre law.
    pub a: f64,
    /// Penalty steepness A.
    pub penalty_a: f64,
    /// Penalty onset b.
    pub penalty_b: f64,
}

/// The two named parameter sets of Table S1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// a = 0, A = 80, b = 0.22: one well; bistable only under compressive stress.
    Monostable,
    /// a = 0.4696, A = 80, b = 0.11: two compatible wells of equal height.
    Bistable,
}

impl Preset {
    pub const ALL: [Preset; 2] = [Preset::Monostable, Preset::Bistable];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Monostable => "monostable",
            Preset::Bistable => "bistable",
        }
    }

    pub fn parameters(self) -> FibreParameters {
        match self {
            Preset::Monostable => FibreParameters {
                a: 0.0,
                penalty_a: 80.0,
                penalty_b: 0.22,
            },
            Preset::Bistable => FibreParameters {
                a: 0.4696,
                penalty_a: 80.0,
                penalty_b: 0.11,
            },
        }
    }

    pub fn density(self) -> FibreDensity {
        fibre_density(&self.parameters()).expect("Table S1 parameters are in range")
    }
}

impl std::str::FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown preset '{s}': allowed monostable, bistable"))
    }
}

/// W* for any parameters in range (0 ≤ a < 1, A > 0, 0 < b < 1).
pub fn fibre_density(p: &FibreParameters) -> Result<FibreDensity, EnergyError> {
    let law = PaperLaw::new(p.a)?;
    Ok(InvariantDensity(Penalised {
        bulk: ClosedFormAverage::of(&law).expect("the paper's law is an even polynomial"),
        penalty: VolumePenalty::new(p.penalty_a, p.penalty_b)?,
    }))
}

pub fn monostable() -> FibreDensity {
    Preset::Monostable.density()
}

pub fn bistable() -> FibreDensity {
    Preset::Bistable.density()
}

/// The polyconvex density of the authors' initial-guess solve (MODEL.md §5).
pub fn polyconvex_guess() -> InvariantDensity<PolyconvexGuess> {
    InvariantDensity(PolyconvexGuess)
}

/// Small-strain shear modulus μ = ∂P12/∂F12 at F = I (for f(I1, J) densities, μ = 2 ∂f/∂I1).
pub fn small_strain_shear_modulus<S: StrainEnergy + ?Sized>(s: &S) -> f64 {
    let (_, _, t) = s.energy_stress_tangent(&nalgebra::Matrix2::identity());
    t[(flat(0, 1), flat(0, 1))]
}
