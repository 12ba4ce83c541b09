"""Policies with stable-baselines3's ``predict`` signature, so one evaluation loop scores the
SDRE baseline, zero torque and the learned agents alike."""
from __future__ import annotations

import numpy as np

from tss_gym import _jit

from .controller import SDREController

_F32 = np.dtype(np.float32)


@_jit.jit(fastmath=False)
def _decode_row(observation, index, scale, offset, out):
    """``out[0, index[j]] = observation[j] * scale[j] + offset[j]`` (``TaskSpec.decode``'s
    arithmetic at t = 0, in float64) for one observation; the other entries of ``out`` are left
    as they are. False, with ``out`` untouched, if an observation entry is not finite."""
    for j in range(observation.shape[0]):
        if not np.isfinite(observation[j]):
            return False
    for j in range(index.shape[0]):
        out[0, index[j]] = np.float64(observation[j]) * scale[j] + offset[j]
    return True


def task_of(env, params=None):
    """The ``TaskSpec`` a controller of ``env`` believes: the env's **nominal** task (Gymnasium-
    wrapped or not, a ``TSSVectorEnv`` or its SB3 adapter ``.venv``), never the truth an env with
    ``randomize`` drew at its last reset; with ``params`` (a :class:`~tss_gym.params.TSSParams`),
    the task of the same env with those parameters (``contract_for(params).task``). A TaskSpec
    is returned as it is (``params`` must then be None)."""
    seen = 0
    while env is not None and seen < 8:
        if hasattr(env, "decode") and hasattr(env, "model"):
            if params is not None:
                raise ValueError("params: give the env, not its TaskSpec, to build another belief")
            return env
        u = getattr(env, "unwrapped", env)
        task = getattr(u, "nominal_task", None) or getattr(u, "task", None)
        if task is not None:
            if params is None:
                return task
            if not hasattr(u, "contract_for"):
                raise ValueError(f"params: {type(u).__name__} cannot build a task with other "
                                 "parameters (no contract_for)")
            return u.contract_for(params).task
        env = getattr(env, "venv", None)
        seen += 1
    raise ValueError("no task (TaskSpec) found: not a tss-gym environment")


class SDREPolicy:
    """SDRE with a prescribed degree of stability, acting on observations.

    ``SDREPolicy(env, alpha=0.0, Q=None, R=None, params=None, **controller_kwargs)``: ``alpha``
    in 1/s; ``Q``, ``R`` in the task's scaled units (default: the env's own cost weights,
    ``task.Q``, ``task.R``). ``params``: the physical parameters the controller believes
    (:func:`task_of`): by default the env's nominal ones (``env.unwrapped.nominal_params``), never
    the truth an env with ``randomize`` draws; an oracle is asked for explicitly, e.g.
    ``SDREPolicy(env, params=info["params"])`` after a reset. ``predict`` decodes each observation into (t, x) (``task.decode``, and
    ``task.decode_target`` for the climber target), so it uses nothing but the observation; the
    previous decision's Riccati solution is kept only as the warm start of the solver's fallback
    (the compiled solver starts from scratch; a fallback answer does not depend on it beyond the
    solver tolerance).
    """

    def __init__(self, env, alpha: float = 0.0, Q=None, R=None, params=None, **kwargs):
        self.task = task_of(env, params)
        self.controller = SDREController(self.task, alpha=alpha, Q=Q, R=R, **kwargs)
        self.observation_dim = self.task.obs_dim
        self.last_info = None
        # one observation of a time-invariant task without a target: decoded here (the
        # arithmetic of TaskSpec.decode, t = 0) for the controller's one-state path
        task = self.task
        index = np.ascontiguousarray(task.obs_index, dtype=np.int64)
        k = len(index)
        if task.time_horizon is None and getattr(task, "target_index", None) is None:
            scale = np.ascontiguousarray(np.broadcast_to(task.obs_scale, (k,)), dtype=float)
            offset = np.ascontiguousarray(np.broadcast_to(task.obs_offset, (k,)), dtype=float)
            # (index, scale, offset, the decoded row (1, n), the observation's shape, the
            # controller's packed decoding for the one-call path or None)
            self._decode_one = (index, scale, offset, np.zeros((1, task.state_dim)),
                                (task.obs_dim,),
                                self.controller.observation_decoding(index, scale, offset))
        else:
            self._decode_one = None

    @property
    def alpha(self) -> float:
        return self.controller.alpha

    @property
    def fallback_counts(self) -> dict:
        """Decisions per gain route since construction or :meth:`reset_counts`: the Riccati
        solver route that certified the gain ('sign', 'newton', 'bass', 'scipy') or the fallback
        ('previous', 'reference', 'zero'); see ``agents.control.sdre.controller.GAIN_ROUTES``."""
        return dict(self.controller.fallback_counts)

    def reset_counts(self):
        """Zero :attr:`fallback_counts`."""
        self.controller.reset_counts()

    def predict(self, observation, state=None, episode_start=None, deterministic=True,
                return_info: bool = False):
        """Action(s) for observation(s) ``(obs_dim,)`` or ``(n, obs_dim)``; returns
        ``(action, state)`` with ``state`` passed through (the policy is feedback only)."""
        one = self._decode_one
        if one is not None and episode_start is None and not return_info \
                and type(observation) is np.ndarray and observation.shape == one[4]:
            flags = observation.flags
            if one[5] is not None and observation.dtype is _F32 and flags.c_contiguous \
                    and flags.writeable:  # an env's own observation: decoded in the kernel's call
                a = self.controller.decide_observation(observation, one[5], one[3])
                if a is not None:
                    return a, state
            elif observation.dtype.kind == "f" \
                    and _decode_row(observation, one[0], one[1], one[2], one[3]):
                return self.controller.decide_row(one[3]).astype(np.float32), state
        obs = np.asarray(observation, dtype=float)
        if obs.shape[-1:] != (self.observation_dim,) or obs.ndim > 2:
            raise ValueError(f"observation has shape {obs.shape}; expected ({self.observation_dim},) "
                             f"or (n, {self.observation_dim})")
        if not np.isfinite(obs).all():
            rows, cols = np.nonzero(~np.isfinite(np.atleast_2d(obs)))
            bad = sorted(set(cols[rows == rows[0]].tolist()))
            names = [self.task.obs_names[c] for c in bad] if self.task.obs_names else []
            where = (f"entries {bad}" if obs.ndim == 1 else f"row {int(rows[0])}, entries {bad}")
            raise ValueError(f"observation is not finite at {where} {names}: SDRE decides on "
                             "finite observations only")
        single = obs.ndim == 1
        obs2 = obs[None] if single else obs
        if episode_start is not None:
            self.controller.reset(np.atleast_1d(np.asarray(episode_start, dtype=bool)))
        t, x = self.task.decode(obs2)
        target = self.task.decode_target(obs2) if hasattr(self.task, "decode_target") else None
        out = self.controller.decide(np.atleast_1d(t), x, target, return_info=return_info)
        a = out[0] if return_info else out
        if return_info:
            self.last_info = out[1]
        a = a.astype(np.float32)
        return (a[0] if single else a), state
