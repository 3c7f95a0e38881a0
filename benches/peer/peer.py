#!/usr/bin/python3
"""The peer benchmark: the project's discrete energy rebuilt in DOLFINx and minimised by the
methods a FEniCS user would reach for, from the state the project's own run starts from.

    /usr/bin/python3 benches/peer/peer.py START_DIR OURS_DIR [OURS_1T_DIR] [--methods ...]

START_DIR is a project run of the case with `solver.max_iterations = 0` (its fields.h5 holds
the start of the first load step, its scenario.toml the case); OURS_DIR (and OURS_1T_DIR, the
same run on one thread) the project's minimisation of the same case. `benches/peer/run.sh`
makes all three and calls this script; see benches/peer/README.md.

The energy is the project's functional (MODEL.md, docs/ARCHITECTURE.md):
  Π[u] = ∫_Ω Ŵ(I1, J) + exp(A(b − J)) dx + Σ_i ∫_Γi (k/2) |u + (u0_i/R_i)(x − z̄_i)|² ds,
with Ŵ the closed-form orientation average of eq. 5.2 minus a/4 (so Ŵ(I) = 0), stiff-particle
springs of eq. 5.5 with fixed centres, the outer circle fixed, ε = 0. The bulk uses the
scenario's quadrature degree (basix's default rules, the same points as the project's up to
degree 5), the springs Gauss–Legendre with 3 points, as the project does. Like the project's,
the energy is +∞ where det F ≤ 0 at a quadrature point (`--barrier inf`, the default);
`--barrier none` keeps the plain exponential, as the authors' FEniCS scripts do.

Stopping rule, the same for every method: max_i |∂Π/∂x_i| < the scenario's gradient
tolerance over the free unknowns (the project's rule). SciPy's CG and L-BFGS-B test that
norm themselves; for every SciPy method the objective also stops the run at the first
evaluation whose gradient passes it (trust-krylov's own test is on the 2-norm). TAO is given a
convergence test on the max-norm of its current gradient.
"""

import argparse
import logging
import json
import math
import pathlib
import sys
import time

try:
    import tomllib

    import h5py
    import numpy as np
    import basix
    import dolfinx
    import dolfinx.fem
    import dolfinx.fem.petsc
    import dolfinx.mesh
    import scipy.optimize
    import scipy.sparse
    import scipy.spatial
    import ufl
    from mpi4py import MPI
    from petsc4py import PETSc
except ImportError as e:  # pragma: no cover
    sys.exit(
        f"peer.py: {e}: run benches/peer/run.sh, which installs Debian's python3-dolfinx, "
        "python3-scipy and python3-h5py, or run this script with /usr/bin/python3"
    )

# The API changed between Debian's DOLFINx 0.5 and the PyPI wheel's 0.11 (the two run here) in
# the mesh, element and function-space constructors and in Expression.eval; the functional is
# built the same on both.
NEW_API = hasattr(dolfinx.fem, "functionspace")

from snes import petsc_stop, solve_snes  # noqa: E402  (beside this file; needs DOLFINx)

MATERIALS = {
    "monostable": dict(a=0.0, penalty_a=80.0, penalty_b=0.22),
    "bistable": dict(a=0.4696, penalty_a=80.0, penalty_b=0.11),
}

SCIPY_METHODS = ["scipy-cg", "scipy-lbfgsb", "scipy-trust-krylov"]
TAO_METHODS = ["tao-blmvm", "tao-bncg", "tao-bntr", "tao-blmvm-steplimit", "tao-bncg-steplimit"]
# Newton's method as a DOLFINx user would set it up: PETSc SNES, CG + GAMG (snes.py).
SNES_METHODS = ["snes-newton-gamg"]
# The authors' own stack (legacy FEniCS 2019 + SciPy CG, plain penalty), run by legacy.py.
LEGACY = "fenics2019-scipy-cg:plain"
ALL_METHODS = SCIPY_METHODS + TAO_METHODS + SNES_METHODS
# A method name may end in ":plain": the same method on the plain exponential penalty (no +∞
# barrier), the functional the authors' scripts minimise.
DEFAULT_METHODS = [LEGACY] + SCIPY_METHODS + TAO_METHODS + [
    "scipy-lbfgsb:plain",
    "tao-blmvm:plain",
    "tao-bncg:plain",
    "tao-bntr:plain",
    "tao-blmvm-steplimit:plain",
]


class Stop(Exception):
    """Raised from inside a SciPy objective: the rule passed, or the budget ran out."""

    def __init__(self, reason, x, f):
        super().__init__(reason)
        self.reason, self.x, self.f = reason, x.copy(), f


def fail(msg):
    sys.exit(f"peer.py: {msg}")


def read_case(run_dir):
    run_dir = pathlib.Path(run_dir)
    for f in ("fields.h5", "scenario.toml", "summary.json"):
        if not (run_dir / f).is_file():
            fail(f"{run_dir / f} is missing: pass a run directory the project wrote")
    with open(run_dir / "scenario.toml", "rb") as fh:
        s = tomllib.load(fh)
    with h5py.File(run_dir / "fields.h5") as h:
        nodes = h["mesh/nodes"][:]
        cells = h["mesh/cells"][:]
        u = h["fields/displacement"][:]
    summary = json.loads((run_dir / "summary.json").read_text())
    return s, nodes, cells, u, summary


def check_supported(s):
    """The benchmark rebuilds one family of scenes; anything else is refused by name."""
    outer = s["geometry"]["outer"]
    if outer.get("kind") != "disk":
        fail(f"geometry.outer.kind = {outer.get('kind')!r}: the peer supports 'disk'")
    if s.get("outer_boundary") != "fixed":
        fail(f"outer_boundary = {s.get('outer_boundary')!r}: the peer supports 'fixed'")
    if s["geometry"].get("cuts"):
        fail("geometry.cuts: the peer supports no cuts")
    if float(s.get("epsilon", 0.0)) != 0.0:
        fail(f"epsilon = {s['epsilon']}: the peer supports epsilon = 0 (no DG term)")
    p = s["particles"]
    if p.get("model") != "stiff-particle":
        fail(f"particles.model = {p.get('model')!r}: the peer supports 'stiff-particle'")
    if p.get("free_centres"):
        fail("particles.free_centres = true: the peer supports fixed centres")
    if int(s["loading"]["steps"]) != 1 or s["loading"].get("reverse"):
        fail("loading: the peer supports one load step, no reverse leg")


def density(s, I1, J, exp):
    """Ŵ(I1, J) + exp(A(b − J)) for the scenario's material, as a UFL expression (`exp` from
    the UFL in use: DOLFINx's or legacy DOLFIN's)."""
    m = s.get("material", {})
    mat = dict(MATERIALS[m.get("preset", "monostable")])
    for k in ("a", "penalty_a", "penalty_b"):
        if k in m:
            mat[k] = float(m[k])
    a, A, b = mat["a"], mat["penalty_a"], mat["penalty_b"]
    w = (5 * I1**3 - 12 * I1 * J**2 - (1 + a) * (9 * I1**2 - 12 * J**2) + 24 * a * I1 + 8) / 96
    return w - a / 4 + exp(A * (b - J))


class Problem:
    """The discrete energy on the project's mesh, its gradient and Hessian over the free dofs."""

    def __init__(self, s, nodes, cells, barrier):
        check_supported(s)
        self.s = s
        degree = 1 if cells.shape[1] == 3 else 2
        self.degree = degree
        perm = dolfinx.cpp.io.perm_vtk(dolfinx.mesh.CellType.triangle, cells.shape[1])
        topology = cells[:, perm].astype(np.int64)
        if NEW_API:  # basix elements and functionspace (run here on 0.11)
            from basix import ufl as basix_ufl

            domain = ufl.Mesh(basix_ufl.element("Lagrange", "triangle", degree, shape=(2,)))
            # By keyword: the order of x and e changed between versions.
            self.mesh = dolfinx.mesh.create_mesh(MPI.COMM_SELF, topology, x=nodes, e=domain)
            V = dolfinx.fem.functionspace(self.mesh, ("Lagrange", degree, (2,)))
        else:  # Debian's 0.5
            domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.triangle, degree))
            self.mesh = dolfinx.mesh.create_mesh(MPI.COMM_SELF, topology, nodes, domain)
            V = dolfinx.fem.VectorFunctionSpace(self.mesh, ("Lagrange", degree))
        self.mesh.topology.create_connectivity(1, 2)
        self.V = V
        self.u = dolfinx.fem.Function(V)
        coords = V.tabulate_dof_coordinates()[:, :2]
        # Our node index of every dof block: the project's nodes are the same points.
        dist, self.node_of_block = scipy.spatial.cKDTree(nodes).query(coords)
        if dist.max() > 1e-9:
            fail(f"the mesh's dofs are not the project's nodes (off by {dist.max():.2e})")
        if np.unique(self.node_of_block).size != len(nodes) or len(coords) != len(nodes):
            fail("the mesh's dofs do not map one to one onto the project's nodes")

        d = len(ufl.grad(self.u).ufl_shape)
        F = ufl.Identity(d) + ufl.grad(self.u)
        J = ufl.det(F)
        w = density(s, ufl.inner(F, F), J, ufl.exp)
        q = int(s["discretisation"]["quadrature_degree"])
        dx = ufl.Measure("dx", domain=self.mesh, metadata={"quadrature_degree": q})

        # The springs: facets of hole i are those whose vertices lie on its circle.
        holes = s["geometry"]["holes"]
        k = float(s["particles"]["k"])
        u0 = [float(c) for c in s["particles"]["contraction"]]
        fdim = 1
        facets, tags = [], []
        for i, h in enumerate(holes):
            c, r = np.array(h["centre"], float), float(h["radius"])

            def on_circle(x, c=c, r=r):
                return np.abs(np.hypot(x[0] - c[0], x[1] - c[1]) - r) < 1e-7 * r

            f = dolfinx.mesh.locate_entities_boundary(self.mesh, fdim, on_circle)
            if f.size == 0:
                fail(f"no boundary facets on hole {i}")
            facets.append(f)
            tags.append(np.full(f.size, i + 1, dtype=np.int32))
        facets, tags = np.concatenate(facets), np.concatenate(tags)
        order = np.argsort(facets)
        mt = dolfinx.mesh.meshtags(self.mesh, fdim, facets[order], tags[order])
        ds = ufl.Measure(
            "ds", domain=self.mesh, subdomain_data=mt, metadata={"quadrature_degree": 5}
        )
        x = ufl.SpatialCoordinate(self.mesh)
        energy = w * dx
        for i, h in enumerate(holes):
            zc = ufl.as_vector([float(h["centre"][0]), float(h["centre"][1])])
            gap = self.u + (u0[i] / float(h["radius"])) * (x - zc)
            energy += 0.5 * k * ufl.inner(gap, gap) * ds(i + 1)

        self.energy_form = dolfinx.fem.form(energy)
        du = ufl.TrialFunction(V)
        v = ufl.TestFunction(V)
        grad = ufl.derivative(energy, self.u, v)
        self.grad_form = dolfinx.fem.form(grad)
        self.hess_form = dolfinx.fem.form(ufl.derivative(grad, self.u, du))

        # det F at the bulk rule's points, for the +∞ barrier.
        self.barrier = barrier
        pts, _ = basix.make_quadrature(basix.CellType.triangle, q)
        self.det_expr = dolfinx.fem.Expression(J, pts)
        ncells = self.mesh.topology.index_map(2).size_local
        self.cells = np.arange(ncells, dtype=np.int32)

        # The outer circle is fixed: its dof blocks leave the unknowns.
        outer = s["geometry"]["outer"]
        oc, orad = np.array(outer["centre"], float), float(outer["radius"])
        on_outer = np.abs(np.hypot(coords[:, 0] - oc[0], coords[:, 1] - oc[1]) - orad) < 1e-7 * orad
        free_blocks = np.flatnonzero(~on_outer)
        self.free = np.sort(np.concatenate([2 * free_blocks, 2 * free_blocks + 1]))
        # The same constraint as DOLFINx states it, for the methods that work on every dof
        # (snes.py): the fixed blocks, and the dof blocks' coordinates (the rigid modes).
        self.fixed_blocks = np.flatnonzero(on_outer).astype(np.int32)
        self.block_coordinates = coords
        self.n = self.free.size
        self.full = np.zeros(self.u.x.array.size)
        self.evaluations = 0
        self.hessians = 0
        self.hessian_products = 0

    def set_free(self, xf):
        self.full[self.free] = xf
        self.u.x.array[:] = self.full

    def set_from_nodal(self, u_nodes):
        """Our nodal displacement (Nn, 2) into the dof vector; returns the free part."""
        blocks = u_nodes[self.node_of_block]
        self.full[:] = blocks.reshape(-1)
        return self.full[self.free].copy()

    def min_det(self):
        if NEW_API:
            return float(self.det_expr.eval(self.mesh, self.cells).min())
        return float(self.det_expr.eval(self.cells).min())

    def value_and_grad(self, xf):
        """Π and ∂Π/∂x over the free dofs; (+∞, 0) where a cell inverts (with the barrier)."""
        self.evaluations += 1
        self.set_free(xf)
        if self.barrier == "inf" and self.min_det() <= 0.0:
            return math.inf, np.zeros(self.n)
        f = dolfinx.fem.assemble_scalar(self.energy_form)
        g = dolfinx.fem.petsc.assemble_vector(self.grad_form)
        garr = g.array[self.free].copy()
        g.destroy()
        if not math.isfinite(f):
            return math.inf, np.zeros(self.n)
        return f, garr

    def hessian(self, xf):
        """The free block of the Hessian, as SciPy CSR."""
        self.hessians += 1
        self.set_free(xf)
        A = dolfinx.fem.petsc.assemble_matrix(self.hess_form)
        A.assemble()
        indptr, indices, data = A.getValuesCSR()
        n = A.getSize()[0]
        H = scipy.sparse.csr_matrix((data, indices, indptr), shape=(n, n))
        A.destroy()
        return H[self.free][:, self.free].tocsr()


def scipy_until_rule(value_and_grad, evaluations, x0, name, options, tol, max_evals, max_seconds, **kw):
    """`scipy.optimize.minimize(method=name)` on `value_and_grad`, stopped at the first
    evaluation that meets the rule (max|g| < tol, finite f) or past the budget (then at the
    lowest value seen); `evaluations()` counts the calls. Returns (x, why it stopped, seconds).
    The one driver of every SciPy row, legacy.py's too."""
    t0 = time.perf_counter()
    best = {"x": x0.copy(), "f": math.inf}

    def fun(x):
        f, g = value_and_grad(x)
        if f < best["f"]:
            best.update(x=x.copy(), f=f)
        if math.isfinite(f) and np.abs(g).max() < tol:
            raise Stop("max|grad| < tolerance", x, f)
        if evaluations() >= max_evals:
            raise Stop("evaluation budget", best["x"], best["f"])
        if time.perf_counter() - t0 > max_seconds:
            raise Stop("time budget", best["x"], best["f"])
        return f, g

    try:
        r = scipy.optimize.minimize(fun, x0, jac=True, method=name, options=options, **kw)
        x, reason = r.x, f"scipy: {r.message}"
    except Stop as e:
        x, reason = e.x, e.reason
    return x, reason, time.perf_counter() - t0


def run_scipy(p, method, x0, tol, max_evals, max_seconds):
    p.evaluations = p.hessians = p.hessian_products = 0
    hcache = {}

    def hessp(x, v):
        p.hessian_products += 1
        key = x.tobytes()
        if hcache.get("key") != key:
            hcache.update(key=key, H=p.hessian(x))
        return hcache["H"] @ v

    opts = {"maxiter": 10**7}
    kw = {}
    if method == "scipy-cg":
        name = "CG"
        opts.update(gtol=tol, norm=np.inf)
    elif method == "scipy-lbfgsb":
        name = "L-BFGS-B"
        opts.update(gtol=tol, ftol=0.0, maxcor=20, maxfun=10**9)
    else:
        name = "trust-krylov"
        opts.update(gtol=tol * 1e-3)
        kw["hessp"] = hessp
    x, reason, wall = scipy_until_rule(
        p.value_and_grad, lambda: p.evaluations, x0, name, opts, tol, max_evals, max_seconds, **kw
    )
    return finish(p, method, x, reason, wall)


def run_tao(p, method, x0, tol, max_evals, max_seconds):
    kind = method.removeprefix("tao-").removesuffix("-steplimit")
    t0 = time.perf_counter()
    p.evaluations = p.hessians = p.hessian_products = 0
    x = PETSc.Vec().createSeq(p.n)
    x.array[:] = x0
    g = x.duplicate()
    scratch = x.duplicate()
    # The last evaluation: TAO's convergence test needs the gradient at its current iterate,
    # which is not always the gradient vector it holds (bncg keeps another).
    last = {"x": None, "f": math.inf, "g": None}

    def objgrad(tao, xv, gv):
        f, garr = p.value_and_grad(xv.array_r)
        last.update(x=xv.array_r.copy(), f=f, g=garr)
        gv.array[:] = garr
        return f

    tao = PETSc.TAO().create(MPI.COMM_SELF)
    tao.setType(kind)
    tao.setObjectiveGradient(objgrad, g)
    if kind == "bntr":
        H = PETSc.Mat().createAIJ([p.n, p.n])
        H0 = p.hessian(x0)
        H.setPreallocationCSR((H0.indptr, H0.indices, H0.data))
        H.assemble()

        def hess(tao, xv, Hm, Pm):
            Hs = p.hessian(xv.array_r)
            Hm.zeroEntries()
            Hm.setValuesCSR(Hs.indptr, Hs.indices, Hs.data)
            Hm.assemble()

        tao.setHessian(hess, H)
    opts = PETSc.Options()
    prefix = f"peer_{kind}_{len(method)}_"
    tao.setOptionsPrefix(prefix)
    if method.endswith("-steplimit"):
        opts[f"{prefix}tao_ls_stepmax"] = 1e-2
    tao.setFromOptions()
    tao.setMaximumIterations(10**7)
    tao.setMaximumFunctionEvaluations(max_evals)

    def converged(tao):
        xs = tao.getSolution().array_r
        if last["x"] is None or not np.array_equal(xs, last["x"]):
            objgrad(tao, tao.getSolution(), scratch)
        f, gmax = last["f"], float(np.abs(last["g"]).max())
        if math.isfinite(f) and gmax < tol:
            tao.setConvergedReason(PETSc.TAO.Reason.CONVERGED_USER)
        elif p.evaluations >= max_evals or time.perf_counter() - t0 > max_seconds:
            tao.setConvergedReason(PETSc.TAO.Reason.DIVERGED_MAXFCN)
        elif not math.isfinite(f):
            tao.setConvergedReason(PETSc.TAO.Reason.DIVERGED_NAN)
        else:
            tao.setConvergedReason(PETSc.TAO.Reason.CONTINUE_ITERATING)

    tao.setConvergenceTest(converged)
    tao.setSolution(x)
    reason = petsc_stop("tao", tao.solve, tao.getConvergedReason, PETSc.TAO.Reason)
    wall = time.perf_counter() - t0
    xs = tao.getSolution().array_r.copy()
    tao.destroy()
    return finish(p, method, xs, reason, wall)


def run_snes(p, method, x0, tol, max_evals, max_seconds):
    p.evaluations = p.hessians = p.hessian_products = 0
    x, reason, wall = solve_snes(p, x0, tol, max_evals, max_seconds)
    return finish(p, method, x, reason, wall)


def run_legacy(start, ours, max_evals, max_seconds, fixed):
    """legacy.py in its own process; None where it does not apply (P2). A failure, or another
    problem than peer.py's (fixed dofs, energy at our state), is a row that says so."""
    import subprocess

    script = pathlib.Path(__file__).with_name("legacy.py")
    out = subprocess.run(
        [sys.executable, str(script), str(start), str(max_evals), str(max_seconds), str(ours)],
        capture_output=True,
        text=True,
    )
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    failed = dict(
        method=LEGACY, time_s=math.nan, evaluations=0, hessians=0, hessian_products=0,
        energy=math.inf, grad_inf_norm=math.inf, min_det_f=math.nan,
    )
    if out.returncode != 0 or not lines:
        print(out.stderr[-2000:], file=sys.stderr)
        return dict(failed, stopped=f"legacy.py failed (exit {out.returncode})")
    r = json.loads(lines[-1])
    if "skipped" in r:
        print(f"  skipped: {r['skipped']}", file=sys.stderr)
        return None
    print(
        f"  legacy DOLFIN {r.pop('dolfin')}: {r['fixed_dofs']} fixed dofs; at the project's "
        f"final state {r['energy_at_our_state']:.14g} against {r['our_energy']:.14g}",
        file=sys.stderr,
    )
    rel = abs(r["energy_at_our_state"] - r["our_energy"]) / abs(r["our_energy"])
    if r["fixed_dofs"] != fixed or not rel <= 1e-10:
        return dict(
            failed,
            stopped=f"another problem: {r['fixed_dofs']} fixed dofs against {fixed}, "
            f"energy at our state off by {rel:.1e}",
        )
    if r["min_det_f"] <= 0.0:
        r["energy"] = math.inf
    return r


def finish(p, method, x, reason, wall):
    evaluations, hessians, products = p.evaluations, p.hessians, p.hessian_products
    f, g = p.value_and_grad(x)  # also leaves x in p.u, for min_det
    return dict(
        method=method,
        time_s=wall,
        evaluations=evaluations,
        hessians=hessians,
        hessian_products=products,
        energy=f,
        grad_inf_norm=float(np.abs(g).max()) if math.isfinite(f) else math.inf,
        min_det_f=p.min_det(),
        stopped=reason,
    )


def fmt(v, spec):
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return format(v, spec)


def main():
    logging.disable(logging.INFO)  # the JIT compiler logs every build at INFO
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("start", help="the case run with solver.max_iterations = 0")
    ap.add_argument("ours", help="the project's run of the case")
    ap.add_argument("ours_serial", nargs="?", help="the same run on one thread")
    ap.add_argument(
        "--methods",
        default=",".join(DEFAULT_METHODS),
        help=f"comma list of {ALL_METHODS}, each optionally with ':plain' (no +inf barrier)",
    )
    ap.add_argument("--barrier", choices=["inf", "none"], default="inf")
    ap.add_argument("--max-evaluations", type=int, default=200_000)
    ap.add_argument("--max-seconds", type=float, default=900.0, help="per method")
    ap.add_argument("--json", help="write the table's rows here")
    a = ap.parse_args()
    methods = [m for m in a.methods.split(",") if m]
    for m in methods:
        if m != LEGACY and m.removesuffix(":plain") not in ALL_METHODS:
            fail(f"--methods: unknown {m!r}; allowed {LEGACY}, {', '.join(ALL_METHODS)}, each of the latter optionally with ':plain'")

    s, nodes, cells, u_start, start_summary = read_case(a.start)
    if start_summary.get("iterations") != 0:
        fail(f"{a.start} is not a start state: it ran {start_summary.get('iterations')} iterations (run it with solver.max_iterations = 0)")
    t0 = time.perf_counter()
    p = Problem(s, nodes, cells, a.barrier)
    if p.n != start_summary["dofs"]:
        # The fixed outer dofs are found by distance to the circle: a straight P2 edge's
        # midpoint is inside it and would stay free here.
        fail(f"{p.n} free unknowns here against the project's {start_summary['dofs']}")
    setup = time.perf_counter() - t0
    tol = float(s["solver"]["gradient_tolerance"])
    print(
        f"case {s['name']}: {cells.shape[0]} cells, P{p.degree}, {p.n} unknowns, "
        f"tolerance {tol:g}; DOLFINx {dolfinx.__version__}, SciPy {scipy.__version__}, "
        f"PETSc {'.'.join(map(str, PETSc.Sys.getVersion()))}; forms compiled and mesh built "
        f"in {setup:.1f} s",
        file=sys.stderr,
    )

    # The same functional: both evaluated at the project's start and final states.
    x0 = p.set_from_nodal(u_start)
    f0, _ = p.value_and_grad(x0)
    checks = [("start", f0, start_summary["energy"])]
    runs = [("ours", a.ours)] + ([("ours-1-thread", a.ours_serial)] if a.ours_serial else [])
    rows = []
    for label, d in runs:
        s2, nodes2, cells2, u_final, summ = read_case(d)
        if cells2.shape != cells.shape or nodes2.shape != nodes.shape or np.abs(nodes2 - nodes).max() > 0:
            fail(f"{d} is not on the start's mesh")
        xf = p.set_from_nodal(u_final)
        ff, gf = p.value_and_grad(xf)
        checks.append((label, ff, summ["energy"]))
        rows.append(
            dict(
                method=f"{label} ({summ.get('method', s['solver']['method'])})",
                time_s=sum(st["wall_time_s"] for st in summ["steps"]),
                total_s=summ["wall_time_s"],
                evaluations=summ["evaluations"],
                hessians=0,
                hessian_products=0,
                energy=summ["energy"],
                grad_inf_norm=summ["grad_inf_norm"],
                min_det_f=summ["min_j"],
                stopped=summ["termination"],
                peer_energy_at_our_state=ff,
                peer_grad_inf_norm_at_our_state=float(np.abs(gf).max()),
            )
        )
    for label, ours_f, peer_f in [(c[0], c[2], c[1]) for c in checks]:
        rel = abs(peer_f - ours_f) / abs(ours_f)
        print(
            f"functional check at the {label} state: project {ours_f:.14g}, peer {peer_f:.14g}, "
            f"relative difference {rel:.1e}",
            file=sys.stderr,
        )
        if not rel <= 1e-10:
            fail(f"the functionals differ at the {label} state ({rel:.1e}): not the same problem")

    for m in methods:
        print(f"running {m} ...", file=sys.stderr, flush=True)
        if m == LEGACY:
            fixed = p.full.size - p.n
            r = run_legacy(a.start, a.ours, a.max_evaluations, a.max_seconds, fixed)
            if r is not None:
                print(f"  {r['time_s']:.1f} s, {r['evaluations']} evaluations, {r['stopped']}", file=sys.stderr)
                rows.append(r)
            continue
        runner = {"scipy": run_scipy, "tao": run_tao, "snes": run_snes}[m.split("-")[0]]
        p.barrier = "none" if m.endswith(":plain") else a.barrier
        r = runner(p, m.removesuffix(":plain"), x0, tol, a.max_evaluations, a.max_seconds)
        r["method"], p.barrier = m, a.barrier
        # The final state on the project's functional (+∞ where a cell inverted).
        if m.endswith(":plain") and r["min_det_f"] <= 0.0:
            r["energy"] = math.inf
        print(f"  {r['time_s']:.1f} s, {r['evaluations']} evaluations, {r['stopped']}", file=sys.stderr)
        rows.append(r)

    ours_t, ours_total = rows[0]["time_s"], rows[0]["total_s"]
    print(f"\n{s['name']}: {cells.shape[0]} cells, P{p.degree}, {p.n} unknowns, tolerance {tol:g}")
    print(
        "| method | minimising (s) | evaluations | Hessians | energy | max abs grad | min det F "
        "| stopped | time / ours | time / our total run |"
    )
    print("|" + "---|" * 10)
    for r in rows:
        print(
            f"| {r['method']} | {r['time_s']:.2f} | {r['evaluations']} | {r['hessians']} | "
            f"{fmt(r['energy'], '.8f')} | {fmt(r['grad_inf_norm'], '.1e')} | "
            f"{fmt(r['min_det_f'], '.3f')} | {r['stopped']} | {r['time_s'] / ours_t:.2f} | "
            f"{r['time_s'] / ours_total:.2f} |"
        )
    print(
        f"(ours: minimising = its load step, total = the whole run with mesh, set-up and "
        f"outputs, {ours_total:.2f} s; peers: minimising only, after {setup:.1f} s of set-up)"
    )
    # What the issue asks for: our time against the fastest peer of each family that met the
    # rule, with both energies.
    def met(r):
        return math.isfinite(r["energy"]) and r["grad_inf_norm"] < tol and r["min_det_f"] > 0

    peers = [r for r in rows if not r["method"].startswith("ours") and met(r)]
    families = [
        ("the authors' stack (FEniCS 2019 + SciPy CG)", "fenics2019"),
        ("DOLFINx + SciPy", "scipy"),
        ("DOLFINx + PETSc TAO", "tao"),
        ("DOLFINx + PETSc SNES", "snes"),
    ]
    for label, prefix in families:
        fam = [r for r in peers if r["method"].startswith(prefix)]
        if not fam:
            ran = any(r["method"].startswith(prefix) for r in rows)
            print(f"{label}: {'no method met the rule' if ran else 'not run'}")
            continue
        best = min(fam, key=lambda r: r["time_s"])
        rel = (best["energy"] - rows[0]["energy"]) / abs(rows[0]["energy"])
        print(
            f"fastest of {label} that met the rule: {best['method']}, {best['time_s']:.2f} s, "
            f"{best['time_s'] / ours_t:.2f}x our minimisation ({best['time_s'] / ours_total:.2f}x "
            f"our whole run); energy {best['energy']:.8f} against ours {rows[0]['energy']:.8f} "
            f"({rel:+.1e} relative)"
        )
    if a.json:
        pathlib.Path(a.json).write_text(
            json.dumps(
                dict(case=s["name"], cells=int(cells.shape[0]), degree=p.degree, unknowns=p.n,
                     tolerance=tol, setup_s=setup,
                     checks=[dict(state=c[0], peer=c[1], project=c[2]) for c in checks],
                     rows=rows),
                indent=1,
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
