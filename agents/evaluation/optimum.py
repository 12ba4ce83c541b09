"""The open-loop optimum as a row of an evaluation: solved per held-out start
(``agents.control.mpc.optimal.solve_optimal``), replayed through the same loop, and every row's
gap to it; ``python -m agents.evaluation.optimum --json PATH`` solves the optimum of held-out
episodes of every task (the table of docs/optimal.md, ``docs/data/optimal_solves.json``)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import tss_gym
from ..control.mpc.optimal import episode_nlp, solve_optimal
from .envs import make_env
from .rollout import EVAL_SEED, ActionReplay, _summary, evaluate_policy_on
from .seeds import TEST


def optimal_results(env_id: str, n_episodes: int, seed: int = EVAL_SEED, env_kwargs=None,
                    verbose: bool = True) -> list:
    """``solve_optimal`` on the held-out starts ``seed .. seed + n_episodes - 1``."""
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
    row = evaluate_policy_on(ActionReplay([r.actions for r in opt]), env_id, len(opt), seed,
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


# ----------------------------------------------------------------------------- the solves table
def solve_rows(env_ids, seeds, printer=print) -> list[dict]:
    """One record per (ID, reset seed): the optimum's cost, SDRE's (alpha = 0), the warm start and
    its cost, the status, IPOPT's iterations and time (s), the NLP's size and the episode's steps."""
    rows = []
    for env_id in env_ids:
        env = make_env(env_id)
        for seed in seeds:
            r = solve_optimal(env, seed=seed)
            rows.append({"task": env_id.split("/")[-1], "seed": seed, "cost": r.cost,
                         "sdre": r.candidates["SDRE"], "warm_start": r.warm_start,
                         "warm_cost": r.candidates[r.warm_start],
                         "status": r.status, "iterations": r.iterations,
                         "solve_time": r.solve_time,
                         "variables": episode_nlp(env).n_variables,
                         "steps": env.unwrapped.episode_steps})
            if printer is not None:
                printer(rows[-1], flush=True)
        env.close()
    return rows


def main(argv=None):
    """``python -m agents.evaluation.optimum [--ids ID ...] [--seeds S ...] [--json PATH]``: the
    optimum of held-out episodes; ``--json`` writes the records (``docs/data/optimal_solves.json``
    is the one ``docs/_scripts/optimal.py`` turns into docs/optimal.md's table)."""
    ap = argparse.ArgumentParser(description="Solve the open-loop optimum of held-out episodes.")
    ap.add_argument("--ids", nargs="*", default=list(tss_gym.ENV_IDS),
                    help="env IDs (default: every task, tss_gym.ENV_IDS)")
    ap.add_argument("--seeds", type=int, nargs="*", default=[TEST.start],
                    help="reset seeds (default: the first test seed, agents.evaluation.seeds.TEST)")
    ap.add_argument("--json", default=None, metavar="PATH",
                    help="write the records there (e.g. docs/data/optimal_solves.json)")
    args = ap.parse_args(argv)
    rows = solve_rows(args.ids, args.seeds)
    if args.json:
        cmd = "python -m agents.evaluation.optimum " + " ".join(
            argv if argv is not None else sys.argv[1:])
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"command": cmd.strip(), "rows": rows},
                                              indent=1) + "\n")
        print(f"wrote {args.json}")
    return rows


if __name__ == "__main__":
    main()
