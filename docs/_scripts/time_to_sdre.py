"""Writes the ``time-to-sdre`` block of ``docs/agents.md``: ``python docs/_scripts/time_to_sdre.py``.

Renders ``studies/benchmarks/time_to_sdre.json``, the runs of
``python -m studies.benchmarks.time_to_sdre`` (``--docs`` there draws the two figures the block
links to, beside the JSON): per benchmark task (``BENCHMARK_IDS``; runs of the JSON on other
IDs, earlier versions of a task, are kept there and not shown) and run, SDRE's cost, the final and best held-out cost and
the first evaluation at or below SDRE's cost.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from agents.evaluation.envs import BENCHMARK_IDS
from agents.evaluation.seeds import VALIDATION

from blocks import ROOT, relative_link, write_blocks

DATA = Path("studies") / "benchmarks" / "time_to_sdre.json"  # relative to the repository
FIGURES = (Path("studies") / "benchmarks" / "time_to_sdre.png",
           Path("studies") / "benchmarks" / "time_to_sdre_steps.png")


def first_reach(curve: list[dict], level: float):
    """The first curve point with cost <= level, or None."""
    for p in curve:
        if p["cost"] <= level:
            return p
    return None


def _reach_text(p) -> str:
    if p is None:
        return "not reached"
    cpu = f" / {p['learn_cpu_s']:.0f} s CPU" if "learn_cpu_s" in p else ""
    return f"{p['learn_s']:.0f} s{cpu} ({p['steps']:,} steps)"


def _spread(values, fmt) -> str:
    """'median [min, max]' of ``values`` (one value: itself; none: '-')."""
    v = sorted(values)
    if not v:
        return "-"
    n = len(v)
    median = v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
    return fmt(median) if n == 1 else f"{fmt(median)} [{fmt(v[0])}, {fmt(v[-1])}]"


def _ratio(v: float) -> str:
    return f"{v:.3f}x" if v < 100 else f"{v:.3g}x"


def seeds_table(data: dict) -> str:
    """Per (task, algorithm), over its training seeds: the final cost over SDRE's, how many seeds
    reached SDRE's cost, and the learning time and env steps to reach it (median [min, max] over
    the seeds that reached it)."""
    rows = ["| task | algorithm | seeds | SDRE cost | final / SDRE | reached SDRE | "
            "time to SDRE, wall s | time to SDRE, CPU s | steps to SDRE |",
            "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for env_id in BENCHMARK_IDS:
        ref = data["sdre"].get(env_id)
        if ref is None:
            continue
        groups = {}
        for r in data["runs"].values():
            if r["env_id"] == env_id:
                groups.setdefault(r["algo_class"], []).append(r)
        for algo, every in sorted(groups.items()):
            sd = ref["cost"]
            runs = [r for r in every if not r.get("failed")]
            failed = sorted(r["seed"] for r in every if r.get("failed"))
            reach = [first_reach(r["curve"], sd) for r in runs]
            hit = [p for p in reach if p is not None]
            seeds = ", ".join(str(r["seed"]) for r in sorted(every, key=lambda r: r["seed"]))
            rows.append(
                f"| {env_id.split('/')[-1]} | {algo} | {seeds}"
                + (f" (failed: {', '.join(map(str, failed))})" if failed else "") + " | "
                f"{sd:.4g} | {_spread([r['curve'][-1]['cost'] / sd for r in runs], _ratio)} | "
                f"{len(hit)} of {len(every)} | {_spread([p['learn_s'] for p in hit], '{:.0f}'.format)} | "
                f"{_spread([p['learn_cpu_s'] for p in hit if 'learn_cpu_s' in p], '{:.0f}'.format)} | "
                f"{_spread([p['steps'] for p in hit], lambda v: f'{round(v):,}')} |")
    return "\n".join(rows)


def table(data: dict) -> str:
    """The time-to-SDRE table of ``data`` (``studies/benchmarks/time_to_sdre.json``), one row per
    run."""
    settings = data["settings"]  # the study's evaluation intervals and second threshold
    WITHIN, EVAL_FREQ = settings["within"], settings["eval_freq"]
    rows = ["| task | algorithm | SDRE cost | final cost | best cost | time to SDRE | "
            "time to 1.02 x SDRE | learning wall / CPU time (steps) | load (1 min, before/after) |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for env_id in BENCHMARK_IDS:
        ref = data["sdre"].get(env_id)
        for key, r in sorted(data["runs"].items()):
            if r["env_id"] != env_id or ref is None:
                continue
            if r.get("failed"):
                rows.append(f"| {env_id.split('/')[-1]} | {r['algo_class']} (seed {r['seed']}) | "
                            f"{ref['cost']:.4g} | failed: {r['failed']} | | | | | |")
                continue
            c, sd = r["curve"], ref["cost"]
            reach, near = first_reach(c, sd), first_reach(c, (1 + WITHIN) * sd)
            best = min(p["cost"] for p in c)
            la = r.get("loadavg_before") or [r.get("source", "?")]
            lb = r.get("loadavg_after") or [r.get("source", "?")]
            rows.append(
                f"| {env_id.split('/')[-1]} | {r['algo_class']} (seed {r['seed']}) | {sd:.4g} | "
                f"{c[-1]['cost']:.4g} ({c[-1]['cost'] / sd:.3f} x) | {best:.4g} | "
                f"{_reach_text(reach)} | {_reach_text(near)} | "
                f"{r['wall_s']:.0f} s / {r.get('cpu_s', float('nan')):.0f} s CPU "
                f"({r['num_timesteps']:,}) | {la[0]} / {lb[0]} |")
    n = next(iter(data["sdre"].values()), {}).get("n_episodes", "?")
    cpus = {r.get("cpus") for r in data["runs"].values()}
    rows += ["", f"Cost: mean over {n} held-out episodes (the validation reset seeds from {VALIDATION.start:,}), the deterministic "
             "policy; SDRE on the same states. Times are learning wall time (train.py's "
             "run.json `wall_s`, and `cpu_s`, the process's CPU time: the periodic evaluations "
             "excluded), one process, torch 1 thread, "
             f"on a machine with {', '.join(str(c) for c in sorted(cpus, key=str))} CPU(s); "
             "the load columns are /proc/loadavg's 1-minute value when each run started / ended "
             "(> 1 means other work shared the cores and the times are longer than on a quiet "
             "machine). \"Time to\" = the first periodic evaluation at or below the level "
             f"(evaluations every {EVAL_FREQ['ppo']:,} steps for PPO, {EVAL_FREQ['sac']:,} for "
             "SAC; a run whose load column says `sweep` comes from the benchmark's sweep, "
             "`--from-sweep`: its evaluation interval is the yaml's `eval_freq`, and it shared the "
             "machine with a second trial, so read its CPU time)."]
    return "\n".join(rows)


def render(root=ROOT) -> dict:
    """{(page, block): content} from the committed data under ``root``."""
    root = Path(root)
    data = json.loads((root / DATA).read_text())
    links = " ".join(f"![time to SDRE]({relative_link(f, 'agents.md', root)})" for f in FIGURES
                     if (root / f).is_file())
    body = ("Generated by `python docs/_scripts/time_to_sdre.py` from "
            "`studies/benchmarks/time_to_sdre.json` (the runs: `python -m "
            "studies.benchmarks.time_to_sdre [--env ID ...] [--algo ppo sac] [--seeds S ...]`).\n\n"
            "Over the training seeds of each task and algorithm (median [lowest, highest]; the "
            "times and steps over the seeds that reached SDRE's cost):\n\n"
            + seeds_table(data) + "\n\nEvery run:\n\n"
            + table(data) + "\n\n" + links + "\n")
    return {("agents.md", "time-to-sdre"): body}


def main(root=ROOT) -> int:
    return write_blocks(render(root), root)


if __name__ == "__main__":
    sys.exit(main())
