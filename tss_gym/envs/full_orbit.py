"""The full 5-DOF model on a free orbit with an actuated climber (paper sections 4.1, 4.2)."""
from __future__ import annotations

import numpy as np

from ..dynamics import FullModel
from ..params import check_range
from .climber_transfer import CLIMBER_OBS_NAMES, check_target_range, climber_parts
from .base import TSSEnv
from .task import (ANGLE_SCALE, DEFAULT_CLIMBER_FORCE_LIMIT, DEFAULT_DT, DEFAULT_INIT_ANGLE,
                   DEFAULT_INIT_RATE, DEFAULT_SUBSTEPS, DEFAULT_TORQUE_LIMIT, OBS_LIMIT, RATE_SCALE,
                   TaskContract, TaskSpec,
                   check_stability_alpha, validate_common, weight_matrix)


class FullOrbitEnv(TSSEnv):
    r"""Libration and climber control on the free (Keplerian) orbit of the 5-DOF model.

    ## Description
    :class:`~tss_gym.dynamics.FullModel` (climber free, driven by ``Q_l1``): state
    ``(r, nu, theta1, theta2, l1, r_dot, nu_dot, theta1_dot, theta2_dot, l1_dot)`` (``rc, nuc`` in
    formulation C; ``docs/MODEL.md``), generalized forces ``(Q_r, Q_nu, Q_theta1, Q_theta2, Q_l1)``. The
    actions drive ``Q_theta1``, ``Q_theta2`` and ``Q_l1``; ``Q_r = Q_nu = 0``: the torques and the
    climber force are internal to the system, so they cannot change its orbit (which is why ``r`` and
    ``nu`` carry no cost). The section 4.1 start (all masses on the local radial, rigid rotation at
    omega0) is not an equilibrium of the free orbit: uncontrolled, the system librates and the
    climber slides towards a tether end within hours (paper 4.1/4.2). With no angle bound, a zero
    action from ``options={'state': FullModel.initial_state()}`` replays the free flight exactly
    (``simulate(model, x0, ..., method='rk4')`` with the same ``dt``/``substeps``) until the climber
    comes within ``l_min`` of an end.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, clipped: ``Q_theta1 = torque_limit * a0``,
    ``Q_theta2 = torque_limit * a1`` (N*m, default 1.0e6), ``Q_l1 = climber_force_limit * a2``
    (N, default 50).

    ## Observation Space
    ``Box(low, high, (10,), float32)`` (features clipped to the box; ``nu`` is cyclic, the dynamics
    do not depend on it, so it is left out and ``task.decode`` returns ``nu = 0``, ``t = 0``):

    | Num | Observation | Bounds |
    |-----|-------------|--------|
    | 0 | ``r / r0 - 1`` | [-1, 1000] |
    | 1-2 | ``theta_k / 0.1`` (rad; not wrapped) | +-1000 |
    | 3 | ``2 l1 / L - 1`` | [-1, 1] |
    | 4 | ``r_dot / (r0 omega0)`` | +-1000 |
    | 5 | ``nu_dot / omega0 - 1`` | +-1000 |
    | 6-7 | ``theta_k_dot / (0.1 omega0)`` | +-1000 |
    | 8 | ``l1_dot / (omega0 * 1,000 km)`` | +-1000 |
    | 9 | target ``2 l1* / L - 1`` | [-1, 1] |

    ## Rewards
    ``e = (x - reference(t)) / scale`` with the reference ``(r0, omega0 t, 0, 0, l1*, 0, omega0, 0, 0,
    0)`` and scales ``(r0, 1, 0.1, 0.1, 1,000 km, r0 omega0, omega0, 0.1 omega0, 0.1 omega0,
    omega0 * 1,000 km)``; ``Q = diag(0, 0, 1, 1, 1, 0, 0, 1, 1, 1)`` (orbit terms weight 0: internal
    forces cannot regulate the orbit), ``R = I3``. Reward ``-(omega0 dt)`` times the trapezoid of
    ``e'Qe + a'Ra`` over the step, minus the early-end penalty (:class:`~tss_gym.envs.base.TSSEnv`;
    with no angle bound its ``c_bound`` uses 60 deg). Zero action mostly ends at the climber limit;
    the PD law of ``agents.baselines.PDPolicy`` costs less (measured by
    ``python -m studies.env_measurements --docs``: ``docs/envs.md``).

    ## Accuracy
    Zero action from the exact section 4.1 state replays the free flight until the climber comes
    within ``l_min`` of a tether end (``'climber_limit'``). Over that flight RK4 at the default
    h = 120 s keeps the relative drift of the energy and the angular momentum (from
    ``info['positions']``/``['velocities']``) below 1e-8 (``tests/envs/test_full_orbit.py``), and
    halving h shrinks it at RK4's order; measured values: ``docs/envs.md``
    (``python -m studies.env_measurements --docs``).

    ## Starting State
    The paper's section 4.1 state (``r = r0`` = 42,522 km (A) / 47,522 km (C), ``nu = 0``,
    ``l1 = L/2`` at rest, ``nu_dot = omega0``) with ``theta1, theta2`` uniform in ``+-init_angle``
    (5 deg; at most pi/2 without an angle bound) and their rates uniform in
    ``+-init_rate * omega0`` (0.1 omega0). Target ``l1*``
    uniform in ``target_range * L`` (default (0.5, 0.5): mid-tether). ``options={'state': x}``
    (the full 10-state, SI) and ``options={'target': l1*}`` set them exactly.

    ## Episode End
    Terminated when ``l1`` leaves ``[l_min, L - l_min]``, an angle leaves ``+-angle_bound`` (default
    None: no bound), or the integration fails; truncated after ``episode_steps`` (718: two orbits
    2 pi / omega0 at 240 s; the free orbit's period is close to it).

    ``FullOrbit-<F>-v1`` is this env with ``angle_bound`` 60 deg, the circular tasks' bound
    (``DEFAULT_ANGLE_BOUND``): a tumbling system ends with the early-end penalty (its ``c_bound``
    is the same as without a bound) instead of running on with rates, and so a cost, that grow
    without limit; within the bound the angle features stay in ``+-10.5`` and do not wrap, as on
    the circular tasks. Dynamics, cost, start and observation are those of ``-v0``.
    ``FullOrbit-<F>-v2`` is ``-v1`` with ``climber_stage_check=True``, as ``ClimberTransfer-<F>-v1``
    (:class:`~tss_gym.envs.climber_transfer.ClimberTransferEnv`).

    ## Arguments
    As :class:`~tss_gym.envs.climber_transfer.ClimberTransferEnv` (``formulation``, ``params``,
    ``torque_limit``, ``climber_force_limit``, ``dt``, ``substeps``, ``episode_steps``,
    ``init_angle``, ``init_rate``, ``angle_bound`` (default None), ``Q`` (10x10), ``R``,
    ``target_range`` (default (0.5, 0.5)), ``stability_alpha``, ``slack_terminates``,
    ``climber_stage_check``, the sensing options, ``randomize``, ``render_mode``).

    ``info``: as LibrationEnv plus ``target``; ``forces`` is the full 5-vector
    ``(Q_r, Q_nu, Q_theta1, Q_theta2, Q_l1)`` (N, N*m, N*m, N*m, N) with ``Q_r = Q_nu = 0``.
    """


def full_orbit_contract(formulation: str = "A", params=None,
                        torque_limit: float = DEFAULT_TORQUE_LIMIT,
                        climber_force_limit: float = DEFAULT_CLIMBER_FORCE_LIMIT,
                        dt: float = DEFAULT_DT, substeps: int = DEFAULT_SUBSTEPS,
                        episode_steps: int | None = None, init_angle: float = DEFAULT_INIT_ANGLE,
                        init_rate: float = DEFAULT_INIT_RATE, angle_bound: float | None = None,
                        Q=None, R=None, target_range=(0.5, 0.5),
                        stability_alpha: float = 0.0,
                        slack_terminates: bool = False,
                        climber_stage_check: bool = False, **sensing) -> TaskContract:
    """The contract of :class:`FullOrbitEnv` (its kwargs, validated)."""
    (formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle,
     init_rate) = validate_common(dt=dt, substeps=substeps, torque_limit=torque_limit,
                                  episode_steps=episode_steps, angle_bound=angle_bound,
                                  init_angle=init_angle, init_rate=init_rate, params=params,
                                  formulation=formulation)
    climber_force_limit = check_range("climber_force_limit", climber_force_limit, 0.0)
    target_range = check_target_range(target_range, params)
    model = FullModel(params, formulation)
    w, r0, L = params.orbit_rate, params.orbit_radius, params.tether_length
    cs, coff, cosc, clo, chi = climber_parts(params)
    a, rt = ANGLE_SCALE, RATE_SCALE * w
    scale = np.array([r0, 1.0, a, a, cs[0], r0 * w, w, rt, rt, cs[1]])
    q_default = np.array([0, 0, 1, 1, 1, 0, 0, 1, 1, 1], dtype=float)
    ref = np.array([r0, 0.0, 0.0, 0.0, L / 2, 0.0, w, 0.0, 0.0, 0.0])
    obs_index = [0, 2, 3, 4, 5, 6, 7, 8, 9]
    obs_offset = np.array([r0, 0.0, 0.0, coff[0], 0.0, w, 0.0, 0.0, 0.0])
    obs_scale = np.array([r0, a, a, cosc[0], r0 * w, w, rt, rt, cosc[1]])
    big = OBS_LIMIT
    obs_low = np.array([-1.0, -big, -big, -1.0, -big, -big, -big, -big, -big, -1.0])
    obs_high = np.array([big, big, big, 1.0, big, big, big, big, big, 1.0])
    names = ("r/r0 - 1", "theta1/0.1", "theta2/0.1", CLIMBER_OBS_NAMES[0], "r_dot/(r0 omega0)",
             "nu_dot/omega0 - 1", "theta1_dot/(0.1 omega0)", "theta2_dot/(0.1 omega0)",
             CLIMBER_OBS_NAMES[1], "2 target/L - 1")
    task = TaskSpec(model, dt, substeps, [2, 3, 4],
                    [torque_limit, torque_limit, climber_force_limit], scale,
                    weight_matrix("Q", Q, 10, q_default, positive=False),
                    weight_matrix("R", R, 3, 1.0, positive=True), ref,
                    obs_index=obs_index, obs_offset=obs_offset, obs_scale=obs_scale,
                    obs_low=obs_low, obs_high=obs_high, obs_names=names,
                    target=L * sum(target_range) / 2, target_index=4, nu_index=1,
                    angle_index=(2, 3), rate_index=(7, 8), climber_index=(4, 9),
                    stability_alpha=check_stability_alpha(stability_alpha, episode_steps, dt))
    return TaskContract.build(task, episode_steps=episode_steps, angle_bound=angle_bound,
                              base_state=model.initial_state(), init_angle=init_angle,
                              init_rate=init_rate, target_range=target_range,
                              slack_terminates=slack_terminates,
                              climber_stage_check=climber_stage_check,
                              sensing=sensing)


FullOrbitEnv.contract_function = staticmethod(full_orbit_contract)
