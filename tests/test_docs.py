"""The documentation is self-contained, its generated blocks are where the commands write them,
and the docs scripts reproduce the committed blocks from the committed data."""
import ast
import re
from pathlib import Path

import pytest

from tests._docs_scripts import SCRIPTS, load_script

rb = load_script("blocks")

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]
SOURCE_DIRS = ("tss_gym", "agents", "tools", "benchmarks", "studies", "tests", "docs")
SOURCE_FILES = ("README.md", "CHANGELOG.md", "train.py", "Makefile", "pyproject.toml")


@pytest.mark.parametrize("name", sorted(rb.BLOCKS))
def test_every_block_has_its_markers_once(name):
    page, command = rb.BLOCKS[name]
    text = rb.doc_path(page).read_text()
    assert text.count(f"<!-- BEGIN {name} -->") == 1, (page, name)
    assert text.count(f"<!-- END {name} -->") == 1, (page, name)
    assert rb.read_block(text, name) is not None


_LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_resolve(page):
    missing = []
    for target in _LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue  # a web address or an anchor on the same page
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists():
            missing.append(target)
    assert not missing, f"{page.name} links to missing files: {missing}"


def _texts():
    for d in SOURCE_DIRS:
        for p in (ROOT / d).rglob("*"):
            if p.suffix in (".py", ".md", ".yaml", ".yml", ".toml", ".txt") and "__pycache__" not in p.parts:
                yield p
    for f in SOURCE_FILES:
        if (ROOT / f).is_file():
            yield ROOT / f


def test_nothing_points_outside_the_repository():
    outside = re.compile(r"\.\./" + "shared|/work/" + "shared")  # split: this file must not match
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in _texts()
            for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
            if outside.search(line)]
    assert not hits, hits


def test_update_doc_rewrites_only_its_block(tmp_path):
    (tmp_path / "docs").mkdir()
    page = tmp_path / "docs" / "x.md"
    page.write_text("head\n<!-- BEGIN a -->\nold\n<!-- END a -->\n<!-- BEGIN b -->\nkeep\n<!-- END b -->\n")
    assert rb.update_doc("x", "a", "new", root=tmp_path) == page
    text = page.read_text()
    assert rb.read_block(text, "a") == "new\n" and rb.read_block(text, "b") == "keep\n"
    assert text.startswith("head\n")
    with pytest.raises(ValueError, match="x.md"):
        rb.update_doc("x.md", "c", "y", root=tmp_path)
    with pytest.raises(ValueError, match="does not exist"):
        rb.update_doc("missing", "a", "y", root=tmp_path)
    with pytest.raises(ValueError, match="page"):
        rb.doc_path("../README.md", root=tmp_path)


def test_readme_page_and_relative_links(tmp_path):
    assert rb.doc_path("README", tmp_path) == tmp_path / "README.md"
    assert rb.doc_path("paper", tmp_path) == tmp_path / "docs" / "paper.md"
    assert rb.relative_link("docs/figures/f.png", "README.md", tmp_path) == "docs/figures/f.png"
    assert rb.relative_link("docs/figures/f.png", "paper.md", tmp_path) == "figures/f.png"
    assert rb.relative_link("agents/pretrained/eval/t.png", "agents.md", tmp_path) == \
        "../agents/pretrained/eval/t.png"


def test_readme_stays_a_front_page():
    assert len((ROOT / "README.md").read_text()) < 15_000


#: The docs scripts whose blocks render committed data
RENDERED = ("paper", "envs", "sdre", "robustness", "time_to_sdre", "mpc_speed", "speed",
            "tuning", "residual_probes", "curves")


@pytest.mark.parametrize("script", RENDERED)
def test_docs_script_reproduces_the_committed_blocks(script):
    """Rendering the committed data gives the committed text, byte for byte."""
    module = load_script(script)
    if script == "robustness" and not (rb.ROOT / module.DATA).exists():  # a 45-min study
        pytest.skip(f"{module.DATA} is not committed (test_robustness_renderer_rebuilds_the_"
                    "committed_tables checks the renderer against the page meanwhile)")
    rendered = module.render()
    assert rendered, f"{script}.py renders no block"
    for (page, name), content in rendered.items():
        text = rb.doc_path(page).read_text()
        assert rb.replace_block(text, name, content) == text, (
            f"{page} block {name} differs from what docs/_scripts/{script}.py renders")
        assert rb.BLOCKS[name][1] == f"python docs/_scripts/{script}.py", name


#: modules of docs/_scripts that are not pages' scripts: the splicer, and the runs' tables that
#: benchmark.py writes
HELPERS = ("blocks", "run_tables")


def test_make_docs_runs_every_docs_script():
    make = (rb.ROOT / "Makefile").read_text()
    listed = re.search(r"^DOCS_SCRIPTS :=(.*)$", make, re.M).group(1).split()
    present = {p.stem for p in SCRIPTS.glob("*.py")} - set(HELPERS)
    assert present <= set(listed), sorted(present - set(listed))


def _imported(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_the_library_imports_no_study_and_no_docs_script():
    docs_modules = {p.stem for p in SCRIPTS.glob("*.py")}
    bad = {}
    for pkg in ("tss_gym", "agents"):
        for path in (rb.ROOT / pkg).rglob("*.py"):
            hit = _imported(path) & ({"studies", "docs"} | docs_modules)
            if hit:
                bad[str(path.relative_to(rb.ROOT))] = sorted(hit)
    assert not bad, bad


_CELL = re.compile(r"^(?P<mean>\S+) \[(?P<low>\S+), (?P<high>\S+)\]"
                   r"(?: \((?P<ended>\d+) ended(?:: (?P<why>[^)]*))?\))?$")


def _robustness_rows_of_the_page(block: str) -> list[dict]:
    """The rows of the committed robustness tables (per task and axis, condition x policy), read
    back from the page: values to the page's 4 significant digits."""
    rows, task, axis, names = [], None, None, None
    for line in block.splitlines():
        head = re.match(r"^\*\*(\S+), (\S+)\*\*$", line)
        if head:
            task, axis, names = head.group(1), head.group(2), None
            continue
        if not line.startswith("| ") or task is None:
            if not line.strip() and names is not None:
                task = None  # a table ended
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        if names is None:
            names = cells[1:]
            continue
        cond = cells[0] if axis == "realism" else cells[0].split(" x ", 1)[1]
        for name, cell in zip(names, cells[1:]):
            m = _CELL.match(cell)
            why = dict((w.rsplit(" ", 1)[0], int(w.rsplit(" ", 1)[1]))
                       for w in (m.group("why") or "").split(", ") if w)
            rows.append({"task": task, "axis": axis, "condition": cond, "policy": name,
                         "mean": float(m.group("mean")), "low": float(m.group("low")),
                         "high": float(m.group("high")), "ended_early": int(m.group("ended") or 0),
                         "episodes": 20, "terminations": why})
    return rows


def test_robustness_renderer_rebuilds_the_committed_tables():
    """Independently of docs/data/robustness.json: the rows read back from the committed tables
    render to the same table lines, in the same order (findings and ratios are left out: they
    would be recomputed from the page's rounded values)."""
    script = load_script("robustness")
    block = rb.read_block(rb.doc_path("robustness.md").read_text(), "robustness")
    rows = _robustness_rows_of_the_page(block)
    assert {r["task"] for r in rows} == {"Libration-A-v0", "ClimberTransfer-A-v0"}
    assert len({r["policy"] for r in rows}) == 4

    def tables(text):
        out, inside = [], False
        for line in text.splitlines():
            if re.match(r"^\*\*\S+, \S+\*\*$", line):
                inside = True
            elif line.startswith("**"):
                inside = False
            if inside and line.strip():
                out.append(line)
        return out

    assert tables(script.markdown(rows, 20)) == tables(block)
