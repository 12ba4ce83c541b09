"""The on-disk kernel cache is keyed on what a kernel inlines (``tss_gym/_numba_cache``):
numba's own key is the kernel's file alone, which would keep a fused-step kernel running the old
equations after ``_generated.py`` changes."""
import os

import pytest

from tss_gym import _jit, _numba_cache
from tss_gym.dynamics import _fast

pytestmark = pytest.mark.skipif(not _jit.ENABLED, reason="needs numba")


def test_project_kernels_use_the_dependency_locator():
    from agents.control.sdre import _care_kernels, _sdc_fast
    assert _jit.CACHE
    for kernel in (_fast.reduced_rk4, _fast.full_rk4, _care_kernels._care_kernel,
                   _sdc_fast._decide_kernel):
        assert isinstance(kernel._cache._impl.locator, _numba_cache.DependencyCacheLocator)


def test_stamp_follows_dependencies(tmp_path, monkeypatch):
    dynamics, envs = tmp_path / "dynamics", tmp_path / "envs"
    dynamics.mkdir()
    envs.mkdir()
    (dynamics / "_generated.py").write_text("def f(x):\n    return x\n")
    (envs / "_kernel.py").write_text("# calls f\n")
    (envs / "other.py").write_text("x = 1\n")
    monkeypatch.setattr(_numba_cache, "_DYNAMICS", str(dynamics))
    kernel_file = str(envs / "_kernel.py")
    s0 = _numba_cache.dependency_stamp(kernel_file)
    assert _numba_cache.dependency_stamp(kernel_file) == s0  # deterministic
    (dynamics / "_generated.py").write_text("def f(x):\n    return 2 * x\n")  # an inlined callee
    s1 = _numba_cache.dependency_stamp(kernel_file)
    assert s1 != s0
    (envs / "other.py").write_text("x = 2\n")  # a module beside the kernel
    s2 = _numba_cache.dependency_stamp(kernel_file)
    assert s2 not in (s0, s1)
    monkeypatch.setenv("TSS_GYM_FASTMATH", "1")  # compile flags chosen by the environment
    assert _numba_cache.dependency_stamp(kernel_file) != s2


def test_locator_only_for_project_files(tmp_path):
    outside = tmp_path / "user_module.py"
    outside.write_text("def g():\n    return 1\n")
    ns = {}
    exec(compile(outside.read_text(), str(outside), "exec"), ns)
    assert _numba_cache.DependencyCacheLocator.from_function(ns["g"], str(outside)) is None
    inside = os.path.join(os.path.dirname(_fast.__file__), "_fast.py")
    loc = _numba_cache.DependencyCacheLocator.from_function(_fast.reduced_rk4.py_func, inside)
    assert loc is not None and loc.get_source_stamp() == _numba_cache.dependency_stamp(inside)


_ROLLOUT = r"""
import numpy as np, gymnasium as gym
import tss_gym
from tss_gym.dynamics import CircularModel, FullModel, rk4_step
from tss_gym import _jit
for env_id in ("tss_gym/Libration-C-v0", "tss_gym/ClimberTransfer-A-v0"):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    rows, rewards = [obs], []
    for k in range(30):
        action = np.full(env.action_space.shape, 0.3 * np.cos(k), env.action_space.dtype)
        obs, reward, terminated, truncated, _ = env.step(action)
        rows.append(obs)
        rewards.append(reward)
    print(env_id, np.asarray(rows).tobytes().hex(), np.asarray(rewards, float).tobytes().hex())
rng = np.random.default_rng(0)
x = np.zeros((32, 4))
x[:, :2] = rng.uniform(-0.3, 0.3, (32, 2))
x[:, 2:] = rng.uniform(-1e-3, 1e-3, (32, 2))
print("rk4 reduced", rk4_step(CircularModel(formulation="C"), 0.0, x, None, 10.0, 4).tobytes().hex())
full = FullModel()
y = np.repeat(full.initial_state()[None], 8, 0)
y[:, 2:4] += rng.uniform(-0.2, 0.2, (8, 2))  # theta1, theta2
print("rk4 full", rk4_step(full, 0.0, y, None, 10.0, 4).tobytes().hex())
print("compiled", bool(_jit.ENABLED))
"""


def test_compiled_and_cache_loaded_kernels_give_the_same_bits(tmp_path):
    """A process that compiles the kernels and one that loads them from the disk cache give the
    same trajectories, bit for bit (same seed, same numbers in every process)."""
    import subprocess
    import sys
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba_cache"))
    env.pop("TSS_GYM_NUMBA", None)
    outputs = []
    for _ in range(2):  # the first compiles into the empty cache, the second loads from it
        run = subprocess.run([sys.executable, "-c", _ROLLOUT], env=env, capture_output=True,
                             text=True, timeout=900)
        assert run.returncode == 0, run.stderr[-2000:]
        outputs.append(run.stdout)
    assert "compiled True" in outputs[0]
    assert any(f.name.endswith(".nbi") for f in (tmp_path / "numba_cache").rglob("*")), \
        "the first process wrote no cache: the second did not load one"
    for first, second in zip(outputs[0].splitlines(), outputs[1].splitlines()):
        assert first == second, f"the compiling and the cache-loading process differ: {first[:40]}"
    assert len(outputs[0].splitlines()) == len(outputs[1].splitlines())
