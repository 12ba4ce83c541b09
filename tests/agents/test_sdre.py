"""The SDRE baseline: exact factorization, Riccati accuracy, degree of stability, policy on every ID.

Consistent units: every matrix here is in the task's scaled units (time tau = omega0 t), so a
degree of stability alpha in 1/s is alpha / omega0 for the eigenvalues tested.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import tss_gym
from agents import SDREPolicy
from agents.control.sdre import riccati
from agents.control.sdre.controller import SDREController, pbh_detectable, pbh_stabilizable

W = tss_gym.TSSParams().orbit_rate
IDS = sorted(tss_gym.ENV_IDS)
SAMPLE_IDS = ["tss_gym/Libration-A-v0", "tss_gym/Libration-C-v0", "tss_gym/ClimberTransit-A-v0",
              "tss_gym/ClimberTransfer-C-v0", "tss_gym/FullOrbit-A-v0"]


def sampled_states(env_id, n=6, seed=0):
    """Start states the env itself samples (random angles and rates), with their times/targets."""
    env = gym.make(env_id)
    task = env.unwrapped.task
    xs, targets = [], []
    for i in range(n):
        env.reset(seed=seed + i)
        xs.append(env.unwrapped._x.copy())
        targets.append(task.target)
    t = np.linspace(0.0, 3000.0, n)  # mid-profile times where the climber moves
    x = np.array(xs)
    if hasattr(task.model, "constrain"):
        x = np.array([task.model.constrain(ti, xi) for ti, xi in zip(t, x)])
    target = None if targets[0] is None else np.array(targets)
    return task, t, x, target


@pytest.mark.parametrize("env_id", SAMPLE_IDS)
@pytest.mark.parametrize("compiled_sdc", [True, False])
def test_sdc_exact(env_id, compiled_sdc):
    """A(x) (x - x_ref) == f(x) - f(x_ref) to rounding, f being the env's model.derivative."""
    task, t, x, target = sampled_states(env_id)
    ctrl = SDREController(task, alpha=0.0, compiled_sdc=compiled_sdc)
    fac = ctrl.factorize(t, x, target)
    # f(x) - f(x_ref) from the model directly (the same equations the env integrates)
    xr = np.broadcast_to(task.reference(t, target), x.shape).copy()
    xr[:, ctrl.O] = x[:, ctrl.O]
    S = ctrl.S
    fx = np.array([task.model.derivative(ti, xi) for ti, xi in zip(t, x)])[:, S]
    fr = np.array([task.model.derivative(ti, xi) for ti, xi in zip(t, xr)])[:, S]
    df = (fx - fr) / (task.scale[S] * task.omega0)
    fscale = np.abs(fx / (task.scale[S] * task.omega0)).max()
    Ae = np.einsum("nij,nj->ni", fac.A, fac.e)
    assert np.abs(fac.e).max() > 0.1  # a real displacement, not a trivial one
    # rounding: the subtraction f(x) - f(x_ref) loses ~eps |f|; allow a few hundred eps
    assert np.abs(Ae - df).max() <= 1e-13 * max(fscale, 1.0) * 100
    np.testing.assert_array_equal(fac.e, (x - xr)[:, S] / task.scale[S])


def test_sdc_tends_to_jacobian_and_b_is_df_dq():
    task, t, x, _ = sampled_states("tss_gym/Libration-C-v0", n=1)
    ctrl = SDREController(task)
    x_small = np.zeros((1, 4))
    x_small[0, 0] = 1e-6
    A = ctrl.factorize(np.zeros(1), x_small).A[0]
    # independent Jacobian at the reference by a different (forward, larger) difference
    J = np.zeros((4, 4))
    f0 = task.model.derivative(0.0, np.zeros(4))
    for i in range(4):
        d = np.zeros(4)
        d[i] = 1e-4 * task.scale[i]
        J[:, i] = (task.model.derivative(0.0, d) - f0) / 1e-4 / task.scale / task.omega0
    assert np.abs(A - J).max() <= 1e-3 * np.abs(J).max()
    fac = ctrl.factorize(np.zeros(1), x)
    Qf = task.forces(np.array([0.3, -0.7]))
    dB = (task.model.derivative(0.0, x[0], Qf) - task.model.derivative(0.0, x[0])) / (task.scale * task.omega0)
    np.testing.assert_allclose(fac.B[0] @ np.array([0.3, -0.7]), dB, rtol=1e-9, atol=1e-12 * np.abs(dB).max())


@pytest.mark.parametrize("env_id", SAMPLE_IDS)
@pytest.mark.parametrize("alpha_w", [0.0, 0.1, 0.5])
def test_closed_loop_degree_of_stability(env_id, alpha_w):
    """Frozen closed loop A(x) - B(x)K(x): every eigenvalue has real part < -alpha."""
    task, t, x, target = sampled_states(env_id)
    ctrl = SDREController(task, alpha=alpha_w * W, check="pbh")
    a, info, fac = ctrl.decide(t, x, target, return_info=True)
    assert info.solved.all() and info.stabilizable.all()
    ev = np.linalg.eigvals(fac.A - fac.B @ info.gains)
    assert np.all(ev.real < -alpha_w * W / task.omega0)
    assert np.all(np.abs(a) <= 1.0) and np.all(np.isfinite(a))
    # Riccati residual small relative to ||Q||: the floor is ~eps ||A|| ||P|| / ||Q||
    bound = 1e-6 if alpha_w <= 0.1 else 1e-4
    assert np.all(info.residual < bound)
    # an independent evaluation (numpy) is below the bound too (the reported value's agreement
    # off the rounding floor is tests/agents/test_riccati.py::test_reported_residual)
    res = riccati.riccati_residual(fac.A + ctrl.alpha_s * np.eye(ctrl.m), fac.B, ctrl.Q, ctrl.R, info.P)
    assert np.all(res < bound)


@pytest.mark.parametrize("feedforward", ["optimal", "cancel"])
def test_fused_path_equals_separate_path(feedforward):
    """The one-call compiled path (its own Riccati solve, KKT steady state, least squares) gives
    the separate path's actions and P (numpy feedforward, solve_care)."""
    from agents.control.sdre import _sdc_fast
    if not _sdc_fast.ENABLED:
        pytest.skip("no compiled path (numba missing or TSS_GYM_NUMBA=0)")
    for env_id in ("tss_gym/Libration-C-v0", "tss_gym/ClimberTransit-A-v0", "tss_gym/ClimberTransfer-A-v0"):
        task, t, x, target = sampled_states(env_id)
        fused = SDREController(task, alpha=0.05 * W, feedforward=feedforward)
        sep = SDREController(task, alpha=0.05 * W, fused=False, feedforward=feedforward)
        assert fused._fused and not sep._fused
        for _ in range(2):  # cold, then warm-started
            a1, i1, f1 = fused.decide(t, x, target, return_info=True)
            a0, i0, f0 = sep.decide(t, x, target, return_info=True)
            np.testing.assert_allclose(a1, a0, rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(i1.P, i0.P, rtol=1e-8, atol=1e-8 * np.abs(i0.P).max())


def test_decision_does_not_depend_on_history():
    """The same state gives the same action (bit for bit) whatever was decided before: the
    Riccati solve starts from scratch, the warm start only feeds its fallback."""
    task, t, x, target = sampled_states("tss_gym/ClimberTransfer-C-v0", n=4)
    fresh = SDREController(task, alpha=0.05 * W)
    used = SDREController(task, alpha=0.05 * W)
    for k in range(3):  # some other decisions first
        used.decide(t[::-1] + 100.0 * k, x[::-1], target[::-1])
    a0, i0, _ = fresh.decide(t, x, target, return_info=True)
    a1, i1, _ = used.decide(t, x, target, return_info=True)
    assert i0.solved.all()
    np.testing.assert_array_equal(a0, a1)
    np.testing.assert_array_equal(i0.P, i1.P)


def test_compiled_least_squares_is_pinv():
    from agents.control.sdre import _sdc_fast
    if not _sdc_fast.ENABLED:
        pytest.skip("no compiled path")
    rng = np.random.default_rng(2)
    for B in (rng.normal(size=(6, 3)), rng.normal(size=(4, 2)),
              np.outer(rng.normal(size=4), [1.0, 2.0])):  # the last one rank deficient
        d = rng.normal(size=B.shape[0])
        out = np.empty(B.shape[1])
        _sdc_fast._least_squares(B, d, out)
        np.testing.assert_allclose(out, np.linalg.pinv(B) @ d, rtol=1e-10, atol=1e-12)


def test_fast_solver_agrees_with_scipy_and_numpy_path():
    task, t, x, target = sampled_states("tss_gym/Libration-A-v0", n=8)
    ctrl = SDREController(task, alpha=0.05 * W)
    fac = ctrl.factorize(t, x)
    A = fac.A + ctrl.alpha_s * np.eye(4)
    Pref = riccati.care_scipy(A, fac.B, np.broadcast_to(ctrl.Q, A.shape), np.broadcast_to(ctrl.R, (8, 2, 2)))
    for compiled in (True, False):
        # warm start from the reference solution (not the answer), and cold (scipy + polish)
        for P0 in (np.broadcast_to(ctrl.P_ref, A.shape), None):
            P, info = riccati.solve_care(A, fac.B, ctrl.Q, ctrl.R, P0, compiled=compiled)
            assert info.ok.all()
            assert np.abs(P - Pref).max() <= 1e-7 * np.abs(Pref).max()
    # random well-posed problems, warm-started from a perturbed answer
    rng = np.random.default_rng(1)
    A = rng.normal(size=(20, 5, 5))
    B = rng.normal(size=(20, 5, 2))
    Q = np.eye(5)
    R = np.diag([1.0, 2.0])
    Ps = riccati.care_scipy(A, B, np.broadcast_to(Q, A.shape), np.broadcast_to(R, (20, 2, 2)))
    P, info = riccati.solve_care(A, B, Q, R, Ps * 1.3)
    assert info.ok.all() and np.all(info.residual < 1e-8)
    assert np.abs(P - Ps).max() <= 1e-7 * np.abs(Ps).max()
    # a bad warm start (not stabilizing) still ends at the stabilizing solution
    P, info = riccati.solve_care(A, B, Q, R, np.zeros_like(Ps))
    assert info.ok.all() and np.abs(P - Ps).max() <= 1e-7 * np.abs(Ps).max()


def test_unstabilizable_detected():
    A = np.array([[[1.0, 0.0], [0.0, -1.0]]])
    B = np.array([[[0.0], [1.0]]])  # the unstable mode is not actuated
    assert not pbh_stabilizable(A, B)[0]
    assert pbh_stabilizable(np.array([[[-1.0, 0.0], [0.0, -1.0]]]), B)[0]
    assert pbh_detectable(A, np.array([[[1.0, 0.0]]]))[0]
    P, info = riccati.solve_care(A, B, np.eye(2), np.eye(1))
    assert not info.ok[0] and np.isnan(P).all()


def test_fallback_when_no_solution(monkeypatch):
    """If the Riccati solve fails at a state, the previous gain of that slot is used (the
    separate path; the fused compiled path hands any uncertified batch to it)."""
    task, t, x, target = sampled_states("tss_gym/Libration-A-v0", n=2)
    ctrl = SDREController(task, alpha=0.05 * W, fused=False)
    a0, info0, _ = ctrl.decide(t, x, return_info=True)
    import agents.control.sdre.controller as sdre_mod

    def failing(A, B, Q, R, P0=None, **kw):
        N = A.shape[0]
        return np.full(A.shape, np.nan), riccati.RiccatiInfo(ok=np.zeros(N, bool), residual=np.full(N, np.inf))

    monkeypatch.setattr(sdre_mod, "solve_care", failing)
    a1, info1, _ = ctrl.decide(t, x, return_info=True)
    assert not info1.solved.any()
    assert set(info1.fallback) <= {"previous", "reference", "zero"}
    assert np.all(np.isfinite(a1))
    if (info1.fallback == "previous").all():
        np.testing.assert_allclose(a1, a0, rtol=1e-12, atol=1e-12)


def test_alpha_settles_faster_peaks_higher_zero_torque_does_not_settle():
    """The paper's claim on the same initial state, in the unsaturated regime (0.1 deg)."""
    from studies.sdre_cases import metrics, run_formulation
    th0 = (0.1, -0.1)
    res = run_formulation("C", 2.0, [("a0", 0.0, 1.0, 1.0, th0), ("a2", 0.2, 1.0, 1.0, th0)])
    m = {r["label"]: r for r in metrics(res)}
    assert m["a2"]["settle_orbits"] < m["a0"]["settle_orbits"]
    assert m["a2"]["peak"] > m["a0"]["peak"]
    assert m["a2"]["peak"] < 1.0  # not saturated: a genuine comparison
    assert math.isnan(m["zero torque"]["settle_orbits"])  # zero torque: not within 2 orbits


@pytest.mark.parametrize("env_id", IDS)
def test_policy_full_episode_every_id(env_id):
    env = gym.make(env_id, episode_steps=12)
    policy = SDREPolicy(env, alpha=0.05 * W)
    obs, _ = env.reset(seed=3)
    steps, done, start = 0, False, True
    while not done:
        action, state = policy.predict(obs, episode_start=np.array([start]))
        start = False
        assert action.shape == env.action_space.shape and env.action_space.contains(action)
        obs, reward, term, trunc, info = env.step(action)
        assert np.isfinite(reward)
        steps += 1
        done = term or trunc
    assert steps == 12 and info["termination"] is None
    # batched observations give the same actions as one at a time; unwrapped env works too
    obs_batch = np.stack([env.reset(seed=s)[0] for s in range(3)])
    pol2 = SDREPolicy(env.unwrapped, alpha=0.05 * W)
    a_batch, _ = pol2.predict(obs_batch)
    a_single = np.stack([SDREPolicy(env, alpha=0.05 * W).predict(o)[0] for o in obs_batch])
    assert a_batch.shape == (3,) + env.action_space.shape
    np.testing.assert_allclose(a_batch, a_single, atol=1e-5)
    env.close()


def test_bad_arguments():
    env = gym.make("tss_gym/Libration-A-v0")
    with pytest.raises(ValueError, match="alpha"):
        SDREPolicy(env, alpha=-1.0)
    with pytest.raises(ValueError, match="observation"):
        SDREPolicy(env).predict(np.zeros(7))
    with pytest.raises(ValueError, match="R"):
        SDREPolicy(env, R=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="nothing to regulate"):
        SDREPolicy(env, Q=np.zeros((4, 4)))


def test_scipy_on_the_scaled_problem_meets_alpha():
    """Cross-check with scipy alone: in the scaled units its solution also places the frozen
    closed loop left of -alpha (the SDC, not the solver, defines the loop)."""
    task, t, x, _ = sampled_states("tss_gym/Libration-A-v0", n=1)
    ctrl = SDREController(task, alpha=0.2 * W)
    fac = ctrl.factorize(t, x)
    P = scipy.linalg.solve_continuous_are(fac.A[0] + ctrl.alpha_s * np.eye(4), fac.B[0], ctrl.Q, ctrl.R)
    K = fac.B[0].T @ P
    assert np.all(np.linalg.eigvals(fac.A[0] - fac.B[0] @ K).real < -ctrl.alpha_s)


def test_drift_feedforward_steady_state():
    """Where the climber moves, the drift d != 0; the 'optimal' feedforward's (e*, a*) satisfy
    A e* + B a* + d = 0 and are stationary for e'Qe + a'Ra on that plane; 'cancel' removes the
    part of d in the range of B."""
    task, t, x, target = sampled_states("tss_gym/ClimberTransfer-A-v0", n=4)
    ctrl = SDREController(task)
    fac = ctrl.factorize(t, x, target)
    assert np.abs(fac.d).max() > 1e-3
    e_st, a_st = ctrl._steady_state(fac.A, fac.B, fac.d)
    used = np.abs(e_st).max(axis=1) > 0
    assert used.any()
    for i in np.nonzero(used)[0]:
        A, B, d = fac.A[i], fac.B[i], fac.d[i]
        np.testing.assert_allclose(A @ e_st[i] + B @ a_st[i], -d, atol=1e-9 * (1 + np.abs(d).max()))
        # stationarity: (Q e*, R a*) lies in the row space of [A B] (the constraint normals)
        g = np.concatenate([ctrl.Q @ e_st[i], ctrl.R @ a_st[i]])
        C = np.concatenate([A, B], axis=1)
        lam = np.linalg.lstsq(C.T, g, rcond=None)[0]
        np.testing.assert_allclose(C.T @ lam, g, atol=1e-8 * (1 + np.abs(g).max()))
    a_c = -(np.linalg.pinv(fac.B) @ fac.d[:, :, None])[:, :, 0]
    resid = fac.d + np.einsum("nij,nj->ni", fac.B, a_c)
    assert np.abs(np.einsum("nij,ni->nj", fac.B, resid)).max() <= 1e-9 * np.abs(fac.d).max()
    with pytest.raises(ValueError, match="feedforward"):
        SDREController(task, feedforward="sometimes")


def test_policy_on_vector_envs():
    """Batched observations from tss-gym's vector env and its SB3 adapter (one task shared)."""
    from agents.rl.sb3_vec import SB3VecEnv
    from tss_gym.envs.vector import make_vector
    v = make_vector("tss_gym/ClimberTransfer-A-v0", num_envs=3, episode_steps=4)
    pol = SDREPolicy(v, alpha=0.05 * W)
    obs, _ = v.reset(seed=0)
    start = np.ones(3, bool)
    for _ in range(6):  # through an autoreset
        a, _ = pol.predict(obs, episode_start=start)
        assert a.shape == (3, 3) and np.all(np.abs(a) <= 1)
        obs, r, te, tr, _ = v.step(a)
        assert np.all(np.isfinite(r))
        start = te | tr
    s = SB3VecEnv(make_vector("tss_gym/Libration-C-v0", num_envs=2, episode_steps=3))
    pol = SDREPolicy(s)
    o = s.reset()
    a, _ = pol.predict(o)
    assert a.shape == (2, 2)
