#!/usr/bin/python3
"""The authors' own stack: legacy FEniCS (Debian's python3-dolfin, 2019) + SciPy CG, on the
project's P1 mesh and start state, with peer.py's stopping rule. The functional is the one the
authors' scripts evaluate: the plain exponential penalty, no +∞ barrier. peer.py reports a
final state with an inverted cell with energy +∞.

Run by peer.py in a process of its own, so that no DOLFINx form or PETSc object lives beside
legacy DOLFIN's. It imports peer.py's helpers, and with them DOLFINx's modules, but makes no
DOLFINx object. It prints one JSON row on stdout.

    /usr/bin/python3 benches/peer/legacy.py START_DIR MAX_EVALUATIONS MAX_SECONDS OURS_DIR

Legacy DOLFIN has no curved (P2-geometry) cells, so only P1 cases are run.
"""

import json
import logging
import math
import sys
import time

import numpy as np
import scipy.spatial

import dolfin as df

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from peer import check_supported, density, read_case, scipy_until_rule  # noqa: E402


def main():
    start, max_evals, max_seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    logging.getLogger("FFC").setLevel(logging.WARNING)
    logging.getLogger("UFL").setLevel(logging.WARNING)
    df.set_log_level(df.LogLevel.WARNING)
    s, nodes, cells, u_start, summary = read_case(start)
    check_supported(s)
    if cells.shape[1] != 3:
        print(json.dumps({"skipped": "legacy DOLFIN has no curved P2 cells"}))
        return
    t_setup = time.perf_counter()
    mesh = df.Mesh()
    ed = df.MeshEditor()
    ed.open(mesh, "triangle", 2, 2)
    ed.init_vertices(len(nodes))
    ed.init_cells(len(cells))
    for i, p in enumerate(nodes):
        ed.add_vertex(i, p)
    for j, c in enumerate(cells):
        ed.add_cell(j, c)
    ed.close()
    V = df.VectorFunctionSpace(mesh, "CG", 1)
    u = df.Function(V)
    coords = V.tabulate_dof_coordinates().reshape(-1, 2)
    comp = [np.array(V.sub(k).dofmap().dofs()) for k in range(2)]
    tree = scipy.spatial.cKDTree(nodes)
    node_of = [tree.query(coords[c])[1] for c in comp]

    F = df.Identity(2) + df.grad(u)
    J = df.det(F)
    w = density(s, df.inner(F, F), J, df.exp)
    q = int(s["discretisation"]["quadrature_degree"])
    dx = df.Measure("dx", domain=mesh, metadata={"quadrature_degree": q})

    holes = s["geometry"]["holes"]
    marks = df.MeshFunction("size_t", mesh, 1, 0)
    for i, h in enumerate(holes):
        c, r = h["centre"], float(h["radius"])
        on = df.CompiledSubDomain(
            "on_boundary && std::abs(std::hypot(x[0] - c0, x[1] - c1) - r) < tol",
            c0=float(c[0]), c1=float(c[1]), r=r, tol=1e-7 * r,
        )
        # The chords' midpoints are inside the circle: test the vertices only.
        on.mark(marks, i + 1, check_midpoint=False)
    ds = df.Measure("ds", domain=mesh, subdomain_data=marks, metadata={"quadrature_degree": 5})
    x = df.SpatialCoordinate(mesh)
    k = float(s["particles"]["k"])
    u0 = [float(c) for c in s["particles"]["contraction"]]
    energy = w * dx
    for i, h in enumerate(holes):
        zc = df.as_vector([float(h["centre"][0]), float(h["centre"][1])])
        gap = u + (u0[i] / float(h["radius"])) * (x - zc)
        energy += 0.5 * k * df.inner(gap, gap) * ds(i + 1)
    grad = df.derivative(energy, u, df.TestFunction(V))
    cell_det = df.TestFunction(df.FunctionSpace(mesh, "DG", 0)) * J * dx  # ∫_K det F > 0 iff det F > 0

    outer = s["geometry"]["outer"]
    oc, orad = outer["centre"], float(outer["radius"])
    on_outer = df.CompiledSubDomain(
        "std::abs(std::hypot(x[0] - c0, x[1] - c1) - r) < tol",
        c0=float(oc[0]), c1=float(oc[1]), r=orad, tol=1e-7 * orad,
    )
    # "pointwise", at the dofs: the chords' midpoints are inside the circle, so the default
    # test, on them, finds no facet.
    bc = df.DirichletBC(V, df.Constant((0.0, 0.0)), on_outer, method="pointwise")
    fixed = np.array(sorted(bc.get_boundary_values()))
    free = np.setdiff1d(np.arange(V.dim()), fixed)
    full = np.zeros(V.dim())
    for kk in range(2):
        full[comp[kk]] = u_start[node_of[kk], kk]
    x0 = full[free].copy()
    tol = float(s["solver"]["gradient_tolerance"])
    counter = {"evaluations": 0}

    def value_and_grad(xf):
        counter["evaluations"] += 1
        full[free] = xf
        u.vector().set_local(full)
        u.vector().apply("insert")
        # The authors' functional: the plain exponential, no +∞ barrier (an inverted final
        # state shows in min det F).
        f = df.assemble(energy)
        g = df.assemble(grad).get_local()[free]
        return (f, g) if math.isfinite(f) else (math.inf, np.zeros(free.size))

    f0, _ = value_and_grad(x0)
    # peer.py checks that the springs and the fixed circle are where it puts them: the same
    # number of fixed dofs, and the project's energy at the project's final state.
    s2, n2, c2, u_ours, ours = read_case(sys.argv[4])
    for kk in range(2):
        full[comp[kk]] = u_ours[node_of[kk], kk]
    f_ours, _ = value_and_grad(full[free].copy())
    setup = time.perf_counter() - t_setup
    counter["evaluations"] = 0
    xs, reason, wall = scipy_until_rule(
        value_and_grad,
        lambda: counter["evaluations"],
        x0,
        "CG",
        {"gtol": tol, "norm": np.inf, "maxiter": 10**7},
        tol,
        max_evals,
        max_seconds,
    )
    evaluations = counter["evaluations"]
    f, g = value_and_grad(xs)
    dets = df.assemble(cell_det).get_local()
    vols = df.assemble(df.TestFunction(df.FunctionSpace(mesh, "DG", 0)) * dx).get_local()
    print(
        json.dumps(
            dict(
                method="fenics2019-scipy-cg:plain",
                time_s=wall,
                evaluations=evaluations,
                hessians=0,
                hessian_products=0,
                energy=f,
                grad_inf_norm=float(np.abs(g).max()) if math.isfinite(f) else math.inf,
                min_det_f=float((dets / vols).min()),
                stopped=reason,
                start_energy=f0,
                energy_at_our_state=f_ours,
                our_energy=ours["energy"],
                fixed_dofs=int(fixed.size),
                setup_s=setup,
                dolfin=df.__version__,
            )
        )
    )


if __name__ == "__main__":
    main()
