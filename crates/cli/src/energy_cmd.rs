//! `energy`: the landscape report of one strain-energy density.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use energy::{
    ClosedFormAverage, CubicLaw, EvenPolynomial, FibreLaw, InvariantDensity, KnowlesSternberg,
    NumericalAverage, PaperLaw, Penalised, Preset, StrainEnergy, UniaxialAnalysis, VolumePenalty,
    Well, WellSearch, analyse_uniaxial, find_wells, knowles_sternberg, min_acoustic_eigenvalue,
    presets, rotation, uniaxial_point,
};
use serde::Serialize;

use crate::input::{input_error, read_stretches};

/// A Table S1 preset on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PresetArg {
    Monostable,
    Bistable,
}

impl PresetArg {
    pub fn preset(self) -> Preset {
        match self {
            PresetArg::Monostable => Preset::Monostable,
            PresetArg::Bistable => Preset::Bistable,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FibreLawArg {
    /// S = λ⁵ − (a+1)λ³ + aλ (Methods eq. 5.1), closed-form average.
    Paper,
    /// S = λ³ − 1 (stable post-buckling), numerical average.
    Cubic,
    /// S = λ⁵ − λ, closed-form average.
    Collapse,
    /// S = λ⁵ − 3λ³/2 + λ/2, closed-form average.
    SnapThrough,
}

#[derive(Debug, Args)]
pub struct EnergyArgs {
    /// Parameter set of Supplementary Table S1 (a, A, b).
    #[arg(long, value_enum, default_value = "bistable")]
    preset: PresetArg,
    /// Single-fibre law that is averaged over orientations.
    #[arg(long = "fiber-law", value_enum, default_value = "paper")]
    fiber_law: FibreLawArg,
    /// Fibre-law parameter a (paper law only), 0 <= a < 1; overrides the preset.
    #[arg(long)]
    a: Option<f64>,
    /// Penalty steepness A > 0 in Φ(J) = exp(A(b − J)); overrides the preset.
    #[arg(long = "penalty-A", conflicts_with = "no_penalty")]
    penalty_a: Option<f64>,
    /// Penalty onset 0 < b < 1 in Φ(J) = exp(A(b − J)); overrides the preset.
    #[arg(long = "penalty-b", conflicts_with = "no_penalty")]
    penalty_b: Option<f64>,
    /// Leave out the volume penalty (Fig. 2b).
    #[arg(long)]
    no_penalty: bool,
    /// Directions of the numerical orientation average (cubic law), even, >= 4.
    #[arg(long, default_value_t = 256)]
    average_points: usize,
    /// CSV with header `l1,l2`: test strong ellipticity at these principal stretches.
    #[arg(long, value_name = "FILE.csv")]
    stretches: Option<PathBuf>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    json: bool,
    /// Write PNG plots into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Uniaxial scan range: λ1 in (0.05, 1.5].
pub const UNIAXIAL_RANGE: (f64, f64) = (0.05, 1.5);
const UNIAXIAL_SAMPLES: usize = 2000;

/// The density the arguments describe, with a one-line description.
pub struct Density {
    pub energy: Box<dyn StrainEnergy>,
    pub description: String,
    pub parameters: Parameters,
}

#[derive(Debug, Clone, Serialize)]
pub struct Parameters {
    pub preset: &'static str,
    pub fiber_law: FibreLawArg,
    pub a: Option<f64>,
    pub penalty_a: Option<f64>,
    pub penalty_b: Option<f64>,
    pub average_points: Option<usize>,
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

pub fn build_density(args: &EnergyArgs) -> anyhow::Result<Density> {
    let preset = args.preset.preset();
    let p = preset.parameters();
    let bad = |e: energy::EnergyError| input_error(e.to_string());
    if args.a.is_some() && args.fiber_law != FibreLawArg::Paper {
        return Err(input_error(
            "--a applies to --fiber-law paper only (the other laws have no parameter a)",
        ));
    }
    let penalty = if args.no_penalty {
        None
    } else {
        Some(
            VolumePenalty::new(
                args.penalty_a.unwrap_or(p.penalty_a),
                args.penalty_b.unwrap_or(p.penalty_b),
            )
            .map_err(bad)?,
        )
    };
    let penalty_text = penalty.map_or("no volume penalty".to_string(), |q| {
        format!("Φ(J) = exp({} ({} − J))", q.steepness(), q.onset())
    });
    let mut a_used = None;
    let mut points_used = None;
    let (energy, law_text): (Box<dyn StrainEnergy>, String) = match args.fiber_law {
        FibreLawArg::Paper => {
            let a = args.a.unwrap_or(p.a);
            let law = PaperLaw::new(a).map_err(bad)?;
            a_used = Some(a);
            (
                closed_form_density(&law.even_polynomial().expect("even"), penalty),
                format!("S = λ⁵ − (a+1)λ³ + aλ, a = {a}, closed-form average"),
            )
        }
        FibreLawArg::Collapse => (
            closed_form_density(&energy::collapse_law(1.0).map_err(bad)?, penalty),
            "S = λ⁵ − λ (collapse), closed-form average".into(),
        ),
        FibreLawArg::SnapThrough => (
            closed_form_density(&energy::snap_through_law(1.0).map_err(bad)?, penalty),
            "S = λ⁵ − 3λ³/2 + λ/2 (snap-through), closed-form average".into(),
        ),
        FibreLawArg::Cubic => {
            let n = args.average_points;
            let s =
                NumericalAverage::new(CubicLaw::new(1.0).map_err(bad)?, n, penalty).map_err(bad)?;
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
            preset.name()
        ),
        parameters: Parameters {
            preset: preset.name(),
            fiber_law: args.fiber_law,
            a: a_used,
            penalty_a: penalty.map(|q| q.steepness()),
            penalty_b: penalty.map(|q| q.onset()),
            average_points: points_used,
        },
    })
}

#[derive(Debug, Serialize)]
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

/// Everything the report prints; serialised as the `--json` contract.
#[derive(Debug, Serialize)]
pub struct Landscape {
    pub description: String,
    pub parameters: Parameters,
    pub small_strain_shear_modulus: f64,
    pub wells: Vec<Well>,
    pub uniaxial: UniaxialAnalysis,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ellipticity: Option<Vec<EllipticityPoint>>,
}

fn ellipticity_at(s: &dyn StrainEnergy, l1: f64, l2: f64) -> anyhow::Result<EllipticityPoint> {
    let ks: KnowlesSternberg = knowles_sternberg(s, l1, l2).ok_or_else(|| {
        input_error(format!(
            "stretches ({l1}, {l2}): the energy is infinite there"
        ))
    })?;
    // The direct check runs on a rotated F with the same stretches, so the two are independent.
    let f = rotation(0.37) * nalgebra::Matrix2::new(l1, 0.0, 0.0, l2) * rotation(-1.21);
    let (acoustic_min, _) = min_acoustic_eigenvalue(s, &f, 180).expect("finite energy");
    Ok(EllipticityPoint {
        l1,
        l2,
        elliptic: ks.is_elliptic(),
        min_margin: ks.min_margin(),
        acoustic_min,
    })
}

pub fn landscape(density: &Density, stretches: Option<&[(f64, f64)]>) -> anyhow::Result<Landscape> {
    let s = density.energy.as_ref();
    let ellipticity = stretches
        .map(|pts| {
            pts.iter()
                .map(|&(l1, l2)| ellipticity_at(s, l1, l2))
                .collect()
        })
        .transpose()?;
    Ok(Landscape {
        description: density.description.clone(),
        parameters: density.parameters.clone(),
        small_strain_shear_modulus: presets::small_strain_shear_modulus(s),
        wells: find_wells(s, &WellSearch::default()),
        uniaxial: analyse_uniaxial(s, UNIAXIAL_RANGE.0, UNIAXIAL_RANGE.1, UNIAXIAL_SAMPLES),
        ellipticity,
    })
}

fn print_report(l: &Landscape, s: &dyn StrainEnergy) {
    let search = WellSearch::default();
    println!("Energy landscape: {}", l.description);
    println!(
        "Small-strain shear modulus μ = {:.4}",
        l.small_strain_shear_modulus
    );
    println!();
    println!(
        "Wells (strict local minima of W(λ1, λ2), {} ≤ λ ≤ {}):",
        search.lo, search.hi
    );
    println!(
        "  {:>8} {:>8} {:>12} {:>8}  {:<10} rank-one connection to I",
        "λ1", "λ2", "W", "ρ/ρ0", "compatible"
    );
    for w in &l.wells {
        let conn = w
            .rank_one
            .map_or("none (λ1 ≤ 1 ≤ λ2 fails)".to_string(), |c| {
                format!(
                    "a = ({:+.4}, {:+.4}), n = ({:+.4}, {:+.4})",
                    c.a[0], c.a[1], c.n[0], c.n[1]
                )
            });
        println!(
            "  {:>8.4} {:>8.4} {:>12.4e} {:>8.3}  {:<10} {conn}",
            w.lambda1,
            w.lambda2,
            w.energy,
            w.density_ratio,
            if w.compatible { "yes" } else { "no" }
        );
    }
    println!();
    let (lo, hi) = UNIAXIAL_RANGE;
    println!("Uniaxial λ1 ↦ W(λ1, 1), {lo} < λ1 ≤ {hi}, S1 = ∂W/∂λ1:");
    if l.uniaxial.unstable.is_empty() {
        println!("  dS1/dλ1 > 0 throughout: uniaxially stable");
    }
    for [a, b] in &l.uniaxial.unstable {
        println!("  unstable (dS1/dλ1 < 0) for {a:.4} < λ1 < {b:.4}");
    }
    let zeros: Vec<String> = l
        .uniaxial
        .zero_stress
        .iter()
        .map(|&z| {
            let stable = uniaxial_point(s, z).slope > 0.0;
            format!("{z:.4} ({})", if stable { "stable" } else { "unstable" })
        })
        .collect();
    println!("  zero stress at λ1 = {}", zeros.join(", "));
    match &l.uniaxial.maxwell {
        Some(m) => println!(
            "  Maxwell stress S0 = {:.5}: phases λd = {:.4} and λu = {:.4} coexist",
            m.stress, m.lambda_d, m.lambda_u
        ),
        None => {
            println!("  no Maxwell construction (no unstable interval between two stable branches)")
        }
    }
    if let Some(points) = &l.ellipticity {
        println!();
        println!("Strong ellipticity (Knowles–Sternberg; acoustic-tensor minimum as a check):");
        println!(
            "  {:>8} {:>8} {:>9} {:>12} {:>12}",
            "λ1", "λ2", "elliptic", "KS margin", "min eig Q"
        );
        for p in points {
            println!(
                "  {:>8.4} {:>8.4} {:>9} {:>12.4e} {:>12.4e}",
                p.l1,
                p.l2,
                if p.elliptic { "yes" } else { "no" },
                p.min_margin,
                p.acoustic_min
            );
        }
    }
}

pub fn run(args: &EnergyArgs) -> anyhow::Result<()> {
    let density = build_density(args)?;
    let stretches = args.stretches.as_deref().map(read_stretches).transpose()?;
    let l = landscape(&density, stretches.as_deref())?;
    if let Some(dir) = &args.plot {
        let written = crate::plot::landscape_plots(dir, density.energy.as_ref(), &l)?;
        for p in written {
            eprintln!("wrote {}", p.display());
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&l)?);
    } else {
        print_report(&l, density.energy.as_ref());
    }
    Ok(())
}
