"""Robustness to model mismatch and to the realism options: where does learning overtake SDRE?

``python -m studies.robustness [--tasks Libration-A-v0 ClimberTransfer-A-v0] [--episodes 20]
[--out results/robustness] [--docs]`` scores, on the first ``--episodes`` test starts
(:data:`agents.seeds.TEST`), each task's policies

- ``SDRE (nominal model)``: :class:`~agents.policy.SDREPolicy` believing the env's nominal
  parameters (what a deployed controller knows);
- ``SDRE (true model)``: the oracle, rebuilt at each episode's start from the episode's truth
  (``env.unwrapped.params``);
- ``PPO``: the shipped agent ``agents/pretrained/ppo_<Task>.zip`` (trained on the nominal task);
- ``PPO (robust-trained)``: ``agents/pretrained/ppo_Robust<Task>.zip``, trained on the task's
  robust variant ``tss_gym/Robust<Task>`` (truth drawn per reset, noise, delay, lag, disturbance)

on two kinds of condition:

1. **model mismatch** (no sensing option): the truth is the nominal model with one parameter
   scaled by a factor (:data:`MISMATCH`), the same at every reset; SDRE keeps the nominal belief;
2. **realism options**: the nominal task, each option of the robust variant alone
   (``tss_gym.ROBUST_OPTIONS``, ``tss_gym.ROBUST_OBS_NOISE``), and the full robust variant.

Each cell: the mean cost (minus the return) with its 95% bootstrap interval over the episodes,
and the episodes that ended early. The **break-even** of an axis: on each side of the nominal
model, the first factor (outwards from 1) at which a learned agent's mean cost is at or below
SDRE's with the nominal model ("none in the grid" otherwise), unless an agent is there already
without mismatch.
The rows go to ``results/robustness/robustness.json`` with the figure; ``--docs`` also writes
them to ``docs/data/robustness.json`` and the figure to ``docs/figures/robustness.png``, from
which ``python docs/_scripts/robustness.py`` writes the tables into ``docs/robustness.md``.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import tss_gym
from agents.evaluation.loading import load_agent
from agents.evaluation.rollout import rollout
from agents.pretrained import PRETRAINED
from agents.control.sdre.policy import SDREPolicy
from agents.evaluation.seeds import TEST
from agents.evaluation.stats import stratified_bootstrap

DEFAULT_TASKS = ("Libration-A-v0", "ClimberTransfer-A-v0")
#: Parameter -> factors of the true value over the nominal one (1 = no mismatch).
MISMATCH = {"m_B": (0.5, 1.0, 2.0, 3.0, 5.0),
            "m_D": (0.7, 1.0, 1.3),
            "tether_length": (0.8, 1.0, 1.2)}
ROOT = Path(__file__).resolve().parents[1]
DATA = Path("docs") / "data" / "robustness.json"  # relative to the repository


class OracleSDRE:
    """SDRE that knows each episode's true parameters: rebuilt at every episode start from
    ``env.unwrapped.params`` (the truth the env drew at its reset), SB3 ``predict`` signature."""

    def __init__(self, env, alpha: float = 0.0):
        self.env, self.alpha, self.policy = env, float(alpha), None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if self.policy is None or (episode_start is not None and np.any(episode_start)):
            self.policy = SDREPolicy(self.env, alpha=self.alpha,
                                     params=self.env.unwrapped.params)
        return self.policy.predict(observation, state, None, deterministic)


def _truth_kwargs(env_id: str, name: str, factor: float) -> dict:
    nominal = gym.make(env_id).unwrapped.nominal_params
    truth = nominal.replace(**{name: getattr(nominal, name) * float(factor)})
    return {"randomize": lambda rng, _t=truth: _t}


def conditions(task: str) -> list[tuple[str, str, dict]]:
    """(axis, label, gym.make kwargs) of every condition of ``task`` ('Libration-A-v0')."""
    env_id = f"tss_gym/{task}"
    out = []
    for name, factors in MISMATCH.items():
        for f in factors:
            out.append((name, f"{f:g}", {} if f == 1.0 else _truth_kwargs(env_id, name, f)))
    robust = tss_gym.robust_kwargs(task.rsplit("-", 2)[0])
    out.append(("realism", "nominal", {}))
    for key in robust:
        if key == "disturbance_tau":  # goes with disturbance_std
            continue
        kw = {key: robust[key]}
        if key == "disturbance_std":
            kw["disturbance_tau"] = robust["disturbance_tau"]
        out.append(("realism", key, kw))
    out.append(("realism", "robust variant (all)", dict(robust)))
    return out


def policies(env, task: str) -> list[tuple[str, object]]:
    """The compared policies of ``task`` that exist (a missing agent file is reported, not
    skipped silently)."""
    out = [("SDRE (nominal model)", SDREPolicy(env)), ("SDRE (true model)", OracleSDRE(env))]
    for label, name in (("PPO", f"ppo_{task}.zip"),
                        ("PPO (robust-trained)", f"ppo_Robust{task}.zip")):
        path = PRETRAINED / name
        if not path.exists():
            raise FileNotFoundError(f"{path}: the {label} agent of {task} is not committed "
                                    f"(train it with train.py, see docs/robustness.md)")
        out.append((label, load_agent(str(path))))
    return out


def _cell(costs, terminated) -> dict:
    c = np.asarray(costs, dtype=float)
    mean, lo, hi = stratified_bootstrap({"t": c}, lambda s: float(np.mean(s["t"])))
    return {"mean": mean, "low": lo, "high": hi, "ended_early": int(np.sum(terminated)),
            "episodes": len(c), "costs": c.tolist()}


class LastInfo(gym.Wrapper):
    """Keeps the last step's info (the termination reason)."""

    def step(self, action):
        out = self.env.step(action)
        self.last_info = out[4]
        return out


def evaluate_task(task: str, n_episodes: int, verbose: bool = True, env_kwargs=None,
                  policies_fn=None) -> list[dict]:
    """Rows ``{task, axis, condition, policy, mean, low, high, ended_early, episodes, costs}``;
    ``env_kwargs`` under every condition's (e.g. a shorter ``episode_steps``), ``policies_fn(env,
    task)`` instead of :func:`policies`."""
    env_id = f"tss_gym/{task}"
    rows = []
    for axis, label, kw in conditions(task):
        env = LastInfo(gym.make(env_id, **{**dict(env_kwargs or {}), **kw}))
        for name, policy in (policies_fn or policies)(env, task):
            eps, reasons = [], collections.Counter()
            for i in range(int(n_episodes)):
                eps.append(rollout(policy, env, TEST.start + i))
                if eps[-1]["terminated"]:
                    reasons[env.last_info.get("termination") or "?"] += 1
            cell = _cell([e["cost"] for e in eps], [e["terminated"] for e in eps])
            rows.append({"task": task, "axis": axis, "condition": label, "policy": name, **cell,
                         "terminations": dict(reasons)})
            if verbose:
                print(f"{task:22s} {axis:14s} {label:22s} {name:22s} "
                      f"{cell['mean']:10.4g} [{cell['low']:.4g}, {cell['high']:.4g}]", flush=True)
        env.close()
    return rows


def plot(rows: list[dict], path) -> None:
    """Cost against the climber-mass factor per task, one line per policy (log scale)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.6), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        for name in dict.fromkeys(r["policy"] for r in rows):
            sel = [r for r in rows if r["task"] == task and r["axis"] == "m_B"
                   and r["policy"] == name]
            f = [float(r["condition"]) for r in sel]
            m = np.array([r["mean"] for r in sel])
            err = np.array([[r["mean"] - r["low"] for r in sel], [r["high"] - r["mean"] for r in sel]])
            ax.errorbar(f, m, yerr=err, marker="o", capsize=3, label=name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("true climber mass / nominal")
        ax.set_ylabel("cost (mean, 95% CI)")
        ax.set_title(task)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_docs_data(rows: list[dict], root=ROOT) -> Path:
    """``docs/data/robustness.json`` (the rows) and the figure ``docs/figures/robustness.png``
    under ``root``; ``python docs/_scripts/robustness.py`` writes the page from them."""
    root = Path(root)
    png = root / "docs" / "figures" / "robustness.png"
    png.parent.mkdir(parents=True, exist_ok=True)
    plot(rows, png)
    data = root / DATA
    data.parent.mkdir(parents=True, exist_ok=True)
    data.write_text(json.dumps(rows, indent=1))
    return data


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    ap.add_argument("--episodes", type=int, default=20, help="test starts per cell (default 20)")
    ap.add_argument("--out", default="results/robustness")
    ap.add_argument("--docs", action="store_true",
                    help="write docs/data/robustness.json and docs/figures/robustness.png")
    ap.add_argument("--from-json", metavar="FILE",
                    help="redraw the figure (and with --docs rewrite the data) from an earlier "
                         "run's robustness.json")
    args = ap.parse_args(argv)
    if args.episodes < 2:
        ap.error(f"--episodes = {args.episodes} is outside the allowed range [2, inf)")
    if args.from_json:
        rows = json.loads(Path(args.from_json).read_text())
        args.episodes = rows[0]["episodes"]
    else:
        rows = []
        for task in args.tasks:
            rows += evaluate_task(task, args.episodes)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "robustness.json").write_text(json.dumps(rows, indent=1))
    plot(rows, out / "robustness.png")
    print(f"{len(rows)} cells of {args.episodes} episodes: {out / 'robustness.json'}, "
          f"{out / 'robustness.png'}")
    if args.docs:
        print(f"wrote {write_docs_data(rows)} and docs/figures/robustness.png; "
              "python docs/_scripts/robustness.py rewrites docs/robustness.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
