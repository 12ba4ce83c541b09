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
    pytest.importorskip("matplotlib")
    for s in range(2):
        _run(tmp_path, s, [900 - s, 700, 600 + s], 1.0)
    curves.export(tmp_path, tmp_path / "data", tmp_path / "fig")
    text = curves_docs.report(*curves_docs.load(tmp_path / "data"), link_prefix="")
    assert (tmp_path / "fig" / "curves_Libration-A-v0.png").stat().st_size > 0
    row = [l for l in text.splitlines() if l.startswith("| Libration-A-v0 | PPO")]
    assert row and "600.5 [600, 601]" in row[0]


def test_compute_table_sums_the_runs_records(tmp_path):
    _run(tmp_path, 0, [9, 8], 1.0, num_timesteps=1000, wall_s=40.0, cpu_s=30.0, eval_cpu_s=6.0)
    _run(tmp_path, 1, [9, 8], 1.0, num_timesteps=1000, wall_s=60.0, cpu_s=50.0, eval_cpu_s=2.0)
    _run(tmp_path, 0, [9, 8], 1.0, algo="sac", num_timesteps=500, wall_s=7200.0,
         cpu_s=3600.0, eval_cpu_s=0.0)
    text = curves_docs.compute_table(curves.load_curves(tmp_path))
    ppo = [l for l in text.splitlines() if l.startswith("| Libration-A-v0 | PPO")][0]
    # medians of wall 40/60 and CPU 30/50, evaluation 6/2; total (36 + 52) s = 0.02 core-h
    assert ppo.split("|")[3:9] == [" 2 ", " 1,000 ", " 50 ", " 40 ", " 4 ", " 0.02 "]
    assert "SAC 1.00 core-h" in text and "(1.02 core-h)" in text
