"""numba's on-disk cache, keyed on what a kernel inlines and not only on its own file.

numba invalidates a cached kernel when the source file of that kernel changes, but not when a
function it calls from another module changes: a kernel of the env step or of
``agents/_sdc_fast.py`` links ``tss_gym/dynamics/_fast.py`` and ``_generated.py`` in, so
regenerating the equations would leave it running the old ones. :class:`DependencyCacheLocator`
(installed by :mod:`tss_gym._jit` ahead of numba's own locators, for this project's files only)
stamps each cache entry with a hash of the kernel's file, the other modules of its directory,
every module of ``tss_gym/dynamics`` and ``tss_gym/_jit.py`` (the compile flags): any change to
them recompiles; so does a change of ``TSS_GYM_FASTMATH``.
"""
from __future__ import annotations

import glob
import hashlib
import os

_PACKAGE = os.path.dirname(os.path.abspath(__file__))  # tss_gym/
_ROOTS = (_PACKAGE, os.path.join(os.path.dirname(_PACKAGE), "agents"))
_DYNAMICS = os.path.join(_PACKAGE, "dynamics")
_FLAGS_FILE = os.path.join(_PACKAGE, "_jit.py")  # decides every kernel's compile flags

try:
    from numba.core import caching as _caching
    _BASE = _caching.InTreeCacheLocator
except (ImportError, AttributeError):  # pragma: no cover - numba missing or reorganized
    _caching = _BASE = None


def fastmath_requested() -> bool:
    """Whether the environment asks for fast-math (``TSS_GYM_FASTMATH=1``; default off): read by
    :mod:`tss_gym._jit` for the compile flags and here for the cache stamp."""
    return os.environ.get("TSS_GYM_FASTMATH", "0") == "1"


def _digest(paths: tuple[str, ...]) -> bytes:
    h = hashlib.sha256()
    for path in paths:
        h.update(path.encode())
        with open(path, "rb") as f:
            h.update(f.read())
    return h.digest()


_MEMO: dict = {}


def dependency_stamp(py_file: str) -> bytes:
    """Hash of ``py_file``, the other ``.py`` files of its directory, those of
    ``tss_gym/dynamics`` and ``tss_gym/_jit.py`` (memoized on their sizes and modification
    times)."""
    files = sorted(set(glob.glob(os.path.join(os.path.dirname(os.path.abspath(py_file)), "*.py"))
                       + glob.glob(os.path.join(_DYNAMICS, "*.py")) + [_FLAGS_FILE]))
    key = tuple((f, os.stat(f).st_mtime_ns, os.stat(f).st_size) for f in files)
    if key not in _MEMO:
        _MEMO[key] = _digest(tuple(files))
    # the compile flags that the environment chooses are part of what a kernel inlines
    return _MEMO[key] + (b"fastmath" if fastmath_requested() else b"ieee")


if _BASE is not None:
    class DependencyCacheLocator(_BASE):
        """numba's in-tree (``__pycache__``) locator with :func:`dependency_stamp` as the source
        stamp, for the functions of ``tss_gym/`` and ``agents/``."""

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            from numba.core import config
            if config.CACHE_DIR:  # NUMBA_CACHE_DIR, as numba's own locator would honour it
                self._cache_path = os.path.join(config.CACHE_DIR,
                                                self.get_suitable_cache_subpath(py_file))

        def get_source_stamp(self):
            return dependency_stamp(self._py_file)

        @classmethod
        def from_function(cls, py_func, py_file):
            path = os.path.abspath(py_file)
            if not any(path.startswith(root + os.sep) for root in _ROOTS):
                return None
            return super().from_function(py_func, py_file)
else:  # pragma: no cover
    DependencyCacheLocator = None


def install() -> bool:
    """Put :class:`DependencyCacheLocator` first in numba's locator list (before any of this
    project's kernels is decorated); False where numba's internals differ (the caller then
    compiles without the on-disk cache rather than risk a stale kernel)."""
    impl = getattr(_caching, "CacheImpl", None) or getattr(_caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if DependencyCacheLocator is None or not isinstance(classes, list):
        return False
    if DependencyCacheLocator not in classes:
        classes.insert(0, DependencyCacheLocator)
    return True
