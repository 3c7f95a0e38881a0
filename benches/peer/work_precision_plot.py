"""Draws work_precision.py's results: time against the relative energy error, one line per
solver over the meshes, with the precisions the benchmark asks for marked.

    python3 benches/peer/work_precision_plot.py DIR [PNG]   # needs matplotlib

DIR holds work_precision.json (default PNG: DIR/work_precision.png). Runs that did not meet
the gradient rule (a peer past its time budget) are drawn as crosses, not joined.
"""

import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

d = pathlib.Path(sys.argv[1])
png = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else d / "work_precision.png"
data = json.loads((d / "work_precision.json").read_text())
rows = data["rows"]
solvers = list(dict.fromkeys(r["solver"] for r in rows))

fig, ax = plt.subplots(figsize=(8, 5.5))
for sv in solvers:
    mine = sorted((r for r in rows if r["solver"] == sv), key=lambda r: -r["rel_error"])
    met = [r for r in mine if r["met_rule"]]
    ours = sv.startswith("ours")
    style = dict(marker="o" if ours else "s", ms=4, lw=1.6 if ours else 1.2)
    if ours and "(solver)" in sv:  # the like-for-like time: dashed, beside the whole run
        style.update(ls="--", lw=1.0, marker=".")
    (line,) = ax.loglog([r["rel_error"] for r in met], [r["time_s"] for r in met], label=sv, **style)
    missed = [r for r in mine if not r["met_rule"] and r["rel_error"] < 1]
    if missed:
        ax.loglog([r["rel_error"] for r in missed], [r["time_s"] for r in missed], "x",
                  color=line.get_color(), ms=7)
for t in data["targets"]:
    ax.axvline(t, color="0.6", lw=0.8, ls="--")
ax.invert_xaxis()
ax.set_xlabel("relative energy error |Π_h − Π∞| / Π∞ (finer meshes to the right)")
ax.set_ylabel("time (s)")
ax.set_title(f"Smooth pair, P2 on curved cells: time against precision (Π∞ = {data['reference_energy']:.10f})",
             fontsize=10)
ax.grid(True, which="major", lw=0.4, alpha=0.5)
ax.legend(fontsize=7, loc="upper left", ncol=2)
fig.tight_layout()
fig.savefig(png, dpi=130)
print(png)
