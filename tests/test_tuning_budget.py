"""The ``tuning-budget`` block of docs/tuning.md (``docs/_scripts/tuning.py``) against its records:
each search's env steps and CPU time are its trials' sums, MPC's IPOPT time and env steps are its
points' sums, and every task's SDRE alpha grid is listed with its size."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests._docs_scripts import load_script

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rows():
    return load_script("tuning").budget_rows(ROOT)


def test_every_search_is_its_trials_sums(rows):
    """One row per search (a task may have several, e.g. at two training budgets), each with
    its trial count, env steps and CPU time summed over its trials."""
    files = sorted((ROOT / "docs" / "data" / "tuning").glob("*.json"))
    assert files
    want = []
    for f in files:
        for exp in json.loads(f.read_text())["experiments"]:
            # an errored trial records no steps or CPU time: it adds nothing
            want.append((exp["env_ids"][0].split("/")[-1], ", ".join(exp["algos"]),
                         len(exp["trials"]), sum(t["steps"] or 0 for t in exp["trials"]),
                         f"{sum(t['cpu_s'] or 0.0 for t in exp['trials']):.6g}"))
    got = [(r[0], r[1].partition(" search (")[0], r[2], r[4], f"{r[5]:.6g}")
           for r in rows if " search (" in r[1]]
    assert sorted(got) == sorted(want)


@pytest.mark.parametrize("folder, suffix", [("rerun", ""), ("", " (the -v0 benchmark)")])
def test_baseline_grids_are_listed_with_their_sizes(rows, folder, suffix):
    """Each benchmark's SDRE alpha grid, PD gain grid and MPC horizons: one row per task with
    its record's size, validation episodes and compute (the -v0 benchmark's labelled so)."""
    base = ROOT / "agents" / "pretrained" / folder

    def one(task, label):
        (row,) = [r for r in rows if r[0] == task and r[1] == label + suffix]
        return row

    for task, t in json.loads((base / "sdre_tuning.json").read_text()).items():
        row = one(task, "SDRE-alpha: alpha grid")
        assert row[2] == len(t["grid_omega0"]) and row[3] == t["validation_episodes"]
    pd_path = base / "pd_tuning.json"
    for task, t in (json.loads(pd_path.read_text()).items() if pd_path.exists() else ()):
        row = one(task, "PD: gain grid")
        assert row[2] == len(t["points"]) and row[3] == t["validation_episodes"]
    for task, t in json.loads((base / "mpc_tuning.json").read_text()).items():
        row = one(task, "MPC: horizons (IPOPT time)")
        assert row[5] == pytest.approx(sum(p["solve_s"] for p in t["points"]))
        assert row[4] == sum(p["decisions"] for p in t["points"])
