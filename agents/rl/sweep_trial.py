"""One trial of :mod:`agents.rl.sweep`: train (or resume, or reuse) a run, measure its validation
cost at the search's milestones and at the end, and say what it cost.

Files of a trial, beside the run's own (``run.json``, ``checkpoints/``, the agent):

- ``milestones.json``: the validation cost at each milestone reached (``points``: ``milestone``,
  the ``steps`` at which it was measured, ``validation_cost``, ``cpu_s``; for a ``keep_best``
  run ``shipped_cost``, the cost of the policy it would ship if stopped there, the curve's best
  so far, which is what the scheduler and searcher get), rewritten after each one. A trial
  started again keeps the points its checkpoint descends from (measured at or before the
  checkpoint's step count), reports them again and measures only the later ones;
  a milestone its checkpoint or finished run has already passed unmeasured is listed in
  ``missing_milestones``, never filled with a later policy's cost.
- ``validation.json``: the finished run's validation cost, its per-episode costs and, on a task
  with a success criterion, each episode's success (``validation_success``: their rate).

Budget: ``cpu_s`` is the trial's CPU core-seconds, the process CPU time (``time.process_time``)
of training (the run's ``cpu_s``, over every invocation up to its last checkpoint), of the
held-out and milestone evaluations during training (``eval_cpu_s``) and of the final validation;
the start-up of each invocation (imports, building the envs) is not in it, nor the work of a
killed invocation after its last checkpoint. ``num_timesteps``: env steps reached.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ..control.residual import ResidualSpec
from ..evaluation import seeds as seed_ranges
from ..evaluation.envs import make_env
from ..evaluation.heldout import heldout_costs, heldout_episodes
from ..evaluation.loading import algo_class
from ..evaluation.seeds import DEFAULT_VALIDATION_EPISODES
from ..pretrained.sb3_zip import load_for_acting
from .checkpoints import read_checkpoint
from .config import TrainConfig
from .guided import residual_spec
from .hyperparams import base_algo, get_hyperparams, hyperparams_of_sample
from .monitor import Milestones
from .training import train


def run_dir(out, env_id: str, algo: str, seed: int) -> Path:
    """The run directory of one trial."""
    return Path(out).resolve() / "runs" / f"{algo}_{env_id.split('/')[-1]}_seed{int(seed)}"


def trial_dir(config: dict) -> Path:
    """The run directory of the trial ``config`` (a searched sample gets its own, named by it)."""
    run = run_dir(config["out"], config["env_id"], config["algo"], int(config["seed"]))
    sampled = dict(config.get("sampled") or {})
    if sampled:
        tag = "_".join(f"{k}={sampled[k]:.4g}" if isinstance(sampled[k], float)
                       else f"{k}={sampled[k]}" for k in sorted(sampled))
        run = run.with_name(run.name + "_" + tag)
    return run


def _finished(run: Path, timesteps: int | None) -> dict | None:
    """The run's ``run.json`` when it holds a finished run of ``timesteps`` steps, else None."""
    path = run / "run.json"
    if not path.exists():
        return None
    info = json.loads(path.read_text())
    if timesteps is not None and int(info.get("num_timesteps", -1)) < int(timesteps):
        return None
    return info


def _write_json(path: Path, data: dict):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def _kept_points(run: Path, reached: int, n_val: int) -> list[dict]:
    """The milestone points of ``run`` its current state descends from: measured at or before
    ``reached`` steps, on ``n_val`` validation episodes."""
    path = run / "milestones.json"
    if not path.exists():
        return []
    old = json.loads(path.read_text())
    if int(old.get("validation_episodes", -1)) != n_val:
        return []
    return [p for p in old.get("points", []) if int(p["steps"]) <= reached]


def _budget_cpu_s(clock_state: dict) -> float:
    return float(clock_state.get("cpu_s", 0.0)) + float(clock_state.get("eval_cpu_s", 0.0))


def run_trial(config: dict, report=None) -> dict:
    """One trial: train (or resume, or reuse a finished run), then the validation cost.

    ``config``: ``env_id``, ``algo``, ``seed``, ``out``; optional ``timesteps`` (None: the
    yaml's), ``hyperparams`` (overrides of every trial), ``sampled`` (a search's sample, which
    also names the run directory), ``env_kwargs``, ``validation_episodes``, ``milestones`` (env
    step counts at which the validation cost is measured during training, see the module doc),
    ``nice``. ``report``: called with each milestone's metrics (``validation_cost``,
    ``num_timesteps``, ``cpu_s``, ``milestone``, ``finished`` False) as it is measured, and with
    the kept ones of an earlier invocation first. Returns the final metrics (``finished`` True).
    ``trial_seeds`` K > 1: then the seeds ``seed + 1 .. seed + K - 1`` are trained too (no
    milestones) and the metrics' ``validation_cost`` is the mean of the K runs' (each run's own in
    its ``validation.json``), ``cpu_s`` their sum, ``all_seeds_steps`` their env steps and
    ``seed_costs`` each seed's cost; ``num_timesteps`` stays the first run's (the scheduler's
    clock)."""
    import torch

    torch.set_num_threads(1)
    nice = _set_niceness(config.get("nice"))
    env_id, algo, seed = config["env_id"], config["algo"], int(config["seed"])
    overrides = {**dict(config.get("hyperparams") or {}),
                 **hyperparams_of_sample(config.get("sampled") or {})}
    run = trial_dir(config)
    hp = get_hyperparams(env_id, algo, overrides)
    timesteps = int(config.get("timesteps") or hp.get("n_timesteps"))
    seed_ranges.check_training_block(seed, int(hp.get("n_envs", 1)))
    n_val = int(config.get("validation_episodes") or DEFAULT_VALIDATION_EPISODES)
    first_seed = seed_ranges.VALIDATION.start  # validation only: never a test seed
    env_kwargs = config.get("env_kwargs") or {}
    info = _finished(run, timesteps)
    reused = info is not None
    reached = int(info["num_timesteps"]) if reused else int((read_checkpoint(run) or {}).get(
        "num_timesteps", 0))
    points = _kept_points(run, reached, n_val)
    wanted = sorted(int(m) for m in config.get("milestones") or () if int(m) < timesteps)
    measured = {int(p["milestone"]) for p in points}
    missing = [m for m in wanted if m not in measured and m <= reached]
    pending = [m for m in wanted if m not in measured and m > reached]
    record = {"validation_episodes": n_val, "first_seed": first_seed, "points": points,
              "missing_milestones": missing}
    run.mkdir(parents=True, exist_ok=True)
    if wanted or (run / "milestones.json").exists():  # a grid's trial has none
        _write_json(run / "milestones.json", record)

    def metrics_of(point: dict) -> dict:
        # a keep_best run is scored as the policy it would ship if stopped there
        return {"validation_cost": point.get("shipped_cost", point["validation_cost"]),
                "num_timesteps": point["steps"],
                "cpu_s": point["cpu_s"], "milestone": point["milestone"], "finished": False,
                "run_dir": str(run)}

    for point in points:  # an earlier invocation's: the scheduler and searcher see them again
        if report is not None and int(point["milestone"]) in wanted:
            report(metrics_of(point))
    if info is None:
        spec = residual_spec(env_id, algo, hp)  # a residual run is scored as it acts

        def measure(model):
            return float(heldout_costs(model, env_id, n_val, first_seed, env_kwargs,
                                       residual=spec).mean())

        def on_milestone(n_steps, cost, clock_state):
            crossed = [m for m in pending if m <= n_steps and m not in measured]
            measured.update(crossed)
            point = {"milestone": max(crossed), "steps": int(n_steps), "validation_cost": cost,
                     "cpu_s": round(_budget_cpu_s(clock_state), 3)}
            if clock_state.get("keep_best_cost") is not None:
                point["shipped_cost"] = float(clock_state["keep_best_cost"])
            points.append(point)
            _write_json(run / "milestones.json", record)
            if report is not None:
                report(metrics_of(point))  # a pruned trial stops here (Tune raises SystemExit)

        _, info = train(TrainConfig(env_id, algo, timesteps, seed, run, hyperparams=overrides,
                                    env_kwargs=env_kwargs, resume=True,
                                    command=f"python -m agents.sweep (trial {run.name})"),
                        printer=lambda *a, **k: None,
                        milestones=Milestones(tuple(pending), measure, on_milestone)
                        if pending else None)
    spaces = make_env(env_id, config.get("env_kwargs"))
    model = load_for_acting(run / info["model"], algo_class(base_algo(algo), hp.get("algo_class")),
                            spaces)  # rebuilt for acting: nothing unpickled
    spaces.close()
    residual = ResidualSpec.from_dict(info["residual"]) if info.get("residual") else None
    cpu0 = time.process_time()
    scored = heldout_episodes(model, env_id, n_val, first_seed, config.get("env_kwargs"),
                              residual=residual)
    costs, success = scored["costs"], scored["success"]
    validation_cpu_s = time.process_time() - cpu0
    metrics = {"validation_cost": float(costs.mean()), "validation_episodes": n_val,
               "num_timesteps": int(info["num_timesteps"]), "wall_s": float(info.get("wall_s", 0)),
               "cpu_s": round(_budget_cpu_s(info) + validation_cpu_s, 3),
               "train_cpu_s": float(info.get("cpu_s", 0.0)),
               "eval_cpu_s": float(info.get("eval_cpu_s", 0.0)),
               "validation_cpu_s": round(validation_cpu_s, 3), "milestone": timesteps,
               "finished": True, "run_dir": str(run), "reused": reused, "nice": nice}
    if success is not None:  # the task's success criterion on the same starts
        metrics["validation_success"] = float(success.mean())
    _write_json(run / "validation.json", {**metrics, "costs": costs.tolist(),
                                          "success": None if success is None
                                          else [int(v) for v in success],
                                          "first_seed": first_seed})
    k = int(config.get("trial_seeds") or 1)
    if k > 1:  # the trial's other seeds, each its own (resumable) run, scored the same way
        runs = [metrics] + [run_trial({**config, "seed": seed + j, "milestones": None,
                                       "trial_seeds": 1}) for j in range(1, k)]
        metrics = {**metrics, "validation_cost": float(sum(r["validation_cost"] for r in runs) / k),
                   "cpu_s": round(sum(r["cpu_s"] for r in runs), 3),
                   "all_seeds_steps": sum(r["num_timesteps"] for r in runs),
                   "seed_costs": [{"seed": seed + j, "validation_cost": r["validation_cost"],
                                   "run": Path(r["run_dir"]).name} for j, r in enumerate(runs)]}
    return metrics


def _set_niceness(target: int | None) -> int:
    """Run this thread (the trial's; torch uses one) at niceness ``target`` where the system allows
    it; returns the niceness it runs at."""
    if target is not None and os.getpriority(os.PRIO_PROCESS, 0) != int(target):
        try:
            os.setpriority(os.PRIO_PROCESS, 0, int(target))
        except PermissionError:
            pass  # the record's "nice" shows the trial kept Ray's niceness
    return os.getpriority(os.PRIO_PROCESS, 0)
