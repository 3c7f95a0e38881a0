"""Collect an ε-study's runs (one run directory per ε) into study.csv and a Markdown table.

    python3 docs/convergence/collect_epsilon_study.py OUT_DIR RUN_DIR...

Each RUN_DIR is a finished `ecm-remodel run` of one of the study's scenario files; the ε is
read from its scenario.toml, in units of the mean particle radius. Radial bands are those of
`radial_band_table` that join no other particle (a band that does is the tether seen from
one end); their lengths are reference lengths. With REMEASURE set to the path of the
`remeasure_bands` example (`cargo build --release -p scenarios --example remeasure_bands`),
the bands are measured again from each run's fields.h5 with the current code.
"""

import csv
import json
import os
import pathlib
import subprocess
import sys
import tomllib


def remeasured_bands(run: pathlib.Path, threshold: float) -> list:
    text = subprocess.run([os.environ["REMEASURE"], str(run), repr(threshold)],
                          check=True, capture_output=True, text=True).stdout
    lines = text.splitlines()
    end = lines.index("i,j,present,width,length")
    bands = []
    for line in lines[1:end]:
        particle, angle, start, length, joins = line.split(",")
        bands.append({"particle": int(particle), "angle_deg": float(angle), "start": float(start),
                      "length": float(length), "joins": int(joins) if joins else None})
    return bands


def row(run: pathlib.Path) -> dict:
    s = json.loads((run / "summary.json").read_text())
    scenario = tomllib.loads((run / "scenario.toml").read_text())
    radii = [h["radius"] for h in scenario["geometry"]["holes"]]
    mean_r = sum(radii) / len(radii)
    est = s.get("adaptive_estimate") or {}

    def rel(key):
        e = est.get(key)
        if not e:
            return ""
        return f"{e['relative']:.1e}" + (" (bound)" if e.get("bound") else "")

    table = (remeasured_bands(run, s["densified_below_j"]) if os.environ.get("REMEASURE")
             else s.get("radial_band_table", []))
    bands = [b for b in table if b["joins"] is None]
    per_particle = [sum(1 for b in bands if b["particle"] == i) for i in range(len(radii))]
    lengths = sorted(b["length"] for b in bands)
    cycles = s.get("adaptive_cycles", [])
    area = cycles[-1]["quantities"]["densified_area"] if cycles else None
    return {
        "epsilon_over_r": scenario["epsilon"] / mean_r,
        "cycles": len(cycles),
        "cells": s["cells"],
        "wall_time_s": round(s["wall_time_s"], 1),
        "stopped_by": s.get("adaptive_stopped_by", ""),
        "converged_estimate": est.get("converged", ""),
        "energy": f"{s['energy']:.7f}",
        "energy_estimate": rel("energy"),
        "densified_area": "" if area is None else f"{area:.4f}",
        "densified_area_estimate": rel("densified_area"),
        "tether": s["tether"],
        "tether_width": "" if s["tether_width"] is None else f"{s['tether_width']:.4f}",
        "tether_width_estimate": rel("tether_width"),
        "radial_bands": ";".join(map(str, per_particle)),
        "band_length_median": f"{lengths[len(lengths) // 2]:.3f}" if lengths else "",
        "band_length_max": f"{lengths[-1]:.3f}" if lengths else "",
        "max_density_ratio": f"{s['max_density_ratio']:.3f}",
    }


def main():
    out = pathlib.Path(sys.argv[1])
    rows = sorted((row(pathlib.Path(r)) for r in sys.argv[2:]), key=lambda r: r["epsilon_over_r"])
    with open(out / "study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    head = ("| ε/R | cycles | cells | time (s) | energy (est.) | densified area (est.) | tether | "
            "width (est.) | radial bands per particle | band length median / max | max ρ/ρ0 |")
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for r in rows:
        print(f"| {r['epsilon_over_r']:g} | {r['cycles']} | {r['cells']} | {r['wall_time_s']} | "
              f"{r['energy']} ({r['energy_estimate']}) | {r['densified_area']} "
              f"({r['densified_area_estimate']}) | {'yes' if r['tether'] else 'no'} | "
              f"{r['tether_width'] or '—'} ({r['tether_width_estimate'] or '—'}) | "
              f"{r['radial_bands']} | {r['band_length_median'] or '—'} / {r['band_length_max'] or '—'} | "
              f"{r['max_density_ratio']} |")


if __name__ == "__main__":
    main()
