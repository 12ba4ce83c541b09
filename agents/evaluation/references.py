"""The reference policies every comparison includes: SDRE and zero torque."""
from __future__ import annotations

import numpy as np

from ..control.baselines import ZeroPolicy, make_sdre
from .envs import make_env


def reference_policies(env_id: str, env_kwargs=None, sdre=True, zero=True, alpha=0.0):
    """[(label, policy)] for SDRE and zero torque on this task; ``alpha``: SDRE's degree of
    stability, 1/s, or several (one SDRE row each; the task's own from the hyperparameters:
    ``agents.rl.hyperparams.sdre_alpha_for``)."""
    out = []
    env = make_env(env_id, env_kwargs)
    if sdre:
        alphas = list(np.atleast_1d(alpha))
        w = getattr(getattr(env.unwrapped, "params", None), "orbit_rate", None)
        for a in alphas:
            a = float(a)
            lab = f"{a / w:.3g} omega0" if (w and a) else f"{a:g}"
            out.append((f"SDRE (alpha={lab})", make_sdre(env, alpha=a)))
    if zero:
        out.append(("zero torque", ZeroPolicy(env)))
    return out
