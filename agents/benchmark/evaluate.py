"""The benchmark's test-seed evaluation and its report: ``python -m agents.benchmark``.

``evaluate``: every finished run of a sweep directory (``agents.sweep``: ``SWEEP/runs/<algo>_<Task>
_seed<S>/`` with ``run.json`` and ``validation.json``) and the baselines of each of its tasks are
scored on the same ``--episodes`` **test** episodes (reset seeds ``agents.seeds.TEST.start + i``);
one row per episode is appended to the CSV (:data:`COLUMNS`). Baselines (``seed = -1``):

- ``zero``: zero torque; ``pd``: the PD law (``agents.baselines.PDPolicy``, untuned gains);
- ``sdre``: SDRE with alpha = 0;
- ``sdre_tuned``: SDRE with alpha chosen on **validation** episodes (reset seeds
  ``agents.seeds.VALIDATION.start + i``) from a grid of multiples of the orbit rate omega0
  (:data:`ALPHA_GRID`): the alpha of the lowest mean validation cost (ties: the smaller alpha).
  The grid, every point's validation cost and the choice go to ``OUT/sdre_tuning.json``.
- ``mpc``: nonlinear MPC (``agents.MPCPolicy``, its horizon chosen on validation episodes from
  ``mpc_horizon`` control intervals, see below; alpha = 0, the env's nominal model, the
  terminal climber constraint at its default deceleration) on the first ``mpc_episodes`` (M) test episodes only (a
  decision takes 0.07-0.6 s at horizon 30: docs/optimal.md); its rows carry the horizon, the IPOPT iterations and
  time summed over the episode's decisions, the climber constraint's deceleration
  (``mpc_climber_brake``), the formulation's version (``mpc_rules``) and the count of every solver outcome (``mpc_<outcome>``, see
  ``MPC_COUNTS``).
- ``optimal``: the open-loop optimum (``agents.optimal.solve_optimal``: direct multiple shooting,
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

SDRE rows carry the episode's gain-route counts (``route_<name>``, see ``agents.sdre.GAIN_ROUTES``).
Every episode's termination reason (``info['termination']`` at its last step; ``''`` for a
truncated episode) is recorded. The command is incremental: a (task, algo, seed) already in the
CSV is skipped, so it can be rerun as a sweep fills up.

The agent shipped for a (task, algo) is the run with the lowest **validation** cost (from its
``validation.json``; test rows are never read for the choice): ``OUT/picks.json`` lists it with
every seed's validation cost, and ``--ship`` ships it as ``OUT/<algo>_<Task>.zip`` with its JSON
(``agents.training.ship``, plus the validation costs) and copies every seed's agent to
``OUT/seeds/<algo>_<Task>_seed<S>.zip``.

``report``: from the CSV alone, per task the mean and the interquartile mean over training seeds
(a run's score: its mean test cost) with 95% stratified-bootstrap intervals, the success rate,
the probability of improvement over tuned SDRE (on the policy's own episodes), the optimum's mean
cost and the optimality gap (:func:`optimality_gaps`: the mean over the episodes that have an
optimum of ``(cost - optimal) / optimal``, with the number of those episodes); across tasks the
SDRE-normalised score (0 = zero torque, 1 = tuned SDRE, per task from the baselines' mean test
costs on the policy's episodes) with its interval,
and a performance profile of that score (``docs/figures/benchmark_profile.png``). ``--docs``
writes the tables into the generated blocks of ``docs/benchmark.md``.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shutil
import time
from pathlib import Path

import numpy as np

from . import seeds as seed_ranges
from . import stats

#: prescribed degrees of stability tried for ``sdre_tuned``, in multiples of omega0
ALPHA_GRID = (0.0, 0.02, 0.05, 0.1, 0.2)
DEFAULT_TEST_EPISODES = 100
DEFAULT_VALIDATION_EPISODES = 20
BASELINES = ("zero", "pd", "sdre", "sdre_tuned")
LEARNED = ("ppo", "sac")
#: the solver baselines, on the first M / N test episodes of a task
MPC, OPTIMAL = "mpc", "optimal"
DEFAULT_MPC_EPISODES = 5
#: MPC horizons (control intervals) tried on validation episodes; one value: no tuning
DEFAULT_MPC_HORIZON = (30, 60)
DEFAULT_MPC_VALIDATION_EPISODES = 1
DEFAULT_OPTIMAL_EPISODES = 5
#: MPC solver outcomes counted per episode (``MPCPolicy.stats``), columns ``mpc_<name>``
MPC_COUNTS = ("solved", "acceptable", "failed", "retry_cold", "fallback_shift", "fallback_sdre")
#: the order of the policies in the report (MPC beside SDRE, the optimum last)
REPORT_ORDER = BASELINES + (MPC,) + LEARNED + (OPTIMAL,)
#: route columns of SDRE rows (``agents.sdre.GAIN_ROUTES``, prefixed ``route_``)
ROUTE_NAMES = ("sign", "newton", "bass", "scipy", "previous", "reference", "zero")
COLUMNS = (["task", "algo", "seed", "episode", "episode_seed", "cost", "success", "terminated",
            "termination", "steps", "final_angle_deg", "sdre_alpha"]
           + [f"route_{r}" for r in ROUTE_NAMES]
           # appended later (an older CSV without them still loads and is extended):
           # the solver baselines' status, warm start, IPOPT iterations and time (s, episode)
           + ["solver_status", "warm_start", "solver_iterations", "solver_s", "mpc_horizon"]
           + [f"mpc_{k}" for k in MPC_COUNTS]
           # the class a learned run trained (an sb3-contrib successor of SAC where the task's
           # yaml entry names one; blank in rows written before the column: the algo's own)
           + ["algo_class"]
           # MPC's terminal climber deceleration (m/s^2; blank: no such constraint)
           + ["mpc_climber_brake"]
           # MPCPolicy.RULES of the horizon problem's formulation (blank: before the column)
           + ["mpc_rules"])
PAGE = "benchmark.md"
PROFILE_PNG = "docs/figures/benchmark_profile.png"


def task_name(env_id: str) -> str:
    """``tss_gym/Libration-A-v0`` -> ``Libration-A-v0`` (the name in file names and the CSV)."""
    return env_id.split("/")[-1]


# ----------------------------------------------------------------------------- episodes
class _EndInfo:
    """Keeps the last step's info of the wrapped env (termination reason, success)."""

    def __init__(self, env):
        import gymnasium as gym

        class Wrapper(gym.Wrapper):
            def reset(w, **kw):
                self.last = {}
                return w.env.reset(**kw)

            def step(w, action):
                out = w.env.step(action)
                self.last = out[4]
                return out

        self.last = {}
        self.env = Wrapper(env)


def play_test_episodes(policy, env_id: str, n_episodes: int, env_kwargs=None, first_seed=None,
                       episodes=None):
    """Per-episode rows (dicts) of ``policy`` on the test episodes ``first_seed + i``
    (default ``TEST.start``), ``i`` in ``range(n_episodes)`` or in the list ``episodes``; SDRE
    policies (with ``fallback_counts``) also give their routes, MPC policies (``stats`` and
    ``solve_time``) their solver counts per episode."""
    from .evaluate import make_env, rollout
    first = seed_ranges.TEST.start if first_seed is None else int(first_seed)
    episodes = list(range(int(n_episodes))) if episodes is None else [int(i) for i in episodes]
    for i in episodes:
        seed_ranges.TEST.check(first + i, 1, what=f"test episode {i}")
    rec = _EndInfo(make_env(env_id, env_kwargs))
    mpc = hasattr(policy, "stats") and hasattr(policy, "solve_time")
    rows = []
    try:
        for i in episodes:
            if hasattr(policy, "reset_counts"):
                policy.reset_counts()
            if mpc:
                before, t_before = dict(policy.stats), policy.solve_time
            ep = rollout(policy, rec.env, first + i)
            info = rec.last
            # the task's own success criterion where it has one, else the settling criterion
            success = info["success"] if "success" in info else ep.get("success", False)
            row = {"episode": i, "episode_seed": first + i, "cost": ep["cost"],
                   "success": int(bool(success)), "terminated": int(bool(ep["terminated"])),
                   "termination": info.get("termination") or "", "steps": ep["steps"],
                   "final_angle_deg": ep.get("final_angle_deg", math.nan)}
            if hasattr(policy, "fallback_counts"):
                row.update({f"route_{k}": v for k, v in policy.fallback_counts.items()})
                row["sdre_alpha"] = policy.alpha
            if mpc:
                diff = {k: int(v) - int(before.get(k, 0)) for k, v in policy.stats.items()}
                row.update({f"mpc_{k}": diff.get(k, 0) for k in MPC_COUNTS}, **mpc_config(policy),
                           solver_iterations=diff.get("iterations", 0),
                           solver_s=round(policy.solve_time - t_before, 3))
            rows.append(row)
    finally:
        rec.env.close()
    return rows


def mpc_config(policy) -> dict:
    """The columns of an MPC row that say which MPC made it: horizon, climber constraint and the
    formulation's version (``MPCPolicy.RULES``)."""
    return {"mpc_horizon": policy.horizon,
            "mpc_climber_brake": "" if policy.climber_brake is None else policy.climber_brake,
            "mpc_rules": policy.RULES}


def _mpc_config_key(row: dict) -> tuple:
    """(horizon, climber brake, rules) of a CSV row or of :func:`mpc_config`, as numbers (blank:
    ``''``), so that a row read back compares equal to the config that wrote it."""
    def number(v, kind):
        return "" if v in ("", None) else kind(float(v))
    return (number(row.get("mpc_horizon"), int), number(row.get("mpc_climber_brake"), float),
            number(row.get("mpc_rules"), int))


def validation_costs(policy, env_id: str, n_episodes: int, env_kwargs=None) -> np.ndarray:
    """Per-episode costs on the validation episodes ``VALIDATION.start + i`` (batched)."""
    from .training import heldout_costs
    seed_ranges.VALIDATION.check(seed_ranges.VALIDATION.start, n_episodes,
                                 what=f"{n_episodes} validation episodes")
    return heldout_costs(policy, env_id, int(n_episodes), seed_ranges.VALIDATION.start, env_kwargs)


def tune_sdre_alpha(env_id: str, grid=ALPHA_GRID, n_episodes: int = DEFAULT_VALIDATION_EPISODES,
                    env_kwargs=None) -> dict:
    """SDRE's alpha on validation episodes: every grid point's mean cost and the choice (the
    lowest; ties: the first, i.e. the smaller alpha). ``grid`` in multiples of omega0."""
    from .baselines import make_sdre
    from .evaluate import make_env
    env = make_env(env_id, env_kwargs)
    omega0 = float(env.unwrapped.task.omega0)
    points = []
    for k in grid:
        alpha = float(k) * omega0
        costs = validation_costs(make_sdre(env, alpha=alpha), env_id, n_episodes, env_kwargs)
        points.append({"alpha_omega0": float(k), "alpha_per_s": alpha,
                       "validation_cost": float(np.mean(costs))})
    env.close()
    best = min(range(len(points)), key=lambda i: (points[i]["validation_cost"], i))
    return {"env_id": env_id, "omega0_per_s": omega0, "grid_omega0": [float(k) for k in grid],
            "validation_episodes": int(n_episodes),
            "first_validation_seed": seed_ranges.VALIDATION.start, "points": points,
            "chosen_alpha_omega0": points[best]["alpha_omega0"],
            "chosen_alpha_per_s": points[best]["alpha_per_s"]}


def tune_mpc_horizon(env_id: str, horizons=DEFAULT_MPC_HORIZON,
                     n_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES, env_kwargs=None,
                     previous: dict | None = None, save=None, printer=None) -> dict:
    """MPC's horizon on validation episodes (reset seeds ``VALIDATION.start + i``): every
    horizon's mean cost, its decisions' outcomes and IPOPT time, and the choice (the lowest cost;
    ties: the shorter horizon). Incremental: the points of ``previous`` (an earlier result of the
    same task) made with the same episodes and climber constraint are kept, and ``save(result)``
    is called after every new point (an interrupted tuning resumes)."""
    from .evaluate import make_env, rollout
    from .mpc import MPCPolicy
    horizons = [int(h) for h in horizons]
    seed_ranges.VALIDATION.check(seed_ranges.VALIDATION.start, n_episodes,
                                 what=f"{n_episodes} MPC validation episodes")
    env = make_env(env_id, env_kwargs)
    first = seed_ranges.VALIDATION.start
    points = {}
    try:
        for h in horizons:
            policy = MPCPolicy(env, horizon=h)
            old = [p for p in (previous or {}).get("points", []) if int(p["horizon"]) == h
                   and p.get("validation_episodes") == int(n_episodes)
                   and p.get("climber_brake") == policy.climber_brake
                   and p.get("rules") == policy.RULES]
            if old:
                points[h] = old[0]
                continue
            costs = [float(rollout(policy, env, first + i)["cost"]) for i in range(int(n_episodes))]
            points[h] = {"horizon": h, "validation_cost": float(np.mean(costs)), "costs": costs,
                         "validation_episodes": int(n_episodes),
                         "climber_brake": policy.climber_brake, "rules": policy.RULES,
                         "decisions": int(policy.stats["decisions"]),
                         "solve_s": round(float(policy.solve_time), 3),
                         **{k: int(policy.stats[k]) for k in MPC_COUNTS}}
            if printer:
                printer(f"{task_name(env_id)} mpc horizon {h}: validation cost "
                        f"{points[h]['validation_cost']:.4g} ({points[h]['solve_s']:.0f} s IPOPT)")
            if save:
                save(_mpc_tuning_result(env_id, horizons, n_episodes, first, points))
        res = _mpc_tuning_result(env_id, horizons, n_episodes, first, points)
        old_sdre = (previous or {}).get("sdre_validation_cost")
        if old_sdre is not None and (previous or {}).get("validation_episodes") == int(n_episodes):
            res["sdre_validation_cost"] = old_sdre
        else:  # the yardstick on the same episodes: SDRE, alpha = 0
            from .baselines import make_sdre
            sdre = make_sdre(env, alpha=0.0)
            res["sdre_validation_cost"] = float(np.mean(
                [rollout(sdre, env, first + i)["cost"] for i in range(int(n_episodes))]))
    finally:
        env.close()
    return res


def tune_mpc_into(out_dir, env_id: str, horizons=DEFAULT_MPC_HORIZON,
                  n_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES, env_kwargs=None,
                  printer=print) -> dict:
    """:func:`tune_mpc_horizon` resumed from and saved to ``OUT/mpc_tuning.json`` (after every
    point; merged into the file as it is then, so tunings of other tasks may run beside it)."""
    path = Path(out_dir) / "mpc_tuning.json"
    task = task_name(env_id)

    def load():
        return json.loads(path.read_text()) if path.exists() else {}

    def save(res):
        now = load()
        now[task] = res
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(now, indent=1))
        os.replace(tmp, path)
    path.parent.mkdir(parents=True, exist_ok=True)
    res = tune_mpc_horizon(env_id, horizons, n_episodes, env_kwargs, previous=load().get(task),
                           save=save, printer=printer)
    save(res)
    printer(f"{task} mpc: horizon {res['chosen_horizon']} (validation costs "
            f"{[round(p['validation_cost'], 4) for p in res['points']]})")
    return res


def _mpc_tuning_result(env_id, horizons, n_episodes, first, points) -> dict:
    done = [h for h in horizons if h in points]
    res = {"env_id": env_id, "horizons": list(horizons), "validation_episodes": int(n_episodes),
           "first_validation_seed": int(first), "points": [points[h] for h in done]}
    if len(done) == len(horizons):
        res["chosen_horizon"] = min(done, key=lambda h: (points[h]["validation_cost"], h))
    return res


def optimal_test_rows(env_id: str, episodes, env_kwargs=None, printer=None) -> list[dict]:
    """Rows of the open-loop optimum (``agents.optimal.solve_optimal``, default settings) on the
    test episodes ``TEST.start + i``, ``i`` in ``episodes``: its actions replayed through the
    evaluation loop (every metric); the replayed cost must equal the solver's to 1e-6 relative."""
    from .evaluate import _ActionReplay, make_env
    from .optimal import solve_optimal
    env = make_env(env_id, env_kwargs)
    rows = []
    try:
        for i in episodes:
            seed = seed_ranges.TEST.start + int(i)
            seed_ranges.TEST.check(seed, 1, what=f"test episode {i}")
            res = solve_optimal(env, seed=seed)
            row, = play_test_episodes(_ActionReplay([res.actions]), env_id, 1, env_kwargs,
                                      episodes=[i])
            # the same reset, the same actions: the same number (the replay is the env's)
            if not math.isclose(row["cost"], res.cost, rel_tol=1e-6, abs_tol=0.0):
                raise RuntimeError(f"{env_id} test episode {i}: the optimum's replayed cost "
                                   f"{row['cost']} differs from its cost {res.cost}")
            row.update(solver_status=res.status, warm_start=res.warm_start,
                       solver_iterations=res.iterations, solver_s=round(res.solve_time, 3))
            if printer is not None:
                printer(f"  optimal test episode {i}: cost {res.cost:.6g} ({res.status}, warm "
                        f"start {res.warm_start}, {res.iterations} iterations, "
                        f"{res.solve_time:.1f} s)")
            rows.append(row)
    finally:
        env.close()
    return rows


def make_policy(name: str, env_id: str, env_kwargs=None, alpha_per_s: float | None = None):
    """A baseline by its CSV name: 'zero', 'pd', 'sdre' (alpha = 0) or 'sdre_tuned'
    (``alpha_per_s``, 1/s)."""
    from .baselines import PDPolicy, ZeroPolicy, make_sdre
    from .evaluate import make_env
    if name == "sdre_tuned" and alpha_per_s is None:
        raise ValueError("sdre_tuned needs alpha_per_s (the alpha chosen on validation)")
    env = make_env(env_id, env_kwargs)
    try:
        if name == "zero":
            return ZeroPolicy(env)
        if name == "pd":
            return PDPolicy(env)
        if name in ("sdre", "sdre_tuned"):
            return make_sdre(env, alpha=0.0 if name == "sdre" else float(alpha_per_s))
    finally:
        env.close()
    raise ValueError(f"name = {name!r} is not one of {BASELINES}")


# ----------------------------------------------------------------------------- sweep runs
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


# ----------------------------------------------------------------------------- CSV
def read_rows(csv_path) -> list[dict]:
    """The CSV's rows (strings as written), [] if there is no file."""
    p = Path(csv_path)
    if not p.exists():
        return []
    with p.open(newline="") as f:
        return list(csv.DictReader(f))


def _upgrade_header(p: Path) -> None:
    """Rewrite a CSV written before the last columns of :data:`COLUMNS` existed (its header a
    prefix of them) with the full header, the new columns empty; other headers raise."""
    with p.open(newline="") as f:
        header = next(csv.reader(f), [])
    if header == list(COLUMNS):
        return
    if header != list(COLUMNS[:len(header)]):
        raise ValueError(f"{p}: its columns {header} are not a prefix of agents.benchmark.COLUMNS")
    _rewrite(p, read_rows(p))


def _rewrite(p: Path, rows: list[dict]) -> None:
    """Write ``rows`` as the whole CSV with the full header (through a temporary file)."""
    tmp = p.with_name(f"{p.name}.{os.getpid()}.tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) or "" for k in COLUMNS})
    os.replace(tmp, p)


class csv_lock:
    """An exclusive lock on ``CSV.lock`` beside the CSV: evaluations of other tasks may append
    to the same CSV from other processes (``--mpc-tasks`` split over processes)."""

    def __init__(self, csv_path):
        self.path = Path(str(csv_path) + ".lock")

    def __enter__(self):
        import fcntl
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = self.path.open("a")
        fcntl.flock(self._f, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc):
        import fcntl
        fcntl.flock(self._f, fcntl.LOCK_UN)
        self._f.close()


def append_rows(csv_path, rows: list[dict]) -> None:
    """Append rows (missing columns left empty); writes the header for a new file and extends
    the header of a file written with fewer columns (``_upgrade_header``); under
    :class:`csv_lock`."""
    p = Path(csv_path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with csv_lock(p):
        new = not p.exists() or p.stat().st_size == 0
        if not new:
            _upgrade_header(p)
        with p.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="raise")
            if new:
                w.writeheader()
            for r in rows:
                w.writerow({k: ("" if r.get(k) is None else r.get(k, "")) for k in COLUMNS})


def remove_rows(csv_path, task: str, algo: str) -> int:
    """Remove the rows of ``(task, algo)`` from the CSV (under :class:`csv_lock`); returns how
    many were removed. For results made stale by a change of configuration (e.g. MPC rows of
    another horizon), which ``evaluate`` refuses to mix with new ones."""
    p = Path(csv_path)
    with csv_lock(p):
        rows = read_rows(p)
        keep = [r for r in rows if not (r["task"] == task and r["algo"] == algo)]
        _rewrite(p, keep)
    return len(rows) - len(keep)


def _done_keys(rows) -> set:
    return {(r["task"], r["algo"], int(r["seed"])) for r in rows}


def _check_count(name: str, value, n_episodes: int) -> int:
    """A number of episodes in [0, inf), at most the ``n_episodes`` test episodes (clipped)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} = {value!r} must be an integer in [0, inf) episodes")
    return min(int(value), int(n_episodes))


def evaluate(sweep_dir, out_dir, csv_path=None, n_episodes: int = DEFAULT_TEST_EPISODES,
             validation_episodes: int = DEFAULT_VALIDATION_EPISODES, grid=ALPHA_GRID,
             ship: bool = False, env_kwargs=None, printer=print, ship_seeds: bool = False,
             optimal_episodes: int = DEFAULT_OPTIMAL_EPISODES,
             mpc_episodes: int = DEFAULT_MPC_EPISODES, mpc_horizon=DEFAULT_MPC_HORIZON,
             mpc_tasks=None,
             mpc_validation_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES) -> dict:
    """See the module doc. ``optimal_episodes`` (N), ``mpc_episodes`` (M): the solver baselines on
    the first N / M of the ``n_episodes`` test episodes (0: left out; at most ``n_episodes``,
    larger values are clipped to it); ``mpc_tasks``: the task names or IDs MPC runs on (default
    every task of the sweep; MPC on the free orbit is slow, docs/optimal.md); ``mpc_horizon``: MPC's
    horizon, control intervals, or several, chosen per task on ``mpc_validation_episodes``
    validation episodes (:func:`tune_mpc_horizon`, ``OUT/mpc_tuning.json``).
    Returns {"rows_added", "picks", "tuning", "wall_s"}."""
    import torch

    from .training import algo_class
    optimal_episodes = _check_count("optimal_episodes", optimal_episodes, int(n_episodes))
    mpc_episodes = _check_count("mpc_episodes", mpc_episodes, int(n_episodes))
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
    runs = finished_runs(sweep_dir)
    for r in runs:  # a run's task settings must be the ones evaluated here
        if dict(r.get("task_env_kwargs") or {}) != dict(env_kwargs or {}):
            raise ValueError(f"{r['run_dir']}: trained on env_kwargs {r.get('task_env_kwargs')}, "
                             f"evaluated with {env_kwargs or {}}")
    env_ids = sorted({r["env_id"] for r in runs})
    old_rows = read_rows(csv_path)
    done = _done_keys(old_rows)
    tuning_path = out_dir / "sdre_tuning.json"
    tuning = json.loads(tuning_path.read_text()) if tuning_path.exists() else {}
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
        for algo in BASELINES:
            if (task, algo, -1) not in done:
                policy = make_policy(algo, env_id, env_kwargs, tk["chosen_alpha_per_s"])
                put(task, algo, -1, play_test_episodes(policy, env_id, n_episodes, env_kwargs))
        if mpc_episodes and (mpc_only is None or task in mpc_only):
            from .evaluate import make_env
            from .mpc import MPCPolicy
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
            cls = algo_class(r["algo"], (r.get("hyperparams") or {}).get("algo_class"))
            model = cls.load(Path(r["run_dir"]) / r["model"], device="cpu")
            rows = play_test_episodes(model, env_id, n_episodes, env_kwargs)
            for row in rows:
                row["algo_class"] = cls.__name__
            put(task, r["algo"], r["seed"], rows)
    picks = pick_by_validation(runs)
    candidates = {}
    for r in runs:
        candidates.setdefault(f"{r['algo']}_{task_name(r['env_id'])}", {})[int(r["seed"])] = \
            r["validation_cost"]
    picked = {f"{a}_{t}": {"seed": int(r["seed"]), "validation_cost": r["validation_cost"],
                           "run": Path(r["run_dir"]).name,
                           "validation_cost_per_seed": candidates[f"{a}_{t}"]}
              for (t, a), r in sorted(picks.items())}
    (out_dir / "picks.json").write_text(json.dumps(picked, indent=1))
    if ship:
        from .training import ship as ship_run
        for (t, a), r in picks.items():
            ship_run(r["run_dir"], out_dir)  # <algo>_<Task>.zip and .json
            meta = out_dir / f"{a}_{t}.json"
            info = json.loads(meta.read_text())
            info.update(picked_on="validation", validation_cost=r["validation_cost"],
                        validation_cost_per_seed=candidates[f"{a}_{t}"])
            meta.write_text(json.dumps(info, indent=1))
            printer(f"shipped {a}_{t}.zip: seed {r['seed']} (validation cost "
                    f"{r['validation_cost']:.4g})")
    if ship or ship_seeds:
        seeds_dir = out_dir / "seeds"  # every training seed's agent
        seeds_dir.mkdir(exist_ok=True)
        for r in runs:
            shutil.copyfile(Path(r["run_dir"]) / r["model"],
                            seeds_dir / f"{r['algo']}_{task_name(r['env_id'])}_seed{r['seed']}.zip")
    return {"rows_added": added, "picks": picked, "tuning": tuning,
            "wall_s": time.perf_counter() - t0}


# ----------------------------------------------------------------------------- report
def run_scores(rows) -> dict:
    """{(task, algo): {seed: mean test cost}} and success rates, from CSV rows."""
    costs, succ = {}, {}
    for r in rows:
        key = (r["task"], r["algo"])
        costs.setdefault(key, {}).setdefault(int(r["seed"]), []).append(float(r["cost"]))
        succ.setdefault(key, []).append(int(r["success"]))
    return ({k: {s: float(np.mean(v)) for s, v in d.items()} for k, d in costs.items()},
            {k: float(np.mean(v)) for k, v in succ.items()})


def _interval(x, statistic, n_boot, seed=0):
    if len(x) < 2:
        v = float(statistic({"t": np.asarray(x, float)}))
        return v, math.nan, math.nan
    return stats.stratified_bootstrap({"t": np.asarray(x, float)}, statistic, n_boot, seed=seed)


def _fmt_ci(p, lo, hi):
    if math.isnan(lo):
        return f"{p:.4g}"
    return f"{p:.4g} [{lo:.4g}, {hi:.4g}]"


def _episode_key(r) -> str:
    """The start an episode row was played from: its reset seed (rows written by ``evaluate``),
    else its index."""
    return str(r.get("episode_seed") or f"episode {r['episode']}")


def optimality_gaps(rows) -> dict:
    """{(task, algo): {"gap", "optimal", "episodes", "pairs"}} over the episodes that have an
    optimum (an ``optimal`` row of the same task and start): ``gap`` the mean over the policy's
    (run, episode) pairs on those starts of ``(cost - optimal) / optimal``, ``optimal`` the mean
    optimum over the same pairs, ``episodes`` the number of those starts, ``pairs`` of pairs.
    Policies without such an episode are absent; the optimum's own gap is 0."""
    opt = {(r["task"], _episode_key(r)): float(r["cost"]) for r in rows if r["algo"] == OPTIMAL}
    acc = {}
    for r in rows:
        o = opt.get((r["task"], _episode_key(r)))
        if o is None or not o > 0:  # no optimum of this start (a zero optimum has no ratio)
            continue
        acc.setdefault((r["task"], r["algo"]), []).append(
            ((float(r["cost"]) - o) / o, o, _episode_key(r)))
    return {k: {"gap": float(np.mean([g for g, _, _ in v])),
                "optimal": float(np.mean([o for _, o, _ in v])),
                "episodes": len({e for _, _, e in v}), "pairs": len(v)}
            for k, v in acc.items()}


def _costs_by_episode(rows) -> dict:
    """{(task, algo): {episode key: [cost of each run]}}."""
    out = {}
    for r in rows:
        out.setdefault((r["task"], r["algo"]), {}).setdefault(_episode_key(r), []).append(
            float(r["cost"]))
    return out


def _mean_on(by_episode: dict, keys) -> float | None:
    """The mean cost of a deterministic baseline over the episodes ``keys`` (None if it lacks
    one of them)."""
    if not keys or any(k not in by_episode for k in keys):
        return None
    return float(np.mean([c for k in keys for c in by_episode[k]]))


def policy_labels(rows) -> dict:
    """{(task, algo): label}: the algo, with the class in parentheses where its runs trained
    another one than the algo's own (``sac (TQC)``)."""
    classes = {}
    for r in rows:
        if r.get("algo_class"):
            classes.setdefault((r["task"], r["algo"]), set()).add(r["algo_class"])
    out = {}
    for (t, a), cls in classes.items():
        other = sorted(c for c in cls if c.lower() != a.lower())
        if other:
            out[(t, a)] = f"{a} ({', '.join(other)})"
    return out


def _episodes_text(counts) -> str:
    lo, hi = min(counts), max(counts)
    return str(lo) if lo == hi else f"{lo}-{hi}"


def report(csv_path, n_boot: int = 2000, figure=None) -> dict:
    """Tables (markdown) from the CSV; see the module doc. Returns {"per_task", "aggregate",
    "routes", "solvers", "gaps", "profile"} (the markdown of each block) and writes the profile
    figure when given a path."""
    rows = read_rows(csv_path)
    if not rows:
        raise ValueError(f"{csv_path}: no rows")
    scores, success = run_scores(rows)
    by_ep = _costs_by_episode(rows)
    gaps = optimality_gaps(rows)
    labels = policy_labels(rows)
    tasks = sorted({t for t, _ in scores})
    algos = [a for a in REPORT_ORDER if any((t, a) in scores for t in tasks)]
    algos += sorted({a for _, a in scores} - set(algos))
    n_eps = {(r["task"], r["algo"], int(r["seed"])) for r in rows}
    per_run = {}
    for r in rows:
        key = (r["task"], r["algo"])
        per_run.setdefault(key, {}).setdefault(int(r["seed"]), 0)
        per_run[key][int(r["seed"])] += 1
    lines = ["| task | policy | runs | episodes | mean cost [95% CI] | IQM cost [95% CI] | success | "
             "P(better than tuned SDRE) | optimal cost | gap to optimal (episodes) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for t in tasks:
        ref = by_ep.get((t, "sdre_tuned"))
        for a in algos:
            if (t, a) not in scores:
                continue
            x = np.array(list(scores[(t, a)].values()))
            mean = _interval(x, stats.mean_over_tasks, n_boot)
            iq = _interval(x, stats.iqm_over_runs, n_boot)
            if ref is not None and a != "sdre_tuned":
                # episode-level, pooled over the runs, against tuned SDRE on the same episodes
                mine = by_ep[(t, a)]
                xe = [c for v in mine.values() for c in v]
                ye = [c for k in mine if k in ref for c in ref[k]]
                poi = f"{stats.probability_of_improvement(xe, ye):.2f}" if ye else "-"
            else:
                poi = "-"
            g = gaps.get((t, a))
            opt_txt = "-" if g is None else f"{g['optimal']:.4g}"
            gap_txt = "-" if g is None else f"{100 * g['gap']:.1f}% ({g['episodes']})"
            lines.append(f"| {t} | {labels.get((t, a), a)} | {len(x)} | "
                         f"{_episodes_text(per_run[(t, a)].values())} | "
                         f"{_fmt_ci(*mean)} | {_fmt_ci(*iq)} | {success[(t, a)]:.0%} | {poi} | "
                         f"{opt_txt} | {gap_txt} |")
    per_task = "\n".join(lines) + (
        "\n\nepisodes: test episodes per run (mpc and optimal: the first M and N test episodes, "
        "`--mpc-episodes`, `--optimal-episodes`). P(better than tuned SDRE): against tuned SDRE "
        "on the same episodes. optimal: the open-loop optimum of each start "
        "(`agents.optimal.solve_optimal`, perfect knowledge of the start and the model; a local "
        "optimum of a nonconvex problem, never worse than its warm start). optimal cost: its "
        "mean over the episodes of the row's gap; gap to optimal: the mean over the row's "
        "(run, episode) pairs that have an optimum of (cost - optimal) / optimal, in "
        "parentheses the number of those episodes (per run); a negative gap would be a policy "
        "beating that local optimum. A class in parentheses: the task's yaml entry trains that "
        "sb3-contrib successor of the algorithm (`algo_class`).")
    # SDRE-normalised score: per task, 0 = zero torque's mean test cost, 1 = tuned SDRE's, both
    # on the policy's own episodes (all test episodes for the runs, the first M / N for mpc and
    # optimal)
    norm = {}
    for a in algos:
        if a in ("zero", "sdre_tuned"):
            continue
        per = {}
        for t in tasks:
            if (t, a) not in scores or (t, "zero") not in by_ep or (t, "sdre_tuned") not in by_ep:
                continue
            keys = list(by_ep[(t, a)])
            z = _mean_on(by_ep[(t, "zero")], keys)
            s = _mean_on(by_ep[(t, "sdre_tuned")], keys)
            if z is not None and s is not None and z != s:
                per[t] = stats.normalized_score(np.array(list(scores[(t, a)].values())), z, s)
        if per:
            norm[a] = per
    lines = ["| policy | tasks | mean normalised score [95% CI] | IQM normalised score [95% CI] |",
             "|---|---|---|---|"]
    for a, per in norm.items():
        boot = all(len(v) >= 2 for v in per.values())
        m = (stats.stratified_bootstrap(per, stats.mean_over_tasks, n_boot) if boot
             else (stats.mean_over_tasks(per), math.nan, math.nan))
        q = (stats.stratified_bootstrap(per, stats.iqm_over_runs, n_boot) if boot
             else (stats.iqm_over_runs(per), math.nan, math.nan))
        lines.append(f"| {a} | {len(per)} | {_fmt_ci(*m)} | {_fmt_ci(*q)} |")
    aggregate = "\n".join(lines) + ("\n\nNormalised score: 0 = zero torque, 1 = SDRE with alpha "
                                    "tuned on validation episodes (per task, mean test costs on "
                                    "the policy's own episodes: mpc and optimal on their first "
                                    "M / N); higher is better.")
    taus = np.linspace(-0.5, 1.5, 81)
    profile = {a: stats.performance_profile(per, taus).tolist() for a, per in norm.items()}
    if figure is not None and profile:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for a, y in profile.items():
            ax.plot(taus, y, label=a)
        ax.axvline(1.0, color="k", lw=0.8, ls=":")
        ax.set_xlabel("SDRE-normalised score tau (0 = zero torque, 1 = tuned SDRE)")
        ax.set_ylabel("fraction of runs with score > tau")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        Path(figure).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(figure, dpi=120)
        plt.close(fig)
    counts = _route_table(rows)
    return {"per_task": per_task, "aggregate": aggregate, "routes": counts,
            "solvers": _solver_table(rows), "gaps": gaps,
            "profile": profile, "taus": taus.tolist(), "n_runs_episodes": len(n_eps)}


def _solver_table(rows) -> str:
    """Per task, the solver baselines' outcomes summed over their episodes: the optimum's status
    counts, warm starts and IPOPT time; MPC's decisions per outcome and IPOPT time."""
    lines = ["| task | policy | episodes | outcomes | warm starts | IPOPT iterations (mean per "
             "episode) | IPOPT time per episode (s, mean) |", "|---|---|---|---|---|---|---|"]
    agg = {}
    for r in rows:
        if r["algo"] in (MPC, OPTIMAL):
            agg.setdefault((r["task"], r["algo"]), []).append(r)
    if not agg:
        return "(no mpc or optimal rows)"
    for (t, a), rs in sorted(agg.items()):
        def counted(values):
            c = {}
            for v in values:
                c[v] = c.get(v, 0) + 1
            return ", ".join(f"{k}: {n}" for k, n in sorted(c.items()))
        if a == OPTIMAL:
            outcomes = counted(r.get("solver_status") or "?" for r in rs)
            warm = counted(r.get("warm_start") or "?" for r in rs)
        else:
            tot = {k: sum(int(r.get(f"mpc_{k}") or 0) for r in rs) for k in MPC_COUNTS}
            hs = sorted({r.get("mpc_horizon") or "?" for r in rs})
            brakes = sorted({r.get("mpc_climber_brake") or "" for r in rs} - {""})
            brake = ("; climber brake " + ", ".join(f"{float(b):.3g}" for b in brakes)
                     + " m/s^2") if brakes else ""
            outcomes = f"horizon {', '.join(hs)}{brake}; decisions " + ", ".join(
                f"{k}: {v}" for k, v in tot.items())
            warm = "-"
        it = [float(r["solver_iterations"]) for r in rs if r.get("solver_iterations")]
        sec = [float(r["solver_s"]) for r in rs if r.get("solver_s")]
        lines.append(f"| {t} | {a} | {len(rs)} | {outcomes} | {warm} | "
                     f"{np.mean(it) if it else math.nan:.1f} | "
                     f"{np.mean(sec) if sec else math.nan:.1f} |")
    return "\n".join(lines)


def _route_table(rows) -> str:
    """Gain-route counts of the SDRE rows per (task, algo), summed over episodes."""
    lines = ["| task | policy | alpha (1/s) | " + " | ".join(ROUTE_NAMES) + " |",
             "|---|---|---|" + "---|" * len(ROUTE_NAMES)]
    agg = {}
    for r in rows:
        if r["algo"] not in ("sdre", "sdre_tuned"):
            continue
        key = (r["task"], r["algo"], r["sdre_alpha"])
        c = agg.setdefault(key, dict.fromkeys(ROUTE_NAMES, 0))
        for k in ROUTE_NAMES:
            c[k] += int(r[f"route_{k}"] or 0)
    for (t, a, al), c in sorted(agg.items()):
        lines.append(f"| {t} | {a} | {float(al):.3g} | " + " | ".join(str(c[k]) for k in ROUTE_NAMES)
                     + " |")
    return "\n".join(lines)


def tuning_table(tuning: dict) -> str:
    """The SDRE alpha grid, each point's validation cost and the choice, per task."""
    lines = ["| task | alpha grid (omega0) | validation cost per grid point | chosen |",
             "|---|---|---|---|"]
    for t, tk in sorted(tuning.items()):
        lines.append(f"| {t} | {', '.join(f'{k:g}' for k in tk['grid_omega0'])} | "
                     + ", ".join(f"{p['validation_cost']:.4g}" for p in tk["points"])
                     + f" | {tk['chosen_alpha_omega0']:g} omega0 |")
    return "\n".join(lines)


def mpc_tuning_table(mpc_tuning: dict) -> str:
    """MPC's horizons, each one's validation cost (and SDRE's on the same episodes), decisions
    solved / failed and IPOPT time, and the choice, per task."""
    lines = ["| task | horizon | validation episodes | validation cost | SDRE (alpha 0) on them | "
             "decisions solved, acceptable, failed (retried cold) | IPOPT s | chosen |",
             "|---|---:|---:|---:|---:|---|---:|---|"]
    for t, mt in sorted(mpc_tuning.items()):
        sdre = mt.get("sdre_validation_cost")
        for p in mt["points"]:
            chosen = "yes" if mt.get("chosen_horizon") == p["horizon"] else ""
            lines.append(f"| {t} | {p['horizon']} | {p['validation_episodes']} | "
                         f"{p['validation_cost']:.4g} | "
                         f"{'-' if sdre is None else format(sdre, '.4g')} | "
                         f"{p['solved']}, {p['acceptable']}, "
                         f"{p['failed']} ({p['retry_cold']}) | {p['solve_s']:.0f} | {chosen} |")
    return "\n".join(lines)


def headline(csv_path, n_boot: int = 2000) -> str:
    """The README's headline table from the CSV: per task the learned agents' mean test cost over
    their training runs with its 95% bootstrap interval, tuned SDRE's, MPC's and the optimum's, and
    the gaps to the optimum on the episodes that have one."""
    rows = read_rows(csv_path)
    scores, _ = run_scores(rows)
    gaps = optimality_gaps(rows)
    labels = policy_labels(rows)
    tasks = sorted({t for t, _ in scores})
    learned = [a for a in LEARNED if any((t, a) in scores for t in tasks)]
    head = (["task"] + [f"{a.upper()} (runs)" for a in learned]
            + ["tuned SDRE", "MPC (episodes)", "optimum (episodes)"]
            + [f"gap to optimum: {a.upper()}" for a in learned] + ["gap: tuned SDRE"])
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]

    def one(t, a):
        if (t, a) not in scores:
            return ""
        x = np.array(list(scores[(t, a)].values()))
        if len(x) == 1:
            return f"{x[0]:.4g}"
        cls = labels.get((t, a), a)[len(a):].strip()  # "(TQC)" where another class trained
        return (f"{_fmt_ci(*_interval(x, stats.mean_over_tasks, n_boot))} ({len(x)})"
                + (f" {cls}" if cls else ""))

    def eps(t, a):
        return sum(1 for r in rows if r["task"] == t and r["algo"] == a)

    for t in tasks:
        cells = [t] + [one(t, a) for a in learned] + [one(t, "sdre_tuned")]
        cells.append(f"{one(t, MPC)} ({eps(t, MPC)})" if (t, MPC) in scores else "-")
        cells.append(f"{one(t, OPTIMAL)} ({eps(t, OPTIMAL)})" if (t, OPTIMAL) in scores else "-")
        for a in list(learned) + ["sdre_tuned"]:
            g = gaps.get((t, a))
            pct = None if g is None else 100 * g["gap"]
            cells.append("-" if pct is None else
                         f"{pct:+.0f}%" if abs(pct) < 1e4 else f"{pct:+.2g}%")
        lines.append("| " + " | ".join(cells) + " |")
    n_test = max((int(r["episode"]) for r in rows), default=-1) + 1
    return "\n".join(lines) + (
        f"\n\nMean episode cost on {n_test} test episodes (reset seeds from "
        f"{seed_ranges.TEST.start:,}), lower is better; learned agents: the mean over their training "
        "runs (one run's score: its mean test cost) with a 95% bootstrap interval; tuned SDRE: alpha "
        "chosen on validation episodes; MPC and the optimum (open loop, full knowledge, a local "
        "optimum) on the first test episodes only, their count in parentheses; gap to optimum: "
        "mean (cost - optimal) / optimal on those episodes; a class in parentheses after a cell: "
        "that task's runs trained this sb3-contrib successor of SAC. Full tables: "
        "[docs/benchmark.md](docs/benchmark.md).")


def write_docs(rep: dict, tuning: dict | None, command: str, root=None,
               csv_path=None, mpc_tuning: dict | None = None) -> Path:
    """Rewrite the generated blocks of ``docs/benchmark.md`` (and, given the CSV, the README's
    ``benchmark-headline`` block)."""
    from tss_gym.readme_blocks import ROOT, relative_link, update_doc
    root = ROOT if root is None else Path(root)
    note = f"Generated by `{command}`."
    if csv_path is not None:
        update_doc("README.md", "benchmark-headline", f"{note}\n\n{headline(csv_path)}", root=root)
    update_doc(PAGE, "benchmark-tasks", f"{note}\n\n{rep['per_task']}", root=root)
    fig = relative_link(PROFILE_PNG, PAGE, root=root)
    update_doc(PAGE, "benchmark-aggregate",
               f"{note}\n\n{rep['aggregate']}\n\n![performance profile]({fig})", root=root)
    tune = tuning_table(tuning) if tuning else "(no tuning file)"
    update_doc(PAGE, "benchmark-sdre",
               f"{note}\n\n{tune}\n\nGain routes of the SDRE test episodes (decisions):\n\n"
               f"{rep['routes']}", root=root)
    mpc_tune = ("\n\nMPC's horizon, chosen per task on validation episodes (reset seeds from "
                f"{seed_ranges.VALIDATION.start:,}; `mpc_tuning.json`):\n\n"
                + mpc_tuning_table(mpc_tuning)) if mpc_tuning else ""
    update_doc(PAGE, "benchmark-solvers", f"{note}\n\n{rep['solvers']}{mpc_tune}", root=root)
    return root / "docs" / PAGE


# ----------------------------------------------------------------------------- CLI
def main(argv=None) -> int:
    import tss_gym  # noqa: F401  (registers the IDs)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    ev = sub.add_parser("evaluate", help="score a sweep's runs and the baselines on test seeds")
    ev.add_argument("--sweep", required=True, help="sweep directory (agents.sweep --out)")
    ev.add_argument("--out", default="agents/pretrained", help="output directory")
    ev.add_argument("--csv", default=None, help="CSV (default OUT/benchmark.csv); appended to")
    ev.add_argument("--episodes", type=int, default=DEFAULT_TEST_EPISODES, help="test episodes")
    ev.add_argument("--validation-episodes", type=int, default=DEFAULT_VALIDATION_EPISODES,
                    help="validation episodes per SDRE alpha grid point")
    ev.add_argument("--alpha-grid", type=float, nargs="+", default=list(ALPHA_GRID),
                    help="SDRE alpha grid, multiples of omega0")
    ev.add_argument("--optimal-episodes", type=int, default=DEFAULT_OPTIMAL_EPISODES, metavar="N",
                    help="the open-loop optimum (agents.optimal) on the first N test episodes "
                         "of each task (0: none; about 5-60 s of IPOPT each, docs/optimal.md)")
    ev.add_argument("--mpc-episodes", type=int, default=DEFAULT_MPC_EPISODES, metavar="M",
                    help="MPCPolicy on the first M test episodes of each task (0: none)")
    ev.add_argument("--mpc-horizon", type=int, nargs="+", default=list(DEFAULT_MPC_HORIZON),
                    metavar="H", help="MPC horizon, control intervals; several: chosen per task "
                                      "on validation episodes (OUT/mpc_tuning.json)")
    ev.add_argument("--mpc-validation-episodes", type=int,
                    default=DEFAULT_MPC_VALIDATION_EPISODES, metavar="K",
                    help="validation episodes per MPC horizon (when several are given)")
    ev.add_argument("--mpc-tasks", nargs="+", default=None, metavar="TASK",
                    help="run MPC on these tasks only (names or IDs; default: every task)")
    ev.add_argument("--ship", action="store_true",
                    help="copy each (task, algo)'s validation pick to OUT/<algo>_<Task>.zip "
                         "and every seed's agent to OUT/seeds/")
    ev.add_argument("--ship-seeds", action="store_true",
                    help="only copy every seed's agent to OUT/seeds/ (the shipped picks unchanged)")
    tm = sub.add_parser("tune-mpc", help="MPC's horizon on validation episodes only "
                                         "(OUT/mpc_tuning.json; evaluate reuses it)")
    tm.add_argument("--env", nargs="+", required=True, metavar="ID", help="env IDs")
    tm.add_argument("--out", default="agents/pretrained", help="output directory")
    tm.add_argument("--mpc-horizon", type=int, nargs="+", default=list(DEFAULT_MPC_HORIZON),
                    metavar="H", help="horizons tried, control intervals")
    tm.add_argument("--mpc-validation-episodes", type=int,
                    default=DEFAULT_MPC_VALIDATION_EPISODES, metavar="K")
    rm = sub.add_parser("remove", help="remove the rows of (task, policy) from the CSV, e.g. "
                                       "MPC rows of a previous horizon")
    rm.add_argument("--csv", default="agents/pretrained/benchmark.csv")
    rm.add_argument("--task", nargs="+", required=True, help="task names or IDs")
    rm.add_argument("--algo", required=True, help="policy (algo column), e.g. mpc")
    rp = sub.add_parser("report", help="tables and the profile figure from the CSV")
    rp.add_argument("--csv", default="agents/pretrained/benchmark.csv")
    rp.add_argument("--tuning", default=None, help="sdre_tuning.json (default beside the CSV)")
    rp.add_argument("--n-boot", type=int, default=2000)
    rp.add_argument("--docs", action="store_true", help="write docs/benchmark.md's blocks")
    args = ap.parse_args(argv)
    if args.cmd == "remove":
        for t in args.task:
            n = remove_rows(args.csv, task_name(t), args.algo)
            print(f"{task_name(t)} {args.algo}: {n} rows removed from {args.csv}")
        return 0
    if args.cmd == "tune-mpc":
        for env_id in args.env:
            tune_mpc_into(args.out, env_id, tuple(args.mpc_horizon), args.mpc_validation_episodes)
        return 0
    if args.cmd == "evaluate":
        res = evaluate(args.sweep, args.out, args.csv, args.episodes, args.validation_episodes,
                       tuple(args.alpha_grid), args.ship, optimal_episodes=args.optimal_episodes,
                       mpc_episodes=args.mpc_episodes,
                       mpc_horizon=(args.mpc_horizon[0] if len(args.mpc_horizon) == 1
                                    else tuple(args.mpc_horizon)),
                       mpc_tasks=args.mpc_tasks, ship_seeds=args.ship_seeds,
                       mpc_validation_episodes=args.mpc_validation_episodes)
        print(f"{res['rows_added']} rows added in {res['wall_s']:.1f} s")
        return 0
    tuning_path = Path(args.tuning) if args.tuning else Path(args.csv).parent / "sdre_tuning.json"
    tuning = json.loads(tuning_path.read_text()) if tuning_path.exists() else None
    mpc_tuning_path = Path(args.csv).parent / "mpc_tuning.json"
    mpc_tuning = (json.loads(mpc_tuning_path.read_text()) if mpc_tuning_path.exists() else None)
    from tss_gym.readme_blocks import ROOT
    rep = report(args.csv, args.n_boot, figure=ROOT / PROFILE_PNG if args.docs else None)
    print(rep["per_task"], rep["aggregate"], rep["routes"], rep["solvers"], sep="\n\n")
    if args.docs:
        cmd = f"python -m agents.benchmark report --csv {args.csv} --docs"
        print(f"wrote {write_docs(rep, tuning, cmd, csv_path=args.csv, mpc_tuning=mpc_tuning)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
