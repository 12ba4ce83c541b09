"""Compiled (numba) twin of :meth:`agents.sdre.SDREController.factorize` for the circular-orbit
models: the same probes and arithmetic, but each probe's derivative comes from the dynamics
package's compiled per-state kernel ``tss_gym.dynamics._fast._reduced_deriv`` (the *same*
generated equations as ``CircularModel.derivative``, compiled; agreement to rounding is tested).
Used when available; ``SDREController(..., compiled_sdc=False)`` forces the numpy path.
"""
from __future__ import annotations

import numpy as np

try:
    from tss_gym.dynamics import _fast
    ENABLED = bool(_fast.ENABLED) and hasattr(_fast, "_reduced_deriv")
except Exception:  # pragma: no cover
    _fast, ENABLED = None, False

if ENABLED:
    import numba

    _deriv = _fast._reduced_deriv

    @numba.njit(cache=True)
    def _sdc_kernel(terms, free, pars, X, XR, clim, fidx, flim, S, scale, h, gs, gw, omega0,
                    A, B, E, DF, FR):
        N, n = X.shape
        m = S.shape[0]
        na = fidx.shape[0]
        nf = 3 if free else 2
        Qz = np.zeros(nf)
        Qp = np.zeros(nf)
        fx = np.empty(n)
        fr = np.empty(n)
        fp = np.empty(n)
        fm = np.empty(n)
        g = np.empty(n)
        gp = np.empty(n)
        rs = np.empty(m)
        for i in range(m):
            rs[i] = 1.0 / (scale[S[i]] * omega0)
        for b in range(N):
            l1, l1d, l1dd = clim[b, 0], clim[b, 1], clim[b, 2]
            x, xr = X[b], XR[b]
            _deriv(terms, x, Qz, l1, l1d, l1dd, free, pars, fx)
            _deriv(terms, xr, Qz, l1, l1d, l1dd, free, pars, fr)
            for j in range(na):
                for k in range(nf):
                    Qp[k] = 0.0
                Qp[fidx[j]] = flim[j]
                _deriv(terms, x, Qp, l1, l1d, l1dd, free, pars, fp)
                for i in range(m):
                    B[b, i, j] = (fp[S[i]] - fx[S[i]]) * rs[i]
            for i in range(m):
                for j in range(m):
                    A[b, i, j] = 0.0
            for q in range(gs.shape[0]):
                for k in range(n):
                    g[k] = xr[k] + gs[q] * (x[k] - xr[k])
                for jj in range(m):
                    col = S[jj]
                    d = h * scale[col]
                    for k in range(n):
                        gp[k] = g[k]
                    gp[col] = g[col] + d
                    _deriv(terms, gp, Qz, l1, l1d, l1dd, free, pars, fp)
                    gp[col] = g[col] - d
                    _deriv(terms, gp, Qz, l1, l1d, l1dd, free, pars, fm)
                    for i in range(m):
                        A[b, i, jj] += gw[q] * (fp[S[i]] - fm[S[i]]) / (2.0 * h) * rs[i]
            ee = 0.0
            for i in range(m):
                E[b, i] = (x[S[i]] - xr[S[i]]) / scale[S[i]]
                DF[b, i] = (fx[S[i]] - fr[S[i]]) * rs[i]
                FR[b, i] = fr[S[i]]
                ee += E[b, i] * E[b, i]
            if ee > 1e-24:
                for i in range(m):
                    c = DF[b, i]
                    for j in range(m):
                        c -= A[b, i, j] * E[b, j]
                    for j in range(m):
                        A[b, i, j] += c * E[b, j] / ee


def supports(model) -> bool:
    """True when the compiled path covers this model (the circular-orbit reduced models)."""
    return ENABLED and type(model).__name__ == "CircularModel" and hasattr(model, "_kernel_pars")


def _climber_columns(model, t, N):
    """(N, 3) climber (l1, l1_dot, l1_ddot) per row for the kernels (zeros when it is a state)."""
    clim = np.zeros((N, 3))
    if model.climber == "prescribed":
        pos, vel, acc = model.profile(t)
        clim[:, 0], clim[:, 1], clim[:, 2] = pos, vel, acc
    elif model.climber == "fixed":
        clim[:, 0] = model.l1_fixed
    return clim


def _kernel_inputs(ctrl, t, N):
    """Climber columns and the output arrays (A, B, e, df, f(x_ref)[S]) of the SDC kernels."""
    m, na = ctrl.m, ctrl.n_act
    return (_climber_columns(ctrl.model, t, N), np.empty((N, m, m)), np.empty((N, m, na)),
            np.empty((N, m)), np.empty((N, m)), np.empty((N, m)))


def factorize_compiled(ctrl, t, x, xr):
    """(A, B, e, df, f(x_ref)[S]) exactly as the numpy path of ``ctrl.factorize`` computes them."""
    model = ctrl.model
    N = x.shape[0]
    clim, A, B, E, DF, FR = _kernel_inputs(ctrl, t, N)
    _sdc_kernel(_fast.REDUCED_TERMS[model.formulation], model.climber == "free",
                model._kernel_pars, np.ascontiguousarray(x), np.ascontiguousarray(xr), clim,
                ctrl.force_index.astype(np.int64), ctrl.force_limits, ctrl.S.astype(np.int64),
                ctrl.scale, ctrl.h, ctrl.gs, ctrl.gw, ctrl.omega0, A, B, E, DF, FR)
    if not (np.isfinite(A).all() and np.isfinite(B).all()):
        raise FloatingPointError("the SDC factorization is not finite (singular configuration?)")
    return A, B, E, DF, FR


if ENABLED:
    from . import riccati as _ric

    if _ric.HAVE_NUMBA:
        _nk_kernel = _ric._nk_kernel

        @numba.njit(cache=True)
        def _decide_kernel(terms, free, pars, X, XR, clim, fidx, flim, S, scale, h, gs, gw, omega0,
                           Qw, Rw, Rinv, alpha_s, P0, tol, max_iter,
                           A, B, E, DF, FR, P, res, resq, cert, iters, K, act):
            _sdc_kernel(terms, free, pars, X, XR, clim, fidx, flim, S, scale, h, gs, gw, omega0,
                        A, B, E, DF, FR)
            N, m = E.shape
            na = fidx.shape[0]
            Aa = A.copy()
            Qn = np.empty((N, m, m))
            Rn = np.empty((N, na, na))
            for b in range(N):
                for i in range(m):
                    Aa[b, i, i] += alpha_s
                Qn[b] = Qw
                Rn[b] = Rw
            _nk_kernel(Aa, B, Qn, Rn, P0, tol, max_iter, P, res, resq, cert, iters)
            for b in range(N):
                Kb = Rinv @ (B[b].T @ P[b])
                K[b] = Kb
                for j in range(na):
                    v = 0.0
                    for i in range(m):
                        v -= Kb[j, i] * E[b, i]
                    act[b, j] = min(1.0, max(-1.0, v))

        FUSED = True
    else:  # pragma: no cover
        FUSED = False
else:  # pragma: no cover
    FUSED = False


def decide_fused(ctrl, t, x, xr, P0, tol=1e-10, newton_tol=1e-13, max_iter=12):
    """One compiled call for factorization + Riccati (warm-started Newton-Kleinman, Bass
    restarts) + gain + saturation: the same arithmetic as the separate paths. Returns
    (A, B, e, df, f(x_ref)[S], P, Q-relative residual, ok, K, a)."""
    model = ctrl.model
    N = x.shape[0]
    m, na = ctrl.m, ctrl.n_act
    clim, A, B, E, DF, FR = _kernel_inputs(ctrl, t, N)
    P = np.full((N, m, m), np.nan)
    res = np.full(N, np.inf)
    resq = np.full(N, np.inf)
    cert = np.zeros(N, np.bool_)
    iters = np.zeros(N, np.int64)
    K = np.empty((N, na, m))
    act = np.empty((N, na))
    _decide_kernel(_fast.REDUCED_TERMS[model.formulation], model.climber == "free",
                   model._kernel_pars, x, xr, clim, ctrl._fidx64, ctrl.force_limits, ctrl._S64, ctrl.scale, ctrl.h, ctrl.gs, ctrl.gw,
                   ctrl.omega0, ctrl.Q, ctrl.R, ctrl._Rinv, ctrl.alpha_s,
                   P0 if P0.flags.c_contiguous else np.ascontiguousarray(P0), newton_tol, max_iter,
                   A, B, E, DF, FR, P, res, resq, cert, iters, K, act)
    ok = cert & (res < tol)  # a non-finite A or B gives res = inf: not ok
    return A, B, E, DF, FR, P, resq, ok, K, act
