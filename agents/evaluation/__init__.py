"""Evaluation: one rollout loop, one ``make_env``, one ``load_agent``, the protocol's seed ranges
and the statistics of a benchmark.

- :mod:`.envs`: ``make_env``, ``task_name`` and what a rollout reads of a task;
- :mod:`.rollout`: ``rollout`` (one episode's metrics), ``evaluate_policy_on`` (held-out starts);
- :mod:`.heldout`: ``heldout_costs``, many episodes batched in one vector env;
- :mod:`.loading`: ``load_agent``, ``algo_class``;
- :mod:`.references`: SDRE and zero torque, the references of every comparison;
- :mod:`.optimum`: the open-loop optimum as an evaluation row, and the gap to it;
- :mod:`.compare`, :mod:`.table`: several policies on the same starts, their JSON, table and plot;
- :mod:`.seeds`: the training / validation / test seed ranges; :mod:`.stats`: IQM, intervals.

Nothing here imports the RL side or the benchmark.
"""
from .envs import make_env, task_name
from .heldout import heldout_costs
from .loading import algo_class, load_agent
from .rollout import EVAL_SEED, SETTLE_BOUND_DEG, ActionReplay, evaluate_policy_on, rollout, settle_index

__all__ = ["make_env", "task_name", "heldout_costs", "algo_class", "load_agent", "EVAL_SEED",
           "SETTLE_BOUND_DEG", "ActionReplay", "evaluate_policy_on", "rollout", "settle_index"]
