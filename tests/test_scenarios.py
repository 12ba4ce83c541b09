"""The paper's section-4 scenarios (tss_gym.scenarios), in shortened runs (--quick)."""
import json

import numpy as np
import pytest

from tss_gym import scenarios
from tss_gym.dynamics import FullModel, inertial_kinematics
from tss_gym.params import TSSParams

FIGURES = [f"fig{n:02d}" for n in range(4, 16)]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    return scenarios.run_all(out, scenarios.QUICK, log=lambda *a: None)


def test_figures_and_table_written(quick):
    out = quick["out"]
    for prefix in FIGURES:
        found = sorted(out.glob(f"{prefix}_*.png"))
        assert len(found) == 1, f"expected one {prefix}_*.png, found {found}"
        assert found[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert found[0].stat().st_size > 5_000
    md = (out / "table.md").read_text()
    assert md.startswith("| section | quantity | paper | ours | notes |")
    data = json.loads((out / "table.json").read_text())
    rows = data["rows"]
    assert {r["section"] for r in rows} == {"4.1", "4.2", "4.3"}
    for r in rows:
        assert set(r) == {"section", "quantity", "paper", "ours", "notes"}
        assert r["paper"] and r["ours"]
        assert f"| {r['quantity']} |" in md
    # the paper's surviving numbers are quoted, the lost ones marked
    papers = " ".join(r["paper"] for r in rows)
    assert "±50" in papers and "0.01 degrees" in papers and "0.1 degrees" in papers
    assert "lost" in papers


def _max_distance(run):
    n = min(len(run.res["A"].t), len(run.res["C"].t))
    np.testing.assert_allclose(run.res["A"].t[:n], run.res["C"].t[:n], rtol=0, atol=1e-9)
    RA, _ = inertial_kinematics("A", run.res["A"].x[:n], run.params["A"])
    RC, _ = inertial_kinematics("C", run.res["C"].x[:n], run.params["C"])
    return np.max(np.linalg.norm(RA - RC, axis=-1))


@pytest.mark.parametrize("section", ["r41", "r42"])
def test_formulations_agree(quick, section):
    run = quick[section]
    assert run.res["A"].t[-1] > 0.9 * min(scenarios.QUICK.t41, scenarios.QUICK.t42)
    # same physical trajectory of A, B and D from both formulations, to well under 1 m
    assert _max_distance(run) < 1.0
    assert run.max_position_difference < 1.0
    # and the runs did move: the climber's position changed (4.2) or the radii grew (4.1)
    assert np.ptp(run.res["A"].x[:, 0]) > 1e5


def test_section_41_starts_from_the_paper_state(quick):
    run = quick["r41"]
    own = FullModel(TSSParams.for_formulation("C"), "C").initial_state()
    np.testing.assert_allclose(run.res["C"].x[0], own, rtol=1e-12, atol=1e-15)
    assert run.res["C"].x[0, 0] == pytest.approx(47_522e3, rel=1e-9)


def test_section_43_uses_the_42522_km_circle_for_both(quick):
    for (f, _), (model, res) in quick["r43"].items():
        assert model.params.orbit_radius == 42_522e3
        assert model.formulation == f
        assert np.all(np.isfinite(res.x))


def test_readme_sections_only(quick, tmp_path):
    readme = tmp_path / "README.md"
    before = ("# title\n<!-- BEGIN model -->\nold model\n<!-- END model -->\nkeep me\n"
              "<!-- BEGIN paper -->\nold paper\n<!-- END paper -->\n"
              "<!-- BEGIN envs -->\nenvs text\n<!-- END envs -->\n")
    readme.write_text(before)
    scenarios.write_readme(quick, tmp_path)
    after = readme.read_text()
    assert "old model" not in after and "old paper" not in after
    assert "keep me" in after and "envs text" in after and after.startswith("# title\n")
    assert quick["table"].strip().splitlines()[2] in after
    for f in scenarios.README_FIGURES:
        assert (tmp_path / "docs" / "figures" / f).is_file()
        assert f"docs/figures/{f}" in after
    with pytest.raises(ValueError, match="speed"):
        scenarios.replace_block(after, "speed", "x")


def test_readme_refuses_quick_runs():
    with pytest.raises(SystemExit):
        scenarios.main(["--quick", "--readme", "--out", "unused"])
