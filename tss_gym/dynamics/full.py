"""The full 5-DOF model (free orbit) of either formulation.

State ``x = (r, nu, theta1, theta2, l1, r_dot, nu_dot, theta1_dot, theta2_dot, l1_dot)``
(``rc, nuc`` for formulation C), SI units. Generalized forces
``Q = (Q_r, Q_nu, Q_theta1, Q_theta2, Q_l1)`` in N, N*m, N*m, N*m, N.
"""
from __future__ import annotations

import numpy as np

from .. import _jit
from ..params import TSSParams, check_formulation
from . import _fast
from ._kernel_glue import climber_samples, run_kernel
from .climber import ClimberProfile
from .equations import check_configuration, full_terms, parameter_args, solve_accelerations

STATE_NAMES = ("r", "nu", "theta1", "theta2", "l1",
               "r_dot", "nu_dot", "theta1_dot", "theta2_dot", "l1_dot")


class FullModel:
    """Free-orbit dynamics; the climber is free (driven by ``Q_l1``) or prescribed.

    Args:
        params: physical parameters.
        formulation: 'A' (based on satellite A) or 'C' (based on the mass centre).
        climber: ``None`` for a free/actuated climber, or a :class:`ClimberProfile` that
            prescribes ``l1(t)`` (then ``Q_l1`` is ignored: the drive supplies whatever
            force the profile needs, see :meth:`climber_drive_force`).
    """

    state_dim = 10
    force_dim = 5
    full_state = True

    def __init__(self, params: TSSParams | None = None, formulation: str = "A",
                 climber: ClimberProfile | None = None):
        self.formulation = check_formulation(formulation)
        self.params = params if params is not None else TSSParams.for_formulation(self.formulation)
        self.climber = climber
        self._free = [0, 1, 2, 3] if climber is not None else [0, 1, 2, 3, 4]
        #: The parameter tuple of the compiled kernels (``_fast``): ``equations.parameter_args(params)``.
        self.kernel_pars = parameter_args(self.params)
        self._zero_prof = {}

    def l1(self, t, x):
        """Climber position(s), m."""
        return np.asarray(x)[..., 4]

    def constrain(self, t, x):
        """The state with the prescribed climber coordinates set from the profile at ``t``."""
        if self.climber is None:
            return np.asarray(x, dtype=float)
        x = np.array(x, dtype=float)
        pos, vel, _ = self.climber(t)
        x[..., 4], x[..., 9] = pos, vel
        return x

    def derivative(self, t, x, Q=None):
        """State derivative (..., 10) at time ``t``, s, under generalized forces ``Q`` (..., 5)."""
        x = self.constrain(t, x)
        check_configuration(x[..., 4], self.params)
        M, h = full_terms(self.formulation, x, self.params)
        rhs = -h if Q is None else np.asarray(Q, dtype=float) - h
        xdot = np.empty(np.broadcast_shapes(x.shape, rhs.shape[:-1] + (10,)))
        xdot[..., :5] = x[..., 5:]
        if self.climber is None:
            xdot[..., 5:] = solve_accelerations(M, rhs, self._free)
        else:
            acc = np.broadcast_to(self.climber(t)[2], x.shape[:-1])[..., None]
            xdot[..., 5:9] = solve_accelerations(M, rhs, self._free, [4], acc)
            xdot[..., 9] = acc[..., 0]
        return xdot

    def compiled_rk4(self, t, x, Q, dt, substeps=1, on_failure="raise",
                     climber_stage_check=False):
        """RK4 step by the numba kernel of the same equations (see ``_fast``); ``t`` a scalar or
        one start time per state; ``climber_stage_check`` as in ``rk4_step``."""
        if self.climber is not None:
            prof = climber_samples(self.climber, t, dt, substeps)
        else:
            prof = self._zero_prof.get(substeps)
            if prof is None:
                prof = self._zero_prof[substeps] = np.zeros((1, substeps, 3, 3))
        check_configuration(np.asarray(x)[..., 4], self.params)
        out = run_kernel(_fast.full_rk4, _fast.FULL_TERMS[self.formulation] if _jit.ENABLED else None,
                         x, Q, 5, prof, dt, substeps, self.climber is not None,
                         self.kernel_pars, 4, self.params, on_failure, climber_stage_check)
        if self.climber is not None:
            t1 = np.asarray(t, dtype=float) + dt
            return self.constrain(t1 if t1.ndim == 0 else t1.reshape(np.shape(out)[:-1]), out)
        return out

    def climber_drive_force(self, t, x, Q=None):
        """Q_l1, N, that the prescribed profile takes (the l1 row of Lagrange's equations)."""
        x = self.constrain(t, x)
        xdot = self.derivative(t, x, Q)
        M, h = full_terms(self.formulation, x, self.params)
        Q_other = 0.0 if Q is None else np.asarray(Q, dtype=float)[..., 4]
        return np.einsum("...j,...j->...", M[..., 4, :], xdot[..., 5:]) + h[..., 4] - Q_other

    def to_full_state(self, t, x):
        """The physical state in this formulation's full coordinates (identity here)."""
        return self.constrain(t, x)

    def initial_state(self, l1: float | None = None) -> np.ndarray:
        """The paper's section 4.1 state: masses on the radial line, rigid rotation at omega0."""
        p = self.params
        l1 = p.tether_length / 2 if l1 is None else p.check_l1(l1)
        x = np.zeros(10)
        x[0], x[4], x[6] = p.orbit_radius, l1, p.orbit_rate
        return self.constrain(0.0, x)
