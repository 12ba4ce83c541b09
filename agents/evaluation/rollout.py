"""Score any controller with a ``predict`` method on a tss-gym task, against SDRE and zero torque.

Three lines benchmark your own controller::

    import gymnasium as gym, tss_gym
    from agents.evaluation import evaluate_policy_on
    print(evaluate_policy_on(my_controller, "tss_gym/Libration-A-v0"))

``my_controller.predict(obs, state=None, episode_start=None, deterministic=True)`` must return
``(action, state)`` like a Stable-Baselines3 model.

Held-out initial states
    Episode ``i`` (``i = 0 .. n_episodes-1``) starts from ``env.reset(seed=seed + i)`` with
    ``seed = EVAL_SEED``, the first seed of the protocol's test range
    (``agents.evaluation.seeds.TEST``), by default. Training resets only from training seeds (``agents.evaluation.seeds.TRAINING``,
    enforced in ``agents.rl.training.train``) and the periodic evaluation during training uses
    validation seeds, so these initial states are draws that training and every choice never saw.
    Same policy + same seeds -> identical numbers (nothing else is random: the policies act with
    ``deterministic=True``).

Metrics (per episode, then mean / std / min / max over episodes)
    ``cost``         the episode's shared quadratic cost = minus its return (the env's reward is
                     minus the trapezoid integral of the running cost in scaled time, see
                     ``tss_gym/envs/rules.py``); lower is better.
    ``settle_orbits`` orbits to settle: the first time ``t_s`` after which every libration angle
                     stays within ``SETTLE_BOUND_DEG = 0.5`` deg of the task's reference until the
                     end of the episode, in orbits (``t_s * omega0 / 2 pi``), from ``info['state']``
                     at every control instant (and the initial state). 0 if it starts and stays
                     inside; ``inf`` when the final state is outside the bound or the episode ended
                     early (terminated). The mean over episodes is ``inf`` if any episode never
                     settles; ``settle_orbits_median`` is reported too.
    ``peak_torque``  the largest |libration torque| (Q_theta1 or Q_theta2) applied, MN*m.
    ``effort``       control effort ``int (Q_theta1^2 + Q_theta2^2) dt`` in (MN*m)^2 * orbit
                     (so a constant 0.1 MN*m on one segment for a 2-orbit episode gives 0.02).
    ``final_angle_deg`` the largest |libration angle error| at the episode's end, deg.
    ``success``      settled (finite ``settle_orbits``) and not terminated early; the rate is the
                     fraction of episodes.
    ``terminated``   the fraction of episodes ended by the env (climber out of range, etc.).
    Torques come from ``info['forces']`` when the env reports them, otherwise from
    ``task.force_limits * action``.

The command line (``python -m agents.evaluate``) is in :mod:`agents.evaluate`.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .envs import (_dt, _info_state, _orbit_period, _task, libration_angles, libration_error,
                   make_env, torques_from)
from .seeds import TEST as _TEST_SEEDS

EVAL_SEED = _TEST_SEEDS.start  #: first held-out (test) reset seed
SETTLE_BOUND_DEG = 0.5
MNM = 1e6  # N*m per MN*m

METRIC_KEYS = ("cost", "settle_orbits", "peak_torque", "effort", "final_angle_deg")


def settle_index(err_max, bound: float, terminated: bool = False):
    """Index k of the first sample after which every ``err_max[j] < bound`` (j >= k), or None
    when the last sample is outside (or the episode was terminated). ``err_max[j]`` is the
    largest |libration error| at sample j (j = 0 is the initial state, j = i after step i)."""
    inside = np.asarray(err_max, dtype=float) < bound
    if terminated or inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 0 if outside.size == 0 else int(outside[-1]) + 1


def rollout(policy, env, seed: int, record: bool = False) -> dict:
    """One deterministic episode from ``env.reset(seed=seed)``; per-episode metrics (+ traces)."""
    task = _task(env)
    period = _orbit_period(env)
    dt = _dt(env)
    obs, info = env.reset(seed=int(seed))
    state, episode_start = None, np.ones((1,), dtype=bool)
    ret, n = 0.0, 0
    terminated = truncated = False
    traces = {"t": [], "theta": [], "torque": []}
    err_max = []  # max |libration error| at each sampled instant, rad
    peak, effort = 0.0, 0.0
    if task is not None:
        t, x = _info_state(info, task, obs)
        err_max.append(float(np.max(np.abs(libration_error(task, t, x)))))
        if record:
            traces["t"].append(t)
            traces["theta"].append(libration_angles(task, t, x))
    while not (terminated or truncated):
        action, state = policy.predict(obs, state=state, episode_start=episode_start,
                                       deterministic=True)
        episode_start = np.zeros((1,), dtype=bool)
        action = np.asarray(action)
        obs, reward, terminated, truncated, info = env.step(action)
        reward = float(reward)
        if not math.isfinite(reward):
            raise ValueError(f"non-finite reward {reward} at step {n} of seed {seed}")
        ret += reward
        n += 1
        if task is not None:
            tq = torques_from(task, info, action)
            peak = max(peak, float(np.max(np.abs(tq))) / MNM)
            effort += float(np.sum((tq / MNM) ** 2)) * dt
            t, x = _info_state(info, task, obs)
            err_max.append(float(np.max(np.abs(libration_error(task, t, x)))))
            if record:
                traces["t"].append(t)
                traces["theta"].append(libration_angles(task, t, x))
                traces["torque"].append(tq)
    out = {"seed": int(seed), "cost": -ret, "steps": n, "terminated": bool(terminated)}
    if task is not None:
        k = settle_index(err_max, math.radians(SETTLE_BOUND_DEG), terminated)
        settle = math.inf if k is None else (k * dt / period if period else float(k))
        out.update(settle_orbits=settle, peak_torque=peak,
                   final_angle_deg=math.degrees(err_max[-1]),
                   effort=effort / period if period else effort,
                   success=bool(math.isfinite(settle) and not terminated))
    else:  # not a tss-gym task (e.g. Pendulum-v1 while developing): cost only
        out.update(settle_orbits=math.nan, peak_torque=math.nan, effort=math.nan,
                   final_angle_deg=math.nan, success=bool(not terminated))
    if record:
        out["trace"] = {"t_orbits": (np.asarray(traces["t"]) / period).tolist() if period else [],
                        "theta_deg": np.degrees(np.asarray(traces["theta"])).tolist(),
                        "torque_MNm": (np.asarray(traces["torque"]) / MNM).tolist()}
    return out


def _summary(values) -> dict:
    v = np.asarray(values, dtype=float)
    with np.errstate(invalid="ignore"):
        return {"mean": float(np.mean(v)), "std": float(np.std(v)), "min": float(np.min(v)),
                "max": float(np.max(v)), "median": float(np.median(v))}


def evaluate_policy_on(policy, env_id: str, n_episodes: int = 20, seed: int = EVAL_SEED,
                       env_kwargs: dict | None = None, env=None, record_first: bool = False) -> dict:
    """Score ``policy`` (anything with an SB3-style ``predict``) on ``n_episodes`` held-out cases.

    Returns a dict with the summaries ``cost``, ``settle_orbits``, ``peak_torque``, ``effort``
    (each ``{"mean", "std", "min", "max", "median"}``), ``success_rate``, ``terminated_rate``,
    ``episodes`` (the per-episode metrics) and the evaluation's settings. See the module
    docstring for the definitions and units.
    """
    if int(n_episodes) < 1:
        raise ValueError(f"n_episodes = {n_episodes!r} is outside the allowed range [1, inf)")
    own_env = env is None
    if own_env:
        env = make_env(env_id, env_kwargs)
    try:
        t0 = time.perf_counter()
        eps = [rollout(policy, env, seed + i, record=record_first and i == 0)
               for i in range(int(n_episodes))]
        wall = time.perf_counter() - t0
    finally:
        if own_env:
            env.close()
    res = {k: _summary([e[k] for e in eps]) for k in METRIC_KEYS}
    res["success_rate"] = float(np.mean([e["success"] for e in eps]))
    res["terminated_rate"] = float(np.mean([e["terminated"] for e in eps]))
    res.update(env_id=env_id, n_episodes=int(n_episodes), seed=int(seed),
               env_kwargs=dict(env_kwargs or {}), settle_bound_deg=SETTLE_BOUND_DEG,
               wall_s=wall, episodes=eps)
    return res


class ActionReplay:
    """A 'policy' that plays stored action sequences, one per episode in order (the optimum's
    open-loop actions through the same evaluation loop, so its row has every metric)."""

    def __init__(self, sequences):
        self.sequences, self.episode, self.k = list(sequences), -1, 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self.episode, self.k = self.episode + 1, 0
        a = self.sequences[self.episode][self.k]
        self.k += 1
        return a, state
