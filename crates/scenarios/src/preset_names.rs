//! The name and one-line description of every preset, in the order `ecm-remodel scenarios`
//! lists them (the presets themselves are in `presets`).

/// (name, one-line description) of every preset.
pub const PRESETS: [(&str, &str); 24] = [
    (
        "tether-pair",
        "Fig. 3a,b: two active particles (75.8 and 72.6 µm, 227.7 µm apart) contract to 52 and 49.6 µm; bistable, k = 10, free centres; P2 on curved cells, ε = 0.01 R, refined ahead of the bands (cells of 0.035 near the densified matrix) until the error estimated from its cycles is within 1e-3 in energy and 5 % in densified area and tether width: about 10 min on 2 cores",
    ),
    (
        "tether-pair-adaptive",
        "the tether pair from twice the coarser mesh, then 13 cycles of adaptive refinement where the gradient jumps: a lower energy than the uniform 362 k-cell mesh in under 3 min",
    ),
    (
        "tether-pair-p1",
        "the tether pair with P1 and ε = 0: bands one cell wide whose number moves with the mesh (Fig. 1f)",
    ),
    (
        "reference-pair",
        "the authors' example.py: radius-2 particles at (±4, 0) in a fixed disk of radius 15, u0 = 1, monostable, k = 10, free centres, P1",
    ),
    (
        "smooth-pair",
        "verification: the reference pair at 5 % contraction with fixed centres (single phase, smooth), P2 with curved cells, on a coarse mesh for refinement ladders",
    ),
    (
        "single-particle",
        "Fig. 4a-c: one active particle contracts from 50.1 to 25.3 µm; bistable, k = 10: radial hair-like bands",
    ),
    (
        "expanding-particle",
        "Fig. 4d-f: one active particle expands from 21.7 to 38.1 µm; bistable, k = 10: a circumferential densified ring",
    ),
    (
        "cycle-pair",
        "Fig. 5a-g: two active particles (38.5 and 39.6 µm, 189.3 µm apart) contract to 19 µm in 8 steps, then re-expand to 36.9 and 38.8 µm in 8; bistable, k = 10, free centres; every step's fields and centres written (the paper's residual tether is not held by the model: docs/fig5)",
    ),
    (
        "cycle-pair-monostable",
        "Fig. 5, control: the cycle of cycle-pair with the monostable density, whose densified phase is not stable at zero stress: nothing densified remains after re-expansion",
    ),
    (
        "full-contact-pair",
        "Fig. 3d,e: the smaller particles of Fig. 5 (38.5 and 39.6 µm, 189.3 µm apart) at 52 % contraction; bistable, k = 10, free centres; P2 on curved cells, ε = 0.01 R: a tether in full contact with the particles, not split",
    ),
    (
        "enveloping-pair",
        "Fig. 3f: the particles of Fig. 3a at a hypothetical 80 % contraction; bistable, k = 10, free centres: a uniform tether and densification enveloping both particles",
    ),
    (
        "epsilon-pair-0",
        "Fig. 1d (I): two clusters (radius 2 at (±4, 0), u0 = 1), monostable, k = 100, fixed centres, P2, ε = 0: many fine radial bands",
    ),
    (
        "epsilon-pair-0.01R",
        "Fig. 1d (II): epsilon-pair-0 with ε = 0.01 R: fewer, thicker radial bands",
    ),
    (
        "epsilon-pair-0.05R",
        "Fig. 1d (III): epsilon-pair-0 with ε = 0.05 R: fewer, thicker bands still",
    ),
    (
        "epsilon-pair-0.1R",
        "Fig. 1d, above the critical ε: epsilon-pair-0 with ε = 0.1 R: no radial bands, the tether remains",
    ),
    (
        "mesh-pair-coarse",
        "Fig. 1f: epsilon-pair-0 with P1 on a mesh of h = 0.14 near the clusters: with ε = 0 the bands are as fine as the mesh",
    ),
    (
        "mesh-pair-fine",
        "Fig. 1f: mesh-pair-coarse on a mesh twice as fine (h = 0.07): more, thinner radial bands",
    ),
    (
        "crack-pair",
        "Fig. 7c,d: the reference pair (radius 2 at (±4, 0)) at 40 % contraction with a cut of length 3 R/2 across the line between them; bistable, k = 10, stiff, free centres (Table S1); P2, ε = 0.01 R: the tether bypasses the cut around its ends",
    ),
    (
        "cluster-pair-k1-fixed",
        "Fig. 1e (II): epsilon-pair-0 (Fig. 1e (I): k = 100, fixed centres) with soft clusters, k = 1: the clusters turn egg-shaped, pointed toward the tether",
    ),
    (
        "cluster-pair-k1-free",
        "Fig. 1e (III): cluster-pair-k1-fixed with free centres: the clusters move toward each other",
    ),
    (
        "acini",
        "Fig. 7a,b: ten acini (radius 1, a fixed layout) in a disk of radius 15, monostable, soft, k = 1, free centres, u0 = 0.7: a network of tethers; the acini move and distort",
    ),
    (
        "epsilon-rectangle",
        "the authors' example_epsilon.py: radius-2 particles at (±4, 0) in the rectangle [-12, 12] x [-10, 10], left and right sides fixed, top and bottom free; u0 = 1 prescribed, monostable, P2, ε = 0.05",
    ),
    (
        "tether-pair-0.02R",
        "the tether pair with ε = 0.02 R, where its refinement ladder converges: a diffuse densified band across the middle of the gap, about 1.0 wide (max rho/rho0 2.05), that does not reach the particles (the tether flag is false), no radial bands; energy within 1e-4 and densified area within 1 % of the refined state",
    ),
    (
        "tether-pair-fixed",
        "the tether pair on its own mesh (21 757 cells), no adaptive cycles: about 15 s, but not converged (energy 0.7 % and densified area 40 % from the converged tether-pair)",
    ),
];
