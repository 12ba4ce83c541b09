"""The one ``load_agent``: an SB3 zip back into its class (PPO, SAC, or an sb3-contrib successor
of SAC), and :func:`algo_class`, the class a training run's hyperparameters name."""
from __future__ import annotations

import json
from pathlib import Path

from ..control.residual import ResidualPolicy, ResidualSpec
from ..pretrained.manifest import is_shipped, verify
from ..pretrained.sb3_zip import load_for_acting, read_data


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


#: The policy module an SB3 zip names -> (algo, class name) that loads it.
POLICY_MODULES = {
    "stable_baselines3.common.policies": ("ppo", None),
    "stable_baselines3.sac.policies": ("sac", None),
    "sb3_contrib.tqc.policies": ("sac", "TQC"),
    "sb3_contrib.crossq.policies": ("sac", "CrossQ"),
}


def saved_class_module(path) -> str:
    """The module of the policy class an SB3 zip was saved with (e.g. ``sb3_contrib.tqc.policies``),
    from its ``data`` entry (nothing unpickled); ``ValueError`` naming the file when it is not an
    SB3 zip."""
    return str(read_data(path).get("policy_class", {}).get("__module__", ""))


def class_of_zip(path):
    """The algorithm class that loads the zip at ``path``, from the policy module it names."""
    module = saved_class_module(path)
    if module not in POLICY_MODULES:
        raise ValueError(f"{path}: policy class from {module!r}; load_agent knows "
                         f"{sorted(POLICY_MODULES)}")
    return algo_class(*POLICY_MODULES[module])


def residual_spec_of(path) -> ResidualSpec | None:
    """The residual spec a run records beside its zip, if any: ``<name>.json``'s ``residual`` (a
    shipped agent's record), else that of the run record in the same folder whose ``model`` is
    this file: ``run.json`` (``train.py``'s and a sweep trial's output folder) or ``state.json``
    (a run's ``checkpoints/``)."""
    path = Path(path)
    record = path.with_suffix(".json")
    if record.is_file():
        spec = json.loads(record.read_text()).get("residual")
    else:
        spec = None
        for run in (path.parent / "run.json", path.parent / "state.json"):
            info = json.loads(run.read_text()) if run.is_file() else {}
            if info.get("model") == path.name:
                spec = info.get("residual")
                break
    return None if spec is None else ResidualSpec.from_dict(spec)


def load_agent(path, env=None, allow_pickle: bool = False):
    """A policy with SB3's ``predict`` from the zip at ``path``.

    - A shipped file (under ``agents/pretrained``) and the record beside it (``<name>.json``)
      must match ``MANIFEST.sha256`` (:func:`agents.pretrained.manifest.verify`,
      ``ManifestError`` otherwise).
    - The zip is rebuilt for acting without unpickling anything
      (:func:`agents.pretrained.sb3_zip.load_for_acting`): loading an agent from elsewhere runs
      none of its code. ``allow_pickle=True`` uses SB3's own load instead, which **executes the
      file's pickled objects**: only for files you trust (a custom policy class, say).
    - The class comes from the policy module the zip names (PPO, SAC, TQC, CrossQ).
    - A residual run (its record names a ``residual`` base) comes back as a
      :class:`~agents.rl.residual.ResidualPolicy` on that base; it needs ``env``.
    ``env``: the spaces must equal the saved ones."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path = {str(path)!r}: no such file")
    if is_shipped(path):
        verify(path)
        if path.with_suffix(".json").is_file():  # the record can change how the agent acts
            verify(path.with_suffix(".json"))
    cls = class_of_zip(path)
    model = cls.load(str(path), device="cpu") if allow_pickle else load_for_acting(path, cls, env)
    spec = residual_spec_of(path)
    if spec is None:
        return model
    if env is None:
        raise ValueError(f"{path} is a residual agent on {spec.base}: load_agent(path, env) needs "
                         "the env its base acts on")
    return ResidualPolicy(model, spec, env)
