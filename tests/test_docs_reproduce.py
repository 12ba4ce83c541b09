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
        "agents/pretrained/eval/*.json", "agents/pretrained/eval/*.png", "docs/data/*.json")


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
    for script, extra in (("benchmark", ["--no-figure"]), ("agents", []), ("optimal", [])):
        out = subprocess.run([sys.executable, str(ROOT / "docs" / "_scripts" / f"{script}.py"),
                              "--root", str(copy), *extra], capture_output=True, text=True,
                             timeout=900)
        assert out.returncode == 0, f"{script}.py: {out.stderr}"
    return copy


#: blocks the three scripts write, emptied in the copy; the others (the learning curves' and
#: other pages' blocks) are left as committed
WRITTEN = ("benchmark-headline", "results", "benchmark-tasks", "benchmark-aggregate",
           "benchmark-sdre", "benchmark-solvers", "optimal-solves")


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
