"""Libration suppression (paper section 5): the libration task with a torque limit and a horizon in
which suppression is possible, a success criterion, and a cost weighted by ``exp(2 alpha t)``.

``python -m studies.suppression_cases --docs`` measures SDRE with a prescribed degree of stability
on it; ``python docs/_scripts/envs.py`` writes the block ``suppression`` of ``docs/envs.md``.
"""
from __future__ import annotations

import math

from .base import TSSEnv
from .libration import libration_contract
from .task import (DEFAULT_ANGLE_BOUND, DEFAULT_DT, DEFAULT_INIT_ANGLE, DEFAULT_INIT_RATE,
                   DEFAULT_SUBSTEPS, TaskContract, default_episode_steps)
from ..params import TSSParams, check_formulation, check_range

SUPPRESSION_TORQUE_LIMIT = 1.0e7  #: N*m per angle
SUPPRESSION_ORBITS = 10.0  #: episode length in orbits 2 pi / omega0
#: default ``stability_alpha`` in units of omega0 (see :class:`SuppressionEnv`, "Rewards")
SUPPRESSION_ALPHA = 0.05
SUCCESS_ANGLE = math.radians(0.1)  #: rad, largest angle over the last orbit of a success


class SuppressionEnv(TSSEnv):
    r"""Suppress the librations within ten orbits, climber fixed at mid-tether (paper section 5).

    ## Description
    The setting of :class:`~tss_gym.envs.libration.LibrationEnv` (the dumbbell A-B-D, climber B
    fixed at ``l1 = L/2``, the reference point held on the circle ``r = r0``, ``nu = omega0 t``;
    :class:`~tss_gym.dynamics.CircularModel` ``(climber='fixed')``) with the paper's goal: bring
    both libration angles to rest. Libration's default 1 MN*m and two orbits do not allow it (no
    controller settles there: damping 1 deg of the slow pitch mode takes ~2e12 N*m*s, ~20 orbits
    at 1 MN*m); here the torque limit is 10 MN*m and an episode lasts ten orbits. The control
    interval stays 240 s: ~11 steps per period of the fast mode (~2,700 s in A, ~3,900 s in C).

    ## Action Space
    ``Box(-1, 1, (2,), float32)``: ``Q_theta_k = torque_limit * a_k`` N*m (default 1.0e7).

    ## Observation Space
    As LibrationEnv: ``Box(-1000, 1000, (4,), float32)``, ``(theta1/0.1, theta2/0.1,
    theta1_dot/(0.1 omega0), theta2_dot/(0.1 omega0))`` (rad, rad/s). ``Suppression-<F>-v1``
    (``observe_clock=True``) appends the episode clock ``t / (episode_steps dt)`` in [0, 1]
    (``(5,)``; ``task.decode`` returns ``t``): the cost weight grows ~535x over the episode, so
    the cost still to come depends on the time, which the four state features do not give.

    ## Rewards
    As LibrationEnv, with each step's cost terms weighted by ``w(t) = exp(2 stability_alpha t)``
    (trapezoid: ``-(omega0 dt) (w(t0) c(t0) + w(t1) c(t1)) / 2``; the early-end penalty is the same
    trapezoid of ``c_bound`` over the steps left): the episode's cost is the discretized
    ``int e^{2 alpha t} (e'Qe + a'Ra) d tau``, whose frozen state-dependent linear-quadratic
    problem SDRE with a prescribed degree of stability ``alpha`` solves at each state (optimal for
    the linearisation at the target only). Default ``stability_alpha = 0.05 omega0``
    (3.6e-6 1/s): the smallest of the paper's alphas, at which SDRE settles within the ten
    orbits; the weight grows by ``e^(2 pi) ~ 535`` over the episode, so libration left at the end
    costs far more than at the start, while the first orbits still count (at 0.2 omega0 the weight
    would grow by ``e^25``, and the score would measure only the last orbit). ``stability_alpha=0``
    gives the unweighted cost.

    ## Starting State
    As LibrationEnv: angles uniform in ``+-init_angle`` (5 deg), rates in ``+-init_rate * omega0``
    (0.1 omega0); ``options={'state': x}`` sets the exact reduced state.

    ## Episode End
    Terminated when an angle leaves ``+-angle_bound`` (60 deg) or the integration fails;
    truncated after ``episode_steps`` (3,590 = ten orbits at 240 s). **Success**: the episode runs
    to its end and the largest ``|theta1|``, ``|theta2|`` over the states of its last orbit (the
    last ``round(2 pi / (omega0 dt))`` = 359 steps) stays below ``success_angle`` (0.1 deg).
    ``info['success']`` (bool, set on the episode's last step, False before) and
    ``info['last_orbit_max_angle']`` (rad, the largest angle over the states after the last 359
    steps; earlier in the episode over the steps so far and the start state).

    ## Arguments
    | kwarg | default | meaning |
    |-------|---------|---------|
    | ``formulation`` | ``'A'`` | ``'A'`` or ``'C'`` (set by the registered ID) |
    | ``params`` | ``TSSParams.for_formulation(formulation)`` | physical parameters |
    | ``torque_limit`` | 1.0e7 | N*m per angle |
    | ``dt`` | 240 | s, control interval |
    | ``substeps`` | 2 | RK4 steps per interval |
    | ``episode_steps`` | ten orbits / dt | steps before truncation |
    | ``init_angle``, ``init_rate`` | 5 deg, 0.1 | start ranges (rad; times omega0) |
    | ``angle_bound`` | 60 deg | rad, or None for none |
    | ``Q``, ``R`` | identity | cost weights (scalar, diagonal or matrix) |
    | ``stability_alpha`` | 0.05 omega0 | 1/s, cost weight ``exp(2 stability_alpha t)``; in ``[0, 25 / (episode_steps dt)]`` |
    | ``success_angle`` | 0.1 deg | rad, success threshold of the last orbit's largest angle |
    | ``slack_terminates`` | False | True: a slack tether segment ends the episode (``'tether_slack'``) |
    | ``observe_clock`` | False | True (the ``-v1`` IDs): the observation ends with the episode clock ``t / (episode_steps dt)`` |
    | ``obs_noise`` | None | std per observation entry (scaled units; scalar or (obs_dim,)) |
    | ``action_delay`` | 0 | whole steps between a command and its application |
    | ``actuator_lag`` | 0 | s, first-order lag time constant of the actuators (0: none) |
    | ``actuator_noise`` | 0 | std of Gaussian noise on the applied action (action units) |
    | ``disturbance_std``, ``disturbance_tau`` | 0, 0 | N*m and s: Ornstein-Uhlenbeck torque on each angle (``Sensing``) |
    | ``randomize`` | None | the episode's true ``TSSParams`` drawn at each reset: ``{name: relative half-range}`` or ``f(rng)`` (``tss_gym.envs.randomize``) |
    | ``render_mode`` | None | ``'rgb_array'`` or ``'human'`` |

    ``info``: as LibrationEnv (``tension``, ``slack_steps`` included) plus ``success`` and
    ``last_orbit_max_angle``.
    """


def suppression_contract(formulation: str = "A", params=None,
                         torque_limit: float = SUPPRESSION_TORQUE_LIMIT, dt: float = DEFAULT_DT,
                         substeps: int = DEFAULT_SUBSTEPS, episode_steps: int | None = None,
                         init_angle: float = DEFAULT_INIT_ANGLE,
                         init_rate: float = DEFAULT_INIT_RATE,
                         angle_bound: float | None = DEFAULT_ANGLE_BOUND, Q=None, R=None,
                         stability_alpha: float | None = None,
                         success_angle: float = SUCCESS_ANGLE,
                         slack_terminates: bool = False, observe_clock: bool = False,
                         **sensing) -> TaskContract:
    """The contract of :class:`SuppressionEnv` (its kwargs, validated): the libration contract
    with this task's defaults and its success criterion. ``stability_alpha`` None: 0.05 omega0;
    ``observe_clock``: the observation ends with the episode clock (the ``-v1`` IDs)."""
    formulation = check_formulation(formulation)
    p = TSSParams.for_formulation(formulation) if params is None else params
    if not isinstance(p, TSSParams):
        raise ValueError(f"params = {params!r} must be a TSSParams instance")
    dt = check_range("dt", dt, 0.0)
    if episode_steps is None:
        episode_steps = default_episode_steps(p.orbit_rate, dt, SUPPRESSION_ORBITS)
    if stability_alpha is None:
        stability_alpha = SUPPRESSION_ALPHA * p.orbit_rate
    success_angle = check_range("success_angle", success_angle, 0.0, math.pi)
    base = libration_contract(formulation, p, torque_limit, dt, substeps, episode_steps,
                              init_angle, init_rate, angle_bound, Q, R, None, stability_alpha,
                              observe_clock=observe_clock)
    orbit_steps = default_episode_steps(p.orbit_rate, dt, 1.0)
    return TaskContract.build(base.task, episode_steps=base.rules.episode_steps,
                              angle_bound=base.rules.angle_bound,
                              base_state=base.starts.base_state, init_angle=base.starts.init_angle,
                              init_rate=base.starts.init_rate / p.orbit_rate,
                              success_angle=success_angle, success_steps=orbit_steps,
                              slack_terminates=slack_terminates,
                              sensing=sensing)


SuppressionEnv.contract_function = staticmethod(suppression_contract)
