"""The hyperparameters of a training run: ``agents/rl/hyperparams.yaml`` read and merged
(defaults per algorithm <- the task's entry <- overrides), the SB3 constructor arguments of an
entry, the ``KEY=VALUE`` parser of the command lines, and the SDRE alpha a task's entry sets."""
from __future__ import annotations

import functools
from pathlib import Path

import yaml

#: the training defaults per algorithm and per task (with the reasoning in its comments)
HYPERPARAMS = Path(__file__).with_name("hyperparams.yaml")


#: the learners a run can train: plain PPO / SAC, residuals on SDRE-alpha (``*_residual``),
#: warm starts from SDRE-alpha's rollouts (``*_bc``), rewards shaped by SDRE-alpha's value
#: (``*_shaped``, :mod:`agents.rl.shaping`) and a residual on SDRE-alpha cloned from the trajectory
#: optimum first (``ppo_imitation``, :mod:`agents.rl.imitation`)
ALGOS = ("ppo", "sac", "ppo_residual", "sac_residual", "ppo_bc", "sac_bc", "ppo_shaped",
         "sac_shaped", "ppo_imitation")


def base_algo(algo: str) -> str:
    """The SB3 algorithm under a learner: ``'ppo'`` for ``ppo``, ``ppo_residual``, ``ppo_bc``."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {ALGOS}")
    return algo.split("_", 1)[0]


def guidance_of(algo: str) -> str | None:
    """None (plain RL), ``'residual'`` (a bounded correction to SDRE-alpha), ``'bc'`` (behaviour
    cloning of SDRE-alpha before RL continues), ``'shaped'`` (the reward shaped by a potential
    from SDRE-alpha's Riccati solution) or ``'imitation'`` (a residual on SDRE-alpha whose actor
    first clones the trajectory optimum's corrections)."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {ALGOS}")
    return algo.partition("_")[2] or None


#: keys of a hyperparams.yaml entry that are not SB3 constructor arguments (the guided learners':
#: residual_scale, warmup_steps, bc_steps, bc_epochs, bc_batch_size, bc_learning_rate,
#: shaping_scale; the imitation learner's bc_episodes and bc_success_fraction)
GUIDED_KEYS = ("residual_scale", "warmup_steps", "bc_steps", "bc_epochs", "bc_batch_size",
               "bc_learning_rate", "shaping_scale", "bc_episodes", "bc_success_fraction")
#: keep_best's rules (the key ``keep_best_rule``) -> how ``run.json``'s ``selected`` names them.
#: A task whose goal counts success (Suppression) can select on it; ties are broken by the cost,
#: then by the earlier checkpoint.
KEEP_BEST_RULES = {"cost": "lowest held-out cost",
                   "success": "highest held-out success rate, then lowest held-out cost"}
META_KEYS = ("n_envs", "n_timesteps", "normalize", "policy", "sdre_alpha", "env_kwargs",
             "checkpoint_freq", "vec", "eval_freq", "eval_episodes", "keep_best",
             "keep_best_rule", "algo_class", "step_cost_cap") + GUIDED_KEYS



#: prefix of a searched key that samples ``1 - value`` (a discount or GAE factor near 1, searched
#: log-uniformly in its distance to 1: ``1-gamma`` = 1e-3 is gamma = 0.999)
ONE_MINUS = "1-"


def hyperparams_of_sample(sampled: dict) -> dict:
    """A search's sample as hyperparameters: ``{"1-gamma": 0.001}`` -> ``{"gamma": 0.999}``
    (:data:`ONE_MINUS`), every other key as it is."""
    out = {}
    for key, value in (sampled or {}).items():
        if key.startswith(ONE_MINUS):
            name = key[len(ONE_MINUS):]
            if name in sampled:
                raise ValueError(f"the sample holds both {key!r} and {name!r}")
            out[name] = 1.0 - float(value)
        else:
            out[key] = value
    return out


def sample_of_hyperparams(hp: dict, keys) -> dict:
    """:func:`hyperparams_of_sample`'s inverse for the search-space ``keys``: ``{"gamma": 0.999}``
    -> ``{"1-gamma": 0.001}`` for the key ``"1-gamma"``, every other key's value as it is."""
    return {key: 1.0 - float(hp[key[len(ONE_MINUS):]]) if key.startswith(ONE_MINUS) else hp[key]
            for key in keys}


def parse_value(text: str):
    """'3' -> 3, '1e-3' -> 0.001, 'true' -> True, '[64, 64]' -> [64, 64], else the string."""
    if not isinstance(text, str):
        return text
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_kv(items) -> dict:
    """['a=1', 'b.c=x'] -> {'a': 1, 'b': {'c': 'x'}} (dots nest)."""
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"expected KEY=VALUE, got {item!r}")
        key, val = item.split("=", 1)
        d = out
        parts = key.strip().split(".")
        for p in parts[:-1]:
            d = d.setdefault(p, {})
        d[parts[-1]] = parse_value(val.strip())
    return out


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in (over or {}).items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_hyperparams_file(path=HYPERPARAMS) -> dict:
    with open(path) as f:
        return yaml.safe_load(f)


def task_entry(table: dict, env_id: str) -> dict:
    tasks = table.get("tasks", {})
    short = env_id.split("/")[-1]
    for key in (env_id, short):
        if key in tasks:
            return tasks[key] or {}
    return {}


def get_hyperparams(env_id: str, algo: str, overrides: dict | None = None,
                    table: dict | None = None) -> dict:
    """defaults[algo] <- tasks[env][algo] <- overrides (``--hyperparams``). A guided learner
    (``ppo_residual``, ``sac_bc``, ...) starts from its base algorithm's:
    defaults[base] <- defaults[algo] <- tasks[env][base] <- tasks[env][algo] <- overrides, so a
    task's setting of its base (``vec: dummy``, ``algo_class: TQC``) applies to it too."""
    base = base_algo(algo)
    table = load_hyperparams_file() if table is None else table
    defaults, entry = table.get("defaults", {}), task_entry(table, env_id)
    layers = [defaults.get(algo, {})] if base == algo else [
        defaults.get(base, {}), defaults.get(algo, {}), entry.get(base, {})]
    hp: dict = {}
    for layer in layers + [entry.get(algo, {}), overrides or {}]:
        hp = _merge(hp, layer or {})
    return hp


def _schedule(v):
    """'lin_3e-4' -> linear decay from 3e-4 to 0 (rl-zoo convention); numbers unchanged."""
    if isinstance(v, str) and v.startswith("lin_"):
        v0 = float(v[4:])
        return functools.partial(_linear, v0)
    return v


def _linear(v0, progress_remaining):
    return v0 * progress_remaining


def sb3_kwargs(hp: dict) -> dict:
    """The SB3 constructor arguments of a hyperparameter dict (activation names resolved); a key
    set to null (``None``) is left out, so the algorithm's own default applies (e.g. ``tau: null``
    for CrossQ, which has no target network)."""
    import torch.nn as nn
    kw = {k: v for k, v in hp.items() if k not in META_KEYS and v is not None}
    for k in ("learning_rate", "clip_range"):
        if k in kw:
            kw[k] = _schedule(kw[k])
    pk = dict(kw.get("policy_kwargs") or {})
    act = pk.get("activation_fn")
    if isinstance(act, str):
        acts = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
        if act.lower() not in acts:
            raise ValueError(f"policy_kwargs.activation_fn = {act!r} is not one of {list(acts)}")
        pk["activation_fn"] = acts[act.lower()]
    if pk:
        kw["policy_kwargs"] = pk
    return kw



def sdre_alpha_for(env_id: str, table: dict | None = None) -> float:
    """The SDRE alpha (1/s) that the task's entry of ``hyperparams.yaml`` sets (0 if none): the
    SDRE of a run's comparison."""
    table = load_hyperparams_file() if table is None else table
    return float(task_entry(table, env_id).get("sdre_alpha", 0.0))
