"""Robustness to model mismatch and to the realism options: where does learning overtake SDRE?

``python -m agents.robustness [--tasks Libration-A-v0 ClimberTransfer-A-v0] [--episodes 20]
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
``--docs`` writes the tables into ``docs/robustness.md`` and its figure
``docs/figures/robustness.png``.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import numpy as np

from .evaluate import load_agent, rollout
from .policy import SDREPolicy
from .seeds import TEST
from .stats import stratified_bootstrap

DEFAULT_TASKS = ("Libration-A-v0", "ClimberTransfer-A-v0")
#: Parameter -> factors of the true value over the nominal one (1 = no mismatch).
MISMATCH = {"m_B": (0.5, 1.0, 2.0, 3.0, 5.0),
            "m_D": (0.7, 1.0, 1.3),
            "tether_length": (0.8, 1.0, 1.2)}
PRETRAINED = Path(__file__).with_name("pretrained")
COMMAND = "python -m agents.robustness --docs"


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
    import gymnasium as gym
    nominal = gym.make(env_id).unwrapped.nominal_params
    truth = nominal.replace(**{name: getattr(nominal, name) * float(factor)})
    return {"randomize": lambda rng, _t=truth: _t}


def conditions(task: str) -> list[tuple[str, str, dict]]:
    """(axis, label, gym.make kwargs) of every condition of ``task`` ('Libration-A-v0')."""
    import tss_gym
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


def evaluate_task(task: str, n_episodes: int, verbose: bool = True, env_kwargs=None,
                  policies_fn=None) -> list[dict]:
    """Rows ``{task, axis, condition, policy, mean, low, high, ended_early, episodes, costs}``;
    ``env_kwargs`` under every condition's (e.g. a shorter ``episode_steps``), ``policies_fn(env,
    task)`` instead of :func:`policies`."""
    import gymnasium as gym
    import tss_gym  # noqa: F401

    class LastInfo(gym.Wrapper):
        """Keeps the last step's info (the termination reason)."""

        def step(self, action):
            out = self.env.step(action)
            self.last_info = out[4]
            return out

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


def break_even(rows: list[dict]) -> dict:
    """{(task, axis): text}: per side of the nominal model (factors below 1, above 1), walking
    outwards from 1, the first factor at which a learned agent's mean cost is at or below SDRE's
    with the nominal model; or that a learned agent is already there without mismatch."""
    agents = ("PPO", "PPO (robust-trained)")
    out = {}
    for (task, axis) in sorted({(r["task"], r["axis"]) for r in rows if r["axis"] != "realism"}):
        cells = {(r["condition"], r["policy"]): r["mean"] for r in rows
                 if r["task"] == task and r["axis"] == axis}

        def winner(f):
            sdre = cells.get((f"{f:g}", "SDRE (nominal model)"))
            for agent in agents:
                c = cells.get((f"{f:g}", agent))
                if sdre is not None and c is not None and c <= sdre:
                    return agent
            return None

        factors = MISMATCH[axis]
        if 1.0 in factors and winner(1.0):
            out[(task, axis)] = f"{winner(1.0)} at or below SDRE already without mismatch"
            continue
        parts = []
        for side, fs in (("below", sorted((f for f in factors if f < 1), reverse=True)),
                         ("above", sorted(f for f in factors if f > 1))):
            if not fs:
                continue
            hit = next(((f, winner(f)) for f in fs if winner(f)), None)
            parts.append(f"x{hit[0]:g} ({hit[1]})" if hit else
                         f"none {side} 1 in the grid ({', '.join(f'x{f:g}' for f in fs)})")
        out[(task, axis)] = "; ".join(parts)
    return out


def degradation(rows: list[dict], names: list[str]) -> list[str]:
    """Markdown lines: per task, every condition's mean cost over the same policy's without
    mismatch or option (the nominal model's); how much each policy loses, whatever its level."""
    lines = []
    for task in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == task]
        base = {r["policy"]: r["mean"] for r in mine
                if r["axis"] == "realism" and r["condition"] == "nominal"}
        if not base:
            continue
        lines += [f"**{task}: cost relative to the same policy on the nominal task**", "",
                  "| condition | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
        for axis, cond in dict.fromkeys((r["axis"], r["condition"]) for r in mine):
            if (axis == "realism" and cond == "nominal") or (axis != "realism" and cond == "1"):
                continue
            cells = []
            for n in names:
                m = [r["mean"] for r in mine if r["axis"] == axis and r["condition"] == cond
                     and r["policy"] == n]
                cells.append(f"{m[0] / base[n]:.2f}x" if m and base.get(n) else "")
            label = cond if axis == "realism" else f"{axis} x {cond}"
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def findings(rows: list[dict]) -> list[str]:
    """Markdown bullet lines read off the table: per task the best policy on the nominal task,
    the realism option that costs SDRE (nominal model) the most and what it costs PPO, and the
    full robust variant's SDRE / PPO cost ratio."""
    out = []
    for task in dict.fromkeys(r["task"] for r in rows):
        cell = {(r["axis"], r["condition"], r["policy"]): r["mean"] for r in rows
                if r["task"] == task}
        nom = {p: c for (a, k, p), c in cell.items() if a == "realism" and k == "nominal"}
        if not nom or "SDRE (nominal model)" not in nom:
            continue
        best = min(nom, key=nom.get)
        out.append(f"- {task}: on the nominal task {best} has the lowest mean cost "
                   f"({nom[best]:.4g} against SDRE's {nom['SDRE (nominal model)']:.4g}).")
        opts = [k for (a, k, p) in cell if a == "realism" and p == "SDRE (nominal model)"
                and k not in ("nominal", "robust variant (all)")]
        if opts and "PPO" in nom:
            worst = max(opts, key=lambda k: cell[("realism", k, "SDRE (nominal model)")])
            r_s = cell[("realism", worst, "SDRE (nominal model)")] / nom["SDRE (nominal model)"]
            r_p = cell[("realism", worst, "PPO")] / nom["PPO"]
            out.append(f"  The option that costs SDRE the most is `{worst}`: x{r_s:.2f} for "
                       f"SDRE (nominal model), x{r_p:.2f} for PPO.")
        full = ("realism", "robust variant (all)")
        if (*full, "PPO") in cell and (*full, "SDRE (nominal model)") in cell:
            out.append(f"  On the full robust variant SDRE (nominal model) costs "
                       f"{cell[(*full, 'SDRE (nominal model)')]:.4g}, PPO "
                       f"{cell[(*full, 'PPO')]:.4g} (ratio "
                       f"{cell[(*full, 'SDRE (nominal model)')] / cell[(*full, 'PPO')]:.2f}).")
    return out


def markdown(rows: list[dict], n_episodes: int) -> str:
    """The generated tables: per task and axis, conditions x policies."""
    names = list(dict.fromkeys(r["policy"] for r in rows))
    lines = [f"Mean cost (minus the return) over the first {n_episodes} test starts "
             f"(reset seeds {TEST.start:,}..), 95% bootstrap interval in brackets; "
             "`(k ended)`: episodes that ended early. Generated by "
             f"`{COMMAND}`.", ""]
    lines += ["**Findings** (read off the tables below by the same command):", ""]
    lines += findings(rows) + [""]
    for task in dict.fromkeys(r["task"] for r in rows):
        for axis in dict.fromkeys(r["axis"] for r in rows if r["task"] == task):
            head = "truth / nominal" if axis != "realism" else "condition"
            lines += [f"**{task}, {axis}**", "",
                      f"| {head} | " + " | ".join(names) + " |",
                      "|---|" + "---:|" * len(names)]
            for cond in dict.fromkeys(r["condition"] for r in rows
                                      if r["task"] == task and r["axis"] == axis):
                cells = []
                for n in names:
                    (r,) = [r for r in rows if r["task"] == task and r["axis"] == axis
                            and r["condition"] == cond and r["policy"] == n]
                    why = ", ".join(f"{k} {v}" for k, v in sorted(r.get("terminations", {}).items()))
                    ended = (f" ({r['ended_early']} ended{': ' + why if why else ''})"
                             if r["ended_early"] else "")
                    cells.append(f"{r['mean']:.4g} [{r['low']:.4g}, {r['high']:.4g}]{ended}")
                label = f"{axis} x {cond}" if axis != "realism" else cond
                lines.append(f"| {label} | " + " | ".join(cells) + " |")
            lines.append("")
    lines += degradation(rows, names)
    lines += ["**Break-even** (per side of the nominal model, the first factor outwards from 1 at "
              "which a learned agent's mean cost is at or below SDRE's with the nominal model):", ""]
    for (task, axis), text in break_even(rows).items():
        lines.append(f"- {task}, {axis}: {text}")
    return "\n".join(lines) + "\n"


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


def write_docs(rows: list[dict], n_episodes: int) -> None:
    """The block ``robustness`` of ``docs/robustness.md`` and its figure."""
    from tss_gym.readme_blocks import DOCS as DOCS_DIR, update_doc
    png = DOCS_DIR / "figures" / "robustness.png"
    png.parent.mkdir(exist_ok=True)
    plot(rows, png)
    body = (markdown(rows, n_episodes)
            + "\n![cost against the climber-mass mismatch](figures/robustness.png)\n")
    update_doc("robustness.md", "robustness", body)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    ap.add_argument("--episodes", type=int, default=20, help="test starts per cell (default 20)")
    ap.add_argument("--out", default="results/robustness")
    ap.add_argument("--docs", action="store_true", help="write the block of docs/robustness.md")
    ap.add_argument("--from-json", metavar="FILE",
                    help="re-render the tables and figure from an earlier run's robustness.json")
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
    (out / "robustness.md").write_text(markdown(rows, args.episodes))
    plot(rows, out / "robustness.png")
    print(markdown(rows, args.episodes))
    if args.docs:
        write_docs(rows, args.episodes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
