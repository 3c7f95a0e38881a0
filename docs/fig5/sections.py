"""Along a cycle run's saved steps: the tether's section mid-gap and near particle 0, and the
stretches at particle 0 (what a ring would need).

    python3 docs/fig5/sections.py ECM_REMODEL RUN_DIR > sections.csv

ECM_REMODEL is the program (target/release/ecm-remodel); RUN_DIR a run with
`loading.save_steps` (its steps/NNN/fields.h5). Uses `ecm-remodel probe` only (no numpy).

- `width_mid`, `width_end`: the length of {J < threshold} on the segment across the line of
  centres, mid-gap and 0.5 from particle 0's surface (reference configuration; 2001 samples
  over 4 length units), where threshold is summary.json's `densified_below_j`.
- `lambda_r`, `lambda_theta` at angles 90°, 135° and 180° from the line of centres on
  r = 1.05 R about particle 0 (reference): the stretches along the radial and azimuthal
  directions, from the principal stretches and the direction of λ2 (an eigenvector of FFᵀ,
  spatial; near the particle the deformation is close to axisymmetric and the centre moves
  with the point, so the spatial radial direction is the reference one to a few degrees). A ring is densified in the radial direction:
  it needs lambda_r to fall to the densified well's 0.2; an expanding particle makes one.
"""

import csv
import io
import json
import math
import pathlib
import subprocess
import sys
import tomllib


def probe(program, fields, args):
    out = subprocess.run(
        [program, "probe", str(fields), *args], check=True, capture_output=True, text=True
    ).stdout
    return list(csv.DictReader(io.StringIO(out)))


def dense_length(rows, threshold, span):
    """Length of the samples below the threshold on a line of `span` (uniform samples)."""
    inside = sum(1 for r in rows if r["inside"] == "1" and float(r["det_F"]) < threshold)
    return span * inside / (len(rows) - 1)


def main():
    program, run = sys.argv[1], pathlib.Path(sys.argv[2])
    scenario = tomllib.loads((run / "scenario.toml").read_text())
    threshold = json.loads((run / "summary.json").read_text())["densified_below_j"]
    holes = scenario["geometry"]["holes"]
    (x0, y0), r0 = holes[0]["centre"], holes[0]["radius"]
    (x1, _), r1 = holes[1]["centre"], holes[1]["radius"]
    mid = 0.5 * ((x0 + r0) + (x1 - r1))
    end = x0 + r0 + 0.5
    contraction = {}
    with open(run / "steps.csv") as f:
        for r in csv.DictReader(f):
            contraction[int(r["step"])] = float(r["contraction_percent"])
    angles = [90, 135, 180]
    header = ["step", "contraction_percent", "width_mid", "width_end"]
    header += [f"lambda_{k}_{a}" for a in angles for k in ("r", "theta")]
    w = csv.writer(sys.stdout)
    w.writerow(header)
    for step in sorted(contraction):
        fields = run / "steps" / f"{step:03}" / "fields.h5"
        row = [step, f"{contraction[step]:.4f}"]
        for x in (mid, end):
            line = probe(program, fields, ["--line", f"{x},-2,{x},2", "--samples", "2001"])
            row.append(f"{dense_length(line, threshold, 4.0):.4f}")
        points = []
        for a in angles:
            t = math.radians(a)
            points += ["--at", f"{x0 + 1.05 * r0 * math.cos(t)},{y0 + 1.05 * r0 * math.sin(t)}"]
        for a, p in zip(angles, probe(program, fields, points)):
            t = math.radians(a)
            er, et = (math.cos(t), math.sin(t)), (-math.sin(t), math.cos(t))
            l1, l2 = float(p["lambda1"]), float(p["lambda2"])
            d2 = (float(p["lambda2_dir_x"]), float(p["lambda2_dir_y"]))
            d1 = (-d2[1], d2[0])

            def stretch(e):
                c1 = e[0] * d1[0] + e[1] * d1[1]
                c2 = e[0] * d2[0] + e[1] * d2[1]
                return math.sqrt(l1 * l1 * c1 * c1 + l2 * l2 * c2 * c2)

            row += [f"{stretch(er):.4f}", f"{stretch(et):.4f}"]
        w.writerow(row)


if __name__ == "__main__":
    main()
