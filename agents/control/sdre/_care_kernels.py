"""The compiled kernels of the CARE solver (:mod:`agents.control.sdre.riccati`): the sign function
of the Hamiltonian, the least-squares recovery of ``P``, the Newton-Kleinman polish and steps, the
certificate, and the per-element driver ``_care_kernel``. Each is written as plain Python
(``*_py``, the readable reference that runs where the kernels are off) and compiled by the
project's switch (:mod:`tss_gym._jit`), exact IEEE arithmetic.
"""
from __future__ import annotations

import numpy as np

from tss_gym import _jit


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


def _compiled(f, inline="never"):
    """``f`` compiled by the project's switch (:mod:`tss_gym._jit`), or ``f`` itself where the
    kernels are off; exact IEEE arithmetic (no fast-math: pivots and certificates compare
    numbers). ``inline="always"`` for the small helpers shared by several kernels: numba splices
    them into each caller (the same operations in the same order, so the same bits, without the
    call)."""
    return _jit.jit(f, fastmath=False, inline=inline)


_is_pd = _compiled(_is_pd_py)


def _lyap_kron_py(Acl, C, M, rhs, out):
    """``Acl' X + X Acl = -C`` by the Kronecker form (small n), symmetric X into ``out``;
    False (``out`` untouched) where the operator is singular (Acl and -Acl share an eigenvalue)."""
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
    if not _lu_solve(M, rhs, n * n):  # rhs becomes the solution
        return False
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.5 * (rhs[i * n + j] + rhs[j * n + i])
    return True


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
            if not _lyap_kron(Acl, C, M, rhs, Pc):
                break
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


# ---------------------------------------------------------------------------------------------
# From-scratch solver: matrix sign function of the Hamiltonian + Newton polish (compiled)
# ---------------------------------------------------------------------------------------------
def _pivot_py(M, k, n):
    """Partial pivoting: the row ``p`` in ``k..n-1`` of the largest ``|M[p, k]|`` (the first of
    equal ones) and that magnitude."""
    p = k
    big = abs(M[k, k])
    for i in range(k + 1, n):
        v = abs(M[i, k])
        if v > big:
            big, p = v, i
    return p, big


def _gj_inverse_py(Z, Zi, perm, n):
    """``Zi = Z^-1`` by in-place Gauss-Jordan with partial (row) pivoting, ``n^3`` flops; ``perm``
    an int workspace (n,). Returns ``log|det Z|`` (nan if a pivot is zero or not finite)."""
    for i in range(n):
        for j in range(n):
            Zi[i, j] = Z[i, j]
    logdet = 0.0
    for k in range(n):
        p, big = _pivot(Zi, k, n)
        if not (big > 0.0 and big < np.inf):
            return np.nan
        perm[k] = p
        if p != k:
            for j in range(n):
                Zi[k, j], Zi[p, j] = Zi[p, j], Zi[k, j]
        logdet += np.log(big)
        inv = 1.0 / Zi[k, k]
        Zi[k, k] = 1.0
        for j in range(n):
            Zi[k, j] *= inv
        for i in range(n):
            if i != k:
                f = Zi[i, k]
                Zi[i, k] = 0.0
                for j in range(n):
                    Zi[i, j] -= f * Zi[k, j]
    for k in range(n - 1, -1, -1):  # undo the row interchanges on the columns
        p = perm[k]
        if p != k:
            for i in range(n):
                Zi[i, k], Zi[i, p] = Zi[i, p], Zi[i, k]
    return logdet


def _lu_solve_py(M, b, n):
    """Solve ``M y = b`` in place (``M`` destroyed, ``b`` becomes ``y``; partial pivoting).
    Returns False if a pivot is exactly zero (the LAPACK ``gesv`` criterion) or not finite."""
    for k in range(n):
        p, big = _pivot(M, k, n)
        if not (big > 0.0 and big < np.inf):
            return False
        if p != k:
            for j in range(k, n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            b[k], b[p] = b[p], b[k]
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i, j] * b[j]
        b[i] = s / M[i, i]
    return True


def _care_residual_py(A, S, Q, P, Res, T1, T2):
    """``Res = A'P + PA - PSP + Q`` (``T1``, ``T2`` workspaces). Returns (backward residual
    ``||Res|| / (||Q|| + 2||A'P|| + ||PSP||)``, Q-relative residual), Frobenius norms."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            s = 0.0
            t = 0.0
            for k in range(n):
                s += A[k, i] * P[k, j]
                t += S[i, k] * P[k, j]
            T1[i, j] = s  # A'P
            T2[i, j] = t  # SP
    rr = qq = aa = pp = 0.0
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += P[i, k] * T2[k, j]
            r = T1[i, j] + T1[j, i] - s + Q[i, j]
            Res[i, j] = r
            rr += r * r
            qq += Q[i, j] * Q[i, j]
            aa += T1[i, j] * T1[i, j]
            pp += s * s
    rn, qn = np.sqrt(rr), np.sqrt(qq)
    return rn / (qn + 2.0 * np.sqrt(aa) + np.sqrt(pp) + 1e-300), rn / max(qn, 1e-300)


def _reflect_py(X, j, v, vv, k, m):
    """Rows ``k..m-1`` of column ``j`` of ``X`` through the Householder reflector
    ``I - 2 v v' / vv`` (``vv = v'v``)."""
    t = 0.0
    for i in range(k, m):
        t += v[i] * X[i, j]
    t *= 2.0 / vv
    for i in range(k, m):
        X[i, j] -= t * v[i]


def _householder_ls_py(M, Y, v, m, n, ny):
    """Least squares ``M X = Y`` for a tall ``M`` (``m >= n`` rows by ``n`` columns) by Householder
    QR, in place: ``M``'s upper triangle becomes ``R``, the first ``n`` rows of ``Y``'s first
    ``ny`` columns the solution ``X``; ``v`` a workspace (m,). Returns False (``M``, ``Y`` partly
    reduced) if a column vanishes or is not finite, or ``R`` is rank deficient at 1e-12 relative
    to its largest diagonal element."""
    rmax = 0.0
    for k in range(n):
        s = 0.0
        for i in range(k, m):
            s += M[i, k] * M[i, k]
        s = np.sqrt(s)
        if not s > 0.0:
            return False
        alpha = -s if M[k, k] >= 0.0 else s
        vv = 0.0
        for i in range(k, m):
            v[i] = M[i, k]
        v[k] -= alpha
        for i in range(k, m):
            vv += v[i] * v[i]
        if vv > 0.0:
            for j in range(k + 1, n):
                _reflect(M, j, v, vv, k, m)
            for j in range(ny):
                _reflect(Y, j, v, vv, k, m)
        M[k, k] = alpha
        rmax = max(rmax, abs(alpha))
    for k in range(n):
        if not abs(M[k, k]) > 1e-12 * rmax:
            return False
    for j in range(ny):
        for i in range(n - 1, -1, -1):
            s = Y[i, j]
            for k in range(i + 1, n):
                s -= M[i, k] * Y[k, j]
            Y[i, j] = s / M[i, i]
    return True


def _sign_care_py(A, S, Q, Z, Zi, perm, M, Y, v, P, max_it):
    """Stabilizing CARE solution by the matrix sign function of the Hamiltonian
    ``H = [[A, -S], [-Q, -A']]`` (Newton iteration ``Z <- (c Z + (c Z)^-1) / 2`` with determinant
    scaling ``c = |det Z|^(-1/2n)`` until the relative change is below 1e-2, then unscaled until
    it is below 1e-4: the last step is then accurate to ~1e-8, the Newton polish does the rest),
    then ``P`` from the least-squares problem ``[W12; W22 + I] P = -[W11 + I; W21]``
    (``W = sign(H)``; Householder QR). Writes ``P`` and returns the iterations, or -1 if the
    iteration failed (singular, not converged, or a rank-deficient least-squares problem)."""
    n = A.shape[0]
    nn = 2 * n
    for i in range(n):
        for j in range(n):
            Z[i, j] = A[i, j]
            Z[i, n + j] = -S[i, j]
            Z[n + i, j] = -Q[i, j]
            Z[n + i, n + j] = -A[j, i]
    scaled = True
    done = False
    it = 0
    while it < max_it and not done:
        ld = _gj_inverse(Z, Zi, perm, nn)
        if not np.isfinite(ld):
            return -1
        c = np.exp(-ld / nn) if scaled else 1.0
        ci = 1.0 / c
        diff = 0.0
        nrm = 0.0
        for i in range(nn):
            for j in range(nn):
                z = 0.5 * (c * Z[i, j] + ci * Zi[i, j])
                d = z - Z[i, j]
                diff += d * d
                nrm += z * z
                Z[i, j] = z
        it += 1
        if not np.isfinite(nrm):
            return -1
        if diff <= 1e-4 * nrm:
            scaled = False
        if diff <= 1e-8 * nrm:
            done = True
    if not done:
        return -1
    # least squares: M = [W12; W22 + I] (2n x n), Y = -[W11 + I; W21] (2n x n)
    for i in range(nn):
        for j in range(n):
            M[i, j] = Z[i, n + j]
            Y[i, j] = -Z[i, j]
    for j in range(n):
        M[n + j, j] += 1.0
        Y[j, j] -= 1.0
    if not _householder_ls(M, Y, v, nn, n, n):
        return -1
    for i in range(n):
        for j in range(n):
            P[i, j] = 0.5 * (Y[i, j] + Y[j, i])
    return it


def _vech_index_py(n, Idx):
    k = 0
    for i in range(n):
        for j in range(i, n):
            Idx[i, j] = k
            Idx[j, i] = k
            k += 1


def _newton_polish_py(A, S, Q, P, tol, max_it, Idx, Acl, Res, T1, T2, Mv, rv, Pt):
    """Newton-Kleinman in correction form from ``P`` (in place: the best iterate):
    ``(A - SP)' D + D (A - SP) = -Res(P)``, ``P <- P + D``, the Lyapunov equation solved for the
    ``n(n+1)/2`` unknowns of the symmetric ``D``. Stops at ``tol`` (backward residual), at the
    rounding floor (no halving once below 1e-11) or after ``max_it`` steps.
    Returns (backward residual, Q-relative residual, steps)."""
    n = A.shape[0]
    nv = n * (n + 1) // 2
    for i in range(n):
        for j in range(n):
            Pt[i, j] = P[i, j]
    r, rq = _care_residual(A, S, Q, Pt, Res, T1, T2)
    if not np.isfinite(r):
        return np.inf, np.inf, 0
    best, bestq = r, rq
    steps = 0
    it = 0
    while it < max_it and r > tol:
        it += 1
        for i in range(n):  # Acl = A - S P
            for j in range(n):
                s = A[i, j]
                for k in range(n):
                    s -= S[i, k] * Pt[k, j]
                Acl[i, j] = s
        for i in range(nv):
            for j in range(nv):
                Mv[i, j] = 0.0
        for i in range(n):
            for j in range(i, n):
                row = Idx[i, j]
                rv[row] = -Res[i, j]
                for k in range(n):
                    Mv[row, Idx[k, j]] += Acl[k, i]
                    Mv[row, Idx[i, k]] += Acl[k, j]
        if not _lu_solve(Mv, rv, nv):
            break
        for i in range(n):
            for j in range(n):
                Pt[i, j] += rv[Idx[i, j]]
        rn, rqn = _care_residual(A, S, Q, Pt, Res, T1, T2)
        if not np.isfinite(rn):
            break
        if rn < best:
            best, bestq, steps = rn, rqn, it
            for i in range(n):
                for j in range(n):
                    P[i, j] = Pt[i, j]
        if rn < 1e-11 and rn > 0.5 * r:  # stagnating at the rounding floor
            break
        r = rn
    return best, bestq, steps


def _rinv_bt_py(R, B, RBt, S, Mr, rr):
    """``RBt = R^-1 B'`` and ``S = B R^-1 B'`` (small ``R``, LU with partial pivoting per column);
    False if ``R`` is singular."""
    n, na = B.shape
    for c in range(n):
        for i in range(na):
            rr[i] = B[c, i]
            for j in range(na):
                Mr[i, j] = R[i, j]
        if not _lu_solve(Mr, rr, na):
            return False
        for i in range(na):
            RBt[i, c] = rr[i]
    _matmul_into(B, RBt, S, n, na, n)
    return True


def _matmul_into_py(X, Y, out, rows, inner, cols):
    """``out[:rows, :cols] = X[:rows, :inner] @ Y[:inner, :cols]``, each entry summed over k in
    order from 0.0 (the loops the kernels wrote out)."""
    for i in range(rows):
        for j in range(cols):
            s = 0.0
            for k in range(inner):
                s += X[i, k] * Y[k, j]
            out[i, j] = s


def _certify_py(P, Q, S, r, Tc, T2):
    """``P`` and ``Q + P S P`` (= ``Q + K'RK``) positive definite and ``r < 1e-10``: then
    ``V = e'Pe`` is a Lyapunov function of ``A - BK`` (a Hurwitz certificate)."""
    if not r < 1e-10:
        return False
    n = P.shape[0]
    _matmul_into(S, P, T2, n, n, n)
    for i in range(n):
        for j in range(n):
            s = Q[i, j]
            for k in range(n):
                s += P[i, k] * T2[k, j]
            Tc[i, j] = s
    for i in range(n):
        for j in range(i + 1, n):
            m = 0.5 * (Tc[i, j] + Tc[j, i])
            Tc[i, j] = m
            Tc[j, i] = m
    return _is_pd(P) and _is_pd(Tc)


def _care_kernel_py(A, B, Q, R, P0, use_sign, use_warm, tol, max_iter,
                    P, res, resq, cert, iters, method):
    """Per element: (0) the sign function from scratch + Newton polish (``use_sign``), then, until
    one is certified, (1) Newton-Kleinman from the warm start ``P0`` (``use_warm``), (2, 3) from
    Bass's stabilizing gains (see :func:`_nk_kernel_py`). Writes the best iterate into ``P``, its
    backward / Q-relative residuals, the certificate (:func:`_certify_py`), the Newton steps and
    the attempt that produced it (``method``, -1: none finite)."""
    N, n = A.shape[0], A.shape[1]
    nn = 2 * n
    nv = n * (n + 1) // 2
    Z = np.empty((nn, nn))
    Zi = np.empty((nn, nn))
    perm = np.empty(nn, np.int64)
    Mls = np.empty((nn, n))
    Y = np.empty((nn, n))
    v = np.empty(nn)
    Idx = np.empty((n, n), np.int64)
    _vech_index(n, Idx)
    Acl = np.empty((n, n))
    Res = np.empty((n, n))
    T1 = np.empty((n, n))
    T2 = np.empty((n, n))
    Pt = np.empty((n, n))
    Pb = np.empty((n, n))
    Mv = np.empty((nv, nv))
    rv = np.empty(nv)
    Mk = np.empty((n * n, n * n))
    rk = np.empty(n * n)
    na = B.shape[2]
    RBt = np.empty((na, n))
    S = np.empty((n, n))
    Mr = np.empty((na, na))
    rr = np.empty(na)
    for b in range(N):
        Ab, Bb, Qb, Rb = A[b], B[b], Q[b], R[b]
        P[b] = np.nan
        res[b] = np.inf
        resq[b] = np.inf
        cert[b] = False
        iters[b] = 0
        method[b] = -1
        if not (np.all(np.isfinite(Ab)) and np.all(np.isfinite(Bb))):
            continue
        if not _rinv_bt(Rb, Bb, RBt, S, Mr, rr):
            continue
        ok = False
        best = np.inf
        for attempt in range(4):
            if attempt == 0:
                if not use_sign:
                    continue
                if _sign_care(Ab, S, Qb, Z, Zi, perm, Mls, Y, v, Pb, 60) < 0:
                    continue
                r, rq, it = _newton_polish(Ab, S, Qb, Pb, tol, max_iter, Idx, Acl, Res, T1, T2,
                                           Mv, rv, Pt)
            else:
                if attempt == 1:
                    if not use_warm:
                        continue
                    start = P0[b].copy()
                    if not np.all(np.isfinite(start)):
                        continue
                else:
                    if attempt == 2:  # the tightest safe shift: -(A + beta I) Hurwitz
                        ev = np.linalg.eigvals(Ab.astype(np.complex128))
                        beta = 1.0 + np.max(np.abs(ev.real))
                    else:
                        beta = 1.0 + np.sqrt(np.sum(Ab * Ab))
                    At = Ab.T.copy()
                    for k in range(n):
                        At[k, k] += beta
                    Zb = np.empty((n, n))
                    # At' Z + Z At = 2 S
                    if not _lyap_kron(At, -2.0 * S, Mk, rk, Zb) or not _is_pd(Zb):
                        continue
                    start = np.linalg.inv(Zb)
                    start = 0.5 * (start + start.T)
                r, rq, it = _nk_run(Ab, Bb, Qb, Rb, RBt, S, start, tol,
                                    max_iter * (1 + 3 * (attempt - 1)), Mk, rk, Pb)
            if np.isfinite(r):
                ok = _certify(Pb, Qb, S, r, Acl, T2)
            if ok or r < best:
                best = r
                P[b] = Pb
                res[b] = r
                resq[b] = rq
                iters[b] = it
                method[b] = attempt
            if ok:
                break
        cert[b] = ok


# compiled twins (numba resolves the module globals these call at compile time)
_lyap_kron = _compiled(_lyap_kron_py)
_nk_run = _compiled(_nk_run_py)
_pivot = _compiled(_pivot_py, inline="always")
_gj_inverse = _compiled(_gj_inverse_py)
_lu_solve = _compiled(_lu_solve_py)
_care_residual = _compiled(_care_residual_py)
_reflect = _compiled(_reflect_py, inline="always")
_householder_ls = _compiled(_householder_ls_py, inline="always")
_sign_care = _compiled(_sign_care_py)
_vech_index = _compiled(_vech_index_py)
_newton_polish = _compiled(_newton_polish_py)
_matmul_into = _compiled(_matmul_into_py, inline="always")
_rinv_bt = _compiled(_rinv_bt_py)
_certify = _compiled(_certify_py)
_care_kernel = _compiled(_care_kernel_py)
