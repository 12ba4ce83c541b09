"""The runs of a sweep: the finished ones, the pick per (task, algo) on validation costs only, and
shipping the picks (and every seed's agent) into the output folder."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..evaluation.envs import task_name
from ..pretrained.manifest import write_manifest
from ..rl.ship import ship as ship_run

def finished_runs(sweep_dir) -> list[dict]:
    """Every finished run of a sweep directory (``run.json`` with ``num_timesteps >=
    timesteps``): its ``run.json`` fields plus ``run_dir`` and, if scored, the validation cost."""
    out = []
    for rj in sorted(Path(sweep_dir).glob("runs/*/run.json")):
        info = json.loads(rj.read_text())
        if int(info.get("num_timesteps", -1)) < int(info.get("timesteps", 0) or 0):
            continue
        info["run_dir"] = str(rj.parent)
        vj = rj.parent / "validation.json"
        info["validation_cost"] = (json.loads(vj.read_text())["validation_cost"]
                                   if vj.exists() else None)
        out.append(info)
    return out


def pick_by_validation(runs: list[dict]) -> dict:
    """{(task, algo): run} with the lowest validation cost (ties: the smaller seed); runs
    without a validation score are not candidates. Reads nothing but the runs' records."""
    picks = {}
    for r in sorted(runs, key=lambda r: int(r["seed"])):
        if r.get("validation_cost") is None:
            continue
        key = (task_name(r["env_id"]), r["algo"])
        if key not in picks or r["validation_cost"] < picks[key]["validation_cost"]:
            picks[key] = r
    return picks



def picks_record(runs: list[dict], picks: dict) -> dict:
    """``picks.json``: per ``<algo>_<Task>`` the picked seed, its validation cost and run, and every
    seed's validation cost."""
    candidates = validation_costs_per_seed(runs)
    return {f"{a}_{t}": {"seed": int(r["seed"]), "validation_cost": r["validation_cost"],
                         "run": Path(r["run_dir"]).name,
                         "validation_cost_per_seed": candidates[f"{a}_{t}"]}
            for (t, a), r in sorted(picks.items())}


def validation_costs_per_seed(runs: list[dict]) -> dict:
    """{``<algo>_<Task>``: {seed: validation cost}}."""
    candidates = {}
    for r in runs:
        candidates.setdefault(f"{r['algo']}_{task_name(r['env_id'])}", {})[int(r["seed"])] = \
            r["validation_cost"]
    return candidates


def ship_picks(runs: list[dict], picks: dict, out_dir, printer=print) -> None:
    """Ship each pick as ``OUT/<algo>_<Task>.zip`` with its JSON (``agents.rl.ship.ship``, plus
    the validation costs that chose it)."""
    out_dir = Path(out_dir)
    candidates = validation_costs_per_seed(runs)
    for (t, a), r in picks.items():
        ship_run(r["run_dir"], out_dir)  # <algo>_<Task>.zip and .json
        meta = out_dir / f"{a}_{t}.json"
        info = json.loads(meta.read_text())
        info.update(picked_on="validation", validation_cost=r["validation_cost"],
                    validation_cost_per_seed=candidates[f"{a}_{t}"])
        meta.write_text(json.dumps(info, indent=1))
        printer(f"shipped {a}_{t}.zip: seed {r['seed']} (validation cost "
                f"{r['validation_cost']:.4g})")


def copy_seeds(runs: list[dict], out_dir) -> None:
    """Every training seed's agent to ``OUT/seeds/<algo>_<Task>_seed<S>.zip``."""
    seeds_dir = Path(out_dir) / "seeds"
    seeds_dir.mkdir(exist_ok=True)
    for r in runs:
        shutil.copyfile(Path(r["run_dir"]) / r["model"],
                        seeds_dir / f"{r['algo']}_{task_name(r['env_id'])}_seed{r['seed']}.zip")
    write_manifest(out_dir)
