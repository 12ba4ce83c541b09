"""The linear-algebra pieces of the SDRE controller (:mod:`.controller`): the factorization and
decision records, the PBH stabilizability and detectability tests, Gauss-Legendre nodes, the
weight matrices and the drift's steady state."""
from __future__ import annotations

import dataclasses

import numpy as np


def gauss_legendre_01(n: int):
    """Gauss-Legendre nodes and weights on [0, 1]."""
    s, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (s + 1.0), 0.5 * w


def pbh_stabilizable(A, B, rtol=1e-9):
    """PBH test, batched: (N,) bool, ``rank [A - lambda I, B] = n`` at every eigenvalue of ``A``
    with ``Re lambda >= 0``; ``rtol`` on the smallest singular value relative to ``||[A, B]||``."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    N, n, _ = A.shape
    lam = np.linalg.eigvals(A)  # (N, n)
    eye = np.eye(n)
    M = np.concatenate([A[:, None] - lam[..., None, None] * eye,
                        np.broadcast_to(B[:, None], (N, n) + B.shape[1:]).astype(complex)], axis=-1)
    smin = np.linalg.svd(M, compute_uv=False)[..., -1]  # (N, n)
    ref = np.linalg.norm(np.concatenate([A, B], axis=-1), axis=(-2, -1))[:, None]
    ok = (smin > rtol * ref) | (lam.real < 0)
    return np.all(ok, axis=-1)


def pbh_detectable(A, C, rtol=1e-9):
    """Detectability of ``(C, A)`` by duality: ``(A', C')`` stabilizable."""
    return pbh_stabilizable(np.swapaxes(A, -1, -2), np.swapaxes(C, -1, -2), rtol)


@dataclasses.dataclass
class Factorization:
    """A batch of scaled SDC factorizations (regulated states only; N decisions, m states).

    A: (N, m, m), B: (N, m, n_act), d: (N, m) drift, e: (N, m) scaled error,
    df: (N, m) scaled ``f(x) - f(x_ref)``."""

    A: np.ndarray
    B: np.ndarray
    d: np.ndarray
    e: np.ndarray
    df: np.ndarray


@dataclasses.dataclass
class DecisionInfo:
    """Diagnostics of the last batch of decisions."""

    gains: np.ndarray  # (N, n_act, m)
    P: np.ndarray  # (N, m, m)
    solved: np.ndarray  # (N,) bool: a verified Riccati solution at this state
    fallback: np.ndarray  # (N,) str: '' | 'previous' | 'reference' | 'zero'
    residual: np.ndarray  # (N,) Riccati residual relative to ||Q||
    n_scipy: int
    stabilizable: np.ndarray | None = None  # (N,) PBH result where it was run (else None)


def steady_state(A, B, d, Q, R):
    """(e*, a*) minimising e'Qe + a'Ra subject to A e + B a + d = 0 (batched KKT; A (N, m, m),
    B (N, m, n_act), d (N, m), Q (m, m), R (n_act, n_act)); where the
    KKT matrix is singular or the steady state leaves ``|e*| <= 1``, ``|a*| <= 1``, the
    least-squares cancellation (e* = 0, a* = -B^+ d)."""
    N, m, _ = A.shape
    na = B.shape[2]
    n = 2 * m + na
    K = np.zeros((N, n, n))
    K[:, :m, :m] = Q
    K[:, m:m + na, m:m + na] = R
    K[:, :m, m + na:] = np.swapaxes(A, 1, 2)
    K[:, m:m + na, m + na:] = np.swapaxes(B, 1, 2)
    K[:, m + na:, :m] = A
    K[:, m + na:, m:m + na] = B
    rhs = np.zeros((N, n))
    rhs[:, m + na:] = -d
    e_st = np.zeros((N, m))
    a_st = np.zeros((N, na))
    try:
        sol = np.linalg.solve(K, rhs[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:  # a singular KKT matrix somewhere: all by least squares
        sol = np.full((N, n), np.inf)
    # accept only a finite steady state inside the actuator box and within the cost's scale
    # (|e*| <= 1: a slowly varying drift); otherwise the least-squares cancellation
    inside = (np.abs(sol[:, :m]).max(axis=1) <= 1.0) & (np.abs(sol[:, m:m + na]).max(axis=1) <= 1.0)
    e_st[inside], a_st[inside] = sol[inside, :m], sol[inside, m:m + na]
    if not inside.all():
        out = ~inside
        a_st[out] = -(np.linalg.pinv(B[out]) @ d[out][:, :, None])[:, :, 0]
    return e_st, a_st


def weight_matrix(name, value, n):
    """``value`` (a scalar, an (n,) diagonal or an (n, n) matrix) as a finite symmetric (n, n)
    matrix; ``name`` names it in the error."""
    w = np.array(value, dtype=float)
    if w.ndim == 0:
        w = w * np.eye(n)
    elif w.ndim == 1:
        w = np.diag(w)
    if w.shape != (n, n) or not np.all(np.isfinite(w)) or not np.allclose(w, w.T):
        raise ValueError(f"{name} must be a finite symmetric ({n}, {n}) matrix, a ({n},) diagonal "
                         "or a scalar")
    return w
