""":class:`TSSEnv`: the Gymnasium plumbing shared by every task (a task file builds its contract).

The env holds one episode's state and bookkeeping; what a task *is* (model, cost, observation,
bounds, horizon, start distribution) is its :class:`~tss_gym.envs.task.TaskContract`, and what a
step does is :mod:`tss_gym.envs.rules`.
"""
from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np

from ..dynamics import SingularConfigurationError, inertial_kinematics, rk4_step
from ..params import TSSParams
from .rules import (CompiledStep, angle_window, compiled_step_supported, episode_success,
                    last_orbit_angle, slack_rule, step_costs, termination_code)
from .randomize import ParamDistribution, check_j2
from .tension import TensionStep
from .task import (SENSING_KEYWORDS, TERMINATION_REASONS, TaskContract, TaskSpec, action_space, draw_start,
                   observation_space)


#: Keywords of the env itself, beside its contract's (:meth:`TSSEnv.keywords`).
ENV_KEYWORDS = frozenset({"render_mode", "randomize"})


class TSSEnv(gym.Env):
    """Shared plumbing of the tss-gym environments.

    Step: the rules of :mod:`tss_gym.envs.rules` (forces, RK4, termination, cost, observation).
    Termination (``info['termination']``): ``'climber_limit'``, ``'angle_bound'``,
    ``'integration_failure'`` (the env then keeps the last finite state), ``'tether_slack'``
    (only with ``slack_terminates=True``); truncation after
    ``episode_steps`` steps.

    Early-end penalty: on termination the end state (possibly near-singular, with huge rates) is
    not charged; instead the cost rate ``c_bound`` (``EpisodeRules``) stands for ``c(t1)`` in the
    step's trapezoid, and the reward also loses ``penalty = n_left * omega0 dt * c_bound``
    (``n_left``: the steps left to ``episode_steps``): ending early costs as much as staying at the
    bound with full action for the rest of the episode. ``c_bound = e_b'Qe_b + max a'Ra`` with
    ``e_b`` both angles at the bound (``angle_bound``, or ``DEFAULT_ANGLE_BOUND`` = 60 deg where
    there is none): 221.3 (two actions) / 222.3 (three) with the default weights. A caveat:
    states inside the bound whose scaled rates exceed ~10 on both angles cost more than
    ``c_bound`` per unit time; the uncontrolled libration of the default start averages ~30-120
    (``tests/envs``), well below it. The penalty stays bounded (at most ``episode_steps * omega0
    dt * c_bound`` ~ 2,800 at the defaults), so returns keep a usable scale.

    Cost weight (``stability_alpha``, 1/s, ``env.unwrapped.stability_alpha``; 0 on every task but
    Suppression): every cost term is the trapezoid of ``exp(2 stability_alpha t) c(t)`` (the
    weight at each end of the step), the early-end penalty the same trapezoid of ``c_bound`` over
    the steps left (:mod:`tss_gym.envs.rules`); the info's cost terms are the weighted ones.

    Tether tension (every task; computed only when something reads it): with
    ``info_tension=True`` (default False) or ``slack_terminates=True`` (whose rule needs them),
    ``info['tension']`` (2,), N, of the inner (A-B) and outer (B-D) segments at the state after
    the step under its forces (:mod:`tss_gym.envs.tension`), and ``info['slack_steps']``, the
    steps of the episode so far after which a segment was slack (tension below zero); otherwise
    neither key is in the info and no tension is computed. ``slack_terminates=True`` (default
    False) ends the episode there instead, as ``'tether_slack'``, with the early-end costs.

    Sensing and actuation (every task, all off by default; :class:`~tss_gym.envs.task.Sensing`):
    ``obs_noise`` (std per observation entry), ``action_delay`` (steps), ``actuator_lag`` (s),
    ``actuator_noise`` (std, action units), ``disturbance_std`` (N*m) with ``disturbance_tau`` (s)
    (an Ornstein-Uhlenbeck torque on each angle). When any is on, the info also has
    ``applied_action`` (the actuator's output, whose ``a'Ra`` the cost charges) and
    ``disturbance`` (2,) N*m; with a disturbance the step takes the numpy route (the compiled
    kernels take no extra force). Single env only: the vector env raises for them.

    True parameters (``randomize``, every task; :mod:`tss_gym.envs.randomize`): each reset draws
    the episode's ``TSSParams`` and rebuilds the contract with them; ``params``, ``task`` and
    ``model`` are then the episode's truth (also ``info['params']``), ``nominal_params`` and
    ``nominal_task`` the ones the env was made with (what a controller believes by default;
    ``contract_for(params)`` gives the contract of any other belief). Single env only: the
    vector env raises for it.

    Unmodelled J2 (``j2``, every task, default 0; dimensionless, in [0, inf), the Earth's is
    ``tss_gym.params.EARTH_J2``): the truth's ``TSSParams.j2``, the Earth's oblateness term in
    the gravity of the true model only, while ``nominal_params`` keep the ``j2`` of ``params``
    (0 by default): a perturbation no controller models. Alone it fixes one truth for every
    episode (``params``, ``task``, ``model`` and ``info['params']``); with a ``randomize`` dict
    the draws are centred on it. Single env only: the vector env raises for a nonzero value.

    Success (tasks with a success criterion, ``rules.success_angle`` not None): every info carries
    ``last_orbit_max_angle`` (rad, the largest ``|theta1|``, ``|theta2|`` over the states after the
    last ``success_steps`` steps, one orbit; with fewer steps so far, over those and the start
    state; at the episode's end: over its last orbit) and ``success`` (False until the episode's
    last step, where it is True when the episode ran to its end with that angle below
    ``success_angle``).

    Registered with ``max_episode_steps`` equal to the default ``episode_steps``, so Gymnasium's
    ``TimeLimit`` and the env's own truncation agree and wrappers that read the time limit
    (``TimeAwareObservation``) work. The task's horizon is ``episode_steps`` (its truncation and
    the steps the early-end penalty counts); ``max_episode_steps`` only sets the outer
    ``TimeLimit`` wrapper, which the env cannot see: to change the horizon pass ``episode_steps``,
    and the same ``max_episode_steps`` for wrappers that read the limit.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}
    #: Step by one compiled call (:class:`~tss_gym.envs.rules.CompiledStep`) where the kernels are
    #: enabled; False: the numpy route.
    fused_step = True

    #: The task file's contract function, ``f(**kwargs) -> TaskContract`` (each task sets it).
    contract_function = None

    @classmethod
    def keywords(cls) -> frozenset:
        """The names a contract accepts: the task's contract function's own arguments, the
        :class:`Sensing` options and ``j2``."""
        own = {n for n, p in inspect.signature(cls.contract_function).parameters.items()
               if p.kind is not inspect.Parameter.VAR_KEYWORD}
        return frozenset(own | SENSING_KEYWORDS | {"j2"})

    @classmethod
    def make_contract(cls, **kwargs) -> TaskContract:
        """The task's contract from its kwargs (the task class's table of arguments). ``j2`` is an
        option of the env's truth (:meth:`__init__`), not of a contract: nonzero, it raises."""
        unknown = sorted(set(kwargs) - cls.keywords())
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown keyword(s) {unknown}; allowed: "
                             f"{sorted(cls.keywords() | ENV_KEYWORDS)}")
        if "j2" in kwargs and check_j2(kwargs.pop("j2")) > 0:
            raise ValueError("j2: the true model's J2 separates the truth from the nominal model, "
                             "which only the single env keeps (gym.make, or "
                             "gymnasium.vector.SyncVectorEnv of single envs); "
                             "params=TSSParams(..., j2=...) puts J2 in the task's own model")
        return cls.contract_function(**kwargs)

    def __init__(self, render_mode: str | None = None, randomize=None, j2: float = 0.0,
                 info_tension: bool = False, **kwargs):
        if not isinstance(info_tension, (bool, np.bool_)):
            raise ValueError(f"info_tension = {info_tension!r} must be True or False")
        #: the caller asks for the tensions in every info (else only slack_terminates needs them)
        self.info_tension = bool(info_tension)
        contract = self.make_contract(**kwargs)
        self.nominal_contract = contract
        self.nominal_task, self.nominal_params = contract.task, contract.task.params
        self._kwargs = dict(kwargs)
        self._param_dist = ParamDistribution.build(randomize, contract.task.params, j2)
        self._use_contract(contract)
        task, rules, starts = contract.task, contract.rules, contract.starts
        self.dt = task.dt
        self.episode_steps = rules.episode_steps
        self.angle_bound = rules.angle_bound
        self.init_angle = starts.init_angle
        self.init_rate = starts.init_rate / self.params.orbit_rate
        self.target_range = starts.target_range
        self.stability_alpha = task.stability_alpha
        self._tracks_success = rules.success_angle is not None
        self._last_orbit_angle = np.nan
        self._angle_window = None
        self.sensing = contract.sensing
        self._sensing_on = self.sensing.enabled
        self._noise_rng = None
        self._slack_steps = 0
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is not one of None, "
                             f"{self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.action_space = action_space(task)
        self.observation_space = observation_space(task)
        self._renderer = None
        self._t = 0.0
        self._x = None
        self._cs = 0.0
        self._steps = 0
        self._last_info = None
        self._trace: list[np.ndarray] = []
        if self._param_dist is not None and self._param_dist.fixed:  # j2 alone: one truth
            self._use_contract(self.contract_for(self._param_dist.draw(None)))

    def _use_contract(self, contract: TaskContract):
        """Step by ``contract`` (the nominal one, or an episode's truth)."""
        self.contract = contract
        self.task: TaskSpec = contract.task
        self.rules = contract.rules
        self.angle_index, self.rate_index = self.task.angle_index, self.task.rate_index
        self.model = self.task.model
        self.params = self.task.params
        self._compiled = None  # the compiled step (built at the first step), or False
        self._tension = None  # the tension route (built at the first use)
        #: tensions computed at each step: asked for, or read by the slack rule
        self._want_tension = self.info_tension or self.rules.slack_terminates

    def _draw_truth(self):
        """The episode's true parameters (from a generator spawned from the reset seed) and the
        contract built with them (the nominal horizon kept)."""
        seq = getattr(self.np_random.bit_generator, "seed_seq", None)
        if seq is None:
            raise RuntimeError("randomize needs np_random seeded by reset (a generator with a "
                               "SeedSequence); do not assign np_random directly")
        truth = self._param_dist.draw(np.random.Generator(np.random.PCG64(seq.spawn(1)[0])))
        self._use_contract(self.contract_for(truth))

    def contract_for(self, params: TSSParams) -> TaskContract:
        """The contract this env builds with the physical parameters ``params`` (its other
        arguments and its episode length kept): what a controller that believes ``params`` sees."""
        if not isinstance(params, TSSParams):
            raise ValueError(f"params = {params!r} must be a tss_gym.TSSParams")
        kw = {**self._kwargs, "params": params, "episode_steps": self.episode_steps}
        return type(self).make_contract(**kw)

    @property
    def state(self) -> np.ndarray | None:
        """The current state (a copy; SI, the model's order), None before ``reset``."""
        return None if self._x is None else self._x.copy()

    @property
    def time(self) -> float:
        """The current time, s."""
        return self._t

    def _check_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=float)
        if a.shape != (self.task.n_act,):
            raise ValueError(f"action has shape {a.shape}; expected ({self.task.n_act},) "
                             "in [-1, 1] (values outside are clipped)")
        if not np.isfinite(a).all():
            raise ValueError(f"action = {a!r} must be finite (no NaN or inf)")
        return np.minimum(np.maximum(a, -1.0), 1.0)

    def _info(self, forces, cost_state=0.0, cost_action=0.0, termination=None, penalty=0.0,
              kinematics=None):
        """The info dict of the current state (the costs are Python floats); ``kinematics``: its
        (positions, velocities) when already known."""
        task = self.task
        if kinematics is None:
            full = self.model.to_full_state(self._t, self._x)
            kinematics = inertial_kinematics(self.model.formulation, full, self.params)
        R, V = kinematics
        info = {"state": self._x.copy(), "time": self._t, "positions": R, "velocities": V,
                "forces": forces, "cost_state": cost_state, "cost_action": cost_action,
                "penalty": penalty, "termination": termination, "step": self._steps}
        if task.target is not None:
            info["target"] = task.target
        if self._param_dist is not None:
            info["params"] = self.params
        if self._tracks_success:
            info["last_orbit_max_angle"] = float(self._last_orbit_angle)
            info["success"] = False
        return info

    def _tensions(self, forces) -> np.ndarray:
        """Tensions (2,), N, of the current state under ``forces``."""
        if self._tension is None:
            # the compiled tensions on both step routes (tests/envs/test_tension.py compares
            # them with the complex-step reference, the route without numba)
            self._tension = TensionStep(self.model)
        return self._tension.one(self._t, self._x, forces)

    def _mass_centre(self, info) -> np.ndarray:
        """Inertial position of the mass centre C (kept per step for the render's orbit trace)."""
        p = self.params
        return (p.m_A * info["positions"][0] + p.m_B * info["positions"][1]
                + p.m_D * info["positions"][2]) / p.total_mass

    # ---- Gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self._param_dist is not None and not self._param_dist.fixed:
            self._draw_truth()
        if self._sensing_on:
            self._start_sensing()
        target, self._x = draw_start(self.contract, self.np_random, options)
        self.task.target = target
        self._t = 0.0
        self._steps = 0
        if self._tracks_success:
            self._angle_window = angle_window(self.rules, self._x)
            self._last_orbit_angle = float(self._angle_window[0])
        self._cs = float(self.task.state_cost(0.0, self._x))
        self._slack_steps = 0
        forces = np.zeros(self.task.force_dim)
        self._last_info = self._info(forces)
        if self._want_tension:
            self._last_info["tension"] = self._tensions(forces)
            self._last_info["slack_steps"] = 0
        self._trace = [self._mass_centre(self._last_info)] if self.render_mode is not None else []
        if self.render_mode == "human":
            self.render()
        obs = self.task.encode(self._t, self._x)
        if self._sensing_on:
            self._last_info["applied_action"] = np.zeros(self.task.n_act)
            self._last_info["disturbance"] = self._disturbance.copy()
            obs = self._noisy(obs)
        return obs, self._last_info

    # ---- sensing and actuation (Sensing) ----------------------------------------------------
    def _start_sensing(self):
        """The episode's noise generator (spawned from the reset seed's SeedSequence: the start
        draws are untouched), the delay line, the lag state and the disturbance's start."""
        seq = getattr(self.np_random.bit_generator, "seed_seq", None)
        if seq is None:
            raise RuntimeError("the sensing options need np_random seeded by reset (a generator "
                               "with a SeedSequence); do not assign np_random directly")
        self._noise_rng = np.random.Generator(np.random.PCG64(seq.spawn(1)[0]))
        s, n = self.sensing, self.task.n_act
        self._delay_line = [np.zeros(n) for _ in range(s.action_delay)]
        self._lag_state = np.zeros(n)
        self._disturbance = np.zeros(2)
        if s.disturbance_std > 0:
            self._disturbance = s.disturbance_std * self._noise_rng.standard_normal(2)

    def _actuate(self, a):
        """(applied action, disturbance force vector or None) of the commanded action ``a``
        (clipped), advancing the delay line, the lag and the disturbance by one step."""
        s, rng = self.sensing, self._noise_rng
        if s.action_delay:
            self._delay_line.append(a)
            a = self._delay_line.pop(0)
        if s.actuator_lag > 0:
            self._lag_state = self._lag_state + (-np.expm1(-self.dt / s.actuator_lag)) * (
                a - self._lag_state)
            a = self._lag_state
        if s.actuator_noise > 0:
            a = a + s.actuator_noise * rng.standard_normal(a.shape)
        applied = np.minimum(np.maximum(a, -1.0), 1.0)
        if s.disturbance_std <= 0:
            return applied, None
        extra = np.zeros(self.task.force_dim)
        extra[self.task.force_index[:2]] = self._disturbance  # held over this step
        torque = self._disturbance.copy()
        rho = np.exp(-self.dt / s.disturbance_tau)
        self._disturbance = rho * self._disturbance + s.disturbance_std * np.sqrt(
            -np.expm1(-2.0 * self.dt / s.disturbance_tau)) * rng.standard_normal(2)
        return applied, (extra, torque)

    def _noisy(self, obs):
        """The observation with its noise (then clipped to the box)."""
        s = self.sensing
        if s.obs_noise is None:
            return obs
        noisy = obs + s.obs_noise * self._noise_rng.standard_normal(obs.shape)
        return np.clip(noisy, self.task.obs_low, self.task.obs_high).astype(np.float32)

    def step(self, action):
        if self._x is None:
            raise RuntimeError("call reset() before step()")
        if self._compiled is None:
            self._compiled = (CompiledStep(self.task, self.rules)
                              if self.fused_step and compiled_step_supported(self.model) else False)
            # the info of _step_compiled's short return: no tension, success, rendering, drawn
            # truth or climber target to add (the keys and values :meth:`_end_step` gives then)
            self._plain_step = (not self._want_tension and not self._tracks_success
                                and self.render_mode is None and self._param_dist is None
                                and self.task.target_index is None and self.task.target is None)
        if self._sensing_on:
            return self._step_sensed(action)
        if self._compiled:
            return self._step_compiled(action)
        return self._step_numpy(action)

    def _step_sensed(self, action):
        """:meth:`step` with the sensing options: the applied action through the usual routes
        (the numpy route when a disturbance adds a force), then the observation noise."""
        applied, dist = self._actuate(self._check_action(action))
        if dist is None:
            out = self._step_compiled(applied) if self._compiled else self._step_numpy(applied)
            torque = np.zeros(2)
        else:
            out = self._step_numpy(applied, dist[0])
            torque = dist[1]
        obs, reward, terminated, truncated, info = out
        info["applied_action"] = applied
        info["disturbance"] = torque
        return self._noisy(obs), reward, terminated, truncated, info

    def _step_compiled(self, action):
        """:meth:`step` in one compiled call (the same rules as :meth:`_step_numpy`, which the
        tests compare it with)."""
        # a float32 array (the action space's dtype) converts fastest by astype
        a = (action.astype(np.float64) if type(action) is np.ndarray
             and action.dtype.type is np.float32 else np.ascontiguousarray(action, dtype=float))
        if a.shape != (self.task.n_act,):
            self._check_action(a)  # raises the shape error
        t0, cs0 = self._t, self._cs
        code, failed, cs1, cost_state, cost_action, penalty, x1, forces, obs, kin = self._compiled(
            self._x, self._t, self._cs, self._steps + 1, self.task.target, a)
        if code < 0:
            self._check_action(a)  # raises the non-finite error
        self._steps += 1
        termination = TERMINATION_REASONS[code - 1] if code else None
        if failed:  # keep the last finite state (time stays at the step's start)
            return self._end_step(None, forces, cost_state, cost_action, penalty, termination,
                                  None, (t0, cs0, a))
        self._x, self._t, self._cs = x1, self._t + self.dt, cs1
        if self._plain_step:  # _end_step's result without its branches (tests/envs/test_fused_step.py)
            info = self._info(forces, cost_state, cost_action, termination, penalty,
                              (kin[0], kin[1]))
            self._last_info = info
            return (obs, -(cost_state + cost_action + penalty), termination is not None,
                    termination is None and self._steps >= self.episode_steps, info)
        return self._end_step(obs, forces, cost_state, cost_action, penalty, termination,
                              (kin[0], kin[1]), (t0, cs0, a))

    def _step_numpy(self, action, extra_forces=None):
        """:meth:`step` by the batched numpy rules (the route when the compiled step does not
        apply: kernels disabled, or a model it does not cover); ``extra_forces`` (force_dim,)
        are added to the action's (the disturbance)."""
        task = self.task
        a = self._check_action(action)
        Qf = task.forces(a)
        if extra_forces is not None:
            Qf = Qf + extra_forces
        t0, x0 = self._t, self._x
        t1 = t0 + self.dt
        failed = False
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                x1 = rk4_step(self.model, t0, x0, Qf, self.dt, task.substeps,
                              climber_stage_check=self.rules.climber_stage_check)
            if not np.isfinite(x1).all():
                raise FloatingPointError("non-finite state")
        except (SingularConfigurationError, ArithmeticError):  # FloatingPoint/ZeroDivision/Overflow
            failed, x1 = True, None
        code = termination_code(task, self.rules, t0, x0, t1, x0 if failed else x1, failed)
        termination = TERMINATION_REASONS[code - 1] if code else None
        ca = float(task.action_cost(a))
        cs0 = self._cs  # e'Qe of the current state, kept from the last step/reset
        self._steps += 1
        if x1 is not None:
            self._cs = float(task.state_cost(t1, x1))
        cost_state, cost_action, penalty = (
            float(c) for c in step_costs(task, self.rules, t0, cs0, self._cs, ca,
                                         termination is not None, self._steps))
        if x1 is not None:  # else keep the last finite state (time stays at the step's start)
            self._x = x1
            self._t = t1
        return self._end_step(None, Qf, cost_state, cost_action, penalty, termination, None,
                              (t0, cs0, a))

    def _end_step(self, obs, forces, cost_state, cost_action, penalty, termination,
                  kinematics, start):
        """The step's return (both routes), with the env already at its new state:
        ``obs`` (None: encode it) and ``kinematics`` (None: compute them) of that state;
        ``start``: (t0, e'Qe at t0, the action) of the step, for the slack rule."""
        tension = self._tensions(forces) if self._want_tension else None
        if tension is not None and (tension[0] < 0.0 or tension[1] < 0.0):
            self._slack_steps += 1
            if self.rules.slack_terminates and termination is None:
                t0, cs0, a = start
                ca = float(self.task.action_cost(np.minimum(np.maximum(a, -1.0), 1.0)))
                _, _, (cost_state, cost_action, penalty) = slack_rule(
                    self.task, self.rules, tension, 0, t0, cs0, self._cs, ca, self._steps,
                    (cost_state, cost_action, penalty))
                termination = "tether_slack"
        if self._tracks_success:
            self._last_orbit_angle = float(last_orbit_angle(self.rules, self._steps, self._x,
                                                            self._angle_window))
        info = self._info(forces, cost_state, cost_action, termination, penalty, kinematics)
        if tension is not None:
            info["tension"] = tension
            info["slack_steps"] = self._slack_steps
        truncated = termination is None and self._steps >= self.episode_steps
        if self._tracks_success:
            info["success"] = bool(episode_success(self.rules, self._last_orbit_angle,
                                                   termination is not None, truncated))
        self._last_info = info
        if self.render_mode is not None:
            self._trace.append(self._mass_centre(info))
            if self.render_mode == "human":
                self.render()
        obs = self.task.encode(self._t, self._x) if obs is None else obs
        return obs, -(cost_state + cost_action + penalty), termination is not None, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' "
                            "or 'human' to gym.make")
            return None
        if self._renderer is None:
            from .render import Renderer
            self._renderer = Renderer(self.model, self.render_mode, self.metadata["render_fps"])
        return self._renderer.draw(self._last_info, self._trace)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
