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


def test_a_broken_hyperparameter_file_stops_the_evaluation(tmp_path, monkeypatch):
    """agents.evaluate reads SDRE's alpha from the yaml: a file that does not parse is an error
    the user sees, never a silent alpha of 0 (which would score Suppression's untuned SDRE)."""
    import yaml

    from agents import evaluate
    from agents.rl import hyperparams

    broken = tmp_path / "hyperparams.yaml"
    broken.write_text("tasks: {Suppression-A-v1: {sdre_alpha: [unclosed\n")
    monkeypatch.setattr(hyperparams, "load_hyperparams_file",
                        lambda path=broken: yaml.safe_load(open(path)))
    with pytest.raises(yaml.YAMLError):
        evaluate.main(["--env", "tss_gym/Suppression-A-v1", "--sdre", "--episodes", "1",
                       "--out", str(tmp_path / "out")])
    assert not (tmp_path / "out").exists()  # nothing scored
