"""Compiled (numba) twin of :meth:`agents.sdre.SDREController.factorize` for the circular-orbit
models: the same probes and arithmetic, but each probe's derivative comes from the dynamics
package's compiled per-state kernel ``tss_gym.dynamics._fast._reduced_deriv`` (the *same*
generated equations as ``CircularModel.derivative``, compiled; agreement to rounding is tested).
Used when available; ``SDREController(..., compiled_sdc=False)`` forces the numpy path.

:func:`decide_fused` runs a whole batch of decisions in one compiled call: this factorization,
the compiled Riccati solve of ``agents/riccati.py`` (sign function from scratch + Newton polish),
the gain, the drift feedforward (the KKT steady state / least-squares cancellation of
``SDREController._apply_feedforward``) and the saturation. Cost per state on the climber tasks
(2 Gauss points): 2 + n_act + 4 m derivative evaluations for the factorization (~2-3 us), the
Riccati solve ~5 us (m = 4) to ~17 us (m = 6).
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
        if N == 1 or (t == t[0]).all():  # one time: the profile's memoized scalar path
            clim[:] = model.profile(float(t[0]))
        else:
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
        _care_kernel = _ric._care_kernel
        _lu_solve = _ric._lu_solve

        _householder_ls = _ric._householder_ls

        @numba.njit(cache=True)
        def _least_squares(B, d, out):
            """``out = B^+ d`` (Householder QR of the tall ``B``, the Riccati kernel's
            ``_householder_ls``; where ``B`` is rank deficient at 1e-12 relative, numpy's ``pinv``
            (SVD))."""
            m, na = B.shape
            if m >= na:
                M = B.copy()
                Y = np.empty((m, 1))
                for i in range(m):
                    Y[i, 0] = d[i]
                if _householder_ls(M, Y, np.empty(m), m, na, 1):
                    for i in range(na):
                        out[i] = Y[i, 0]
                    return
            Bp = np.linalg.pinv(B)
            for i in range(na):
                s = 0.0
                for j in range(m):
                    s += Bp[i, j] * d[j]
                out[i] = s

        @numba.njit(cache=True)
        def _feedforward(ff, A, B, d, Qw, Rw, e_st, a_st, Mk, rhs):
            """The drift treatment of ``SDREController._apply_feedforward`` for one row: ``ff`` 1
            cancel (``a* = -B^+ d``, ``e* = 0``), 2 optimal (the KKT steady state if it is finite,
            ``|e*| <= 1`` and ``|a*| <= 1``, else the cancellation). Writes ``e_st``, ``a_st``."""
            m, na = B.shape
            nk = 2 * m + na
            use_kkt = False
            if ff == 2:
                for i in range(nk):
                    rhs[i] = 0.0
                    for j in range(nk):
                        Mk[i, j] = 0.0
                for i in range(m):
                    for j in range(m):
                        Mk[i, j] = Qw[i, j]
                        Mk[i, m + na + j] = A[j, i]
                        Mk[m + na + i, j] = A[i, j]
                    for j in range(na):
                        Mk[m + j, m + na + i] = B[i, j]
                        Mk[m + na + i, m + j] = B[i, j]
                    rhs[m + na + i] = -d[i]
                for i in range(na):
                    for j in range(na):
                        Mk[m + i, m + j] = Rw[i, j]
                if _lu_solve(Mk, rhs, nk):
                    big_e = 0.0
                    big_a = 0.0
                    for i in range(m):
                        big_e = max(big_e, abs(rhs[i]))
                    for i in range(na):
                        big_a = max(big_a, abs(rhs[m + i]))
                    use_kkt = big_e <= 1.0 and big_a <= 1.0  # False for nan
            if use_kkt:
                for i in range(m):
                    e_st[i] = rhs[i]
                for i in range(na):
                    a_st[i] = rhs[m + i]
            else:
                for i in range(m):
                    e_st[i] = 0.0
                _least_squares(B, d, a_st)
                for i in range(na):
                    a_st[i] = -a_st[i]

        @numba.njit(cache=True)
        def _decide_kernel(terms, free, pars, X, XR, RD, clim, fidx, flim, S, scale, h, gs, gw,
                           omega0, Qw, Rw, Rinv, alpha_s, P0, warm, ff, tol, max_iter,
                           A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act):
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
            _care_kernel(Aa, B, Qn, Rn, P0, True, warm, tol, max_iter,
                         P, res, resq, cert, iters, method)
            nk = 2 * m + na
            Mk = np.empty((nk, nk))
            rhs = np.empty(nk)
            e_st = np.zeros(m)
            a_st = np.zeros(na)
            for b in range(N):
                nz = False
                for i in range(m):
                    D[b, i] = (FR[b, i] - RD[b, i]) / (scale[S[i]] * omega0)
                    nz = nz or D[b, i] != 0.0
                if ff != 0 and nz:
                    _feedforward(ff, A[b], B[b], D[b], Qw, Rw, e_st, a_st, Mk, rhs)
                else:
                    e_st[:] = 0.0
                    a_st[:] = 0.0
                for j in range(na):
                    for i in range(m):
                        s = 0.0
                        for k in range(na):
                            t = 0.0
                            for l in range(m):
                                t += B[b, l, k] * P[b, l, i]
                            s += Rinv[j, k] * t
                        K[b, j, i] = s
                for j in range(na):
                    v = a_st[j]
                    for i in range(m):
                        v -= K[b, j, i] * (E[b, i] - e_st[i])
                    act[b, j] = min(1.0, max(-1.0, v))

        FUSED = True
    else:  # pragma: no cover
        FUSED = False
else:  # pragma: no cover
    FUSED = False

_FF_CODE = {"none": 0, "cancel": 1, "optimal": 2}


def decide_fused(ctrl, t, x, xr, rdot, P0, tol=1e-10, newton_tol=1e-13, max_iter=12):
    """One compiled call for factorization + Riccati (sign function from scratch + Newton polish,
    then the warm start ``P0`` and Bass restarts where that is not certified) + gain + drift
    feedforward + saturation: the same arithmetic as the separate paths, to rounding. Returns
    (A, B, e, df, f(x_ref)[S], d, P, Q-relative residual, ok, K, a)."""
    model = ctrl.model
    N = x.shape[0]
    m, na = ctrl.m, ctrl.n_act
    clim, A, B, E, DF, FR = _kernel_inputs(ctrl, t, N)
    RD = np.zeros((N, m)) if np.ndim(rdot) == 0 else np.ascontiguousarray(rdot, dtype=float)
    warm = P0 is not None
    if warm and not P0.flags.c_contiguous:
        P0 = np.ascontiguousarray(P0)
    elif not warm:
        P0 = np.empty((N, 0, 0))
    D = np.empty((N, m))
    P = np.empty((N, m, m))
    res = np.empty(N)
    resq = np.empty(N)
    cert = np.empty(N, np.bool_)
    iters = np.empty(N, np.int64)
    method = np.empty(N, np.int64)
    K = np.empty((N, na, m))
    act = np.empty((N, na))
    _decide_kernel(_fast.REDUCED_TERMS[model.formulation], model.climber == "free",
                   model._kernel_pars, x, xr, RD, clim, ctrl._fidx64, ctrl.force_limits, ctrl._S64,
                   ctrl.scale, ctrl.h, ctrl.gs, ctrl.gw, ctrl.omega0, ctrl.Q, ctrl.R, ctrl._Rinv,
                   ctrl.alpha_s, P0, warm, _FF_CODE[ctrl.feedforward], newton_tol, max_iter,
                   A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act)
    ok = cert & (res < tol)  # a non-finite A or B gives res = inf: not ok
    return A, B, E, DF, FR, D, P, resq, ok, K, act
