"""Optional compiled RK4 kernels (numba) over the same generated equations.

The pure-numpy path (``CircularModel.derivative`` / ``FullModel.derivative`` with
:func:`tss_gym.dynamics.integrate.rk4_step`) is the reference; these kernels compile the
*same* functions of ``_generated.py`` and perform the same arithmetic per state, so results
agree to rounding (tests check it). Disabled when numba is missing or ``TSS_GYM_NUMBA=0``.
"""
from __future__ import annotations

import os

import numpy as np

try:  # numba is an optional dependency (extra "fast")
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None

ENABLED = numba is not None and os.environ.get("TSS_GYM_NUMBA", "1") != "0"

if ENABLED:
    from . import _generated as _gen

    _jit = numba.njit(cache=True)
    _full_a, _full_c = _jit(_gen.full_terms_a), _jit(_gen.full_terms_c)
    _reduced_a, _reduced_c = _jit(_gen.reduced_terms_a), _jit(_gen.reduced_terms_c)
    # Kernels pick the formulation by an integer (0: A, 1: C) rather than taking a function
    # argument: dispatcher arguments cost tens of microseconds per call from Python.
    FULL_TERMS = {"A": 0, "C": 1}
    REDUCED_TERMS = {"A": 0, "C": 1}

    @_jit
    def _spd_solve(M, b, n):
        """Solve M y = b for the leading n x n block of a symmetric positive-definite M
        (Cholesky, in place on copies)."""
        Lm = np.zeros((n, n))
        for i in range(n):
            for j in range(i + 1):
                s = M[i, j]
                for k in range(j):
                    s -= Lm[i, k] * Lm[j, k]
                if i == j:
                    Lm[i, i] = np.sqrt(s)
                else:
                    Lm[i, j] = s / Lm[j, j]
        y = np.empty(n)
        for i in range(n):
            s = b[i]
            for k in range(i):
                s -= Lm[i, k] * y[k]
            y[i] = s / Lm[i, i]
        for i in range(n - 1, -1, -1):
            s = y[i]
            for k in range(i + 1, n):
                s -= Lm[k, i] * y[k]
            y[i] = s / Lm[i, i]
        return y

    @_jit
    def _reduced_deriv(terms, x, Q, l1, l1d, l1dd, free, pars, out):
        r0, w0, mA, mB, mD, L, mu, rB, rD = pars
        if free:
            l1, l1d = x[4], x[5]
        if terms == 0:
            v = _reduced_a(x[0], x[1], l1, x[2], x[3], l1d, r0, w0, mA, mB, mD, L, mu, rB, rD)
        else:
            v = _reduced_c(x[0], x[1], l1, x[2], x[3], l1d, r0, w0, mA, mB, mD, L, mu, rB, rD)
        out[0], out[1] = x[2], x[3]
        if free:
            M = np.empty((3, 3))
            M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2] = v[0], v[1], v[2], v[3], v[4], v[5]
            M[1, 0], M[2, 0], M[2, 1] = v[1], v[2], v[4]
            b = np.empty(3)
            b[0], b[1], b[2] = Q[0] - v[6], Q[1] - v[7], Q[2] - v[8]
            a = _spd_solve(M, b, 3)
            out[2], out[3], out[4], out[5] = a[0], a[1], l1d, a[2]
        else:
            b0 = Q[0] - v[6] - v[2] * l1dd
            b1 = Q[1] - v[7] - v[4] * l1dd
            det = v[0] * v[3] - v[1] * v[1]
            out[2] = (v[3] * b0 - v[1] * b1) / det
            out[3] = (v[0] * b1 - v[1] * b0) / det

    @_jit
    def reduced_rk4(terms, X, Qs, prof, h, substeps, free, pars):
        """RK4 of the reduced model for each row of X (N, n) under forces Qs (N, k).

        prof: (substeps, 3, 3) climber (l1, l1_dot, l1_ddot) at each substep's t, t + h/2,
        t + h (ignored when the climber is free)."""
        N, n = X.shape
        out = np.empty_like(X)
        k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        xs = np.empty(n)
        for i in range(N):
            x = X[i].copy()
            Q = Qs[i]
            for s in range(substeps):
                p0, pm, p1 = prof[s, 0], prof[s, 1], prof[s, 2]
                _reduced_deriv(terms, x, Q, p0[0], p0[1], p0[2], free, pars, k1)
                for j in range(n):
                    xs[j] = x[j] + h / 2 * k1[j]
                _reduced_deriv(terms, xs, Q, pm[0], pm[1], pm[2], free, pars, k2)
                for j in range(n):
                    xs[j] = x[j] + h / 2 * k2[j]
                _reduced_deriv(terms, xs, Q, pm[0], pm[1], pm[2], free, pars, k3)
                for j in range(n):
                    xs[j] = x[j] + h * k3[j]
                _reduced_deriv(terms, xs, Q, p1[0], p1[1], p1[2], free, pars, k4)
                for j in range(n):
                    x[j] = x[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])
            out[i] = x
        return out

    @_jit
    def _full_deriv(terms, x, Q, l1, l1d, l1dd, prescribed, pars, out):
        mA, mB, mD, L, mu, rB, rD = pars
        if prescribed:
            x[4], x[9] = l1, l1d
        if terms == 0:
            v = _full_a(x[0], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], mA, mB, mD, L, mu, rB, rD)
        else:
            v = _full_c(x[0], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], mA, mB, mD, L, mu, rB, rD)
        M = np.empty((5, 5))
        k = 0
        for i in range(5):
            for j in range(i, 5):
                M[i, j] = v[k]
                M[j, i] = v[k]
                k += 1
        b = np.empty(5)
        for i in range(5):
            b[i] = Q[i] - v[15 + i]
        for i in range(5):
            out[i] = x[5 + i]
        if prescribed:
            for i in range(4):
                b[i] -= M[i, 4] * l1dd
            a = _spd_solve(M, b, 4)
            for i in range(4):
                out[5 + i] = a[i]
            out[9] = l1dd
        else:
            a = _spd_solve(M, b, 5)
            for i in range(5):
                out[5 + i] = a[i]

    @_jit
    def full_rk4(terms, X, Qs, prof, h, substeps, prescribed, pars):
        """RK4 of the full model for each row of X (N, 10); prof as in :func:`reduced_rk4`."""
        N, n = X.shape
        out = np.empty_like(X)
        k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        xs = np.empty(n)
        for i in range(N):
            x = X[i].copy()
            Q = Qs[i]
            for s in range(substeps):
                p0, pm, p1 = prof[s, 0], prof[s, 1], prof[s, 2]
                xs[:] = x
                _full_deriv(terms, xs, Q, p0[0], p0[1], p0[2], prescribed, pars, k1)
                for j in range(n):
                    xs[j] = x[j] + h / 2 * k1[j]
                _full_deriv(terms, xs, Q, pm[0], pm[1], pm[2], prescribed, pars, k2)
                for j in range(n):
                    xs[j] = x[j] + h / 2 * k2[j]
                _full_deriv(terms, xs, Q, pm[0], pm[1], pm[2], prescribed, pars, k3)
                for j in range(n):
                    xs[j] = x[j] + h * k3[j]
                _full_deriv(terms, xs, Q, p1[0], p1[1], p1[2], prescribed, pars, k4)
                for j in range(n):
                    x[j] = x[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])
            out[i] = x
        return out
