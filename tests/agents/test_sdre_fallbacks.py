"""SDRE gain routes are counted: every decision adds one to exactly one route (a solver route that
certified the gain, or the fallback that replaced it), and zero feedback warns."""
from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import tss_gym  # noqa: F401  (registers the IDs)
from agents import SDREPolicy
from agents.control.sdre import riccati
from agents.control.sdre import controller as sdre_mod
from agents.control.sdre.controller import GAIN_ROUTES, SDREController

ENV = "tss_gym/Libration-A-v0"


def run_episode(policy, n_steps=40, seed=3):
    env = gym.make(ENV)
    obs, _ = env.reset(seed=seed)
    for _ in range(n_steps):
        a, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    env.close()


def failing_solve_care(A, B, Q, R, P0=None, **kw):
    """A solver that certifies nothing (as for an unstabilizable pair)."""
    N, m = A.shape[0], A.shape[1]
    return np.full((N, m, m), np.nan), riccati.RiccatiInfo(
        ok=np.zeros(N, bool), residual=np.full(N, np.inf), route=np.full(N, -1))


def test_normal_episode_counts_only_the_sign_route():
    policy = SDREPolicy(gym.make(ENV), alpha=0.0)
    assert policy.fallback_counts == dict.fromkeys(GAIN_ROUTES, 0)  # construction not counted
    run_episode(policy, n_steps=40)
    c = policy.fallback_counts
    assert sum(c.values()) == 40
    assert c["sign"] == 40, c
    policy.reset_counts()
    assert sum(policy.fallback_counts.values()) == 0


def test_scipy_route_is_counted_when_the_compiled_solver_is_off():
    policy = SDREPolicy(gym.make(ENV), alpha=0.0, compiled=False, fused=False)
    run_episode(policy, n_steps=5)
    assert policy.fallback_counts["scipy"] == 5
    assert sum(policy.fallback_counts.values()) == 5


def test_solver_routes_in_riccati_info():
    rng = np.random.default_rng(0)
    n, m, N = 4, 2, 6
    A = rng.normal(size=(N, n, n))
    B = rng.normal(size=(N, n, m))
    Q, R = np.eye(n), np.eye(m)
    P, info = riccati.solve_care(A, B, Q, R)
    assert info.ok.all() and np.all(info.route == riccati.ROUTES.index("sign"))
    # no sign function, a stabilizing warm start: Newton-Kleinman from it
    P2, info = riccati.solve_care(A, B, Q, R, P0=1.2 * P, sign=False)
    assert info.ok.all() and np.all(info.route == riccati.ROUTES.index("newton"))
    # no sign function, a warm start that does not stabilize (P = 0, A unstable): Bass's gains
    unstable = np.linalg.eigvals(A).real.max(axis=1) > 0
    assert unstable.any()
    P3, info = riccati.solve_care(A, B, Q, R, P0=np.zeros_like(P), sign=False)
    assert info.ok.all()
    assert np.all(info.route[unstable] == riccati.ROUTES.index("bass"))


def test_uncertified_solve_falls_back_to_previous_gain(monkeypatch):
    policy = SDREPolicy(gym.make(ENV), alpha=0.0, fused=False)
    run_episode(policy, n_steps=3)
    assert policy.fallback_counts["sign"] == 3
    monkeypatch.setattr(sdre_mod, "solve_care", failing_solve_care)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no zero feedback: no warning
        run_episode(policy, n_steps=4, seed=3)
    c = policy.fallback_counts
    assert c["previous"] == 4 and c["zero"] == 0 and c["sign"] == 3, c


def test_zero_feedback_is_counted_and_warns_once(monkeypatch):
    env = gym.make(ENV)
    task = env.unwrapped.task
    alpha = 0.1 * task.omega0  # A + alpha I is unstable about the reference (Re lambda(A) = 0)
    ctrl = SDREController(task, alpha=alpha, fused=False)
    monkeypatch.setattr(sdre_mod, "solve_care", failing_solve_care)
    ctrl.K_ref = np.zeros_like(ctrl.K_ref)  # no stabilizing stored gain either
    ctrl.reset()
    x = np.array(task.reference(0.0, None), dtype=float)[None]
    x[0, list(task.angle_index)] += 0.01
    with pytest.warns(RuntimeWarning, match="zero feedback"):
        a = ctrl.decide(np.zeros(1), x)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once per controller
        ctrl.decide(np.zeros(1), x)
    assert ctrl.fallback_counts["zero"] == 2
    assert sum(ctrl.fallback_counts.values()) == 2
    assert np.all(a == 0.0)  # zero feedback and no drift: no action
