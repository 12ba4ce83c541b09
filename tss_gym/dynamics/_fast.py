"""Compiled RK4 kernels (numba) over the same generated equations.

The pure-numpy path (``CircularModel.derivative`` / ``FullModel.derivative`` with
:func:`tss_gym.dynamics.integrate.rk4_step`) is the reference; these kernels compile the
*same* functions of ``_generated.py`` and perform the same arithmetic per state, so results
agree to rounding (tests check it). Compiled with the flags of :mod:`tss_gym._jit`; the models
use them where ``tss_gym._jit.ENABLED`` (numba importable, ``TSS_GYM_NUMBA`` not ``0``).

The per-state callees (generated terms, the SPD solves, accelerations, the RK4 stage loops) are
spliced into their callers at numba IR level (``inline='always'``): a batch kernel is then one
function for LLVM, which keeps the stages in registers and schedules across the calls; out of
line, each stage was a call returning a tuple through memory.
"""
from __future__ import annotations

import numpy as np

from .. import _jit as _switch
from . import _generated as _gen

# Every kernel is compiled by the project's switch (tss_gym._jit): without numba they are the
# plain Python functions, which the models never call (they take the numpy route then).
_jit = _switch.jit
_pjit = _switch.jit(parallel=True)
_ijit = _switch.jit(inline="always")
# Kinematics (info, rendering, energy checks): exact IEEE arithmetic, no fast-math.
_kjit = _switch.jit(fastmath=False)
_full_a, _full_c = _ijit(_gen.full_terms_a), _ijit(_gen.full_terms_c)
_reduced_a, _reduced_c = _ijit(_gen.reduced_terms_a), _ijit(_gen.reduced_terms_c)
_kin_a, _kin_c = _kjit(_gen.kinematics_a), _kjit(_gen.kinematics_c)
# Kernels pick the formulation by an integer (0: A, 1: C) rather than taking a function
# argument: dispatcher arguments cost tens of microseconds per call from Python.
FULL_TERMS = {"A": 0, "C": 1}
REDUCED_TERMS = {"A": 0, "C": 1}


@_ijit
def _solve3(m00, m01, m02, m11, m12, m22, b0, b1, b2):
    """Solve the symmetric positive-definite 3x3 system: Cholesky, unrolled on scalars (no
    allocation), each pivot's reciprocal taken once and multiplied (a division's latency is
    several multiplications', and the solves lie on the RK4 stages' critical path)."""
    l00 = np.sqrt(m00)
    i0 = 1.0 / l00
    l10 = m01 * i0
    l20 = m02 * i0
    l11 = np.sqrt(m11 - l10 * l10)
    i1 = 1.0 / l11
    l21 = (m12 - l20 * l10) * i1
    l22 = np.sqrt(m22 - l20 * l20 - l21 * l21)
    i2 = 1.0 / l22
    y0 = b0 * i0
    y1 = (b1 - l10 * y0) * i1
    y2 = (b2 - l20 * y0 - l21 * y1) * i2
    z2 = y2 * i2
    z1 = (y1 - l21 * z2) * i1
    z0 = (y0 - l10 * z1 - l20 * z2) * i0
    return z0, z1, z2


@_ijit
def _reduced_acc(terms, th1, th2, th1d, th2d, l1, l1d, l1dd, q0, q1, q2, free, k):
    """Accelerations (theta1_ddot, theta2_ddot, l1_ddot) of one reduced state (scalars):
    l1_ddot from the 3x3 solve if ``free``, else the prescribed ``l1dd`` (q2 unused)."""
    if terms == 0:
        v = _reduced_a(th1, th2, l1, th1d, th2d, l1d, k)
    else:
        v = _reduced_c(th1, th2, l1, th1d, th2d, l1d, k)
    if free:
        return _solve3(v[0], v[1], v[2], v[3], v[4], v[5], q0 - v[6], q1 - v[7], q2 - v[8])
    b0 = q0 - v[6] - v[2] * l1dd
    b1 = q1 - v[7] - v[4] * l1dd
    # Cramer's rule with one division
    inv_det = 1.0 / (v[0] * v[3] - v[1] * v[1])
    return (v[3] * b0 - v[1] * b1) * inv_det, (v[0] * b1 - v[1] * b0) * inv_det, l1dd


@_jit
def _reduced_deriv(terms, x, Q, l1, l1d, l1dd, free, pars, out):
    """Derivative ``out`` of one reduced state ``x`` under forces ``Q``; the climber at
    (l1, l1d, l1dd) unless ``free`` (then from x). ``pars``: ``CircularModel.kernel_pars``."""
    k = pars[9]  # (r0, omega0) + equations.parameter_args(params): the derived parameters
    q2 = 0.0
    if free:
        l1, l1d = x[4], x[5]
        q2 = Q[2]
    a0, a1, a2 = _reduced_acc(terms, x[0], x[1], x[2], x[3], l1, l1d, l1dd,
                              Q[0], Q[1], q2, free, k)
    out[0], out[1], out[2], out[3] = x[2], x[3], a0, a1
    if free:
        out[4], out[5] = l1d, a2


@_ijit
def _outside(l1, L):
    """Whether a climber position l1 (m) is outside the open tether (0, L) (NaN: outside)."""
    return not (0.0 < l1 < L)


#: the result of a step with a stage outside the valid configurations: the callers' failed row
_NAN6 = (np.nan, np.nan, np.nan, np.nan, np.nan, np.nan)
_NAN10 = _NAN6 + (np.nan, np.nan, np.nan, np.nan)


@_ijit
def _reduced_rk4_state(terms, t1, t2, w1, w2, l, ld, q0, q1, q2, prof, h, substeps, free,
                       stage_check, k, L):
    """RK4 of one reduced state given as scalars (l, ld, q2 used only if ``free``); prof
    (substeps, 3, 3). Returns the new (theta1, theta2, theta1_dot, theta2_dot,
    l1, l1_dot). The stages live in scalars, each the arithmetic of :func:`_reduced_deriv`
    and ``x + h/2 k`` etc., so every caller gets the same numbers.

    ``stage_check`` (a task's ``EpisodeRules.climber_stage_check``): a free climber outside
    (0, L) (m, the tether length) at a stage fails the step (all NaN), as the numpy route's
    derivative refuses that stage (``check_configuration``): past a tether end the equations
    describe no configuration. Off, the stages are integrated through (the callers check only
    the step's end)."""
    for s in range(substeps):
        if free:
            if stage_check and _outside(l, L):
                return _NAN6
            l_1, ld_1, ldd_1 = l, ld, 0.0
        else:
            l_1, ld_1, ldd_1 = prof[s, 0, 0], prof[s, 0, 1], prof[s, 0, 2]
        a_1, b_1, c_1 = _reduced_acc(terms, t1, t2, w1, w2, l_1, ld_1, ldd_1, q0, q1, q2, free, k)
        T1, T2 = t1 + h / 2 * w1, t2 + h / 2 * w2
        W1_2, W2_2 = w1 + h / 2 * a_1, w2 + h / 2 * b_1
        if free:
            l_2, ld_2, ldd_2 = l + h / 2 * ld, ld + h / 2 * c_1, 0.0
            if stage_check and _outside(l_2, L):
                return _NAN6
        else:
            l_2, ld_2, ldd_2 = prof[s, 1, 0], prof[s, 1, 1], prof[s, 1, 2]
        a_2, b_2, c_2 = _reduced_acc(terms, T1, T2, W1_2, W2_2, l_2, ld_2, ldd_2, q0, q1, q2, free, k)
        T1, T2 = t1 + h / 2 * W1_2, t2 + h / 2 * W2_2
        W1_3, W2_3 = w1 + h / 2 * a_2, w2 + h / 2 * b_2
        if free:
            l_3, ld_3 = l + h / 2 * ld_2, ld + h / 2 * c_2
            if stage_check and _outside(l_3, L):
                return _NAN6
        else:
            l_3, ld_3 = l_2, ld_2
        a_3, b_3, c_3 = _reduced_acc(terms, T1, T2, W1_3, W2_3, l_3, ld_3, ldd_2, q0, q1, q2, free, k)
        T1, T2 = t1 + h * W1_3, t2 + h * W2_3
        W1_4, W2_4 = w1 + h * a_3, w2 + h * b_3
        if free:
            l_4, ld_4, ldd_4 = l + h * ld_3, ld + h * c_3, 0.0
            if stage_check and _outside(l_4, L):
                return _NAN6
        else:
            l_4, ld_4, ldd_4 = prof[s, 2, 0], prof[s, 2, 1], prof[s, 2, 2]
        a_4, b_4, c_4 = _reduced_acc(terms, T1, T2, W1_4, W2_4, l_4, ld_4, ldd_4, q0, q1, q2, free, k)
        t1 = t1 + h / 6 * (w1 + 2 * W1_2 + 2 * W1_3 + W1_4)
        t2 = t2 + h / 6 * (w2 + 2 * W2_2 + 2 * W2_3 + W2_4)
        w1 = w1 + h / 6 * (a_1 + 2 * a_2 + 2 * a_3 + a_4)
        w2 = w2 + h / 6 * (b_1 + 2 * b_2 + 2 * b_3 + b_4)
        if free:
            l, ld = (l + h / 6 * (ld + 2 * ld_2 + 2 * ld_3 + ld_4),
                     ld + h / 6 * (c_1 + 2 * c_2 + 2 * c_3 + c_4))
    return t1, t2, w1, w2, l, ld


@_jit
def _reduced_row(terms, x, Q, prof, h, substeps, free, stage_check, pars, k1, k2, k3, k4, xs):
    """RK4 of one reduced state ``x`` (n,), in place; prof (substeps, 3, 3); ``stage_check``
    as in :func:`_reduced_rk4_state`. k1..k4, xs: workspaces (n,) of the former array form,
    unused (the stages live in scalars)."""
    q2, l, ld = 0.0, 0.0, 0.0
    if free:
        q2, l, ld = Q[2], x[4], x[5]
    r = _reduced_rk4_state(terms, x[0], x[1], x[2], x[3], l, ld, Q[0], Q[1], q2, prof,
                           h, substeps, free, stage_check, pars[9], pars[5])
    x[0], x[1], x[2], x[3] = r[0], r[1], r[2], r[3]
    if free:
        x[4], x[5] = r[4], r[5]


@_jit
def _reduced_rows(terms, X, Qs, prof, h, substeps, free, stage_check, pars, lo, hi, out):
    """RK4 of rows lo..hi-1 of X into out (the body of the batch kernels); ``stage_check`` as
    in :func:`_reduced_rk4_state`."""
    k, L = pars[9], pars[5]  # CircularModel.kernel_pars: (r0, omega0, m_A, m_B, m_D, L, ...)
    ps = 1 if prof.shape[0] > 1 else 0  # row stride into prof
    for i in range(lo, hi):
        q2, l, ld = 0.0, 0.0, 0.0
        if free:
            q2, l, ld = Qs[i, 2], X[i, 4], X[i, 5]
        r = _reduced_rk4_state(terms, X[i, 0], X[i, 1], X[i, 2], X[i, 3], l, ld, Qs[i, 0],
                               Qs[i, 1], q2, prof[i * ps], h, substeps, free, stage_check,
                               k, L)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = r[0], r[1], r[2], r[3]
        if free:
            out[i, 4], out[i, 5] = r[4], r[5]


@_jit
def reduced_rk4(terms, X, Qs, prof, h, substeps, free, stage_check, pars):
    """RK4 of the reduced model for each row of X (N, n) under forces Qs (N, k).

    prof: (P, substeps, 3, 3) climber (l1, l1_dot, l1_ddot) at each substep's t, t + h/2,
    t + h (ignored when the climber is free); P = 1 (shared) or N (one per row).
    ``stage_check``: a free climber outside (0, L) at an RK4 stage fails its row (all NaN)."""
    out = np.empty_like(X)
    _reduced_rows(terms, X, Qs, prof, h, substeps, free, stage_check, pars, 0, X.shape[0], out)
    return out


@_pjit
def reduced_rk4_parallel(terms, X, Qs, prof, h, substeps, free, stage_check, pars):
    """:func:`reduced_rk4` with the rows shared among numba's threads (same arithmetic)."""
    N = X.shape[0]
    out = np.empty_like(X)
    nchunks = (N + 63) // 64
    for c in _switch.prange(nchunks):
        _reduced_rows(terms, X, Qs, prof, h, substeps, free, stage_check, pars, c * 64,
                      min(N, c * 64 + 64), out)
    return out


@_ijit
def _solve5(v, b0, b1, b2, b3, b4):
    """Solve M z = b for the symmetric positive-definite 5x5 M whose upper triangle is
    v[0:15] (row by row, as the generated terms give it): the Cholesky of :func:`_solve3`,
    unrolled on scalars, with the pivots' reciprocals."""
    l00 = np.sqrt(v[0])
    i0 = 1.0 / l00
    l10 = v[1] * i0
    l20 = v[2] * i0
    l30 = v[3] * i0
    l40 = v[4] * i0
    l11 = np.sqrt(v[5] - l10 * l10)
    i1 = 1.0 / l11
    l21 = (v[6] - l20 * l10) * i1
    l31 = (v[7] - l30 * l10) * i1
    l41 = (v[8] - l40 * l10) * i1
    l22 = np.sqrt(v[9] - l20 * l20 - l21 * l21)
    i2 = 1.0 / l22
    l32 = (v[10] - l30 * l20 - l31 * l21) * i2
    l42 = (v[11] - l40 * l20 - l41 * l21) * i2
    l33 = np.sqrt(v[12] - l30 * l30 - l31 * l31 - l32 * l32)
    i3 = 1.0 / l33
    l43 = (v[13] - l40 * l30 - l41 * l31 - l42 * l32) * i3
    l44 = np.sqrt(v[14] - l40 * l40 - l41 * l41 - l42 * l42 - l43 * l43)
    i4 = 1.0 / l44
    y0 = b0 * i0
    y1 = (b1 - l10 * y0) * i1
    y2 = (b2 - l20 * y0 - l21 * y1) * i2
    y3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) * i3
    y4 = (b4 - l40 * y0 - l41 * y1 - l42 * y2 - l43 * y3) * i4
    z4 = y4 * i4
    z3 = (y3 - l43 * z4) * i3
    z2 = (y2 - l32 * z3 - l42 * z4) * i2
    z1 = (y1 - l21 * z2 - l31 * z3 - l41 * z4) * i1
    z0 = (y0 - l10 * z1 - l20 * z2 - l30 * z3 - l40 * z4) * i0
    return z0, z1, z2, z3, z4


@_ijit
def _solve4(v, b0, b1, b2, b3):
    """:func:`_solve5` for the leading 4x4 block of the same M (the prescribed climber)."""
    l00 = np.sqrt(v[0])
    i0 = 1.0 / l00
    l10 = v[1] * i0
    l20 = v[2] * i0
    l30 = v[3] * i0
    l11 = np.sqrt(v[5] - l10 * l10)
    i1 = 1.0 / l11
    l21 = (v[6] - l20 * l10) * i1
    l31 = (v[7] - l30 * l10) * i1
    l22 = np.sqrt(v[9] - l20 * l20 - l21 * l21)
    i2 = 1.0 / l22
    l32 = (v[10] - l30 * l20 - l31 * l21) * i2
    l33 = np.sqrt(v[12] - l30 * l30 - l31 * l31 - l32 * l32)
    i3 = 1.0 / l33
    y0 = b0 * i0
    y1 = (b1 - l10 * y0) * i1
    y2 = (b2 - l20 * y0 - l21 * y1) * i2
    y3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) * i3
    z3 = y3 * i3
    z2 = (y2 - l32 * z3) * i2
    z1 = (y1 - l21 * z2 - l31 * z3) * i1
    z0 = (y0 - l10 * z1 - l20 * z2 - l30 * z3) * i0
    return z0, z1, z2, z3


@_ijit
def _full_k(terms, y, q, l1, l1d, l1dd, prescribed, k):
    """Derivative (10-tuple) of one full state given as a 10-tuple ``y`` under forces ``q``
    (5-tuple); the climber coordinates replaced by the prescribed (l1, l1d, l1dd) if
    ``prescribed``. The arithmetic of :func:`_full_deriv`."""
    y4, y9 = y[4], y[9]
    if prescribed:
        y4, y9 = l1, l1d
    if terms == 0:
        v = _full_a(y[0], y[2], y[3], y4, y[5], y[6], y[7], y[8], y9, k)
    else:
        v = _full_c(y[0], y[2], y[3], y4, y[5], y[6], y[7], y[8], y9, k)
    b0, b1, b2, b3 = q[0] - v[15], q[1] - v[16], q[2] - v[17], q[3] - v[18]
    if prescribed:
        a0, a1, a2, a3 = _solve4(v, b0 - v[4] * l1dd, b1 - v[8] * l1dd,
                                 b2 - v[11] * l1dd, b3 - v[13] * l1dd)
        a4 = l1dd
    else:
        a0, a1, a2, a3, a4 = _solve5(v, b0, b1, b2, b3, q[4] - v[19])
    return (y[5], y[6], y[7], y[8], y9, a0, a1, a2, a3, a4)


@_ijit
def _axpy10(x, c, d):
    """x + c d of two 10-tuples."""
    return (x[0] + c * d[0], x[1] + c * d[1], x[2] + c * d[2], x[3] + c * d[3],
            x[4] + c * d[4], x[5] + c * d[5], x[6] + c * d[6], x[7] + c * d[7],
            x[8] + c * d[8], x[9] + c * d[9])


@_ijit
def _full_rk4_state(terms, x, q, prof, h, substeps, prescribed, stage_check, k, L):
    """RK4 of one full state given as a 10-tuple ``x`` under forces ``q`` (5-tuple); prof
    (substeps, 3, 3). Returns the new state (10-tuple). The stages live in scalars (tuples),
    each the arithmetic of :func:`_full_deriv` and ``x + h/2 k`` etc. ``stage_check``: a free
    climber outside (0, L) (m) at a stage fails the step (all NaN), as in
    :func:`_reduced_rk4_state`."""
    check = bool(stage_check) and not prescribed
    for s in range(substeps):
        if check and _outside(x[4], L):
            return _NAN10
        k1 = _full_k(terms, x, q, prof[s, 0, 0], prof[s, 0, 1], prof[s, 0, 2], prescribed, k)
        y = _axpy10(x, h / 2, k1)
        if check and _outside(y[4], L):
            return _NAN10
        k2 = _full_k(terms, y, q, prof[s, 1, 0], prof[s, 1, 1], prof[s, 1, 2], prescribed, k)
        y = _axpy10(x, h / 2, k2)
        if check and _outside(y[4], L):
            return _NAN10
        k3 = _full_k(terms, y, q, prof[s, 1, 0], prof[s, 1, 1], prof[s, 1, 2], prescribed, k)
        y = _axpy10(x, h, k3)
        if check and _outside(y[4], L):
            return _NAN10
        k4 = _full_k(terms, y, q, prof[s, 2, 0], prof[s, 2, 1], prof[s, 2, 2], prescribed, k)
        c = h / 6
        x = (x[0] + c * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
             x[1] + c * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
             x[2] + c * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]),
             x[3] + c * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3]),
             x[4] + c * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4]),
             x[5] + c * (k1[5] + 2 * k2[5] + 2 * k3[5] + k4[5]),
             x[6] + c * (k1[6] + 2 * k2[6] + 2 * k3[6] + k4[6]),
             x[7] + c * (k1[7] + 2 * k2[7] + 2 * k3[7] + k4[7]),
             x[8] + c * (k1[8] + 2 * k2[8] + 2 * k3[8] + k4[8]),
             x[9] + c * (k1[9] + 2 * k2[9] + 2 * k3[9] + k4[9]))
    return x


@_jit
def _full_deriv(terms, x, Q, l1, l1d, l1dd, prescribed, pars, out):
    """Derivative ``out`` (10,) of one full state ``x`` (10,) under forces ``Q`` (5,); if
    ``prescribed``, x's climber coordinates are first set to (l1, l1d) (in place) and its
    acceleration is l1dd. ``pars``: ``FullModel.kernel_pars``."""
    if prescribed:
        x[4], x[9] = l1, l1d
    d = _full_k(terms, (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]),
                (Q[0], Q[1], Q[2], Q[3], Q[4]), l1, l1d, l1dd, prescribed, pars[7])
    out[0], out[1], out[2], out[3], out[4] = d[0], d[1], d[2], d[3], d[4]
    out[5], out[6], out[7], out[8], out[9] = d[5], d[6], d[7], d[8], d[9]


@_jit
def _full_row(terms, x, Q, prof, h, substeps, prescribed, stage_check, pars, k1, k2, k3, k4,
              xs):
    """RK4 of one full state ``x`` (10,), in place; prof (substeps, 3, 3); ``stage_check`` as
    in :func:`_full_rk4_state`. k1..k4, xs: workspaces (10,) of the former array form, unused
    (the stages live in scalars)."""
    r = _full_rk4_state(terms, (x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]),
                        (Q[0], Q[1], Q[2], Q[3], Q[4]), prof, h, substeps, prescribed,
                        stage_check, pars[7], pars[3])
    x[0], x[1], x[2], x[3], x[4] = r[0], r[1], r[2], r[3], r[4]
    x[5], x[6], x[7], x[8], x[9] = r[5], r[6], r[7], r[8], r[9]


@_jit
def _full_rows(terms, X, Qs, prof, h, substeps, prescribed, stage_check, pars, lo, hi, out):
    """RK4 of rows lo..hi-1 of X (N, 10) into out (the body of the batch kernels);
    ``stage_check`` as in :func:`_full_rk4_state`."""
    k, L = pars[7], pars[3]  # FullModel.kernel_pars: (m_A, m_B, m_D, L, ...)
    ps = 1 if prof.shape[0] > 1 else 0  # row stride into prof
    for i in range(lo, hi):
        r = _full_rk4_state(terms, (X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5],
                                    X[i, 6], X[i, 7], X[i, 8], X[i, 9]),
                            (Qs[i, 0], Qs[i, 1], Qs[i, 2], Qs[i, 3], Qs[i, 4]),
                            prof[i * ps], h, substeps, prescribed, stage_check, k, L)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = r[0], r[1], r[2], r[3], r[4]
        out[i, 5], out[i, 6], out[i, 7], out[i, 8], out[i, 9] = r[5], r[6], r[7], r[8], r[9]


@_jit
def full_rk4(terms, X, Qs, prof, h, substeps, prescribed, stage_check, pars):
    """RK4 of the full model for each row of X (N, 10); prof and ``stage_check`` as in
    :func:`reduced_rk4`."""
    out = np.empty_like(X)
    _full_rows(terms, X, Qs, prof, h, substeps, prescribed, stage_check, pars, 0, X.shape[0],
               out)
    return out


@_pjit
def full_rk4_parallel(terms, X, Qs, prof, h, substeps, prescribed, stage_check, pars):
    """:func:`full_rk4` with the rows shared among numba's threads (same arithmetic)."""
    N = X.shape[0]
    out = np.empty_like(X)
    nchunks = (N + 63) // 64
    for c in _switch.prange(nchunks):
        _full_rows(terms, X, Qs, prof, h, substeps, prescribed, stage_check, pars, c * 64,
                   min(N, c * 64 + 64), out)
    return out


@_kjit
def kinematics(terms, x, pars, out):
    """Inertial positions then velocities of A, B, D (out: (2, 3, 2)) of one full state x
    (10,): the generated rotating-frame kinematics turned by nu (as ``inertial_kinematics``)."""
    mA, mB, mD, L, rB, rD = pars
    if terms == 0:
        v = _kin_a(x[0], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], mA, mB, mD, L, rB, rD)
    else:
        v = _kin_c(x[0], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], mA, mB, mD, L, rB, rD)
    f = np.empty(12)  # literal indices: the generated tuple mixes ints (a 0) and floats
    f[0] = v[0]
    f[1] = v[1]
    f[2] = v[2]
    f[3] = v[3]
    f[4] = v[4]
    f[5] = v[5]
    f[6] = v[6]
    f[7] = v[7]
    f[8] = v[8]
    f[9] = v[9]
    f[10] = v[10]
    f[11] = v[11]
    c, s = np.cos(x[1]), np.sin(x[1])
    for k in range(2):
        for m in range(3):
            px, py = f[6 * k + 2 * m], f[6 * k + 2 * m + 1]
            out[k, m, 0] = c * px - s * py
            out[k, m, 1] = s * px + c * py


#: serial kernel -> its threaded twin (used for batches of PARALLEL_MIN_ROWS rows or more)
PARALLEL = {reduced_rk4: reduced_rk4_parallel, full_rk4: full_rk4_parallel}
