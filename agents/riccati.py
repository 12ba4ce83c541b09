"""Batched continuous-time algebraic Riccati solvers for the SDRE baseline.

Solves ``A'P + PA - P B R^-1 B' P + Q = 0`` for the stabilizing ``P`` over a leading batch axis.

The fast path is Newton-Kleinman: from a stabilizing guess ``P0`` (the previous decision's
``P``: the state, hence ``A(x)``, changes little between decisions), iterate

    K_k = R^-1 B' P_k,   (A - B K_k)' P_{k+1} + P_{k+1} (A - B K_k) = -(Q + K_k' R K_k),

each Lyapunov step solved for the whole batch at once as one Kronecker-form linear system
``(I (x) Acl' + Acl' (x) I) vec P = -vec C`` (n^2 unknowns; n <= 6 on the circular-orbit tasks).
Convergence is quadratic; warm-started from the previous decision it usually takes 1-3 steps.

A result is *accepted* only if the relative residual is below ``tol`` and the closed loop
``A - B R^-1 B' P`` is Hurwitz (together these identify the unique stabilizing solution);
every rejected batch element is re-solved from scratch by ``scipy.linalg.solve_continuous_are``
and checked the same way. Matrices are expected well scaled (the SDRE works in the task's
scaled units, see ``agents/sdre.py``); ``scipy`` fed raw SI matrices can fail silently.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg


@dataclasses.dataclass
class RiccatiInfo:
    """What a batched solve did.

    Attributes:
        ok: (N,) bool, a stabilizing solution with a small residual was found.
        residual: (N,) relative residual ``||A'P+PA-PSP+Q||_F / max(||Q||_F, tiny)``.
        newton_iterations: Newton-Kleinman steps taken by the batch (0 if not tried).
        n_scipy: number of elements re-solved by scipy.
    """

    ok: np.ndarray
    residual: np.ndarray
    newton_iterations: int = 0
    n_scipy: int = 0


def _sym(P):
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def riccati_residual(A, B, Q, R, P, relative_to="Q"):
    """Frobenius residual of the CARE at each batch element, (N,).

    ``relative_to="Q"``: ``||A'P+PA-PSP+Q|| / ||Q||``. ``"terms"``: divided by
    ``||Q|| + ||A'P|| + ||PA|| + ||PSP||`` instead, a backward error whose floor is the
    rounding level (~1e-15) however large ``P`` is; the solver accepts on this one, since
    with a large ``alpha`` (``||P||`` ~ 1e5) the ``Q``-relative floor is ~ eps ||A|| ||P||.
    """
    A, B, Q, R, P = (np.asarray(v, dtype=float) for v in (A, B, Q, R, P))
    S = B @ np.linalg.solve(R, np.swapaxes(B, -1, -2))
    At = np.swapaxes(A, -1, -2)
    AtP, PSP = At @ P, P @ S @ P
    res = AtP + np.swapaxes(AtP, -1, -2) - PSP + Q
    nrm = lambda X: np.linalg.norm(X, axis=(-2, -1))  # noqa: E731
    scale = nrm(Q)
    if relative_to == "terms":
        scale = scale + 2 * nrm(AtP) + nrm(PSP)
    return nrm(res) / np.maximum(scale, 1e-300)


def lyapunov_batch(Acl, C):
    """Solve ``Acl' P + P Acl = -C`` for each batch element (Kronecker form), symmetric P.

    Acl: (N, n, n); C: (N, n, n) symmetric. Raises ``numpy.linalg.LinAlgError`` if singular.
    """
    N, n, _ = Acl.shape
    At = np.swapaxes(Acl, -1, -2)
    eye = np.eye(n)
    # row-major vec: vec(At P) = (At (x) I) vec P, vec(P Acl) = (I (x) At) vec P
    M = (At[:, :, None, :, None] * eye[None, None, :, None, :]
         + eye[None, :, None, :, None] * At[:, None, :, None, :]).reshape(N, n * n, n * n)
    P = np.linalg.solve(M, -C.reshape(N, n * n, 1)).reshape(N, n, n)
    return _sym(P)


def _hurwitz(A, B, R, P, margin=0.0):
    """(N,) bool: all eigenvalues of ``A - B R^-1 B' P`` have real part < -margin."""
    K = np.linalg.solve(R, np.swapaxes(B, -1, -2) @ P)
    ev = np.linalg.eigvals(A - B @ K)
    return np.all(ev.real < -margin, axis=-1)


def newton_kleinman(A, B, Q, R, P0, tol=1e-13, max_iter=12):
    """Batched Newton-Kleinman (numpy) from ``P0`` (N, n, n).

    Stops per element when the backward residual (``relative_to="terms"``) is below ``tol`` or
    stops decreasing (the rounding floor). Returns (P, backward residual (N,), iterations);
    elements whose iterate became non-finite get residual inf.
    """
    P = np.array(P0, dtype=float)
    Rinv_Bt = np.linalg.solve(R, np.swapaxes(B, -1, -2))  # (N, m, n)
    res = riccati_residual(A, B, Q, R, P, "terms")
    res = np.where(np.isfinite(res), res, np.inf)
    active = res > tol
    last = res.copy()
    Pcur = P.copy()
    it = 0
    while np.any(active) and it < max_iter:
        idx = np.nonzero(active)[0]
        Pa, Aa, Ba, Qa, Ra, RBt = Pcur[idx], A[idx], B[idx], Q[idx], R[idx], Rinv_Bt[idx]
        K = RBt @ Pa
        Acl = Aa - Ba @ K
        C = Qa + np.swapaxes(K, -1, -2) @ Ra @ K
        try:
            Pn = lyapunov_batch(Acl, C)
        except np.linalg.LinAlgError:  # a singular Lyapunov operator somewhere: go one by one
            Pn = np.full_like(Pa, np.nan)
            for j in range(len(idx)):
                try:
                    Pn[j] = lyapunov_batch(Acl[j:j + 1], C[j:j + 1])[0]
                except np.linalg.LinAlgError:
                    pass
        r = riccati_residual(Aa, Ba, Qa, Ra, Pn, "terms")
        r = np.where(np.isfinite(r), r, np.inf)
        prev = last[idx]
        last[idx] = r
        better = r < res[idx]  # keep the best iterate of each element
        P[idx[better]] = Pn[better]
        res[idx[better]] = r[better]
        it += 1
        # go on while above tol, finite and (early, or still converging: at least halving)
        active[idx] = (r > tol) & np.isfinite(r) & ((it < 3) | (r < 0.5 * prev))
        Pcur[idx] = Pn
    return P, res, it


try:  # optional accelerator (the "fast" extra); the numpy path gives the same results
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None


def _is_pd_py(X):
    """Cholesky test for positive definiteness (symmetric X)."""
    n = X.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        s = X[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 1e-14 * abs(X[j, j]) or not s > 0.0:
            return False
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            t = X[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
    return True


if _numba is not None:
    _is_pd = _numba.njit(cache=True)(_is_pd_py)
else:  # pragma: no cover
    _is_pd = _is_pd_py


def _lyap_kron_py(Acl, C, M, rhs, out):
    """``Acl' X + X Acl = -C`` by the Kronecker form (small n), symmetric X into ``out``."""
    n = Acl.shape[0]
    for i in range(n):
        for j in range(n):
            row = i * n + j
            rhs[row] = -C[i, j]
            for k in range(n):
                for l in range(n):
                    v = 0.0
                    if j == l:
                        v += Acl[k, i]
                    if i == k:
                        v += Acl[l, j]
                    M[row, k * n + l] = v
    sol = np.linalg.solve(M, rhs)
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.5 * (sol[i * n + j] + sol[j * n + i])


def _nk_run_py(Ab, Bb, Qb, Rb, RBt, S, P0, tol, max_iter, M, rhs, Pbest):
    """Newton-Kleinman from P0 for one element; best iterate into Pbest.
    Returns (backward residual, Q-relative residual, iterations of the best)."""
    n = Ab.shape[0]
    Pc = P0.copy()
    best, bestq, best_it = np.inf, np.inf, 0
    prev = np.inf
    for it in range(max_iter + 1):
        if it > 0:
            K = RBt @ Pc
            Acl = Ab - Bb @ K
            C = Qb + K.T @ (Rb @ K)
            _lyap_kron(Acl, C, M, rhs, Pc)
        AtP = Ab.T @ Pc
        PSP = Pc @ (S @ Pc)
        Rr = AtP + AtP.T - PSP + Qb
        rn, qn = np.sqrt(np.sum(Rr * Rr)), np.sqrt(np.sum(Qb * Qb))
        r = rn / (qn + 2 * np.sqrt(np.sum(AtP * AtP)) + np.sqrt(np.sum(PSP * PSP)) + 1e-300)
        if not np.isfinite(r):
            break
        if r < best:
            best, bestq, best_it = r, rn / max(qn, 1e-300), it
            for a in range(n):
                for b in range(n):
                    Pbest[a, b] = Pc[a, b]
        # done, or stagnating at the rounding floor (far from the solution NK's residual
        # falls slowly at first, so stagnation counts only once it is small)
        if r <= tol or (r < 1e-11 and r > 0.5 * prev):
            break
        prev = r
    return best, bestq, best_it


def _nk_kernel_py(A, B, Q, R, P0, tol, max_iter, P, res, resq, cert, iters):
    """Newton-Kleinman for each element in plain loops (compiled by numba when available).

    From the warm start ``P0``; if that does not end in a certified stabilizing solution (the
    previous gain need not stabilize the new pair), again from Bass's stabilizing gain
    ``K0 = R^-1 B' Z^-1``, ``(A + beta I) Z + Z (A + beta I)' = 2 B R^-1 B'``, with
    ``beta = 1 + max |Re lambda(A)|`` (a small shift: ~10 Newton steps), then ``1 + ||A||_F``.
    Writes the best iterate into ``P``, its backward residual into ``res`` (Q-relative into
    ``resq``) and into ``cert`` whether it certifies a Hurwitz closed loop (``P`` and
    ``Q + K'RK`` positive definite: ``V = e'Pe`` is then a Lyapunov function of ``A - BK``).
    """
    N, n = A.shape[0], A.shape[1]
    nn = n * n
    M = np.empty((nn, nn))
    rhs = np.empty(nn)
    Pb = np.empty((n, n))
    for b in range(N):
        Ab, Bb, Qb, Rb = A[b], B[b], Q[b], R[b]
        RBt = np.linalg.solve(Rb, Bb.T.copy())
        S = Bb @ RBt
        ok = False
        best = np.inf
        for attempt in range(3):
            if attempt == 0:
                start = P0[b].copy()
                if not np.all(np.isfinite(start)):
                    continue
            else:
                if attempt == 1:  # the tightest safe shift: -(A + beta I) Hurwitz
                    ev = np.linalg.eigvals(Ab.astype(np.complex128))
                    beta = 1.0 + np.max(np.abs(ev.real))
                else:
                    beta = 1.0 + np.sqrt(np.sum(Ab * Ab))
                At = Ab.T.copy()
                for k in range(n):
                    At[k, k] += beta
                Z = np.empty((n, n))
                _lyap_kron(At, -2.0 * S, M, rhs, Z)  # At' Z + Z At = 2 S
                if not _is_pd(Z):
                    continue
                start = np.linalg.inv(Z)
                start = 0.5 * (start + start.T)
            r, rq, it = _nk_run(Ab, Bb, Qb, Rb, RBt, S, start, tol, max_iter * (1 + 3 * attempt),
                                M, rhs, Pb)
            if np.isfinite(r):
                K = RBt @ Pb
                C = Qb + K.T @ (Rb @ K)
                ok = _is_pd(Pb) and _is_pd(C) and r < 1e-10
            if ok or r < best:
                best = r
                P[b] = Pb
                res[b] = r
                resq[b] = rq
                iters[b] = it + attempt * 1000
            if ok:
                break
        cert[b] = ok


if _numba is not None:
    _lyap_kron = _numba.njit(cache=True)(_lyap_kron_py)
    _nk_run = _numba.njit(cache=True)(_nk_run_py)
    _nk_kernel = _numba.njit(cache=True)(_nk_kernel_py)
else:  # pragma: no cover
    _lyap_kron = _lyap_kron_py
    _nk_run = _nk_run_py
    _nk_kernel = _nk_kernel_py

HAVE_NUMBA = _numba is not None


def newton_kleinman_compiled(A, B, Q, R, P0, tol=1e-13, max_iter=12):
    """Same iteration as :func:`newton_kleinman`, element by element in compiled code (numba).

    Returns (P, backward residual (N,), Hurwitz certificate (N,) bool, iterations (N,),
    residual relative to ``||Q||`` (N,)).
    """
    A, B, Q, R = (np.ascontiguousarray(v, dtype=float) for v in (A, B, Q, R))
    P0 = np.ascontiguousarray(P0, dtype=float)
    N = A.shape[0]
    P = np.full(A.shape, np.nan)
    res = np.full(N, np.inf)
    resq = np.full(N, np.inf)
    cert = np.zeros(N, np.bool_)
    iters = np.zeros(N, np.int64)
    _nk_kernel(A, B, Q, R, P0, float(tol), int(max_iter), P, res, resq, cert, iters)
    return P, res, cert, iters, resq


def care_scipy(A, B, Q, R):
    """Reference: ``scipy.linalg.solve_continuous_are`` element by element (nan where it fails)."""
    A, B, Q, R = (np.asarray(v, dtype=float) for v in (A, B, Q, R))
    P = np.full(A.shape, np.nan)
    for i in range(A.shape[0]):
        try:
            P[i] = scipy.linalg.solve_continuous_are(A[i], B[i], Q[i], R[i])
        except (np.linalg.LinAlgError, ValueError):
            pass
    return P


def _broadcast(A, B, Q, R):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim == 2:
        A, B = A[None], B[None]
    N, n, _ = A.shape
    m = B.shape[-1]
    B = np.broadcast_to(B, (N, n, m))
    Q = np.broadcast_to(np.asarray(Q, dtype=float), (N, n, n))
    R = np.broadcast_to(np.asarray(R, dtype=float), (N, m, m))
    return A, B, Q, R


def solve_care(A, B, Q, R, P0=None, tol=1e-10, newton_tol=1e-13, max_iter=12,
               compiled=None):
    """Stabilizing solutions of a batch of CAREs; see the module docstring.

    Args:
        A: (N, n, n) or (n, n); B: (N, n, m); Q: (n, n) or (N, n, n); R: (m, m) or (N, m, m).
        P0: warm start (N, n, n) or None (then every element goes to scipy).
        tol: acceptance threshold on the backward residual (``relative_to="terms"``).
        compiled: use the numba kernel (default: when numba is installed).

    Returns:
        P (N, n, n) (nan where no acceptable solution exists) and a :class:`RiccatiInfo`
        whose ``residual`` is relative to ``||Q||``.
    """
    A, B, Q, R = _broadcast(A, B, Q, R)
    N = A.shape[0]
    compiled = HAVE_NUMBA if compiled is None else (compiled and HAVE_NUMBA)
    its = 0
    if P0 is not None:
        P0 = np.broadcast_to(np.asarray(P0, dtype=float), A.shape)
        if compiled:
            P, res, ok, it_each, resQ = newton_kleinman_compiled(A, B, Q, R, P0, newton_tol,
                                                                 max_iter)
            its = int(it_each.max() % 1000) if N else 0
            ok &= res < tol
            if ok.all():
                return P, RiccatiInfo(ok=ok, residual=resQ, newton_iterations=its, n_scipy=0)
        else:
            P, res, its = newton_kleinman(A, B, Q, R, P0, tol=newton_tol, max_iter=max_iter)
            ok = res < tol
            if np.any(ok):
                ok[ok] = _hurwitz(A[ok], B[ok], R[ok], P[ok])
    else:
        P = np.full(A.shape, np.nan)
        ok = np.zeros(N, bool)
    bad = np.nonzero(~ok)[0]
    if len(bad):
        Ab, Bb, Qb, Rb = A[bad], B[bad], Q[bad], R[bad]
        Ps = care_scipy(Ab, Bb, Qb, Rb)
        fin = np.all(np.isfinite(Ps), axis=(-2, -1))
        Ps = np.where(fin[:, None, None], Ps, 0.0)
        if np.any(fin):  # polish scipy's answer (its residual grows with ||P||)
            Pp, _, _ = newton_kleinman(Ab[fin], Bb[fin], Qb[fin], Rb[fin], Ps[fin],
                                       tol=newton_tol, max_iter=4)
            Ps[fin] = Pp
        r = np.full(len(bad), np.inf)
        if np.any(fin):
            r[fin] = riccati_residual(Ab[fin], Bb[fin], Qb[fin], Rb[fin], Ps[fin], "terms")
        good = fin & (r < tol)
        if np.any(good):
            g = np.nonzero(good)[0]
            good[g] = _hurwitz(Ab[g], Bb[g], Rb[g], Ps[g])
        P[bad] = np.where(good[:, None, None], _sym(Ps), np.nan)
        ok[bad] = good
    resQ = np.full(N, np.inf)
    if np.any(ok):
        resQ[ok] = riccati_residual(A[ok], B[ok], Q[ok], R[ok], P[ok])
    return P, RiccatiInfo(ok=ok, residual=resQ, newton_iterations=its, n_scipy=len(bad))
