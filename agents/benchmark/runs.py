"""The runs of a sweep: the finished ones (and the unfinished, counted), the acting policy of a run
(a residual run on the SDRE-alpha base its ``run.json`` records), the pick per (task, algo) on
validation costs only, and shipping the picks (and every seed's agent) into the output folder."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..evaluation.envs import make_env, task_name
from ..evaluation.loading import algo_class
from ..pretrained import PRETRAINED
from ..pretrained.manifest import is_shipped, verify, write_manifest
from ..pretrained.sb3_zip import load_for_acting
from ..rl.hyperparams import ALGOS, base_algo
from ..rl.ship import ship as ship_run
from ..rl.training import acting_policy


def sweep_runs(sweep_dir) -> tuple[list[dict], list[dict]]:
    """(finished, unfinished) runs of a sweep directory: every ``runs/*/run.json``, finished when
    ``num_timesteps >= timesteps``; its fields plus ``run_dir`` and, if scored, the validation
    cost. A run of an algorithm the benchmark does not know (not in
    ``agents.rl.hyperparams.ALGOS``) raises ``ValueError`` naming it."""
    finished, unfinished = [], []
    for rj in sorted(Path(sweep_dir).glob("runs/*/run.json")):
        info = json.loads(rj.read_text())
        if info.get("algo") not in ALGOS:
            raise ValueError(f"{rj}: algo = {info.get('algo')!r} is not one of {ALGOS}; "
                             "move the run out of the sweep directory to evaluate the others")
        info["run_dir"] = str(rj.parent)
        if int(info.get("num_timesteps", -1)) < int(info.get("timesteps", 0) or 0):
            unfinished.append(info)
            continue
        vj = rj.parent / "validation.json"
        info["validation_cost"] = (json.loads(vj.read_text())["validation_cost"]
                                   if vj.exists() else None)
        finished.append(info)
    return finished, unfinished


def finished_runs(sweep_dir) -> list[dict]:
    """The finished runs of :func:`sweep_runs`."""
    return sweep_runs(sweep_dir)[0]


def run_policy(run: dict, env_kwargs=None):
    """(the policy a finished run acts with, the SB3 class of its model): the model rebuilt for
    acting without unpickling (:func:`agents.pretrained.sb3_zip.load_for_acting`; a committed
    run's zip checked against the manifest first) by the class its hyperparameters name (a guided learner's: its base algorithm's), and for a residual
    run (``run["residual"]``) :class:`~agents.control.residual.ResidualPolicy` on the SDRE-alpha
    base the run trained on (its record's spec, never the yaml's current ``sdre_alpha``)."""
    cls = algo_class(base_algo(run["algo"]), (run.get("hyperparams") or {}).get("algo_class"))
    path = Path(run["run_dir"]) / run["model"]
    if is_shipped(path):  # a committed run: its bytes must be the manifest's
        verify(path)
    env = make_env(run["env_id"], env_kwargs)
    try:  # rebuilt for acting, nothing unpickled; the env's spaces must be the saved ones
        return acting_policy(load_for_acting(path, cls, env), run, env), cls
    finally:
        env.close()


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
    the validation costs that chose it and ``picked_from``, the run's zip it copies)."""
    out_dir = Path(out_dir)
    candidates = validation_costs_per_seed(runs)
    for (t, a), r in picks.items():
        ship_run(r["run_dir"], out_dir)  # <algo>_<Task>.zip and .json
        meta = out_dir / f"{a}_{t}.json"
        info = json.loads(meta.read_text())
        info.update(picked_on="validation", validation_cost=r["validation_cost"],
                    validation_cost_per_seed=candidates[f"{a}_{t}"],
                    picked_from=_portable(Path(r["run_dir"]) / r["model"]))
        meta.write_text(json.dumps(info, indent=1))
        printer(f"shipped {a}_{t}.zip: seed {r['seed']} (validation cost "
                f"{r['validation_cost']:.4g})")
    write_manifest(out_dir)  # the records were completed after ship_run listed them


def _portable(path: Path) -> str:
    """``path`` relative to the repository when inside it (``agents/pretrained/...``), else as
    given."""
    repo = PRETRAINED.parents[1]
    try:
        return Path(path).resolve().relative_to(repo).as_posix()
    except ValueError:
        return str(path)


def copy_seeds(runs: list[dict], out_dir) -> None:
    """Every training seed's agent to ``OUT/seeds/<algo>_<Task>_seed<S>.zip``; a residual run's
    with ``<name>.json`` beside it (its ``residual`` spec: ``load_agent(zip, env)`` then returns
    the combined policy, not the bare residual)."""
    seeds_dir = Path(out_dir) / "seeds"
    seeds_dir.mkdir(exist_ok=True)
    for r in runs:
        name = f"{r['algo']}_{task_name(r['env_id'])}_seed{r['seed']}"
        shutil.copyfile(Path(r["run_dir"]) / r["model"], seeds_dir / f"{name}.zip")
        if r.get("residual"):
            record = {k: v for k, v in r.items() if k not in ("run_dir", "validation_cost")}
            (seeds_dir / f"{name}.json").write_text(json.dumps(
                {**record, "model": f"{name}.zip"}, indent=1))
    write_manifest(out_dir)
