"""Integrators: a batched fixed-step RK4 (the environments) and an adaptive DOP853 reference.

``simulate`` runs either on any model with ``derivative(t, x, Q)`` (``FullModel``,
``CircularModel``) and stops at the climber limits ``[l_min, L - l_min]``.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .. import _jit
from .equations import SingularConfigurationError, check_configuration


def rk4_step(model, t, x, Q, dt: float, substeps: int = 1, compiled: bool | None = None,
             on_failure: str = "raise", *, climber_stage_check: bool = False):
    """Advance states ``x`` (..., n) by ``dt`` seconds under forces ``Q`` held constant,
    in ``substeps`` classical Runge-Kutta steps.

    ``t``: the start time, s: a scalar, or one per state (shape ``x.shape[:-1]``, a batch of
    states at different times, e.g. the vector env's copies).
    ``compiled``: use the numba kernel of the same equations (default: when numba is
    available and ``TSS_GYM_NUMBA`` is not ``0``); ``False`` forces the pure-numpy path.
    ``on_failure``: ``'raise'`` (default): a step that leaves the valid configurations raises
    :class:`SingularConfigurationError` (numpy floating-point errors propagate as the caller's
    ``np.errstate`` says); ``'nan'``: the rows of a batch whose step failed so come back all NaN
    and the others are unaffected (the numpy path then retries a failing batch row by row).
    ``climber_stage_check`` (a task's ``EpisodeRules.climber_stage_check``): a climber that is
    a state (the full model, the reduced model's free climber) outside (0, L) at any RK4 stage
    or at the step's end fails the step on both paths. False (default; the behaviour before the
    option, which the earlier env IDs keep): the compiled kernel checks only the step's end and
    integrates through a stage past a tether end, the numpy path only the stages (its derivative
    refuses them) and not the end.
    """
    if on_failure not in ("raise", "nan"):
        raise ValueError(f"on_failure = {on_failure!r} is not one of 'raise', 'nan'")
    if compiled is None:
        compiled = _jit.ENABLED
    if compiled:
        return model.compiled_rk4(t, x, Q, dt, substeps, on_failure, climber_stage_check)
    check_end = climber_stage_check and _climber_is_state(model)
    if on_failure == "nan":
        try:
            return _rk4_numpy(model, t, x, Q, dt, substeps, check=True, check_end=check_end)
        except (SingularConfigurationError, FloatingPointError):
            x = np.asarray(x, dtype=float)
            if x.ndim == 1:
                return np.full_like(x, np.nan)
            shape = x.shape
            X = x.reshape(-1, shape[-1])
            T = np.broadcast_to(np.asarray(t, dtype=float), shape[:-1]).reshape(-1)
            Qb = None if Q is None else np.broadcast_to(
                np.asarray(Q, dtype=float), shape[:-1] + (np.shape(Q)[-1],)).reshape(len(X), -1)
            out = np.empty_like(X)
            for i in range(len(X)):
                out[i] = rk4_step(model, T[i], X[i], None if Qb is None else Qb[i], dt, substeps,
                                  False, "nan", climber_stage_check=climber_stage_check)
            return out.reshape(shape)
    return _rk4_numpy(model, t, x, Q, dt, substeps, check_end=check_end)


def _rk4_numpy(model, t, x, Q, dt, substeps, check=False, check_end=False):
    """The numpy RK4; ``check``: a non-finite result raises; ``check_end``: so does a climber
    (state component 4) outside (0, L) at the step's end, as the compiled glue checks it."""
    h = dt / substeps
    f = model.derivative
    t = np.asarray(t, dtype=float) if np.ndim(t) else t
    for _ in range(substeps):
        k1 = f(t, x, Q)
        k2 = f(t + h / 2, x + h / 2 * k1, Q)
        k3 = f(t + h / 2, x + h / 2 * k2, Q)
        k4 = f(t + h, x + h * k3, Q)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = t + h
    x = model.constrain(t, x)
    if check_end:
        check_configuration(x[..., 4], model.params)
    if check and not np.isfinite(x).all():
        bad = ~np.isfinite(x).all(axis=-1)
        raise SingularConfigurationError("the RK4 step left the valid configurations (non-finite "
                                         f"state in {int(np.sum(bad))} of the batch)")
    return x


def _climber_is_state(model) -> bool:
    """Whether state component 4 is the climber position l1 (the full model, the reduced model
    with a free climber)."""
    return getattr(model, "full_state", False) or model.state_dim == 6


def state_scale(model) -> np.ndarray:
    """Typical magnitude of each state component (for tolerances and scaling)."""
    p = model.params
    w = p.orbit_rate
    if getattr(model, "full_state", False):
        pos = np.array([p.orbit_radius, 1.0, 1.0, 1.0, p.tether_length])
        return np.concatenate([pos, w * pos])
    scale = [1.0, 1.0, w, w]
    if model.state_dim == 6:
        scale += [p.tether_length, w * p.tether_length]
    return np.array(scale)


@dataclasses.dataclass
class SimResult:
    """A simulated trajectory: times (n,), s; states (n, dim); forces applied over each
    interval (n-1, force_dim); ``status`` 'ok', or 'l1_limit' when the climber came within
    ``l_min`` of a tether end (the last sample is then at that event)."""

    t: np.ndarray
    x: np.ndarray
    forces: np.ndarray
    status: str = "ok"


ForceLaw = Callable[[float, np.ndarray], np.ndarray]


def _limit_margin(model, t, x):
    """Distance, m, of the climber inside [l_min, L - l_min] (negative outside)."""
    p = model.params
    l1 = model.l1(t, x)
    return np.minimum(l1 - p.l_min, p.tether_length - p.l_min - l1)


def simulate(model, x0, t_end: float, dt: float, forces: ForceLaw | np.ndarray | None = None,
             method: str = "DOP853", rtol: float = 1e-12, substeps: int = 1,
             stop_at_limit: bool = True) -> SimResult:
    """Simulate from ``x0`` for ``t_end`` seconds, sampling (and updating the forces) every
    ``dt`` seconds.

    Args:
        forces: ``None`` (zero), a constant array (force_dim,), or a law ``Q(t, x)`` evaluated
            at each sample and held until the next (zero-order hold, as a digital controller).
        method: 'DOP853' (adaptive, relative tolerance ``rtol`` on every component's scale)
            or 'rk4' (``substeps`` fixed RK4 steps per sample).
        stop_at_limit: end at the event where the climber reaches ``l_min`` from an end.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r} must be a positive number of seconds")
    if not (np.isfinite(dt) and 0 < dt <= t_end):
        raise ValueError(f"dt = {dt!r} must lie in (0, t_end = {t_end}] seconds")
    if method not in ("DOP853", "rk4"):
        raise ValueError(f"method = {method!r} is not one of 'DOP853', 'rk4'")
    x = np.asarray(x0, dtype=float).copy()
    if x.shape != (model.state_dim,):
        raise ValueError(f"x0 has shape {x.shape}, expected ({model.state_dim},)")
    n = int(round(t_end / dt))
    zero = np.zeros(model.force_dim)

    def law(t, x):
        if forces is None:
            return zero
        if callable(forces):
            return np.asarray(forces(t, x), dtype=float)
        return np.asarray(forces, dtype=float)

    atol = rtol * state_scale(model)
    ts, xs, qs = [0.0], [x], []
    status = "ok"
    check = stop_at_limit and _climber_is_state(model)
    for k in range(n):
        t0 = k * dt
        Q = law(t0, x)
        if method == "rk4":
            try:
                x_new, t_new = rk4_step(model, t0, x, Q, dt, substeps), t0 + dt
            except SingularConfigurationError:  # the step jumped past l_min to a tether end
                status = "l1_limit"
                break
            if check and _limit_margin(model, t_new, x_new) < 0:
                status = "l1_limit"
        else:
            def event(t, y, _Q):
                return _limit_margin(model, t, y)
            event.terminal = True
            try:
                sol = solve_ivp(model.derivative, (t0, t0 + dt), x, method="DOP853", args=(Q,),
                                rtol=rtol, atol=atol, events=event if check else None)
            except SingularConfigurationError:
                status = "l1_limit"
                break
            x_new, t_new = sol.y[:, -1], sol.t[-1]
            if check and sol.status == 1:
                status = "l1_limit"
        if not np.all(np.isfinite(x_new)):
            raise FloatingPointError(f"integration produced a non-finite state at t = {t_new} s")
        ts.append(t_new)
        xs.append(x_new)
        qs.append(Q)
        x = x_new
        if status != "ok":
            break
    return SimResult(np.array(ts), np.array(xs), np.array(qs).reshape(-1, model.force_dim), status)
