"""Plots docs/solver/curvature.csv (the curvature_ratio example): the ratio sᵀHs / sᵀK₀s of
every step of the default run on the fixed-mesh tether pair, and max|∇Π|, against the
iteration counted over the load steps.

    python3 docs/solver/curvature_plot.py   # writes docs/solver/curvature.png
"""

import csv
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = pathlib.Path(__file__).parent
rows = list(csv.DictReader(open(here / "curvature.csv")))
k = list(range(1, len(rows) + 1))
ratio = [float(r["ratio"]) for r in rows]
grad = [float(r["grad_inf_norm"]) for r in rows]
fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
pos = [(i, v) for i, v in zip(k, ratio) if v > 0]
neg = [(i, -v) for i, v in zip(k, ratio) if v <= 0]
a.semilogy([i for i, _ in pos], [v for _, v in pos], ".", ms=3, label="sᵀHs / sᵀK₀s > 0")
if neg:
    a.semilogy([i for i, _ in neg], [v for _, v in neg], "rx", ms=6, label="−ratio where sᵀHs < 0")
a.axhline(1.0, color="k", lw=0.6)
a.set_ylabel("curvature along the step,\nHessian over rest stiffness")
a.legend(loc="lower left", fontsize=8)
b.semilogy(k, grad, lw=0.8)
b.set_ylabel("max |∇Π|")
b.set_xlabel("iteration (load steps 1–4 in turn)")
edges = [i for i in range(1, len(rows)) if rows[i]["step"] != rows[i - 1]["step"]]
for ax in (a, b):
    for e in edges:
        ax.axvline(e + 0.5, color="grey", lw=0.5, ls=":")
fig.suptitle("PR+ CG preconditioned by K₀, fixed-mesh tether pair (P2, ε = 0.01 R)", fontsize=10)
fig.tight_layout()
fig.savefig(here / "curvature.png", dpi=110)
