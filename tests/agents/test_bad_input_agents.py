"""Agents-side paths that used to fall back silently: they now raise or record why."""
import subprocess

import numpy as np
import pytest

from agents.rl import provenance


def test_git_failure_is_recorded_with_its_reason(tmp_path, monkeypatch):
    commit, reason = provenance.git_commit_or_reason(tmp_path)  # not a repository
    assert commit is None and "git rev-parse failed" in reason

    def missing(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(subprocess, "run", missing)
    commit, reason = provenance.git_commit_or_reason(tmp_path)
    assert commit is None and "git unavailable" in reason


def test_git_commit_of_this_checkout():
    commit, reason = provenance.git_commit_or_reason()
    assert reason is None and len(commit.split("-")[0]) == 40


def test_sdre_names_a_nan_observation():
    import gymnasium as gym

    import tss_gym  # noqa: F401
    from agents import SDREPolicy

    env = gym.make("tss_gym/Libration-A-v0")
    obs, _ = env.reset(seed=1)
    bad = obs.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"observation.*not finite.*\[2\]"):
        SDREPolicy(env).predict(bad)
    with pytest.raises(ValueError, match=r"row 1"):
        SDREPolicy(env).predict(np.stack([obs, bad]))
