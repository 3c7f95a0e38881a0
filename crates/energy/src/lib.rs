//! Strain-energy densities of the fibrous extracellular matrix (Grekas et al. 2021, MODEL.md §1–2).
//!
//! Owns everything pointwise and nothing spatial: single-fibre laws ([`FibreLaw`]), their
//! orientation average over a uniform 2D network, exact in (I1, J) for even-polynomial laws
//! ([`ClosedFormAverage`], the paper's eq. 5.2) and numerical for any law
//! ([`NumericalAverage`]), the volume penalty Φ(J) = exp(A(b − J)) ([`VolumePenalty`]),
//! densities W(F) with analytic first Piola stress and tangent ([`StrainEnergy`]), the Table S1
//! presets ([`presets`]), principal stretches ([`principal_stretches`]), strong ellipticity
//! ([`knowles_sternberg`], [`min_acoustic_eigenvalue`]), energy wells and their rank-one
//! compatibility with the undeformed state ([`find_wells`]), the second variation at a state
//! over every perturbation of F ([`second_variation`]), the uniaxial stress–stretch
//! analysis ([`analyse_uniaxial`]), the deformed fibre orientation density
//! ([`fibre_orientation_density`]), and densities built from their parts with the landscape
//! report of them ([`DensitySpec`], [`landscape`]).
//!
//! Energies are per unit reference area, dimensionless (the fibre stiffness is the unit). The
//! averaged densities use the exact average, so Ŵ(I) = w(1) = 0; the paper's printed W̃ is
//! Ŵ + a/4. Evaluation allocates nothing.

mod density;
mod ellipticity;
mod error;
mod fibre;
mod invariant;
mod kinematics;
mod landscape;
pub mod lanes;
mod orientation;
pub mod presets;
mod stability;
mod uniaxial;
mod wells;

pub use density::{
    InvariantDensity, MAX_AVERAGE_POINTS, NumericalAverage, StrainEnergy, Tangent, cofactor, flat,
    principal_energy,
};
pub use ellipticity::{
    KnowlesSternberg, acoustic_tensor, knowles_sternberg, min_acoustic_eigenvalue,
};
pub use error::{EnergyError, number};
pub use fibre::{
    CubicLaw, EvenPolynomial, FibreLaw, MAX_EVEN_DEGREE, PaperLaw, collapse_law, snap_through_law,
};
pub use invariant::{
    ClosedFormAverage, InvariantDerivatives, InvariantEnergy, MAX_PENALTY_STEEPNESS, Penalised,
    PolyconvexGuess, VolumePenalty,
};
pub use kinematics::{PrincipalStretches, principal_stretches, rotation};
pub use landscape::{
    Density, DensityParameters, DensitySpec, EllipticityPoint, FibreLawKind, Landscape, landscape,
};
pub use lanes::{LANES, Lanes, Real};
pub use orientation::fibre_orientation_density;
pub use presets::{FibreDensity, FibreParameters, Preset};
pub use stability::{SecondVariation, second_variation};
pub use uniaxial::{
    Maxwell, UNIAXIAL_RANGE, UNIAXIAL_SAMPLES, UniaxialAnalysis, UniaxialPoint, analyse_uniaxial,
    standard_uniaxial_analysis, uniaxial_point,
};
pub use wells::{RankOneConnection, Well, WellSearch, find_wells, rank_one_connection};
