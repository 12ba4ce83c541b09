"""The task contract: what a controller, the env, the vector env and the compiled step share.

A leaf module (it knows the dynamics and the parameters, nothing of Gymnasium's env classes):
the constants, :class:`TaskSpec` (model, cost, scaling, observation), :class:`EpisodeRules`
(horizon, bounds, early-end cost) and :class:`StartDistribution` (the random start, with
:func:`draw_start` for ``reset`` options), bundled per task in a :class:`TaskContract`.

The env <-> controller contract (``docs/CONTRIBUTING.md``): every environment's ``unwrapped``
has ``params`` (:class:`~tss_gym.params.TSSParams`), ``dt`` (control interval, s) and ``task``, a
:class:`TaskSpec` that the SDRE baseline, the evaluation and the vector env all use.

Scaled units (``docs/MODEL.md``): time ``tau = omega0 t``; the scaled error is
``e = (x - reference(t)) / scale`` with

==========================  ===================================  =======================
component                   scale                                constant here
==========================  ===================================  =======================
libration angle             0.1 rad                              ``ANGLE_SCALE``
libration rate              0.1 omega0 rad/s                     ``RATE_SCALE * omega0``
climber position ``l1``     1,000 km                             ``CLIMBER_SCALE``
climber speed               omega0 * 1,000 km (72.9 m/s)         ``omega0 * CLIMBER_SCALE``
orbit radius ``r``          r0 (weight 0)                        ``params.orbit_radius``
orbit angle ``nu``          1 rad (weight 0)
radial speed, orbit rate    r0 omega0, omega0 (weight 0)
==========================  ===================================  =======================

and the action ``a`` in [-1, 1] (``Q[force_index] = force_limits * a``). The running cost rate per
unit of ``tau`` is ``c(t, x, a) = e'Qe + a'Ra`` and a step's reward is
``-(omega0 dt) * (w(t0) c(t0, x0, a) + w(t1) c(t1, x1, a)) / 2`` (trapezoid of the weighted rate,
action held over the step) with the weight ``w(t) = exp(2 stability_alpha t)`` (1 where
``stability_alpha = 0``, the default of every task but Suppression): the cost
``int e^{2 alpha t} (e'Qe + a'Ra) d tau``, whose frozen linear-quadratic problem SDRE of degree
of stability ``alpha`` solves at each state (optimal for the linearisation at the target only).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from gymnasium import spaces

from ..params import TSSParams, check_formulation, check_int, check_range
from .sensing import SENSING_KEYWORDS, Sensing  # noqa: F401  (part of the contract's face)

ANGLE_SCALE = 0.1  #: rad, scale of the libration angles in the cost and the observation
RATE_SCALE = 0.1  #: times omega0, rad/s: scale of the libration rates
CLIMBER_SCALE = 1.0e6  #: m, scale of the climber position error (speed: omega0 * this)
OBS_LIMIT = 1.0e3  #: bound of the unbounded observation features (values are clipped to it)
DEFAULT_DT = 240.0  #: s, control interval
DEFAULT_SUBSTEPS = 2  #: RK4 steps per control interval (h = 120 s)
DEFAULT_TORQUE_LIMIT = 1.0e6  #: N*m per libration angle
DEFAULT_CLIMBER_FORCE_LIMIT = 50.0  #: N on the climber along the tether
DEFAULT_ANGLE_BOUND = math.radians(60.0)  #: rad, |theta| beyond it ends a circular-task episode
DEFAULT_INIT_ANGLE = math.radians(5.0)  #: rad, start angles uniform in +-this
DEFAULT_INIT_RATE = 0.1  #: times omega0: start rates uniform in +-this * omega0
DEFAULT_ORBITS = 2.0  #: episode length in orbits 2 pi / omega0
#: Largest log-weight ``2 stability_alpha * episode_steps * dt`` accepted: the weight at the
#: episode's end stays below e^50 ~ 5e21, so returns stay far inside float32 (what trainers use).
MAX_LOG_WEIGHT = 50.0

#: Why an episode ends early (``info['termination']``); new reasons go at the end, so that the
#: codes ``1 + index`` of the others stay.
TERMINATION_REASONS = ("climber_limit", "angle_bound", "integration_failure", "tether_slack")



def weight_matrix(name: str, value, n: int, default, positive: bool) -> np.ndarray:
    """A (n, n) symmetric weight matrix from None (default), a scalar, a diagonal or a matrix."""
    if value is None:
        value = default
    w = np.array(value, dtype=float)
    if w.ndim == 0:
        w = w * np.eye(n)
    elif w.ndim == 1:
        if w.shape != (n,):
            raise ValueError(f"{name} has shape {w.shape}; expected a scalar, ({n},) or ({n}, {n})")
        w = np.diag(w)
    if w.shape != (n, n):
        raise ValueError(f"{name} has shape {w.shape}; expected a scalar, ({n},) or ({n}, {n})")
    if not np.all(np.isfinite(w)) or not np.allclose(w, w.T):
        raise ValueError(f"{name} must be a finite symmetric matrix")
    eig = np.linalg.eigvalsh(w)
    if positive and not eig.min() > 0:
        raise ValueError(f"{name} must be positive definite (eigenvalues in (0, inf)); got min {eig.min():g}")
    if not positive and not eig.min() >= -1e-12 * max(1.0, eig.max()):
        raise ValueError(f"{name} must be positive semi-definite (eigenvalues in [0, inf)); "
                         f"got min {eig.min():g}")
    return w


def _scalar(v) -> bool:
    """Whether ``v`` is one value (None, a Python/numpy scalar or a 0-d array); cheap for the
    common cases (``np.ndim`` costs a microsecond)."""
    if v is None or isinstance(v, (float, int, bool, np.generic)):
        return True
    return np.ndim(v) == 0


def _as_slice(index):
    """``index`` (int array) as an equivalent slice when it is a contiguous run, else itself."""
    index = np.asarray(index, dtype=int)
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return index


def default_episode_steps(orbit_rate: float, dt: float = DEFAULT_DT,
                          orbits: float = DEFAULT_ORBITS) -> int:
    """Steps of ``orbits`` orbits ``2 pi / orbit_rate`` (rad/s) at control interval ``dt`` (s)."""
    return max(1, int(round(orbits * 2 * math.pi / orbit_rate / dt)))


def check_bool(name: str, value) -> bool:
    """A bool (Python or numpy), else ValueError naming ``name``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r} must be True or False")
    return bool(value)


def check_stability_alpha(value, episode_steps: int, dt: float) -> float:
    """``stability_alpha`` (1/s) in ``[0, MAX_LOG_WEIGHT / (2 episode_steps dt)]``, else
    ValueError naming it and that range."""
    return check_range("stability_alpha", value, 0.0, MAX_LOG_WEIGHT / (2.0 * episode_steps * dt),
                       low_open=False, high_open=False)





class TaskSpec:
    """The task as a controller sees it (docs/CONTRIBUTING.md, "The env <-> controller contract").

    Attributes:
        model: the exact :class:`~tss_gym.dynamics.FullModel` / ``CircularModel`` the env integrates.
        params: ``model.params``.
        dt, substeps: control interval, s; RK4 steps per interval.
        force_index: (n_act,) int, indices in the model's generalized-force vector (length
            ``model.force_dim``) that the actions drive.
        force_limits: (n_act,) physical limit per action, N*m or N: ``Q[force_index] = force_limits * a``.
        scale: (state_dim,) scaled error ``e = (x - reference(t)) / scale``.
        Q: (state_dim, state_dim), R: (n_act, n_act) weights of the cost rate ``e'Qe + a'Ra``.
        target: climber target position l1*, m, of the current episode (None for tasks without).
            ``reference`` uses it unless a ``target`` argument is given (batched targets).
        target_index: index of ``l1`` in the state (None if the climber is not a state).
        angle_index, rate_index: state indices of (theta1, theta2) and of their rates.
        climber_index: state indices of (l1, l1_dot), or None if the climber is not a state.
        obs_index, obs_offset, obs_scale: the state features of the observation,
            ``(x[obs_index] - obs_offset) / obs_scale``; followed by the task's extra features
            (``obs_names`` lists them all).
        time_horizon: s, for tasks whose dynamics depend on t (the climber profile): the episode
            length; the observation then carries the profile phase and ``t / time_horizon``.
        clock: s, for time-invariant tasks that observe the episode clock (``observe_clock``):
            the episode length; the observation's feature after the state features is then
            ``t / clock`` (None: no clock; a task has ``time_horizon`` or ``clock``, not both).
        stability_alpha: 1/s, the cost weight ``w(t) = exp(2 stability_alpha t)``
            (:meth:`cost_weight`; 0: unweighted).
    """

    def __init__(self, model, dt: float, substeps: int, force_index, force_limits, scale, Q, R,
                 reference_state, *, obs_index, obs_offset, obs_scale, obs_low, obs_high, obs_names,
                 target: float | None = None, target_index: int | None = None,
                 time_horizon: float | None = None, nu_index: int | None = None,
                 angle_index=(0, 1), rate_index=(2, 3), climber_index=None,
                 stability_alpha: float = 0.0, clock: float | None = None):
        self.model = model
        self.params: TSSParams = model.params
        self.omega0 = self.params.orbit_rate
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.force_index = np.asarray(force_index, dtype=int)
        self.force_limits = np.asarray(force_limits, dtype=float)
        self.n_act = len(self.force_index)
        self.state_dim = model.state_dim
        self.force_dim = model.force_dim
        self.scale = np.asarray(scale, dtype=float)
        self.Q = np.asarray(Q, dtype=float)
        self.R = np.asarray(R, dtype=float)
        self._ref0 = np.asarray(reference_state, dtype=float)
        self.target = None if target is None else float(target)
        self.target_index = target_index
        self.angle_index = tuple(angle_index)
        self.rate_index = tuple(rate_index)
        self.climber_index = None if climber_index is None else tuple(climber_index)
        self.nu_index = nu_index  # the orbit angle's reference is omega0 t (full model)
        self.time_horizon = None if time_horizon is None else float(time_horizon)
        self.clock = None if clock is None else float(clock)
        assert self.clock is None or self.time_horizon is None
        self.stability_alpha = float(stability_alpha)
        self.obs_index = np.asarray(obs_index, dtype=int)
        self.obs_offset = np.asarray(obs_offset, dtype=float)
        self.obs_scale = np.asarray(obs_scale, dtype=float)
        self.obs_low = np.asarray(obs_low, dtype=np.float32)
        self.obs_high = np.asarray(obs_high, dtype=np.float32)
        self.obs_names = tuple(obs_names)
        self.obs_dim = len(self.obs_names)
        assert len(self.obs_low) == len(self.obs_high) == self.obs_dim
        assert self.scale.shape == (self.state_dim,) and self.Q.shape == (self.state_dim,) * 2
        assert self.R.shape == (self.n_act, self.n_act)
        # Hot-path helpers (same numbers, fewer numpy calls): contiguous index runs as slices.
        self._force_sel = _as_slice(self.force_index)
        self._obs_sel = _as_slice(self.obs_index)
        self._ref_fixed = self.nu_index is None and self.target_index is None
        assert np.all(self.obs_low >= -OBS_LIMIT) and np.all(self.obs_high <= OBS_LIMIT)

    @property
    def reference_base(self) -> np.ndarray:
        """(state_dim,) the time- and target-independent part of :meth:`reference` (a copy)."""
        return self._ref0.copy()

    # ---- forces -------------------------------------------------------------------------
    def forces(self, a) -> np.ndarray:
        """The model's generalized-force vector (..., force_dim), N*m / N, of actions (..., n_act)."""
        a = np.asarray(a, dtype=float)
        Qf = np.zeros(a.shape[:-1] + (self.force_dim,))
        Qf[..., self._force_sel] = self.force_limits * a
        return Qf

    # ---- cost ---------------------------------------------------------------------------
    def reference(self, t, target=None) -> np.ndarray:
        """Regulation target (..., state_dim) at time(s) ``t``, s (shape of ``t`` and ``target``
        broadcast). Angles and their rates: 0; climber: ``target`` (default ``self.target``) at
        rest; full model: ``r0, omega0 t, r_dot = 0, nu_dot = omega0`` (weight 0, see ``Q``)."""
        target = self.target if target is None else target
        if _scalar(t) and _scalar(target):  # one state: no broadcasting
            ref = self._ref0.copy()
            if self.target_index is not None and target is not None:
                ref[self.target_index] = target
            if self.nu_index is not None:
                ref[self.nu_index] = self.omega0 * float(t)
            return ref
        shape = np.broadcast_shapes(np.shape(t), np.shape(target) if target is not None else ())
        ref = np.broadcast_to(self._ref0, shape + (self.state_dim,)).copy()
        if self.target_index is not None and target is not None:
            ref[..., self.target_index] = target
        if self.nu_index is not None:
            ref[..., self.nu_index] = self.omega0 * np.asarray(t, dtype=float)
        return ref

    def error(self, t, x, target=None) -> np.ndarray:
        """Scaled error ``(x - reference(t)) / scale`` (..., state_dim)."""
        ref = self._ref0 if self._ref_fixed else self.reference(t, target)
        return (np.asarray(x, dtype=float) - ref) / self.scale

    def state_cost(self, t, x, target=None) -> np.ndarray:
        """``e'Qe`` (...)."""
        e = self.error(t, x, target)
        return ((e @ self.Q) * e).sum(axis=-1)

    def action_cost(self, a) -> np.ndarray:
        """``a'Ra`` (...)."""
        a = np.asarray(a, dtype=float)
        return ((a @ self.R) * a).sum(axis=-1)

    def running_cost(self, t, x, a, target=None) -> np.ndarray:
        """Cost rate per unit of scaled time ``tau = omega0 t``: ``e'Qe + a'Ra`` (batched)."""
        return self.state_cost(t, x, target) + self.action_cost(a)

    def cost_weight(self, t) -> np.ndarray:
        """The cost weight ``exp(2 stability_alpha t)`` at time(s) ``t``, s (1 where alpha = 0)."""
        return np.exp(2.0 * self.stability_alpha * np.asarray(t, dtype=float))

    def step_cost(self, t0, x0, a, x1, target=None) -> np.ndarray:
        """Cost of one control interval from (t0, x0) to (t0 + dt, x1) with action ``a`` held:
        ``(omega0 dt) (w(t0) c(t0, x0, a) + w(t1) c(t1, x1, a)) / 2`` (``w``:
        :meth:`cost_weight`); the reward is its negative (an episode that runs to its end)."""
        t1 = np.asarray(t0, dtype=float) + self.dt
        if self.stability_alpha == 0.0:
            return (self.omega0 * self.dt) * 0.5 * (self.running_cost(t0, x0, a, target)
                                                    + self.running_cost(t1, x1, a, target))
        return (self.omega0 * self.dt) * 0.5 * (
            self.cost_weight(t0) * self.running_cost(t0, x0, a, target)
            + self.cost_weight(t1) * self.running_cost(t1, x1, a, target))

    # ---- observation --------------------------------------------------------------------
    def _profile_phase(self, t):
        prof = self.model.profile
        return np.clip(np.asarray(t, dtype=float) / prof.duration, 0.0, 1.0)

    def encode(self, t, x, target=None) -> np.ndarray:
        """Observation (..., obs_dim), float32, of states ``x`` (..., state_dim) at time(s) ``t``.

        Features beyond ``obs_low``/``obs_high`` are clipped to them (``OBS_LIMIT`` for the
        unbounded ones), so the observation is always finite and inside the observation space.
        A NaN state or time has no observation: ``ValueError`` (the envs never encode one; a
        failed step keeps its last finite state)."""
        x = np.asarray(x, dtype=float)
        if np.isnan(x).any() or np.isnan(np.asarray(t, dtype=float)).any():
            raise ValueError("encode: the state or time holds NaN entries; a NaN state has no "
                             "observation (mapping it to 0 would read as on target)")
        parts = [(x[..., self._obs_sel] - self.obs_offset) / self.obs_scale]
        batch = x.shape[:-1]
        L = self.params.tether_length
        if batch == () and _scalar(t) and _scalar(target):  # one state: no broadcasting
            extra = []
            if self.clock is not None:  # the episode clock of a time-invariant task
                extra.append(float(t) / self.clock)
            if self.time_horizon is not None:  # prescribed climber: l1, l1_dot, phase, clock
                l1, l1d, _ = self.model.climber_state(t, x)
                extra += [2.0 * l1 / L - 1.0, l1d / (self.omega0 * CLIMBER_SCALE),
                          min(max(float(t) / self.model.profile.duration, 0.0), 1.0),
                          float(t) / self.time_horizon]
            if self.target_index is not None:
                extra.append(2.0 * float(self.target if target is None else target) / L - 1.0)
            if extra:
                parts.append(np.array(extra))
        else:
            if self.clock is not None:  # the episode clock of a time-invariant task
                tt = np.broadcast_to(np.asarray(t, dtype=float), batch)
                parts.append((tt / self.clock)[..., None])
            if self.time_horizon is not None:  # prescribed climber: l1, l1_dot, phase, clock
                l1, l1d, _ = self.model.climber_state(t, x)
                tt = np.broadcast_to(np.asarray(t, dtype=float), batch)
                parts += [np.broadcast_to(2.0 * l1 / L - 1.0, batch)[..., None],
                          np.broadcast_to(l1d / (self.omega0 * CLIMBER_SCALE), batch)[..., None],
                          np.broadcast_to(self._profile_phase(tt), batch)[..., None],
                          (tt / self.time_horizon)[..., None]]
            if self.target_index is not None:
                target = self.target if target is None else target
                parts.append(np.broadcast_to(2.0 * np.asarray(target, dtype=float) / L - 1.0,
                                             batch)[..., None])
        obs = np.concatenate(parts, axis=-1) if len(parts) > 1 else parts[0]
        # +-inf (an overflowing feature) clips to the bounds (|bounds| <= OBS_LIMIT)
        return np.minimum(np.maximum(obs, self.obs_low), self.obs_high).astype(np.float32)

    def decode(self, obs):
        """(t, x) from observations (..., obs_dim): the inverse of :meth:`encode` up to float32
        rounding (and the clipping). ``t`` is recovered where the dynamics depend on it (the
        climber profile) or the observation carries the episode clock (``clock``); elsewhere the
        task is time-invariant and ``t = 0`` is returned. The full
        model's orbit angle ``nu`` is cyclic (the dynamics do not depend on it) and not observed:
        ``x[nu] = 0``."""
        obs = np.asarray(obs, dtype=float)
        batch = obs.shape[:-1]
        x = np.zeros(batch + (self.state_dim,))
        k = len(self.obs_index)
        x[..., self.obs_index] = obs[..., :k] * self.obs_scale + self.obs_offset
        if self.time_horizon is not None:
            t = obs[..., k + 3] * self.time_horizon
        elif self.clock is not None:
            t = obs[..., k] * self.clock
        else:
            t = np.zeros(batch)
        if batch == ():
            t = float(t)
        return t, x

    def decode_target(self, obs):
        """The climber target, m, from observations (None for tasks without a target)."""
        if self.target_index is None:
            return None
        return (np.asarray(obs, dtype=float)[..., -1] + 1.0) * self.params.tether_length / 2.0


# ---------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class EpisodeRules:
    """The episode's rules as data (the step rules of :mod:`tss_gym.envs.rules` read them).

    Attributes:
        episode_steps: steps before truncation.
        angle_bound: rad, ``|theta1|`` or ``|theta2|`` beyond it terminates (None: no bound).
        c_bound: cost rate charged at an early end, ``e_b'Qe_b + max a'Ra`` (max over the action
            box) with ``e_b`` both angles at the bound (``angle_bound``, or
            ``DEFAULT_ANGLE_BOUND`` where there is none) and every other component on the
            reference.
        l_min, l_max: m, the climber's allowed range ``[l_min, L - l_min]`` (tasks whose climber
            is a state terminate outside it).
        angle_index: state indices of (theta1, theta2).
        climber_index: state indices of (l1, l1_dot), or None when the climber is not a state.
        success_angle: rad, or None (no success criterion): an episode that runs to its end
            succeeds when the largest ``|theta1|``, ``|theta2|`` over the states after its last
            ``success_steps`` steps stays below it (``rules.last_orbit_angle``).
        success_steps: the steps of that window (one orbit), at most ``episode_steps``.
        slack_terminates: a step after which a tether segment's tension is below zero
            (``tension.tether_tensions``) ends the episode as ``'tether_slack'``; False: such
            steps are only counted (``info['slack_steps']``).
        climber_stage_check: a step whose climber (a state) is outside the tether ``(0, L)``
            at any of its RK4 stages or at its end fails on every route (the env keeps the
            step's start state; ``rules``, rule 1): past a tether end the equations describe
            no configuration. False (the IDs registered before it, kept for reproduction):
            the compiled RK4 checks only the step's end and integrates through such a stage,
            the numpy RK4 checks only the stages (``rk4_step``'s ``climber_stage_check``).
    """

    episode_steps: int
    angle_bound: float | None
    c_bound: float
    l_min: float
    l_max: float
    angle_index: tuple
    climber_index: tuple | None
    success_angle: float | None = None
    success_steps: int = 0
    slack_terminates: bool = False
    climber_stage_check: bool = False

    @classmethod
    def for_task(cls, task: "TaskSpec", episode_steps: int, angle_bound: float | None,
                 success_angle: float | None = None, success_steps: int = 0,
                 slack_terminates: bool = False,
                 climber_stage_check: bool = False) -> "EpisodeRules":
        """The rules of ``task`` with this horizon and angle bound (computes ``c_bound``)."""
        if check_bool("climber_stage_check", climber_stage_check) and task.climber_index is None:
            raise ValueError("climber_stage_check = True needs a task whose climber is a state "
                             "(ClimberTransfer, FullOrbit); this task's climber is not")
        nominal = DEFAULT_ANGLE_BOUND if angle_bound is None else angle_bound
        e = np.zeros(task.state_dim)
        e[list(task.angle_index)] = nominal / task.scale[list(task.angle_index)]
        corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * task.n_act)).reshape(task.n_act, -1).T
        c_bound = float(e @ task.Q @ e + task.action_cost(corners).max())
        p = task.params
        return cls(int(episode_steps), angle_bound, c_bound, p.l_min, p.tether_length - p.l_min,
                   task.angle_index, task.climber_index, success_angle,
                   min(int(success_steps), int(episode_steps)),
                   check_bool("slack_terminates", slack_terminates), bool(climber_stage_check))

    def angles_ok(self, x):
        """Whether both angles lie in ``+-angle_bound`` (batched: (..., n) -> bool (...))."""
        if self.angle_bound is None:
            return np.True_ if np.ndim(x) == 1 else np.ones(np.shape(x)[:-1], dtype=bool)
        i, j = self.angle_index
        b = self.angle_bound
        return (abs(x[..., i]) <= b) & (abs(x[..., j]) <= b)  # builtin abs: cheap on scalars

    def l1_ok(self, l1):
        """Whether ``l1`` (m, any shape) lies in ``[l_min, L - l_min]``."""
        return (self.l_min <= l1) & (l1 <= self.l_max)


@dataclasses.dataclass(frozen=True)
class StartDistribution:
    """The random start of an episode.

    A start draws ``n_uniforms`` consecutive ``random()`` doubles ``u`` from the episode's
    generator: the climber target first (tasks with a ``target_range``), then the offsets of
    theta1, theta2 and their two rates, each mapped as numpy's ``uniform`` maps them,
    ``low + (high - low) * u``: target uniform in ``target_range`` (times L), angles uniform in
    ``+-init_angle`` (rad), rates uniform in ``+-init_rate`` (rad/s), added to ``base_state``.
    :meth:`from_uniforms` maps many starts at once (the vector env's resets): the same numbers.

    Attributes:
        base_state: (n,) the start state before its offsets (reduced-model or full state, SI).
        init_angle: rad; init_rate: rad/s (``init_rate`` kwarg times omega0).
        angle_index, rate_index: state indices of (theta1, theta2) and their rates.
        target_range: (low, high) fractions of the tether length L of the climber target, or None.
        model: the task's model (``constrain`` sets a prescribed climber's coordinates at t = 0).
    """

    base_state: np.ndarray
    init_angle: float
    init_rate: float
    angle_index: tuple
    rate_index: tuple
    target_range: tuple | None
    model: object

    @property
    def n_uniforms(self) -> int:
        """Doubles drawn per start."""
        return (self.target_range is not None) + 4

    def from_uniforms(self, U: np.ndarray):
        """(targets (k,) m or None, start states (k, n)) from uniform doubles ``U`` (k, n_uniforms)."""
        U = np.asarray(U, dtype=float)
        targets = None
        if self.target_range is not None:
            lo, hi = self.target_range
            targets = (lo + (hi - lo) * U[:, 0]) * self.model.params.tether_length
            U = U[:, 1:]
        x = np.array(np.broadcast_to(self.base_state, (len(U), len(self.base_state))))
        a, b = self.init_angle, self.init_rate
        (i, j), (k, m) = self.angle_index, self.rate_index
        x[:, i] += -a + (a - -a) * U[:, 0]
        x[:, j] += -a + (a - -a) * U[:, 1]
        x[:, k] += -b + (b - -b) * U[:, 2]
        x[:, m] += -b + (b - -b) * U[:, 3]
        return targets, self.model.constrain(0.0, x)

    def sample(self, rng: np.random.Generator):
        """One start (target m or None, state (n,)) from ``rng``."""
        targets, x = self.from_uniforms(rng.random(self.n_uniforms)[None])
        return (None if targets is None else float(targets[0])), x[0]


@dataclasses.dataclass(frozen=True)
class TaskContract:
    """Everything a task is, built once from its kwargs by the task file: the controller's
    :class:`TaskSpec`, the :class:`EpisodeRules` and the :class:`StartDistribution`. The single
    env and the vector env are both built from it."""

    task: TaskSpec
    rules: EpisodeRules
    starts: StartDistribution
    sensing: "Sensing" = None

    @classmethod
    def build(cls, task: TaskSpec, *, episode_steps: int, angle_bound: float | None, base_state,
              init_angle: float, init_rate: float, target_range=None,
              success_angle: float | None = None, success_steps: int = 0,
              slack_terminates: bool = False, climber_stage_check: bool = False,
              sensing: dict | None = None) -> "TaskContract":
        """The contract of ``task`` (``init_rate`` times omega0; ``target_range`` fractions of L;
        ``success_angle`` rad over the last ``success_steps`` steps, ``climber_stage_check``:
        see :class:`EpisodeRules`; ``sensing``: the :class:`Sensing` kwargs)."""
        rules = EpisodeRules.for_task(task, episode_steps, angle_bound, success_angle, success_steps,
                                      slack_terminates, climber_stage_check)
        starts = StartDistribution(np.asarray(base_state, dtype=float), init_angle,
                                   init_rate * task.omega0, task.angle_index, task.rate_index,
                                   None if target_range is None else tuple(target_range),
                                   task.model)
        return cls(task, rules, starts, Sensing.build(task.obs_dim, **(sensing or {}),
                                                      obs_names=task.obs_names))


def check_state_option(contract: TaskContract, x) -> np.ndarray:
    """``options['state']`` as a float state, validated against the task's shape and bounds."""
    task, rules = contract.task, contract.rules
    x = np.array(x, dtype=float)
    n = task.state_dim
    if x.shape != (n,):
        raise ValueError(f"options['state'] has shape {x.shape}; expected ({n},) "
                         f"(the {type(task.model).__name__} state, SI, docs/MODEL.md order)")
    if not np.all(np.isfinite(x)):
        raise ValueError("options['state'] must be finite")
    if rules.climber_index is not None and not rules.l1_ok(task.model.l1(0.0, x)):
        raise ValueError(f"options['state'] l1 = {x[rules.climber_index[0]]!r} m is outside "
                         f"[l_min, L - l_min] = [{rules.l_min:g}, {rules.l_max:g}] m")
    if not rules.angles_ok(x):
        raise ValueError(f"options['state'] angles must lie in [-angle_bound, angle_bound] = "
                         f"[-{rules.angle_bound:g}, {rules.angle_bound:g}] rad")
    return x


def check_target_option(contract: TaskContract, target) -> float:
    """``options['target']``, m, validated against ``[l_min, L - l_min]``."""
    if contract.task.target_index is None:
        raise ValueError("options['target'] is not used by this task (no climber target)")
    rules = contract.rules
    return check_range("options['target']", target, rules.l_min, rules.l_max,
                       low_open=False, high_open=False)


def draw_start(contract: TaskContract, rng: np.random.Generator, options: dict | None = None):
    """The episode's start (target m or None, state (n,)): drawn from ``rng``, or set by
    ``options`` (``'state'``: the exact state, SI; ``'target'``: the climber target, m). The
    random draw is made even when an option overrides it, so the generator's stream does not
    depend on the options."""
    options = {} if options is None else options
    unknown = set(options) - {"state", "target"} if options else ()
    if unknown:
        raise ValueError(f"options keys {sorted(unknown)} are not among 'state', 'target'")
    starts = contract.starts
    if "state" in options:  # only the target's double is drawn, as before any state option
        target = None
        if starts.target_range is not None:
            lo, hi = starts.target_range
            target = float((lo + (hi - lo) * rng.random()) * starts.model.params.tether_length)
        x = contract.starts.model.constrain(0.0, check_state_option(contract, options["state"]))
    else:
        target, x = starts.sample(rng)
    if "target" in options:
        target = check_target_option(contract, options["target"])
    return target, x


def observation_space(task: TaskSpec) -> spaces.Box:
    """The task's observation space (float32 box of ``obs_low``/``obs_high``)."""
    return spaces.Box(task.obs_low, task.obs_high, (task.obs_dim,), np.float32)


def action_space(task: TaskSpec) -> spaces.Box:
    """The task's action space: ``Box(-1, 1, (n_act,), float32)``."""
    return spaces.Box(-1.0, 1.0, (task.n_act,), np.float32)


# ---------------------------------------------------------------------------------------------
def validate_common(*, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle,
                    init_rate, params, formulation):
    """Validate the kwargs all tasks share; returns (formulation, params, dt, substeps,
    torque_limit, episode_steps, angle_bound, init_angle, init_rate)."""
    formulation = check_formulation(formulation)
    if params is None:
        params = TSSParams.for_formulation(formulation)
    elif not isinstance(params, TSSParams):
        raise ValueError(f"params = {params!r} must be a TSSParams instance")
    dt = check_range("dt", dt, 0.0)
    substeps = check_int("substeps", substeps, 1)
    torque_limit = check_range("torque_limit", torque_limit, 0.0)
    if episode_steps is None:
        episode_steps = default_episode_steps(params.orbit_rate, dt)
    episode_steps = check_int("episode_steps", episode_steps, 1)
    if angle_bound is not None:
        angle_bound = check_range("angle_bound", angle_bound, 0.0)
    # start angles within the bound, or within a quarter turn where there is no bound
    init_angle = check_range("init_angle", init_angle, 0.0,
                             math.pi / 2 if angle_bound is None else angle_bound,
                             low_open=False, high_open=angle_bound is not None)
    init_rate = check_range("init_rate", init_rate, 0.0, low_open=False)
    return formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle, init_rate
