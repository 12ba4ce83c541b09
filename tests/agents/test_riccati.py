"""The compiled CARE solver of agents/riccati.py: the sign function of the Hamiltonian from
scratch + Newton polish, checked against scipy and by independent numpy evaluations."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tss_gym
from agents.control.sdre import _care_kernels as kernels
from agents.control.sdre import riccati
from agents.control.sdre.controller import SDREController

W = tss_gym.TSSParams().orbit_rate

pytestmark = pytest.mark.skipif(not riccati.COMPILED, reason="the compiled solver is off")


def random_problems(N, n, m, seed):
    rng = np.random.default_rng(seed)
    A = 2.0 * rng.normal(size=(N, n, n))
    B = rng.normal(size=(N, n, m))
    Q = np.broadcast_to(np.diag(rng.uniform(0.5, 2.0, n)), (N, n, n)).copy()
    R = np.broadcast_to(np.diag(rng.uniform(0.5, 2.0, m)), (N, m, m)).copy()
    return A, B, Q, R


def closed_loop_eigs(A, B, R, P):
    return np.linalg.eigvals(A - B @ np.linalg.solve(R, np.swapaxes(B, -1, -2) @ P))


def rel_diff(P, Ps):
    return np.abs(P - Ps).max(axis=(-2, -1)) / np.abs(Ps).max(axis=(-2, -1))


@pytest.mark.parametrize("n,m", [(2, 1), (4, 2), (5, 1), (6, 3)])
def test_sign_from_scratch_matches_scipy(n, m):
    A, B, Q, R = random_problems(30, n, m, seed=n * 10 + m)
    P, res, cert, steps, resq, method = riccati.care_compiled(A, B, Q, R)  # no warm start
    assert np.all(method == 0) and cert.all()  # the sign function itself solved every one
    # reference: scipy, polished by the numpy Newton-Kleinman. Compared where the problem is well
    # conditioned (||P|| < 1e3; a draw with a nearly uncontrollable unstable mode has ||P|| ~ 1e6
    # and two backward-stable answers agree only to ~cond * eps); the residual is checked on all
    Ps = riccati.care_scipy(A, B, Q, R)
    Ps, res_s, _ = riccati.newton_kleinman(A, B, Q, R, Ps)
    assert np.all(res_s < 1e-12)
    well = np.abs(Ps).max(axis=(-2, -1)) < 1e3
    assert well.sum() >= 20
    assert np.all(rel_diff(P[well], Ps[well]) < 1e-11)
    assert np.all(riccati.riccati_residual(A, B, Q, R, P, "terms") < 1e-12)
    assert np.all(closed_loop_eigs(A, B, R, P).real < 0)
    np.testing.assert_array_equal(P, np.swapaxes(P, -1, -2))


def sdre_problems(env_id, alpha_w, n=6):
    """Scaled SDC factorizations at the env's own random start states (climber mid-profile)."""
    env = gym.make(env_id)
    task = env.unwrapped.task
    xs, targets = [], []
    for i in range(n):
        env.reset(seed=i)
        xs.append(env.unwrapped._x.copy())
        targets.append(task.target)
    t = np.linspace(0.0, 3000.0, n)
    target = None if targets[0] is None else np.array(targets)
    ctrl = SDREController(task, alpha=alpha_w * W)
    fac = ctrl.factorize(t, np.array(xs), target)
    A = fac.A + ctrl.alpha_s * np.eye(ctrl.m)
    N = len(A)
    return (A, fac.B, np.broadcast_to(ctrl.Q, A.shape).copy(),
            np.broadcast_to(ctrl.R, (N,) + ctrl.R.shape).copy(), ctrl.alpha_s)


@pytest.mark.parametrize("env_id", ["tss_gym/ClimberTransit-A-v0", "tss_gym/ClimberTransfer-C-v0",
                                    "tss_gym/Libration-C-v0"])
@pytest.mark.parametrize("alpha_w", [0.0, 0.5])
def test_sign_on_sdre_problems(env_id, alpha_w):
    """The stiff, badly scaled problems the SDRE meets (||A|| up to ~1e3, ||P|| up to ~1e5):
    certified from scratch, scipy's P, and the shifted loop left of -alpha."""
    A, B, Q, R, alpha_s = sdre_problems(env_id, alpha_w)
    P, res, cert, steps, resq, method = riccati.care_compiled(A, B, Q, R)
    assert np.all(method == 0) and cert.all()
    Ps = riccati.care_scipy(A, B, Q, R)
    assert np.all(rel_diff(P, Ps) < 1e-7)
    # backward residual at the rounding level, recomputed independently
    assert np.all(riccati.riccati_residual(A, B, Q, R, P, "terms") < 1e-10)
    assert np.all(closed_loop_eigs(A, B, R, P).real < 0)  # A here is already A + alpha I
    assert np.all(closed_loop_eigs(A - alpha_s * np.eye(A.shape[-1]), B, R, P).real < -alpha_s)


def test_reported_residual():
    """The kernel's residuals are the numpy ones (off the rounding floor: a perturbed P)."""
    A, B, Q, R = random_problems(5, 4, 2, seed=3)
    Ps = riccati.care_scipy(A, B, Q, R)
    rng = np.random.default_rng(0)
    E = rng.normal(size=Ps.shape)
    P = Ps * (1.0 + 1e-6 * (E + np.swapaxes(E, -1, -2)))
    n = A.shape[-1]
    for i in range(len(A)):
        S = B[i] @ np.linalg.solve(R[i], B[i].T)
        ws = [np.empty((n, n)) for _ in range(3)]
        r, rq = kernels._care_residual(A[i], S, Q[i], P[i], *ws)
        assert r == pytest.approx(riccati.riccati_residual(A[i], B[i], Q[i], R[i], P[i], "terms"),
                                  rel=1e-8)
        assert rq == pytest.approx(riccati.riccati_residual(A[i], B[i], Q[i], R[i], P[i]), rel=1e-8)
        assert rq > 1e-8  # genuinely off the floor


def test_no_stabilizing_solution_is_never_certified():
    # (a) an unstable mode that is not actuated; (b) an undamped mode that Q does not see
    # (Hamiltonian eigenvalues on the imaginary axis); (c) a non-finite A
    A = np.array([[[1.0, 0.0], [0.0, -1.0]], [[0.0, 1.0], [-1.0, 0.0]], [[np.nan, 0.0], [0.0, 1.0]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [1.0]], [[1.0], [1.0]]])
    Q = np.array([np.eye(2), np.zeros((2, 2)), np.eye(2)])
    R = np.ones((3, 1, 1))
    P, res, cert, steps, resq, method = riccati.care_compiled(A, B, Q, R)
    assert not cert.any()
    assert np.isnan(P[2]).all() and method[2] == -1


def test_independent_of_warm_start_and_batch():
    """From scratch, the answer does not depend on the warm start or on the other rows: the
    same bits (same inputs -> same numbers, whatever the history)."""
    A, B, Q, R, _ = sdre_problems("tss_gym/ClimberTransit-A-v0", 0.05, n=4)
    P1, i1 = riccati.solve_care(A, B, Q, R)
    P2, i2 = riccati.solve_care(A, B, Q, R, P0=np.broadcast_to(np.eye(A.shape[-1]), A.shape))
    assert i1.ok.all() and np.all(i1.method == 0) and np.all(i2.method == 0)
    np.testing.assert_array_equal(P1, P2)
    for k in range(len(A)):
        Pk, _ = riccati.solve_care(A[k:k + 1], B[k:k + 1], Q[k], R[k])
        np.testing.assert_array_equal(Pk[0], P1[k])


def test_warm_start_path_still_works():
    """Without the sign function: Newton-Kleinman from the warm start / Bass's gains."""
    A, B, Q, R = random_problems(10, 4, 2, seed=7)
    Ps = riccati.care_scipy(A, B, Q, R)
    P, info = riccati.solve_care(A, B, Q, R, P0=1.2 * Ps, sign=False)
    assert info.ok.all() and info.n_scipy == 0 and np.all(info.method == 1)
    assert np.all(rel_diff(P, Ps) < 1e-9)
    P, info = riccati.solve_care(A, B, Q, R, P0=np.zeros_like(Ps), sign=False)  # not stabilizing
    assert info.ok.all() and np.all(rel_diff(P, Ps) < 1e-9)


def test_shared_kernels_pivot_and_householder_least_squares():
    """The helpers shared by the Gauss-Jordan / LU kernels and the two least-squares users."""
    M = np.zeros((4, 4))
    M[:, 0] = [1.0, -3.0, 3.0, 2.0]
    M[:, 2] = [9.0, 9.0, -2.0, 2.0]
    assert kernels._pivot(M, 0, 4) == (1, 3.0)  # largest |.| of column k, the first of equal ones
    assert kernels._pivot(M, 2, 4) == (2, 2.0)  # only rows k..n-1
    rng = np.random.default_rng(5)
    for m, n, ny in ((8, 4, 4), (6, 2, 1), (3, 3, 2)):
        A, Y = rng.normal(size=(m, n)), rng.normal(size=(m, ny))
        Mw, Yw = A.copy(), Y.copy()
        assert kernels._householder_ls(Mw, Yw, np.empty(m), m, n, ny)
        np.testing.assert_allclose(Yw[:n], np.linalg.lstsq(A, Y, rcond=None)[0],
                                   rtol=1e-10, atol=1e-12)
    A = rng.normal(size=(6, 3))
    for bad in (np.column_stack([A[:, :2], A[:, 0] - A[:, 1]]),  # rank deficient
                np.column_stack([A[:, :2], np.zeros(6)]), np.full((6, 3), np.nan)):
        assert not kernels._householder_ls(bad.copy(), np.ones((6, 1)), np.empty(6), 6, 3, 1)


def test_lyapunov_kernel_reports_a_singular_operator():
    """``Acl' X + X Acl = -C`` has no unique solution when eigenvalues of Acl sum to zero
    (here 1 and -1): the compiled kernel says so instead of raising, and leaves ``out`` as is;
    a regular case solves the equation."""
    from agents.control.sdre._care_kernels import _lyap_kron
    n = 2
    M, rhs = np.empty((n * n, n * n)), np.empty(n * n)
    out = np.full((n, n), 7.0)
    assert not _lyap_kron(np.diag([1.0, -1.0]), np.eye(n), M, rhs, out)
    np.testing.assert_array_equal(out, 7.0)
    Acl = np.array([[-1.0, 0.3], [0.0, -2.0]])
    C = np.array([[2.0, 0.5], [0.5, 1.0]])
    assert _lyap_kron(Acl, C, M, rhs, out)
    np.testing.assert_allclose(Acl.T @ out + out @ Acl, -C, atol=1e-12)
