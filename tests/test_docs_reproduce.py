"""The docs scripts reproduce the committed pages from the committed data: each script writes
its blocks into a copy of the pages (README.md, docs/benchmark.md, docs/agents.md,
docs/optimal.md) beside a copy of the data, and every page must come out byte for byte as
committed (a number edited by hand, or data changed without rerunning the script, fails)."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = ("README.md", "docs/benchmark.md", "docs/agents.md", "docs/optimal.md")
#: what the scripts read: the benchmark's CSV and tuning files, the shipped agents' records (and
#: their zips, which the shipped table lists), the evaluations, the optimum's measurements
DATA = ("agents/pretrained/*.csv", "agents/pretrained/*.json", "agents/pretrained/*.zip",
        "agents/pretrained/eval/*.json", "agents/pretrained/eval/*.png", "docs/data/*.json",
        "docs/data/tuning/*.json",
        "agents/pretrained/rerun/*.csv", "agents/pretrained/rerun/*.json",
        "agents/pretrained/rerun/sweep/runs/*/run.json")


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    copy = tmp_path_factory.mktemp("repo")
    for pattern in PAGES + DATA:
        for src in ROOT.glob(pattern):
            dst = copy / src.relative_to(ROOT)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
    for page in PAGES:  # the blocks emptied first: only the scripts can fill them again
        path = copy / page
        path.write_text(_emptied(path.read_text()))
    for script in SCRIPTS:
        extra = ["--no-figure"] if script == "benchmark" else []
        out = subprocess.run([sys.executable, str(ROOT / "docs" / "_scripts" / f"{script}.py"),
                              "--root", str(copy), *extra], capture_output=True, text=True,
                             timeout=900)
        assert out.returncode == 0, f"{script}.py: {out.stderr}"
    return copy


#: blocks the three scripts write, emptied in the copy; the others (the learning curves' and
#: other pages' blocks) are left as committed
WRITTEN = ("benchmark-headline", "results", "benchmark-tasks", "benchmark-same-episodes",
           "benchmark-aggregate", "benchmark-sdre", "benchmark-solvers",
           "benchmark-mpc-protocol", "benchmark-goals", "benchmark-runs", "benchmark-settings",
           "benchmark-v0",
           "optimal-solves",
           "optimal-mpc-free-orbit", "optimal-success", "optimal-precision")
#: the scripts this test runs; the other data scripts' blocks: tests/test_docs.py (``RENDERED``,
#: the curves' script while its data is exported)
SCRIPTS = ("benchmark", "agents_page", "optimal")


def _emptied(text: str) -> str:
    import re
    for name in WRITTEN:
        text = re.sub(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", r"\1\2", text,
                      flags=re.S)
    # the agents block's tables (the prose around them stays)
    return re.sub(r"(<!-- table (\S+) -->\n).*?(<!-- /table \2 -->)", r"\1\3", text, flags=re.S)


@pytest.mark.parametrize("page", PAGES)
def test_the_scripts_reproduce_the_committed_page(rendered, page):
    committed = (ROOT / page).read_text()
    assert _emptied(committed) != committed  # the page has blocks this test emptied
    assert (rendered / page).read_text() == committed, (
        f"{page} differs from what docs/_scripts/*.py write from the committed data: rerun them")


def test_every_block_of_these_scripts_is_emptied_and_rewritten():
    """Every block the three scripts own is in ``WRITTEN`` (emptied, so only a script can fill it
    again), and every block written from committed data by a docs script is reproduced here or
    by tests/test_docs.py."""
    from tests.test_docs import RENDERED, rb
    owned = {name for name, (_, cmd) in rb.BLOCKS.items()
             if cmd in {f"python docs/_scripts/{s}.py" for s in SCRIPTS}}
    assert owned - {"agents"} == set(WRITTEN)  # the agents block: its tables are emptied
    for name, (_, cmd) in rb.BLOCKS.items():
        if cmd.startswith("python docs/_scripts/"):
            script = cmd.split("/")[-1].removesuffix(".py")
            assert script in SCRIPTS + RENDERED + ("curves",), (name, cmd)


def test_the_same_episode_tables_are_over_the_optimums_episodes():
    """The committed same-episode table's cells are the means over exactly the optimum's test
    episodes of each task, recomputed here from the CSV."""
    import csv
    import re

    import numpy as np
    rows = list(csv.DictReader((ROOT / "agents/pretrained/rerun/benchmark.csv").open()))
    text = (ROOT / "docs/benchmark.md").read_text()
    block = text.split("<!-- BEGIN benchmark-same-episodes -->")[1].split("On MPC's episodes")[0]
    table = [ln for ln in block.splitlines() if ln.startswith("|")]
    head = [c.strip() for c in table[0].split("|")[1:-1]]
    col = head.index("tuned SDRE")
    checked = 0
    for line in table[2:]:
        cells = [c.strip() for c in line.split("|")[1:-1]]
        task = cells[0]
        eps = {r["episode_seed"] for r in rows if r["task"] == task and r["algo"] == "optimal"}
        sdre = [float(r["cost"]) for r in rows if r["task"] == task
                and r["algo"] == "sdre_tuned" and r["episode_seed"] in eps]
        assert int(cells[1]) == len(eps) == len(sdre) > 0
        shown = float(re.match(r"[-+0-9.e]+", cells[col]).group(0))
        assert shown == float(f"{np.mean(sdre):.4g}"), task
        checked += 1
    assert checked == len({r["task"] for r in rows})


def test_the_mpc_protocol_table_counts_the_committed_episodes():
    """The committed MPC protocol table, recomputed here from the CSV and ``mpc_tuning.json``:
    per task of the benchmark the validation episodes of each horizon, the test episodes, the
    missing ones against the protocol's targets, and the IPOPT hours they would take at the
    committed per-episode times (a task MPC never played: the -v0 benchmark's on the same
    dynamics; '-' where neither has any)."""
    import csv
    import json

    from agents.benchmark.config import DEFAULT_MPC_EPISODES
    from agents.control.mpc.defaults import DEFAULT_MPC_HORIZON, PROTOCOL_MPC_VALIDATION_EPISODES
    every = list(csv.DictReader((ROOT / "agents/pretrained/rerun/benchmark.csv").open()))
    rows = [r for r in every if r["algo"] == "mpc"]
    tuning = json.loads((ROOT / "agents/pretrained/rerun/mpc_tuning.json").read_text())
    v0_rows = [r for r in csv.DictReader((ROOT / "agents/pretrained/benchmark.csv").open())
               if r["algo"] == "mpc" and r["solver_s"]]
    v0_tuning = json.loads((ROOT / "agents/pretrained/mpc_tuning.json").read_text())
    text = (ROOT / "docs/benchmark.md").read_text()
    block = text.split("<!-- BEGIN benchmark-mpc-protocol -->")[1].split("<!-- END")[0]
    table = [ln for ln in block.splitlines() if ln.startswith("|")]
    assert f"target {PROTOCOL_MPC_VALIDATION_EPISODES} each" in table[0]
    assert f"test episodes (target {DEFAULT_MPC_EPISODES})" in table[0]

    def hours(h):
        return "-" if h is None else f"{h:.2f}"

    seen = set()
    for line in table[2:]:
        task, per, chosen, n_test, miss_v, miss_t, cell = [c.strip() for c in
                                                            line.split("|")[1:-1]]
        points = sorted(tuning.get(task, {}).get("points", []), key=lambda p: p["horizon"])
        assert per == (", ".join(f"{p['horizon']}: {p['validation_episodes']}" for p in points)
                       or "-")
        assert chosen == str(tuning.get(task, {}).get("chosen_horizon") or "-")
        secs = [float(r["solver_s"]) for r in rows if r["task"] == task]
        assert int(n_test) == len(secs) == len({r["episode"] for r in rows if r["task"] == task})
        v0_task = task.rsplit("-v", 1)[0] + "-v0"  # the same dynamics in the -v0 benchmark
        v0_points = {p["horizon"]: p for p in v0_tuning.get(v0_task, {}).get("points", [])}
        v0_secs = [float(r["solver_s"]) for r in v0_rows if r["task"] == v0_task]
        fallback = not points and not secs and v0_task != task
        if points or secs:
            gaps = [max(0, PROTOCOL_MPC_VALIDATION_EPISODES - p["validation_episodes"])
                    for p in points]
            val_h = sum(g * p["solve_s"] / p["validation_episodes"]
                        for g, p in zip(gaps, points)) / 3600
        else:  # MPC never ran here: every episode missing, at the -v0 benchmark's times
            gaps = [PROTOCOL_MPC_VALIDATION_EPISODES] * len(DEFAULT_MPC_HORIZON)
            val_h = (sum(PROTOCOL_MPC_VALIDATION_EPISODES * v0_points[h]["solve_s"]
                         / v0_points[h]["validation_episodes"] for h in DEFAULT_MPC_HORIZON) / 3600
                     if fallback and all(h in v0_points for h in DEFAULT_MPC_HORIZON) else None)
        assert int(miss_v) == sum(gaps)
        assert int(miss_t) == max(0, DEFAULT_MPC_EPISODES - len(secs))
        pick = [p for p in points if str(p["horizon"]) == chosen]
        per_test = (sum(secs) / len(secs) if secs else
                    pick[0]["solve_s"] / pick[0]["validation_episodes"] if pick else
                    sum(v0_secs) / len(v0_secs) if fallback and v0_secs else None)
        test_h = (None if per_test is None and int(miss_t)
                  else int(miss_t) * (per_test or 0.0) / 3600)
        both = None if val_h is None or test_h is None else val_h + test_h
        assert cell == f"{hours(both)} ({hours(val_h)} + {hours(test_h)})", task
        seen.add(task)
    assert seen == set(tuning) | {r["task"] for r in every}
    short = any(r[4] != "0" or r[5] != "0" for r in
                ([c.strip() for c in ln.split("|")[1:-1]] for ln in table[2:]))
    assert ("fall short of the protocol" in block) == short
