//! `energy`: the landscape report of one strain-energy density. The density and the report
//! come from the `energy` crate ([`DensitySpec`], [`landscape`]); this parses and prints.

use std::path::PathBuf;

use clap::Args;
use energy::{
    Density, DensitySpec, FibreLawKind, Landscape, Preset, StrainEnergy, UNIAXIAL_RANGE,
    WellSearch, landscape, uniaxial_point,
};

use crate::input::{input_error, read_stretches};
use crate::named::named;

#[derive(Debug, Args)]
pub struct EnergyArgs {
    /// Parameter set of Supplementary Table S1 (a, A, b).
    #[arg(long, value_parser = named::<Preset>(), default_value = "bistable")]
    preset: Preset,
    /// Single-fibre law that is averaged over orientations.
    #[arg(long = "fiber-law", value_parser = named::<FibreLawKind>(), default_value = "paper")]
    fiber_law: FibreLawKind,
    /// Fibre-law parameter a (paper law only), 0 <= a < 1; overrides the preset.
    #[arg(long, allow_negative_numbers = true)]
    a: Option<f64>,
    /// Penalty steepness 0 < A <= 1000 in Φ(J) = exp(A(b − J)); overrides the preset.
    #[arg(
        long = "penalty-A",
        conflicts_with = "no_penalty",
        allow_negative_numbers = true
    )]
    penalty_a: Option<f64>,
    /// Penalty onset 0 < b < 1 in Φ(J) = exp(A(b − J)); overrides the preset.
    #[arg(
        long = "penalty-b",
        conflicts_with = "no_penalty",
        allow_negative_numbers = true
    )]
    penalty_b: Option<f64>,
    /// Leave out the volume penalty (Fig. 2b).
    #[arg(long)]
    no_penalty: bool,
    /// Directions of the numerical orientation average (cubic law), even, 4 to 10000.
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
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

/// The density the arguments describe.
pub fn build_density(args: &EnergyArgs) -> anyhow::Result<Density> {
    if args.a.is_some() && args.fiber_law != FibreLawKind::Paper {
        return Err(input_error(
            "--a applies to --fiber-law paper only (the other laws have no parameter a)",
        ));
    }
    DensitySpec {
        preset: args.preset,
        fibre_law: args.fiber_law,
        a: args.a,
        penalty_a: args.penalty_a,
        penalty_b: args.penalty_b,
        no_penalty: args.no_penalty,
        average_points: args.average_points,
    }
    .build()
    .map_err(|e| input_error(e.to_string()))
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
    println!(
        "Second variation at each well, over all 2×2 perturbations of F (eigenvalues of ∂²W/∂F∂F):"
    );
    println!(
        "  {:>8} {:>8} {:>10} {:>44} {:>10} {:>11} {:>11}",
        "λ1", "λ2", "|P|", "eigenvalues", "α", "KS margin", "shear t⁴"
    );
    for (w, v) in l.wells.iter().zip(&l.well_second_variations) {
        let Some(v) = v else { continue };
        let e = v.hessian_eigenvalues;
        // With λ1 = λ2 the shear costs energy at second order (α = μ): no quartic to report.
        let quartic = if (w.lambda2 - w.lambda1).abs() > 1e-6 {
            format!("{:.3e}", v.shear_quartic)
        } else {
            "—".to_string()
        };
        println!(
            "  {:>8.4} {:>8.4} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>11.2e} {:>11}",
            w.lambda1,
            w.lambda2,
            v.stress_norm,
            e[0],
            e[1],
            e[2],
            e[3],
            v.alpha,
            v.ellipticity_margin,
            quartic
        );
    }
    println!(
        "  (at a stress-free well with λ1 ≠ λ2 the rotation and the shear along the principal axes both cost nothing at second order; \"shear t⁴\" is the quartic coefficient of W along that shear)"
    );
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

/// The plot directory, created now if missing and checked writable, before any work.
fn prepare_plot_dir(dir: &std::path::Path) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(input_error(format!(
            "--plot {}: exists and is not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| input_error(format!("--plot {}: cannot create it: {e}", dir.display())))?;
    crate::output::probe_writable(dir)
        .map_err(|e| input_error(format!("--plot {}: cannot write there: {e}", dir.display())))
}

pub fn run(args: &EnergyArgs) -> anyhow::Result<()> {
    let density = build_density(args)?;
    let stretches = args.stretches.as_deref().map(read_stretches).transpose()?;
    if let Some(dir) = &args.plot {
        prepare_plot_dir(dir)?;
    }
    let l = landscape(&density, stretches.as_deref()).map_err(|e| input_error(e.to_string()))?;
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
