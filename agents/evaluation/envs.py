"""The env side of an evaluation: the one ``make_env``, the task name of an ID, the benchmark's
default task set (:data:`BENCHMARK_IDS`), and what a rollout reads of a tss-gym task (libration error and angles, applied torques, the state of a step)."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

import tss_gym  # noqa: F401  (registers the tss_gym/... IDs)


def latest_ids(env_ids=None) -> tuple[str, ...]:
    """The newest version of every (task, formulation) among ``env_ids`` (default: every registered
    ID, ``tss_gym.ENV_IDS``), sorted: ``tss_gym/Suppression-A-v1`` replaces ``-v0``, a task with
    one version keeps it."""
    newest = {}
    for env_id in tss_gym.ENV_IDS if env_ids is None else env_ids:
        name, _, version = env_id.rpartition("-v")
        if not version.isdigit():
            raise ValueError(f"env_id = {env_id!r} must end in -v<N>")
        if name not in newest or int(version) > int(newest[name].rpartition("-v")[2]):
            newest[name] = env_id
    return tuple(sorted(newest.values()))


#: The benchmark's task set when none is named (``python -m agents.sweep``,
#: ``studies.benchmarks.time_to_sdre``): every task and formulation at its newest version. The
#: earlier versions stay registered and run when named (``--env tss_gym/FullOrbit-A-v0``).
BENCHMARK_IDS = latest_ids()


def make_env(env_id: str, env_kwargs: dict | None = None, **kwargs):
    """``gym.make(env_id, **env_kwargs, **kwargs)`` with the tss-gym IDs registered; picklable as
    ``functools.partial(make_env, env_id)`` (the vector envs of training build their copies so)."""
    return gym.make(env_id, **{**(env_kwargs or {}), **kwargs})


def task_name(env_id: str) -> str:
    """``tss_gym/Libration-A-v0`` -> ``Libration-A-v0`` (the name in file names and the CSV)."""
    return env_id.split("/")[-1]


def task_family(task: str) -> str:
    """``Suppression-A-v1`` (or its ID) -> ``Suppression-A``: the task without its version."""
    return task_name(task).rsplit("-v", 1)[0]


def _task(env):
    return getattr(env.unwrapped, "task", None)


def _orbit_period(env) -> float | None:
    params = getattr(env.unwrapped, "params", None)
    rate = getattr(params, "orbit_rate", None)
    return 2 * math.pi / rate if rate else None


def _dt(env) -> float:
    dt = getattr(env.unwrapped, "dt", None)
    if dt is None:
        dt = getattr(_task(env), "dt", None)
    return float(dt) if dt is not None else 1.0


def _torque_slots(task):
    """Positions of Q_theta1, Q_theta2 in the model's generalized-force vector."""
    return (2, 3) if getattr(task.model, "full_state", False) else (0, 1)


def libration_error(task, t: float, x) -> np.ndarray:
    """(theta1, theta2) minus their reference at time t, wrapped to [-pi, pi), rad."""
    model = task.model
    th = np.asarray(model.to_full_state(t, np.asarray(x, dtype=float)))[..., 2:4]
    ref = np.asarray(model.to_full_state(t, np.asarray(task.reference(t), dtype=float)))[..., 2:4]
    return (th - ref + np.pi) % (2 * np.pi) - np.pi


def libration_angles(task, t: float, x) -> np.ndarray:
    return np.asarray(task.model.to_full_state(t, np.asarray(x, dtype=float)))[..., 2:4]


def torques_from(task, info: dict, action) -> np.ndarray:
    """(Q_theta1, Q_theta2) applied during the step, N*m (zeros for an axis not actuated)."""
    slots = _torque_slots(task)
    fidx = [int(i) for i in np.atleast_1d(task.force_index)]
    out = np.zeros(2)
    f = info.get("forces") if isinstance(info, dict) else None
    if f is not None:
        f = np.asarray(f, dtype=float).ravel()
        if f.size == len(fidx) and f.size != task.model.force_dim:
            for j, gi in enumerate(fidx):
                if gi in slots:
                    out[slots.index(gi)] = f[j]
            return out
        if f.size == task.model.force_dim:
            return f[list(slots)].copy()
    a = np.clip(np.asarray(action, dtype=float).ravel(), -1.0, 1.0)
    lim = np.asarray(task.force_limits, dtype=float).ravel()
    for j, gi in enumerate(fidx):
        if gi in slots:
            out[slots.index(gi)] = lim[j] * a[j]
    return out


def _info_state(info, task, obs):
    x = info.get("state") if isinstance(info, dict) else None
    t = None
    if isinstance(info, dict):
        for k in ("t", "time"):
            if k in info:
                t = float(info[k])
                break
    if x is None or t is None:
        t_dec, x_dec = task.decode(obs)
        t = float(t_dec) if t is None else t
        x = x_dec if x is None else x
    return t, np.asarray(x, dtype=float)
