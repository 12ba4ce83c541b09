"""Libration control while the climber moves by the paper's profile (paper section 4.3)."""
from __future__ import annotations

import numpy as np

from ..dynamics import CircularModel, ClimberProfile
from .base import TSSEnv
from .task import (DEFAULT_ANGLE_BOUND, DEFAULT_DT, DEFAULT_INIT_ANGLE, DEFAULT_INIT_RATE,
                   DEFAULT_SUBSTEPS, DEFAULT_TORQUE_LIMIT, OBS_LIMIT, TaskContract, TaskSpec,
                   check_stability_alpha, validate_common, weight_matrix)
from .libration import angle_task_parts


class ClimberTransitEnv(TSSEnv):
    r"""Suppress the librations excited by a climber that moves along the tether by a fixed profile.

    ## Description
    The reduced circular-orbit model (:class:`~tss_gym.dynamics.CircularModel`
    ``(climber='prescribed')``, paper section 4.3): the reference point (A or C) is held on
    ``r = r0``, ``nu = omega0 t``; the climber follows the :class:`~tss_gym.dynamics.ClimberProfile`
    (paper eqs. 47-48; defaults ``l_start`` 1,000 km -> ``l_end`` 4,628 km, cruise 0.5 km/s, half-cosine
    ramps of 1,000 s; arrival after 8,256 s, then at rest at ``l_end``). The drive supplies whatever
    force the profile takes (not an action). The moving climber's Coriolis force excites the
    librations; torques ``Q_theta1``, ``Q_theta2`` suppress them.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``, clipped: ``Q_theta1 = torque_limit * a1``,
    ``Q_theta2 = torque_limit * a2`` (N*m, default limit 1.0e6 N*m).

    ## Observation Space
    ``Box(low, high, (8,), float32)`` (features clipped to the box):

    | Num | Observation | Bounds |
    |-----|-------------|--------|
    | 0-1 | ``theta1 / 0.1``, ``theta2 / 0.1`` (rad) | +-1000 |
    | 2-3 | ``theta_k_dot / (0.1 omega0)`` (rad/s) | +-1000 |
    | 4 | climber position ``2 l1(t) / L - 1`` (from the profile) | [-1, 1] |
    | 5 | climber speed ``l1_dot(t) / (omega0 * 1,000 km)`` (0.5 km/s -> 6.86) | +-1000 |
    | 6 | profile phase ``min(t / duration, 1)`` | [0, 1] |
    | 7 | episode clock ``t / (episode_steps * dt)`` (so ``task.decode`` recovers t) | [0, 1] |

    Markov: the dynamics depend on t only through the profile (features 4-6).

    ## Rewards
    As :class:`~tss_gym.envs.libration.LibrationEnv`: ``e = (theta/0.1, theta_dot/(0.1 omega0))``,
    cost rate ``e'Qe + a'Ra`` (``Q = I4``, ``R = I2``), reward ``-(omega0 dt)`` times its trapezoid
    over the step, minus the early-end penalty. The climber is prescribed, so it has no cost term.
    Zero torque costs clearly more than the PD law of ``agents.baselines.PDPolicy``
    (measured by ``python -m studies.env_measurements --docs``: ``docs/envs.md``).

    ## Starting State
    ``t = 0``, climber at ``l_start`` at rest (it starts moving at once); angles uniform in
    ``+-init_angle`` (5 deg), rates uniform in ``+-init_rate * omega0`` (0.1 omega0).
    ``options={'state': (theta1, theta2, theta1_dot, theta2_dot)}`` sets them exactly.

    ## Episode End
    Terminated when an angle leaves ``+-angle_bound`` (60 deg) or the integration fails; truncated
    after ``episode_steps`` (718: two orbits at 240 s).

    ## Arguments
    As :class:`~tss_gym.envs.libration.LibrationEnv` (``formulation``, ``params``, ``torque_limit``,
    ``dt``, ``substeps``, ``episode_steps``, ``init_angle``, ``init_rate``, ``angle_bound``, ``Q``,
    ``R``, ``stability_alpha``, ``slack_terminates``, the sensing options, ``randomize``,
    ``render_mode``) plus ``profile`` (a ``ClimberProfile``, default ``ClimberProfile()``; its
    ``l_start`` and ``l_end`` must lie in ``[l_min, L - l_min]``).

    ``info``: as LibrationEnv; ``state`` is the reduced state, ``positions`` include the climber at
    its profile position, ``forces`` is ``(Q_theta1, Q_theta2)`` N*m (the profile's drive force is
    not included).
    """

    @property
    def profile(self) -> ClimberProfile:
        return self.model.profile


def climber_transit_contract(formulation: str = "A", params=None,
                             torque_limit: float = DEFAULT_TORQUE_LIMIT, dt: float = DEFAULT_DT,
                             substeps: int = DEFAULT_SUBSTEPS, episode_steps: int | None = None,
                             init_angle: float = DEFAULT_INIT_ANGLE,
                             init_rate: float = DEFAULT_INIT_RATE,
                             angle_bound: float | None = DEFAULT_ANGLE_BOUND, Q=None, R=None,
                             profile: ClimberProfile | None = None,
                             stability_alpha: float = 0.0,
                             slack_terminates: bool = False, **sensing) -> TaskContract:
    """The contract of :class:`ClimberTransitEnv` (its kwargs, validated)."""
    (formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle,
     init_rate) = validate_common(dt=dt, substeps=substeps, torque_limit=torque_limit,
                                  episode_steps=episode_steps, angle_bound=angle_bound,
                                  init_angle=init_angle, init_rate=init_rate, params=params,
                                  formulation=formulation)
    if profile is None:
        profile = ClimberProfile()
    elif not isinstance(profile, ClimberProfile):
        raise ValueError(f"profile = {profile!r} must be a ClimberProfile")
    lo, hi = params.l_min, params.tether_length - params.l_min
    for name in ("l_start", "l_end"):
        v = getattr(profile, name)
        if not lo <= v <= hi:
            raise ValueError(f"profile.{name} = {v:g} m is outside [l_min, L - l_min] = "
                             f"[{lo:g}, {hi:g}] m")
    model = CircularModel(params, formulation, climber="prescribed", profile=profile)
    scale, off, osc, olo, ohi, names = angle_task_parts(params)
    names = names + ("2 l1/L - 1", "l1_dot/(omega0 1000 km)", "min(t/duration, 1)",
                     "t/(episode_steps dt)")
    olo = np.concatenate([olo, [-1.0, -OBS_LIMIT, 0.0, 0.0]])
    ohi = np.concatenate([ohi, [1.0, OBS_LIMIT, 1.0, 1.0]])
    task = TaskSpec(model, dt, substeps, [0, 1], [torque_limit] * 2, scale,
                    weight_matrix("Q", Q, 4, 1.0, positive=False),
                    weight_matrix("R", R, 2, 1.0, positive=True), np.zeros(4),
                    obs_index=[0, 1, 2, 3], obs_offset=off, obs_scale=osc, obs_low=olo,
                    obs_high=ohi, obs_names=names, time_horizon=episode_steps * dt,
                    stability_alpha=check_stability_alpha(stability_alpha, episode_steps, dt))
    return TaskContract.build(task, episode_steps=episode_steps, angle_bound=angle_bound,
                              base_state=np.zeros(4), init_angle=init_angle, init_rate=init_rate,
                              slack_terminates=slack_terminates,
                              sensing=sensing)


ClimberTransitEnv.contract_function = staticmethod(climber_transit_contract)
