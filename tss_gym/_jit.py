"""The accelerator switch: whether, and with which flags, the project's kernels are compiled.

Every compiled kernel of the project (dynamics, env step, Riccati, SDC) is decorated with
:func:`jit`, so one place decides:

- ``ENABLED``: numba is importable and ``TSS_GYM_NUMBA`` is not ``0``. Otherwise :func:`jit`
  returns the function unchanged: a kernel written once runs as plain Python (slow, but the same
  arithmetic), and the callers pick their numpy or scipy routes by this flag.
- ``FASTMATH`` (``TSS_GYM_FASTMATH=1``, default off): the kernels that ask for it
  (``jit(fastmath=True)``, the default) compile with :data:`FASTMATH_FLAGS`; the others, and all
  of them when it is off, with exact IEEE arithmetic.
- ``CACHE``: compiled kernels are kept on disk (numba's cache, ``__pycache__`` or
  ``NUMBA_CACHE_DIR``) under the dependency-stamped locator of :mod:`tss_gym._numba_cache`;
  off where that locator cannot be installed (numba's own key would miss a change of the
  generated equations).
- ``PARALLEL_MIN_ROWS`` (``TSS_GYM_NUMBA_PARALLEL=1``): batches of at least this many rows run
  on numba's threads; ``None`` (the default): always the serial kernels.

Fast-math and reproducibility: off by default, because it makes the last bits of a trajectory
depend on how the kernels were compiled. A compiled kernel links its callees in and optimizes
them again in its own module, but where the callee was compiled first in the same process the
call runs the callee's own copy, whereas a kernel loaded from the disk cache runs its re-optimized
copy. With ``contract`` (fused multiply-add) the two copies fuse different products, so two
kernels of the same RK4 (the env's fused step and ``simulate(..., "rk4")``), or the same kernel in
two processes, differed by 1e-12 of a near-zero state component, depending on which process had
compiled what first; on a tumbling trajectory that grows to any size. The same holds for
``reassoc`` together with ``nsz`` (with or without ``arcp``/``afn``/``nnan``/``ninf``): the
compiling and the cache-loading process of ``tests/dynamics/test_numba_cache.py`` differ. The sets
that keep the bits there (``nsz``, ``arcp`` and ``afn``, with or without ``nnan``/``ninf``;
``reassoc`` alone) did not make the RK4 kernels measurably faster: LLVM reassociates only with
``reassoc`` and ``nsz`` together. Splicing the per-state callees into the batch kernels at numba
IR level (``inline='always'``, one function for LLVM per kernel) does not change that: with
``{nsz, reassoc, arcp, afn}``, with or without ``contract``, the two processes still differ. It
is what made exact arithmetic as fast as the earlier fast-math kernels. With exact IEEE arithmetic every route gives the same bytes for
the same seed (``studies/benchmarks/run.py`` states the switch beside its numbers).
``TSS_GYM_FASTMATH=1`` opts in to :data:`FASTMATH_FLAGS`:
``contract``, ``afn`` (approximate-function identities), ``arcp`` (reciprocals) and ``nsz``
(the sign of zero), never ``reassoc`` (summation order) nor ``nnan``/``ninf`` (the NaN and inf
checks stay valid); the results then agree with the numpy routes at rounding level only.
"""
from __future__ import annotations

import os

from ._numba_cache import fastmath_requested as _fastmath_requested

try:
    import numba
except ImportError:  # pragma: no cover - numba is a core dependency; kept for broken installs
    numba = None

#: Compile the kernels (numba importable and ``TSS_GYM_NUMBA`` not ``0``).
ENABLED: bool = numba is not None and os.environ.get("TSS_GYM_NUMBA", "1") != "0"

#: Fast-math on the kernels that allow it (``TSS_GYM_FASTMATH=1``; default off, see above).
FASTMATH: bool = _fastmath_requested()

#: LLVM fast-math flags of ``jit(fastmath=True)`` when :data:`FASTMATH` is on.
FASTMATH_FLAGS: frozenset = frozenset({"nsz", "arcp", "contract", "afn"})

#: With ``TSS_GYM_NUMBA_PARALLEL=1``, batches of at least this many rows run on numba's threads
#: (each row's arithmetic is the same either way). Off by default: on a machine whose cores are
#: busy with other work, a threaded call waits for its slowest, descheduled thread and runs
#: several times slower than the serial kernel.
PARALLEL_MIN_ROWS: int | None = (256 if os.environ.get("TSS_GYM_NUMBA_PARALLEL", "0") == "1"
                                 else None)

if ENABLED:
    from ._numba_cache import install as _install_cache_locator

    #: Kernels cached on disk under the dependency-stamped locator.
    CACHE: bool = _install_cache_locator()
    # Threading layer of the threaded kernels, unless NUMBA_THREADING_LAYER chooses: numba's
    # 'workqueue' (GNU OpenMP's spinning threads ran 5-8x slower than serial on a loaded 2-core
    # machine; workqueue ran faster than serial there). Not safe for concurrent threaded calls
    # from several Python threads; the threaded kernels are opt-in (TSS_GYM_NUMBA_PARALLEL=1).
    if "NUMBA_THREADING_LAYER" not in os.environ and numba.config.THREADING_LAYER == "default":
        numba.config.THREADING_LAYER = "workqueue"
    prange = numba.prange
else:
    CACHE = False
    prange = range


def flags(fastmath: bool = True, parallel: bool = False, inline: str = "never") -> dict:
    """The keyword arguments of ``numba.njit`` for a project kernel: ``error_model='numpy'`` (a
    division by zero, e.g. a singular mass matrix, gives inf/NaN, which the callers report,
    instead of raising from inside the kernel), the cache policy, and :data:`FASTMATH_FLAGS`
    where ``fastmath`` is asked for and :data:`FASTMATH` is on."""
    return dict(cache=CACHE, error_model="numpy", parallel=bool(parallel), inline=inline,
                fastmath=set(FASTMATH_FLAGS) if (fastmath and FASTMATH) else False)


def jit(fn=None, *, fastmath: bool = True, parallel: bool = False, inline: str = "never"):
    """Compile ``fn`` with the project's flags (:func:`flags`) when :data:`ENABLED`, else return
    it unchanged. Use as ``@jit`` or ``@jit(fastmath=False)``; ``fastmath=False`` for code whose
    results must be exact IEEE arithmetic (kinematics, linear algebra with pivot decisions);
    ``inline='always'`` splices a small helper into each caller (numba IR level: the same
    operations in the same order)."""
    def wrap(f):
        if not ENABLED:
            return f
        return numba.njit(**flags(fastmath, parallel, inline))(f)
    return wrap if fn is None else wrap(fn)


def num_threads() -> int:
    """numba's thread count for the threaded kernels (1 without compiled kernels)."""
    return numba.get_num_threads() if ENABLED else 1


def overload_entry(kernel, args):
    """The compiled entry point of ``kernel``'s overload for exactly the numba types of
    ``args`` (None if that overload is not compiled yet, or ``kernel`` is no dispatcher), which
    runs it without the dispatcher's per-call typing of every argument. The caller passes
    arguments of those types only: the same array objects, or arrays of the same dtype, number
    of dimensions, layout and write flag."""
    overloads = getattr(kernel, "overloads", None)
    if overloads is None:
        return None
    cres = overloads.get(tuple(kernel.typeof_pyval(a) for a in args))
    return None if cres is None else cres.entry_point
