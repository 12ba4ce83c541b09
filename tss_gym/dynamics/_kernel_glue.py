"""Shape handling between the models and the compiled kernels of ``_fast``."""
from __future__ import annotations

import numpy as np

from .. import _jit
from . import _fast
from .equations import SingularConfigurationError


def climber_samples(profile_fn, t, dt: float, substeps: int) -> np.ndarray:
    """(P, substeps, 3, 3): (l1, l1_dot, l1_ddot) at each substep's start, middle and end;
    ``t`` a scalar (P = 1) or one start time per state of the batch (P = its size)."""
    h = dt / substeps
    t = np.asarray(t, dtype=float).reshape(-1)
    times = t[:, None, None] + h * (np.arange(substeps)[:, None] + np.array([0.0, 0.5, 1.0]))
    pos, vel, acc = profile_fn(times)
    return np.stack(np.broadcast_arrays(pos, vel, acc), axis=-1).astype(float)


def run_kernel(kernel, terms, x, Q, force_dim, prof, dt, substeps, flag, pars, l1_index, params,
               on_failure: str = "raise", climber_stage_check: bool = False):
    """Flatten the batch, call ``kernel`` (its threaded twin for large batches) and check the
    result (never return NaN silently): a row that is not finite, or whose climber left
    ``(0, L)``, raises :class:`SingularConfigurationError` (``on_failure='raise'``) or comes back
    all NaN (``on_failure='nan'``, for batches whose rows fail independently).
    ``climber_stage_check``: the kernel also fails a row whose free climber is outside (0, L) at
    an RK4 stage (``_fast._reduced_rk4_state``)."""
    if not _jit.ENABLED:
        raise RuntimeError("compiled kernels need numba (pip install numba) and TSS_GYM_NUMBA != 0")
    x = np.asarray(x, dtype=float)
    shape = x.shape
    X = x.reshape(-1, shape[-1])
    if len(shape) == 1 and Q is not None and np.shape(Q) == (force_dim,):  # one state: the env's step
        Qb = np.asarray(Q, dtype=float).reshape(1, force_dim)
    elif Q is None:
        Qb = np.zeros((X.shape[0], force_dim))
    else:
        Qb = np.asarray(Q, dtype=float)
        if Qb.shape != shape[:-1] + (force_dim,):
            Qb = np.broadcast_to(Qb, shape[:-1] + (force_dim,))
        Qb = Qb.reshape(-1, force_dim)
    if not Qb.flags.c_contiguous:
        Qb = np.ascontiguousarray(Qb)
    if prof.shape[0] not in (1, X.shape[0]):
        raise ValueError(f"t has {prof.shape[0]} entries for a batch of {X.shape[0]} states")
    if _jit.PARALLEL_MIN_ROWS is not None and X.shape[0] >= _jit.PARALLEL_MIN_ROWS:
        kernel = _fast.PARALLEL[kernel]
    out = kernel(terms, X, Qb, prof, dt / substeps, substeps, flag, bool(climber_stage_check),
                 pars)
    bad = None
    finite = np.isfinite(out)
    if not finite.all():
        bad = ~finite.all(axis=1)
        msg = ("the RK4 step left the valid configurations (non-finite state): the climber "
               "reached a tether end or the step is too large")
    if l1_index is not None:
        l1 = out[:, l1_index]
        off = (l1 <= 0) | (l1 >= params.tether_length)
        if off.any():
            bad = off if bad is None else bad | off
            msg = (f"l1 left (0, {params.tether_length:g}) m during the step: the climber reached "
                   "a tether end")
    if bad is not None:
        if on_failure == "raise":
            raise SingularConfigurationError(msg)
        out[bad] = np.nan
    return out.reshape(shape)
