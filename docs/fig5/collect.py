"""Fig. 5's loading-path study: the hysteresis plot and the table of cycle runs.

    python3 docs/fig5/collect.py            # reads docs/fig5/runs/*/, writes hysteresis.png, cycles.csv

Each run directory holds what `ecm-remodel run` wrote for a cycle (`loading.reverse = true`):
scenario.toml, steps.csv and tethers.csv. Needs numpy and matplotlib (not in CI).
"""

import csv
import pathlib
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = pathlib.Path(__file__).parent
RUNS = HERE / "runs"


def read(run):
    """The run's steps (dicts, numbers parsed), the up-leg length, and the tethers per step."""
    scenario = tomllib.loads((run / "scenario.toml").read_text())
    up = scenario["loading"]["steps"]
    steps = []
    with open(run / "steps.csv") as f:
        for r in csv.DictReader(f):
            steps.append(
                {
                    "step": int(r["step"]),
                    "c": float(r["contraction_percent"]),
                    "energy": float(r["energy"]),
                    "area": float(r["densified_area_fraction"]),
                    "tether": r["tether"] == "true",
                    "width": float(r["tether_width"]) if r["tether_width"] else 0.0,
                    "rings": [float(x) for x in r["ring_coverage"].split(";")],
                    "bands": [int(x) for x in r["radial_bands"].split(";")],
                }
            )
    pairs = {}
    with open(run / "tethers.csv") as f:
        for r in csv.DictReader(f):
            if r["present"] == "true":
                pairs.setdefault(int(r["step"]), []).append((int(r["i"]), int(r["j"])))
    for s in steps:
        s["pairs"] = pairs.get(s["step"], [])
    return scenario, up, steps


def crossings(up, steps, joined):
    """Where a tether first appears on the way up and where it is gone on the way back:
    each as the interval (last step without, first step with) in contraction percent."""
    rise = fall = None
    for a, b in zip(steps[: up - 1], steps[1:up]):
        if not joined(a) and joined(b) and rise is None:
            rise = (a["c"], b["c"])
    down = steps[up - 1 :]
    for a, b in zip(down, down[1:]):
        if joined(a) and not joined(b) and fall is None:
            fall = (b["c"], a["c"])
    return rise, fall


def interval(x):
    return "" if x is None else f"{x[0]:.2f}–{x[1]:.2f}"


def main():
    runs = sorted(p for p in RUNS.iterdir() if (p / "steps.csv").exists())
    rows = []
    data = {}
    for run in runs:
        scenario, up, steps = read(run)
        data[run.name] = (up, steps)
        rise, fall = crossings(up, steps, lambda s: len(s["pairs"]) > 0)
        peak, end = steps[up - 1], steps[-1]
        rows.append(
            {
                "run": run.name,
                "description": scenario.get("description", ""),
                "steps_up": up,
                "steps_back": len(steps) - up,
                "tether_appears_percent": interval(rise),
                "tether_gone_percent": interval(fall),
                "peak_percent": f"{peak['c']:.2f}",
                "peak_area_fraction": f"{peak['area']:.4e}",
                "peak_width": f"{peak['width']:.4f}",
                "end_percent": f"{end['c']:.2f}",
                "end_area_fraction": f"{end['area']:.4e}",
                "end_tethered_pairs": len(end["pairs"]),
                "end_ring_coverage": ";".join(f"{r:.3f}" for r in end["rings"]),
                "end_radial_bands": ";".join(str(b) for b in end["bands"]),
            }
        )
    with open(HERE / "cycles.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    shown = [
        ("tp-hysteresis", "tether pair (Fig. 3a), P2, ε = 0.01 R"),
        ("cp-e010-b32", "Fig. 5's pair, P2, ε = 0.01 R, 8 up, 32 back"),
        ("triangle-hysteresis", "three clusters (triangle), P2, ε = 0.01 R"),
    ]
    shown = [(n, t) for n, t in shown if n in data]
    fig, axes = plt.subplots(2, len(shown), figsize=(4.2 * len(shown), 6.4), squeeze=False)
    for k, (name, title) in enumerate(shown):
        up, steps = data[name]
        legs = [(steps[:up], "contraction", "C0", "-o"), (steps[up - 1 :], "re-expansion", "C3", "--s")]
        for leg, label, colour, style in legs:
            c = [s["c"] for s in leg]
            axes[0][k].plot(c, [s["width"] for s in leg], style, color=colour, ms=3, label=label)
            axes[1][k].plot(
                c, [100 * s["area"] for s in leg], style, color=colour, ms=3, label=label
            )
        axes[0][k].set_title(title, fontsize=9)
        axes[0][k].set_ylabel("tether width (0 = none)" if k == 0 else "")
        axes[1][k].set_ylabel("densified area (% of the domain)" if k == 0 else "")
        axes[1][k].set_xlabel("contraction (% of R)")
        axes[0][k].legend(fontsize=7)
        for ax in axes[:, k]:
            ax.grid(alpha=0.3)
    fig.suptitle("Loading path: a tether outlasts the contraction at which it formed", fontsize=10)
    fig.tight_layout()
    fig.savefig(HERE / "hysteresis.png", dpi=120)
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
