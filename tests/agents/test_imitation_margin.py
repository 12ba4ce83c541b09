"""studies/imitation_margin.py: the teacher margin's grids compared on validation cost and
success, each run replayed on its own validation starts and checked against its record."""
import json
import shutil
from pathlib import Path

import pytest

from studies import imitation_margin as im

RUN = (Path(__file__).resolve().parents[2] / "agents/pretrained/rerun/sweep/runs"
       / "ppo_imitation_Suppression-A-v1_seed3")
ENV = "tss_gym/Suppression-A-v1"


def _grid(label, fraction, pairs):
    return im.summarise(label, [{"seed": i, "bc_success_fraction": fraction, "validation_cost": c,
                                 "validation_success": s} for i, (c, s) in enumerate(pairs)])


def test_choice_is_the_highest_success_then_the_lower_cost():
    a = _grid("a", 0.75, [(290.0, 0.95), (292.0, 1.0)])  # success 0.975
    b = _grid("b", 0.5, [(300.0, 1.0), (301.0, 1.0)])     # success 1.0, dearer
    c = _grid("c", 0.25, [(299.0, 1.0), (300.0, 1.0)])    # success 1.0, cheaper than b
    assert a["validation_success"] == pytest.approx(0.975)
    assert im.choose([a, b])["label"] == "b"
    assert im.choose([a, b, c])["label"] == "c"
    with pytest.raises(ValueError, match="mix teacher fractions"):
        im.summarise("m", a["runs"] + b["runs"])


def test_a_run_is_replayed_to_its_recorded_validation_costs(tmp_path, monkeypatch):
    sweep = tmp_path / "sweep"
    shutil.copytree(RUN, sweep / "runs" / RUN.name)
    (row,) = im.score_grid(sweep, ENV)
    record = json.loads((RUN / "validation.json").read_text())
    assert row["validation_cost"] == pytest.approx(record["validation_cost"], rel=1e-12)
    assert len(row["successes"]) == record["validation_episodes"] == 20
    assert row["validation_success"] == sum(row["successes"]) / 20
    assert row["bc_success_fraction"] == json.loads((RUN / "run.json").read_text())[
        "hyperparams"]["bc_success_fraction"] and row["seed"] == 3
    import numpy as np

    from agents.evaluation import heldout

    def off_by_one_percent(*args, **kwargs):  # a policy that is not the recorded one
        return {"costs": np.asarray(record["costs"]) * 1.01, "success": np.ones(20, dtype=bool)}

    monkeypatch.setattr(heldout, "heldout_episodes", off_by_one_percent)
    with pytest.raises(RuntimeError, match="differ from validation.json"):
        im.score_grid(sweep, ENV)
