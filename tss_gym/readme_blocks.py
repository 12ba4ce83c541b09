"""The README's generated blocks: text between ``<!-- BEGIN name -->`` and ``<!-- END name -->``.

Every command that puts numbers in the README (``tss_gym.scenarios``, ``agents.sdre_cases``,
``agents.evaluate``, ``benchmarks/*``) writes them through these two functions, so a block is
only ever rewritten by the command that owns it and the text around it is left alone.
"""
from __future__ import annotations

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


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
        raise ValueError(f"README has no <!-- BEGIN {name} --> ... <!-- END {name} --> markers")
    return pat.sub(lambda m: m.group(1).rstrip("\n") + "\n" + content.strip("\n") + "\n"
                   + m.group(3), text, count=1)


def update_readme(name: str, content: str, path=README) -> None:
    """Rewrite block ``name`` of the README file at ``path``."""
    path = pathlib.Path(path)
    path.write_text(replace_block(path.read_text(), name, content))
