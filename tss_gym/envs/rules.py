"""The step's rules, in one place: the batched numpy route and the compiled per-row route.

A step from ``(t0, x0)`` under action ``a`` (clipped to [-1, 1], held over the interval):

1. **forces** ``Q[force_index] = force_limits * a``; the model is advanced by ``substeps`` RK4
   steps of ``dt / substeps``. A step whose result is not finite (or whose climber left
   ``(0, L)``) has *failed*: the env keeps the last finite state, time stays at ``t0``. With
   ``EpisodeRules.climber_stage_check`` a climber that is a state outside ``(0, L)`` at any RK4
   stage or at the step's end fails it on every route (no configuration lies past a tether
   end); without it (the earlier IDs, kept for reproduction) the compiled RK4 checks the step's
   end only and the numpy RK4 the stages only.
2. **termination** (:func:`termination_code`): ``'climber_limit'`` (a climber that is a state
   leaves ``[l_min, L - l_min]``; also a failed step whose climber, moving on at its speed, would
   leave it within the step), ``'angle_bound'`` (``|theta1|`` or ``|theta2|`` > ``angle_bound``),
   ``'integration_failure'`` (any other failed step). Code 0 runs on, else
   ``1 + TERMINATION_REASONS.index(reason)``.
3. **cost** (:func:`step_costs`): ``cost_state = k (w0 cs0 + w1 cs_end)``,
   ``cost_action = k (w0 + w1) a'Ra`` with ``k = omega0 dt / 2`` (trapezoid of the weighted
   ``w(t) (e'Qe + a'Ra)`` per unit of ``tau = omega0 t``, ``w(t) = exp(2 stability_alpha t)``,
   ``w0 = w(t0)``, ``w1 = w(t0 + dt)``; without weighting ``k (cs0 + cs_end)`` and
   ``2 k a'Ra``); ``cs_end`` is ``e'Qe`` at the new state, or ``c_bound - a'Ra`` on termination
   (the end state may be near-singular: the bound's cost rate stands for it); on termination
   also the penalty, the same trapezoid of ``c_bound`` over the ``n_left`` steps left to
   ``episode_steps``: ``k c_bound w1 (1 + q) (q^n_left - 1) / (q - 1)`` with
   ``q = exp(2 stability_alpha dt)`` (``n_left * 2 k c_bound`` without weighting).
4. **observation** of the new state (:meth:`TaskSpec.encode`).

After the step (both routes, from the new state and the step's forces): the tether tensions
(:mod:`tss_gym.envs.tension`) and :func:`slack_rule` (a slack segment counted, or ending the
episode as ``'tether_slack'`` with the early-end costs of rule 3); :func:`last_orbit_angle`, the
largest angle over the last orbit's states, for tasks with a success criterion.

The numpy functions below are the readable reference and the route without numba. The compiled
kernels (:func:`reduced_batch`, :func:`full_batch` over the rows of a batch, threaded twins;
:func:`fused_reduced` / :func:`fused_full` for one state) run the same rules per row after the
dynamics package's compiled RK4 (``_fast._reduced_rows`` / ``_full_rows``), in one call per
step. :class:`CompiledStep` packs a task's constants for them, from the contract alone (a
:class:`~tss_gym.envs.task.TaskSpec` and its :class:`~tss_gym.envs.task.EpisodeRules`). A change
to a rule is a change to both halves of this module; ``tests/envs/test_fused_step.py`` compares
them on every registered ID, failures and ends included.
"""
from __future__ import annotations

import math

import numpy as np

from .. import _jit
from ..dynamics import _fast
from ..dynamics.kinematics import kinematics_pars
from .task import CLIMBER_SCALE, TERMINATION_REASONS, EpisodeRules, TaskSpec, _scalar


# ---- the numpy route (batched) --------------------------------------------------------------
def climber_leaves(task: TaskSpec, rules: EpisodeRules, t, x):
    """Whether the climber, moving on at its current speed, would leave ``[l_min, L - l_min]``
    within the step (a step that fails there has carried it past a tether end)."""
    if rules.climber_index is None:
        return np.zeros(np.shape(x)[:-1], dtype=bool)
    i, j = rules.climber_index
    ahead = np.array(x, dtype=float)
    ahead[..., i] += task.dt * ahead[..., j]
    return ~rules.l1_ok(task.model.l1(t, ahead))


def termination_code(task: TaskSpec, rules: EpisodeRules, t0, x0, t1, x1, failed):
    """Why a step ends (batched): 0 it does not, else ``1 + TERMINATION_REASONS.index(reason)``.

    ``x1``: the states after the step (rows where ``failed`` may hold anything finite, e.g. the
    start state); ``failed``: bool (...)."""
    code = 2 * ~rules.angles_ok(x1)  # bools as 0/1: one state costs no np.where
    if rules.climber_index is not None:
        ok = rules.l1_ok(task.model.l1(t1, x1))
        code = ok * code + ~ok
    if (failed if _scalar(failed) else failed.any()):
        leaves = climber_leaves(task, rules, t0, x0)
        code = np.where(failed, np.where(leaves, 1, 3), code)
    return code


def step_costs(task: TaskSpec, rules: EpisodeRules, t0, cs0, cs1, ca, ended, steps):
    """(cost_state, cost_action, penalty) of a step (batched) from time ``t0`` (s): ``cs0``,
    ``cs1``: ``e'Qe`` at the step's start and end; ``ca``: ``a'Ra``; ``ended``: terminated;
    ``steps``: the step count after the step."""
    k = task.omega0 * task.dt / 2.0
    c_end = rules.c_bound
    left = rules.episode_steps - steps
    batch = not _scalar(ended)
    if batch:
        cs_end = np.where(ended, c_end - ca, cs1)
        left = np.maximum(left, 0)
    else:
        cs_end = c_end - ca if ended else cs1
        left = max(left, 0)
    alpha = task.stability_alpha
    if alpha == 0.0:  # unweighted: the same arithmetic as before the weight existed
        cost_state = k * (cs0 + cs_end)
        cost_action = 2.0 * k * ca
        penalty = ended * (left * 2.0 * k * c_end)
        return cost_state, cost_action, penalty
    exp, expm1 = (np.exp, np.expm1) if batch or not _scalar(t0) else (math.exp, math.expm1)
    w0 = exp(2.0 * alpha * t0)
    w1 = exp(2.0 * alpha * (t0 + task.dt))
    q = exp(2.0 * alpha * task.dt)
    cost_state = k * (w0 * cs0 + w1 * cs_end)
    cost_action = k * (w0 + w1) * ca
    # sum of q^j over the steps left: (q^n - 1) / (q - 1)
    series = expm1(2.0 * alpha * task.dt * left) / expm1(2.0 * alpha * task.dt)
    penalty = ended * (k * c_end * w1 * (1.0 + q) * series)
    return cost_state, cost_action, penalty


SLACK_CODE = 1 + TERMINATION_REASONS.index("tether_slack")


def slack_rule(task: TaskSpec, rules: EpisodeRules, tension, code, t0, cs0, cs1, ca, steps,
               costs):
    """The slack-tether rule after a step (batched): ``slack`` (a segment's tension below zero)
    and, with ``rules.slack_terminates``, the steps that did not end otherwise end with
    ``SLACK_CODE`` and their costs become the early-end ones (:func:`step_costs` with ``ended``).
    Returns ``(slack, code, costs)`` (``costs``: (cost_state, cost_action, penalty))."""
    slack = (np.asarray(tension) < 0.0).any(axis=-1)
    if not rules.slack_terminates:
        return slack, code, costs
    newly = slack & (np.asarray(code) == 0)
    if not newly.any():
        return slack, code, costs
    ended = step_costs(task, rules, t0, cs0, cs1, ca,
                       True if np.ndim(newly) == 0 else np.ones(np.shape(newly), dtype=bool), steps)
    if np.ndim(newly) == 0:
        return slack, SLACK_CODE, tuple(float(c) for c in ended)
    code = np.where(newly, SLACK_CODE, code)
    costs = tuple(np.where(newly, e, c) for e, c in zip(ended, costs))
    return slack, code, costs


def largest_angle(rules: EpisodeRules, x):
    """``max(|theta1|, |theta2|)`` (rad) of states ``x`` (batched)."""
    i, j = rules.angle_index
    return np.maximum(abs(x[..., i]), abs(x[..., j]))


def angle_window(rules: EpisodeRules, x0) -> np.ndarray:
    """The window of :func:`last_orbit_angle` at an episode's start, (..., success_steps):
    every slot holds the start state's angle."""
    a = largest_angle(rules, x0)
    return np.repeat(np.asarray(a, dtype=float)[..., None], rules.success_steps, axis=-1)


def last_orbit_angle(rules: EpisodeRules, steps, x1, window):
    """The largest ``|theta1|``, ``|theta2|`` (rad) over the states after the last
    ``success_steps`` steps (batched; with fewer steps so far, over those and the start state):
    writes the new state's angle into its slot ``steps % success_steps`` of ``window``
    (:func:`angle_window`; ``steps``: the step count after the step) and returns the maximum.
    At the episode's end it is the largest angle of its last orbit."""
    slot = np.asarray(steps) % rules.success_steps
    a = largest_angle(rules, x1)
    if window.ndim == 1:
        window[int(slot)] = a
    else:
        window[np.arange(len(window)), slot] = a
    return window.max(axis=-1)


def episode_success(rules: EpisodeRules, angle, terminated, truncated):
    """Whether an episode succeeded (batched): it ran to its end (``truncated``, not
    ``terminated``) with its last-orbit angle (:func:`last_orbit_angle`) below
    ``success_angle``."""
    return truncated & ~terminated & (angle < rules.success_angle)


# ---- the compiled route: named slots of the packed constants --------------------------------
# ``ints`` (int64):
I_FULL = 0  # 1: the full model, 0: a circular-orbit reduced model
I_TERMS = 1  # formulation of the generated terms (0: A, 1: C)
I_SUBSTEPS = 2  # RK4 steps per interval
I_CLIMBER_MODE = 3  # reduced model: 1 free climber, 0 fixed/prescribed (full model: 0)
I_CLIMBER_STATE = 4  # 1 when (l1, l1_dot) are states
I_ANGLE1, I_ANGLE2 = 5, 6  # state indices of theta1, theta2
I_L1, I_L1_DOT = 7, 8  # state indices of l1, l1_dot (-1 when not states)
I_PRESCRIBED_OBS = 9  # 1: the observation carries the prescribed climber and the clock
I_TARGET_OBS = 10  # 1: the observation ends with the climber target
I_NU = 11  # state index of the orbit angle whose reference is omega0 t (-1: none)
I_TARGET = 12  # state index whose reference is the climber target (-1: none)
I_CLOCK_OBS = 13  # 1: the feature after the state features is the clock t / F_TIME_HORIZON
I_CLIMBER_STAGE_CHECK = 14  # 1: a climber state outside (0, L) at an RK4 stage fails the step
N_INTS = 15
# ``floats``:
F_DT = 0  # s, control interval
F_H = 1  # s, RK4 step dt / substeps
F_OMEGA0 = 2  # rad/s
F_ANGLE_BOUND = 3  # rad (inf: none)
F_L_MIN, F_L = 4, 5  # m: l_min and the tether length L
F_C_BOUND = 6  # cost rate at an early end
F_EPISODE_STEPS = 7
F_ORBIT_RADIUS = 8  # m, r0 of the reduced model's circle
F_PROFILE_DURATION = 9  # s, the prescribed climber's travel time (1 when none)
F_TIME_HORIZON = 10  # s, the observation's clock scale (time_horizon or clock; 1 when none)
F_CLIMBER_SCALE = 11  # m
F_STABILITY_ALPHA = 12  # 1/s, the cost weight exp(2 alpha t) (0: unweighted)
N_FLOATS = 13
# rows of ``vecs`` (7, max(state_dim, obs_dim)):
V_SCALE = 0  # (state_dim,) scaled error e = (x - ref) / scale
V_REFERENCE = 1  # (state_dim,) the fixed part of the reference state
V_FORCE_LIMITS = 2  # (n_act,)
V_OBS_OFFSET, V_OBS_SCALE = 3, 4  # (len(obs_index),)
V_OBS_LOW, V_OBS_HIGH = 5, 6  # (obs_dim,)
N_VECS = 7
# columns of the per-row cost output ``OUT`` (N, 4):
O_CS1, O_COST_STATE, O_COST_ACTION, O_PENALTY = 0, 1, 2, 3

_reduced_rows = getattr(_fast, "_reduced_rows", None)
_full_rows = getattr(_fast, "_full_rows", None)
_kinematics = getattr(_fast, "kinematics", None)

# Exact IEEE arithmetic for the rules (no fast-math): the same numbers as the numpy route.
_rule = _jit.jit(fastmath=False)


@_rule
def _actions_forces(A, force_index, limits, AC, F):
    """Clip the actions A (N, n_act) into AC and set the forces F (N, force_dim); returns
    the index of the first row with a non-finite action, or -1."""
    N, n_act = A.shape
    for i in range(N):
        for j in range(n_act):
            if not np.isfinite(A[i, j]):
                return i
            AC[i, j] = min(max(A[i, j], -1.0), 1.0)
        for j in range(F.shape[1]):
            F[i, j] = 0.0
        for j in range(n_act):
            F[i, force_index[j]] = limits[j] * AC[i, j]
    return -1


@_rule
def _row_rules(ints, floats, obs_index, vecs, Q, R, X0, X1, i, t0, cs0, steps, target, l1_obs,
               l1d_obs, AC, OBS, e):
    """Failure check, termination, costs and observation of row ``i``'s step from ``X0[i]`` to
    ``X1[i]`` (:func:`termination_code`, :func:`step_costs` and ``TaskSpec.encode`` for one
    state; ``e``: workspace (n,)). Returns ``(code, failed, cs1, cost_state, cost_action,
    penalty)``; ``OBS[i]`` is not set when the step failed."""
    climber_state = ints[I_CLIMBER_STATE]
    i_l1, i_l1d = ints[I_L1], ints[I_L1_DOT]
    dt, omega0, L, l_min = floats[F_DT], floats[F_OMEGA0], floats[F_L], floats[F_L_MIN]
    c_bound, angle_bound = floats[F_C_BOUND], floats[F_ANGLE_BOUND]
    n = X0.shape[1]
    failed = False
    for k in range(n):
        if not np.isfinite(X1[i, k]):
            failed = True
    if i_l1 >= 0 and (X1[i, i_l1] <= 0.0 or X1[i, i_l1] >= L):
        failed = True
    XE = X0 if failed else X1
    # termination
    code = 0
    if not (abs(XE[i, ints[I_ANGLE1]]) <= angle_bound and abs(XE[i, ints[I_ANGLE2]]) <= angle_bound):
        code = 2
    if climber_state and not (l_min <= XE[i, i_l1] <= L - l_min):
        code = 1
    if failed:
        code = 3
        if climber_state:
            ahead = X0[i, i_l1] + dt * X0[i, i_l1d]
            if not (l_min <= ahead <= L - l_min):
                code = 1
    # cost
    n_act = AC.shape[1]
    ca = 0.0
    for k in range(n_act):
        s = 0.0
        for j in range(n_act):
            s += AC[i, j] * R[j, k]
        ca += s * AC[i, k]
    t1 = t0 + dt
    cs1 = cs0
    if not failed:
        cs1 = 0.0
        for k in range(n):
            ref = vecs[V_REFERENCE, k]
            if k == ints[I_TARGET] and not np.isnan(target):
                ref = target
            if k == ints[I_NU]:
                ref = omega0 * t1
            e[k] = (X1[i, k] - ref) / vecs[V_SCALE, k]
        for k in range(n):
            s = 0.0
            for j in range(n):
                s += e[j] * Q[j, k]
            cs1 += s * e[k]
    kk = omega0 * dt / 2.0
    ended = code != 0
    cs_end = c_bound - ca if ended else cs1
    left = max(floats[F_EPISODE_STEPS] - steps, 0.0)
    alpha = floats[F_STABILITY_ALPHA]
    if alpha == 0.0:
        cost_state = kk * (cs0 + cs_end)
        cost_action = 2.0 * kk * ca
        penalty = left * 2.0 * kk * c_bound if ended else 0.0
    else:  # step_costs' weighted trapezoid
        w0 = math.exp(2.0 * alpha * t0)
        w1 = math.exp(2.0 * alpha * (t0 + dt))
        q = math.exp(2.0 * alpha * dt)
        cost_state = kk * (w0 * cs0 + w1 * cs_end)
        cost_action = kk * (w0 + w1) * ca
        series = math.expm1(2.0 * alpha * dt * left) / math.expm1(2.0 * alpha * dt)
        penalty = kk * c_bound * w1 * (1.0 + q) * series if ended else 0.0
    # observation
    if not failed:
        prescribed_obs = ints[I_PRESCRIBED_OBS]
        m = obs_index.shape[0]
        for k in range(OBS.shape[1]):
            if k < m:
                v = (X1[i, obs_index[k]] - vecs[V_OBS_OFFSET, k]) / vecs[V_OBS_SCALE, k]
            elif ints[I_CLOCK_OBS] and k == m:
                v = t1 / floats[F_TIME_HORIZON]
            elif prescribed_obs and k == m:
                v = 2.0 * l1_obs / L - 1.0
            elif prescribed_obs and k == m + 1:
                v = l1d_obs / (omega0 * floats[F_CLIMBER_SCALE])
            elif prescribed_obs and k == m + 2:
                v = min(max(t1 / floats[F_PROFILE_DURATION], 0.0), 1.0)
            elif prescribed_obs and k == m + 3:
                v = t1 / floats[F_TIME_HORIZON]
            else:  # the target (the last feature)
                v = 2.0 * target / L - 1.0 if ints[I_TARGET_OBS] else 0.0
            if np.isnan(v):
                v = 0.0
            OBS[i, k] = np.float32(min(max(v, vecs[V_OBS_LOW, k]), vecs[V_OBS_HIGH, k]))
    return code, failed, cs1, cost_state, cost_action, penalty


@_rule
def _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                 X1, OBS, CODE, FAILED, OUT):
    """:func:`_row_rules` on every row (CLIM1: (l1, l1_dot) at the step's end, 1 shared row or N)."""
    e = np.empty(X0.shape[1])
    cs = 1 if CLIM1.shape[0] > 1 else 0
    for i in range(X0.shape[0]):
        r = _row_rules(ints, floats, obs_index, vecs, Q, R, X0, X1, i, T0[i], CS0[i], STEPS[i],
                       TARGET[i], CLIM1[i * cs, 0], CLIM1[i * cs, 1], AC, OBS, e)
        CODE[i], FAILED[i] = r[0], r[1]
        OUT[i, O_CS1], OUT[i, O_COST_STATE], OUT[i, O_COST_ACTION], OUT[i, O_PENALTY] = (
            r[2], r[3], r[4], r[5])


@_rule
def reduced_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof,
                  X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN, want_kin, CODE,
                  FAILED, OUT):
    """The step of every row of the circular-orbit model: states X0 (N, n) at times T0 (N,)
    under actions A (N, n_act), with the constants packed by :class:`CompiledStep`; ``prof``
    (1 or N, substeps, 3, 3) the climber samples, CLIM1 (1 or N, 2) the climber at the step's
    end. Writes X1, the forces F, the observations OBS (float32), and, if ``want_kin``, KIN
    (N, 2, 3, 2: inertial positions then velocities of A, B, D); CODE -1 (every row) for a
    non-finite action, else the termination code; FAILED; OUT (N, 4) (``O_*`` columns). A
    failed row's OBS and KIN are not set."""
    N = X0.shape[0]
    AC = np.empty(A.shape)
    if _actions_forces(A, force_index, vecs[V_FORCE_LIMITS], AC, F) >= 0:
        CODE[:] = -1
        return
    _reduced_rows(ints[I_TERMS], X0, F, prof, floats[F_H], ints[I_SUBSTEPS], ints[I_CLIMBER_MODE],
                  ints[I_CLIMBER_STAGE_CHECK], pars, 0, N, X1)
    _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                 X1, OBS, CODE, FAILED, OUT)
    if want_kin:  # each row's reduced state in the full 10-coordinate form
        fs = np.empty(10)
        omega0 = floats[F_OMEGA0]
        cs = 1 if CLIM1.shape[0] > 1 else 0
        for i in range(N):
            if FAILED[i]:
                continue
            l1, l1d = CLIM1[i * cs, 0], CLIM1[i * cs, 1]
            if ints[I_CLIMBER_STATE]:
                l1, l1d = X1[i, ints[I_L1]], X1[i, ints[I_L1_DOT]]
            fs[0], fs[1], fs[2], fs[3], fs[4] = (floats[F_ORBIT_RADIUS],
                                                 omega0 * (T0[i] + floats[F_DT]), X1[i, 0],
                                                 X1[i, 1], l1)
            fs[5], fs[6], fs[7], fs[8], fs[9] = 0.0, omega0, X1[i, 2], X1[i, 3], l1d
            _kinematics(ints[I_TERMS], fs, kin_pars, KIN[i])


@_rule
def full_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof,
               X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN, want_kin, CODE,
               FAILED, OUT):
    """:func:`reduced_batch` for the full model (free climber; ``_fast._full_rows``)."""
    N = X0.shape[0]
    AC = np.empty(A.shape)
    if _actions_forces(A, force_index, vecs[V_FORCE_LIMITS], AC, F) >= 0:
        CODE[:] = -1
        return
    _full_rows(ints[I_TERMS], X0, F, prof, floats[F_H], ints[I_SUBSTEPS], ints[I_CLIMBER_MODE],
               ints[I_CLIMBER_STAGE_CHECK], pars, 0, N, X1)
    _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                 X1, OBS, CODE, FAILED, OUT)
    if want_kin:
        for i in range(N):
            if not FAILED[i]:
                _kinematics(ints[I_TERMS], X1[i], kin_pars, KIN[i])


@_rule
def _one_row(x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
    """One state's arguments as the one-row arrays of the batch kernels (views where they
    are outputs), then CODE, FAILED, OUT."""
    n = x0.shape[0]
    T0, CS0, ST, TG = np.empty(1), np.empty(1), np.empty(1), np.empty(1)
    T0[0], CS0[0], ST[0], TG[0] = t0, cs0, steps, target
    return (x0.reshape((1, n)), T0, CS0, ST, TG, clim1.reshape((1, 2)),
            action.reshape((1, action.shape[0])), x1.reshape((1, n)),
            forces.reshape((1, forces.shape[0])), obs.reshape((1, obs.shape[0])),
            kin.reshape((1, 2, 3, 2)), np.empty(1, np.int64), np.empty(1, np.bool_),
            np.empty((1, 4)))


@_rule
def fused_reduced(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, x0,
                  t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
    """The single env's step of the circular-orbit model (:func:`reduced_batch` on one row);
    returns ``(code, failed, cs1, cost_state, cost_action, penalty)``."""
    X0, T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, CODE, FAILED, OUT = _one_row(
        x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin)
    reduced_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, X0,
                  T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, True, CODE, FAILED, OUT)
    if CODE[0] < 0:
        return -1, False, cs0, 0.0, 0.0, 0.0
    return (CODE[0], FAILED[0], OUT[0, O_CS1], OUT[0, O_COST_STATE], OUT[0, O_COST_ACTION],
            OUT[0, O_PENALTY])


@_rule
def fused_full(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, x0,
               t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
    """The single env's step of the full model (:func:`full_batch` on one row)."""
    X0, T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, CODE, FAILED, OUT = _one_row(
        x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin)
    full_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, X0,
               T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, True, CODE, FAILED, OUT)
    if CODE[0] < 0:
        return -1, False, cs0, 0.0, 0.0, 0.0
    return (CODE[0], FAILED[0], OUT[0, O_CS1], OUT[0, O_COST_STATE], OUT[0, O_COST_ACTION],
            OUT[0, O_PENALTY])


@_rule
def _chunk(a, lo, hi):
    """Rows lo:hi of a per-row array, or the array itself when it has one shared row."""
    return a[lo:hi] if a.shape[0] > 1 else a


def _threaded(batch_kernel):
    """``batch_kernel`` in ``n_chunks`` chunks of rows on numba's threads (same arithmetic per
    row). Written once for both models: the serial kernel is a compile-time constant of each
    twin."""
    @_jit.jit(fastmath=False, parallel=True)
    def threaded(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, X0, T0,
                 CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN, want_kin, CODE, FAILED, OUT,
                 n_chunks):
        N = X0.shape[0]
        size = (N + n_chunks - 1) // n_chunks
        for c in _jit.prange(n_chunks):
            lo, hi = c * size, min(N, (c + 1) * size)
            if lo < hi:
                batch_kernel(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars,
                             _chunk(prof, lo, hi), X0[lo:hi], T0[lo:hi], CS0[lo:hi],
                             STEPS[lo:hi], TARGET[lo:hi], _chunk(CLIM1, lo, hi), A[lo:hi],
                             X1[lo:hi], F[lo:hi], OBS[lo:hi], _chunk(KIN, lo, hi), want_kin,
                             CODE[lo:hi], FAILED[lo:hi], OUT[lo:hi])
    return threaded


#: (full model?, threaded?) -> the batched kernel; the threaded twins are built on first use
_BATCH = {(False, False): reduced_batch, (True, False): full_batch}


def _batch_kernel(full: bool, threaded: bool):
    key = (full, threaded)
    if key not in _BATCH:
        _BATCH[key] = _threaded(_BATCH[full, False])
    return _BATCH[key]


def compiled_step_supported(model) -> bool:
    """Whether :class:`CompiledStep` covers this model (kernels enabled; the circular-orbit
    models, and the full model with a free climber)."""
    if not _jit.ENABLED or _reduced_rows is None:
        return False
    kind = type(model).__name__
    return kind == "CircularModel" or (kind == "FullModel" and model.climber is None)


_F64 = np.dtype(np.float64)


class CompiledStep:
    """A task's constants packed for the compiled kernels (named slots ``I_*``, ``F_*``,
    ``V_*``), and the calls: :meth:`batch` (the vector env) and ``__call__`` (one state).

    Built from the contract once (its arrays do not change after construction; the climber
    target of an episode is passed at each call)."""

    def __init__(self, task: TaskSpec, rules: EpisodeRules):
        model, p = task.model, task.params
        if not compiled_step_supported(model):
            raise ValueError(f"the compiled step does not cover {type(model).__name__} "
                             f"(climber {getattr(model, 'climber', None)!r}) or kernels are off")
        self.task, self.model = task, model
        full = type(model).__name__ == "FullModel"
        climber_state = task.climber_index is not None
        ints = np.zeros(N_INTS, dtype=np.int64)
        ints[I_FULL] = int(full)
        ints[I_TERMS] = (_fast.FULL_TERMS if full else _fast.REDUCED_TERMS)[model.formulation]
        ints[I_SUBSTEPS] = task.substeps
        ints[I_CLIMBER_MODE] = 0 if full else int(model.climber == "free")
        ints[I_CLIMBER_STATE] = int(climber_state)
        ints[I_ANGLE1], ints[I_ANGLE2] = task.angle_index
        ints[I_L1], ints[I_L1_DOT] = task.climber_index if climber_state else (-1, -1)
        ints[I_PRESCRIBED_OBS] = int(task.time_horizon is not None)
        ints[I_TARGET_OBS] = int(task.target_index is not None)
        ints[I_NU] = -1 if task.nu_index is None else task.nu_index
        ints[I_TARGET] = -1 if task.target_index is None else task.target_index
        ints[I_CLOCK_OBS] = int(task.clock is not None)
        ints[I_CLIMBER_STAGE_CHECK] = int(rules.climber_stage_check)
        self.ints = ints
        floats = np.zeros(N_FLOATS)
        floats[F_DT], floats[F_H], floats[F_OMEGA0] = task.dt, task.dt / task.substeps, task.omega0
        floats[F_ANGLE_BOUND] = math.inf if rules.angle_bound is None else rules.angle_bound
        floats[F_L_MIN], floats[F_L] = p.l_min, p.tether_length
        floats[F_C_BOUND], floats[F_EPISODE_STEPS] = rules.c_bound, float(rules.episode_steps)
        floats[F_ORBIT_RADIUS] = p.orbit_radius
        floats[F_PROFILE_DURATION] = (model.profile.duration
                                      if getattr(model, "profile", None) is not None else 1.0)
        floats[F_TIME_HORIZON] = task.time_horizon or task.clock or 1.0
        floats[F_CLIMBER_SCALE] = CLIMBER_SCALE
        floats[F_STABILITY_ALPHA] = task.stability_alpha
        self.floats = floats
        n, k, m = task.state_dim, task.obs_dim, len(task.obs_index)
        vecs = np.zeros((N_VECS, max(n, k)))
        vecs[V_SCALE, :n], vecs[V_REFERENCE, :n] = task.scale, task.reference_base
        vecs[V_FORCE_LIMITS, :task.n_act] = task.force_limits
        vecs[V_OBS_OFFSET, :m], vecs[V_OBS_SCALE, :m] = task.obs_offset, task.obs_scale
        vecs[V_OBS_LOW, :k] = task.obs_low.astype(float)
        vecs[V_OBS_HIGH, :k] = task.obs_high.astype(float)
        self.vecs = vecs
        self.force_index = np.ascontiguousarray(task.force_index, dtype=np.int64)
        self.obs_index = np.ascontiguousarray(task.obs_index, dtype=np.int64)
        self.Q = np.ascontiguousarray(task.Q, dtype=float)
        self.R = np.ascontiguousarray(task.R, dtype=float)
        self.pars = model.kernel_pars
        self.kin_pars = kinematics_pars(p)
        self._kernel = fused_full if full else fused_reduced
        self._full = full
        self.prescribed = not full and model.climber == "prescribed"
        # climber samples and end-of-step (l1, l1_dot) of a fixed or a free climber (unused)
        self._constant_prof = np.zeros((1, task.substeps, 3, 3))
        self._constant_clim = np.zeros(2)
        if not full and model.climber == "fixed":
            self._constant_prof[..., 0] = self._constant_clim[0] = model.l1_fixed
        self._kin_placeholder = None
        # the per-call prefix of the single-state kernel's arguments (the constants above) and the
        # output shapes: one tuple, not ten attribute reads per step
        self._head = (self.ints, self.floats, self.force_index, self.obs_index, self.vecs, self.Q,
                      self.R, self.pars, self.kin_pars)
        self._out_dims = (task.state_dim, task.force_dim, task.obs_dim)
        # the compiled overload of the single-state kernel for this step's argument types, called
        # directly (numba's dispatcher types every one of the ~20 arguments on each call)
        self._entry = None

    def batch(self, t0, x0, cs0, steps, target, actions, want_kin: bool, threaded: bool = False):
        """The step of a batch of copies (the vector env): ``t0`` (N,), ``x0`` (N, n), ``cs0``
        (N,), ``steps`` (N,) after the step, ``target`` (N,) or None, ``actions`` (N, n_act).
        Returns ``(code, failed, costs, x1, forces, obs, kin)``: ``costs`` (N, 4) (``O_*``
        columns); ``kin`` (N, 2, 3, 2) if ``want_kin``."""
        task, N = self.task, x0.shape[0]
        if self.prescribed and not (t0 == t0[0]).all():  # copies at different times
            u, inv = np.unique(t0, return_inverse=True)
            samples = [self.model.climber_samples(float(v), task.dt, task.substeps) for v in u]
            prof = samples[0] if len(u) == 1 else np.concatenate(samples)[inv]
            pos, vel, _ = self.model.profile(u + task.dt)
            clim1 = np.stack([pos, vel], axis=-1)
            if len(u) > 1:
                clim1 = clim1[inv]
        else:  # in lockstep (or no profile): one set of samples
            prof, clim1 = self._climber_inputs(float(t0[0]))
            clim1 = clim1[None]
        x1 = np.empty_like(x0)
        forces = np.empty((N, task.force_dim))
        obs = np.empty((N, task.obs_dim), dtype=np.float32)
        kin = np.empty((N, 2, 3, 2)) if want_kin else self._no_kin(N)
        code = np.empty(N, dtype=np.int64)
        failed = np.empty(N, dtype=bool)
        costs = np.empty((N, 4))
        tg = np.full(N, math.nan) if target is None else target
        args = (self.ints, self.floats, self.force_index, self.obs_index, self.vecs, self.Q,
                self.R, self.pars, self.kin_pars, prof, x0, t0, cs0, steps.astype(float), tg,
                clim1, actions, x1, forces, obs, kin, want_kin, code, failed, costs)
        if threaded:
            _batch_kernel(self._full, True)(*args, _jit.num_threads())
        else:
            _batch_kernel(self._full, False)(*args)
        return code, failed, costs, x1, forces, obs, kin

    def _climber_inputs(self, t0: float):
        """Climber samples (1, substeps, 3, 3) of a step from ``t0`` and (l1, l1_dot) at its end."""
        if not self.prescribed:
            return self._constant_prof, self._constant_clim
        task = self.task
        return (self.model.climber_samples(t0, task.dt, task.substeps),
                np.array(self.model.profile(t0 + task.dt)[:2]))

    def _no_kin(self, N):
        """A (N, 2, 3, 2) placeholder the kernels do not write (no kinematics wanted)."""
        if self._kin_placeholder is None or len(self._kin_placeholder) != N:
            self._kin_placeholder = np.empty((N, 2, 3, 2))
        return self._kin_placeholder

    def __call__(self, x0, t0, cs0, steps, target, action):
        """One state's step: ``(code, failed, cs1, cost_state, cost_action, penalty, x1,
        forces, obs, kin)``."""
        if self.prescribed:
            prof, clim1 = self._climber_inputs(t0)
        else:
            prof, clim1 = self._constant_prof, self._constant_clim
        n, f, k = self._out_dims
        x1, forces = np.empty(n), np.empty(f)
        obs, kin = np.empty(k, dtype=np.float32), np.empty((2, 3, 2))
        args = (*self._head, prof, x0, t0, cs0, float(steps),
                math.nan if target is None else target, clim1, action, x1, forces, obs, kin)
        entry = self._entry
        # the overload's types hold while the state and the action are contiguous float64
        # vectors (the env's own arrays; anything else takes the dispatcher)
        if (entry is not None and type(x0) is np.ndarray and x0.dtype is _F64
                and x0.flags.c_contiguous and type(action) is np.ndarray
                and action.dtype is _F64 and action.flags.c_contiguous):
            return entry(*args) + (x1, forces, obs, kin)
        res = self._kernel(*args)
        if entry is None:  # a CompiledStep exists only with the kernels compiled
            self._entry = _jit.overload_entry(self._kernel, args)
        return res + (x1, forces, obs, kin)
