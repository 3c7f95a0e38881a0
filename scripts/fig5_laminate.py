"""A straight band in a laminate: y = x + g(x·n), F = I + v(s)⊗n with v = g' free in the plane
(issue 31, item 1; docs/fig5). Needs numpy and scipy (not the project's dependencies):

    python3 scripts/fig5_laminate.py EPS W0[,W0...]            # e.g. 0.02 0.5,1.0,2.0
    python3 scripts/fig5_laminate.py EPS W0[,W0...] --equal    # a tuned so the wells are equal
    python3 scripts/fig5_laminate.py 0.02 1.0 --path            # also the energy and width on the way


Energy per unit length: E[v] = ∫ W(I + v⊗n) + (ε²/2)|v'|² ds on [-L, L], v(±L) = 0, the
bistable density of Table S1 (exact average, penalty). Minimised by L-BFGS from a band of
width w0 (v = a inside, a the rank-one connection of the densified well).
"""
import sys
import numpy as np
from scipy.optimize import minimize

A_PAR, A, B = 0.4696, 80.0, 0.11
a = np.array([0.8369679493694878, 0.05073304270988627])
n = np.array([-0.9558114938544743, 0.293980251404203])

def W_and_grad(v):
    # v: (N, 2); F = I + v⊗n
    F11 = 1 + v[:, 0] * n[0]; F12 = v[:, 0] * n[1]
    F21 = v[:, 1] * n[0];     F22 = 1 + v[:, 1] * n[1]
    I1 = F11**2 + F12**2 + F21**2 + F22**2
    J = F11 * F22 - F12 * F21
    bad = J <= 0
    Jc = np.where(bad, 1.0, J)
    Wt = (5*I1**3 - 12*I1*Jc**2 - (1+A_PAR)*(9*I1**2 - 12*Jc**2) + 24*A_PAR*I1 + 8)/96 - A_PAR/4
    phi = np.exp(A*(B - Jc))
    W = Wt + phi
    WI = (15*I1**2 - 12*Jc**2 - 18*(1+A_PAR)*I1 + 24*A_PAR)/96
    WJ = (-24*I1*Jc + 24*(1+A_PAR)*Jc)/96 - A*phi
    # P = 2 WI F + WJ cof F ; dV/dv = P n
    P11 = 2*WI*F11 + WJ*F22; P12 = 2*WI*F12 - WJ*F21
    P21 = 2*WI*F21 - WJ*F12; P22 = 2*WI*F22 + WJ*F11
    g = np.stack([P11*n[0] + P12*n[1], P21*n[0] + P22*n[1]], axis=1)
    W = np.where(bad, np.inf, W)
    return W, g

def energy(x, h, eps):
    v = x.reshape(-1, 2)
    full = np.vstack([np.zeros(2), v, np.zeros(2)])
    W, g = W_and_grad(v)
    d = np.diff(full, axis=0) / h
    E = h * W.sum() + 0.5 * eps**2 * h * (d**2).sum()
    grad = h * g + eps**2 * (d[:-1] - d[1:])
    return E, grad.ravel()

def start(eps, w0, L=3.0, N=3000):
    """A band w0 wide of v = a between tanh interfaces, on N interior nodes of [-L, L]."""
    s = np.linspace(-L, L, N + 2)[1:-1]
    h = s[1] - s[0]
    prof = 0.5 * (np.tanh((s + w0 / 2) / (2 * eps)) - np.tanh((s - w0 / 2) / (2 * eps)))
    return (prof[:, None] * a[None, :]).ravel(), h


def measures(x):
    """The band's width (where J < 0.6) and the smallest J of the state x."""
    J = 1 + x.reshape(-1, 2) @ n
    return np.sum(J < 0.6), J.min()


def run(eps, w0, tol=1e-12, maxiter=200000, callback=None):
    x0, h = start(eps, w0)
    r = minimize(energy, x0, args=(h, eps), jac=True, method="L-BFGS-B", callback=callback,
                 options={"maxiter": maxiter, "maxfun": 4*maxiter, "gtol": tol, "ftol": 0, "maxcor": 30})
    cells, jmin = measures(r.x)
    return r, h * cells, jmin, h


def path(eps=0.02, w0=1.0):
    """(energy, width, smallest J) after each L-BFGS iteration from a band w0 wide."""
    h = start(eps, w0)[1]
    hist = []

    def cb(x):
        cells, jmin = measures(x)
        hist.append((energy(x, h, eps)[0], h * cells, jmin))

    run(eps, w0, callback=cb)
    return hist


def equal_wells():
    """The fibre parameter a* at which the densified well is as low as the undeformed one, and
    the laminate's rank-one (a, n) there; sets them as this module's density."""
    import math
    from scipy.optimize import brentq

    def w_stretches(l1, l2, ap):
        i1, j = l1 * l1 + l2 * l2, l1 * l2
        return ((5 * i1**3 - 12 * i1 * j * j - (1 + ap) * (9 * i1 * i1 - 12 * j * j)
                 + 24 * ap * i1 + 8) / 96 - ap / 4 + math.exp(A * (B - j)))

    def well(ap):
        r = minimize(lambda x: w_stretches(x[0], x[1], ap), [0.2058, 1.0443], method="Nelder-Mead",
                     options={"xatol": 1e-13, "fatol": 1e-20, "maxiter": 20000})
        return r.x, r.fun

    global A_PAR
    astar = brentq(lambda ap: well(ap)[1], 0.4696, 0.47, xtol=1e-14)
    (l1, l2), _ = well(astar)
    c2 = (l2 * l2 - 1) / (l2 * l2 - l1 * l1)
    psi = math.acos(math.sqrt(c2))
    m = np.array([math.cos(psi), math.sin(psi)])
    um = np.array([l1 * m[0], l2 * m[1]])
    ang = math.atan2(m[1], m[0]) - math.atan2(um[1], um[0])
    rot = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    nv = np.array([-m[1], m[0]])
    A_PAR = astar
    a[:] = (rot @ np.diag([l1, l2]) - np.eye(2)) @ nv
    n[:] = nv
    return astar, (l1, l2)


if __name__ == "__main__":
    if "--equal" in sys.argv:
        sys.argv.remove("--equal")
        astar, (l1, l2) = equal_wells()
        print(f"equal wells: a* = {astar:.10f}, densified well ({l1:.6f}, {l2:.6f})")
    show_path = "--path" in sys.argv
    if show_path:
        sys.argv.remove("--path")
    eps = float(sys.argv[1]) if len(sys.argv) > 1 else 0.02
    for w0 in [float(w) for w in (sys.argv[2].split(",") if len(sys.argv) > 2 else ["0.5", "1.0"])]:
        x0, h0 = start(eps, w0)
        e0 = energy(x0, h0, eps)[0]
        r, width, jmin, h = run(eps, w0)
        print(f"start E {e0:.6e}; eps {eps} w0 {w0}: E {r.fun:.10e} width(J<0.6) {width:.4f} "
              f"minJ {jmin:.4f} iters {r.nit} |grad|inf {np.abs(r.jac).max():.2e} msg {r.message}")
        if show_path:
            hist = path(eps, w0)
            for k in list(range(0, len(hist), max(1, len(hist) // 15))) + [len(hist) - 1]:
                e, w, jm = hist[k]
                print(f"  iteration {k:6d}: E {e:.6e} width {w:.4f} minJ {jm:.4f}")
