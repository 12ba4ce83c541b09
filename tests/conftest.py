"""Suite-wide guard: no test may leave Gymnasium patched for the tests after it in its worker."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium
import pytest

_TIME_LIMIT = gymnasium.wrappers.TimeLimit


@pytest.hookimpl(trylast=True)
def pytest_runtest_teardown(item):
    # rl_zoo3 (on import) swaps in a TimeLimit that adds ``TimeLimit.truncated`` to every info
    # (gym.make wraps with ``gymnasium.wrappers.TimeLimit``); later comparisons with
    # SyncVectorEnv would then fail in whichever test ran next in this worker
    if gymnasium.wrappers.TimeLimit is not _TIME_LIMIT:
        gymnasium.wrappers.TimeLimit = _TIME_LIMIT
        pytest.fail(f"{item.nodeid} left gymnasium.wrappers.TimeLimit replaced "
                    "(importing rl_zoo3 in-process does this; run it in a subprocess)",
                    pytrace=False)


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session):
    """With pytest-xdist workers (``-n N``), compile the numba kernels first, in parallel
    disjoint parts (``tests/_warmup.py``), so the workers load them from the on-disk cache
    instead of each compiling them again. ``TSS_GYM_TEST_WARMUP=0`` skips it."""
    config = session.config
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None) \
            or os.environ.get("TSS_GYM_TEST_WARMUP", "1") == "0":
        return
    from tests import _warmup
    from tss_gym import _jit
    if not _jit.ENABLED:
        return
    root = Path(__file__).resolve().parents[1]
    t0 = time.perf_counter()
    procs = {part: subprocess.Popen([sys.executable, "-m", "tests._warmup", part], cwd=root,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for part in _warmup.PARTS}
    write = config.get_terminal_writer().line
    for part, proc in procs.items():
        out, err = proc.communicate(timeout=1800)
        if proc.returncode != 0:  # said, not hidden: the workers then compile what they need
            write(f"kernel warm-up part {part!r} failed (exit {proc.returncode}): "
                  + (err.strip().splitlines() or ["no output"])[-1])
    write(f"kernel warm-up ({', '.join(_warmup.PARTS)}, in parallel): "
          f"{time.perf_counter() - t0:.0f} s")
