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
(task, algorithm) drawn by Tune's Optuna searcher over the algorithm's space
(:func:`search_space`), minimising the validation cost; the first is the yaml entry's own
settings (:func:`incumbent_point`, recorded as the experiment's ``first_point``), so a search is
never worse than where it started (a tie keeps it, :func:`.sweep_records.summary`).

Seeds of a trial (search mode): one (the first of ``--seeds``) by default; ``--trial-seeds K``:
a trial that is not pruned then trains the next ``K - 1`` seeds too, each its own run, and its
cost is the mean of the K validation costs (the searcher learns that mean, and the choice is made
on it), so a setting that works for one seed only does not win the search.

Pruning (search mode): a trial is also scored on the validation seeds at fixed env-step
milestones of its training (:func:`search_milestones`: ``--prune-grace`` steps, times
``--prune-factor`` again and again below the trial's steps), each score reported to Tune as it is
measured; ASHA (:mod:`.tune_scheduler`, ``time_attr`` the env steps) stops a trial whose cost at
a milestone is worse than all but the best ``1/factor`` of the trials scored there.
``--no-prune`` trains every trial to its end (the milestones are still scored and recorded).
The searcher learns from a pruned trial's last milestone cost.

Resuming: the same command started again restores the Tune experiment (``Tuner.restore``),
grid or search: finished and pruned trials are not rerun, a search keeps its searcher's state
(Optuna's study: the samples drawn and their results) and its scheduler's rungs, and a trial
that was running resumes its run's checkpoint and reports its kept milestone scores again
(:mod:`.sweep_trial`).

Resources: one trial per core by default (``--cpus-per-trial 1``, ``torch`` one thread;
``--max-concurrent`` caps the trials at once); on a cluster pass ``--address``
(``ray.init(address=...)``), and the same command fans the trials out over its nodes.

Results: ``OUT/sweep.json`` lists every trial's settings, ``status`` (finished, pruned, error),
validation cost, env steps, CPU core-seconds (``cpu_s``: process CPU time, see
:mod:`.sweep_trial`), validation cost at each milestone, learning wall time and run directory,
and each experiment's settings; it is rewritten whenever a trial ends and at the end of each
sweep, so it holds every ended trial however the sweep was interrupted (and is complete once the
same command has run to its end), and an interrupted search can be exported. Several grids can share one OUT (say PPO first,
SAC later): each grid is its own Tune experiment (``OUT/tune_<digest of the grid>``), and
``sweep.json`` keeps the other grids' trials beside this one's. ``--export FILE.json`` writes
the committable summary of an OUT (:mod:`.sweep_records`; ``docs/_scripts/tuning.py`` renders
the ones in ``docs/data/tuning/``) and trains nothing.

Priority: Ray starts its workers at nice 15, so on a machine doing anything else a trial gets a
fraction of a core and its recorded wall time means little. A trial runs at the niceness of the
command that started the sweep (``nice`` in its record): the Ray this command starts on this
machine starts its workers so (``RAY_worker_niceness``, unless set); on a cluster the trial sets
it, and where the operating system refuses that (lowering niceness needs privileges), the trial
keeps Ray's and its record says so.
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
from .hyperparams import (ALGOS, base_algo, get_hyperparams, parse_kv,
                          sample_of_hyperparams)
from .sweep_records import export_summary, live_records, trial_record, write_sweep_json
from .sweep_trial import _finished, run_dir, run_trial, trial_dir  # noqa: F401  (the API)

#: Tune search spaces per algorithm (names are agents/rl/hyperparams.yaml keys; ``1-<key>``
#: samples one minus the key, ``agents.rl.hyperparams.hyperparams_of_sample``); the values are
#: (kind, low, high) with kind 'log' (log-uniform), 'uniform', 'int' or 'choice'. PPO's discount
#: and GAE factors are searched log-uniformly in their distance to 1: gamma in [0.98, 0.9999]
#: (horizons of 50 to 10,000 steps: Suppression's episodes are 3,590 steps and damp a mode over
#: ~1,500) and lambda in [0.9, 0.999].
SEARCH_SPACES = {
    "ppo": {"learning_rate": ("log", 1e-4, 3e-3), "n_epochs": ("int", 3, 15),
            "1-gamma": ("log", 1e-4, 2e-2), "1-gae_lambda": ("log", 1e-3, 1e-1),
            "clip_range": ("uniform", 0.1, 0.3), "ent_coef": ("log", 1e-6, 1e-2)},
    "sac": {"learning_rate": ("log", 1e-4, 3e-3), "batch_size": ("choice", (256, 512, 1024)),
            "gamma": ("uniform", 0.98, 0.999), "tau": ("log", 1e-3, 5e-2)},
    # fine-tuning SDRE-alpha's clone: PPO's space with steps ten times smaller allowed (a step
    # of PPO's own range can undo the clone in one update) and clipping down to 0.05
    "ppo_bc": {"learning_rate": ("log", 1e-5, 1e-3), "n_epochs": ("int", 3, 15),
               "1-gamma": ("log", 1e-4, 2e-2), "1-gae_lambda": ("log", 1e-3, 1e-1),
               "clip_range": ("uniform", 0.05, 0.3), "ent_coef": ("log", 1e-7, 1e-3)},
}


def search_space(algo: str) -> dict:
    """The search space of ``algo``: its own entry of :data:`SEARCH_SPACES`, else its base
    algorithm's."""
    return SEARCH_SPACES.get(algo) or SEARCH_SPACES[base_algo(algo)]


def incumbent_point(env_id: str, algo: str, hyperparams: dict | None = None):
    """The yaml entry's current values (with ``hyperparams`` on top) as a point of ``algo``'s
    search space (``1-<key>``: one minus the value), each clipped into its range: the search's
    first trial, so a search never chooses worse than the settings it started from. Returns
    ``(point, clipped)``, ``clipped``: ``{key: [value, clipped value]}`` for the values moved (an
    ``ent_coef`` of 0 onto the log range's lower end, ...)."""
    space = search_space(algo)
    values = sample_of_hyperparams(get_hyperparams(env_id, algo, hyperparams or {}), space)
    point, clipped = {}, {}
    for key, (kind, *args) in space.items():
        value = values[key]
        if kind == "choice":
            choices = list(args[0])
            inside = value if value in choices else min(choices, key=lambda c: abs(c - value))
        elif kind == "int":
            inside = int(min(max(int(value), args[0]), args[1]))
        else:
            inside = float(min(max(float(value), args[0]), args[1]))
        if inside != value:
            clipped[key] = [value, inside]
        point[key] = inside
    return point, clipped


def _experiment_name(spec: dict) -> str:
    """The Tune experiment of one grid: ``tune_`` + a digest of what defines its trials."""
    digest = hashlib.sha1(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()
    return "tune_" + digest[:12]


def _tune_trainable(config):
    from ray import tune
    # each milestone's cost goes to the scheduler (which may stop the trial there) and searcher
    tune.report(run_trial(config, report=tune.report))


def _search_space(algo: str):
    from ray import tune
    space = {}
    for key, (kind, *args) in search_space(algo).items():
        if kind == "log":
            space[key] = tune.loguniform(*args)
        elif kind == "uniform":
            space[key] = tune.uniform(*args)
        elif kind == "int":
            space[key] = tune.randint(args[0], args[1] + 1)
        else:
            space[key] = tune.choice(list(args[0]))
    return space


def _space_spec(algo: str) -> dict:
    """The search space of ``algo`` as recorded: ``{key: [kind, low, high]}`` or
    ``{key: ["choice", [values]]}``."""
    return {k: [kind, *args] if kind != "choice" else [kind, list(args[0])]
            for k, (kind, *args) in search_space(algo).items()}


def search_milestones(timesteps: int, grace: int | None = None, factor: float = 3,
                      align: int | None = None) -> list[int]:
    """The env-step counts at which a search's trial is scored on the validation seeds before its
    end (and may be pruned): ASHA's rungs ``grace * factor**k`` below ``timesteps``; ``grace``
    default ``timesteps / factor**2`` (two rungs). ``align``: the grace, then each rung, rounded
    up to a multiple of it (a ``keep_best`` run's ``eval_freq``, so that the policy a milestone
    measures is one the run can ship; with an integer factor the rungs stay ASHA's own,
    ``grace * factor**k``), rungs at or past ``timesteps`` dropped."""
    if not factor > 1:
        raise ValueError(f"prune_factor = {factor!r} must be a number in (1, inf)")
    grace = int(-(-timesteps // factor ** 2)) if grace is None else int(grace)
    if not 1 <= grace < timesteps:
        raise ValueError(f"prune_grace = {grace!r} must be an integer in [1, {timesteps}) "
                         f"(env steps, below the trial's {timesteps})")
    from math import ceil
    if align:
        grace = -(-grace // int(align)) * int(align)
        if grace >= timesteps:
            raise ValueError(f"prune_grace rounded up to eval_freq = {int(align)} is {grace}, not "
                             f"below the trial's {timesteps} env steps: give fewer --prune-grace "
                             "steps, a smaller eval_freq or more timesteps")
    out, k = [], 0
    while grace * factor ** k < timesteps:
        out.append(int(ceil(grace * factor ** k)))
        k += 1
    if align:
        out = sorted({-(-m // int(align)) * int(align) for m in out})
        out = [m for m in out if m < timesteps]
    return out


def sweep(env_ids, algos, seeds, out, timesteps: int | None = None, search: str | None = None,
          samples: int = 8, cpus_per_trial: float = 1.0, address: str | None = None,
          validation_episodes: int = DEFAULT_VALIDATION_EPISODES, env_kwargs: dict | None = None,
          hyperparams: dict | None = None, verbose: int = 1, prune: bool = True,
          prune_grace: int | None = None, prune_factor: float = 3,
          max_concurrent: int | None = None, trial_seeds: int = 1) -> list[dict]:
    """Run the trials on Ray Tune (see the module doc); returns every trial's record.
    ``hyperparams``: overrides applied to every trial (on top of the yaml's). Search mode:
    ``prune`` (ASHA on the milestones of :func:`search_milestones` with ``prune_grace``,
    ``prune_factor``); ``trial_seeds``: training seeds of a trial that reaches its end (the
    first seed's milestones prune, the final cost is the mean over the seeds); ``max_concurrent``:
    trials at once (None: as the CPUs allow)."""
    import ray
    from ray import tune

    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for s in seeds:
        seed_ranges.TRAINING.check(int(s), 1, what=f"sweep seed {s}")
    if isinstance(trial_seeds, bool) or not isinstance(trial_seeds, int) or trial_seeds < 1:
        raise ValueError(f"trial_seeds = {trial_seeds!r} must be an integer in [1, inf)")
    if trial_seeds > 1:
        if search is None:
            raise ValueError("trial_seeds > 1 needs --search (a grid names its seeds with --seeds)")
        seed_ranges.TRAINING.check(int(seeds[0]), int(trial_seeds),
                                   what=f"{trial_seeds} trial seeds from {seeds[0]}")
    if max_concurrent is not None and int(max_concurrent) < 1:
        raise ValueError(f"max_concurrent = {max_concurrent!r} must be None or an integer in "
                         "[1, inf)")
    base = {"out": str(out), "timesteps": timesteps, "validation_episodes": validation_episodes,
            "env_kwargs": env_kwargs or None, "hyperparams": hyperparams or None}
    defining = {**base, "env_ids": list(env_ids), "algos": list(algos),
                "seeds": [int(s) for s in seeds], "search": search,
                "samples": int(samples) if search else None}
    spec = {"mode": "grid" if search is None else "search", "env_ids": list(env_ids),
            "algos": list(algos), "seeds": [int(s) for s in seeds], "timesteps": timesteps,
            "validation_episodes": int(validation_episodes),
            "validation_first_seed": seed_ranges.VALIDATION.start,
            "env_kwargs": env_kwargs or None, "hyperparams": hyperparams or None}
    scheduler = None
    if search is None:
        space = {**base, "env_id": tune.grid_search(list(env_ids)),
                 "algo": tune.grid_search(list(algos)), "seed": tune.grid_search(list(seeds))}
    elif search == "optuna":
        from ray.tune.search.optuna import OptunaSearch
        if len(env_ids) != 1 or len(algos) != 1:
            raise ValueError("--search optuna tunes one (task, algorithm) at a time: give one "
                             "--env and one --algo")
        hp = get_hyperparams(env_ids[0], algos[0], hyperparams or {})
        max_t = int(timesteps or hp["n_timesteps"])
        # a keep_best trial is pruned on the policy it would ship: measured where it evaluates
        align = int(hp["eval_freq"]) if hp.get("keep_best") and hp.get("eval_freq") else None
        milestones = search_milestones(max_t, prune_grace, prune_factor, align=align)
        defining["pruning"] = [bool(prune), milestones]
        first, clipped = incumbent_point(env_ids[0], algos[0], hyperparams)
        defining["first_point"] = first
        if trial_seeds > 1:  # (a one-seed search keeps the experiment name it always had)
            defining["trial_seeds"] = int(trial_seeds)
        spec.update({"searcher": "optuna", "samples": int(samples), "searcher_seed": int(seeds[0]),
                     "timesteps": max_t, "space": _space_spec(algos[0]), "milestones": milestones,
                     "pruning": {"scheduler": "ASHA", "time_attr": "num_timesteps",
                                 "grace_period": milestones[0], "reduction_factor": prune_factor,
                                 "max_t": max_t} if prune else None,
                     "first_point": {"point": first, "clipped": clipped},
                     "trial_seeds": [int(seeds[0]) + k for k in range(int(trial_seeds))]})
        space = {**base, "env_id": env_ids[0], "algo": algos[0], "seed": int(seeds[0]),
                 "milestones": milestones, "sampled": _search_space(algos[0]),
                 "trial_seeds": int(trial_seeds)}
    else:
        raise ValueError(f"search = {search!r} is not one of None, 'optuna'")
    name = _experiment_name(defining)
    base["nice"] = os.getpriority(os.PRIO_PROCESS, 0)
    space["nice"] = base["nice"]
    if search is None:
        tune_config = tune.TuneConfig(max_concurrent_trials=max_concurrent)
    else:
        if prune:
            from .tune_scheduler import ResumableASHA
            scheduler = ResumableASHA(out / name / "pruning_state.json", time_attr="num_timesteps",
                                      max_t=max_t, grace_period=milestones[0],
                                      reduction_factor=prune_factor)
        # the first trial is the entry's own settings (Optuna names a nested key "sampled/key")
        searcher = OptunaSearch(seed=int(seeds[0]), points_to_evaluate=[
            {f"sampled/{k}": v for k, v in first.items()}])
        tune_config = tune.TuneConfig(search_alg=searcher,
                                      scheduler=scheduler, metric="validation_cost", mode="min",
                                      num_samples=int(samples),
                                      max_concurrent_trials=max_concurrent)
    if not ray.is_initialized():
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=verbose > 1)
        else:
            # this machine's Ray starts its workers (the trials, imports included) at this
            # command's niceness instead of its default 15
            os.environ.setdefault("RAY_worker_niceness", str(base["nice"]))
            ray.init(num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=verbose > 1)
    trainable = tune.with_resources(_tune_trainable, {"cpu": float(cpus_per_trial)})
    t0 = time.time()
    # sweep.json is written as trials end, so an interrupted sweep (a session's end) leaves
    # every ended trial recorded and exportable; the end of the sweep rewrites it from Tune's
    # results
    write_sweep_json(out, [], name, spec, 0.0)
    callback = _RecordsOnTrialEnd(out, name, spec, t0)
    if tune.Tuner.can_restore(str(out / name)):
        # a search's restore brings back its searcher (Optuna's study: what it sampled and
        # learnt) and its scheduler's rungs (tune_scheduler); finished trials are not rerun
        tuner = tune.Tuner.restore(str(out / name), trainable, resume_unfinished=True,
                                   resume_errored=True)
        # the restored run config (and the callback pickled in it) is the stored one; this
        # sweep's callback (its clock) replaces it where Tune's internals let it
        local = getattr(tuner, "_local_tuner", None)
        if getattr(local, "_run_config", None) is not None:
            local._run_config.callbacks = [callback]
    else:
        tuner = tune.Tuner(trainable, param_space=space, tune_config=tune_config,
                           run_config=tune.RunConfig(name=name, storage_path=str(out),
                                                     verbose=verbose, callbacks=[callback]))
    grid = tuner.fit()
    records = sorted((trial_record(result, name) for result in grid),
                     key=lambda r: (str(r.get("env_id")), str(r.get("algo")), r.get("seed") or 0,
                                    str(r.get("sampled"))))
    write_sweep_json(out, records, name, spec, time.time() - t0)
    return records


def _records_callback_class():
    from ray import tune

    class RecordsOnTrialEnd(tune.Callback):
        """Rewrites ``OUT/sweep.json`` from the experiment's trials whenever one ends."""

        def __init__(self, out, name, spec, t0):
            self.out, self.name, self.spec, self.t0 = out, name, spec, t0

        def _write(self, trials):
            write_sweep_json(self.out, live_records(trials, self.name), self.name, self.spec,
                             time.time() - self.t0)

        def on_trial_complete(self, iteration, trials, trial, **info):
            self._write(trials)

        def on_trial_error(self, iteration, trials, trial, **info):
            self._write(trials)
    return RecordsOnTrialEnd


def _RecordsOnTrialEnd(out, name, spec, t0):
    return _records_callback_class()(out, name, spec, t0)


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
    ap.add_argument("--prune", action=argparse.BooleanOptionalAction, default=True,
                    help="--search: stop trials that are worse than the others at a milestone "
                         "(Tune's ASHA; --no-prune trains every trial to its end)")
    ap.add_argument("--prune-grace", type=int, default=None, metavar="STEPS",
                    help="--search: the first milestone, env steps (default: timesteps / "
                         "factor**2; a keep_best trial's milestones rounded up to its eval_freq)")
    ap.add_argument("--prune-factor", type=float, default=3,
                    help="--search: the milestones' ratio, ASHA's reduction factor (keeps the "
                         "best 1/factor at each)")
    ap.add_argument("--trial-seeds", type=int, default=1, metavar="K",
                    help="--search: a trial that reaches its end trains K seeds (the first of "
                         "--seeds and the next ones), its cost their mean; the first seed's "
                         "milestones prune")
    ap.add_argument("--max-concurrent", type=int, default=None,
                    help="trials at once (default: as many as the CPUs allow)")
    ap.add_argument("--cpus-per-trial", type=float, default=1.0)
    ap.add_argument("--address", default=None, help="Ray cluster address (default: this machine)")
    ap.add_argument("--validation-episodes", type=int, default=DEFAULT_VALIDATION_EPISODES)
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    ap.add_argument("--hyperparams", nargs="*", default=[], metavar="KEY=VALUE",
                    help="overrides of every trial (on top of agents/rl/hyperparams.yaml)")
    ap.add_argument("--export", default=None, metavar="FILE.json",
                    help="write the compact summary of the sweep in --out to FILE.json and stop "
                         "(nothing is trained; docs/data/tuning/ holds the committed ones)")
    args = ap.parse_args(argv)
    if args.export:
        print(f"wrote {export_summary(args.out, args.export)}")
        return 0
    env_ids = args.env or list(BENCHMARK_IDS)
    records = sweep(env_ids, args.algo, args.seeds, args.out, args.timesteps, args.search,
                    args.samples, args.cpus_per_trial, args.address, args.validation_episodes,
                    parse_kv(args.env_kwargs) or None, parse_kv(args.hyperparams) or None,
                    prune=args.prune, prune_grace=args.prune_grace,
                    prune_factor=args.prune_factor, max_concurrent=args.max_concurrent,
                    trial_seeds=args.trial_seeds)
    failed = [r for r in records if r.get("error")]
    for r in records:
        print(f"{r.get('env_id')} {r.get('algo')} seed {r.get('seed')} {r.get('sampled') or ''}: "
              f"{r.get('status')} at {r.get('num_timesteps')} steps, validation cost "
              f"{r.get('validation_cost', float('nan')):.2f}, {r.get('cpu_s', float('nan')):.0f} "
              "CPU s" + (f"  ERROR {r['error']}" if r.get("error") else ""))
    pruned = sum(r.get("status") == "pruned" for r in records)
    print(f"{len(records)} trials, {pruned} pruned, {len(failed)} failed; results in "
          f"{Path(args.out) / 'sweep.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
