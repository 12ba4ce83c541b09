"""The env step in one compiled call: RK4 + the step's rules (the envs' fast path).

A step of :class:`~tss_gym.envs.core.TSSEnv` by its numpy rules is dozens of small numpy calls
around the RK4 kernel (action check, forces, termination, cost, observation, info kinematics),
each about a microsecond. The kernels here do all of it in one numba call over the rows of a batch
(:func:`reduced_batch`, :func:`full_batch`; threaded twins split the rows in chunks): the RK4 is
the dynamics package's own compiled integrator (``tss_gym.dynamics._fast._reduced_rows`` /
``_full_rows``, the same generated equations and arithmetic as ``rk4_step``), and the rules are
those of :class:`~tss_gym.envs.core.TaskSpec` and :class:`~tss_gym.envs.core.TSSEnv` for one
state. The single env is a one-row batch (:func:`fused_reduced`, :func:`fused_full`); the vector
env passes its rows. ``TSSEnv._step_reference`` and ``TSSVectorEnv._advance_reference`` keep the
numpy route; ``tests/envs/test_fused_step.py`` checks that both give the same observations,
rewards, terminations and info (to rounding) on every registered ID, failures and ends included.

Used when numba is enabled (``TSS_GYM_NUMBA`` not ``0``) for the circular-orbit models and the
full model with a free climber (every registered task); anything else takes the numpy route.
"""
from __future__ import annotations

import math

import numpy as np

from ..dynamics import _fast
from ..dynamics.kinematics import kinematics_pars

if _fast.ENABLED:
    import numba

    _reduced_rows, _full_rows, _kinematics = _fast._reduced_rows, _fast._full_rows, _fast.kinematics

    _njit = numba.njit(cache=_fast.CACHE, error_model="numpy")

    @_njit
    def _actions_forces(A, force_index, limits, AC, F):
        """Clip the actions A (N, n_act) into AC and set the forces F (N, force_dim); returns
        the index of the first row with a non-finite action, or -1."""
        N, n_act = A.shape
        for i in range(N):
            for j in range(n_act):
                if not np.isfinite(A[i, j]):
                    return i
                AC[i, j] = min(max(A[i, j], -1.0), 1.0)
            for j in range(F.shape[1]):
                F[i, j] = 0.0
            for j in range(n_act):
                F[i, force_index[j]] = limits[j] * AC[i, j]
        return -1

    @_njit
    def _rules(ints, floats, obs_index, vecs, Q, R, X0, X1, i, t0, cs0, steps, target, l1_obs,
               l1d_obs, AC, OBS, e):
        """Failure check, termination, costs and observation of row ``i``'s step from ``X0[i]``
        to ``X1[i]`` (TSSEnv._termination_code, TaskSpec.state_cost/action_cost,
        TSSEnv._step_costs and TaskSpec.encode for one state; ``e``: workspace (n,)). Returns
        ``(code, failed, cs1, cost_state, cost_action, penalty)``; ``OBS[i]`` is not set when
        the step failed."""
        climber_state = ints[4]
        i_angle, j_angle, i_l1, i_l1d = ints[5], ints[6], ints[7], ints[8]
        prescribed_obs, target_obs, nu_index, target_index = ints[9], ints[10], ints[11], ints[12]
        dt, omega0, angle_bound = floats[0], floats[2], floats[3]
        l_min, L, c_bound, episode_steps = floats[4], floats[5], floats[6], floats[7]
        duration, time_horizon, climber_scale = floats[9], floats[10], floats[11]
        n = X0.shape[1]
        failed = False
        for k in range(n):
            if not np.isfinite(X1[i, k]):
                failed = True
        if i_l1 >= 0 and (X1[i, i_l1] <= 0.0 or X1[i, i_l1] >= L):
            failed = True
        XE = X0 if failed else X1
        code = 0
        if not (abs(XE[i, i_angle]) <= angle_bound and abs(XE[i, j_angle]) <= angle_bound):
            code = 2
        if climber_state and not (l_min <= XE[i, i_l1] <= L - l_min):
            code = 1
        if failed:
            code = 3
            if climber_state:
                ahead = X0[i, i_l1] + dt * X0[i, i_l1d]
                if not (l_min <= ahead <= L - l_min):
                    code = 1
        n_act = AC.shape[1]
        ca = 0.0
        for k in range(n_act):
            s = 0.0
            for j in range(n_act):
                s += AC[i, j] * R[j, k]
            ca += s * AC[i, k]
        t1 = t0 + dt
        cs1 = cs0
        if not failed:
            cs1 = 0.0
            for k in range(n):
                ref = vecs[1, k]
                if k == target_index and not np.isnan(target):
                    ref = target
                if k == nu_index:
                    ref = omega0 * t1
                e[k] = (X1[i, k] - ref) / vecs[0, k]
            for k in range(n):
                s = 0.0
                for j in range(n):
                    s += e[j] * Q[j, k]
                cs1 += s * e[k]
        kk = omega0 * dt / 2.0
        ended = code != 0
        cs_end = c_bound - ca if ended else cs1
        left = max(episode_steps - steps, 0.0)
        cost_state = kk * (cs0 + cs_end)
        cost_action = 2.0 * kk * ca
        penalty = left * 2.0 * kk * c_bound if ended else 0.0
        if not failed:
            m = obs_index.shape[0]
            n_obs = OBS.shape[1]
            for k in range(n_obs):
                if k < m:
                    v = (X1[i, obs_index[k]] - vecs[3, k]) / vecs[4, k]
                elif prescribed_obs and k == m:
                    v = 2.0 * l1_obs / L - 1.0
                elif prescribed_obs and k == m + 1:
                    v = l1d_obs / (omega0 * climber_scale)
                elif prescribed_obs and k == m + 2:
                    v = min(max(t1 / duration, 0.0), 1.0)
                elif prescribed_obs and k == m + 3:
                    v = t1 / time_horizon
                else:  # the target (the last feature)
                    v = 2.0 * target / L - 1.0 if target_obs else 0.0
                if np.isnan(v):
                    v = 0.0
                OBS[i, k] = np.float32(min(max(v, vecs[5, k]), vecs[6, k]))
        return code, failed, cs1, cost_state, cost_action, penalty

    @_njit
    def _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                     X1, OBS, CODE, FAILED, OUT):
        """:func:`_rules` on every row (CLIM1: (l1, l1_dot) at the step's end, 1 shared row or N)."""
        e = np.empty(X0.shape[1])
        cs = 1 if CLIM1.shape[0] > 1 else 0
        for i in range(X0.shape[0]):
            r = _rules(ints, floats, obs_index, vecs, Q, R, X0, X1, i, T0[i], CS0[i], STEPS[i],
                       TARGET[i], CLIM1[i * cs, 0], CLIM1[i * cs, 1], AC, OBS, e)
            CODE[i], FAILED[i] = r[0], r[1]
            OUT[i, 0], OUT[i, 1], OUT[i, 2], OUT[i, 3] = r[2], r[3], r[4], r[5]

    @_njit
    def reduced_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof,
                      X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN, want_kin, CODE,
                      FAILED, OUT):
        """The step of every row of the circular-orbit model: states X0 (N, n) at times T0 (N,)
        under actions A (N, n_act), with the constants packed by :class:`FusedStep`; ``prof``
        (1 or N, substeps, 3, 3) the climber samples, CLIM1 (1 or N, 2) the climber at the step's
        end. Writes X1, the forces F, the observations OBS (float32), and, if ``want_kin``, KIN
        (N, 2, 3, 2: inertial positions then velocities of A, B, D); CODE -1 (every row) for a
        non-finite action, else 0 (running) or ``1 + TERMINATION_REASONS.index(reason)``;
        FAILED; OUT (N, 4) = (cs1, cost_state, cost_action, penalty). A failed row's OBS and
        KIN are not set. The RK4 is the dynamics package's (``_fast._reduced_rows``)."""
        N = X0.shape[0]
        AC = np.empty(A.shape)
        if _actions_forces(A, force_index, vecs[2], AC, F) >= 0:
            CODE[:] = -1
            return
        _reduced_rows(ints[1], X0, F, prof, floats[1], ints[2], ints[3], pars, 0, N, X1)
        _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                     X1, OBS, CODE, FAILED, OUT)
        if want_kin:  # each row's reduced state in the full 10-coordinate form
            fs = np.empty(10)
            omega0 = floats[2]
            cs = 1 if CLIM1.shape[0] > 1 else 0
            for i in range(N):
                if FAILED[i]:
                    continue
                l1, l1d = CLIM1[i * cs, 0], CLIM1[i * cs, 1]
                if ints[4]:
                    l1, l1d = X1[i, ints[7]], X1[i, ints[8]]
                fs[0], fs[1], fs[2], fs[3], fs[4] = (floats[8], omega0 * (T0[i] + floats[0]),
                                                     X1[i, 0], X1[i, 1], l1)
                fs[5], fs[6], fs[7], fs[8], fs[9] = 0.0, omega0, X1[i, 2], X1[i, 3], l1d
                _kinematics(ints[1], fs, kin_pars, KIN[i])

    @_njit
    def full_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof,
                   X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN, want_kin, CODE,
                   FAILED, OUT):
        """:func:`reduced_batch` for the full model (free climber; ``_fast._full_rows``)."""
        N = X0.shape[0]
        AC = np.empty(A.shape)
        if _actions_forces(A, force_index, vecs[2], AC, F) >= 0:
            CODE[:] = -1
            return
        _full_rows(ints[1], X0, F, prof, floats[1], ints[2], ints[3], pars, 0, N, X1)
        _finish_rows(ints, floats, obs_index, vecs, Q, R, X0, T0, CS0, STEPS, TARGET, CLIM1, AC,
                     X1, OBS, CODE, FAILED, OUT)
        if want_kin:
            for i in range(N):
                if not FAILED[i]:
                    _kinematics(ints[1], X1[i], kin_pars, KIN[i])

    @_njit
    def _one_row(x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
        """One state's arguments as the one-row arrays of the batch kernels (views where they
        are outputs), then CODE, FAILED, OUT."""
        n = x0.shape[0]
        T0, CS0, ST, TG = np.empty(1), np.empty(1), np.empty(1), np.empty(1)
        T0[0], CS0[0], ST[0], TG[0] = t0, cs0, steps, target
        return (x0.reshape((1, n)), T0, CS0, ST, TG, clim1.reshape((1, 2)),
                action.reshape((1, action.shape[0])), x1.reshape((1, n)),
                forces.reshape((1, forces.shape[0])), obs.reshape((1, obs.shape[0])),
                kin.reshape((1, 2, 3, 2)), np.empty(1, np.int64), np.empty(1, np.bool_),
                np.empty((1, 4)))

    @_njit
    def fused_reduced(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, x0,
                      t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
        """The single env's step of the circular-orbit model (:func:`reduced_batch` on one row);
        returns ``(code, failed, cs1, cost_state, cost_action, penalty)``."""
        X0, T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, CODE, FAILED, OUT = _one_row(
            x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin)
        reduced_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, X0,
                      T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, True, CODE, FAILED, OUT)
        if CODE[0] < 0:
            return -1, False, cs0, 0.0, 0.0, 0.0
        return CODE[0], FAILED[0], OUT[0, 0], OUT[0, 1], OUT[0, 2], OUT[0, 3]

    @_njit
    def fused_full(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, x0,
                   t0, cs0, steps, target, clim1, action, x1, forces, obs, kin):
        """The single env's step of the full model (:func:`full_batch` on one row)."""
        X0, T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, CODE, FAILED, OUT = _one_row(
            x0, t0, cs0, steps, target, clim1, action, x1, forces, obs, kin)
        full_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars, prof, X0,
                   T0, CS0, ST, TG, C1, A, X1, F, OBS, KIN, True, CODE, FAILED, OUT)
        if CODE[0] < 0:
            return -1, False, cs0, 0.0, 0.0, 0.0
        return CODE[0], FAILED[0], OUT[0, 0], OUT[0, 1], OUT[0, 2], OUT[0, 3]

    _pnjit = numba.njit(cache=_fast.CACHE, error_model="numpy", parallel=True)

    @_njit
    def _chunk(a, lo, hi):
        """Rows lo:hi of a per-row array, or the array itself when it has one shared row."""
        return a[lo:hi] if a.shape[0] > 1 else a

    @_pnjit
    def reduced_batch_threaded(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars,
                               prof, X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN,
                               want_kin, CODE, FAILED, OUT, n_chunks):
        """:func:`reduced_batch` in ``n_chunks`` chunks of rows on numba's threads."""
        N = X0.shape[0]
        size = (N + n_chunks - 1) // n_chunks
        for c in numba.prange(n_chunks):
            lo, hi = c * size, min(N, (c + 1) * size)
            if lo < hi:
                reduced_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars,
                              _chunk(prof, lo, hi), X0[lo:hi], T0[lo:hi], CS0[lo:hi],
                              STEPS[lo:hi], TARGET[lo:hi], _chunk(CLIM1, lo, hi), A[lo:hi],
                              X1[lo:hi], F[lo:hi], OBS[lo:hi], _chunk(KIN, lo, hi), want_kin,
                              CODE[lo:hi], FAILED[lo:hi], OUT[lo:hi])

    @_pnjit
    def full_batch_threaded(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars,
                            prof, X0, T0, CS0, STEPS, TARGET, CLIM1, A, X1, F, OBS, KIN,
                            want_kin, CODE, FAILED, OUT, n_chunks):
        """:func:`full_batch` in ``n_chunks`` chunks of rows on numba's threads."""
        N = X0.shape[0]
        size = (N + n_chunks - 1) // n_chunks
        for c in numba.prange(n_chunks):
            lo, hi = c * size, min(N, (c + 1) * size)
            if lo < hi:
                full_batch(ints, floats, force_index, obs_index, vecs, Q, R, pars, kin_pars,
                           _chunk(prof, lo, hi), X0[lo:hi], T0[lo:hi], CS0[lo:hi],
                           STEPS[lo:hi], TARGET[lo:hi], _chunk(CLIM1, lo, hi), A[lo:hi],
                           X1[lo:hi], F[lo:hi], OBS[lo:hi], _chunk(KIN, lo, hi), want_kin,
                           CODE[lo:hi], FAILED[lo:hi], OUT[lo:hi])

    #: (full model?, threaded?) -> the batched kernel
    BATCH = {(False, False): reduced_batch, (False, True): reduced_batch_threaded,
             (True, False): full_batch, (True, True): full_batch_threaded}


def supports(model) -> bool:
    """Whether :class:`FusedStep` covers this model (numba enabled; circular-orbit models, and
    the full model with a free climber)."""
    if not _fast.ENABLED:
        return False
    kind = type(model).__name__
    return kind == "CircularModel" or (kind == "FullModel" and model.climber is None)


class FusedStep:
    """The packed constants of one env's task for :func:`fused_reduced` / :func:`fused_full`, and the call.

    Built once per env (the task's arrays do not change after construction; the climber target
    of an episode is passed at each call)."""

    def __init__(self, env):
        from .core import CLIMBER_SCALE  # core imports this module lazily

        task, model, p = env.task, env.model, env.params
        self.task, self.model = task, model
        full = type(model).__name__ == "FullModel"
        climber_state = task.climber_index is not None
        i_l1, i_l1d = task.climber_index if climber_state else (-1, -1)
        if full:
            flag = 0  # free climber (supports() excludes a prescribed one)
        else:
            flag = int(model.climber == "free")
        nu_index = -1 if task.nu_index is None else task.nu_index
        target_index = -1 if task.target_index is None else task.target_index
        terms = (_fast.FULL_TERMS if full else _fast.REDUCED_TERMS)[model.formulation]
        self.ints = np.array([int(full), terms, task.substeps, flag,
                              int(climber_state), task.angle_index[0], task.angle_index[1], i_l1,
                              i_l1d, int(task.time_horizon is not None),
                              int(task.target_index is not None), nu_index, target_index],
                             dtype=np.int64)
        bound = math.inf if env.angle_bound is None else env.angle_bound
        duration = model.profile.duration if getattr(model, "profile", None) is not None else 1.0
        self.floats = np.array([task.dt, task.dt / task.substeps, task.omega0, bound, p.l_min,
                                p.tether_length, env._c_bound, float(env.episode_steps),
                                p.orbit_radius, duration, task.time_horizon or 1.0, CLIMBER_SCALE])
        n, k = task.state_dim, task.obs_dim
        width = max(n, k)
        vecs = np.zeros((7, width))
        vecs[0, :n], vecs[1, :n] = task.scale, task._ref0
        vecs[2, :task.n_act] = task.force_limits
        m = len(task.obs_index)
        vecs[3, :m], vecs[4, :m] = task.obs_offset, task.obs_scale
        vecs[5, :k] = task.obs_low.astype(float)
        vecs[6, :k] = task.obs_high.astype(float)
        self.vecs = vecs
        self.force_index = np.ascontiguousarray(task.force_index, dtype=np.int64)
        self.obs_index = np.ascontiguousarray(task.obs_index, dtype=np.int64)
        self.Q = np.ascontiguousarray(task.Q, dtype=float)
        self.R = np.ascontiguousarray(task.R, dtype=float)
        self.pars = model._kernel_pars
        self.kin_pars = kinematics_pars(p)
        self._kernel = fused_full if full else fused_reduced
        self.prescribed = not full and model.climber == "prescribed"
        self.fixed = not full and model.climber == "fixed"
        # climber samples and end-of-step (l1, l1_dot) of a fixed or a free climber (unused)
        self._constant_prof = np.zeros((1, task.substeps, 3, 3))
        self._constant_clim = np.zeros(2)
        if self.fixed:
            self._constant_prof[..., 0] = self._constant_clim[0] = model.l1_fixed
        self._full = full
        self._kin_placeholder = None

    def batch(self, t0, x0, cs0, steps, target, actions, want_kin: bool, threaded: bool = False):
        """The step of a batch of copies (the vector env): ``t0`` (N,), ``x0`` (N, n), ``cs0``
        (N,), ``steps`` (N,) after the step, ``target`` (N,) or None, ``actions`` (N, n_act).
        Returns ``(code, failed, costs, x1, forces, obs, kin)``: ``costs`` (N, 4) = (cs1,
        cost_state, cost_action, penalty); ``kin`` (N, 2, 3, 2) if ``want_kin``."""
        task, N = self.task, x0.shape[0]
        if self.prescribed and not (t0 == t0[0]).all():  # copies at different times
            u, inv = np.unique(t0, return_inverse=True)
            samples = [self.model._samples_at(float(v), task.dt, task.substeps) for v in u]
            prof = samples[0] if len(u) == 1 else np.concatenate(samples)[inv]
            t1 = u + task.dt
            pos, vel, _ = self.model.profile(t1)
            clim1 = np.stack([pos, vel], axis=-1)
            if len(u) > 1:
                clim1 = clim1[inv]
        else:  # in lockstep (or no profile): one set of samples
            prof, clim1 = self._climber_inputs(float(t0[0]))
            clim1 = clim1[None]
        x1 = np.empty_like(x0)
        forces = np.empty((N, task.force_dim))
        obs = np.empty((N, task.obs_dim), dtype=np.float32)
        kin = np.empty((N, 2, 3, 2)) if want_kin else self._no_kin(N)
        code = np.empty(N, dtype=np.int64)
        failed = np.empty(N, dtype=bool)
        costs = np.empty((N, 4))
        tg = np.full(N, math.nan) if target is None else target
        args = (self.ints, self.floats, self.force_index, self.obs_index, self.vecs, self.Q,
                self.R, self.pars, self.kin_pars, prof, x0, t0, cs0, steps.astype(float), tg,
                clim1, actions, x1, forces, obs, kin, want_kin, code, failed, costs)
        if threaded:
            BATCH[self._full, True](*args, numba.get_num_threads())
        else:
            BATCH[self._full, False](*args)
        return code, failed, costs, x1, forces, obs, kin

    def _climber_inputs(self, t0: float):
        """Climber samples (1, substeps, 3, 3) of a step from ``t0`` and (l1, l1_dot) at its end."""
        if not self.prescribed:
            return self._constant_prof, self._constant_clim
        task = self.task
        return (self.model._samples_at(t0, task.dt, task.substeps),
                np.array(self.model.profile(t0 + task.dt)[:2]))

    def _no_kin(self, N):
        """A (N, 2, 3, 2) placeholder the kernels do not write (no kinematics wanted)."""
        if self._kin_placeholder is None or len(self._kin_placeholder) != N:
            self._kin_placeholder = np.empty((N, 2, 3, 2))
        return self._kin_placeholder

    def __call__(self, x0, t0, cs0, steps, target, action):
        """``(code, failed, cs1, cost_state, cost_action, penalty, x1, forces, obs, kin)``."""
        task = self.task
        prof, clim1 = self._climber_inputs(t0)
        x1 = np.empty(task.state_dim)
        forces = np.empty(task.force_dim)
        obs = np.empty(task.obs_dim, dtype=np.float32)
        kin = np.empty((2, 3, 2))
        res = self._kernel(self.ints, self.floats, self.force_index, self.obs_index, self.vecs,
                         self.Q, self.R, self.pars, self.kin_pars, prof, x0, t0, cs0,
                         float(steps), math.nan if target is None else target, clim1, action,
                         x1, forces, obs, kin)
        return res + (x1, forces, obs, kin)
