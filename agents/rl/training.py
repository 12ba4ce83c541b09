"""Training machinery behind ``train.py``: hyperparameters, vector envs, checkpoints, resume.

Checkpoints (``DIR/checkpoints/``) hold, at one consistent instant (the start of a rollout
collection, i.e. after the policy update on every step counted so far):

- ``model_<N>.zip``         the SB3 model (weights, optimizer states, ``num_timesteps = N``);
- ``replay_buffer_<N>.pkl`` SAC's replay buffer (every transition of the N steps);
- ``vecnormalize_<N>.pkl``  the reward-normalization statistics, if the run uses them;
- ``state.json``            written last (atomically): the step counter N, the file names, the
  wall time spent so far and the run's settings. ``--resume`` reads it, so a crash while
  writing a checkpoint leaves the previous one usable; older checkpoint files are removed.

Resuming reloads all of that, calls ``learn(remaining, reset_num_timesteps=False)`` and so ends
at the same ``num_timesteps`` as an uninterrupted run, with the same learning-rate schedule and
TensorBoard curve. What is not restored: the episodes that were in progress (the envs are
reset, so their partial episodes restart from new initial states) and the random-generator
streams (re-seeded from ``seed + N``).
"""
from __future__ import annotations

import functools
import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import yaml

HYPERPARAMS = Path(__file__).with_name("hyperparams.yaml")
ALGOS = ("ppo", "sac")
VEC_KINDS = ("dummy", "subproc", "native")
#: keys of a hyperparams.yaml entry that are not SB3 constructor arguments
META_KEYS = ("n_envs", "n_timesteps", "normalize", "policy", "sdre_alpha", "env_kwargs",
             "checkpoint_freq", "vec", "eval_freq", "eval_episodes", "algo_class")


# ----------------------------------------------------------------------------- parsing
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


# ----------------------------------------------------------------------------- hyperparams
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
    """defaults[algo] <- tasks[env][algo] <- overrides (``--hyperparams``)."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {ALGOS}")
    table = load_hyperparams_file() if table is None else table
    hp = _merge(table.get("defaults", {}).get(algo, {}), task_entry(table, env_id).get(algo, {}))
    return _merge(hp, overrides or {})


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


# ----------------------------------------------------------------------------- rl-zoo3
ZOO_DIR = Path(__file__).resolve().parents[1] / "hyperparams"
#: keys only train.py understands (the zoo builds its own DummyVecEnv, evaluates with its own
#: EvalCallback, and takes SDRE's alpha from nowhere)
ZOO_DROP = ("vec", "eval_freq", "eval_episodes", "checkpoint_freq", "sdre_alpha", "algo_class")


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
    norm_reward=True)"``, the train.py-only keys (:data:`ZOO_DROP`) left out."""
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
    if "n_timesteps" in out:
        out["n_timesteps"] = float(out["n_timesteps"])  # the zoo's files write 1e6 style floats
    return dict(sorted(out.items()))


#: rl-zoo3's algorithm names -> (this project's algo, the class its entries train): a task whose
#: yaml ``sac`` entry names an sb3-contrib ``algo_class`` goes into that class's zoo file
ZOO_ALGOS = {"ppo": ("ppo", "PPO"), "sac": ("sac", "SAC"), "tqc": ("sac", "TQC"),
             "crossq": ("sac", "CrossQ")}


def zoo_env_ids(zoo_algo: str, table: dict | None = None) -> list[str]:
    """The IDs whose entry trains the class of rl-zoo3's ``zoo_algo`` (:data:`ZOO_ALGOS`)."""
    import tss_gym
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
            + ".\n# GENERATED from agents/hyperparams.yaml by `python -m agents.training write-zoo`:\n"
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


# ----------------------------------------------------------------------------- envs
def make_single_env(env_id: str, **env_kwargs):
    """gym.make after registering tss-gym's IDs (picklable for SubprocVecEnv via partial)."""
    import gymnasium as gym
    try:
        import tss_gym  # noqa: F401
    except Exception:
        pass
    return gym.make(env_id, **env_kwargs)


def make_vec(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None,
             vec: str = "dummy", monitor_dir: str | None = None):
    """A VecEnv of ``n_envs`` copies seeded ``seed .. seed + n_envs - 1``."""
    if vec not in VEC_KINDS:
        raise ValueError(f"vec = {vec!r} is not one of {VEC_KINDS}")
    if int(n_envs) < 1:
        raise ValueError(f"n_envs = {n_envs!r} is outside the allowed range [1, inf)")
    env_kwargs = dict(env_kwargs or {})
    if vec == "native":
        from tss_gym.envs.vector import supports
        if not supports(env_id, **env_kwargs):
            raise ValueError(f"vec = 'native': {env_id} with env_kwargs {env_kwargs} runs only as "
                             "single envs (per-episode truth or sensing options); use vec 'dummy' "
                             "or 'subproc'")
        from stable_baselines3.common.vec_env import VecMonitor
        from .sb3_vec import make_sb3_vec_env
        venv = make_sb3_vec_env(env_id, int(n_envs), int(seed), env_kwargs)
        return VecMonitor(venv, monitor_dir)
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    cls = DummyVecEnv if vec == "dummy" else SubprocVecEnv
    return make_vec_env(functools.partial(make_single_env, env_id), n_envs=int(n_envs),
                        seed=int(seed), env_kwargs=env_kwargs, vec_env_cls=cls,
                        monitor_dir=monitor_dir)


# ----------------------------------------------------------------------------- checkpoints
def _atomic_write(path: Path, text: str):
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_checkpoint(out_dir) -> dict | None:
    """The last complete checkpoint's ``state.json`` (paths made absolute), or None."""
    ck = Path(out_dir) / "checkpoints"
    sj = ck / "state.json"
    if not sj.exists():
        return None
    st = json.loads(sj.read_text())
    for k in ("model", "replay_buffer", "vecnormalize"):
        if st.get(k):
            st[k] = str(ck / st[k])
    return st


def write_checkpoint(model, out_dir, extra: dict | None = None) -> dict:
    """Save model (+ replay buffer, + VecNormalize) and then ``state.json``; prune older files."""
    ck = Path(out_dir) / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    st = {"num_timesteps": n, "model": f"model_{n}.zip", "replay_buffer": None,
          "vecnormalize": None, "saved_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    model.save(ck / st["model"])
    if getattr(model, "replay_buffer", None) is not None and hasattr(model, "save_replay_buffer"):
        st["replay_buffer"] = f"replay_buffer_{n}.pkl"
        model.save_replay_buffer(ck / st["replay_buffer"])
    vn = model.get_vec_normalize_env()
    if vn is not None:
        st["vecnormalize"] = f"vecnormalize_{n}.pkl"
        vn.save(str(ck / st["vecnormalize"]))
    st.update(extra or {})
    _atomic_write(ck / "state.json", json.dumps(st, indent=1))
    keep = {st["model"], st["replay_buffer"], st["vecnormalize"], "state.json"}
    for f in ck.iterdir():
        if f.name not in keep and not f.name.endswith(".tmp"):
            f.unlink()
    return st


def make_checkpoint_callback(out_dir, freq: int, extra_fn=None):
    from stable_baselines3.common.callbacks import BaseCallback

    class TSSCheckpoint(BaseCallback):
        """Checkpoint every ``freq`` env steps (summed over the vector env's copies), at the
        start of a rollout collection: after the update on every counted step, so the saved
        model, buffer and counter agree (see the module docstring)."""

        def __init__(self):
            super().__init__(verbose=0)
            self.freq = int(freq)
            self.last = None
            self.stop_requested = False  # set by SIGINT / SIGTERM (see train())
            self.stopped_at = None

        def _on_training_start(self):
            self.last = self.model.num_timesteps

        def _on_rollout_start(self):
            due = self.freq > 0 and self.model.num_timesteps - self.last >= self.freq
            if due or (self.stop_requested and self.stopped_at is None):
                write_checkpoint(self.model, out_dir, extra_fn() if extra_fn else None)
                self.last = self.model.num_timesteps
                if self.stop_requested:
                    self.stopped_at = self.model.num_timesteps

        def _on_step(self):
            return self.stopped_at is None  # False ends learn() right after the stop checkpoint

    return TSSCheckpoint()


# ----------------------------------------------------------------------------- held-out cost
def heldout_costs(model, env_id: str, n_episodes: int = 20, seed: int | None = None,
                  env_kwargs: dict | None = None) -> np.ndarray:
    """Per-episode cost (minus the return) of ``model``'s deterministic policy on the held-out
    initial states ``reset(seed=seed + i)``, i = 0 .. n_episodes-1 (``seed`` default: the first
    validation seed, ``agents.seeds.VALIDATION.start``: what training monitors is a choice, never
    the test set), all episodes batched in one native vector env.

    The same episodes and numbers (to rounding: the vector env reproduces the single env) as
    ``agents.evaluate.evaluate_policy_on(model, env_id, n_episodes, seed, env_kwargs)``'s
    ``episodes[i]["cost"]``, in one batched forward pass per control step instead of one per
    episode and step. ``model``: anything with an SB3-style batched ``predict``. IDs or kwargs
    the batched env does not take (the robust variants: per-episode truth, sensing) run as
    Gymnasium's ``SyncVectorEnv`` of single envs, the same episodes."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode
    from tss_gym.envs.vector import make_vector, supports
    if seed is None:
        from .seeds import VALIDATION
        seed = VALIDATION.start
    n = int(n_episodes)
    if n < 1:
        raise ValueError(f"n_episodes = {n_episodes!r} is outside the allowed range [1, inf)")
    kw = dict(env_kwargs or {})
    if supports(env_id, **kw):
        venv = make_vector(env_id, n, autoreset_mode=AutoresetMode.NEXT_STEP, **kw)
    else:
        venv = gym.make_vec(env_id, n, vectorization_mode="sync",
                            vector_kwargs={"autoreset_mode": AutoresetMode.NEXT_STEP}, **kw)
    try:
        obs, _ = venv.reset(seed=[int(seed) + i for i in range(n)])
        ret = np.zeros(n)
        running = np.ones(n, dtype=bool)
        while running.any():
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = venv.step(np.asarray(action).reshape(n, -1))
            ret[running] += reward[running]
            running &= ~(terminated | truncated)  # the finished copies' next episodes are ignored
    finally:
        venv.close()
    if not np.all(np.isfinite(ret)):
        raise ValueError(f"non-finite held-out return in episodes {np.flatnonzero(~np.isfinite(ret))}")
    return -ret


def _fmt_s(seconds: float) -> str:
    seconds = max(0.0, float(seconds))
    if seconds < 100:
        return f"{seconds:.0f} s"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s" if m < 60 else f"{m // 60} h {m % 60:02d} min"


class LearningClock:
    """Learning time: time since ``start()`` plus ``prior`` (earlier invocations), minus the
    time spent in held-out evaluations (they measure the run; they are not learning). Wall
    time, and this process's CPU time (``time.process_time``: all its threads), which other
    work on a shared machine does not inflate."""

    def __init__(self, prior: float = 0.0, prior_eval: float = 0.0, prior_cpu: float = 0.0,
                 prior_eval_cpu: float = 0.0):
        self.prior, self.eval_s, self.t0 = float(prior), float(prior_eval), None
        self.prior_cpu, self.eval_cpu_s, self.c0 = float(prior_cpu), float(prior_eval_cpu), None
        self._eval_at_start, self._eval_cpu_at_start = self.eval_s, self.eval_cpu_s

    def start(self):
        self.t0, self.c0 = time.time(), time.process_time()

    def learning_s(self) -> float:
        return self.prior + (time.time() - self.t0) - (self.eval_s - self._eval_at_start)

    def learning_cpu_s(self) -> float:
        return (self.prior_cpu + (time.process_time() - self.c0)
                - (self.eval_cpu_s - self._eval_cpu_at_start))

    def timed_eval(self, fn):
        """``fn()``, its wall and CPU time booked as evaluation."""
        t, c = time.time(), time.process_time()
        try:
            return fn()
        finally:
            self.eval_s += time.time() - t
            self.eval_cpu_s += time.process_time() - c

    def state(self) -> dict:
        return {"wall_s": self.learning_s(), "eval_wall_s": self.eval_s,
                "cpu_s": self.learning_cpu_s(), "eval_cpu_s": self.eval_cpu_s}


def make_eval_callback(env_id: str, freq: int, n_episodes: int, timesteps: int, clock,
                       env_kwargs: dict | None = None, reference: tuple | None = None,
                       curve: list | None = None, printer=print):
    """Every ``freq`` env steps (at the start of a rollout collection) and at the end: the
    held-out cost of the current deterministic policy (:func:`heldout_costs`), appended to
    ``curve`` as ``{"steps", "learn_s", "cost"}`` and printed with the steps/s, the ETA and, if
    ``reference = (label, cost)`` is given, the ratio to that cost. TensorBoard:
    ``eval/heldout_cost``."""
    from stable_baselines3.common.callbacks import BaseCallback
    curve = [] if curve is None else curve

    class HeldoutEval(BaseCallback):
        def __init__(self):
            super().__init__(verbose=0)
            self.freq, self.curve = int(freq), curve
            self.last = None
            self.rate_mark = None  # (steps, learning s) at the previous report

        def _on_training_start(self):
            self.last = self.model.num_timesteps
            self.rate_mark = (self.model.num_timesteps, clock.learning_s())
            if not self.curve:  # the untrained policy: the curve's first point
                self.evaluate()

        def _on_rollout_start(self):
            if self.freq > 0 and self.model.num_timesteps - self.last >= self.freq:
                self.evaluate()

        def _on_training_end(self):
            if not self.curve or self.curve[-1]["steps"] != self.model.num_timesteps:
                self.evaluate()

        def _on_step(self):
            return True

        def evaluate(self):
            n_steps, learn_s = int(self.model.num_timesteps), clock.learning_s()
            cpu_s = clock.learning_cpu_s()
            cost = float(np.mean(clock.timed_eval(lambda: heldout_costs(
                self.model, env_id, n_episodes, env_kwargs=env_kwargs))))
            self.last = n_steps
            self.curve.append({"steps": n_steps, "learn_s": round(learn_s, 2),
                               "learn_cpu_s": round(cpu_s, 2), "cost": cost})
            self.logger.record("eval/heldout_cost", cost)
            s0, l0 = self.rate_mark
            rate = (n_steps - s0) / (learn_s - l0) if learn_s > l0 and n_steps > s0 else None
            self.rate_mark = (n_steps, learn_s)
            msg = (f"{n_steps:>10,}/{timesteps:,} steps ({n_steps / timesteps:4.0%})  "
                   f"learning {_fmt_s(learn_s)}")
            if rate:
                msg += f"  {rate:,.0f} steps/s  ETA {_fmt_s((timesteps - n_steps) / rate)}"
            msg += f"  held-out cost {cost:.4g}"
            if reference:
                msg += f"  ({reference[0]} {reference[1]:.4g}: x{cost / reference[1]:.3f})"
            printer(msg, flush=True)

    return HeldoutEval()


# ----------------------------------------------------------------------------- provenance
def git_commit(cwd=None) -> str | None:
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).parent,
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=cwd or Path(__file__).parent, capture_output=True, text=True,
                               timeout=10).stdout.strip()
        return (sha + ("-dirty" if dirty else "")) if sha else None
    except Exception:
        return None


# ----------------------------------------------------------------------------- training
class Interrupted(Exception):
    """Training stopped by a signal after writing a checkpoint (continue with resume=True)."""

    def __init__(self, out_dir, num_timesteps, timesteps):
        super().__init__(f"stopped at {num_timesteps} of {timesteps} steps; checkpoint in "
                         f"{Path(out_dir) / 'checkpoints'} (continue with --resume)")
        self.num_timesteps = num_timesteps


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


def train(env_id: str, algo: str, timesteps: int, seed: int, out_dir, n_envs: int | None = None,
          env_kwargs: dict | None = None, hyperparams: dict | None = None, resume: bool = False,
          checkpoint_freq: int | None = None, vec: str | None = None, progress_bar: bool = False,
          verbose: int = 0, command: str | None = None, callbacks=None,
          eval_freq: int | None = None, eval_episodes: int | None = None,
          reference: tuple | None = None, printer=print):
    """Train (or resume) one agent; returns (model, run_info). Saves DIR/<algo>_<task>.zip.

    ``vec``, ``eval_freq`` and ``eval_episodes`` default to the hyperparameters' (else
    ``"dummy"``, 0 = no periodic evaluation, 20). With ``eval_freq > 0`` the held-out cost is
    measured at the start, every ``eval_freq`` env steps and at the end
    (:func:`make_eval_callback`; ``reference = (label, cost)`` is printed beside it), and
    ``run_info["curve"]`` holds the points. ``run_info["wall_s"]`` is the learning wall time over
    all invocations without those evaluations (``eval_wall_s``)."""
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r} is not one of {ALGOS}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    hp = get_hyperparams(env_id, algo, hyperparams)
    # env_kwargs (the command line's) define the task and are used for evaluation too; the
    # hyperparams' env_kwargs are training-only settings (e.g. shorter training episodes)
    task_env_kwargs = dict(env_kwargs or {})
    env_kwargs = _merge(hp.get("env_kwargs", {}) or {}, task_env_kwargs)
    n_envs = int(n_envs or hp.get("n_envs", 1))
    timesteps = int(timesteps if timesteps is not None else hp.get("n_timesteps", 100_000))
    if timesteps < 1:
        raise ValueError(f"timesteps = {timesteps!r} is outside the allowed range [1, inf)")
    checkpoint_freq = int(checkpoint_freq if checkpoint_freq is not None
                          else hp.get("checkpoint_freq", 10_000))
    vec = vec or hp.get("vec", "dummy")
    eval_freq = int(eval_freq if eval_freq is not None else hp.get("eval_freq", 0))
    eval_episodes = int(eval_episodes or hp.get("eval_episodes", 20))
    normalize = hp.get("normalize", None)
    if normalize not in (None, False, "none", "reward"):
        raise ValueError(f"normalize = {normalize!r} is not one of (none, reward): shipped "
                         "agents act on raw observations")
    cls = algo_class(algo, hp.get("algo_class"))
    state = read_checkpoint(out_dir) if resume else None
    if resume and state is None:
        print(f"--resume: no checkpoint in {out_dir / 'checkpoints'}; starting from scratch")
    start_steps = int(state["num_timesteps"]) if state else 0
    # the protocol: every reset seed of a training run (or a resumed one) is a training seed
    from .seeds import check_training_run
    check_training_run(seed, n_envs, start_steps)
    set_random_seed(seed + start_steps)
    venv = make_vec(env_id, n_envs, seed + start_steps, env_kwargs, vec)
    if normalize == "reward":
        if state and state.get("vecnormalize"):
            venv = VecNormalize.load(state["vecnormalize"], venv)
        else:
            venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=hp.get("gamma", 0.99))
    tb = str(out_dir / "tb")
    clock = LearningClock(*(float((state or {}).get(k, 0.0)) for k in
                            ("wall_s", "eval_wall_s", "cpu_s", "eval_cpu_s")))
    curve = list(state.get("curve") or []) if state else []
    if state:
        model = cls.load(state["model"], env=venv, device="cpu", tensorboard_log=tb)
        if state.get("replay_buffer") and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(state["replay_buffer"])
        if model.num_timesteps != start_steps:
            raise RuntimeError(f"checkpoint step counter {start_steps} != model's "
                               f"{model.num_timesteps}")
    else:
        model = cls(hp.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu",
                    tensorboard_log=tb, verbose=verbose, **sb3_kwargs(hp))
    clock.start()
    commit_at_start = (state or {}).get("git_commit_at_start") or git_commit()
    history = (list(state.get("command_history") or ([state["command"]] if state.get("command")
                                                      else [])) if state else [])
    history.append(command or f"train({env_id!r}, {algo!r}, {timesteps}, seed={seed})")
    settings = {"env_id": env_id, "algo": algo, "seed": int(seed), "timesteps": timesteps,
                "n_envs": n_envs, "env_kwargs": env_kwargs, "task_env_kwargs": task_env_kwargs,
                "vec": vec, "eval_freq": eval_freq, "eval_episodes": eval_episodes,
                "hyperparams": _jsonable(hp), "command": command, "command_history": history,
                "git_commit_at_start": commit_at_start}
    extra = lambda: {**clock.state(), "curve": curve, **settings}  # noqa: E731
    remaining = timesteps - model.num_timesteps
    if remaining > 0:
        ckpt = make_checkpoint_callback(out_dir, checkpoint_freq, extra)
        cb = [ckpt] + list(callbacks or [])
        if eval_freq > 0:  # before the checkpoint: it then holds the point at its own instant
            cb.insert(0, make_eval_callback(env_id, eval_freq, eval_episodes, timesteps, clock,
                                            task_env_kwargs, reference, curve, printer))
        # Ctrl-C / SIGTERM: checkpoint at the next consistent instant, then stop (resumable)
        import signal

        def _request_stop(signum, frame):
            if ckpt.stop_requested:  # second signal: give up at once
                raise KeyboardInterrupt
            ckpt.stop_requested = True
            print(f"\nsignal {signum}: checkpointing and stopping (resume with --resume)",
                  flush=True)

        old = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                old[sig] = signal.signal(sig, _request_stop)
            except ValueError:  # not the main thread
                pass
        try:
            model.learn(remaining, callback=cb, reset_num_timesteps=state is None,
                        tb_log_name=algo, progress_bar=progress_bar)
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
        if ckpt.stopped_at is not None:
            raise Interrupted(out_dir, ckpt.stopped_at, timesteps)
    times = clock.state()
    final = out_dir / f"{algo}_{env_id.split('/')[-1]}.zip"
    model.save(final)
    write_checkpoint(model, out_dir, {**times, "curve": curve, **settings})
    info = {**settings, "num_timesteps": int(model.num_timesteps),
            **{k: round(v, 3) for k, v in times.items()}, "curve": curve,
            "resumed_from": start_steps if state else None, "git_commit": git_commit(),
            "model": final.name, "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S")}
    (out_dir / "run.json").write_text(json.dumps(info, indent=1))
    return model, info


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, (int, float, str, bool)) or o is None:
        return o
    return str(o)


def _commit_before(when: str, cwd=None) -> str | None:
    """The commit that was HEAD of the current branch at ISO time ``when`` (local clock)."""
    try:
        return subprocess.run(["git", "log", "-1", f"--before={when}", "--format=%H"],
                              cwd=cwd or Path(__file__).parent, capture_output=True, text=True,
                              timeout=10).stdout.strip() or None
    except Exception:
        return None


def _iso_minus(when: str, seconds: float) -> str:
    t = time.mktime(time.strptime(when, "%Y-%m-%dT%H:%M:%S")) - float(seconds)
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t))


def ship(out_dir, dest_dir=None, from_checkpoint: bool = False):
    """Copy a run's agent into ``agents/pretrained/<algo>_<task>.zip`` with ``<algo>_<task>.json``.

    ``from_checkpoint``: ship the last checkpoint of a run that did not finish (the JSON then
    says ``complete: false`` and gives the steps reached and the steps asked for)."""
    out_dir = Path(out_dir)
    dest = Path(dest_dir) if dest_dir else Path(__file__).with_name("pretrained")
    dest.mkdir(parents=True, exist_ok=True)
    if not from_checkpoint and (out_dir / "run.json").exists():
        info = json.loads((out_dir / "run.json").read_text())
        src = out_dir / info["model"]
        info["complete"] = info["num_timesteps"] >= info["timesteps"]
        info.setdefault("git_commit_at_end", info.get("git_commit"))
        info["git_commit"] = info.get("git_commit_at_start") or _commit_before(_iso_minus(
            info["finished_at"], info.get("wall_s", 0)))
        info["git_commit_note"] = "HEAD when the run started (files may have had local edits)"
    else:
        st = read_checkpoint(out_dir)
        if st is None:
            raise FileNotFoundError(f"no checkpoint in {out_dir / 'checkpoints'}")
        src = Path(st["model"])
        start = _iso_minus(st["saved_at"], st.get("wall_s", 0))
        info = {k: st.get(k) for k in ("env_id", "algo", "seed", "timesteps", "n_envs",
                                        "env_kwargs", "task_env_kwargs", "vec", "hyperparams",
                                        "command", "command_history")}
        info.update(num_timesteps=int(st["num_timesteps"]), wall_s=round(st.get("wall_s", 0), 1),
                    git_commit=_commit_before(start), git_commit_note="HEAD when the run started",
                    finished_at=st["saved_at"], complete=False,
                    model=f"{info['algo']}_{info['env_id'].split('/')[-1]}.zip")
        if st.get("git_commit_at_start"):
            info["git_commit"] = st["git_commit_at_start"]
    name = f"{info['algo']}_{info['env_id'].split('/')[-1]}"
    info["model"] = f"{name}.zip"
    shutil.copy2(src, dest / f"{name}.zip")
    (dest / f"{name}.json").write_text(json.dumps(info, indent=1))
    return dest / f"{name}.zip"


if __name__ == "__main__":
    # python -m agents.training ship RUN_DIR [--from-checkpoint]
    # python -m agents.training write-zoo [--dir hyperparams]
    import argparse
    ap = argparse.ArgumentParser(description="ship a trained run into agents/pretrained/, or "
                                             "write rl-zoo3's hyperparams/*.yml")
    ap.add_argument("action", choices=["ship", "write-zoo"])
    ap.add_argument("run_dirs", nargs="*")
    ap.add_argument("--from-checkpoint", action="store_true")
    ap.add_argument("--dir", default=str(ZOO_DIR), help="write-zoo: output folder")
    a = ap.parse_args()
    if a.action == "write-zoo":
        for p in write_zoo(a.dir):
            print(p)
    else:
        if not a.run_dirs:
            ap.error("ship: give at least one RUN_DIR")
        for d in a.run_dirs:
            print(ship(d, from_checkpoint=a.from_checkpoint))
