#!/usr/bin/env bash
# Cost of the default tether pair against its cell count (issue 8, item 9): runs
# `ecm-remodel run tether-pair-fixed --mesh-scale S` for each S given (default: 2 1.4 1 0.7 0.5 0.35), one at
# a time, under /usr/bin/time, and writes OUT/scaling.csv (cells, unknowns, wall time,
# evaluations, peak memory, energy) and OUT/scaling.svg (log-log, with the fitted exponents).
# Usage: scripts/scaling.sh OUT [SCALE...]   (needs python3 and GNU time; not part of CI)
# SCENARIO (default tether-pair-fixed) runs another preset or scenario file; RUN_ARGS adds flags to
# each run (e.g. RUN_ARGS="--max-cells 1200000" for the largest meshes).
set -euo pipefail
out=${1:?usage: scripts/scaling.sh OUT [SCALE...]}
shift
scales=("$@")
[ ${#scales[@]} -eq 0 ] && scales=(2 1.4 1 0.7 0.5 0.35)
mkdir -p "$out"
cargo build --release -p cli >&2
cli=target/release/ecm-remodel
scenario=${SCENARIO:-tether-pair-fixed}
read -r -a run_args <<<"${RUN_ARGS:-}"
echo "mesh_scale,cells,unknowns,wall_time_s,evaluations,iterations,peak_rss_bytes,energy,converged" >"$out/scaling.csv"
for s in "${scales[@]}"; do
  run="$out/run-$s"
  /usr/bin/time -f "%M" -o "$out/time-$s.txt" "$cli" run "$scenario" --mesh-scale "$s" "${run_args[@]}" --quiet --out "$run" >/dev/null
  python3 - "$run/summary.json" "$out/time-$s.txt" "$s" >>"$out/scaling.csv" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
peak_kb = int(open(sys.argv[2]).read().split()[-1])
print(f"{sys.argv[3]},{s['cells']},{s['dofs']},{s['wall_time_s']:.2f},{s['evaluations']},"
      f"{s['iterations']},{peak_kb * 1024},{s['energy']:.10f},{str(s['converged']).lower()}")
EOF
  rm -rf "$run" "$out/time-$s.txt"
  tail -1 "$out/scaling.csv" >&2
done
python3 - "$out" <<'EOF'
import csv, math, os, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/scaling.csv")))
cells = [float(r["cells"]) for r in rows]
series = {
    "wall time (s)": [float(r["wall_time_s"]) for r in rows],
    "evaluations": [float(r["evaluations"]) for r in rows],
    "peak memory (MB)": [float(r["peak_rss_bytes"]) / 1e6 for r in rows],
}
def fit(xs, ys):
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    b = sum((a - mx) * (c - my) for a, c in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
    return b, math.exp(my - b * mx)
W, H, L, R, T, B = 720, 480, 70, 200, 30, 50
xs_all = cells
ys_all = [y for v in series.values() for y in v]
x0, x1 = math.log10(min(xs_all)) - 0.1, math.log10(max(xs_all)) + 0.1
y0, y1 = math.floor(math.log10(min(ys_all))), math.ceil(math.log10(max(ys_all)))
px = lambda x: L + (math.log10(x) - x0) / (x1 - x0) * (W - L - R)
py = lambda y: H - B - (math.log10(y) - y0) / (y1 - y0) * (H - T - B)
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
       f'<rect width="{W}" height="{H}" fill="white"/>',
       f'<text x="{L}" y="18">{os.environ.get("SCENARIO", "tether-pair-fixed")}: cost against P2 cells (--mesh-scale {rows[0]["mesh_scale"]} to {rows[-1]["mesh_scale"]})</text>']
for e in range(y0, y1 + 1):
    y = py(10 ** e)
    svg.append(f'<line x1="{L}" y1="{y:.1f}" x2="{W-R}" y2="{y:.1f}" stroke="#ddd"/><text x="{L-8}" y="{y+4:.1f}" text-anchor="end">1e{e}</text>')
for e in range(math.ceil(x0), math.floor(x1) + 1):
    x = px(10 ** e)
    svg.append(f'<line x1="{x:.1f}" y1="{T}" x2="{x:.1f}" y2="{H-B}" stroke="#ddd"/><text x="{x:.1f}" y="{H-B+16}" text-anchor="middle">1e{e}</text>')
svg.append(f'<text x="{(L+W-R)/2}" y="{H-12}" text-anchor="middle">cells</text>')
colours = ["#1f77b4", "#d62728", "#2ca02c"]
for k, ((name, ys), c) in enumerate(zip(series.items(), colours)):
    b, a = fit(cells, ys)
    pts = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in zip(cells, ys))
    svg.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="2"/>')
    svg += [f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3" fill="{c}"/>' for x, y in zip(cells, ys)]
    svg.append(f'<text x="{W-R+10}" y="{T+20+20*k}" fill="{c}">{name}: ∝ cells^{b:.2f}</text>')
    print(f"{name}: fitted exponent {b:.2f}", file=sys.stderr)
svg.append("</svg>")
open(f"{out}/scaling.svg", "w").write("\n".join(svg))
EOF
