"""The one-way arrows of docs/ARCHITECTURE.md, checked on the source: no import circle among the
project's modules (imports inside functions included), and ``tss_gym`` imports no trainer and
nothing of ``agents``."""
from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("tss_gym", "agents")
TRAINERS = ("stable_baselines3", "sb3_contrib", "torch", "tensorboard", "rl_zoo3", "ray")


def _module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: pathlib.Path) -> set[str]:
    """Absolute names of every module ``path`` imports (anywhere in the file)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)  # submodules imported by name
    return out


def _graph():
    files = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    names = {_module_name(p): p for p in files}
    graph = {}
    for mod, path in names.items():
        deps = {d for d in _imports(path) if d in names and d != mod}
        # importing a package's submodule runs the package first, not the reverse
        graph[mod] = {d for d in deps if not mod.startswith(d + ".")}
    return graph, names


def test_no_import_circle():
    graph, _ = _graph()
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_tss_gym_imports_no_trainer_and_no_agents():
    _, names = _graph()
    bad = []
    for mod, path in names.items():
        if mod.split(".")[0] != "tss_gym":
            continue
        for dep in _imports(path):
            top = dep.split(".")[0]
            if top in TRAINERS or top == "agents":
                bad.append(f"{mod} imports {dep}")
    assert not bad, bad


def test_the_checker_sees_a_circle(tmp_path, monkeypatch):
    """The cycle search itself: a planted a -> b -> a is reported."""
    graph = {"a": {"b"}, "b": {"a"}, "c": set()}
    import tests.test_architecture as me
    monkeypatch.setattr(me, "_graph", lambda: (graph, {}))
    try:
        me.test_no_import_circle()
    except AssertionError as e:
        assert "a -> b -> a" in str(e)
    else:
        raise AssertionError("the planted circle was not found")


#: the docs machinery: no library module imports it (the docs scripts import the library)
DOCS_CODE = ("blocks", "docs", "tss_gym.readme_blocks")
#: the layers inside ``agents``, lowest first: a module imports only its own layer and lower ones
#: (``agents.pretrained`` is the data folder's path, below everything)
AGENTS_LAYERS = ("agents.pretrained", "agents.control", "agents.evaluation", "agents.rl",
                 "agents.benchmark")
#: the command-line entry points kept at the top of ``agents`` (``python -m agents.<name>``)
ENTRY_POINTS = ("agents.evaluate", "agents.sweep")
#: modules on their way out of the packages (to studies/ and docs/_scripts/), still splicing
#: doc blocks; the list may only shrink
MOVING_OUT = ()
MAX_LINES = 600
#: hand-written modules still over MAX_LINES, each with what it holds; the list may only shrink
OVER_LIMIT = {
    "tss_gym/envs/rules.py": "the step rules, numpy and compiled side by side",
    "studies/paper.py": "the paper's section-4 simulations, their tables and figures",
}


def _layer(mod: str) -> int | None:
    for i, layer in enumerate(AGENTS_LAYERS):
        if mod == layer or mod.startswith(layer + "."):
            return i
    return None


def _import_violations(names: dict, imports_of) -> list[str]:
    """Every import of a library module that breaks the rules above (see the tests below)."""
    bad = []
    for mod, path in names.items():
        if mod in MOVING_OUT:
            continue
        for dep in imports_of(path):
            top = dep.split(".")[0]
            if dep in DOCS_CODE or dep.startswith(("docs.", "tss_gym.readme_blocks")) \
                    or top in ("blocks", "studies"):
                bad.append(f"{mod} imports {dep} (docs code or a study)")
            if mod.split(".")[0] != "agents" or top != "agents":
                continue
            if dep == "agents" and mod != "agents":
                bad.append(f"{mod} imports the package face agents")
            if dep in ENTRY_POINTS or any(dep.startswith(e + ".") for e in ENTRY_POINTS):
                if mod not in ENTRY_POINTS:
                    bad.append(f"{mod} imports the entry point {dep}")
            lo, hi = _layer(mod), _layer(dep)
            if lo is not None and hi is not None and hi > lo:
                bad.append(f"{mod} imports {dep}: a higher layer ({AGENTS_LAYERS[hi]})")
    return bad


def test_no_library_module_imports_docs_code_studies_or_a_higher_layer():
    """No module of tss_gym or agents imports the docs scripts, the block splicer or a study;
    inside agents, control < evaluation < rl < benchmark (no import upwards), and neither the
    package face nor an entry point is imported by a submodule."""
    _, names = _graph()
    assert "agents.control.sdre.controller" in names and "agents.benchmark.store" in names
    bad = _import_violations(names, _imports)
    assert not bad, bad
    gone = [m for m in MOVING_OUT if m not in names]
    assert not gone, f"moved out now: remove from MOVING_OUT: {gone}"


def test_the_layer_check_sees_an_upward_import():
    """The checks themselves: planted imports upwards, of the face and of docs code are found."""
    planted = {"agents.control.x": {"agents.evaluation.rollout"},
               "agents.evaluation.y": {"agents"}, "agents.rl.z": {"agents.benchmark.store"},
               "tss_gym.w": {"tss_gym.readme_blocks"}, "agents.benchmark.v": {"studies.curves"},
               "agents.evaluation.ok": {"agents.control.baselines"}}
    bad = _import_violations({m: m for m in planted}, lambda m: planted[m])
    assert len(bad) == 5 and not any(b.startswith("agents.evaluation.ok") for b in bad), bad


def test_no_hand_written_module_over_the_line_limit():
    files = [p for pkg in PACKAGES + ("studies",) for p in (ROOT / pkg).rglob("*.py")
             if not p.name.startswith("_generated")]
    lines = {p.relative_to(ROOT).as_posix(): len(p.read_text().splitlines()) for p in files}
    over = sorted(f"{f}: {n} lines" for f, n in lines.items()
                  if n > MAX_LINES and f not in OVER_LIMIT)
    assert not over, over
    # a listed module that got under the limit (or is gone) leaves the list
    stale = [f for f in OVER_LIMIT if lines.get(f, 0) <= MAX_LINES]
    assert not stale, f"under {MAX_LINES} lines or moved now: remove from OVER_LIMIT: {stale}"
