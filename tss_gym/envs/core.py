"""What every tss-gym task shares: the :class:`TaskSpec` contract and the :class:`TSSEnv` base.

The env <-> controller contract (``docs/CONTRIBUTING.md``): every environment's ``unwrapped``
has ``params`` (:class:`~tss_gym.params.TSSParams`), ``dt`` (control interval, s) and ``task``, a
:class:`TaskSpec` that the SDRE baseline, the evaluation and the vector env all use. The env itself
only adds episode bookkeeping (start state, termination, penalty, info, rendering) on top of it.

Scaled units (MODEL.md, "A cost that means something"): time ``tau = omega0 t``; the scaled error is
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
``-(omega0 dt) * (c(t0, x0, a) + c(t1, x1, a)) / 2`` (trapezoid, action held over the step).
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..dynamics import SingularConfigurationError, inertial_kinematics, rk4_step
from ..params import TSSParams, check_formulation, check_range
from ._fused_step import FusedStep, supports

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

TERMINATION_REASONS = ("climber_limit", "angle_bound", "integration_failure")


def _as_weight_matrix(name: str, value, n: int, default, positive: bool) -> np.ndarray:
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


def check_int(name: str, value, low: int) -> int:
    """An integer >= low, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} = {value!r} must be an integer in [{low}, inf)")
    return int(value)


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
    """

    def __init__(self, model, dt: float, substeps: int, force_index, force_limits, scale, Q, R,
                 reference_state, *, obs_index, obs_offset, obs_scale, obs_low, obs_high, obs_names,
                 target: float | None = None, target_index: int | None = None,
                 time_horizon: float | None = None, nu_index: int | None = None,
                 angle_index=(0, 1), rate_index=(2, 3), climber_index=None):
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

    def step_cost(self, t0, x0, a, x1, target=None) -> np.ndarray:
        """Cost of one control interval from (t0, x0) to (t0 + dt, x1) with action ``a`` held:
        ``(omega0 dt) (c(t0, x0, a) + c(t1, x1, a)) / 2``; the reward is its negative."""
        t1 = np.asarray(t0, dtype=float) + self.dt
        return (self.omega0 * self.dt) * 0.5 * (self.running_cost(t0, x0, a, target)
                                                + self.running_cost(t1, x1, a, target))

    # ---- observation --------------------------------------------------------------------
    def _profile_phase(self, t):
        prof = self.model.profile
        return np.clip(np.asarray(t, dtype=float) / prof.duration, 0.0, 1.0)

    def encode(self, t, x, target=None) -> np.ndarray:
        """Observation (..., obs_dim), float32, of states ``x`` (..., state_dim) at time(s) ``t``.

        Features beyond ``obs_low``/``obs_high`` are clipped to them (``OBS_LIMIT`` for the
        unbounded ones), so the observation is always finite and inside the observation space."""
        x = np.asarray(x, dtype=float)
        parts = [(x[..., self._obs_sel] - self.obs_offset) / self.obs_scale]
        batch = x.shape[:-1]
        L = self.params.tether_length
        if batch == () and _scalar(t) and _scalar(target):  # one state: no broadcasting
            extra = []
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
        if np.isnan(obs).any():
            obs = np.nan_to_num(obs, nan=0.0, posinf=OBS_LIMIT, neginf=-OBS_LIMIT)
        # +-inf clip to the bounds as nan_to_num's +-OBS_LIMIT would (|bounds| <= OBS_LIMIT)
        return np.minimum(np.maximum(obs, self.obs_low), self.obs_high).astype(np.float32)

    def decode(self, obs):
        """(t, x) from observations (..., obs_dim): the inverse of :meth:`encode` up to float32
        rounding (and the clipping). ``t`` is recovered where the dynamics depend on it (the
        climber profile); elsewhere the task is time-invariant and ``t = 0`` is returned. The full
        model's orbit angle ``nu`` is cyclic (the dynamics do not depend on it) and not observed:
        ``x[nu] = 0``."""
        obs = np.asarray(obs, dtype=float)
        batch = obs.shape[:-1]
        x = np.zeros(batch + (self.state_dim,))
        k = len(self.obs_index)
        x[..., self.obs_index] = obs[..., :k] * self.obs_scale + self.obs_offset
        if self.time_horizon is not None:
            t = obs[..., k + 3] * self.time_horizon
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
class TSSEnv(gym.Env):
    """Shared plumbing of the tss-gym environments (a task file only builds its model and
    :class:`TaskSpec` and samples its start state).

    Step: the action (clipped to [-1, 1]) sets ``Q[force_index] = force_limits * a``, held over the
    control interval; the model is advanced by ``substeps`` RK4 steps of ``dt / substeps``.
    Termination (``info['termination']``): ``'climber_limit'`` (a climber that is a state leaves
    ``[l_min, L - l_min]``), ``'angle_bound'`` (``|theta1|`` or ``|theta2|`` > ``angle_bound``),
    ``'integration_failure'`` (singular configuration or a non-finite state: the env keeps the last
    finite state). A step that fails because it carried the climber past a tether end (at the
    default ``dt`` a fast climber can cross the last ``l_min`` = 50 km and the end within one step)
    ends with ``'climber_limit'`` instead, also keeping the last finite state: the failure is
    classed so when ``l1 + dt * l1_dot`` lies outside ``[l_min, L - l_min]``. Truncation after
    ``episode_steps`` steps.

    Early-end penalty: on termination the end state (possibly near-singular, with huge rates) is
    not charged; instead the cost rate ``c_bound`` stands for ``c(t1)`` in the step's trapezoid, and
    the reward also loses ``penalty = n_left * omega0 dt * c_bound`` (``n_left``: the steps left to
    ``episode_steps``): ending early costs as much as staying at the bound with full action for the
    rest of the episode. ``c_bound = e_b'Qe_b + max a'Ra`` (max over the action box) with ``e_b``
    both angles at the bound (``angle_bound``, or ``DEFAULT_ANGLE_BOUND`` = 60 deg where there is
    none) and every other component on the reference: 221.3 (two actions) / 222.3 (three) with the
    default weights. A caveat: states inside the bound whose scaled rates exceed ~10 on both angles
    cost more than ``c_bound`` per unit time; the uncontrolled libration of the default start
    averages ~30-120 (``tests/envs``), well below it. The penalty stays bounded (at most
    ``episode_steps * omega0 dt * c_bound`` ~ 2,800 at the defaults), so returns keep a usable scale.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 15}
    #: Step by one compiled call (``_fused_step``) where numba is enabled; False: the numpy route.
    fused_step = True

    def __init__(self, task: TaskSpec, *, episode_steps: int, angle_bound: float | None,
                 init_angle: float, init_rate: float, render_mode: str | None = None):
        self.task = task
        self.angle_index, self.rate_index = task.angle_index, task.rate_index
        self.model = task.model
        self.params = task.params
        self.dt = task.dt
        self.episode_steps = episode_steps
        self.angle_bound = angle_bound
        self.init_angle = init_angle
        self.init_rate = init_rate
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is not one of None, "
                             f"{self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, (task.n_act,), np.float32)
        self.observation_space = spaces.Box(task.obs_low, task.obs_high, (task.obs_dim,), np.float32)
        self._climber_is_state = task.climber_index is not None
        # Cost rate at the bound, for the early-end penalty.
        nominal = DEFAULT_ANGLE_BOUND if angle_bound is None else angle_bound
        e = np.zeros(task.state_dim)
        e[list(self.angle_index)] = nominal / task.scale[list(self.angle_index)]
        corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * task.n_act)).reshape(task.n_act, -1).T
        self._c_bound = float(e @ task.Q @ e + task.action_cost(corners).max())
        self._renderer = None
        self._t = 0.0
        self._x = None
        self._steps = 0
        self._last_info = None
        self._trace: list[np.ndarray] = []
        self._fused = None  # the compiled step (built at the first step), or False

    # ---- hooks ---------------------------------------------------------------------------
    def _start_base(self) -> np.ndarray:
        """The start state before its random angle and rate offsets (reduced-model or full
        state, SI); a task file defines it."""
        raise NotImplementedError

    #: (low, high) fractions of L of the climber target, for tasks that have one
    target_range: tuple[float, float] | None = None

    # ---- the random start ------------------------------------------------------------------
    # A start draws from the env's generator the target (tasks with a target_range), then the
    # offsets of theta1, theta2 and their two rates: uniform(lo, hi), uniform(-a, a, 2),
    # uniform(-b, b, 2) -- consecutive random() doubles u, each mapped as numpy's uniform maps
    # them, low + (high - low) * u. The vector env draws a reset copy's doubles in one call and
    # maps its reset copies together (_starts_from_uniforms): the same numbers.
    @property
    def _n_start_uniforms(self) -> int:
        return (self.target_range is not None) + 4

    def _add_offsets(self, x: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Add the angle and rate offsets of uniform doubles U (k, 4) to states x (k, n)."""
        a, b = self.init_angle, self.init_rate * self.params.orbit_rate
        (i, j), (k, m) = self.angle_index, self.rate_index
        x[:, i] += -a + (a - -a) * U[:, 0]
        x[:, j] += -a + (a - -a) * U[:, 1]
        x[:, k] += -b + (b - -b) * U[:, 2]
        x[:, m] += -b + (b - -b) * U[:, 3]
        return x

    def _starts_from_uniforms(self, U: np.ndarray):
        """(targets (k,) m or None, start states (k, n)) from uniform doubles U (k, n_u)."""
        targets = None
        if self.target_range is not None:
            lo, hi = self.target_range
            targets = (lo + (hi - lo) * U[:, 0]) * self.params.tether_length
            U = U[:, 1:]
        x = np.array(np.broadcast_to(self._start_base(), (len(U), self.task.state_dim)))
        x = self._add_offsets(x, U)
        return targets, (self.model.constrain(0.0, x) if hasattr(self.model, "constrain") else x)

    def _sample_target(self):
        """Climber target, m, uniform in ``target_range`` (None for tasks without a target)."""
        if self.target_range is None:
            return None
        lo, hi = self.target_range
        return float(self.np_random.uniform(lo, hi) * self.params.tether_length)

    def _sample_state(self) -> np.ndarray:
        """Random start state: ``_start_base`` plus the angle and rate offsets."""
        x = np.array(self._start_base(), dtype=float)[None]
        return self._add_offsets(x, self.np_random.random(4)[None])[0]

    # ---- helpers -------------------------------------------------------------------------
    def _l1_ok(self, t, x):
        """Whether ``l1`` lies in ``[l_min, L - l_min]`` (batched: states (..., n) -> bool (...))."""
        p = self.params
        l1 = self.model.l1(t, x)
        return (p.l_min <= l1) & (l1 <= p.tether_length - p.l_min)

    def _climber_leaves(self, t, x) -> bool:
        """Whether the climber, moving on at its current speed, would leave ``[l_min, L - l_min]``
        within the step (a step that fails there has carried it past a tether end)."""
        if not self._climber_is_state:
            return np.zeros(np.shape(x)[:-1], dtype=bool)
        i, j = self.task.climber_index
        ahead = np.array(x, dtype=float)
        ahead[..., i] += self.dt * ahead[..., j]
        return ~self._l1_ok(t, ahead)

    def _angles_ok(self, x):
        """Whether both angles lie in ``+-angle_bound`` (batched: (..., n) -> bool (...))."""
        if self.angle_bound is None:
            return np.True_ if np.ndim(x) == 1 else np.ones(np.shape(x)[:-1], dtype=bool)
        i, j = self.angle_index
        b = self.angle_bound
        return (abs(x[..., i]) <= b) & (abs(x[..., j]) <= b)  # builtin abs: cheap on scalars

    # ---- the step's rules (batched; TSSEnv.step and the vector env both use them) --------
    def _termination_code(self, t0, x0, t1, x1, failed):
        """Why a step ends (batched): 0 it does not, else ``1 + TERMINATION_REASONS.index(reason)``.

        ``x1``: the states after the step (rows where ``failed`` -- the integration failed --
        may hold anything finite); ``failed``: bool (...)."""
        code = 2 * ~self._angles_ok(x1)  # bools as 0/1: one state costs no np.where
        if self._climber_is_state:
            ok = self._l1_ok(t1, x1)
            code = ok * code + ~ok
        if (failed if _scalar(failed) else failed.any()):
            leaves = self._climber_leaves(t0, x0)
            code = np.where(failed, np.where(leaves, 1, 3), code)
        return code

    def _step_costs(self, cs0, cs1, ca, ended, steps):
        """(cost_state, cost_action, penalty) of a step (batched, see the class docstring):
        ``cs0``, ``cs1``: ``e'Qe`` at the step's start and end; ``ca``: ``a'Ra``; ``ended``:
        terminated; ``steps``: the step count after the step."""
        k = self.params.orbit_rate * self.dt / 2.0
        # The end state may be near-singular (huge rates): charge the bound instead.
        c_end = self._c_bound
        left = self.episode_steps - steps
        if not _scalar(ended):  # a batch
            cs_end = np.where(ended, c_end - ca, cs1)
            left = np.maximum(left, 0)
        else:
            cs_end = c_end - ca if ended else cs1
            left = max(left, 0)
        cost_state = k * (cs0 + cs_end)
        cost_action = 2.0 * k * ca
        penalty = ended * (left * 2.0 * k * c_end)
        return cost_state, cost_action, penalty

    def _check_state_option(self, x) -> np.ndarray:
        x = np.array(x, dtype=float)
        n = self.task.state_dim
        if x.shape != (n,):
            raise ValueError(f"options['state'] has shape {x.shape}; expected ({n},) "
                             f"(the {type(self.model).__name__} state, SI, MODEL.md order)")
        if not np.all(np.isfinite(x)):
            raise ValueError("options['state'] must be finite")
        if self._climber_is_state and not self._l1_ok(0.0, x):
            p = self.params
            raise ValueError(f"options['state'] l1 = {x[self.task.target_index]!r} m is outside "
                             f"[l_min, L - l_min] = [{p.l_min:g}, {p.tether_length - p.l_min:g}] m")
        if not self._angles_ok(x):
            raise ValueError(f"options['state'] angles must lie in [-angle_bound, angle_bound] = "
                             f"[-{self.angle_bound:g}, {self.angle_bound:g}] rad")
        return x

    def _check_target_option(self, target) -> float:
        if self.task.target_index is None:
            raise ValueError(f"options['target'] is not used by {type(self).__name__} (no climber target)")
        p = self.params
        return check_range("options['target']", target, p.l_min, p.tether_length - p.l_min,
                           low_open=False, high_open=False)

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
        return info

    def _mass_centre(self, info) -> np.ndarray:
        """Inertial position of the mass centre C (kept per step for the render's orbit trace)."""
        p = self.params
        return (p.m_A * info["positions"][0] + p.m_B * info["positions"][1]
                + p.m_D * info["positions"][2]) / p.total_mass

    def _obs(self) -> np.ndarray:
        return self.task.encode(self._t, self._x)

    # ---- Gymnasium API --------------------------------------------------------------------
    def _draw_start(self, options):
        """The episode's start (target, state) from ``options`` or ``self.np_random`` (sets
        ``self.task.target``); reset() and the vector env use it."""
        options = {} if options is None else dict(options)
        unknown = set(options) - {"state", "target"} if options else ()
        if unknown:
            raise ValueError(f"options keys {sorted(unknown)} are not among 'state', 'target'")
        target = self._sample_target()
        if "target" in options:
            target = self._check_target_option(options["target"])
        self.task.target = target
        if "state" in options:
            x = self._check_state_option(options["state"])
        else:
            x = self._sample_state()
        return target, (self.model.constrain(0.0, x) if hasattr(self.model, "constrain") else x)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        _, self._x = self._draw_start(options)
        self._t = 0.0
        self._steps = 0
        self._cs = float(self.task.state_cost(0.0, self._x))
        self._last_info = self._info(np.zeros(self.task.force_dim))
        self._trace = [self._mass_centre(self._last_info)] if self.render_mode is not None else []
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._last_info

    def step(self, action):
        if self._x is None:
            raise RuntimeError("call reset() before step()")
        if self._fused is None:
            self._fused = FusedStep(self) if self.fused_step and supports(self.model) else False
        if self._fused:
            return self._step_fused(action)
        return self._step_reference(action)

    def _step_fused(self, action):
        """:meth:`step` in one compiled call (``_fused_step``; the same rules as
        :meth:`_step_reference`, which the tests compare it with)."""
        a = np.ascontiguousarray(action, dtype=float)
        if a.shape != (self.task.n_act,):
            self._check_action(a)  # raises the shape error
        code, failed, cs1, cost_state, cost_action, penalty, x1, forces, obs, kin = self._fused(
            self._x, self._t, self._cs, self._steps + 1, self.task.target, a)
        if code < 0:
            self._check_action(a)  # raises the non-finite error
        self._steps += 1
        termination = TERMINATION_REASONS[code - 1] if code else None
        if failed:  # keep the last finite state (time stays at the step's start)
            return self._end_step(None, forces, cost_state, cost_action, penalty, termination)
        self._x, self._t, self._cs = x1, self._t + self.dt, cs1
        return self._end_step(obs, forces, cost_state, cost_action, penalty, termination,
                              (kin[0], kin[1]))

    def _step_reference(self, action):
        """:meth:`step` by the batched numpy rules (the route when the fused kernel does not
        apply: numba disabled, or a model it does not cover)."""
        task = self.task
        a = self._check_action(action)
        Qf = task.forces(a)
        t0, x0 = self._t, self._x
        t1 = t0 + self.dt
        failed = False
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                x1 = rk4_step(self.model, t0, x0, Qf, self.dt, task.substeps)
            if not np.isfinite(x1).all():
                raise FloatingPointError("non-finite state")
        except (SingularConfigurationError, ArithmeticError):  # FloatingPoint/ZeroDivision/Overflow
            failed, x1 = True, None
        code = self._termination_code(t0, x0, t1, x0 if failed else x1, failed)
        termination = TERMINATION_REASONS[code - 1] if code else None
        ca = float(task.action_cost(a))
        cs0 = self._cs  # e'Qe of the current state, kept from the last step/reset
        self._steps += 1
        if x1 is not None:
            self._cs = float(task.state_cost(t1, x1))
        cost_state, cost_action, penalty = (
            float(c) for c in self._step_costs(cs0, self._cs, ca, termination is not None, self._steps))
        if x1 is not None:  # else keep the last finite state (time stays at the step's start)
            self._x = x1
            self._t = t1
        return self._end_step(None, Qf, cost_state, cost_action, penalty, termination)

    def _end_step(self, obs, forces, cost_state, cost_action, penalty, termination,
                  kinematics=None):
        """The step's return (both routes), with the env already at its new state:
        ``obs`` (None: encode it) and ``kinematics`` (None: compute them) of that state."""
        info = self._info(forces, cost_state, cost_action, termination, penalty, kinematics)
        self._last_info = info
        if self.render_mode is not None:
            self._trace.append(self._mass_centre(info))
            if self.render_mode == "human":
                self.render()
        truncated = termination is None and self._steps >= self.episode_steps
        obs = self._obs() if obs is None else obs
        return obs, -(cost_state + cost_action + penalty), termination is not None, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' "
                            "or 'human' to gym.make")
            return None
        if self._renderer is None:
            from .render import Renderer
            self._renderer = Renderer(self, self.render_mode)
        return self._renderer.draw(self._last_info)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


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
        episode_steps = max(1, int(round(DEFAULT_ORBITS * 2 * math.pi / params.orbit_rate / dt)))
    episode_steps = check_int("episode_steps", episode_steps, 1)
    if angle_bound is not None:
        angle_bound = check_range("angle_bound", angle_bound, 0.0)
    # start angles within the bound, or within a quarter turn where there is no bound
    init_angle = check_range("init_angle", init_angle, 0.0,
                             math.pi / 2 if angle_bound is None else angle_bound,
                             low_open=False, high_open=angle_bound is not None)
    init_rate = check_range("init_rate", init_rate, 0.0, low_open=False)
    return formulation, params, dt, substeps, torque_limit, episode_steps, angle_bound, init_angle, init_rate

