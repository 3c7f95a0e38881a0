#!/usr/bin/python3
"""Work against precision on the smooth case: the project against DOLFINx P2 (PETSc TAO, and
SNES Newton with CG + GAMG), on the same meshes, from the same start, to the same gradient rule.

    /usr/bin/python3 benches/peer/work_precision.py [--scales 2,1,0.5,...] [--out DIR]

The case is the `smooth-pair` preset (the reference pair at 5 % contraction, monostable, fixed
centres, P2 on curved cells), with the polyconvex initial guess off so that every solver starts from
the particles' blended field, and a gradient tolerance that scales with the mesh (`tolerance`). For each mesh scale (Delaunay
meshes with every size multiplied by the scale; not nested), the script
1. runs the project with `solver.max_iterations = 0` (the start state);
2. runs the project's minimisation with each of its preconditioners, on two threads;
3. rebuilds the energy in DOLFINx on that mesh (peer.py's Problem), checks it against the
   project's at the start and final states, and minimises it with each peer method.

Every final energy is compared with the continuum energy Π∞: the Richardson extrapolation of
the uniform P2 ladder in docs/convergence/smooth-pair (orders 3.93 → 3.96, its finest level
1.2·10⁻⁸ off). The relative error |Π_h − Π∞| / Π∞ is then discretisation error plus solver
error. The time to reach a precision is, per solver, the least time over the meshes whose
result is at least that precise.

Times: the project's *whole run* (mesh, curved space, preconditioner set-up and minimisation:
its summary's wall time, outputs excluded) and its *solver* (the summary's phases: the
preconditioner's set-up and the load step); the peers' minimisation (their mesh and compiled
forms excluded; every Hessian and GAMG set-up included). The solver against a peer's
minimisation is like for like; the whole run against it leans against the project.

Writes DIR/work_precision.csv, DIR/work_precision.json and DIR/table.md; work_precision_plot.py
draws the figure. Not part of CI: it needs DOLFINx (Debian's python3-dolfinx, or the PyPI
wheel's 0.11 as benches/peer/README.md shows) and an idle machine.
"""

import argparse
import csv
import json
import logging
import math
import os
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).parent))
import peer  # noqa: E402  (DOLFINx and PETSc, or a clear message)

ROOT = pathlib.Path(__file__).resolve().parents[2]
LADDER = ROOT / "docs/convergence/smooth-pair/convergence.json"
OURS_PRECONDITIONERS = ["reference-stiffness", "scalar-reference-stiffness", "scalar-multigrid"]
PEER_METHODS = ["tao-blmvm:plain", "tao-bntr:plain", "snes-newton-gamg:plain"]
TARGETS = [1e-4, 1e-6, 1e-8]


def extrapolated_energy():
    """The ladder's Richardson energy for P2 from cold starts (stable orders)."""
    for ladder in json.loads(LADDER.read_text()):
        if ladder["spec_degree"] == "p2" and ladder["spec_start"] == "cold":
            for e in ladder["extrapolations"]:
                if e["quantity"] == "energy" and e["stable"]:
                    return float(e["value"])
    peer.fail(f"{LADDER}: no stable P2 energy extrapolation")


def case_toml(cli, out):
    """The smooth-pair preset with the same start for every solver."""
    text = subprocess.run(
        [cli, "scenario", "show", "smooth-pair"], check=True, capture_output=True, text=True
    ).stdout
    lines = []
    for ln in text.splitlines():
        if ln.startswith("polyconvex_initial_guess"):
            ln = "polyconvex_initial_guess = false"
        if ln.startswith("confirm_iterations"):
            continue
        lines.append(ln)
    base = "\n".join(lines) + "\n"
    base = base.replace("[solver]\n", "[solver]\nconfirm_iterations = 0\n", 1)
    def edited(old, new):
        # A preset whose text changed would otherwise be run unedited, silently.
        if base.count(old) != 1:
            peer.fail(f"the smooth-pair preset has no single line {old!r} to edit")
        return base.replace(old, new)

    files = {}
    for pc in OURS_PRECONDITIONERS:
        f = out / f"case-{pc}.toml"
        f.write_text(edited('preconditioner = "reference-stiffness"', f'preconditioner = "{pc}"'))
        files[pc] = f
    start = out / "start.toml"
    start.write_text(edited("max_iterations = 200000", "max_iterations = 0"))
    return start, files


def tolerance(scale):
    """The gradient rule on a mesh of this scale. A nodal gradient entry is the residual
    integrated against a basis function, so for a given residual it shrinks with the support's
    area, as h² in 2D: the preset's 10⁻⁷ at scale 1 and above, 10⁻⁷·scale² below, asks every
    mesh for the same precision of the residual. (With 10⁻⁷ on every mesh, two states that
    both met the rule at scale 0.25 differed by 7·10⁻⁷ in relative energy, four times the
    discretisation error there.)"""
    return 1e-7 * min(1.0, scale * scale)


def run_ours(cli, toml, scale, out, threads=2):
    subprocess.run(
        [cli, "run", str(toml), "--mesh-scale", str(scale), "--out", str(out), "--quiet",
         "--threads", str(threads), "--tolerance", f"{tolerance(scale):.6e}"],
        check=toml.name != "start.toml",  # the start state ends unconverged by design
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return json.loads((out / "summary.json").read_text())


def time_to_reach(rows, solver, target):
    ok = [r for r in rows if r["solver"] == solver and r["met_rule"] and r["rel_error"] <= target]
    return min((r["time_s"] for r in ok), default=math.nan)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scales", default="2,1.4,1,0.7,0.5,0.35,0.25,0.18,0.125,0.1")
    ap.add_argument("--out", default=str(ROOT / "out/peer/work-precision"))
    ap.add_argument("--methods", default=",".join(PEER_METHODS))
    ap.add_argument("--max-seconds", type=float, default=300.0, help="per peer method and mesh")
    ap.add_argument("--cli", default=str(ROOT / "target/release/ecm-remodel"))
    ap.add_argument("--threads", type=int, default=2, help="the project's worker threads")
    a = ap.parse_args()
    logging.disable(logging.INFO)  # the JIT compiler logs every build at INFO
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    reference = extrapolated_energy()
    start_toml, ours_tomls = case_toml(a.cli, out)
    methods = [m for m in a.methods.split(",") if m]
    # PETSc options from the environment (`-peer_snes_ksp_rtol 1e-3`, say) name the rows.
    options = f" [{os.environ['PETSC_OPTIONS'].strip()}]" if os.environ.get("PETSC_OPTIONS") else ""
    threads = "" if a.threads == 2 else f", {a.threads} thread{'s' if a.threads > 1 else ''}"
    rows = []
    over_budget = {}
    for scale in sorted((float(x) for x in a.scales.split(",")), reverse=True):
        d = out / f"scale-{scale:g}"
        start = run_ours(a.cli, start_toml, scale, d / "start")
        s, nodes, cells, u_start, _ = peer.read_case(d / "start")
        t0 = time.perf_counter()
        p = peer.Problem(s, nodes, cells, "none")
        setup = time.perf_counter() - t0
        if p.n != start["dofs"]:
            peer.fail(f"scale {scale}: {p.n} free unknowns against the project's {start['dofs']}")
        tol = tolerance(scale)
        x0 = p.set_from_nodal(u_start)
        f0, _ = p.value_and_grad(x0)
        checks = [abs(f0 - start["energy"]) / abs(start["energy"])]
        base = dict(scale=scale, cells=int(cells.shape[0]), unknowns=p.n, tolerance=tol)

        def row(solver, time_s, energy, grad, min_det, evaluations, hessians, stopped, **extra):
            met = math.isfinite(energy) and grad < tol and min_det > 0
            rel = abs(energy - reference) / abs(reference) if math.isfinite(energy) else math.inf
            r = dict(base, solver=solver, time_s=time_s, energy=energy, rel_error=rel,
                     grad_inf_norm=grad, min_det_f=min_det, evaluations=evaluations,
                     hessians=hessians, met_rule=met, stopped=stopped, **extra)
            rows.append(r)
            print(f"  scale {scale:g}, {p.n} unknowns, {solver}: {time_s:.2f} s, "
                  f"{evaluations} evaluations, error {rel:.2e}, {stopped}", file=sys.stderr, flush=True)

        for pc in OURS_PRECONDITIONERS:
            summ = run_ours(a.cli, ours_tomls[pc], scale, d / f"ours-{pc}", a.threads)
            _, _, _, u_final, _ = peer.read_case(d / f"ours-{pc}")
            ff, _ = p.value_and_grad(p.set_from_nodal(u_final))
            checks.append(abs(ff - summ["energy"]) / abs(summ["energy"]))
            ph = summ["phases"]
            solver = ph["preconditioner_s"] + ph["load_steps_s"]
            for label, t in [("whole run", summ["wall_time_s"]), ("solver", solver)]:
                row(f"ours {pc}{threads} ({label})", t, summ["energy"], summ["grad_inf_norm"],
                    summ["min_j"], summ["evaluations"], 0, summ["termination"],
                    **{f"phase_{k}": v for k, v in ph.items()})
        if max(checks) > 1e-10:
            peer.fail(f"scale {scale}: the functionals differ by {max(checks):.1e}")
        for m in methods:
            if m in over_budget:
                print(f"  scale {scale:g}, {m}: skipped (it missed the rule at scale "
                      f"{over_budget[m]:g})", file=sys.stderr)
                continue
            runner = {"tao": peer.run_tao, "snes": peer.run_snes}[m.split("-")[0]]
            p.barrier = "none" if m.endswith(":plain") else "inf"
            r = runner(p, m.removesuffix(":plain"), x0, tol, 200_000, a.max_seconds)
            row(f"DOLFINx {peer.dolfinx.__version__} {m}{options}", r["time_s"], r["energy"],
                r["grad_inf_norm"], r["min_det_f"], r["evaluations"], r["hessians"], r["stopped"],
                peer_setup_s=setup)
            if not rows[-1]["met_rule"]:
                # Out of budget (or failed): a finer mesh would take longer still. The scales
                # run coarse to fine (sorted below).
                over_budget[m] = scale

    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / "work_precision.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    solvers = list(dict.fromkeys(r["solver"] for r in rows))
    reach = {sv: {f"{t:g}": time_to_reach(rows, sv, t) for t in TARGETS} for sv in solvers}
    (out / "work_precision.json").write_text(
        json.dumps(dict(reference_energy=reference, targets=TARGETS, time_to_reach=reach,
                        rows=rows), indent=1) + "\n")
    lines = [
        f"Smooth pair, P2 on curved cells, Π∞ = {reference:.12g}; the time each solver needs to "
        "reach a relative energy error (least over the meshes; nan: no mesh run was that precise)",
        "",
        "| solver | " + " | ".join(f"to {t:g} (s)" for t in TARGETS) + " |",
        "|---|" + "---|" * len(TARGETS),
    ]
    for sv in solvers:
        lines.append(f"| {sv} | " + " | ".join(f"{reach[sv][f'{t:g}']:.2f}" for t in TARGETS) + " |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
