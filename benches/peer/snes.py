"""Newton's method on the peer's energy as a DOLFINx user would set it up: PETSc SNES
(`newtonls`, its backtracking line search on |F|), the Jacobian assembled by DOLFINx with the
fixed outer circle as a Dirichlet condition, and each Newton system solved by CG preconditioned
by PETSc's smoothed-aggregation multigrid (GAMG) with the rigid-body modes as near-null space.

It minimises nothing: it finds a stationary point, which on the smooth case is the minimum
(the Hessian is positive definite there), and on the bistable cases may be a saddle. The
stopping rule is the benchmark's: max |∂Π/∂x| over the free unknowns below the tolerance.

PETSc options under the prefix `peer_snes_` tune it (`-peer_snes_ksp_rtol`, GAMG's
`-peer_snes_pc_gamg_threshold`, ...). The defaults are the best measured on the smooth case at
2.2·10⁵ unknowns (docs/peer): a relative KSP tolerance of 10⁻³ (with 10⁻⁶ a solve took 1.6×
as long; with 10⁻² no less) and GAMG's own settings (a threshold of 0.02, no prolongator smoothing, Jacobi
smoothers, a lagged preconditioner, Eisenstat–Walker tolerances and no line search were each
no faster).
"""

import time

import numpy as np
import dolfinx.fem
import dolfinx.fem.petsc
from petsc4py import PETSc


def rigid_modes(p):
    """The two translations and the rotation on every dof block, orthonormalised."""
    xy = p.block_coordinates[:, :2]
    modes = np.zeros((3, 2 * xy.shape[0]))
    modes[0, 0::2] = 1.0
    modes[1, 1::2] = 1.0
    modes[2, 0::2] = -xy[:, 1]
    modes[2, 1::2] = xy[:, 0]
    q, _ = np.linalg.qr(modes.T)
    vecs = []
    for k in range(3):
        v = PETSc.Vec().createSeq(modes.shape[1])
        v.array[:] = q[:, k]
        vecs.append(v)
    return PETSc.NullSpace().create(vectors=vecs)


def petsc_stop(label, solve, code, reasons):
    """Runs a PETSc `solve()` and says why it stopped: `label`, then the name in `reasons` of
    `code()`, or the last line of the PETSc error it raised ("generated Inf or NaN")."""
    try:
        solve()
    except PETSc.Error as e:
        return f"{label}: PETSc error: {str(e).strip().splitlines()[-1].strip()}"
    names = {v: k for k, v in vars(reasons).items() if isinstance(v, int)}
    c = code()
    return f"{label}: {names.get(c, c)}"


def solve_snes(p, x0, tol, max_evals, max_seconds):
    """Newton from x0 (the free unknowns) on the Problem `p` of peer.py. Returns the free
    unknowns reached, why it stopped, and the seconds it took."""
    t0 = time.perf_counter()
    V = p.V
    zero = np.zeros(2, dtype=PETSc.ScalarType)
    bc = dolfinx.fem.dirichletbc(zero, p.fixed_blocks, V)
    fixed = np.setdiff1d(np.arange(p.full.size), p.free)
    p.full[:] = 0.0
    p.full[p.free] = x0
    x = PETSc.Vec().createSeq(p.full.size)
    x.array[:] = p.full
    F = x.duplicate()
    # Whether the last residual was refused (a cell inverted): F then holds no residual.
    refused = {"last": False}

    def residual(snes, xv, fv):
        p.evaluations += 1
        p.u.x.array[:] = xv.array_r
        if p.barrier == "inf" and p.min_det() <= 0.0:
            snes.setFunctionDomainError()
            refused["last"] = True
            return
        refused["last"] = False
        with fv.localForm() as loc:
            loc.set(0.0)
        dolfinx.fem.petsc.assemble_vector(fv, p.grad_form)
        # The fixed dofs' equation is x = 0 (the Jacobian's identity rows): CG solves each
        # Newton system only to its tolerance, and GAMG's aggregates mix fixed and free dofs,
        # so an update moves them slightly; this residual pulls them back.
        fv.array[fixed] = xv.array_r[fixed]

    J = dolfinx.fem.petsc.create_matrix(p.hess_form)
    J.setNearNullSpace(rigid_modes(p))

    def jacobian(snes, xv, Jm, Pm):
        p.hessians += 1
        p.u.x.array[:] = xv.array_r
        Jm.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(Jm, p.hess_form, bcs=[bc])
        Jm.assemble()

    snes = PETSc.SNES().create(p.mesh.comm)
    snes.setOptionsPrefix("peer_snes_")
    snes.setType("newtonls")
    snes.setFunction(residual, F)
    snes.setJacobian(jacobian, J)
    ksp = snes.getKSP()
    ksp.setType("cg")
    ksp.getPC().setType("gamg")
    ksp.setTolerances(rtol=1e-3, max_it=10_000)
    snes.setTolerances(max_it=1000)

    def converged(snes, it, norms):
        # The residual at the current iterate is in F (a line search's trials are not); the
        # fixed dofs must be at zero to well below the rule, so that setting them to zero
        # exactly (below) leaves the state as converged.
        r = F.array_r
        if (
            not refused["last"]
            and np.abs(r[p.free]).max() < tol
            and np.abs(r[fixed]).max() < 1e-3 * tol
        ):
            return PETSc.SNES.ConvergedReason.CONVERGED_FNORM_ABS
        if p.evaluations >= max_evals or time.perf_counter() - t0 > max_seconds:
            return PETSc.SNES.ConvergedReason.DIVERGED_FUNCTION_COUNT
        return PETSc.SNES.ConvergedReason.ITERATING

    snes.setConvergenceTest(converged)
    snes.setFromOptions()
    reason = petsc_stop(
        "snes", lambda: snes.solve(None, x), snes.getConvergedReason, PETSc.SNES.ConvergedReason
    )
    reason += f", {snes.getLinearSolveIterations()} CG iterations"
    wall = time.perf_counter() - t0
    xs = x.array_r[p.free].copy()  # finish() puts the fixed dofs at exactly zero
    snes.destroy()
    return xs, reason, wall
