"""Learning curves of a sweep: ``python -m studies.curves --sweep runs/sweep [--export]``.

Every trial's ``run.json`` (``agents.sweep``: ``SWEEP/runs/<algo>_<Task>_seed<S>/``) holds its
curve: the deterministic policy's mean cost on the first ``eval_episodes`` **validation** starts
(``agents.training.heldout_costs``) at every ``eval_freq`` env steps, with the learning time so
far (wall and CPU seconds, the held-out evaluations excluded). Per task and algorithm this module
draws the median over the training seeds and the band between the lowest and the highest seed,
against env steps and against learning CPU time (CPU time: the measure that other work on a
shared machine does not inflate), with the baselines' costs on the same validation starts as
horizontal lines (zero torque, SDRE with alpha = 0 and the task's yaml ``sdre_alpha`` when it
differs).

``--export`` (for the benchmark's committed runs, ``--sweep agents/pretrained/rerun/sweep``)
writes ``docs/figures/curves_<Task>.png`` and ``docs/data/curves/baselines.json`` (the baselines'
costs on the curves' validation starts); from these and the committed runs
``python docs/_scripts/curves.py`` writes the block ``benchmark-curves`` of ``docs/benchmark.md``
(per task and algorithm the final and the shipped policy's median cost, with the seeds' range
and the SDRE line, and links to the figures). Without ``--export`` the figures, the baselines
and per run a compact ``<algo>_<Task>_seed<S>.json`` (:data:`EXPORTED_FIELDS`) go to ``--out``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import tss_gym  # noqa: F401  (registers the IDs)
from agents.control.baselines import ZeroPolicy
from agents.rl.hyperparams import sdre_alpha_for
from agents.control.sdre.policy import SDREPolicy
from agents.evaluation.heldout import heldout_costs

ROOT = Path(__file__).resolve().parents[1]


def load_curves(sweep_dir) -> dict:
    """{(env_id, algo): [run.json dicts with a curve, ordered by seed]} of a sweep directory."""
    out: dict = {}
    for path in sorted(Path(sweep_dir).glob("runs/*/run.json")):
        info = json.loads(path.read_text())
        if info.get("curve"):
            out.setdefault((info["env_id"], info["algo"]), []).append(info)
    for runs in out.values():
        runs.sort(key=lambda r: int(r["seed"]))
    return out


def on_grid(runs: list[dict], x_key: str, grid: np.ndarray) -> np.ndarray:
    """(seeds, len(grid)) costs interpolated onto ``grid`` of ``x_key`` ('steps' or
    'learn_cpu_s'); NaN beyond a run's last point (no extrapolation)."""
    out = np.full((len(runs), len(grid)), np.nan)
    for i, r in enumerate(runs):
        x = np.array([p[x_key] for p in r["curve"]], dtype=float)
        y = np.array([p["cost"] for p in r["curve"]], dtype=float)
        inside = grid <= x[-1]
        out[i, inside] = np.interp(grid[inside], x, y)
    return out


def summary(runs: list[dict], x_key: str, n: int = 60):
    """(grid, median, low, high) over the seeds on a common grid of ``x_key``; the median where
    every seed has a value."""
    xmax = min(r["curve"][-1][x_key] for r in runs)
    grid = np.linspace(0.0, xmax, n)
    ys = on_grid(runs, x_key, grid)
    return grid, np.median(ys, axis=0), ys.min(axis=0), ys.max(axis=0)


def baseline_costs(env_id: str, n_episodes: int, env_kwargs=None) -> dict:
    """{label: mean cost} of the baselines on the curves' validation starts."""
    env = gym.make(env_id, **dict(env_kwargs or {}))
    out = {"zero torque": float(heldout_costs(ZeroPolicy(env), env_id, n_episodes,
                                              env_kwargs=env_kwargs).mean()),
           "SDRE (alpha=0)": float(heldout_costs(SDREPolicy(env), env_id, n_episodes,
                                                 env_kwargs=env_kwargs).mean())}
    alpha = sdre_alpha_for(env_id)
    if alpha:
        out[f"SDRE (alpha={alpha:.3g} 1/s)"] = float(heldout_costs(
            SDREPolicy(env, alpha=alpha), env_id, n_episodes, env_kwargs=env_kwargs).mean())
    env.close()
    return out


def plot_task(env_id: str, by_algo: dict, baselines: dict, path) -> None:
    """Two panels (env steps, learning CPU time): median and seed band per algorithm, baselines
    as horizontal lines; log cost axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for ax, (x_key, label, scale) in zip(axes, (("steps", "env steps (millions)", 1e-6),
                                                ("learn_cpu_s", "learning CPU time (s)", 1.0))):
        for algo, runs in sorted(by_algo.items()):
            g, med, lo, hi = summary(runs, x_key)
            line, = ax.plot(g * scale, med, label=f"{algo.upper()} median ({len(runs)} seeds)")
            ax.fill_between(g * scale, lo, hi, color=line.get_color(), alpha=0.2)
        for (name, cost), style in zip(baselines.items(), ("k:", "r--", "m-.")):
            ax.axhline(cost, color=style[0], linestyle=style[1:], label=name, lw=1)
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("validation cost (mean of the starts)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(env_id)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


#: The fields of a run's ``run.json`` that the curves and the compute table use; an exported
#: run (``docs/data/curves/<algo>_<Task>_seed<S>.json``) holds these and nothing else.
EXPORTED_FIELDS = ("env_id", "algo", "seed", "eval_episodes", "task_env_kwargs", "num_timesteps",
                   "wall_s", "cpu_s", "eval_cpu_s", "curve")


def export(sweep_dir, data_dir, fig_dir, with_runs: bool = True) -> list[Path]:
    """Write the baselines' costs on the curves' validation starts as ``data_dir/baselines.json``
    ({env_id: {label: mean cost}}), every task's figure as ``fig_dir/curves_<Task>.png`` and,
    ``with_runs``, every run's curve and compute record of ``sweep_dir`` as
    ``data_dir/<algo>_<Task>_seed<S>.json``; returns the files written."""
    curves = load_curves(sweep_dir)
    data_dir, fig_dir = Path(data_dir), Path(fig_dir)
    data_dir.mkdir(parents=True, exist_ok=True)
    fig_dir.mkdir(parents=True, exist_ok=True)
    written, baselines = [], {}
    for (env_id, algo), runs in sorted(curves.items()) if with_runs else ():
        for r in runs:
            path = data_dir / f"{algo}_{env_id.split('/')[-1]}_seed{int(r['seed'])}.json"
            path.write_text(json.dumps({k: r.get(k) for k in EXPORTED_FIELDS}, indent=1) + "\n")
            written.append(path)
    for env_id in sorted({e for e, _ in curves}):
        by_algo = {a: runs for (e, a), runs in curves.items() if e == env_id}
        first = next(iter(by_algo.values()))[0]
        baselines[env_id] = baseline_costs(env_id, int(first["eval_episodes"]),
                                           first.get("task_env_kwargs"))
        fig = fig_dir / f"curves_{env_id.split('/')[-1]}.png"
        plot_task(env_id, by_algo, baselines[env_id], fig)
        written.append(fig)
    path = data_dir / "baselines.json"
    path.write_text(json.dumps(baselines, indent=1) + "\n")
    return written + [path]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", default="runs/sweep", help="sweep directory (agents.sweep --out)")
    ap.add_argument("--out", default="results/curves",
                    help="folder of the data and figures without --export")
    ap.add_argument("--export", action="store_true",
                    help="the baselines into docs/data/curves/, the figures into docs/figures/ "
                         "(the runs' data: the committed sweep itself)")
    args = ap.parse_args(argv)
    if not load_curves(args.sweep):
        ap.error(f"--sweep {args.sweep}: no finished run with a curve (runs/*/run.json)")
    if args.export:
        data_dir, fig_dir = ROOT / "docs" / "data" / "curves", ROOT / "docs" / "figures"
    else:
        data_dir = fig_dir = Path(args.out)
    written = export(args.sweep, data_dir, fig_dir, with_runs=not args.export)
    print(f"wrote {len(written)} files into {data_dir} and {fig_dir}"
          + ("; python docs/_scripts/curves.py rewrites docs/benchmark.md" if args.export else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
