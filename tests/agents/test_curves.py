"""studies.curves: the seeds' curves on a common grid, their median and band, the figure; the
docs script's table from the exported data."""
from __future__ import annotations

import json

import numpy as np
import pytest

from studies import curves
from tests._docs_scripts import load_script

curves_docs = load_script("curves")


def _run(tmp_path, seed, costs, cpu_per_point, env_id="tss_gym/Libration-A-v0", algo="ppo",
         **record):
    d = tmp_path / "runs" / f"{algo}_{env_id.split('/')[-1]}_seed{seed}"
    d.mkdir(parents=True)
    curve = [{"steps": 1000 * k, "learn_s": cpu_per_point * k, "learn_cpu_s": cpu_per_point * k,
              "cost": c} for k, c in enumerate(costs)]
    (d / "run.json").write_text(json.dumps({"env_id": env_id, "algo": algo, "seed": seed,
                                            "eval_episodes": 2, "task_env_kwargs": {},
                                            "curve": curve, **record}))


def test_grid_median_and_band(tmp_path):
    _run(tmp_path, 0, [10, 8, 6], 1.0)
    _run(tmp_path, 1, [12, 6, 2], 2.0)  # slower per point: reaches 4 s of CPU
    _run(tmp_path, 2, [11, 7, 4], 1.0)
    runs = curves.load_curves(tmp_path)[("tss_gym/Libration-A-v0", "ppo")]
    assert [r["seed"] for r in runs] == [0, 1, 2]
    g, med, lo, hi = curves.summary(runs, "steps", n=3)
    np.testing.assert_allclose(g, [0, 1000, 2000])
    np.testing.assert_allclose(med, [11, 7, 4])
    np.testing.assert_allclose(lo, [10, 6, 2])
    np.testing.assert_allclose(hi, [12, 8, 6])
    # on CPU time the common grid ends where the fastest-ending seed ends (2 s), interpolated
    g, med, lo, hi = curves.summary(runs, "learn_cpu_s", n=3)
    np.testing.assert_allclose(g, [0, 1, 2])
    np.testing.assert_allclose(hi[1], max(8, 9, 7))  # seed 1 at 1 s: halfway from 12 to 6
    ys = curves.on_grid(runs, "learn_cpu_s", np.array([3.0]))
    assert np.isnan(ys[0, 0]) and ys[1, 0] == pytest.approx(4.0)  # no extrapolation


def test_report_draws_and_tabulates(tmp_path):
    """The docs table from committed runs (the benchmark's compact sweep under the repository)
    and the exported baselines: the final and the shipped policy's median over the seeds with
    their range; the figure is drawn; the export writes no per-run copies."""
    pytest.importorskip("matplotlib")
    root = tmp_path / "repo"
    sweep = root / curves_docs.RUNS.parent
    for s in range(2):
        _run(sweep, s, [900 - s, 700, 600 + s], 1.0,
             selected={"steps": 2000, "cost": 590.0 + 10 * s})
    written = curves.export(sweep, root / curves_docs.BASELINES.parent, tmp_path / "fig",
                            with_runs=False)
    assert [p.name for p in written] == ["curves_Libration-A-v0.png", "baselines.json"]
    assert (tmp_path / "fig" / "curves_Libration-A-v0.png").stat().st_size > 0
    assert curves_docs.missing(root) == []
    text = curves_docs.report(*curves_docs.load(root), link_prefix="")
    row = [l for l in text.splitlines() if l.startswith("| Libration-A-v0 | PPO")]
    assert row and "| 600.5 [600, 601] | 595 [590, 600] |" in row[0]


def test_a_task_without_baselines_leaves_the_block_alone(tmp_path):
    _run(tmp_path / "repo" / curves_docs.RUNS.parent, 0, [9, 8], 1.0)
    assert curves_docs.missing(tmp_path / "repo") == ["tss_gym/Libration-A-v0"]
    assert curves_docs.render(tmp_path / "repo") == {}
