"""The benchmark's test-seed evaluation: ``python -m agents.benchmark evaluate``.

``evaluate``: every finished run of a sweep directory (``agents.sweep``: ``SWEEP/runs/<algo>_<Task>
_seed<S>/`` with ``run.json`` and ``validation.json``) and the baselines of each of its tasks are
scored on the same ``--episodes`` **test** episodes (reset seeds ``agents.evaluation.seeds.TEST.start + i``);
one row per episode is appended to the CSV (``agents.benchmark.store.COLUMNS``). Baselines (``seed = -1``):

- ``zero``: zero torque; ``pd``: the PD law (``agents.control.baselines.PDPolicy``, untuned gains);
- ``pd_tuned``: the PD law with its gains chosen on **validation** episodes as SDRE's alpha is
  (:func:`~agents.benchmark.tuning.tune_pd_gains`): a grid of (kp scale, kd scale), multiples of
  the default proportional and derivative gains (``agents.control.baselines.PD_GAIN_SCALES`` on
  both axes by default), the point of the lowest mean validation cost. The grid, every point's
  validation cost, the choice, the env steps and the CPU seconds spent go to
  ``OUT/pd_tuning.json``; the rows carry the chosen scales (``pd_kp_scale``, ``pd_kd_scale``).
- ``sdre``: SDRE with alpha = 0;
- ``sdre_tuned``: SDRE with alpha chosen on **validation** episodes (reset seeds
  ``agents.evaluation.seeds.VALIDATION.start + i``) from a grid of multiples of the orbit rate omega0
  (``agents.control.sdre.defaults.ALPHA_GRID``): the alpha of the lowest mean validation cost (ties: the smaller alpha).
  The grid, every point's validation cost, the choice, the env steps and the CPU seconds spent go
  to ``OUT/sdre_tuning.json``.
- ``mpc``: nonlinear MPC (``agents.MPCPolicy``, its horizon chosen on validation episodes from
  ``mpc_horizon`` control intervals, see below; alpha = 0, the env's nominal model, the
  terminal climber constraint at its default deceleration) on the first ``mpc_episodes`` (M) test episodes only (a
  decision takes 0.07-0.6 s at horizon 30: docs/optimal.md); its rows carry the horizon, the IPOPT iterations and
  time summed over the episode's decisions, the climber constraint's deceleration
  (``mpc_climber_brake``), the formulation's version (``mpc_rules``) and the count of every solver outcome (``mpc_<outcome>``, see
  ``agents.control.mpc.defaults.MPC_COUNTS``).
- ``optimal``: the open-loop optimum (``agents.control.mpc.optimal.solve_optimal``: direct multiple shooting,
  IPOPT, perfect knowledge of the start and the model) on the first ``optimal_episodes`` (N) test
  episodes; its actions are replayed through the same evaluation loop (so the row has every
  metric, and its cost, checked against the solver's, is the env's). It is a *local* optimum of
  a nonconvex problem, never worse than the rollouts that seed it (SDRE, zero, the shipped PPO
  agent), the best cost known rather than a proven bound; its rows carry the status (``warm start kept: ...`` where IPOPT failed or did not
  improve), the warm start, IPOPT's iterations and time.

M = 0 or N = 0 leaves that baseline out. Both are incremental per episode: a larger M or N adds
the missing episodes only (each MPC episode is written when it ends); MPC rows of another
horizon or climber constraint than the current choice are refused, not mixed.

MPC's horizon is tuned like SDRE's alpha: given several horizons (``--mpc-horizon 30 60``, the
default), each task's MPC plays ``--mpc-validation-episodes`` validation episodes per horizon
(:func:`tune_mpc_horizon`) and the test rows use the horizon of the lowest validation cost; the
points and the choice go to ``OUT/mpc_tuning.json`` (kept per point: an interrupted tuning
resumes).

SDRE rows carry the episode's gain-route counts (``route_<name>``, see
``agents.control.sdre.controller.GAIN_ROUTES``).
Every episode's termination reason (``info['termination']`` at its last step; ``''`` for a
truncated episode) is recorded. The command is incremental: a (task, algo, seed) already in the
CSV is skipped, so it can be rerun as a sweep fills up.

The learned runs are those of every algorithm a sweep trains (``agents.rl.hyperparams.ALGOS``:
``ppo``, ``sac`` and the guided ``*_residual``, ``*_bc``), their rows carrying the class trained
(``algo_class``); a residual run plays its test episodes as
:class:`~agents.control.residual.ResidualPolicy` on the SDRE-alpha base its ``run.json`` records
(its rows' ``sdre_alpha`` and ``route_*`` are the base's). A run of another algorithm raises;
unfinished runs are named in the output and the result, not evaluated.

The agent shipped for a (task, algo) is the run with the lowest **validation** cost (from its
``validation.json``; test rows are never read for the choice): ``OUT/picks.json`` lists it with
every seed's validation cost, and ``--ship`` ships it as ``OUT/<algo>_<Task>.zip`` with its JSON
(``agents.rl.ship.ship``, plus the validation costs) and copies every seed's agent to
``OUT/seeds/<algo>_<Task>_seed<S>.zip``.

The report's data (from the CSV alone): :mod:`agents.benchmark.report`; the tables and the
figure of docs/benchmark.md: ``python docs/_scripts/benchmark.py``.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..evaluation import seeds as seed_ranges
from ..evaluation.envs import make_env, task_name
from .config import MPC, OPTIMAL, BASELINES, BenchmarkConfig
from .episodes import make_policy, optimal_test_rows, play_test_episodes
from .runs import copy_seeds, pick_by_validation, picks_record, run_policy, ship_picks, sweep_runs
from .store import _done_keys, _mpc_config_key, append_rows, mpc_config, read_rows
from .tuning import tune_mpc_into, tune_pd_gains, tune_sdre_alpha

def _check_count(name: str, value, n_episodes: int) -> int:
    """A number of episodes in [0, inf), at most the ``n_episodes`` test episodes (clipped)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} = {value!r} must be an integer in [0, inf) episodes")
    return min(int(value), int(n_episodes))



def evaluate(config: BenchmarkConfig, printer=print) -> dict:
    """The evaluation ``config`` describes (see the module doc and :class:`BenchmarkConfig`): the
    solver baselines on the first N / M of the ``n_episodes`` test episodes (0: left out; larger
    values are clipped to ``n_episodes``, the clipped count is what runs); MPC on ``mpc_tasks``
    only where given (MPC on the free orbit is slow, docs/optimal.md), at the horizon chosen per
    task on validation episodes when several are given (:func:`tune_mpc_horizon`). ``printer``:
    where the progress lines go. Returns {"rows_added", "picks", "tuning" (SDRE's),
    "pd_tuning", "unfinished" (the names of the runs not evaluated because they did not finish),
    "wall_s"}."""
    import torch

    c = config
    sweep_dir, out_dir, csv_path, n_episodes = c.sweep_dir, c.out_dir, c.csv_path, c.n_episodes
    validation_episodes, grid, env_kwargs = c.validation_episodes, c.grid, c.env_kwargs
    mpc_horizon, mpc_tasks = c.mpc_horizon, c.mpc_tasks
    mpc_validation_episodes = c.mpc_validation_episodes
    optimal_episodes = _check_count("optimal_episodes", c.optimal_episodes, int(n_episodes))
    mpc_episodes = _check_count("mpc_episodes", c.mpc_episodes, int(n_episodes))
    horizons = ((mpc_horizon,) if isinstance(mpc_horizon, (int, np.integer, bool))
                else tuple(mpc_horizon))
    if not horizons or any(isinstance(h, bool) or not isinstance(h, (int, np.integer)) or h < 1
                           for h in horizons):
        raise ValueError(f"mpc_horizon = {mpc_horizon!r} must be an integer in [1, inf) "
                         "control intervals, or a sequence of them")
    horizons = tuple(sorted({int(h) for h in horizons}))
    if len(horizons) > 1:
        seed_ranges.VALIDATION.check(seed_ranges.VALIDATION.start, int(mpc_validation_episodes),
                                     what=f"mpc_validation_episodes = {mpc_validation_episodes!r}")
    mpc_only = None if mpc_tasks is None else {task_name(t) for t in mpc_tasks}
    torch.set_num_threads(1)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = Path(csv_path) if csv_path else out_dir / "benchmark.csv"
    runs, unfinished = sweep_runs(sweep_dir)
    if unfinished:  # counted and named, never dropped unseen
        printer(f"{len(unfinished)} unfinished runs not evaluated: "
                + ", ".join(Path(r["run_dir"]).name for r in unfinished))
    for r in runs:  # a run's task settings must be the ones evaluated here
        if dict(r.get("task_env_kwargs") or {}) != dict(env_kwargs or {}):
            raise ValueError(f"{r['run_dir']}: trained on env_kwargs {r.get('task_env_kwargs')}, "
                             f"evaluated with {env_kwargs or {}}")
    env_ids = sorted({r["env_id"] for r in runs})
    old_rows = read_rows(csv_path)
    done = _done_keys(old_rows)
    tuning_path = out_dir / "sdre_tuning.json"
    tuning = json.loads(tuning_path.read_text()) if tuning_path.exists() else {}
    pd_path = out_dir / "pd_tuning.json"
    pd_tuning = json.loads(pd_path.read_text()) if pd_path.exists() else {}
    pd_grid = ([float(k) for k in c.pd_kp_scales], [float(k) for k in c.pd_kd_scales])
    t0 = time.perf_counter()
    added = 0

    def put(task, algo, seed, rows):
        nonlocal added
        if not rows:
            return
        for r in rows:
            r.update(task=task, algo=algo, seed=int(seed))
        append_rows(csv_path, rows)
        added += len(rows)
        done.add((task, algo, int(seed)))
        cost = np.mean([r["cost"] for r in rows])
        printer(f"{task} {algo} seed {seed}: mean test cost {cost:.4g} ({len(rows)} episodes)")

    def missing(task, algo, count):
        """The first ``count`` test episodes not yet in the CSV for a solver baseline."""
        have = {int(r["episode"]) for r in old_rows
                if r["task"] == task and r["algo"] == algo and int(r["seed"]) == -1}
        return [i for i in range(count) if i not in have]

    for env_id in env_ids:
        task = task_name(env_id)
        tk = tuning.get(task)
        if tk is None or tk.get("grid_omega0") != [float(k) for k in grid] \
                or tk.get("validation_episodes") != int(validation_episodes):
            tk = tune_sdre_alpha(env_id, grid, validation_episodes, env_kwargs)
            tuning[task] = tk
            tuning_path.write_text(json.dumps(tuning, indent=1))
            printer(f"{task} sdre_tuned: alpha = {tk['chosen_alpha_omega0']} omega0 (validation "
                    f"costs {[round(p['validation_cost'], 4) for p in tk['points']]})")
        old_alpha = {float(r["sdre_alpha"]) for r in old_rows
                     if r["task"] == task and r["algo"] == "sdre_tuned" and r.get("sdre_alpha")}
        if old_alpha and old_alpha != {float(tk["chosen_alpha_per_s"])}:
            raise ValueError(f"{csv_path}: the sdre_tuned rows of {task} used alpha {old_alpha} "
                             f"1/s but the tuning now chooses {tk['chosen_alpha_per_s']} 1/s "
                             "(another grid or validation count): use a new CSV")
        pk = pd_tuning.get(task)
        if pk is None or (pk.get("grid_kp_scale"), pk.get("grid_kd_scale")) != pd_grid \
                or pk.get("validation_episodes") != int(validation_episodes):
            pk = tune_pd_gains(env_id, *pd_grid, validation_episodes, env_kwargs)
            printer(f"{task} pd_tuned: gains x ({pk['chosen_kp_scale']}, {pk['chosen_kd_scale']}) "
                    f"(kp, kd) of the defaults ({len(pk['points'])} grid points, "
                    f"{pk['env_steps']} env steps, {pk['cpu_s']:.1f} CPU s)")
        pd_scales = (pk["chosen_kp_scale"], pk["chosen_kd_scale"])
        old_scales = {(float(r["pd_kp_scale"]), float(r["pd_kd_scale"])) for r in old_rows
                      if r["task"] == task and r["algo"] == "pd_tuned" and r.get("pd_kp_scale")}
        if old_scales and old_scales != {pd_scales}:  # before writing: the file keeps the rows'
            raise ValueError(f"{csv_path}: the pd_tuned rows of {task} used gain scales (kp, kd) "
                             f"{sorted(old_scales)} but the tuning now chooses {pd_scales} "
                             "(another grid or validation count): use a new CSV")
        if pd_tuning.get(task) is not pk:
            pd_tuning[task] = pk
            pd_path.write_text(json.dumps(pd_tuning, indent=1))
        for algo in BASELINES:
            if (task, algo, -1) not in done:
                policy = make_policy(algo, env_id, env_kwargs, tk["chosen_alpha_per_s"], pd_scales)
                rows = play_test_episodes(policy, env_id, n_episodes, env_kwargs)
                if algo == "pd_tuned":
                    for row in rows:
                        row.update(pd_kp_scale=pd_scales[0], pd_kd_scale=pd_scales[1])
                put(task, algo, -1, rows)
        if mpc_episodes and (mpc_only is None or task in mpc_only):
            from ..control.mpc.mpc import MPCPolicy  # casadi: the optional 'control' extra
            horizon = horizons[0]
            if len(horizons) > 1:
                horizon = tune_mpc_into(out_dir, env_id, horizons, mpc_validation_episodes,
                                        env_kwargs, printer)["chosen_horizon"]
            menv = make_env(env_id, env_kwargs)
            policy = MPCPolicy(menv, horizon=int(horizon))
            menv.close()
            old_cfg = {_mpc_config_key(r) for r in old_rows
                       if r["task"] == task and r["algo"] == MPC and r.get("mpc_horizon")}
            now = _mpc_config_key(mpc_config(policy))
            if old_cfg and old_cfg != {now}:
                raise ValueError(f"{csv_path}: the mpc rows of {task} used (horizon, climber "
                                 f"brake, rules) {sorted(old_cfg, key=str)}, not {now}: "
                                 "use a new CSV, or remove those rows")
            for i in missing(task, MPC, mpc_episodes):  # one at a time: each is kept when done
                put(task, MPC, -1, play_test_episodes(policy, env_id, 0, env_kwargs, episodes=[i]))
        if optimal_episodes:
            todo = missing(task, OPTIMAL, optimal_episodes)
            if todo:
                printer(f"{task} optimal: solving test episodes {todo} ...")
                put(task, OPTIMAL, -1, optimal_test_rows(env_id, todo, env_kwargs, printer))
        for r in runs:
            if r["env_id"] != env_id or (task, r["algo"], int(r["seed"])) in done:
                continue
            policy, cls = run_policy(r, env_kwargs)  # a residual run: on its own base
            rows = play_test_episodes(policy, env_id, n_episodes, env_kwargs)
            for row in rows:
                row["algo_class"] = cls.__name__
            put(task, r["algo"], r["seed"], rows)
    picks = pick_by_validation(runs)
    picked = picks_record(runs, picks)
    (out_dir / "picks.json").write_text(json.dumps(picked, indent=1))
    if c.ship:
        ship_picks(runs, picks, out_dir, printer)
    if c.ship or c.ship_seeds:
        copy_seeds(runs, out_dir)
    return {"rows_added": added, "picks": picked, "tuning": tuning, "pd_tuning": pd_tuning,
            "unfinished": [Path(r["run_dir"]).name for r in unfinished],
            "wall_s": time.perf_counter() - t0}
