"""Time to SDRE: how long PPO and SAC train before their held-out cost reaches SDRE's.

For every task and algorithm this runs ``train.py --env ID --algo A --seed S`` with the
``agents/hyperparams.yaml`` defaults (one process per run, as a user would), with the periodic
held-out evaluation on (``--eval-freq``: the cost of the deterministic policy on the evaluation's
validation initial states, ``agents.seeds.VALIDATION``, the same states SDRE is scored on), and records the
cost curve against learning wall time (``run.json``'s ``wall_s`` clock: evaluations excluded) and
env steps. SDRE's cost on the same states (``agents.evaluate.evaluate_policy_on``, alpha from the
yaml) is the line the curve has to reach; the table gives the first evaluation at or below it,
and at or below 1.02 x it.

Resumable: ``studies/benchmarks/time_to_sdre.json`` holds every finished run and every SDRE
cost; a second invocation skips what is there (``--force`` reruns). ``--docs`` draws the figures
``studies/benchmarks/time_to_sdre*.png``; ``python docs/_scripts/time_to_sdre.py`` writes the
table into ``docs/agents.md`` (block ``time-to-sdre``) from the JSON::

    python -m studies.benchmarks.time_to_sdre --algo ppo                  # every task, newest version
    python -m studies.benchmarks.time_to_sdre --algo sac --env tss_gym/Libration-A-v0 tss_gym/Libration-C-v0
    python -m studies.benchmarks.time_to_sdre --docs --table-only         # figures from the JSON
    python -m studies.benchmarks.time_to_sdre --from-sweep runs/sweep --algo sac   # import, no training

``--from-sweep DIR`` takes the runs of a finished ``agents.sweep`` (its ``runs/*/run.json``: the
same ``train()`` with the yaml defaults and the same held-out curve) instead of training again;
their load column says ``sweep`` (trials ran one per core beside each other, so their wall time
can exceed their CPU time).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import tss_gym
from agents.evaluation.envs import BENCHMARK_IDS
from agents.evaluation.references import reference_policies
from agents.evaluation.rollout import evaluate_policy_on
from agents.evaluation.seeds import VALIDATION
from agents.rl.hyperparams import sdre_alpha_for

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
JSON = HERE / "time_to_sdre.json"
RUNS = ROOT / "runs" / "time_to_sdre"
WITHIN = 0.02  # the second threshold: within 2 % of SDRE's cost
#: env steps between held-out evaluations (resolution of the time-to-SDRE figure)
EVAL_FREQ = {"ppo": 65_536, "sac": 20_000}


def loadavg() -> list[float]:
    try:
        return [float(x) for x in Path("/proc/loadavg").read_text().split()[:3]]
    except OSError:
        return []


def read_json(path=JSON) -> dict:
    data = (json.loads(Path(path).read_text()) if Path(path).exists()
            else {"sdre": {}, "runs": {}})
    # what the docs' table says of this study's runs
    data["settings"] = {"eval_freq": dict(EVAL_FREQ), "within": WITHIN}
    return data


def write_json(data: dict, path=JSON):
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def sdre_cost(env_id: str, n_episodes: int) -> dict:
    """SDRE's mean cost on the held-out states (the alpha agents/rl/hyperparams.yaml sets)."""
    t = time.time()
    label, policy = reference_policies(env_id, {}, zero=False, alpha=sdre_alpha_for(env_id))[0]
    res = evaluate_policy_on(policy, env_id, n_episodes, VALIDATION.start)
    return {"policy": label, "cost": res["cost"]["mean"], "n_episodes": n_episodes,
            "seed": VALIDATION.start, "wall_s": round(time.time() - t, 1)}


def run_key(algo: str, env_id: str, seed: int) -> str:
    return f"{algo}|{env_id}|{seed}"


def train_run(env_id: str, algo: str, seed: int, n_episodes: int, eval_freq: int,
              extra: list[str]) -> dict:
    """One ``train.py`` process; its run.json plus the machine load before and after."""
    out = RUNS / f"{algo}_{env_id.split('/')[-1]}_s{seed}"
    cmd = [sys.executable, str(ROOT / "train.py"), "--env", env_id, "--algo", algo,
           "--seed", str(seed), "--out", str(out), "--no-compare", "--no-progress",
           "--eval-freq", str(eval_freq), "--eval-episodes", str(n_episodes)] + list(extra)
    before, t = loadavg(), time.time()
    print("$ " + " ".join(cmd[1:]), flush=True)
    proc = subprocess.run(cmd, cwd=ROOT)
    if proc.returncode != 0:  # a run that fails is a result: recorded, shown in the tables
        from agents.rl.hyperparams import get_hyperparams
        return {"env_id": env_id, "algo": algo, "seed": int(seed),
                "algo_class": get_hyperparams(env_id, algo).get("algo_class") or algo.upper(),
                "failed": f"train.py exited with {proc.returncode} (its output above)",
                "process_s": round(time.time() - t, 1),
                "command": "python train.py " + " ".join(cmd[2:]),
                "loadavg_before": before, "loadavg_after": loadavg()}
    info = json.loads((out / "run.json").read_text())
    return {**_entry(info, env_id, algo, seed), "process_s": round(time.time() - t, 1),
            "command": "python train.py " + " ".join(cmd[2:]),
            "loadavg_before": before, "loadavg_after": loadavg()}


def _entry(info: dict, env_id: str, algo: str, seed: int) -> dict:
    """The JSON entry of one run from its ``run.json``."""
    return {"env_id": env_id, "algo": algo, "seed": int(seed), "curve": info["curve"],
            "wall_s": info["wall_s"], "eval_wall_s": info.get("eval_wall_s"),
            "cpu_s": info.get("cpu_s"), "num_timesteps": info["num_timesteps"],
            "n_envs": info["n_envs"], "vec": info["vec"], "hyperparams": info["hyperparams"],
            "algo_class": info["hyperparams"].get("algo_class", algo.upper()),
            "command": info.get("command"), "git_commit": info.get("git_commit"),
            "cpus": os.cpu_count()}


def sweep_run(sweep_dir, env_id: str, algo: str, seed: int, n_episodes: int) -> dict | None:
    """The entry of one finished sweep trial (``agents.sweep``'s run directory), or None when the
    sweep has no such run or it evaluated on another number of held-out episodes."""
    path = Path(sweep_dir) / "runs" / f"{algo}_{env_id.split('/')[-1]}_seed{int(seed)}" / "run.json"
    if not path.exists():
        return None
    info = json.loads(path.read_text())
    if not info.get("curve") or int(info.get("eval_episodes", -1)) != int(n_episodes):
        return None
    return {**_entry(info, env_id, algo, seed), "source": "sweep",
            "eval_freq": info.get("eval_freq"), "loadavg_before": None, "loadavg_after": None}


def plot(data: dict, path: Path, x: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ids = [e for e in BENCHMARK_IDS if e in data["sdre"]]  # the tasks the benchmark reports
    if not ids:
        return None
    cols = min(4, len(ids))
    rows = math.ceil(len(ids) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False)
    for ax, env_id in zip(axes.flat, ids):
        sd = data["sdre"][env_id]["cost"]
        for r in data["runs"].values():
            if r["env_id"] != env_id or r.get("failed"):
                continue
            xs = [p["learn_s"] if x == "time" else p["steps"] for p in r["curve"]]
            ax.plot(xs, [p["cost"] for p in r["curve"]], marker=".", lw=1,
                    label=f"{r['algo_class']} s{r['seed']}")
        ax.axhline(sd, color="k", lw=1, label="SDRE")
        ax.axhline((1 + WITHIN) * sd, color="k", lw=0.8, ls=":", label="1.02 x SDRE")
        ax.set_ylim(0.9 * sd, 2.0 * sd)
        ax.set_title(env_id.split("/")[-1], fontsize=9)
        ax.set_xlabel("learning wall time (s)" if x == "time" else "env steps", fontsize=8)
        ax.set_ylabel("held-out cost", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(ids):]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_figures(data: dict) -> list[Path]:
    """The figures ``studies/benchmarks/time_to_sdre.png`` (against learning wall time) and
    ``time_to_sdre_steps.png`` (against env steps) from the runs in ``data``."""
    figs = [plot(data, HERE / "time_to_sdre.png", "time"),
            plot(data, HERE / "time_to_sdre_steps.png", "steps")]
    return [f for f in figs if f]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n", 2)[2])
    ap.add_argument("--env", nargs="*", default=list(BENCHMARK_IDS),
                    help="IDs (default: every task at its newest version, "
                         "agents.evaluation.envs.BENCHMARK_IDS; any registered ID when named)")
    ap.add_argument("--algo", nargs="*", default=["ppo", "sac"], choices=["ppo", "sac"])
    ap.add_argument("--seeds", nargs="*", type=int, default=[0], help="training seeds (agents.seeds.TRAINING)")
    ap.add_argument("--episodes", type=int, default=20, help="held-out episodes per evaluation")
    ap.add_argument("--force", action="store_true", help="rerun runs already in the JSON")
    ap.add_argument("--table-only", action="store_true", help="no runs: figures from the JSON")
    ap.add_argument("--docs", action="store_true", help="draw the figures beside the JSON")
    ap.add_argument("--json", default=str(JSON))
    ap.add_argument("--from-sweep", default=None, metavar="DIR",
                    help="import the runs of an agents.sweep directory instead of training")
    ap.add_argument("--train-args", nargs=argparse.REMAINDER, default=[],
                    help="passed on to train.py (e.g. --timesteps 200000)")
    a = ap.parse_args(argv)
    for e in a.env:
        if e not in tss_gym.ENV_IDS:
            ap.error(f"--env {e!r} is not one of {tss_gym.ENV_IDS}")
    data = read_json(a.json)
    t_all = time.time()
    if not a.table_only:
        for env_id in a.env:
            if env_id not in data["sdre"] or a.force:
                print(f"SDRE on {env_id} ({a.episodes} held-out episodes) ...", flush=True)
                data["sdre"][env_id] = sdre_cost(env_id, a.episodes)
                write_json(data, a.json)
            for algo in a.algo:
                for seed in a.seeds:
                    key = run_key(algo, env_id, seed)
                    if key in data["runs"] and not a.force:
                        print(f"skip {key}: in {a.json} (--force reruns)")
                        continue
                    if a.from_sweep:
                        run = sweep_run(a.from_sweep, env_id, algo, seed, a.episodes)
                        if run is None:
                            print(f"skip {key}: no finished run with {a.episodes} held-out "
                                  f"episodes in {a.from_sweep}")
                            continue
                        data["runs"][key] = run
                    else:
                        data["runs"][key] = train_run(env_id, algo, seed, a.episodes,
                                                      EVAL_FREQ[algo], a.train_args)
                    write_json(data, a.json)
                    r, sd = data["runs"][key], data["sdre"][env_id]["cost"]
                    if r.get("failed"):
                        print(f"{key}: FAILED, {r['failed']}", flush=True)
                        continue
                    print(f"{key}: learning {r['wall_s']:.0f} s, process "
                          f"{r.get('process_s', float('nan')):.0f} s, "
                          f"final cost {r['curve'][-1]['cost']:.4g} (SDRE {sd:.4g}), best "
                          f"{min(p['cost'] for p in r['curve']):.4g}, load "
                          f"{(r['loadavg_before'] or [r.get('source')])[:1]} -> "
                          f"{(r['loadavg_after'] or [r.get('source')])[:1]}", flush=True)
    print(f"total {time.time() - t_all:.0f} s; {len(data['runs'])} runs in {a.json}")
    if a.docs:
        figs = write_figures(data)
        print(f"written: {', '.join(str(f) for f in figs)}; python docs/_scripts/time_to_sdre.py "
              "writes the table of docs/agents.md")


if __name__ == "__main__":
    main()
