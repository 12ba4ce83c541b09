"""stable-baselines3 ``VecEnv`` adapter of :class:`~tss_gym.envs.vector.TSSVectorEnv` (the trainer's
side adapts the env: ``tss_gym`` itself imports no trainer).

SB3 does not take a Gymnasium ``VectorEnv``; its ``VecEnv`` API differs: ``reset()`` returns only
the observations (seeds and options set beforehand by ``seed()`` / ``set_options()``),
``step_async``/``step_wait`` return ``(obs, rewards, dones, infos)`` with ``dones = terminated |
truncated``, a list of per-copy info dicts, and the copies that end are reset in the same step:
their info holds ``terminal_observation`` (the last observation of the episode) and
``TimeLimit.truncated`` (truncated and not terminated), as ``DummyVecEnv`` does.

``info="minimal"`` (default): the info dicts of copies that go on are empty and those of copies
that end hold ``terminal_observation``, ``TimeLimit.truncated`` and the last step's scalar info
(``termination``, ``cost_state``, ``cost_action``, ``penalty``, ``step``, ``time``); building a
full dict per copy and step costs more than the batched step itself at large N. ``info="full"``:
every copy's dict holds the single env's info keys (without ``positions``/``velocities`` unless
the vector env was made with ``info_kinematics=True``).
"""
from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from tss_gym.envs.vector import TSSVectorEnv, make_vector

_FINAL_KEYS = ("termination", "cost_state", "cost_action", "penalty", "step", "time")


class SB3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a :class:`TSSVectorEnv` in ``SAME_STEP`` autoreset mode."""

    def __init__(self, venv: TSSVectorEnv, info: str = "minimal"):
        if not isinstance(venv, TSSVectorEnv):
            raise ValueError(f"venv = {venv!r} must be a TSSVectorEnv")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("venv must use autoreset_mode SAME_STEP (SB3 resets in the same step)")
        if info not in ("minimal", "full"):
            raise ValueError(f"info = {info!r} is not one of 'minimal', 'full'")
        self.venv = venv
        self.info_mode = info
        self.render_mode = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = None

    # ---- core API ------------------------------------------------------------------------
    def reset(self):
        seeds = list(self._seeds)
        opts = self._options
        if any(opts) and any(o != opts[0] for o in opts):
            raise ValueError("set_options: the native vector env takes one options dict for all copies")
        seed = None if all(s is None for s in seeds) else seeds
        obs, info = self.venv.reset(seed=seed, options=dict(opts[0]) if opts[0] else None)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        a = np.asarray(self._actions, dtype=float).reshape(self.num_envs, -1)
        obs, rew, term, trunc, info = self.venv.step(a)
        dones = term | trunc
        n = self.num_envs
        if self.info_mode == "full":
            keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
            infos = [{k: info[k][i] for k in keys} for i in range(n)]
        else:
            infos = [{} for _ in range(n)]
        if dones.any():
            fo, fi = info["final_obs"], info["final_info"]
            for i in np.flatnonzero(dones):
                d = infos[i]
                if self.info_mode == "full":
                    d.update({k: v[i] for k, v in fi.items() if not k.startswith("_")})
                else:
                    d.update({k: fi[k][i] for k in _FINAL_KEYS})
                d["terminal_observation"] = fo[i]
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
        return obs, rew.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # ---- attribute access (the copies share one task: answers are the template env's) --------
    def _count(self, indices) -> int:
        return len(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [self.venv.get_attr(attr_name)[0]] * self._count(indices)

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        if self._count(indices) != self.num_envs:
            raise ValueError("set_attr: the copies share one task; set it for all of them")
        self.venv.set_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        return list(self.venv.call(method_name, *method_args, **method_kwargs))[:self._count(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list:
        return [False] * self._count(indices)

    def get_images(self):
        raise NotImplementedError("the native vector env does not render; use single envs")


def make_sb3_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict | None = None,
                     info: str = "minimal") -> SB3VecEnv:
    """A stable-baselines3 ``VecEnv`` of ``n_envs`` batched copies of ``env_id`` seeded ``seed,
    seed + 1, ...`` (as SB3's ``make_vec_env`` seeds its single envs); see :class:`SB3VecEnv`."""
    kwargs = {"info_kinematics": False, **dict(env_kwargs or {})}  # the costly part of the info
    venv = SB3VecEnv(make_vector(env_id, n_envs, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs),
                     info=info)
    venv.seed(int(seed))
    venv.action_space.seed(int(seed))
    return venv
