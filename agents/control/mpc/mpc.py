"""Receding-horizon nonlinear MPC on the generated CasADi equations (``MPCPolicy``).

At every decision the policy decodes the observation into ``(t, x)`` (and the climber target)
exactly as ``SDREPolicy`` does, and solves, by direct multiple shooting with IPOPT, the env's own
discrete problem over the next ``horizon`` control intervals
(``agents.control.mpc.optimal.ShootingNLP``: the same RK4 with the env's substeps, the action held over each interval, the trapezoid cost, actions in
[-1, 1], the angle bound and the climber limits as constraints), plus a terminal cost
``e_N' P e_N`` on the regulated states, ``P`` the Riccati solution of the linearization at the
reference (``SDREController.P_ref``, in the task's scaled units: cost per unit of ``tau = omega0 t``,
the env's units; with a prescribed climber, ``SDREController.lqr_at`` the horizon's end, where the
climber then is). It applies the first action.

``alpha`` (1/s): the prescribed degree of stability through the exponential weighting: the stage
cost at ``t`` after the decision is weighted by ``exp(2 alpha t)`` and ``P`` solves the Riccati
equation of ``A + alpha I`` (the weighted infinite-horizon tail is ``exp(2 alpha T) e' P e``).
The env's own cost weight ``exp(2 stability_alpha t)`` (Suppression) is part of the problem: the
weighting rate is ``alpha + task.stability_alpha`` (the env's weight at the decision time ``t0``
is a constant factor ``exp(2 stability_alpha t0)``, which does not change the minimizer), so with
``alpha = 0`` the horizon problem is the env's own cost truncated, with its weighted tail.

Terminal climber constraint (the tasks whose climber is a state: ClimberTransfer, FullOrbit): the
plan must end with the climber able to stop inside its limits (``ShootingNLP``'s
``climber_brake``), at a deceleration ``climber_brake`` m/s^2, by default
:func:`default_climber_brake`: half of what the climber force can do against the gravity-gradient
pull at a tether end. Without it the plans use the climber's motion to damp the librations and end
near a limit at high outward speed, which the Riccati terminal cost barely charges, so the next,
one interval longer, problem is nearly infeasible and IPOPT stops converging (seen on the free
orbit).

Warm start: the previous solution shifted by one interval (the last action repeated, the last state
held); a cold start (first call, ``episode_start``) starts from the
decoded state held and zero action. Where IPOPT fails from the shifted plan, it solves once more
from a cold start (``'retry_cold'``); where it still fails, the policy applies the previous
solution's next action when one exists (``'shift'``), else the SDRE action (``'sdre'``);
``policy.stats`` counts every outcome: ``decisions`` = ``solved`` + ``acceptable`` + ``failed``,
``ipopt:<status>`` every failed IPOPT call (a retried one included), ``iterations`` and
``solve_time`` both calls.
"""
from __future__ import annotations

import collections

import numpy as np

from ..sdre.controller import SDREController
from ..sdre.policy import task_of
from .optimal import ShootingNLP

MPC_IPOPT_OPTIONS = {"tol": 1e-6, "acceptable_tol": 1e-4, "max_iter": 200}


def default_climber_brake(task) -> float | None:
    """Deceleration (m/s^2) that the terminal climber constraint assumes: half of the smaller of
    the two accelerations away from a limit that the full climber force (the task's last action)
    gives at rest at that limit, on the reference (radial tether), where the gravity-gradient
    pull against it is largest (the model's own derivative, so the formulation's mass coupling
    is in it). Half: the librations' centrifugal part and the orbit's eccentricity add to the
    pull along the way. None when the climber is not a state, or the force cannot beat the pull."""
    if task.climber_index is None:
        return None
    i, j = task.climber_index
    p = task.params
    worst = np.inf
    for limit, away in ((p.tether_length - p.l_min, -1.0), (p.l_min, 1.0)):
        x = np.array(task.reference(0.0, limit), dtype=float)
        x[i], x[j] = limit, 0.0
        a = np.zeros(task.n_act)
        a[-1] = away
        worst = min(worst, away * float(task.model.derivative(0.0, x, task.forces(a))[j]))
    return 0.5 * worst if worst > 0 else None


class MPCPolicy:
    """Nonlinear MPC with SB3's ``predict`` signature (see the module docstring).

    ``RULES``: the version of the horizon problem's formulation, recorded with every result
    (the benchmark's ``mpc_rules``), so results of another formulation are not mixed with these:
    1, the Riccati terminal cost at t = 0; 2, the terminal climber constraint and, with a
    prescribed climber, the terminal cost at the horizon's end.

    Args:
        env: a tss-gym env (wrapped or not); its task, ``angle_bound`` and ``params.l_min``.
        horizon: prediction horizon in control intervals (>= 1).
        alpha: prescribed degree of stability, 1/s (>= 0).
        params: physical parameters the controller believes, for its prediction model and its
            terminal cost (default: the env's nominal ones, never the truth an env with
            ``randomize`` draws; another :class:`~tss_gym.params.TSSParams` gives a mismatched
            model, ``info["params"]`` after a reset the oracle).
        ipopt_options: overrides of ``MPC_IPOPT_OPTIONS`` (IPOPT's names).
        terminal: use the Riccati terminal cost (default True).
        climber_brake: deceleration, m/s^2 (> 0), of the terminal climber constraint; ``"auto"``
            (default): :func:`default_climber_brake`; None: no constraint.
    """

    RULES = 2

    def __init__(self, env, horizon: int = 30, alpha: float = 0.0, params=None,
                 ipopt_options: dict | None = None, terminal: bool = True,
                 climber_brake="auto"):
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon = {horizon!r} must be an integer in [1, inf) control intervals")
        alpha = float(alpha)
        if not (np.isfinite(alpha) and alpha >= 0):
            raise ValueError(f"alpha = {alpha!r} must lie in [0, inf) 1/s")
        self.task = task_of(env, params)
        u = getattr(env, "unwrapped", env)
        self.angle_bound = getattr(u, "angle_bound", None)
        self.horizon, self.alpha, self.terminal = int(horizon), alpha, bool(terminal)
        self.observation_dim = self.task.obs_dim
        #: weighting rate of the horizon problem, 1/s: the prescribed one plus the env's own
        self.weight_alpha = alpha + float(getattr(self.task, "stability_alpha", 0.0))
        if isinstance(climber_brake, str):
            if climber_brake != "auto":
                raise ValueError(f"climber_brake = {climber_brake!r} must be 'auto', None or a "
                                 "deceleration in (0, inf) m/s^2")
            climber_brake = default_climber_brake(self.task)
        # expand: the horizon problem's graph as one SX expression, built once (seconds) and
        # evaluated at every IPOPT iteration: the same iterates, 1.4-1.6x faster decisions
        self.nlp = ShootingNLP(self.task, self.horizon, self.angle_bound, self.task.params.l_min,
                               None, {**MPC_IPOPT_OPTIONS, **(ipopt_options or {})},
                               self.weight_alpha, expand=True, climber_brake=climber_brake)
        #: deceleration of the terminal climber constraint, m/s^2 (None: no constraint)
        self.climber_brake = self.nlp.climber_brake
        self._sdre = SDREController(self.task, alpha=self.weight_alpha)
        self._P_cache = {}
        self._memory = {}  # batch slot -> (w, multipliers) of its last solution
        self.stats = collections.Counter()
        self.solve_time = 0.0

    # ---- terminal weight ------------------------------------------------------------------
    def terminal_weight(self, target, t: float | None = None) -> np.ndarray:
        """(state_dim, state_dim) ``P`` on the scaled error (zero off the regulated states): the
        Riccati solution at the reference of ``target`` (cached per target); where the dynamics
        depend on time (a prescribed climber: ``task.time_horizon``), at the reference at time
        ``t`` s, the end of the horizon (the climber's position then), cached per time."""
        if not self.terminal:
            return np.zeros((self.task.state_dim,) * 2)
        timed = t is not None and getattr(self.task, "time_horizon", None) is not None
        key = (None if target is None else float(target), float(t) if timed else None)
        P = self._P_cache.get(key)
        if P is None:
            goal = key[0]
            saved = self.task.target
            P = np.zeros((self.task.state_dim,) * 2)
            try:
                if goal is not None:
                    self.task.target = goal  # the controller linearizes at the task's target
                ctl = self._sdre if goal is None or goal == saved else SDREController(
                    self.task, alpha=self.weight_alpha)
                P[np.ix_(ctl.S, ctl.S)] = ctl.lqr_at(float(t)) if timed else ctl.P_ref
            finally:
                self.task.target = saved
            if len(self._P_cache) > 256:
                self._P_cache.clear()
            self._P_cache[key] = P
        return P

    # ---- one decision -----------------------------------------------------------------------
    def decide(self, t: float, x, target=None, slot: int = 0, cold: bool = False):
        """The first action (n_act,) of the horizon problem from ``(t, x)`` (SI)."""
        nlp, N = self.nlp, self.horizon
        x = np.asarray(x, dtype=float)
        mem = None if cold else self._memory.get(slot)
        cold_w0 = nlp.pack(np.repeat(x[None], N + 1, axis=0), np.zeros((N, nlp.m)))
        if mem is None:
            w0 = cold_w0
            self.stats["cold_starts"] += 1
        else:
            Xp, Up = nlp.unpack(mem[0])
            Xs = np.concatenate([Xp[1:], Xp[-1:]])
            Xs[0] = x
            w0 = nlp.pack(Xs, np.concatenate([Up[1:], Up[-1:]]))
        p = nlp.parameters(target, t, self.terminal_weight(target, t + N * self.task.dt))
        # IPOPT's multiplier warm start did not pay off here: primal shift only
        w, _, rstatus, success, iters, wall, mult = nlp.solve_from(x, w0, p, None)
        self.stats["decisions"] += 1
        self.stats["iterations"] += iters
        self.solve_time += wall
        if mem is not None and not (success or rstatus == "Solved_To_Acceptable_Level"):
            # the shifted plan can lead IPOPT astray where a cold start converges (seen on the
            # free orbit: a failed shift followed by shifts of the stale plan kept failing)
            self.stats["retry_cold"] += 1
            self.stats[f"ipopt:{rstatus}"] += 1
            w, _, rstatus, success, iters, wall, mult = nlp.solve_from(x, cold_w0, p, None)
            self.stats["iterations"] += iters
            self.solve_time += wall
        if success or rstatus == "Solved_To_Acceptable_Level":
            self.stats["solved" if success else "acceptable"] += 1
            self._memory[slot] = (w, mult)
            return np.clip(nlp.unpack(w)[1][0], -1.0, 1.0)
        self.stats["failed"] += 1
        self.stats[f"ipopt:{rstatus}"] += 1
        if mem is not None:  # the previous plan's next action
            self.stats["fallback_shift"] += 1
            Xp, Up = nlp.unpack(mem[0])
            self._memory[slot] = (nlp.pack(np.concatenate([Xp[1:], Xp[-1:]]),
                                           np.concatenate([Up[1:], Up[-1:]])), None)
            return np.clip(Up[1] if N > 1 else Up[0], -1.0, 1.0)
        self.stats["fallback_sdre"] += 1
        self._memory.pop(slot, None)
        a = self._sdre.decide(np.atleast_1d(t), x[None],
                              None if target is None else np.atleast_1d(target))
        return np.asarray(a, dtype=float)[0]

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Action(s) for observation(s) ``(obs_dim,)`` or ``(n, obs_dim)``; returns
        ``(action, state)`` with ``state`` passed through."""
        obs = np.asarray(observation, dtype=float)
        if obs.shape[-1:] != (self.observation_dim,) or obs.ndim > 2:
            raise ValueError(f"observation has shape {obs.shape}; expected ({self.observation_dim},) "
                             f"or (n, {self.observation_dim})")
        single = obs.ndim == 1
        obs2 = obs[None] if single else obs
        starts = (np.zeros(len(obs2), dtype=bool) if episode_start is None
                  else np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (len(obs2),)))
        t, x = self.task.decode(obs2)
        target = self.task.decode_target(obs2)
        t = np.broadcast_to(np.asarray(t, dtype=float), (len(obs2),))
        out = np.empty((len(obs2), self.task.n_act))
        for i in range(len(obs2)):
            out[i] = self.decide(float(t[i]), x[i], None if target is None else float(target[i]),
                                 slot=i, cold=bool(starts[i]))
        a = out.astype(np.float32)
        return (a[0] if single else a), state

    def plan(self, slot: int = 0):
        """The last solved horizon plan of batch slot ``slot``: (states (horizon + 1, n) SI,
        actions (horizon, n_act)), or None before the first solved decision or after a reset."""
        mem = self._memory.get(slot)
        return None if mem is None else self.nlp.unpack(mem[0])

    def reset(self):
        """Forget the warm starts (the counters stay)."""
        self._memory.clear()
