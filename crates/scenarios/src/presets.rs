//! The paper's cases as ready-made scenarios (MODEL.md §6).
//!
//! Where the paper disagrees with itself, the presets follow the measured geometry and the
//! authors' code:
//! - **Contraction of Fig. 3a,b**: Table S2's radii, 75.8 → 52 and 72.6 → 49.6 µm (31.4 % and
//!   31.7 %), not the text's u0/R = 38 %: the table is what was measured, per particle.
//! - **Expansion of Fig. 4d–f**: Table S2's 21.7 → 38.1 µm (75.6 %), not the caption's 50 %.
//! - **Shear modulus**: the functional as written (MODEL.md) has small-strain shear modulus
//!   (1 − a)/4, 0.133 for the bistable density; the 0.1 the text quotes is not used anywhere,
//!   and `ecm-remodel energy` reports the modulus of the density actually built.
//! - **DG penalty of G_ε**: `dg_alpha = 24`, the authors' code's (α/2)/h_e = 12/h_e, not the
//!   60/h_e printed in the Methods; a scenario may set another α.
//! - **Units**: Table S2's micrometres scaled so that the mean initial particle radius is 2,
//!   the radius of the authors' examples, in an outer disk of radius 15.

use energy::Preset;
use fem::{Circle, Geometry, LocalSize, MeshSizing, ParticleModel};

use crate::error::ScenarioError;
pub use crate::preset_names::PRESETS;
use crate::scenario::{
    Discretisation, Loading, Material, OuterBoundary, Particles, ProbeLine, Probes, RectangleSides,
    Scenario, SideCondition, Solver,
};

/// Micrometres to model units: the mean initial particle radius becomes 2 (MODEL.md §6).
fn scale(radii_um: &[f64]) -> f64 {
    2.0 / (radii_um.iter().sum::<f64>() / radii_um.len() as f64)
}

pub fn preset(name: &str) -> Result<Scenario, ScenarioError> {
    match name {
        "tether-pair" => Ok(tether_pair()),
        "tether-pair-adaptive" => Ok(tether_pair_adaptive()),
        "tether-pair-p1" => Ok(tether_pair_p1()),
        "reference-pair" => Ok(reference_pair()),
        "smooth-pair" => Ok(smooth_pair()),
        "single-particle" => Ok(single_particle(PRESETS[5], 50.1, 25.3)),
        "expanding-particle" => Ok(expanding_particle()),
        "cycle-pair" => Ok(cycle_pair(PRESETS[7], Preset::Bistable)),
        "cycle-pair-monostable" => Ok(cycle_pair(PRESETS[8], Preset::Monostable)),
        "full-contact-pair" => Ok(full_contact_pair()),
        "enveloping-pair" => Ok(enveloping_pair()),
        "epsilon-pair-0" => Ok(epsilon_pair(PRESETS[11], 0.0)),
        "epsilon-pair-0.01R" => Ok(epsilon_pair(PRESETS[12], 0.01)),
        "epsilon-pair-0.05R" => Ok(epsilon_pair(PRESETS[13], 0.05)),
        "epsilon-pair-0.1R" => Ok(epsilon_pair(PRESETS[14], 0.1)),
        "mesh-pair-coarse" => Ok(mesh_pair(PRESETS[15], 0.14)),
        "mesh-pair-fine" => Ok(mesh_pair(PRESETS[16], 0.07)),
        "crack-pair" => Ok(crack_pair()),
        "cluster-pair-k1-fixed" => Ok(cluster_pair(PRESETS[18], false)),
        "cluster-pair-k1-free" => Ok(cluster_pair(PRESETS[19], true)),
        "acini" => Ok(acini()),
        "epsilon-rectangle" => Ok(epsilon_rectangle()),
        "tether-pair-0.02R" => Ok(tether_pair_converged()),
        "tether-pair-fixed" => Ok(tether_pair_fixed()),
        other => Err(ScenarioError::UnknownPreset {
            name: other.to_string(),
            suggestion: crate::suggest::nearest(other, PRESETS.iter().map(|(p, _)| *p)),
        }),
    }
}

/// A preset of active particles (stiff, k = 10, free centres) with `contraction` per hole, in a
/// fixed outer boundary, P1, ε = 0, the default solver, `steps` load steps.
fn active_particles(
    (name, description): (&str, &str),
    geometry: Geometry,
    mesh: MeshSizing,
    material: Preset,
    contraction: Vec<f64>,
    steps: usize,
) -> Scenario {
    Scenario {
        name: name.into(),
        description: description.into(),
        geometry,
        mesh,
        discretisation: Discretisation::default(),
        material: Material::of(material),
        particles: Particles {
            contraction_percent: None,
            model: ParticleModel::StiffParticle,
            k: 10.0,
            free_centres: true,
            contraction,
        },
        outer_boundary: OuterBoundary::Fixed,
        epsilon: 0.0,
        dg_alpha: 24.0,
        loading: Loading {
            steps,
            ..Loading::default()
        },
        solver: Solver::default(),
        probes: Probes::default(),
    }
}

/// Table S2, Fig. 3a,b: [`tether_pair_fixed`] refined by the band-following marker
/// (`band_cell_size` 0.035, half the preset's finest cells, within R/4 of the (nearly)
/// densified matrix, and Dörfler's set of the gradient jumps) until its cycle estimate says
/// converged: measured 2026-12-24, 11 cycles, 115 515 cells, 577 s on 2 cores, energy
/// 0.805453, densified area 6.55, tether width 0.437, estimated within 2.3·10⁻⁴, 3.8 % and
/// 3·10⁻⁶ (docs/guide/accuracy.md, band-following refinement).
pub fn tether_pair() -> Scenario {
    let mut s = tether_pair_fixed();
    s.name = PRESETS[0].0.into();
    s.description = PRESETS[0].1.into();
    s.discretisation.adaptive_cycles = 20;
    s.discretisation.band_cell_size = 0.035;
    s
}

/// Table S2, Fig. 3a,b: radii 75.8 and 72.6 µm, centre distance 227.7 µm, contracted radii 52
/// and 49.6 µm, scaled so that the mean radius is 2; the paper's discretisation, P2 on cells
/// curved along the circles, with the higher-gradient term at ε = 0.01 R = 0.02 (R = 2, the mean
/// radius), and a gradient tolerance of 10⁻⁶: at the authors' 10⁻⁵ the last load step stops on
/// a slow stretch of the descent, 5.6·10⁻³ (relative) above the state that 10⁻⁶ and 10⁻⁷ both
/// reach (their energies agree to 3·10⁻⁹), with less than half its densified area. On its own
/// mesh, with no adaptive cycles: not a converged discretisation (on a refinement ladder the
/// energy and densified area still move by 0.2–0.3 % and 12–24 % per level,
/// [`error_estimate`]); [`tether_pair`] refines it until it is.
pub fn tether_pair_fixed() -> Scenario {
    let mut s = tether_pair_p1();
    s.name = PRESETS[23].0.into();
    s.description = PRESETS[23].1.into();
    regularised(s)
}

/// [`tether_pair_fixed`] with ε = 0.02 R = 0.04: on the refinement ladder of
/// docs/convergence/tether-pair-0.02R (P2, curved cells, 5 651 to 361 664 cells) every
/// quantity's differences between levels shrink, the energy's at order 2.1–2.2, and at the
/// preset's sizes the energy is within 7·10⁻⁵ (relative) and the densified area within 0.4 %
/// of the finest level. The price is the figure's look: a diffuse densified band across the
/// middle of the gap, about 1.0 wide with ρ/ρ0 up to 2.05, that reaches neither particle (the
/// run's `tether` flag is false), and no radial bands, where ε = 0.01 R gives a tether of two
/// strands and four bands.
pub fn tether_pair_converged() -> Scenario {
    let mut s = tether_pair_fixed();
    s.name = PRESETS[22].0.into();
    s.description = PRESETS[22].1.into();
    s.epsilon = 0.04;
    // data/sweeps/tolerance-0.02R.toml: at 10⁻⁵ the energy is 3·10⁻¹¹ (relative) from the
    // 10⁻⁷ state and the densified area the same to 10⁻⁷, far below a tenth of the
    // discretisation error (7·10⁻⁵, 0.8 %); 10⁻⁴ moves the area by
    // 0.2 %, more than that tenth.
    s.solver.gradient_tolerance = 1e-5;
    s
}

/// [`tether_pair_fixed`] on its mesh at twice the sizes (5 651 cells), refined adaptively in 13
/// cycles (Dörfler marking of half the gradient-jump indicator; docs/convergence, adaptive
/// refinement): 22 270 cells, energy 0.806794, below the uniform ladder's 361 664-cell level
/// (0.806884). Which cells are marked
/// depends on where each cycle's minimisation stopped (within the gradient tolerance), so a
/// change at round-off parts the meshes after a few cycles: builds that differed so ended at
/// 22 270, 22 322 and 22 995 cells, energies within 2.7·10⁻⁵. One whose load steps stopped on
/// a slow stretch (before the plateau check) ended 3·10⁻⁴ higher.
pub fn tether_pair_adaptive() -> Scenario {
    let mut s = tether_pair_fixed();
    s.name = PRESETS[1].0.into();
    s.description = PRESETS[1].1.into();
    s.mesh.scale(2.0);
    s.discretisation.adaptive_cycles = 13;
    s
}

/// [`tether_pair`] with P1 and ε = 0, the discretisation of the project's first presets: fast,
/// and the bands are one cell wide, so their number and the energy move with the mesh
/// (Fig. 1f).
pub fn tether_pair_p1() -> Scenario {
    let s = scale(&[75.8, 72.6]);
    let (r1, r2, d) = (75.8 * s, 72.6 * s, 227.7 * s);
    let mut pair = active_particles(
        PRESETS[2],
        Geometry::disk_with_pair(15.0, 0.5 * d, [r1, r2]),
        pair_sizes(),
        Preset::Bistable,
        vec![(75.8 - 52.0) * s, (72.6 - 49.6) * s],
        4,
    );
    // Fig. 6a,b: a profile across the tether, midway between the particles' facing sides;
    // Fig. 6e: the fibre distribution there in a strand (centred at y = ±0.58 on the default
    // mesh of tether-pair) and between the strands.
    let mid = 0.5 * (r1 - r2);
    pair.probes = Probes {
        frame: fem::Frame::Reference,
        lines: vec![ProbeLine {
            from: [mid, -1.2],
            to: [mid, 1.2],
            samples: 241,
        }],
        points: vec![[mid, 0.58], [mid, 0.0]],
    };
    pair
}

/// The mesh of the particle pairs of Table S2: 0.07 within 1.2 of each particle and in a
/// band 1.6 either side of the line of centres, 1 elsewhere.
fn pair_sizes() -> MeshSizing {
    MeshSizing {
        h: 1.0,
        local: vec![
            LocalSize::NearHoles {
                h: 0.07,
                distance: 1.2,
            },
            LocalSize::BetweenHoles {
                a: 0,
                b: 1,
                h: 0.07,
                half_width: 1.6,
            },
        ],
    }
}

/// The authors' `example.py` (outer radius 15 fixed, particles of radius 2 at (±4, 0), u0 = 1).
pub fn reference_pair() -> Scenario {
    active_particles(
        PRESETS[3],
        Geometry::disk_with_pair(15.0, 4.0, [2.0, 2.0]),
        // h = 0.3175 gives 24 276 triangles, the count of the authors' mshr mesh at resolution 80 (24 377).
        MeshSizing::uniform(0.3175),
        Preset::Monostable,
        vec![1.0, 1.0],
        1,
    )
}

/// The smooth verification case of the refinement ladders: the reference pair at 5 %
/// contraction with fixed centres, where the monostable matrix stays in one phase and the
/// solution is smooth, so the observed orders can be set against theory (P1: energy 2, L2 2,
/// H1 1; P2 on curved cells: energy 4, L2 3, H1 2). P2, a coarse uniform mesh (level 0 of a
/// ladder) and a gradient tolerance of 10⁻⁷: on levels 0–2 the energies then agree with those
/// at 10⁻¹⁰ (where the line search stalls near 10⁻⁹) to 3·10⁻¹³ relative, far below the
/// discretisation error (3·10⁻⁷ relative at level 2 of P2), at a fifth of the evaluations.
pub fn smooth_pair() -> Scenario {
    let mut s = reference_pair();
    s.name = PRESETS[4].0.into();
    s.description = PRESETS[4].1.into();
    s.mesh = MeshSizing {
        h: 1.2,
        local: vec![LocalSize::NearHoles {
            h: 0.3,
            distance: 2.0,
        }],
    };
    s.discretisation.degree = fem::Degree::P2;
    s.particles.free_centres = false;
    s.set_contraction_percent(5.0);
    s.solver.gradient_tolerance = 1e-7;
    s
}

/// One particle of radius `from_um` whose radius becomes `to_um` (Table S2), scaled to radius 2,
/// centred in a fixed disk of radius 15.
fn single_particle(preset: (&str, &str), from_um: f64, to_um: f64) -> Scenario {
    let s = scale(&[from_um]);
    active_particles(
        preset,
        Geometry::disk_with_holes(
            15.0,
            vec![Circle {
                centre: [0.0, 0.0],
                radius: 2.0,
            }],
        ),
        MeshSizing {
            h: 1.0,
            local: vec![LocalSize::NearHoles {
                h: 0.1,
                distance: 2.0,
            }],
        },
        Preset::Bistable,
        vec![(from_um - to_um) * s],
        4,
    )
}

/// Fig. 4d–f, with Fig. 6g's probes: the fibre distribution just outside the expanding
/// particle (peaked tangent to it) and farther out, and a radial profile.
fn expanding_particle() -> Scenario {
    let mut s = single_particle(PRESETS[6], 21.7, 38.1);
    s.probes = Probes {
        frame: fem::Frame::Reference,
        // From just off the particle's circle (P1 cells are chords inside it).
        lines: vec![ProbeLine {
            from: [2.01, 0.0],
            to: [6.01, 0.0],
            samples: 201,
        }],
        points: vec![[2.1, 0.0], [4.0, 0.0]],
    };
    s
}

/// Table S2, Fig. 5: particles of 38.5 and 39.6 µm, 189.3 µm apart, contract to 19 µm each
/// and re-expand to 36.9 and 38.8 µm (not to their original size, which the text says: the
/// table is what was measured), scaled so that the mean radius is 2, quasi-statically in
/// `STEPS` steps each way; the mesh of the tether pair, P1, ε = 0. Every step's fields are
/// kept (`loading.save_steps`).
///
/// The paper's residual tether and densified ring after re-expansion are **not reproduced**.
/// The tether forms at 32 % contraction and is gone after the first re-expansion step; the
/// densified area falls back almost linearly with the contraction, to 0.19 % at the end
/// (3.3 % at the peak), the ring coverage to at most 0.04. Tried at twice the mesh sizes (the
/// final densified area in brackets): 2 steps each way instead of 8 (0.10 %); no
/// preconditioner (0.35 %); the authors' solver, no preconditioner, no plateau check,
/// tolerance 10⁻⁵ (0.33 %); P2 with ε = 0.01 R, where the tether outlasts re-expansion down
/// to 21 % contraction (hysteresis) but nothing is left below 9 % (0 %); re-expansion to the
/// original size, as the text says (0 %: the undeformed state). None left a tether or a ring.
/// docs/fig5 shows that the model does not hold them: with P2 the tether vanishes whole at a
/// contraction that falls with ε (about 11 % at ε = 0.01 R), whatever the step count, particle
/// model or well heights, and a ring needs the particle past its original radius.
fn cycle_pair(preset: (&str, &str), material: Preset) -> Scenario {
    const STEPS: usize = 8;
    let s = scale(&[38.5, 39.6]);
    let (r1, r2, d) = (38.5 * s, 39.6 * s, 189.3 * s);
    let mut c = active_particles(
        preset,
        Geometry::disk_with_pair(15.0, 0.5 * d, [r1, r2]),
        pair_sizes(),
        material,
        vec![(38.5 - 19.0) * s, (39.6 - 19.0) * s],
        STEPS,
    );
    c.loading.reverse = true;
    c.loading.reverse_to = Some(vec![(38.5 - 36.9) * s, (39.6 - 38.8) * s]);
    c.loading.save_steps = true;
    c
}

/// Fig. 3d,e. The paper gives no geometry for this pair ("two smaller particles"), only its
/// contraction, 52 % in the text (50 % in the caption); the preset takes the smaller pair the
/// paper did measure, Fig. 5's (Table S2), contracted by the text's 52 %, in 6 steps, with
/// the tether pair's discretisation (P2 on curved cells, ε = 0.01 R, tolerance 10⁻⁶). With
/// P1 and ε = 0 the bands are one cell wide and the tether meets each particle in 8 or 9
/// strands at twice the mesh sizes: the morphology needs the regularised run.
fn full_contact_pair() -> Scenario {
    let mut s = cycle_pair(PRESETS[9], Preset::Bistable);
    s.loading = Loading {
        steps: 6,
        ..Loading::default()
    };
    s.set_contraction_percent(52.0);
    regularised(s)
}

/// The tether pair's discretisation: P2 on curved cells, ε = 0.01 R (R = 2), tolerance 10⁻⁶.
fn regularised(mut s: Scenario) -> Scenario {
    s.discretisation.degree = fem::Degree::P2;
    s.epsilon = 0.02;
    s.solver.gradient_tolerance = 1e-6;
    s
}

/// Fig. 3f: [`tether_pair_p1`] at 80 % contraction, in 10 steps (the azimuthal stretch at the
/// particle, 0.2, is then the densified well's λ1: compatible, so the phase envelops the
/// particles instead of splitting).
fn enveloping_pair() -> Scenario {
    let mut s = tether_pair_p1();
    s.name = PRESETS[10].0.into();
    s.description = PRESETS[10].1.into();
    s.loading.steps = 10;
    s.set_contraction_percent(80.0);
    s
}

/// Fig. 1d: the authors' example geometry (clusters of radius R = 2 at (±4, 0) in a fixed disk
/// of radius 15, u0 = 1) with Table S1's parameters for the figure (monostable, soft clusters,
/// k = 100, fixed centres; the paper gives no contraction for it, so the example's), P2 on
/// curved cells, ε = `epsilon_over_r` R, the mesh refined near the clusters.
fn epsilon_pair(preset: (&str, &str), epsilon_over_r: f64) -> Scenario {
    let mut s = active_particles(
        preset,
        Geometry::disk_with_pair(15.0, 4.0, [2.0, 2.0]),
        MeshSizing {
            h: 1.0,
            local: vec![
                LocalSize::NearHoles {
                    h: 0.1,
                    distance: 2.0,
                },
                LocalSize::BetweenHoles {
                    a: 0,
                    b: 1,
                    h: 0.1,
                    half_width: 1.6,
                },
            ],
        },
        Preset::Monostable,
        vec![1.0, 1.0],
        4,
    );
    s.particles.model = ParticleModel::SoftCluster;
    s.particles.k = 100.0;
    s.particles.free_centres = false;
    s.discretisation.degree = fem::Degree::P2;
    s.epsilon = epsilon_over_r * 2.0;
    s
}

/// Fig. 1f: [`epsilon_pair`] at ε = 0 with P1 (bands one cell wide, so the mesh sets their
/// number), the mesh near the clusters `h`.
fn mesh_pair(preset: (&str, &str), h: f64) -> Scenario {
    let mut s = epsilon_pair(preset, 0.0);
    s.discretisation.degree = fem::Degree::P1;
    for l in &mut s.mesh.local {
        match l {
            LocalSize::NearHoles { h: size, .. } | LocalSize::BetweenHoles { h: size, .. } => {
                *size = h
            }
            _ => {}
        }
    }
    s
}

/// Fig. 7c,d: the authors' example pair contracted by 40 % with a cut across the line between
/// the particles, from (0, −1.5) to (0, 1.5). Table S1 lists this run as bistable with stiff
/// particles (k = 10, eq. 5.5), not the soft acini (k = 1) the caption's "acini" suggests; the
/// preset follows the table. The paper gives neither the contraction nor the cut's length.
/// The tether pair's discretisation ([`regularised`]): with P1 and ε = 0 the bypassing
/// strands are one cell wide.
///
/// The summary's `tether` is false, and by its rule (a densified path of a minimum width)
/// rightly so: in the reference frame each strand crosses the line of the cut, so the cut
/// splits it into a left and a right half, which touch only at the cut's tip. The material
/// just beyond each tip is not densified: J = 0.69–0.99 in the cells past its end within 0.08
/// of it, at the preset's mesh (h = 0.05 at the tips) and at `--mesh-scale 0.5`, against the
/// threshold 0.58. Opened, the cut is a lens whose faces the two halves line; in the deformed
/// picture they meet at its corners.
fn crack_pair() -> Scenario {
    let mut geometry = Geometry::disk_with_pair(15.0, 4.0, [2.0, 2.0]);
    geometry.cuts.push(fem::Cut {
        a: [0.0, -1.5],
        b: [0.0, 1.5],
    });
    let mut s = active_particles(
        PRESETS[17],
        geometry,
        MeshSizing {
            h: 1.0,
            local: vec![
                LocalSize::NearHoles {
                    h: 0.1,
                    distance: 1.2,
                },
                LocalSize::Box {
                    min: [-4.0, -3.5],
                    max: [4.0, 3.5],
                    h: 0.1,
                },
                LocalSize::NearCutTips {
                    h: 0.05,
                    distance: 0.4,
                },
            ],
        },
        Preset::Bistable,
        vec![0.8, 0.8],
        4,
    );
    s.particles.free_centres = true;
    regularised(s)
}

/// Fig. 1e (II, III): [`epsilon_pair`] at ε = 0 with soft clusters of stiffness k = 1 (Table
/// S1), centres fixed or free.
fn cluster_pair(preset: (&str, &str), free_centres: bool) -> Scenario {
    let mut s = epsilon_pair(preset, 0.0);
    s.particles.k = 1.0;
    s.particles.free_centres = free_centres;
    s
}

/// Fig. 7a,b: the paper's layout is "hypothetical" and not given; this one is fixed (chosen
/// by hand so that each acinus has neighbours 3.1 to 4.4 radii away, centre to centre): ten
/// acini of radius 1 in a fixed disk of radius 15, Table S1's parameters (monostable, soft,
/// k = 1, free centres), u0 = 0.7 R (at 0.5 R three pairs were joined at twice the mesh
/// sizes, at 0.7 R seven), P1, ε = 0.
fn acini() -> Scenario {
    const CENTRES: [[f64; 2]; 10] = [
        [-5.0, -1.0],
        [-2.2, 2.6],
        [-1.5, -3.6],
        [0.6, 0.2],
        [1.9, 4.4],
        [2.8, -2.8],
        [4.4, 1.4],
        [-4.6, 4.6],
        [6.4, -1.9],
        [-0.9, 6.6],
    ];
    let holes = CENTRES
        .iter()
        .map(|&centre| Circle {
            centre,
            radius: 1.0,
        })
        .collect();
    let mut s = active_particles(
        PRESETS[20],
        Geometry::disk_with_holes(15.0, holes),
        MeshSizing {
            h: 1.0,
            local: vec![
                LocalSize::NearHoles {
                    h: 0.06,
                    distance: 1.0,
                },
                LocalSize::Box {
                    min: [-6.5, -4.8],
                    max: [7.6, 7.8],
                    h: 0.08,
                },
            ],
        },
        Preset::Monostable,
        vec![0.7; 10],
        4,
    );
    s.particles.model = ParticleModel::SoftCluster;
    s.particles.k = 1.0;
    s
}

/// The authors' `example_epsilon.py`: particles of radius 2 at (±4, 0) in the rectangle
/// [−12, 12] × [−10, 10] whose left and right sides are fixed and whose top and bottom are
/// traction free; the radial displacement u0 = 1 prescribed on both circles (the script sets
/// no spring, so its centres are fixed), the monostable density, P2 and ε = 0.1/R = 0.05 as the
/// script writes it. The script meshes at mshr resolution 120; the uniform h = 0.22 here gives
/// cells of the same size as mshr's (its resolution 80 on the disk of radius 15 matched h =
/// 0.3175, and a mshr cell scales with the domain's diameter over the resolution). The script
/// loads in one step; four steps here, as the other ε presets.
fn epsilon_rectangle() -> Scenario {
    let mut geometry = Geometry::rectangle([-12.0, -10.0], [12.0, 10.0]);
    geometry.holes = [-4.0, 4.0]
        .map(|x| Circle {
            centre: [x, 0.0],
            radius: 2.0,
        })
        .to_vec();
    let mut s = active_particles(
        PRESETS[21],
        geometry,
        MeshSizing::uniform(0.22),
        Preset::Monostable,
        vec![1.0, 1.0],
        4,
    );
    s.particles.model = ParticleModel::Prescribed;
    s.particles.free_centres = false;
    s.outer_boundary = OuterBoundary::Sides(RectangleSides {
        left: SideCondition::Fixed,
        right: SideCondition::Fixed,
        bottom: SideCondition::Free,
        top: SideCondition::Free,
    });
    s.discretisation.degree = fem::Degree::P2;
    s.epsilon = 0.05;
    s
}
