//! A density described by its parts ([`DensitySpec`]: preset, fibre law, parameter overrides,
//! penalty) and the landscape report of it ([`Landscape`]: wells, uniaxial stability,
//! ellipticity at given stretches), as the `energy` command prints and serialises them.

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use crate::density::{InvariantDensity, NumericalAverage, StrainEnergy};
use crate::ellipticity::{knowles_sternberg, min_acoustic_eigenvalue};
use crate::error::EnergyError;
use crate::fibre::{CubicLaw, EvenPolynomial, FibreLaw, PaperLaw, collapse_law, snap_through_law};
use crate::invariant::{ClosedFormAverage, Penalised, VolumePenalty};
use crate::kinematics::rotation;
use crate::presets::{Preset, small_strain_shear_modulus};
use crate::stability::{SecondVariation, second_variation};
use crate::uniaxial::{UniaxialAnalysis, standard_uniaxial_analysis};
use crate::wells::{Well, WellSearch, find_wells};

/// The single-fibre law that is averaged over orientations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FibreLawKind {
    /// S = λ⁵ − (a+1)λ³ + aλ (Methods eq. 5.1), closed-form average.
    Paper,
    /// S = λ³ − 1 (stable post-buckling), numerical average.
    Cubic,
    /// S = λ⁵ − λ, closed-form average.
    Collapse,
    /// S = λ⁵ − 3λ³/2 + λ/2, closed-form average.
    SnapThrough,
}

impl FibreLawKind {
    pub const ALL: [FibreLawKind; 4] =
        [Self::Paper, Self::Cubic, Self::Collapse, Self::SnapThrough];

    /// The name in files and on the command line, as serde spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Cubic => "cubic",
            Self::Collapse => "collapse",
            Self::SnapThrough => "snap-through",
        }
    }

    /// The law, in a line.
    pub fn formula(self) -> &'static str {
        match self {
            Self::Paper => "S = λ⁵ − (a+1)λ³ + aλ (Methods eq. 5.1), closed-form average",
            Self::Cubic => "S = λ³ − 1 (stable post-buckling), numerical average",
            Self::Collapse => "S = λ⁵ − λ, closed-form average",
            Self::SnapThrough => "S = λ⁵ − 3λ³/2 + λ/2, closed-form average",
        }
    }
}

/// A density by its parts: a Table S1 preset whose parameters may be overridden, the fibre
/// law, and the volume penalty (or none).
#[derive(Debug, Clone, PartialEq)]
pub struct DensitySpec {
    pub preset: Preset,
    pub fibre_law: FibreLawKind,
    /// Fibre-law parameter a of the paper law (the preset's when `None`).
    pub a: Option<f64>,
    pub penalty_a: Option<f64>,
    pub penalty_b: Option<f64>,
    pub no_penalty: bool,
    /// Directions of the numerical average (cubic law only).
    pub average_points: usize,
}

/// The parameters a density was built with, as reported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DensityParameters {
    pub preset: &'static str,
    pub fiber_law: FibreLawKind,
    pub a: Option<f64>,
    pub penalty_a: Option<f64>,
    pub penalty_b: Option<f64>,
    pub average_points: Option<usize>,
}

/// A built density with a one-line description.
pub struct Density {
    pub energy: Box<dyn StrainEnergy>,
    pub description: String,
    pub parameters: DensityParameters,
}

fn closed_form_density(
    law: &EvenPolynomial,
    penalty: Option<VolumePenalty>,
) -> Box<dyn StrainEnergy> {
    let bulk = ClosedFormAverage::new(law);
    match penalty {
        Some(penalty) => Box::new(InvariantDensity(Penalised { bulk, penalty })),
        None => Box::new(InvariantDensity(bulk)),
    }
}

impl DensitySpec {
    pub fn build(&self) -> Result<Density, EnergyError> {
        let p = self.preset.parameters();
        let penalty = if self.no_penalty {
            None
        } else {
            Some(VolumePenalty::new(
                self.penalty_a.unwrap_or(p.penalty_a),
                self.penalty_b.unwrap_or(p.penalty_b),
            )?)
        };
        let penalty_text = penalty.map_or("no volume penalty".to_string(), |q| {
            format!(
                "Φ(J) = exp({} ({} − J))",
                crate::number(q.steepness()),
                crate::number(q.onset())
            )
        });
        let mut a_used = None;
        let mut points_used = None;
        let (energy, law_text): (Box<dyn StrainEnergy>, String) = match self.fibre_law {
            FibreLawKind::Paper => {
                let a = self.a.unwrap_or(p.a);
                let law = PaperLaw::new(a)?;
                a_used = Some(a);
                (
                    closed_form_density(&law.even_polynomial().expect("even"), penalty),
                    format!(
                        "S = λ⁵ − (a+1)λ³ + aλ, a = {}, closed-form average",
                        crate::number(a)
                    ),
                )
            }
            FibreLawKind::Collapse => (
                closed_form_density(&collapse_law(1.0)?, penalty),
                "S = λ⁵ − λ (collapse), closed-form average".into(),
            ),
            FibreLawKind::SnapThrough => (
                closed_form_density(&snap_through_law(1.0)?, penalty),
                "S = λ⁵ − 3λ³/2 + λ/2 (snap-through), closed-form average".into(),
            ),
            FibreLawKind::Cubic => {
                let n = self.average_points;
                let s = NumericalAverage::new(CubicLaw::new(1.0)?, n, penalty)?;
                points_used = Some(n);
                (
                    Box::new(s),
                    format!("S = λ³ − 1 (post-buckling), trapezoidal average on {n} directions"),
                )
            }
        };
        Ok(Density {
            energy,
            description: format!(
                "{} preset; fibre law {law_text}; {penalty_text}",
                self.preset.name()
            ),
            parameters: DensityParameters {
                preset: self.preset.name(),
                fiber_law: self.fibre_law,
                a: a_used,
                penalty_a: penalty.map(|q| q.steepness()),
                penalty_b: penalty.map(|q| q.onset()),
                average_points: points_used,
            },
        })
    }
}

/// Strong ellipticity at one pair of principal stretches.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EllipticityPoint {
    pub l1: f64,
    pub l2: f64,
    /// Knowles–Sternberg verdict.
    pub elliptic: bool,
    /// Smallest Knowles–Sternberg margin (negative where it fails).
    pub min_margin: f64,
    /// Direct check: min over directions of the smallest acoustic-tensor eigenvalue.
    pub acoustic_min: f64,
}

/// Everything the landscape report says of a density.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Landscape {
    pub description: String,
    pub parameters: DensityParameters,
    pub small_strain_shear_modulus: f64,
    pub wells: Vec<Well>,
    /// The second variation over all 2×2 perturbations of F at each well, in `wells`' order
    /// (`None` where the energy is +∞).
    pub well_second_variations: Vec<Option<SecondVariation>>,
    pub uniaxial: UniaxialAnalysis,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ellipticity: Option<Vec<EllipticityPoint>>,
}

fn ellipticity_at(s: &dyn StrainEnergy, l1: f64, l2: f64) -> Result<EllipticityPoint, EnergyError> {
    let infinite = EnergyError::InfiniteAt { l1, l2 };
    let ks = knowles_sternberg(s, l1, l2).ok_or(infinite.clone())?;
    // The direct check runs on a rotated F with the same stretches, so the two are independent.
    let f = rotation(0.37) * Matrix2::new(l1, 0.0, 0.0, l2) * rotation(-1.21);
    let (acoustic_min, _) = min_acoustic_eigenvalue(s, &f, 180).ok_or(infinite)?;
    Ok(EllipticityPoint {
        l1,
        l2,
        elliptic: ks.is_elliptic(),
        min_margin: ks.min_margin(),
        acoustic_min,
    })
}

/// The landscape of `density`, with ellipticity at `stretches` (λ1, λ2) when given.
pub fn landscape(
    density: &Density,
    stretches: Option<&[(f64, f64)]>,
) -> Result<Landscape, EnergyError> {
    let s = density.energy.as_ref();
    let ellipticity = stretches
        .map(|pts| {
            pts.iter()
                .map(|&(l1, l2)| ellipticity_at(s, l1, l2))
                .collect()
        })
        .transpose()?;
    let wells = find_wells(s, &WellSearch::default());
    let well_second_variations = wells
        .iter()
        .map(|w| second_variation(s, w.lambda1, w.lambda2))
        .collect();
    Ok(Landscape {
        description: density.description.clone(),
        parameters: density.parameters.clone(),
        small_strain_shear_modulus: small_strain_shear_modulus(s),
        wells,
        well_second_variations,
        uniaxial: standard_uniaxial_analysis(s),
        ellipticity,
    })
}
