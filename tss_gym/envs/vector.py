"""Native batched vector environments of the tss-gym tasks.

:class:`TSSVectorEnv` runs ``num_envs`` copies of one task as batched arrays, built from the
task's :class:`~tss_gym.envs.task.TaskContract` (the same contract as the single env): one
compiled call (:class:`~tss_gym.envs.rules.CompiledStep`) advances all copies and applies the
step's rules, or the batched numpy rules of :mod:`tss_gym.envs.rules` without the kernels. It
owns one random generator per copy, seeded as :class:`gymnasium.vector.SyncVectorEnv` seeds its
single envs (``seed + i``), so it gives the same numbers (to rounding) as ``num_envs`` single envs
fed the same actions -- autoreset included.

``gym.make_vec(ID, num_envs=N, vectorization_mode="vector_entry_point", **env_kwargs)`` builds one
for every registered ID (``tss_gym.ENV_IDS``); ``env_kwargs`` are the single env's kwargs, plus:

- ``autoreset_mode``: ``"SameStep"`` (default; ``gymnasium.vector.AutoresetMode.SAME_STEP``): a
  copy that terminates or truncates is reset in the same ``step`` call: the returned observation
  is the new episode's first, the last one is in ``info["final_obs"]`` (object array, ``None``
  for the others; mask ``info["_final_obs"]``) and the last step's info in ``info["final_info"]``
  (rows of the copies that did not end hold zeros / None, as SyncVectorEnv's; masked by
  ``info["_final_info"]``); the top-level info rows of reset copies are their reset info.
  ``"NextStep"`` (Gymnasium's default): the step after the end resets the copy and returns its
  first observation with reward 0 and ``terminated = truncated = False`` (its action is
  ignored). ``metadata["autoreset_mode"]`` states the mode.
- ``info_kinematics``: ``True`` (default, the single env's info keys) includes
  ``positions``/``velocities`` (N, 3, 2) of A, B, D (inertial, m, m/s); ``False`` leaves out
  (and does not compute) this costly part (the trainer's adapter does).
- ``info_tension``: ``True`` (default False, as the single env) includes the tether's
  ``tension`` (N, 2) and ``slack_steps`` (N,). The tensions are computed only then or with
  ``slack_terminates=True``, whose rule needs them.
- ``compiled``: ``False`` forces the numpy route (default: the compiled step where it applies).
- ``max_episode_steps`` (what ``gym.make_vec`` passes from the registration): the horizon when
  ``episode_steps`` is not given; an explicit ``episode_steps`` wins.
- ``render_mode``: ``"rgb_array"`` renders every copy (a tuple of frames, as SyncVectorEnv).

Info (batched arrays, each with Gymnasium's ``_key`` mask, all True): ``state`` (N, n), ``time``
(N,), ``positions``/``velocities`` (N, 3, 2), ``forces`` (N, force_dim), ``cost_state``,
``cost_action``, ``penalty`` (N,), ``termination`` (object array of ``None`` / the reason
string), ``step`` (N,), for tasks with a climber target ``target`` (N,) and, for tasks with a
success criterion (Suppression), ``last_orbit_max_angle`` (N,) and ``success`` (N,) bool.

The trainer's side adapts it: ``agents.sb3_vec.make_sb3_vec_env`` wraps it for stable-baselines3.
"""
from __future__ import annotations

import importlib

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _jit
from ..dynamics import inertial_kinematics, rk4_step
from ..params import TSSParams
from .rules import (CompiledStep, angle_window, compiled_step_supported, episode_success,
                    last_orbit_angle, slack_rule, step_costs, termination_code)
from .tension import TensionStep
from .task import (TERMINATION_REASONS, Sensing, TaskContract, action_space, check_int,
                   draw_start, observation_space)

_REASONS = np.array((None,) + TERMINATION_REASONS, dtype=object)
#: Attributes that ``call`` / ``get_attr`` answer (the copies share one task).
SHARED_ATTRIBUTES = ("task", "rules", "contract", "params", "model", "dt", "episode_steps",
                     "angle_bound", "stability_alpha", "render_mode", "metadata", "spec")


class TSSVectorEnv(VectorEnv):
    """``num_envs`` batched copies of the task of ``env_cls`` (a :class:`TSSEnv` subclass, whose
    ``make_contract(**env_kwargs)`` builds the contract); see the module doc."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 15,
                "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, env_cls, num_envs: int = 1, *,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.SAME_STEP,
                 info_kinematics: bool = True, info_tension: bool = False,
                 compiled: bool | None = None,
                 render_mode: str | None = None, max_episode_steps: int | None = None,
                 **env_kwargs):
        self.num_envs = check_int("num_envs", num_envs, 1)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP):
            raise ValueError(f"autoreset_mode = {autoreset_mode!r} is not one of 'SameStep', 'NextStep'")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r} is not one of None, 'rgb_array' "
                             "(the vector env renders each copy to an array)")
        if max_episode_steps is not None and env_kwargs.get("episode_steps") is None:
            env_kwargs["episode_steps"] = check_int("max_episode_steps", max_episode_steps, 1)
        if env_kwargs.get("randomize") is not None:
            raise ValueError("randomize: per-copy true parameters are not supported by the vector "
                             "env (its copies share one model); use the single env (gym.make, or "
                             "gymnasium.vector.SyncVectorEnv of single envs)")
        env_kwargs.pop("randomize", None)
        self._env_cls, self._env_kwargs = env_cls, dict(env_kwargs)
        self.contract = env_cls.make_contract(**env_kwargs)
        if self.contract.sensing.enabled:
            raise ValueError(f"{', '.join(self.contract.sensing.active())}: the sensing and "
                             "actuation options are supported by the single env only (gym.make, "
                             "or gymnasium.vector.SyncVectorEnv of single envs)")
        self.task, self.rules = self.contract.task, self.contract.rules
        # one model for every copy: the truth is the nominal task (no randomize here)
        self.nominal_task, self.nominal_params = self.task, self.task.params
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        for name, flag in (("info_kinematics", info_kinematics), ("info_tension", info_tension)):
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name} = {flag!r} must be True or False")
        self.info_kinematics = bool(info_kinematics) or render_mode is not None
        self.info_tension = bool(info_tension)
        self.compiled = compiled
        task = self.task
        self.params, self.dt, self.model = task.params, task.dt, task.model
        self.episode_steps = self.rules.episode_steps
        self.angle_bound = self.rules.angle_bound
        self.stability_alpha = task.stability_alpha
        self._tracks_success = self.rules.success_angle is not None
        self.single_observation_space = observation_space(task)
        self.single_action_space = action_space(task)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        N, n = self.num_envs, task.state_dim
        self._has_target = task.target_index is not None
        self._rngs: list = [None] * N
        self._every_rng_set = False
        self._rng_seeds: list = [None] * N
        self._t = np.zeros(N)
        self._x = np.zeros((N, n))
        self._steps = np.zeros(N, dtype=np.int64)
        self._cs = np.zeros(N)
        self._target = np.zeros(N) if self._has_target else None
        self._autoreset = np.zeros(N, dtype=bool)
        self._last_orbit_angle = np.zeros(N)
        # the tensions are computed only when read: the info asks for them, or the slack rule
        self._want_tension = self.info_tension or self.rules.slack_terminates
        self._tension_step = TensionStep(self.model) if self._want_tension else None
        self._slack_steps = np.zeros(N, dtype=np.int64)
        self._angle_window = (np.zeros((N, self.rules.success_steps))
                              if self._tracks_success else None)
        self._started = False
        self._compiled_step = None
        self._renderers = None
        self._traces = [[] for _ in range(N)]
        self._last_info = None

    # ---- random generators: one per copy, as SyncVectorEnv's single envs -------------------
    def _rng(self, i: int):
        """Copy ``i``'s generator, seeded from entropy on first use (as ``gym.Env``)."""
        if self._rngs[i] is None:
            self._rngs[i], self._rng_seeds[i] = seeding.np_random()
        return self._rngs[i]

    @property
    def np_random_seed(self) -> tuple:
        """The seeds of the copies' generators (``-1`` where set directly), as
        ``SyncVectorEnv.np_random_seed``; a copy not yet seeded is seeded from entropy."""
        for i in range(self.num_envs):
            self._rng(i)
        return tuple(self._rng_seeds)

    def _rngs_set(self, idx) -> bool:
        """Whether every copy of ``idx`` has its generator (once all copies have one, they keep
        one: reseeding replaces a generator, nothing removes it)."""
        if not self._every_rng_set:
            self._every_rng_set = all(r is not None for r in self._rngs)
        return self._every_rng_set or all(self._rngs[i] is not None for i in idx)

    def _draw(self, idx, seeds, options):
        """Start (targets, states) of the copies ``idx``, each from its own generator; ``seeds``:
        one seed or None per copy, or None for none at all."""
        starts = self.contract.starts
        if options is None and (seeds is None or all(s is None for s in seeds)) and \
                self._rngs_set(idx):  # an autoreset: draw, then map together
            n_u = starts.n_uniforms
            U = np.array([self._rngs[i].random(n_u) for i in idx]).reshape(len(idx), n_u)
            targets, xs = starts.from_uniforms(U)
            return (np.zeros(len(idx)) if targets is None else targets), xs
        xs = np.empty((len(idx), self.task.state_dim))
        targets = np.zeros(len(idx))
        for k, i in enumerate(idx):
            if seeds is not None and seeds[k] is not None:  # reseeds as the single env's reset
                self._rngs[i], self._rng_seeds[i] = seeding.np_random(int(seeds[k]))
            target, xs[k] = draw_start(self.contract, self._rng(i), options)
            if self._has_target:
                targets[k] = target
        return targets, xs

    def _reset_rows(self, idx, seeds=None, options=None):
        """Reset the copies ``idx`` (int array), with ``seeds`` (one per copy, or None); returns
        their observations and info arrays."""
        targets, xs = self._draw(idx, seeds, options)
        task = self.task
        tg = targets if self._has_target else None
        self._x[idx] = xs
        self._t[idx] = 0.0
        self._steps[idx] = 0
        if self._has_target:
            self._target[idx] = targets
        self._cs[idx] = task.state_cost(0.0, xs, tg)
        self._autoreset[idx] = False
        obs = task.encode(0.0, xs, tg)
        m = len(idx)
        zeros = np.zeros(m)
        info = {"state": xs.copy(), "time": zeros.copy(), "forces": np.zeros((m, task.force_dim)),
                "cost_state": zeros.copy(), "cost_action": zeros.copy(), "penalty": zeros.copy(),
                "termination": np.full(m, None, dtype=object), "step": np.zeros(m, dtype=np.int64)}
        if self._has_target:
            info["target"] = targets.copy()
        if self._want_tension:
            self._slack_steps[idx] = 0
            info["tension"] = self._tension_step(np.zeros(m), xs, np.zeros((m, task.force_dim)))
            info["slack_steps"] = np.zeros(m, dtype=np.int64)
        if self._tracks_success:
            self._angle_window[idx] = angle_window(self.rules, xs)
            self._last_orbit_angle[idx] = self._angle_window[idx, 0]
            info["last_orbit_max_angle"] = self._last_orbit_angle[idx].copy()
            info["success"] = np.zeros(m, dtype=bool)
        if self.info_kinematics:
            info["positions"], info["velocities"] = self._kinematics(np.zeros(m), xs)
        if self.render_mode is not None:
            for k, i in enumerate(idx):
                self._traces[i] = [self._mass_centre(info["positions"][k])]
        return obs, info

    def _kinematics(self, t, x):
        full = self.model.to_full_state(t, x)
        return inertial_kinematics(self.model.formulation, full, self.params)

    def _mass_centre(self, positions) -> np.ndarray:
        p = self.params
        return (p.m_A * positions[0] + p.m_B * positions[1] + p.m_D * positions[2]) / p.total_mass

    def _masked(self, info):
        out = dict(info)
        ones = np.ones(self.num_envs, dtype=bool)
        ones.flags.writeable = False
        for key in info:
            out["_" + key] = ones
        return out

    def contract_for(self, params: TSSParams) -> TaskContract:
        """The contract of this env's task with the physical parameters ``params`` (its other
        arguments kept): what a controller that believes ``params`` sees."""
        if not isinstance(params, TSSParams):
            raise ValueError(f"params = {params!r} must be a tss_gym.TSSParams")
        return self._env_cls.make_contract(**{**self._env_kwargs, "params": params})

    # ---- Gymnasium VectorEnv API -------------------------------------------------------------
    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        """Reset all copies (``seed``: None, an int -> ``seed + i`` for copy i, or a list of
        ``num_envs`` seeds/None), or those of ``options['reset_mask']`` (a bool array with at
        least one True); other options go to every reset copy as to the single env
        (``'state'``, ``'target'``)."""
        N = self.num_envs
        options = {} if options is None else dict(options)
        mask = options.pop("reset_mask", None)
        if seed is None:
            seeds = [None] * N
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(N)]
        else:
            seeds = list(seed)
            if len(seeds) != N:
                raise ValueError(f"seed is a list of {len(seeds)} seeds; expected num_envs = {N}")
        if mask is None:
            idx = np.arange(N)
        else:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
                raise TypeError(f"options['reset_mask'] must be a numpy bool array, got {mask!r}")
            if mask.shape != (N,):
                raise ValueError(f"options['reset_mask'] must have shape ({N},), got {mask.shape}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must have at least one True value")
            if not self._started and not mask.all():
                raise ValueError("the first reset must reset every copy (options['reset_mask'] all True)")
            idx = np.flatnonzero(mask)
        self._started = True
        obs_rows, info_rows = self._reset_rows(idx, [seeds[i] for i in idx], options or None)
        if mask is None:
            self._last_info = info_rows
            return obs_rows, self._masked(info_rows)
        obs = self.task.encode(self._t, self._x, self._target)
        obs[idx] = obs_rows
        info = {}
        for key, v in info_rows.items():
            arr = np.zeros((N,) + v.shape[1:], dtype=v.dtype) if v.dtype != object \
                else np.full(N, None, dtype=object)
            arr[idx] = v
            info[key] = arr
        out = dict(info)
        for key in info:
            out["_" + key] = mask.copy()
        return obs, out

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        task, N = self.task, self.num_envs
        a = np.asarray(actions, dtype=float)
        if a.shape != (N, task.n_act):
            raise ValueError(f"actions has shape {a.shape}; expected (num_envs, {task.n_act}) = "
                             f"({N}, {task.n_act}) in [-1, 1] (values outside are clipped)")
        if self._compiled_step is None:
            use = self.compiled is not False and compiled_step_supported(self.model)
            self._compiled_step = CompiledStep(task, self.rules) if use else False
        tg = self._target
        if self._compiled_step:
            x1, t1, cs1, code, Qf, costs, obs, kin = self._advance_compiled(a)
        else:
            x1, t1, cs1, code, Qf, costs, obs, kin = self._advance_numpy(a)
        steps = self._steps + 1
        tension = None
        if self._want_tension:
            tension = self._tension_step(t1, x1, Qf)
            slack = (tension < 0.0).any(axis=-1)
            if self.rules.slack_terminates and (slack & (code == 0)).any():
                ca = task.action_cost(np.clip(a, -1.0, 1.0))
                _, code, costs = slack_rule(task, self.rules, tension, code, self._t, self._cs,
                                            cs1, ca, steps, costs)
            self._slack_steps = self._slack_steps + slack
        cost_state, cost_action, penalty = costs
        ended = code > 0
        truncated = ~ended & (steps >= self.episode_steps)
        reward = -(cost_state + cost_action + penalty)
        self._x, self._t, self._cs, self._steps = x1, t1, cs1, steps
        info = {"state": x1.copy(), "time": t1.copy(), "forces": Qf, "cost_state": cost_state,
                "cost_action": cost_action, "penalty": penalty, "termination": _REASONS[code],
                "step": steps.copy()}
        if self._has_target:
            info["target"] = tg.copy()
        if tension is not None:
            info["tension"], info["slack_steps"] = tension, self._slack_steps.copy()
        if self._tracks_success:
            self._last_orbit_angle = last_orbit_angle(self.rules, steps, x1, self._angle_window)
            info["last_orbit_max_angle"] = self._last_orbit_angle.copy()
            info["success"] = episode_success(self.rules, self._last_orbit_angle, ended, truncated)
        if self.info_kinematics:
            info["positions"], info["velocities"] = kin
            if self.render_mode is not None:
                for i in range(N):
                    self._traces[i].append(self._mass_centre(kin[0][i]))
        self._last_info = info
        terminated = ended
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            redo = np.flatnonzero(self._autoreset)
            if len(redo):
                obs_r, info_r = self._reset_rows(redo)
                obs[redo] = obs_r
                for key, v in info_r.items():
                    info[key][redo] = v
                reward[redo] = 0.0
                terminated[redo] = False
                truncated[redo] = False
            self._autoreset = terminated | truncated
            return obs, reward, terminated, truncated, self._masked(info)
        done = terminated | truncated
        if done.any():
            idx = np.flatnonzero(done)
            final_obs = np.full(N, None, dtype=object)
            for i in idx:
                final_obs[i] = obs[i].copy()
            final_info = {}
            for key, v in info.items():  # rows of the copies that go on: zeros / None
                arr = np.full(N, None, dtype=object) if v.dtype == object \
                    else np.zeros_like(v)
                arr[idx] = v[idx]
                final_info[key] = arr
                final_info["_" + key] = done
            obs_r, info_r = self._reset_rows(idx)
            obs[idx] = obs_r
            for key, v in info_r.items():
                info[key][idx] = v
            info = self._masked(info)
            info["final_obs"], info["_final_obs"] = final_obs, done
            info["final_info"], info["_final_info"] = final_info, done
            return obs, reward, terminated, truncated, info
        return obs, reward, terminated, truncated, self._masked(info)

    def _advance_compiled(self, a):
        """The step's new states, times, ``e'Qe``, end codes, forces, (cost_state, cost_action,
        penalty), observations and (if wanted) kinematics by one compiled call over the rows."""
        N, task = self.num_envs, self.task
        t0, x0, tg = self._t, self._x, self._target
        threaded = _jit.PARALLEL_MIN_ROWS is not None and N >= _jit.PARALLEL_MIN_ROWS
        code, failed, costs, x1, Qf, obs, kin = self._compiled_step.batch(
            t0, x0, self._cs, self._steps + 1, tg, np.ascontiguousarray(a), self.info_kinematics,
            threaded)
        if (code < 0).any():
            raise ValueError("actions must be finite (no NaN or inf)")
        t1 = t0 + self.dt
        if failed.any():  # keep the last finite state (time stays at the step's start)
            rows = np.flatnonzero(failed)
            x1[rows], t1[rows] = x0[rows], t0[rows]
            obs[rows] = task.encode(t0[rows], x0[rows], None if tg is None else tg[rows])
            if self.info_kinematics:
                pos, vel = self._kinematics(t0[rows], x0[rows])
                kin[rows, 0], kin[rows, 1] = pos, vel
        kin = (kin[:, 0], kin[:, 1]) if self.info_kinematics else None
        return x1, t1, costs[:, 0], code, Qf, (costs[:, 1], costs[:, 2], costs[:, 3]), obs, kin

    def _advance_numpy(self, a):
        """:meth:`_advance_compiled` by the batched numpy rules (``rk4_step`` and
        :mod:`tss_gym.envs.rules`): the route without the kernels, or with ``compiled=False``."""
        task, rules = self.task, self.rules
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite (no NaN or inf)")
        a = np.clip(a, -1.0, 1.0)
        Qf = task.forces(a)
        t0, x0, tg = self._t, self._x, self._target
        t1 = t0 + self.dt
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            x1 = rk4_step(self.model, t0, x0, Qf, self.dt, task.substeps, self.compiled, "nan",
                          climber_stage_check=rules.climber_stage_check)
        failed = ~np.isfinite(x1).all(axis=-1)
        any_failed = failed.any()
        if any_failed:
            x1 = np.where(failed[:, None], x0, x1)
        code = termination_code(task, rules, t0, x0, t1, x1, failed)
        ca = task.action_cost(a)
        cs0 = self._cs
        cs1 = task.state_cost(t1, x1, tg)
        if any_failed:
            cs1 = np.where(failed, cs0, cs1)
            t1 = np.where(failed, t0, t1)
        costs = step_costs(task, rules, t0, cs0, cs1, ca, code > 0, self._steps + 1)
        obs = task.encode(t1, x1, tg)
        kin = self._kinematics(t1, x1) if self.info_kinematics else None
        return x1, t1, cs1, code, Qf, costs, obs, kin

    def render(self):
        """A tuple of ``num_envs`` (H, W, 3) uint8 frames (``render_mode='rgb_array'``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' "
                            "to gym.make_vec")
            return None
        if self._last_info is None:
            raise RuntimeError("call reset() before render()")
        if self._renderers is None:
            from .render import Renderer
            self._renderers = [Renderer(self.model, self.render_mode, self.metadata["render_fps"])
                               for _ in range(self.num_envs)]
        frames = []
        for i, renderer in enumerate(self._renderers):
            row = {k: v[i] for k, v in self._last_info.items()}
            frames.append(renderer.draw(row, self._traces[i]))
        return tuple(frames)

    def close_extras(self, **kwargs):
        for renderer in self._renderers or ():
            renderer.close()
        self._renderers = None

    # ---- attribute access (the copies share one task) ------------------------------------------
    def call(self, name: str, *args, **kwargs) -> tuple:
        """The shared attribute ``name`` (one of :data:`SHARED_ATTRIBUTES`; called with the
        arguments if callable), once per copy."""
        if name not in SHARED_ATTRIBUTES:
            raise AttributeError(f"{name!r} is not an attribute the copies share; one of "
                                 f"{SHARED_ATTRIBUTES}")
        attr = getattr(self, name)
        value = attr(*args, **kwargs) if callable(attr) else attr
        return tuple(value for _ in range(self.num_envs))

    def get_attr(self, name: str) -> tuple:
        return self.call(name)

    def set_attr(self, name: str, values) -> None:
        raise AttributeError(f"set_attr({name!r}): the copies share one task contract, which is "
                             "fixed at construction; make a new vector env with other kwargs")


# ---- the registered vector entry points ------------------------------------------------------
def _task_class(module: str, cls: str):
    return getattr(importlib.import_module(f"tss_gym.envs.{module}"), cls)


#: Kwargs the batched env does not take (per-copy truth, sensing and actuation): the single env's.
SINGLE_ENV_KWARGS = ("randomize", "j2") + Sensing.NAMES


def supports(env_id: str, **kwargs) -> bool:
    """Whether ``env_id`` with ``kwargs`` (on top of its registration's) runs in the batched
    env: the ID has a vector entry point and no single-env option is set."""
    spec = gym.spec(env_id)
    merged = {**spec.kwargs, **kwargs}
    on = [k for k in SINGLE_ENV_KWARGS
          if merged.get(k) not in (None, 0, 0.0) and not (k == "obs_noise" and merged[k] == {})]
    return spec.vector_entry_point is not None and not on


def make_vector(env_id: str, num_envs: int = 1, **kwargs) -> TSSVectorEnv:
    """A :class:`TSSVectorEnv` of a registered ID (the registration's kwargs, e.g. the
    formulation, then ``kwargs``)."""
    spec = gym.spec(env_id)
    module, cls = spec.entry_point.split(":")
    return TSSVectorEnv(_task_class(module.rsplit(".", 1)[-1], cls), num_envs,
                        **{**spec.kwargs, **kwargs})


def _entry(module: str, cls: str):
    def create(num_envs: int = 1, **kwargs) -> TSSVectorEnv:
        return TSSVectorEnv(_task_class(module, cls), num_envs, **kwargs)
    create.__name__ = create.__qualname__ = f"{cls[:-3]}VectorEnv"
    create.__doc__ = f"``TSSVectorEnv({cls}, num_envs, **kwargs)`` (the registered vector entry point)."
    return create


LibrationVectorEnv = _entry("libration", "LibrationEnv")
ClimberTransitVectorEnv = _entry("climber_transit", "ClimberTransitEnv")
ClimberTransferVectorEnv = _entry("climber_transfer", "ClimberTransferEnv")
FullOrbitVectorEnv = _entry("full_orbit", "FullOrbitEnv")
SuppressionVectorEnv = _entry("suppression", "SuppressionEnv")
