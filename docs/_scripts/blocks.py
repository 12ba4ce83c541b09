"""Generated blocks of the README and the docs pages: text between ``<!-- BEGIN name -->`` and
``<!-- END name -->``.

Every docs script (``docs/_scripts/<page>.py``) writes its numbers through these functions, so
a block is only ever rewritten by the script that owns it and the text around it is left alone.
This module lives beside the docs, outside the installable packages: no module of ``tss_gym`` or
``agents`` imports it. A block lives in
``README.md`` or in a page ``docs/<page>.md``; :data:`BLOCKS` lists which block lives where.
"""
from __future__ import annotations

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]  # docs/_scripts/ -> the repository
README = ROOT / "README.md"
DOCS = ROOT / "docs"

#: block name -> (page, the command that writes it). The page is ``README.md`` or a file name in
#: ``docs/``; ``docs/CONTRIBUTING.md`` lists the same commands.
BLOCKS = {
    "tasks": ("README.md", "python docs/_scripts/envs.py"),
    "results": ("agents.md", "python docs/_scripts/agents_page.py"),
    "benchmark-headline": ("README.md", "python docs/_scripts/benchmark.py"),
    "model-parameters": ("MODEL.md", "python docs/_scripts/paper.py"),
    "paper": ("paper.md", "python docs/_scripts/paper.py"),
    "envs-tasks": ("envs.md", "python docs/_scripts/envs.py"),
    "envs-measured": ("envs.md", "python docs/_scripts/envs.py"),
    "sdre": ("sdre.md", "python docs/_scripts/sdre.py"),
    "sdre-speed": ("sdre.md", "python docs/_scripts/speed.py"),
    "agents": ("agents.md", "python docs/_scripts/agents_page.py"),
    "speed": ("speed.md", "python docs/_scripts/speed.py"),
    "suppression": ("envs.md", "python docs/_scripts/envs.py"),
    "time-to-sdre": ("agents.md", "python docs/_scripts/time_to_sdre.py"),
    "optimal-solves": ("optimal.md", "python docs/_scripts/optimal.py"),
    "optimal-mpc-free-orbit": ("optimal.md", "python docs/_scripts/optimal.py"),
    "optimal-success": ("optimal.md", "python docs/_scripts/optimal.py"),
    "optimal-precision": ("optimal.md", "python docs/_scripts/optimal.py"),
    "mpc-speed": ("optimal.md", "python docs/_scripts/mpc_speed.py"),
    "benchmark-tasks": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-same-episodes": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-aggregate": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-sdre": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-solvers": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-mpc-protocol": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-goals": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-runs": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-settings": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-v0": ("benchmark.md", "python docs/_scripts/benchmark.py"),
    "benchmark-curves": ("benchmark.md", "python docs/_scripts/curves.py"),
    "robustness": ("robustness.md", "python docs/_scripts/robustness.py"),
    "tuning": ("tuning.md", "python docs/_scripts/tuning.py"),
    "tuning-budget": ("tuning.md", "python docs/_scripts/tuning.py"),
    "imitation-margin": ("tuning.md", "python docs/_scripts/tuning.py"),
    "training-budget": ("tuning.md", "python docs/_scripts/tuning.py"),
    "residual-probes": ("tuning.md", "python docs/_scripts/residual_probes.py"),
}


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- BEGIN {re.escape(name)} -->\n?)(.*?)(<!-- END {re.escape(name)} -->)",
                      re.S)


def read_block(text: str, name: str) -> str | None:
    """The content of block ``name`` in ``text``, or None if the markers are missing."""
    m = _pattern(name).search(text)
    return None if m is None else m.group(2)


def replace_block(text: str, name: str, content: str) -> str:
    """``text`` with the content of block ``name`` replaced by ``content``; ``ValueError`` if the
    markers are missing."""
    pat = _pattern(name)
    if not pat.search(text):
        raise ValueError(f"no <!-- BEGIN {name} --> ... <!-- END {name} --> markers")
    return pat.sub(lambda m: m.group(1).rstrip("\n") + "\n" + content.strip("\n") + "\n"
                   + m.group(3), text, count=1)


def update_readme(name: str, content: str, path=README) -> None:
    """Rewrite block ``name`` of the file at ``path`` (the README by default)."""
    path = pathlib.Path(path)
    try:
        path.write_text(replace_block(path.read_text(), name, content))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def doc_path(page: str, root=ROOT) -> pathlib.Path:
    """The file of ``page``: ``README.md`` at the repository root, anything else in ``docs/``
    (``"paper.md"`` or ``"paper"``)."""
    root = pathlib.Path(root)
    if page in ("README", "README.md"):
        return root / "README.md"
    name = page if page.endswith(".md") else page + ".md"
    if "/" in name or "\\" in name:
        raise ValueError(f"page = {page!r} must be a file name in docs/ (no directories)")
    return root / "docs" / name


def update_doc(page: str, name: str, content: str, root=ROOT) -> pathlib.Path:
    """Rewrite block ``name`` of the docs page ``page`` (see :func:`doc_path`); returns the path.
    ``ValueError`` naming the file if the page lacks the block's markers."""
    path = doc_path(page, root)
    if not path.is_file():
        raise ValueError(f"{path} does not exist (page = {page!r})")
    update_readme(name, content, path)
    return path


def relative_link(target, page: str, root=ROOT) -> str:
    """A link to ``target`` (a path, absolute or relative to ``root``) as written in ``page``:
    ``docs/figures/x.png`` from the README is ``figures/x.png`` from a docs page."""
    import os

    root = pathlib.Path(root)
    target = pathlib.Path(target)
    if not target.is_absolute():
        target = root / target
    return pathlib.Path(os.path.relpath(target, doc_path(page, root).parent)).as_posix()


def write_blocks(rendered: dict, root=ROOT) -> int:
    """Write ``{(page, block name): content}`` into the pages under ``root``, saying each one."""
    for (page, name), text in rendered.items():
        print(f"wrote block {name} of {update_doc(page, name, text, root=root)}")
    return 0


def page_arguments(description: str):
    """A docs script's command line: ``--root``, the repository whose pages it writes (default:
    this one, :data:`ROOT`); add the script's own options and call :func:`repository_root`."""
    import argparse

    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--root", default=None, help="the repository whose pages are written "
                                                 "(default: this one)")
    return ap


def repository_root(args) -> pathlib.Path:
    """The ``--root`` of :func:`page_arguments`' parsed ``args`` as a path."""
    return ROOT if args.root is None else pathlib.Path(args.root)
