"""The paper's section-4 scenarios (studies.paper), in shortened runs (--quick)."""
import json

import numpy as np
import pytest

from studies import paper as scenarios
from tests._docs_scripts import load_script
from tss_gym.dynamics import FullModel, inertial_kinematics
from tss_gym.params import TSSParams

replace_block = load_script("blocks").replace_block
paper_docs = load_script("paper")


def write_docs(result, root):
    """The study's data and figures, then the docs script's blocks, under ``root``."""
    scenarios.write_docs_data(result, root)
    paper_docs.main(root)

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


def test_docs_blocks_only(quick, tmp_path):
    (tmp_path / "docs").mkdir()
    paper = tmp_path / "docs" / "paper.md"
    model = tmp_path / "docs" / "MODEL.md"
    paper.write_text("# title\n<!-- BEGIN paper -->\nold paper\n<!-- END paper -->\nkeep me\n")
    model.write_text("prose\n<!-- BEGIN model-parameters -->\nold\n<!-- END model-parameters -->\n"
                     "<!-- BEGIN envs -->\nenvs text\n<!-- END envs -->\n")
    write_docs(quick, tmp_path)
    after, after_model = paper.read_text(), model.read_text()
    assert "old paper" not in after and "keep me" in after and after.startswith("# title\n")
    assert "\nold\n" not in after_model and "prose" in after_model and "envs text" in after_model
    assert quick["table"].strip().splitlines()[2] in after
    # the parameter table quotes the code's defaults, not copies of them
    p = TSSParams.for_formulation("C")
    assert f"{p.orbit_radius / 1e3:,.0f} km" in after_model
    for f in scenarios.DOC_FIGURES:
        assert (tmp_path / "docs" / "figures" / f).is_file()
        assert f"](figures/{f})" in after  # relative to docs/paper.md
    with pytest.raises(ValueError, match="speed"):
        replace_block(after, "speed", "x")


def test_docs_need_their_markers(quick, tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "paper.md").write_text("no markers\n")
    (tmp_path / "docs" / "MODEL.md").write_text("<!-- BEGIN model-parameters -->\n"
                                                "<!-- END model-parameters -->\n")
    with pytest.raises(ValueError, match="paper.md"):
        write_docs(quick, tmp_path)


@pytest.mark.parametrize("flag", ["--docs", "--readme"])
def test_docs_refuse_quick_runs(flag):
    with pytest.raises(SystemExit):
        scenarios.main(["--quick", flag, "--out", "unused"])
