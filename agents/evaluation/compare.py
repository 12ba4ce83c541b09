"""Several policies on the same held-out starts: the results, a JSON record (traces left out),
the text table and the plot of held-out case 0 (``OUT/<stem>.json``, ``.md``, ``.png``)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .envs import task_name
from .optimum import add_optimal_row
from .rollout import EVAL_SEED, evaluate_policy_on
from .table import markdown_table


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


def compare(policies: list[tuple[str, object]], env_id: str, out_dir, n_episodes: int = 20,
            seed: int = EVAL_SEED, env_kwargs=None, stem: str | None = None, verbose=True,
            optimal_episodes: int = 0, episodes_for: dict | None = None,
            command: str | None = None):
    """Evaluate every (label, policy) on the same held-out cases; write .md, .json, .png.
    ``optimal_episodes`` > 0: add the optimum's row and the gap column (``add_optimal_row``) on
    the first that many episodes. ``episodes_for``: {label: n} for policies evaluated on the
    first n episodes only (slow ones, e.g. MPC; each row states its episode count). ``command``:
    the command line that asked for it, recorded in the JSON."""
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
    record = {"env_id": env_id} if command is None else {"env_id": env_id, "command": command}
    write_json(out_dir / f"{stem}.json", {**record, "results": [
        {"policy": lab, **{k: v for k, v in r.items() if k != "episodes"},
         "episodes": [{k: v for k, v in e.items() if k != "trace"} for e in r["episodes"]]}
        for lab, r in results]})  # traces only in the plot: keeps the file small
    return results, table, png
