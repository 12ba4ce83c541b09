"""SDRE control with a prescribed degree of stability (paper section 3) for every tss-gym task.

Units. Everything is solved in the task's scaled units (``TaskSpec``, ``tss_gym/envs/task.py``):
error ``e = (x - x_ref) / scale``, scaled time ``tau = omega0 t``, action ``a = Q_phys / force_limits``
in [-1, 1]; the cost is the env's own ``int (e'Qe + a'Ra) dtau``. With ``D = diag(scale)``:

    A_s = D^-1 A_SI D / omega0,   B_s = D^-1 B_SI diag(force_limits) / omega0,   alpha_s = alpha / omega0,

so a degree of stability ``alpha`` in 1/s is ``alpha / omega0`` per unit of ``tau``. In SI the
Riccati data are ~1e-16 (``B``) against ~1e-9 (``A``); scaled, the entries are O(1e-2..1e3).

Factorization (state-dependent coefficients). The paper factors its hand-derived equations as
``f(x) = A(x) x`` by grouping terms (e.g. ``sin(theta)/theta``). Here ``f`` is *the same function
the environment integrates* (``task.model.derivative``, generated from the Lagrangian; never
retyped), and the SDC is built numerically about the reference ``x_ref``:

    f(x) - f(x_ref) = A(x) (x - x_ref),
    A(x) = J_bar + (Delta f - J_bar e) e' / (e'e),   J_bar = sum_k w_k J(x_ref + s_k (x - x_ref)),

with ``J`` the Jacobian by central differences (in scaled coordinates) and ``(s_k, w_k)`` Gauss-
Legendre points on [0, 1]. ``J_bar e`` is the exact integral ``int_0^1 J ds e = Delta f`` up to
quadrature and difference errors; the rank-one term removes that remainder, so ``A(x) e`` equals
``Delta f`` to rounding (test ``test_sdc_exact``). Like every SDC it is one of infinitely many
(the paper's grouping is another); it tends to the Jacobian at the reference (so near the target
the controller is the LQR of the linearization) and is smooth in ``x`` away from it. ``B(x)`` is the
exact ``df/dQ`` (the equations are affine in the generalized forces), from one extra evaluation
per actuator with ``Q = force_limit``. All probes of a decision (and of a whole batch of
decisions) go through ONE batched ``derivative`` call.

Regulated states, drift and orbit states. The regulated states are those with a positive diagonal
weight in ``Q`` (libration: all 4; climber transfer: all 6; full orbit: theta, l1 and their rates).
The others (the full model's ``r, nu, r_dot, nu_dot``, weight 0) are *not* regulated and removed
from the Riccati problem: the factorization point takes their current values (``x_ref[O] = x[O]``),
so they enter only as parameters of ``A(x), B(x)`` and of the drift. (They cannot be stabilized
anyway: ``nu`` is cyclic and the orbit is moved only through the weak internal coupling.)
The error then obeys ``de/dtau = A(x) e + B(x) a + d`` with the known drift
``d = (f(x_ref) - dx_ref/dt) / (omega0 scale)``: zero for the fixed-climber libration tasks (the
radial configuration is an equilibrium), nonzero where the climber moves (the prescribed
profile's Coriolis and inertial terms), where a climber held at a target needs a holding force,
and for the non-circular orbit. Two treatments (``feedforward=``):

- ``"optimal"`` (default): the frozen problem's optimal steady state. Minimise ``e'Qe + a'Ra``
  subject to ``0 = A e + B a + d`` (a KKT linear system per decision) for ``(e*, a*)``, then
  ``a = clip(a* - K (e - e*), -1, 1)``: the LQ-optimal answer to a constant known disturbance,
  which trades the standing error against the torque it would take to remove it. Accepted only
  if ``|e*| <= 1`` (within the cost's scales) and ``|a*| <= 1`` (inside the actuator box); else
  the cancellation below (a fast-varying drift, e.g. the eccentric orbit, has no meaningful
  steady state);
- ``"cancel"``: ``a_ff = -B^+ d`` (least squares; cancels the part of ``d`` in the range of ``B``
  whatever it costs), ``a = clip(a_ff - K e, -1, 1)``;
- ``"none"`` (or ``False``): the plain SDRE ``a = clip(-K e, -1, 1)``.

Stabilizability / detectability and fallback. The Riccati equation of ``(A + alpha I, B, Q, R)``
has a stabilizing solution iff the pair is stabilizable (``Q > 0`` on the regulated states makes
it detectable). Every solution the solver returns is verified (small residual *and* Hurwitz
``A + alpha I - BK``): that is a certificate of stabilizability at that state. Where no verified
solution exists, the PBH test (``pbh_stabilizable``; rank of ``[A + alpha I - lambda I, B]`` at the
eigenvalues with ``Re lambda >= 0``) is run to report why, and the gain falls back to: the previous
decision's gain of that batch slot, else the LQR gain at the reference (computed at construction),
else zero feedback. ``check="pbh"`` runs the PBH tests at every decision.

Every decision's route is counted (``SDREController.fallback_counts``, keys :data:`GAIN_ROUTES`):
the solver route that certified the gain (sign function, Newton-Kleinman from the warm start,
Newton-Kleinman from Bass's gains, scipy) or the fallback that replaced it (previous gain,
reference gain, zero feedback). Zero feedback also warns (once per controller).
"""
from __future__ import annotations

import warnings

import numpy as np

from . import _sdc_fast
from ._sdc_fast import decide_fused, factorize_compiled
from .linear import (DecisionInfo, Factorization, gauss_legendre_01, pbh_detectable,  # noqa: F401
                     pbh_stabilizable, steady_state, weight_matrix)
from .riccati import ROUTES, route_of_method, solve_care

#: where a decision's gain came from: a certified Riccati solution (its solver route) or a
#: fallback, in this order (the keys of ``SDREController.fallback_counts``)
GAIN_ROUTES = ROUTES + ("previous", "reference", "zero")


class SDREController:
    """SDRE with a prescribed degree of stability on a :class:`~tss_gym.envs.core.TaskSpec`.

    Args:
        task: the env's ``TaskSpec`` (``env.unwrapped.task``); only its documented members are used.
        alpha: prescribed degree of stability, 1/s (>= 0).
        Q, R: weights in the task's scaled units; default the task's own (the env's cost).
        n_gauss: Gauss points of the averaged Jacobian.
        fd_step: central-difference step in scaled units.
        feedforward: 'optimal' (default), 'cancel' or 'none' (False): the known drift, see the
            module docstring.
        check: 'certificate' (PBH only where the solve fails) or 'pbh' (at every decision).
        compiled: numba Riccati kernel (default when available).
        compiled_sdc: evaluate the factorization's probes with the dynamics package's compiled
            per-state kernel (circular-orbit models; default when available, see
            ``agents/control/sdre/_sdc_fast.py``); ``False``: one batched ``model.derivative`` call.
        fused: with both compiled paths, do factorization + Riccati + gain in one compiled call
            (default); a batch with any uncertified row is redone by the separate path.
    """

    def __init__(self, task, alpha: float = 0.0, Q=None, R=None, n_gauss: int = 2,
                 fd_step: float = 1e-5, feedforward="optimal", check: str = "certificate",
                 compiled: bool | None = None, compiled_sdc: bool | None = None,
                 fused: bool | None = None):
        alpha = float(alpha)
        if not (np.isfinite(alpha) and alpha >= 0):
            raise ValueError(f"alpha = {alpha!r} must lie in [0, inf) 1/s")
        if int(n_gauss) < 1:
            raise ValueError(f"n_gauss = {n_gauss!r} must be an integer in [1, inf)")
        if not (np.isfinite(fd_step) and 0 < fd_step < 1):
            raise ValueError(f"fd_step = {fd_step!r} must lie in (0, 1)")
        if check not in ("certificate", "pbh"):
            raise ValueError(f"check = {check!r} is not one of 'certificate', 'pbh'")
        self.task = task
        self.model = task.model
        self.omega0 = float(task.omega0)
        self.alpha = alpha
        self.alpha_s = alpha / self.omega0
        n = task.state_dim
        Qf = np.array(task.Q if Q is None else weight_matrix("Q", Q, n), dtype=float)
        Rf = np.array(task.R if R is None else weight_matrix("R", R, task.n_act), dtype=float)
        if np.linalg.eigvalsh(Rf).min() <= 0:
            raise ValueError("R must be positive definite")
        if np.linalg.eigvalsh(Qf).min() < -1e-12 * max(1.0, np.abs(Qf).max()):
            raise ValueError("Q must be positive semi-definite")
        self.Q_full, self.R = Qf, Rf
        self.S = np.nonzero(np.diag(Qf) > 0)[0]  # regulated states
        if len(self.S) == 0:
            raise ValueError("Q has no positive diagonal weight: nothing to regulate")
        self.O = np.setdiff1d(np.arange(n), self.S)
        self.Q = Qf[np.ix_(self.S, self.S)]
        self.scale = np.asarray(task.scale, dtype=float)
        self.scale_S = self.scale[self.S]
        self.force_index = np.asarray(task.force_index)
        self.force_limits = np.asarray(task.force_limits, dtype=float)
        self.n_act = len(self.force_index)
        self.m = len(self.S)
        self.n_gauss = int(n_gauss)
        self.gs, self.gw = gauss_legendre_01(self.n_gauss)
        self.h = float(fd_step)
        if feedforward is False or feedforward is None:
            feedforward = "none"
        if feedforward is True:
            feedforward = "optimal"
        if feedforward not in ("optimal", "cancel", "none"):
            raise ValueError(f"feedforward = {feedforward!r} is not one of 'optimal', 'cancel', 'none'")
        self.feedforward = feedforward
        self.check = check
        self.compiled = compiled
        self._sdc_fast = _sdc_fast
        self._buffers = {}  # the one-call path's output arrays, reused (decide_fused)
        self._clim_cache = {}  # N -> the climber columns of a fixed or free climber
        self._one = None  # the one-state path (decide_one), built at its first use
        can = _sdc_fast.supports(self.model)
        self.compiled_sdc = can if compiled_sdc is None else (bool(compiled_sdc) and can)
        self._P_prev = None
        self._K_prev = None
        self._fused = (self.compiled_sdc and compiled is not False and fused is not False)
        #: what the compiled kernels need, frozen (``agents.control.sdre._sdc_fast.SDCProblem``); None when
        #: the compiled factorization does not apply
        self.sdc_problem = (_sdc_fast.problem(self.model, self.S, self.force_index,
                                              self.force_limits, self.scale, self.h, self.gs,
                                              self.gw, self.omega0, self.Q, self.R, self.alpha_s,
                                              self.feedforward)
                            if self.compiled_sdc else None)
        self._eye = np.eye(self.m)
        self._Rinv = np.linalg.inv(Rf)
        tt = np.array([0.0, 1.0, 123.4, 1.0e4, 1.0e6])
        refs = self._reference(tt, None)[:, self.S]
        self._static_ref = bool(np.all(refs == refs[0]))
        self._xr0_S = refs[0].copy()
        self._rs = 1.0 / (self.scale_S * self.omega0)
        # LQR at the reference (t = 0, the task's current target): warm start and fallback.
        self.P_ref, B_ref = self._lqr_at(0.0)
        self.K_ref = np.linalg.solve(self.R, B_ref.T @ self.P_ref)
        self._warned_zero = False
        self.reset_counts()

    @property
    def one_state_decision(self):
        """The one-state path's packed kernel call (``_sdc_fast.OneDecision``, whose
        ``last_arguments`` are its last call's) once :meth:`decide_row` has built it and the
        path applies; None otherwise."""
        return self._one or None

    def reset_counts(self):
        """Zero :attr:`fallback_counts` (the construction's reference solve is not counted)."""
        #: decisions per gain route since construction or :meth:`reset_counts` (see
        #: :data:`GAIN_ROUTES`); every decision adds one to exactly one key
        self.fallback_counts = dict.fromkeys(GAIN_ROUTES, 0)

    def _count(self, route, fallback=None):
        """Add the decisions of one batch: ``route`` (N,) solver route codes (-1: none) and
        ``fallback`` (N,) '' | 'previous' | 'reference' | 'zero' where the route is -1."""
        counts = self.fallback_counts
        route = np.asarray(route)
        if route.size == 1:  # one decision (the policy's predict): one integer increment
            c = int(route.reshape(-1)[0])
            if c >= 0:
                counts[ROUTES[c]] += 1
        else:
            n = np.bincount(route[route >= 0], minlength=len(ROUTES))
            for c in np.flatnonzero(n):
                counts[ROUTES[c]] += int(n[c])
        if fallback is not None:
            for name in ("previous", "reference", "zero"):
                counts[name] += int(np.count_nonzero(fallback == name))
            if not self._warned_zero and np.any(fallback == "zero"):
                self._warned_zero = True
                warnings.warn(f"SDRE (alpha = {self.alpha} 1/s): no certified Riccati solution and "
                              "no stabilizing fallback gain at some decision; zero feedback applied "
                              "there (counted in fallback_counts['zero'])", RuntimeWarning,
                              stacklevel=3)

    # ------------------------------------------------------------------------------------
    def _lqr_at(self, t: float):
        """(P, B) of the LQR at the reference at time ``t`` s (the task's current target)."""
        tt = np.full(1, float(t))
        fac = self.factorize(tt, self._reference(tt, None))
        A = fac.A + self.alpha_s * np.eye(self.m)
        P, info = solve_care(A, fac.B, self.Q, self.R)
        if not info.ok[0]:
            raise ValueError("the Riccati equation has no stabilizing solution at the reference "
                             f"(t = {t} s, alpha = {self.alpha_s * self.omega0} 1/s; PBH "
                             f"stabilizable: {bool(pbh_stabilizable(A, fac.B)[0])})")
        return P[0], fac.B[0]

    def lqr_at(self, t: float) -> np.ndarray:
        """The Riccati solution ``P`` (scaled units, the regulated states ``S``) of the
        linearization at the reference at time ``t`` s: :attr:`P_ref` at ``t = 0``; differs
        from it where the dynamics depend on time (a prescribed climber)."""
        return self._lqr_at(t)[0]

    def reference_value(self, t, x, target=None) -> np.ndarray:
        """``e' P_ref e`` of states ``x`` (N, n) at times ``t`` (N,) s: the cost-to-go of the LQR at
        the reference (:attr:`P_ref`, with this controller's alpha) from each state, in the task's
        scaled units (the cost's ``d tau = omega0 dt``), unweighted; ``e`` are the regulated
        states' scaled errors from the reference at ``t`` (``target``: (N,) climber targets, m,
        or None). Exact for the linearization without saturation; a quadratic estimate elsewhere."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        t = np.broadcast_to(np.asarray(t, dtype=float), x.shape[:1])
        e = (x[:, self.S] - self._reference(t, target)[:, self.S]) / self.scale_S
        return np.einsum("ni,ij,nj->n", e, self.P_ref, e)

    def _reference(self, t, target):
        t = np.asarray(t, dtype=float)
        if t.shape == (1,) and (target is None or np.size(target) == 1):
            # one state: the task's scalar path (the same function, without broadcasting)
            ref = self.task.reference(float(t[0]),
                                      None if target is None else float(np.ravel(target)[0]))
            return np.array(ref, dtype=float).reshape(1, -1)
        if target is None:
            return np.broadcast_to(self.task.reference(t), t.shape + (self.task.state_dim,)).copy()
        return np.broadcast_to(self.task.reference(t, target),
                               t.shape + (self.task.state_dim,)).copy()

    def _climber_columns(self, t, N):
        """(N, 3) climber (l1, l1_dot, l1_ddot) at times ``t`` (N,) for the compiled kernels, m,
        m/s, m/s^2 (zeros when the climber is a state)."""
        model = self.model
        if model.climber != "prescribed":  # the same columns at every time: built once per N
            clim = self._clim_cache.get(N)
            if clim is None:
                clim = self._clim_cache[N] = np.zeros((N, 3))
                if model.climber == "fixed":
                    clim[:, 0] = model.l1_fixed
            return clim  # (the kernels only read it)
        clim = np.zeros((N, 3))
        if N == 1 or (t == t[0]).all():  # one time: the profile's memoized scalar path
            clim[:] = model.profile(float(t[0]))
        else:
            pos, vel, acc = model.profile(t)
            clim[:, 0], clim[:, 1], clim[:, 2] = pos, vel, acc
        return clim

    def _prepare(self, t, x, target):
        """(t (N,), x (N, n), factorization point x_ref (N, n), reference rate on S)."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 2:
            x = np.atleast_2d(x)
        N = x.shape[0]
        t = np.asarray(t, dtype=float)
        if t.shape != (N,):
            t = np.broadcast_to(t, (N,))
        if self._static_ref and target is None:  # regulated reference constant: no call needed
            xr = x.copy()
            xr[:, self.S] = self._xr0_S
        else:
            xr = self._reference(t, target)
            if len(self.O):
                xr[:, self.O] = x[:, self.O]
        return t, x, xr, self._reference_rate(t, target)

    def _reference_rate(self, t, target=None):
        """Rate of the regulated reference components, by central differences in t (0 where the
        regulated reference was found constant in time at construction)."""
        if self._static_ref:
            return 0.0
        ht = 1.0
        return (self._reference(t + ht, target)
                - self._reference(t - ht, target))[:, self.S] / (2 * ht)

    def factorize(self, t, x, target=None) -> Factorization:
        """Scaled SDC of the regulated error dynamics at times ``t`` (N,) and states ``x`` (N, n)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        N, n = x.shape
        t = np.broadcast_to(np.asarray(t, dtype=float), (N,))
        S, m, na = self.S, self.m, self.n_act
        xr = self._reference(t, target)
        xr[:, self.O] = x[:, self.O]
        rdot = self._reference_rate(t, target)
        dx = x - xr
        rs = 1.0 / (self.scale_S * self.omega0)  # row scaling: SI rate -> d e / d tau
        if self.compiled_sdc:
            A, B, e, df, fr = factorize_compiled(self.sdc_problem, self._climber_columns(t, N),
                                                 x, xr)
            return Factorization(A=A, B=B, d=(fr - rdot) * rs * np.ones_like(e), e=e, df=df)
        # ---- probe batch: [x, x_ref, x + B probes (na), gauss points +- h (2 m ng)] ----
        K = 2 + na + 2 * m * self.n_gauss
        X = np.empty((N, K, n))
        X[:, 0], X[:, 1] = x, xr
        X[:, 2:2 + na] = x[:, None]
        Qf = np.zeros((N, K, self.model.force_dim))
        Qf[:, 2 + np.arange(na), self.force_index] = self.force_limits
        pert = np.zeros((m, n))
        pert[np.arange(m), S] = self.h * self.scale_S
        k = 2 + na
        for s in self.gs:
            g = xr + s * dx  # (N, n)
            X[:, k:k + m] = g[:, None] + pert
            X[:, k + m:k + 2 * m] = g[:, None] - pert
            k += 2 * m
        F = self.model.derivative(np.repeat(t, K), X.reshape(N * K, n),
                                  Qf.reshape(N * K, -1)).reshape(N, K, n)
        fx, fr = F[:, 0, S], F[:, 1, S]
        B = np.swapaxes(F[:, 2:2 + na, S] - fx[:, None], 1, 2) * rs[None, :, None]
        J = np.zeros((N, m, m))
        k = 2 + na
        for w in self.gw:
            Jk = (F[:, k:k + m, S] - F[:, k + m:k + 2 * m, S]) / (2 * self.h)  # (N, col, row)
            J += w * np.swapaxes(Jk, 1, 2)
            k += 2 * m
        J *= rs[None, :, None]
        e = dx[:, S] / self.scale_S
        df = (fx - fr) * rs
        ee = np.einsum("ni,ni->n", e, e)
        corr = df - np.einsum("nij,nj->ni", J, e)
        safe = ee > 1e-24
        A = J + np.where(safe[:, None, None],
                         corr[:, :, None] * e[:, None, :] / np.where(safe, ee, 1.0)[:, None, None],
                         0.0)
        d = (fr - rdot) * rs
        return Factorization(A=A, B=B, d=d * np.ones_like(e), e=e, df=df)

    # ------------------------------------------------------------------------------------
    def reset(self, mask=None):
        """Forget the warm starts (all, or the batch slots where ``mask`` is true)."""
        if mask is None or self._P_prev is None:
            self._P_prev, self._K_prev = None, None
            return
        mask = np.asarray(mask, dtype=bool)
        if mask.shape == (self._P_prev.shape[0],):
            self._P_prev[mask] = self.P_ref
            self._K_prev[mask] = self.K_ref

    def _decide_fused(self, t, x, target, return_info):
        """The compiled one-call path (circular models); None where a row needs the full path."""
        t, x, xr, rdot = self._prepare(t, x, target)
        N = x.shape[0]
        if self._P_prev is None or self._P_prev.shape[0] != N:
            self.reset()
            P0 = np.broadcast_to(self.P_ref, (N, self.m, self.m))
        else:
            P0 = self._P_prev
        A, B, e, df, fr, d, P, resq, ok, Kg, a, method = self._sdc_fast.decide_fused(
            self.sdc_problem, self._climber_columns(t, N), x, xr, rdot, P0, return_method=True,
            buffers=None if return_info else self._buffers)
        if N == 1:  # one decision: scalar checks, one integer increment
            if not ok[0]:
                return None
            self.fallback_counts[ROUTES[min(int(method[0]), 2)]] += 1
        else:
            if not ok.all():
                return None
            self._count(route_of_method(method, ok))
        self._P_prev, self._K_prev = P, Kg
        if not return_info:
            return a.copy()  # the buffer is reused two calls later
        if return_info:
            fac = Factorization(A=A, B=B, d=d, e=e, df=df)
            return a, DecisionInfo(gains=Kg, P=P, solved=ok, fallback=np.full(N, "", dtype=object),
                                   residual=resq, n_scipy=0, stabilizable=None), fac
        return a

    def decide_one(self, x) -> np.ndarray:
        """The action (n_act,) at one physical state ``x`` (n,) at ``t = 0`` without a target
        (the policy's predict on a time-invariant task): :meth:`decide`'s one-call path without
        its batch plumbing where that path applies (a constant reference, a fixed or free
        climber), the same kernel on the same arguments; else :meth:`decide`."""
        return self.decide_row(x[None]).copy()

    def _one_state(self, n):
        """The one-state path's packed call (``_sdc_fast.OneDecision``), built at the first
        use, or False where the path does not apply; with it the factorization point row
        ``self._xr_one`` (1, n) and ``self._xr_S`` (the reference of the regulated states where
        the point follows the unregulated states of x, else None)."""
        one = self._one
        if one is None:  # built once: whether the path applies, its packed arguments
            one = self._one = (self._fused and self.check == "certificate" and self._static_ref
                               and self.model.climber != "prescribed") and \
                self._sdc_fast.OneDecision(self.sdc_problem, self._climber_columns(None, 1))
            self._P_ref1 = np.ascontiguousarray(self.P_ref[None])
            # every state regulated: the factorization point is the constant reference itself;
            # else a kept row that each call sets from x
            fixed = len(self.O) == 0 and list(self.S) == list(range(n))
            self._xr_one = self._xr0_S[None].copy() if fixed else np.zeros((1, n))
            self._xr_S = (None if fixed
                          else np.ascontiguousarray(self._xr0_S, dtype=float).copy())
        return one

    def _one_state_P0(self, one):
        """The warm start of a one-state call: the previous one-state answer's P, else P_ref."""
        P0 = self._P_prev
        if P0 is not one.P_out[0] and P0 is not one.P_out[1] and (
                P0 is None or P0.shape[0] != 1 or not P0.flags.c_contiguous):
            P0 = self._P_ref1  # the previous answer was no one-state P: start from P_ref
        return P0

    def decide_row(self, X) -> np.ndarray:
        """:meth:`decide_one` for the state given as one row ``X`` (1, n), C-contiguous; the
        action (n_act,) is a view of the kernel's output, rewritten by the next call but one."""
        one = self._one_state(X.shape[1])
        if one:
            XR = self._xr_one
            if self._xr_S is not None:
                XR[0] = X[0]
                XR[0, self.S] = self._xr_S
            out = one(X, XR, self._one_state_P0(one))
            if out[9][0] and out[7][0] < one.tol:  # certified: decide's route, one increment
                method = out[11][0]
                self.fallback_counts[ROUTES[method if method < 2 else 2]] += 1
                self._P_prev, self._K_prev = out[6], out[12]
                return out[13][0]
        return self.decide(np.zeros(1), X)[0]

    def observation_decoding(self, obs_index, obs_scale, obs_offset) -> tuple:
        """The ``decode`` argument of :meth:`decide_observation` for one observation of a
        time-invariant task without a target: ``x[obs_index[j]] = obs[j] * obs_scale[j] +
        obs_offset[j]`` (``TaskSpec.decode``'s arithmetic at t = 0; arrays (k,)), packed with
        the one-state path's constants; None where that path does not apply or its
        factorization point follows the state (unregulated states; :meth:`decide_row` then)."""
        one = self._one_state(self.task.state_dim)
        if not one or self._xr_S is not None:
            return None
        affine = np.ascontiguousarray(np.stack([np.asarray(obs_scale, dtype=float),
                                                np.asarray(obs_offset, dtype=float)]))
        return (np.ascontiguousarray(obs_index, dtype=np.int64), affine, float(one.tol))

    def decide_observation(self, observation, decode, X):
        """The float32 action (n_act,) for one observation, decoded and decided in one compiled
        call: ``observation`` (k,) float32, C-contiguous and writeable; ``decode`` from
        :meth:`observation_decoding`, into the caller's kept row ``X`` (1, n), whose other
        entries stay as they are. The same kernel on the same arguments as :meth:`decide_row`,
        the same counts; an uncertified answer takes :meth:`decide` on the decoded row. None
        where an observation entry is not finite (nothing decided)."""
        one = self._one
        P0 = self._P_prev
        if P0 is not one.P_out[0] and P0 is not one.P_out[1]:
            P0 = self._one_state_P0(one)
        action = np.empty(self.n_act, dtype=np.float32)
        code, out = one.observe(observation, decode, X, self._xr_one, P0, action)
        if code >= 0:  # certified: decide's route, one increment
            self.fallback_counts[ROUTES[code if code < 2 else 2]] += 1
            self._P_prev, self._K_prev = out[6], out[12]
            return action
        if code == -2:
            return None
        return self.decide(np.zeros(1), X)[0].astype(np.float32)

    def _apply_feedforward(self, fac, Kg):
        e = fac.e
        if self.feedforward == "cancel":
            a_ff = -(np.linalg.pinv(fac.B) @ fac.d[:, :, None])[:, :, 0]
        else:
            e_st, a_ff = self._steady_state(fac.A, fac.B, fac.d)
            e = e - e_st
        return np.clip(a_ff - (Kg @ e[:, :, None])[:, :, 0], -1.0, 1.0)

    def decide(self, t, x, target=None, return_info: bool = False):
        """Actions (N, n_act) in [-1, 1] at times ``t`` and physical states ``x`` (N, n)."""
        if self._fused and self.check == "certificate":
            out = self._decide_fused(t, x, target, return_info)
            if out is not None:
                return out
        x = np.atleast_2d(np.asarray(x, dtype=float))
        N = x.shape[0]
        fac = self.factorize(t, x, target)
        Aa = fac.A + self.alpha_s * self._eye
        if self._P_prev is None or self._P_prev.shape[0] != N:
            self._P_prev = np.broadcast_to(self.P_ref, (N, self.m, self.m)).copy()
            self._K_prev = np.broadcast_to(self.K_ref, (N, self.n_act, self.m)).copy()
        P, rinfo = solve_care(Aa, fac.B, self.Q, self.R, self._P_prev, compiled=self.compiled)
        ok = rinfo.ok
        all_ok = bool(ok.all())
        if all_ok:
            Kg = self._Rinv @ (np.swapaxes(fac.B, 1, 2) @ P)
        else:
            Kg = np.zeros((N, self.n_act, self.m))
            if np.any(ok):
                Kg[ok] = self._Rinv @ (np.swapaxes(fac.B[ok], 1, 2) @ P[ok])
        fallback = None
        stab = None
        if self.check == "pbh":
            stab = pbh_stabilizable(Aa, fac.B)
        if not all_ok:
            fallback = np.full(N, "", dtype=object)
            bad = np.nonzero(~ok)[0]
            if stab is None:
                stab = np.ones(N, bool)
                stab[bad] = pbh_stabilizable(Aa[bad], fac.B[bad])
            for i in bad:
                Kp = self._K_prev[i]
                if np.all(np.isfinite(Kp)) and np.all(np.linalg.eigvals(Aa[i] - fac.B[i] @ Kp).real < 0):
                    Kg[i], fallback[i] = Kp, "previous"
                elif np.all(np.linalg.eigvals(Aa[i] - fac.B[i] @ self.K_ref).real < 0):
                    Kg[i], fallback[i] = self.K_ref, "reference"
                else:
                    fallback[i] = "zero"
            P = np.where(ok[:, None, None], P, self._P_prev)
        route = rinfo.route
        if route is None:  # a solver that does not report its route (the compiled one does)
            route = (route_of_method(rinfo.method, ok) if rinfo.method is not None
                     else np.full(N, -1))
        self._count(route, fallback)
        self._P_prev = P
        self._K_prev = Kg
        if self.feedforward != "none" and np.any(fac.d != 0):
            a = self._apply_feedforward(fac, Kg)
        else:
            a = np.clip(-(Kg @ fac.e[:, :, None])[:, :, 0], -1.0, 1.0)
        if return_info:
            if fallback is None:
                fallback = np.full(N, "", dtype=object)
            return a, DecisionInfo(gains=Kg, P=P, solved=ok, fallback=fallback,
                                   residual=rinfo.residual, n_scipy=rinfo.n_scipy,
                                   stabilizable=stab), fac
        return a

    def _steady_state(self, A, B, d):
        """:func:`~.linear.steady_state` with this controller's weights."""
        return steady_state(A, B, d, self.Q, self.R)

    def physical_forces(self, a):
        """Generalized-force vectors (N, force_dim) of actions (N, n_act)."""
        a = np.asarray(a, dtype=float)
        Qf = np.zeros(a.shape[:-1] + (self.model.force_dim,))
        Qf[..., self.force_index] = self.force_limits * a
        return Qf
