"""Batched continuous-time algebraic Riccati solvers for the SDRE baseline.

Solves ``A'P + PA - P S P + Q = 0``, ``S = B R^-1 B'``, for the stabilizing ``P`` over a leading
batch axis.

Fast path (compiled with numba, :func:`care_compiled`), per element, from scratch: the matrix
sign function of the Hamiltonian ``H = [[A, -S], [-Q, -A']]`` by the Newton iteration

    Z_0 = H,   Z_{k+1} = (c_k Z_k + (c_k Z_k)^-1) / 2,   c_k = |det Z_k|^(-1/2n)

(determinant scaling while the relative change exceeds 1e-2, then unscaled quadratic steps down to
a relative change of 1e-4; each step one in-place Gauss-Jordan inverse of the 2n x 2n matrix, ~5-9
steps on the SDRE's problems), then ``P`` from ``[W12; W22 + I] P = -[W11 + I; W21]`` (``W = sign
H``, least squares by Householder QR), then Newton-Kleinman polish steps in correction form ``(A -
SP)' D + D (A - SP) = -Res(P)`` (the Lyapunov equation for the n(n+1)/2 unknowns of the symmetric
``D``), usually one. It needs no warm start, so the answer does not depend on the previous
decision (same inputs -> same bits). Where it is not certified (below), Newton-Kleinman from the
warm start ``P0`` and from Bass's stabilizing gains are tried (Lyapunov steps in Kronecker form).

A result is *accepted* only if the backward residual is below ``tol`` and it is certified: ``P``
and ``Q + PSP`` positive definite, so ``e'Pe`` is a Lyapunov function of ``A - BK`` (Hurwitz; the
numpy path checks the eigenvalues instead). Together these identify the unique stabilizing
solution. Every rejected batch element is re-solved by ``scipy.linalg.solve_continuous_are``
(polished by Newton steps) and checked the same way; ``nan`` where nothing passes (e.g. the pair
is not stabilizable). With the kernels off (:mod:`tss_gym._jit`): scipy for every element, so no
route is slower than calling scipy. Matrices are expected well scaled (the SDRE works in the
task's scaled units, see ``agents/control/sdre/controller.py``); ``scipy`` fed raw SI matrices can fail silently.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from tss_gym import _jit

from ._care_kernels import _care_kernel


@dataclasses.dataclass
class RiccatiInfo:
    """What a batched solve did.

    Attributes:
        ok: (N,) bool, a stabilizing solution with a small residual was found.
        residual: (N,) relative residual ``||A'P+PA-PSP+Q||_F / max(||Q||_F, tiny)``.
        newton_iterations: Newton-Kleinman steps taken by the batch (0 if not tried).
        n_scipy: number of elements re-solved by scipy.
        method: (N,) int, what produced an element before any scipy re-solve: 0 the sign
            function (+ Newton polish), 1 Newton-Kleinman from the warm start, 2/3 from Bass's
            gains, -1 nothing acceptable.
        route: (N,) int, the route that produced each *accepted* element (an index into
            :data:`ROUTES`: 0 sign function, 1 Newton-Kleinman from the warm start, 2 Newton-
            Kleinman from Bass's gains, 3 scipy), -1 where ``ok`` is false.
    """

    ok: np.ndarray
    residual: np.ndarray
    newton_iterations: int = 0
    n_scipy: int = 0
    method: np.ndarray | None = None
    route: np.ndarray | None = None


#: names of the solver routes of :attr:`RiccatiInfo.route`
ROUTES = ("sign", "newton", "bass", "scipy")


def route_of_method(method, ok):
    """:attr:`RiccatiInfo.route` of the compiled kernel's ``method`` codes (2 and 3, Bass's two
    shifts, are one route) where ``ok``, -1 elsewhere."""
    method = np.asarray(method)
    return np.where(np.asarray(ok, dtype=bool), np.minimum(method, 2), -1).astype(np.int64)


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
    nrm = lambda X: np.sqrt(np.einsum("...ij,...ij->...", X, X))  # noqa: E731  (Frobenius)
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


#: The compiled kernels are on (:data:`tss_gym._jit.ENABLED`); otherwise :func:`solve_care` uses
#: scipy's ``solve_continuous_are`` (certified the same way).
COMPILED = _jit.ENABLED


def care_compiled(A, B, Q, R, P0=None, tol=1e-13, max_iter=12, sign=True):
    """Compiled (numba) solve of each element: the sign function from scratch + Newton polish
    (``sign``), then Newton-Kleinman from ``P0`` (if given), then from Bass's gains, until one is
    certified (see :func:`agents.control.sdre._care_kernels._care_kernel_py`).

    Returns (P, backward residual (N,), Hurwitz certificate (N,) bool, Newton steps (N,),
    residual relative to ``||Q||`` (N,), method (N,): 0 sign, 1 warm start, 2/3 Bass, -1 none).
    """
    A, B, Q, R = (np.ascontiguousarray(v, dtype=float) for v in (A, B, Q, R))
    N = A.shape[0]
    warm = P0 is not None
    P0 = np.ascontiguousarray(P0, dtype=float) if warm else np.empty((N, 0, 0))
    P = np.empty(A.shape)
    res = np.empty(N)
    resq = np.empty(N)
    cert = np.empty(N, np.bool_)
    iters = np.empty(N, np.int64)
    method = np.empty(N, np.int64)
    _care_kernel(A, B, Q, R, P0, bool(sign), warm, float(tol), int(max_iter),
                 P, res, resq, cert, iters, method)
    return P, res, cert, iters, resq, method


def newton_kleinman_compiled(A, B, Q, R, P0, tol=1e-13, max_iter=12):
    """Same iteration as :func:`newton_kleinman`, element by element in compiled code (numba),
    with Bass restarts where the warm start does not end certified (no sign function).

    Returns (P, backward residual (N,), Hurwitz certificate (N,) bool, iterations (N,),
    residual relative to ``||Q||`` (N,)).
    """
    return care_compiled(A, B, Q, R, P0, tol, max_iter, sign=False)[:5]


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


def _batched(X, N, shape):
    """``X`` as an (N,) + shape array (a view or a copy; cheaper than ``np.broadcast_to``)."""
    X = np.asarray(X, dtype=float)
    if X.shape == (N,) + shape:
        return X
    if X.shape == shape:
        return X[None] if N == 1 else np.repeat(X[None], N, axis=0)
    return np.broadcast_to(X, (N,) + shape)


def _broadcast(A, B, Q, R):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim == 2:
        A, B = A[None], B[None]
    N, n, _ = A.shape
    m = B.shape[-1]
    return A, _batched(B, N, (n, m)), _batched(Q, N, (n, n)), _batched(R, N, (m, m))


def solve_care(A, B, Q, R, P0=None, tol=1e-10, newton_tol=1e-13, max_iter=12,
               compiled=None, sign=True):
    """Stabilizing solutions of a batch of CAREs; see the module docstring.

    Args:
        A: (N, n, n) or (n, n); B: (N, n, m); Q: (n, n) or (N, n, n); R: (m, m) or (N, m, m).
        P0: warm start (N, n, n) or None.
        tol: acceptance threshold on the backward residual (``relative_to="terms"``).
        compiled: use the compiled kernel (default: when :data:`COMPILED`); without it, scipy's
            ``solve_continuous_are`` for every element, checked the same way (``P0`` unused).
        sign: with ``compiled``, start from the sign-function solution (from scratch); ``False``:
            from ``P0`` and Bass's gains only.

    Returns:
        P (N, n, n) (nan where no acceptable solution exists) and a :class:`RiccatiInfo`
        whose ``residual`` is relative to ``||Q||``.
    """
    A, B, Q, R = _broadcast(A, B, Q, R)
    N = A.shape[0]
    compiled = COMPILED if compiled is None else (compiled and COMPILED)
    its = 0
    if P0 is not None:
        P0 = _batched(P0, N, A.shape[1:])
    if compiled:
        P, res, ok, it_each, resQ, method = care_compiled(A, B, Q, R, P0, newton_tol, max_iter,
                                                          sign=sign)
        its = int(it_each.max()) if N else 0
        ok &= res < tol
        if ok.all():
            return P, RiccatiInfo(ok=ok, residual=resQ, newton_iterations=its, n_scipy=0,
                                  method=method, route=route_of_method(method, ok))
    else:  # scipy's solver for every element (faster than a numpy Newton-Kleinman from P0)
        P = np.full(A.shape, np.nan)
        ok = np.zeros(N, bool)
        method = np.full(N, -1)
    route = route_of_method(method, ok)
    bad = np.nonzero(~ok)[0]
    if len(bad):
        Ab, Bb, Qb, Rb = A[bad], B[bad], Q[bad], R[bad]
        Ps = care_scipy(Ab, Bb, Qb, Rb)
        fin = np.all(np.isfinite(Ps), axis=(-2, -1))
        Ps = np.where(fin[:, None, None], Ps, 0.0)
        r = np.full(len(bad), np.inf)
        if np.any(fin):  # polish scipy's answer (its residual grows with ||P||); r: its residual
            Pp, r[fin], _ = newton_kleinman(Ab[fin], Bb[fin], Qb[fin], Rb[fin], Ps[fin],
                                            tol=newton_tol, max_iter=4)
            Ps[fin] = Pp
        good = fin & (r < tol)
        if np.any(good):
            g = np.nonzero(good)[0]
            good[g] = _hurwitz(Ab[g], Bb[g], Rb[g], Ps[g])
        P[bad] = np.where(good[:, None, None], _sym(Ps), np.nan)
        ok[bad] = good
        route[bad[good]] = ROUTES.index("scipy")
    resQ = np.full(N, np.inf)
    if np.any(ok):
        resQ[ok] = riccati_residual(A[ok], B[ok], Q[ok], R[ok], P[ok])
    return P, RiccatiInfo(ok=ok, residual=resQ, newton_iterations=its, n_scipy=len(bad),
                          method=method, route=route)
