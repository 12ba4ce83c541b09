"""The reference policies a comparison includes: SDRE, zero torque and the PD law."""
from __future__ import annotations

import numpy as np

from ..control.baselines import PDPolicy, ZeroPolicy, make_sdre
from .envs import make_env


def reference_policies(env_id: str, env_kwargs=None, sdre=True, zero=True, alpha=0.0, pd=False,
                       pd_scales=None):
    """[(label, policy)] for SDRE, zero torque and the PD law on this task; ``alpha``: SDRE's
    degree of stability, 1/s, or several (one SDRE row each; the task's own from the
    hyperparameters: ``agents.rl.hyperparams.sdre_alpha_for``). ``pd``: the PD law at its default
    gains (:class:`~agents.control.baselines.PDPolicy`); ``pd_scales``: ``(kp scale, kd scale)``,
    a PD row with the default gains scaled so (e.g. the benchmark's tuned PD,
    ``agents/pretrained/rerun/pd_tuning.json``), or None."""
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
    if pd:
        out.append(("PD", PDPolicy(env)))
    if pd_scales is not None:
        if len(pd_scales) != 2:
            raise ValueError(f"pd_scales = {pd_scales!r} must be (kp scale, kd scale)")
        kp, kd = (float(v) for v in pd_scales)
        out.append((f"PD (gains x {kp:g}, {kd:g})", PDPolicy.scaled(env, kp, kd)))
    return out
