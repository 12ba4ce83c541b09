"""The vector env a training run learns on: SB3's ``DummyVecEnv`` / ``SubprocVecEnv`` of single
envs, or tss-gym's batched env behind the SB3 adapter (``vec: native``)."""
from __future__ import annotations

import functools

from tss_gym.envs.vector import supports

from ..evaluation.envs import make_env

VEC_KINDS = ("dummy", "subproc", "native")



def make_vec(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None,
             vec: str = "dummy", monitor_dir: str | None = None):
    """A VecEnv of ``n_envs`` copies seeded ``seed .. seed + n_envs - 1`` (a training run passes
    the first seed of its block, :func:`agents.evaluation.seeds.training_reset_seeds`)."""
    if vec not in VEC_KINDS:
        raise ValueError(f"vec = {vec!r} is not one of {VEC_KINDS}")
    if int(n_envs) < 1:
        raise ValueError(f"n_envs = {n_envs!r} is outside the allowed range [1, inf)")
    env_kwargs = dict(env_kwargs or {})
    if vec == "native":
        if not supports(env_id, **env_kwargs):
            raise ValueError(f"vec = 'native': {env_id} with env_kwargs {env_kwargs} runs only as "
                             "single envs (per-episode truth or sensing options); use vec 'dummy' "
                             "or 'subproc'")
        from stable_baselines3.common.vec_env import VecMonitor

        from .sb3_vec import make_sb3_vec_env  # stable-baselines3: the optional 'train' extra
        venv = make_sb3_vec_env(env_id, int(n_envs), int(seed), env_kwargs)
        return VecMonitor(venv, monitor_dir)
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    cls = DummyVecEnv if vec == "dummy" else SubprocVecEnv
    return make_vec_env(functools.partial(make_env, env_id), n_envs=int(n_envs),
                        seed=int(seed), env_kwargs=env_kwargs, vec_env_cls=cls,
                        monitor_dir=monitor_dir)
