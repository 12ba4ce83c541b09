"""Compile the numba kernels the suite uses, in parallel parts, before the test workers start.

numba compiles a kernel on its first call and caches it on disk (``tss_gym/_numba_cache``). On a
fresh checkout every pytest-xdist worker would otherwise compile the same kernels at the same
time (minutes of duplicated work); ``tests/conftest.py`` runs ``python -m tests._warmup PART`` for
each part in :data:`PARTS` side by side (one process per part, disjoint sets of kernels) so that
the workers load them from the cache. On a warm cache a part takes seconds.

Each part plays one step of a few envs and one SDRE decision on them: the single env's fused step
(fixed, prescribed and free climber, full model), the vector env's batch step, the sensing route
of the robust variants, and SDRE's decision kernels (with a fixed and a prescribed climber; an observation decoded in
the kernel's call and one decoded before it).
"""
from __future__ import annotations

import sys
import time
import warnings

#: part -> [(what, env ID)]; "single", "vector", "sdre": which path the env ID exercises.
#: The parts are balanced on their cold compile times (about two minutes each on one core).
PARTS = {
    "reduced": [("single", "tss_gym/Libration-A-v0"), ("single", "tss_gym/ClimberTransit-A-v0"),
                ("sdre", "tss_gym/Libration-A-v0"), ("sdre", "tss_gym/ClimberTransit-C-v0")],
    "full": [("single", "tss_gym/FullOrbit-A-v2"), ("vector", "tss_gym/Libration-A-v0"),
             ("vector", "tss_gym/ClimberTransit-C-v0"), ("vector", "tss_gym/FullOrbit-A-v2"),
             ("single", "tss_gym/RobustLibration-A-v0"),
             ("single", "tss_gym/RobustFullOrbit-A-v2")],
}


def warm(part: str, printer=print) -> None:
    """Play the steps and decisions of ``part`` (compiling what they need)."""
    if part not in PARTS:
        raise ValueError(f"part = {part!r} must be one of {sorted(PARTS)}")
    import gymnasium as gym
    import tss_gym  # noqa: F401  (registers the IDs)
    from agents import SDREPolicy

    for what, env_id in PARTS[part]:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # deprecated older IDs
            if what == "vector":
                env = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point")
            else:
                env = gym.make(env_id)
        obs, _ = env.reset(seed=0)
        if what == "sdre":  # the env's float32 observation (one compiled call) and a float64 one
            policy = SDREPolicy(env)
            policy.predict(obs.astype("float64"))
            env.step(policy.predict(obs)[0])
        else:
            env.step(env.action_space.sample())
        env.close()
        printer(f"warm-up {part}: {what} {env_id} {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    warm(sys.argv[1])
