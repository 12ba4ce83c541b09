"""The benchmark's command line: ``python -m agents.benchmark evaluate | tune-mpc | ship | remove |
report`` (see :mod:`agents.benchmark.evaluate`)."""
from __future__ import annotations

import argparse
import json
import math

import tss_gym  # noqa: F401  (registers the IDs)

from ..control.baselines import PD_GAIN_SCALES
from ..control.mpc.defaults import DEFAULT_MPC_HORIZON, DEFAULT_MPC_VALIDATION_EPISODES
from ..control.sdre.defaults import ALPHA_GRID
from ..evaluation.envs import task_name
from ..evaluation.seeds import DEFAULT_VALIDATION_EPISODES
from .config import DEFAULT_MPC_EPISODES, DEFAULT_OPTIMAL_EPISODES, DEFAULT_TEST_EPISODES, BenchmarkConfig
from .evaluate import evaluate
from .report import report
from .runs import finished_runs, pick_by_validation, ship_picks
from .store import remove_rows
from .tuning import tune_mpc_into

#: the benchmark on the current IDs (the -v0 benchmark: ``agents/pretrained``, named with --out)
BENCHMARK_DIR = "agents/pretrained/rerun"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    ev = sub.add_parser("evaluate", help="score a sweep's runs and the baselines on test seeds")
    ev.add_argument("--sweep", required=True, help="sweep directory (agents.sweep --out)")
    ev.add_argument("--out", default=BENCHMARK_DIR, help="output directory")
    ev.add_argument("--csv", default=None, help="CSV (default OUT/benchmark.csv); appended to")
    ev.add_argument("--episodes", type=int, default=DEFAULT_TEST_EPISODES, help="test episodes")
    ev.add_argument("--validation-episodes", type=int, default=DEFAULT_VALIDATION_EPISODES,
                    help="validation episodes per SDRE alpha and tuned-PD grid point")
    ev.add_argument("--alpha-grid", type=float, nargs="+", default=list(ALPHA_GRID),
                    help="SDRE alpha grid, multiples of omega0")
    ev.add_argument("--pd-kp-scales", type=float, nargs="+", default=list(PD_GAIN_SCALES),
                    metavar="S", help="tuned PD's grid: multiples of the default proportional "
                                      "gains (with every --pd-kd-scales value)")
    ev.add_argument("--pd-kd-scales", type=float, nargs="+", default=list(PD_GAIN_SCALES),
                    metavar="S", help="tuned PD's grid: multiples of the default derivative gains")
    ev.add_argument("--optimal-episodes", type=int, default=DEFAULT_OPTIMAL_EPISODES, metavar="N",
                    help="the open-loop optimum (agents.control.mpc.optimal) on the first N "
                         "test episodes "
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
    tm.add_argument("--out", default=BENCHMARK_DIR, help="output directory")
    tm.add_argument("--mpc-horizon", type=int, nargs="+", default=list(DEFAULT_MPC_HORIZON),
                    metavar="H", help="horizons tried, control intervals")
    tm.add_argument("--mpc-validation-episodes", type=int,
                    default=DEFAULT_MPC_VALIDATION_EPISODES, metavar="K")
    sh = sub.add_parser("ship", help="copy each (task, algo)'s validation pick of a scored sweep "
                                     "to DEST/<algo>_<Task>.zip with its JSON (the seeds' agents "
                                     "stay in the sweep)")
    sh.add_argument("--sweep", required=True, help="sweep directory with validation scores "
                                                   "(e.g. agents/pretrained/rerun/sweep)")
    sh.add_argument("--dest", default="agents/pretrained", help="where the picks go")
    rm = sub.add_parser("remove", help="remove the rows of (task, policy) from the CSV, e.g. "
                                       "MPC rows of a previous horizon")
    rm.add_argument("--csv", default=f"{BENCHMARK_DIR}/benchmark.csv")
    rm.add_argument("--task", nargs="+", required=True, help="task names or IDs")
    rm.add_argument("--algo", required=True, help="policy (algo column), e.g. mpc")
    rp = sub.add_parser("report", help="the report's numbers from the CSV, as JSON (the tables of "
                                       "docs/benchmark.md: python docs/_scripts/benchmark.py)")
    rp.add_argument("--csv", default=f"{BENCHMARK_DIR}/benchmark.csv")
    rp.add_argument("--n-boot", type=int, default=2000)
    return ap


def config_from_args(args) -> BenchmarkConfig:
    """The :class:`BenchmarkConfig` of ``evaluate``'s flags."""
    return BenchmarkConfig(
        sweep_dir=args.sweep, out_dir=args.out, csv_path=args.csv, n_episodes=args.episodes,
        validation_episodes=args.validation_episodes, grid=tuple(args.alpha_grid),
        pd_kp_scales=tuple(args.pd_kp_scales), pd_kd_scales=tuple(args.pd_kd_scales), ship=args.ship,
        ship_seeds=args.ship_seeds, optimal_episodes=args.optimal_episodes,
        mpc_episodes=args.mpc_episodes,
        mpc_horizon=(args.mpc_horizon[0] if len(args.mpc_horizon) == 1
                     else tuple(args.mpc_horizon)),
        mpc_tasks=args.mpc_tasks, mpc_validation_episodes=args.mpc_validation_episodes)


def _plain(o):
    """JSON-ready: tuples as lists, tuple keys joined by ``/``, NaN as null."""
    if isinstance(o, dict):
        return {("/".join(map(str, k)) if isinstance(k, tuple) else k): _plain(v)
                for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.cmd == "remove":
        for t in args.task:
            n = remove_rows(args.csv, task_name(t), args.algo)
            print(f"{task_name(t)} {args.algo}: {n} rows removed from {args.csv}")
        return 0
    if args.cmd == "tune-mpc":
        for env_id in args.env:
            tune_mpc_into(args.out, env_id, tuple(args.mpc_horizon), args.mpc_validation_episodes)
        return 0
    if args.cmd == "ship":
        runs = finished_runs(args.sweep)
        picks = pick_by_validation(runs)
        if not picks:
            raise SystemExit(f"--sweep {args.sweep}: no finished run with a validation score")
        ship_picks(runs, picks, args.dest)
        return 0
    if args.cmd == "evaluate":
        res = evaluate(config_from_args(args))
        print(f"{res['rows_added']} rows added in {res['wall_s']:.1f} s")
        return 0
    print(json.dumps(_plain(report(args.csv, args.n_boot)), indent=1, default=float))
    return 0
