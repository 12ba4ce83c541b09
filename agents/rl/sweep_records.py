"""The records of :mod:`agents.rl.sweep`: one per trial in ``OUT/sweep.json``, and the compact
summary of a sweep directory that can be committed (``python -m agents.sweep --out DIR --export
FILE.json``; ``docs/_scripts/tuning.py`` renders the committed ones).

A trial's ``status``: ``finished`` (trained to its step count and scored), ``pruned`` (stopped by
the search's scheduler at ``num_timesteps`` steps; its ``validation_cost`` is the last milestone's),
``error`` (``error`` holds the exception) or ``unfinished`` (no result: the sweep ended first).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

from ..evaluation.seeds import VALIDATION

#: Tune's bookkeeping in a result, left out of the records
_TUNE_KEYS = ("timestamp", "date", "hostname", "node_ip", "pid", "training_iteration", "done",
              "trial_id", "experiment_tag", "checkpoint_dir_name", "should_checkpoint",
              "iterations_since_restore", "milestone", "finished")
SUMMARY_FORMAT = "tss-gym tuning summary 1"


def _sort_key(r: dict):
    return (str(r.get("env_id")), str(r.get("algo")), r.get("seed") or 0, str(r.get("sampled")))


def trial_record(result, experiment: str) -> dict:
    """The ``sweep.json`` record of one Tune ``Result`` of the experiment ``experiment``."""
    cfg = result.config or {}
    metrics = dict(result.metrics or {})
    rec = {"experiment": experiment,
           "error": None if result.error is None else repr(result.error)}
    rec.update({k: cfg.get(k) for k in ("env_id", "algo", "seed", "sampled")})
    rec.update({k: v for k, v in metrics.items()
                if not k.startswith(("time_", "config")) and k not in _TUNE_KEYS})
    if rec["error"]:
        rec["status"] = "error"
    elif metrics.get("finished"):
        rec["status"] = "finished"
    elif "num_timesteps" in metrics:
        rec["status"] = "pruned"
    else:
        rec["status"] = "unfinished"
    rec["milestones"] = milestone_costs(rec)
    return rec


class _TrialView:
    """A running sweep's Tune ``Trial`` seen as the ``Result`` :func:`trial_record` reads: its
    config, its last result where Tune has ended it (completed, stopped by the scheduler or
    errored), else no metrics (``unfinished``)."""

    def __init__(self, trial):
        ended = trial.status in ("TERMINATED", "ERROR")
        self.config = trial.config
        self.metrics = dict(trial.last_result or {}) if ended else {}
        self.error = (trial.error_file or "error") if trial.status == "ERROR" else None


def live_records(trials, experiment: str) -> list[dict]:
    """The ``sweep.json`` records of a running experiment's Tune trials (:class:`_TrialView`)."""
    return sorted((trial_record(_TrialView(t), experiment) for t in trials), key=_sort_key)


def milestone_costs(rec: dict) -> list[dict]:
    """The validation costs of a trial at each milestone reached (``milestone``, the ``steps``
    it was measured at, ``validation_cost``, ``cpu_s``, a keep_best run's ``shipped_cost``; read
    from its run directory), then the finished run's (``final`` True)."""
    run = Path(rec["run_dir"]) if rec.get("run_dir") else None
    points = []
    if run is not None and (run / "milestones.json").exists():
        points = [{k: p[k] for k in ("milestone", "steps", "validation_cost", "shipped_cost",
                                     "cpu_s") if k in p}
                  for p in json.loads((run / "milestones.json").read_text())["points"]]
    if rec.get("status") == "finished":
        points.append({"milestone": rec["num_timesteps"], "steps": rec["num_timesteps"],
                       "validation_cost": rec["validation_cost"], "cpu_s": rec.get("cpu_s"),
                       "final": True})
    return points


def merge_records(path: Path, records: list[dict], experiment: str | None = None) -> list[dict]:
    """This sweep's records plus the other grids' already in ``path``, one per run directory;
    the old records of ``experiment`` itself are replaced by ``records`` (what Tune holds now)."""
    mine = {r.get("run_dir") for r in records}
    old = json.loads(path.read_text()).get("trials", []) if path.exists() else []
    merged = [r for r in old if (r.get("run_dir") not in mine or r.get("run_dir") is None)
              and (experiment is None or r.get("experiment") != experiment)]
    return sorted(merged + records, key=_sort_key)


def write_sweep_json(out: Path, records: list[dict], experiment: str, spec: dict,
                     elapsed_s: float):
    """Rewrite ``out/sweep.json`` with ``records`` (merged with the other experiments') and the
    experiment's ``spec`` beside the others'."""
    path = out / "sweep.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    experiments = {**old.get("experiments", {}), experiment: spec}
    text = json.dumps({"elapsed_s": round(elapsed_s, 1), "experiments": experiments,
                       "trials": merge_records(path, records, experiment)}, indent=1, default=str)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)  # a reader never sees half a file


def held_out_curve(rec: dict) -> list[list] | None:
    """A finished trial's held-out curve from its run's ``run.json``: ``[env steps, validation
    cost]`` at each periodic evaluation of its training (cost to 6 significant digits); None when
    the run recorded none (a pruned or errored trial, or a run directory no longer there)."""
    run = Path(rec["run_dir"]) / "run.json" if rec.get("run_dir") else None
    if run is None or not run.is_file():
        return None
    curve = json.loads(run.read_text()).get("curve") or []
    return [[int(p["steps"]), float(f"{p['cost']:.6g}")] for p in curve] or None


def _summary_trial(r: dict) -> dict:
    return {"run": Path(r["run_dir"]).name if r.get("run_dir") else None,
            "seed": r.get("seed"), "sampled": r.get("sampled"), "status": r.get("status"),
            "steps": r.get("all_seeds_steps") or r.get("num_timesteps"), "cpu_s": r.get("cpu_s"),
            "validation_cost": r.get("validation_cost"),
            "milestones": [{k: p[k] for k in ("milestone", "steps", "validation_cost",
                                              "shipped_cost", "final")
                            if k in p} for p in r.get("milestones") or []],
            "error": r.get("error"), "seed_costs": r.get("seed_costs"),
            "curve": held_out_curve(r) if r.get("status") == "finished" else None}


def reference_costs(env_id: str, n_episodes: int, env_kwargs: dict | None = None) -> dict:
    """The baselines on the trials' own validation episodes (``reset(seed=VALIDATION.start + i)``,
    i < ``n_episodes``): SDRE-alpha at the task's alpha of ``hyperparams.yaml`` and the PD law
    at its default gains, each's mean cost and its per-episode costs, so a search's trials read
    against what the classical side gets on the same starts."""
    from ..control.baselines import PDPolicy, make_sdre
    from ..evaluation.envs import make_env
    from ..evaluation.heldout import heldout_costs
    from .hyperparams import sdre_alpha_for

    env = make_env(env_id, env_kwargs)
    alpha = float(sdre_alpha_for(env_id))
    out = {}
    for name, policy in (("sdre_alpha", make_sdre(env, alpha=alpha)), ("pd", PDPolicy(env))):
        costs = heldout_costs(policy, env_id, n_episodes, VALIDATION.start, env_kwargs)
        out[name] = {"mean_cost": float(costs.mean()), "costs": [float(c) for c in costs]}
    out["sdre_alpha"]["alpha"] = alpha
    return out


def _same_point(sampled, point) -> bool:
    """Whether a trial's sampled values are the search's ``point`` (floats to 1e-12 relative)."""
    if not sampled or not point or set(sampled) != set(point):
        return False
    return all(math.isclose(float(sampled[k]), float(point[k]), rel_tol=1e-12)
               if isinstance(point[k], (int, float)) and not isinstance(point[k], bool)
               else sampled[k] == point[k] for k in point)


def summary(out, references: bool = True) -> dict:
    """The committable summary of the sweep directory ``out`` (its ``sweep.json``): per
    experiment its settings (search space, pruning, validation episodes), every trial's sampled
    values, status, env steps, CPU core-seconds and validation cost at each milestone (a
    finished trial's held-out curve too, :func:`held_out_curve`), the
    chosen trial of a search (the finished one of lowest validation cost; a grid chooses
    nothing), and, for an experiment of one
    task, the baselines' costs on the same validation episodes (:func:`reference_costs`;
    ``references=False`` leaves them out). No absolute paths."""
    path = Path(out) / "sweep.json"
    if not path.exists():
        raise ValueError(f"--out {out}: no sweep.json there (run the sweep first)")
    data = json.loads(path.read_text())
    specs = data.get("experiments", {})
    names = sorted({r.get("experiment") or "unrecorded" for r in data.get("trials", [])})
    experiments = []
    for name in names:
        trials = [_summary_trial(r) for r in data["trials"]
                  if (r.get("experiment") or "unrecorded") == name]
        finished = [t for t in trials if t["status"] == "finished"
                    and t["validation_cost"] is not None]
        spec = specs.get(name, {})
        first = (spec.get("first_point") or {}).get("point")
        # a tie keeps the settings the search started from (its first point), then the earliest
        # a grid runs the settings it names on each of its seeds: it chooses nothing
        chosen = min(finished, key=lambda t: (t["validation_cost"],
                                              not _same_point(t.get("sampled"), first))
                     ) if finished and spec.get("mode") != "grid" else None
        counts = {}
        for t in trials:
            counts[t["status"]] = counts.get(t["status"], 0) + 1
        env_ids = sorted({t["env_id"] for t in data["trials"] if t.get("env_id")
                          and (t.get("experiment") or "unrecorded") == name})
        refs = None
        if references and len(env_ids) == 1 and spec.get("validation_episodes"):
            refs = reference_costs(env_ids[0], int(spec["validation_episodes"]),
                                   spec.get("env_kwargs") or None)
        experiments.append({
            "name": name, **{k: v for k, v in spec.items() if k != "out"},
            "references": refs,
            "trials": trials, "status_counts": counts,
            "total_steps": sum(int(t["steps"] or 0) for t in trials),
            "total_cpu_s": round(sum(float(t["cpu_s"] or 0) for t in trials), 1),
            "chosen": None if chosen is None else chosen["run"]})
    return {"format": SUMMARY_FORMAT, "validation_first_seed": VALIDATION.start,
            "experiments": experiments}


def export_summary(out, file) -> Path:
    """Write :func:`summary` of ``out`` to ``file`` (JSON); returns its path."""
    file = Path(file)
    file.parent.mkdir(parents=True, exist_ok=True)
    file.write_text(json.dumps(summary(out), indent=1) + "\n")
    return file
