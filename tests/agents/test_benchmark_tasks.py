"""The benchmark's default task set: every task and formulation at its newest version (the -v1
Suppression and ClimberTransfer and the -v2 FullOrbit in place of their earlier versions), what
``python -m agents.sweep`` trains when no ``--env`` is given; a -v0 still runs when named."""
from __future__ import annotations

import pytest

import tss_gym
from agents.evaluation.envs import BENCHMARK_IDS, latest_ids
from agents.rl import sweep as rl_sweep


def test_benchmark_ids_are_the_newest_version_of_every_task():
    tasks = {i.split("/")[1].rsplit("-", 1)[0] for i in tss_gym.ENV_IDS}  # 'FullOrbit-A', ...
    assert len(BENCHMARK_IDS) == len(tasks) == 10
    assert {i.split("/")[1].rsplit("-", 1)[0] for i in BENCHMARK_IDS} == tasks
    for task, newest in (("Suppression", 1), ("ClimberTransfer", 1), ("FullOrbit", 2)):
        for f in ("A", "C"):
            assert f"tss_gym/{task}-{f}-v{newest}" in BENCHMARK_IDS
            for older in range(newest):
                assert f"tss_gym/{task}-{f}-v{older}" not in BENCHMARK_IDS
    for task in ("Libration", "ClimberTransit"):
        assert {f"tss_gym/{task}-A-v0", f"tss_gym/{task}-C-v0"} <= set(BENCHMARK_IDS)
    assert list(BENCHMARK_IDS) == sorted(BENCHMARK_IDS)


def test_latest_ids_compares_versions_as_numbers():
    ids = ["x/T-A-v2", "x/T-A-v10", "x/T-A-v0", "x/U-C-v0"]
    assert latest_ids(ids) == ("x/T-A-v10", "x/U-C-v0")
    with pytest.raises(ValueError, match="env_id = 'x/T-A' must end in -v<N>"):
        latest_ids(["x/T-A"])


def test_sweep_trains_the_benchmark_ids_by_default_and_a_named_v0(monkeypatch):
    seen = []

    def fake_sweep(env_ids, *args, **kwargs):
        seen.append(list(env_ids))
        return []
    monkeypatch.setattr(rl_sweep, "sweep", fake_sweep)
    assert rl_sweep.main([]) == 0
    assert seen[-1] == list(BENCHMARK_IDS)
    assert rl_sweep.main(["--env", "tss_gym/FullOrbit-A-v0"]) == 0
    assert seen[-1] == ["tss_gym/FullOrbit-A-v0"]
