"""Fig. 3a from Python: the tether pair solved in this process, ρ/ρ0 on the deformed
configuration, and the energy and densified area along the load steps.

    python examples/python/fig3a.py                      # converged: refined ahead of the bands (about 10 min)
    python examples/python/fig3a.py --preset tether-pair-fixed --mesh-scale 2   # coarse, as CI runs it

Writes fig3a.png and fig3a_steps.png into --out (default: out/python-fig3a).
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import numpy as np  # noqa: E402

import ecm_remodel as ecm  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tether-pair",
                        help="tether-pair (adaptive, converged) or tether-pair-fixed (its own mesh)")
    parser.add_argument("--mesh-scale", type=float, default=1.0)
    parser.add_argument("--out", default="out/python-fig3a")
    a = parser.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    s = ecm.Scenario.preset(a.preset, mesh_scale=a.mesh_scale)
    r = ecm.run(s)
    summary = r.summary
    print(
        f"energy {summary['energy']:.10f}, tether {summary['tether']}, "
        f"densified area {summary['densified_area_fraction']:.4f}, cells {summary['cells']}"
    )

    # The cells' corners (the first three nodes of each cell, P1 or P2) on the deformed nodes.
    corners = r.cells[:, :3]
    tri = mtri.Triangulation(r.deformed[:, 0], r.deformed[:, 1], corners)
    fig, ax = plt.subplots(figsize=(7, 6))
    shading = ax.tripcolor(tri, facecolors=r.density_ratio, cmap="viridis")
    fig.colorbar(shading, ax=ax, label="ρ/ρ0")
    ax.set_aspect("equal")
    ax.set_xlim(-5, 5)
    ax.set_ylim(-4, 4)
    ax.set_title(f"{s.name}: ρ/ρ0 on the deformed configuration")
    fig.savefig(out / "fig3a.png", dpi=120)

    steps = r.steps
    contraction = [st["contraction_percent"] for st in steps]
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.5))
    left.plot(contraction, [st["energy"] for st in steps], "o-")
    left.set_xlabel("contraction (% of R)")
    left.set_ylabel("energy Π")
    right.plot(contraction, [st["measures"]["densified_area_fraction"] for st in steps], "o-")
    right.set_xlabel("contraction (% of R)")
    right.set_ylabel("densified area fraction")
    fig.tight_layout()
    fig.savefig(out / "fig3a_steps.png", dpi=120)
    assert np.all(r.det_f > 0)
    print(f"wrote {out / 'fig3a.png'} and {out / 'fig3a_steps.png'}")


if __name__ == "__main__":
    main()
