"""Shape handling between the models and the compiled kernels of ``_fast``."""
from __future__ import annotations

import numpy as np

from . import _fast
from .equations import SingularConfigurationError


def climber_samples(profile_fn, t: float, dt: float, substeps: int) -> np.ndarray:
    """(substeps, 3, 3): (l1, l1_dot, l1_ddot) at each substep's start, middle and end."""
    h = dt / substeps
    times = t + h * (np.arange(substeps)[:, None] + np.array([0.0, 0.5, 1.0]))
    pos, vel, acc = profile_fn(times)
    return np.stack(np.broadcast_arrays(pos, vel, acc), axis=-1).astype(float)


def run_kernel(kernel, terms, x, Q, force_dim, prof, dt, substeps, flag, pars, l1_index, params):
    """Flatten the batch, call ``kernel`` and check the result (never return NaN)."""
    if not _fast.ENABLED:
        raise RuntimeError("compiled kernels need numba (pip install numba) and TSS_GYM_NUMBA != 0")
    x = np.asarray(x, dtype=float)
    shape = x.shape
    X = x.reshape(-1, shape[-1])
    if Q is None:
        Qb = np.zeros((X.shape[0], force_dim))
    else:
        Qb = np.asarray(Q, dtype=float)
        if Qb.shape != shape[:-1] + (force_dim,):
            Qb = np.broadcast_to(Qb, shape[:-1] + (force_dim,))
        Qb = Qb.reshape(-1, force_dim)
    out = kernel(terms, X, Qb, prof, dt / substeps, substeps, flag, pars)
    if not np.isfinite(out).all():
        raise SingularConfigurationError(
            "the RK4 step left the valid configurations (non-finite state): the climber reached "
            "a tether end or the step is too large")
    if l1_index is not None:
        l1 = out[:, l1_index]
        if np.any((l1 <= 0) | (l1 >= params.tether_length)):
            raise SingularConfigurationError(
                f"l1 left (0, {params.tether_length:g}) m during the step: the climber reached a tether end")
    return out.reshape(shape)
