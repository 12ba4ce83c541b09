"""The benchmark's protocol constants and :class:`BenchmarkConfig`, the record of one
``evaluate`` (what ``python -m agents.benchmark evaluate`` builds from its flags)."""
from __future__ import annotations

import dataclasses

from ..control.baselines import PD_GAIN_SCALES
from ..control.mpc.defaults import DEFAULT_MPC_HORIZON, DEFAULT_MPC_VALIDATION_EPISODES
from ..control.sdre.defaults import ALPHA_GRID
from ..evaluation.seeds import DEFAULT_VALIDATION_EPISODES
from ..rl.hyperparams import ALGOS

DEFAULT_TEST_EPISODES = 100


#: the baselines every task gets, in the order they are evaluated (``pd_tuned``, the PD law with
#: gains chosen on validation episodes, last: the rows of the others keep their order)
BASELINES = ("zero", "pd", "sdre", "sdre_tuned", "pd_tuned")


#: the learned rows: every algorithm a sweep can train (plain PPO / SAC and the learners guided by
#: SDRE-alpha, ``agents.rl.hyperparams.ALGOS``)
LEARNED = ALGOS


#: the solver baselines, on the first M / N test episodes of a task
MPC, OPTIMAL = "mpc", "optimal"


DEFAULT_MPC_EPISODES = 5


DEFAULT_OPTIMAL_EPISODES = 5


#: the order of the policies in the report (tuned PD beside PD, MPC beside SDRE, the optimum last)
REPORT_ORDER = ("zero", "pd", "pd_tuned", "sdre", "sdre_tuned", MPC) + LEARNED + (OPTIMAL,)



@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    """One test-seed evaluation of a sweep (:func:`agents.benchmark.evaluate.evaluate`).

    Attributes:
        sweep_dir: the sweep directory (``agents.sweep --out``), its runs in ``runs/*/``.
        out_dir: where the CSV, ``sdre_tuning.json``, ``pd_tuning.json``, ``mpc_tuning.json``,
            ``picks.json`` and, with ``ship``, the shipped agents go (``agents/pretrained/rerun`` for
            the committed benchmark, ``agents/pretrained`` for the -v0 one).
        csv_path: the CSV appended to; None: ``out_dir/benchmark.csv``.
        n_episodes: test episodes per policy (reset seeds ``TEST.start + i``).
        validation_episodes: validation episodes per SDRE alpha grid point.
        grid: SDRE's alpha grid, multiples of omega0.
        pd_kp_scales, pd_kd_scales: the tuned PD's grid, multiples of the default proportional
            and derivative gains (``agents.control.baselines.PD_DEFAULT_GAINS``); validated on
            ``validation_episodes`` episodes per point.
        ship: copy each (task, algo)'s validation pick to ``out_dir/<algo>_<Task>.zip`` and every
            seed's agent to ``out_dir/seeds/``.
        ship_seeds: only copy every seed's agent to ``out_dir/seeds/``.
        env_kwargs: the task's ``gym.make`` keyword arguments (the runs must have trained on them).
        optimal_episodes: the open-loop optimum on the first N test episodes (0: none; at most
            ``n_episodes``).
        mpc_episodes: MPC on the first M test episodes (0: none; at most ``n_episodes``).
        mpc_horizon: MPC's horizon, control intervals, or several (chosen per task on
            ``mpc_validation_episodes`` validation episodes, ``out_dir/mpc_tuning.json``).
        mpc_tasks: the task names or IDs MPC runs on; None: every task of the sweep.
        mpc_validation_episodes: validation episodes per MPC horizon (when several are given).
    """

    sweep_dir: object
    out_dir: object
    csv_path: object = None
    n_episodes: int = DEFAULT_TEST_EPISODES
    validation_episodes: int = DEFAULT_VALIDATION_EPISODES
    grid: tuple = ALPHA_GRID
    pd_kp_scales: tuple = PD_GAIN_SCALES
    pd_kd_scales: tuple = PD_GAIN_SCALES
    ship: bool = False
    ship_seeds: bool = False
    env_kwargs: dict | None = None
    optimal_episodes: int = DEFAULT_OPTIMAL_EPISODES
    mpc_episodes: int = DEFAULT_MPC_EPISODES
    mpc_horizon: object = DEFAULT_MPC_HORIZON
    mpc_tasks: tuple | None = None
    mpc_validation_episodes: int = DEFAULT_MPC_VALIDATION_EPISODES
