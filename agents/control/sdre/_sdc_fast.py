"""Compiled (numba) twin of :meth:`agents.control.sdre.controller.SDREController.factorize` for the circular-orbit
models: the same probes and arithmetic, but each probe's derivative comes from the dynamics
package's compiled per-state kernel ``tss_gym.dynamics._fast._reduced_deriv`` (the *same*
generated equations as ``CircularModel.derivative``, compiled; agreement to rounding is tested).
Used when the kernels are on (:mod:`tss_gym._jit`); ``SDREController(..., compiled_sdc=False)``
forces the numpy path. The functions take arrays and an :class:`SDCProblem`, the frozen record of
what the kernels need, which the controller builds once.

:func:`decide_fused` runs a whole batch of decisions in one compiled call: this factorization,
the compiled Riccati solve of ``agents/control/sdre/_care_kernels.py`` (sign function from scratch + Newton polish),
the gain, the drift feedforward (the KKT steady state / least-squares cancellation of
``SDREController._apply_feedforward``) and the saturation. Cost per state on the climber tasks
(2 Gauss points): 2 + n_act + 4 m derivative evaluations for the factorization (~2-3 us), the
Riccati solve ~5 us (m = 4) to ~17 us (m = 6).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from tss_gym import _jit
from tss_gym.dynamics import _fast

from . import _care_kernels

#: The compiled SDC path is on (the project's switch, :mod:`tss_gym._jit`).
ENABLED = _jit.ENABLED
_deriv = _fast._reduced_deriv
_FF_CODE = {"none": 0, "cancel": 1, "optimal": 2}


@dataclasses.dataclass(frozen=True)
class SDCProblem:
    """What the compiled kernels need of one SDRE controller, built once by it (``SDREController.
    sdc_problem``): the model's kernel data and the controller's fixed arrays, no objects.

    Attributes:
        terms: formulation code of the dynamics kernels (``_fast.REDUCED_TERMS``).
        free: the climber is a state (else prescribed or fixed: ``clim`` columns per decision).
        pars: the model's ``kernel_pars`` (orbit radius m, rate 1/s, derived parameters).
        force_index: (n_act,) int64 generalized-force index of each actuator.
        force_limits: (n_act,) actuator limits, N or N m (the action's scale).
        S: (m,) int64 indices of the regulated states.
        scale: (n,) state scales (SI units of each state).
        fd_step: central-difference step in scaled units.
        gauss_nodes, gauss_weights: (n_gauss,) Gauss-Legendre points on [0, 1].
        omega0: orbit rate, 1/s (scaled time ``tau = omega0 t``).
        Q: (m, m), R: (n_act, n_act), R_inv: (n_act, n_act) weights in scaled units.
        alpha_s: degree of stability per unit of ``tau``.
        feedforward: 0 none, 1 cancel, 2 optimal (``SDREController.feedforward``).
    """

    terms: int
    free: bool
    pars: tuple
    force_index: np.ndarray
    force_limits: np.ndarray
    S: np.ndarray
    scale: np.ndarray
    fd_step: float
    gauss_nodes: np.ndarray
    gauss_weights: np.ndarray
    omega0: float
    Q: np.ndarray
    R: np.ndarray
    R_inv: np.ndarray
    alpha_s: float
    feedforward: int

    @property
    def m(self) -> int:
        return self.S.shape[0]

    @property
    def n_act(self) -> int:
        return self.force_index.shape[0]


def supports(model) -> bool:
    """True when the compiled path covers this model (the circular-orbit reduced models)."""
    return ENABLED and type(model).__name__ == "CircularModel"


def problem(model, S, force_index, force_limits, scale, fd_step, gauss_nodes, gauss_weights,
            omega0, Q, R, alpha_s, feedforward) -> SDCProblem:
    """The frozen :class:`SDCProblem` of a circular-orbit ``model`` and a controller's arrays
    (copied, C-contiguous, read-only)."""
    def frozen(a, dtype=float):
        a = np.array(a, dtype=dtype, order="C")
        a.setflags(write=False)
        return a
    return SDCProblem(
        terms=_fast.REDUCED_TERMS[model.formulation], free=model.climber == "free",
        pars=model.kernel_pars,
        force_index=frozen(force_index, np.int64), force_limits=frozen(force_limits),
        S=frozen(S, np.int64), scale=frozen(scale), fd_step=float(fd_step),
        gauss_nodes=frozen(gauss_nodes), gauss_weights=frozen(gauss_weights),
        omega0=float(omega0), Q=frozen(Q), R=frozen(R), R_inv=frozen(np.linalg.inv(R)),
        alpha_s=float(alpha_s), feedforward=_FF_CODE[feedforward])


@_jit.jit(fastmath=False)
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
# the Riccati module's kernels (the same switch and flags)
_care_kernel = _care_kernels._care_kernel
_lu_solve = _care_kernels._lu_solve
_householder_ls = _care_kernels._householder_ls

@_jit.jit(fastmath=False)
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

@_jit.jit(fastmath=False)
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

@_jit.jit(fastmath=False)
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


@_jit.jit(fastmath=False)
def _observe_decide_kernel(observation, obs_index, obs_affine, certify_tol, action32,
                           terms, free, pars, X, XR, RD, clim, fidx, flim, S, scale, h, gs, gw,
                           omega0, Qw, Rw, Rinv, alpha_s, P0, warm, ff, tol, max_iter,
                           A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act):
    """One observation decoded and decided in one call: ``X[0, obs_index[j]] = observation[j]
    * obs_affine[0, j] + obs_affine[1, j]`` (``TaskSpec.decode``'s arithmetic at t = 0, in
    float64), then :func:`_decide_kernel` on the rest of the arguments (``XR``: a fixed
    factorization point). Returns the Riccati route's method code with the action written to
    ``action32`` as float32 where the answer is certified (``cert[0]`` and ``res[0] <
    certify_tol``), -1 where it is not (``action32`` untouched), -2 with nothing computed
    where an observation entry is not finite."""
    for j in range(observation.shape[0]):
        if not np.isfinite(observation[j]):
            return -2
    for j in range(obs_index.shape[0]):
        X[0, obs_index[j]] = np.float64(observation[j]) * obs_affine[0, j] + obs_affine[1, j]
    _decide_kernel(terms, free, pars, X, XR, RD, clim, fidx, flim, S, scale, h, gs, gw,
                   omega0, Qw, Rw, Rinv, alpha_s, P0, warm, ff, tol, max_iter,
                   A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act)
    if cert[0] and res[0] < certify_tol:
        for j in range(action32.shape[0]):
            action32[j] = np.float32(act[0, j])
        return method[0]
    return -1


def _outputs(problem: SDCProblem, N: int):
    """The output arrays (A, B, e, df, f(x_ref)[S]) of the SDC kernels for N decisions."""
    m, na = problem.m, problem.n_act
    return (np.empty((N, m, m)), np.empty((N, m, na)), np.empty((N, m)), np.empty((N, m)),
            np.empty((N, m)))


def factorize_compiled(problem: SDCProblem, clim, x, xr):
    """(A, B, e, df, f(x_ref)[S]) exactly as the numpy path of ``SDREController.factorize``
    computes them, at states ``x`` (N, n) about ``xr`` (N, n); ``clim`` (N, 3) the climber's
    (l1, l1_dot, l1_ddot) per decision (m, m/s, m/s^2; unused when it is a state)."""
    N = x.shape[0]
    A, B, E, DF, FR = _outputs(problem, N)
    p = problem
    _sdc_kernel(p.terms, p.free, p.pars, np.ascontiguousarray(x), np.ascontiguousarray(xr), clim,
                p.force_index, p.force_limits, p.S, p.scale, p.fd_step, p.gauss_nodes,
                p.gauss_weights, p.omega0, A, B, E, DF, FR)
    if not (np.isfinite(A).all() and np.isfinite(B).all()):
        raise FloatingPointError("the SDC factorization is not finite (singular configuration?)")
    return A, B, E, DF, FR


def _decision_outputs(problem: SDCProblem, N: int):
    """The output arrays of :func:`_decide_kernel` for N decisions, and a zero reference rate."""
    m, na = problem.m, problem.n_act
    return _outputs(problem, N) + (
        np.empty((N, m)), np.empty((N, m, m)), np.empty(N), np.empty(N), np.empty(N, np.bool_),
        np.empty(N, np.int64), np.empty(N, np.int64), np.empty((N, na, m)), np.empty((N, na)),
        np.zeros((N, m)))


def decide_fused(problem: SDCProblem, clim, x, xr, rdot, P0, tol=1e-10, newton_tol=1e-13,
                 max_iter=12, return_method=False, buffers=None):
    """One compiled call for factorization + Riccati (sign function from scratch + Newton polish,
    then the warm start ``P0`` and Bass restarts where that is not certified) + gain + drift
    feedforward + saturation: the same arithmetic as the separate paths, to rounding. ``clim``
    as in :func:`factorize_compiled`; ``rdot`` the reference rate on the regulated states (N, m)
    or 0. Returns (A, B, e, df, f(x_ref)[S], d, P, Q-relative residual, ok, K, a), and with
    ``return_method`` the Riccati kernel's per-row attempt code last (see
    ``agents.control.sdre.riccati.care_compiled``). ``buffers``: a dict the caller keeps, to reuse the output
    arrays between calls (two sets in turn, so that a call's ``P`` can be the next call's ``P0``;
    the arrays returned are overwritten two calls later)."""
    p = problem
    N = x.shape[0]
    if buffers is None:
        out = _decision_outputs(p, N)
    else:
        sets = buffers.get(N)
        if sets is None:
            sets = buffers[N] = [_decision_outputs(p, N), _decision_outputs(p, N), 0]
        sets[2] ^= 1
        out = sets[sets[2]]
    A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act, RD = out
    if np.ndim(rdot) != 0:
        RD = np.ascontiguousarray(rdot, dtype=float)
    warm = P0 is not None
    if warm and not P0.flags.c_contiguous:
        P0 = np.ascontiguousarray(P0)
    elif not warm:
        P0 = np.empty((N, 0, 0))
    _decide_kernel(p.terms, p.free, p.pars, x, xr, RD, clim, p.force_index, p.force_limits, p.S,
                   p.scale, p.fd_step, p.gauss_nodes, p.gauss_weights, p.omega0, p.Q, p.R,
                   p.R_inv, p.alpha_s, P0, warm, p.feedforward, newton_tol, max_iter,
                   A, B, E, DF, FR, D, P, res, resq, cert, iters, method, K, act)
    ok = cert & (res < tol)  # a non-finite A or B gives res = inf: not ok
    if return_method:
        return A, B, E, DF, FR, D, P, resq, ok, K, act, method
    return A, B, E, DF, FR, D, P, resq, ok, K, act


class OneDecision:
    """:func:`decide_fused` for one state, with the kernel's constant arguments packed once and two
    sets of output arrays used in turn (a call's ``P`` is the next call's warm start): the same
    kernel on the same arguments, without the per-call allocations. ``clim`` (1, 3): the climber
    columns, the same at every call (a fixed or free climber)."""

    def __init__(self, problem: SDCProblem, clim, tol=1e-10, newton_tol=1e-13, max_iter=12):
        p = problem
        self.tol = tol
        self._head = (p.terms, p.free, p.pars)
        self._middle = (np.ascontiguousarray(clim, dtype=float), p.force_index, p.force_limits,
                        p.S, p.scale, p.fd_step, p.gauss_nodes, p.gauss_weights, p.omega0, p.Q,
                        p.R, p.R_inv, p.alpha_s)
        self._tail = (True, p.feedforward, newton_tol, max_iter)
        self._sets = (_decision_outputs(p, 1), _decision_outputs(p, 1))
        self.P_out = (self._sets[0][6], self._sets[1][6])  # the P each set's call writes
        self._turn = 0
        # each turn's argument tuple, rebuilt only when x, xr or P0 is another array: in a closed
        # loop x and xr are the caller's kept rows and P0 the other set's P, so two tuples serve
        # every call; with each tuple the compiled overload's entry point for its types (the
        # tuple's objects keep their types, so it is typed once instead of at every call)
        self._args = [None, None]
        self._entries = [None, None]
        self._observe_entries = [None, None]  # for a float32 observation, C-contiguous, writeable
        self._last = None

    def _arguments(self, turn, x, xr, P0):
        """The kernel's argument tuple of ``turn`` for these inputs (kept while they are the
        same arrays)."""
        args = self._args[turn]
        if args is None or args[3] is not x or args[4] is not xr or args[19] is not P0:
            out = self._sets[turn]
            args = self._args[turn] = (*self._head, x, xr, out[14], *self._middle, P0,
                                       *self._tail, *out[:14])
            self._entries[turn] = _jit.overload_entry(_decide_kernel, args)
            self._observe_entries[turn] = None
        return args

    def observe(self, observation, decode, x, xr, P0, action32):
        """:func:`_observe_decide_kernel`: ``observation`` (k,) float32, C-contiguous and
        writeable (the type its compiled entry point is kept for) decoded by ``decode`` =
        (obs_index, obs_affine (2, k), certify_tol) into ``x`` (1, n), then decided about the
        fixed point ``xr`` (1, n); ``certify_tol`` is :attr:`tol` as a rule. Returns the
        kernel's code (the route's method, -1 not certified, -2 a non-finite observation) and
        the outputs as :meth:`__call__` does (None for -2)."""
        turn = self._turn = self._turn ^ 1
        args = self._args[turn]
        if args is None or args[3] is not x or args[4] is not xr or args[19] is not P0:
            args = self._arguments(turn, x, xr, P0)
        oargs = (observation, *decode, action32, *args)
        entry = self._observe_entries[turn]
        if entry is None:  # the dispatcher (compiles or loads the overload), then its entry point
            code = _observe_decide_kernel(*oargs)
            self._observe_entries[turn] = _jit.overload_entry(_observe_decide_kernel, oargs)
        else:
            code = entry(*oargs)
        if code == -2:  # nothing computed: the turn stays, so P0 stays the other set's P
            self._turn ^= 1
            return code, None
        self._last = (_observe_decide_kernel, oargs)
        return code, self._sets[turn]

    def __call__(self, x, xr, P0):
        """The outputs ``(A, B, e, df, f(x_ref)[S], d, P, residual, Q-relative residual,
        certificate, iterations, method, K, action, zero rate)`` for state ``x`` (1, n) about
        ``xr`` (1, n), warm start ``P0`` (1, m, m) C-contiguous; certified where
        ``certificate[0] and residual[0] < tol``."""
        turn = self._turn = self._turn ^ 1
        args = self._arguments(turn, x, xr, P0)
        entry = self._entries[turn]
        if entry is None:  # no compiled overload for these types yet: the dispatcher compiles it
            _decide_kernel(*args)
            self._entries[turn] = _jit.overload_entry(_decide_kernel, args)
        else:
            entry(*args)
        self._last = (_decide_kernel, args)
        return self._sets[turn]

    @property
    def last_call(self):
        """``(kernel, arguments)`` of the last call (None before the first):
        :func:`_decide_kernel` (``__call__``) or :func:`_observe_decide_kernel`
        (:meth:`observe`, whose arguments from the sixth on are :func:`_decide_kernel`'s);
        the inputs hold that call's values until the next call."""
        return self._last
