"""The benchmark's training runs as Ray Tune trials: ``python -m agents.sweep``.

A trial is one ``train.py`` run (:func:`agents.rl.training.train`) of one (task, algorithm,
seed), in its own directory ``OUT/runs/<algo>_<Task>_seed<S>/`` with that run's checkpoints. A trial
resumes its own checkpoint when it is started again, and a finished run (its ``run.json`` holds
the full step count) is not trained again: stopping a sweep (Ctrl-C, a crash, the end of a
session) and starting the same command again loses no finished trial and at most one checkpoint
interval of each running one. At its end a trial scores the agent on the **validation** seeds
(:data:`agents.evaluation.seeds.VALIDATION`): the number a search or a checkpoint choice may use.
Test seeds are never touched here (``agents.benchmark`` reports on them).

Grid mode (default): every task (by default :data:`agents.evaluation.envs.BENCHMARK_IDS`, each task
at its newest version) x algorithm x seed, with the yaml defaults
(``agents/rl/hyperparams.yaml``). Search mode (``--search optuna``): ``--samples`` trials of one
(task, algorithm) drawn by Tune's Optuna searcher over :data:`SEARCH_SPACES`, minimising the
validation cost.

Resources: one trial per core by default (``--cpus-per-trial 1``, ``torch`` one thread); on a
cluster pass ``--address`` (``ray.init(address=...)``), and the same command fans the trials
out over its nodes.

Results: ``OUT/sweep.json`` lists every trial's settings, validation cost, steps, learning wall
time and run directory; it is rewritten at the end of each sweep, so it is complete however many
times the sweep was interrupted. Several grids can share one OUT (say PPO first, SAC later): each
grid is its own Tune experiment (``OUT/tune_<digest of the grid>``), and ``sweep.json`` keeps the
other grids' trials beside this one's.

Priority: Ray starts its workers at nice 15, so on a machine doing anything else a trial gets a
fraction of a core and its recorded wall time means little. A trial runs at the niceness of the
command that started the sweep (``nice`` in its record); where the operating system refuses
that (lowering niceness needs privileges), the trial keeps Ray's and its record says so.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from pathlib import Path

import tss_gym  # noqa: F401  (registers the IDs in the trials too)

from ..evaluation import seeds as seed_ranges
from ..evaluation.seeds import DEFAULT_VALIDATION_EPISODES
from ..evaluation.envs import BENCHMARK_IDS
from ..evaluation.heldout import heldout_costs
from ..evaluation.loading import algo_class
from .config import TrainConfig
from ..control.residual import ResidualSpec
from .hyperparams import ALGOS, base_algo, get_hyperparams, parse_kv
from .training import train

#: Tune search spaces per algorithm (names are agents/rl/hyperparams.yaml keys); the values are
#: (kind, low, high) with kind 'log' (log-uniform), 'uniform', 'int' or 'choice'.
SEARCH_SPACES = {
    "ppo": {"learning_rate": ("log", 1e-4, 3e-3), "n_epochs": ("int", 3, 15),
            "gamma": ("uniform", 0.98, 0.999), "ent_coef": ("log", 1e-6, 1e-2)},
    "sac": {"learning_rate": ("log", 1e-4, 3e-3), "batch_size": ("choice", (256, 512, 1024)),
            "gamma": ("uniform", 0.98, 0.999), "tau": ("log", 1e-3, 5e-2)},
}


def run_dir(out, env_id: str, algo: str, seed: int) -> Path:
    """The run directory of one trial."""
    return Path(out).resolve() / "runs" / f"{algo}_{env_id.split('/')[-1]}_seed{int(seed)}"


def _finished(run: Path, timesteps: int | None) -> dict | None:
    """The run's ``run.json`` when it holds a finished run of ``timesteps`` steps, else None."""
    path = run / "run.json"
    if not path.exists():
        return None
    info = json.loads(path.read_text())
    if timesteps is not None and int(info.get("num_timesteps", -1)) < int(timesteps):
        return None
    return info


def run_trial(config: dict) -> dict:
    """One trial: train (or resume, or reuse a finished run), then the validation cost.

    ``config``: ``env_id``, ``algo``, ``seed``, ``out``; optional ``timesteps`` (None: the
    yaml's), ``hyperparams`` (overrides of every trial), ``sampled`` (a search's sample, which
    also names the run directory), ``env_kwargs``, ``validation_episodes``. Returns the metrics
    (also reported to Tune when run inside a trial)."""
    import torch

    torch.set_num_threads(1)
    nice = _set_niceness(config.get("nice"))
    env_id, algo, seed = config["env_id"], config["algo"], int(config["seed"])
    sampled = dict(config.get("sampled") or {})
    overrides = {**dict(config.get("hyperparams") or {}), **sampled}
    run = run_dir(config["out"], env_id, algo, seed)
    if sampled:  # a searched sample: its own directory
        tag = "_".join(f"{k}={sampled[k]:.4g}" if isinstance(sampled[k], float)
                       else f"{k}={sampled[k]}" for k in sorted(sampled))
        run = run.with_name(run.name + "_" + tag)
    hp = get_hyperparams(env_id, algo, overrides)
    timesteps = config.get("timesteps") or hp.get("n_timesteps")
    seed_ranges.check_training_block(seed, int(hp.get("n_envs", 1)))
    info = _finished(run, timesteps)
    reused = info is not None
    if info is None:
        _, info = train(TrainConfig(env_id, algo, timesteps, seed, run, hyperparams=overrides,
                                    env_kwargs=config.get("env_kwargs") or {}, resume=True,
                                    command=f"python -m agents.sweep (trial {run.name})"),
                        printer=lambda *a, **k: None)
    model = algo_class(base_algo(algo), hp.get("algo_class")).load(run / info["model"],
                                                                   device="cpu")
    n_val = int(config.get("validation_episodes") or DEFAULT_VALIDATION_EPISODES)
    residual = ResidualSpec.from_dict(info["residual"]) if info.get("residual") else None
    costs = heldout_costs(model, env_id, n_val, seed_ranges.VALIDATION.start,
                          config.get("env_kwargs"), residual=residual)
    metrics = {"validation_cost": float(costs.mean()), "validation_episodes": n_val,
               "num_timesteps": int(info["num_timesteps"]), "wall_s": float(info.get("wall_s", 0)),
               "run_dir": str(run), "reused": reused, "nice": nice}
    (run / "validation.json").write_text(json.dumps({**metrics, "costs": costs.tolist(),
                                                     "first_seed": seed_ranges.VALIDATION.start},
                                                    indent=1))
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


def _experiment_name(spec: dict) -> str:
    """The Tune experiment of one grid: ``tune_`` + a digest of what defines its trials."""
    digest = hashlib.sha1(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()
    return "tune_" + digest[:12]


def _merge_records(path: Path, records: list[dict]) -> list[dict]:
    """This sweep's records plus the other grids' already in ``path``, one per run directory."""
    mine = {r.get("run_dir") for r in records}
    old = json.loads(path.read_text()).get("trials", []) if path.exists() else []
    return [r for r in old if r.get("run_dir") not in mine or r.get("run_dir") is None] + records


def _tune_trainable(config):
    from ray import tune
    tune.report(run_trial(config))


def _search_space(algo: str):
    from ray import tune
    space = {}
    for key, (kind, *args) in SEARCH_SPACES[base_algo(algo)].items():
        if kind == "log":
            space[key] = tune.loguniform(*args)
        elif kind == "uniform":
            space[key] = tune.uniform(*args)
        elif kind == "int":
            space[key] = tune.randint(args[0], args[1] + 1)
        else:
            space[key] = tune.choice(list(args[0]))
    return space


def sweep(env_ids, algos, seeds, out, timesteps: int | None = None, search: str | None = None,
          samples: int = 8, cpus_per_trial: float = 1.0, address: str | None = None,
          validation_episodes: int = DEFAULT_VALIDATION_EPISODES, env_kwargs: dict | None = None,
          hyperparams: dict | None = None, verbose: int = 1) -> list[dict]:
    """Run the trials on Ray Tune (see the module doc); returns every trial's record.
    ``hyperparams``: overrides applied to every trial (on top of the yaml's)."""
    import ray
    from ray import tune

    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for s in seeds:
        seed_ranges.TRAINING.check(int(s), 1, what=f"sweep seed {s}")
    base = {"out": str(out), "timesteps": timesteps, "validation_episodes": validation_episodes,
            "env_kwargs": env_kwargs or None, "hyperparams": hyperparams or None}
    name = _experiment_name({**base, "env_ids": list(env_ids), "algos": list(algos),
                             "seeds": [int(s) for s in seeds], "search": search,
                             "samples": int(samples) if search else None})
    base["nice"] = os.getpriority(os.PRIO_PROCESS, 0)
    if search is None:
        space = {**base, "env_id": tune.grid_search(list(env_ids)),
                 "algo": tune.grid_search(list(algos)), "seed": tune.grid_search(list(seeds))}
        tune_config = tune.TuneConfig(max_concurrent_trials=None)
    elif search == "optuna":
        from ray.tune.search.optuna import OptunaSearch
        if len(env_ids) != 1 or len(algos) != 1:
            raise ValueError("--search optuna tunes one (task, algorithm) at a time: give one "
                             "--env and one --algo")
        space = {**base, "env_id": env_ids[0], "algo": algos[0], "seed": int(seeds[0]),
                 "sampled": _search_space(algos[0])}
        tune_config = tune.TuneConfig(search_alg=OptunaSearch(seed=int(seeds[0])),
                                      metric="validation_cost", mode="min",
                                      num_samples=int(samples))
    else:
        raise ValueError(f"search = {search!r} is not one of None, 'optuna'")
    if not ray.is_initialized():
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=verbose > 1)
        else:
            ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=verbose > 1)
    trainable = tune.with_resources(_tune_trainable, {"cpu": float(cpus_per_trial)})
    if search is None and tune.Tuner.can_restore(str(out / name)):
        tuner = tune.Tuner.restore(str(out / name), trainable, resume_unfinished=True,
                                   resume_errored=True)
    else:
        tuner = tune.Tuner(trainable, param_space=space, tune_config=tune_config,
                           run_config=tune.RunConfig(name=name, storage_path=str(out),
                                                     verbose=verbose))
    t0 = time.time()
    grid = tuner.fit()
    records = []
    for result in grid:
        rec = {"error": None if result.error is None else repr(result.error)}
        cfg = result.config or {}
        rec.update({k: cfg.get(k) for k in ("env_id", "algo", "seed", "sampled")})
        rec.update(result.metrics or {})
        records.append({k: v for k, v in rec.items() if not k.startswith(("time_", "config"))
                        and k not in ("timestamp", "date", "hostname", "node_ip", "pid",
                                      "training_iteration", "done", "trial_id", "experiment_tag",
                                      "checkpoint_dir_name", "should_checkpoint",
                                      "iterations_since_restore")})
    records.sort(key=lambda r: (str(r.get("env_id")), str(r.get("algo")), r.get("seed") or 0,
                                str(r.get("sampled"))))
    merged = _merge_records(out / "sweep.json", records)
    merged.sort(key=lambda r: (str(r.get("env_id")), str(r.get("algo")), r.get("seed") or 0,
                               str(r.get("sampled"))))
    (out / "sweep.json").write_text(json.dumps({"elapsed_s": round(time.time() - t0, 1),
                                                "trials": merged}, indent=1, default=str))
    return records


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", nargs="+", default=None,
                    help="IDs (default: every task at its newest version, "
                         "agents.evaluation.envs.BENCHMARK_IDS; name a -v0 to run it)")
    ap.add_argument("--algo", nargs="+", default=["ppo", "sac"], choices=ALGOS)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4],
                    help="training seeds (the training range of agents.evaluation.seeds)")
    ap.add_argument("--timesteps", type=int, default=None, help="steps per run (default: yaml)")
    ap.add_argument("--out", default="runs/sweep", help="sweep directory (resumes there)")
    ap.add_argument("--search", choices=("optuna",), default=None,
                    help="hyperparameter search with Tune's Optuna searcher (one --env/--algo)")
    ap.add_argument("--samples", type=int, default=8, help="searched trials (--search)")
    ap.add_argument("--cpus-per-trial", type=float, default=1.0)
    ap.add_argument("--address", default=None, help="Ray cluster address (default: this machine)")
    ap.add_argument("--validation-episodes", type=int, default=DEFAULT_VALIDATION_EPISODES)
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    ap.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                    help="overrides of every trial (on top of agents/rl/hyperparams.yaml)")
    args = ap.parse_args(argv)
    env_ids = args.env or list(BENCHMARK_IDS)
    records = sweep(env_ids, args.algo, args.seeds, args.out, args.timesteps, args.search,
                    args.samples, args.cpus_per_trial, args.address, args.validation_episodes,
                    parse_kv(args.env_kwargs) or None, parse_kv(args.hyperparams) or None)
    failed = [r for r in records if r.get("error")]
    for r in records:
        print(f"{r.get('env_id')} {r.get('algo')} seed {r.get('seed')}: validation cost "
              f"{r.get('validation_cost', float('nan')):.2f}"
              + (f"  ERROR {r['error']}" if r.get("error") else ""))
    print(f"{len(records)} trials, {len(failed)} failed; results in {Path(args.out) / 'sweep.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
