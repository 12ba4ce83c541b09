"""Learning curves of a sweep: ``python -m agents.curves --sweep runs/sweep [--docs]``.

Every trial's ``run.json`` (``agents.sweep``: ``SWEEP/runs/<algo>_<Task>_seed<S>/``) holds its
curve: the deterministic policy's mean cost on the first ``eval_episodes`` **validation** starts
(``agents.training.heldout_costs``) at every ``eval_freq`` env steps, with the learning time so
far (wall and CPU seconds, the held-out evaluations excluded). Per task and algorithm this module
draws the median over the training seeds and the band between the lowest and the highest seed,
against env steps and against learning CPU time (CPU time: the measure that other work on a
shared machine does not inflate), with the baselines' costs on the same validation starts as
horizontal lines (zero torque, SDRE with alpha = 0 and the task's yaml ``sdre_alpha`` when it
differs).

``--docs`` writes ``docs/figures/curves_<Task>.png`` and the block ``benchmark-curves`` of
``docs/benchmark.md`` (a table of the final median cost per task and algorithm, with the seeds
and the SDRE line, and links to the figures), and the block ``benchmark-compute``: the sweep's
measured training compute per task and algorithm (learning and held-out-evaluation wall and
CPU seconds from each ``run.json``) and its total in core-hours.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

COMMAND = "python -m agents.curves --sweep runs/sweep --docs"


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
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from .baselines import ZeroPolicy
    from .evaluate import sdre_alpha_for
    from .policy import SDREPolicy
    from .training import heldout_costs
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


def report(sweep_dir, fig_dir, link_prefix: str = "figures/") -> str:
    """Draw every task's figure into ``fig_dir``; the markdown table and links."""
    curves = load_curves(sweep_dir)
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    lines = ["Validation cost (mean of the curves' validation starts) at the end of training: "
             "median over the seeds [lowest, highest]; the baselines on the same starts. "
             f"Generated by `{COMMAND}` from the sweep's `run.json` files.", "",
             "| task | algo | seeds | env steps | learning CPU s (median) | final cost, median [min, max] "
             "| SDRE (alpha=0) | zero torque |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    figs = []
    for env_id in sorted({e for e, _ in curves}):
        by_algo = {a: runs for (e, a), runs in curves.items() if e == env_id}
        first = next(iter(by_algo.values()))[0]
        base = baseline_costs(env_id, int(first["eval_episodes"]), first.get("task_env_kwargs"))
        name = env_id.split("/")[-1]
        plot_task(env_id, by_algo, base, fig_dir / f"curves_{name}.png")
        figs.append(f"[{name}]({link_prefix}curves_{name}.png)")
        for algo, runs in sorted(by_algo.items()):
            final = np.array([r["curve"][-1]["cost"] for r in runs])
            cpu = np.median([r["curve"][-1]["learn_cpu_s"] for r in runs])
            lines.append(f"| {name} | {algo.upper()} | {len(runs)} | {runs[0]['curve'][-1]['steps']:,} "
                         f"| {cpu:.0f} | {np.median(final):.4g} [{final.min():.4g}, {final.max():.4g}] "
                         f"| {base['SDRE (alpha=0)']:.4g} | {base['zero torque']:.4g} |")
    lines += ["", "Figures (median and the band of the seeds against env steps and learning CPU "
              "time, baselines as lines): " + ", ".join(figs) + "."]
    return "\n".join(lines) + "\n"


def compute_table(sweep_dir) -> str:
    """The sweep's training compute: per (task, algo) the median learning wall / CPU seconds and
    held-out-evaluation seconds of its runs, and the CPU total over all of them."""
    curves = load_curves(sweep_dir)
    lines = [f"Measured training compute of the sweep's runs (`run.json`: learning and held-out "
             f"evaluation, wall and CPU seconds, one torch thread per run). Generated by "
             f"`{COMMAND}`.", "",
             "| task | algo | runs | env steps | learning wall s (median) | learning CPU s "
             "(median) | evaluation CPU s (median) | CPU total, core-h |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    total = {}
    for (env_id, algo), runs in sorted(curves.items()):
        cpu = [float(r.get("cpu_s", 0.0)) + float(r.get("eval_cpu_s", 0.0)) for r in runs]
        total[algo] = total.get(algo, 0.0) + sum(cpu)
        lines.append(
            f"| {env_id.split('/')[-1]} | {algo.upper()} | {len(runs)} "
            f"| {int(np.median([r['num_timesteps'] for r in runs])):,} "
            f"| {np.median([r['wall_s'] for r in runs]):.0f} "
            f"| {np.median([r.get('cpu_s', np.nan) for r in runs]):.0f} "
            f"| {np.median([r.get('eval_cpu_s', np.nan) for r in runs]):.0f} "
            f"| {sum(cpu) / 3600:.2f} |")
    lines += ["", "Total: " + ", ".join(f"{a.upper()} {t / 3600:.2f} core-h"
                                        for a, t in sorted(total.items()))
              + f" ({sum(total.values()) / 3600:.2f} core-h). Wall time above CPU time means "
              "the run shared its core."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", default="runs/sweep", help="sweep directory (agents.sweep --out)")
    ap.add_argument("--out", default="results/curves", help="figure folder without --docs")
    ap.add_argument("--docs", action="store_true",
                    help="figures into docs/figures, the table into docs/benchmark.md")
    args = ap.parse_args(argv)
    if not load_curves(args.sweep):
        ap.error(f"--sweep {args.sweep}: no finished run with a curve (runs/*/run.json)")
    if args.docs:
        from tss_gym.readme_blocks import DOCS, update_doc
        text = report(args.sweep, DOCS / "figures")
        update_doc("benchmark.md", "benchmark-curves", text)
        compute = compute_table(args.sweep)
        update_doc("benchmark.md", "benchmark-compute", compute)
        text += "\n" + compute
    else:
        text = report(args.sweep, args.out, link_prefix="")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
