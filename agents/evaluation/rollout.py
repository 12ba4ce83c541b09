"""Score any controller with a ``predict`` method on a tss-gym task, against SDRE and zero torque.

Three lines benchmark your own controller::

    import gymnasium as gym, tss_gym
    from agents.evaluate import evaluate_policy_on
    print(evaluate_policy_on(my_controller, "tss_gym/Libration-A-v0"))

``my_controller.predict(obs, state=None, episode_start=None, deterministic=True)`` must return
``(action, state)`` like a Stable-Baselines3 model.

Held-out initial states
    Episode ``i`` (``i = 0 .. n_episodes-1``) starts from ``env.reset(seed=seed + i)`` with
    ``seed = EVAL_SEED``, the first seed of the protocol's test range (``agents.seeds.TEST``),
    by default. Training resets only from training seeds (``agents.seeds.TRAINING``, enforced in
    ``agents.training.train``) and the periodic evaluation during training uses validation
    seeds, so these initial states are draws that training and every choice never saw. Same policy + same seeds -> identical numbers (nothing else
    is random: the policies act with ``deterministic=True``).

Metrics (per episode, then mean / std / min / max over episodes)
    ``cost``         the episode's shared quadratic cost = minus its return (the env's reward is
                     minus the trapezoid integral of the running cost in scaled time, see
                     ``tss_gym/envs/core.py``); lower is better.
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

Command line::

    python -m agents.evaluate --env tss_gym/Libration-A-v0 \
        --agents agents/pretrained/ppo_Libration-A-v0.zip agents/pretrained/sac_Libration-A-v0.zip \
        --sdre --zero --episodes 20 --out results/eval [--docs]

writes ``OUT/<task>.md`` (markdown table), ``OUT/<task>.json`` and ``OUT/<task>.png`` (libration
angles and torques of every policy on held-out case 0); ``--docs`` (alias ``--readme``) also puts
the table (and a link to the plot) into ``docs/agents.md``'s ``agents`` block, and rebuilds the
README's headline ``results`` block from every ``OUT/<task>.json``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from tss_gym.readme_blocks import README, doc_path, read_block, relative_link, replace_block

from .seeds import TEST as _TEST_SEEDS

EVAL_SEED = _TEST_SEEDS.start  #: first held-out (test) reset seed
SETTLE_BOUND_DEG = 0.5
MNM = 1e6  # N*m per MN*m

METRIC_KEYS = ("cost", "settle_orbits", "peak_torque", "effort", "final_angle_deg")


# ----------------------------------------------------------------------------- env helpers
def make_env(env_id: str, env_kwargs: dict | None = None):
    import gymnasium as gym
    try:
        import tss_gym  # noqa: F401  (registers the tss_gym/... IDs)
    except Exception:
        pass
    return gym.make(env_id, **(env_kwargs or {}))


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


# ----------------------------------------------------------------------------- rollouts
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


# ----------------------------------------------------------------------------- policies
def saved_class_module(path) -> str:
    """The module of the policy class an SB3 zip was saved with (e.g. ``sb3_contrib.tqc.policies``),
    from its ``data`` entry; '' if the zip does not say."""
    import json
    import zipfile
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        return str(data.get("policy_class", {}).get("__module__", ""))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return ""


def load_agent(path: str, env=None):
    """Load an SB3 zip: an sb3-contrib class (TQC, CrossQ) where the zip's policy class comes from
    one, else PPO or SAC, read from the file name (ppo_/sac_...) or tried."""
    from stable_baselines3 import PPO, SAC
    module = saved_class_module(path)
    if module.startswith("sb3_contrib."):
        from agents.training import algo_class
        name = {"tqc": "TQC", "crossq": "CrossQ"}.get(module.split(".")[1], module)
        return algo_class("sac", name).load(path, device="cpu")  # raises for another class
    name = Path(path).name.lower()
    order = [SAC, PPO] if name.startswith("sac") else [PPO, SAC]
    err = None
    for cls in order:
        try:
            return cls.load(path, device="cpu")
        except Exception as e:  # wrong class for this file
            err = e
    raise ValueError(f"could not load {path} as PPO or SAC: {err}")


def sdre_alpha_for(env_id: str) -> float:
    """The SDRE alpha that ``agents/hyperparams.yaml`` sets for this task (0 if none)."""
    try:
        from agents.training import load_hyperparams_file, task_entry
        return float(task_entry(load_hyperparams_file(), env_id).get("sdre_alpha", 0.0))
    except Exception:
        return 0.0


def reference_policies(env_id: str, env_kwargs=None, sdre=True, zero=True, alpha=None):
    """[(label, policy)] for SDRE (if available) and zero torque on this task."""
    from agents.baselines import ZeroPolicy, make_sdre
    out = []
    env = make_env(env_id, env_kwargs)
    if sdre:
        alphas = [sdre_alpha_for(env_id)] if alpha is None else list(np.atleast_1d(alpha))
        w = getattr(getattr(env.unwrapped, "params", None), "orbit_rate", None)
        for a in alphas:
            a = float(a)
            lab = f"{a / w:.3g} omega0" if (w and a) else f"{a:g}"
            out.append((f"SDRE (alpha={lab})", make_sdre(env, alpha=a)))
    if zero:
        out.append(("zero torque", ZeroPolicy(env)))
    return out


# ----------------------------------------------------------------------------- reporting
def _fmt(x, nd=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "never"
    if abs(x) >= 1e4 or (0 < abs(x) < 1e-3):
        return f"{x:.3e}"
    return f"{x:.{nd}g}" if abs(x) >= 1 else f"{x:.{nd}f}"


def markdown_table(results: list[tuple[str, dict]]) -> str:
    """Markdown table of [(label, evaluate_policy_on result)]."""
    gap = any("gap" in r for _, r in results)
    lines = ["| policy | cost mean | cost std | cost median | settled | settle (orbits, median) | "
             "final max abs theta (deg, median) | peak torque (MN*m, max) | "
             "effort ((MN*m)^2*orbit, mean) | terminated |" + (" gap to optimal (mean) |" if gap else ""),
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |" + (" ---: |" if gap else "")]
    for label, r in results:
        fewer = r.get("n_episodes") != results[0][1].get("n_episodes") and "optimal" not in r
        label = f"{label} (first {r['n_episodes']} episodes)" if fewer else label
        lines.append(
            f"| {label} | {_fmt(r['cost']['mean'], 4)} | {_fmt(r['cost']['std'], 3)} | "
            f"{_fmt(r['cost']['median'], 3)} | {r['success_rate']:.0%} | "
            f"{_fmt(r['settle_orbits']['median'])} | {_fmt(r['final_angle_deg']['median'])} | "
            f"{_fmt(r['peak_torque']['max'])} | {_fmt(r['effort']['mean'])} | "
            f"{r['terminated_rate']:.0%} |" + (f" {_gap_text(r)} |" if gap else ""))
    first = results[0][1] if results else {}
    lines.append("")
    lines.append(f"{first.get('n_episodes', '?')} held-out episodes (reset seeds "
                 f"{first.get('seed', '?')}..{first.get('seed', 0) + first.get('n_episodes', 1) - 1})"
                 f", env kwargs {first.get('env_kwargs', {}) or 'default'}; settled = every "
                 f"libration angle within {SETTLE_BOUND_DEG} deg of the reference to the end of the "
                 "episode, not terminated.")
    for label, r in results:
        if hasattr(r, "get") and r.get("mpc_stats"):
            lines.append(f"{label}: IPOPT failures and fallbacks {r['mpc_stats']}.")
    opt = next((r for _, r in results if "optimal" in r), None)
    if opt is not None:
        o = opt["optimal"]
        lines.append(f"Optimal: the open-loop optimum of each episode with perfect knowledge "
                     f"(`agents.optimal.solve_optimal`: multiple shooting, IPOPT), a bound for every "
                     f"feedback policy up to local optimality; computed on the first {o['episodes']} "
                     f"episode(s); gap = (cost - optimal) / optimal, mean over those episodes; "
                     f"IPOPT not better than its warm start (best rollout kept): {o['fallbacks']}; "
                     f"solve time {o['solve_s_mean']:.1f} s per episode (mean).")
    return "\n".join(lines)


def _gap_text(r) -> str:
    g = r.get("gap")
    if g is None:
        return "n/a"
    return f"{100 * g['mean']:.2f}%"


class _ActionReplay:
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


def optimal_results(env_id: str, n_episodes: int, seed: int = EVAL_SEED, env_kwargs=None,
                    verbose: bool = True) -> list:
    """``solve_optimal`` on the held-out starts ``seed .. seed + n_episodes - 1``."""
    from agents.optimal import solve_optimal
    env = make_env(env_id, env_kwargs)
    out = []
    try:
        for i in range(int(n_episodes)):
            r = solve_optimal(env, seed=seed + i)
            if verbose:
                print(f"  optimal seed {seed + i}: cost {r.cost:.6g} ({r.status}, warm start "
                      f"{r.warm_start} {r.candidates[r.warm_start]:.6g}, {r.solve_time:.1f} s)",
                      flush=True)
            out.append(r)
    finally:
        env.close()
    return out


def add_optimal_row(results: list, env_id: str, n_episodes: int, seed: int = EVAL_SEED,
                    env_kwargs=None, verbose: bool = True) -> list:
    """Append the row "optimal (open loop, full knowledge)" (its actions replayed through the same
    evaluation) and give every row ``gap``: the summary of ``(cost - optimal) / optimal`` over the
    first ``n_episodes`` held-out episodes."""
    opt = optimal_results(env_id, n_episodes, seed, env_kwargs, verbose)
    row = evaluate_policy_on(_ActionReplay([r.actions for r in opt]), env_id, len(opt), seed,
                             env_kwargs, record_first=True)
    replayed = np.array([e["cost"] for e in row["episodes"]])
    costs = np.array([r.cost for r in opt])
    if not np.allclose(replayed, costs, rtol=1e-6, atol=0.0):
        raise RuntimeError(f"the optimum's replay differs from its cost: {replayed} vs {costs}")
    row["optimal"] = {"episodes": len(opt), "fallbacks": int(sum(r.fallback for r in opt)),
                      "solve_s_mean": float(np.mean([r.solve_time for r in opt])),
                      "status": [r.status for r in opt], "warm_start": [r.warm_start for r in opt]}
    results = list(results) + [("optimal (open loop, full knowledge)", row)]
    for _, r in results:
        c = np.array([e["cost"] for e in r["episodes"][:len(opt)]])
        if len(c) == len(opt):
            r["gap"] = _summary((c - costs) / costs)
    return results


def _json_safe(o):
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, dict):
        return {k: _json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_json_safe(v) for v in o]
    if isinstance(o, (np.floating, np.integer)):
        return _json_safe(o.item())
    if isinstance(o, np.ndarray):
        return _json_safe(o.tolist())
    return o


def write_json(path, obj):
    Path(path).write_text(json.dumps(_json_safe(obj), indent=1))


def plot_traces(results: list[tuple[str, dict]], path, title: str = ""):
    """Libration angles (deg) and torques (MN*m) vs time (orbits), one held-out case."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for label, r in results:
        tr = r["episodes"][0].get("trace")
        if not tr or not tr["t_orbits"]:
            continue
        t = np.asarray(tr["t_orbits"])
        th = np.asarray(tr["theta_deg"])
        tq = np.asarray(tr["torque_MNm"])
        style = ({"color": "0.55", "ls": "--", "lw": 0.9, "zorder": 1} if "zero" in label
                 else {"lw": 1.1, "alpha": 0.9, "zorder": 2})
        for k in range(2):
            axes[0, k].plot(t, th[:, k], label=label, **style)
            if tq.size:
                axes[1, k].step(t[1:], tq[:, k], where="pre", label=label, **style)
    for k in range(2):
        axes[0, k].set_ylabel(f"theta{k + 1} (deg)")
        axes[1, k].set_ylabel(f"Q_theta{k + 1} (MN*m)")
        axes[1, k].set_xlabel("time (orbits)")
        axes[0, k].grid(alpha=0.3)
        axes[1, k].grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    seed = results[0][1]["episodes"][0]["seed"] if results else "?"
    fig.suptitle(f"{title} held-out case seed={seed}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def task_name(env_id: str) -> str:
    return env_id.split("/")[-1]


def compare(policies: list[tuple[str, object]], env_id: str, out_dir, n_episodes: int = 20,
            seed: int = EVAL_SEED, env_kwargs=None, stem: str | None = None, verbose=True,
            optimal_episodes: int = 0, episodes_for: dict | None = None):
    """Evaluate every (label, policy) on the same held-out cases; write .md, .json, .png.
    ``optimal_episodes`` > 0: add the optimum's row and the gap column (``add_optimal_row``) on
    the first that many episodes. ``episodes_for``: {label: n} for policies evaluated on the
    first n episodes only (slow ones, e.g. MPC; each row states its episode count)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = stem or task_name(env_id)
    results = []
    for label, pol in policies:
        n = min(int((episodes_for or {}).get(label, n_episodes)), int(n_episodes))
        if verbose:
            print(f"evaluating {label} on {env_id} ({n} episodes) ...", flush=True)
        res = evaluate_policy_on(pol, env_id, n, seed, env_kwargs, record_first=True)
        if isinstance(getattr(pol, "stats", None), dict):  # MPC: solver outcomes, counted
            res["mpc_stats"] = {k: int(v) for k, v in sorted(pol.stats.items())}
        results.append((label, res))
    if optimal_episodes:
        if verbose:
            print(f"solving the optimum on {env_id} ({optimal_episodes} episodes) ...", flush=True)
        results = add_optimal_row(results, env_id, min(int(optimal_episodes), int(n_episodes)),
                                  seed, env_kwargs, verbose)
    table = markdown_table(results)
    png = out_dir / f"{stem}.png"
    plot_traces(results, png, title=env_id)
    (out_dir / f"{stem}.md").write_text(f"### {env_id}\n\n{table}\n\n![{stem}]({png.name})\n")
    write_json(out_dir / f"{stem}.json", {"env_id": env_id, "results": [
        {"policy": lab, **{k: v for k, v in r.items() if k != "episodes"},
         "episodes": [{k: v for k, v in e.items() if k != "trace"} for e in r["episodes"]]}
        for lab, r in results]})  # traces only in the plot: keeps the file small
    return results, table, png


# ----------------------------------------------------------------------------- docs
AGENTS_PAGE = doc_path("agents.md")


def _put_in_agents_block(open_m: str, close_m: str, body: str, readme) -> None:
    """Replace ``open_m ... close_m`` inside the page's agents block by ``body`` (which carries
    the two markers), or append it at the block's end the first time."""
    p = Path(readme)
    text = p.read_text()
    block = read_block(text, "agents")
    if block is None:
        raise ValueError(f"{readme} lacks the <!-- BEGIN agents --> / <!-- END agents --> markers")
    if open_m in block and close_m in block:
        pre, r2 = block.split(open_m, 1)
        _, post = r2.split(close_m, 1)
        block = pre + body + post
    else:
        block = block.rstrip("\n") + "\n\n" + body + "\n"
    p.write_text(replace_block(text, "agents", block))


def update_readme(env_id: str, table: str, png_rel: str, command: str, readme=AGENTS_PAGE):
    """Put this task's generated table between ``<!-- table ID -->`` / ``<!-- /table ID -->``
    inside the agents block of ``readme`` (``docs/agents.md`` by default; appended at the block's
    end the first time). ``png_rel``: the plot's link, relative to that page."""
    open_m, close_m = f"<!-- table {env_id} -->", f"<!-- /table {env_id} -->"
    body = (f"{open_m}\n#### {env_id}\n\nGenerated by `{command}`.\n\n{table}\n\n"
            f"![{task_name(env_id)}]({png_rel})\n{close_m}")
    _put_in_agents_block(open_m, close_m, body, readme)


def shipped_table(root=None) -> str:
    """Markdown table of the shipped agents, from the JSON beside each zip."""
    root = Path(root) if root else Path(__file__).with_name("pretrained")
    rows = ["| agent | steps | complete | wall time (s) | seed | git commit | command |",
            "| --- | ---: | --- | ---: | ---: | --- | --- |"]
    for js in sorted(root.glob("*.json")):
        m = json.loads(js.read_text())
        cmds = m.get("command_history") or [m.get("command")]
        cmd = "<br>".join(f"`{c}`" for c in cmds if c)
        done = m.get("complete", m.get("num_timesteps", 0) >= m.get("timesteps", 0))
        rows.append(f"| `{js.with_suffix('.zip').name}` | {m.get('num_timesteps')} | "
                    f"{'yes' if done else 'no (stopped at the deadline)'} | "
                    f"{m.get('wall_s', 0):.0f} | {m.get('seed')} | "
                    f"{str(m.get('git_commit') or '?')[:12]} | {cmd} |")
    return "\n".join(rows)


def update_readme_shipped(command: str, readme=AGENTS_PAGE):
    open_m, close_m = "<!-- table shipped -->", "<!-- /table shipped -->"
    body = f"{open_m}\nGenerated by `{command}` from `agents/pretrained/*.json`.\n\n{shipped_table()}\n{close_m}"
    _put_in_agents_block(open_m, close_m, body, readme)


def _policy_column(label: str) -> str:
    """The headline table's column of a policy row label (``PPO``, ``SDRE (alpha=0)``, ...)."""
    return "SDRE" if label.startswith("SDRE") else label


def headline_table(out_dir) -> str:
    """One row per task evaluated in ``out_dir`` (its ``<task>.json`` files): mean and median
    episode cost of every policy, the task's best mean in bold, and where the evaluation has the
    open-loop optimum (on its first N episodes) each policy's mean gap to it on those episodes
    and the optimum in a column of its own (its mean is over fewer episodes: never bold)."""
    results = []
    for js in sorted(Path(out_dir).glob("*.json")):
        data = json.loads(js.read_text())
        if "env_id" in data and "results" in data:
            results.append(data)
    if not results:
        raise ValueError(f"no <task>.json evaluation files in {out_dir}")
    import tss_gym
    ids = list(tss_gym.ENV_IDS)
    results.sort(key=lambda d: ids.index(d["env_id"]) if d["env_id"] in ids else len(ids))
    cols, has_opt = [], False
    for data in results:
        for r in data["results"]:
            if "optimal" in r:
                has_opt = True
                continue
            c = _policy_column(r["policy"])
            if c not in cols:
                cols.append(c)
    order = {"PPO": 0, "SAC": 1, "SDRE": 8, "zero torque": 9}
    cols.sort(key=lambda c: order.get(c, 5))
    head = cols + (["optimum (first N episodes)"] if has_opt else [])
    rows = ["| task | " + " | ".join(head) + " |", "| --- |" + " ---: |" * len(head)]
    n_eps, n_opt = set(), set()
    for data in results:
        by = {_policy_column(r["policy"]): r for r in data["results"] if "optimal" not in r}
        opt = next((r for r in data["results"] if "optimal" in r), None)
        full = max(int(r["n_episodes"]) for r in by.values())
        best = min(float(r["cost"]["mean"]) for r in by.values() if int(r["n_episodes"]) == full)
        cells = []
        for c in cols:
            if c not in by:
                cells.append("")
                continue
            r = by[c]
            gap = f"+{100 * r['gap']['mean']:,.0f}%" if (opt is not None and "gap" in r) else ""
            if int(r["n_episodes"]) < full:  # a slow policy on the first episodes: its gap only
                cells.append(f"{gap} (N = {r['n_episodes']})" if gap else "")
                continue
            m, med = float(r["cost"]["mean"]), float(r["cost"]["median"])
            text = f"{m:,.0f} ({med:,.0f})"
            text = f"**{text}**" if m == best else text
            cells.append(f"{text}, {gap}" if gap else text)
            n_eps.add((r.get("n_episodes"), r.get("seed")))
        if has_opt:
            if opt is None:
                cells.append("")
            else:
                cells.append(f"{float(opt['cost']['mean']):,.0f} (N = {opt['n_episodes']})")
                n_opt.add(int(opt["n_episodes"]))
        rows.append(f"| `{data['env_id']}` | " + " | ".join(cells) + " |")
    eps = ", ".join(f"{n} held-out episodes (reset seeds {s}..{s + n - 1})" for n, s in sorted(n_eps))
    alphas = sorted({r["policy"] for d in results for r in d["results"] if r["policy"].startswith("SDRE")})
    gap = (" +x%: the policy's mean gap to the open-loop optimum with full knowledge "
           "((cost - optimal) / optimal, a bound for every feedback policy up to local optimality) "
           f"on the first N = {'/'.join(str(n) for n in sorted(n_opt))} episodes, where the "
           "optimum is computed; a policy evaluated on those episodes only (MPC: slow) shows "
           "its gap alone.") if n_opt else ""
    return ("\n".join(rows) + "\n\n" + f"Episode cost, mean (median), lower is better; "
            f"{eps}, the same for every policy; the best mean in bold.{gap} The SDRE column is "
            f"{' / '.join(f'`{a}`' for a in alphas)}.")


def update_results(out_dir, command: str, readme=README):
    """Rebuild the README's ``results`` block from the evaluations in ``out_dir``."""
    body = (f"Generated by `{command}` from `{os.path.relpath(Path(out_dir).resolve(), Path(readme).resolve().parent)}/*.json`"
            " (one command per task: [docs/agents.md](docs/agents.md)).\n\n" + headline_table(out_dir))
    p = Path(readme)
    p.write_text(replace_block(p.read_text(), "results", body))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, help="Gymnasium ID, e.g. tss_gym/Libration-A-v0")
    ap.add_argument("--agents", nargs="*", default=[], help="SB3 zip files (ppo_*/sac_*)")
    ap.add_argument("--sdre", action="store_true", help="include SDREPolicy")
    ap.add_argument("--alpha", type=float, nargs="+", default=None,
                    help="SDRE alpha(s), 1/s, one SDRE row each (default: agents/hyperparams."
                         "yaml's sdre_alpha, else 0)")
    ap.add_argument("--zero", action="store_true", help="include zero torque")
    ap.add_argument("--mpc", type=int, nargs="*", default=[], metavar="HORIZON",
                    help="MPCPolicy rows, one per horizon (control intervals); needs casadi")
    ap.add_argument("--mpc-episodes", type=int, default=None, metavar="N",
                    help="evaluate the MPC rows on the first N episodes only (default: all)")
    ap.add_argument("--optimal", type=int, default=0, metavar="N",
                    help="add the open-loop optimum (agents.optimal) on the first N episodes and "
                         "the gap-to-optimal column; needs casadi (slow: see docs/optimal.md)")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="first held-out reset seed")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default="results/eval")
    ap.add_argument("--docs", "--readme", dest="docs", action="store_true",
                    help="write the table into docs/agents.md and the README's headline results "
                         "(--readme: the same)")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = ap.parse_args(argv)
    import torch
    torch.set_num_threads(args.threads)
    from agents.training import parse_kv
    env_kwargs = parse_kv(args.env_kwargs)
    policies = []
    for path in args.agents:
        if not Path(path).exists():
            ap.error(f"--agents: {path} does not exist")
        policies.append((Path(path).stem.split("_")[0].upper(), load_agent(path)))
    policies += reference_policies(args.env, env_kwargs, sdre=args.sdre, zero=args.zero,
                                   alpha=args.alpha)
    if args.mpc:
        from agents.mpc import MPCPolicy
        menv = make_env(args.env, env_kwargs)
        a = sdre_alpha_for(args.env) if args.alpha is None else float(args.alpha[0])
        w = menv.unwrapped.params.orbit_rate
        for h in args.mpc:
            lab = f"{a / w:.3g} omega0" if a else "0"
            policies.append((f"MPC (horizon {h}, alpha={lab})", MPCPolicy(menv, horizon=h, alpha=a)))
    if not policies:
        ap.error("nothing to evaluate: give --agents and/or --sdre/--zero/--mpc")
    slow = ({lab: args.mpc_episodes for lab, _ in policies if lab.startswith("MPC")}
            if args.mpc_episodes else None)
    results, table, png = compare(policies, args.env, args.out, args.episodes, args.seed,
                                  env_kwargs, optimal_episodes=args.optimal, episodes_for=slow)
    for label, pol in policies:
        if hasattr(pol, "stats"):
            print(f"{label}: {dict(pol.stats)}, IPOPT {pol.solve_time:.1f} s")
    print(table)
    if args.docs:
        cmd = "python -m agents.evaluate " + " ".join(a for a in (argv if argv is not None
                                                                   else sys.argv[1:]))
        update_readme(args.env, table, relative_link(Path(png).resolve(), "agents.md"), cmd)
        update_readme_shipped("python -m agents.evaluate ... --docs")
        update_results(args.out, "python -m agents.evaluate ... --docs")
        print(f"docs/agents.md ({args.env}) and the README's results block updated")
    return results


if __name__ == "__main__":
    main()
