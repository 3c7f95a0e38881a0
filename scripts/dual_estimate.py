#!/usr/bin/env python3
"""How well half the squared dual norm of the gradient, ½ ∇Π·M⁻¹∇Π, estimates the energy error
Π − Π* along a run (docs/convergence, "The energy error from the gradient").

    python3 scripts/dual_estimate.py RUN_DIR [RUN_DIR ...]

Each RUN_DIR is a run's output directory (history.csv, written every 10 iterations). Π* of a
load step is the lowest energy its history reaches, so run with a tolerance well below the one
being judged (10⁻⁹). Rows whose Π − Π* is below 10⁻¹² |Π*| are round-off and are skipped.
Prints one markdown row per load step: the range of (Π − Π*) / (½|∇Π|²_{M⁻¹}), and the largest
Π − Π* among the rows that pass the gradient tests max|∇Π| < 10⁻⁵ and 10⁻⁶.
"""
import csv
import sys


def main(dirs):
    print("| run | load step | rows | (Π − Π*) / estimate, min–max | largest Π − Π* at max|∇Π| < 10⁻⁵ (its estimate) | the same at < 10⁻⁶ |")
    print("|---|---|---|---|---|---|")
    for d in dirs:
        with open(f"{d}/history.csv") as f:
            rows = list(csv.DictReader(f))
        for step in sorted({int(r["step"]) for r in rows}):
            r = [x for x in rows if int(x["step"]) == step and x["grad_dual_norm"]]
            f_star = min(float(x["energy"]) for x in r)
            ratios, worst = [], {1e-5: None, 1e-6: None}
            for x in r:
                gap = float(x["energy"]) - f_star
                if gap <= 1e-12 * abs(f_star):
                    continue
                estimate = 0.5 * float(x["grad_dual_norm"]) ** 2
                ratios.append(gap / estimate)
                for t in worst:
                    if float(x["grad_inf_norm"]) < t and (worst[t] is None or gap > worst[t][0]):
                        worst[t] = (gap, estimate)
            cells = [
                "none passes" if w is None else f"{w[0]:.1e} ({w[1]:.1e})" for w in worst.values()
            ]
            span = f"{min(ratios):.2g}–{max(ratios):.3g}" if ratios else "—"
            print(f"| {d} | {step} | {len(ratios)} | {span} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
