"""Libration control with the climber fixed at mid-tether on a circular orbit (paper 5.1, 5.2)."""
from __future__ import annotations

import numpy as np

from ..dynamics import CircularModel
from .base import TSSEnv
from .task import (ANGLE_SCALE, DEFAULT_ANGLE_BOUND, DEFAULT_DT, DEFAULT_INIT_ANGLE,
                   DEFAULT_INIT_RATE, DEFAULT_SUBSTEPS, DEFAULT_TORQUE_LIMIT, OBS_LIMIT, RATE_SCALE,
                   TaskContract, TaskSpec, check_bool, check_stability_alpha, validate_common,
                   weight_matrix)

ANGLE_NAMES = ("theta1/0.1", "theta2/0.1", "theta1_dot/(0.1 omega0)", "theta2_dot/(0.1 omega0)")
CLOCK_NAME = "t/(episode_steps dt)"  #: the episode clock feature (as ClimberTransit's)


def angle_task_parts(params):
    """scale, obs offset/scale, bounds and names of the four libration components."""
    w = params.orbit_rate
    scale = np.array([ANGLE_SCALE, ANGLE_SCALE, RATE_SCALE * w, RATE_SCALE * w])
    return scale, np.zeros(4), scale.copy(), -OBS_LIMIT * np.ones(4), OBS_LIMIT * np.ones(4), ANGLE_NAMES


class LibrationEnv(TSSEnv):
    r"""Suppress the librations of the two tether segments, climber fixed at mid-tether.

    ## Description
    The two-piece dumbbell A-B-D (end satellites A and D, 10,000 kg each; climber B, 100 kg, fixed
    at ``l1 = L/2`` of the 10,000 km tether) whose reference point (A in formulation ``'A'``, the
    mass centre C in ``'C'``) is held on the circle ``r = r0``, ``nu = omega0 t``
    (:class:`~tss_gym.dynamics.CircularModel` ``(climber='fixed')``, paper sections 5.1/5.2).
    Torques ``Q_theta1``, ``Q_theta2`` on the libration angles of segments A-B and B-D bring both
    angles and their rates to zero. Free motion has a fast mode (segments kinking at the climber,
    period ~2,700 s in A, ~3,900 s in C) and a slow in-plane pitch mode (~60,000 s); the orbit takes
    2 pi / omega0 = 86,164 s.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``; values outside are clipped.

    | Num | Action | Physical force |
    |-----|--------|----------------|
    | 0 | a1 | ``Q_theta1 = torque_limit * a1`` N*m |
    | 1 | a2 | ``Q_theta2 = torque_limit * a2`` N*m |

    A zero action is zero torque. Default ``torque_limit`` 1.0e6 N*m (the paper's SDRE peaks:
    0.16-0.35 MN*m).

    ## Observation Space
    ``Box(-1000, 1000, (4,), float32)`` (features clipped to the box):

    | Num | Observation | Scale |
    |-----|-------------|-------|
    | 0 | ``theta1 / 0.1`` | rad |
    | 1 | ``theta2 / 0.1`` | rad |
    | 2 | ``theta1_dot / (0.1 omega0)`` | rad/s |
    | 3 | ``theta2_dot / (0.1 omega0)`` | rad/s |

    The reduced model is time-invariant, so this is Markov; ``task.decode`` returns ``t = 0``.
    ``observe_clock=True`` appends the episode clock ``t / (episode_steps dt)`` (in [0, 1]), and
    ``task.decode`` then returns ``t``: with a cost weight ``exp(2 stability_alpha t)`` the cost
    still to come depends on ``t``, which the four features alone do not give.

    ## Rewards
    ``e = x / scale`` (the observation above, unclipped), ``a`` the clipped action; cost rate per
    unit of ``tau = omega0 t``: ``c = e'Qe + a'Ra`` with ``Q = I4``, ``R = I2`` by default; reward
    ``-(omega0 dt) (c(t0) + c(t1)) / 2`` per step, minus the early-end penalty of
    :class:`~tss_gym.envs.base.TSSEnv` on termination. A 5-degree oscillation of the fast mode has
    scaled rates far above 1, so the rate terms dominate and reward damping that mode. Zero torque
    is clearly worse than a simple PD law on the scaled errors (``agents.baselines.PDPolicy``)
    (measured by ``python -m studies.env_measurements --docs``: ``docs/envs.md``).

    ## Starting State
    ``theta1, theta2`` uniform in ``+-init_angle`` (5 deg), ``theta1_dot, theta2_dot`` uniform in
    ``+-init_rate * omega0`` (0.1 omega0: +-1 in scaled units). ``options={'state': x}`` sets the exact
    reduced state ``(theta1, theta2, theta1_dot, theta2_dot)`` (rad, rad/s).

    ## Episode End
    Terminated when ``|theta1|`` or ``|theta2|`` exceeds ``angle_bound`` (60 deg) or the integration
    fails; truncated after ``episode_steps`` (718 = two orbits at dt = 240 s). ``info['termination']``
    gives the reason.

    ## Arguments
    | kwarg | default | meaning |
    |-------|---------|---------|
    | ``formulation`` | ``'A'`` | ``'A'`` or ``'C'`` (set by the registered ID) |
    | ``params`` | ``TSSParams.for_formulation(formulation)`` | physical parameters |
    | ``torque_limit`` | 1.0e6 | N*m per angle |
    | ``dt`` | 240 | s, control interval |
    | ``substeps`` | 2 | RK4 steps per interval |
    | ``episode_steps`` | two orbits / dt | steps before truncation |
    | ``init_angle``, ``init_rate`` | 5 deg, 0.1 | start ranges (rad; times omega0) |
    | ``angle_bound`` | 60 deg | rad, or None for none |
    | ``Q``, ``R`` | identity | cost weights (scalar, diagonal or matrix) |
    | ``l1_fixed`` | L/2 | m, climber position |
    | ``stability_alpha`` | 0 | 1/s, cost weight ``exp(2 stability_alpha t)`` (``TSSEnv``) |
    | ``slack_terminates`` | False | True: a slack tether segment ends the episode (``'tether_slack'``) |
    | ``observe_clock`` | False | True: the observation ends with the episode clock ``t / (episode_steps dt)`` in [0, 1] |
    | ``obs_noise`` | None | std per observation entry (scaled units; scalar or (obs_dim,)) |
    | ``action_delay`` | 0 | whole steps between a command and its application |
    | ``actuator_lag`` | 0 | s, first-order lag time constant of the actuators (0: none) |
    | ``actuator_noise`` | 0 | std of Gaussian noise on the applied action (action units) |
    | ``disturbance_std``, ``disturbance_tau`` | 0, 0 | N*m and s: Ornstein-Uhlenbeck torque on each angle (``Sensing``) |
    | ``randomize`` | None | the episode's true ``TSSParams`` drawn at each reset: ``{name: relative half-range}`` or ``f(rng)`` (``tss_gym.envs.randomize``) |
    | ``render_mode`` | None | ``'rgb_array'`` or ``'human'`` |

    ``info``: ``state`` (SI), ``time`` (s), ``positions``/``velocities`` (3, 2) of A, B, D (inertial,
    m, m/s), ``forces`` (the model's force vector ``(Q_theta1, Q_theta2)``, N*m), ``cost_state``,
    ``cost_action`` (this step's integrated cost terms), ``penalty``, ``termination``, ``tension``
    (2,) N of the inner (A-B) and outer (B-D) segments, ``slack_steps`` (steps of the episode after
    which a segment was slack).
    """


def libration_contract(formulation: str = "A", params=None,
                       torque_limit: float = DEFAULT_TORQUE_LIMIT, dt: float = DEFAULT_DT,
                       substeps: int = DEFAULT_SUBSTEPS, episode_steps: int | None = None,
                       init_angle: float = DEFAULT_INIT_ANGLE, init_rate: float = DEFAULT_INIT_RATE,
                       angle_bound: float | None = DEFAULT_ANGLE_BOUND, Q=None, R=None,
                       l1_fixed: float | None = None,
                       stability_alpha: float = 0.0,
                       slack_terminates: bool = False, observe_clock: bool = False,
                       **sensing) -> TaskContract:
    """The contract of :class:`LibrationEnv` (its kwargs, validated). ``observe_clock``: the
    observation ends with the episode clock ``t / (episode_steps dt)``."""
    (formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle,
     init_rate) = validate_common(dt=dt, substeps=substeps, torque_limit=torque_limit,
                                  episode_steps=episode_steps, angle_bound=angle_bound,
                                  init_angle=init_angle, init_rate=init_rate, params=params,
                                  formulation=formulation)
    if l1_fixed is not None:
        l1_fixed = params.check_l1(l1_fixed, "l1_fixed")
    model = CircularModel(params, formulation, climber="fixed", l1_fixed=l1_fixed)
    scale, off, osc, lo, hi, names = angle_task_parts(params)
    clock = None
    if check_bool("observe_clock", observe_clock):
        clock = episode_steps * dt
        names, lo, hi = names + (CLOCK_NAME,), np.append(lo, 0.0), np.append(hi, 1.0)
    task = TaskSpec(model, dt, substeps, [0, 1], [torque_limit] * 2, scale,
                    weight_matrix("Q", Q, 4, 1.0, positive=False),
                    weight_matrix("R", R, 2, 1.0, positive=True), np.zeros(4),
                    obs_index=[0, 1, 2, 3], obs_offset=off, obs_scale=osc, obs_low=lo,
                    obs_high=hi, obs_names=names, clock=clock,
                    stability_alpha=check_stability_alpha(stability_alpha, episode_steps, dt))
    return TaskContract.build(task, episode_steps=episode_steps, angle_bound=angle_bound,
                              base_state=np.zeros(4), init_angle=init_angle, init_rate=init_rate,
                              slack_terminates=slack_terminates,
                              sensing=sensing)


LibrationEnv.contract_function = staticmethod(libration_contract)
