"""rl-baselines3-zoo's hyperparameter files (``hyperparams/<algo>.yml``), generated from
``agents/rl/hyperparams.yaml`` (``python -m agents.rl write-zoo``; a test fails when they differ).

Only the plain learners (PPO, SAC and SAC's sb3-contrib successors) have zoo entries: the zoo
cannot express a base controller or a warm start, so the guided learners (``ppo_residual``,
``sac_residual``, ``ppo_bc``, ``sac_bc``) train through ``train.py`` only."""
from __future__ import annotations

from pathlib import Path

import yaml

import tss_gym

from .hyperparams import get_hyperparams, load_hyperparams_file

#: the repository's hyperparams/ folder (rl-zoo3's ``-conf`` files)
ZOO_DIR = Path(__file__).resolve().parents[2] / "hyperparams"


#: keys only train.py understands (the zoo builds its own DummyVecEnv, evaluates with its own
#: EvalCallback, and takes SDRE's alpha from nowhere)
ZOO_DROP = ("vec", "eval_freq", "eval_episodes", "keep_best", "keep_best_rule", "checkpoint_freq",
            "sdre_alpha", "algo_class")


def _py_literal(v) -> str:
    if isinstance(v, dict):
        return "dict(" + ", ".join(f"{k}={_py_literal(x)}" for k, x in v.items()) + ")"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_py_literal(x) for x in v) + "]"
    return repr(v)


def zoo_entry(hp: dict) -> dict:
    """One rl-zoo3 hyperparameter entry (``ExperimentManager`` conventions) of a resolved
    :func:`get_hyperparams` dict: ``policy_kwargs`` as the python expression the zoo evaluates
    (``activation_fn=nn.ReLU``), ``normalize: reward`` as ``"dict(norm_obs=False,
    norm_reward=True)"``, ``step_cost_cap`` as the zoo's ``env_wrapper``
    (:class:`~agents.rl.cost_cap.StepCostCapWrapper`), the train.py-only keys (:data:`ZOO_DROP`)
    left out."""
    out = {k: v for k, v in hp.items() if k not in ZOO_DROP}
    norm = out.pop("normalize", None)
    if norm == "reward":
        out["normalize"] = "dict(norm_obs=False, norm_reward=True)"
    pk = dict(out.get("policy_kwargs") or {})
    if pk:
        act = pk.pop("activation_fn", None)
        text = _py_literal(pk)
        if act is not None:
            name = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}[act.lower()]
            text = text[:-1] + (", " if pk else "") + f"activation_fn=nn.{name})"
        out["policy_kwargs"] = text
    cap = out.pop("step_cost_cap", None)
    if cap is not None:  # the same cap on each of the zoo's single envs
        out["env_wrapper"] = [{"agents.rl.cost_cap.StepCostCapWrapper": {"cap": float(cap)}}]
    if "n_timesteps" in out:
        out["n_timesteps"] = float(out["n_timesteps"])  # the zoo's files write 1e6 style floats
    return dict(sorted(out.items()))


#: rl-zoo3's algorithm names -> (this project's algo, the class its entries train): a task whose
#: yaml ``sac`` entry names an sb3-contrib ``algo_class`` goes into that class's zoo file
ZOO_ALGOS = {"ppo": ("ppo", "PPO"), "sac": ("sac", "SAC"), "tqc": ("sac", "TQC"),
             "crossq": ("sac", "CrossQ")}


def zoo_env_ids(zoo_algo: str, table: dict | None = None) -> list[str]:
    """The IDs whose entry trains the class of rl-zoo3's ``zoo_algo`` (:data:`ZOO_ALGOS`)."""
    if zoo_algo not in ZOO_ALGOS:
        raise ValueError(f"zoo algo = {zoo_algo!r} is not one of {sorted(ZOO_ALGOS)}")
    algo, cls = ZOO_ALGOS[zoo_algo]
    table = load_hyperparams_file() if table is None else table
    return [env_id for env_id in (*tss_gym.ENV_IDS, *tss_gym.ROBUST_IDS)
            if (get_hyperparams(env_id, algo, table=table).get("algo_class")
                or algo.upper()) == cls]


def zoo_yaml(zoo_algo: str, table: dict | None = None) -> str:
    """The text of ``hyperparams/<zoo_algo>.yml`` (rl-zoo3's ``--algo`` name: ``ppo``, ``sac``,
    ``tqc``, ``crossq``) for the tss-gym IDs whose entry trains that class (generated, see
    :func:`write_zoo`)."""
    table = load_hyperparams_file() if table is None else table
    ids = zoo_env_ids(zoo_algo, table)
    algo, cls = ZOO_ALGOS[zoo_algo]
    body = {env_id: zoo_entry(get_hyperparams(env_id, algo, table=table))
            for env_id in ids}
    head = (f"# rl-baselines3-zoo hyperparameters ({zoo_algo}: {cls}) for the tss-gym IDs"
            + (f" whose {algo} entry names algo_class {cls}" if cls not in ("PPO", "SAC") else "")
            + ".\n# GENERATED from agents/rl/hyperparams.yaml by `python -m agents.rl write-zoo`:\n"
            "# edit that file, not this one. The zoo runs the single envs in its own DummyVecEnv\n"
            "# (train.py's vec: native is the same env batched: same episodes, faster).\n")
    class _NoAliases(yaml.SafeDumper):  # shared default dicts written out, not as &id anchors
        def ignore_aliases(self, data):
            return True

    return head + yaml.dump(body, Dumper=_NoAliases, sort_keys=False, default_flow_style=False,
                            width=100)


def zoo_files(table: dict | None = None) -> list[str]:
    """rl-zoo3 algorithm names that have at least one ID (the files :func:`write_zoo` writes)."""
    return [z for z in ZOO_ALGOS if zoo_env_ids(z, table)]


def write_zoo(out_dir=ZOO_DIR, table: dict | None = None) -> list[Path]:
    """Write ``hyperparams/<zoo algo>.yml`` (rl-zoo3's ``-conf`` files: ``ppo.yml``, ``sac.yml``,
    and ``tqc.yml`` / ``crossq.yml`` where an entry names that class); a stale file of a class no
    entry uses any more is removed."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    names = zoo_files(table)
    for zoo_algo in ZOO_ALGOS:
        p = out_dir / f"{zoo_algo}.yml"
        if zoo_algo in names:
            p.write_text(zoo_yaml(zoo_algo, table))
            paths.append(p)
        elif p.exists():
            p.unlink()
    return paths
