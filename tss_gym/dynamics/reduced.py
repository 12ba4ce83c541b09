"""Circular-orbit reduced models (paper sections 4.3 and 5).

The reference point (A or C) is held on the circle ``r = r0``, ``nu = omega0 t``
(``params.orbit_radius``, ``params.orbit_rate``); the remaining coordinates obey the full
model's Lagrange equations with ``r, nu`` and their rates substituted (generated from the
same Lagrangian). The climber is

- ``"fixed"``: at ``l1_fixed`` (default mid-tether); state ``(theta1, theta2, theta1_dot,
  theta2_dot)``, forces ``(Q_theta1, Q_theta2)``;
- ``"prescribed"``: moved by a :class:`ClimberProfile`; same state and forces;
- ``"free"``: a state, driven by ``Q_l1``; state ``(theta1, theta2, theta1_dot, theta2_dot,
  l1, l1_dot)``, forces ``(Q_theta1, Q_theta2, Q_l1)``.
"""
from __future__ import annotations

import numpy as np

from .. import _jit
from ..params import TSSParams, check_formulation
from . import _fast
from ._kernel_glue import climber_samples, run_kernel
from .climber import ClimberProfile
from .equations import check_configuration, parameter_args, reduced_terms, solve_accelerations

CLIMBER_MODES = ("fixed", "prescribed", "free")


class CircularModel:
    """Reduced model on a prescribed circular reference orbit."""

    full_state = False

    def __init__(self, params: TSSParams | None = None, formulation: str = "A",
                 climber: str = "fixed", l1_fixed: float | None = None,
                 profile: ClimberProfile | None = None):
        self.formulation = check_formulation(formulation)
        self.params = params if params is not None else TSSParams.for_formulation(self.formulation)
        if climber not in CLIMBER_MODES:
            raise ValueError(f"climber = {climber!r} is not one of {CLIMBER_MODES}")
        self.climber = climber
        p = self.params
        self.l1_fixed = p.tether_length / 2 if l1_fixed is None else p.check_l1(l1_fixed, "l1_fixed")
        if climber == "prescribed":
            self.profile = profile if profile is not None else ClimberProfile()
            p.check_l1(self.profile.l_start, "profile.l_start")
            p.check_l1(self.profile.l_end, "profile.l_end")
        else:
            self.profile = None
        self._constant_prof = {}
        self._prof_cache = {}
        #: The parameter tuple of the compiled kernels (``_fast``): r0, omega0, then
        #: ``equations.parameter_args(params)``.
        self.kernel_pars = (p.orbit_radius, p.orbit_rate) + parameter_args(p)
        self.state_dim = 6 if climber == "free" else 4
        self.force_dim = 3 if climber == "free" else 2

    def climber_state(self, t, x):
        """(l1 m, l1_dot m/s, l1_ddot m/s^2 or None if free) at time ``t`` and states ``x``."""
        x = np.asarray(x)
        if self.climber == "free":
            return x[..., 4], x[..., 5], None
        if self.climber == "prescribed":
            return self.profile(t)
        return self.l1_fixed, 0.0, 0.0

    def constrain(self, t, x):
        """Identity: the reduced state holds no prescribed coordinate."""
        return x

    def l1(self, t, x):
        l1 = self.climber_state(t, x)[0]
        return np.broadcast_to(l1, np.shape(x)[:-1])

    def derivative(self, t, x, Q=None):
        """State derivative at time ``t``, s, under forces ``Q`` (..., force_dim)."""
        x = np.asarray(x, dtype=float)
        l1, l1_dot, l1_ddot = self.climber_state(t, x)
        if self.climber == "free":
            check_configuration(l1, self.params)
        theta, theta_dot = x[..., 0:2], x[..., 2:4]
        M, h = reduced_terms(self.formulation, theta, theta_dot, l1, l1_dot, self.params)
        rhs = -h
        if Q is not None:
            Q = np.asarray(Q, dtype=float)
            rhs = rhs.copy()
            rhs[..., :Q.shape[-1]] += Q
        xdot = np.empty(np.broadcast_shapes(x.shape, rhs.shape[:-1] + (self.state_dim,)))
        if self.climber == "free":
            acc = solve_accelerations(M, rhs, [0, 1, 2])
            xdot[..., 0:2] = theta_dot
            xdot[..., 2:4] = acc[..., 0:2]
            xdot[..., 4] = l1_dot
            xdot[..., 5] = acc[..., 2]
        else:
            pa = np.broadcast_to(np.asarray(l1_ddot, dtype=float), M.shape[:-2])[..., None]
            xdot[..., 0:2] = theta_dot
            xdot[..., 2:4] = solve_accelerations(M, rhs, [0, 1], [2], pa)
        return xdot

    def compiled_rk4(self, t, x, Q, dt, substeps=1, on_failure="raise",
                     climber_stage_check=False):
        """RK4 step by the numba kernel of the same equations (see ``_fast``); ``t`` a scalar or
        one start time per state; ``climber_stage_check`` as in ``rk4_step``."""
        p = self.params
        if self.climber == "prescribed":
            if isinstance(t, (float, int, np.generic)) or np.ndim(t) == 0:  # one start time: cached
                prof = self.climber_samples(float(t), dt, substeps)
            else:  # per-row times: the cached samples of each distinct time
                tt = np.asarray(t, dtype=float).reshape(-1)
                if tt.size and (tt == tt[0]).all():
                    prof = self.climber_samples(float(tt[0]), dt, substeps)
                else:
                    u, inv = np.unique(tt, return_inverse=True)
                    prof = np.concatenate([self.climber_samples(float(v), dt, substeps) for v in u])[inv]
        else:  # constant: cached per number of substeps
            prof = self._constant_prof.get(substeps)
            if prof is None:
                prof = np.zeros((1, substeps, 3, 3))
                prof[..., 0] = self.l1_fixed
                self._constant_prof[substeps] = prof
        return run_kernel(_fast.reduced_rk4, _fast.REDUCED_TERMS[self.formulation] if _jit.ENABLED
                          else None, x, Q, self.force_dim, prof, dt, substeps,
                          self.climber == "free", self.kernel_pars,
                          4 if self.climber == "free" else None, p, on_failure,
                          climber_stage_check)

    def climber_samples(self, t: float, dt: float, substeps: int) -> np.ndarray:
        """Climber samples (1, substeps, 3, 3) of one start time (cached, read-only)."""
        key = (t, float(dt), substeps)
        prof = self._prof_cache.get(key)
        if prof is None:
            if len(self._prof_cache) > 8192:
                self._prof_cache.clear()
            prof = self._prof_cache[key] = climber_samples(self.profile, t, dt, substeps)
            prof.flags.writeable = False
        return prof

    def to_full_state(self, t, x):
        """The physical state in the full 10-coordinate form of the same formulation."""
        x = np.asarray(x, dtype=float)
        l1, l1_dot, _ = self.climber_state(t, x)
        p = self.params
        if x.ndim == 1 and isinstance(t, (float, int, np.generic)):  # one state: one array call
            w = p.orbit_rate
            return np.array([p.orbit_radius, w * t, x[0], x[1], l1, 0.0, w, x[2], x[3], l1_dot],
                            dtype=float)
        out = np.zeros(x.shape[:-1] + (10,))
        out[..., 0] = p.orbit_radius
        out[..., 1] = p.orbit_rate * np.asarray(t, dtype=float)
        out[..., 2:4] = x[..., 0:2]
        out[..., 4] = l1
        out[..., 6] = p.orbit_rate
        out[..., 7:9] = x[..., 2:4]
        out[..., 9] = l1_dot
        return out

    def initial_state(self, theta1: float = 0.0, theta2: float = 0.0,
                      theta1_dot: float = 0.0, theta2_dot: float = 0.0) -> np.ndarray:
        """A state with the given angles (rad) and rates (rad/s); a free climber at l1_fixed, at rest."""
        x = np.zeros(self.state_dim)
        x[:4] = theta1, theta2, theta1_dot, theta2_dot
        if self.climber == "free":
            x[4] = self.l1_fixed
        return x
