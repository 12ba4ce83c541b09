"""Gymnasium's and stable-baselines3's env checkers pass for every registered ID (the plain IDs
and the robust variants, whose noise, delay, lag, disturbance and drawn truth are seeded by
``reset(seed=...)`` as the checkers' determinism checks require).

Every warning either checker emits is collected; the only one allowed is explained below, any
other fails the test.
"""
import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

# Gymnasium's check_env re-creates the env from its spec in every declared render mode and renders
# once. In 'human' mode our renderer needs pygame or an interactive matplotlib backend; the test
# machine has neither (matplotlib runs on Agg), so the renderer says that nothing is shown. That is
# the documented behaviour of render_mode='human' on a headless machine, not a defect of the env.
ALLOWED = ("render_mode='human' needs pygame or an interactive matplotlib backend",)

import tss_gym  # noqa: E402  (registers the IDs)

REGISTERED = sorted(tss_gym.ENV_IDS) + sorted(tss_gym.ROBUST_IDS)


def _unexplained(records):
    return [str(w.message) for w in records if not any(a in str(w.message) for a in ALLOWED)]


@pytest.mark.parametrize("env_id", REGISTERED)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped)
    assert _unexplained(records) == []
    env.close()


@pytest.mark.parametrize("env_id", REGISTERED)
def test_sb3_check_env(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in records] == []
    env.close()


def test_make_with_module_prefix_in_a_fresh_interpreter():
    """gym.make("tss_gym:<ID>") imports tss_gym itself (gymnasium's "module:ID" form)."""
    import subprocess
    import sys

    code = ("import gymnasium as gym, sys; assert 'tss_gym' not in sys.modules; "
            "env = gym.make('tss_gym:tss_gym/Libration-A-v0'); "
            "print(type(env.unwrapped).__name__, env.unwrapped.task.dt)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["LibrationEnv", "240.0"]


def test_registration_is_idempotent_and_complete():
    import tss_gym

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # re-registering would warn "Overriding environment"
        tss_gym.register_envs()
    ids = {i for i in gym.registry if i.startswith("tss_gym/")}
    expected = {f"tss_gym/{t}-{f}-v0" for t in ("Libration", "ClimberTransit", "ClimberTransfer",
                                                 "FullOrbit", "Suppression") for f in "AC"}
    robust = {f"tss_gym/Robust{t}-{f}-v0" for t in ("Libration", "ClimberTransit",
                                                     "ClimberTransfer", "FullOrbit",
                                                     "Suppression") for f in "AC"}
    later = {f"tss_gym/{t}-{f}-v1" for t in ("FullOrbit", "Suppression", "ClimberTransfer")
             for f in "AC"} | {f"tss_gym/FullOrbit-{f}-v2" for f in "AC"}
    expected |= later
    robust |= {f"tss_gym/Robust{i.split('/')[1]}" for i in later}
    assert ids == expected | robust
    assert set(tss_gym.ENV_IDS) == expected and set(tss_gym.ROBUST_IDS) == robust
    for i in expected:
        env = gym.make(i)
        assert env.unwrapped.model.formulation == i.split("-")[1]
        assert env.unwrapped.params.orbit_radius == {"A": 42_522e3, "C": 47_522e3}[i.split("-")[1]]
