"""MPC decisions per second against SDRE's, on the same states, in the same process.

The states: an SDRE episode's observations (seed 10,000, the first ``--steps`` control instants).
MPCPolicy decides along them in order (so its warm start by shifting works as in an episode; the
first decision is a cold start), SDREPolicy on the same observations one at a time. Reported:
decisions per second of each and their ratio, MPC's IPOPT iterations per decision and its
solver-failure count.

    python -m studies.benchmarks.mpc_speed [--steps 60] [--horizon 30] [--docs]

``--docs`` writes the rows to ``docs/data/mpc_speed.json``; ``python docs/_scripts/mpc_speed.py``
writes them into the ``mpc-speed`` block of docs/optimal.md (and of docs/speed.md where that page
has the block's markers). The rates are machine-dependent timings.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tss_gym  # noqa: F401  (registers the IDs)
from agents import MPCPolicy, SDREPolicy

DATA = Path(__file__).resolve().parents[2] / "docs" / "data" / "mpc_speed.json"

IDS = ("tss_gym/Libration-A-v0", "tss_gym/ClimberTransit-A-v0", "tss_gym/ClimberTransfer-A-v0",
       "tss_gym/FullOrbit-A-v0")


def observations(env, steps: int, seed: int = 10_000):
    pol = SDREPolicy(env)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps - 1):
        obs, _, terminated, truncated, _ = env.step(pol.predict(obs)[0])
        if terminated or truncated:
            break
        out.append(obs)
    return np.array(out)


def measure(env_id: str, steps: int, horizon: int) -> dict:
    env = gym.make(env_id)
    obs = observations(env, steps)
    sdre = SDREPolicy(env)
    for o in obs[:3]:  # compile / warm up
        sdre.predict(o)
    t0 = time.perf_counter()
    for o in obs:
        sdre.predict(o)
    t_sdre = time.perf_counter() - t0
    mpc = MPCPolicy(env, horizon=horizon)
    t0 = time.perf_counter()
    for i, o in enumerate(obs):
        mpc.predict(o, episode_start=np.array([i == 0]))
    t_mpc = time.perf_counter() - t0
    n = len(obs)
    return {"env_id": env_id, "n": n, "horizon": horizon, "sdre_per_s": n / t_sdre,
            "mpc_per_s": n / t_mpc, "ratio": t_mpc / t_sdre,
            "iterations": mpc.stats["iterations"] / max(1, mpc.stats["decisions"]),
            "failed": mpc.stats["failed"], "variables": mpc.nlp.n_variables}


def docs_data(rows, steps: int, horizon: int, load: tuple) -> dict:
    """The JSON of ``docs/data/mpc_speed.json``: the rows and where they were measured (``load``:
    the 1-minute load average before and after the measurement)."""
    return {"steps": steps, "horizon": horizon,
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "cpus": os.cpu_count(),
            "loadavg_1min": list(load), "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--horizon", type=int, default=30)
    ap.add_argument("--ids", nargs="*", default=list(IDS))
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args(argv)
    rows, load_before = [], os.getloadavg()[0]
    for env_id in args.ids:
        rows.append(measure(env_id, args.steps, args.horizon))
        print(rows[-1], flush=True)
    if args.docs:
        DATA.parent.mkdir(parents=True, exist_ok=True)
        DATA.write_text(json.dumps(docs_data(rows, args.steps, args.horizon,
                                              (load_before, os.getloadavg()[0])), indent=1) + "\n")
        print(f"wrote {DATA}; python docs/_scripts/mpc_speed.py writes the pages")
    return rows


if __name__ == "__main__":
    main()
