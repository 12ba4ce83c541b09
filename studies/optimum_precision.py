"""The trajectory optimum played in the action space's float32: open loop against its tracking law.

``solve_optimal`` returns the optimum's ``actions`` and their ``cost``, replayed in float64. A
user who feeds those actions to ``env.step`` as the action space's float32 changes each by up to
half a float32 ulp, and the tasks' unstable open loops amplify that over an episode. Per task and
test start (the benchmark's optimum episodes, reset seeds ``TEST.start + i``), this study solves
the optimum again (default settings, as the benchmark's ``optimal`` rows; the row's cost is
recorded beside it, the same unless a warm start changed since) and plays

- ``open_loop_float32``: its actions cast to float32;
- ``tracking_float32``: its :class:`~agents.control.mpc.optimal.TrackingLaw` (the plan with the
  time-varying LQR correction), each action cast to float32;

recording each cost beside the optimum's. Resumable per episode (the JSON is rewritten after
each)::

    python -m studies.optimum_precision            # docs/data/optimum_precision.json
    python docs/_scripts/optimal.py                # the block of docs/optimal.md
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "optimum_precision.json"
CSV = ROOT / "agents" / "pretrained" / "rerun" / "benchmark.csv"


def benchmark_costs(csv_path=CSV) -> dict:
    """{(task, episode): cost} of the benchmark's ``optimal`` rows."""
    with open(csv_path, newline="") as f:
        return {(r["task"], int(r["episode"])): float(r["cost"]) for r in csv.DictReader(f)
                if r["algo"] == "optimal"}


def measure(env, seed: int) -> dict:
    """One start: the optimum's cost and the two float32 plays of it."""
    from agents.control.mpc.optimal import replay, replay_tracking, solve_optimal

    res = solve_optimal(env, seed=seed)
    if res.tracking is None:
        raise RuntimeError(f"reset seed {seed}: the optimum fell back ({res.status}); no tracking "
                           "law to play")
    x0 = res.states[0]
    open32, _, _, open_term = replay(env, x0, res.target, actions=res.actions.astype(np.float32))
    track32, _, _, track_term, _ = replay_tracking(env, x0, res.target, res.tracking,
                                                   dtype=np.float32)
    return {"reset_seed": int(seed), "optimum": res.cost, "status": res.status,
            "open_loop_float32": open32, "open_loop_terminated": bool(open_term),
            "tracking_float32": track32, "tracking_terminated": bool(track_term)}


def main(argv=None) -> int:
    import gymnasium as gym

    import tss_gym  # noqa: F401  (registers the IDs)
    from agents.evaluation.envs import latest_ids, task_name
    from agents.evaluation.seeds import TEST

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", nargs="+", default=None, help="IDs (default: the benchmark's)")
    ap.add_argument("--episodes", type=int, default=2, help="the first N test starts per task")
    ap.add_argument("--out", default=str(DATA))
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error(f"--episodes {args.episodes}: must be at least 1")
    out = Path(args.out)
    record = json.loads(out.read_text()) if out.exists() else {"episodes": {}}
    record["command"] = "python -m studies.optimum_precision"
    reference = benchmark_costs()
    for env_id in args.env or latest_ids():
        task = task_name(env_id)
        env = gym.make(env_id)
        rows = record["episodes"].setdefault(task, [])
        for i in range(args.episodes):
            if any(r["episode"] == i for r in rows):
                continue
            t0 = time.process_time()
            row = {"episode": i, **measure(env, TEST.start + i),
                   "cpu_s": round(time.process_time() - t0, 1)}
            # the benchmark's row of this start: the same solve unless its warm starts changed
            # since (a shipped agent retrained), which the page shows
            row["benchmark_optimum"] = reference.get((task, i))
            rows.append(row)
            rows.sort(key=lambda r: r["episode"])
            out.write_text(json.dumps(record, indent=1))
            print(f"{task} episode {i}: optimum {row['optimum']:.6g}, float32 open loop "
                  f"{row['open_loop_float32']:.6g}, float32 tracking {row['tracking_float32']:.6g}")
        env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
