"""The optimum of one episode: trajectory optimisation of the env's own problem (a local optimum).

``solve_optimal(env, seed=None, state=None, target=None)`` solves, by direct multiple shooting with
IPOPT (CasADi), exactly the discrete problem the environment scores:

    min  sum_k (omega0 dt) (w(t_k) c(t_k, x_k, a_k) + w(t_k+1) c(t_k+1, x_k+1, a_k)) / 2,
         c = e'Qe + a'Ra,  e = (x - reference(t)) / scale,  w(t) = exp(2 stability_alpha t),
    s.t. x_k+1 = RK4(x_k, a_k) with the env's ``substeps`` (the action held over the interval),
         a_k in [-1, 1],  |theta_i(t_k+1)| <= angle_bound,  l1(t_k+1) in [l_min, L - l_min],

over the episode's ``episode_steps`` intervals from the episode's start (the same reset; ``t`` from
the reset; ``stability_alpha`` is the env task's, 0 by default on every task but Suppression, so
that ``w = 1`` there). The
equations are the generated CasADi twin of the env's model (``tss_gym.dynamics.casadi_model``).
Decision variables are the states in scaled units ``x / scale`` and the actions; the defects are
scaled the same way.

What the number is. An open-loop optimum with perfect knowledge of the start and the model, and a
local one: IPOPT finds a local minimum of a nonconvex problem, so it is a reference, not a bound (a
feedback policy, SDRE, MPC or a learned agent, may cost less on a start); it is never worse than
the rollouts that seed it (see below). The bounds are constraints with a relative margin ``BOUND_MARGIN``, so the optimum
never ends early and pays no penalty.

Warm start and guarantee. The NLP starts from the best rollout at hand on the same start: the SDRE
baseline (``agents.SDREPolicy``, alpha = 0, and alpha = the env's ``stability_alpha`` where its cost
is weighted), a shipped PPO agent ``agents/pretrained/ppo_<Task>.zip`` where it
exists and stable-baselines3 is installed, zero action, and any ``policies`` given. The reported
``cost`` is always that of REPLAYING the actions in the env from the same reset (so it is the env's
number); if IPOPT fails or its replayed actions are not better than the best rollout, that rollout
is returned, with ``status`` saying so (``fallback=True``).

Precision. ``actions`` reproduce ``cost`` in the float64 arithmetic of that replay. Cast to the
action space's float32, each action moves by up to half a float32 ulp and the tasks' unstable
open loops amplify it over an episode; ``tracking`` (:class:`TrackingLaw`, the plan with a
time-varying LQR correction on the env's ``info["state"]``) reproduces the cost in float32 too
(``python -m studies.optimum_precision`` measures both, docs/optimal.md).
"""
from __future__ import annotations

import dataclasses
import time
import weakref

import numpy as np

from ...pretrained import PRETRAINED
from ...pretrained.manifest import verify
from ...pretrained.sb3_zip import load_for_acting
from ..baselines import ZeroPolicy
from ..sdre.policy import SDREPolicy

#: relative margin inside the angle and climber bounds (replay by other arithmetic stays inside)
BOUND_MARGIN = 1e-6
#: relative margin inside a success window's angle bound: that bound is small (tenths of a
#: degree), where IPOPT's bound relaxation (1e-8 in scaled units) exceeds BOUND_MARGIN
WINDOW_MARGIN = 1e-4
IPOPT_OPTIONS = {"tol": 1e-9, "acceptable_tol": 1e-6, "max_iter": 500, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}


@dataclasses.dataclass(frozen=True)
class TrackingLaw:
    """The optimum's plan as a feedback law: ``a_k = clip(U_k - K_k (x_k - X_k) / scale, -1, 1)``,
    the planned actions ``U`` (steps, n_act) with time-varying LQR gains ``K`` (steps, n_act,
    state_dim) on the drift of the state ``x_k`` (SI, the env's ``info["state"]``) from the
    planned states ``X`` (steps + 1, state_dim, SI), in the NLP's scaled units ``scale``
    (state_dim,).

    Why it is offered: the open-loop ``actions`` reproduce the optimum's cost only in the
    float64 arithmetic they were replayed in; the tasks' open loops are unstable, so the
    rounding of a cast to the action space's float32 grows over the episode, while this law
    corrects it at every step (``docs/optimal.md`` measures both)."""

    plan_states: np.ndarray
    plan_actions: np.ndarray
    gains: np.ndarray
    scale: np.ndarray

    def unclipped(self, k: int, state) -> np.ndarray:
        """``U_k - K_k (x - X_k) / scale`` at step ``k`` in state ``state`` (SI), before the clip."""
        if not 0 <= int(k) < len(self.plan_actions):
            raise ValueError(f"k = {k!r} is outside the plan's steps "
                             f"[0, {len(self.plan_actions)})")
        x = np.asarray(state, dtype=float)
        return self.plan_actions[k] - self.gains[k] @ ((x - self.plan_states[k]) / self.scale)

    def action(self, k: int, state) -> np.ndarray:
        """The action (float64, in [-1, 1]) at step ``k`` of the episode in state ``state``."""
        return np.clip(self.unclipped(k, state), -1.0, 1.0)


@dataclasses.dataclass
class OptimalResult:
    """One episode's optimum (see the module docstring).

    cost: the env's episode cost of replaying ``actions`` from the same reset.
    actions: (steps, n_act) in [-1, 1]; states: (steps + 1, state_dim), SI, of that replay.
    status: ``'optimal'`` (IPOPT converged), ``'acceptable'`` (IPOPT's acceptable level), or
        ``'warm start kept: ...'`` (``fallback``: IPOPT failed or was not better).
    solver_status: IPOPT's return status; iterations: its iteration count.
    solve_time: s of the IPOPT call; build_time: s to build the NLP (0 when cached).
    warm_start: label of the rollout that seeded the NLP; candidates: label -> its episode cost.
    nlp_cost: the NLP's objective at its solution (equal to ``cost`` to the solver tolerance).
    terminated: whether the replay ended early (never for an accepted optimum).
    clipped_corrections: steps where the tracking correction (see ``replay_tracking``) was
        clipped to the action box.
    tracking: the :class:`TrackingLaw` whose episode ``actions`` and ``cost`` are (None for a
        fallback: its ``actions`` are a rollout's). Play it with actions of another precision
        (the action space's float32) and the cost stays the optimum's, where the open-loop
        ``actions`` drift.
    """

    cost: float
    actions: np.ndarray
    states: np.ndarray
    status: str
    solver_status: str
    solve_time: float
    build_time: float
    warm_start: str
    candidates: dict
    nlp_cost: float
    iterations: int
    terminated: bool
    fallback: bool
    target: float | None = None
    clipped_corrections: int = 0
    tracking: TrackingLaw | None = None


# ------------------------------------------------------------------------------- rollouts
def _reset(env, x0, target):
    options = {"state": x0}
    if target is not None:
        options["target"] = target
    return env.reset(options=options)


def replay(env, x0, target, actions=None, policy=None):
    """(cost, actions (n, n_act), states (n + 1, state_dim), terminated) of one episode from the
    exact start ``(x0, target)``, by a fixed action sequence or a policy's ``predict``."""
    obs, info = _reset(env, x0, target)
    states, acts, cost = [info["state"]], [], 0.0
    done, k, episode_start = False, 0, np.ones((1,), dtype=bool)
    terminated = False
    while not done:
        if actions is not None:
            a = np.asarray(actions[k], dtype=float)
        else:
            a, _ = policy.predict(obs, state=None, episode_start=episode_start, deterministic=True)
            a = np.clip(np.asarray(a, dtype=float), -1.0, 1.0)
            episode_start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(a)
        cost -= float(reward)
        acts.append(a)
        states.append(info["state"])
        done = terminated or truncated
        k += 1
    return cost, np.array(acts), np.array(states), bool(terminated)


def tracking_gains(A, B, q: float = 1e2, r: float = 1.0):
    """Time-varying LQR gains K (N, m, n) along a trajectory's scaled Jacobians (backward
    discrete Riccati recursion, state weight ``q I``, action weight ``r I``)."""
    N, n, m = B.shape
    P = q * np.eye(n)
    K = np.empty((N, m, n))
    for k in reversed(range(N)):
        BtP = B[k].T @ P
        K[k] = np.linalg.solve(r * np.eye(m) + BtP @ B[k], BtP @ A[k])
        Acl = A[k] - B[k] @ K[k]
        P = q * np.eye(n) + A[k].T @ P @ Acl
        P = 0.5 * (P + P.T)
    return K


def replay_tracking(env, x0, target, law: TrackingLaw, dtype=np.float64):
    """The episode from ``(x0, target)`` applying ``law`` (:class:`TrackingLaw`: the planned
    actions with a time-varying LQR correction of the drift from the planned states; on an
    unstable open loop the plan alone diverges from IPOPT's tolerance), each action cast to
    ``dtype`` before the step. Returns (cost, applied actions, states, terminated, number of
    actions the correction pushed outside [-1, 1] and the law clipped)."""
    obs, info = _reset(env, x0, target)
    x = np.asarray(info["state"], dtype=float)
    out_s, out_a, cost, clipped = [x], [], 0.0, 0
    terminated = truncated = False
    k = 0
    while not (terminated or truncated):
        a = law.unclipped(k, x)
        c = np.clip(a, -1.0, 1.0).astype(dtype)
        clipped += int(np.any(np.abs(a) > 1.0))
        obs, reward, terminated, truncated, info = env.step(c)
        cost -= float(reward)
        x = np.asarray(info["state"], dtype=float)
        out_a.append(c)
        out_s.append(x)
        k += 1
    return cost, np.array(out_a), np.array(out_s), bool(terminated), clipped


def shipped_ppo(env):
    """The shipped PPO agent of this env's ID (``agents/pretrained/ppo_<Task>.zip``), or None
    (no file, no registered ID, or stable-baselines3 not installed)."""
    spec = getattr(env, "spec", None)
    if spec is None:
        return None
    path = PRETRAINED / f"ppo_{spec.id.split('/')[-1]}.zip"
    if not path.exists():
        return None
    try:
        from stable_baselines3 import PPO
    except ImportError:
        return None
    verify(path)  # a shipped file that differs from MANIFEST.sha256 is refused, not loaded
    return load_for_acting(path, PPO, env)


# ------------------------------------------------------------------------------- the NLP
class ShootingNLP:
    """The multiple-shooting NLP of one task over ``steps`` control intervals (built once, reused
    for every start; ``solve_optimal`` uses the episode horizon, ``MPCPolicy`` its own).

    Per-solve parameters: the reference at every instant, the climber samples of every interval
    and a terminal weight matrix ``P`` (scaled error, cost ``w_N e_N' P e_N``; zero for the episode
    problem); the start state is fixed through the bounds of node 0. ``alpha`` (1/s) weights the
    cost at time ``t`` after the start by ``exp(2 alpha t)`` (the prescribed degree of stability;
    0 for the env's own cost).

    ``climber_brake`` (m/s^2, for a task whose climber is a state): a terminal constraint that
    the plan leaves the climber able to stop inside its limits at that deceleration, i.e. its
    stopping point ``l1_N + v_N |v_N| / (2 climber_brake)`` (``|v|`` smoothed by 1e-3 m/s) inside
    the climber bounds. None: no such constraint (the episode problem needs none: the episode ends
    at its last node).

    ``final_angle_bound`` ``(nodes, angle)``: the angles of the last ``nodes`` nodes bounded by
    ``angle`` (rad) as well (``solve_optimal``'s ``success_fraction``: an episode that meets the
    task's success criterion); None: only ``angle_bound``."""

    #: speed (m/s) that smooths ``|v|`` in the stopping-point constraint
    BRAKE_SPEED_SMOOTHING = 1e-3

    def __init__(self, task, steps: int, angle_bound, l_min: float, params=None,
                 ipopt_options: dict | None = None, alpha: float = 0.0, expand: bool = False,
                 climber_brake: float | None = None, final_angle_bound=None):
        import casadi as ca

        from tss_gym.dynamics.casadi_model import CasadiModel

        t_build = time.perf_counter()
        self.task, self.steps = task, int(steps)
        self.cmodel = CasadiModel(task.model, params)
        n, m, N = task.state_dim, task.n_act, self.steps
        self.n, self.m = n, m
        self.scale = np.asarray(task.scale, dtype=float)
        F = self.cmodel.rk4(task.dt, task.substeps)
        ns = 9 * task.substeps
        Z = ca.MX.sym("Z", n, N + 1)  # scaled states
        U = ca.MX.sym("U", m, N)
        REF = ca.MX.sym("REF", n, N + 1)  # reference / scale
        S = ca.MX.sym("S", ns, N)
        P = ca.MX.sym("P", n, n)
        D = ca.DM(self.scale)
        B = np.zeros((task.force_dim, m))
        B[task.force_index, np.arange(m)] = task.force_limits
        X = Z * ca.repmat(D, 1, N + 1)
        Xn = F.map(N, "serial")(X[:, :N], ca.mtimes(ca.DM(B), U), S)
        defect = (Xn - X[:, 1:]) / ca.repmat(D, 1, N)
        E = Z - REF
        Qw, Rw = ca.DM(task.Q), ca.DM(task.R)
        wt = np.exp(2.0 * float(alpha) * task.dt * np.arange(N + 1))
        self.weights = wt
        cs = ca.sum1(E * ca.mtimes(Qw, E)) * ca.DM(wt).T  # (1, N + 1)
        cu = ca.sum1(U * ca.mtimes(Rw, U))  # (1, N)
        k = task.omega0 * task.dt / 2.0
        J = k * (ca.sum2(cs[:, :N]) + ca.sum2(cs[:, 1:]) + ca.sum2(cu * ca.DM(wt[:N] + wt[1:]).T))
        eN = E[:, N]
        J = J + wt[N] * ca.mtimes([eN.T, P, eN])
        w = ca.vertcat(ca.vec(Z), ca.vec(U))
        p = ca.vertcat(ca.vec(REF), ca.vec(S), ca.vec(P))
        self._cost_fn = ca.Function("J", [w, p], [J])
        g = ca.vec(defect)
        self.climber_brake = None
        L = task.params.tether_length
        span = L - 2 * l_min
        climber_lo, climber_hi = l_min + BOUND_MARGIN * span, L - l_min - BOUND_MARGIN * span
        self._glo = np.zeros(int(g.numel()))
        self._ghi = np.zeros(int(g.numel()))
        if climber_brake is not None and task.climber_index is not None:
            climber_brake = float(climber_brake)
            if not (np.isfinite(climber_brake) and climber_brake > 0):
                raise ValueError(f"climber_brake = {climber_brake!r} must lie in (0, inf) m/s^2")
            self.climber_brake = climber_brake
            i, j = task.climber_index
            l_N, v_N = X[i, N], X[j, N]
            stop = l_N + v_N * ca.sqrt(v_N ** 2 + self.BRAKE_SPEED_SMOOTHING ** 2) / (2 * climber_brake)
            g = ca.vertcat(g, stop / self.scale[i])
            self._glo = np.append(self._glo, climber_lo / self.scale[i])
            self._ghi = np.append(self._ghi, climber_hi / self.scale[i])
        nlp = {"x": w, "p": p, "f": J, "g": g}
        opts = {"ipopt": {**IPOPT_OPTIONS, **(ipopt_options or {})}, "print_time": False,
                "expand": expand}
        self.solver = ca.nlpsol("shooting", "ipopt", nlp, opts)
        # bounds on the nodes 1..N (node 0: the start state, set per solve)
        lo = np.full((n, N + 1), -np.inf)
        hi = np.full((n, N + 1), np.inf)
        keep = 1.0 - BOUND_MARGIN
        if angle_bound is not None:
            for i in task.angle_index:
                lo[i, 1:], hi[i, 1:] = -keep * angle_bound / self.scale[i], keep * angle_bound / self.scale[i]
        if final_angle_bound is not None:
            nodes, angle = int(final_angle_bound[0]), float(final_angle_bound[1])
            if not 1 <= nodes <= N or not (np.isfinite(angle) and angle > 0):
                raise ValueError(f"final_angle_bound = {final_angle_bound!r} must be (nodes in "
                                 f"[1, {N}], angle in (0, inf) rad)")
            for i in task.angle_index:
                b = (1.0 - WINDOW_MARGIN) * angle / self.scale[i]
                lo[i, N - nodes + 1:] = np.maximum(lo[i, N - nodes + 1:], -b)
                hi[i, N - nodes + 1:] = np.minimum(hi[i, N - nodes + 1:], b)
        self.final_angle_bound = final_angle_bound
        if task.climber_index is not None:
            i = task.climber_index[0]
            lo[i, 1:], hi[i, 1:] = climber_lo / self.scale[i], climber_hi / self.scale[i]
        self._lo, self._hi = lo, hi
        self.build_time = time.perf_counter() - t_build
        self.n_variables = int(w.numel())
        self.n_constraints = int(g.numel())

    def parameters(self, target, t0: float = 0.0, P=None):
        """The parameter vector of a solve starting at ``t0`` s (``P``: terminal weight)."""
        task, N = self.task, self.steps
        t = t0 + task.dt * np.arange(N + 1)
        ref = np.asarray(task.reference(t, target), dtype=float) / self.scale  # (N + 1, n)
        S = self.cmodel.climber_samples(t[:N], task.dt, task.substeps).reshape(N, -1)
        P = np.zeros((self.n, self.n)) if P is None else np.asarray(P, dtype=float)
        # vec() of CasADi is column-major: columns are the instants
        return np.concatenate([ref.reshape(-1), S.reshape(-1), P.reshape(-1, order="F")])

    def pack(self, states, actions):
        """Decision vector from states (N + 1, n) SI and actions (N, m)."""
        Z = np.asarray(states, dtype=float) / self.scale
        return np.concatenate([Z.reshape(-1), np.asarray(actions, dtype=float).reshape(-1)])

    def unpack(self, w):
        """(states (N + 1, n) SI, actions (N, m)) of a decision vector."""
        N, n = self.steps, self.n
        w = np.asarray(w, dtype=float).reshape(-1)
        return w[:(N + 1) * n].reshape(N + 1, n) * self.scale, w[(N + 1) * n:].reshape(N, self.m)

    def solve_from(self, x0, w0, p, lam=None):
        """IPOPT from the decision vector ``w0`` with node 0 fixed at ``x0`` (SI); returns
        (w, objective, return_status, success, iterations, wall s, multipliers)."""
        N, m = self.steps, self.m
        lo, hi = self._lo.copy(), self._hi.copy()
        lo[:, 0] = hi[:, 0] = np.asarray(x0, dtype=float) / self.scale
        lbx = np.concatenate([lo.reshape(-1, order="F"), -np.ones(N * m)])
        ubx = np.concatenate([hi.reshape(-1, order="F"), np.ones(N * m)])
        w0 = np.clip(np.asarray(w0, dtype=float), lbx, ubx)
        kw = {} if lam is None else {"lam_x0": lam[0], "lam_g0": lam[1]}
        t0 = time.perf_counter()
        sol = self.solver(x0=w0, lbx=lbx, ubx=ubx, lbg=self._glo, ubg=self._ghi, p=p, **kw)
        wall = time.perf_counter() - t0
        st = self.solver.stats()
        return (np.asarray(sol["x"]).reshape(-1), float(sol["f"]), str(st.get("return_status")),
                bool(st.get("success")), int(st.get("iter_count", -1)), wall,
                (np.asarray(sol["lam_x"]).reshape(-1), np.asarray(sol["lam_g"]).reshape(-1)))

    def solve(self, x0, target, guess_states, guess_actions):
        """The episode problem (from t = 0, no terminal cost) from a guess; returns (actions
        (N, m), objective, return_status, success, iterations, wall s)."""
        w, f, rstatus, success, iters, wall, _ = self.solve_from(
            x0, self.pack(guess_states, guess_actions), self.parameters(target))
        return np.clip(self.unpack(w)[1], -1.0, 1.0), f, rstatus, success, iters, wall

    def linearization(self, states, actions, target, t0: float = 0.0):
        """Scaled discrete-time Jacobians along a trajectory: A (N, n, n) = d z_k+1 / d z_k and
        B (N, n, m) = d z_k+1 / d a_k, z = x / scale (the CasADi RK4, exact derivatives)."""
        import casadi as ca
        task, N = self.task, self.steps
        F = self.cmodel.rk4(task.dt, task.substeps)
        if not hasattr(self, "_jac"):
            x = ca.SX.sym("x", self.n)
            Q = ca.SX.sym("Q", task.force_dim)
            sm = ca.SX.sym("s", 9 * task.substeps)
            y = F(x, Q, sm)
            self._jac = ca.Function("rk4_jacobians", [x, Q, sm], [ca.jacobian(y, x), ca.jacobian(y, Q)]).map(N)
        Bf = np.zeros((task.force_dim, self.m))
        Bf[task.force_index, np.arange(self.m)] = task.force_limits
        X = np.asarray(states, dtype=float)[:N]
        Qf = np.asarray(actions, dtype=float) @ Bf.T
        t = t0 + task.dt * np.arange(N)
        S = self.cmodel.climber_samples(t, task.dt, task.substeps).reshape(N, -1)
        Jx, Jq = self._jac(X.T, Qf.T, S.T)
        n, fd = self.n, task.force_dim
        Jx = np.asarray(Jx).reshape(n, N, n).transpose(1, 0, 2)  # horizontal concatenation
        Jq = np.asarray(Jq).reshape(n, N, fd).transpose(1, 0, 2)
        d = self.scale
        A = Jx * d[None, None, :] / d[None, :, None]
        B = (Jq @ Bf) / d[None, :, None]
        return A, B

    def cost_of(self, target, states, actions) -> float:
        """The episode objective at (states (N + 1, n) SI, actions (N, m))."""
        return float(self._cost_fn(self.pack(states, actions), self.parameters(target)))


_NLP_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def success_window(env, success_fraction: float | None):
    """``(nodes, angle)`` of the success criterion scaled by ``success_fraction`` (the last
    ``success_steps`` states' angles at most ``success_fraction * success_angle``), or None for
    ``success_fraction`` None; a ValueError for a task without a success criterion or a
    fraction outside (0, 1]."""
    if success_fraction is None:
        return None
    f = success_fraction
    if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0.0 < f <= 1.0:
        raise ValueError(f"success_fraction = {f!r} must be a real number in (0, 1] or None")
    rules = env.unwrapped.rules
    if rules.success_angle is None:
        raise ValueError(f"success_fraction = {f!r}: {getattr(env.spec, 'id', env)} has no success "
                         "criterion (success_angle None); use None")
    return int(rules.success_steps), float(f) * float(rules.success_angle)


def episode_nlp(env, steps=None, ipopt_options: dict | None = None,
                success_fraction: float | None = None) -> ShootingNLP:
    """The (cached) NLP of this env's task and horizon (``success_fraction``: see
    :func:`success_window`)."""
    u = env.unwrapped
    steps = u.episode_steps if steps is None else int(steps)
    # the env's cost weight exp(2 stability_alpha t), t from the reset (Suppression's default)
    alpha = float(u.task.stability_alpha)
    window = success_window(env, success_fraction)
    key = (steps, u.angle_bound, float(u.params.l_min), alpha,
           tuple(sorted((ipopt_options or {}).items())), window)
    per_task = _NLP_CACHE.setdefault(u.task, {})
    if key not in per_task:
        per_task[key] = ShootingNLP(u.task, steps, u.angle_bound, u.params.l_min,
                                    ipopt_options=ipopt_options, alpha=alpha,
                                    final_angle_bound=window)
    return per_task[key]


def _final_angle(task, states, nodes: int) -> float:
    """The largest |angle| (rad) of the last ``nodes`` states of a replay."""
    S = np.asarray(states, dtype=float)[-nodes:]
    return float(np.max(np.abs(S[:, list(task.angle_index)])))


def _padded(states, actions, steps):
    """A guess of full length from a rollout that may have ended early (last state held, zero
    action)."""
    S = np.asarray(states, dtype=float)
    A = np.asarray(actions, dtype=float)
    if len(A) < steps:
        S = np.concatenate([S, np.repeat(S[-1:], steps + 1 - len(S), axis=0)])
        A = np.concatenate([A, np.zeros((steps - len(A), A.shape[1]))])
    return S, A


def solve_optimal(env, seed=None, state=None, target=None, policies=None, use_ppo: bool = True,
                  ipopt_options: dict | None = None,
                  success_fraction: float | None = None) -> OptimalResult:
    """The optimum of one episode of ``env`` (see the module docstring).

    The start: ``env.reset(seed=seed)`` (the evaluation's held-out start for ``seed``), or the
    exact ``state`` (SI, the env's state vector) and climber ``target`` (m) when given.
    ``policies``: extra ``(label, policy)`` warm-start candidates (SB3 ``predict``).
    ``ipopt_options``: overrides of ``IPOPT_OPTIONS`` for this solve (e.g. ``max_iter``).
    ``success_fraction`` (in (0, 1], tasks with a success criterion): the optimum among the
    episodes that succeed with that margin, the last orbit's angles at most ``success_fraction *
    success_angle`` (the env's own optimum may trade the success criterion for cost); rollouts
    outside that window seed the NLP only when none is inside it, and a result outside it is a
    fallback (``status`` says so).
    """
    u = env.unwrapped
    window = success_window(env, success_fraction)  # checked before any rollout
    if state is None:
        _, info = env.reset(seed=seed)
        x0 = np.array(info["state"], dtype=float)
        target = info.get("target") if target is None else target
        if target is not None and u.task.target_index is not None and target != info.get("target"):
            _, info = _reset(env, x0, target)
    else:
        _, info = env.reset(seed=seed, options={"state": state, **({} if target is None else {"target": target})})
        x0 = np.array(info["state"], dtype=float)
        target = info.get("target")
    steps = u.episode_steps
    cands = [("SDRE", SDREPolicy(env)), ("zero", ZeroPolicy(env))]
    if u.task.stability_alpha > 0:  # the env weights its cost: SDRE of that degree of stability
        cands.append(("SDRE (alpha = stability_alpha)",
                      SDREPolicy(env, alpha=u.task.stability_alpha)))
    if use_ppo:
        ppo = shipped_ppo(env)
        if ppo is not None:
            cands.append(("PPO (shipped)", ppo))
    cands += list(policies or [])
    runs = {}
    for label, pol in cands:
        runs[label] = replay(env, x0, target, policy=pol)

    def inside(run) -> bool:  # the rollout meets the success window (always, without one)
        return window is None or (not run[3] and _final_angle(u.task, run[2], window[0])
                                  <= window[1])
    pool = [lab for lab in runs if inside(runs[lab])] or list(runs)
    best = min(pool, key=lambda lab: runs[lab][0])
    nlp = episode_nlp(env, ipopt_options=ipopt_options, success_fraction=success_fraction)
    build = nlp.build_time
    nlp.build_time = 0.0  # reported once
    gs, ga = _padded(runs[best][2], runs[best][1], steps)
    w, nlp_cost, rstatus, success, iters, wall, _ = nlp.solve_from(
        x0, nlp.pack(gs, ga), nlp.parameters(target))
    Xp, U = nlp.unpack(w)
    U = np.clip(U, -1.0, 1.0)
    # The env's own arithmetic differs from IPOPT's solution by its tolerance; an unstable open
    # loop (the free climber, the eccentric orbit) amplifies that, so the plan is applied with a
    # time-varying LQR correction towards the planned states (the applied actions are returned).
    A, B = nlp.linearization(Xp, U, target)
    law = TrackingLaw(np.asarray(Xp, dtype=float), np.asarray(U, dtype=float),
                      tracking_gains(A, B), np.asarray(nlp.scale, dtype=float))
    cost, acts, states, term, clipped = replay_tracking(env, x0, target, law)
    ok = success or rstatus == "Solved_To_Acceptable_Level"
    met = inside((None, None, states, term))
    better = cost < runs[best][0] or not inside(runs[best])
    if ok and not term and met and better:
        status, fallback = ("optimal" if rstatus == "Solve_Succeeded" else "acceptable"), False
    else:
        why = ("IPOPT " + rstatus) if not ok else (
            "the optimised actions end the episode early" if term else
            "the optimised actions leave the success window" if not met else
            "IPOPT's result is not better")
        status, fallback = f"warm start kept: {why}", True
        cost, acts, states, term = runs[best]
    return OptimalResult(cost=float(cost), actions=np.asarray(acts), states=np.asarray(states),
                         status=status, solver_status=rstatus, solve_time=wall, build_time=build,
                         warm_start=best, candidates={k: float(v[0]) for k, v in runs.items()},
                         nlp_cost=nlp_cost, iterations=iters, terminated=term, fallback=fallback,
                         target=None if target is None else float(target),
                         clipped_corrections=0 if fallback else clipped,
                         tracking=None if fallback else law)
