"""Move an actuated climber to a target position while suppressing librations (beyond the paper)."""
from __future__ import annotations

import numpy as np

from ..dynamics import CircularModel
from ..params import check_range
from .base import TSSEnv
from .task import (CLIMBER_SCALE, DEFAULT_ANGLE_BOUND, DEFAULT_CLIMBER_FORCE_LIMIT, DEFAULT_DT,
                   DEFAULT_INIT_ANGLE, DEFAULT_INIT_RATE, DEFAULT_SUBSTEPS, DEFAULT_TORQUE_LIMIT,
                   OBS_LIMIT, TaskContract, TaskSpec,
                   check_stability_alpha, validate_common, weight_matrix)
from .libration import angle_task_parts

CLIMBER_OBS_NAMES = ("2 l1/L - 1", "l1_dot/(omega0 1000 km)")


def check_target_range(target_range, params):
    """(low, high) fractions of L, validated against [l_min/L, 1 - l_min/L]."""
    try:
        lo, hi = (float(v) for v in target_range)
    except (TypeError, ValueError):
        raise ValueError(f"target_range = {target_range!r} must be a pair (low, high) of fractions of L")
    f = params.l_min / params.tether_length
    check_range("target_range[0]", lo, f, 1 - f, low_open=False, high_open=False)
    check_range("target_range[1]", hi, lo, 1 - f, low_open=False, high_open=False)
    return lo, hi


def climber_parts(params):
    """scale, obs offset/scale and bounds of (l1, l1_dot)."""
    w, L = params.orbit_rate, params.tether_length
    return (np.array([CLIMBER_SCALE, w * CLIMBER_SCALE]), np.array([L / 2, 0.0]),
            np.array([L / 2, w * CLIMBER_SCALE]), np.array([-1.0, -OBS_LIMIT]),
            np.array([1.0, OBS_LIMIT]))


class ClimberTransferEnv(TSSEnv):
    r"""Drive the climber to a target position on the tether and keep the librations small.

    ## Description
    The reduced circular-orbit model with a free climber (:class:`~tss_gym.dynamics.CircularModel`
    ``(climber='free')``): reference point (A or C) on ``r = r0``, ``nu = omega0 t``; state
    ``(theta1, theta2, theta1_dot, theta2_dot, l1, l1_dot)``. A drive force ``Q_l1`` along the tether
    moves the climber (the tidal force on it is ~8 N at 5,000 km from C and pushes it away from the
    mass centre); torques ``Q_theta1``, ``Q_theta2`` act on the segments. The task: reach the target
    ``l1*`` (drawn at reset) and stop there, with small librations. Beyond the paper.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, clipped:

    | Num | Physical force |
    |-----|----------------|
    | 0 | ``Q_theta1 = torque_limit * a0`` N*m (default 1.0e6) |
    | 1 | ``Q_theta2 = torque_limit * a1`` N*m |
    | 2 | ``Q_l1 = climber_force_limit * a2`` N (default 50 N) |

    ## Observation Space
    ``Box(low, high, (7,), float32)`` (features clipped to the box):

    | Num | Observation | Bounds |
    |-----|-------------|--------|
    | 0-1 | ``theta_k / 0.1`` (rad) | +-1000 |
    | 2-3 | ``theta_k_dot / (0.1 omega0)`` (rad/s) | +-1000 |
    | 4 | ``2 l1 / L - 1`` | [-1, 1] |
    | 5 | ``l1_dot / (omega0 * 1,000 km)`` (72.9 m/s) | +-1000 |
    | 6 | target ``2 l1* / L - 1`` | [-1, 1] |

    Time-invariant (``task.decode`` returns ``t = 0``); ``task.decode_target`` returns ``l1*``.

    ## Rewards
    ``e = (theta/0.1, theta_dot/(0.1 omega0), (l1 - l1*)/1,000 km, l1_dot/(omega0 1,000 km))``,
    cost rate ``e'Qe + a'Ra`` (``Q = I6``, ``R = I3``), reward ``-(omega0 dt)`` times its trapezoid
    over the step, minus the early-end penalty (:class:`~tss_gym.envs.base.TSSEnv`). With zero
    action the climber drifts to a tether end and the episode ends early; the PD law of
    ``agents.baselines.PDPolicy`` costs several times less (measured by
    ``python -m studies.env_measurements --docs``: ``docs/envs.md``).

    ## Starting State
    Climber at ``init_l1`` (default L/2) at rest; angles uniform in ``+-init_angle`` (5 deg), rates
    uniform in ``+-init_rate * omega0`` (0.1 omega0); target ``l1*`` uniform in
    ``target_range * L`` (default [0.2 L, 0.8 L] = [2,000, 8,000] km). ``options={'state': x}`` (the
    6-state, SI) and ``options={'target': l1*}`` (m, in ``[l_min, L - l_min]``) set them exactly.

    ## Episode End
    Terminated when ``l1`` leaves ``[l_min, L - l_min]`` (``l_min = params.l_min``, 50 km), an angle
    leaves ``+-angle_bound`` (60 deg), or the integration fails; truncated after ``episode_steps``
    (718: two orbits at 240 s).

    ``ClimberTransfer-<F>-v1`` is this env with ``climber_stage_check=True``: a step one of whose
    RK4 stages puts the climber past a tether end fails on every route (the env keeps the step's
    start state and ends with ``'climber_limit'``), where ``-v0``'s compiled route integrates
    through that stage and returns the end state it reaches. Dynamics, cost, start and
    observation are those of ``-v0``.

    ## Arguments
    As :class:`~tss_gym.envs.libration.LibrationEnv` plus ``climber_force_limit`` (N, 50),
    ``target_range`` (fractions of L, (0.2, 0.8)), ``init_l1`` (m, L/2) and
    ``climber_stage_check`` (default False: :class:`~tss_gym.envs.task.EpisodeRules`).

    ``info``: as LibrationEnv plus ``target`` (m); ``forces`` is ``(Q_theta1, Q_theta2, Q_l1)``.
    """


def climber_transfer_contract(formulation: str = "A", params=None,
                              torque_limit: float = DEFAULT_TORQUE_LIMIT,
                              climber_force_limit: float = DEFAULT_CLIMBER_FORCE_LIMIT,
                              dt: float = DEFAULT_DT, substeps: int = DEFAULT_SUBSTEPS,
                              episode_steps: int | None = None,
                              init_angle: float = DEFAULT_INIT_ANGLE,
                              init_rate: float = DEFAULT_INIT_RATE,
                              angle_bound: float | None = DEFAULT_ANGLE_BOUND, Q=None, R=None,
                              target_range=(0.2, 0.8),
                              init_l1: float | None = None,
                              stability_alpha: float = 0.0,
                              slack_terminates: bool = False,
                              climber_stage_check: bool = False, **sensing) -> TaskContract:
    """The contract of :class:`ClimberTransferEnv` (its kwargs, validated)."""
    (formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle,
     init_rate) = validate_common(dt=dt, substeps=substeps, torque_limit=torque_limit,
                                  episode_steps=episode_steps, angle_bound=angle_bound,
                                  init_angle=init_angle, init_rate=init_rate, params=params,
                                  formulation=formulation)
    climber_force_limit = check_range("climber_force_limit", climber_force_limit, 0.0)
    target_range = check_target_range(target_range, params)
    L = params.tether_length
    if init_l1 is not None:
        init_l1 = check_range("init_l1", init_l1, params.l_min, L - params.l_min,
                              low_open=False, high_open=False)
    model = CircularModel(params, formulation, climber="free", l1_fixed=init_l1)
    scale, off, osc, olo, ohi, names = angle_task_parts(params)
    cs, coff, cosc, clo, chi = climber_parts(params)
    task = TaskSpec(model, dt, substeps, [0, 1, 2],
                    [torque_limit, torque_limit, climber_force_limit],
                    np.concatenate([scale, cs]),
                    weight_matrix("Q", Q, 6, 1.0, positive=False),
                    weight_matrix("R", R, 3, 1.0, positive=True), np.zeros(6),
                    obs_index=[0, 1, 2, 3, 4, 5], obs_offset=np.concatenate([off, coff]),
                    obs_scale=np.concatenate([osc, cosc]),
                    obs_low=np.concatenate([olo, clo, [-1.0]]),
                    obs_high=np.concatenate([ohi, chi, [1.0]]),
                    obs_names=names + CLIMBER_OBS_NAMES + ("2 target/L - 1",),
                    target=L * sum(target_range) / 2, target_index=4,
                    climber_index=(4, 5),
                    stability_alpha=check_stability_alpha(stability_alpha, episode_steps, dt))
    return TaskContract.build(task, episode_steps=episode_steps, angle_bound=angle_bound,
                              base_state=model.initial_state(), init_angle=init_angle,
                              init_rate=init_rate, target_range=target_range,
                              slack_terminates=slack_terminates,
                              climber_stage_check=climber_stage_check,
                              sensing=sensing)


ClimberTransferEnv.contract_function = staticmethod(climber_transfer_contract)
