"""The one ``load_agent``: an SB3 zip back into its class (PPO, SAC, or an sb3-contrib successor
of SAC), and :func:`algo_class`, the class a training run's hyperparameters name."""
from __future__ import annotations

import json
import zipfile
from pathlib import Path


def algo_class(algo: str, name: str | None = None):
    """SB3's PPO or SAC, or the class ``name`` gives: ``"SAC"``, ``"PPO"`` or an sb3-contrib
    successor of SAC (``"CrossQ"``, ``"TQC"``), as the hyperparameters' ``algo_class``."""
    from stable_baselines3 import PPO, SAC
    if name is None:
        return {"ppo": PPO, "sac": SAC}[algo]
    allowed = {"ppo": ("PPO",), "sac": ("SAC", "CrossQ", "TQC")}[algo]
    if name not in allowed:
        raise ValueError(f"algo_class = {name!r} is not one of {allowed} for algo {algo!r}")
    if name in ("PPO", "SAC"):
        return {"PPO": PPO, "SAC": SAC}[name]
    import sb3_contrib
    return getattr(sb3_contrib, name)


def saved_class_module(path) -> str:
    """The module of the policy class an SB3 zip was saved with (e.g. ``sb3_contrib.tqc.policies``),
    from its ``data`` entry; '' if the zip does not say."""
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
        return str(data.get("policy_class", {}).get("__module__", ""))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return ""


def load_agent(path: str, env=None):
    """Load an SB3 zip: an sb3-contrib class (TQC, CrossQ) where the zip's policy class comes from
    one, else PPO or SAC, read from the file name (ppo_/sac_...) or tried."""
    from stable_baselines3 import PPO, SAC
    module = saved_class_module(path)
    if module.startswith("sb3_contrib."):
        name = {"tqc": "TQC", "crossq": "CrossQ"}.get(module.split(".")[1], module)
        return algo_class("sac", name).load(path, device="cpu")  # raises for another class
    name = Path(path).name.lower()
    order = [SAC, PPO] if name.startswith("sac") else [PPO, SAC]
    err = None
    for cls in order:
        try:
            return cls.load(path, device="cpu")
        except Exception as e:  # wrong class for this file
            err = e
    raise ValueError(f"could not load {path} as PPO or SAC: {err}")
