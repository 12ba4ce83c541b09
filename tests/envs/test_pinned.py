"""Regression pin of every registered ID: seeded episodes must not change.

``tests/envs/data/pinned_trajectories.json`` (``tools/pin_trajectories.py``) holds, for each ID
of ``tss_gym.ENV_IDS`` and ``tss_gym.ROBUST_IDS``, the observations and rewards of
``reset(seed=123)`` followed by a fixed action sequence (for a robust ID also the true states and
the truth drawn at reset: every robust option is on, so the pin covers the draw, the observation
noise, the action delay, the actuator lag, the disturbance and J2), and how two constant-action
episodes from that reset end (step index, ``info['termination']``, return). A change to an ID's
dynamics, sensing, reward, observation, start or termination rule changes them and fails here:
that change must bump the ID's version (``-v1``) and pin the new IDs (``docs/CONTRIBUTING.md``).
Tolerances are rounding only: float32 observations to a few ulps, rewards and states to 1e-9
relative (the compiled and numpy routes agree to ~1e-13 over 25 steps and to ~2e-12 over the
episodes to their end, measured with ``TSS_GYM_NUMBA=0``); the drawn truth, the step index of
the end and its reason exactly.
"""
from __future__ import annotations

import importlib.util
import json
import pathlib

import numpy as np
import pytest

import tss_gym

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("pin_trajectories", ROOT / "tools" / "pin_trajectories.py")
pin = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pin)
PINNED = json.loads(pin.OUT.read_text())


REGISTERED = pin.registered_ids()


def test_every_id_is_pinned():
    assert set(REGISTERED) == set(tss_gym.ENV_IDS) | set(tss_gym.ROBUST_IDS)
    assert set(PINNED["trajectories"]) == set(REGISTERED)
    assert set(PINNED["terminations"]) == set(REGISTERED)
    assert all(set(v) == set(pin.ENDINGS) for v in PINNED["terminations"].values())
    assert PINNED["seed"] == pin.SEED and PINNED["steps"] == pin.STEPS


@pytest.mark.parametrize("env_id", REGISTERED)
def test_pinned_trajectory(env_id):
    ref = PINNED["trajectories"][env_id]
    obs, rew = pin.rollout(env_id)
    want_obs, want_rew = np.array(ref["observations"]), np.array(ref["rewards"])
    assert obs.shape == want_obs.shape and rew.shape == want_rew.shape
    np.testing.assert_allclose(obs, want_obs, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rew, want_rew, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("env_id", sorted(tss_gym.ROBUST_IDS))
def test_pinned_robust_truth_and_states(env_id):
    """The robust pins' truth and true states: the draw exactly (the same generator, the same
    arithmetic), the states to 1e-9 of the task's error scales (``task.scale``: angles 0.1 rad,
    the climber 1,000 km...), far above the routes' ~1e-13 and far below any change of the
    dynamics, the draw or the delay/lag/disturbance that drive them."""
    import gymnasium as gym

    ref = PINNED["trajectories"][env_id]
    _, _, states, truth = pin.rollout_with_states(env_id)
    assert truth == ref["truth"]
    assert truth["j2"] == tss_gym.ROBUST_OPTIONS["j2"]
    scale = gym.make(env_id).unwrapped.task.scale
    want = np.array(ref["states"])
    assert states.shape == want.shape
    np.testing.assert_allclose(states / scale, want / scale, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("ending", sorted(pin.ENDINGS))
@pytest.mark.parametrize("env_id", REGISTERED)
def test_pinned_termination(env_id, ending):
    """A constant-action episode run to its end: it ends at the pinned step, for the pinned
    reason (``info['termination']``), with the pinned return (the early-end penalty included)."""
    ref = PINNED["terminations"][env_id][ending]
    got = pin.constant_action_episode(env_id, ending)
    assert (got["steps"], got["termination"], got["truncated"]) == (
        ref["steps"], ref["termination"], ref["truncated"])
    assert got["return"] == pytest.approx(ref["return"], rel=1e-9)
    assert got["last_reward"] == pytest.approx(ref["last_reward"], rel=1e-9)
    np.testing.assert_allclose(got["observation_before_end"], ref["observation_before_end"],
                               rtol=1e-6, atol=1e-6)


def test_pinned_endings_cover_the_termination_rules():
    """Every ID has a pinned episode that ends by termination, every task family one that ends at
    the angle bound and each family with a free climber one at the climber limit, in plain and
    robust variants: a pin that slid to truncation would no longer test the rule."""
    reasons = {}
    for env_id, endings in PINNED["terminations"].items():
        name = env_id.split("/")[1]
        robust = name.startswith("Robust")
        family = name.removeprefix("Robust").split("-")[0]
        got = {e["termination"] for e in endings.values()}
        assert got - {None}, env_id
        reasons.setdefault((family, robust), set()).update(got)
    for (family, robust), got in reasons.items():
        assert "angle_bound" in got, (family, robust)
        if family in ("ClimberTransfer", "FullOrbit"):
            assert "climber_limit" in got, (family, robust)
    assert len(reasons) == 10
    # the -v1 rule of FullOrbit: the large torque ends at the bound where -v0 runs on
    for f in "AC":
        v0 = PINNED["terminations"][f"tss_gym/FullOrbit-{f}-v0"]["large_torque"]
        v1 = PINNED["terminations"][f"tss_gym/FullOrbit-{f}-v1"]["large_torque"]
        assert v0["termination"] == "climber_limit" and v1["termination"] == "angle_bound"
