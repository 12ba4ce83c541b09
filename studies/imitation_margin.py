"""The imitation learner's teacher margin, chosen on validation starts: cost and success.

``ppo_imitation`` clones the trajectory optimum constrained to succeed with the margin
``bc_success_fraction`` (the last orbit's angles at most that fraction of the success angle). A
smaller fraction asks the teacher for more margin, at some cost. Suppression's goal asks for two
things, a cost and a success rate, so the grids of that key are compared on both, on the 20
validation starts each run was scored on (never the test starts). Per grid (a sweep directory of
one fraction's runs), each finished run's policy (what it ships: its kept-best model on its
SDRE-alpha base) is played again on its own validation starts; the replayed costs must equal the
run's ``validation.json`` to 1e-6 relative (the same policy, the same episodes), and the success
of each episode (the task's own criterion) is recorded beside them::

    python -m studies.imitation_margin --grid 0.75=agents/pretrained/rerun/sweep \\
        --grid 0.5=runs/kb_ppo_imitation_f05_Suppression-A-v1    # docs/data/imitation_margin.json
    python docs/_scripts/tuning.py                                # the block of docs/tuning.md

The rule that picks the fraction (``choose``): the highest validation success rate over the
grid's runs, ties by the lower mean validation cost.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "imitation_margin.json"
ALGO = "ppo_imitation"


def score_grid(sweep_dir, env_id: str) -> list[dict]:
    """Per finished ``ppo_imitation`` run of ``env_id`` in ``sweep_dir``: its seed, teacher
    fraction, validation costs (replayed, checked against its record) and successes."""
    from agents.benchmark.runs import finished_runs, run_policy
    from agents.evaluation.heldout import heldout_episodes

    out = []
    for run in finished_runs(sweep_dir):
        if run["algo"] != ALGO or run["env_id"] != env_id:
            continue
        record = json.loads((Path(run["run_dir"]) / "validation.json").read_text())
        kwargs = run.get("task_env_kwargs") or {}
        policy, _ = run_policy(run, kwargs)
        got = heldout_episodes(policy, env_id, int(record["validation_episodes"]),
                               int(record["first_seed"]), kwargs)
        recorded = np.asarray(record["costs"], dtype=float)
        if not np.allclose(got["costs"], recorded, rtol=1e-6, atol=0.0):
            raise RuntimeError(f"{run['run_dir']}: replayed validation costs {got['costs']} differ "
                               f"from validation.json's {recorded}")
        if got["success"] is None:
            raise ValueError(f"{env_id} has no success criterion: nothing to compare")
        out.append({"seed": int(run["seed"]), "run": Path(run["run_dir"]).name,
                    "sdre_alpha_per_s": float(run["residual"]["alpha"]),
                    "bc_success_fraction": (run.get("hyperparams") or {}).get(
                        "bc_success_fraction"),
                    "validation_cost": float(recorded.mean()),
                    "validation_success": float(got["success"].mean()),
                    "successes": [int(v) for v in got["success"]],
                    "first_seed": int(record["first_seed"])})
    return sorted(out, key=lambda r: r["seed"])


def sdre_alpha_reference(env_id: str, alpha: float, n_episodes: int, first_seed: int) -> dict:
    """The residuals' base, SDRE-alpha, on the same validation starts."""
    import gymnasium as gym

    from agents.control.sdre.policy import SDREPolicy
    from agents.evaluation.heldout import heldout_episodes

    got = heldout_episodes(SDREPolicy(gym.make(env_id), alpha=alpha), env_id, n_episodes,
                           first_seed)
    return {"policy": "sdre_alpha", "alpha_per_s": float(alpha),
            "validation_cost": float(got["costs"].mean()),
            "validation_success": float(got["success"].mean()),
            "successes": [int(v) for v in got["success"]]}


def summarise(label: str, runs: list[dict]) -> dict:
    """A grid's aggregate: the runs' mean validation cost and their pooled success rate."""
    fractions = {r["bc_success_fraction"] for r in runs}
    if len(fractions) != 1:
        raise ValueError(f"grid {label}: its runs mix teacher fractions "
                         f"{sorted(map(str, fractions))}")
    return {"label": label, "bc_success_fraction": fractions.pop(), "runs": runs,
            "seeds": [r["seed"] for r in runs],
            "validation_cost": float(np.mean([r["validation_cost"] for r in runs])),
            "validation_success": float(np.mean([r["validation_success"] for r in runs]))}


def choose(grids: list[dict]) -> dict:
    """The grid of the highest validation success, ties by the lower validation cost."""
    return min(grids, key=lambda g: (-g["validation_success"], g["validation_cost"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", default="tss_gym/Suppression-A-v1")
    ap.add_argument("--grid", action="append", required=True, metavar="LABEL=SWEEP",
                    help="a teacher fraction's label and the sweep directory of its runs")
    ap.add_argument("--out", default=str(DATA))
    args = ap.parse_args(argv)
    grids = []
    for item in args.grid:
        label, sep, sweep = item.partition("=")
        if not sep or not label or not sweep:
            ap.error(f"--grid {item!r}: expected LABEL=SWEEP_DIR")
        runs = score_grid(sweep, args.env)
        if not runs:
            ap.error(f"--grid {item!r}: no finished {ALGO} run of {args.env} in {sweep}")
        g = summarise(label, runs)
        print(f"{label}: fraction {g['bc_success_fraction']}, seeds {g['seeds']}: validation "
              f"cost {g['validation_cost']:.1f}, success {100 * g['validation_success']:.1f}%")
        grids.append(g)
    seeds = {tuple(g["seeds"]) for g in grids}
    first = grids[0]["runs"][0]
    alphas = {r["sdre_alpha_per_s"] for g in grids for r in g["runs"]}
    if len(alphas) != 1:
        raise ValueError(f"the runs' SDRE-alpha bases differ: {sorted(alphas)}")
    reference = sdre_alpha_reference(args.env, alphas.pop(), len(first["successes"]),
                                     first["first_seed"])
    print(f"SDRE-alpha on the same starts: cost {reference['validation_cost']:.1f}, success "
          f"{100 * reference['validation_success']:.1f}%")
    record = {"env_id": args.env, "algo": ALGO, "grids": grids, "reference": reference,
              "same_seeds": len(seeds) == 1,
              "chosen": choose(grids)["label"] if len(seeds) == 1 else None,
              "rule": "highest validation success over the grid's runs, ties by the lower mean "
                      "validation cost; grids compared only on the same training seeds",
              "command": "python -m studies.imitation_margin " + " ".join(
                  f"--grid {g}" for g in args.grid)}
    Path(args.out).write_text(json.dumps(record, indent=1, default=lambda o: None
                                         if isinstance(o, float) and not math.isfinite(o) else o))
    print(f"chosen: {record['chosen']} ({args.out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
