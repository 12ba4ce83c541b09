"""Controllers for the tss-gym tasks: the SDRE baseline (``SDREPolicy``), nonlinear MPC
(``MPCPolicy``, needs casadi), the reference baselines and the RL agents.

By job: :mod:`agents.control` (controllers), :mod:`agents.evaluation` (rollouts, seeds,
statistics), :mod:`agents.rl` (training, sweeps), :mod:`agents.benchmark` (the benchmark's CSV
and report data). This face is imported by none of them."""
from .control.baselines import PDPolicy, RandomPolicy, ZeroPolicy
from .control.sdre.controller import SDREController
from .control.sdre.policy import SDREPolicy

__all__ = ["SDREPolicy", "SDREController", "MPCPolicy", "ZeroPolicy", "RandomPolicy", "PDPolicy"]


def __getattr__(name):
    if name == "MPCPolicy":  # lazy: casadi is an optional extra ('control')
        from .control.mpc.mpc import MPCPolicy
        return MPCPolicy
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
